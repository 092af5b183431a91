//! OpenSim's `Ligament`, `PointToPointSpring` and `BushingForce` (issue
//! #17, item 2's passive forces): arm26 with two ligaments (one wrapping
//! over a cylinder with OpenSim's default force–length curve, one of three
//! points across both joints with its own curve), a point-to-point spring
//! that pulls and pushes and a bushing at the elbow (rotated offset frames,
//! six stiffnesses and dampings), against OpenSim 4.6
//! (`opensim/ref_passive_forces.py`, committed under
//! `host/tests/opensim_ref/passive_forces/`): path lengths, tensions and
//! generalized forces at sampled states, inverse dynamics along arm26's
//! motion, and OpenSim's static optimization with the forces on the
//! right-hand side at its own test tolerances (per column RMS <= 0.025
//! activation, <= 4 N force).

mod common;

use std::path::{Path, PathBuf};

use wmido::biomech::assembly::ForceModel;
use wmido::biomech::bushing::Bushings;
use wmido::biomech::dynamics::generalized_forces;
use wmido::biomech::kinematics::Skeleton;
use wmido::biomech::path_force::PathForces;
use wmido::formats::model::ModelFile;
use wmido::formats::motion::read_motion;
use wmido::formats::osim::{parse_osim, to_model_file};
use wmido::pipeline::prepare::{prepare, PrepareOptions};
use wmido::pipeline::smoothing::Derivatives;

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/opensim_ref/passive_forces")
}

/// arm26's text with `forces` (XML objects) at the end of its ForceSet.
fn arm26_with(dir: &Path, forces: &str) -> String {
    let mut text = std::fs::read_to_string(dir.join("arm26.osim")).unwrap();
    let end = text.find("</ForceSet>").unwrap();
    let k = text[..end].rfind("</objects>").unwrap();
    text.insert_str(k, forces);
    text
}

/// The passive forces of `opensim/ref_passive_forces.py` (its `PASSIVE`).
fn passive_xml() -> String {
    std::fs::read_to_string(reference_dir().join("arm26_passive_forces.xml")).unwrap()
}

/// arm26 with the reference's ligaments, spring and bushing (`with`), or
/// without.
fn model(dir: &Path, with: bool) -> Result<ModelFile, String> {
    let forces = if with { passive_xml() } else { String::new() };
    let text = arm26_with(dir, &forces);
    let o = parse_osim(&text, "arm26_passive_forces.osim").map_err(|e| e.to_string())?;
    to_model_file(&o, "arm26_passive_forces.osim").map_err(|e| e.to_string())
}

/// A reference CSV: its column names (after the first) and rows.
fn reference(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(reference_dir().join(name)).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names = lines.next().unwrap().split(',').skip(1).map(String::from);
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (names.collect(), rows)
}

