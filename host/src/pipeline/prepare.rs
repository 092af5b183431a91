//! Preprocessing: a model file and a motion become the per-frame equations
//! the core solves (README.md, "The method in a few lines"): coordinates by name → smoothing and
//! derivatives → kinematics → paths → Hill factors → Newton–Euler rows.
//!
//! [`FrameStream`] does it frame by frame for a recording of any length
//! (what `wmido solve` uses); [`prepare`] collects its frames in memory.

use std::fmt;

use wmido_core::{
    Criterion, Frame, GhModel, Glenoid, Marcher, Method, Model, MuscleDims, Settings, WindowSolver,
};

use crate::biomech::assembly::{AssembledFrame, Assembler, AssemblyError, ForceModel, Tendon};
use crate::biomech::hill::Curves;
use crate::biomech::kinematics::KinematicsError;
use crate::formats::model::{CriterionKind, ModelFile};
use crate::formats::motion::{Motion, MotionError, MotionRows};
use crate::formats::spool::{Direction, Spool, Storage};
use crate::formats::store_file::StoreFile;
use crate::pipeline::smoothing::{
    smooth_and_differentiate_with, smoothing_pad, Coeffs, Derivatives, SmoothedStream,
    SmoothingError, UniformSampling,
};
use crate::reference::clarabel::ClarabelWindows;

/// How to preprocess.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrepareOptions {
    /// Low-pass cut-off of the coordinates before differentiation, Hz
    /// (`None`: differentiate the raw coordinates). Default 6 Hz, as in
    /// OpenSim's arm26 setup.
    pub cutoff_hz: Option<f64>,
    /// Hill curves. Default De Groote 2016.
    pub curves: Curves,
    /// Reserve actuators of this strength (N·m at full activation), one
    /// per rotational degree of freedom of each joint (see
    /// [`Assembler::with_reserves`]). Default none.
    pub reserves: Option<f64>,
    /// How bundle forces follow from activations (default Hill with the
    /// passive force; OpenSim's ideal or physiological SO models).
    pub force_model: ForceModel,
    /// How speeds and accelerations are taken (default finite differences;
    /// OpenSim's quintic splines).
    pub derivatives: Derivatives,
    /// The tendon of bundles whose model says it is compliant (default
    /// rigid).
    pub tendon: Tendon,
    /// Speeds as the mobilizers have them ([`Skeleton::speeds_of_rates`]:
    /// the angular velocity for ball and free joints' rotations and the
    /// scapulothoracic joint's first three coordinates, `u = N(q)⁻¹ q̇`),
    /// instead of the coordinates' rates taken as the speeds (the default,
    /// what OpenSim's tools do with a coordinates file). With a
    /// scapulothoracic joint and a point constraint on the scapula only
    /// the mobilizers' speeds meet the constraint's velocity equation.
    ///
    /// [`Skeleton::speeds_of_rates`]: crate::biomech::kinematics::Skeleton::speeds_of_rates
    pub mobility_speeds: bool,
}

impl Default for PrepareOptions {
    fn default() -> Self {
        PrepareOptions {
            cutoff_hz: Some(6.0),
            curves: Curves::DeGroote2016,
            reserves: None,
            force_model: ForceModel::Hill,
            derivatives: Derivatives::Differences,
            tendon: Tendon::Rigid,
            mobility_speeds: false,
        }
    }
}

/// Why a recording could not be prepared.
#[derive(Debug)]
pub enum PrepareError {
    /// The model's joint tree.
    Kinematics(KinematicsError),
    /// Coordinates of the model that are not columns of the motion.
    MissingCoordinate {
        /// The first one's name.
        name: String,
        /// All of them, in the model's order.
        missing: Vec<String>,
        /// The motion's columns that no coordinate uses (speed columns
        /// apart), in file order.
        unused: Vec<String>,
        /// The motion's file (`""`: a motion in memory).
        file: String,
        /// The line of its column labels (0: unknown).
        line: usize,
    },
    /// Smoothing or differentiation of a coordinate.
    Smoothing {
        /// The coordinate.
        name: String,
        /// Why.
        error: SmoothingError,
    },
    /// The motion file (its own error names the line and field).
    Motion(MotionError),
    /// A temporary spool could not be written or read back.
    Spool(String),
    /// Assembling a frame.
    Assembly {
        /// The frame's index.
        frame: usize,
        /// Its time, s.
        time: f64,
        /// Why.
        error: AssemblyError,
    },
}

impl fmt::Display for PrepareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PrepareError::Kinematics(e) => write!(f, "model: {e}"),
            PrepareError::MissingCoordinate {
                missing,
                unused,
                file,
                line,
                ..
            } => {
                let list = |v: &[String]| {
                    v.iter()
                        .map(|s| format!("`{s}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                if !file.is_empty() {
                    write!(f, "{file}:{line}: column labels: ")?;
                }
                write!(
                    f,
                    "motion: no column for coordinate{} {} (by name or as /jointset/<joint>/<coordinate>/value)",
                    if missing.len() == 1 { "" } else { "s" },
                    list(missing)
                )?;
                if unused.is_empty() {
                    write!(f, "; no column unused")
                } else {
                    write!(
                        f,
                        "; unused column{}: {}",
                        if unused.len() == 1 { "" } else { "s" },
                        list(unused)
                    )
                }
            }
            PrepareError::Smoothing { name, error } => {
                write!(f, "motion: coordinate `{name}`: {error:?}")
            }
            PrepareError::Motion(e) => write!(f, "{e}"),
            PrepareError::Spool(e) => write!(f, "temporary file: {e}"),
            PrepareError::Assembly { frame, time, error } => {
                write!(f, "frame {frame} (t = {time} s): {error}")
            }
        }
    }
}

