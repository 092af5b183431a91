//! wmido's kinematics and muscle paths against values OpenSim 4.6 computed
//! itself (issue #16): `host/tests/opensim_ref/`, written and checked by
//! `opensim/references.py` (CI runs its `--check` in a virtual environment
//! with `pip install opensim`; these tests read only the committed files and
//! the model under `$WMIDO_OPENSIM_DATA`, default `../shared/opensim`).
//!
//! arm26, every frame of the sweeps (each coordinate over its range, the
//! other at its default) and of the combined poses: the pose of every body,
//! the muscle–tendon length of every muscle and its moment arm about every
//! coordinate. Without the model a test prints why and passes, except under
//! `CI=true`, where a missing folder fails.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use wmido::biomech::assembly::Assembler;
use wmido::biomech::kinematics::{BodyState, Skeleton};
use wmido::formats::model::{ModelFile, WrapMethod};
use wmido::formats::osim::{parse_osim, read_osim, read_osim_skeleton, to_model_file};

/// Body poses: origin and rotation, every element.
const POSE_TOL: f64 = 1e-9;
/// Muscle–tendon length, m (OpenSim's own path tests use 1e-6).
const LENGTH_TOL: f64 = 1e-6;
/// Moment arm, m.
const MOMENT_ARM_TOL: f64 = 1e-5;

/// Muscles whose wrapped paths do not meet the tolerances, with the bound
/// measured on the committed references rounded up (a regression guard,
/// not the goal). (muscle, length bound m, moment-arm bound m when wmido's
/// path wraps; the same bounds when it is straight, `None`: the
/// tolerances)
///
/// Empty: since wmido's wraps follow OpenSim's WrapCylinder and
/// WrapEllipsoid (hybrid method) constructions and its path loop
/// (including where the path sees tangent points), every arm26 muscle
/// meets the tolerances. Measured, wrapped frames (length m / moment arm
/// m): TRIlong 1.1e-15 / 1.3e-15 (three wraps), BIClong 1.7e-16 / 1.3e-16
/// (ellipsoid), BRA 1.7e-16 / 5.1e-16, TRIlat and TRImed 8.3e-17 /
/// 1.2e-16 (cylinder); straight frames 1.7e-16 / 1.4e-16 at most.
#[allow(clippy::type_complexity)]
const KNOWN_WRAP_ERRORS: &[(&str, f64, f64, Option<(f64, f64)>)] = &[];

fn reference_dir(model: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref")
        .join(model)
}

fn data() -> Option<PathBuf> {
    common::opensim_data()
}

/// A reference CSV: its `#` header lines, column names and rows of fields.
struct Table {
    header: Vec<String>,
    columns: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn read(path: &Path) -> Table {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut header = Vec::new();
        let mut lines = text.lines();
        let columns = loop {
            let l = lines.next().expect("a column line");
            if let Some(h) = l.strip_prefix('#') {
                header.push(h.trim().to_string());
            } else {
                break l.split(',').map(str::to_string).collect::<Vec<_>>();
            }
        };
        let rows: Vec<Vec<String>> = lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        for r in &rows {
            assert_eq!(r.len(), columns.len(), "{}: {r:?}", path.display());
        }
        Table {
            header,
            columns,
            rows,
        }
    }

    fn num(&self, row: usize, col: usize) -> f64 {
        self.rows[row][col].parse().expect("a number")
    }
}

/// sha256 named by the header, checked against the model file read, so a
/// changed model is not compared against stale references.
fn check_model_hash(table: &Table, model: &Path) {
    let named = table
        .header
        .iter()
        .find_map(|h| h.split(" sha256 ").nth(1))
        .expect("a sha256 in the header");
    let bytes = std::fs::read(model).unwrap();
    let ours = sha256_hex(&bytes);
    assert_eq!(
        named,
        ours,
        "{} changed since the references were computed: run python3 opensim/references.py",
        model.display()
    );
}

fn sha256_hex(data: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(data)
        .iter()
        .map(|x| format!("{x:02x}"))
        .collect()
}

struct Arm26 {
    model: ModelFile,
    asm: Assembler,
    /// Per reference frame, wmido's coordinates.
    q: Vec<Vec<f64>>,
}

fn arm26(data: &Path) -> Arm26 {
    let path = data.join("arm26/arm26.osim");
    let o = read_osim(&path).expect("arm26 reads");
    let model = to_model_file(&o, &path.display().to_string()).expect("arm26 converts");
    let asm = Assembler::new(&model, Default::default()).unwrap();
    let q = reference_frames("arm26", &path, asm.skeleton());
    Arm26 { model, asm, q }
}

fn states(arm: &Arm26, q: &[f64]) -> Vec<BodyState> {
    let z = vec![0.0; q.len()];
    arm.asm.skeleton().state(q, &z, &z).unwrap()
}

