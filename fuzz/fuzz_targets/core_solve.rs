//! Arbitrary bytes as a small window QP for the core solver.
//!
//! Layout of the input: byte 0 picks one of a few fixed small shapes
//! ([`SHAPES`]), byte 1 the frame count, byte 2 the options (`x_prev`, the
//! factorization), and every later value of the window (in the order
//! hess, lin, eq_mat, eq_rhs, ineq_mat, ineq_rhs, lower, upper, cpl_prev,
//! cpl_cur, cpl_rhs, x_prev) comes from [`Bytes::value`]: one tag byte, so
//! that NaN, ±∞, huge, tiny, zero and raw 8-byte `f64` values all occur.
//! When the bytes run out the remaining values take a valid, feasible
//! baseline, so short inputs reach the iterations.
//!
//! Properties checked: `solve` never panics; it returns `Err` exactly for
//! the structural problems put in on purpose (frame count 0 or above the
//! capacity, `x_prev` of the wrong length) and `Ok` otherwise;
//! `info.iterations <= max_iter`; data that break the documented value rules
//! (NaN anywhere, an infinity where none is allowed, a negative Hessian
//! entry, `lower > upper`) give `InvalidInput`; a `Solved` window has a
//! finite `x`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use wmido_core::{Dims, Error, Factorization, Settings, SolveStatus, Solver, WindowQp};

/// `(n, m, p, q, coupled_start, coupled_len, max_frames)`, every one valid.
const SHAPES: [(usize, usize, usize, usize, usize, usize, usize); 8] = [
    (4, 3, 1, 2, 2, 2, 3),
    (3, 2, 0, 0, 1, 2, 2),
    (5, 3, 2, 4, 1, 2, 4),
    (3, 0, 1, 3, 0, 3, 3),
    (2, 2, 0, 0, 0, 0, 2),
    (6, 4, 1, 6, 2, 3, 5),
    (1, 1, 0, 1, 0, 1, 1),
    (5, 4, 2, 2, 0, 3, 3),
];

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> Option<u8> {
        let (b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(*b)
    }

    /// One value, or `None` when the input is used up.
    fn value(&mut self) -> Option<f64> {
        let t = self.byte()?;
        Some(match t {
            0..=3 => f64::NAN,
            4..=7 => f64::INFINITY,
            8..=11 => f64::NEG_INFINITY,
            12..=19 => {
                let mut raw = [0u8; 8];
                for r in raw.iter_mut() {
                    *r = self.byte().unwrap_or(0);
                }
                f64::from_le_bytes(raw)
            }
            20..=27 => [
                1e300,
                -1e300,
                f64::MAX,
                f64::MIN,
                1e150,
                -1e150,
                1e20,
                -1e20,
            ][usize::from(t - 20)],
            28..=35 => [
                1e-300,
                -1e-300,
                f64::MIN_POSITIVE,
                5e-324,
                -5e-324,
                1e-150,
                1e-20,
                -1e-20,
            ][usize::from(t - 28)],
            36..=43 => {
                if t & 1 == 0 {
                    0.0
                } else {
                    -0.0
                }
            }
            44..=149 => (f64::from(t) - 96.0) / 8.0,
            150..=255 => {
                let k = t - 150;
                let sign = if k & 1 == 1 { -1.0 } else { 1.0 };
                let e = i32::from((k >> 1) % 13) - 6;
                let mant = 1.0 + f64::from((k >> 1) / 13) / 8.0;
                sign * mant * 10f64.powi(e)
            }
        })
    }

    fn fill(&mut self, len: usize, baseline: impl Fn(usize) -> f64) -> Vec<f64> {
        (0..len)
            .map(|i| self.value().unwrap_or_else(|| baseline(i)))
            .collect()
    }
}

/// Original index of uncoupled variable `i` (as in `Dims`).
fn uncoupled_index(dims: &Dims, i: usize) -> usize {
    if i < dims.coupled_start() {
        i
    } else {
        i + dims.coupled_len()
    }
}

fn is_coupled(dims: &Dims, j: usize) -> bool {
    j >= dims.coupled_start() && j < dims.coupled_start() + dims.coupled_len()
}

