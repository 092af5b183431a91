//! `wmido export-frames`.

use std::path::PathBuf;

use wmido::formats::output::write_atomic;
use wmido::pipeline::export::export_frames_rust;
use wmido::pipeline::input::prepare_default;

use crate::Error;

/// Write frames of a model's default motion as Rust source for the
/// firmware.
///
/// Each frame's equations of motion, muscle forces and glenoid axes, with
/// the model's constants and the WMIDO method, as the firmware's
/// tests/firmware/src/frames.rs holds them.
#[derive(clap::Args)]
pub struct Args {
    /// Model file or folder (with its default motion) [default: the
    /// embedded upper-limb model].
    #[arg(long)]
    model: Option<PathBuf>,
    /// First frame.
    #[arg(long, default_value_t = 0)]
    first: usize,
    /// Number of frames.
    #[arg(long, default_value_t = 60)]
    count: usize,
    /// WMIDO window k of the exported run (l = min(5, k)).
    #[arg(long, default_value_t = 10)]
    window: usize,
    /// Output Rust file.
    #[arg(long)]
    out: PathBuf,
}

/// Runs `wmido export-frames`.
pub fn run(a: Args) -> Result<(), Error> {
    let p = prepare_default(a.model.as_deref())?;
    let n = p.frames.len();
    if a.window == 0 {
        return Err(Error::usage("--window must be at least 1"));
    }
    let end = a.first.saturating_add(a.count);
    if a.count == 0 || end > n {
        return Err(Error::usage(format!(
            "frames {}..{end} are not within 0..{n}",
            a.first
        )));
    }
    write_atomic(&a.out, &export_frames_rust(&p, a.first, a.count, a.window))?;
    Ok(())
}
