//! The streamed `wmido solve` (issue #8): on the default recording its
//! files are byte for byte those of the whole-series pipeline it replaced
//! (rebuilt here from the public pieces: the whole motion in memory,
//! `smooth_and_differentiate` per coordinate, every frame assembled, the
//! tables and plots made from every frame); a bad value in the middle of a
//! long motion file stops the run before anything is written.

use std::path::{Path, PathBuf};
use std::process::Command;

use wmido::biomech::assembly::Assembler;
use wmido::biomech::hill::Curves;
use wmido::formats::model::read_model;
use wmido::formats::motion::{read_motion, write_repeated};
use wmido::formats::output::Table;
use wmido::formats::plot::{heatmap, lines, Line};
use wmido::pipeline::prepare::{prepare, PrepareOptions, Problem};
use wmido::pipeline::smoothing::smooth_and_differentiate;
use wmido::pipeline::solve::{run, SolveOptions, FRAME_COLUMNS, GH_COLUMNS};
use wmido_core::{ActivationDynamics, FrameResult, Method, SolveStatus};

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models")
}

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmido-stream-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The tables and plots of a WMIDO_ac (10, 5) run of the default model,
/// made the way `wmido solve` made them before it streamed: every file's
/// name and bytes.
fn whole_series_files() -> Vec<(String, Vec<u8>)> {
    let dir = models().join("upper-limb");
    let model = read_model(&dir.join("model.toml")).unwrap();
    let mut motion = read_motion(&dir.join("abduction.mot")).unwrap();
    // the model's constants (bundles, volumes, GH) do not involve the
    // motion; the frames are rebuilt below from the whole series
    let p = prepare(&model, &motion, &PrepareOptions::default()).unwrap();
    motion.to_radians();
    let asm = Assembler::new(&model, Curves::DeGroote2016).unwrap();
    let smoothed: Vec<_> = asm
        .skeleton()
        .coordinate_names()
        .iter()
        .map(|name| {
            smooth_and_differentiate(&motion.time, motion.column(name).unwrap(), Some(6.0)).unwrap()
        })
        .collect();
    let n = motion.frames();
    let frames: Vec<_> = (0..n)
        .map(|t| {
            let q: Vec<f64> = smoothed.iter().map(|s| s.0[t]).collect();
            let qd: Vec<f64> = smoothed.iter().map(|s| s.1[t]).collect();
            let qdd: Vec<f64> = smoothed.iter().map(|s| s.2[t]).collect();
            asm.frame(&q, &qd, &qdd).unwrap()
        })
        .collect();
    assert!(
        frames == p.frames,
        "prepare() gives the whole-series frames"
    );
    let march = |method: Method, sink: &mut dyn FnMut(&FrameResult<'_>)| {
        let mut ws = p.workspace(&method);
        let mut m = p.marcher(p.criterion, method, &mut ws).unwrap();
        let mut sink = |r: &FrameResult<'_>| sink(r);
        for (t, f) in frames.iter().enumerate() {
            m.push(&Problem::frame(motion.time[t], f), &mut sink)
                .unwrap();
        }
        m.finish(&mut sink);
    };
    let table = |name: &str, labels: Vec<String>| Table {
        name: name.into(),
        labels,
        ..Default::default()
    };
    let names = p.bundle_names.clone();
    // the default model has a glenoid
    let mut reaction_labels: Vec<String> = p.reaction_labels.clone();
    for l in GH_COLUMNS.iter().chain(&FRAME_COLUMNS) {
        reaction_labels.push(l.to_string());
    }
    let mut tables = [
        table("activations", names.clone()),
        table("excitations", names.clone()),
        table("muscle_forces", names.clone()),
        table("reactions", reaction_labels),
    ];
    march(
        Method::wmido(10, 5, Some(ActivationDynamics::default())),
        &mut |r| {
            let g = r.gh.unwrap();
            let mut row = r.reactions.to_vec();
            row.extend([g.magnitude, g.normal]);
            row.extend(g.shear);
            row.extend(g.ratios);
            let solved = if r.status == SolveStatus::Solved {
                0.0
            } else {
                1.0
            };
            row.extend([solved, r.iterations as f64, r.window as f64]);
            for (t, v) in tables.iter_mut().zip([
                r.activations.to_vec(),
                r.excitations.to_vec(),
                r.muscle_forces.to_vec(),
                row,
            ]) {
                t.time.push(r.time);
                t.rows.push(v);
            }
        },
    );
    let mut so = Vec::new();
    march(Method::so(), &mut |r| so.push(r.muscle_forces.to_vec()));
    let mut files = Vec::new();
    for t in &tables {
        files.push((format!("{}.sto", t.name), t.to_sto().into_bytes()));
        files.push((format!("{}.csv", t.name), t.to_csv().into_bytes()));
    }
    // the plots, from every frame
    let [activations, _, forces, reactions] = &tables;
    let el: Vec<f64> = frames.iter().map(|f| f.elevation_deg.unwrap()).collect();
    let c = reactions
        .labels
        .iter()
        .position(|l| l == "gh_magnitude")
        .unwrap();
    let top = (0..n).max_by(|a, b| el[*a].total_cmp(&el[*b])).unwrap();
    let point = |i: usize| (el[i], reactions.rows[i][c]);
    let line = |name: &str, points, colour, dashed| Line {
        name: name.into(),
        points,
        colour,
        dashed,
    };
    let mut plots = vec![(
        "gh_elevation",
        lines(
            "Glenohumeral reaction force",
            "humeral elevation (deg)",
            "GH force (N)",
            &[
                line("raising", (0..=top).map(point).collect(), 0, false),
                line("lowering", (top..n).map(point).collect(), 1, true),
            ],
        )
        .unwrap(),
    )];
    let peak = |b: usize| forces.rows.iter().map(|r| r[b]).fold(0.0f64, f64::max);
    let mut order: Vec<usize> = (0..names.len()).collect();
    order.sort_by(|a, b| peak(*b).total_cmp(&peak(*a)));
    let mut drawn = Vec::new();
    for (k, &b) in order.iter().take(4).enumerate() {
        let series = |rows: &[Vec<f64>]| {
            forces
                .time
                .iter()
                .zip(rows)
                .map(|(t, r)| (*t, r[b]))
                .collect()
        };
        drawn.push(line(
            &format!("{}, with activation dynamics", names[b]),
            series(&forces.rows),
            k,
            false,
        ));
        drawn.push(line(
            &format!("{}, without (SO)", names[b]),
            series(&so),
            k,
            true,
        ));
    }
    plots.push((
        "bundle_forces",
        lines("Muscle forces", "time (s)", "force (N)", &drawn).unwrap(),
    ));
    plots.push((
        "activations",
        heatmap(
            "Activations",
            &names,
            &activations.time,
            &activations.rows,
            240,
        )
        .unwrap(),
    ));
    for (stem, plot) in plots {
        files.push((format!("{stem}.svg"), plot.svg.into_bytes()));
        files.push((format!("{stem}.png"), plot.png));
    }
    files
}

