//! DeGrooteFregly2016Muscle against OpenSim 4.6 itself
//! (`opensim/ref_degroote.py`, files under `tests/opensim_ref/degroote/`):
//! its curves at several width scales and passive strains, the
//! rigid-tendon forces per unit activation of gait10dof18musc's muscles
//! converted by OpenSim's `replaceMuscles` at six poses (from OpenSim's
//! muscle-tendon lengths and speeds), and, end to end, the bundle forces
//! from wmido's own paths of the model with its muscles renamed
//! `DeGrooteFregly2016Muscle`.

mod common;

use std::path::Path;

use wmido::biomech::assembly::{Assembler, ForceModel};
use wmido::biomech::degroote::{
    active_force_length, factors, force_velocity, passive_force_length,
};
use wmido::formats::model::DeGrooteShape;
use wmido::formats::osim::{parse_osim, read_osim, to_model_file};

#[test]
fn curves_match_opensim() {
    let rows = common::reference_rows("degroote", "curves.csv");
    assert!(rows.len() > 500);
    let mut worst = 0.0f64;
    for r in &rows {
        let shape = DeGrooteShape {
            active_force_width_scale: common::num(&r[0]),
            passive_fiber_strain_at_one_norm_force: common::num(&r[1]),
            ..DeGrooteShape::default()
        };
        let x = common::num(&r[3]);
        let curve = r[2].clone();
        let h = |x: f64| match curve.as_str() {
            "active" => active_force_length(&shape, x),
            "passive" => passive_force_length(&shape, x),
            "velocity" => force_velocity(x),
            other => panic!("curve {other}"),
        };
        let ours = h(x);
        let e = common::err(ours, common::num(&r[4]));
        worst = worst.max(e);
        assert!(e <= 1e-13, "{r:?}: ours {ours}");
        // the derivatives OpenSim gives: against a central difference of
        // our values (the curves are OpenSim's closed forms)
        if !r[5].is_empty() {
            let d = (h(x + 1e-6) - h(x - 1e-6)) / 2e-6;
            assert!(
                common::err(d, common::num(&r[5])) <= 1e-7,
                "{r:?}: slope {d}"
            );
        }
    }
    eprintln!("largest value error {worst:e}");
}

#[test]
fn rigid_tendon_forces_match_opensim() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let o = read_osim(&dir.join("gait10dof18musc/subject01.osim")).unwrap();
    let rows = common::reference_rows("degroote", "forces.csv");
    assert_eq!(rows.len(), 6 * 18);
    let mut worst = [0.0f64; 3];
    for r in &rows {
        let m = o.muscles.iter().find(|m| m.name == r[0]).unwrap();
        let shape = DeGrooteShape {
            passive_fiber_strain_at_one_norm_force: common::num(&r[4]),
            max_contraction_velocity: m.max_contraction_velocity,
            ..DeGrooteShape::default()
        };
        let p = [
            m.max_isometric_force,
            m.optimal_fiber_length,
            m.tendon_slack_length,
            m.pennation_angle_at_optimal,
        ];
        let (l_mt, v_mt) = (common::num(&r[2]), common::num(&r[3]));
        let so = factors(&shape, p, l_mt, v_mt, true);
        let hill = factors(&shape, p, l_mt, v_mt, false);
        for (k, (ours, theirs)) in [so.active, hill.active, hill.passive]
            .into_iter()
            .zip([common::num(&r[5]), common::num(&r[6]), common::num(&r[7])])
            .enumerate()
        {
            let e = (ours - theirs).abs() / p[0];
            worst[k] = worst[k].max(e);
            assert!(
                e <= 1e-12,
                "{} pose {} column {}: ours {ours}, OpenSim {theirs}",
                r[0],
                r[1],
                k + 6
            );
        }
    }
    eprintln!("largest errors per F0 (so, active, passive): {worst:?}");
}

#[test]
fn bundle_forces_from_our_paths_match_opensim() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let text = std::fs::read_to_string(dir.join("gait10dof18musc/subject01.osim")).unwrap();
    let text = text.replace("Millard2012EquilibriumMuscle", "DeGrooteFregly2016Muscle");
    let o = parse_osim(&text, "gait.osim").unwrap();
    let model = to_model_file(&o, "gait.osim").unwrap();
    let poses: Vec<_> = {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/opensim_ref/millard/poses.csv");
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("gait10dof18musc,"))
            .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>())
            .collect()
    };
    let forces = common::reference_rows("degroote", "forces.csv");
    let mut worst = 0.0f64;
    for (force_model, col) in [(ForceModel::Physiological, 5), (ForceModel::Hill, 6)] {
        let asm = Assembler::new(&model, Default::default())
            .unwrap()
            .with_force_model(force_model);
        let names = asm.skeleton().coordinate_names().to_vec();
        for pose in 0..6 {
            let at = |c: usize| -> Vec<f64> {
                names
                    .iter()
                    .map(|n| {
                        let r = poses
                            .iter()
                            .find(|r| common::num(&r[1]) as usize == pose && &r[2] == n)
                            .unwrap();
                        common::num(&r[c])
                    })
                    .collect()
            };
            let (q, qd) = (at(3), at(4));
            let f = asm.frame(&q, &qd, &vec![0.0; q.len()]).unwrap();
            for (i, m) in o.muscles.iter().enumerate() {
                let r = forces
                    .iter()
                    .find(|r| r[0] == m.name && common::num(&r[1]) as usize == pose)
                    .unwrap();
                let e = (f.active_force[i] - common::num(&r[col])).abs() / m.max_isometric_force;
                worst = worst.max(e);
                assert!(
                    e < 1e-9,
                    "{force_model:?} pose {pose} {}: ours {}, OpenSim {}",
                    m.name,
                    f.active_force[i],
                    r[col]
                );
            }
        }
    }
    eprintln!("largest active error per F0 {worst:e}");
}
