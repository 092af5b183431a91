//! `wmido batch`: many trials (each a [`SolveOptions`]) solved on several
//! threads, each exactly as [`solve::run`] writes it, resumable and
//! shardable.
//!
//! - **Complete.** A trial is complete when its output folder holds a
//!   `summary.json` that says `"interrupted": false` and was written with
//!   the trial's options ([`complete`]): [`solve::run`] writes that file last, after every table and
//!   plot has been renamed into place, so a killed batch leaves its running
//!   trials incomplete, and a rerun solves exactly those and the ones never
//!   started ([`Status::Skipped`] for the rest), after removing the
//!   temporary files a killed run left in their folders.
//! - **Shards.** [`shard`] keeps trial `k` (0-based, in manifest order) in
//!   shard `k mod N + 1`: the shards are disjoint, together the whole
//!   manifest, and need nothing but the manifest and `I/N`.
//! - **Failures.** A trial's error (or panic) is its [`Status::Failed`];
//!   the other trials go on.
//! - **Ctrl-C** ([`solve::INTERRUPT`]): no trial is started after it; the
//!   running ones write the frames solved ([`Status::Interrupted`], not
//!   complete) and the rest are [`Status::NotRun`].

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::formats::output::write_atomic;
use wmido_core::Criterion;

use crate::pipeline::solve::{self, MethodKind, SolveOptions, INTERRUPT};

/// One trial of a manifest.
#[derive(Clone, Debug)]
pub struct Trial {
    /// The manifest line it came from (1-based), for the messages and the
    /// summary.
    pub line: usize,
    /// What to solve and where to write it (`opts.out`).
    pub opts: SolveOptions,
}

/// How a trial ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Solved and written by this run.
    Solved,
    /// Complete already (see the [module docs](self)); not solved again.
    Skipped,
    /// The error, one line (nothing of the trial's is left under a final
    /// name, as [`solve::run`] promises).
    Failed(String),
    /// Stopped by Ctrl-C: the frames solved were written, the trial is not
    /// complete.
    Interrupted,
    /// Not started (Ctrl-C came first).
    NotRun,
}

impl Status {
    /// The word in the summary table.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Solved => "solved",
            Status::Skipped => "skipped",
            Status::Failed(_) => "failed",
            Status::Interrupted => "interrupted",
            Status::NotRun => "not-run",
        }
    }
}

/// One row of the summary table: the trial, its status and the figures of
/// its `summary.json` (this run's, or the earlier one's when skipped;
/// `None` when there is none).
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Manifest line (1-based).
    pub line: usize,
    /// Output folder.
    pub out: PathBuf,
    /// How it ended.
    pub status: Status,
    /// Its figures.
    pub figures: Option<Figures>,
}

/// The figures of a trial the summary table shows (from [`solve::Summary`]
/// or its `summary.json`).
#[derive(Clone, Debug, PartialEq)]
pub struct Figures {
    /// Method name (`so`, `mso`, `eid`, `wmido`).
    pub method: String,
    /// Criterion name.
    pub criterion: String,
    /// Frames solved.
    pub frames: usize,
    /// Windows solved.
    pub windows: usize,
    /// Sum of the frames' criterion values.
    pub total_cost: f64,
    /// Frames whose window did not end solved.
    pub infeasible_frames: usize,
    /// Largest GH reaction magnitude, N (0 without a glenoid).
    pub peak_gh_force_n: f64,
    /// Wall time of the march, s.
    pub wall_seconds: f64,
}

impl From<&solve::Summary> for Figures {
    fn from(s: &solve::Summary) -> Figures {
        Figures {
            method: s.method.clone(),
            criterion: s.criterion.clone(),
            frames: s.frames,
            windows: s.windows,
            total_cost: s.total_cost,
            infeasible_frames: s.infeasible_frames,
            peak_gh_force_n: s.peak_gh_force_n,
            wall_seconds: s.wall_seconds,
        }
    }
}

/// The trials of shard `i` of `n` (1 <= i <= n): trial `k` (0-based) is
/// in shard `k mod n + 1`.
///
/// # Errors
/// `i` or `n` out of range.
pub fn shard(trials: Vec<Trial>, i: usize, n: usize) -> Result<Vec<Trial>, String> {
    if n == 0 || i == 0 || i > n {
        return Err(format!("--shard I/N needs 1 <= I <= N, got {i}/{n}"));
    }
    Ok(trials
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % n == i - 1)
        .map(|(_, t)| t)
        .collect())
}

