//! The `wmido` binary: `solve` on models/arm2d writes complete results; bad
//! arguments exit with status 2 and a one-line message (issue #6, part).

use std::path::{Path, PathBuf};
use std::process::Command;

use wmido::formats::motion::read_motion;

fn wmido() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wmido"))
}

fn arm2d() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d")
}

/// The run's summary.json.
fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// No temporary file (`.name.tmp-pid`) is left in `dir`.
fn assert_no_temporary(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name();
        assert!(
            !name.to_string_lossy().contains(".tmp"),
            "{name:?} left behind"
        );
    }
}

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmido-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn solve_arm2d_writes_every_file() {
    let out = out_dir("solve");
    let o = wmido()
        .args(["solve", "--plots", "off", "--model"])
        .arg(arm2d())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("301 frames in 60 windows"), "{stdout}");
    let summary = summary(&out);
    assert_eq!(summary["frames"], 301);
    assert_eq!(summary["infeasible_frames"], 0);
    assert_eq!(summary["method"], "wmido");
    assert_eq!(summary["window"], 10);
    assert_eq!(summary["step"], 5);
    assert!(summary["total_cost"].as_f64().unwrap() > 0.0);
    assert!(summary["peak_gh_force_n"].as_f64().unwrap() > 0.0);
    for key in [
        "criterion",
        "activation_dynamics",
        "windows",
        "max_iterations",
        "wall_seconds",
        "realtime_factor",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    // the .sto files read back with our own reader, with the right columns
    let names = [
        "deltoid",
        "supraspinatus",
        "pectoralis",
        "biceps",
        "brachialis",
        "triceps_lateral",
        "triceps_long",
        "teres",
    ];
    for table in ["activations", "excitations", "muscle_forces"] {
        let m = read_motion(&out.join(format!("{table}.sto"))).unwrap();
        assert_eq!(m.frames(), 301, "{table}");
        assert_eq!(m.names, names, "{table}");
        let c = read_motion(&out.join(format!("{table}.csv"))).unwrap();
        assert_eq!(c.names, m.names);
        assert_eq!(c.frames(), 301);
    }
    let a = read_motion(&out.join("activations.sto")).unwrap();
    assert!(a
        .values
        .iter()
        .flatten()
        .all(|v| (-1e-9..=1.0 + 1e-9).contains(v)));
    let r = read_motion(&out.join("reactions.sto")).unwrap();
    assert!(r.names.iter().any(|n| n == "gh_ratio_inferior"));
    // the reactions are named for their joint, child body, frame and
    // component, after OpenSim's JointReaction (arm2d: two hinges, each
    // three forces in ground and two couples perpendicular to its axis)
    let mut expected = Vec::new();
    for stem in ["shoulder_on_humerus", "elbow_on_forearm"] {
        for c in [
            "in_ground_fx",
            "in_ground_fy",
            "in_ground_fz",
            "m_perp1",
            "m_perp2",
        ] {
            expected.push(format!("{stem}_{c}"));
        }
    }
    assert_eq!(r.names[..10], expected[..]);
    assert_eq!(r.names[10], "gh_magnitude");
    // --plots off: no plot files
    assert!(!out.join("activations.svg").exists());
    // no temporary file left behind
    assert_no_temporary(&out);
    let _ = std::fs::remove_dir_all(&out);
}

/// `wmido solve` with no model runs the embedded default from a directory
/// that holds nothing of the repository.
#[test]
fn solve_with_no_arguments_runs_the_embedded_default() {
    let cwd = out_dir("default");
    std::fs::create_dir_all(&cwd).unwrap();
    let o = wmido()
        .args(["solve", "--quiet"])
        .current_dir(&cwd)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = cwd.join("wmido-out");
    let summary = summary(&out);
    assert_eq!(summary["frames"], 701);
    assert_eq!(summary["infeasible_frames"], 0);
    assert_eq!(summary["windows"], 140);
    assert_eq!(summary["activation_dynamics"], true);
    let gh = summary["peak_gh_force_n"].as_f64().unwrap();
    assert!((0.6 * 735.75..=735.75).contains(&gh), "peak GH {gh} N");
    for table in ["activations", "excitations", "muscle_forces", "reactions"] {
        for ext in ["sto", "csv"] {
            let m = read_motion(&out.join(format!("{table}.{ext}"))).unwrap();
            assert_eq!(m.frames(), 701, "{table}.{ext}");
        }
    }
    let a = read_motion(&out.join("activations.sto")).unwrap();
    assert_eq!(a.names.len(), 74);
    for (stem, title) in [
        ("gh_elevation", "Glenohumeral reaction force"),
        ("bundle_forces", "without (SO)"),
        ("activations", "Activations"),
    ] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains(title), "{stem}.svg");
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{stem}.png");
    }
    let _ = std::fs::remove_dir_all(&cwd);
}