#[test]
fn arm26_body_poses_match_opensim() {
    let Some(data) = data() else { return };
    let arm = arm26(&data);
    let sk = arm.asm.skeleton();
    let bodies = Table::read(&reference_dir("arm26").join("bodies.csv"));
    let mut worst: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let mut compared = 0;
    let mut base: Option<Vec<f64>> = None;
    for r in 0..bodies.rows.len() {
        let frame: usize = bodies.rows[r][0].parse().unwrap();
        let name = &bodies.rows[r][1];
        let v: Vec<f64> = (2..14).map(|c| bodies.num(r, c)).collect();
        let Some(b) = sk.body_index(name) else {
            // the massless base welded to the ground is part of wmido's
            // ground (the import merges it): OpenSim's pose of it must then
            // be one constant
            assert_eq!(name, "base", "a body wmido does not have");
            match &base {
                None => base = Some(v),
                Some(b0) => assert_eq!(b0, &v, "base moves at frame {frame}"),
            }
            continue;
        };
        let s = states(&arm, &arm.q[frame])[b];
        let ours: Vec<f64> = s
            .origin
            .iter()
            .copied()
            .chain(s.rotation.iter().flatten().copied())
            .collect();
        let e_p = (0..3).map(|k| (ours[k] - v[k]).abs()).fold(0.0, f64::max);
        let e_r = (3..12).map(|k| (ours[k] - v[k]).abs()).fold(0.0, f64::max);
        let w = worst.entry(name.clone()).or_insert((0.0, 0.0));
        w.0 = w.0.max(e_p);
        w.1 = w.1.max(e_r);
        assert!(
            e_p <= POSE_TOL && e_r <= POSE_TOL,
            "{name} frame {frame} q {:?}: origin error {e_p:.2e} m, rotation error {e_r:.2e}\n ours {ours:?}\n OpenSim {v:?}",
            arm.q[frame]
        );
        compared += 1;
    }
    eprintln!(
        "arm26 body poses against OpenSim, max error over {} frames:",
        arm.q.len()
    );
    eprintln!("  {:<20} {:>10} {:>10}", "body", "origin m", "rotation");
    for (n, (p, r)) in &worst {
        eprintln!("  {n:<20} {p:>10.2e} {r:>10.2e}");
    }
    // every frame, every moving body
    assert_eq!(compared, arm.q.len() * sk.n_bodies());
    assert!(base.is_some());
}

/// Largest errors of one muscle over a set of frames.
#[derive(Clone, Copy, Default)]
struct Worst {
    length: f64,
    moment_arm: f64,
    frames: usize,
    /// Frame of the largest length error.
    at: usize,
}

impl Worst {
    fn add(&mut self, frame: usize, e_l: f64, e_ma: f64) {
        if e_l > self.length {
            self.at = frame;
        }
        self.length = self.length.max(e_l);
        self.moment_arm = self.moment_arm.max(e_ma);
        self.frames += 1;
    }
}

#[test]
fn arm26_muscle_lengths_and_moment_arms_match_opensim() {
    let Some(data) = data() else { return };
    let arm = arm26(&data);
    let sk = arm.asm.skeleton();
    let n_q = sk.n_q();
    let table = Table::read(&reference_dir("arm26").join("muscles.csv"));
    let names: Vec<&str> = arm
        .model
        .muscle
        .iter()
        .map(|m| m.name.get_ref().as_str())
        .collect();
    // reference column of the moment arm about wmido's coordinate j
    let ma_col: Vec<usize> = sk
        .coordinate_names()
        .iter()
        .map(|n| {
            let c = format!("ma_{n}");
            table.columns.iter().position(|x| *x == c).unwrap()
        })
        .collect();
    // per muscle: frames where wmido's path is straight (no wrap contact),
    // frames where it wraps
    let mut straight: BTreeMap<String, Worst> = BTreeMap::new();
    let mut wrapped: BTreeMap<String, Worst> = BTreeMap::new();
    for r in 0..table.rows.len() {
        let frame: usize = table.rows[r][0].parse().unwrap();
        let name = table.rows[r][1].as_str();
        let b = names
            .iter()
            .position(|n| *n == name)
            .unwrap_or_else(|| panic!("muscle {name} not in wmido's import"));
        let q = &arm.q[frame];
        let st = states(&arm, q);
        let path = arm.asm.bundle_path(&st, q, &vec![0.0; q.len()], b).unwrap();
        let e_l = (path.length - table.num(r, 2)).abs();
        let mut e_ma = 0.0f64;
        for (j, &col) in ma_col.iter().enumerate() {
            // moment arm = −∂l/∂q_j, wmido's directly: the generalized force
            // of a unit tension, Σ direction · ∂x/∂q_j over the path's force
            // points (each point's velocity at q̇ = e_j), what the equations
            // of motion use (tests/opensim.rs checks it against central
            // differences of the length); OpenSim's computeMomentArm is the
            // same quantity
            let mut qd = vec![0.0; n_q];
            qd[j] = 1.0;
            let sv = sk.state(q, &qd, &vec![0.0; n_q]).unwrap();
            let ma: f64 = path
                .forces
                .iter()
                .filter(|f| f.body != 0)
                .map(|f| {
                    let v = sv[f.body - 1].velocity_of(f.point);
                    v[0] * f.direction[0] + v[1] * f.direction[1] + v[2] * f.direction[2]
                })
                .sum();
            e_ma = e_ma.max((ma - table.num(r, col)).abs());
        }
        let wraps = path.segments.iter().any(|s| s.contact.is_some());
        let w = if wraps { &mut wrapped } else { &mut straight };
        w.entry(name.to_string()).or_default().add(frame, e_l, e_ma);
    }
    eprintln!(
        "arm26 muscle paths against OpenSim, max error over {} frames (length m, moment arm m):",
        arm.q.len()
    );
    eprintln!(
        "  {:<9} {:>9} {:>9} {:>9} | {:>9} {:>9} {:>9} {:>16}  wrapped bound",
        "muscle", "straight", "length", "mom. arm", "wrapped", "length", "mom. arm", "worst at q"
    );
    for n in &names {
        let s = straight.get(*n).copied().unwrap_or_default();
        let w = wrapped.get(*n).copied().unwrap_or_default();
        let bound =
            KNOWN_WRAP_ERRORS
                .iter()
                .find(|k| k.0 == *n)
                .map_or("tolerance".to_string(), |k| {
                    let straight = k.3.map_or(String::new(), |b| {
                        format!(" (straight {:.0e} / {:.0e})", b.0, b.1)
                    });
                    format!("measured {:.0e} / {:.0e}{straight}", k.1, k.2)
                });
        let at = if w.frames > 0 {
            format!("{:.3?}", arm.q[w.at])
        } else {
            String::new()
        };
        eprintln!(
            "  {n:<9} {:>9} {:>9.2e} {:>9.2e} | {:>9} {:>9.2e} {:>9.2e} {at:>16}  {bound}",
            s.frames, s.length, s.moment_arm, w.frames, w.length, w.moment_arm
        );
    }
    let mut wrapped_frames = 0;
    for n in &names {
        let s = straight.get(*n).copied().unwrap_or_default();
        let w = wrapped.get(*n).copied().unwrap_or_default();
        assert_eq!(s.frames + w.frames, arm.q.len(), "{n}: every frame");
        wrapped_frames += w.frames;
        // a straight path: the tolerances, every muscle but TRIlong
        let (sl, sma) = KNOWN_WRAP_ERRORS
            .iter()
            .find(|k| k.0 == *n)
            .and_then(|k| k.3)
            .unwrap_or((LENGTH_TOL, MOMENT_ARM_TOL));
        assert!(
            s.length <= sl && s.moment_arm <= sma,
            "{n}, straight: length error {:.3e} m, moment-arm error {:.3e} m (bounds {sl:.0e}, {sma:.0e})",
            s.length,
            s.moment_arm
        );
        // a wrapped path: the tolerances, or the measured bound of a
        // muscle that does not meet them yet
        let (tl, tma) = KNOWN_WRAP_ERRORS
            .iter()
            .find(|k| k.0 == *n)
            .map_or((LENGTH_TOL, MOMENT_ARM_TOL), |k| (k.1, k.2));
        assert!(
            w.length <= tl && w.moment_arm <= tma,
            "{n}, wrapped: length error {:.3e} m, moment-arm error {:.3e} m (bounds {tl:.0e}, {tma:.0e})",
            w.length,
            w.moment_arm
        );
    }
    // the sweeps exercise the wraps
    assert!(wrapped_frames >= 20, "{wrapped_frames}");
}

