//! Window marching: SO, MSO, EID and WMIDO on one streaming engine.
//!
//! WMIDO (Quental, Folgado & Ambrósio 2016) solves a window of `k` frames,
//! keeps the first `l <= k`, slides `l` frames and repeats; the last window
//! shrinks to the frames that remain and keeps them all. The activations of
//! the last kept frame feed the first rate rows of the next window. SO is
//! `k = l = 1` without activation dynamics, the "modified SO" (MSO)
//! `k = l = 1` with them, EID `k = l = n`.
//!
//! Frames go in one at a time ([`Marcher::push`]); solved frames come out in
//! order, through a callback, as soon as their window is done. Memory is
//! fixed by `k` (a ring of `k + 1` frames: one frame of look-ahead gives the
//! trapezoid weight of J2 at a window's end), whatever the recording's
//! length. EID is the same code with a workspace sized for `n` frames.

use crate::activation::ActivationDynamics;
use crate::criterion::{trapezoid_weight, Criterion};
use crate::dims::Dims;
use crate::error::{Error, SolveStatus};
use crate::frame::{Frame, Glenoid, Model, MuscleDims};
use crate::glenoid::{gh_rows, GhForce, GH_ROWS};
use crate::problem::WindowQp;
use crate::settings::Settings;
use crate::workspace::{take, Info, Solver};

/// How frames are grouped into windows, and whether activation dynamics
/// couple them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Method {
    /// Window length `k >= 1`, frames.
    pub window: usize,
    /// Frames kept per window `l`, `1 <= l <= k`.
    pub step: usize,
    /// Activation dynamics (rate rows between consecutive frames), or none.
    pub activation_dynamics: Option<ActivationDynamics>,
}

impl Method {
    /// Static optimization: frame by frame, no coupling.
    pub const fn so() -> Method {
        Method {
            window: 1,
            step: 1,
            activation_dynamics: None,
        }
    }
    /// Modified SO: frame by frame with activation dynamics.
    pub const fn mso(ad: ActivationDynamics) -> Method {
        Method {
            window: 1,
            step: 1,
            activation_dynamics: Some(ad),
        }
    }
    /// WMIDO with window `k` and step `l`.
    pub const fn wmido(k: usize, l: usize, ad: Option<ActivationDynamics>) -> Method {
        Method {
            window: k,
            step: l,
            activation_dynamics: ad,
        }
    }
    /// EID over a recording of `n` frames: one window.
    pub const fn eid(n: usize, ad: Option<ActivationDynamics>) -> Method {
        Method {
            window: n,
            step: n,
            activation_dynamics: ad,
        }
    }

    /// Checks `1 <= step <= window <= capacity` and the time constants.
    ///
    /// # Errors
    /// [`Error::InvalidMethod`] naming the problem.
    pub fn check(&self, capacity: usize) -> Result<(), Error> {
        if self.window == 0 {
            return Err(Error::InvalidMethod {
                field: "window must be >= 1",
            });
        }
        if self.step == 0 {
            return Err(Error::InvalidMethod {
                field: "step must be >= 1",
            });
        }
        if self.step > self.window {
            return Err(Error::InvalidMethod {
                field: "step must not exceed the window",
            });
        }
        if self.window > capacity {
            return Err(Error::InvalidMethod {
                field: "window exceeds the marcher's capacity",
            });
        }
        if self.activation_dynamics.is_some_and(|ad| !ad.is_valid()) {
            return Err(Error::InvalidMethod {
                field: "time constants must satisfy 0 < tau_act <= tau_deact",
            });
        }
        Ok(())
    }
}

/// The results of one saved frame, valid during the callback.
#[derive(Clone, Copy, Debug)]
pub struct FrameResult<'a> {
    /// Index of the frame in the recording.
    pub index: usize,
    /// Time stamp, s.
    pub time: f64,
    /// Index of the window that saved it.
    pub window: usize,
    /// Status of that window's solve.
    pub status: SolveStatus,
    /// Its interior-point iterations.
    pub iterations: usize,
    /// Activations `a`, `na`.
    pub activations: &'a [f64],
    /// Excitations `u` from Eq. 5 with the backward-difference `ȧ` (with the
    /// method's time constants, or the defaults without activation
    /// dynamics), `na`.
    pub excitations: &'a [f64],
    /// Muscle forces `F_a·a + F_passive`, N, `na`.
    pub muscle_forces: &'a [f64],
    /// Joint reactions `λ`, `nr`.
    pub reactions: &'a [f64],
    /// The GH reaction in the glenoid frame, when the model has one.
    pub gh: Option<GhForce>,
    /// The criterion's value for this frame.
    pub cost: f64,
}