#[test]
fn bad_arguments_exit_2_with_one_line() {
    let out = out_dir("bad");
    let cases: [(&[&str], &str); 6] = [
        (&["solve", "--reserves", "0", "--step", "5"], "--reserves"),
        (
            &["solve", "--motion", "/nonexistent/walk.mot"],
            "/nonexistent/walk.mot",
        ),
        (&["solve", "--step", "0"], "--step"),
        (&["solve", "--window", "4", "--step", "5"], "--step"),
        (&["solve", "--method", "simplex"], "simplex"),
        (
            &["solve", "--model", "/nonexistent/model.toml"],
            "/nonexistent/model.toml",
        ),
    ];
    for (args, needle) in cases {
        let mut cmd = wmido();
        cmd.args(args).arg("--out").arg(&out);
        if args.contains(&"--step") && !args.contains(&"--model") {
            cmd.arg("--model").arg(arm2d());
        }
        let o = cmd.output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
    assert!(!out.exists(), "a failed run wrote output");
}

#[test]
fn verify_compares_every_window_of_a_model_run_with_clarabel() {
    let o = wmido()
        .args(["verify", "--model"])
        .arg(arm2d())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.starts_with("60 windows:"), "{stdout}");
    assert!(stdout.contains("not solved: core 0"), "{stdout}");
}

#[test]
fn two_runs_write_identical_tables() {
    let (a, b) = (out_dir("det-a"), out_dir("det-b"));
    for out in [&a, &b] {
        let o = wmido()
            .args(["solve", "--quiet", "--model"])
            .arg(arm2d())
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success());
        assert!(o.stdout.is_empty(), "--quiet prints nothing");
    }
    for table in ["activations", "excitations", "muscle_forces", "reactions"] {
        for ext in ["sto", "csv"] {
            let name = format!("{table}.{ext}");
            let (x, y) = (
                std::fs::read(a.join(&name)).unwrap(),
                std::fs::read(b.join(&name)).unwrap(),
            );
            assert!(x == y, "{name} differs between two runs");
        }
    }
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn export_frames_out_of_range_is_one_line_and_writes_nothing() {
    let out = out_dir("export").join("frames.rs");
    let o = wmido()
        .args(["export-frames", "--model"])
        .arg(arm2d())
        .args(["--first", "290", "--count", "20", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("frames 290..310 are not within 0..301"),
        "{stderr}"
    );
    assert!(!out.exists());
}

/// Ctrl-C (SIGINT) during a long solve: the march stops between windows,
/// every table holds exactly the frames solved so far (complete files,
/// `summary.json` says `interrupted`), no temporary file is left, and the
/// exit status is 130.
#[test]
fn sigint_writes_the_frames_done_completely() {
    let out = out_dir("sigint");
    let mut child = wmido()
        .args([
            "solve", "--quiet", "--plots", "off", "--window", "20", "--step", "5", "--out",
        ])
        .arg(&out)
        .spawn()
        .unwrap();
    // the default model takes ~0.3 s to prepare and several seconds to solve
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status:?}");
    let summary = summary(&out);
    assert_eq!(summary["interrupted"], true);
    let frames = summary["frames"].as_u64().unwrap() as usize;
    assert!(frames > 0 && frames < 701, "{frames} frames");
    assert_eq!(frames % 5, 0, "whole windows of 5 saved frames");
    for table in ["activations", "excitations", "muscle_forces", "reactions"] {
        for ext in ["sto", "csv"] {
            let m = read_motion(&out.join(format!("{table}.{ext}"))).unwrap();
            assert_eq!(m.frames(), frames, "{table}.{ext}");
        }
    }
    assert_no_temporary(&out);
    let _ = std::fs::remove_dir_all(&out);
}

