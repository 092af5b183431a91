//! Millard2012EquilibriumMuscle against OpenSim 4.6 itself
//! (`opensim/ref_millard.py`, files under `tests/opensim_ref/millard/`):
//! - every curve (value and first derivative) of the muscles in
//!   `curves.csv` (gait10dof18musc, thoracoscapular, Rajagopal2016), built
//!   from the `.osim` as wmido reads it, and of the two
//!   synthetic muscles, built from the properties the script sets;
//! - the rigid-tendon forces per unit activation of every muscle of
//!   gait10dof18musc and the thoracoscapular model at six poses, from
//!   OpenSim's muscle-tendon length and speed: static optimization's
//!   `calcInextensibleTendonActiveFiberForce` and the active and passive
//!   elastic fibre forces along the tendon of a rigid-tendon muscle;
//! - end to end, gait10dof18musc's bundle forces from wmido's own paths at
//!   those poses under `ForceModel::Physiological` and `ForceModel::Hill`;
//! - compliant tendons in static equilibrium (`--tendon equilibrium`,
//!   `opensim/ref_millard_equilibrium.py`: OpenSim's `equilibrateMuscles`):
//!   fibre, pennation, tendon and tendon force, then bundle forces from
//!   wmido's own paths, then the CLI.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use wmido::biomech::assembly::{Assembler, ForceModel};
use wmido::biomech::millard::{equilibrium_state, factors, rigid_tendon_state, MillardCurves};
use wmido::formats::model::{
    MillardActive, MillardFiber, MillardShape, MillardTendon, MillardVelocity,
};
use wmido::formats::osim::{read_osim, read_osim_skeleton, to_model_file, OsimMuscle};

const MODELS: [(&str, &str); 2] = [
    ("gait10dof18musc", "gait10dof18musc/subject01.osim"),
    (
        "thoracoscapular",
        "thoracoscapular/ThoracoscapularShoulderModel.osim",
    ),
];

/// The synthetic muscles of `ref_millard.py` (`SYNTHETIC`): a default
/// Millard2012EquilibriumMuscle with these properties set.
fn synthetic(case: &str) -> MillardShape {
    match case {
        "classic" => MillardShape {
            fiber_damping: 0.0,
            ignore_tendon_compliance: false,
            ..MillardShape::default()
        },
        "custom" => MillardShape {
            fiber_damping: 0.05,
            ignore_tendon_compliance: false,
            active_force_length: MillardActive {
                min_norm_active_fiber_length: 0.5,
                transition_norm_fiber_length: 0.8,
                max_norm_active_fiber_length: 1.7,
                shallow_ascending_slope: 0.6,
                minimum_value: 0.05,
            },
            force_velocity: MillardVelocity {
                concentric_slope_at_vmax: 0.1,
                concentric_slope_near_vmax: 0.3,
                isometric_slope: 4.0,
                eccentric_slope_at_vmax: 0.05,
                eccentric_slope_near_vmax: 0.2,
                max_eccentric_velocity_force_multiplier: 1.6,
                concentric_curviness: 0.4,
                eccentric_curviness: 0.7,
            },
            fiber_force_length: MillardFiber {
                strain_at_zero_force: 0.05,
                strain_at_one_norm_force: 0.6,
                stiffness_at_low_force: Some(0.3),
                stiffness_at_one_norm_force: Some(4.0),
                curviness: Some(0.6),
            },
            tendon_force_length: MillardTendon {
                strain_at_one_norm_force: 0.04,
                stiffness_at_one_norm_force: Some(40.0),
                norm_force_at_toe_end: Some(0.6),
                curviness: Some(0.4),
            },
            ..MillardShape::default()
        },
        _ => panic!("unknown synthetic case {case}"),
    }
}

/// Every muscle of both models as wmido reads it, by (model, name).
fn muscles(dir: &Path) -> BTreeMap<(String, String), OsimMuscle> {
    let mut out = BTreeMap::new();
    for (model, file) in MODELS
        .into_iter()
        .chain([("rajagopal", "rajagopal/Rajagopal2016.osim")])
    {
        // the skeleton reader: the muscles as read_osim reads them, the
        // thoracoscapular PointConstraint left out
        let o = read_osim_skeleton(&dir.join(file)).unwrap();
        for m in o.muscles {
            out.insert((model.to_string(), m.name.clone()), m);
        }
    }
    out
}

