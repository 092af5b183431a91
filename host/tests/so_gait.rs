//! OpenSim's static optimization on gait10dof18musc reproduced (issue #17,
//! first Prove item, gait part): subject01.osim along its walking trial
//! with the ground reactions and OpenSim's gait tutorial reserve/residual
//! actuator file, against OpenSim 4.6's own StaticOptimization
//! (`opensim/ref_so_gait.py`, committed under
//! `host/tests/opensim_ref/so_gait/`), at OpenSim's own test tolerances:
//! per column RMS <= 0.025 activation, <= 4 N (N·m for torques) force.
//! The same with passive forces of the model on the right-hand side (a
//! CoordinateLimitForce and a SpringGeneralizedForce), and those forces
//! against OpenSim's at sampled states.

mod common;

use std::path::{Path, PathBuf};

use wmido::biomech::assembly::ForceModel;
use wmido::formats::external_loads::read_external_loads;
use wmido::formats::model::ModelFile;
use wmido::formats::motion::read_motion;
use wmido::formats::osim::{actuator_specs, parse_osim, read_actuator_file, to_model_file};
use wmido::formats::spool::Storage;
use wmido::pipeline::prepare::{FrameStream, PrepareOptions, Prepared};
use wmido::pipeline::smoothing::Derivatives;

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/opensim_ref/so_gait")
}

/// A reference CSV of `opensim_ref/so_gait`: its column names (after
/// `time`) and rows (time first).
fn reference(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(reference_dir().join(name)).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names = lines.next().unwrap().split(',').skip(1).map(String::from);
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (names.collect(), rows)
}

/// The reference row OpenSim computed at our frame time `t`, if any:
/// OpenSim resamples the motion (its time stamps are 1e-8 s uneven), so its
/// frames fall 5e-7 s before the motion's rows, where ours are (a shift
/// that moves an activation by < 1e-6).
fn row_at(rows: &[Vec<f64>], t: f64) -> Option<&[f64]> {
    rows.iter()
        .find(|r| (r[0] - t).abs() < 1e-5)
        .map(|r| &r[1..])
}

/// The passive forces `opensim/ref_so_gait.py` adds to the model (its
/// `PASSIVE`), inserted at the end of the model's ForceSet.
const PASSIVE: &str = r#"
        <CoordinateLimitForce name="AnkleLimitSpringDamper">
          <coordinate>ankle_angle_r</coordinate>
          <upper_stiffness>30</upper_stiffness>
          <upper_limit>5</upper_limit>
          <lower_stiffness>1</lower_stiffness>
          <lower_limit>-90</lower_limit>
          <damping>0.01</damping>
          <transition>2</transition>
        </CoordinateLimitForce>
        <SpringGeneralizedForce name="knee_l_spring">
          <coordinate>knee_angle_l</coordinate>
          <stiffness>20</stiffness>
          <rest_length>-0.5</rest_length>
          <viscosity>0.5</viscosity>
        </SpringGeneralizedForce>"#;

/// subject01.osim (with [`PASSIVE`] when `passive`) and the actuator file.
fn gait_model(data: &Path, passive: bool) -> ModelFile {
    let mut text = std::fs::read_to_string(data.join("gait10dof18musc/subject01.osim")).unwrap();
    if passive {
        let end = text.find("</ForceSet>").unwrap();
        let k = text[..end].rfind("</objects>").unwrap();
        text.insert_str(k, PASSIVE);
    }
    // OpenSim 4.6 constructs a Millard2012EquilibriumMuscle with
    // min_control 0.01 (its minimum_activation's default) when the file
    // does not set it, as here; wmido's import takes 0 (the default of the
    // OpenSim that computed arm26's tutorial results, host/tests/opensim.rs),
    // so the bound OpenSim applies is written into every muscle
    let mut bounded = String::new();
    for line in text.lines() {
        bounded.push_str(line);
        bounded.push('\n');
        if line
            .trim_start()
            .starts_with("<Millard2012EquilibriumMuscle name=")
        {
            bounded.push_str("<min_control>0.01</min_control>\n");
        }
    }
    let o = parse_osim(&bounded, "subject01.osim").unwrap();
    let mut model = to_model_file(&o, "subject01.osim").unwrap();
    let (actuators, ignored) =
        read_actuator_file(&reference_dir().join("gait10dof_actuators.xml")).unwrap();
    assert!(ignored.is_empty(), "{ignored:?}");
    let specs = actuator_specs(&actuators, &model).unwrap();
    model.actuator.extend(specs);
    model
}