/// The figures of a complete trial's `summary.json` in `opts.out`, `None`
/// when the trial is not complete: no file, unreadable, interrupted, or
/// written by a run with other options than `opts` (as far as
/// summary.json records them: method, criterion when given, WMIDO's
/// window and step, activation dynamics, solver, reserves, muscle model,
/// cut-off and derivatives).
pub fn complete(opts: &SolveOptions) -> Option<Figures> {
    let text = std::fs::read_to_string(opts.out.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let name = format!("{:?}", opts.method).to_lowercase();
    let activation_dynamics = match opts.method {
        MethodKind::So => false,
        MethodKind::Mso => true,
        MethodKind::Eid | MethodKind::Wmido => opts.activation_dynamics,
    };
    let criterion = match (opts.want_j1, opts.criterion) {
        (true, _) => Some("j1"),
        (false, Some(Criterion::J2)) => Some("j2"),
        (false, Some(Criterion::SumSquares)) => Some("sumsq"),
        (false, _) => None,
    };
    let count = |k: &str| v[k].as_u64().and_then(|x| usize::try_from(x).ok());
    let same = v["interrupted"].as_bool() == Some(false)
        && v["method"].as_str() == Some(&name)
        && criterion.is_none_or(|c| v["criterion"].as_str() == Some(c))
        && (opts.method != MethodKind::Wmido
            || (count("window") == Some(opts.window) && count("step") == Some(opts.step)))
        && v["activation_dynamics"].as_bool() == Some(activation_dynamics)
        && v["solver"].as_str() == Some(if opts.clarabel { "clarabel" } else { "core" })
        && v["reserves_nm"].as_f64() == opts.reserves
        && v["muscle_model"].as_str() == Some(&format!("{:?}", opts.force_model).to_lowercase())
        && v["cutoff_hz"].as_f64() == opts.cutoff_hz
        && v["derivatives"].as_str() == Some(&format!("{:?}", opts.derivatives).to_lowercase());
    if !same {
        return None;
    }
    Some(Figures {
        method: name,
        criterion: v["criterion"].as_str()?.to_owned(),
        frames: count("frames")?,
        windows: count("windows")?,
        total_cost: v["total_cost"].as_f64()?,
        infeasible_frames: count("infeasible_frames")?,
        peak_gh_force_n: v["peak_gh_force_n"].as_f64()?,
        wall_seconds: v["wall_seconds"].as_f64()?,
    })
}

/// Runs `trials` on `jobs` threads (at least one), skipping the complete
/// ones; `done(outcome)` is called (from the worker threads, one at a
/// time) as each trial ends. Returns the outcomes in the trials' order.
/// Every trial runs with `quiet` set (no progress bar of its own).
pub fn run(trials: &[Trial], jobs: usize, done: &(dyn Fn(&Outcome) + Sync)) -> Vec<Outcome> {
    let next = AtomicUsize::new(0);
    let outcomes: Vec<Mutex<Option<Outcome>>> = trials.iter().map(|_| Mutex::new(None)).collect();
    let report = Mutex::new(());
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, trials.len().max(1)) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(trial) = trials.get(k) else { break };
                let outcome = run_one(trial);
                {
                    let _one_at_a_time = report.lock().unwrap_or_else(|e| e.into_inner());
                    done(&outcome);
                }
                *outcomes[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
            });
        }
    });
    outcomes
        .into_iter()
        .zip(trials)
        .map(|(o, t)| {
            o.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or_else(|| Outcome {
                    line: t.line,
                    out: t.opts.out.clone(),
                    status: Status::NotRun,
                    figures: None,
                })
        })
        .collect()
}

/// One trial: skipped when complete, not started after Ctrl-C, else
/// solved (a panic is caught and becomes the trial's failure).
fn run_one(trial: &Trial) -> Outcome {
    let outcome = |status, figures| Outcome {
        line: trial.line,
        out: trial.opts.out.clone(),
        status,
        figures,
    };
    if let Some(f) = complete(&trial.opts) {
        return outcome(Status::Skipped, Some(f));
    }
    if INTERRUPT.load(Ordering::Relaxed) {
        return outcome(Status::NotRun, None);
    }
    if let Err(e) = remove_leftovers(&trial.opts.out) {
        return outcome(Status::Failed(e), None);
    }
    let mut opts = trial.opts.clone();
    opts.quiet = true;
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| solve::run(&opts))) {
        Ok(Ok(s)) if s.interrupted => outcome(Status::Interrupted, Some((&s).into())),
        Ok(Ok(s)) => outcome(Status::Solved, Some((&s).into())),
        Ok(Err(e)) if INTERRUPT.load(Ordering::Relaxed) => {
            outcome(Status::Failed(format!("interrupted: {e}")), None)
        }
        Ok(Err(e)) => outcome(Status::Failed(e), None),
        Err(_) => outcome(
            Status::Failed("internal error (panic, see stderr); please report it".into()),
            None,
        ),
    }
}

