//! `wmido inverse-dynamics`.

use std::path::PathBuf;

use wmido::pipeline::prepare::PrepareOptions;

use crate::args::{parse_cutoff, Cutoff, DerivativesArg, Input};
use crate::{out, Error};

/// Joint moments along a motion, without muscles (OpenSim's inverse
/// dynamics).
///
/// The generalized force of every hinge coordinate (N·m), written as
/// inverse_dynamics.sto and .csv (columns `<coordinate>_moment`, as
/// OpenSim's). Joints must be hinges or welds (the embedded default
/// model's spherical joints are refused).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: Input,
    /// Low-pass cut-off of the coordinates (3rd-order Butterworth, forward
    /// and backward), Hz, or `off`.
    #[arg(long, value_parser = parse_cutoff, default_value = "6")]
    cutoff_hz: Cutoff,
    /// How speeds and accelerations are taken (`spline` reproduces
    /// OpenSim's InverseDynamicsTool).
    #[arg(long, value_enum, default_value = "differences")]
    derivatives: DerivativesArg,
    /// Output folder.
    #[arg(long, default_value = "wmido-out")]
    out: PathBuf,
}

/// Runs `wmido inverse-dynamics`: prints each coordinate's range.
pub fn run(a: Args) -> Result<(), Error> {
    let pre = PrepareOptions {
        cutoff_hz: a.cutoff_hz.0,
        derivatives: a.derivatives.into(),
        ..Default::default()
    };
    let id = wmido::pipeline::inverse_dynamics::run(
        a.input.model.as_deref(),
        a.input.motion.as_deref(),
        &pre,
        &a.out,
    )?;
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
        a.out.join("inverse_dynamics.sto").display()
    );
    Ok(())
}
