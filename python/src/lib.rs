//! `wmido._wmido`: the native half of the `wmido` Python package.
//!
//! Each function is the pipeline function of a CLI subcommand
//! (`wmido::pipeline::solve::run`, `verify::verify_windows` and
//! `compare_run`, `compare::compare`) with the CLI's option parsing done
//! here in the CLI's words; the Python half (`wmido/__init__.py`) gives the
//! keyword arguments and their defaults, numpy arrays and DataFrames.
//!
//! - **The GIL** is released while a run works ([`detached`]): the run is
//!   on a thread of its own, and the calling thread wakes every
//!   [`SIGNAL_POLL`] to let Python's signal handlers run.
//! - **Ctrl-C** (a `KeyboardInterrupt` from a handler) sets
//!   [`INTERRUPT`], which stops a solve between windows; the solve wrote
//!   into a temporary folder, which is dropped, so nothing partial reaches
//!   the caller, and the `KeyboardInterrupt` is raised. The flag is
//!   process-wide, as in the CLI: it stops every solve running in the
//!   process at the time, and is cleared once they ended.
//! - **Errors** are `wmido.WmidoError` with the CLI's one-line message
//!   (file, line, field); a panic (none is known) is one too, not a crash.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use wmido::biomech::assembly::{ForceModel, Tendon};
use wmido::formats::output::{write_atomic, write_atomic_bytes};
use wmido::pipeline::smoothing::Derivatives;
use wmido::pipeline::solve::{run, run_text, MethodKind, SolveOptions, StoreKind, INTERRUPT};
use wmido_core::Criterion;

pyo3::create_exception!(
    wmido,
    WmidoError,
    PyException,
    "A run's error: the one-line message `wmido` on the command line prints (the file, the line and the field, or the option, and the problem)."
);

/// How often a detached run's caller lets Python handle signals.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Solves running in this process ([`INTERRUPT`] is cleared when the last
/// one ends after a Ctrl-C).
static RUNNING: AtomicUsize = AtomicUsize::new(0);

/// The output tables, in the order `Run.tables` gives them.
const TABLES: [&str; 4] = ["activations", "excitations", "muscle_forces", "reactions"];

/// What a detached run ended with.
enum Ended<T> {
    /// It returned.
    Done(T),
    /// A signal handler raised (Ctrl-C: `KeyboardInterrupt`) while it ran.
    Signal(PyErr),
}

/// Runs `f` on a thread of its own with the GIL released, letting
/// Python's signal handlers run every [`SIGNAL_POLL`]; the first error a
/// handler raises sets [`INTERRUPT`] (which stops a solve between
/// windows) and is returned once `f` ends. A panic of `f` is a
/// [`WmidoError`].
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<Ended<T>> {
    RUNNING.fetch_add(1, Ordering::SeqCst);
    let (joined, signal) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel::<()>();
            let worker = s.spawn(move || {
                let r = f();
                let _ = tx.send(());
                r
            });
            let mut signal = None;
            // a disconnected channel: the worker ended (or panicked)
            while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(SIGNAL_POLL) {
                if signal.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        INTERRUPT.store(true, Ordering::Relaxed);
                        signal = Some(e);
                    }
                }
            }
            (worker.join(), signal)
        })
    });
    if RUNNING.fetch_sub(1, Ordering::SeqCst) == 1 {
        INTERRUPT.store(false, Ordering::Relaxed);
    }
    match (joined, signal) {
        (_, Some(e)) => Ok(Ended::Signal(e)),
        (Ok(r), None) => Ok(Ended::Done(r)),
        (Err(panic), None) => {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("(no message)");
            Err(WmidoError::new_err(format!(
                "internal error (a panic): {what}"
            )))
        }
    }
}

/// The CLI's `--method`.
fn method(name: &str) -> PyResult<MethodKind> {
    Ok(match name {
        "so" => MethodKind::So,
        "mso" => MethodKind::Mso,
        "eid" => MethodKind::Eid,
        "wmido" => MethodKind::Wmido,
        _ => return Err(bad("method", name, "so, mso, eid, wmido")),
    })
}