impl std::error::Error for PrepareError {}

/// A marcher's workspace: the core's `f64` and `u32` slices, owned.
#[derive(Default)]
pub struct Workspace {
    /// `Marcher::workspace_len` values.
    pub reals: Vec<f64>,
    /// `Marcher::index_len` values.
    pub indices: Vec<u32>,
}

/// What a run's core marcher works in: its workspace, and with EID's window
/// store on disk the store's file ([`Problem::march_storage`]).
#[derive(Default)]
pub struct MarchStorage {
    /// The workspace.
    pub ws: Workspace,
    /// The window store, when there is one.
    pub file: Option<StoreFile>,
}

impl MarchStorage {
    /// The store's first I/O error, worded for the user (`Ok` without a
    /// store or an error). A failing store ends the windows `NumericalError`
    /// or a push `StoreFailed`: this says why.
    ///
    /// # Errors
    /// The store's error.
    pub fn check(&self) -> Result<(), String> {
        match self.file.as_ref().and_then(StoreFile::error) {
            Some(e) => Err(format!("EID's store (a temporary file) failed: {e}")),
            None => Ok(()),
        }
    }
}

/// The model side of a recording: the sizes and constants the core needs
/// (no frames).
pub struct Problem {
    /// Problem sizes.
    pub dims: MuscleDims,
    /// Bundle names in column order.
    pub bundle_names: Vec<String>,
    /// m³.
    pub volume: Vec<f64>,
    /// m².
    pub pcsa: Vec<f64>,
    /// Σ a² weights (1).
    pub weight: Vec<f64>,
    /// Contact forces that must be `>= 0`.
    pub nonnegative: Vec<usize>,
    /// Activation bounds per bundle column `(lower, upper)`
    /// ([`Assembler::activation_bounds`]); `None` when all are `[0, 1]`.
    pub bounds: Option<(Vec<f64>, Vec<f64>)>,
    /// The actuator columns ([`Assembler::actuator_columns`]): no
    /// activation dynamics' rate rows.
    pub actuator_columns: std::ops::Range<usize>,
    /// GH stability, when the model has a glenoid.
    pub gh: Option<GhModel>,
    /// The model's default criterion (Σ a² when it names none).
    pub criterion: Criterion,
    /// The last bundle columns that are reserve actuators (0 without).
    pub reserve_columns: usize,
    /// A name for every reaction component ([`Assembler::reaction_labels`]).
    pub reaction_labels: Vec<String>,
}

