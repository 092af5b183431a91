//! `wmido solve`: a model and a motion in, activations, excitations, muscle
//! forces, joint reactions and a summary out.
//!
//! The run streams, for every method: the motion file is read and checked
//! row by row to its end (the model's coordinates go to a temporary spool;
//! a bad value anywhere stops the run before anything is written), the
//! coordinates are smoothed over the whole recording on spools (bit for bit
//! the in-memory result, see [`crate::pipeline::smoothing::SmoothedStream`]), each
//! frame is assembled when the marcher takes it, and each solved frame's
//! rows go to the output files at once. Memory therefore does not grow
//! with the recording for the methods whose window is bounded (SO, MSO,
//! WMIDO). EID's window is the whole recording: it runs the same way, but
//! the core's workspace and the marcher's queue of frames are sized for
//! every frame, so its memory grows with the recording all the same.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use wmido_core::{
    ActivationDynamics, Criterion, Frame, FrameResult, MarchStats, Marcher, Method, SolveStatus,
};

use crate::biomech::assembly::{ForceModel, Tendon};
use crate::formats::output::{write_atomic, TableWriter};
use crate::formats::plot::{Envelope, HeatmapBins, Trace};
use crate::pipeline::input::{frame_stream, locate, prepare_message, Located};
use crate::pipeline::prepare::{FrameStream, MarchStorage, PrepareOptions, Problem};
use crate::reference::clarabel::ClarabelWindows;

/// Which method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodKind {
    /// Static optimization.
    So,
    /// Modified SO (frame by frame with activation dynamics).
    Mso,
    /// Extended inverse dynamics (the whole recording as one window).
    Eid,
    /// Window moving inverse dynamics optimization.
    Wmido,
}

/// Where EID with activation dynamics keeps the bulk of its one window
/// (the whole recording): the Riccati factors and the window QP's
/// per-frame data, 111 KB a frame for the default model, most of its
/// memory (`wmido_core::Marcher::with_window_store`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoreKind {
    /// In an anonymous temporary file
    /// ([`crate::formats::store_file::StoreFile`]): memory does not grow
    /// with them (the default).
    Disk,
    /// In memory, with the rest of the workspace.
    Memory,
}

/// What to solve and where to write it.
#[derive(Clone, Debug)]
pub struct SolveOptions {
    /// Model file, or a folder holding exactly one `.toml` model; `None`:
    /// the embedded default (models/upper-limb).
    pub model: Option<PathBuf>,
    /// Motion file (default: the model's `default_motion`).
    pub motion: Option<PathBuf>,
    /// Method.
    pub method: MethodKind,
    /// WMIDO window `k`.
    pub window: usize,
    /// WMIDO step `l`.
    pub step: usize,
    /// Criterion (default: the model's).
    pub criterion: Option<Criterion>,
    /// J1 asked for explicitly: the model must give its weights.
    pub want_j1: bool,
    /// Activation dynamics on (SO ignores it, MSO forces it).
    pub activation_dynamics: bool,
    /// Output folder.
    pub out: PathBuf,
    /// No progress bar.
    pub quiet: bool,
    /// Write the plots (SVG and PNG).
    pub plots: bool,
    /// Solve the windows with clarabel (the reference) instead of the core.
    pub clarabel: bool,
    /// Reserve actuators of this strength (N·m at full activation), one
    /// per rotational degree of freedom; `None`: none.
    pub reserves: Option<f64>,
    /// How bundle forces follow from activations.
    pub force_model: ForceModel,
    /// Low-pass cut-off of the coordinates, Hz (`None`: unfiltered).
    pub cutoff_hz: Option<f64>,
    /// How speeds and accelerations are taken.
    pub derivatives: crate::pipeline::smoothing::Derivatives,
    /// An OpenSim `ExternalLoads` file whose forces act on the bodies
    /// (`None`: none).
    pub external_loads: Option<PathBuf>,
    /// An OpenSim actuator file (`force_set_files`) whose actuators are
    /// added to the model's (`None`: none).
    pub actuators: Option<PathBuf>,
    /// The tendon of bundles whose model says it is compliant.
    pub tendon: Tendon,
    /// A glenoid sidecar ([`crate::formats::glenoid`]) giving the model
    /// GH stability, in place of its own `[glenoid]` if it has one
    /// (`None`: the model's own, if any).
    pub glenoid: Option<PathBuf>,
    /// Every muscle's lower activation bound (its `min_control`) set to
    /// this, in `[0, max_control]` (`None`: each muscle's own).
    pub min_activation: Option<f64>,
    /// Speeds as the mobilizers have them
    /// ([`PrepareOptions::mobility_speeds`]) instead of the coordinates'
    /// rates.
    pub mobility_speeds: bool,
    /// Where EID with activation dynamics keeps its factors and window
    /// data (the other methods and clarabel ignore it).
    pub store: StoreKind,
}

/// WMIDO's window length k when none is given (`wmido solve`'s default).
pub const DEFAULT_WINDOW: usize = 10;
/// WMIDO's step l when none is given (`wmido solve`'s default).
pub const DEFAULT_STEP: usize = 5;