/// The documented value rules of `WindowQp` (see core/src/problem.rs),
/// written out again here so the fuzzer checks them independently.
fn breaks_value_rules(qp: &WindowQp<'_>) -> bool {
    let any = |s: &[f64], bad: &dyn Fn(f64) -> bool| s.iter().any(|v| bad(*v));
    let not_finite = |v: f64| !v.is_finite();
    let nan_or_neg_inf = |v: f64| v.is_nan() || v == f64::NEG_INFINITY;
    any(qp.hess, &not_finite)
        || any(qp.hess, &|v| v < 0.0)
        || any(qp.lin, &not_finite)
        || any(qp.eq_mat, &not_finite)
        || any(qp.eq_rhs, &not_finite)
        || any(qp.ineq_mat, &not_finite)
        || any(qp.ineq_rhs, &nan_or_neg_inf)
        || any(qp.lower, &|v| v.is_nan() || v == f64::INFINITY)
        || any(qp.upper, &nan_or_neg_inf)
        || qp.lower.iter().zip(qp.upper).any(|(l, u)| l > u)
        || any(qp.cpl_prev, &not_finite)
        || any(qp.cpl_cur, &not_finite)
        || any(qp.cpl_rhs, &nan_or_neg_inf)
        || qp.x_prev.is_some_and(|x| any(x, &not_finite))
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let shape = SHAPES[usize::from(b.byte().unwrap_or(0)) % SHAPES.len()];
    let (n, m, p, q, cs, cl, cap) = shape;
    let dims = Dims::new(n, m, p, q, cs, cl, cap).expect("the shapes are valid");
    let frames = match b.byte().unwrap_or(0) {
        0xFF => 0,
        0xFE => cap + 1,
        f => 1 + usize::from(f) % cap,
    };
    let opts = b.byte().unwrap_or(0);
    let with_prev = opts & 1 == 1;
    let prev_wrong_len = opts & 0b110 == 0b110;
    let factorization = match (opts >> 4) % 3 {
        0 => Factorization::Auto,
        1 => Factorization::Riccati,
        _ => Factorization::Schur,
    };
    let k = frames;
    let nu = dims.uncoupled_len();

    let hess = b.fill(k * n, |i| if is_coupled(&dims, i % n) { 1.0 } else { 0.0 });
    let lin = b.fill(k * n, |_| 0.0);
    // baseline: row r < nu picks uncoupled variable r (full column rank),
    // later rows pick a coupled variable
    let eq_mat = b.fill(k * m * n, |i| {
        let (r, j) = ((i / n) % m, i % n);
        let col = if r < nu {
            uncoupled_index(&dims, r)
        } else {
            cs + (r - nu) % cl.max(1)
        };
        if j == col {
            1.0
        } else {
            0.0
        }
    });
    let eq_rhs = b.fill(k * m, |_| 0.0);
    let ineq_mat = b.fill(k * p * n, |i| if i % (n + 1) == 0 { 1.0 } else { 0.0 });
    let ineq_rhs = b.fill(k * p, |_| 1.0);
    let lower = b.fill(k * n, |_| -1.0);
    let upper = b.fill(k * n, |_| 1.0);
    let cpl_prev = b.fill(k * q, |_| -1.0);
    let cpl_cur = b.fill(k * q, |_| 1.0);
    let cpl_rhs = b.fill(k * q, |_| 0.5);
    let x_prev = with_prev.then(|| b.fill(if prev_wrong_len { cl + 1 } else { cl }, |_| 0.0));

    let qp = WindowQp {
        frames,
        hess: &hess,
        lin: &lin,
        eq_mat: &eq_mat,
        eq_rhs: &eq_rhs,
        ineq_mat: &ineq_mat,
        ineq_rhs: &ineq_rhs,
        lower: &lower,
        upper: &upper,
        cpl_prev: &cpl_prev,
        cpl_cur: &cpl_cur,
        cpl_rhs: &cpl_rhs,
        x_prev: x_prev.as_deref(),
        stored: None,
    };

    let settings = Settings {
        factorization,
        ..Settings::default()
    };
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut solver =
        Solver::new(dims, settings, &mut ws, &mut ws_idx).expect("default settings are valid");
    let result = solver.solve(&qp);

    let bad_frames = frames == 0 || frames > cap;
    let bad_prev = with_prev && prev_wrong_len;
    match result {
        Err(e) => {
            assert!(bad_frames || bad_prev, "unexpected error {e:?}");
            if bad_frames {
                assert!(matches!(e, Error::WindowTooLarge { .. }), "{e:?}");
            } else {
                assert_eq!(e, Error::DataLength { field: "x_prev" });
            }
        }
        Ok(info) => {
            assert!(!bad_frames && !bad_prev, "structural problem accepted");
            assert!(
                info.iterations <= settings.max_iter,
                "{} iterations > max_iter {}",
                info.iterations,
                settings.max_iter
            );
            if breaks_value_rules(&qp) {
                assert_eq!(info.status, SolveStatus::InvalidInput, "{info:?}");
            }
            if info.status == SolveStatus::Solved {
                for t in 0..frames {
                    assert!(
                        solver.x(t).iter().all(|v| v.is_finite()),
                        "Solved with non-finite x at frame {t}: {:?} ({info:?})",
                        solver.x(t)
                    );
                }
            }
        }
    }
});