/// Item 5 of #8: the default run (WMIDO_ac, k = 10, l = 5, plots on),
/// streamed from the embedded motion through spools to files, writes the
/// 14 files (8 tables, 6 plots) the whole-series pipeline gives, byte for
/// byte (tolerance 0: the same operations on the same values), and a
/// summary with its numbers.
#[test]
fn streamed_run_equals_whole_series_run() {
    let out = out_dir("default");
    let s = run(&SolveOptions {
        quiet: true,
        ..SolveOptions::new(out.clone())
    })
    .unwrap();
    assert_eq!((s.frames, s.windows, s.interrupted), (701, 140, false));
    let want = whole_series_files();
    assert_eq!(want.len(), 14);
    for (name, bytes) in &want {
        let got = std::fs::read(out.join(name)).unwrap();
        assert!(got == *bytes, "{name} differs from the whole-series run");
    }
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut expected: Vec<String> = want.into_iter().map(|f| f.0).collect();
    expected.push("summary.json".into());
    expected.sort();
    assert_eq!(names, expected, "exactly these files, no temporary one");
    let _ = std::fs::remove_dir_all(&out);
}

/// Writes `path`: arm2d's abduction repeated to `frames` frames, with
/// `NaN` for `column` at frame `bad`. Returns that value's (1-based) line.
fn long_motion(path: &Path, frames: usize, bad: usize, column: &str) -> usize {
    let m = read_motion(&models().join("arm2d/abduction.csv")).unwrap();
    let mut text = Vec::new();
    write_repeated(&m, frames, &mut text).unwrap();
    let mut lines: Vec<String> = String::from_utf8(text)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    // 0-based: the labels follow `endheader`, frame f is f + 1 lines later
    let labels = lines.iter().position(|l| l == "endheader").unwrap() + 1;
    let c = lines[labels].split('\t').position(|l| l == column).unwrap();
    let row = labels + 1 + bad;
    let mut fields: Vec<String> = lines[row].split('\t').map(String::from).collect();
    fields[c] = "NaN".into();
    lines[row] = fields.join("\t");
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
    row + 1
}

/// Item 3 of #8: a NaN in the middle of a 3,000-frame motion file (line
/// 2,508) stops `wmido solve` before any output: exit status 2, one line
/// naming the file, the line and the column, no output folder created; an
/// existing folder keeps the previous run's files byte for byte and gets no
/// temporary file.
#[test]
fn nan_in_the_middle_of_a_long_motion_writes_nothing() {
    let dir = out_dir("nan");
    std::fs::create_dir_all(&dir).unwrap();
    let motion = dir.join("long.sto");
    let line = long_motion(&motion, 3000, 2500, "elbow_flexion");
    let model = models().join("arm2d");
    let solve = |out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_wmido"))
            .args(["solve", "--quiet", "--plots", "off", "--model"])
            .arg(&model)
            .arg("--motion")
            .arg(&motion)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap()
    };
    let fresh = dir.join("fresh");
    let o = solve(&fresh);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let want = format!(
        "{}:{line}: elbow_flexion: `NaN` is not a finite number",
        motion.display()
    );
    assert!(err.contains(&want), "{err}\nshould contain {want}");
    assert!(!fresh.exists(), "a failed run created its output folder");
    // a folder with a previous run: untouched
    let previous = dir.join("previous");
    let ok = Command::new(env!("CARGO_BIN_EXE_wmido"))
        .args(["solve", "--quiet", "--plots", "off", "--model"])
        .arg(&model)
        .arg("--out")
        .arg(&previous)
        .output()
        .unwrap();
    assert!(ok.status.success());
    let before: Vec<_> = ["activations.sto", "reactions.csv", "summary.json"]
        .iter()
        .map(|f| std::fs::read(previous.join(f)).unwrap())
        .collect();
    let count = std::fs::read_dir(&previous).unwrap().count();
    assert_eq!(solve(&previous).status.code(), Some(2));
    for (f, b) in ["activations.sto", "reactions.csv", "summary.json"]
        .iter()
        .zip(&before)
    {
        assert!(
            std::fs::read(previous.join(f)).unwrap() == *b,
            "{f} changed"
        );
    }
    assert_eq!(
        std::fs::read_dir(&previous).unwrap().count(),
        count,
        "no file added"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
