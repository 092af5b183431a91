//! wmido's inverse dynamics against OpenSim's own (issue #16 items 5 and
//! 7a): generalized forces at random states of every model, with and
//! without external loads, OpenSim's interpolants of load data, and the
//! gait trial with its ground reactions.
//!
//! The references are computed by OpenSim 4.6 (`opensim/ref_inverse_dynamics.py`,
//! committed under `tests/opensim_ref/inverse_dynamics/`); the models stay
//! in `$WMIDO_OPENSIM_DATA` (default `../shared/opensim`), read as
//! skeletons (`read_osim_skeleton`: their muscles do not enter inverse
//! dynamics). The states feed OpenSim's `u` as the skeleton's speeds
//! (coordinate rates for custom joints, angular velocities for the
//! scapulothoracic joint's first three), locked coordinates unlocked as
//! OpenSim's solver takes them.

mod common;

use std::path::{Path, PathBuf};

use wmido::biomech::dynamics::{generalized_forces, AppliedLoads};
use wmido::biomech::kinematics::Skeleton;
use wmido::formats::external_loads::{load_curve, read_external_loads};
use wmido::formats::function::Function;
use wmido::formats::model::ModelFile;
use wmido::formats::motion::read_motion;
use wmido::formats::osim::{read_osim_skeleton, to_model_file};
use wmido::pipeline::inverse_dynamics::inverse_dynamics;
use wmido::pipeline::prepare::PrepareOptions;
use wmido::pipeline::smoothing::Derivatives;

fn reference(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref/inverse_dynamics")
        .join(name)
}

/// The data lines of a reference CSV (comments and the column line
/// skipped), split at commas.
fn rows(name: &str) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(reference(name)).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn model(data: &Path, rel: &str) -> ModelFile {
    let path = data.join(rel);
    let o = read_osim_skeleton(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
    to_model_file(&o, &path.display().to_string()).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// One state of a `<model>_states.csv`: its time, and per coordinate (in
/// the file's multibody-tree order) name, motion type, q, u, u̇ and
/// OpenSim's generalized force.
struct State {
    time: f64,
    coords: Vec<(String, String, [f64; 4])>,
}

fn states(name: &str) -> Vec<State> {
    let mut out: Vec<State> = Vec::new();
    for r in rows(name) {
        let s: usize = r[0].parse().unwrap();
        let v = |k: usize| r[k].parse::<f64>().unwrap();
        if out.len() == s {
            out.push(State {
                time: v(1),
                coords: Vec::new(),
            });
        }
        out[s]
            .coords
            .push((r[2].clone(), r[3].clone(), [v(4), v(5), v(6), v(7)]));
    }
    out
}

/// Feeds every state of `file` to wmido (q, q̇ = u, q̈ = u̇: the models'
/// CustomJoint speeds are coordinate rates) with the loads of `loads`,
/// and returns the largest error relative to the largest |τ| of that
/// state, after checking the coordinate order and the rotational ones.
fn check_states(data: &Path, rel: &str, file: &str, loads: Option<&Path>) -> f64 {
    let m = model(data, rel);
    let sk = Skeleton::new(&m).unwrap().unlocked();
    let gravity = m.model.gravity.value();
    let applied = loads.map(|l| AppliedLoads::new(&sk, &read_external_loads(l).unwrap()).unwrap());
    let mut worst = 0.0f64;
    for (k, st) in states(file).iter().enumerate() {
        let n = sk.n_q();
        assert_eq!(st.coords.len(), n, "{file}: coordinates");
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (name, _, [x, u, a, _]) in &st.coords {
            let i = sk
                .coordinate_index(name)
                .unwrap_or_else(|| panic!("{file}: {name}"));
            (q[i], qd[i], qdd[i]) = (*x, *u, *a);
        }
        let tau = generalized_forces(&sk, gravity, &q, &qd, &qdd, |s| {
            applied.as_ref().map_or_else(Vec::new, |a| a.at(st.time, s))
        })
        .unwrap();
        let scale = st.coords.iter().fold(1.0f64, |s, c| s.max(c.2[3].abs()));
        for (name, _, [.., want]) in &st.coords {
            let got = tau[sk.coordinate_index(name).unwrap()];
            let e = (got - want).abs() / scale;
            assert!(e < 1e-9, "{file} state {k} {name}: {got} vs OpenSim {want}");
            worst = worst.max(e);
        }
    }
    // the pipeline's order and labels are OpenSim's
    let id = inverse_dynamics(
        &m,
        &motion_of(&sk, 4),
        &PrepareOptions {
            cutoff_hz: None,
            ..PrepareOptions::default()
        },
        None,
    )
    .unwrap();
    let first = &states(file)[0];
    let names: Vec<&str> = first.coords.iter().map(|c| c.0.as_str()).collect();
    assert_eq!(
        id.coordinates, names,
        "{file}: multibody-tree order (OpenSim's u)"
    );
    for (c, r) in first.coords.iter().zip(&id.rotational) {
        assert_eq!(*r, c.1 == "rotational", "{file}: {} is {}", c.0, c.1);
    }
    eprintln!("{file}: largest error {worst:.1e} of the state's largest |τ|");
    worst
}

/// A still motion of `frames` frames at the default pose (for the
/// pipeline's order and labels only).
fn motion_of(sk: &Skeleton, frames: usize) -> wmido::formats::motion::Motion {
    wmido::formats::motion::Motion {
        names: sk.coordinate_names().to_vec(),
        time: (0..frames).map(|i| i as f64 * 0.01).collect(),
        values: vec![vec![0.0; frames]; sk.n_q()],
        in_degrees: false,
        labels_at: None,
    }
}

#[test]
fn arm26_random_states_match_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    check_states(&data, "arm26/arm26.osim", "arm26_states.csv", None);
}

/// Four ExternalForces on arm26 (a point in ground with the force and
/// torque in another body, a point in the body, a force at the origin in
/// another body's frame, a pure torque), natural cubic splines in time,
/// evaluated between and beyond the samples.
#[test]
fn arm26_external_loads_match_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let xml = reference("arm26_loads.xml");
    let loads = read_external_loads(&xml).unwrap();
    assert_eq!(loads.forces.len(), 4);
    assert!(loads.notes.is_empty(), "{:?}", loads.notes);
    check_states(
        &data,
        "arm26/arm26.osim",
        "arm26_loads_states.csv",
        Some(&xml),
    );
}

