//! `wmido batch`: a CSV manifest of trials, each row parsed by `wmido
//! solve`'s own argument parser (the same names, values and defaults),
//! solved by [`wmido::pipeline::batch`].

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use clap::Parser;
use wmido::pipeline::batch::{self, Outcome, Status, Trial};
use wmido::pipeline::solve::INTERRUPT;

use crate::{out, Error};

/// The manifest's columns: `wmido solve`'s options without the dashes
/// (`--quiet` is the batch's own); `_` may stand for `-`.
const COLUMNS: [&str; 21] = [
    "model",
    "motion",
    "method",
    "window",
    "step",
    "criterion",
    "activation-dynamics",
    "out",
    "plots",
    "solver",
    "reserves",
    "muscle-model",
    "cutoff-hz",
    "derivatives",
    "external-loads",
    "actuators",
    "tendon",
    "glenoid",
    "min-activation",
    "speeds",
    "store",
];

/// The columns holding paths, taken relative to the manifest's folder.
const PATHS: [&str; 6] = [
    "model",
    "motion",
    "out",
    "external-loads",
    "actuators",
    "glenoid",
];

/// Solve many trials listed in a CSV manifest, on all cores, resumably.
///
/// The manifest is CSV: a header naming its columns, then one trial per
/// line. The columns are `wmido solve`'s options without the leading
/// dashes, with the same values and defaults: model, motion, method,
/// window, step, criterion, activation-dynamics, out, plots, solver,
/// reserves, muscle-model, cutoff-hz, derivatives, external-loads,
/// actuators, tendon, glenoid, min-activation, speeds, store (`_` may
/// stand for `-`). `out` is required and distinct per trial; every
/// other column may be left out or left empty (then `wmido solve`'s
/// default: e.g. no model is the embedded upper-limb model). Relative
/// paths are relative to the manifest's folder. Blank lines and lines
/// starting with `#` are skipped; a field may be in double quotes ("" for
/// a quote inside).
///
/// Each trial's outputs are exactly those of `wmido solve` with the same
/// options. A trial whose folder holds a summary.json of a finished run of
/// its method is complete and skipped, so a killed batch rerun solves only
/// the rest. A failing trial is reported and the others go on. At the end
/// a table of every trial (solved, skipped, failed, interrupted, not-run)
/// is printed and written to batch_summary.csv.
///
/// Exit status: 0 when every trial is solved or skipped, 1 when some
/// failed, 2 for a bad manifest or arguments (nothing run), 130 after
/// Ctrl-C (running trials write the frames solved and are not complete).
#[derive(clap::Args)]
pub struct Args {
    /// The manifest (CSV).
    manifest: PathBuf,
    /// Trials solved at once, each on its own thread [default: the number
    /// of cores].
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Run only the I-th of N slices of the manifest (1 <= I <= N; trial k,
    /// counted from 0 in manifest order, is in slice k mod N + 1), e.g.
    /// `--shard $SLURM_ARRAY_TASK_ID/4` with `--array=1-4`.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    shard: Option<(usize, usize)>,
    /// The summary table's file [default: batch_summary.csv beside the
    /// manifest, batch_summary.I-of-N.csv with --shard].
    #[arg(long, value_name = "FILE")]
    summary: Option<PathBuf>,
    /// Print nothing but errors (no progress, no table; batch_summary.csv
    /// is still written).
    #[arg(long)]
    quiet: bool,
}

/// One manifest row, parsed by `wmido solve`'s parser.
#[derive(Parser)]
#[command(no_binary_name = true)]
struct Row {
    #[command(flatten)]
    solve: crate::solve::Args,
}

/// `--shard I/N`.
fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("expected I/N with 1 <= I <= N, got `{s}`");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Runs `wmido batch`.
pub fn run(a: Args) -> Result<(), Error> {
    let trials = read_manifest(&a.manifest, a.quiet)?;
    let total = trials.len();
    let trials = match a.shard {
        Some((i, n)) => batch::shard(trials, i, n)?,
        None => trials,
    };
    let jobs = match a.jobs {
        Some(0) => return Err(Error::usage("--jobs must be at least 1")),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let dir = a.manifest.parent().unwrap_or(Path::new(""));
    let summary = a.summary.clone().unwrap_or_else(|| match a.shard {
        Some((i, n)) => dir.join(format!("batch_summary.{i}-of-{n}.csv")),
        None => dir.join("batch_summary.csv"),
    });
    if let Err(e) = ctrlc::set_handler(|| INTERRUPT.store(true, Ordering::Relaxed)) {
        wmido::note!(
            "wmido batch: cannot handle Ctrl-C ({e}); an interrupt will lose the running trials"
        );
    }
    if !a.quiet {
        wmido::note!(
            "wmido batch: {} trials{} on {jobs} threads",
            trials.len(),
            a.shard.map_or(String::new(), |(i, n)| format!(
                " (slice {i}/{n} of {total})"
            ))
        );
    }
    let bar = progress_bar(trials.len(), a.quiet);
    let done = |o: &Outcome| {
        bar.inc(1);
        if let Status::Failed(e) = &o.status {
            bar.suspend(|| wmido::note!("wmido batch: line {}: {e}", o.line));
        }
    };
    let outcomes = batch::run(&trials, jobs, &done);
    bar.finish_and_clear();
    batch::write_summary(&summary, &outcomes)?;
    if !a.quiet {
        print_table(&outcomes);
        out!("wrote {}", summary.display());
    }
    let count = |w: &str| outcomes.iter().filter(|o| o.status.word() == w).count();
    let (failed, interrupted) = (count("failed"), count("interrupted") + count("not-run"));
    if INTERRUPT.load(Ordering::Relaxed) {
        return Err(Error::interrupted(format!(
            "interrupted: {interrupted} trials not complete, {failed} failed; rerun to finish them"
        )));
    }
    if failed > 0 {
        return Err(Error {
            code: 1,
            message: format!("{failed} of {} trials failed", outcomes.len()),
        });
    }
    Ok(())
}

/// Progress across trials on stderr (drawn only on a terminal).
fn progress_bar(trials: usize, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::with_draw_target(
        Some(trials as u64),
        indicatif::ProgressDrawTarget::stderr_with_hz(4),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} {wide_bar} {pos}/{len} trials, {eta} left",
    ) {
        b.set_style(style);
    }
    b
}

/// The summary table on stdout.
fn print_table(outcomes: &[Outcome]) {
    out!(
        "{:>5}  {:<11}  {:<6}  {:<6}  {:>7}  {:>14}  {:>9}  out / error",
        "line",
        "status",
        "method",
        "crit.",
        "frames",
        "total cost",
        "wall s"
    );
    for o in outcomes {
        let (m, c, fr, cost, wall) = o.figures.as_ref().map_or_else(Default::default, |f| {
            (
                f.method.clone(),
                f.criterion.clone(),
                f.frames.to_string(),
                format!("{:.6e}", f.total_cost),
                format!("{:.2}", f.wall_seconds),
            )
        });
        let tail = match &o.status {
            Status::Failed(e) => e.clone(),
            _ => o.out.display().to_string(),
        };
        out!(
            "{:>5}  {:<11}  {m:<6}  {c:<6}  {fr:>7}  {cost:>14}  {wall:>9}  {tail}",
            o.line,
            o.status.word()
        );
    }
}

/// The manifest's trials, each row checked completely before any is run.
///
/// # Errors
/// `FILE: line L: field F: problem` for the first bad row (or `FILE: line
/// L: column C: ...` for a bad header); two trials with one output folder.
fn read_manifest(path: &Path, quiet: bool) -> Result<Vec<Trial>, Error> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| Error::usage(format!("{name}: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (header_line, header) = lines
        .next()
        .ok_or_else(|| Error::usage(format!("{name}: no header line (an empty manifest)")))?;
    let header =
        split(header).map_err(|e| Error::usage(format!("{name}: line {header_line}: {e}")))?;
    let mut columns = Vec::with_capacity(header.len());
    for h in &header {
        let c = h.trim().replace('_', "-");
        if !COLUMNS.contains(&c.as_str()) {
            return Err(Error::usage(format!(
                "{name}: line {header_line}: column `{h}`: not a `wmido solve` option (known: {})",
                COLUMNS.join(", ")
            )));
        }
        if columns.contains(&c) {
            return Err(Error::usage(format!(
                "{name}: line {header_line}: column `{h}`: given twice"
            )));
        }
        columns.push(c);
    }
    if !columns.iter().any(|c| c == "out") {
        return Err(Error::usage(format!(
            "{name}: line {header_line}: no `out` column (each trial's output folder)"
        )));
    }
    let mut trials: Vec<Trial> = Vec::new();
    for (line, text) in lines {
        let at = |field: &str, e: &str| {
            Error::usage(format!("{name}: line {line}: field `{field}`: {e}"))
        };
        let fields = split(text).map_err(|e| Error::usage(format!("{name}: line {line}: {e}")))?;
        if fields.len() != columns.len() {
            return Err(Error::usage(format!(
                "{name}: line {line}: {} fields, the header has {}",
                fields.len(),
                columns.len()
            )));
        }
        let mut args: Vec<[String; 2]> = Vec::new();
        for (c, f) in columns.iter().zip(&fields) {
            let f = f.trim();
            if f.is_empty() {
                continue;
            }
            let value = if PATHS.contains(&c.as_str()) && Path::new(f).is_relative() {
                dir.join(f).display().to_string()
            } else {
                f.to_owned()
            };
            args.push([format!("--{c}"), value]);
        }
        if !args.iter().any(|[c, _]| c == "--out") {
            return Err(at("out", "empty: each trial needs its output folder"));
        }
        let parse = |args: &[[String; 2]]| {
            // quiet: the notes are the batch's own, with the line
            let mut v: Vec<String> = args.iter().flatten().cloned().collect();
            v.push("--quiet".into());
            Row::try_parse_from(v)
        };
        let row = match parse(&args) {
            Ok(row) => row,
            Err(e) => {
                // the field that fails alone names the problem
                let field = args
                    .iter()
                    .find(|a| {
                        let mut one = vec![(*a).clone()];
                        if a[0] != "--out" {
                            one.push(["--out".into(), "x".into()]);
                        }
                        parse(&one).is_err()
                    })
                    .map_or("?".to_owned(), |a| a[0].trim_start_matches("--").to_owned());
                return Err(at(&field, &Error::from_clap(e).message));
            }
        };
        if !quiet {
            note_ignored(&name.to_string(), line, &args);
        }
        let mut opts = crate::solve::options(row.solve)
            .map_err(|e| Error::usage(format!("{name}: line {line}: {}", e.message)))?;
        opts.quiet = true;
        if let Some(t) = trials.iter().find(|t| t.opts.out == opts.out) {
            return Err(at(
                "out",
                &format!(
                    "{} is line {}'s output folder too",
                    opts.out.display(),
                    t.line
                ),
            ));
        }
        trials.push(Trial { line, opts });
    }
    Ok(trials)
}

/// Notes on stderr the fields of a row that its method does not use (as
/// `wmido solve` notes its options); they are ignored.
fn note_ignored(file: &str, line: usize, args: &[[String; 2]]) {
    let method = args
        .iter()
        .find(|[c, _]| c == "--method")
        .map_or("wmido", |[_, v]| v.as_str());
    let unused: &[&str] = match method {
        "so" | "mso" => &["--window", "--step", "--activation-dynamics", "--store"],
        "eid" => &["--window", "--step"],
        _ => &["--store"],
    };
    let ignored: Vec<&str> = args
        .iter()
        .map(|[c, _]| c.as_str())
        .filter(|c| unused.contains(c))
        .map(|c| c.trim_start_matches("--"))
        .collect();
    if !ignored.is_empty() {
        wmido::note!(
            "wmido batch: note: {file}: line {line}: {} ignored: method {method} does not use it",
            ignored.join(", ")
        );
    }
}

/// One CSV line's fields: separated by commas, each optionally in double
/// quotes (`""` for a quote inside).
fn split(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut was_quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') if field.trim().is_empty() && !was_quoted => {
                field.clear();
                quoted = true;
                was_quoted = true;
            }
            (false, '"') => return Err("a quote inside an unquoted field".into()),
            (false, ',') => {
                fields.push(std::mem::take(&mut field));
                was_quoted = false;
            }
            (false, c) if was_quoted && c.is_whitespace() => {}
            (false, _) if was_quoted => return Err("text after a closing quote".into()),
            (false, c) => field.push(c),
        }
    }
    if quoted {
        return Err("an unclosed quote".into());
    }
    fields.push(field);
    Ok(fields)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_quoted_fields() {
        assert_eq!(
            split("a, \"b,c\" ,\"d\"\"e\",").unwrap(),
            ["a", "b,c", "d\"e", ""]
        );
        assert!(split("a,\"b").is_err());
        assert!(split("a,b\"c").is_err());
        assert!(split("\"a\"b").is_err());
    }

    #[test]
    fn shard_argument() {
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        assert!(parse_shard("0/4").is_err());
        assert!(parse_shard("5/4").is_err());
        assert!(parse_shard("1").is_err());
    }
}