/// The trial's frames as OpenSim's SO takes them: 6 Hz low-pass,
/// quintic-spline derivatives, the ground reactions, the physiological
/// force model (rigid tendon, active force only).
fn prepared(data: &Path, model: &ModelFile) -> Prepared {
    let d = data.join("gait10dof18musc");
    let motion = read_motion(&d.join("subject01_walk_IK.mot")).unwrap();
    let loads = read_external_loads(&d.join("subject01_walk_grf.xml")).unwrap();
    let options = PrepareOptions {
        cutoff_hz: Some(6.0),
        derivatives: Derivatives::QuinticSpline,
        force_model: ForceModel::Physiological,
        ..PrepareOptions::default()
    };
    let (problem, stream) =
        FrameStream::new(model, motion.rows(), &options, Storage::MEMORY).unwrap();
    let mut stream = stream.with_external_loads(&loads).unwrap();
    let (mut time, mut frames) = (Vec::new(), Vec::new());
    while let Some((t, f)) = stream.next_frame().unwrap() {
        time.push(t);
        frames.push(f);
    }
    Prepared {
        problem,
        time,
        frames,
    }
}

/// Per column RMS of our activations and forces against OpenSim's `tag`
/// run over the common frames: `(name, RMS activation, RMS force, frames)`.
fn compare(tag: &str, passive: bool) -> Option<Vec<(String, f64, f64, usize)>> {
    let data = common::opensim_data()?;
    let model = gait_model(&data, passive);
    let p = prepared(&data, &model);
    let (act, force) = common::so_march(&p);
    let (names, ra) = reference(&format!("{tag}_activation.csv"));
    let (fnames, rf) = reference(&format!("{tag}_force.csv"));
    // the force file (ForceReporter) also has the passive forces' and the
    // external loads' columns: taken by name
    assert_eq!(names.len(), 28, "18 muscles, 10 actuators");
    let mut out = Vec::new();
    for (c, name) in names.iter().enumerate() {
        let i = p
            .bundle_names
            .iter()
            .position(|b| b == name)
            .unwrap_or_else(|| panic!("{name} not among {:?}", p.bundle_names));
        let fc = fnames.iter().position(|f| f == name).unwrap();
        let (mut sa, mut sf, mut n) = (0.0, 0.0, 0);
        for (k, t) in p.time.iter().enumerate() {
            if let (Some(a), Some(f)) = (row_at(&ra, *t), row_at(&rf, *t)) {
                let (a, f) = (a[c], f[fc]);
                if std::env::var("SO_GAIT_DUMP").is_ok_and(|v| &v == name) {
                    eprintln!(
                        "{t:.4} a {:.4} {a:.4} f {:.2} {f:.2}",
                        act[k][i], force[k][i]
                    );
                }
                sa += (act[k][i] - a).powi(2);
                sf += (force[k][i] - f).powi(2);
                n += 1;
            }
        }
        out.push((
            name.clone(),
            (sa / n as f64).sqrt(),
            (sf / n as f64).sqrt(),
            n,
        ));
    }
    Some(out)
}

fn check(tag: &str, passive: bool, frames: usize) {
    let Some(columns) = compare(tag, passive) else {
        return;
    };
    let (mut worst_a, mut worst_f) = (0.0f64, 0.0f64);
    for (name, ea, ef, n) in &columns {
        eprintln!("{tag} {name}: RMS activation {ea:.2e}, force {ef:.3} N (N·m) over {n} frames");
        worst_a = worst_a.max(*ea);
        worst_f = worst_f.max(*ef);
    }
    eprintln!("{tag}: worst column RMS {worst_a:.2e} activation, {worst_f:.3} N (N·m)");
    for (name, ea, ef, n) in &columns {
        assert_eq!(*n, frames, "{name}: common frames");
        assert!(*ea <= 0.025, "{tag} {name}: activation RMS {ea}");
        assert!(*ef <= 4.0, "{tag} {name}: force RMS {ef} N");
    }
}

/// The walking trial, 151 frames, against OpenSim's SO.
#[test]
fn gait_so_matches_opensims_static_optimization() {
    check("walk", false, 151);
}