/// Each force alone at 39 poses (3 shoulder × 13 elbow angles, from slack
/// through the curves' knees to the default curve's plateau; the spring
/// pulling and pushing; the bushing at three pairs of speeds each): its
/// path length, a ligament's tension and its generalized forces on both
/// coordinates against OpenSim's (`samples.csv`: getLength, getTension,
/// the InverseDynamicsSolver's residual without the force minus with it,
/// gravity off, every other force disabled).
#[test]
fn lengths_tensions_and_generalized_forces_match_opensim() {
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    let model = model(&dir, true).unwrap();
    assert_eq!(
        (
            model.ligament.len(),
            model.point_spring.len(),
            model.bushing.len()
        ),
        (2, 1, 1)
    );
    let sk = Skeleton::new(&model).unwrap();
    let forces = PathForces::new(&model, &sk).unwrap();
    let names: Vec<&str> = forces.names().collect();
    assert_eq!(names, ["elbow_posterior", "cross_arm", "forearm_spring"]);
    assert_eq!(
        Bushings::new(&model, &sk)
            .unwrap()
            .names()
            .collect::<Vec<_>>(),
        ["elbow_bushing"]
    );
    let (sh, el) = (
        sk.coordinate_index("r_shoulder_elev").unwrap(),
        sk.coordinate_index("r_elbow_flex").unwrap(),
    );
    let rows = common::reference_rows("passive_forces", "samples.csv");
    assert_eq!(rows.len(), 3 * 39 + 3 * 39);
    let (mut worst_length, mut worst_tension) = (0.0f64, 0.0f64);
    let mut worst_q = [0.0f64; 4];
    let (mut taut, mut slack, mut pushing) = (0, 0, 0);
    let zeros = vec![0.0; sk.n_q()];
    for r in &rows {
        let mut q = zeros.clone();
        let mut qd = zeros.clone();
        (q[sh], q[el]) = (common::num(&r[1]), common::num(&r[2]));
        (qd[sh], qd[el]) = (common::num(&r[3]), common::num(&r[4]));
        let states = sk.state(&q, &qd, &zeros).unwrap();
        let one = only(&model, r[0].as_str());
        // this force's loads alone
        let (kind, loads) = if let Some(k) = names.iter().position(|n| *n == r[0]) {
            let s = forces.at(&states, &q, &qd).unwrap().states[k];
            let e = (s.length - common::num(&r[5])).abs();
            assert!(
                e <= 1e-9,
                "{} at {q:?}: length {} vs {}",
                r[0],
                s.length,
                r[5]
            );
            worst_length = worst_length.max(e);
            let tension = common::num(&r[6]);
            if !tension.is_nan() {
                let e = (s.tension - tension).abs();
                assert!(
                    e <= 1e-7,
                    "{} at {q:?}: tension {} vs {tension}",
                    r[0],
                    s.tension
                );
                worst_tension = worst_tension.max(e);
                if tension == 0.0 {
                    slack += 1;
                } else {
                    taut += 1;
                }
            } else if s.tension < 0.0 {
                pushing += 1;
            }
            let path = PathForces::new(&one, &sk).unwrap();
            (k.min(2), path.at(&states, &q, &qd).unwrap().loads)
        } else {
            assert_eq!(r[0], "elbow_bushing");
            (3, Bushings::new(&one, &sk).unwrap().at(&states).unwrap().0)
        };
        // gravity off, no acceleration: Q = τ(without) − τ(with)
        let without = generalized_forces(&sk, [0.0; 3], &q, &qd, &zeros, |_| Vec::new()).unwrap();
        let with = generalized_forces(&sk, [0.0; 3], &q, &qd, &zeros, |_| loads).unwrap();
        for (c, col) in [(sh, 7), (el, 8)] {
            let want = common::num(&r[col]);
            let got = without[c] - with[c];
            let e = (got - want).abs();
            assert!(
                e <= 1e-9 * want.abs().max(1.0),
                "{} at q {q:?}, u {qd:?}: Q[{c}] {got} vs {want}",
                r[0]
            );
            worst_q[kind] = worst_q[kind].max(e);
        }
    }
    eprintln!(
        "{} samples: worst length {worst_length:.1e} m, tension {worst_tension:.1e} N; generalized force: ligaments {:.1e}, {:.1e}, spring {:.1e}, bushing {:.1e} N·m; {taut} taut, {slack} slack ligament poses, {pushing} spring poses pushing",
        rows.len(),
        worst_q[0],
        worst_q[1],
        worst_q[2],
        worst_q[3]
    );
    assert!(
        taut >= 40 && slack >= 15 && pushing >= 10,
        "{taut} {slack} {pushing}"
    );
}

/// `model` with only the ligament, spring or bushing `name`.
fn only(model: &ModelFile, name: &str) -> ModelFile {
    let mut m = model.clone();
    m.ligament.retain(|l| l.name.get_ref() == name);
    m.point_spring.retain(|p| p.name.get_ref() == name);
    m.bushing.retain(|b| b.name.get_ref() == name);
    m
}

