//! Muscles' `min_control`/`max_control` as activation bounds (issue #17
//! item 1): OpenSim's arm26 bounds case, arm26 with `min_control` 0.01 on
//! every muscle, against OpenSim's own StaticOptimization on that model
//! (`opensim/ref_so_bounds.py`, committed under
//! `host/tests/opensim_ref/so_bounds/`), at OpenSim's own test tolerances
//! (per column RMS <= 0.025 activation, <= 4 N force); and the bounds' file
//! errors.

mod common;

use std::path::Path;

use wmido::biomech::assembly::ForceModel;
use wmido::formats::model::ModelFile;
use wmido::formats::motion::read_motion;
use wmido::formats::osim::{actuator_specs, parse_osim, read_actuator_file, to_model_file};
use wmido::pipeline::prepare::{prepare, PrepareOptions};
use wmido::pipeline::smoothing::Derivatives;
use wmido_core::{Criterion, Method};

/// arm26 with `<min_control>` (and `<max_control>` when given) inserted
/// into every muscle.
fn bounded_arm26(dir: &Path, min: &str, max: Option<&str>) -> Result<ModelFile, String> {
    let text = std::fs::read_to_string(dir.join("arm26.osim")).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        out.push_str(line);
        out.push('\n');
        if line.trim_start().starts_with("<Thelen2003Muscle name=") {
            out.push_str(&format!("<min_control>{min}</min_control>\n"));
            if let Some(max) = max {
                out.push_str(&format!("<max_control>{max}</max_control>\n"));
            }
        }
    }
    let o = parse_osim(&out, "arm26_bounds.osim").map_err(|e| e.to_string())?;
    to_model_file(&o, "arm26_bounds.osim").map_err(|e| e.to_string())
}

/// A reference CSV of `opensim_ref/so_bounds`: its column names (after
/// `time`) and rows (time first).
fn reference(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref/so_bounds")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names = lines.next().unwrap().split(',').skip(1).map(String::from);
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (names.collect(), rows)
}

/// Linear interpolation of column `c` (1-based after time) at `t`.
fn at(rows: &[Vec<f64>], c: usize, t: f64) -> Option<f64> {
    let k = rows.windows(2).position(|w| w[0][0] <= t && t <= w[1][0])?;
    let w = (t - rows[k][0]) / (rows[k + 1][0] - rows[k][0]);
    Some(rows[k][c] * (1.0 - w) + rows[k + 1][c] * w)
}

/// SO (Σ a²) on bounded arm26 with `force_model`, against OpenSim's
/// `tag` run; returns the largest per-column RMS of activation and force.
fn check(tag: &str, force_model: ForceModel) -> Option<(f64, f64)> {
    let dir = common::arm26_dir()?;
    let mut model = bounded_arm26(&dir, "0.01", None).unwrap();
    let columns = if tag == "actuators" {
        let file = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/opensim_ref/so_bounds/arm26_actuators.xml");
        let (actuators, ignored) = read_actuator_file(&file).unwrap();
        assert_eq!(ignored, ["PointActuator `unused` (appliesForce false)"]);
        let specs = actuator_specs(&actuators, &model).unwrap();
        model.actuator.extend(specs);
        9
    } else {
        6
    };
    let motion = read_motion(&dir.join("arm26_InverseKinematics.mot")).unwrap();
    let options = PrepareOptions {
        cutoff_hz: Some(6.0),
        derivatives: Derivatives::QuinticSpline,
        force_model,
        ..PrepareOptions::default()
    };
    let p = prepare(&model, &motion, &options).unwrap();
    let method = Method::so();
    let mut ws = p.workspace(&method);
    let mut marcher = p.marcher(Criterion::SumSquares, method, &mut ws).unwrap();
    let (mut act, mut force) = (Vec::new(), Vec::new());
    let mut sink = |r: &wmido_core::FrameResult<'_>| {
        assert_eq!(
            r.status,
            wmido_core::SolveStatus::Solved,
            "frame {}",
            r.index
        );
        act.push(r.activations.to_vec());
        force.push(r.muscle_forces.to_vec());
    };
    for t in 0..p.frames.len() {
        marcher.push(&p.frame(t), &mut sink).unwrap();
    }
    marcher.finish(&mut sink);
    assert_eq!(act.len(), p.time.len());
    let lowest = act
        .iter()
        .flat_map(|a| &a[..6])
        .fold(f64::INFINITY, |m, a| m.min(*a));
    eprintln!("{tag}: lowest activation {lowest:.6}");
    assert!(
        lowest >= 0.01 - 1e-9,
        "{tag}: activation {lowest} below 0.01"
    );
    if tag == "actuators" {
        // the elbow motor's bound [-0.03, 0.03] holds and is reached
        let i = p
            .bundle_names
            .iter()
            .position(|b| b == "elbow_motor")
            .unwrap();
        let top = act.iter().fold(0.0f64, |m, a| m.max(a[i].abs()));
        assert!(top <= 0.03 + 1e-9 && top > 0.029, "elbow_motor up to {top}");
    }
    let (names, ra) = reference(&format!("{tag}_activation.csv"));
    let (fnames, rf) = reference(&format!("{tag}_force.csv"));
    assert_eq!(names, fnames);
    assert_eq!(names.len(), columns);
    assert_eq!(p.bundle_names, names);
    let (mut worst_a, mut worst_f) = (0.0f64, 0.0f64);
    for (c, name) in names.iter().enumerate() {
        let i = p.bundle_names.iter().position(|b| b == name).unwrap();
        let (mut sa, mut sf, mut n) = (0.0, 0.0, 0);
        for (k, t) in p.time.iter().enumerate() {
            if let (Some(a), Some(f)) = (at(&ra, c + 1, *t), at(&rf, c + 1, *t)) {
                sa += (act[k][i] - a).powi(2);
                sf += (force[k][i] - f).powi(2);
                n += 1;
            }
        }
        assert!(n >= 119, "{name}: {n} common frames");
        let (ea, ef) = ((sa / n as f64).sqrt(), (sf / n as f64).sqrt());
        eprintln!("{tag} {name}: RMS activation {ea:.2e}, force {ef:.3} N (N·m) over {n} frames");
        assert!(ea <= 0.025, "{tag} {name}: activation RMS {ea}");
        assert!(ef <= 4.0, "{tag} {name}: force RMS {ef} N");
        worst_a = worst_a.max(ea);
        worst_f = worst_f.max(ef);
    }
    Some((worst_a, worst_f))
}

#[test]
fn min_control_floors_ideal_so_as_opensim() {
    check("ideal", ForceModel::Ideal);
}

#[test]
fn min_control_floors_physiological_so_as_opensim() {
    check("physiological", ForceModel::Physiological);
}

/// The bounded model with an actuator file (a CoordinateActuator on the
/// shoulder, a TorqueActuator about the elbow's axis bounded to ±0.03, a
/// PointActuator at the hand) as OpenSim's `force_set_files`: muscles and
/// actuators share `Σ a²` as in OpenSim's SO.
#[test]
fn actuators_from_a_file_share_so_as_opensim() {
    if let Some((a, f)) = check("actuators", ForceModel::Physiological) {
        eprintln!("worst column RMS: {a:.2e} activation, {f:.3} N");
    }
}

#[test]
fn bad_control_bounds_are_errors_naming_the_muscle() {
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    for (min, max, what) in [
        ("0.5", Some("0.2"), "min_control"),
        ("-0.1", None, "min_control"),
    ] {
        let e = bounded_arm26(&dir, min, max).unwrap_err();
        assert!(e.contains(what) && e.contains("TRIlong"), "{e}");
    }
}