/// The trial with a CoordinateLimitForce on the right ankle (OpenSim's
/// gait tutorial's ankle spring) and a SpringGeneralizedForce on the left
/// knee, known generalized forces on the right-hand side as in OpenSim's
/// SO (every fifth frame committed: 31).
#[test]
fn gait_so_with_passive_forces_matches_opensim() {
    check("passive", true, 31);
    // the forces matter: without them the same comparison misses
    let Some(without) = compare("passive", false) else {
        return;
    };
    let worst = without.iter().fold(0.0f64, |m, c| m.max(c.2));
    eprintln!("passive run without the passive forces: worst force RMS {worst:.1} N");
    assert!(worst > 4.0, "{worst}");
}

/// The CoordinateLimitForce (degrees, its quintic onsets, its damping where
/// a stiffness acts) and the SpringGeneralizedForce of [`PASSIVE`], read
/// from the model, against OpenSim's generalized forces at sampled states
/// (`passive_samples.csv`: q, u, the force's `getRecordValues`).
#[test]
fn passive_generalized_forces_match_opensim_at_sampled_states() {
    use wmido::biomech::dynamics::coordinate_forces;
    use wmido::biomech::kinematics::Skeleton;
    let Some(data) = common::opensim_data() else {
        return;
    };
    let model = gait_model(&data, true);
    assert_eq!(model.coordinate_force.len(), 2);
    let sk = Skeleton::new(&model).unwrap();
    let laws = coordinate_forces(&model, &sk).unwrap();
    let rows = common::reference_rows("so_gait", "passive_samples.csv");
    assert_eq!(rows.len(), 36 + 12);
    let mut worst = 0.0f64;
    for r in &rows {
        let k = model
            .coordinate_force
            .iter()
            .position(|c| c.name.get_ref() == &r[0])
            .unwrap();
        let (q, u, want) = (common::num(&r[1]), common::num(&r[2]), common::num(&r[3]));
        let got = laws[k].1.value(q, u);
        let e = (got - want).abs();
        assert!(
            e <= 1e-12 * want.abs().max(1.0),
            "{} at q {q}, u {u}: {got} vs OpenSim's {want}",
            r[0]
        );
        worst = worst.max(e);
    }
    eprintln!(
        "passive forces at {} states: worst |difference| {worst:.1e} N·m",
        rows.len()
    );
}

