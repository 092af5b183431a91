//! The `wmido` command line.

use std::process::ExitCode;

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use wmido::assembly::ForceModel;
use wmido::smoothing::Derivatives;
use wmido::solve::{run, MethodKind, SolveOptions};
use wmido::verify::verify_windows;
use wmido_core::Criterion;

/// `println!` that ignores a closed stdout (`wmido solve | head -1` must not
/// panic): the results are in the files, the line is a courtesy.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// Muscle and joint reaction forces from recorded motion: WMIDO, SO and EID
/// on one allocation-free interior-point core.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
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

#[derive(Clone, Copy, ValueEnum)]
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
    /// Hill: a·F0·f_L·f_V·cos α plus the passive force (De Groote curves).
    Hill,
    /// OpenSim's ideal force generators: a·F0, no passive force.
    Ideal,
    /// OpenSim static optimization with muscle physiology: a·F0·f_L·f_V·cos α
    /// with each muscle's Thelen 2003 curves, rigid tendon, no passive force.
    Physiological,
}

#[derive(Clone, Copy, ValueEnum)]
enum DerivativesArg {
    /// Three-point finite differences.
    Differences,
    /// The interpolating natural quintic spline's derivatives (OpenSim's).
    Spline,
}

impl From<DerivativesArg> for Derivatives {
    fn from(d: DerivativesArg) -> Self {
        match d {
            DerivativesArg::Differences => Derivatives::Differences,
            DerivativesArg::Spline => Derivatives::QuinticSpline,
        }
    }
}

/// `--cutoff-hz`: a positive frequency, or `off` (`None`).
#[derive(Clone, Copy)]
struct Cutoff(Option<f64>);

fn parse_cutoff(s: &str) -> Result<Cutoff, String> {
    if s.eq_ignore_ascii_case("off") {
        return Ok(Cutoff(None));
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(Cutoff(Some(v))),
        _ => Err(format!(
            "expected a positive frequency in Hz or `off`, got `{s}`"
        )),
    }
}

