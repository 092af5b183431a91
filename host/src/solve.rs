//! `wmido solve`: a model and a motion in, activations, excitations, muscle
//! forces, joint reactions and a summary out.

use std::path::{Path, PathBuf};
use std::time::Instant;

use wmido_core::{ActivationDynamics, Criterion, FrameResult, Method, SolveStatus};

use crate::model::{read_model, ModelFile};
use crate::motion::{read_motion, Motion};
use crate::output::{write_atomic, Table};
use crate::prepare::{prepare, PrepareOptions};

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
    pub force_model: crate::assembly::ForceModel,
    /// Low-pass cut-off of the coordinates, Hz (`None`: unfiltered).
    pub cutoff_hz: Option<f64>,
    /// How speeds and accelerations are taken.
    pub derivatives: crate::smoothing::Derivatives,
}

/// Set (by the binary's Ctrl-C handler) to stop a run between windows:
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
    /// Frames whose window did not end solved.
    pub infeasible_frames: usize,
    /// Wall time of the solve (after reading and preprocessing), s.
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
}

fn model_file(path: &Path) -> Result<PathBuf, String> {
    if path.is_dir() {
        let mut tomls: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        tomls.sort();
        match tomls.len() {
            1 => Ok(tomls.remove(0)),
            0 => Err(format!("{}: no .toml model in the folder", path.display())),
            _ => Err(format!(
                "{}: more than one .toml model in the folder",
                path.display()
            )),
        }
    } else if path.exists() {
        Ok(path.to_path_buf())
    } else {
        Err(format!("{}: no such model file or folder", path.display()))
    }
}

/// A model and a motion, read.
pub struct Input {
    /// The model.
    pub model: ModelFile,
    /// The motion.
    pub motion: Motion,
    /// The model's file, for messages and the summary.
    pub model_name: String,
    /// The motion's file, for messages and the summary.
    pub motion_name: String,
}

/// Reads a model (a file or folder; `None`: the embedded default) and a
/// motion (`None`: the model's `default_motion`, next to the model file).
///
/// # Errors
/// A one-line message naming the file and the problem.
pub fn load(model: Option<&Path>, motion: Option<&Path>) -> Result<Input, String> {
    let read = |p: &Path| read_motion(p).map_err(|e| e.to_string());
    let Some(model) = model else {
        let (m, default_motion) = crate::default_model::load()?;
        let (motion, motion_name) = match motion {
            Some(p) => (read(p)?, p.display().to_string()),
            None => (
                default_motion,
                crate::default_model::MOTION_NAME.to_string(),
            ),
        };
        return Ok(Input {
            model: m,
            motion,
            model_name: crate::default_model::MODEL_NAME.to_string(),
            motion_name,
        });
    };
    let osim = model
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("osim"));
    let model_path = if osim {
        model.to_path_buf()
    } else {
        model_file(model)?
    };
    let m = if osim {
        let file = model_path.display().to_string();
        let o = crate::osim::read_osim(&model_path).map_err(|e| e.to_string())?;
        for note in &o.ignored {
            eprintln!("{file}: ignored (no effect on inverse methods): {note}");
        }
        crate::osim::to_model_file(&o, &file).map_err(|e| e.to_string())?
    } else {
        read_model(&model_path).map_err(|e| e.to_string())?
    };
    let motion_path = match (motion, &m.model.default_motion) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(d)) => model_path.parent().unwrap_or(Path::new(".")).join(d),
        (None, None) => {
            return Err(format!(
                "{}: no --motion and no default_motion in the model",
                model_path.display()
            ))
        }
    };
    Ok(Input {
        model: m,
        motion: read(&motion_path)?,
        model_name: model_path.display().to_string(),
        motion_name: motion_path.display().to_string(),
    })
}

/// Reads a model (`None`: the embedded default) and its default motion and
/// prepares them.
///
/// # Errors
/// A one-line message naming the file and the problem.
pub fn prepare_default(model: Option<&Path>) -> Result<crate::prepare::Prepared, String> {
    let input = load(model, None)?;
    prepare(&input.model, &input.motion, &PrepareOptions::default())
        .map_err(|e| format!("{}: {e}", input.motion_name))
}

