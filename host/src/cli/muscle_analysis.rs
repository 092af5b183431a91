//! `wmido muscle-analysis`.

use std::path::PathBuf;

use wmido::pipeline::prepare::PrepareOptions;

use crate::args::{parse_cutoff, Cutoff, Input};
use crate::{out, Error};

/// Muscle–tendon lengths and moment arms along a motion (OpenSim's
/// MuscleAnalysis).
///
/// Writes MuscleAnalysis_Length.sto and .csv (m) and, per coordinate,
/// MuscleAnalysis_MomentArm_<coordinate>.sto and .csv (m; −∂length/∂q, or
/// along the motion the model's constraints allow, as OpenSim's),
/// columns `time` and the muscles, as OpenSim's MuscleAnalysis names its
/// tables. Coordinates are taken as they are in the motion unless
/// --cutoff-hz is given (OpenSim's AnalyzeTool default: unfiltered).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: Input,
    /// Low-pass cut-off of the coordinates (3rd-order Butterworth, forward
    /// and backward), Hz, or `off`.
    #[arg(long, value_parser = parse_cutoff, default_value = "off")]
    cutoff_hz: Cutoff,
    /// Output folder.
    #[arg(long, default_value = "wmido-out")]
    out: PathBuf,
}

/// Runs `wmido muscle-analysis`: prints what it wrote.
pub fn run(a: Args) -> Result<(), Error> {
    let pre = PrepareOptions {
        cutoff_hz: a.cutoff_hz.0,
        ..Default::default()
    };
    let w = wmido::pipeline::muscle_analysis::run(
        a.input.model.as_deref(),
        a.input.motion.as_deref(),
        &pre,
        &a.out,
    )?;
    out!(
        "{} muscles, {} coordinates, {} frames; wrote {} and {} moment-arm tables in {}",
        w.muscles.len(),
        w.coordinates.len(),
        w.frames,
        w.files[0],
        w.coordinates.len(),
        a.out.display()
    );
    Ok(())
}