impl SolveOptions {
    /// `wmido solve`'s defaults, writing into `out`: the embedded default
    /// model and its motion, WMIDO with k = [`DEFAULT_WINDOW`], l =
    /// [`DEFAULT_STEP`] and activation dynamics, the model's criterion,
    /// the core, plots, the hill force model with rigid tendons, a 6 Hz
    /// low-pass and finite differences; no reserves, loads, actuators or
    /// glenoid sidecar. Change fields with struct update syntax.
    pub fn new(out: PathBuf) -> Self {
        SolveOptions {
            model: None,
            motion: None,
            method: MethodKind::Wmido,
            window: DEFAULT_WINDOW,
            step: DEFAULT_STEP,
            criterion: None,
            want_j1: false,
            activation_dynamics: true,
            out,
            quiet: false,
            plots: true,
            clarabel: false,
            reserves: None,
            force_model: ForceModel::Hill,
            cutoff_hz: Some(6.0),
            derivatives: crate::pipeline::smoothing::Derivatives::Differences,
            external_loads: None,
            actuators: None,
            tendon: Tendon::Rigid,
            glenoid: None,
            min_activation: None,
            mobility_speeds: false,
            store: StoreKind::Disk,
        }
    }
}

/// Set (by the binary's Ctrl-C handler, or the Python package's signal
/// check) to stop a run between windows:
/// the frames saved so far are then written, completely, and
/// [`Summary::interrupted`] says so.
pub static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Method name.
    pub method: String,
    /// Criterion name.
    pub criterion: String,
    /// Rate rows on.
    pub activation_dynamics: bool,
    /// Window and step used.
    pub window: usize,
    /// Step.
    pub step: usize,
    /// Frames solved.
    pub frames: usize,
    /// Windows solved.
    pub windows: usize,
    /// Sum of the saved frames' criterion values.
    pub total_cost: f64,
    /// Largest iteration count of a window.
    pub max_iterations: usize,
    /// Windows the core's active-set method solved (one-frame windows
    /// without rate rows); the interior-point method solved the others.
    pub active_set_windows: usize,
    /// Frames whose window did not end solved.
    pub infeasible_frames: usize,
    /// Wall time of the march, s: the windows' solves and the rows written
    /// as frames come out, without reading, smoothing and assembling the
    /// frames (or the SO run of the plots).
    pub wall_seconds: f64,
    /// Recording duration / wall time.
    pub realtime_factor: f64,
    /// Largest GH reaction magnitude, N (0 without a glenoid).
    pub peak_gh_force_n: f64,
    /// Stopped by [`INTERRUPT`] before the end of the recording: `frames`
    /// is the number solved and written.
    pub interrupted: bool,
    /// Frames in which a reserve actuator's activation exceeds 1e-3.
    pub frames_using_reserves: usize,
    /// Largest reserve torque over the recording, N·m (0 without reserves).
    pub peak_reserve_torque_nm: f64,
    /// What the muscles and actuators were, as solved.
    pub forces: ForceReport,
}

