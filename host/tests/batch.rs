//! `wmido batch`: the same files as `wmido solve` run trial by trial, a
//! rerun solves only what is not complete, shards together are the whole,
//! a bad manifest names file, line and field.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::SystemTime;

fn wmido() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wmido"))
}

fn arm2d() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d")
}

/// A fresh temporary folder.
fn fresh(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmido-batch-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The 16 trials: `(name, solve options)`; the default recording (no
/// model) with the frame-by-frame methods, arm2d's 301 frames under every
/// method, criteria, windows and options.
fn sixteen() -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    let off = ("plots", "off");
    vec![
        ("default-so", vec![("method", "so"), off]),
        ("default-mso", vec![("method", "mso"), off]),
        (
            "default-so-sumsq-ideal",
            vec![
                ("method", "so"),
                ("criterion", "sumsq"),
                ("muscle-model", "ideal"),
                off,
            ],
        ),
        ("so", vec![("method", "so"), off]),
        ("so-j2", vec![("method", "so"), ("criterion", "j2"), off]),
        (
            "so-reserves",
            vec![("method", "so"), ("reserves", "50"), off],
        ),
        (
            "so-spline-unfiltered",
            vec![
                ("method", "so"),
                ("cutoff-hz", "off"),
                ("derivatives", "spline"),
                off,
            ],
        ),
        ("mso", vec![("method", "mso"), off]),
        ("mso-j2", vec![("method", "mso"), ("criterion", "j2"), off]),
        ("mso-plots", vec![("method", "mso"), ("plots", "on")]),
        ("eid", vec![("method", "eid"), off]),
        (
            "eid-no-ad",
            vec![("method", "eid"), ("activation-dynamics", "off"), off],
        ),
        ("wmido", vec![("method", "wmido"), off]),
        (
            "wmido-8-4",
            vec![("method", "wmido"), ("window", "8"), ("step", "4"), off],
        ),
        (
            "wmido-6-6-j2",
            vec![
                ("method", "wmido"),
                ("window", "6"),
                ("step", "6"),
                ("criterion", "j2"),
                off,
            ],
        ),
        (
            "wmido-physiological",
            vec![
                ("method", "wmido"),
                ("criterion", "sumsq"),
                ("muscle-model", "physiological"),
                off,
            ],
        ),
    ]
}

/// The manifest of `trials` into `dir/manifest.csv`, outputs under
/// `dir/<sub>/<name>` (relative paths: the manifest's folder).
fn manifest(dir: &Path, sub: &str, trials: &[(&str, Vec<(&str, &str)>)]) -> PathBuf {
    let columns = [
        "model",
        "method",
        "window",
        "step",
        "criterion",
        "activation-dynamics",
        "plots",
        "reserves",
        "muscle-model",
        "cutoff-hz",
        "derivatives",
        "out",
    ];
    let mut s = format!("# the 16 trials\n{}\n", columns.join(","));
    for (name, opts) in trials {
        let row: Vec<String> = columns
            .iter()
            .map(|c| match *c {
                "model" if !name.starts_with("default") => arm2d().display().to_string(),
                "out" => format!("{sub}/{name}"),
                c => opts
                    .iter()
                    .find(|(k, _)| *k == c)
                    .map_or(String::new(), |(_, v)| (*v).to_owned()),
            })
            .collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    let path = dir.join(format!("{sub}.csv"));
    std::fs::write(&path, s).unwrap();
    path
}

/// Every file of `dir` (flat) by name; summary.json without its wall-time
/// lines (`wall_seconds`, `realtime_factor`).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            bytes = String::from_utf8(bytes)
                .unwrap()
                .lines()
                .filter(|l| !l.contains("\"wall_seconds\"") && !l.contains("\"realtime_factor\""))
                .collect::<Vec<_>>()
                .join("\n")
                .into_bytes();
        }
        m.insert(name, bytes);
    }
    m
}

/// The batch summary's rows as `(line, status, total_cost, out)`.
fn summary_rows(path: &Path) -> Vec<(usize, String, String, String)> {
    let s = std::fs::read_to_string(path).unwrap();
    let mut lines = s.lines();
    assert!(lines.next().unwrap().starts_with("line,status,method"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].to_owned(),
                f[6].to_owned(),
                f[10].trim_matches('"').to_owned(),
            )
        })
        .collect()
}