impl Problem {
    /// The core's view of the model constants.
    pub fn model(&self) -> Model<'_> {
        Model {
            dims: self.dims,
            volume: &self.volume,
            pcsa: &self.pcsa,
            weight: &self.weight,
            nonnegative: &self.nonnegative,
            gh: self.gh,
        }
    }

    /// A zeroed workspace for a marcher of this recording's shape with
    /// window capacity `method.window` (`Marcher::workspace_len` f64s and
    /// `Marcher::index_len` u32s).
    pub fn workspace(&self, method: &Method) -> Workspace {
        let (gh, k) = (self.gh.is_some(), method.window);
        Workspace {
            reals: vec![0.0; Marcher::workspace_len(&self.dims, gh, method, k)],
            indices: vec![0; Marcher::index_len(&self.dims, gh, method, k)],
        }
    }

    /// The storage of a marcher for `method`: with `on_disk` (EID with
    /// activation dynamics, as `wmido solve` and `wmido compare` run it) a
    /// workspace of `Marcher::stored_sizes` and an anonymous temporary file
    /// for the window store (its Riccati factors and window data), else
    /// [`Problem::workspace`].
    ///
    /// # Errors
    /// The temporary file could not be created.
    pub fn march_storage(&self, method: &Method, on_disk: bool) -> Result<MarchStorage, String> {
        if !on_disk {
            return Ok(MarchStorage {
                ws: self.workspace(method),
                file: None,
            });
        }
        let sizes = Marcher::stored_sizes(&self.dims, self.gh.is_some(), method, method.window);
        let file = StoreFile::new().map_err(|e| format!("EID's store (a temporary file): {e}"))?;
        Ok(MarchStorage {
            ws: Workspace {
                reals: vec![0.0; sizes.workspace],
                indices: vec![0; sizes.indices],
            },
            file: Some(file),
        })
    }

    /// A marcher like [`Problem::marcher`] in `st` from
    /// [`Problem::march_storage`]: with its store file, one whose core
    /// solver keeps its Riccati factors and window data there
    /// (`Marcher::with_window_store`).
    ///
    /// # Errors
    /// As [`Problem::marcher`].
    pub fn storage_marcher<'m, 'w>(
        &'m self,
        criterion: Criterion,
        method: Method,
        st: &'w mut MarchStorage,
    ) -> Result<Marcher<'m, 'w>, String> {
        let Some(file) = st.file.as_mut() else {
            return self.marcher(criterion, method, &mut st.ws);
        };
        Marcher::with_window_store(
            self.model(),
            criterion,
            method,
            Settings::default(),
            method.window,
            &mut st.ws.reals,
            &mut st.ws.indices,
            file,
        )
        .and_then(|m| self.bounded(m))
        .map_err(|e| e.to_string())
    }

    /// A marcher over this recording (default settings, capacity
    /// `method.window`) in `ws`, from [`Problem::workspace`].
    ///
    /// # Errors
    /// The core's message when it rejects the model, criterion, method or
    /// workspace.
    pub fn marcher<'m, 'w>(
        &'m self,
        criterion: Criterion,
        method: Method,
        ws: &'w mut Workspace,
    ) -> Result<Marcher<'m, 'w>, String> {
        self.marcher_with(criterion, method, Settings::default(), ws)
    }

    /// [`Prepared::marcher`] with the core's `settings`.
    ///
    /// # Errors
    /// As [`Prepared::marcher`], or invalid settings.
    pub fn marcher_with<'m, 'w>(
        &'m self,
        criterion: Criterion,
        method: Method,
        settings: Settings,
        ws: &'w mut Workspace,
    ) -> Result<Marcher<'m, 'w>, String> {
        Marcher::new(
            self.model(),
            criterion,
            method,
            settings,
            method.window,
            &mut ws.reals,
            &mut ws.indices,
        )
        .and_then(|m| self.bounded(m))
        .map_err(|e| e.to_string())
    }

    /// `m` with this recording's activation bounds, if any, and its
    /// actuator columns out of the rate rows.
    fn bounded<'m, 'w, S: WindowSolver>(
        &'m self,
        m: Marcher<'m, 'w, S>,
    ) -> Result<Marcher<'m, 'w, S>, wmido_core::Error> {
        let m = match &self.bounds {
            Some((l, u)) => m.with_activation_bounds(l, u)?,
            None => m,
        };
        if self.actuator_columns.is_empty() {
            Ok(m)
        } else {
            m.without_rate_rows(self.actuator_columns.clone())
        }
    }

    /// A marcher over this recording like [`Problem::marcher`] that solves
    /// its windows with clarabel (`wmido solve --solver clarabel`), in `ws`
    /// (resized here).
    ///
    /// # Errors
    /// As [`Problem::marcher`].
    pub fn reference_marcher<'m, 'w>(
        &'m self,
        criterion: Criterion,
        method: Method,
        ws: &'w mut Vec<f64>,
    ) -> Result<Marcher<'m, 'w, ClarabelWindows>, String> {
        let (gh, k) = (self.gh.is_some(), method.window);
        ws.resize(
            Marcher::<ClarabelWindows>::own_workspace_len(&self.dims, gh, &method, k),
            0.0,
        );
        let solver = ClarabelWindows::new(1e-8);
        Marcher::with_solver(self.model(), criterion, method, k, solver, ws)
            .and_then(|m| self.bounded(m))
            .map_err(|e| e.to_string())
    }

    /// The core's view of `frame` at `time` (s).
    pub fn frame<'f>(time: f64, frame: &'f AssembledFrame) -> Frame<'f> {
        Frame {
            time,
            eom_mat: &frame.eom_mat,
            eom_rhs: &frame.eom_rhs,
            active_force: &frame.active_force,
            passive_force: &frame.passive_force,
            glenoid: frame.glenoid.unwrap_or(Glenoid {
                normal: [1.0, 0.0, 0.0],
                directions: [[0.0; 3]; 4],
            }),
        }
    }
}

/// A prepared recording in memory: its [`Problem`] (whose fields and
/// methods a `Prepared` gives directly: `p.dims`, `p.marcher(…)`) and
/// every frame. For recordings of any length, [`FrameStream`] gives the
/// same frames one at a time instead.
pub struct Prepared {
    /// The model side.
    pub problem: Problem,
    /// Frame times, s.
    pub time: Vec<f64>,
    /// The assembled frames.
    pub frames: Vec<AssembledFrame>,
}

impl std::ops::Deref for Prepared {
    type Target = Problem;

    fn deref(&self) -> &Problem {
        &self.problem
    }
}

impl Prepared {
    /// The core's view of frame `i`.
    pub fn frame(&self, i: usize) -> Frame<'_> {
        Problem::frame(self.time[i], &self.frames[i])
    }
}

/// Prepares every frame of `motion` for `model`, in memory (a
/// [`FrameStream`] collected).
///
/// # Errors
/// [`PrepareError`] naming the coordinate, or the frame and what failed.
pub fn prepare(
    model: &ModelFile,
    motion: &Motion,
    options: &PrepareOptions,
) -> Result<Prepared, PrepareError> {
    let (problem, mut stream) = FrameStream::new(model, motion.rows(), options, Storage::MEMORY)?;
    let mut time = Vec::with_capacity(stream.len());
    let mut frames = Vec::with_capacity(stream.len());
    while let Some((t, f)) = stream.next_frame()? {
        time.push(t);
        frames.push(f);
    }
    Ok(Prepared {
        problem,
        time,
        frames,
    })
}