/// Inverse dynamics along arm26's motion (6 Hz, quintic-spline
/// derivatives) on the model with the forces against OpenSim's
/// InverseDynamicsTool on it (muscles excluded): the passive forces
/// count as OpenSim counts them, and leaving them out misses.
#[test]
fn inverse_dynamics_with_passive_forces_matches_opensim() {
    use wmido::pipeline::inverse_dynamics::inverse_dynamics;
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    let motion = read_motion(&dir.join("arm26_InverseKinematics.mot")).unwrap();
    let options = PrepareOptions {
        cutoff_hz: Some(6.0),
        derivatives: Derivatives::QuinticSpline,
        ..PrepareOptions::default()
    };
    let (names, want) = reference("id.csv");
    let mut worst = [0.0f64; 2];
    for (w, with) in worst.iter_mut().zip([true, false]) {
        let id = inverse_dynamics(&model(&dir, with).unwrap(), &motion, &options, None).unwrap();
        let table = id.table();
        for (c, name) in names.iter().enumerate() {
            let j = table.labels.iter().position(|l| l == name).unwrap();
            let (mut se, mut n) = (0.0, 0);
            for (k, t) in id.time.iter().enumerate() {
                if let Some(r) = want.iter().find(|r| (r[0] - t).abs() < 1e-5) {
                    se += (id.moments[k][j] - r[c + 1]).powi(2);
                    n += 1;
                }
            }
            assert_eq!(n, 121, "{name}: common frames");
            let rms = (se / n as f64).sqrt();
            if with {
                eprintln!("ID with passive forces, {name}: RMS {rms:.2e} N·m");
                assert!(rms <= 1e-3, "{name}: RMS {rms} N·m");
            }
            *w = w.max(rms);
        }
    }
    eprintln!(
        "ID with the passive forces: worst column RMS {:.2e} N·m; without them {:.2} N·m",
        worst[0], worst[1]
    );
    assert!(worst[1] > 1.0, "without the passive forces: {}", worst[1]);
}

/// SO (Σ a², OpenSim's physiological force model) on the model with (or
/// without) the forces: the largest per-column RMS of activation and force
/// against OpenSim's SO of the model with them.
fn so_against_opensim(dir: &Path, with: bool) -> (f64, f64) {
    let model = model(dir, with).unwrap();
    let motion = read_motion(&dir.join("arm26_InverseKinematics.mot")).unwrap();
    let options = PrepareOptions {
        cutoff_hz: Some(6.0),
        derivatives: Derivatives::QuinticSpline,
        force_model: ForceModel::Physiological,
        ..PrepareOptions::default()
    };
    let p = prepare(&model, &motion, &options).unwrap();
    let (act, force) = common::so_march(&p);
    let (anames, ra) = reference("so_activation.csv");
    let (fnames, rf) = reference("so_force.csv");
    assert_eq!(anames.len(), 6, "{anames:?}");
    let (mut worst_a, mut worst_f) = (0.0f64, 0.0f64);
    for (c, name) in anames.iter().enumerate() {
        let i = p.bundle_names.iter().position(|b| b == name).unwrap();
        let fc = fnames.iter().position(|f| f == name).unwrap();
        let (mut sa, mut sf, mut n) = (0.0, 0.0, 0);
        for (k, t) in p.time.iter().enumerate() {
            if let (Some(a), Some(f)) = (
                common::interpolate(&ra, c + 1, *t),
                common::interpolate(&rf, fc + 1, *t),
            ) {
                sa += (act[k][i] - a).powi(2);
                sf += (force[k][i] - f).powi(2);
                n += 1;
            }
        }
        assert!(n >= 119, "{name}: {n} common frames");
        let (ea, ef) = ((sa / n as f64).sqrt(), (sf / n as f64).sqrt());
        if with {
            eprintln!("SO with passive forces, {name}: RMS activation {ea:.2e}, force {ef:.3} N");
        }
        worst_a = worst_a.max(ea);
        worst_f = worst_f.max(ef);
    }
    (worst_a, worst_f)
}

/// OpenSim's SO on the model with the ligaments, spring and bushing: the
/// forces on the right-hand side as OpenSim's SO counts them.
#[test]
fn so_with_passive_forces_matches_opensim() {
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    let (a, f) = so_against_opensim(&dir, true);
    eprintln!("SO with the passive forces: worst column RMS {a:.2e} activation, {f:.3} N");
    assert!(a <= 0.025 && f <= 4.0, "{a} {f}");
    // they matter: without them the same comparison misses
    let (a0, f0) = so_against_opensim(&dir, false);
    eprintln!("without them: {a0:.2e} activation, {f0:.2} N");
    assert!(f0 > 4.0, "{f0}");
}

