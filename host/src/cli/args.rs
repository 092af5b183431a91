//! Argument types shared by several subcommands.

use std::path::PathBuf;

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

/// `--model` and `--motion`: what `solve` and `inverse-dynamics` read.
#[derive(clap::Args)]
pub struct Input {
    /// Model file (.toml), a folder holding one model and its default
    /// motion (e.g. models/arm2d), or an OpenSim .osim [default: the
    /// embedded upper-limb model and its 701-frame abduction].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Motion file (.mot, .sto or .csv) [default: the model's own motion].
    #[arg(long)]
    pub motion: Option<PathBuf>,
}

/// Notes on stderr the options given that do not apply (`(given, flag)`
/// pairs), and `why`; they are ignored.
pub fn note_ignored(subcommand: &str, flags: &[(bool, &str)], why: &str) {
    let ignored: Vec<&str> = flags
        .iter()
        .filter_map(|&(given, flag)| given.then_some(flag))
        .collect();
    if !ignored.is_empty() {
        wmido::note!(
            "wmido {subcommand}: note: {} ignored: {why}",
            ignored.join(", ")
        );
    }
}