/// Where a [`FrameStream`] takes its smoothed coordinates from.
enum Coords {
    /// Streamed from spools (finite differences, bounded memory).
    Stream(Box<SmoothedStream>),
    /// Smoothed over the whole series in memory: quintic-spline
    /// derivatives are a global solve. The frame times and, per coordinate,
    /// positions, speeds and accelerations.
    Memory {
        time: Vec<f64>,
        cols: Vec<crate::pipeline::smoothing::Smoothed>,
        next: usize,
    },
}

impl Coords {
    fn len(&self) -> usize {
        match self {
            Coords::Stream(s) => s.len(),
            Coords::Memory { time, .. } => time.len(),
        }
    }

    fn next(
        &mut self,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> std::io::Result<Option<f64>> {
        match self {
            Coords::Stream(s) => s.next(q, qd, qdd),
            Coords::Memory { time, cols, next } => {
                let Some(&t) = time.get(*next) else {
                    return Ok(None);
                };
                for (c, (p, v, a)) in cols.iter().enumerate() {
                    q[c] = p[*next];
                    qd[c] = v[*next];
                    qdd[c] = a[*next];
                }
                *next += 1;
                Ok(Some(t))
            }
        }
    }
}

/// A recording prepared frame by frame, in memory that does not grow with
/// its length (with [`Storage::TempFile`] spools): the motion's rows are
/// read and checked once, to the end, when the stream is made (the
/// model's coordinates, in radians, go to a spool); the coordinates are
/// smoothed over the whole recording as [`smooth_and_differentiate`] does,
/// bit for bit, on spools ([`SmoothedStream`]); each
/// [`FrameStream::next_frame`] then assembles the next frame.
///
/// A frame farther than [`CONSTRAINT_GAP`] from a point or weld constraint
/// is reported once per constraint (stderr).
///
/// [`smooth_and_differentiate`]: crate::pipeline::smoothing::smooth_and_differentiate
pub struct FrameStream {
    asm: Assembler,
    coords: CoordinateStream,
    next: usize,
    /// Per coordinate, whether leaving its clamped range was reported; then
    /// per point and weld constraint, whether the motion's not meeting it
    /// was.
    warned: Vec<bool>,
    /// [`PrepareOptions::mobility_speeds`].
    mobility_speeds: bool,
}

impl FrameStream {
    /// Reads `rows` to the end and smooths the model's coordinates;
    /// `storage` says where the spools live. Gives the model side
    /// separately, so that a marcher can borrow it while the stream runs.
    ///
    /// # Errors
    /// A [`PrepareError`]: the motion's own error (its line and field), a
    /// missing coordinate, a smoothing check, the model's joint tree, or a
    /// spool's I/O. The error checks come in the order [`prepare`] always
    /// made them: the file's rows first, then per coordinate (in the
    /// model's order) its column, then its samples.
    pub fn new(
        model: &ModelFile,
        rows: impl MotionRows,
        options: &PrepareOptions,
        storage: Storage,
    ) -> Result<(Problem, FrameStream), PrepareError> {
        let mut asm = Assembler::new(model, options.curves)
            .map_err(PrepareError::Kinematics)?
            .with_force_model(options.force_model)
            .with_tendon(options.tendon);
        if let Some(strength) = options.reserves {
            asm = asm.with_reserves(strength);
        }
        let nq = asm.skeleton().n_q();
        let coords = CoordinateStream::new(asm.skeleton(), rows, options, storage)?;
        let problem = Problem::new(&asm, model_criterion(model));
        let stream = FrameStream {
            asm,
            coords,
            next: 0,
            warned: vec![false; nq + model.point_constraint.len() + model.weld_constraint.len()],
            mobility_speeds: options.mobility_speeds,
        };
        Ok((problem, stream))
    }

    /// Frames in the recording.
    pub fn len(&self) -> usize {
        self.coords.len()
    }

    /// No frames.
    pub fn is_empty(&self) -> bool {
        self.coords.len() == 0
    }

    /// Advances to the next frame without assembling it: its time (s),
    /// then [`FrameStream::coordinates`] holds its smoothed coordinates;
    /// `None` after the last. (What a kinematic analysis needs.)
    ///
    /// # Errors
    /// A spool's I/O.
    pub fn next_coordinates(&mut self) -> Result<Option<f64>, PrepareError> {
        let t = self.coords.advance()?;
        if t.is_some() {
            self.next += 1;
        }
        Ok(t)
    }

    /// The coordinates of the frame [`FrameStream::next_coordinates`] last
    /// gave: `(q, q̇, q̈)` in the skeleton's coordinate order (rad or m,
    /// per s, per s²).
    pub fn coordinates(&self) -> (&[f64], &[f64], &[f64]) {
        self.coords.current()
    }

    /// The model's assembler (skeleton, paths, forces).
    pub fn assembler(&self) -> &Assembler {
        &self.asm
    }

