//! `wmido compare`.

use std::path::PathBuf;

use wmido::formats::output::write_atomic;
use wmido::pipeline::compare::{
    chart, compare, fig4_table, fig7_table, to_csv, FIG4_REFERENCE, FIG7_REFERENCE,
};
use wmido::pipeline::input::prepare_default;

use crate::{out, Error};

/// The paper's Fig. 4 and Fig. 7 comparisons on a model's default motion.
///
/// Fig. 4 (SO, EID,
/// WMIDO without and with activation dynamics, J1 and J2, cost and time
/// relative to EID) and Fig. 7 (window and step sweeps), printed and
/// written as fig4.csv and fig7.csv and as bar charts fig4/fig7 (.svg,
/// .png).
#[derive(clap::Args)]
pub struct Args {
    /// Model file or folder (with its default motion) [default: the
    /// embedded upper-limb model].
    #[arg(long)]
    model: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "wmido-out")]
    out: PathBuf,
}

/// Runs `wmido compare`.
pub fn run(a: Args) -> Result<(), Error> {
    let out = a.out;
    let p = prepare_default(a.model.as_deref())?;
    let (fig4, fig7) = compare(&p)?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    write_atomic(&out.join("fig4.csv"), &to_csv(&fig4, FIG4_REFERENCE))?;
    write_atomic(&out.join("fig7.csv"), &to_csv(&fig7, FIG7_REFERENCE))?;
    chart(&fig4, FIG4_REFERENCE, "Fig. 4: cost and solve time")?.write(&out, "fig4")?;
    chart(&fig7, FIG7_REFERENCE, "Fig. 7: window and step")?.write(&out, "fig7")?;
    out!("{}", fig4_table(&fig4).trim_end());
    out!("{}", fig7_table(&fig7).trim_end());
    out!("wrote {}", out.display());
    Ok(())
}