fn bad(option: &str, value: &str, possible: &str) -> PyErr {
    WmidoError::new_err(format!(
        "invalid value '{value}' for {option} (possible values: {possible})"
    ))
}

/// The options of a solve, as `wmido solve` makes them from its arguments
/// (`wmido/__init__.py` documents each).
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (model, motion, method_name, window, step, criterion, activation_dynamics, plots, solver, reserves, muscle_model, cutoff_hz, derivatives, quiet, external_loads, actuators, tendon, glenoid, min_activation, speeds, store))]
fn options(
    model: Option<PathBuf>,
    motion: Option<PathBuf>,
    method_name: &str,
    window: Option<usize>,
    step: Option<usize>,
    criterion: Option<&str>,
    activation_dynamics: Option<bool>,
    plots: bool,
    solver: &str,
    reserves: Option<f64>,
    muscle_model: &str,
    cutoff_hz: Option<f64>,
    derivatives: &str,
    quiet: bool,
    external_loads: Option<PathBuf>,
    actuators: Option<PathBuf>,
    tendon: &str,
    glenoid: Option<PathBuf>,
    min_activation: Option<f64>,
    speeds: &str,
    store: &str,
) -> PyResult<Options> {
    let method = method(method_name)?;
    // wmido solve's defaults (cli/solve.rs)
    let (window, step) = (window.unwrap_or(10), step.unwrap_or(5));
    if method == MethodKind::Wmido && (step == 0 || window == 0 || step > window) {
        return Err(WmidoError::new_err(format!(
            "need 1 <= step <= window (got step {step}, window {window})"
        )));
    }
    let (criterion, want_j1) = match criterion {
        None => (None, false),
        Some("j1") => (None, true),
        Some("j2") => (Some(Criterion::J2), false),
        Some("sumsq") => (Some(Criterion::SumSquares), false),
        Some(c) => return Err(bad("criterion", c, "j1, j2, sumsq")),
    };
    if let Some(c) = cutoff_hz {
        if !(c.is_finite() && c > 0.0) {
            return Err(WmidoError::new_err(format!(
                "cutoff_hz: expected a positive frequency in Hz or None (off), got {c}"
            )));
        }
    }
    Ok(Options(SolveOptions {
        model,
        motion,
        method,
        window,
        step,
        criterion,
        want_j1,
        activation_dynamics: activation_dynamics != Some(false),
        // replaced by the run's temporary folder
        out: PathBuf::new(),
        quiet,
        plots,
        clarabel: match solver {
            "core" => false,
            "clarabel" => true,
            s => return Err(bad("solver", s, "core, clarabel")),
        },
        reserves,
        force_model: match muscle_model {
            "hill" => ForceModel::Hill,
            "ideal" => ForceModel::Ideal,
            "physiological" => ForceModel::Physiological,
            m => return Err(bad("muscle_model", m, "hill, ideal, physiological")),
        },
        cutoff_hz,
        derivatives: match derivatives {
            "differences" => Derivatives::Differences,
            "spline" => Derivatives::QuinticSpline,
            d => return Err(bad("derivatives", d, "differences, spline")),
        },
        external_loads,
        actuators,
        tendon: match tendon {
            "rigid" => Tendon::Rigid,
            "equilibrium" => Tendon::Equilibrium,
            t => return Err(bad("tendon", t, "rigid, equilibrium")),
        },
        glenoid,
        min_activation,
        mobility_speeds: match speeds {
            "rates" => false,
            "mobilizers" => true,
            s => return Err(bad("speeds", s, "rates, mobilizers")),
        },
        store: match store {
            "disk" => StoreKind::Disk,
            "memory" => StoreKind::Memory,
            s => return Err(bad("store", s, "disk, memory")),
        },
    }))
}

/// A solve's options, checked (from [`options`]).
#[pyclass(frozen, module = "wmido._wmido")]
struct Options(SolveOptions);