/// `wmido inverse-dynamics` and `wmido solve` on the `.osim` file: its
/// skeleton reading keeps the ligaments, spring and bushing (OpenSim's ID
/// counts them), and summary.json names them.
#[test]
fn cli_counts_and_reports_passive_forces() {
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    let tmp = std::env::temp_dir().join(format!("wmido-passive-forces-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let file = tmp.join("arm26_passive_forces.osim");
    std::fs::write(&file, arm26_with(&dir, &passive_xml())).unwrap();
    let motion = dir.join("arm26_InverseKinematics.mot");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
        .args(["inverse-dynamics", "--derivatives", "spline", "--model"])
        .arg(&file)
        .arg("--motion")
        .arg(&motion)
        .arg("--out")
        .arg(tmp.join("id"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let written = read_motion(&tmp.join("id/inverse_dynamics.sto")).unwrap();
    let (names, want) = reference("id.csv");
    let (time, got) = (
        written.column("time").unwrap(),
        written.column(&names[1]).unwrap(),
    );
    let mut worst = 0.0f64;
    for (t, x) in time.iter().zip(got) {
        if let Some(r) = want.iter().find(|r| (r[0] - t).abs() < 1e-5) {
            worst = worst.max((x - r[2]).abs());
        }
    }
    eprintln!("CLI ID {}: worst |difference| {worst:.1e} N·m", names[1]);
    assert!(worst <= 1e-2, "{worst}");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
        .args(["solve", "--method", "so", "--criterion", "sumsq"])
        .args([
            "--derivatives",
            "spline",
            "--plots",
            "off",
            "--quiet",
            "--model",
        ])
        .arg(&file)
        .arg("--motion")
        .arg(&motion)
        .arg("--out")
        .arg(tmp.join("so"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.join("so/summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary["path_forces"],
        serde_json::json!([
            {"name": "elbow_posterior", "kind": "ligament"},
            {"name": "cross_arm", "kind": "ligament"},
            {"name": "forearm_spring", "kind": "point_spring"},
            {"name": "elbow_bushing", "kind": "bushing"},
        ]),
        "{summary}"
    );
    std::fs::remove_dir_all(&tmp).ok();
}

/// A ligament without a resting length, one over an unknown wrap object,
/// a spring and a bushing on an unknown body or frame are errors naming it
/// and the field; a force class with a mechanical effect that is not
/// modelled (a contact force) is refused by name.
#[test]
fn bad_or_unmodelled_passive_forces_are_errors() {
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    let read = |xml: &str| {
        let text = arm26_with(&dir, xml);
        parse_osim(&text, "bad.osim")
            .and_then(|o| to_model_file(&o, "bad.osim"))
            .map_err(|e| e.to_string())
    };
    let lig = |rest: &str, wrap: &str| {
        format!(
            r#"<Ligament name="lig"><GeometryPath name="path"><PathPointSet><objects>
<PathPoint name="a"><socket_parent_frame>/bodyset/r_humerus</socket_parent_frame><location>0 -0.2 0</location></PathPoint>
<PathPoint name="b"><socket_parent_frame>/bodyset/r_ulna_radius_hand</socket_parent_frame><location>0 -0.05 0</location></PathPoint>
</objects></PathPointSet>{wrap}</GeometryPath>{rest}<pcsa_force>10</pcsa_force></Ligament>"#
        )
    };
    assert!(read(&lig("<resting_length>0.2</resting_length>", "")).is_ok());
    let e = read(&lig("", "")).unwrap_err();
    assert!(
        e.contains("bad.osim") && e.contains("lig") && e.contains("resting_length"),
        "{e}"
    );
    let wrap = r#"<PathWrapSet><objects><PathWrap name="w"><wrap_object>nowhere</wrap_object></PathWrap></objects></PathWrapSet>"#;
    let e = read(&lig("<resting_length>0.2</resting_length>", wrap)).unwrap_err();
    assert!(e.contains("lig") && e.contains("nowhere"), "{e}");
    let e = read(r#"<PointToPointSpring name="spr"><socket_body1>/bodyset/r_humerus</socket_body1><socket_body2>/bodyset/nobody</socket_body2></PointToPointSpring>"#).unwrap_err();
    assert!(e.contains("nobody"), "{e}");
    let e = read(r#"<BushingForce name="bush"><socket_frame1>/ground</socket_frame1><socket_frame2>nowhere</socket_frame2></BushingForce>"#).unwrap_err();
    assert!(e.contains("bush") && e.contains("nowhere"), "{e}");
    let e =
        read(r#"<ElasticFoundationForce name="contact"></ElasticFoundationForce>"#).unwrap_err();
    assert!(
        e.contains("ElasticFoundationForce") && e.contains("contact"),
        "{e}"
    );
}
