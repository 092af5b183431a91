//! Issue #8: the streamed `wmido solve` holds no more heap for a long
//! recording than for a short one. A global allocator tracks the peak of
//! live heap bytes (this binary holds this one test, so nothing else runs
//! beside it).

use std::path::PathBuf;

use common::peak::{peak_of, Peak};
use wmido::formats::motion::{read_motion, write_repeated};
use wmido::pipeline::solve::{run, MethodKind, SolveOptions};

mod common;

#[global_allocator]
static GLOBAL: Peak = Peak;

/// A run of MSO (frame by frame with activation dynamics: the plots
/// solve SO alongside) on arm2d's abduction repeated to `frames` frames;
/// its peak heap, bytes.
fn mso_peak(dir: &std::path::Path, frames: usize, plots: bool) -> usize {
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d");
    let motion = dir.join(format!("m{frames}.sto"));
    if !motion.exists() {
        let m = read_motion(&models.join("abduction.csv")).unwrap();
        let mut w = std::io::BufWriter::new(std::fs::File::create(&motion).unwrap());
        write_repeated(&m, frames, &mut w).unwrap();
    }
    let opts = SolveOptions {
        model: Some(models),
        motion: Some(motion),
        method: MethodKind::Mso,
        quiet: true,
        plots,
        ..SolveOptions::new(dir.join(format!("out{frames}-{plots}")))
    };
    let peak = peak_of(|| {
        let s = run(&opts).unwrap();
        assert_eq!((s.frames, s.infeasible_frames), (frames, 0));
    });
    println!(
        "{frames} frames, plots {plots}: peak heap {} KiB",
        peak / 1024
    );
    peak
}

/// The march takes the same heap for 9,632 and 38,528 frames, to 16 KiB
/// (measured: 789 KiB both, once the spools' blocks of 4,096 records are
/// full, from 8,192 frames on); with the plots the long one peaks at
/// 6.6 MiB (the PNG and SVG of three charts, from at most 1,000 buckets a
/// line: bounded, though not constant, as it depends on what is drawn;
/// the test allows 16 MiB), while the 38,528 frames prepared in memory the
/// whole-series way take 89 MiB (checked: `prepare` of the long motion),
/// so a run that kept its frames would fail here.
#[test]
fn long_recordings_take_no_more_heap() {
    let dir = std::env::temp_dir().join(format!("wmido-memory-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (short, long) = (32 * 301, 128 * 301);
    let flat = [mso_peak(&dir, short, false), mso_peak(&dir, long, false)];
    assert!(
        flat[1] <= flat[0] + 16 * 1024,
        "the march's peak heap grew from {} to {} KiB",
        flat[0] / 1024,
        flat[1] / 1024
    );
    let plotted = mso_peak(&dir, long, true);
    assert!(plotted < 16 << 20, "with plots: {} KiB", plotted / 1024);
    // what holding every frame takes: the test would see it
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d");
    let model = wmido::formats::model::read_model(&models.join("model.toml")).unwrap();
    let motion = read_motion(&dir.join(format!("m{long}.sto"))).unwrap();
    let whole = peak_of(|| {
        let p = wmido::pipeline::prepare::prepare(&model, &motion, &Default::default()).unwrap();
        assert_eq!(p.frames.len(), long);
    });
    println!(
        "prepare, {long} frames in memory: peak heap {} KiB",
        whole / 1024
    );
    assert!(whole > flat[1] + (16 << 20), "{whole} bytes");
    let _ = std::fs::remove_dir_all(&dir);
}