/// `wmido inverse-dynamics --external-loads`: the file it writes is the
/// pipeline's result with the loads (to its 11 printed digits), which
/// differs from the one without.
#[test]
fn cli_applies_external_loads() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let a = data.join("arm26");
    let xml = reference("arm26_loads.xml");
    let out = std::env::temp_dir().join(format!("wmido-id-loads-{}", std::process::id()));
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
        .args([
            "inverse-dynamics",
            "--derivatives",
            "spline",
            "--external-loads",
        ])
        .arg(&xml)
        .arg("--model")
        .arg(a.join("arm26.osim"))
        .arg("--motion")
        .arg(a.join("arm26_InverseKinematics.mot"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let written = read_motion(&out.join("inverse_dynamics.sto")).unwrap();
    std::fs::remove_dir_all(&out).ok();
    let m = model(&data, "arm26/arm26.osim");
    let motion = read_motion(&a.join("arm26_InverseKinematics.mot")).unwrap();
    let pre = PrepareOptions {
        derivatives: Derivatives::QuinticSpline,
        ..PrepareOptions::default()
    };
    let loads = read_external_loads(&xml).unwrap();
    let with = inverse_dynamics(&m, &motion, &pre, Some(&loads)).unwrap();
    let without = inverse_dynamics(&m, &motion, &pre, None).unwrap();
    assert_eq!(written.time.len(), with.time.len());
    let mut moved = 0.0f64;
    for (j, label) in with.table().labels.iter().enumerate() {
        let col = written.column(label).unwrap();
        for t in 0..with.time.len() {
            let (w, o) = (with.moments[t][j], without.moments[t][j]);
            assert!(
                (col[t] - w).abs() <= 1e-9 * w.abs().max(1.0),
                "{label} frame {t}"
            );
            moved = moved.max((w - o).abs());
        }
    }
    assert!(
        moved > 1.0,
        "the loads change the moments by {moved} N·m at most"
    );
    // `solve` takes them too (on its Newton–Euler rows: see
    // newton_euler_rows_carry_the_external_loads): every frame solved
    let solve = |loads: bool| -> f64 {
        let out =
            std::env::temp_dir().join(format!("wmido-so-loads-{loads}-{}", std::process::id()));
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"));
        cmd.args([
            "solve",
            "--method",
            "so",
            "--criterion",
            "sumsq",
            "--muscle-model",
            "ideal",
        ])
        .args([
            "--derivatives",
            "spline",
            "--reserves",
            "100",
            "--quiet",
            "--model",
        ])
        .arg(a.join("arm26.osim"))
        .arg("--motion")
        .arg(a.join("arm26_InverseKinematics.mot"))
        .arg("--out")
        .arg(&out);
        if loads {
            cmd.arg("--external-loads").arg(&xml);
        }
        let run = cmd.output().unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        std::fs::remove_dir_all(&out).ok();
        assert_eq!(
            (s["frames"].as_u64(), s["infeasible_frames"].as_u64()),
            (Some(121), Some(0))
        );
        s["total_cost"].as_f64().unwrap()
    };
    let (with, without) = (solve(true), solve(false));
    assert!(
        with > 2.0 * without,
        "cost {with} with the loads, {without} without"
    );
}

/// `solve`'s equations carry the loads, checked by another route than the
/// partial velocities: arm26's Newton–Euler rows (muscles, ideal, and a
/// 1 N·m reserve pair about each hinge) with the loads on their right-hand
/// side, solved for the reactions and the reserves' moments (square: five
/// reactions and one moment per hinge), give the inverse dynamics with the
/// loads at every frame.
#[test]
fn newton_euler_rows_carry_the_external_loads() {
    use wmido::biomech::assembly::ForceModel;
    use wmido::formats::spool::Storage;
    use wmido::pipeline::prepare::FrameStream;
    let Some(data) = common::opensim_data() else {
        return;
    };
    let a = data.join("arm26");
    let path = a.join("arm26.osim");
    let full = to_model_file(
        &wmido::formats::osim::read_osim(&path).unwrap(),
        &path.display().to_string(),
    )
    .unwrap();
    let motion = read_motion(&a.join("arm26_InverseKinematics.mot")).unwrap();
    let loads = read_external_loads(&reference("arm26_loads.xml")).unwrap();
    let pre = PrepareOptions {
        derivatives: Derivatives::QuinticSpline,
        ..PrepareOptions::default()
    };
    let id = inverse_dynamics(&full, &motion, &pre, Some(&loads)).unwrap();
    let with_reserves = PrepareOptions {
        reserves: Some(1.0),
        force_model: ForceModel::Ideal,
        ..pre
    };
    let (problem, stream) =
        FrameStream::new(&full, motion.rows(), &with_reserves, Storage::MEMORY).unwrap();
    let mut stream = stream.with_external_loads(&loads).unwrap();
    let (m, nr, na) = (
        problem.dims.equations,
        problem.dims.reactions,
        problem.dims.bundles,
    );
    let muscles = na - problem.reserve_columns;
    let nt = id.coordinates.len();
    assert_eq!(nr + nt, m);
    let (mut t, mut worst) = (0, 0.0f64);
    while let Some((time, f)) = stream.next_frame().unwrap() {
        let n = nr + na;
        let mut mat = nalgebra::DMatrix::<f64>::zeros(m, m);
        for r in 0..m {
            for c in 0..nr {
                mat[(r, c)] = f.eom_mat[r * n + c];
            }
            for j in 0..nt {
                mat[(r, nr + j)] = f.eom_mat[r * n + nr + muscles + 2 * j];
            }
        }
        let x = mat
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&f.eom_rhs))
            .unwrap();
        assert_eq!(time, id.time[t]);
        for j in 0..nt {
            let e = (x[nr + j] - id.moments[t][j]).abs();
            assert!(
                e < 1e-9 * id.moments[t][j].abs().max(1.0),
                "frame {t} {}: {} vs {}",
                id.coordinates[j],
                x[nr + j],
                id.moments[t][j]
            );
            worst = worst.max(e);
        }
        t += 1;
    }
    assert_eq!(t, id.time.len());
    eprintln!("Newton–Euler with loads vs inverse dynamics: {worst:.1e} N·m at most");
}

