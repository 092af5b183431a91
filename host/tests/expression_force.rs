//! OpenSim's `ExpressionBasedCoordinateForce` (issue #17): arm26 with the
//! three expression forces of `opensim/ref_expression_force.py` (a
//! polynomial on the shoulder, an exp/step limit with damping and a clamped
//! trigonometric law on the elbow), read from the `.osim`, against OpenSim
//! 4.6 itself (committed under `host/tests/opensim_ref/expression_force/`):
//! the forces' values at sampled states and those of further expressions
//! that exercise Lepton's parsing (`quirk_forces.xml`), inverse dynamics,
//! `wmido inverse-dynamics` and `wmido solve`'s summary, and static
//! optimization at OpenSim's own test tolerances (per column RMS <= 0.025
//! activation, <= 4 N force); a malformed expression is an error naming
//! the file, the line and the field.

mod common;

use std::path::{Path, PathBuf};

use wmido::biomech::assembly::ForceModel;
use wmido::biomech::dynamics::coordinate_forces;
use wmido::biomech::kinematics::Skeleton;
use wmido::formats::model::ModelFile;
use wmido::formats::motion::read_motion;
use wmido::formats::osim::{parse_osim, to_model_file};
use wmido::pipeline::inverse_dynamics::inverse_dynamics;
use wmido::pipeline::prepare::{prepare, PrepareOptions};
use wmido::pipeline::smoothing::Derivatives;

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/opensim_ref/expression_force")
}

/// A reference CSV: its column names (after `time`) and rows (time first).
fn reference(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(reference_dir().join(name)).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names = lines.next().unwrap().split(',').skip(1).map(String::from);
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (names.collect(), rows)
}

/// The reference row at our frame time `t`: OpenSim's frames fall 2e-7 s
/// before the motion's rows, where ours are.
fn row_at(rows: &[Vec<f64>], t: f64) -> Option<&[f64]> {
    rows.iter()
        .find(|r| (r[0] - t).abs() < 1e-5)
        .map(|r| &r[1..])
}

/// The `<objects>` of a committed ForceSet file (`expression_forces.xml`,
/// `quirk_forces.xml`).
fn objects(file: &str) -> String {
    let text = std::fs::read_to_string(reference_dir().join(file)).unwrap();
    let a = text.find("<objects>").unwrap() + "<objects>".len();
    let b = text.find("</objects>").unwrap();
    text[a..b].to_string()
}

/// arm26.osim's text with `forces` at the end of its ForceSet.
fn arm26_text(data: &Path, forces: &str) -> String {
    let mut text = std::fs::read_to_string(data.join("arm26/arm26.osim")).unwrap();
    let end = text.find("</ForceSet>").unwrap();
    let k = text[..end].rfind("</objects>").unwrap();
    text.insert_str(k, forces);
    text
}

/// arm26 with `forces`, through wmido's `.osim` import.
fn arm26(data: &Path, forces: &str) -> ModelFile {
    let o = parse_osim(&arm26_text(data, forces), "arm26_expression.osim").unwrap();
    to_model_file(&o, "arm26_expression.osim").unwrap()
}

/// Every force of `expression_forces.xml` and `quirk_forces.xml`, read
/// from the model, against OpenSim's `getRecordValues` at the sampled
/// states of `samples.csv`: to 1e-12 relative (measured: all 262 agree to
/// the last bit; the bound leaves room for the last bits of the platform's
/// elementary functions, and of `libm`'s `erf`/`erfc` against glibc's).
#[test]
fn forces_match_opensim_at_sampled_states() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let forces = objects("expression_forces.xml") + &objects("quirk_forces.xml");
    let model = arm26(&data, &forces);
    assert_eq!(model.coordinate_force.len(), 3 + 12);
    let sk = Skeleton::new(&model).unwrap();
    let laws = coordinate_forces(&model, &sk).unwrap();
    let rows = common::reference_rows("expression_force", "samples.csv");
    assert_eq!(rows.len(), 18 + 2 * 32 + 12 * 15);
    let (mut worst, mut exact) = (0.0f64, 0);
    for r in &rows {
        let k = model
            .coordinate_force
            .iter()
            .position(|c| c.name.get_ref() == &r[0])
            .unwrap_or_else(|| panic!("no force {}", r[0]));
        let (q, u, want) = (common::num(&r[1]), common::num(&r[2]), common::num(&r[3]));
        let got = laws[k].1.value(q, u);
        let e = (got - want).abs() / want.abs().max(f64::MIN_POSITIVE);
        assert!(
            got == want || e <= 1e-12,
            "{} at q {q}, u {u}: {got} vs OpenSim's {want}",
            r[0]
        );
        exact += usize::from(got == want);
        worst = worst.max(if got == want { 0.0 } else { e });
    }
    eprintln!(
        "{} states: {exact} identical to OpenSim's, worst relative difference {worst:.1e}",
        rows.len()
    );
}

