//! A long recording for the scaling and memory runs of BENCHMARKS.md: the
//! default 701-frame abduction (or `--motion FILE`) repeated to `N` frames,
//! the time running on continuously, written as OpenSim storage row by row.
//!
//! ```sh
//! cargo run --release -p wmido-benches --example repeat_motion -- 360000 /tmp/hour.sto
//! ```

use std::io::{BufWriter, Write};
use std::path::PathBuf;

fn main() -> Result<(), String> {
    let usage = "usage: repeat_motion N OUT.sto [--motion FILE]";
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (frames, out) = match (args.first(), args.get(1)) {
        (Some(n), Some(out)) => (
            n.parse::<usize>()
                .map_err(|_| format!("{usage}: N = `{n}`"))?,
            PathBuf::from(out),
        ),
        _ => return Err(usage.into()),
    };
    let motion = match (args.get(2).map(String::as_str), args.get(3)) {
        (Some("--motion"), Some(p)) => {
            wmido::formats::motion::read_motion(p.as_ref()).map_err(|e| e.to_string())?
        }
        (None, _) => wmido::formats::default_model::load()?.1,
        _ => return Err(usage.into()),
    };
    let file = std::fs::File::create(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut w = BufWriter::new(file);
    wmido::formats::motion::write_repeated(&motion, frames, &mut w)
        .and_then(|()| w.flush())
        .map_err(|e| format!("{}: {e}", out.display()))?;
    println!("wrote {frames} frames to {}", out.display());
    Ok(())
}