/// Totals over the frames saved so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct MarchStats {
    /// Frames pushed.
    pub pushed: usize,
    /// Frames saved (emitted).
    pub frames: usize,
    /// Windows solved.
    pub windows: usize,
    /// Largest iteration count of a window.
    pub max_iterations: usize,
    /// Frames whose window did not end `Solved`.
    pub failed_frames: usize,
    /// Sum of the saved frames' criterion values.
    pub cost: f64,
}

/// Per-slot sizes of the ring of frames: time, A, b, F_a, F_passive, glenoid (15).
const fn slot_len(d: &MuscleDims) -> usize {
    1 + d.equations * d.n() + d.equations + 2 * d.bundles + 15
}

/// The window-QP dimensions of a muscle problem.
pub const fn window_dims(d: &MuscleDims, gh: bool, max_window: usize) -> Result<Dims, Error> {
    Dims::new(
        d.n(),
        d.equations,
        if gh { GH_ROWS } else { 0 },
        2 * d.bundles,
        d.reactions,
        d.bundles,
        max_window,
    )
}

/// Storage of the marcher besides the solver's: ring, window QP, scratch.
const fn own_len(d: &MuscleDims, gh: bool, k: usize) -> usize {
    let (n, m, na) = (d.n(), d.equations, d.bundles);
    let p = if gh { GH_ROWS } else { 0 };
    let q = 2 * na;
    let ring = (k + 1) * slot_len(d);
    let window = k * (4 * n + m * n + m + p * n + p + 3 * q) + k; // + dt weights
    let scratch = 4 * na; // x_prev, prev_a, excitations, forces
    ring + window + scratch
}

/// The [`WindowQp`] view of a marcher's first `k` window frames
/// (`(m, n, p, q)`: equations, variables, inequalities and coupling rows per
/// frame), from disjoint field borrows so the solver stays free to borrow.
macro_rules! window_qp {
    ($s:expr, $start:expr, $k:expr, ($m:expr, $n:expr, $p:expr, $q:expr), $with_prev:expr) => {{
        let (i, k, m, n, p, q) = ($start, $k, $m, $n, $p, $q);
        WindowQp {
            frames: k,
            hess: &$s.hess[i * n..(i + k) * n],
            lin: &$s.lin[i * n..(i + k) * n],
            eq_mat: &$s.eq_mat[i * m * n..(i + k) * m * n],
            eq_rhs: &$s.eq_rhs[i * m..(i + k) * m],
            ineq_mat: &$s.ineq_mat[i * p * n..(i + k) * p * n],
            ineq_rhs: &$s.ineq_rhs[i * p..(i + k) * p],
            lower: &$s.lower[i * n..(i + k) * n],
            upper: &$s.upper[i * n..(i + k) * n],
            cpl_prev: &$s.cpl_prev[i * q..(i + k) * q],
            cpl_cur: &$s.cpl_cur[i * q..(i + k) * q],
            cpl_rhs: &$s.cpl_rhs[i * q..(i + k) * q],
            x_prev: if $with_prev {
                Some(&$s.x_prev[..])
            } else {
                None
            },
        }
    }};
}