#[test]
fn curves_match_opensim() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let muscles = muscles(&dir);
    let mut worst = BTreeMap::<String, (f64, f64)>::new();
    let rows = common::reference_rows("millard", "curves.csv");
    assert!(rows.len() > 1000);
    for r in &rows {
        let shape = if r[0] == "synthetic" {
            synthetic(&r[1])
        } else {
            muscles[&(r[0].clone(), r[1].clone())].millard.unwrap()
        };
        let c = MillardCurves::new(&shape).unwrap();
        let curve = match r[2].as_str() {
            "active" => &c.active,
            "velocity" => &c.velocity,
            "fiber" => &c.fiber,
            "tendon" => &c.tendon,
            other => panic!("curve {other}"),
        };
        let x = common::num(&r[3]);
        let [v, d] = curve.eval(x);
        let (ev, ed) = (
            common::err(v, common::num(&r[4])),
            common::err(d, common::num(&r[5])),
        );
        let w = worst.entry(r[2].clone()).or_default();
        w.0 = w.0.max(ev);
        w.1 = w.1.max(ed);
        assert!(
            ev <= 1e-12 && ed <= 1e-12,
            "{} {} {} at {x}: ours {v}, {d}; OpenSim {}, {}",
            r[0],
            r[1],
            r[2],
            r[4],
            r[5]
        );
    }
    eprintln!("largest errors (value, d1): {worst:?}");
}

#[test]
fn rigid_tendon_forces_match_opensim() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let muscles = muscles(&dir);
    let rows = common::reference_rows("millard", "forces.csv");
    assert_eq!(rows.len(), 6 * (18 + 33));
    let mut worst = [0.0f64; 3];
    let mut nonzero = [0usize; 3];
    for r in &rows {
        let m = &muscles[&(r[0].clone(), r[1].clone())];
        let shape = m.millard.unwrap();
        let c = MillardCurves::new(&shape).unwrap();
        let fibre = rigid_tendon_state(
            &shape,
            m.optimal_fiber_length,
            m.tendon_slack_length,
            m.pennation_angle_at_optimal,
            common::num(&r[3]),
            common::num(&r[4]),
        )
        .unwrap();
        let so = factors(&c, m.max_isometric_force, &fibre, true);
        let hill = factors(&c, m.max_isometric_force, &fibre, false);
        for (k, (ours, theirs)) in [so.active, hill.active, hill.passive]
            .into_iter()
            .zip([common::num(&r[5]), common::num(&r[6]), common::num(&r[7])])
            .enumerate()
        {
            let e = (ours - theirs).abs() / m.max_isometric_force;
            worst[k] = worst[k].max(e);
            nonzero[k] += usize::from(theirs != 0.0);
            assert!(
                e <= 1e-12,
                "{} {} pose {} column {}: ours {ours}, OpenSim {theirs}",
                r[0],
                r[1],
                r[2],
                k + 5
            );
        }
    }
    // the poses reach every part of the curves that matters: most forces
    // are not zero
    assert!(nonzero.iter().all(|&n| n > 150), "{nonzero:?}");
    eprintln!("largest errors per F0 (so, active, passive): {worst:?}, non-zero {nonzero:?}");
}