/// Removes from `out` the temporary files a killed run left
/// (`.NAME.tmp-PID` and `.NAME.tmp-fix-PID`, see
/// [`crate::formats::output`]); a trial's folder is written by one batch at
/// a time, so none of them is still being written.
///
/// # Errors
/// The I/O error, with the path.
fn remove_leftovers(out: &Path) -> Result<(), String> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Ok(()); // no folder yet
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let leftover = name.starts_with('.')
            && [".tmp-", ".tmp-fix-"].iter().any(|tag| {
                name.rsplit_once(tag).is_some_and(|(_, pid)| {
                    !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
                })
            });
        if leftover {
            std::fs::remove_file(e.path())
                .map_err(|err| format!("{}: {err}", e.path().display()))?;
        }
    }
    Ok(())
}

/// The header of [`summary_csv`].
pub const SUMMARY_COLUMNS: &str = "line,status,method,criterion,frames,windows,total_cost,infeasible_frames,peak_gh_force_n,wall_seconds,out,error";

/// The summary table as CSV ([`SUMMARY_COLUMNS`]; numbers in Rust's
/// shortest round-trip form, empty where a trial has no figures; `out` and
/// `error` quoted).
pub fn summary_csv(outcomes: &[Outcome]) -> String {
    let mut s = String::from(SUMMARY_COLUMNS);
    s.push('\n');
    for o in outcomes {
        let figures = o.figures.as_ref().map_or_else(
            || ",,,,,,,".to_owned(),
            |f| {
                format!(
                    "{},{},{},{},{},{},{},{}",
                    f.method,
                    f.criterion,
                    f.frames,
                    f.windows,
                    f.total_cost,
                    f.infeasible_frames,
                    f.peak_gh_force_n,
                    f.wall_seconds
                )
            },
        );
        let error = match &o.status {
            Status::Failed(e) => e.as_str(),
            _ => "",
        };
        s.push_str(&format!(
            "{},{},{},{},{}\n",
            o.line,
            o.status.word(),
            figures,
            quote(&o.out.display().to_string()),
            quote(error)
        ));
    }
    s
}

/// A CSV field in double quotes (inner quotes doubled).
fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// Writes [`summary_csv`] to `path` completely or not at all.
///
/// # Errors
/// The I/O error, with the path.
pub fn write_summary(path: &Path, outcomes: &[Outcome]) -> Result<(), String> {
    write_atomic(path, &summary_csv(outcomes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trials(n: usize) -> Vec<Trial> {
        (0..n)
            .map(|k| Trial {
                line: k + 2,
                opts: SolveOptions {
                    method: MethodKind::So,
                    quiet: true,
                    plots: false,
                    ..SolveOptions::new(PathBuf::from(format!("t{k}")))
                },
            })
            .collect()
    }

    #[test]
    fn shards_are_disjoint_and_together_the_whole() {
        let lines = |v: Vec<Trial>| v.into_iter().map(|t| t.line).collect::<Vec<_>>();
        let mut all: Vec<usize> = (1..=3)
            .flat_map(|i| lines(shard(trials(10), i, 3).unwrap()))
            .collect();
        assert_eq!(lines(shard(trials(10), 2, 3).unwrap()), [3, 6, 9]);
        all.sort_unstable();
        assert_eq!(all, (2..12).collect::<Vec<_>>());
        assert!(shard(trials(3), 0, 2).is_err());
        assert!(shard(trials(3), 3, 2).is_err());
        assert!(shard(trials(3), 1, 0).is_err());
    }

    #[test]
    fn summary_quotes_paths_and_errors() {
        let o = Outcome {
            line: 7,
            out: PathBuf::from("a\"b"),
            status: Status::Failed("x, y".into()),
            figures: None,
        };
        assert_eq!(
            summary_csv(&[o]).lines().nth(1),
            Some("7,failed,,,,,,,,,\"a\"\"b\",\"x, y\"")
        );
    }
}
