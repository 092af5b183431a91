//! `wmido muscle-analysis` against OpenSim 4.6's own MuscleAnalysis
//! (AnalyzeTool, coordinates unfiltered) along arm26's recorded motion:
//! `host/tests/opensim_ref/muscle_analysis/`, written and checked by
//! `opensim/ref_muscle_analysis.py` (through `opensim/references.py`).
//! Every frame, every muscle, the length and the moment arm about every
//! coordinate, read back from the files the command writes.

mod common;

use std::path::{Path, PathBuf};

use wmido::pipeline::muscle_analysis::run;
use wmido::pipeline::prepare::PrepareOptions;

/// Muscle–tendon length, m (OpenSim's own path tests use 1e-6).
const LENGTH_TOL: f64 = 1e-6;
/// Moment arm, m.
const MOMENT_ARM_TOL: f64 = 1e-5;

/// Muscles whose wrapped paths do not meet the tolerances, with the
/// bounds (length m, moment arm m) measured on this motion, rounded up: a
/// regression guard. Empty: wmido's wraps follow OpenSim's constructions
/// (`tests/opensim_kinematics.rs`, KNOWN_WRAP_ERRORS); every muscle meets
/// the tolerances (measured: lengths 5.0e-12 m, moment arms 5.0e-13 m at
/// most, the references' precision).
const KNOWN: &[(&str, f64, f64)] = &[];

/// Column labels and rows of a CSV, `#` lines skipped.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let labels = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (labels, rows)
}

fn reference(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref/muscle_analysis")
        .join(name)
}

#[test]
fn arm26_muscle_analysis_matches_opensim() {
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    let out = tempfile::tempdir().unwrap();
    let pre = PrepareOptions {
        cutoff_hz: None,
        ..Default::default()
    };
    let w = run(
        Some(&dir.join("arm26.osim")),
        Some(&dir.join("arm26_InverseKinematics.mot")),
        &pre,
        out.path(),
    )
    .unwrap();
    assert_eq!(w.frames, 121);
    let tables: Vec<(String, String)> =
        std::iter::once(("Length".to_string(), "MuscleAnalysis_Length".to_string()))
            .chain(w.coordinates.iter().map(|c| {
                (
                    format!("MomentArm_{c}"),
                    format!("MuscleAnalysis_MomentArm_{c}"),
                )
            }))
            .collect();
    eprintln!("arm26 muscle analysis against OpenSim's, max error over 121 frames:");
    for (theirs, ours) in &tables {
        let (rl, rr) = csv(&reference(&format!("arm26_{theirs}.csv")));
        let (ol, or) = csv(&out.path().join(format!("{ours}.csv")));
        assert_eq!(rl, ol, "{ours}: columns");
        assert_eq!(rr.len(), or.len(), "{ours}: rows");
        let length = theirs == "Length";
        for c in 1..rl.len() {
            let mut worst = 0.0f64;
            for (a, b) in rr.iter().zip(&or) {
                assert!(
                    (a[0] - b[0]).abs() < 1e-9,
                    "{ours}: time {} vs {}",
                    b[0],
                    a[0]
                );
                worst = worst.max((a[c] - b[c]).abs());
            }
            let (tol_l, tol_ma) = KNOWN
                .iter()
                .find(|k| k.0 == rl[c])
                .map_or((LENGTH_TOL, MOMENT_ARM_TOL), |k| (k.1, k.2));
            let tol = if length { tol_l } else { tol_ma };
            eprintln!("  {theirs:<24} {:<9} {worst:.2e} (bound {tol:.0e})", rl[c]);
            assert!(worst <= tol, "{ours} {}: {worst:.3e} > {tol:.0e}", rl[c]);
        }
    }
}