/// The reference coordinates of every frame of `model` (its
/// coordinates.csv, whose header must name the model file at `path`), in
/// the order of `sk`'s coordinates.
fn reference_frames(model: &str, path: &Path, sk: &Skeleton) -> Vec<Vec<f64>> {
    let coords = Table::read(&reference_dir(model).join("coordinates.csv"));
    check_model_hash(&coords, path);
    assert_eq!(sk.n_q(), coords.columns.len() - 1, "{:?}", coords.columns);
    let map: Vec<usize> = sk
        .coordinate_names()
        .iter()
        .map(|n| {
            coords
                .columns
                .iter()
                .position(|c| c == n)
                .unwrap_or_else(|| panic!("coordinate {n} not in the references"))
        })
        .collect();
    (0..coords.rows.len())
        .map(|r| {
            assert_eq!(coords.rows[r][0], r.to_string(), "frames in order");
            map.iter().map(|&c| coords.num(r, c)).collect()
        })
        .collect()
}

/// A model read as its skeleton and paths (its other forces are not read).
fn imported(data: &Path, model: &str, file: &str) -> ModelFile {
    let path = data.join(file);
    let o = read_osim_skeleton(&path).unwrap_or_else(|e| panic!("{model} reads: {e}"));
    to_model_file(&o, &path.display().to_string())
        .unwrap_or_else(|e| panic!("{model} converts: {e}"))
}

/// A model's skeleton and the reference coordinates of every frame, in
/// the skeleton's order.
fn skeleton_and_frames(data: &Path, model: &str, file: &str) -> (Skeleton, Vec<Vec<f64>>) {
    let sk = Skeleton::new(&imported(data, model, file)).unwrap_or_else(|e| panic!("{model}: {e}"));
    let q = reference_frames(model, &data.join(file), &sk);
    (sk, q)
}

/// Every body's pose at every frame of `model`'s references against
/// OpenSim's, every element to [`POSE_TOL`]: a body bodies.csv leaves out
/// at a sweep frame has its frame-0 pose there. Returns the largest
/// origin and rotation errors.
fn check_poses(model: &str, file: &str) -> (f64, f64) {
    let Some(data) = data() else {
        return (0.0, 0.0);
    };
    let (sk, q) = skeleton_and_frames(&data, model, file);
    let bodies = Table::read(&reference_dir(model).join("bodies.csv"));
    let mut listed: BTreeMap<(usize, String), Vec<f64>> = BTreeMap::new();
    for r in 0..bodies.rows.len() {
        let frame: usize = bodies.rows[r][0].parse().unwrap();
        let v: Vec<f64> = (2..14).map(|c| bodies.num(r, c)).collect();
        listed.insert((frame, bodies.rows[r][1].clone()), v);
    }
    let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
    let mut compared = 0;
    for (frame, qf) in q.iter().enumerate() {
        let z = vec![0.0; qf.len()];
        let states = sk.state(qf, &z, &z).unwrap();
        for (b, body) in sk.bodies().iter().enumerate() {
            let v = listed
                .get(&(frame, body.name.clone()))
                .or_else(|| listed.get(&(0, body.name.clone())))
                .unwrap_or_else(|| panic!("{model}: no reference pose of {}", body.name));
            let s = states[b];
            let ours: Vec<f64> = s
                .origin
                .iter()
                .copied()
                .chain(s.rotation.iter().flatten().copied())
                .collect();
            let e_p = (0..3).map(|k| (ours[k] - v[k]).abs()).fold(0.0, f64::max);
            let e_r = (3..12).map(|k| (ours[k] - v[k]).abs()).fold(0.0, f64::max);
            worst_p = worst_p.max(e_p);
            worst_r = worst_r.max(e_r);
            assert!(
                e_p <= POSE_TOL && e_r <= POSE_TOL,
                "{model} {} frame {frame}: origin error {e_p:.2e} m, rotation error {e_r:.2e}\n ours {ours:?}\n OpenSim {v:?}",
                body.name
            );
            compared += 1;
        }
    }
    // every body OpenSim lists is one of ours
    for (_, name) in listed.keys() {
        assert!(
            sk.body_index(name).is_some(),
            "{model}: body {name} missing"
        );
    }
    eprintln!(
        "{model}: {compared} body poses over {} frames, max error origin {worst_p:.2e} m, rotation {worst_r:.2e}",
        q.len()
    );
    (worst_p, worst_r)
}

