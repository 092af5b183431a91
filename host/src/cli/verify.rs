//! `wmido verify`.

use std::path::PathBuf;

use wmido::pipeline::input::prepare_default;
use wmido::pipeline::verify::{compare_run, verify_windows, VerifyRow, SYNTHETIC_CASES};

use crate::args::note_ignored;
use crate::{out, Error};

/// Check the core against clarabel 0.11.
///
/// On seeded synthetic windows of
/// paper size (21 reactions + 74 activations, 30 equations, 6 inequalities
/// per frame, k = 1 to 20), or with --model on every window of a model's
/// run; prints the agreement and the time ratio and exits with status 1 if
/// they disagree.
#[derive(clap::Args)]
pub struct Args {
    /// A model file or folder: compare the core with clarabel on every
    /// window of a WMIDO run (k = 10, l = 5, activation dynamics on) of
    /// its default motion, instead of on synthetic windows.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Seed of the synthetic windows (not used with --model) [default: 1].
    #[arg(long)]
    seed: Option<u64>,
    /// Timed repeats per solver and synthetic window, the best reported
    /// (not used with --model) [default: 3].
    #[arg(long)]
    repeats: Option<usize>,
}

/// Runs `wmido verify`.
pub fn run(a: Args) -> Result<(), Error> {
    match a.model {
        Some(model) => {
            note_ignored(
                "verify",
                &[
                    (a.seed.is_some(), "--seed"),
                    (a.repeats.is_some(), "--repeats"),
                ],
                "--model checks the model's own windows",
            );
            verify_model(model)
        }
        None => verify_synthetic(a.seed.unwrap_or(1), a.repeats.unwrap_or(3)),
    }
}

/// Every window of a WMIDO run on the model's default motion.
fn verify_model(model: PathBuf) -> Result<(), Error> {
    let prepared = prepare_default(Some(&model))?;
    let method = wmido_core::Method::wmido(10, 5, Some(Default::default()));
    let c = compare_run(&prepared, prepared.criterion, method)?;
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
        Ok(())
    } else {
        Err(Error::disagree("core and clarabel disagree"))
    }
}

/// The seeded synthetic windows of [`SYNTHETIC_CASES`], one table row each.
fn verify_synthetic(seed: u64, repeats: usize) -> Result<(), Error> {
    let rows = verify_windows(seed, &SYNTHETIC_CASES, repeats);
    out!("window   coupling  backend  core it  clarabel it  |Δf|/|f|   max |Δx|/(1+|x|)  core ms  clarabel ms  ratio");
    for r in &rows {
        out!("{}", table_row(r));
    }
    if rows.iter().all(VerifyRow::agrees) {
        out!("core and clarabel agree on every window (objective to 1e-7)");
        Ok(())
    } else {
        Err(Error::disagree(
            "core and clarabel disagree (see the table)",
        ))
    }
}

/// One synthetic window's line of the table.
fn table_row(r: &VerifyRow) -> String {
    format!(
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
    )
}