/// A solver of the marcher's window QPs in place of its own core solver
/// (for example a reference solver on the host), for
/// [`Marcher::push_with`] and [`Marcher::finish_with`].
pub trait WindowSolver {
    /// Solves `qp` (of dimensions `dims`); its status, iterations and
    /// objective in the returned [`Info`].
    fn solve(&mut self, dims: &Dims, qp: &WindowQp<'_>) -> Info;
    /// Frame `t` of the last solve's `x` (`dims.n()` values: `[λ; a]`).
    fn x(&self, t: usize) -> &[f64];
}

/// A streaming WMIDO solver over one recording, in a caller-provided
/// workspace (see [`Marcher::workspace_len`]).
///
/// ```
/// use wmido_core::*;
/// // one joint, no reactions, two muscles with moment arms × F0 of 10 and
/// // 20 N·m per unit activation; the joint needs 6 N·m at every frame
/// let dims = MuscleDims { reactions: 0, bundles: 2, equations: 1 };
/// let model = Model {
///     dims, volume: &[1e-4, 2e-4], pcsa: &[1e-3, 2e-3], weight: &[1.0, 1.0],
///     nonnegative: &[], gh: None,
/// };
/// let method = Method::wmido(2, 1, Some(ActivationDynamics::default()));
/// let mut ws = vec![0.0; Marcher::workspace_len(&dims, false, 2)];
/// let mut m = Marcher::new(model, Criterion::SumSquares, method, Settings::default(), 2, &mut ws).unwrap();
/// let glenoid = Glenoid { normal: [1.0, 0.0, 0.0], directions: [[0.0; 3]; 4] };
/// let mut saved = Vec::new();
/// let mut sink = |r: &FrameResult<'_>| saved.push((r.index, r.activations.to_vec()));
/// for i in 0..3 {
///     let frame = Frame {
///         time: 0.01 * i as f64, eom_mat: &[10.0, 20.0], eom_rhs: &[6.0],
///         active_force: &[100.0, 200.0], passive_force: &[0.0, 0.0], glenoid,
///     };
///     m.push(&frame, &mut sink).unwrap();
/// }
/// m.finish(&mut sink);
/// assert_eq!(saved.len(), 3);
/// for (_, a) in &saved {
///     // min a1² + a2² s.t. 10 a1 + 20 a2 = 6: a = (0.12, 0.24)
///     assert!((a[0] - 0.12).abs() < 1e-7 && (a[1] - 0.24).abs() < 1e-7);
/// }
/// ```
pub struct Marcher<'m, 'w> {
    model: Model<'m>,
    criterion: Criterion,
    method: Method,
    capacity: usize,
    solver: Solver<'w>,
    ring: &'w mut [f64],
    head: usize,
    len: usize,
    last_time: f64,
    // the window QP
    hess: &'w mut [f64],
    lin: &'w mut [f64],
    eq_mat: &'w mut [f64],
    eq_rhs: &'w mut [f64],
    ineq_mat: &'w mut [f64],
    ineq_rhs: &'w mut [f64],
    lower: &'w mut [f64],
    upper: &'w mut [f64],
    cpl_prev: &'w mut [f64],
    cpl_cur: &'w mut [f64],
    cpl_rhs: &'w mut [f64],
    dt_weight: &'w mut [f64],
    // state carried between windows
    x_prev: &'w mut [f64],
    prev_a: &'w mut [f64],
    prev_time: Option<f64>,
    prev_valid: bool,
    excitations: &'w mut [f64],
    forces: &'w mut [f64],
    last_start: usize,
    last_frames: usize,
    last_had_prev: bool,
    obj_scale: Option<f64>,
    stats: MarchStats,
}

impl<'m, 'w> Marcher<'m, 'w> {
    /// `f64` a marcher for windows of up to `max_window` frames needs.
    pub const fn workspace_len(dims: &MuscleDims, gh: bool, max_window: usize) -> usize {
        match window_dims(dims, gh, max_window) {
            Ok(wd) => wd.workspace_len() + own_len(dims, gh, max_window),
            Err(_) => 0,
        }
    }