/// The same input gives bit-identical output files (plots included); only
/// the wall-clock fields of summary.json differ.
#[test]
fn two_runs_write_identical_files() {
    let dirs = [out_dir("det-files-a"), out_dir("det-files-b")];
    for d in &dirs {
        let o = wmido()
            .args(["solve", "--quiet", "--model"])
            .arg(arm2d())
            .arg("--out")
            .arg(d)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let mut names: Vec<_> = std::fs::read_dir(&dirs[0])
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names.len(), 15, "{names:?}");
    for name in names {
        let [a, b] = [&dirs[0], &dirs[1]].map(|d| std::fs::read(d.join(&name)).unwrap());
        if name == "summary.json" {
            let strip = |v: &[u8]| {
                let mut j: serde_json::Value = serde_json::from_slice(v).unwrap();
                j["wall_seconds"] = serde_json::Value::Null;
                j["realtime_factor"] = serde_json::Value::Null;
                j
            };
            assert_eq!(strip(&a), strip(&b));
        } else {
            assert!(a == b, "{name:?} differs between two runs");
        }
    }
    for d in &dirs {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `--solver clarabel` runs the same pipeline on the reference solver: the
/// same frames, the same total cost to 1e-6 and activations to 1e-4 (both
/// solvers stop at a relative gap of 1e-8, which fixes `a` to ~1e-5).
#[test]
fn clarabel_solver_gives_the_cores_results() {
    let dirs = [out_dir("core"), out_dir("clarabel")];
    for (d, solver) in dirs.iter().zip(["core", "clarabel"]) {
        let o = wmido()
            .args([
                "solve", "--quiet", "--plots", "off", "--solver", solver, "--model",
            ])
            .arg(arm2d())
            .arg("--out")
            .arg(d)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (a, b) = (summary(&dirs[0]), summary(&dirs[1]));
    assert_eq!(
        (a["solver"].as_str(), b["solver"].as_str()),
        (Some("core"), Some("clarabel"))
    );
    assert_eq!(b["infeasible_frames"], 0);
    let (ca, cb) = (
        a["total_cost"].as_f64().unwrap(),
        b["total_cost"].as_f64().unwrap(),
    );
    assert!(
        (ca - cb).abs() <= 1e-6 * ca,
        "total cost core {ca}, clarabel {cb}"
    );
    let [ma, mb] = [&dirs[0], &dirs[1]].map(|d| read_motion(&d.join("activations.sto")).unwrap());
    assert_eq!(ma.frames(), mb.frames());
    let worst = ma
        .values
        .iter()
        .flatten()
        .zip(mb.values.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f64, f64::max);
    assert!(worst <= 1e-4, "activations differ by {worst:e}");
    for d in &dirs {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `wmido solve` of arm2d with `args`, plots off, into `out`: whether it
/// succeeded, and its stderr.
fn solve_arm2d(args: &[&str], out: &Path) -> (bool, String) {
    let o = wmido()
        .arg("solve")
        .args(args)
        .args(["--plots", "off", "--model"])
        .arg(arm2d())
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `--window` and `--step` apply to WMIDO only: with `--method so` they are
/// accepted, noted on stderr and ignored (SO solves one frame at a time).
#[test]
fn window_and_step_with_method_so_are_noted_and_ignored() {
    let out = out_dir("so-window");
    let (ok, stderr) = solve_arm2d(&["--method", "so", "--window", "3", "--step", "5"], &out);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("note: --window, --step ignored: --method so"),
        "{stderr}"
    );
    let summary = summary(&out);
    assert_eq!(summary["method"], "so");
    assert_eq!(summary["window"], 1);
    assert_eq!(summary["frames"], 301);
    let _ = std::fs::remove_dir_all(&out);
}

/// `--store` applies to EID with activation dynamics on the core: elsewhere
/// it is noted on stderr and ignored; a bad value is a usage error.
#[test]
fn store_is_noted_where_it_does_nothing() {
    let out = out_dir("store-notes");
    let run = |args: &[&str]| solve_arm2d(args, &out);
    let (ok, stderr) = run(&["--method", "so", "--store", "memory"]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("note: --store ignored: --method so does not use it"),
        "{stderr}"
    );
    let (ok, stderr) = run(&[
        "--method",
        "eid",
        "--activation-dynamics",
        "off",
        "--store",
        "disk",
    ]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("note: --store ignored: EID without activation dynamics"),
        "{stderr}"
    );
    let (ok, stderr) = run(&["--method", "eid", "--store", "memory"]);
    assert!(ok, "{stderr}");
    assert!(!stderr.contains("ignored"), "{stderr}");
    let (ok, stderr) = run(&["--method", "eid", "--store", "tape"]);
    assert!(!ok);
    assert!(
        stderr.contains("invalid value 'tape' for '--store"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// The help says what the tool does, and each subcommand's help is its own.
#[test]
fn help_texts_describe_the_tool_and_each_subcommand() {
    let help = |args: &[&str]| {
        let o = wmido().args(args).output().unwrap();
        assert!(o.status.success(), "{args:?}");
        String::from_utf8(o.stdout).unwrap()
    };
    let top = help(&["--help"]);
    assert!(top.starts_with("Muscle and joint reaction forces"), "{top}");
    assert!(!top.contains("wmido host:"), "{top}");
    for (sub, first) in [
        ("solve", "Solve a recording"),
        ("inverse-dynamics", "Joint moments along a motion"),
        ("muscle-analysis", "Muscle–tendon lengths and moment arms"),
        ("compare", "The paper's Fig. 4 and Fig. 7"),
        ("export-frames", "Write frames of a model's default motion"),
        ("verify", "Check the core against clarabel"),
    ] {
        let text = help(&[sub, "--help"]);
        assert!(text.starts_with(first), "{sub}: {text}");
    }
    assert!(!help(&["compare", "--help"]).contains("synthetic"));
    let solve = help(&["solve", "--help"]);
    assert!(solve.contains("--method wmido only"), "{solve}");
    assert!(solve.contains("[default: 10]") && solve.contains("[default: 5]"));
}

/// Arguments clap refuses exit with status 2 and one line `wmido: ...`.
#[test]
fn unknown_arguments_exit_2_with_one_line() {
    for args in [
        &["frobnicate"][..],
        &["solve", "--no-such-flag"],
        &["verify", "--seed", "x"],
    ] {
        let o = wmido().args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.starts_with("wmido: "), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
}

/// `muscle-analysis` on the embedded default writes one length table and
/// one moment-arm table per coordinate, every frame, a muscle per column;
/// a motion that is not there is one line naming it, and nothing is
/// written.
#[test]
fn muscle_analysis_writes_every_table_or_nothing() {
    let out = out_dir("muscle-analysis");
    let o = wmido()
        .args(["muscle-analysis", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let length = read_motion(&out.join("MuscleAnalysis_Length.sto")).unwrap();
    assert_eq!(length.time.len(), 701);
    let n_muscles = length.names.len();
    let mut tables = 0;
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with("MuscleAnalysis_MomentArm_") && name.ends_with(".sto") {
            let t = read_motion(&p).unwrap();
            assert_eq!(t.names, length.names, "{name}");
            assert_eq!(t.time, length.time, "{name}");
            tables += 1;
        }
    }
    // lengths of a muscle are positive; the summary line counts the tables
    assert!(length.values.iter().flatten().all(|&l| l > 0.0 && l < 1.0));
    assert!(
        stdout.starts_with(&format!(
            "{n_muscles} muscles, {tables} coordinates, 701 frames"
        )),
        "{stdout}"
    );
    assert!(tables >= 10, "{tables} moment-arm tables");
    assert_no_temporary(&out);
    let _ = std::fs::remove_dir_all(&out);

    let missing = wmido()
        .args(["muscle-analysis", "--motion", "no-such.mot", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    let err = String::from_utf8(missing.stderr).unwrap();
    assert!(
        err.contains("no-such.mot") && err.lines().count() == 1,
        "{err}"
    );
    assert!(!out.join("MuscleAnalysis_Length.sto").exists());
}

/// A stderr whose reader has gone (a closed pipe) loses the notes, not the
/// run: `wmido solve` with a note to print (an ignored option) still solves
/// and writes every table.
#[test]
fn a_closed_stderr_loses_the_notes_not_the_run() {
    let out = out_dir("closed-stderr");
    // the shell waits so that the pipe is closed before wmido writes
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("sleep 0.5; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_wmido"))
        .args([
            "solve", "--method", "so", "--window", "5", "--plots", "off", "--model",
        ])
        .arg(arm2d())
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");
    assert_eq!(summary(&out)["frames"], 301);
    for t in ["activations", "excitations", "muscle_forces", "reactions"] {
        assert!(out.join(format!("{t}.csv")).is_file(), "{t}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}
