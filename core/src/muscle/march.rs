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
//! fixed by `k` (a queue of `k + 1` frames: one frame of look-ahead gives the
//! trapezoid weight of J2 at a window's end), whatever the recording's
//! length. EID is the same code with a workspace sized for `n` frames.

use super::criterion::Criterion;
use super::glenoid::GhForce;
use super::method::Method;
use super::model::{Frame, Model, MuscleDims};
use super::queue::FrameQueue;
use super::window::{window_dims, Recipe, WindowBuffers};
use crate::qp::layout::{storage, Lens, Rest, Sizes};
use crate::qp::{Dims, Error, Info, Settings, SolveStatus, Solver, WindowQp, WindowStore};

/// A solver of the marcher's window QPs: the core's [`Solver`], or another
/// (for example a reference solver on the host).
pub trait WindowSolver {
    /// Solves `qp` (of dimensions `dims`); its status, iterations and
    /// objective in the returned [`Info`].
    fn solve(&mut self, dims: &Dims, qp: &WindowQp<'_>) -> Info;
    /// Frame `t` of the last solve's `x` (`dims.n()` values: `[λ; a]`).
    fn x(&self, t: usize) -> &[f64];
    /// The next window starts `frames` frames after the last one's first
    /// (a hint for a solver that keeps something per frame; by default
    /// nothing).
    fn slide(&mut self, frames: usize) {
        let _ = frames;
    }
    /// The solver's window store, if it has one (the core's
    /// [`Solver::with_window_store`]; by default none).
    fn store(&mut self) -> Option<&mut dyn WindowStore> {
        None
    }
}

/// The core solver, made for the marcher's window dimensions (so `dims` is
/// its own and a structural error cannot happen; it would be reported as
/// `InvalidInput`).
impl WindowSolver for Solver<'_> {
    fn solve(&mut self, _dims: &Dims, qp: &WindowQp<'_>) -> Info {
        match Solver::solve(self, qp) {
            Ok(info) => info,
            Err(_) => Info::empty(SolveStatus::InvalidInput),
        }
    }
    fn x(&self, t: usize) -> &[f64] {
        Solver::x(self, t)
    }
    fn slide(&mut self, frames: usize) {
        Solver::slide(self, frames);
    }
    fn store(&mut self) -> Option<&mut dyn WindowStore> {
        Solver::store(self)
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
    /// Largest iteration count of a window ([`crate::Info::iterations`]).
    pub max_iterations: usize,
    /// Windows the active-set method solved ([`crate::Settings::active_set`]);
    /// the interior-point method solved the others.
    pub active_set_windows: usize,
    /// Frames whose window did not end `Solved`.
    pub failed_frames: usize,
    /// Sum of the saved frames' criterion values.
    pub cost: f64,
}

storage! {
    /// What the marcher carries from one saved frame to the next, and the
    /// outputs of the frame being emitted (`na` each).
    struct Carried<'w> |s| {
        /// Activations of the last saved frame.
        prev_a: reals(s.nc),
        excitations: reals(s.nc),
        forces: reals(s.nc),
        /// With a window store: one frame's record, to move it in the store.
        record: reals(s.qp_record),
    }
}

/// Storage of a marcher besides its solver's, for window dimensions `wd`
/// (with a window store: [`Dims::with_window_store`]).
const fn own_lens(wd: &Dims) -> Lens {
    let s = Sizes::of(wd);
    Lens::reals(FrameQueue::storage_len(&s))
        .add(WindowBuffers::lens(&s))
        .add(Carried::lens(&s))
}

/// The core solver's dimensions for a marcher's windows `wd` under
/// `method`: without activation dynamics every window is solved frame by
/// frame ([`Marcher::push`]), so its solver needs room for one frame only.
const fn solver_dims(wd: Dims, method: &Method) -> Result<Dims, Error> {
    if method.activation_dynamics.is_some() {
        Ok(wd)
    } else {
        wd.with_max_frames(1)
    }
}