#[test]
fn gait10dof18musc_body_poses_match_opensim() {
    check_poses("gait10dof18musc", "gait10dof18musc/subject01.osim");
}

#[test]
fn rajagopal_body_poses_match_opensim() {
    check_poses("rajagopal", "rajagopal/Rajagopal2016.osim");
}

#[test]
fn thoracoscapular_body_poses_match_opensim() {
    check_poses(
        "thoracoscapular",
        "thoracoscapular/ThoracoscapularShoulderModel.osim",
    );
}

/// Velocities and accelerations, relative to the largest of 1 and the
/// value's size (rad/s, m/s, rad/s², m/s²).
const RATE_TOL: f64 = 1e-9;

/// Every body's angular velocity, origin velocity, angular acceleration
/// and origin acceleration in ground at the random states of
/// `body_kinematics/<model>_*.csv` against OpenSim's; the coupled
/// coordinates are left out and filled from their couplers. Returns the
/// largest relative error.
fn check_rates(model: &str, file: &str) -> f64 {
    let Some(data) = data() else { return 0.0 };
    let path = data.join(file);
    let o = read_osim_skeleton(&path).unwrap();
    let m = to_model_file(&o, &path.display().to_string()).unwrap();
    let sk = Skeleton::new(&m).unwrap();
    let dir = reference_dir("body_kinematics");
    let coords = Table::read(&dir.join(format!("{model}_coordinates.csv")));
    check_model_hash(&coords, &path);
    let col = |prefix: &str, n: &str| {
        let want = format!("{prefix}_{n}");
        coords
            .columns
            .iter()
            .position(|c| *c == want)
            .unwrap_or_else(|| panic!("{model}: no column {want}"))
    };
    let bodies = Table::read(&dir.join(format!("{model}_bodies.csv")));
    let coupled: Vec<usize> = sk.couplers().iter().map(|c| c.dependent).collect();
    let mut worst = 0.0f64;
    let mut compared = 0;
    for r in 0..coords.rows.len() {
        let mut q = Vec::new();
        let mut u = Vec::new();
        let mut ud = Vec::new();
        for n in sk.coordinate_names() {
            q.push(coords.num(r, col("q", n)));
            u.push(coords.num(r, col("u", n)));
            ud.push(coords.num(r, col("udot", n)));
        }
        let given: Vec<bool> = (0..sk.n_q()).map(|i| !coupled.contains(&i)).collect();
        let (q0, u0, ud0) = (q.clone(), u.clone(), ud.clone());
        for &i in &coupled {
            (q[i], u[i], ud[i]) = (f64::NAN, f64::NAN, f64::NAN);
        }
        sk.fill_coupled(&given, &mut q, &mut u, &mut ud);
        for &i in &coupled {
            let e = (q[i] - q0[i]).abs() + (u[i] - u0[i]).abs() + (ud[i] - ud0[i]).abs();
            assert!(e <= 1e-12, "{model}: coupled coordinate {i}: {e:.2e}");
        }
        let states = sk.state(&q, &u, &ud).unwrap();
        for br in bodies
            .rows
            .iter()
            .enumerate()
            .filter(|(_, b)| b[0] == r.to_string())
        {
            let (row, b) = br;
            let v: Vec<f64> = (2..14).map(|c| bodies.num(row, c)).collect();
            let Some(i) = sk.body_index(&b[1]) else {
                // merged into the ground: it does not move
                assert!(v.iter().all(|x| *x == 0.0), "{model}: {} moves", b[1]);
                continue;
            };
            let s = states[i];
            let ours: Vec<f64> = [s.omega, s.origin_vel, s.alpha, s.origin_acc]
                .iter()
                .flatten()
                .copied()
                .collect();
            for k in 0..12 {
                let e = (ours[k] - v[k]).abs() / v[k].abs().max(1.0);
                worst = worst.max(e);
                assert!(
                    e <= RATE_TOL,
                    "{model} state {r} body {} component {} ({}): ours {} OpenSim {} (rel. error {e:.2e})",
                    b[1],
                    k,
                    bodies.columns[k + 2],
                    ours[k],
                    v[k]
                );
            }
            compared += 1;
        }
    }
    assert!(compared >= coords.rows.len() * sk.n_bodies());
    eprintln!(
        "{model}: velocities and accelerations of {compared} bodies at {} states, max relative error {worst:.2e}",
        coords.rows.len()
    );
    worst
}