/// Runs the whole pipeline and writes every output file.
///
/// # Errors
/// A one-line message naming the file or frame and the problem.
pub fn run(opts: &SolveOptions) -> Result<Summary, String> {
    let input = load(opts.model.as_deref(), opts.motion.as_deref())?;
    let model = &input.model;
    let options = PrepareOptions {
        reserves: opts.reserves,
        force_model: opts.force_model,
        cutoff_hz: opts.cutoff_hz,
        derivatives: opts.derivatives,
        ..PrepareOptions::default()
    };
    if let Some(r) = opts.reserves {
        if !(r.is_finite() && r > 0.0) {
            return Err(format!(
                "--reserves must be a positive torque in N·m, got {r}"
            ));
        }
    }
    let prepared = prepare(model, &input.motion, &options)
        .map_err(|e| format!("{}: {e}", input.motion_name))?;
    let reserve_columns = prepared.reserve_columns;
    let n = prepared.frames.len();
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
    let criterion = opts.criterion.unwrap_or(prepared.criterion);
    if opts.want_j1 && !matches!(criterion, Criterion::J1 { .. }) {
        return Err(format!(
            "{}: --criterion j1 needs J1 weights in the model's [criterion]",
            input.model_name
        ));
    }
    let crit_name = match criterion {
        Criterion::J1 { .. } => "j1",
        Criterion::J2 => "j2",
        Criterion::SumSquares => "sumsq",
    };
    let dims = prepared.dims;
    let gh = prepared.gh.is_some();
    let mut ws = prepared.workspace(&method);
    let mut marcher = prepared.marcher(criterion, method, &mut ws)?;
    let mut tables = [
        Table {
            name: "activations".into(),
            labels: prepared.bundle_names.clone(),
            ..Default::default()
        },
        Table {
            name: "excitations".into(),
            labels: prepared.bundle_names.clone(),
            ..Default::default()
        },
        Table {
            name: "muscle_forces".into(),
            labels: prepared.bundle_names.clone(),
            ..Default::default()
        },
        Table {
            name: "reactions".into(),
            labels: (0..dims.reactions)
                .map(|i| format!("lambda_{i}"))
                .chain(if gh {
                    vec![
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
                    ]
                    .into_iter()
                    .map(String::from)
                    .collect()
                } else {
                    Vec::new()
                })
                .chain([
                    "status".to_string(),
                    "iterations".to_string(),
                    "window".to_string(),
                ])
                .collect(),
            ..Default::default()
        },
    ];
    let mut peak_gh = 0.0f64;
    let (mut frames_using_reserves, mut peak_reserve) = (0usize, 0.0f64);
    let mut sink = |r: &FrameResult<'_>| {
        let first = r.activations.len() - reserve_columns;
        if r.activations[first..].iter().any(|a| *a > 1e-3) {
            frames_using_reserves += 1;
        }
        for f in &r.muscle_forces[first..] {
            peak_reserve = peak_reserve.max(f.abs());
        }
        for t in tables.iter_mut() {
            t.time.push(r.time);
        }
        tables[0].rows.push(r.activations.to_vec());
        tables[1].rows.push(r.excitations.to_vec());
        tables[2].rows.push(r.muscle_forces.to_vec());
        let mut row = r.reactions.to_vec();
        if let Some(g) = r.gh {
            peak_gh = peak_gh.max(g.magnitude);
            row.extend([g.magnitude, g.normal]);
            row.extend(g.shear);
            row.extend(g.ratios);
        }
        let status = if r.status == SolveStatus::Solved {
            0.0
        } else {
            1.0
        };
        row.extend([status, r.iterations as f64, r.window as f64]);
        tables[3].rows.push(row);
    };
    // progress on stderr: drawn only on a terminal, and only once the run
    // has taken a second
    let bar = if opts.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::with_draw_target(
            Some(n as u64),
            indicatif::ProgressDrawTarget::stderr_with_hz(4),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} {wide_bar} {pos}/{len} frames, {per_sec}, {eta} left",
        ) {
            b.set_style(style);
        }
        b
    };
    let mut reference = opts
        .clarabel
        .then(|| crate::reference::ClarabelWindows::new(1e-8));
    let t0 = Instant::now();
    let mut interrupted = false;
    for i in 0..n {
        if INTERRUPT.load(std::sync::atomic::Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        let frame = prepared.frame(i);
        match reference.as_mut() {
            Some(r) => marcher.push_with(&frame, &mut sink, r),
            None => marcher.push(&frame, &mut sink),
        }
        .map_err(|e| format!("{}: frame {i}: {e}", input.motion_name))?;
        if t0.elapsed().as_secs_f64() > 1.0 {
            bar.set_position(i as u64 + 1);
        }
    }
    if !interrupted {
        match reference.as_mut() {
            Some(r) => marcher.finish_with(&mut sink, r),
            None => marcher.finish(&mut sink),
        }
    }
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let stats = *marcher.stats();
    if stats.frames == 0 {
        return Err("interrupted before the first window was solved; nothing written".into());
    }
    let duration = tables[0].time.last().copied().unwrap_or(0.0)
        - tables[0].time.first().copied().unwrap_or(0.0);
    let summary = Summary {
        method: name.into(),
        criterion: crit_name.into(),
        activation_dynamics: method.activation_dynamics.is_some(),
        window: method.window,
        step: method.step,
        frames: stats.frames,
        windows: stats.windows,
        total_cost: stats.cost,
        max_iterations: stats.max_iterations,
        infeasible_frames: stats.failed_frames,
        wall_seconds: wall,
        realtime_factor: if wall > 0.0 {
            duration / wall
        } else {
            f64::INFINITY
        },
        peak_gh_force_n: peak_gh,
        interrupted,
        frames_using_reserves,
        peak_reserve_torque_nm: peak_reserve,
    };
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    for t in &tables {
        write_atomic(&opts.out.join(format!("{}.sto", t.name)), &t.to_sto())?;
        write_atomic(&opts.out.join(format!("{}.csv", t.name)), &t.to_csv())?;
    }
    let json = serde_json::json!({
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
        "muscle_model": format!("{:?}", opts.force_model).to_lowercase(),
        "cutoff_hz": opts.cutoff_hz,
        "derivatives": format!("{:?}", opts.derivatives).to_lowercase(),
        "frames_using_reserves": summary.frames_using_reserves,
        "peak_reserve_torque_nm": summary.peak_reserve_torque_nm,
        "model": input.model_name,
        "motion": input.motion_name,
    });
    // an interrupted run writes its tables, not plots of part of a motion
    if opts.plots && !interrupted {
        // without activation dynamics the frames separate and SO is the
        // same optimum, so SO is the cheap "without" run of the comparison
        let without = match method.activation_dynamics {
            Some(_) => Some(so_forces(&prepared, criterion)?),
            None => None,
        };
        write_plots(&opts.out, &prepared, &tables, without.as_deref())?;
    }
    write_atomic(
        &opts.out.join("summary.json"),
        &(serde_json::to_string_pretty(&json).map_err(|e| e.to_string())? + "\n"),
    )?;
    Ok(summary)
}