/// A marcher's window dimensions `wd`, flagged for a window store when
/// `store` ([`Dims::with_window_store`]: its own buffers and its solver's
/// then size for the store).
const fn stored_if(wd: Dims, store: bool) -> Dims {
    if store {
        wd.with_window_store()
    } else {
        wd
    }
}

/// Storage of a core solver for a marcher's windows (its factors in a
/// store when `store`), of the rest of the marcher, and of the store;
/// nothing for invalid sizes.
const fn marcher_lens(
    d: &MuscleDims,
    gh: bool,
    method: &Method,
    capacity: usize,
    store: bool,
) -> (Lens, Lens, usize) {
    match window_dims(d, gh, method.activation_dynamics.is_some(), capacity) {
        Ok(wd) => match solver_dims(stored_if(wd, store), method) {
            Ok(sd) => {
                let solver = Lens::reals(sd.workspace_len()).add(Lens::indices(sd.index_len()));
                // the records of the queue's slots after the factors
                let records = if store {
                    (capacity + 1) * wd.qp_record_len()
                } else {
                    0
                };
                let own = own_lens(&stored_if(wd, store));
                (solver, own, sd.factor_store_len() + records)
            }
            Err(_) => (Lens::ZERO, Lens::ZERO, 0),
        },
        Err(_) => (Lens::ZERO, Lens::ZERO, 0),
    }
}

/// The sizes of a marcher whose core solver keeps its Riccati factors, and
/// its window QPs' per-frame data, in a caller's [`WindowStore`]
/// ([`Marcher::with_window_store`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StoredSizes {
    /// `f64` of the workspace.
    pub workspace: usize,
    /// `u32` of the index workspace.
    pub indices: usize,
    /// `f64` the store must hold.
    pub store: usize,
}

/// [`Error::WorkspaceTooSmall`] unless `workspace` holds `needed` values.
fn fits(workspace: &[f64], needed: usize) -> Result<(), Error> {
    if workspace.len() < needed {
        return Err(Error::WorkspaceTooSmall {
            needed,
            given: workspace.len(),
        });
    }
    Ok(())
}

/// The checks of a marcher's arguments; its window dimensions.
fn check(
    model: &Model<'_>,
    criterion: &Criterion,
    method: &Method,
    capacity: usize,
) -> Result<Dims, Error> {
    model.check()?;
    if !criterion.is_valid() {
        return Err(Error::InvalidModel {
            field: "criterion weights",
        });
    }
    method.check(capacity)?;
    window_dims(
        &model.dims,
        model.gh.is_some(),
        method.activation_dynamics.is_some(),
        capacity,
    )
}