/// OpenSim's GCVSpline(3) (error variance 0) and PiecewiseLinearFunction,
/// inside and beyond the samples, against [`load_curve`]'s functions.
#[test]
fn load_curves_match_opensims_functions() {
    let x = [0.0, 0.1, 0.25, 0.3, 0.45, 0.6, 0.7];
    let y = [1.0, 2.5, -0.5, 0.3, 4.0, 3.5, -1.0];
    let mut seen = 0;
    for r in rows("functions.csv") {
        let n = match r[0].as_str() {
            "gcv3" => 7,
            s => s.trim_start_matches("piecewise_linear_").parse().unwrap(),
        };
        let t: f64 = r[1].parse().unwrap();
        let (v, d): (f64, f64) = (r[2].parse().unwrap(), r[3].parse().unwrap());
        let c = if r[0] == "gcv3" {
            load_curve(&x, &y).unwrap()
        } else {
            Function::piecewise_linear(x[..n].to_vec(), y[..n].to_vec()).unwrap()
        };
        // what ExternalForce makes of n samples
        let made = load_curve(&x[..n], &y[..n]).unwrap();
        assert_eq!(n < 4, matches!(made, Function::PiecewiseLinear(_)));
        assert_eq!(n >= 4, matches!(made, Function::GcvSpline(_)));
        let [ov, od, _] = c.eval(t);
        assert!(
            (ov - v).abs() < 1e-12 * v.abs().max(1.0),
            "{r:?}: value {ov}"
        );
        // at an inner knot a piecewise-linear slope is one-sided, and
        // OpenSim's side varies (the left one at 0.25, the right at 0.1)
        let kink = r[0] != "gcv3" && x[1..n - 1].contains(&t);
        if !kink {
            assert!(
                (od - d).abs() < 1e-10 * d.abs().max(1.0),
                "{r:?}: slope {od}"
            );
        }
        seen += 1;
    }
    assert_eq!(seen, 4 * 26);
}

