//! Issue #10, item 2: infeasible frames and reserve actuators, on the
//! default upper-limb model with every muscle's F0 cut to a tenth (too weak
//! to raise the arm): without reserves the frames it cannot hold are
//! reported `PrimalInfeasible` and the rest of the recording is still
//! solved; with reserve actuators (20 N·m each) every frame is solved, the
//! reserves carry what the muscles cannot, and on the intact model they
//! stay unused.

use std::path::PathBuf;

use wmido::formats::model::parse_model;
use wmido::formats::motion::read_motion;
use wmido::pipeline::prepare::{prepare, PrepareOptions, Prepared};
use wmido_core::{ActivationDynamics, FrameResult, Method, SolveStatus};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/upper-limb")
}

/// The default model with every `f0` multiplied by `factor`.
fn prepared(factor: f64, reserves: Option<f64>) -> Prepared {
    let text = std::fs::read_to_string(dir().join("model.toml")).unwrap();
    let scaled: String = text
        .lines()
        .map(|l| match l.strip_prefix("f0 = ") {
            Some(v) => format!("f0 = {}", v.parse::<f64>().unwrap() * factor),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let model = parse_model(&scaled, "weak.toml").unwrap();
    let motion = read_motion(&dir().join("abduction.mot")).unwrap();
    let options = PrepareOptions {
        reserves,
        ..PrepareOptions::default()
    };
    prepare(&model, &motion, &options).unwrap()
}

/// Per frame: status, and the largest reserve activation (0 without).
fn run(p: &Prepared, method: Method) -> Vec<(SolveStatus, f64)> {
    let mut ws = p.workspace(&method);
    let mut m = p.marcher(p.criterion, method, &mut ws).unwrap();
    let mut out = Vec::new();
    let rc = p.reserve_columns;
    let mut sink = |r: &FrameResult<'_>| {
        let a = r.activations;
        let reserve = a[a.len() - rc..].iter().fold(0.0f64, |x, v| x.max(*v));
        out.push((r.status, reserve));
    };
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).unwrap();
    }
    m.finish(&mut sink);
    out
}

#[test]
fn weak_muscles_give_infeasible_frames_and_the_rest_is_solved() {
    let r = run(&prepared(0.1, None), Method::so());
    assert_eq!(r.len(), 701);
    let infeasible = r
        .iter()
        .filter(|x| x.0 == SolveStatus::PrimalInfeasible)
        .count();
    let solved = r.iter().filter(|x| x.0 == SolveStatus::Solved).count();
    assert!(infeasible > 100, "{infeasible} infeasible frames");
    assert_eq!(infeasible + solved, 701, "only the two statuses");
    // the arm is down again at the end: solved after the infeasible span
    assert!(r[690..].iter().all(|x| x.0 == SolveStatus::Solved));
    assert!(r[..5].iter().all(|x| x.0 == SolveStatus::Solved));
}

#[test]
fn reserves_make_every_frame_feasible() {
    let strength = 20.0;
    let p = prepared(0.1, Some(strength));
    // 3 per spherical joint (SC, AC, GH), 1 per hinge (HU, RU), two columns each
    assert_eq!(p.reserve_columns, 2 * 11);
    let names = &p.bundle_names[p.bundle_names.len() - 2..];
    assert_eq!(names, ["reserve_ru_axis_pos", "reserve_ru_axis_neg"]);
    let r = run(
        &p,
        Method::wmido(10, 5, Some(ActivationDynamics::default())),
    );
    assert!(r.iter().all(|x| x.0 == SolveStatus::Solved));
    let used = r.iter().filter(|x| x.1 > 1e-3).count();
    assert!(used > 100, "reserves used in {used} frames");
    assert!(r.iter().all(|x| x.1 <= 1.0 + 1e-9));
}

#[test]
fn reserves_stay_unused_when_the_muscles_suffice() {
    let r = run(&prepared(1.0, Some(20.0)), Method::so());
    assert!(r.iter().all(|x| x.0 == SolveStatus::Solved));
    let peak = r.iter().fold(0.0f64, |m, x| m.max(x.1));
    assert!(peak < 1e-3, "largest reserve activation {peak}");
}