/// A streaming WMIDO solver over one recording, in a caller-provided
/// workspace (see [`Marcher::workspace_len`]), solving its windows with `S`:
/// the core's [`Solver`] (the default, [`Marcher::new`]) or another
/// [`WindowSolver`] ([`Marcher::with_solver`]).
///
/// ```
/// use wmido_core::*;
/// // one joint, no reactions, two muscles with moment arms × F0 of 10 and
/// // 20 N·m per unit activation; the joint needs 6 N·m at every frame
/// let dims = MuscleDims { reactions: 0, bundles: 2, equations: 1, nonnegative: 0 };
/// let model = Model {
///     dims, volume: &[1e-4, 2e-4], pcsa: &[1e-3, 2e-3], weight: &[1.0, 1.0],
///     nonnegative: &[], gh: None,
/// };
/// let method = Method::wmido(2, 1, Some(ActivationDynamics::default()));
/// let mut ws = vec![0.0; Marcher::workspace_len(&dims, false, &method, 2)];
/// let mut idx = vec![0; Marcher::index_len(&dims, false, &method, 2)];
/// let mut m = Marcher::new(model, Criterion::SumSquares, method, Settings::default(), 2, &mut ws, &mut idx).unwrap();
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
pub struct Marcher<'m, 'w, S: WindowSolver = Solver<'w>> {
    model: Model<'m>,
    criterion: Criterion,
    method: Method,
    /// Per-bundle activation bounds, see [`Marcher::with_activation_bounds`].
    bounds: Option<(&'m [f64], &'m [f64])>,
    /// Bundle columns without rate rows, see [`Marcher::without_rate_rows`].
    rate_free: core::ops::Range<usize>,
    /// Window dimensions; `max_frames` is the capacity.
    dims: Dims,
    solver: S,
    queue: FrameQueue<'w>,
    window: WindowBuffers<'w>,
    carried: Carried<'w>,
    /// Time stamp of the last frame pushed.
    last_time: f64,
    /// Time stamp of the last saved frame, and whether its window was solved.
    prev_time: Option<f64>,
    prev_valid: bool,
    /// The last window solved: first frame in the buffers and its slot in
    /// the queue, frames, whether it used `x_prev`, and the solver's
    /// summary.
    last_start: usize,
    last_slot: usize,
    last_frames: usize,
    last_had_prev: bool,
    last_info: Info,
    obj_scale: Option<f64>,
    stats: MarchStats,
    /// With a window store: where its window-QP records start (slot `s`'s
    /// at `base + s·`[`Dims::qp_record_len`]).
    store_base: Option<usize>,
    /// The store failed to keep a record: no window is solved from it
    /// again (each ends `InvalidInput`, NaN), and pushes are refused.
    store_failed: bool,
}

impl<'m, 'w> Marcher<'m, 'w> {
    /// `f64` a marcher with the core solver for `method`'s windows of up
    /// to `capacity` frames needs (0 for invalid sizes): a method without
    /// activation dynamics has no rate rows and solves its windows frame by
    /// frame, so it needs less (the default model's SO 24,592 f64, 0.65 of
    /// what MSO needs; `benches/examples/workspace_sizes.rs`).
    pub const fn workspace_len(
        dims: &MuscleDims,
        gh: bool,
        method: &Method,
        capacity: usize,
    ) -> usize {
        let (solver, own, _) = marcher_lens(dims, gh, method, capacity, false);
        solver.reals + own.reals
    }

    /// `u32` the same marcher needs (the core solver's [`Dims::index_len`]),
    /// as [`Marcher::workspace_len`] for `method`.
    pub const fn index_len(dims: &MuscleDims, gh: bool, method: &Method, capacity: usize) -> usize {
        let (solver, own, _) = marcher_lens(dims, gh, method, capacity, false);
        solver.indices + own.indices
    }

    /// The sizes of [`Marcher::with_window_store`]'s workspace, index
    /// workspace and store (0 each for invalid sizes). For the default
    /// model's EID over 701 frames with activation dynamics, the workspace
    /// goes from 16.6e6 to 6.3e6 `f64` and the store takes 9.7e6
    /// (`benches/examples/workspace_sizes.rs`).
    pub const fn stored_sizes(
        dims: &MuscleDims,
        gh: bool,
        method: &Method,
        capacity: usize,
    ) -> StoredSizes {
        let (solver, own, store) = marcher_lens(dims, gh, method, capacity, true);
        StoredSizes {
            workspace: solver.reals + own.reals,
            indices: solver.indices + own.indices,
            store,
        }
    }

    /// Makes a marcher that solves its windows with the core [`Solver`].
    /// `capacity` is the largest window it will solve (`method.window` for
    /// WMIDO, the recording's length for EID).
    ///
    /// # Errors
    /// Invalid model, criterion, method or settings, or a workspace shorter
    /// than [`Marcher::workspace_len`] or [`Marcher::index_len`].
    pub fn new(
        model: Model<'m>,
        criterion: Criterion,
        method: Method,
        settings: Settings,
        capacity: usize,
        workspace: &'w mut [f64],
        indices: &'w mut [u32],
    ) -> Result<Self, Error> {
        Self::with_core(
            model, criterion, method, settings, capacity, workspace, indices, None,
        )
    }