#[test]
fn body_velocities_and_accelerations_match_opensim() {
    for (model, file) in [
        ("arm26", "arm26/arm26.osim"),
        ("gait10dof18musc", "gait10dof18musc/subject01.osim"),
        ("rajagopal", "rajagopal/Rajagopal2016.osim"),
        (
            "thoracoscapular",
            "thoracoscapular/ThoracoscapularShoulderModel.osim",
        ),
    ] {
        check_rates(model, file);
    }
}

/// Every OpenSim joint kind (the test model `opensim/ref_joints.py` builds:
/// Free, Ball, Gimbal, Universal, Slider, Planar, Pin, two CustomJoints with
/// Simbody's quirks 1 and 2, Scapulothoracic with a winging axis off the
/// origin, Weld, all with oriented joint frames): pose, angular and origin
/// velocity and acceleration of every body at random states against
/// OpenSim's, [`POSE_TOL`] and [`RATE_TOL`].
#[test]
fn every_joint_kind_matches_opensim() {
    let path = reference_dir("joints").join("joints.osim");
    let o = read_osim(&path).unwrap();
    let m = to_model_file(&o, &path.display().to_string()).unwrap();
    let sk = Skeleton::new(&m).unwrap();
    check_model_hash(
        &Table::read(&reference_dir("joints").join("coordinates.csv")),
        &path,
    );
    let kinds: Vec<String> = sk
        .bodies()
        .iter()
        .map(|b| format!("{:?}", b.joint.motion.kind()))
        .collect();
    for k in ["Free", "Ball", "Custom", "Hinge", "Scapulothoracic", "Weld"] {
        assert!(kinds.iter().any(|x| x == k), "{k} in {kinds:?}");
    }
    let (compared, worst_pose, worst_rate) = joints_against_opensim(&sk, &[]);
    eprintln!(
        "every joint kind: {compared} bodies, max pose error {worst_pose:.2e}, max relative rate error {worst_rate:.2e}"
    );
}

/// The joints model with b10 massless: the import merges it into b9
/// through the weld's two oriented frames, and `pin_end`, b10's joint to
/// b11, is placed on b9 through them; every other body still has
/// OpenSim's kinematics (mass does not change it).
#[test]
fn a_massless_body_merges_through_oriented_frames() {
    let path = reference_dir("joints").join("joints.osim");
    let text = std::fs::read_to_string(&path).unwrap();
    let at = text.find("<Body name=\"b10\">").unwrap();
    let mass = at + text[at..].find("<mass>2</mass>").unwrap();
    let edited = format!(
        "{}<mass>0</mass>{}",
        &text[..mass],
        &text[mass + "<mass>2</mass>".len()..]
    );
    let o = wmido::formats::osim::parse_osim(&edited, "joints.osim").unwrap();
    let m = to_model_file(&o, "joints.osim").unwrap();
    let sk = Skeleton::new(&m).unwrap();
    assert!(sk.body_index("b10").is_none());
    let pin_end = &sk.bodies()[sk.body_index("b11").unwrap()].joint;
    assert_eq!(pin_end.parent, sk.body_index("b9"));
    let (compared, worst_pose, worst_rate) = joints_against_opensim(&sk, &["b10"]);
    eprintln!(
        "b10 merged into b9: {compared} bodies, max pose error {worst_pose:.2e}, max relative rate error {worst_rate:.2e}"
    );
}

/// Pose, angular and origin velocity and acceleration of every body of
/// `sk` (a conversion of the joints model) at every state of the joints
/// references against OpenSim's, to [`POSE_TOL`] and [`RATE_TOL`];
/// `merged` are the bodies the conversion merged away. Returns the number
/// compared and the largest errors.
fn joints_against_opensim(sk: &Skeleton, merged: &[&str]) -> (usize, f64, f64) {
    let dir = reference_dir("joints");
    let coords = Table::read(&dir.join("coordinates.csv"));
    let col = |prefix: &str, n: &str| {
        let want = format!("{prefix}_{n}");
        coords
            .columns
            .iter()
            .position(|c| *c == want)
            .unwrap_or_else(|| panic!("no column {want}"))
    };
    assert_eq!(3 * sk.n_q() + 1, coords.columns.len());
    let bodies = Table::read(&dir.join("bodies.csv"));
    let (mut worst_pose, mut worst_rate) = (0.0f64, 0.0f64);
    let mut compared = 0;
    for r in 0..coords.rows.len() {
        let get = |p: &str| -> Vec<f64> {
            sk.coordinate_names()
                .iter()
                .map(|n| coords.num(r, col(p, n)))
                .collect()
        };
        let states = sk.state(&get("q"), &get("u"), &get("udot")).unwrap();
        for (row, b) in bodies
            .rows
            .iter()
            .enumerate()
            .filter(|(_, b)| b[0] == r.to_string())
        {
            let v: Vec<f64> = (2..26).map(|c| bodies.num(row, c)).collect();
            let Some(i) = sk.body_index(&b[1]) else {
                assert!(merged.contains(&b[1].as_str()), "body {} missing", b[1]);
                continue;
            };
            let s = states[i];
            let ours: Vec<f64> = [s.origin]
                .iter()
                .flatten()
                .chain(s.rotation.iter().flatten())
                .chain(
                    [s.omega, s.origin_vel, s.alpha, s.origin_acc]
                        .iter()
                        .flatten(),
                )
                .copied()
                .collect();
            for k in 0..24 {
                let (e, tol) = if k < 12 {
                    ((ours[k] - v[k]).abs(), POSE_TOL)
                } else {
                    ((ours[k] - v[k]).abs() / v[k].abs().max(1.0), RATE_TOL)
                };
                if k < 12 {
                    worst_pose = worst_pose.max(e);
                } else {
                    worst_rate = worst_rate.max(e);
                }
                assert!(
                    e <= tol,
                    "state {r} body {} ({}) {}: ours {} OpenSim {} (error {e:.2e})",
                    b[1],
                    sk.bodies()[i].joint.name,
                    bodies.columns[k + 2],
                    ours[k],
                    v[k]
                );
            }
            compared += 1;
        }
    }
    assert_eq!(compared, coords.rows.len() * sk.n_bodies());
    (compared, worst_pose, worst_rate)
}