/// A motion in memory as the text of a CSV motion file, every value in
/// Rust's shortest decimal that reads back to the same `f64` (so the text
/// read gives the arrays' own bits). `names` labels the columns of
/// `values` (row-major, `time.len()` rows); the CSV's first line is
/// `# inDegrees=yes|no`, its second the labels, row `i` is line `i + 3`.
fn motion_csv(
    names: &[String],
    time: &[f64],
    values: &[f64],
    in_degrees: bool,
) -> PyResult<String> {
    use std::fmt::Write as _;
    let m = names.len();
    if values.len() != time.len() * m {
        return Err(WmidoError::new_err(format!(
            "motion: {} values for {} times and {m} columns",
            values.len(),
            time.len()
        )));
    }
    let mut s = format!(
        "# inDegrees={}\ntime",
        if in_degrees { "yes" } else { "no" }
    );
    for n in names {
        if n.contains([',', '"', '\n', '\r']) {
            return Err(WmidoError::new_err(format!(
                "motion: column `{n}`: a name may not hold a comma, quote or line break"
            )));
        }
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (i, t) in time.iter().enumerate() {
        let _ = write!(s, "{t}");
        for v in &values[i * m..(i + 1) * m] {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    Ok(s)
}

/// The CSV text of a motion given as arrays (see [`motion_csv`]), for the
/// tests and for a look at what a solve reads.
#[pyfunction]
fn motion_text(
    names: Vec<String>,
    time: Vec<f64>,
    values: Vec<f64>,
    in_degrees: bool,
) -> PyResult<String> {
    motion_csv(&names, &time, &values, in_degrees)
}

/// Solves as `wmido solve` does into a temporary folder and reads back
/// every file it wrote. `motion`: `None` (the options' motion file, or the
/// model's default), or `(name, names, time, values, in_degrees)` of
/// arrays (see [`motion_csv`]), `name` standing for the file.
#[pyfunction]
#[pyo3(signature = (options, motion=None))]
#[allow(clippy::type_complexity)]
fn solve(
    py: Python<'_>,
    options: &Options,
    motion: Option<(String, Vec<String>, Vec<f64>, Vec<f64>, bool)>,
) -> PyResult<Run> {
    let text = match &motion {
        Some((name, names, time, values, deg)) => {
            Some((name.as_str(), motion_csv(names, time, values, *deg)?))
        }
        None => None,
    };
    let dir = tempfile::Builder::new()
        .prefix("wmido-py-")
        .tempdir()
        .map_err(|e| WmidoError::new_err(format!("a temporary folder: {e}")))?;
    let mut opts = options.0.clone();
    opts.out = dir.path().join("out");
    let ended = detached(py, || match &text {
        Some((name, text)) => run_text(&opts, name, text),
        None => run(&opts),
    })?;
    let summary = match ended {
        Ended::Signal(e) => return Err(e),
        Ended::Done(Err(e)) => return Err(WmidoError::new_err(e)),
        Ended::Done(Ok(s)) => s,
    };
    if summary.interrupted {
        // Ctrl-C came in another solve of this process
        return Err(WmidoError::new_err(
            "interrupted (a Ctrl-C during another solve of this process); nothing kept",
        ));
    }
    let files = read_folder(&opts.out)?;
    let mut tables = Vec::new();
    for t in TABLES {
        let name = format!("{t}.csv");
        let Some((_, bytes)) = files.iter().find(|(n, _)| *n == name) else {
            return Err(WmidoError::new_err(format!("the solve wrote no {name}")));
        };
        tables.push(parse_table(t, bytes)?);
    }
    Ok(Run { files, tables })
}

/// The files of a folder (not recursive), sorted by name.
fn read_folder(dir: &Path) -> PyResult<Vec<(String, Vec<u8>)>> {
    let err = |e: std::io::Error| WmidoError::new_err(format!("{}: {e}", dir.display()));
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).map_err(err)? {
        let p = e.map_err(err)?.path();
        if p.is_file() {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            files.push((name, std::fs::read(&p).map_err(err)?));
        }
    }
    files.sort();
    Ok(files)
}

/// One table of a run: its name, the CSV's labels (`time` first) and its
/// values row-major (`time` first in each row).
struct Table {
    name: String,
    labels: Vec<String>,
    values: Vec<f64>,
}

/// Parses a table the host wrote (`formats::output`: a labels line, then
/// rows of numbers).
fn parse_table(name: &str, bytes: &[u8]) -> PyResult<Table> {
    let bad = |what: String| WmidoError::new_err(format!("{name}.csv: {what}"));
    let text = std::str::from_utf8(bytes).map_err(|e| bad(e.to_string()))?;
    let mut lines = text.lines();
    let labels: Vec<String> = lines
        .next()
        .ok_or_else(|| bad("empty".into()))?
        .split(',')
        .map(str::to_owned)
        .collect();
    let mut values = Vec::new();
    for (k, line) in lines.enumerate() {
        let before = values.len();
        for f in line.split(',') {
            values.push(
                f.parse::<f64>()
                    .map_err(|_| bad(format!("line {}: `{f}` is not a number", k + 2)))?,
            );
        }
        if values.len() - before != labels.len() {
            return Err(bad(format!("line {}: not {} values", k + 2, labels.len())));
        }
    }
    Ok(Table {
        name: name.to_owned(),
        labels,
        values,
    })
}

/// What a solve wrote: every file, and its four tables parsed.
#[pyclass(frozen, module = "wmido._wmido")]
struct Run {
    files: Vec<(String, Vec<u8>)>,
    tables: Vec<Table>,
}

#[pymethods]
impl Run {
    /// Every file, `(name, bytes)`, sorted by name.
    fn files<'py>(&self, py: Python<'py>) -> Vec<(String, Bound<'py, PyBytes>)> {
        self.files
            .iter()
            .map(|(n, b)| (n.clone(), PyBytes::new(py, b)))
            .collect()
    }

    /// The tables, `(name, labels, rows, values)`: values row-major as
    /// native-endian `f64` bytes, `time` first in each row.
    #[allow(clippy::type_complexity)]
    fn tables<'py>(
        &self,
        py: Python<'py>,
    ) -> Vec<(String, Vec<String>, usize, Bound<'py, PyBytes>)> {
        self.tables
            .iter()
            .map(|t| {
                let bytes: Vec<u8> = t.values.iter().flat_map(|v| v.to_ne_bytes()).collect();
                (
                    t.name.clone(),
                    t.labels.clone(),
                    t.values.len() / t.labels.len().max(1),
                    PyBytes::new(py, &bytes),
                )
            })
            .collect()
    }

    /// Writes every file into `dir` (created if missing), each under a
    /// temporary name and renamed into place (the host's writer); returns
    /// the names written.
    fn write(&self, dir: PathBuf) -> PyResult<Vec<String>> {
        std::fs::create_dir_all(&dir)
            .map_err(|e| WmidoError::new_err(format!("{}: {e}", dir.display())))?;
        // summary.json last, as `wmido solve` writes it: a folder holding
        // it is complete (what `wmido batch` resumes by)
        let (summary, rest): (Vec<_>, Vec<_>) =
            self.files.iter().partition(|(n, _)| n == "summary.json");
        for (name, bytes) in rest.into_iter().chain(summary) {
            write_atomic_bytes(&dir.join(name), bytes).map_err(WmidoError::new_err)?;
        }
        Ok(self.files.iter().map(|(n, _)| n.clone()).collect())
    }
}