    /// Makes a marcher. `capacity` is the largest window it will solve
    /// (`method.window` for WMIDO, the recording's length for EID).
    ///
    /// # Errors
    /// Invalid model, criterion, method or settings, or a workspace shorter
    /// than [`Marcher::workspace_len`].
    pub fn new(
        model: Model<'m>,
        criterion: Criterion,
        method: Method,
        settings: Settings,
        capacity: usize,
        workspace: &'w mut [f64],
    ) -> Result<Self, Error> {
        model.check()?;
        if !criterion.is_valid() {
            return Err(Error::InvalidModel {
                field: "criterion weights",
            });
        }
        method.check(capacity)?;
        let d = model.dims;
        let gh = model.gh.is_some();
        let wd = window_dims(&d, gh, capacity)?;
        let needed = Self::workspace_len(&d, gh, capacity);
        if workspace.len() < needed {
            return Err(Error::WorkspaceTooSmall {
                needed,
                given: workspace.len(),
            });
        }
        let (solver_ws, own) = workspace[..needed].split_at_mut(wd.workspace_len());
        let solver = Solver::new(wd, settings, solver_ws)?;
        for v in own.iter_mut() {
            *v = 0.0;
        }
        let mut rest: &'w mut [f64] = own;
        let rest = &mut rest;
        let (n, m, na, k) = (d.n(), d.equations, d.bundles, capacity);
        let p = wd.p();
        let q = wd.q();
        Ok(Marcher {
            model,
            criterion,
            method,
            capacity,
            solver,
            ring: take(rest, (k + 1) * slot_len(&d)),
            head: 0,
            len: 0,
            last_time: f64::NEG_INFINITY,
            hess: take(rest, k * n),
            lin: take(rest, k * n),
            eq_mat: take(rest, k * m * n),
            eq_rhs: take(rest, k * m),
            ineq_mat: take(rest, k * p * n),
            ineq_rhs: take(rest, k * p),
            lower: take(rest, k * n),
            upper: take(rest, k * n),
            cpl_prev: take(rest, k * q),
            cpl_cur: take(rest, k * q),
            cpl_rhs: take(rest, k * q),
            dt_weight: take(rest, k),
            x_prev: take(rest, na),
            prev_a: take(rest, na),
            prev_time: None,
            prev_valid: false,
            excitations: take(rest, na),
            forces: take(rest, na),
            last_start: 0,
            last_frames: 0,
            last_had_prev: false,
            obj_scale: None,
            stats: MarchStats::default(),
        })
    }

    /// Totals so far.
    pub fn stats(&self) -> &MarchStats {
        &self.stats
    }

    /// The method in use.
    pub fn method(&self) -> &Method {
        &self.method
    }

    /// The window capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The solver's summary of the last window solved.
    pub fn last_info(&self) -> Info {
        *self.solver.info()
    }

    /// The solution of frame `t` of the last window solved (`[λ; a]`).
    pub fn last_x(&self, t: usize) -> &[f64] {
        self.solver.x(t)
    }

    /// The window QP of the last window solved, as the solver saw it: for
    /// checking the core against a reference solver on the same problem.
    pub fn last_window(&self) -> (Dims, WindowQp<'_>) {
        let d = self.model.dims;
        let (m, n) = (d.equations, d.n());
        let dims = *self.solver.dims();
        let (p, q, k) = (dims.p(), dims.q(), self.last_frames);
        let qp = window_qp!(self, self.last_start, k, (m, n, p, q), self.last_had_prev);
        (dims, qp)
    }

    fn slot(&self, i: usize) -> &[f64] {
        ring_slot(
            self.ring,
            slot_len(&self.model.dims),
            self.capacity,
            self.head,
            i,
        )
    }

