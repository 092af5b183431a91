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

/// arm26 with `<min_control>` (and `<max_control>` when given) inserted
/// into every muscle.
fn bounded_arm26(dir: &Path, min: &str, max: Option<&str>) -> Result<ModelFile, String> {
    let out = bounded_arm26_text(dir, min, max);
    let o = parse_osim(&out, "arm26_bounds.osim").map_err(|e| e.to_string())?;
    to_model_file(&o, "arm26_bounds.osim").map_err(|e| e.to_string())
}

/// The text of [`bounded_arm26`]'s model.
fn bounded_arm26_text(dir: &Path, min: &str, max: Option<&str>) -> String {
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
    out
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
    let (act, force) = common::so_march(&p);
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
            if let (Some(a), Some(f)) = (
                common::interpolate(&ra, c + 1, *t),
                common::interpolate(&rf, c + 1, *t),
            ) {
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

/// The CLI says what it solved (issue #17 item 4): the force model, the
/// curves each muscle took, the tendon, the activation bounds and the
/// actuators, in the one-line summary and in summary.json.
#[test]
fn the_summary_says_muscles_tendon_bounds_and_actuators() {
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    let work = std::env::temp_dir().join(format!("wmido-so-bounds-cli-{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let model = work.join("arm26_bounds.osim");
    std::fs::write(&model, bounded_arm26_text(&dir, "0.01", None)).unwrap();
    let actuators = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref/so_bounds/arm26_actuators.xml");
    let run = |muscle_model: &str| {
        let out = work.join(muscle_model);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
            .args([
                "solve",
                "--method",
                "so",
                "--criterion",
                "sumsq",
                "--plots",
                "off",
            ])
            .args(["--muscle-model", muscle_model, "--model"])
            .arg(&model)
            .arg("--motion")
            .arg(dir.join("arm26_InverseKinematics.mot"))
            .arg("--actuators")
            .arg(&actuators)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let line = String::from_utf8(o.stdout).unwrap();
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        (line, json)
    };
    let (line, json) = run("physiological");
    assert!(
        line.contains("; 6 bundles (physiological, thelen2003 6; rigid tendon, no passive force; activation in [0.01, 1]), 3 actuators (coordinate 1, point 1, torque 1)"),
        "{line}"
    );
    assert_eq!(json["muscle_model"], "physiological");
    assert_eq!(json["tendon"], "rigid");
    assert_eq!(json["passive_force"], false);
    assert_eq!(json["muscles"]["count"], 6);
    assert_eq!(json["muscles"]["curves"]["thelen2003"], 6);
    assert_eq!(json["muscles"]["bounded"], 6);
    assert_eq!(json["muscles"]["min_activation"], 0.01);
    assert_eq!(json["muscles"]["max_activation"], 1.0);
    assert_eq!(json["actuators"].as_array().unwrap().len(), 3);
    // under the hill model arm26's Thelen muscles take De Groote's curves
    // (wmido's hill model), with the passive force: said as such
    let (line, json) = run("hill");
    assert!(
        line.contains("; 6 bundles (hill, degroote2016 6; rigid tendon, passive force;"),
        "{line}"
    );
    assert_eq!(json["muscles"]["curves"]["degroote2016"], 6);
    assert_eq!(json["passive_force"], true);
    std::fs::remove_dir_all(&work).unwrap();
}