#[test]
fn gait_bundle_forces_from_our_paths_match_opensim() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let path = dir.join(MODELS[0].1);
    let o = read_osim(&path).unwrap();
    let model = to_model_file(&o, &path.display().to_string()).unwrap();
    let poses = common::reference_rows("millard", "poses.csv");
    let forces: Vec<_> = common::reference_rows("millard", "forces.csv")
        .into_iter()
        .filter(|r| r[0] == MODELS[0].0)
        .collect();
    let mut worst = [0.0f64; 3];
    for (force_model, columns) in [
        (ForceModel::Physiological, [5, 0]),
        (ForceModel::Hill, [6, 7]),
    ] {
        let asm = Assembler::new(&model, Default::default())
            .unwrap()
            .with_force_model(force_model);
        let names = asm.skeleton().coordinate_names().to_vec();
        for pose in 0..6 {
            let at = |col: usize| -> Vec<f64> {
                names
                    .iter()
                    .map(|n| {
                        let r = poses
                            .iter()
                            .find(|r| {
                                r[0] == MODELS[0].0
                                    && common::num(&r[1]) as usize == pose
                                    && &r[2] == n
                            })
                            .unwrap_or_else(|| panic!("no coordinate {n} in poses.csv"));
                        common::num(&r[col])
                    })
                    .collect()
            };
            let (q, qd) = (at(3), at(4));
            let f = asm.frame(&q, &qd, &vec![0.0; q.len()]).unwrap();
            let rows: Vec<_> = forces
                .iter()
                .filter(|r| common::num(&r[2]) as usize == pose)
                .collect();
            assert_eq!(rows.len(), f.active_force.len());
            for (i, r) in rows.iter().enumerate() {
                let f0 = o.muscles[i].max_isometric_force;
                assert_eq!(o.muscles[i].name, r[1]);
                let l = (f.lengths[i] - common::num(&r[3])).abs();
                worst[0] = worst[0].max(l);
                let active = (f.active_force[i] - common::num(&r[columns[0]])).abs() / f0;
                let passive = if columns[1] == 0 {
                    f.passive_force[i].abs() / f0
                } else {
                    (f.passive_force[i] - common::num(&r[columns[1]])).abs() / f0
                };
                worst[1] = worst[1].max(active);
                worst[2] = worst[2].max(passive);
                assert!(
                    l < 1e-12 && active < 1e-9 && passive < 1e-9,
                    "{force_model:?} pose {pose} {}: length {} vs {}, active {} vs {}, passive {}",
                    r[1],
                    f.lengths[i],
                    r[3],
                    f.active_force[i],
                    r[columns[0]],
                    f.passive_force[i]
                );
            }
        }
    }
    eprintln!(
        "largest: length {} m, active {} and passive {} per F0",
        worst[0], worst[1], worst[2]
    );
}

#[test]
fn refused_curves_and_unmodelled_classes_are_named() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let path = dir.join(MODELS[0].1);
    let text = std::fs::read_to_string(&path).unwrap();
    let frame = |text: &str, force_model: ForceModel| {
        let o = wmido::formats::osim::parse_osim(text, "gait.osim").unwrap();
        let model = to_model_file(&o, "gait.osim").unwrap();
        let asm = Assembler::new(&model, Default::default())
            .unwrap()
            .with_force_model(force_model);
        let n = asm.skeleton().n_q();
        asm.frame(&vec![0.0; n], &vec![0.0; n], &vec![0.0; n])
            .map(|_| ())
    };
    assert!(frame(&text, ForceModel::Physiological).is_ok());
    // an isometric slope OpenSim refuses (it must exceed 1), on hamstrings_r
    let bad = text.replacen(
        "<isometric_slope>5</isometric_slope>",
        "<isometric_slope>0.5</isometric_slope>",
        1,
    );
    let e = frame(&bad, ForceModel::Hill).unwrap_err().to_string();
    assert!(
        e.contains("hamstrings_r")
            && e.contains("ForceVelocityCurve")
            && e.contains("isometric_slope"),
        "{e}"
    );
    // the ideal force model needs no curves
    assert!(frame(&bad, ForceModel::Ideal).is_ok());
    // a class whose force is not modelled is still refused by name
    let other = text.replace("Millard2012EquilibriumMuscle", "RigidTendonMuscle");
    let e = frame(&other, ForceModel::Physiological)
        .unwrap_err()
        .to_string();
    assert!(e.contains("RigidTendonMuscle"), "{e}");
    assert!(frame(&other, ForceModel::Ideal).is_ok());
}