    /// Puts `loads` on the frames' Newton–Euler rows, each at its frame's
    /// time ([`Assembler::with_external_loads`]).
    ///
    /// # Errors
    /// A load on a body the model does not have, naming the loads file,
    /// line and property.
    pub fn with_external_loads(
        mut self,
        loads: &crate::formats::external_loads::ExternalLoads,
    ) -> Result<FrameStream, crate::formats::file_error::FileError> {
        let applied = crate::biomech::dynamics::AppliedLoads::new(self.asm.skeleton(), loads)?;
        self.asm = self.asm.with_external_loads(applied);
        Ok(self)
    }

    /// The next frame, with its time (s); `None` after the last.
    ///
    /// # Errors
    /// [`PrepareError::Assembly`] naming the frame, or a spool's I/O.
    pub fn next_frame(&mut self) -> Result<Option<(f64, AssembledFrame)>, PrepareError> {
        let Some(time) = self.coords.advance()? else {
            return Ok(None);
        };
        let (q, qd, qdd) = self.coords.current();
        // a coordinate leaving its clamped range: one warning each (wmido,
        // like OpenSim's inverse dynamics and analyses, does not clamp)
        for (i, x, [lo, hi]) in self.asm.skeleton().range_violations(q) {
            if !std::mem::replace(&mut self.warned[i], true) {
                crate::note!(
                    "warning: coordinate `{}` leaves its clamped range [{lo}, {hi}] at frame {} (t = {time} s): {x}",
                    self.asm.skeleton().coordinate_names()[i],
                    self.next
                );
            }
        }
        let speeds;
        let (qd, qdd) = if self.mobility_speeds {
            let (mut u, mut ud) = (qd.to_vec(), qdd.to_vec());
            self.asm.skeleton().speeds_of_rates(q, &mut u, &mut ud);
            speeds = (u, ud);
            (&speeds.0[..], &speeds.1[..])
        } else {
            (qd, qdd)
        };
        let frame =
            self.asm
                .frame_at(time, q, qd, qdd)
                .map_err(|error| PrepareError::Assembly {
                    frame: self.next,
                    time,
                    error,
                })?;
        // a motion off a point or weld constraint: one warning each (wmido
        // does not assemble the motion onto its constraints, OpenSim's
        // analyses do)
        let nq = q.len();
        for (k, (name, &[d, angle])) in self
            .asm
            .constraint_names()
            .zip(&frame.constraint_gaps)
            .enumerate()
        {
            if (d > CONSTRAINT_GAP || angle > CONSTRAINT_GAP)
                && !std::mem::replace(&mut self.warned[nq + k], true)
            {
                let frames = if angle > 0.0 {
                    format!(", its frames {angle:.3e} rad apart")
                } else {
                    String::new()
                };
                crate::note!(
                    "warning: the motion does not meet constraint `{name}` at frame {} (t = {time} s): its points {d:.3e} m apart{frames} (wmido does not assemble the motion: the constraint's force acts where the bodies are)",
                    self.next
                );
            }
        }
        self.next += 1;
        Ok(Some((time, frame)))
    }
}

/// How far (m, or rad for a weld's frames) a frame may be from a point or
/// weld constraint before [`FrameStream::next_frame`] warns (our choice:
/// far above OpenSim's assembly accuracy, 1e-9, and far below a model's
/// sizes).
pub const CONSTRAINT_GAP: f64 = 1e-6;

/// A recording's smoothed coordinates frame by frame, without assembling
/// the frames (what inverse dynamics needs, for any skeleton: the
/// Newton–Euler assembly may refuse joints the kinematics has): the same
/// coordinates, bit for bit, as a [`FrameStream`] of the same options
/// assembles.
pub struct CoordinateStream {
    coords: Coords,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// Per coordinate, whether the motion has it (a coupled coordinate
    /// it leaves out is computed from its coupler).
    given: Vec<bool>,
    /// The skeleton's couplers.
    couplers: Vec<crate::biomech::kinematics::Coupler>,
}

impl CoordinateStream {
    /// Reads `rows` to the end and smooths the coordinates of `skeleton`
    /// (reserves, curves and force model in `options` are not used).
    ///
    /// # Errors
    /// As [`FrameStream::new`], but for the model's.
    pub fn new(
        skeleton: &crate::biomech::kinematics::Skeleton,
        mut rows: impl MotionRows,
        options: &PrepareOptions,
        storage: Storage,
    ) -> Result<CoordinateStream, PrepareError> {
        let nq = skeleton.n_q();
        let (coords, given) = smoothed_coordinates(skeleton, &mut rows, options, storage)?;
        Ok(CoordinateStream {
            coords,
            q: vec![0.0; nq],
            qd: vec![0.0; nq],
            qdd: vec![0.0; nq],
            given,
            couplers: skeleton.couplers().to_vec(),
        })
    }

    /// Advances to the next frame: its time (s), then
    /// [`CoordinateStream::current`] holds its coordinates, the coupled
    /// ones the motion leaves out computed from their couplers; `None`
    /// after the last.
    ///
    /// # Errors
    /// A spool's I/O.
    pub fn advance(&mut self) -> Result<Option<f64>, PrepareError> {
        let t = self
            .coords
            .next(&mut self.q, &mut self.qd, &mut self.qdd)
            .map_err(|e| PrepareError::Spool(e.to_string()))?;
        if t.is_some() {
            crate::biomech::kinematics::fill_coupled(
                &self.couplers,
                &self.given,
                &mut self.q,
                &mut self.qd,
                &mut self.qdd,
            );
        }
        Ok(t)
    }

