//! `wmido solve`.

use std::path::PathBuf;
use std::sync::atomic::Ordering;

use clap::ValueEnum;
use wmido::biomech::assembly::{ForceModel, Tendon};
use wmido::pipeline::solve::{
    run as run_solve, ForceReport, MethodKind, SolveOptions, StoreKind, Summary, DEFAULT_STEP,
    DEFAULT_WINDOW, INTERRUPT,
};
use wmido_core::Criterion;

use crate::args::{note_ignored, parse_cutoff, Cutoff, DerivativesArg, Input};
use crate::{out, Error};

/// Solve a recording for muscle and joint reaction forces (WMIDO, SO, MSO or
/// EID).
///
/// Writes activations, excitations, muscle forces and joint reactions into
/// --out (.sto and .csv), with summary.json and plots.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: Input,
    /// Method.
    #[arg(long, value_enum, default_value = "wmido")]
    method: MethodArg,
    /// WMIDO window length k, frames (--method wmido only; the others
    /// ignore it) [default: 10].
    #[arg(long)]
    window: Option<usize>,
    /// WMIDO step l, frames kept per window, 1 <= l <= k (--method wmido
    /// only; the others ignore it) [default: 5].
    #[arg(long)]
    step: Option<usize>,
    /// Criterion [default: the model's].
    #[arg(long, value_enum)]
    criterion: Option<CriterionArg>,
    /// Activation dynamics between frames (eid and wmido; so has none, mso
    /// always has it) [default: on].
    #[arg(long, value_enum)]
    activation_dynamics: Option<OnOff>,
    /// Output folder.
    #[arg(long, default_value = "wmido-out")]
    out: PathBuf,
    /// Plots (SVG and PNG): GH force against humeral elevation, the most
    /// loaded bundles' forces with and without activation dynamics, an
    /// activation heat map.
    #[arg(long, value_enum, default_value = "on")]
    plots: OnOff,
    /// Window solver: the core, or clarabel 0.11 (the reference, for
    /// checking; the same pipeline otherwise).
    #[arg(long, value_enum, default_value = "core")]
    solver: SolverArg,
    /// Reserve actuators, one per rotational degree of freedom of each
    /// joint, of this strength (N·m at full activation) and a cost far
    /// above any muscle's, so that every frame is feasible; reported as
    /// `reserve_*` columns and in summary.json [default: none].
    #[arg(long, value_name = "NM")]
    reserves: Option<f64>,
    /// Muscle force model (ideal and physiological reproduce OpenSim's
    /// static optimization; use them with --criterion sumsq).
    #[arg(long, value_enum, default_value = "hill")]
    muscle_model: MuscleModelArg,
    /// Low-pass cut-off of the coordinates (3rd-order Butterworth,
    /// forward and backward after odd padding), Hz, or `off`.
    #[arg(long, value_parser = parse_cutoff, default_value = "6")]
    cutoff_hz: Cutoff,
    /// How speeds and accelerations are taken from the coordinates.
    #[arg(long, value_enum, default_value = "differences")]
    derivatives: DerivativesArg,
    /// Print nothing but errors (no progress, no summary line, no notes).
    #[arg(long)]
    quiet: bool,
    /// OpenSim ExternalLoads file (.xml, 4.x) whose forces act on the
    /// model's bodies (on the Newton–Euler rows' right-hand side); its
    /// data file is found beside it.
    #[arg(long, value_name = "FILE")]
    external_loads: Option<PathBuf>,
    /// An OpenSim actuator file (as OpenSim's `force_set_files`: a
    /// `ForceSet` of CoordinateActuator, TorqueActuator and PointActuator)
    /// whose actuators are added to the model's: one column each, control
    /// in [min_control, max_control] (default unbounded), force = control ·
    /// optimal_force, in Σ a² as a muscle's activation.
    #[arg(long, value_name = "FILE")]
    actuators: Option<PathBuf>,
    /// Tendons: rigid (OpenSim's static optimization), or equilibrium: a
    /// Millard muscle whose tendon the model says is compliant takes, at
    /// each frame, the fibre length of its static equilibrium at its
    /// default_activation (a state independent of the solved activation,
    /// so the force stays linear in it); the others stay rigid.
    #[arg(long, value_enum, default_value = "rigid")]
    tendon: TendonArg,
    /// A glenoid sidecar (TOML: the GH joint, the glenoid axes in the
    /// scapula's body frame, the joint's parent frame or an ISB frame of
    /// .osim markers, four rim thresholds; see models/thoracoscapular/)
    /// giving the model GH stability rows and outputs, in place of its own
    /// [glenoid] if it has one.
    #[arg(long, value_name = "FILE")]
    glenoid: Option<PathBuf>,
    /// Every muscle's lower activation bound, in [0, 1], in place of its
    /// min_control (OpenSim 4.6 gives Millard and Thelen muscles without
    /// one 0.01, the floor its forward simulations with elastic tendons
    /// need; wmido's inverse methods need none) [default: each muscle's].
    #[arg(long, value_name = "A")]
    min_activation: Option<f64>,
    /// Speeds: the coordinates' rates (what OpenSim's tools take from a
    /// coordinates file), or the mobilizers' speeds (angular velocities of
    /// ball and free joints and of the scapulothoracic joint's ellipsoid
    /// motion, u = N(q)⁻¹ q̇: with the thoracoscapular model's AC
    /// constraint only these meet the constraint's velocity equation).
    #[arg(long, value_enum, default_value = "rates")]
    speeds: SpeedsArg,
    /// Where EID with activation dynamics keeps the bulk of its one
    /// window, the whole recording: the Riccati factors and the window
    /// QP's per-frame data (111 KB a frame for the default model): an
    /// anonymous temporary file (read back in order, so the page cache
    /// serves it), or memory. The same results, bit for bit; the other
    /// methods ignore it.
    /// [default: disk]
    #[arg(long, value_enum)]
    store: Option<StoreArg>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum StoreArg {
    /// An anonymous temporary file: memory does not grow with them.
    Disk,
    /// In memory.
    Memory,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SpeedsArg {
    /// The coordinates' rates q̇.
    Rates,
    /// The mobilizers' speeds u = N(q)⁻¹ q̇.
    Mobilizers,
}

#[derive(Clone, Copy, ValueEnum)]
enum TendonArg {
    /// Every tendon rigid.
    Rigid,
    /// Compliant Millard tendons in equilibrium at default_activation.
    Equilibrium,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MethodArg {
    /// Static optimization, frame by frame.
    So,
    /// Modified SO: frame by frame with activation dynamics.
    Mso,
    /// Extended inverse dynamics: the whole recording at once.
    Eid,
    /// Window moving inverse dynamics optimization.
    Wmido,
}

#[derive(Clone, Copy, ValueEnum)]
enum CriterionArg {
    /// Praagman-type energy with the model's weights.
    J1,
    /// Integral effort Σ V ∫ a² dt.
    J2,
    /// Σ a² (OpenSim's static optimization).
    Sumsq,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OnOff {
    /// On.
    On,
    /// Off.
    Off,
}

#[derive(Clone, Copy, ValueEnum)]
enum SolverArg {
    /// wmido's structured interior-point core.
    Core,
    /// clarabel 0.11, each window built fresh.
    Clarabel,
}

#[derive(Clone, Copy, ValueEnum)]
enum MuscleModelArg {
    /// Hill: a·F0·f_L·f_V·cos α plus the passive force (De Groote curves;
    /// an OpenSim Millard or De Groote muscle its own).
    Hill,
    /// OpenSim's ideal force generators: a·F0, no passive force.
    Ideal,
    /// OpenSim static optimization with muscle physiology: a·F0·f_L·f_V·cos α
    /// with each muscle's own curves (Thelen 2003, Millard 2012, De Groote
    /// 2016 as OpenSim computes them), rigid tendon, no passive force.
    Physiological,
}

/// Runs `wmido solve`.
pub fn run(a: Args) -> Result<(), Error> {
    let quiet = a.quiet;
    let opts = options(a)?;
    // Ctrl-C stops the march between windows; what was solved is then
    // written completely (a second Ctrl-C changes nothing)
    if let Err(e) = ctrlc::set_handler(|| INTERRUPT.store(true, Ordering::Relaxed)) {
        wmido::note!("wmido solve: cannot handle Ctrl-C ({e}); an interrupt will lose the run");
    }
    let s = run_solve(&opts).map_err(|e| {
        if INTERRUPT.load(Ordering::Relaxed) {
            Error::interrupted(e)
        } else {
            Error::usage(e)
        }
    })?;
    if !quiet {
        out!("{}", summary_line(&s));
        out!("wrote {}", opts.out.display());
    }
    if s.interrupted {
        return Err(Error::interrupted(format!(
            "interrupted: wrote the {} frames solved",
            s.frames
        )));
    }
    Ok(())
}

/// The library's options from the arguments; options the method does not
/// use are noted on stderr (unless `--quiet`) and ignored.
pub(crate) fn options(a: Args) -> Result<SolveOptions, Error> {
    let method = match a.method {
        MethodArg::So => MethodKind::So,
        MethodArg::Mso => MethodKind::Mso,
        MethodArg::Eid => MethodKind::Eid,
        MethodArg::Wmido => MethodKind::Wmido,
    };
    let (window, step) = (
        a.window.unwrap_or(DEFAULT_WINDOW),
        a.step.unwrap_or(DEFAULT_STEP),
    );
    let name = format!("{method:?}").to_lowercase();
    if method == MethodKind::Wmido && (step == 0 || window == 0 || step > window) {
        return Err(Error::usage(format!(
            "need 1 <= --step <= --window (got step {step}, window {window})"
        )));
    }
    if !a.quiet {
        let wmido = method == MethodKind::Wmido;
        let frame_by_frame = matches!(method, MethodKind::So | MethodKind::Mso);
        note_ignored(
            "solve",
            &[
                (!wmido && a.window.is_some(), "--window"),
                (!wmido && a.step.is_some(), "--step"),
                (
                    frame_by_frame && a.activation_dynamics.is_some(),
                    "--activation-dynamics",
                ),
                (method != MethodKind::Eid && a.store.is_some(), "--store"),
            ],
            &format!("--method {name} does not use it"),
        );
        if method == MethodKind::Eid && a.store.is_some() {
            let why = if a.activation_dynamics == Some(OnOff::Off) {
                Some("EID without activation dynamics solves frame by frame")
            } else if matches!(a.solver, SolverArg::Clarabel) {
                Some("--solver clarabel keeps its own data")
            } else {
                None
            };
            if let Some(why) = why {
                note_ignored("solve", &[(true, "--store")], why);
            }
        }
    }
    Ok(SolveOptions {
        model: a.input.model,
        motion: a.input.motion,
        method,
        window,
        step,
        criterion: a.criterion.and_then(|c| match c {
            CriterionArg::J1 => None,
            CriterionArg::J2 => Some(Criterion::J2),
            CriterionArg::Sumsq => Some(Criterion::SumSquares),
        }),
        want_j1: matches!(a.criterion, Some(CriterionArg::J1)),
        activation_dynamics: a.activation_dynamics != Some(OnOff::Off),
        out: a.out,
        quiet: a.quiet,
        plots: a.plots == OnOff::On,
        clarabel: matches!(a.solver, SolverArg::Clarabel),
        reserves: a.reserves,
        force_model: match a.muscle_model {
            MuscleModelArg::Hill => ForceModel::Hill,
            MuscleModelArg::Ideal => ForceModel::Ideal,
            MuscleModelArg::Physiological => ForceModel::Physiological,
        },
        cutoff_hz: a.cutoff_hz.0,
        derivatives: a.derivatives.into(),
        external_loads: a.external_loads,
        actuators: a.actuators,
        tendon: match a.tendon {
            TendonArg::Rigid => Tendon::Rigid,
            TendonArg::Equilibrium => Tendon::Equilibrium,
        },
        glenoid: a.glenoid,
        min_activation: a.min_activation,
        mobility_speeds: a.speeds == SpeedsArg::Mobilizers,
        store: match a.store {
            Some(StoreArg::Disk) | None => StoreKind::Disk,
            Some(StoreArg::Memory) => StoreKind::Memory,
        },
    })
}

/// The one line a run prints on stdout.
fn summary_line(s: &Summary) -> String {
    format!(
        "{} ({}, k = {}, l = {}, activation dynamics {}): {} frames in {} windows, total cost {:.6e}, max iterations {}, infeasible frames {}, {:.2} s wall, {:.1}x real time{}{}",
        s.method,
        s.criterion,
        s.window,
        s.step,
        if s.activation_dynamics { "on" } else { "off" },
        s.frames,
        s.windows,
        s.total_cost,
        s.max_iterations,
        s.infeasible_frames,
        s.wall_seconds,
        s.realtime_factor,
        if s.peak_gh_force_n > 0.0 {
            format!(", peak GH force {:.1} N", s.peak_gh_force_n)
        } else {
            String::new()
        },
        forces_line(&s.forces),
    )
}

/// The muscles and actuators as solved, for the one-line summary:
/// `; 74 bundles (hill, degroote2016 74; rigid tendon, passive force;
/// activation in [0, 1]), 3 actuators (coordinate 2, point 1)`.
fn forces_line(f: &ForceReport) -> String {
    let list = |l: &[(&str, usize)]| {
        l.iter()
            .map(|(n, k)| format!("{n} {k}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // the ideal model's curves are "ideal": not said twice
    let curves = match f.curves.as_slice() {
        [("ideal", _)] => String::new(),
        c => format!(", {}", list(c)),
    };
    let tendon = match f.tendon {
        "equilibrium" => format!(
            "{} tendons in equilibrium, {} rigid",
            f.equilibrium_tendons,
            f.muscles - f.equilibrium_tendons
        ),
        t => format!("{t} tendon"),
    };
    let mut line = format!(
        "; {} bundles ({}{}; {}, {}; activation in [{}, {}])",
        f.muscles,
        f.muscle_model,
        curves,
        tendon,
        if f.passive_force {
            "passive force"
        } else {
            "no passive force"
        },
        f.activation_range.0,
        f.activation_range.1,
    );
    if !f.actuators.is_empty() {
        let n: usize = f.actuators.iter().map(|(_, k)| k).sum();
        line += &format!(", {n} actuators ({})", list(&f.actuators));
    }
    line
}