#[test]
fn two_jobs_write_the_files_of_sixteen_solves_run_one_by_one() {
    let dir = fresh("sixteen");
    let trials = sixteen();
    // one by one, with `wmido solve`
    for (name, opts) in &trials {
        let mut cmd = wmido();
        cmd.arg("solve").arg("--quiet");
        if !name.starts_with("default") {
            cmd.arg("--model").arg(arm2d());
        }
        for (k, v) in opts {
            cmd.arg(format!("--{k}")).arg(v);
        }
        let o = cmd
            .arg("--out")
            .arg(dir.join("serial").join(name))
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", text(&o));
    }
    // the batch on two threads
    let m = manifest(&dir, "batch", &trials);
    let o = wmido()
        .args(["batch", "--jobs", "2"])
        .arg(&m)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(stdout.matches(" solved ").count(), 16, "{stdout}");
    for (name, _) in &trials {
        let serial = files(&dir.join("serial").join(name));
        let batch = files(&dir.join("batch").join(name));
        assert_eq!(
            serial.keys().collect::<Vec<_>>(),
            batch.keys().collect::<Vec<_>>(),
            "{name}"
        );
        assert!(serial.len() >= 9, "{name}: {:?}", serial.keys());
        for (file, bytes) in &serial {
            assert!(bytes == &batch[file], "{name}/{file} differs");
        }
    }
    // the summary table: every trial, in manifest order, with its cost
    let rows = summary_rows(&dir.join("batch_summary.csv"));
    assert_eq!(rows.len(), 16);
    for (k, ((line, status, cost, out), (name, _))) in rows.iter().zip(&trials).enumerate() {
        assert_eq!((*line, status.as_str()), (k + 3, "solved"));
        assert!(out.ends_with(name), "{out}");
        let json: serde_json::Value = serde_json::from_slice(
            &std::fs::read(dir.join("serial").join(name).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(
            cost.parse::<f64>().unwrap(),
            json["total_cost"].as_f64().unwrap()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Four short arm2d trials, the third reading `late.csv` beside the
/// manifest.
fn four(dir: &Path, sub: &str) -> PathBuf {
    let model = arm2d().display().to_string();
    let m = dir.join(format!("{sub}.csv"));
    std::fs::write(
        &m,
        format!(
            "model,motion,method,criterion,plots,out\n\
             {model},,so,,off,{sub}/a\n\
             {model},,mso,j2,off,{sub}/b\n\
             \n\
             {model},late.csv,so,j2,off,{sub}/c\n\
             {model},,so,sumsq,off,{sub}/d\n"
        ),
    )
    .unwrap();
    m
}

fn modified(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn a_rerun_solves_only_the_trials_not_complete() {
    let dir = fresh("resume");
    let m = four(&dir, "run");
    // the first run: c's motion is not there yet
    let o = wmido()
        .args(["batch", "--jobs", "2"])
        .arg(&m)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("line 5: ") && !dir.join("run/c").exists(),
        "{}",
        text(&o)
    );
    let rows = summary_rows(&dir.join("batch_summary.csv"));
    let statuses: Vec<&str> = rows.iter().map(|r| r.1.as_str()).collect();
    assert_eq!(statuses, ["solved", "solved", "failed", "solved"]);
    assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), [2, 3, 5, 6]);
    let before: Vec<SystemTime> = ["a", "b", "d"]
        .iter()
        .map(|t| modified(&dir.join("run").join(t).join("activations.sto")))
        .collect();
    // the motion arrives; d's summary says it was interrupted (as a Ctrl-C
    // leaves it): the rerun solves c and d, and leaves a and b alone
    std::fs::copy(arm2d().join("abduction.csv"), dir.join("late.csv")).unwrap();
    let d = dir.join("run/d/summary.json");
    let json = std::fs::read_to_string(&d).unwrap();
    assert!(json.contains("\"interrupted\": false"));
    std::fs::write(
        &d,
        json.replace("\"interrupted\": false", "\"interrupted\": true"),
    )
    .unwrap();
    let o = wmido()
        .args(["batch", "--jobs", "2"])
        .arg(&m)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let statuses: Vec<String> = summary_rows(&dir.join("batch_summary.csv"))
        .into_iter()
        .map(|r| r.1)
        .collect();
    assert_eq!(statuses, ["skipped", "skipped", "solved", "solved"]);
    for (t, was) in ["a", "b"].iter().zip(&before) {
        assert_eq!(
            modified(&dir.join("run").join(t).join("activations.sto")),
            *was,
            "{t}"
        );
    }
    assert_ne!(modified(&dir.join("run/d/activations.sto")), before[2]);
    assert!(std::fs::read_to_string(&d)
        .unwrap()
        .contains("\"interrupted\": false"));
    // a third run has nothing left to do
    let o = wmido().args(["batch", "--quiet"]).arg(&m).output().unwrap();
    assert!(o.status.success() && o.stdout.is_empty(), "{}", text(&o));
    let rows = summary_rows(&dir.join("batch_summary.csv"));
    assert!(rows.iter().all(|r| r.1 == "skipped"), "{rows:?}");
    // two shards together are the whole: the same files as the whole run
    let run = m;
    let m = four(&dir, "sharded");
    for shard in ["1/2", "2/2"] {
        let o = wmido()
            .args(["batch", "--jobs", "1", "--shard", shard])
            .arg(&m)
            .output()
            .unwrap();
        assert!(o.status.success(), "{shard}: {}", text(&o));
    }
    let one = summary_rows(&dir.join("batch_summary.1-of-2.csv"));
    let two = summary_rows(&dir.join("batch_summary.2-of-2.csv"));
    let lines = |r: &[(usize, String, String, String)]| r.iter().map(|r| r.0).collect::<Vec<_>>();
    assert_eq!((lines(&one), lines(&two)), (vec![2, 5], vec![3, 6]));
    for t in ["a", "b", "c", "d"] {
        assert_eq!(
            files(&dir.join("run").join(t)),
            files(&dir.join("sharded").join(t)),
            "{t}"
        );
    }
    // a trial whose options changed is not complete any more
    let manifest_text = std::fs::read_to_string(&run).unwrap();
    std::fs::write(
        &run,
        manifest_text.replace(",so,,off,run/a", ",so,j2,off,run/a"),
    )
    .unwrap();
    let o = wmido()
        .args(["batch", "--quiet"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let statuses: Vec<String> = summary_rows(&dir.join("batch_summary.csv"))
        .into_iter()
        .map(|r| r.1)
        .collect();
    assert_eq!(statuses, ["solved", "skipped", "skipped", "skipped"]);
    assert!(std::fs::read_to_string(dir.join("run/a/summary.json"))
        .unwrap()
        .contains("\"criterion\": \"j2\""));

    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_batch_rerun_solves_only_the_rest() {
    let dir = fresh("killed");
    // six trials of the default recording, one at a time: the kill comes
    // when the first is complete
    let mut s = String::from("method,criterion,plots,out\n");
    for k in 0..6 {
        s.push_str(&format!("so,{},off,t{k}\n", ["j2", "sumsq"][k % 2]));
    }
    let m = dir.join("m.csv");
    std::fs::write(&m, s).unwrap();
    let mut child = wmido()
        .args(["batch", "--quiet", "--jobs", "1"])
        .arg(&m)
        .spawn()
        .unwrap();
    let first = dir.join("t0/summary.json");
    let started = std::time::Instant::now();
    while !first.exists() {
        assert!(started.elapsed().as_secs() < 120, "t0 never finished");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL: no handler runs
    assert!(!child.wait().unwrap().success());
    assert!(!dir.join("batch_summary.csv").exists());
    let complete_before: Vec<bool> = (0..6)
        .map(|k| dir.join(format!("t{k}/summary.json")).exists())
        .collect();
    assert!(
        complete_before.iter().filter(|c| !**c).count() >= 3,
        "{complete_before:?}"
    );
    let o = wmido()
        .args(["batch", "--jobs", "2"])
        .arg(&m)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let rows = summary_rows(&dir.join("batch_summary.csv"));
    for (row, was) in rows.iter().zip(&complete_before) {
        assert_eq!(row.1, if *was { "skipped" } else { "solved" }, "{rows:?}");
    }
    // nothing of the killed run is left
    for k in 0..6 {
        for e in std::fs::read_dir(dir.join(format!("t{k}"))).unwrap() {
            let name = e.unwrap().file_name();
            assert!(!name.to_string_lossy().starts_with('.'), "t{k}: {name:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Ctrl-C: the running trial writes the frames solved (marked interrupted,
/// so not complete), no other is started, the exit status is 130.
#[test]
fn ctrl_c_stops_the_batch_after_the_running_trial() {
    let dir = fresh("sigint");
    let m = dir.join("m.csv");
    std::fs::write(
        &m,
        "method,window,plots,out\nso,,off,t0\nwmido,20,off,t1\nso,,off,t2\n",
    )
    .unwrap();
    let mut child = wmido()
        .args(["batch", "--jobs", "1"])
        .arg(&m)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !dir.join("t0/summary.json").exists() {
        assert!(started.elapsed().as_secs() < 120, "t0 never finished");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // t1 (the default recording by WMIDO, k = 20) takes seconds
    std::thread::sleep(std::time::Duration::from_millis(500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    let statuses: Vec<String> = summary_rows(&dir.join("batch_summary.csv"))
        .into_iter()
        .map(|r| r.1)
        .collect();
    assert_eq!(statuses, ["solved", "interrupted", "not-run"]);
    let t1: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("t1/summary.json")).unwrap()).unwrap();
    assert_eq!(t1["interrupted"], true);
    assert!(!dir.join("t2").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_manifest_names_file_line_and_field_and_runs_nothing() {
    let dir = fresh("bad");
    let model = arm2d().display().to_string();
    let cases = [
        (
            String::from("method,out\nso,a\nfast,b\n"),
            "line 3: field `method`: invalid value 'fast'",
        ),
        (
            format!("model,window,method,out\n{model},ten,wmido,a\n"),
            "line 2: field `window`: invalid value 'ten'",
        ),
        (
            String::from("method,speed,out\nso,1,a\n"),
            "line 1: column `speed`: not a `wmido solve` option",
        ),
        (
            String::from("method,out\nso,a\nso,a\n"),
            "line 3: field `out`: ",
        ),
        (
            String::from("method,out\n# x\nso,\n"),
            "line 3: field `out`: empty",
        ),
        (
            String::from("method,out\nso,a,b\n"),
            "line 2: 3 fields, the header has 2",
        ),
        (String::from("method\nso\n"), "line 1: no `out` column"),
        (
            String::from("method,window,step,out\nwmido,4,5,a\n"),
            "line 2: need 1 <= --step <= --window",
        ),
        (
            String::from("method,out\n\"so,a\n"),
            "line 2: an unclosed quote",
        ),
    ];
    for (k, (manifest, want)) in cases.iter().enumerate() {
        let m = dir.join(format!("m{k}.csv"));
        std::fs::write(&m, manifest).unwrap();
        let o = wmido().arg("batch").arg(&m).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{k}: {}", text(&o));
        assert!(
            stderr.starts_with(&format!("wmido batch: {}: {want}", m.display())),
            "{k}: {stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "{k}: {stderr}");
    }
    // nothing was run or written
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| !n.to_string_lossy().ends_with(".csv") || n == "batch_summary.csv")
        .collect();
    assert!(left.is_empty(), "{left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The manifest takes every `wmido solve` option, those of #17 too
/// (`tendon`, `min-activation`, `speeds`, `actuators`, `glenoid`): a trial
/// with them is solved as `wmido solve` with the same options says.
#[test]
fn the_manifest_takes_the_newer_solve_options() {
    let dir = fresh("newer-options");
    let m = dir.join("m.csv");
    std::fs::write(
        &m,
        format!(
            "model,method,plots,tendon,min_activation,speeds,out\n{},so,off,equilibrium,0.05,mobilizers,t\n",
            arm2d().display()
        ),
    )
    .unwrap();
    let o = wmido()
        .arg("batch")
        .arg(&m)
        .arg("--jobs")
        .arg("1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("t/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["tendon"], "equilibrium");
    assert_eq!(s["speeds"], "mobilizers");
    assert_eq!(s["muscles"]["min_activation"], 0.05);
    assert_eq!(s["muscles"]["bounded"], 8);
    std::fs::remove_dir_all(&dir).unwrap();
}