/// Whether `out` holds a complete run of these options, as `wmido batch`
/// decides it (`pipeline::batch::complete`: a summary.json of a finished
/// run with the same options).
#[pyfunction]
fn complete(options: &Options, out: PathBuf) -> bool {
    let mut opts = options.0.clone();
    opts.out = out;
    wmido::pipeline::batch::complete(&opts).is_some()
}

/// `wmido verify`: with `model`, the core against clarabel on every window
/// of a WMIDO run (k = 10, l = 5, activation dynamics on) of its default
/// motion; without, on the seeded synthetic windows. JSON text.
#[pyfunction]
#[pyo3(signature = (model, seed, repeats))]
fn verify(py: Python<'_>, model: Option<PathBuf>, seed: u64, repeats: usize) -> PyResult<String> {
    use wmido::pipeline::verify::{compare_run, verify_windows, SYNTHETIC_CASES};
    let ended = detached(py, || -> Result<serde_json::Value, String> {
        Ok(match &model {
            Some(m) => {
                let p = wmido::pipeline::input::prepare_default(Some(m))?;
                let method = wmido_core::Method::wmido(10, 5, Some(Default::default()));
                let c = compare_run(&p, p.criterion, method)?;
                serde_json::json!({
                    "windows": c.windows,
                    "max_objective_rel": c.max_objective_rel,
                    "max_activation_diff": c.max_activation_diff,
                    "core_s": c.core_s,
                    "reference_s": c.reference_s,
                    "unsolved": c.unsolved,
                    "reference_unsolved": c.reference_unsolved,
                    // wmido verify --model's test
                    "agree": c.unsolved == 0 && c.max_objective_rel <= 1e-6,
                })
            }
            None => {
                let rows = verify_windows(seed, &SYNTHETIC_CASES, repeats);
                let agree = rows.iter().all(|r| r.agrees());
                let rows: Vec<_> = rows
                    .iter()
                    .map(|r| {
                        serde_json::json!({
                            "frames": r.frames,
                            "coupled": r.coupled,
                            "status": format!("{:?}", r.status),
                            "iterations": r.iterations,
                            "backend": format!("{:?}", r.path),
                            "reference_iterations": r.reference_iterations,
                            "objective_rel": r.objective_rel,
                            "x_diff": r.x_diff,
                            "core_s": r.core_s,
                            "reference_s": r.reference_s,
                            "agrees": r.agrees(),
                        })
                    })
                    .collect();
                serde_json::json!({ "rows": rows, "agree": agree })
            }
        })
    })?;
    json_of(ended)
}