#[test]
fn thoracoscapular_random_states_match_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    check_states(
        &data,
        "thoracoscapular/ThoracoscapularShoulderModel.osim",
        "thoracoscapular_states.csv",
        None,
    );
}

#[test]
fn gait10dof18musc_random_states_match_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    check_states(
        &data,
        "gait10dof18musc/subject01.osim",
        "gait10dof18musc_states.csv",
        None,
    );
}

#[test]
fn rajagopal_random_states_match_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    check_states(
        &data,
        "rajagopal/Rajagopal2016.osim",
        "rajagopal_states.csv",
        None,
    );
}

/// The gait trial as OpenSim's InverseDynamicsTool runs it
/// (walk_Setup_ID.xml: 6 Hz, the ground reactions of subject01_walk_grf.xml,
/// muscles excluded) against the committed subject01_walk_ID.sto, which
/// opensim/ref_inverse_dynamics.py reproduces to 1e-4 (gait_walk_check.csv).
#[test]
fn gait_trial_with_ground_reactions_matches_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let d = data.join("gait10dof18musc");
    let m = model(&data, "gait10dof18musc/subject01.osim");
    let motion = read_motion(&d.join("subject01_walk_IK.mot")).unwrap();
    let loads = read_external_loads(&d.join("subject01_walk_grf.xml")).unwrap();
    let id = inverse_dynamics(
        &m,
        &motion,
        &PrepareOptions {
            cutoff_hz: Some(6.0),
            derivatives: Derivatives::QuinticSpline,
            ..PrepareOptions::default()
        },
        Some(&loads),
    )
    .unwrap();
    let reference = read_motion(&d.join("subject01_walk_ID.sto")).unwrap();
    let table = id.table();
    // OpenSim 4.6's order (the committed file, from an older OpenSim, has
    // them depth-first: compared by name)
    assert_eq!(
        table.labels,
        [
            "pelvis_tilt_moment",
            "pelvis_tx_force",
            "pelvis_ty_force",
            "hip_flexion_r_moment",
            "hip_flexion_l_moment",
            "lumbar_extension_moment",
            "knee_angle_r_moment",
            "knee_angle_l_moment",
            "ankle_angle_r_moment",
            "ankle_angle_l_moment"
        ]
    );
    for (j, label) in table.labels.iter().enumerate() {
        let want = reference
            .column(label)
            .unwrap_or_else(|| panic!("{label} not in OpenSim's"));
        assert_eq!(id.time.len(), want.len(), "{label}: rows");
        let se: f64 = (0..want.len())
            .map(|t| (id.moments[t][j] - want[t]).powi(2))
            .sum();
        let rms = (se / want.len() as f64).sqrt();
        eprintln!("{label}: RMS {rms:.2e}");
        assert!(rms <= 1e-2, "{label}: RMS {rms} N·m");
    }
}