    /// [`Marcher::new`] with the core solver's Riccati factors of all but
    /// two frames in `store`, and the window QPs' per-frame data after them
    /// (the frame queue and the window buffers then hold one frame of it),
    /// for EID over a long recording, whose window would not fit in memory
    /// ([`crate::Dims::with_window_store`]): the sizes are
    /// [`Marcher::stored_sizes`]. The interior-point method with
    /// the Riccati sweep solves every window: the same bits as
    /// [`Marcher::new`] with `active_set: false` and
    /// [`crate::Factorization::Riccati`].
    ///
    /// # Errors
    /// As [`Marcher::new`], against [`Marcher::stored_sizes`].
    #[allow(clippy::too_many_arguments)]
    pub fn with_window_store(
        model: Model<'m>,
        criterion: Criterion,
        method: Method,
        settings: Settings,
        capacity: usize,
        workspace: &'w mut [f64],
        indices: &'w mut [u32],
        store: &'w mut dyn WindowStore,
    ) -> Result<Self, Error> {
        Self::with_core(
            model,
            criterion,
            method,
            settings,
            capacity,
            workspace,
            indices,
            Some(store),
        )
    }

    /// [`Marcher::new`], with a window store when `store` is given.
    #[allow(clippy::too_many_arguments)]
    fn with_core(
        model: Model<'m>,
        criterion: Criterion,
        method: Method,
        settings: Settings,
        capacity: usize,
        workspace: &'w mut [f64],
        indices: &'w mut [u32],
        store: Option<&'w mut dyn WindowStore>,
    ) -> Result<Self, Error> {
        let wd = stored_if(
            check(&model, &criterion, &method, capacity)?,
            store.is_some(),
        );
        let sd = solver_dims(wd, &method)?;
        let needed = sd.workspace_len() + own_lens(&wd).reals;
        fits(workspace, needed)?;
        let (solver_ws, own) = workspace[..needed].split_at_mut(sd.workspace_len());
        let (solver, base) = match store {
            Some(store) => (
                Solver::with_window_store(sd, settings, solver_ws, indices, store)?,
                Some(sd.factor_store_len()),
            ),
            None => (Solver::new(sd, settings, solver_ws, indices)?, None),
        };
        Ok(Self::assemble(
            model, criterion, method, wd, solver, own, base,
        ))
    }
}

impl<'m, 'w, S: WindowSolver> Marcher<'m, 'w, S> {
    /// `f64` a marcher with its own `S` needs (everything but a core solver).
    pub const fn own_workspace_len(
        dims: &MuscleDims,
        gh: bool,
        method: &Method,
        capacity: usize,
    ) -> usize {
        marcher_lens(dims, gh, method, capacity, false).1.reals
    }

    /// Makes a marcher that solves its windows with `solver`; the marcher
    /// does everything else (windows, rate rows, saved frames) as with the
    /// core solver.
    ///
    /// # Errors
    /// Invalid model, criterion or method, or a workspace shorter than
    /// [`Marcher::own_workspace_len`].
    pub fn with_solver(
        model: Model<'m>,
        criterion: Criterion,
        method: Method,
        capacity: usize,
        solver: S,
        workspace: &'w mut [f64],
    ) -> Result<Self, Error> {
        let wd = check(&model, &criterion, &method, capacity)?;
        let needed = own_lens(&wd).reals;
        fits(workspace, needed)?;
        Ok(Self::assemble(
            model,
            criterion,
            method,
            wd,
            solver,
            &mut workspace[..needed],
            None,
        ))
    }