    /// Adds the next frame of the recording; solves a window (and calls
    /// `sink` for each frame it saves) once `k + 1` frames are waiting.
    ///
    /// # Errors
    /// Wrong slice lengths, or a time stamp not after the previous one. The
    /// frame is not added; the marcher stays usable.
    pub fn push(
        &mut self,
        frame: &Frame<'_>,
        sink: &mut impl FnMut(&FrameResult<'_>),
    ) -> Result<(), Error> {
        self.push_inner(frame, sink, None)
    }

    /// [`Marcher::push`] with `solver` solving the windows instead of the
    /// core (a reference solver on the host); the marcher does everything
    /// else (windows, rate rows, saved frames) the same way.
    ///
    /// # Errors
    /// As [`Marcher::push`].
    pub fn push_with(
        &mut self,
        frame: &Frame<'_>,
        sink: &mut impl FnMut(&FrameResult<'_>),
        solver: &mut dyn WindowSolver,
    ) -> Result<(), Error> {
        self.push_inner(frame, sink, Some(solver))
    }

    fn push_inner<'e>(
        &mut self,
        frame: &Frame<'_>,
        sink: &mut impl FnMut(&FrameResult<'_>),
        ext: Option<&mut (dyn WindowSolver + 'e)>,
    ) -> Result<(), Error> {
        let d = self.model.dims;
        frame.check(&d)?;
        if !(frame.time.is_finite() && frame.time > self.last_time) {
            return Err(Error::TimeNotIncreasing {
                frame: self.stats.pushed,
            });
        }
        self.last_time = frame.time;
        let s = slot_len(&d);
        let at = (self.head + self.len) % (self.capacity + 1);
        let slot = &mut self.ring[at * s..(at + 1) * s];
        let (m, n, na) = (d.equations, d.n(), d.bundles);
        slot[0] = frame.time;
        let mut o = 1;
        slot[o..o + m * n].copy_from_slice(frame.eom_mat);
        o += m * n;
        slot[o..o + m].copy_from_slice(frame.eom_rhs);
        o += m;
        slot[o..o + na].copy_from_slice(frame.active_force);
        o += na;
        slot[o..o + na].copy_from_slice(frame.passive_force);
        o += na;
        slot[o..o + 3].copy_from_slice(&frame.glenoid.normal);
        for dd in 0..4 {
            slot[o + 3 + 3 * dd..o + 6 + 3 * dd].copy_from_slice(&frame.glenoid.directions[dd]);
        }
        self.len += 1;
        self.stats.pushed += 1;
        if self.len > self.method.window {
            let next = self.slot(self.method.window)[0];
            let (k, l) = (self.method.window, self.method.step);
            self.solve_window(k, l, Some(next), sink, ext);
        }
        Ok(())
    }

    /// Solves what remains (the last window keeps all its frames). The
    /// marcher can then start a new recording.
    pub fn finish(&mut self, sink: &mut impl FnMut(&FrameResult<'_>)) {
        self.finish_inner(sink, None);
    }

    /// [`Marcher::finish`] with `solver` solving the windows (see
    /// [`Marcher::push_with`]).
    pub fn finish_with(
        &mut self,
        sink: &mut impl FnMut(&FrameResult<'_>),
        solver: &mut dyn WindowSolver,
    ) {
        self.finish_inner(sink, Some(solver));
    }

    fn finish_inner<'e>(
        &mut self,
        sink: &mut impl FnMut(&FrameResult<'_>),
        mut ext: Option<&mut (dyn WindowSolver + 'e)>,
    ) {
        while self.len > self.method.window {
            let next = self.slot(self.method.window)[0];
            let (k, l) = (self.method.window, self.method.step);
            self.solve_window(k, l, Some(next), sink, ext.as_deref_mut());
        }
        if self.len > 0 {
            self.solve_window(self.len, self.len, None, sink, ext);
        }
        self.prev_time = None;
        self.prev_valid = false;
        self.last_time = f64::NEG_INFINITY;
        self.obj_scale = None;
    }

    /// Assembles and solves the window of the first `kw` waiting frames,
    /// saves the first `save` of them.
    fn solve_window<'e>(
        &mut self,
        kw: usize,
        save: usize,
        next_time: Option<f64>,
        sink: &mut impl FnMut(&FrameResult<'_>),
        mut ext: Option<&mut (dyn WindowSolver + 'e)>,
    ) {
        let d = self.model.dims;
        let (m, n, nr, na) = (d.equations, d.n(), d.reactions, d.bundles);
        let gh = self.model.gh;
        let p = if gh.is_some() { GH_ROWS } else { 0 };
        let q = 2 * na;
        let ad = self.method.activation_dynamics;
        let use_prev = ad.is_some() && self.prev_valid && self.prev_time.is_some();
        let (sl, cap, head) = (slot_len(&d), self.capacity, self.head);
        // without rate rows only the saved frames are solved (below), so
        // only they are built
        let built = if ad.is_some() { kw } else { save };
        for i in 0..built {
            let slot = ring_slot(self.ring, sl, cap, head, i);
            let time = slot[0];
            let prev = if i == 0 {
                self.prev_time
            } else {
                Some(ring_slot(self.ring, sl, cap, head, i - 1)[0])
            };
            let next = if i + 1 < kw {
                Some(ring_slot(self.ring, sl, cap, head, i + 1)[0])
            } else {
                next_time
            };
            let a_mat = &slot[1..1 + m * n];
            let b_vec = &slot[1 + m * n..1 + m * n + m];
            let fa = &slot[1 + m * n + m..1 + m * n + m + na];
            let g = glenoid_of(&slot[1 + m * n + m + 2 * na..]);
            let w = trapezoid_weight(prev, time, next);
            self.dt_weight[i] = w;
            let (h, l) = (
                &mut self.hess[i * n..(i + 1) * n],
                &mut self.lin[i * n..(i + 1) * n],
            );
            h[..nr].fill(0.0);
            l[..nr].fill(0.0);
            self.criterion
                .frame_terms(&self.model, fa, w, &mut h[nr..], &mut l[nr..]);
            // The objective is scaled so that the recording's first frame has
            // terms of size ~1: the solver's gap tolerance is absolute below
            // 1, and J2 (m³·s) is ~1e-7 per frame in SI units. The same
            // scale for the whole recording; costs are reported unscaled.
            let scale = *self.obj_scale.get_or_insert_with(|| {
                let size: f64 = h[nr..]
                    .iter()
                    .zip(&l[nr..])
                    .map(|(a, b)| 0.5 * a.abs() + b.abs())
                    .sum();
                if size > 0.0 && size.is_finite() {
                    1.0 / size
                } else {
                    1.0
                }
            });
            for v in h[nr..].iter_mut().chain(l[nr..].iter_mut()) {
                *v *= scale;
            }
            self.eq_mat[i * m * n..(i + 1) * m * n].copy_from_slice(a_mat);
            self.eq_rhs[i * m..(i + 1) * m].copy_from_slice(b_vec);
            if let Some(gh) = gh {
                let rows = &mut self.ineq_mat[i * p * n..(i + 1) * p * n];
                rows.fill(0.0);
                gh_rows(&gh, &g, n, rows, &mut self.ineq_rhs[i * p..(i + 1) * p]);
            }
            let (lo, hi) = (
                &mut self.lower[i * n..(i + 1) * n],
                &mut self.upper[i * n..(i + 1) * n],
            );
            lo[..nr].fill(f64::NEG_INFINITY);
            hi[..nr].fill(f64::INFINITY);
            for &j in self.model.nonnegative {
                lo[j] = 0.0;
            }
            lo[nr..].fill(0.0);
            hi[nr..].fill(1.0);
            let (ce, cd, cf) = (
                &mut self.cpl_prev[i * q..(i + 1) * q],
                &mut self.cpl_cur[i * q..(i + 1) * q],
                &mut self.cpl_rhs[i * q..(i + 1) * q],
            );
            match (ad, prev) {
                (Some(ad), Some(pt)) if i > 0 || use_prev => {
                    let [up, down] = ad.rate_rows(time - pt);
                    for b in 0..na {
                        (ce[b], cd[b], cf[b]) = up;
                        (ce[na + b], cd[na + b], cf[na + b]) = down;
                    }
                }
                _ => {
                    ce.fill(0.0);
                    cd.fill(0.0);
                    cf.fill(f64::INFINITY);
                }
            }
        }
        if use_prev {
            self.x_prev.copy_from_slice(self.prev_a);
        }
        let window = self.stats.windows;
        self.stats.windows += 1;
        if ad.is_none() {
            // Without rate rows the window separates by frame: each saved
            // frame alone is the same optimum, reached in that frame's own
            // iteration count, and the frames after `save` are not needed.
            for i in 0..save {
                let info = self.solve_range(i, 1, false, window, ext.as_deref_mut());
                self.emit(i, 0, &info, window, sink, ext.as_deref());
            }
        } else {
            let info = self.solve_range(0, kw, use_prev, window, ext.as_deref_mut());
            for i in 0..save {
                self.emit(i, i, &info, window, sink, ext.as_deref());
            }
        }
        self.head = (self.head + save) % (self.capacity + 1);
        self.len -= save;
    }

    /// Solves frames `start..start + k` of the window buffers (with `ext`
    /// when given).
    fn solve_range<'e>(
        &mut self,
        start: usize,
        k: usize,
        use_prev: bool,
        window: usize,
        ext: Option<&mut (dyn WindowSolver + 'e)>,
    ) -> Info {
        let d = self.model.dims;
        let (m, n) = (d.equations, d.n());
        let p = if self.model.gh.is_some() { GH_ROWS } else { 0 };
        let q = 2 * d.bundles;
        let qp = window_qp!(self, start, k, (m, n, p, q), use_prev);
        let info = match ext {
            Some(e) => e.solve(self.solver.dims(), &qp),
            // sizes are ours and k <= capacity, so this cannot fail
            None => match self.solver.solve(&qp) {
                Ok(info) => info,
                Err(_) => Info::empty(SolveStatus::InvalidInput),
            },
        };
        self.last_start = start;
        self.last_frames = k;
        self.last_had_prev = use_prev;
        #[cfg(feature = "defmt")]
        defmt::debug!(
            "wmido window {=usize}: {} frames, {}, {=usize} iterations, kkt error {=f64}",
            window,
            k,
            info.status,
            info.iterations,
            info.kkt_error
        );
        #[cfg(not(feature = "defmt"))]
        let _ = window;
        self.stats.max_iterations = self.stats.max_iterations.max(info.iterations);
        info
    }

    /// Emits window slot `i` with the solver's (or `ext`'s) frame `t` as
    /// its solution.
    fn emit(
        &mut self,
        i: usize,
        t: usize,
        info: &Info,
        window: usize,
        sink: &mut impl FnMut(&FrameResult<'_>),
        ext: Option<&(dyn WindowSolver + '_)>,
    ) {
        let d = self.model.dims;
        let (m, n, nr, na) = (d.equations, d.n(), d.reactions, d.bundles);
        let (sl, cap, head) = (slot_len(&d), self.capacity, self.head);
        let solved = info.status == SolveStatus::Solved;
        let tc = self.method.activation_dynamics.unwrap_or_default();
        let slot = ring_slot(self.ring, sl, cap, head, i);
        let time = slot[0];
        let fa = &slot[1 + m * n + m..1 + m * n + m + na];
        let fp = &slot[1 + m * n + m + na..1 + m * n + m + 2 * na];
        let g = glenoid_of(&slot[1 + m * n + m + 2 * na..]);
        let x = match ext {
            Some(e) => e.x(t),
            None => self.solver.x(t),
        };
        let (lam, a) = x.split_at(nr);
        let dt = self.prev_time.map(|pt| time - pt);
        for b in 0..na {
            let adot = match dt {
                Some(dt) if self.prev_valid => (a[b] - self.prev_a[b]) / dt,
                _ => 0.0,
            };
            self.excitations[b] = tc.excitation(a[b], adot);
            self.forces[b] = fa[b] * a[b] + fp[b];
        }
        let cost = self
            .criterion
            .frame_cost(&self.model, fa, self.dt_weight[i], a);
        let ghf = self
            .model
            .gh
            .map(|gm| GhForce::new([lam[gm.index[0]], lam[gm.index[1]], lam[gm.index[2]]], &g));
        let result = FrameResult {
            index: self.stats.frames,
            time,
            window,
            status: info.status,
            iterations: info.iterations,
            activations: a,
            excitations: self.excitations,
            muscle_forces: self.forces,
            reactions: lam,
            gh: ghf,
            cost,
        };
        sink(&result);
        self.stats.frames += 1;
        if solved {
            self.stats.cost += cost;
        } else {
            self.stats.failed_frames += 1;
        }
        self.prev_a.copy_from_slice(a);
        self.prev_time = Some(time);
        // a failed window's activations do not seed the next one
        self.prev_valid = solved;
    }
}

/// Slot `i` (counted from `head`) of a ring of `cap + 1` slots of `len` values.
fn ring_slot(ring: &[f64], len: usize, cap: usize, head: usize, i: usize) -> &[f64] {
    let at = (head + i) % (cap + 1);
    &ring[at * len..(at + 1) * len]
}

fn glenoid_of(s: &[f64]) -> Glenoid {
    let v = |i: usize| [s[i], s[i + 1], s[i + 2]];
    Glenoid {
        normal: v(0),
        directions: [v(3), v(6), v(9), v(12)],
    }
}