/// A compliant tendon in static equilibrium (`--tendon equilibrium`,
/// issue #17 item 1): every Millard muscle with a compliant tendon of the
/// thoracoscapular model and Rajagopal2016 at five poses and three
/// activations (`ref_millard_equilibrium.py`: OpenSim's
/// `equilibrateMuscles` at zero speed), from OpenSim's musculotendon
/// length: fibre length, pennation, tendon length and tendon force.
#[test]
fn compliant_tendon_equilibrium_matches_opensim() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let muscles = muscles(&dir);
    let rows = common::reference_rows("millard_equilibrium", "equilibrium.csv");
    // 16 thoracoscapular and 46 Rajagopal muscles, 5 poses, 3 activations
    assert_eq!(rows.len(), (16 + 46) * 5 * 3);
    let mut worst = [0.0f64; 4];
    let mut stretched = 0;
    for r in &rows {
        let m = &muscles[&(r[0].clone(), r[1].clone())];
        let shape = m.millard.unwrap();
        assert!(!shape.ignore_tendon_compliance);
        let c = MillardCurves::new(&shape).unwrap();
        let (a, l_mt) = (common::num(&r[3]), common::num(&r[4]));
        let f = equilibrium_state(
            &shape,
            &c,
            m.optimal_fiber_length,
            m.tendon_slack_length,
            m.pennation_angle_at_optimal,
            l_mt,
            0.0,
            a,
        )
        .unwrap();
        let l_t = l_mt - f.l_m * f.cos_alpha;
        let f_t = m.max_isometric_force * c.tendon.eval(l_t / m.tendon_slack_length)[0];
        let theirs = [5, 6, 7, 8].map(|k| common::num(&r[k]));
        // lengths in m, the angle in rad, the force per F0
        let errors = [
            (f.l_m - theirs[0]).abs(),
            (f.cos_alpha.acos() - theirs[1]).abs(),
            (l_t - theirs[2]).abs(),
            (f_t - theirs[3]).abs() / m.max_isometric_force,
        ];
        for (w, e) in worst.iter_mut().zip(errors) {
            *w = w.max(e);
        }
        stretched += usize::from(l_t > m.tendon_slack_length * (1.0 + 1e-3));
        // OpenSim's equilibrium stops at a force residual of 1e-8 F0
        // (computeInitialFiberEquilibrium); wmido's bisection runs to the
        // last bit. In a tendon's toe region (semimem_r: a 17.6 mm fibre at
        // 80° pennation) that force tolerance is 1e-6 m of tendon.
        assert!(
            errors[0] <= 1e-6 && errors[1] <= 1e-4 && errors[2] <= 1e-5 && errors[3] <= 2e-8,
            "{} {} pose {} a = {a}: ours l_m {}, α {}, l_t {l_t}, f_t {f_t}; OpenSim {:?} ({errors:?})",
            r[0],
            r[1],
            r[2],
            f.l_m,
            f.cos_alpha.acos(),
            theirs
        );
    }
    // the tendons are stretched (the case differs from a rigid tendon)
    assert!(stretched > rows.len() / 2, "{stretched} of {}", rows.len());
    eprintln!(
        "largest errors (l_m m, α rad, l_t m, f_t per F0): {worst:?}; {stretched} of {} tendons stretched",
        rows.len()
    );
}

