//! `wmido inverse-dynamics`.

use std::path::PathBuf;

use wmido::pipeline::prepare::PrepareOptions;

use crate::args::{parse_cutoff, Cutoff, DerivativesArg, Input};
use crate::{out, Error};

/// Joint moments along a motion, without muscles (OpenSim's inverse
/// dynamics).
///
/// The generalized force of every coordinate (N·m for an angle, N for a
/// length; for a spherical joint's Euler angles the force conjugate to
/// their rates), with gravity and optional external loads, constraint
/// forces left out, as OpenSim's InverseDynamicsTool; written as
/// inverse_dynamics.sto and .csv (columns `<coordinate>_moment` or
/// `<coordinate>_force` in multibody-tree order, as OpenSim's).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: Input,
    /// OpenSim ExternalLoads file (.xml, 4.x) whose forces act on the
    /// model (e.g. ground reactions); its data file is found beside it.
    #[arg(long, value_name = "FILE")]
    external_loads: Option<PathBuf>,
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
        a.external_loads.as_deref(),
        &pre,
        &a.out,
    )?;
    for (j, (c, rotational)) in id.coordinates.iter().zip(&id.rotational).enumerate() {
        let (lo, hi) = id
            .moments
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), m| {
                (lo.min(m[j]), hi.max(m[j]))
            });
        let unit = if *rotational { "N·m" } else { "N" };
        out!("{c}: {lo:.4} to {hi:.4} {unit}");
    }
    out!(
        "{} frames; wrote {}",
        id.time.len(),
        a.out.join("inverse_dynamics.sto").display()
    );
    Ok(())
}