#[derive(Subcommand)]
enum Command {
    /// Solve a recording: activations, excitations, muscle forces and joint
    /// reactions into --out (.sto and .csv) with summary.json.
    Solve {
        /// Model file, or a folder holding one model and its default motion
        /// (e.g. models/arm2d) [default: the embedded upper-limb model and
        /// its 701-frame abduction].
        #[arg(long)]
        model: Option<PathBuf>,
        /// Motion file (.mot, .sto or .csv) [default: the model's own motion].
        #[arg(long)]
        motion: Option<PathBuf>,
        /// Method.
        #[arg(long, value_enum, default_value = "wmido")]
        method: MethodArg,
        /// WMIDO window length k, frames.
        #[arg(long, default_value_t = 10)]
        window: usize,
        /// WMIDO step l, frames kept per window (1 <= l <= k).
        #[arg(long, default_value_t = 5)]
        step: usize,
        /// Criterion [default: the model's].
        #[arg(long, value_enum)]
        criterion: Option<CriterionArg>,
        /// Activation dynamics between frames.
        #[arg(long, value_enum, default_value = "on")]
        activation_dynamics: OnOff,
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
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
    /// Inverse dynamics: the generalized force of every hinge coordinate
    /// (N·m) along a motion, written as inverse_dynamics.sto and .csv
    /// (columns `<coordinate>_moment`, as OpenSim's).
    InverseDynamics {
        /// Model file (.toml, a folder, or an OpenSim .osim) [default: the
        /// embedded upper-limb model, whose spherical joints are refused].
        #[arg(long)]
        model: Option<PathBuf>,
        /// Motion file (.mot, .sto or .csv) [default: the model's own motion].
        #[arg(long)]
        motion: Option<PathBuf>,
        /// Low-pass cut-off of the coordinates, Hz, or `off`.
        #[arg(long, value_parser = parse_cutoff, default_value = "6")]
        cutoff_hz: Cutoff,
        /// How speeds and accelerations are taken (`spline` reproduces
        /// OpenSim's InverseDynamicsTool).
        #[arg(long, value_enum, default_value = "differences")]
        derivatives: DerivativesArg,
        /// Output folder.
        #[arg(long, default_value = "wmido-out")]
        out: PathBuf,
    },
    /// Solve seeded synthetic windows of paper size (21 reactions + 74
    /// activations, 30 equations, 6 inequalities per frame) with the core and
    /// with clarabel, and print the agreement and the time ratio. Exits with
    /// status 1 if they disagree.
    /// The paper's comparisons on a model's default motion: Fig. 4 (SO, EID,
    /// WMIDO without and with activation dynamics, J1 and J2, cost and time
    /// relative to EID) and Fig. 7 (window and step sweeps), printed and
    /// written as fig4.csv and fig7.csv and as bar charts fig4/fig7 (.svg,
    /// .png).
    Compare {
        /// Model file or folder (with its default motion) [default: the
        /// embedded upper-limb model].
        #[arg(long)]
        model: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "wmido-out")]
        out: PathBuf,
    },
    /// Write frames of a model's default motion as Rust source for the
    /// firmware (tests/firmware/src/frames.rs).
    ExportFrames {
        /// Model file or folder (with its default motion) [default: the
        /// embedded upper-limb model].
        #[arg(long)]
        model: Option<PathBuf>,
        /// First frame.
        #[arg(long, default_value_t = 0)]
        first: usize,
        /// Number of frames.
        #[arg(long, default_value_t = 60)]
        count: usize,
        /// WMIDO window k of the exported run (l = min(5, k)).
        #[arg(long, default_value_t = 10)]
        window: usize,
        /// Output Rust file.
        #[arg(long)]
        out: PathBuf,
    },
    Verify {
        /// A model file or folder: compare the core with clarabel on every
        /// window of a WMIDO run (k = 10, l = 5, activation dynamics on) of
        /// its default motion, instead of on synthetic windows.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Seed of the synthetic windows.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Timed repeats per solver and window (the best is reported).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // one line naming the problem (clap's first line), status 2
            let text = e.render().to_string();
            let line = text
                .lines()
                .next()
                .unwrap_or("invalid arguments")
                .trim_start_matches("error: ");
            eprintln!("wmido: {line}");
            return ExitCode::from(2);
        }
    };
    match cli.command {
        Command::Solve {
            model,
            motion,
            method,
            window,
            step,
            criterion,
            activation_dynamics,
            out,
            plots,
            solver,
            reserves,
            muscle_model,
            cutoff_hz,
            derivatives,
            quiet,
        } => {
            if step == 0 || window == 0 || step > window {
                eprintln!(
                    "wmido solve: need 1 <= --step <= --window (got step {step}, window {window})"
                );
                return ExitCode::from(2);
            }
            let opts = SolveOptions {
                model,
                motion,
                method: match method {
                    MethodArg::So => MethodKind::So,
                    MethodArg::Mso => MethodKind::Mso,
                    MethodArg::Eid => MethodKind::Eid,
                    MethodArg::Wmido => MethodKind::Wmido,
                },
                window,
                step,
                criterion: criterion.and_then(|c| match c {
                    CriterionArg::J1 => None,
                    CriterionArg::J2 => Some(Criterion::J2),
                    CriterionArg::Sumsq => Some(Criterion::SumSquares),
                }),
                want_j1: matches!(criterion, Some(CriterionArg::J1)),
                activation_dynamics: matches!(activation_dynamics, OnOff::On),
                out,
                quiet,
                plots: matches!(plots, OnOff::On),
                clarabel: matches!(solver, SolverArg::Clarabel),
                reserves,
                force_model: match muscle_model {
                    MuscleModelArg::Hill => ForceModel::Hill,
                    MuscleModelArg::Ideal => ForceModel::Ideal,
                    MuscleModelArg::Physiological => ForceModel::Physiological,
                },
                cutoff_hz: cutoff_hz.0,
                derivatives: derivatives.into(),
            };
            // Ctrl-C stops the march between windows; what was solved is
            // then written completely (a second Ctrl-C changes nothing)
            if let Err(e) = ctrlc::set_handler(|| {
                wmido::solve::INTERRUPT.store(true, std::sync::atomic::Ordering::Relaxed)
            }) {
                eprintln!(
                    "wmido solve: cannot handle Ctrl-C ({e}); an interrupt will lose the run"
                );
            }
            match run(&opts) {
                Ok(s) => {
                    if !quiet {
                        out!(
                            "{} ({}, k = {}, l = {}, activation dynamics {}): {} frames in {} windows, total cost {:.6e}, max iterations {}, infeasible frames {}, {:.2} s wall, {:.1}x real time{}",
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
                            if s.peak_gh_force_n > 0.0 { format!(", peak GH force {:.1} N", s.peak_gh_force_n) } else { String::new() }
                        );
                        out!("wrote {}", opts.out.display());
                    }
                    if s.interrupted {
                        eprintln!(
                            "wmido solve: interrupted: wrote the {} frames solved",
                            s.frames
                        );
                        ExitCode::from(130)
                    } else {
                        ExitCode::SUCCESS
                    }
                }
                Err(e) => {
                    eprintln!("wmido solve: {e}");
                    if wmido::solve::INTERRUPT.load(std::sync::atomic::Ordering::Relaxed) {
                        ExitCode::from(130)
                    } else {
                        ExitCode::from(2)
                    }
                }
            }
        }
        Command::InverseDynamics {
            model,
            motion,
            cutoff_hz,
            derivatives,
            out,
        } => {
            let pre = wmido::prepare::PrepareOptions {
                cutoff_hz: cutoff_hz.0,
                derivatives: derivatives.into(),
                ..Default::default()
            };
            match wmido::inverse_dynamics::run(model.as_deref(), motion.as_deref(), &pre, &out) {
                Err(e) => {
                    eprintln!("wmido inverse-dynamics: {e}");
                    ExitCode::from(2)
                }
                Ok(id) => {
                    for (j, c) in id.coordinates.iter().enumerate() {
                        let (lo, hi) = id
                            .moments
                            .iter()
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), m| {
                                (lo.min(m[j]), hi.max(m[j]))
                            });
                        out!("{c}: {lo:.4} to {hi:.4} N·m");
                    }
                    out!(
                        "{} frames; wrote {}",
                        id.time.len(),
                        out.join("inverse_dynamics.sto").display()
                    );
                    ExitCode::SUCCESS
                }
            }
        }
        Command::Compare { model, out } => {
            let result = wmido::solve::prepare_default(model.as_deref()).and_then(|p| {
                let (fig4, fig7) = wmido::compare::compare(&p)?;
                std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
                wmido::output::write_atomic(
                    &out.join("fig4.csv"),
                    &wmido::compare::to_csv(&fig4, wmido::compare::FIG4_REFERENCE),
                )?;
                wmido::output::write_atomic(
                    &out.join("fig7.csv"),
                    &wmido::compare::to_csv(&fig7, wmido::compare::FIG7_REFERENCE),
                )?;
                use wmido::compare::{chart, FIG4_REFERENCE, FIG7_REFERENCE};
                chart(&fig4, FIG4_REFERENCE, "Fig. 4: cost and solve time")?.write(&out, "fig4")?;
                chart(&fig7, FIG7_REFERENCE, "Fig. 7: window and step")?.write(&out, "fig7")?;
                Ok((fig4, fig7))
            });
            match result {
                Err(e) => {
                    eprintln!("wmido compare: {e}");
                    ExitCode::from(2)
                }
                Ok((fig4, fig7)) => {
                    out!("{}", wmido::compare::fig4_table(&fig4).trim_end());
                    out!("{}", wmido::compare::fig7_table(&fig7).trim_end());
                    out!("wrote {}", out.display());
                    ExitCode::SUCCESS
                }
            }
        }
        Command::ExportFrames {
            model,
            first,
            count,
            window,
            out,
        } => {
            let r = wmido::solve::prepare_default(model.as_deref()).and_then(|p| {
                let n = p.frames.len();
                if window == 0 {
                    return Err("--window must be at least 1".to_string());
                }
                if count == 0 || first.saturating_add(count) > n {
                    return Err(format!(
                        "frames {first}..{} are not within 0..{n}",
                        first.saturating_add(count)
                    ));
                }
                wmido::output::write_atomic(
                    &out,
                    &wmido::export::export_frames_rust(&p, first, count, window),
                )
            });
            match r {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("wmido export-frames: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Verify {
            model: Some(model), ..
        } => match wmido::solve::prepare_default(Some(&model)) {
            Err(e) => {
                eprintln!("wmido verify: {e}");
                ExitCode::from(2)
            }
            Ok(prepared) => {
                let method = wmido_core::Method::wmido(10, 5, Some(Default::default()));
                match wmido::verify::compare_run(&prepared, prepared.criterion, method) {
                    Err(e) => {
                        eprintln!("wmido verify: {e}");
                        ExitCode::from(2)
                    }
                    Ok(c) => {
                        out!(
                            "{} windows: max |Δf|/|f| {:.1e}, max |Δa| {:.1e}, not solved: core {}, clarabel {}; core {:.1} ms, clarabel {:.1} ms ({:.1}x)",
                            c.windows,
                            c.max_objective_rel,
                            c.max_activation_diff,
                            c.unsolved,
                            c.reference_unsolved,
                            c.core_s * 1e3,
                            c.reference_s * 1e3,
                            c.reference_s / c.core_s
                        );
                        if c.unsolved == 0 && c.max_objective_rel <= 1e-6 {
                            out!("core and clarabel agree on every window (objective to 1e-6)");
                            ExitCode::SUCCESS
                        } else {
                            eprintln!("wmido verify: core and clarabel disagree");
                            ExitCode::from(1)
                        }
                    }
                }
            }
        },
        Command::Verify { seed, repeats, .. } => {
            let cases = [
                (1, false),
                (4, false),
                (4, true),
                (10, false),
                (10, true),
                (20, true),
            ];
            let rows = verify_windows(seed, &cases, repeats);
            out!("window   coupling  path     core it  clarabel it  |Δf|/|f|   max |Δx|/(1+|x|)  core ms  clarabel ms  ratio");
            let mut ok = true;
            for r in &rows {
                out!(
                    "k = {:<4} {:<9} {:<8} {:>7}  {:>11}  {:>9.1e}  {:>17.1e}  {:>7.2}  {:>11.2}  {:>5.1}x",
                    r.frames,
                    if r.coupled { "on" } else { "off" },
                    format!("{:?}", r.path),
                    r.iterations,
                    r.reference_iterations,
                    r.objective_rel,
                    r.x_diff,
                    r.core_s * 1e3,
                    r.reference_s * 1e3,
                    r.reference_s / r.core_s
                );
                ok &= r.agrees();
            }
            if ok {
                out!("core and clarabel agree on every window (objective to 1e-7)");
                ExitCode::SUCCESS
            } else {
                eprintln!("wmido verify: core and clarabel disagree (see the table)");
                ExitCode::from(1)
            }
        }
    }
}
