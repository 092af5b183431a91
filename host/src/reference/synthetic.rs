//! Seeded synthetic window QPs shaped like the paper's problem (free
//! "reactions" determined by the equations of motion, bounded
//! "activations", a few dense inequalities, activation-dynamics rate rows),
//! for equivalence tests, `wmido verify` and the benches.
//!
//! These are *generated* problems, not a musculoskeletal model: they have
//! the paper's sizes and structure (21 reactions + 74 activations,
//! 30 equations, 6 inequalities per frame) and force-like scales.

use wmido_core::{Dims, WindowQp};

/// splitmix64: a tiny deterministic generator, so the tests need no `rand`.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// Seeded generator.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// Shape of a generated window: `nu` free "reactions", `nc` bounded
/// "activations" in `[0, 1]`, `m` equalities, `p` inequalities, and two
/// activation-dynamics rate rows per activation when `coupled`.
#[derive(Clone, Copy, Debug)]
pub struct Shape {
    /// Uncoupled (free) variables per frame.
    pub nu: usize,
    /// Coupled variables per frame, bounded in `[0, 1]`.
    pub nc: usize,
    /// Equalities per frame (`>= nu`).
    pub m: usize,
    /// General inequalities per frame.
    pub p: usize,
    /// Give every seventh uncoupled variable a small quadratic cost (the
    /// muscle problem has none; this exercises the general path).
    pub reaction_cost: bool,
}

impl Shape {
    /// The paper-size frame: 21 reactions + 74 activations, 30 equalities,
    /// 6 inequalities.
    pub const PAPER: Shape = Shape {
        nu: 21,
        nc: 74,
        m: 30,
        p: 6,
        reaction_cost: false,
    };

    /// Dimensions for windows of up to `max_frames` frames.
    pub fn dims(&self, max_frames: usize) -> Dims {
        Dims::new(
            self.nu + self.nc,
            self.m,
            self.p,
            2 * self.nc,
            self.nu,
            self.nc,
            max_frames,
        )
        .expect("generated shapes are valid")
    }
}

/// An owned window QP.
#[derive(Clone, Debug, Default)]
pub struct OwnedWindow {
    /// Frames.
    pub frames: usize,
    /// See [`WindowQp`].
    pub hess: Vec<f64>,
    /// See [`WindowQp`].
    pub lin: Vec<f64>,
    /// See [`WindowQp`].
    pub eq_mat: Vec<f64>,
    /// See [`WindowQp`].
    pub eq_rhs: Vec<f64>,
    /// See [`WindowQp`].
    pub ineq_mat: Vec<f64>,
    /// See [`WindowQp`].
    pub ineq_rhs: Vec<f64>,
    /// See [`WindowQp`].
    pub lower: Vec<f64>,
    /// See [`WindowQp`].
    pub upper: Vec<f64>,
    /// See [`WindowQp`].
    pub cpl_prev: Vec<f64>,
    /// See [`WindowQp`].
    pub cpl_cur: Vec<f64>,
    /// See [`WindowQp`].
    pub cpl_rhs: Vec<f64>,
    /// See [`WindowQp`].
    pub x_prev: Option<Vec<f64>>,
}

impl OwnedWindow {
    /// An owned copy of `qp`.
    pub fn from_qp(qp: &WindowQp<'_>) -> Self {
        OwnedWindow {
            frames: qp.frames,
            hess: qp.hess.to_vec(),
            lin: qp.lin.to_vec(),
            eq_mat: qp.eq_mat.to_vec(),
            eq_rhs: qp.eq_rhs.to_vec(),
            ineq_mat: qp.ineq_mat.to_vec(),
            ineq_rhs: qp.ineq_rhs.to_vec(),
            lower: qp.lower.to_vec(),
            upper: qp.upper.to_vec(),
            cpl_prev: qp.cpl_prev.to_vec(),
            cpl_cur: qp.cpl_cur.to_vec(),
            cpl_rhs: qp.cpl_rhs.to_vec(),
            x_prev: qp.x_prev.map(<[f64]>::to_vec),
        }
    }

    /// The same window without its coupling rows (as the marcher builds it
    /// without activation dynamics): a separable window.
    pub fn without_coupling(&self) -> Self {
        OwnedWindow {
            cpl_prev: vec![0.0; self.cpl_prev.len()],
            cpl_cur: vec![0.0; self.cpl_cur.len()],
            cpl_rhs: vec![f64::INFINITY; self.cpl_rhs.len()],
            x_prev: None,
            ..self.clone()
        }
    }

    /// Borrowed view.
    pub fn qp(&self) -> WindowQp<'_> {
        WindowQp {
            frames: self.frames,
            hess: &self.hess,
            lin: &self.lin,
            eq_mat: &self.eq_mat,
            eq_rhs: &self.eq_rhs,
            ineq_mat: &self.ineq_mat,
            ineq_rhs: &self.ineq_rhs,
            lower: &self.lower,
            upper: &self.upper,
            cpl_prev: &self.cpl_prev,
            cpl_cur: &self.cpl_cur,
            cpl_rhs: &self.cpl_rhs,
            x_prev: self.x_prev.as_deref(),
            stored: None,
        }
    }
}

