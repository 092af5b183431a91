//! OpenSim's static optimization and glenohumeral joint reaction on the
//! thoracoscapular shoulder model (issue #17): wmido's SO (`Σ a²` over
//! muscles and reserves, physiological force model, rigid tendons) along
//! the generated abduction and flexion, with the reserve actuator file
//! `opensim_ref/so_thoracoscapular/thoracoscapular_reserves.xml`, against
//! OpenSim 4.6's StaticOptimization on the same model, motions and file
//! (`opensim/ref_so_thoracoscapular.py`), at OpenSim's own test tolerances
//! (per column RMS <= 0.025 activation, <= 4 N or N·m) over the frames
//! where OpenSim's SO meets its constraints; and the GlenoHumeral reaction
//! given OpenSim's SO forces against OpenSim's JointReaction fed the same
//! forces (1e-3 of |F| at every frame).
//!
//! OpenSim is given the motion as states with the speeds the
//! ScapulothoracicJoint's mobilizer has (`u = N⁻¹ q̇`, see the script): from
//! the coordinates file alone it takes the scapula's Euler-angle rates for
//! its angular velocities, and its SO then misses the AC constraint at
//! every frame (`coordinates_differ_where_opensim_misses_its_constraints`).
//! wmido is given the same speeds (`PrepareOptions::mobility_speeds`);
//! with the coordinates' rates as speeds (its default, as OpenSim's tools)
//! the GH reaction moves by more than 1e-3 of |F|
//! (`coordinate_rates_as_speeds_move_the_gh_reaction`).

mod common;

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector};
use wmido::biomech::assembly::ForceModel;
use wmido::formats::osim::{actuator_specs, read_actuator_file};
use wmido::pipeline::input::load;
use wmido::pipeline::prepare::{prepare, PrepareOptions, Prepared};
use wmido::pipeline::smoothing::Derivatives;

const FOLDER: &str = "so_thoracoscapular";
/// OpenSim's SO meets its constraints at a frame when its log's
/// "Constraint violation" (rad/s²) is at most IPOPT's constraint tolerance.
const MET: f64 = 1e-4;

fn reference_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref")
        .join(FOLDER)
        .join(name)
}

/// A reference CSV: its column names (after `time`) and rows (time first).
fn reference(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let path = reference_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names = lines.next().unwrap().split(',').skip(1).map(String::from);
    let rows = lines
        .map(|l| l.split(',').map(common::num).collect())
        .collect();
    (names.collect(), rows)
}

/// The model with the reserve file's actuators, prepared along `motion`
/// as OpenSim's SO reads it: no filter, quintic-spline derivatives,
/// OpenSim's physiological force model; the speeds the mobilizers have
/// (`mobility_speeds`, as OpenSim's states) or the coordinates' rates.
fn prepared_with(motion: &str, mobility_speeds: bool) -> Option<Prepared> {
    let data = common::opensim_data()?;
    let model = data.join("thoracoscapular/ThoracoscapularShoulderModel.osim");
    let motion = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref/thoracoscapular_motions")
        .join(format!("{motion}.csv"));
    let mut input = load(Some(&model), Some(&motion)).unwrap();
    let (actuators, ignored) =
        read_actuator_file(&reference_path("thoracoscapular_reserves.xml")).unwrap();
    assert!(ignored.is_empty(), "{ignored:?}");
    assert_eq!(actuators.len(), 12);
    let specs = actuator_specs(&actuators, &input.model).unwrap();
    input.model.actuator.extend(specs);
    let options = PrepareOptions {
        cutoff_hz: None,
        derivatives: Derivatives::QuinticSpline,
        force_model: ForceModel::Physiological,
        mobility_speeds,
        ..PrepareOptions::default()
    };
    Some(prepare(&input.model, &input.motion, &options).unwrap())
}

/// [`prepared_with`] the mobilizers' speeds.
fn prepared(motion: &str) -> Option<Prepared> {
    prepared_with(motion, true)
}

/// wmido's solution at every frame: activations, forces (N, N·m).
struct Solved {
    activations: Vec<Vec<f64>>,
    forces: Vec<Vec<f64>>,
}

/// wmido's SO (`Σ a²`) at every frame; every frame must solve.
fn so(p: &Prepared) -> Solved {
    let (activations, forces) = common::so_march(p);
    Solved {
        activations,
        forces,
    }
}