/// `wmido compare`: the Fig. 4 and Fig. 7 rows on a model's default
/// motion (JSON text); with `out`, the CLI's files written there too.
#[pyfunction]
#[pyo3(signature = (model, out))]
fn compare(py: Python<'_>, model: Option<PathBuf>, out: Option<PathBuf>) -> PyResult<String> {
    use wmido::pipeline::compare::{chart, compare, to_csv, Row, FIG4_REFERENCE, FIG7_REFERENCE};
    let ended = detached(py, || -> Result<serde_json::Value, String> {
        let p = wmido::pipeline::input::prepare_default(model.as_deref())?;
        let (fig4, fig7) = compare(&p)?;
        if let Some(out) = &out {
            std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
            write_atomic(&out.join("fig4.csv"), &to_csv(&fig4, FIG4_REFERENCE))?;
            write_atomic(&out.join("fig7.csv"), &to_csv(&fig7, FIG7_REFERENCE))?;
            chart(&fig4, FIG4_REFERENCE, "Fig. 4: cost and solve time")?.write(out, "fig4")?;
            chart(&fig7, FIG7_REFERENCE, "Fig. 7: window and step")?.write(out, "fig7")?;
        }
        let rows = |rows: &[Row]| -> Vec<serde_json::Value> {
            rows.iter()
                .map(|r| {
                    serde_json::json!({
                        "label": r.label,
                        "criterion": r.criterion,
                        "window": r.window,
                        "step": r.step,
                        "activation_dynamics": r.activation_dynamics,
                        "cost": r.cost,
                        "seconds": r.seconds,
                        "failed": r.failed,
                        "max_activation_step": r.max_activation_step,
                    })
                })
                .collect()
        };
        Ok(serde_json::json!({
            "fig4": rows(&fig4),
            "fig4_reference": FIG4_REFERENCE,
            "fig7": rows(&fig7),
            "fig7_reference": FIG7_REFERENCE,
        }))
    })?;
    json_of(ended)
}

/// A detached run's JSON value as text, its error as [`WmidoError`].
fn json_of(ended: Ended<Result<serde_json::Value, String>>) -> PyResult<String> {
    match ended {
        Ended::Signal(e) => Err(e),
        Ended::Done(Err(e)) => Err(WmidoError::new_err(e)),
        Ended::Done(Ok(v)) => Ok(v.to_string()),
    }
}

/// The module.
#[pymodule]
fn _wmido(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WmidoError", m.py().get_type::<WmidoError>())?;
    m.add_class::<Options>()?;
    m.add_class::<Run>()?;
    m.add_function(wrap_pyfunction!(options, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(motion_text, m)?)?;
    m.add_function(wrap_pyfunction!(complete, m)?)?;
    m.add_function(wrap_pyfunction!(verify, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    Ok(())
}