/// What a run's muscles and actuators were, as it solved them (issue #17
/// item 4): summary.json's `muscles` and the one-line summary.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceReport {
    /// The force model (`hill`, `ideal`, `physiological`).
    pub muscle_model: String,
    /// Muscle bundles (an OpenSim muscle is one).
    pub muscles: usize,
    /// The curves the force model used, and how many muscles each, by
    /// name: `degroote2016`, `millard2012`, `thelen2003`, or `ideal`
    /// (F = a·F0, no curves).
    pub curves: Vec<(&'static str, usize)>,
    /// The tendon assumption: `rigid` (OpenSim's static optimization), or
    /// `equilibrium` (`--tendon equilibrium`, see [`Tendon`]).
    pub tendon: &'static str,
    /// Bundles whose fibre is in equilibrium with a compliant tendon
    /// (Millard bundles with `ignore_tendon_compliance` false, under
    /// `--tendon equilibrium`); the others' tendons are rigid.
    pub equilibrium_tendons: usize,
    /// Whether the passive fibre force enters (the hill model only).
    pub passive_force: bool,
    /// The lowest `min_control` and highest `max_control` of the muscles:
    /// the range their activations were held in.
    pub activation_range: (f64, f64),
    /// Muscles whose bounds are not the default `[0, 1]`.
    pub bounded_muscles: usize,
    /// Actuators (model and `--actuators` file) by kind (`coordinate`,
    /// `torque`, `point`), and how many of each.
    pub actuators: Vec<(&'static str, usize)>,
}

impl ForceReport {
    /// The report of `model` solved with `force_model` (generic bundles
    /// under [`ForceModel::Hill`] take De Groote 2016's curves, as
    /// [`PrepareOptions`]' default).
    pub fn new(
        model: &crate::formats::model::ModelFile,
        force_model: ForceModel,
        tendon: Tendon,
    ) -> Self {
        use crate::formats::model::ActuatorKind;
        let mut curves: Vec<(&'static str, usize)> = Vec::new();
        let count = |list: &mut Vec<(&'static str, usize)>, name| match list
            .iter_mut()
            .find(|(n, _)| *n == name)
        {
            Some((_, k)) => *k += 1,
            None => list.push((name, 1)),
        };
        let (mut lo, mut hi, mut bounded) = (f64::INFINITY, f64::NEG_INFINITY, 0);
        let mut equilibrium = 0;
        let bundles = || model.muscle.iter().flat_map(|m| &m.bundle);
        for b in bundles() {
            let name = match force_model {
                ForceModel::Ideal => "ideal",
                _ if b.millard.is_some() => "millard2012",
                _ if b.degroote.is_some() => "degroote2016",
                ForceModel::Hill => "degroote2016",
                ForceModel::Physiological => "thelen2003",
            };
            count(&mut curves, name);
            equilibrium += usize::from(
                tendon == Tendon::Equilibrium
                    && force_model != ForceModel::Ideal
                    && b.millard.is_some_and(|m| !m.ignore_tendon_compliance),
            );
            let (l, h) = b.control_bounds();
            (lo, hi) = (lo.min(l), hi.max(h));
            bounded += usize::from((l, h) != (0.0, 1.0));
        }
        curves.sort();
        let mut actuators = Vec::new();
        for a in &model.actuator {
            count(
                &mut actuators,
                match a.kind.get_ref() {
                    ActuatorKind::Coordinate => "coordinate",
                    ActuatorKind::Torque => "torque",
                    ActuatorKind::Point => "point",
                },
            );
        }
        actuators.sort();
        ForceReport {
            muscle_model: format!("{force_model:?}").to_lowercase(),
            muscles: bundles().count(),
            curves,
            tendon: match tendon {
                Tendon::Rigid => "rigid",
                Tendon::Equilibrium => "equilibrium",
            },
            equilibrium_tendons: equilibrium,
            passive_force: force_model == ForceModel::Hill,
            activation_range: if bundles().next().is_none() {
                (0.0, 1.0)
            } else {
                (lo, hi)
            },
            bounded_muscles: bounded,
            actuators,
        }
    }
}

/// Gives the located model the glenoid of the sidecar at `path` (the
/// markers, if it uses them, from the `.osim` model's file), noting on
/// stderr (unless `quiet`) when it replaces the model's own `[glenoid]`.
fn apply_glenoid(input: &mut Located, path: &Path, quiet: bool) -> Result<(), String> {
    let sidecar = crate::formats::glenoid::read_glenoid_sidecar(path).map_err(|e| e.to_string())?;
    let osim = Path::new(&input.model_name)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("osim"));
    let markers = if osim
        && matches!(
            sidecar.frame,
            crate::formats::glenoid::AxesFrame::Markers(_)
        ) {
        let (file, text) =
            crate::formats::file_error::read_text(Path::new(&input.model_name), |e| {
                format!("cannot read the model for its markers: {e}")
            })
            .map_err(|e| e.to_string())?;
        Some(crate::formats::glenoid::osim_markers(&text, &file).map_err(|e| e.to_string())?)
    } else {
        None
    };
    let spec = sidecar
        .resolve(&input.model, markers.as_deref())
        .map_err(|e| e.to_string())?;
    if input.model.glenoid.is_some() && !quiet {
        crate::note!(
            "{}: replaces the [glenoid] of {}",
            path.display(),
            input.model_name
        );
    }
    input.model.glenoid = Some(spec);
    Ok(())
}

/// Runs the whole pipeline, streaming (see the [module docs](self)), and
/// writes every output file: each table under a temporary name as its
/// rows come, renamed over its final name at the end; on an error nothing
/// new is left under a final name (and an output folder the run created is
/// removed again); interrupted ([`INTERRUPT`]), the frames solved are
/// written completely.
///
/// # Errors
/// A one-line message naming the file or frame and the problem.
pub fn run(opts: &SolveOptions) -> Result<Summary, String> {
    run_with(opts, None)
}

/// [`run`] with the motion given as the text of a motion file (`.mot`,
/// `.sto` or CSV, told apart by the content as
/// [`crate::formats::motion::parse_motion`] does) instead of
/// `opts.motion`; `name` stands for its file in messages and in
/// `summary.json`. Bit for bit [`run`] on a file of that text.
///
/// # Errors
/// As [`run`], a problem of the text naming `name` and its line.
pub fn run_text(opts: &SolveOptions, name: &str, text: &str) -> Result<Summary, String> {
    run_with(opts, Some((name, text)))
}

fn run_with(opts: &SolveOptions, text: Option<(&str, &str)>) -> Result<Summary, String> {
    let motion = text.map_or(opts.motion.as_deref(), |(name, _)| Some(Path::new(name)));
    let mut input = locate(opts.model.as_deref(), motion, false)?;
    if let Some(a) = opts.min_activation {
        set_min_activation(&mut input.model, a)?;
    }
    if let Some((name, text)) = text {
        input.text = Some(text.to_owned());
        input.motion_name = name.to_owned();
    }
    if let Some(path) = &opts.actuators {
        let (actuators, ignored) =
            crate::formats::osim::read_actuator_file(path).map_err(|e| e.to_string())?;
        if !opts.quiet {
            for i in &ignored {
                crate::note!("{}: ignored {i}", path.display());
            }
        }
        let specs = crate::formats::osim::actuator_specs(&actuators, &input.model)
            .map_err(|e| e.to_string())?;
        input.model.actuator.extend(specs);
        crate::formats::model::validate_model(&input.model, &path.display().to_string())
            .map_err(|e| e.to_string())?;
    }
    if let Some(path) = &opts.glenoid {
        apply_glenoid(&mut input, path, opts.quiet)?;
    }
    let options = PrepareOptions {
        reserves: opts.reserves,
        force_model: opts.force_model,
        cutoff_hz: opts.cutoff_hz,
        derivatives: opts.derivatives,
        tendon: opts.tendon,
        mobility_speeds: opts.mobility_speeds,
        ..PrepareOptions::default()
    };
    if let Some(r) = opts.reserves {
        if !(r.is_finite() && r > 0.0) {
            return Err(format!(
                "--reserves must be a positive torque in N·m, got {r}"
            ));
        }
    }
    let (problem, stream) = frame_stream(&input, &options)?;
    let stream = match &opts.external_loads {
        None => stream,
        Some(path) => {
            let loads = crate::formats::external_loads::read_external_loads(path)
                .map_err(|e| e.to_string())?;
            if !opts.quiet {
                for n in &loads.notes {
                    crate::note!("{n}");
                }
            }
            stream
                .with_external_loads(&loads)
                .map_err(|e| e.to_string())?
        }
    };
    let n = stream.len();
    let ad = ActivationDynamics::default();
    let (method, name) = match opts.method {
        MethodKind::So => (Method::so(), "so"),
        MethodKind::Mso => (Method::mso(ad), "mso"),
        MethodKind::Eid => (
            Method::eid(n, opts.activation_dynamics.then_some(ad)),
            "eid",
        ),
        MethodKind::Wmido => (
            Method::wmido(
                opts.window,
                opts.step,
                opts.activation_dynamics.then_some(ad),
            ),
            "wmido",
        ),
    };
    let criterion = opts.criterion.unwrap_or(problem.criterion);
    if opts.want_j1 && !matches!(criterion, Criterion::J1 { .. }) {
        return Err(format!(
            "{}: --criterion j1 needs J1 weights in the model's [criterion]",
            input.model_name
        ));
    }
    if matches!(criterion, Criterion::J1 { .. }) {
        // J1 is linear in the activations: a control below 0 would lower it
        if let Some(a) = input
            .model
            .actuator
            .iter()
            .find(|a| a.control_bounds().0 < 0.0)
        {
            return Err(format!(
                "{}: actuator `{}` may take negative controls, which the J1 criterion (linear in them) would reward; use --criterion sumsq or j2, or min_control >= 0",
                input.model_name,
                a.name.get_ref()
            ));
        }
    }
    let created = !opts.out.exists();
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    let result = march(opts, &input, &problem, stream, criterion, (method, name));
    if result.is_err() && created {
        // only if empty: nothing of the run is left in it
        let _ = std::fs::remove_dir(&opts.out);
    }
    result
}

/// The marcher of a run: the core's, or one whose windows clarabel solves
/// (`--solver clarabel`). One per run, so the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Windows<'m, 'w> {
    Core(Marcher<'m, 'w>),
    Clarabel(Marcher<'m, 'w, ClarabelWindows>),
}

impl Windows<'_, '_> {
    fn push(
        &mut self,
        frame: &Frame<'_>,
        sink: &mut impl FnMut(&FrameResult<'_>),
    ) -> Result<(), wmido_core::Error> {
        match self {
            Windows::Core(m) => m.push(frame, sink),
            Windows::Clarabel(m) => m.push(frame, sink),
        }
    }

    fn finish(&mut self, sink: &mut impl FnMut(&FrameResult<'_>)) {
        match self {
            Windows::Core(m) => m.finish(sink),
            Windows::Clarabel(m) => m.finish(sink),
        }
    }

    fn stats(&self) -> MarchStats {
        match self {
            Windows::Core(m) => *m.stats(),
            Windows::Clarabel(m) => *m.stats(),
        }
    }
}

/// The reaction table's GH columns (a model with a glenoid): the GH force's
/// magnitude, compressive and four shear components (N), and the four
/// shear-to-compression ratios.
pub const GH_COLUMNS: [&str; 10] = [
    "gh_magnitude",
    "gh_normal",
    "gh_anterior",
    "gh_posterior",
    "gh_superior",
    "gh_inferior",
    "gh_ratio_anterior",
    "gh_ratio_posterior",
    "gh_ratio_superior",
    "gh_ratio_inferior",
];

/// The reaction table's last columns: each frame's window status,
/// iterations and window index.
pub const FRAME_COLUMNS: [&str; 3] = ["status", "iterations", "window"];

/// The output tables' labels: activations, excitations, muscle forces (a
/// column per bundle), reactions.
fn table_labels(problem: &Problem) -> [(&'static str, Vec<String>); 4] {
    let reactions = problem
        .reaction_labels
        .iter()
        .cloned()
        .chain(
            problem
                .gh
                .map_or(&[][..], |_| &GH_COLUMNS[..])
                .iter()
                .chain(&FRAME_COLUMNS)
                .map(|c| c.to_string()),
        )
        .collect();
    [
        ("activations", problem.bundle_names.clone()),
        ("excitations", problem.bundle_names.clone()),
        ("muscle_forces", problem.bundle_names.clone()),
        ("reactions", reactions),
    ]
}

/// What the run keeps of its frames as they come out: the tables' writers,
/// the summary's running totals and the plots' data.
struct Sink {
    tables: Vec<TableWriter>,
    /// The first write error; the run stops at it.
    error: Option<String>,
    row: Vec<f64>,
    reserve_columns: usize,
    peak_gh: f64,
    frames_using_reserves: usize,
    peak_reserve: f64,
    /// Time of the first and last frame written, s.
    span: Option<(f64, f64)>,
    /// The elevations of the frames pushed and not yet written (at most a
    /// window and a frame of look-ahead).
    elevations: VecDeque<Option<f64>>,
    plots: Option<PlotData>,
}

impl Sink {
    fn new(tables: Vec<TableWriter>, problem: &Problem, plots: Option<PlotData>) -> Sink {
        Sink {
            tables,
            error: None,
            row: Vec::new(),
            reserve_columns: problem.reserve_columns,
            peak_gh: 0.0,
            frames_using_reserves: 0,
            peak_reserve: 0.0,
            span: None,
            elevations: VecDeque::new(),
            plots,
        }
    }

    /// Commits the tables, writes the plots (not for an interrupted run:
    /// no plots of part of a motion) and `summary.json`.
    fn write(
        self,
        opts: &SolveOptions,
        input: &Located,
        problem: &Problem,
        summary: &Summary,
    ) -> Result<(), String> {
        for t in self.tables {
            t.commit()?;
        }
        let json = summary_json(opts, input, summary);
        if let (Some(plots), false) = (self.plots, summary.interrupted) {
            plots.write(&opts.out, &problem.bundle_names)?;
        }
        write_atomic(
            &opts.out.join("summary.json"),
            &(serde_json::to_string_pretty(&json).map_err(|e| e.to_string())? + "\n"),
        )
    }

    fn take(&mut self, r: &FrameResult<'_>) {
        let first = r.activations.len() - self.reserve_columns;
        if r.activations[first..].iter().any(|a| *a > 1e-3) {
            self.frames_using_reserves += 1;
        }
        for f in &r.muscle_forces[first..] {
            self.peak_reserve = self.peak_reserve.max(f.abs());
        }
        self.row.clear();
        self.row.extend_from_slice(r.reactions);
        if let Some(g) = r.gh {
            self.peak_gh = self.peak_gh.max(g.magnitude);
            self.row.extend([g.magnitude, g.normal]);
            self.row.extend(g.shear);
            self.row.extend(g.ratios);
        }
        let status = if r.status == SolveStatus::Solved {
            0.0
        } else {
            1.0
        };
        self.row
            .extend([status, r.iterations as f64, r.window as f64]);
        let rows = [r.activations, r.excitations, r.muscle_forces, &self.row];
        for (t, row) in self.tables.iter_mut().zip(rows) {
            if let Err(e) = t.push(r.time, row) {
                self.error.get_or_insert(e);
            }
        }
        self.span = Some((self.span.map_or(r.time, |s| s.0), r.time));
        let elevation = self.elevations.pop_front().flatten();
        if let Some(p) = &mut self.plots {
            p.take(r, elevation);
        }
    }
}

/// The bundles drawn in `bundle_forces`: the four with the largest peak
/// force.
const PLOTTED_BUNDLES: usize = 4;

/// Recordings of up to this many frames are drawn from every frame (the
/// default's 701 frames); longer ones from what the charts need, in memory
/// that does not grow with the recording: the force lines as envelopes of
/// this many buckets (see [`Envelope`]), the GH curve binned by elevation
/// (see [`GhCurve`]). The charts are 960 pixels wide.
const PLOT_BUCKETS: usize = 1000;

/// Width of an elevation bin of the GH curve of a long recording, deg.
const ELEVATION_BIN_DEG: f64 = 0.5;

/// The GH force against humeral elevation, raising and lowering.
enum GhCurve {
    /// Every frame's `(elevation (deg), GH force (N))`: raising up to the
    /// (last) highest elevation, lowering from it (recordings of at most
    /// [`PLOT_BUCKETS`] frames).
    Every(Vec<(f64, f64)>),
    /// Longer recordings (many cycles): the mean GH force per
    /// [`ELEVATION_BIN_DEG`] of elevation, separately for the frames whose
    /// elevation rose and fell since the frame before (a frame of equal
    /// elevation goes with the one before; the first frame rises): an
    /// elevation bin's `(Σ force, frames)`, keyed by `floor(el / width)`.
    Binned {
        raising: BTreeMap<i64, (f64, usize)>,
        lowering: BTreeMap<i64, (f64, usize)>,
        last: Option<(f64, bool)>,
    },
}

impl GhCurve {
    fn push(&mut self, el: f64, force: f64) {
        match self {
            GhCurve::Every(points) => points.push((el, force)),
            GhCurve::Binned {
                raising,
                lowering,
                last,
            } => {
                let rising = match *last {
                    Some((prev, r)) if el == prev => r,
                    Some((prev, _)) => el > prev,
                    None => true,
                };
                *last = Some((el, rising));
                let bins = if rising { raising } else { lowering };
                let bin = bins
                    .entry((el / ELEVATION_BIN_DEG).floor() as i64)
                    .or_insert((0.0, 0));
                bin.0 += force;
                bin.1 += 1;
            }
        }
    }

    /// The raising and the lowering line.
    fn lines(self) -> [Vec<(f64, f64)>; 2] {
        match self {
            GhCurve::Every(el) => {
                // max_by gives the last of equal maxima
                let top = (0..el.len())
                    .max_by(|a, b| el[*a].0.total_cmp(&el[*b].0))
                    .unwrap_or(0);
                let lowering = el.get(top..).unwrap_or_default().to_vec();
                let mut raising = el;
                raising.truncate(top + 1);
                [raising, lowering]
            }
            GhCurve::Binned {
                raising, lowering, ..
            } => {
                let mean = |(k, (sum, count)): (&i64, &(f64, usize))| {
                    ((*k as f64 + 0.5) * ELEVATION_BIN_DEG, sum / *count as f64)
                };
                [
                    raising.iter().map(mean).collect(),
                    lowering.iter().rev().map(mean).collect(),
                ]
            }
        }
    }
}

/// What the plots need, gathered frame by frame in memory that does not
/// grow with the recording: per-bundle peaks, the force lines (envelopes
/// for long recordings), the GH curve and the heat map's columns.
struct PlotData {
    /// `None` without a glenoid, or once a frame has no elevation.
    gh: Option<GhCurve>,
    /// Per bundle: its largest force (N) and its force against time.
    peaks: Vec<f64>,
    forces: Vec<Envelope>,
    /// Per bundle: the SO run's force against time, with activation
    /// dynamics on.
    without: Option<Vec<Envelope>>,
    heat: HeatmapBins,
}

impl PlotData {
    fn new(problem: &Problem, frames: usize, without: bool) -> PlotData {
        let nb = problem.bundle_names.len();
        let lines = || {
            (0..nb)
                .map(|_| Envelope::new(frames, PLOT_BUCKETS))
                .collect()
        };
        PlotData {
            gh: problem.gh.map(|_| {
                if frames <= PLOT_BUCKETS {
                    GhCurve::Every(Vec::with_capacity(frames))
                } else {
                    GhCurve::Binned {
                        raising: BTreeMap::new(),
                        lowering: BTreeMap::new(),
                        last: None,
                    }
                }
            }),
            peaks: vec![0.0; nb],
            forces: lines(),
            without: without.then(lines),
            heat: HeatmapBins::new(nb, frames, 240),
        }
    }

    fn take(&mut self, r: &FrameResult<'_>, elevation: Option<f64>) {
        match (elevation, r.gh, &mut self.gh) {
            (Some(el), Some(g), Some(curve)) => curve.push(el, g.magnitude),
            _ => self.gh = None,
        }
        for (b, f) in r.muscle_forces.iter().enumerate() {
            self.peaks[b] = self.peaks[b].max(*f);
            self.forces[b].push(r.time, *f);
        }
        self.heat.push(r.time, r.activations);
    }

    fn take_without(&mut self, r: &FrameResult<'_>) {
        if let Some(w) = &mut self.without {
            for (b, f) in r.muscle_forces.iter().enumerate() {
                w[b].push(r.time, *f);
            }
        }
    }

    /// `gh_elevation` (GH force against humeral elevation, the paper's
    /// Fig. 5; when the model has a glenoid), `bundle_forces` (the most
    /// loaded bundles against time, dashed without activation dynamics:
    /// Fig. 6) and `activations` (heat map, bundles × time), each `.svg`
    /// and `.png`.
    fn write(self, dir: &Path, names: &[String]) -> Result<(), String> {
        use crate::formats::plot::{lines, lines_and_bands, Band, Line};
        if let Some(curve) = self.gh {
            let [raising, lowering] = curve.lines();
            let plot = lines(
                "Glenohumeral reaction force",
                "humeral elevation (deg)",
                "GH force (N)",
                &[
                    Line {
                        name: "raising".into(),
                        points: raising,
                        colour: 0,
                        dashed: false,
                    },
                    Line {
                        name: "lowering".into(),
                        points: lowering,
                        colour: 1,
                        dashed: true,
                    },
                ],
            )?;
            plot.write(dir, "gh_elevation")?;
        }
        let peaks = &self.peaks;
        let mut order: Vec<usize> = (0..peaks.len()).collect();
        order.sort_by(|a, b| peaks[*b].total_cmp(&peaks[*a]));
        order.truncate(PLOTTED_BUNDLES);
        let mut forces: Vec<Option<Envelope>> = self.forces.into_iter().map(Some).collect();
        let mut without: Option<Vec<Option<Envelope>>> =
            self.without.map(|w| w.into_iter().map(Some).collect());
        let (mut drawn, mut bands) = (Vec::new(), Vec::new());
        let mut add = |name: String, line: Option<Envelope>, colour: usize, dashed: bool| {
            match line.map(Envelope::finish) {
                Some(Trace::Line(points)) => drawn.push(Line {
                    name,
                    points,
                    colour,
                    dashed,
                }),
                // long recordings: envelopes, solid, the SO one paler
                Some(Trace::Band { upper, lower }) => bands.push(Band {
                    name,
                    upper,
                    lower,
                    colour,
                    opacity: if dashed { 0.35 } else { 1.0 },
                }),
                None => {}
            }
        };
        for (k, &b) in order.iter().enumerate() {
            let name = &names[b];
            let with = if without.is_some() {
                format!("{name}, with activation dynamics")
            } else {
                name.clone()
            };
            add(with, forces[b].take(), k, false);
            if let Some(w) = &mut without {
                add(format!("{name}, without (SO)"), w[b].take(), k, true);
            }
        }
        lines_and_bands("Muscle forces", "time (s)", "force (N)", &drawn, &bands)?
            .write(dir, "bundle_forces")?;
        self.heat
            .plot("Activations", names)?
            .write(dir, "activations")
    }
}

/// `e`, and that the run wrote nothing.
fn nothing_written(e: String) -> String {
    format!("{e}; nothing written")
}

/// The march of [`run`] into `opts.out` (which exists).
fn march(
    opts: &SolveOptions,
    input: &Located,
    problem: &Problem,
    mut stream: FrameStream,
    criterion: Criterion,
    (method, name): (Method, &str),
) -> Result<Summary, String> {
    let n = stream.len();
    let tables = table_labels(problem)
        .into_iter()
        .map(|(table, labels)| TableWriter::create(&opts.out, table, labels, n))
        .collect::<Result<Vec<_>, _>>()?;
    // the windows' solver: the core, or clarabel (the reference); only the
    // one used is built. EID with activation dynamics keeps its factors
    // and window data in a temporary file unless told otherwise
    let on_disk = !opts.clarabel
        && opts.method == MethodKind::Eid
        && method.activation_dynamics.is_some()
        && opts.store == StoreKind::Disk;
    let mut storage = if opts.clarabel {
        MarchStorage::default()
    } else {
        problem.march_storage(&method, on_disk)?
    };
    let mut reference_ws = Vec::new();
    let mut marcher = if opts.clarabel {
        Windows::Clarabel(problem.reference_marcher(criterion, method, &mut reference_ws)?)
    } else {
        Windows::Core(problem.storage_marcher(criterion, method, &mut storage)?)
    };
    // the plots compare with SO (the same optimum as any method without
    // activation dynamics), solved alongside on the same frames
    let without = opts.plots && method.activation_dynamics.is_some();
    let mut so_ws = if without {
        problem.workspace(&Method::so())
    } else {
        Default::default()
    };
    let mut so = if without {
        Some(problem.marcher(criterion, Method::so(), &mut so_ws)?)
    } else {
        None
    };
    let mut sink = Sink::new(
        tables,
        problem,
        opts.plots.then(|| PlotData::new(problem, n, without)),
    );
    let bar = progress_bar(n, opts.quiet);
    let started = Instant::now();
    let mut solving = Duration::ZERO;
    let mut interrupted = false;
    let mut i = 0;
    while let Some((time, assembled)) = stream
        .next_frame()
        .map_err(|e| prepare_message(e, &input.motion_name))?
    {
        if INTERRUPT.load(std::sync::atomic::Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        let frame = Problem::frame(time, &assembled);
        sink.elevations.push_back(assembled.elevation_deg);
        let t = Instant::now();
        if let Err(e) = marcher.push(&frame, &mut |r| sink.take(r)) {
            // the store's own error says more, once the marcher lets go
            drop(marcher);
            storage.check().map_err(nothing_written)?;
            return Err(format!("{}: frame {i}: {e}", input.motion_name));
        }
        solving += t.elapsed();
        if let Some(so) = so.as_mut() {
            so.push(&frame, &mut |r| {
                if let Some(p) = &mut sink.plots {
                    p.take_without(r);
                }
            })
            .map_err(|e| format!("frame {i}: {e}"))?;
        }
        if let Some(e) = sink.error.take() {
            return Err(e);
        }
        i += 1;
        if started.elapsed().as_secs_f64() > 1.0 {
            bar.set_position(i as u64);
        }
    }
    if !interrupted {
        let t = Instant::now();
        marcher.finish(&mut |r| sink.take(r));
        solving += t.elapsed();
        if let Some(so) = so.as_mut() {
            so.finish(&mut |r| {
                if let Some(p) = &mut sink.plots {
                    p.take_without(r);
                }
            });
        }
        if let Some(e) = sink.error.take() {
            return Err(e);
        }
    }
    bar.finish_and_clear();
    let wall = solving.as_secs_f64();
    let stats = marcher.stats();
    // the solvers' memory goes back before the plots are drawn, so that
    // the two do not add up (EID's workspace is most of a run's peak)
    drop((marcher, so));
    // a failing store ends its windows NumericalError: say why, and write
    // nothing
    storage.check().map_err(nothing_written)?;
    drop((storage, so_ws, reference_ws));
    if stats.frames == 0 {
        return Err("interrupted before the first window was solved; nothing written".into());
    }
    let duration = sink.span.map_or(0.0, |(a, b)| b - a);
    let summary = Summary {
        method: name.into(),
        criterion: criterion_name(criterion).into(),
        activation_dynamics: method.activation_dynamics.is_some(),
        window: method.window,
        step: method.step,
        frames: stats.frames,
        windows: stats.windows,
        total_cost: stats.cost,
        max_iterations: stats.max_iterations,
        active_set_windows: stats.active_set_windows,
        infeasible_frames: stats.failed_frames,
        wall_seconds: wall,
        realtime_factor: if wall > 0.0 {
            duration / wall
        } else {
            f64::INFINITY
        },
        peak_gh_force_n: sink.peak_gh,
        interrupted,
        frames_using_reserves: sink.frames_using_reserves,
        peak_reserve_torque_nm: sink.peak_reserve,
        forces: ForceReport::new(&input.model, opts.force_model, opts.tendon),
    };
    sink.write(opts, input, problem, &summary)?;
    Ok(summary)
}

/// Sets every muscle's lower activation bound to `a` (`--min-activation`).
///
/// # Errors
/// `a` is not in `[0, 1]`, or above a muscle's upper bound.
fn set_min_activation(model: &mut crate::formats::model::ModelFile, a: f64) -> Result<(), String> {
    if !(0.0..=1.0).contains(&a) {
        return Err(format!("--min-activation must be in [0, 1], got {a}"));
    }
    for b in model.muscle.iter_mut().flat_map(|m| &mut m.bundle) {
        let (_, hi) = b.control_bounds();
        if a > hi {
            return Err(format!(
                "--min-activation {a} is above bundle `{}`'s max_control {hi}",
                b.name.get_ref()
            ));
        }
        b.min_control = Some(toml::Spanned::new(0..0, a));
    }
    Ok(())
}

/// The criterion's name in the summary.
fn criterion_name(criterion: Criterion) -> &'static str {
    match criterion {
        Criterion::J1 { .. } => "j1",
        Criterion::J2 => "j2",
        Criterion::SumSquares => "sumsq",
    }
}

/// Progress on stderr: drawn only on a terminal, and only once the run
/// has taken a second (the march sets the position only then).
fn progress_bar(frames: usize, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::with_draw_target(
            Some(frames as u64),
            indicatif::ProgressDrawTarget::stderr_with_hz(4),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} {wide_bar} {pos}/{len} frames, {per_sec}, {eta} left",
        ) {
            b.set_style(style);
        }
        b
    }
}

/// `summary.json`: the run's [`Summary`] and the options that shaped it.
fn summary_json(opts: &SolveOptions, input: &Located, summary: &Summary) -> serde_json::Value {
    let mut json = serde_json::json!({
        "method": summary.method,
        "criterion": summary.criterion,
        "activation_dynamics": summary.activation_dynamics,
        "window": summary.window,
        "step": summary.step,
        "frames": summary.frames,
        "windows": summary.windows,
        "total_cost": summary.total_cost,
        "max_iterations": summary.max_iterations,
        "infeasible_frames": summary.infeasible_frames,
        "wall_seconds": summary.wall_seconds,
        "realtime_factor": summary.realtime_factor,
        "peak_gh_force_n": summary.peak_gh_force_n,
        "interrupted": summary.interrupted,
        "solver": if opts.clarabel { "clarabel" } else { "core" },
        "reserves_nm": opts.reserves,
        "muscle_model": summary.forces.muscle_model,
        "tendon": summary.forces.tendon,
        "passive_force": summary.forces.passive_force,
        "muscles": {
            "count": summary.forces.muscles,
            "curves": summary.forces.curves.iter().map(|(n, k)| (n.to_string(), serde_json::json!(k))).collect::<serde_json::Map<_, _>>(),
            "min_activation": summary.forces.activation_range.0,
            "max_activation": summary.forces.activation_range.1,
            "bounded": summary.forces.bounded_muscles,
            "equilibrium_tendons": summary.forces.equilibrium_tendons,
        },
        "cutoff_hz": opts.cutoff_hz,
        "derivatives": format!("{:?}", opts.derivatives).to_lowercase(),
        "speeds": if opts.mobility_speeds { "mobilizers" } else { "rates" },
        "frames_using_reserves": summary.frames_using_reserves,
        "peak_reserve_torque_nm": summary.peak_reserve_torque_nm,
        "model": input.model_name,
        "motion": input.motion_name,
    });
    // only where the active-set method ran: the other runs keep their
    // summary as it was
    if summary.active_set_windows > 0 {
        json["active_set_windows"] = serde_json::json!(summary.active_set_windows);
    }
    // only with a sidecar: runs without keep their summary as it was
    if let Some(p) = &opts.glenoid {
        json["glenoid_file"] = serde_json::json!(p.display().to_string());
    }
    // only with actuators: runs without keep their summary as it was
    if !input.model.actuator.is_empty() {
        json["actuators"] = input
            .model
            .actuator
            .iter()
            .map(|a| {
                let (lo, hi) = a.control_bounds();
                serde_json::json!({
                    "name": a.name.get_ref(),
                    "kind": format!("{:?}", a.kind.get_ref()).to_lowercase(),
                    "optimal_force": a.optimal_force(),
                    "min_control": lo.is_finite().then_some(lo),
                    "max_control": hi.is_finite().then_some(hi),
                })
            })
            .collect();
        json["actuators_file"] =
            serde_json::json!(opts.actuators.as_ref().map(|p| p.display().to_string()));
    }
    // only with passive generalized forces (on the right-hand side)
    if !input.model.coordinate_force.is_empty() {
        json["coordinate_forces"] = input
            .model
            .coordinate_force
            .iter()
            .map(|c| {
                serde_json::json!({
                    "name": c.name.get_ref(),
                    "kind": format!("{:?}", c.kind.get_ref()).to_lowercase(),
                    "coordinate": c.coordinate.get_ref(),
                })
            })
            .collect();
    }
    // only with ligaments, point springs or bushings (on the right-hand side)
    let m = &input.model;
    if !m.ligament.is_empty() || !m.point_spring.is_empty() || !m.bushing.is_empty() {
        let named = |name: &String, kind: &str| serde_json::json!({"name": name, "kind": kind});
        json["path_forces"] = m
            .ligament
            .iter()
            .map(|l| named(l.name.get_ref(), "ligament"))
            .chain(
                m.point_spring
                    .iter()
                    .map(|p| named(p.name.get_ref(), "point_spring")),
            )
            .chain(m.bushing.iter().map(|b| named(b.name.get_ref(), "bushing")))
            .collect();
    }
    json
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--min-activation` sets every bundle's lower bound, and refuses a
    /// value outside [0, 1] or above a bundle's upper bound, naming it.
    #[test]
    fn min_activation_sets_every_lower_bound_or_says_why_not() {
        let (mut model, _) = crate::formats::default_model::load().unwrap();
        set_min_activation(&mut model, 0.02).unwrap();
        let bounds: Vec<(f64, f64)> = model
            .muscle
            .iter()
            .flat_map(|m| &m.bundle)
            .map(|b| b.control_bounds())
            .collect();
        assert_eq!(bounds.len(), 74);
        assert!(bounds.iter().all(|&b| b == (0.02, 1.0)));
        for bad in [-0.1, 1.5, f64::NAN] {
            let e = set_min_activation(&mut model, bad).unwrap_err();
            assert!(e.contains("--min-activation must be in [0, 1]"), "{e}");
        }
        let first = &mut model.muscle[0].bundle[0];
        first.max_control = Some(toml::Spanned::new(0..0, 0.5));
        let name = first.name.get_ref().clone();
        let e = set_min_activation(&mut model, 0.6).unwrap_err();
        assert!(e.contains(&name) && e.contains("max_control 0.5"), "{e}");
    }
}