/// The frame of `p` at time `t` (OpenSim's rows are every 2nd frame).
fn frame_at(p: &Prepared, t: f64) -> usize {
    p.time
        .iter()
        .position(|x| (x - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no frame at {t} s"))
}

/// Per column RMS of wmido's against OpenSim's `rows` over the reference
/// frames whose time is in `keep`: `(name, RMS)` per column.
fn column_rms(
    p: &Prepared,
    ours: &[Vec<f64>],
    names: &[String],
    rows: &[Vec<f64>],
    keep: &dyn Fn(f64) -> bool,
) -> Vec<(String, f64, usize)> {
    names
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let i = p
                .bundle_names
                .iter()
                .position(|b| b == name)
                .unwrap_or_else(|| panic!("OpenSim's column {name} is no bundle of ours"));
            let (mut s, mut n) = (0.0, 0);
            for r in rows.iter().filter(|r| keep(r[0])) {
                s += (ours[frame_at(p, r[0])][i] - r[c + 1]).powi(2);
                n += 1;
            }
            (name.clone(), (s / n.max(1) as f64).sqrt(), n)
        })
        .collect()
}

/// OpenSim's per-frame constraint violations (rad/s²) of `file`.
fn violations(file: &str) -> Vec<(f64, f64)> {
    let (names, rows) = reference(file);
    assert_eq!(names, ["performance", "constraint_violation"]);
    rows.iter().map(|r| (r[0], r[2])).collect()
}

/// SO along `motion` against OpenSim's: every column within OpenSim's
/// tolerances over the frames where OpenSim meets its constraints.
fn so_against_opensim(motion: &str) {
    let Some(p) = prepared(motion) else {
        return;
    };
    let ours = so(&p);
    let viol = violations(&format!("{motion}_violation.csv"));
    let met: Vec<f64> = viol.iter().filter(|v| v.1 <= MET).map(|v| v.0).collect();
    let missed: Vec<&(f64, f64)> = viol.iter().filter(|v| v.1 > MET).collect();
    eprintln!(
        "{motion}: OpenSim's SO meets its constraints (violation <= {MET:e} rad/s²) at {} of {} frames; misses at {missed:?}",
        met.len(),
        viol.len()
    );
    assert!(
        met.len() * 10 >= viol.len() * 9,
        "{motion}: OpenSim meets its constraints at {} frames",
        met.len()
    );
    let keep = |t: f64| met.iter().any(|m| (m - t).abs() < 1e-9);
    let (names, ra) = reference(&format!("{motion}_activation.csv"));
    let (fnames, rf) = reference(&format!("{motion}_force.csv"));
    assert_eq!(names, fnames);
    assert_eq!(names.len(), 33 + 12);
    let act = column_rms(&p, &ours.activations, &names, &ra, &keep);
    let force = column_rms(&p, &ours.forces, &names, &rf, &keep);
    let (mut worst_a, mut worst_f) = ((String::new(), 0.0f64), (String::new(), 0.0f64));
    for ((name, ea, n), (_, ef, _)) in act.iter().zip(&force) {
        eprintln!(
            "{motion} {name}: RMS activation {ea:.2e}, force {ef:.3} N (N·m) over {n} frames"
        );
        if *ea > worst_a.1 {
            worst_a = (name.clone(), *ea);
        }
        if *ef > worst_f.1 {
            worst_f = (name.clone(), *ef);
        }
    }
    eprintln!(
        "{motion}: worst column RMS {:.2e} activation ({}), {:.3} N (N·m) ({})",
        worst_a.1, worst_a.0, worst_f.1, worst_f.0
    );
    for ((name, ea, _), (_, ef, _)) in act.iter().zip(&force) {
        assert!(*ea <= 0.025, "{motion} {name}: activation RMS {ea}");
        assert!(*ef <= 4.0, "{motion} {name}: force RMS {ef}");
    }
    // where OpenSim misses its constraints (the natural splines' ends):
    // what differs there
    for (t, v) in &missed {
        let k = frame_at(&p, *t);
        let r = ra.iter().find(|r| (r[0] - t).abs() < 1e-9).unwrap();
        let worst = names
            .iter()
            .enumerate()
            .map(|(c, name)| {
                let i = p.bundle_names.iter().position(|b| b == name).unwrap();
                ((ours.activations[k][i] - r[c + 1]).abs(), name)
            })
            .fold((0.0, &names[0]), |m, x| if x.0 > m.0 { x } else { m });
        eprintln!(
            "{motion} t = {t} s: OpenSim's violation {v:.2e} rad/s²; largest activation difference {:.2e} ({})",
            worst.0, worst.1
        );
    }
}

