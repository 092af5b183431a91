//! `pipeline::solve::run_text`: a motion given as text (what the Python
//! package passes for arrays) gives the files `run` gives for a file of
//! that text, byte for byte; a bad row names the given name and its line.

use std::path::{Path, PathBuf};

use common::files;
use wmido::pipeline::solve::{run, run_text, MethodKind, SolveOptions};

mod common;

fn arm2d() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d")
}

fn fresh(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmido-text-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn options(out: PathBuf) -> SolveOptions {
    SolveOptions {
        model: Some(arm2d()),
        method: MethodKind::Mso,
        quiet: true,
        plots: false,
        ..SolveOptions::new(out)
    }
}

#[test]
fn text_equals_file() {
    let motion = arm2d().join("abduction.csv");
    let text = std::fs::read_to_string(&motion).unwrap();
    let (a, b) = (fresh("file"), fresh("text"));
    let mut from_file = options(a.clone());
    from_file.motion = Some(motion.clone());
    let sa = run(&from_file).unwrap();
    let sb = run_text(&options(b.clone()), &motion.display().to_string(), &text).unwrap();
    assert_eq!(sa.frames, 301);
    assert_eq!((sa.frames, sa.total_cost), (sb.frames, sb.total_cost));
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(fa.len(), 9, "four tables twice and summary.json");
    assert!(fa == fb, "the files differ");
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn bad_text_names_its_line() {
    let text = "time,shoulder_elevation,elbow_flexion\n0,0,0\n0.01,0.1,x\n";
    let out = fresh("bad");
    let e = run_text(&options(out.clone()), "<array>", text).unwrap_err();
    assert!(e.starts_with("<array>:3: elbow_flexion: "), "{e}");
    assert!(!out.exists(), "nothing written");
}
