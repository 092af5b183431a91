//! Argument types shared by several subcommands.

use clap::ValueEnum;
use wmido::pipeline::smoothing::Derivatives;

/// `--derivatives`.
#[derive(Clone, Copy, ValueEnum)]
pub enum DerivativesArg {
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
pub struct Cutoff(pub Option<f64>);

/// Parses `--cutoff-hz`.
pub fn parse_cutoff(s: &str) -> Result<Cutoff, String> {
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