#[test]
fn so_along_abduction_as_opensim() {
    so_against_opensim("abduction");
}

#[test]
fn so_along_flexion_as_opensim() {
    so_against_opensim("flexion");
}

/// The GlenoHumeral wrench (on the humerus at its joint frame's origin, in
/// ground) with every muscle's and reserve's force fixed to OpenSim's SO
/// force at each of OpenSim's frames: the reactions are then what the
/// equations of motion give, `C_λ λ = b − C_a a` with `a = F / (force per
/// unit activation)` (least squares; its relative residual says how far
/// OpenSim's forces are from meeting wmido's equations). Per frame: time,
/// `|ΔF| / |F|` against OpenSim's JointReaction fed the same forces, `|ΔM|`
/// (N·m), the residual.
fn gh_reaction_given_opensim_forces(p: &Prepared, motion: &str) -> Vec<[f64; 4]> {
    let (names, rf) = reference(&format!("{motion}_force.csv"));
    let (rnames, rr) = reference(&format!("{motion}_gh_reaction.csv"));
    let components = ["fx", "fy", "fz", "mx", "my", "mz"];
    let label = |k: &str| format!("GlenoHumeral_on_humerus_in_ground_{k}");
    let ours_at: Vec<usize> = components
        .iter()
        .map(|k| {
            p.reaction_labels
                .iter()
                .position(|l| *l == label(k))
                .unwrap_or_else(|| panic!("no reaction {}", label(k)))
        })
        .collect();
    let theirs_at: Vec<usize> = components
        .iter()
        .map(|k| 1 + rnames.iter().position(|l| *l == label(k)).unwrap())
        .collect();
    let (m, nr, na) = (p.dims.equations, p.dims.reactions, p.dims.bundles);
    let columns: Vec<usize> = names
        .iter()
        .map(|name| p.bundle_names.iter().position(|x| x == name).unwrap())
        .collect();
    rr.iter()
        .map(|r| {
            let t = r[0];
            let f = &p.frames[frame_at(p, t)];
            let forces = rf.iter().find(|x| (x[0] - t).abs() < 1e-9).unwrap();
            let mut rhs = DVector::from_column_slice(&f.eom_rhs);
            for (c, &b) in columns.iter().enumerate() {
                let (per, force) = (f.active_force[b], forces[c + 1]);
                if per == 0.0 {
                    assert!(
                        force.abs() < 1e-6,
                        "{} at {t}: OpenSim's force {force}, ours 0 per unit activation",
                        names[c]
                    );
                    continue;
                }
                for i in 0..m {
                    rhs[i] -= f.eom_mat[i * (nr + na) + nr + b] * force / per;
                }
            }
            let a = DMatrix::from_fn(m, nr, |i, j| f.eom_mat[i * (nr + na) + j]);
            let lambda = a.clone().svd(true, true).solve(&rhs, 1e-12).unwrap();
            let residual = (&a * &lambda - &rhs).norm() / rhs.norm();
            let d: Vec<f64> = (0..6)
                .map(|k| lambda[ours_at[k]] - r[theirs_at[k]])
                .collect();
            let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let size = norm(&theirs_at[..3].iter().map(|&i| r[i]).collect::<Vec<_>>());
            [t, norm(&d[..3]) / size, norm(&d[3..]), residual]
        })
        .collect()
}

/// [`gh_reaction_given_opensim_forces`] along `motion`: relative error <=
/// 1e-3 of |F| at every frame where OpenSim's SO meets its constraints.
fn gh_reaction_against_opensim(motion: &str) {
    let Some(p) = prepared(motion) else {
        return;
    };
    let viol = violations(&format!("{motion}_violation.csv"));
    let rows = gh_reaction_given_opensim_forces(&p, motion);
    let met = |t: f64| viol.iter().any(|v| (v.0 - t).abs() < 1e-9 && v.1 <= MET);
    let (mut worst, mut n) = ([0.0f64; 4], 0);
    for row in &rows {
        if !met(row[0]) {
            eprintln!(
                "{motion} t = {} (OpenSim misses its constraints): |ΔF|/|F| = {:.2e}, |ΔM| = {:.2e} N·m",
                row[0], row[1], row[2]
            );
            continue;
        }
        assert!(
            row[1] <= 1e-3,
            "{motion} t = {}: |ΔF|/|F| = {:e}",
            row[0],
            row[1]
        );
        if row[1] > worst[1] {
            worst[0] = row[0];
        }
        for k in 1..4 {
            worst[k] = worst[k].max(row[k]);
        }
        n += 1;
    }
    eprintln!(
        "{motion}: GH reaction given OpenSim's forces over {n} frames: worst |ΔF|/|F| {:.2e} (t = {} s), |ΔM| {:.2e} N·m; equations' relative residual up to {:.2e}",
        worst[1], worst[0], worst[2], worst[3]
    );
    assert!(
        n * 10 >= rows.len() * 9,
        "{motion}: {n} of {} frames",
        rows.len()
    );
}

