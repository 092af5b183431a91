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
//!   those poses under `ForceModel::Physiological` and `ForceModel::Hill`.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use wmido::biomech::assembly::{Assembler, ForceModel};
use wmido::biomech::millard::{factors, rigid_tendon_state, MillardCurves};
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