/// Activation-dynamics time constants and sampling of the generated
/// coupling rows (Quental et al. 2016, Eq. 4–6): `τ_act = 10 ms`, `τ_deact = 50 ms`, 100 Hz.
pub const TAU_ACT: f64 = 0.010;
/// Deactivation time constant, s.
pub const TAU_DEACT: f64 = 0.050;
/// Frame spacing, s.
pub const DT: f64 = 0.010;

/// A seeded random feasible window. A feasible point is built first
/// (activations varying slowly inside `(0, 1)`, so the rate rows hold), then
/// `b = A x_f` and `h = G x_f + slack`. The linear costs are large next to
/// the quadratic ones, so many activation bounds are active at the optimum;
/// the quadratic ones (>= 0.5) make the optimum in `x` well determined, so a
/// 1e-8 objective tolerance means ~1e-6 in `x`.
/// Force-like scaling: equality columns of the activations are ~`F0` (10² N).
pub fn random_window(
    seed: u64,
    shape: Shape,
    frames: usize,
    coupled: bool,
    with_prev: bool,
) -> OwnedWindow {
    let mut rng = Rng::new(seed);
    let Shape {
        nu,
        nc,
        m,
        p,
        reaction_cost,
    } = shape;
    let n = nu + nc;
    let q = 2 * nc;
    let mut w = OwnedWindow {
        frames,
        ..Default::default()
    };
    let base: Vec<f64> = (0..nc).map(|_| rng.range(0.2, 0.8)).collect();
    let f0: Vec<f64> = (0..nc).map(|_| rng.range(50.0, 1500.0)).collect();
    let mut prev_a: Vec<f64> = base.clone();
    if with_prev {
        w.x_prev = Some(prev_a.clone());
    }
    for t in 0..frames {
        // feasible point: activations drift by at most 0.1 % per frame
        let a: Vec<f64> = prev_a
            .iter()
            .map(|v| (v + rng.range(-1e-3, 1e-3)).clamp(0.05, 0.95))
            .collect();
        let u: Vec<f64> = (0..nu).map(|_| rng.range(-500.0, 500.0)).collect();
        let xf: Vec<f64> = u.iter().chain(a.iter()).copied().collect();
        for r in 0..m {
            let row: Vec<f64> = (0..n)
                .map(|j| {
                    if j < nu {
                        // reactions: well conditioned, rank nu
                        let diag = if r == j { 2.0 } else { 0.0 };
                        diag + rng.range(-1.0, 1.0)
                    } else if rng.uniform() < 0.4 {
                        f0[j - nu] * rng.range(-0.1, 0.1)
                    } else {
                        0.0
                    }
                })
                .collect();
            w.eq_rhs.push(row.iter().zip(&xf).map(|(a, x)| a * x).sum());
            w.eq_mat.extend(row);
        }
        for _ in 0..p {
            let row: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let gx: f64 = row.iter().zip(&xf).map(|(a, x)| a * x).sum();
            w.ineq_rhs.push(gx + rng.range(0.0, 50.0));
            w.ineq_mat.extend(row);
        }
        for j in 0..n {
            if j < nu {
                // drawn either way, so both variants share the rest of the data
                let h = rng.range(1e-4, 1e-3);
                w.hess
                    .push(if reaction_cost && j % 7 == 3 { h } else { 0.0 });
                w.lin.push(0.0);
                w.lower.push(f64::NEG_INFINITY);
                w.upper.push(if j == 0 { 2000.0 } else { f64::INFINITY });
            } else {
                w.hess.push(rng.range(0.5, 2.0));
                w.lin.push(rng.range(-4.0, 4.0));
                w.lower.push(0.0);
                w.upper.push(1.0);
            }
        }
        // activation dynamics rows (Eq. 4–6), rows 0..nc upper rate, nc..2nc lower rate
        for _ in 0..nc {
            w.cpl_prev.push(-1.0 / DT);
            w.cpl_cur.push(1.0 / DT + 1.0 / TAU_ACT);
            w.cpl_rhs.push(if coupled {
                1.0 / TAU_ACT
            } else {
                f64::INFINITY
            });
        }
        for _ in 0..nc {
            w.cpl_prev.push(1.0 / DT);
            w.cpl_cur.push(-(1.0 / DT + 1.0 / TAU_DEACT));
            w.cpl_rhs.push(if coupled { 0.0 } else { f64::INFINITY });
        }
        debug_assert_eq!(w.cpl_rhs.len(), (t + 1) * q);
        prev_a = a;
    }
    w
}