/// Muscles of the larger models whose paths do not meet the tolerances,
/// with the bounds measured on the committed references, rounded up
/// (model, muscle, length m, moment arm m): a regression guard, not the
/// goal; none now. Every muscle of the three models is held to LENGTH_TOL
/// and MOMENT_ARM_TOL at every frame of muscles.csv: every length
/// (measured: 1.6e-15 m, wrapping included), every moment arm of
/// gait10dof18musc (7.1e-16 m; conditional and moving path points) and of
/// the thoracoscapular model (3.5e-15 m: OpenSim's MomentArmSolver, the
/// unit speed projected onto the AC PointConstraint, see
/// `wmido::pipeline::muscle_analysis`; the unconstrained `−∂l/∂q_j` missed
/// by up to 0.3 m).
const KNOWN_PATH_ERRORS: &[(&str, &str, f64, f64)] = &[];

/// Every muscle's length (and, where muscles.csv has them, moment arms
/// about every coordinate) at every frame of `model`'s muscles.csv,
/// computed from the model's skeleton and paths as `wmido
/// muscle-analysis` does. Returns the number of (frame, muscle) pairs
/// compared and the largest length and moment-arm errors outside the
/// known list.
fn check_paths(model: &str, file: &str) -> (usize, f64, f64) {
    let Some(data) = data() else {
        return (0, 0.0, 0.0);
    };
    let asm = Assembler::new(&imported(&data, model, file), Default::default())
        .unwrap_or_else(|e| panic!("{model}: {e}"));
    let q = reference_frames(model, &data.join(file), asm.skeleton());
    let table = Table::read(&reference_dir(model).join("muscles.csv"));
    let names: Vec<String> = asm.bundles().into_iter().map(|(n, _, _)| n).collect();
    let sk = asm.skeleton();
    let n_q = sk.n_q();
    let ma_col: Vec<Option<usize>> = sk
        .coordinate_names()
        .iter()
        .map(|n| table.columns.iter().position(|x| *x == format!("ma_{n}")))
        .collect();
    let (mut lengths, mut arms) = (vec![0.0; names.len()], vec![0.0; names.len() * n_q]);
    let mut last_frame = usize::MAX;
    let mut worst: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let mut compared = 0;
    for r in 0..table.rows.len() {
        let frame: usize = table.rows[r][0].parse().unwrap();
        if frame != last_frame {
            wmido::pipeline::muscle_analysis::lengths_and_moment_arms(
                &asm,
                &q[frame],
                &mut lengths,
                &mut arms,
            )
            .unwrap_or_else(|e| panic!("{model} frame {frame}: {e}"));
            last_frame = frame;
        }
        let name = &table.rows[r][1];
        let b = names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{model}: muscle {name} not in wmido's import"));
        let e_l = (lengths[b] - table.num(r, 2)).abs();
        let mut e_ma = 0.0f64;
        for (j, c) in ma_col.iter().enumerate() {
            if let Some(c) = c {
                e_ma = e_ma.max((arms[b * n_q + j] - table.num(r, *c)).abs());
            }
        }
        let w = worst.entry(name.clone()).or_insert((0.0, 0.0));
        w.0 = w.0.max(e_l);
        w.1 = w.1.max(e_ma);
        compared += 1;
    }
    let (mut max_l, mut max_ma) = (0.0f64, 0.0f64);
    let mut failures = Vec::new();
    eprintln!(
        "{model} muscle paths against OpenSim ({compared} muscle-frames), worst 10 by length:"
    );
    let mut sorted: Vec<_> = worst.iter().collect();
    sorted.sort_by(|a, b| b.1 .0.total_cmp(&a.1 .0));
    for (n, (l, ma)) in sorted.iter().take(10) {
        eprintln!("  {n:<16} length {l:.2e} m, moment arm {ma:.2e} m");
    }
    for (n, &(l, ma)) in &worst {
        let (tl, tma) = KNOWN_PATH_ERRORS
            .iter()
            .find(|k| k.0 == model && k.1 == n)
            .map_or((LENGTH_TOL, MOMENT_ARM_TOL), |k| (k.2, k.3));
        if KNOWN_PATH_ERRORS
            .iter()
            .all(|k| !(k.0 == model && k.1 == n))
        {
            max_l = max_l.max(l);
            max_ma = max_ma.max(ma);
        }
        if l > tl || ma > tma {
            failures.push(format!(
                "{n}: length {l:.3e} (bound {tl:.0e}), moment arm {ma:.3e} (bound {tma:.0e})"
            ));
        }
    }
    assert!(failures.is_empty(), "{model}: {}", failures.join("; "));
    (compared, max_l, max_ma)
}