/// The trial's frames as OpenSim's ID and SO take them: 6 Hz low-pass,
/// quintic-spline derivatives.
fn options(force_model: ForceModel) -> PrepareOptions {
    PrepareOptions {
        cutoff_hz: Some(6.0),
        derivatives: Derivatives::QuinticSpline,
        force_model,
        ..PrepareOptions::default()
    }
}

/// Per column RMS and largest difference of wmido's inverse dynamics of
/// arm26 (with the forces of `expression_forces.xml` when `with`) against
/// OpenSim's `id.csv`.
fn id_rms(data: &Path, with: bool) -> Vec<(String, f64, f64)> {
    let forces = if with {
        objects("expression_forces.xml")
    } else {
        String::new()
    };
    let motion = read_motion(&data.join("arm26/arm26_InverseKinematics.mot")).unwrap();
    let id = inverse_dynamics(
        &arm26(data, &forces),
        &motion,
        &options(ForceModel::Physiological),
        None,
    )
    .unwrap();
    let table = id.table();
    let (names, want) = reference("id.csv");
    names
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let j = table.labels.iter().position(|l| l == name).unwrap();
            let (mut se, mut top, mut n) = (0.0, 0.0f64, 0);
            for (k, t) in id.time.iter().enumerate() {
                if let Some(r) = row_at(&want, *t) {
                    let e = id.moments[k][j] - r[c];
                    se += e * e;
                    top = top.max(e.abs());
                    n += 1;
                }
            }
            assert_eq!(n, 121, "{name}: common frames");
            (name.clone(), (se / n as f64).sqrt(), top)
        })
        .collect()
}

/// Inverse dynamics with the expression forces against OpenSim's
/// InverseDynamicsTool on the same model (muscles excluded, 6 Hz): per
/// column RMS <= 1e-3 N·m (measured: 2.5e-4 shoulder, 2.0e-4 elbow, the
/// largest single differences 1.3e-3 N·m, where the 6 Hz filter's and the
/// splines' ends differ from OpenSim's; the forces reach 2 N·m; OpenSim
/// writes 8 digits, as in tests/opensim.rs's arm26 ID, bound 1e-2);
/// without the forces the same comparison misses by more than 0.5 N·m
/// (measured 1.87).
#[test]
fn inverse_dynamics_with_expression_forces_matches_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    for (name, rms, top) in id_rms(&data, true) {
        eprintln!("ID {name}: RMS {rms:.2e} N·m, largest {top:.2e} N·m");
        assert!(rms <= 1e-3, "{name}: RMS {rms} N·m");
    }
    let worst = id_rms(&data, false)
        .iter()
        .fold(0.0f64, |m, (_, r, _)| m.max(*r));
    eprintln!("ID without the expression forces: worst column RMS {worst:.2} N·m");
    assert!(worst > 0.5, "{worst}");
}

/// SO (Σ a²) on arm26 with the expression forces: activations and forces
/// and OpenSim's `(name, RMS activation, RMS force, frames)` per muscle.
fn so_rms(data: &Path, with: bool) -> Vec<(String, f64, f64, usize)> {
    let forces = if with {
        objects("expression_forces.xml")
    } else {
        String::new()
    };
    let model = arm26(data, &forces);
    let motion = read_motion(&data.join("arm26/arm26_InverseKinematics.mot")).unwrap();
    let p = prepare(&model, &motion, &options(ForceModel::Physiological)).unwrap();
    let (act, force) = common::so_march(&p);
    let (names, ra) = reference("so_activation.csv");
    let (fnames, rf) = reference("so_force.csv");
    assert_eq!(names.len(), 6);
    names
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let i = p.bundle_names.iter().position(|b| b == name).unwrap();
            let fc = fnames.iter().position(|f| f == name).unwrap();
            let (mut sa, mut sf, mut n) = (0.0, 0.0, 0);
            for (k, t) in p.time.iter().enumerate() {
                if let (Some(a), Some(f)) = (row_at(&ra, *t), row_at(&rf, *t)) {
                    sa += (act[k][i] - a[c]).powi(2);
                    sf += (force[k][i] - f[fc]).powi(2);
                    n += 1;
                }
            }
            (
                name.clone(),
                (sa / n as f64).sqrt(),
                (sf / n as f64).sqrt(),
                n,
            )
        })
        .collect()
}

/// SO on arm26 with the expression forces on the right-hand side against
/// OpenSim's StaticOptimization on the same model, at OpenSim's test
/// tolerances; without the forces the same comparison fails them.
#[test]
fn so_with_expression_forces_matches_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let (mut worst_a, mut worst_f) = (0.0f64, 0.0f64);
    for (name, ea, ef, n) in so_rms(&data, true) {
        eprintln!("SO {name}: RMS activation {ea:.2e}, force {ef:.3} N over {n} frames");
        assert_eq!(n, 121, "{name}: common frames");
        assert!(ea <= 0.025, "{name}: activation RMS {ea}");
        assert!(ef <= 4.0, "{name}: force RMS {ef} N");
        worst_a = worst_a.max(ea);
        worst_f = worst_f.max(ef);
    }
    eprintln!("SO: worst column RMS {worst_a:.2e} activation, {worst_f:.3} N");
    let without = so_rms(&data, false).iter().fold(0.0f64, |m, c| m.max(c.2));
    eprintln!("SO without the expression forces: worst force RMS {without:.1} N");
    assert!(without > 4.0, "{without}");
}