    /// The coordinates `(q, q̇, q̈)` of the frame [`CoordinateStream::advance`]
    /// last gave (rad or m, and their rates).
    pub fn current(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.q, &self.qd, &self.qdd)
    }

    /// Frames in the recording.
    pub fn len(&self) -> usize {
        self.coords.len()
    }

    /// No frames.
    pub fn is_empty(&self) -> bool {
        self.coords.len() == 0
    }

    /// The next frame's time (s) and coordinates `(q, q̇, q̈)` (each
    /// [`Skeleton::n_q`] long, in rad or m and their rates); `None`
    /// after the last.
    ///
    /// [`Skeleton::n_q`]: crate::biomech::kinematics::Skeleton::n_q
    ///
    /// # Errors
    /// A spool's I/O.
    #[allow(clippy::type_complexity)]
    pub fn next_frame(&mut self) -> Result<Option<(f64, &[f64], &[f64], &[f64])>, PrepareError> {
        let Some(time) = self.advance()? else {
            return Ok(None);
        };
        Ok(Some((time, &self.q, &self.qd, &self.qdd)))
    }
}

/// Reads `rows` to the end and smooths the coordinates of `skeleton` (in
/// radians: a motion in degrees has its rotational coordinates converted,
/// as OpenSim converts only those), as [`FrameStream::new`] describes;
/// and per coordinate whether the motion has it. A coupled coordinate
/// (a coupler's dependent) or a locked one may be missing: the first is
/// computed from its coupler frame by frame, the second is held at its
/// default (a note on stderr says so).
fn smoothed_coordinates(
    skeleton: &crate::biomech::kinematics::Skeleton,
    rows: &mut impl MotionRows,
    options: &PrepareOptions,
    storage: Storage,
) -> Result<(Coords, Vec<bool>), PrepareError> {
    let names = skeleton.coordinate_names().to_vec();
    let mut optional: Vec<bool> = skeleton
        .coordinate_info()
        .iter()
        .map(|c| c.locked)
        .collect();
    for c in skeleton.couplers() {
        optional[c.dependent] = true;
    }
    let angles: Vec<bool> = crate::biomech::dynamics::motion_types(skeleton)
        .iter()
        .map(|m| *m == crate::biomech::dynamics::MotionType::Rotational)
        .collect();
    let columns = match_columns(&names, rows.names());
    let given: Vec<bool> = columns.cols.iter().map(Option::is_some).collect();
    let left_out: Vec<&str> = (0..names.len())
        .filter(|&c| !given[c] && optional[c])
        .map(|c| names[c].as_str())
        .collect();
    if !left_out.is_empty() {
        crate::note!(
            "{}: note: no column for {} (coupled: computed from the coupler; locked: held at the default)",
            if rows.file().is_empty() { "motion" } else { rows.file() },
            left_out.join(", ")
        );
    }
    // a missing optional coordinate reads as zeros, replaced frame by frame
    let cols = columns.cols.clone();
    if !columns.speeds.is_empty() {
        crate::note!(
            "{}: ignored: {} speed column{} ({} …): wmido differentiates the coordinates",
            if rows.file().is_empty() {
                "motion"
            } else {
                rows.file()
            },
            columns.speeds.len(),
            if columns.speeds.len() == 1 { "" } else { "s" },
            columns.speeds[0]
        );
    }
    let mismatch = columns.mismatch(&names, &optional, rows.file(), rows.labels_line());
    let spool = |e: std::io::Error| PrepareError::Spool(e.to_string());
    let mut read = read_rows(rows, &cols, &angles, storage)?;
    let filter = check_coordinates(&names, &cols, &optional, &mut read, options, mismatch)?;
    let n = read.frames;
    let coords = match options.derivatives {
        Derivatives::Differences => Coords::Stream(Box::new(
            SmoothedStream::new(
                read.raw,
                filter.as_ref().map(|c| (c, smoothing_pad(n))),
                storage,
            )
            .map_err(spool)?,
        )),
        Derivatives::QuinticSpline => spline_coords(read.raw, n, &names, options)?,
    };
    Ok((coords, given))
}

/// The recording read into a spool of `(t, q…)` records, and what its
/// checks need: per coordinate the first non-finite sample, the first
/// frame whose successor's time does not increase.
struct ReadRows {
    raw: Spool,
    frames: usize,
    nonfinite: Vec<Option<usize>>,
    not_increasing: Option<usize>,
}