/// Muscle forces of an SO run, frame by frame (N, `frames × bundles`).
fn so_forces(
    prepared: &crate::prepare::Prepared,
    criterion: Criterion,
) -> Result<Vec<Vec<f64>>, String> {
    let mut ws = prepared.workspace(&Method::so());
    let mut m = prepared.marcher(criterion, Method::so(), &mut ws)?;
    let mut out = Vec::with_capacity(prepared.frames.len());
    let mut sink = |r: &FrameResult<'_>| out.push(r.muscle_forces.to_vec());
    for i in 0..prepared.frames.len() {
        m.push(&prepared.frame(i), &mut sink)
            .map_err(|e| format!("frame {i}: {e}"))?;
    }
    m.finish(&mut sink);
    Ok(out)
}

/// The bundles drawn in `bundle_forces`: the four with the largest peak
/// force.
const PLOTTED_BUNDLES: usize = 4;

/// `gh_elevation` (GH force against humeral elevation, the paper's Fig. 5;
/// when the model has a glenoid), `bundle_forces` (the most loaded
/// bundles against time, dashed without activation dynamics: Fig. 6) and
/// `activations` (heat map, bundles × time), each `.svg` and `.png`.
fn write_plots(
    dir: &Path,
    prepared: &crate::prepare::Prepared,
    tables: &[Table; 4],
    without: Option<&[Vec<f64>]>,
) -> Result<(), String> {
    use crate::plot::{heatmap, lines, Line};
    let [activations, _, forces, reactions] = tables;
    let elevation: Option<Vec<f64>> = prepared.frames.iter().map(|f| f.elevation_deg).collect();
    let gh_col = reactions.labels.iter().position(|l| l == "gh_magnitude");
    if let (Some(el), Some(c)) = (elevation, gh_col) {
        let top = el
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(i, _)| i);
        let point = |i: usize| (el[i], reactions.rows[i][c]);
        let plot = lines(
            "Glenohumeral reaction force",
            "humeral elevation (deg)",
            "GH force (N)",
            &[
                Line {
                    name: "raising".into(),
                    points: (0..=top).map(point).collect(),
                    colour: 0,
                    dashed: false,
                },
                Line {
                    name: "lowering".into(),
                    points: (top..el.len()).map(point).collect(),
                    colour: 1,
                    dashed: true,
                },
            ],
        )?;
        plot.write(dir, "gh_elevation")?;
    }
    let peak = |b: usize| forces.rows.iter().map(|r| r[b]).fold(0.0f64, f64::max);
    let mut order: Vec<usize> = (0..forces.labels.len()).collect();
    order.sort_by(|a, b| peak(*b).total_cmp(&peak(*a)));
    let mut drawn = Vec::new();
    for (k, &b) in order.iter().take(PLOTTED_BUNDLES).enumerate() {
        let series = |rows: &[Vec<f64>]| -> Vec<(f64, f64)> {
            forces
                .time
                .iter()
                .zip(rows)
                .map(|(t, r)| (*t, r[b]))
                .collect()
        };
        let name = &forces.labels[b];
        drawn.push(Line {
            name: if without.is_some() {
                format!("{name}, with activation dynamics")
            } else {
                name.clone()
            },
            points: series(&forces.rows),
            colour: k,
            dashed: false,
        });
        if let Some(w) = without {
            drawn.push(Line {
                name: format!("{name}, without (SO)"),
                points: series(w),
                colour: k,
                dashed: true,
            });
        }
    }
    lines("Muscle forces", "time (s)", "force (N)", &drawn)?.write(dir, "bundle_forces")?;
    heatmap(
        "Activations",
        &activations.labels,
        &activations.time,
        &activations.rows,
        240,
    )?
    .write(dir, "activations")
}