/// `wmido inverse-dynamics` on the `.osim` with the expression forces
/// gives OpenSim's ID; `wmido solve` names them (kind `expression`) in
/// summary.json.
#[test]
fn cli_counts_expression_forces() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("wmido-expression-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("arm26_expression.osim");
    std::fs::write(&model, arm26_text(&data, &objects("expression_forces.xml"))).unwrap();
    let motion = data.join("arm26/arm26_InverseKinematics.mot");
    let run = |args: &[&str], out: &str| {
        let r = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
            .args(args)
            .arg("--model")
            .arg(&model)
            .arg("--motion")
            .arg(&motion)
            .arg("--out")
            .arg(dir.join(out))
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    };
    run(&["inverse-dynamics", "--derivatives", "spline"], "id");
    let written = read_motion(&dir.join("id/inverse_dynamics.sto")).unwrap();
    run(
        &[
            "solve",
            "--method",
            "so",
            "--criterion",
            "sumsq",
            "--muscle-model",
            "physiological",
            "--derivatives",
            "spline",
            "--plots",
            "off",
            "--quiet",
        ],
        "so",
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("so/summary.json")).unwrap())
            .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(summary["infeasible_frames"], 0);
    assert_eq!(
        summary["coordinate_forces"],
        serde_json::json!([
            {"name": "shoulder_poly", "kind": "expression", "coordinate": "r_shoulder_elev"},
            {"name": "elbow_limit", "kind": "expression", "coordinate": "r_elbow_flex"},
            {"name": "elbow_trig", "kind": "expression", "coordinate": "r_elbow_flex"},
        ])
    );
    let (names, want) = reference("id.csv");
    let time = written.column("time").unwrap();
    for (c, name) in names.iter().enumerate() {
        let got = written.column(name).unwrap();
        let (mut se, mut n) = (0.0, 0);
        for (k, t) in time.iter().enumerate() {
            if let Some(r) = row_at(&want, *t) {
                se += (got[k] - r[c]).powi(2);
                n += 1;
            }
        }
        assert_eq!(n, 121, "{name}");
        let rms = (se / n as f64).sqrt();
        eprintln!("wmido inverse-dynamics {name}: RMS {rms:.2e} N·m");
        assert!(rms <= 1e-3, "{name}: RMS {rms} N·m");
    }
}

/// A malformed or unbound expression in an `.osim` is an error naming the
/// file, the `<expression>` element's line and the field, with the
/// parser's position and what it expected.
#[test]
fn malformed_expression_is_a_file_error() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let bad = |expression: &str| {
        let text = arm26_text(
            &data,
            &format!(
                "<ExpressionBasedCoordinateForce name=\"bad\">\n<coordinate>r_elbow_flex</coordinate>\n<expression>{expression}</expression>\n</ExpressionBasedCoordinateForce>\n"
            ),
        );
        let line = text
            .lines()
            .position(|l| l.starts_with("<expression>"))
            .unwrap()
            + 1;
        let e = parse_osim(&text, "arm26_bad.osim").unwrap_err();
        assert_eq!(e.file, "arm26_bad.osim");
        assert_eq!(e.line, line, "{e}");
        assert_eq!(e.field, "ExpressionBasedCoordinateForce `bad`/expression");
        e.to_string()
    };
    let e = bad("-10*(q - 0.5");
    assert!(
        e.contains("`-10*(q - 0.5`: at byte 12: expected `)`, found the end"),
        "{e}"
    );
    let e = bad("2*q +");
    assert!(e.contains("at byte 5: expected a number"), "{e}");
    let e = bad("-k*q");
    assert!(e.contains("at byte 1") && e.contains("`k`"), "{e}");
    let e = bad("atan2(q, 1)");
    assert!(e.contains("`atan2`"), "{e}");
    // a well-formed one is read, OpenSim's default `0.0` when absent
    let text = arm26_text(
        &data,
        "<ExpressionBasedCoordinateForce name=\"zero\"><coordinate>r_elbow_flex</coordinate></ExpressionBasedCoordinateForce>",
    );
    let m = to_model_file(&parse_osim(&text, "a.osim").unwrap(), "a.osim").unwrap();
    assert_eq!(m.coordinate_force[0].expression, None);
    let sk = Skeleton::new(&m).unwrap();
    assert_eq!(
        coordinate_forces(&m, &sk).unwrap()[0].1.value(0.3, 1.0),
        0.0
    );
}
