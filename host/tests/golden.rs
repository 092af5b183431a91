//! Bit identity of `wmido solve` across refactorings: every output file of
//! the default run and of the arm2d run has the SHA-256 recorded in
//! `host/tests/golden/*.sha256` (issue #15: "behaviour unchanged to the
//! bit"). The hashes were recorded from main at commit 8a20ef7, before the
//! redesign, and the two reaction tables' again when their columns got
//! names (issue #16: `lambda_<i>` became `<joint>_on_<child>_in_ground_fx`
//! and so on; the rows unchanged), and summary.json's when it said what the
//! muscles were (issue #17: `tendon`, `passive_force`, `muscles` with
//! `equilibrium_tendons`) and which speeds it took (`speeds`), its other
//! lines unchanged; the default run's bundle-force plot when its SO curve
//! came from the active-set method (issue #18: the exact optimum of each
//! frame instead of the interior-point method's, within its 1e-8; the
//! WMIDO outputs unchanged), and both runs' tables, plots and summaries
//! when the active-set method took the windows with rate rows too (issue
//! #18: 132 of the default run's 140 WMIDO windows; activations within
//! 9.0e-5, muscle forces 0.013 N, reactions 0.0073 N and the total cost
//! 1.3e-8 relative of the interior-point method's); summary.json is
//! hashed without its two wall-time lines
//! (`wall_seconds`, `realtime_factor`), the only values that differ between
//! runs.
//!
//! A change that alters any number, column, plot pixel or file name fails
//! here. When a change is meant to alter the output (a new column, a better
//! algorithm), re-record the hashes in the same commit and say why in its
//! message:
//!
//! A failing run prints the new `hash  file` lines to paste into the file.

use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

/// `file -> hex SHA-256` as recorded.
fn recorded(name: &str) -> Vec<(String, String)> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{name}.sha256"));
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .map(|l| {
            let (hash, file) = l.split_once("  ").expect("`hash  file` lines");
            (file.to_string(), hash.to_string())
        })
        .collect()
}

/// The SHA-256 of an output file as recorded: summary.json without its
/// wall-time lines.
fn digest(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap();
    let bytes = if path.file_name().unwrap() == "summary.json" {
        let text = String::from_utf8(bytes).unwrap();
        let mut kept = String::new();
        for line in text.lines() {
            if !line.contains("\"wall_seconds\"") && !line.contains("\"realtime_factor\"") {
                kept.push_str(line);
                kept.push('\n');
            }
        }
        kept.into_bytes()
    } else {
        bytes
    };
    Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Runs `wmido solve <args> --out DIR` and checks every file in DIR against
/// the recorded hashes (the same set of files, each with its hash).
fn check(name: &str, args: &[&str]) {
    let out = std::env::temp_dir().join(format!("wmido-golden-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_wmido"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .arg("solve")
        .args(args)
        .arg("--quiet")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut written: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    let recorded = recorded(name);
    let names: Vec<String> = recorded.iter().map(|(f, _)| f.clone()).collect();
    assert_eq!(written, names, "{name}: the set of output files changed");
    let now: Vec<String> = names.iter().map(|f| digest(&out.join(f))).collect();
    let changed: Vec<&str> = recorded
        .iter()
        .zip(&now)
        .filter(|((_, hash), new)| hash != *new)
        .map(|((file, _), _)| file.as_str())
        .collect();
    let lines: String = names
        .iter()
        .zip(&now)
        .map(|(f, h)| format!("{h}  {f}\n"))
        .collect();
    assert!(
        changed.is_empty(),
        "{name}: output changed in {changed:?}; now:\n{lines}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn default_run_is_bit_identical_to_the_recorded_one() {
    check("default", &[]);
}

#[test]
fn arm2d_run_is_bit_identical_to_the_recorded_one() {
    check("arm2d", &["--model", "models/arm2d"]);
}