/// End to end with wmido's own paths: under `Tendon::Equilibrium` and the
/// hill model, a compliant Millard bundle's force at its
/// `default_activation`, `a·active + passive` at zero speed, is OpenSim's
/// tendon force in equilibrium at that activation (the thoracoscapular
/// model and Rajagopal2016 at the poses of `equilibrium.csv`: the default
/// pose and references.py's combined poses, whose coordinates are the
/// first and the last four frames of each model's `coordinates.csv`); the
/// rigid bundles keep their rigid-tendon force.
#[test]
fn equilibrium_bundle_forces_from_our_paths_match_opensim() {
    use wmido::biomech::assembly::Tendon;
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let reference = common::reference_rows("millard_equilibrium", "equilibrium.csv");
    let mut worst = 0.0f64;
    let mut checked = 0;
    for (name, file) in [
        ("thoracoscapular", MODELS[1].1),
        ("rajagopal", "rajagopal/Rajagopal2016.osim"),
    ] {
        let path = dir.join(file);
        let o = read_osim(&path).unwrap();
        let model = to_model_file(&o, &path.display().to_string()).unwrap();
        let asm = Assembler::new(&model, Default::default())
            .unwrap()
            .with_force_model(ForceModel::Hill)
            .with_tendon(Tendon::Equilibrium);
        let rigid = Assembler::new(&model, Default::default())
            .unwrap()
            .with_force_model(ForceModel::Hill);
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/opensim_ref")
                .join(name)
                .join("coordinates.csv"),
        )
        .unwrap();
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let labels: Vec<&str> = lines.next().unwrap().split(',').collect();
        let frames: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(common::num).collect())
            .collect();
        let poses: Vec<&Vec<f64>> = std::iter::once(&frames[0])
            .chain(&frames[frames.len() - 4..])
            .collect();
        let names = asm.skeleton().coordinate_names().to_vec();
        for (p, frame) in poses.iter().enumerate() {
            let q: Vec<f64> = names
                .iter()
                .map(|n| frame[labels.iter().position(|l| l == n).unwrap()])
                .collect();
            let zero = vec![0.0; q.len()];
            let f = asm.frame(&q, &zero, &zero).unwrap();
            let r = rigid.frame(&q, &zero, &zero).unwrap();
            for (i, m) in o.muscles.iter().enumerate() {
                let shape = m.millard.unwrap();
                if shape.ignore_tendon_compliance {
                    assert_eq!(
                        (f.active_force[i], f.passive_force[i]),
                        (r.active_force[i], r.passive_force[i]),
                        "{name} {}",
                        m.name
                    );
                    continue;
                }
                let row = reference
                    .iter()
                    .find(|row| {
                        row[0] == name
                            && row[1] == m.name
                            && row[2] == p.to_string()
                            && common::num(&row[3]) == shape.default_activation
                    })
                    .unwrap_or_else(|| panic!("{name} {} pose {p}", m.name));
                let ours = shape.default_activation * f.active_force[i] + f.passive_force[i];
                let e = (ours - common::num(&row[8])).abs() / m.max_isometric_force;
                worst = worst.max(e);
                checked += 1;
                assert!(
                    e <= 2e-8,
                    "{name} {} pose {p}: ours {ours} N, OpenSim {} N",
                    m.name,
                    row[8]
                );
            }
        }
    }
    assert_eq!(checked, (16 + 46) * 5);
    eprintln!("{checked} bundle forces, largest error {worst:e} F0");
}

/// `wmido solve --tendon equilibrium` end to end on the thoracoscapular
/// abduction (SO, hill model): the run says which tendons were in
/// equilibrium (the 16 compliant ones) in its line and summary.json,
/// solves every frame, and its forces differ from the rigid run's.
#[test]
fn tendon_equilibrium_runs_and_says_so() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let motion = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref/thoracoscapular_motions/abduction.csv");
    let work = std::env::temp_dir().join(format!("wmido-tendon-{}", std::process::id()));
    let run = |tendon: &str| {
        let out = work.join(tendon);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
            .args([
                "solve",
                "--method",
                "so",
                "--criterion",
                "sumsq",
                "--reserves",
                "100",
            ])
            .args(["--plots", "off", "--tendon", tendon, "--model"])
            .arg(dir.join(MODELS[1].1))
            .arg("--motion")
            .arg(&motion)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let forces = std::fs::read_to_string(out.join("muscle_forces.csv")).unwrap();
        let rows: Vec<Vec<f64>> = forces
            .lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(|l| l.split(',').map(common::num).collect())
            .collect();
        (String::from_utf8(o.stdout).unwrap(), json, rows)
    };
    let (line, json, equilibrium) = run("equilibrium");
    assert!(
        line.contains("; 33 bundles (hill, millard2012 33; 16 tendons in equilibrium, 17 rigid, passive force;"),
        "{line}"
    );
    assert_eq!(json["tendon"], "equilibrium");
    assert_eq!(json["muscles"]["equilibrium_tendons"], 16);
    assert_eq!(
        (json["frames"].as_u64(), json["infeasible_frames"].as_u64()),
        (Some(201), Some(0))
    );
    let (line, json, rigid) = run("rigid");
    assert!(
        line.contains("; 33 bundles (hill, millard2012 33; rigid tendon, passive force;"),
        "{line}"
    );
    assert_eq!(json["muscles"]["equilibrium_tendons"], 0);
    let largest = equilibrium
        .iter()
        .zip(&rigid)
        .flat_map(|(a, b)| a.iter().zip(b).skip(1).map(|(x, y)| (x - y).abs()))
        .fold(0.0f64, f64::max);
    assert!(
        largest > 1.0,
        "equilibrium and rigid forces differ by {largest} N at most"
    );
    eprintln!("largest force difference equilibrium vs rigid: {largest:.1} N");
    std::fs::remove_dir_all(&work).unwrap();
}