/// Reads `rows` to the end into a spool: the time and each coordinate
/// from its column `cols[c]` (0: the time; `None`: missing, 0), in
/// radians (`angles[c]`: converted if the rows are in degrees).
fn read_rows(
    rows: &mut impl MotionRows,
    cols: &[Option<usize>],
    angles: &[bool],
    storage: Storage,
) -> Result<ReadRows, PrepareError> {
    let spool = |e: std::io::Error| PrepareError::Spool(e.to_string());
    let nq = cols.len();
    // as Motion::to_radians converts, the rotational coordinates only
    // (`angles`), as OpenSim converts them
    let (degrees, to_rad) = (rows.in_degrees(), std::f64::consts::PI / 180.0);
    let mut raw = Spool::new(1 + nq, storage).map_err(spool)?;
    let mut record = vec![0.0; 1 + nq];
    let mut nonfinite: Vec<Option<usize>> = vec![None; nq];
    let mut not_increasing = None;
    let mut prev: Option<f64> = None;
    let mut n = 0usize;
    while let Some(row) = rows.next_row().map_err(PrepareError::Motion)? {
        let t = row[0];
        record[0] = t;
        for (c, col) in cols.iter().enumerate() {
            let v = match *col {
                Some(0) => t,
                Some(j) if degrees && angles[c] => row[j] * to_rad,
                Some(j) => row[j],
                None => 0.0,
            };
            record[1 + c] = v;
            if nonfinite[c].is_none() && !(t.is_finite() && v.is_finite()) {
                nonfinite[c] = Some(n);
            }
        }
        if let Some(p) = prev {
            if not_increasing.is_none() && !(t > p) {
                not_increasing = Some(n - 1);
            }
        }
        prev = Some(t);
        raw.push(&record).map_err(spool)?;
        n += 1;
    }
    Ok(ReadRows {
        raw,
        frames: n,
        nonfinite,
        not_increasing,
    })
}

/// Which column of a motion holds each coordinate, and what is left over.
struct Columns {
    /// Per coordinate its column in the rows (0: time), `None`: missing.
    cols: Vec<Option<usize>>,
    /// Labels no coordinate uses (speeds apart).
    unused: Vec<String>,
    /// `/jointset/<joint>/<coordinate>/speed` labels (ignored).
    speeds: Vec<String>,
}

/// The coordinate an OpenSim 4 state path names and what of it:
/// `/jointset/<joint>/<coordinate>/value` → `(coordinate, "value")`.
fn state_path(label: &str) -> Option<(&str, &str)> {
    let rest = label.strip_prefix("/jointset/")?;
    let parts: Vec<&str> = rest.split('/').collect();
    match parts.as_slice() {
        [joint, coordinate, what] if !joint.is_empty() && !coordinate.is_empty() => {
            Some((coordinate, what))
        }
        _ => None,
    }
}

/// Matches the model's coordinates to the motion's labels: a column
/// labelled with the coordinate's name, or with its OpenSim 4 state path
/// `/jointset/<joint>/<coordinate>/value` (the name first). `…/speed`
/// columns are recognised and set aside.
fn match_columns(names: &[String], labels: &[String]) -> Columns {
    let mut used = vec![false; labels.len()];
    let cols: Vec<Option<usize>> = names
        .iter()
        .map(|name| {
            if name == "time" {
                return Some(0);
            }
            let c = labels.iter().position(|n| n == name).or_else(|| {
                labels
                    .iter()
                    .position(|l| state_path(l) == Some((name.as_str(), "value")))
            })?;
            used[c] = true;
            Some(c + 1)
        })
        .collect();
    let mut unused = Vec::new();
    let mut speeds = Vec::new();
    for (l, u) in labels.iter().zip(&used) {
        if *u {
            continue;
        }
        match state_path(l) {
            Some((_, "speed")) => speeds.push(l.clone()),
            _ => unused.push(l.clone()),
        }
    }
    Columns {
        cols,
        unused,
        speeds,
    }
}

impl Columns {
    /// The error of a motion that lacks coordinates: all of them, and
    /// every column left unused; `None` if every coordinate has a column
    /// or may go without (`optional`).
    fn mismatch(
        &self,
        names: &[String],
        optional: &[bool],
        file: &str,
        line: usize,
    ) -> Option<PrepareError> {
        let missing: Vec<String> = names
            .iter()
            .zip(&self.cols)
            .zip(optional)
            .filter(|((_, c), &o)| c.is_none() && !o)
            .map(|((n, _), _)| n.clone())
            .collect();
        Some(PrepareError::MissingCoordinate {
            name: missing.first()?.clone(),
            missing,
            unused: self.unused.clone(),
            file: file.to_string(),
            line,
        })
    }
}

/// The checks `smooth_and_differentiate` makes, coordinate by coordinate
/// (those on the time are the same for every one), and the low-pass
/// filter (`None`: unfiltered).
fn check_coordinates(
    names: &[String],
    cols: &[Option<usize>],
    optional: &[bool],
    read: &mut ReadRows,
    options: &PrepareOptions,
    mut mismatch: Option<PrepareError>,
) -> Result<Option<Coeffs>, PrepareError> {
    let (n, raw) = (read.frames, &mut read.raw);
    let (nonfinite, not_increasing) = (&read.nonfinite, read.not_increasing);
    let mut filter = None;
    for (c, name) in names.iter().enumerate() {
        if cols[c].is_none() && optional[c] {
            continue;
        }
        if cols[c].is_none() {
            return Err(mismatch
                .take()
                .unwrap_or_else(|| PrepareError::MissingCoordinate {
                    name: name.clone(),
                    missing: vec![name.clone()],
                    unused: Vec::new(),
                    file: String::new(),
                    line: 0,
                }));
        }
        let fail = |error| PrepareError::Smoothing {
            name: name.clone(),
            error,
        };
        if n < 3 {
            return Err(fail(SmoothingError::TooFewSamples { samples: n }));
        }
        if let Some(index) = nonfinite[c] {
            return Err(fail(SmoothingError::NonFinite { index }));
        }
        if let Some(index) = not_increasing {
            return Err(fail(SmoothingError::TimeNotIncreasing { index }));
        }
        if let (Some(fc), None) = (options.cutoff_hz, &filter) {
            filter = Some(lowpass(raw, fc, name)?);
        }
    }
    Ok(filter)
}