#[test]
fn gh_reaction_along_abduction_as_opensim() {
    gh_reaction_against_opensim("abduction");
}

#[test]
fn gh_reaction_along_flexion_as_opensim() {
    gh_reaction_against_opensim("flexion");
}

/// Why the mobilizers' speeds: with the coordinates' rates taken as the
/// speeds (the scapula's Euler-angle rates as its angular velocity,
/// [`PrepareOptions::mobility_speeds`] false, what OpenSim's tools do with
/// a coordinates file) OpenSim's forces no longer meet wmido's equations
/// (residual ~1e-4 against ~1e-6) and the GH force is off by more than
/// 1e-3 of |F| at some frames.
#[test]
fn coordinate_rates_as_speeds_move_the_gh_reaction() {
    let Some(p) = prepared_with("abduction", false) else {
        return;
    };
    let rows = gh_reaction_given_opensim_forces(&p, "abduction");
    let worst = rows.iter().fold([0.0f64; 4], |w, r| {
        [0.0, w[1].max(r[1]), w[2].max(r[2]), w[3].max(r[3])]
    });
    eprintln!(
        "abduction, rates as speeds: worst |ΔF|/|F| {:.2e}, |ΔM| {:.2e} N·m, residual {:.2e}",
        worst[1], worst[2], worst[3]
    );
    assert!(worst[1] > 1e-3 && worst[3] > 1e-5, "{worst:?}");
}

/// OpenSim's SO run from the coordinates file as they are (`u = q̇`, the
/// scapula's Euler-angle rates taken for its angular velocities): its
/// targets are inconsistent with the AC constraint and IPOPT stops at its
/// iteration limit at every frame. What differs: its violations, and its
/// activations against wmido's (the same as against OpenSim's own run from
/// consistent states).
#[test]
fn coordinates_differ_where_opensim_misses_its_constraints() {
    for motion in ["abduction", "flexion"] {
        let viol = violations(&format!("{motion}_coordinates_violation.csv"));
        let low = viol.iter().fold(f64::INFINITY, |m, v| m.min(v.1));
        let high = viol.iter().fold(0.0f64, |m, v| m.max(v.1));
        eprintln!("{motion} from coordinates: OpenSim's SO violation {low:.3}–{high:.3} rad/s² over {} frames", viol.len());
        assert!(low > 100.0 * MET, "{motion}: OpenSim's violation {low}");
        let Some(p) = prepared(motion) else {
            return;
        };
        let ours = so(&p);
        let (names, ra) = reference(&format!("{motion}_coordinates_activation.csv"));
        let (snames, rs) = reference(&format!("{motion}_activation.csv"));
        assert_eq!(names, snames);
        let all = |_: f64| true;
        let against_ours = column_rms(&p, &ours.activations, &names, &ra, &all);
        let worst = against_ours
            .iter()
            .fold(("", 0.0f64), |m, x| if x.1 > m.1 { (&x.0, x.1) } else { m });
        // OpenSim from coordinates against OpenSim from states, same frames
        let (mut top, mut which) = (0.0f64, "");
        for (c, name) in names.iter().enumerate() {
            let (mut s, mut n) = (0.0, 0);
            for r in &ra {
                if let Some(x) = rs.iter().find(|x| (x[0] - r[0]).abs() < 1e-9) {
                    s += (r[c + 1] - x[c + 1]).powi(2);
                    n += 1;
                }
            }
            let e = (s / n as f64).sqrt();
            if e > top {
                (top, which) = (e, name);
            }
        }
        eprintln!(
            "{motion} from coordinates: worst activation RMS against wmido {:.3} ({}), against OpenSim from states {top:.3} ({which})",
            worst.1, worst.0
        );
    }
}
