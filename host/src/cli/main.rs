//! The `wmido` command line: parses the arguments and hands them to the
//! subcommand's module; each returns `Result<(), Error>`, and an error is
//! printed as one line (`wmido <subcommand>: <message>`) and becomes the
//! exit status it carries.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod args;
mod batch;
mod compare;
mod error;
mod export_frames;
mod inverse_dynamics;
mod muscle_analysis;
mod solve;
mod verify;

use error::Error;

/// `println!` that ignores a closed stdout (`wmido solve | head -1` must not
/// panic): the results are in the files, the line is a courtesy.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}
pub(crate) use out;

/// Muscle and joint reaction forces from recorded motion: WMIDO (Quental et
/// al. 2016), static optimization and extended inverse dynamics on one
/// allocation-free interior-point core.
///
/// Reads a musculoskeletal model (wmido's TOML or an OpenSim .osim) and a
/// motion (.mot, .sto or .csv); with no model, the embedded upper-limb model
/// and its 701-frame abduction.
#[derive(Parser)]
#[command(name = "wmido", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Solve(solve::Args),
    Batch(batch::Args),
    InverseDynamics(inverse_dynamics::Args),
    MuscleAnalysis(muscle_analysis::Args),
    Compare(compare::Args),
    ExportFrames(export_frames::Args),
    Verify(verify::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return Error::from_clap(e).report("wmido"),
    };
    let (name, result) = match cli.command {
        Command::Solve(a) => ("wmido solve", solve::run(a)),
        Command::Batch(a) => ("wmido batch", batch::run(a)),
        Command::InverseDynamics(a) => ("wmido inverse-dynamics", inverse_dynamics::run(a)),
        Command::MuscleAnalysis(a) => ("wmido muscle-analysis", muscle_analysis::run(a)),
        Command::Compare(a) => ("wmido compare", compare::run(a)),
        Command::ExportFrames(a) => ("wmido export-frames", export_frames::run(a)),
        Command::Verify(a) => ("wmido verify", verify::run(a)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => e.report(name),
    }
}