    /// The marcher's state, carved from `own` (zeroed here); its window
    /// QPs' records at `store_base` on in the solver's store, if given
    /// (`dims` then [`Dims::with_window_store`]).
    fn assemble(
        model: Model<'m>,
        criterion: Criterion,
        method: Method,
        dims: Dims,
        solver: S,
        own: &'w mut [f64],
        store_base: Option<usize>,
    ) -> Self {
        own.fill(0.0);
        debug_assert_eq!(store_base.is_some(), dims.window_store());
        let s = Sizes::of(&dims);
        let mut rest = Rest {
            reals: own,
            indices: &mut [],
        };
        let queue = FrameQueue::carve(&mut rest.reals, &s);
        let window = WindowBuffers::carve(&mut rest, &s);
        let carried = Carried::carve(&mut rest, &s);
        debug_assert!(rest.reals.is_empty());
        Marcher {
            model,
            criterion,
            method,
            bounds: None,
            rate_free: 0..0,
            dims,
            solver,
            queue,
            window,
            carried,
            last_time: f64::NEG_INFINITY,
            prev_time: None,
            prev_valid: false,
            last_start: 0,
            last_slot: 0,
            last_frames: 0,
            last_had_prev: false,
            last_info: Info::empty(SolveStatus::InvalidInput),
            obj_scale: None,
            stats: MarchStats::default(),
            store_base,
            store_failed: false,
        }
    }

    /// Bounds the activations of bundle `b` to `[lower[b], upper[b]]`
    /// (dimensionless; the default is `[0, 1]` for every bundle): OpenSim's
    /// `min_control`/`max_control`, or unbounded actuators (`±inf`). Set
    /// before the first frame is pushed.
    ///
    /// # Errors
    /// [`Error::DataLength`] unless both have `na` entries,
    /// [`Error::InvalidModel`] (`"bounds"`) for a NaN or `lower > upper`.
    pub fn with_activation_bounds(
        mut self,
        lower: &'m [f64],
        upper: &'m [f64],
    ) -> Result<Self, Error> {
        let na = self.model.dims.bundles;
        if lower.len() != na || upper.len() != na {
            return Err(Error::DataLength { field: "bounds" });
        }
        if lower
            .iter()
            .zip(upper)
            .any(|(l, u)| l.is_nan() || u.is_nan() || l > u)
        {
            return Err(Error::InvalidModel { field: "bounds" });
        }
        self.bounds = Some((lower, upper));
        Ok(self)
    }

    /// Leaves the bundle columns `columns` out of the activation dynamics'
    /// rate rows (actuators' controls, which may be negative and have no
    /// activation dynamics); every column has them by default. Set before
    /// the first frame is pushed.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] (`"rate_free"`) for a range past `na`.
    pub fn without_rate_rows(mut self, columns: core::ops::Range<usize>) -> Result<Self, Error> {
        if columns.end > self.model.dims.bundles || columns.start > columns.end {
            return Err(Error::InvalidModel { field: "rate_free" });
        }
        self.rate_free = columns;
        Ok(self)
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
        self.dims.max_frames()
    }

    /// The solver's summary of the last window solved.
    pub fn last_info(&self) -> Info {
        self.last_info
    }

    /// The solution of frame `t` of the last window solved (`[λ; a]`).
    pub fn last_x(&self, t: usize) -> &[f64] {
        self.solver.x(t)
    }

    /// The window QP of the last window solved, as the solver saw it: for
    /// checking the core against a reference solver on the same problem
    /// (with a window store its data are in the store:
    /// [`WindowQp::stored`]).
    /// Read it before the next [`Marcher::push`], which may move the
    /// waiting frames' equations of motion it points to.
    pub fn last_window(&self) -> (Dims, WindowQp<'_>) {
        let qp = self.window.qp(
            self.last_start,
            self.last_frames,
            self.last_had_prev,
            self.queue.equations(self.last_slot, self.last_frames),
            self.stored_at(self.last_slot),
        );
        (self.dims, qp)
    }