/// The quintic spline's derivatives: a global solve per coordinate, so
/// the series is read into memory.
fn spline_coords(
    mut raw: Spool,
    n: usize,
    names: &[String],
    options: &PrepareOptions,
) -> Result<Coords, PrepareError> {
    let spool = |e: std::io::Error| PrepareError::Spool(e.to_string());
    let nq = names.len();
    let mut time = Vec::with_capacity(n);
    let mut x = vec![Vec::with_capacity(n); nq];
    let mut cur = raw.cursor(0..n, Direction::Forward);
    while let Some(r) = cur.next(&mut raw).map_err(spool)? {
        time.push(r[0]);
        for (c, col) in x.iter_mut().enumerate() {
            col.push(r[1 + c]);
        }
    }
    let mut cols = Vec::with_capacity(nq);
    for (c, name) in names.iter().enumerate() {
        let s = smooth_and_differentiate_with(
            &time,
            &x[c],
            options.cutoff_hz,
            Derivatives::QuinticSpline,
        )
        .map_err(|error| PrepareError::Smoothing {
            name: name.clone(),
            error,
        })?;
        cols.push(s);
    }
    Ok(Coords::Memory {
        time,
        cols,
        next: 0,
    })
}

/// The model's criterion (Σ a² when it names none).
fn model_criterion(model: &ModelFile) -> Criterion {
    match &model.criterion {
        None => Criterion::SumSquares,
        Some(c) => match c.kind {
            CriterionKind::J1 => Criterion::J1 {
                c1: c.c1.as_ref().map_or(0.0, |v| v.value()),
                c2: c.c2.as_ref().map_or(0.0, |v| v.value()),
                c3: c.c3.as_ref().map_or(0.0, |v| v.value()),
            },
            CriterionKind::J2 => Criterion::J2,
            CriterionKind::Sumsq => Criterion::SumSquares,
        },
    }
}

impl Problem {
    /// The model side of `asm` with `criterion`.
    fn new(asm: &Assembler, criterion: Criterion) -> Problem {
        let bundles = asm.bundles();
        Problem {
            dims: asm.dims(),
            bundle_names: bundles.iter().map(|b| b.0.clone()).collect(),
            volume: bundles.iter().map(|b| b.1).collect(),
            pcsa: bundles.iter().map(|b| b.2).collect(),
            weight: (0..bundles.len())
                .map(|b| {
                    if b + asm.reserve_columns() >= bundles.len() {
                        crate::biomech::assembly::RESERVE_WEIGHT
                    } else {
                        1.0
                    }
                })
                .collect(),
            nonnegative: asm.nonnegative(),
            bounds: Some(asm.activation_bounds())
                .filter(|(l, u)| l.iter().any(|v| *v != 0.0) || u.iter().any(|v| *v != 1.0)),
            gh: asm.gh_model(),
            actuator_columns: asm.actuator_columns(),
            criterion,
            reserve_columns: asm.reserve_columns(),
            reaction_labels: asm.reaction_labels(),
        }
    }
}

/// The low-pass at `cutoff_hz` for the times of `raw` (column 0, `n >=
/// 3` samples), after the sampling checks of [`smooth_and_differentiate`]
/// (reported for coordinate `name`).
///
/// [`smooth_and_differentiate`]: crate::pipeline::smoothing::smooth_and_differentiate
fn lowpass(raw: &mut Spool, cutoff_hz: f64, name: &str) -> Result<Coeffs, PrepareError> {
    let spool = |e: std::io::Error| PrepareError::Spool(e.to_string());
    let fail = |error| PrepareError::Smoothing {
        name: name.to_string(),
        error,
    };
    let n = raw.len();
    let mut ends = [0.0; 2];
    for (e, i) in ends.iter_mut().zip([0, n - 1]) {
        let mut c = raw.cursor(i..i + 1, Direction::Forward);
        *e = c.next(raw).map_err(spool)?.map_or(f64::NAN, |r| r[0]);
    }
    let sampling = UniformSampling::new(ends[0], ends[1], n);
    let mut cur = raw.cursor(0..n, Direction::Forward);
    let (mut prev, mut i) = (None, 0);
    while let Some(r) = cur.next(raw).map_err(spool)? {
        if let Some(p) = prev {
            sampling.check_step(i - 1, r[0] - p).map_err(fail)?;
        }
        prev = Some(r[0]);
        i += 1;
    }
    sampling.lowpass(cutoff_hz).map_err(fail)
}