#[test]
fn gait10dof18musc_muscle_paths_match_opensim() {
    let (n, l, ma) = check_paths("gait10dof18musc", "gait10dof18musc/subject01.osim");
    eprintln!("gait10dof18musc: {n} muscle-frames, others within {l:.1e} m / {ma:.1e} m");
}

#[test]
fn rajagopal_muscle_lengths_match_opensim() {
    let (n, l, _) = check_paths("rajagopal", "rajagopal/Rajagopal2016.osim");
    eprintln!("rajagopal: {n} muscle-frames, others within {l:.1e} m");
}

#[test]
fn thoracoscapular_muscle_paths_match_opensim() {
    let (n, l, ma) = check_paths(
        "thoracoscapular",
        "thoracoscapular/ThoracoscapularShoulderModel.osim",
    );
    eprintln!("thoracoscapular: {n} muscle-frames, others within {l:.1e} m / {ma:.1e} m");
}

/// A motion that leaves out Rajagopal's coupled knee coordinates
/// (`knee_angle_r_beta`, `knee_angle_l_beta`, set by its
/// CoordinateCouplerConstraints) has them computed from their couplers,
/// frame by frame: the values OpenSim's own coupler gives
/// (coordinates.csv), and the right-hand side of the chain rule for their
/// rates.
#[test]
fn coupled_coordinates_left_out_are_computed_from_their_couplers() {
    let Some(data) = data() else { return };
    let (sk, q) = skeleton_and_frames(&data, "rajagopal", "rajagopal/Rajagopal2016.osim");
    let names = sk.coordinate_names().to_vec();
    let beta: Vec<usize> = names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with("_beta"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(beta.len(), 2, "{names:?}");
    let kept: Vec<usize> = (0..names.len()).filter(|i| !beta.contains(i)).collect();
    let motion = wmido::formats::motion::Motion {
        names: kept.iter().map(|&i| names[i].clone()).collect(),
        time: (0..q.len()).map(|f| f as f64 * 0.01).collect(),
        values: kept
            .iter()
            .map(|&i| q.iter().map(|row| row[i]).collect())
            .collect(),
        in_degrees: false,
        labels_at: None,
    };
    let options = wmido::pipeline::prepare::PrepareOptions {
        cutoff_hz: None,
        ..Default::default()
    };
    let mut stream = wmido::pipeline::prepare::CoordinateStream::new(
        &sk,
        motion.rows(),
        &options,
        wmido::formats::spool::Storage::MEMORY,
    )
    .unwrap();
    let mut worst = 0.0f64;
    let mut frame = 0;
    while stream.advance().unwrap().is_some() {
        let (qs, qd, _) = stream.current();
        for &b in &beta {
            worst = worst.max((qs[b] - q[frame][b]).abs());
            // its rate follows its independent coordinate's through f'
            let c = sk.couplers().iter().find(|c| c.dependent == b).unwrap();
            let slope = c.scale * c.function.eval(qs[c.independent])[1];
            assert!((qd[b] - slope * qd[c.independent]).abs() <= 1e-12 * (1.0 + qd[b].abs()));
        }
        frame += 1;
    }
    assert_eq!(frame, q.len());
    eprintln!(
        "rajagopal couplers: {frame} frames, beta coordinates within {worst:.1e} of OpenSim's"
    );
    assert!(worst < 1e-12, "{worst:e}");
}

/// WrapEllipsoid's other methods and WrapSphere: every PathWrap of TRIlong
/// and BIClong set to `midpoint`, then to `axial` (arm26 itself asks for
/// `hybrid`), then both of arm26's ellipsoids made spheres of radius
/// 0.02 m, on a grid of poses (`opensim/ref_wrap_methods.py`): lengths and
/// moment arms within the tolerances.
#[test]
fn arm26_ellipsoid_methods_and_spheres_match_opensim() {
    let Some(data) = data() else { return };
    let path = data.join("arm26/arm26.osim");
    let text = std::fs::read_to_string(&path).unwrap();
    // as ref_wrap_methods.py's as_spheres
    let mut spheres = text
        .replace("<WrapEllipsoid ", "<WrapSphere ")
        .replace("</WrapEllipsoid>", "</WrapSphere>");
    while let Some(a) = spheres.find("<dimensions>") {
        let b = a + spheres[a..].find("</dimensions>").unwrap() + "</dimensions>".len();
        spheres.replace_range(a..b, "<radius>0.02</radius>");
    }
    for (name, method, source) in [
        ("midpoint", WrapMethod::Midpoint, &text),
        ("axial", WrapMethod::Axial, &text),
        ("spheres", WrapMethod::Hybrid, &spheres),
    ] {
        let table = Table::read(&reference_dir("wrap_methods").join(format!("arm26_{name}.csv")));
        check_model_hash(&table, &path);
        let o = parse_osim(source, &path.display().to_string()).expect("arm26 reads");
        let mut model = to_model_file(&o, &path.display().to_string()).expect("arm26 converts");
        for m in &mut model.muscle {
            if ["TRIlong", "BIClong"].contains(&m.name.get_ref().as_str()) {
                for w in m.bundle.iter_mut().flat_map(|b| b.path_wrap.iter_mut()) {
                    w.method = method;
                }
            }
        }
        let asm = Assembler::new(&model, Default::default()).unwrap();
        let sk = asm.skeleton();
        let n_q = sk.n_q();
        let col = |c: &str| table.columns.iter().position(|x| x == c).unwrap();
        let q_cols: Vec<usize> = sk.coordinate_names().iter().map(|n| col(n)).collect();
        let ma_cols: Vec<usize> = sk
            .coordinate_names()
            .iter()
            .map(|n| col(&format!("ma_{n}")))
            .collect();
        let (m_col, l_col) = (col("muscle"), col("length"));
        let mut worst: BTreeMap<String, (f64, f64, usize)> = BTreeMap::new();
        for r in 0..table.rows.len() {
            let q: Vec<f64> = q_cols.iter().map(|&c| table.num(r, c)).collect();
            let muscle = &table.rows[r][m_col];
            let b = model
                .muscle
                .iter()
                .position(|m| m.name.get_ref() == muscle)
                .unwrap();
            let z = vec![0.0; n_q];
            let st = sk.state(&q, &z, &z).unwrap();
            let p = asm.bundle_path(&st, &q, &z, b).unwrap();
            let e_l = (p.length - table.num(r, l_col)).abs();
            let mut e_ma = 0.0f64;
            for (j, &c) in ma_cols.iter().enumerate() {
                let mut qd = vec![0.0; n_q];
                qd[j] = 1.0;
                let sv = sk.state(&q, &qd, &z).unwrap();
                let ma: f64 = p
                    .forces
                    .iter()
                    .filter(|f| f.body != 0)
                    .map(|f| {
                        let v = sv[f.body - 1].velocity_of(f.point);
                        v[0] * f.direction[0] + v[1] * f.direction[1] + v[2] * f.direction[2]
                    })
                    .sum();
                e_ma = e_ma.max((ma - table.num(r, c)).abs());
            }
            let wraps = p.segments.iter().any(|s| s.contact.is_some());
            let w = worst.entry(muscle.clone()).or_default();
            *w = (w.0.max(e_l), w.1.max(e_ma), w.2 + usize::from(wraps));
            assert!(
                e_l <= LENGTH_TOL && e_ma <= MOMENT_ARM_TOL,
                "{name} {muscle} at {q:?}: length error {e_l:.3e} m, moment-arm error {e_ma:.3e} m"
            );
        }
        for (m, (l, ma, wrapped)) in &worst {
            eprintln!(
                "arm26 {name:<8} {m:<8} {} poses ({wrapped} wrapped): max error length {l:.2e} m, moment arm {ma:.2e} m",
                table.rows.len() / 2
            );
        }
        // wrapped poses are exercised (BIClong's only wrap is the
        // ellipsoid)
        assert!(worst.values().all(|w| w.2 >= 5), "{worst:?}");
    }
}

/// Rajagopal's moment arms (moment_arms.csv: OpenSim's non-zero ones about
/// every coordinate at frame 0 and the combined poses, about the swept
/// coordinate and the ones it couples at each sweep frame), with its
/// couplers (OpenSim's MomentArmSolver moves a coupled coordinate along):
/// every listed value within MOMENT_ARM_TOL, and wmido's zero (below
/// 1e-9 m) wherever OpenSim's is at the poses where every coordinate was
/// computed.
#[test]
fn rajagopal_moment_arms_match_opensim() {
    let Some(data) = data() else { return };
    let file = "rajagopal/Rajagopal2016.osim";
    let path = data.join(file);
    let asm = Assembler::new(&imported(&data, "rajagopal", file), Default::default()).unwrap();
    let q = reference_frames("rajagopal", &path, asm.skeleton());
    let table = Table::read(&reference_dir("rajagopal").join("moment_arms.csv"));
    check_model_hash(&table, &path);
    let muscles: Vec<String> = asm.bundles().into_iter().map(|(n, _, _)| n).collect();
    let coords = asm.skeleton().coordinate_names().to_vec();
    let n_q = coords.len();
    let mut listed: BTreeMap<usize, Vec<(usize, usize, f64)>> = BTreeMap::new();
    for r in 0..table.rows.len() {
        let frame: usize = table.rows[r][0].parse().unwrap();
        let b = muscles.iter().position(|n| *n == table.rows[r][1]).unwrap();
        let j = coords.iter().position(|n| *n == table.rows[r][2]).unwrap();
        listed
            .entry(frame)
            .or_default()
            .push((b, j, table.num(r, 3)));
    }
    let poses: Vec<usize> = std::iter::once(0).chain(q.len() - 4..q.len()).collect();
    let (mut lengths, mut arms) = (vec![0.0; muscles.len()], vec![0.0; muscles.len() * n_q]);
    let (mut worst, mut worst_zero, mut compared) = (0.0f64, 0.0f64, 0);
    for (&frame, rows) in &listed {
        wmido::pipeline::muscle_analysis::lengths_and_moment_arms(
            &asm,
            &q[frame],
            &mut lengths,
            &mut arms,
        )
        .unwrap();
        for &(b, j, v) in rows {
            let e = (arms[b * n_q + j] - v).abs();
            assert!(
                e <= MOMENT_ARM_TOL,
                "frame {frame} {} about {}: {} vs OpenSim {v} ({e:.2e})",
                muscles[b],
                coords[j],
                arms[b * n_q + j]
            );
            worst = worst.max(e);
            compared += 1;
        }
        if poses.contains(&frame) {
            for b in 0..muscles.len() {
                for j in 0..n_q {
                    if !rows.iter().any(|&(rb, rj, _)| rb == b && rj == j) {
                        worst_zero = worst_zero.max(arms[b * n_q + j].abs());
                    }
                }
            }
        }
    }
    eprintln!(
        "rajagopal moment arms: {compared} non-zero values over {} frames within {worst:.1e} m; zeros within {worst_zero:.1e} m",
        listed.len()
    );
    assert!(compared > 1500, "{compared}");
    assert!(worst_zero <= 1e-9, "{worst_zero:e}");
}