    /// Adds the next frame of the recording; solves a window (and calls
    /// `sink` for each frame it saves) once `k + 1` frames are waiting.
    ///
    /// # Errors
    /// Wrong slice lengths, or a time stamp not after the previous one. The
    /// frame is not added; the marcher stays usable. With a window store,
    /// [`Error::StoreFailed`] when the store fails to keep the frame: from
    /// then on every push is refused and every window still waiting ends
    /// `InvalidInput` (NaN outputs; the store says why).
    pub fn push(
        &mut self,
        frame: &Frame<'_>,
        sink: &mut impl FnMut(&FrameResult<'_>),
    ) -> Result<(), Error> {
        frame.check(&self.model.dims)?;
        if !(frame.time.is_finite() && frame.time > self.last_time) {
            return Err(Error::TimeNotIncreasing {
                frame: self.stats.pushed,
            });
        }
        if self.store_failed {
            return Err(Error::StoreFailed);
        }
        if let Some(moved) = self.queue.moves_on_push() {
            self.move_records(moved)?;
        }
        let slot = self.queue.push(frame);
        if let Some(at) = self.stored_at(slot) {
            let kept = self.solver.store().is_some_and(|store| {
                store.write(at, frame.eom_mat).is_ok()
                    && store.write(at + frame.eom_mat.len(), frame.eom_rhs).is_ok()
            });
            if !kept {
                self.store_failed = true;
                return Err(Error::StoreFailed);
            }
        }
        self.last_time = frame.time;
        self.stats.pushed += 1;
        if self.queue.len() > self.method.window {
            self.solve_full_window(sink);
        }
        Ok(())
    }

    /// Solves what remains (the last window keeps all its frames). The
    /// marcher can then start a new recording.
    pub fn finish(&mut self, sink: &mut impl FnMut(&FrameResult<'_>)) {
        while self.queue.len() > self.method.window {
            self.solve_full_window(sink);
        }
        let rest = self.queue.len();
        if rest > 0 {
            self.solve_window(rest, rest, None, sink);
        }
        self.prev_time = None;
        self.prev_valid = false;
        self.last_time = f64::NEG_INFINITY;
        self.obj_scale = None;
    }

    /// Solves the method's window `k` of the first waiting frames, with the
    /// frame after it as look-ahead, and saves its first `l`.
    fn solve_full_window(&mut self, sink: &mut impl FnMut(&FrameResult<'_>)) {
        let (k, l) = (self.method.window, self.method.step);
        let next = self.queue.time(k);
        self.solve_window(k, l, Some(next), sink);
    }

    /// Builds and solves the window of the first `frames` waiting frames, saves
    /// the first `save` of them.
    fn solve_window(
        &mut self,
        frames: usize,
        save: usize,
        next_time: Option<f64>,
        sink: &mut impl FnMut(&FrameResult<'_>),
    ) {
        let ad = self.method.activation_dynamics;
        let use_prev = ad.is_some() && self.prev_valid && self.prev_time.is_some();
        let recipe = Recipe {
            model: &self.model,
            criterion: self.criterion,
            ad,
            use_prev,
            bounds: self.bounds,
            rate_free: self.rate_free.clone(),
        };
        // without rate rows only the saved frames are solved (below), so
        // only they are built
        let built = if ad.is_some() { frames } else { save };
        for i in 0..built {
            let prev = if i == 0 {
                self.prev_time
            } else {
                Some(self.queue.time(i - 1))
            };
            let next = if i + 1 < frames {
                Some(self.queue.time(i + 1))
            } else {
                next_time
            };
            let f = self.queue.get(i);
            let staged = self.store_base.is_some();
            self.window
                .build_frame(i, &f, (prev, next), &recipe, &mut self.obj_scale, staged);
            if let Some(at) = self.stored_at(self.queue.slot_of(i)) {
                if !Self::write_staged(&mut self.solver, &self.window, &self.dims, at) {
                    self.store_failed = true;
                }
            }
        }
        if use_prev {
            self.window.x_prev.copy_from_slice(self.carried.prev_a);
        }
        let window = self.stats.windows;
        self.stats.windows += 1;
        if ad.is_none() {
            // Without rate rows the window separates by frame: each saved
            // frame alone is the same optimum, reached in that frame's own
            // iteration count, and the frames after `save` are not needed.
            for i in 0..save {
                let info = self.solve_range(i, 1, false, window);
                self.emit(i, 0, &info, window, sink);
            }
        } else {
            let info = self.solve_range(0, frames, use_prev, window);
            for i in 0..save {
                self.emit(i, i, &info, window, sink);
            }
            self.solver.slide(save);
        }
        self.queue.pop(save);
    }

    /// With a window store: the address of queue slot `slot`'s record.
    fn stored_at(&self, slot: usize) -> Option<usize> {
        let rec = self.dims.qp_record_len();
        self.store_base.map(|base| base + slot * rec)
    }

    /// With a window store: moves the records of the queue's slots `from`
    /// to the front, as [`FrameQueue::push`] moves the frames.
    fn move_records(&mut self, from: core::ops::Range<usize>) -> Result<(), Error> {
        for (to, slot) in from.enumerate() {
            if let (Some(src), Some(dst)) = (self.stored_at(slot), self.stored_at(to)) {
                let rec = &mut *self.carried.record;
                let moved = self.solver.store().is_some_and(|store| {
                    store.read(src, rec).is_ok() && store.write(dst, rec).is_ok()
                });
                if !moved {
                    self.store_failed = true;
                    return Err(Error::StoreFailed);
                }
            }
        }
        Ok(())
    }

    /// With a window store: writes the staged frame (all of its record
    /// after `A` and `b`) to the record at `at`; false when the store
    /// fails.
    fn write_staged(solver: &mut S, window: &WindowBuffers<'_>, dims: &Dims, at: usize) -> bool {
        let past_eom = at + dims.m() * dims.n() + dims.m();
        solver
            .store()
            .is_some_and(|store| window.staged().write_parts(2, store, past_eom).is_ok())
    }

    /// Solves frames `start..start + k` of the window buffers (waiting
    /// frames `start..start + k` of the queue).
    fn solve_range(&mut self, start: usize, k: usize, use_prev: bool, window: usize) -> Info {
        let slot = self.queue.slot_of(start);
        // a record the store did not keep is not read: a NaN `x_prev`
        // makes the window `InvalidInput`, its outputs NaN
        let use_prev = if self.store_failed {
            self.window.x_prev.fill(f64::NAN);
            true
        } else {
            use_prev
        };
        let qp = self.window.qp(
            start,
            k,
            use_prev,
            self.queue.equations(slot, k),
            self.stored_at(slot),
        );
        let info = self.solver.solve(&self.dims, &qp);
        self.last_start = start;
        self.last_slot = slot;
        self.last_frames = k;
        self.last_had_prev = use_prev;
        self.last_info = info;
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
        self.stats.active_set_windows += usize::from(info.active_set);
        info
    }

    /// Emits waiting frame `i` with the solver's frame `t` as its solution.
    fn emit(
        &mut self,
        i: usize,
        t: usize,
        info: &Info,
        window: usize,
        sink: &mut impl FnMut(&FrameResult<'_>),
    ) {
        let d = self.model.dims;
        let (nr, na) = (d.reactions, d.bundles);
        let solved = info.status == SolveStatus::Solved;
        let tc = self.method.activation_dynamics.unwrap_or_default();
        let f = self.queue.get(i);
        let x = self.solver.x(t);
        let (lam, a) = x.split_at(nr);
        let c = &mut self.carried;
        let dt = self.prev_time.map(|pt| f.time - pt);
        for b in 0..na {
            let adot = match dt {
                Some(dt) if self.prev_valid => (a[b] - c.prev_a[b]) / dt,
                _ => 0.0,
            };
            c.excitations[b] = tc.excitation(a[b], adot);
            c.forces[b] = f.active_force[b] * a[b] + f.passive_force[b];
        }
        let dt_weight = self.window.dt_weight.at(i)[0];
        let cost = self
            .criterion
            .frame_cost(&self.model, f.active_force, dt_weight, a);
        let ghf = self.model.gh.map(|gm| {
            let f_gh = [lam[gm.index[0]], lam[gm.index[1]], lam[gm.index[2]]];
            GhForce::new(f_gh, &f.glenoid)
        });
        let result = FrameResult {
            index: self.stats.frames,
            time: f.time,
            window,
            status: info.status,
            iterations: info.iterations,
            activations: a,
            excitations: c.excitations,
            muscle_forces: c.forces,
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
        c.prev_a.copy_from_slice(a);
        self.prev_time = Some(f.time);
        // a failed window's activations do not seed the next one
        self.prev_valid = solved;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscle::{Frame, Glenoid, MuscleDims};

    /// `min a1² + a2²` s.t. `10 a1 + 20 a2 = 6` is `a = (0.12, 0.24)`;
    /// with `a1 >= 0.2` it is `(0.2, 0.2)`, with `a2 <= 0.1` `(0.4, 0.1)`,
    /// and `a1` may go negative when its bounds allow (`-6 = 10 a1 + 20
    /// a2`: `(-0.12, -0.24)` only with negative bounds).
    #[test]
    fn activation_bounds_hold() {
        let dims = MuscleDims {
            reactions: 0,
            bundles: 2,
            equations: 1,
            nonnegative: 0,
        };
        let model = Model {
            dims,
            volume: &[1e-4, 2e-4],
            pcsa: &[1e-3, 2e-3],
            weight: &[1.0, 1.0],
            nonnegative: &[],
            gh: None,
        };
        let glenoid = Glenoid {
            normal: [1.0, 0.0, 0.0],
            directions: [[0.0; 3]; 4],
        };
        let inf = f64::INFINITY;
        for (lower, upper, rhs, want) in [
            ([0.2, 0.0], [1.0, 1.0], 6.0, [0.2, 0.2]),
            ([0.0, 0.0], [1.0, 0.1], 6.0, [0.4, 0.1]),
            ([-inf, -inf], [inf, inf], -6.0, [-0.12, -0.24]),
        ] {
            let mut ws = vec![0.0; Marcher::workspace_len(&dims, false, &Method::so(), 1)];
            let mut idx = vec![0; Marcher::index_len(&dims, false, &Method::so(), 1)];
            let mut m = Marcher::new(
                model,
                Criterion::SumSquares,
                Method::so(),
                Settings::default(),
                1,
                &mut ws,
                &mut idx,
            )
            .unwrap()
            .with_activation_bounds(&lower, &upper)
            .unwrap();
            let mut got = [f64::NAN; 2];
            let mut sink = |r: &FrameResult<'_>| got.copy_from_slice(r.activations);
            let frame = Frame {
                time: 0.0,
                eom_mat: &[10.0, 20.0],
                eom_rhs: &[rhs],
                active_force: &[100.0, 200.0],
                passive_force: &[0.0, 0.0],
                glenoid,
            };
            m.push(&frame, &mut sink).unwrap();
            m.finish(&mut sink);
            for k in 0..2 {
                assert!((got[k] - want[k]).abs() < 1e-7, "{got:?} vs {want:?}");
            }
        }
        let mut ws = vec![0.0; Marcher::workspace_len(&dims, false, &Method::so(), 1)];
        let mut idx = vec![0; Marcher::index_len(&dims, false, &Method::so(), 1)];
        let m = Marcher::new(
            model,
            Criterion::SumSquares,
            Method::so(),
            Settings::default(),
            1,
            &mut ws,
            &mut idx,
        )
        .unwrap();
        assert!(m.with_activation_bounds(&[0.5, 0.0], &[0.4, 1.0]).is_err());
    }
}