/// A passive force with a mechanical effect that is not modelled is an
/// error naming the element, never silently dropped; a bad limit force's
/// properties are errors naming the property.
#[test]
fn unmodelled_or_bad_passive_forces_are_errors() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let text = std::fs::read_to_string(data.join("gait10dof18musc/subject01.osim")).unwrap();
    let with = |xml: &str| {
        let end = text.find("</ForceSet>").unwrap();
        let k = text[..end].rfind("</objects>").unwrap();
        let mut t = text.clone();
        t.insert_str(k, xml);
        parse_osim(&t, "subject01.osim")
            .and_then(|o| to_model_file(&o, "subject01.osim"))
            .map_err(|e| e.to_string())
    };
    let e = with(r#"<ElasticFoundationForce name="contact"><transition_velocity>0.1</transition_velocity></ElasticFoundationForce>"#).unwrap_err();
    assert!(
        e.contains("ElasticFoundationForce") && e.contains("contact"),
        "{e}"
    );
    let e = with(r#"<CoordinateLimitForce name="lim"><coordinate>knee_angle_l</coordinate><upper_stiffness>0</upper_stiffness></CoordinateLimitForce>"#).unwrap_err();
    assert!(e.contains("lim") && e.contains("upper_stiffness"), "{e}");
    let e = with(r#"<SpringGeneralizedForce name="spr"><coordinate>knee_angle_l</coordinate><stiffness>x</stiffness></SpringGeneralizedForce>"#).unwrap_err();
    assert!(e.contains("spr") && e.contains("stiffness"), "{e}");
    let e = with(r#"<SpringGeneralizedForce name="spr"><coordinate>nope</coordinate></SpringGeneralizedForce>"#).unwrap();
    let err = wmido::biomech::kinematics::Skeleton::new(&e)
        .map_err(|e| e.to_string())
        .and_then(|sk| {
            wmido::biomech::dynamics::coordinate_forces(&e, &sk)
                .map(|_| ())
                .map_err(|e| e.to_string())
        })
        .unwrap_err();
    assert!(err.contains("spr") && err.contains("nope"), "{err}");
}

/// Inverse dynamics of the trial on the model with [`PASSIVE`] against
/// OpenSim's InverseDynamicsTool on the same model (muscles excluded, the
/// ground reactions, 6 Hz; every fifth frame committed): the passive
/// generalized forces count as OpenSim counts them.
#[test]
fn inverse_dynamics_with_passive_forces_matches_opensim() {
    use wmido::pipeline::inverse_dynamics::inverse_dynamics;
    let Some(data) = common::opensim_data() else {
        return;
    };
    let d = data.join("gait10dof18musc");
    let motion = read_motion(&d.join("subject01_walk_IK.mot")).unwrap();
    let loads = read_external_loads(&d.join("subject01_walk_grf.xml")).unwrap();
    let options = PrepareOptions {
        cutoff_hz: Some(6.0),
        derivatives: Derivatives::QuinticSpline,
        ..PrepareOptions::default()
    };
    let (names, want) = reference("passive_id.csv");
    let mut worst = [0.0f64; 2];
    for (w, passive) in worst.iter_mut().zip([true, false]) {
        let id =
            inverse_dynamics(&gait_model(&data, passive), &motion, &options, Some(&loads)).unwrap();
        let table = id.table();
        for (c, name) in names.iter().enumerate() {
            let j = table.labels.iter().position(|l| l == name).unwrap();
            let (mut se, mut n) = (0.0, 0);
            for (k, t) in id.time.iter().enumerate() {
                if let Some(r) = row_at(&want, *t) {
                    se += (id.moments[k][j] - r[c]).powi(2);
                    n += 1;
                }
            }
            assert_eq!(n, 31, "{name}: common frames");
            let rms = (se / n as f64).sqrt();
            if passive {
                eprintln!("passive ID {name}: RMS {rms:.2e}");
                assert!(rms <= 1e-2, "{name}: RMS {rms} N·m");
            }
            *w = w.max(rms);
        }
    }
    eprintln!(
        "ID with the passive forces: worst column RMS {:.2e} N·m; without them {:.2} N·m",
        worst[0], worst[1]
    );
    // the forces matter: leaving them out misses OpenSim's ID by far more
    assert!(worst[1] > 1.0, "without the passive forces: {}", worst[1]);
}

/// `wmido inverse-dynamics` on the .osim with [`PASSIVE`] (its skeleton
/// reading keeps the passive generalized forces) gives OpenSim's ID of
/// that model; `wmido solve` lists them in summary.json.
#[test]
fn cli_counts_passive_forces() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let d = data.join("gait10dof18musc");
    let dir = std::env::temp_dir().join(format!("wmido-so-gait-id-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut text = std::fs::read_to_string(d.join("subject01.osim")).unwrap();
    let end = text.find("</ForceSet>").unwrap();
    let k = text[..end].rfind("</objects>").unwrap();
    text.insert_str(k, PASSIVE);
    std::fs::write(dir.join("passive.osim"), text).unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
        .args([
            "inverse-dynamics",
            "--derivatives",
            "spline",
            "--external-loads",
        ])
        .arg(d.join("subject01_walk_grf.xml"))
        .arg("--model")
        .arg(dir.join("passive.osim"))
        .arg("--motion")
        .arg(d.join("subject01_walk_IK.mot"))
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let written = read_motion(&dir.join("out/inverse_dynamics.sto")).unwrap();
    // `wmido solve` on it says which passive forces it put on the
    // right-hand side
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
        .args(["solve", "--method", "so", "--criterion", "sumsq"])
        .args(["--muscle-model", "physiological", "--derivatives", "spline"])
        .args(["--plots", "off", "--quiet", "--external-loads"])
        .arg(d.join("subject01_walk_grf.xml"))
        .arg("--actuators")
        .arg(reference_dir().join("gait10dof_actuators.xml"))
        .arg("--model")
        .arg(dir.join("passive.osim"))
        .arg("--motion")
        .arg(d.join("subject01_walk_IK.mot"))
        .arg("--out")
        .arg(dir.join("so"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("so/summary.json")).unwrap())
            .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(summary["frames"], 151);
    assert_eq!(summary["infeasible_frames"], 0);
    assert_eq!(
        summary["coordinate_forces"],
        serde_json::json!([
            {"name": "AnkleLimitSpringDamper", "kind": "limit", "coordinate": "ankle_angle_r"},
            {"name": "knee_l_spring", "kind": "spring", "coordinate": "knee_angle_l"},
        ])
    );
    let (names, want) = reference("passive_id.csv");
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
        assert_eq!(n, 31, "{name}");
        let rms = (se / n as f64).sqrt();
        assert!(rms <= 1e-2, "{name}: RMS {rms} N·m");
    }
}
