//! OpenSim's PointConstraint and WeldConstraint in the equations of motion
//! (their forces free unknowns): a joint cut free and closed again by a
//! constraint is the same mechanical system as the joint, so the muscle
//! solution must be the same and the constraint must carry the joint's
//! reaction.
//!
//! - arm2d's elbow hinge made a `custom` joint of its rotation and three
//!   free translations, the translations held at zero by a PointConstraint
//!   at the elbow: the constraint's force is the hinge's reaction force.
//! - arm2d's elbow made a weld joint, against the elbow as a `custom` joint
//!   of six free coordinates held by a WeldConstraint: the constraint's
//!   force and couple are the weld's reactions.
//! - The thoracoscapular model read from its `.osim` with its AC
//!   PointConstraint: every frame of its static motion solved with ideal
//!   muscles and reserves.

mod common;

use std::path::PathBuf;

use wmido::biomech::assembly::ForceModel;
use wmido::formats::model::parse_model;
use wmido::formats::motion::{read_motion, Motion};
use wmido::formats::osim::{read_osim, to_model_file};
use wmido::pipeline::prepare::{prepare, PrepareOptions, Prepared};
use wmido_core::{FrameResult, Method, SolveStatus};

fn arm2d() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d")
}

/// arm2d's model text with its elbow joint `[[joint]]` table replaced by
/// `joint` (and no default motion).
fn arm2d_with_elbow(joint: &str) -> String {
    let text = std::fs::read_to_string(arm2d().join("model.toml")).unwrap();
    let start = text.find("[[joint]]\nname = \"elbow\"").unwrap();
    let end = start + text[start..].find("\n\n").unwrap();
    let out = format!("{}{joint}{}", &text[..start], &text[end..]);
    out.replace("default_motion = \"abduction.csv\"\n", "")
}

/// A custom transform axis: `axis`, of coordinate `c` (identity) or none
/// (zero).
fn axis(a: [f64; 3], c: Option<&str>) -> String {
    let a = format!("[{:.1}, {:.1}, {:.1}]", a[0], a[1], a[2]);
    match c {
        Some(c) => {
            format!(
                "  {{ axis = {a}, coordinate = \"{c}\", function = {{ linear = [1.0, 0.0] }} }},\n"
            )
        }
        None => format!("  {{ axis = {a}, function = {{ constant = 0.0 }} }},\n"),
    }
}

/// The elbow as a `custom` joint whose six axes (rotation x, y, z,
/// translation x, y, z) have the coordinates `coords` (in that order),
/// and `constraint` after it.
fn custom_elbow(coords: [Option<&str>; 6], constraint: &str) -> String {
    let e = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut order: Vec<&str> = Vec::new();
    // a custom joint lists its coordinates in order of first use
    for c in coords.iter().flatten() {
        order.push(c);
    }
    let mut t = String::from(
        "[[joint]]\nname = \"elbow\"\nkind = \"custom\"\nparent = \"humerus\"\nchild = \"forearm\"\nparent_location = [0.0, -0.30, 0.0]\nchild_location = [0.0, 0.0, 0.0]\n",
    );
    t += &format!(
        "coordinates = [{}]\ntransform = [\n",
        order
            .iter()
            .map(|c| format!("\"{c}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (k, c) in coords.iter().enumerate() {
        t += &axis(e[k % 3], *c);
    }
    t += "]\n\n";
    t += constraint;
    t
}

/// arm2d's abduction with `columns`: a column of the file by name, or
/// zeros.
fn motion(columns: &[&str]) -> Motion {
    let m = read_motion(&arm2d().join("abduction.csv")).unwrap();
    let zeros = vec![0.0; m.time.len()];
    Motion {
        names: columns.iter().map(|c| c.to_string()).collect(),
        values: columns
            .iter()
            .map(|c| m.column(c).map_or(zeros.clone(), <[f64]>::to_vec))
            .collect(),
        time: m.time.clone(),
        in_degrees: false,
        labels_at: None,
    }
}

fn prepared(text: &str, columns: &[&str]) -> Prepared {
    let model = parse_model(text, "test.toml").unwrap();
    prepare(&model, &motion(columns), &PrepareOptions::default()).unwrap()
}

/// Per frame: status, activations, reactions by label.
type Run = Vec<(SolveStatus, Vec<f64>, Vec<(String, f64)>)>;

fn run(p: &Prepared) -> Run {
    let method = Method::so();
    let mut ws = p.workspace(&method);
    let mut m = p.marcher(p.criterion, method, &mut ws).unwrap();
    let mut out = Vec::new();
    let labels = p.reaction_labels.clone();
    let mut sink = |r: &FrameResult<'_>| {
        let reactions = labels.iter().cloned().zip(r.reactions.iter().copied());
        out.push((r.status, r.activations.to_vec(), reactions.collect()));
    };
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).unwrap();
    }
    m.finish(&mut sink);
    out
}

fn reaction(frame: &[(String, f64)], label: &str) -> f64 {
    frame
        .iter()
        .find(|(l, _)| l == label)
        .unwrap_or_else(|| panic!("no reaction `{label}`"))
        .1
}

/// Largest difference of the activations and of the reaction pairs
/// `(joint label, constraint label)` over all frames, and the largest
/// reaction size (N or N·m).
fn compare(a: &Run, b: &Run, pairs: &[(&str, &str)]) -> (f64, f64, f64) {
    assert_eq!(a.len(), b.len());
    let (mut da, mut dr, mut size) = (0.0f64, 0.0f64, 0.0f64);
    for ((sa, aa, ra), (sb, ab, rb)) in a.iter().zip(b) {
        assert_eq!(*sa, SolveStatus::Solved);
        assert_eq!(*sb, SolveStatus::Solved);
        assert_eq!(aa.len(), ab.len());
        for (x, y) in aa.iter().zip(ab) {
            da = da.max((x - y).abs());
        }
        for (ja, cb) in pairs {
            let (x, y) = (reaction(ra, ja), reaction(rb, cb));
            dr = dr.max((x - y).abs());
            size = size.max(x.abs());
        }
    }
    (da, dr, size)
}

#[test]
fn a_point_constraint_carries_the_hinge_reaction() {
    let hinge = prepared(
        &std::fs::read_to_string(arm2d().join("model.toml")).unwrap(),
        &["shoulder_elevation", "elbow_flexion"],
    );
    let constraint = "[[point_constraint]]\nname = \"elbow_ball\"\nbody_1 = \"humerus\"\nlocation_1 = [0.0, -0.30, 0.0]\nbody_2 = \"forearm\"\nlocation_2 = [0.0, 0.0, 0.0]\n";
    let text = arm2d_with_elbow(&custom_elbow(
        [
            None,
            None,
            Some("elbow_flexion"),
            Some("elbow_tx"),
            Some("elbow_ty"),
            Some("elbow_tz"),
        ],
        constraint,
    ));
    let closed = prepared(
        &text,
        &[
            "shoulder_elevation",
            "elbow_flexion",
            "elbow_tx",
            "elbow_ty",
            "elbow_tz",
        ],
    );
    let labels = &closed.reaction_labels;
    let at = labels
        .iter()
        .position(|l| l == "elbow_ball_on_forearm_in_ground_fx")
        .unwrap();
    assert_eq!(
        labels[at..at + 3],
        [
            "elbow_ball_on_forearm_in_ground_fx",
            "elbow_ball_on_forearm_in_ground_fy",
            "elbow_ball_on_forearm_in_ground_fz"
        ]
    );
    let (a, b) = (run(&hinge), run(&closed));
    let pairs = [
        (
            "elbow_on_forearm_in_ground_fx",
            "elbow_ball_on_forearm_in_ground_fx",
        ),
        (
            "elbow_on_forearm_in_ground_fy",
            "elbow_ball_on_forearm_in_ground_fy",
        ),
        (
            "elbow_on_forearm_in_ground_fz",
            "elbow_ball_on_forearm_in_ground_fz",
        ),
    ];
    let (da, dr, size) = compare(&a, &b, &pairs);
    eprintln!("point constraint: activations {da:e}, forces {dr:e} N (largest {size} N)");
    assert!(size > 1.0, "the elbow carries a force");
    assert!(da < 1e-6, "activations differ by {da:e}");
    assert!(dr < 1e-6 * size.max(1.0), "forces differ by {dr:e} N");
    // the custom joint's own force is zero: its translations are free
    for (_, _, r) in &b {
        for k in ["fx", "fy", "fz"] {
            let f = reaction(r, &format!("elbow_on_forearm_in_ground_{k}"));
            assert!(f.abs() < 1e-6 * size, "joint force {k} = {f}");
        }
    }
}

#[test]
fn a_weld_constraint_carries_the_weld_reactions() {
    let weld = "[[joint]]\nname = \"elbow\"\nkind = \"weld\"\nparent = \"humerus\"\nchild = \"forearm\"\nparent_location = [0.0, -0.30, 0.0]\nchild_location = [0.0, 0.0, 0.0]\ncoordinates = []\n";
    let joint = prepared(&arm2d_with_elbow(weld), &["shoulder_elevation"]);
    let constraint = "[[weld_constraint]]\nname = \"elbow_weld\"\nbody_1 = \"humerus\"\nlocation_1 = [0.0, -0.30, 0.0]\nbody_2 = \"forearm\"\nlocation_2 = [0.0, 0.0, 0.0]\n";
    let names = ["e_rx", "e_ry", "e_rz", "e_tx", "e_ty", "e_tz"];
    let text = arm2d_with_elbow(&custom_elbow(names.map(Some), constraint));
    let mut columns = vec!["shoulder_elevation"];
    columns.extend(names);
    let closed = prepared(&text, &columns);
    let (a, b) = (run(&joint), run(&closed));
    let pairs: Vec<(String, String)> = ["fx", "fy", "fz", "mx", "my", "mz"]
        .iter()
        .map(|k| {
            (
                format!("elbow_on_forearm_in_ground_{k}"),
                format!("elbow_weld_on_forearm_in_ground_{k}"),
            )
        })
        .collect();
    let pairs: Vec<(&str, &str)> = pairs
        .iter()
        .map(|(x, y)| (x.as_str(), y.as_str()))
        .collect();
    let (da, dr, size) = compare(&a, &b, &pairs);
    eprintln!("weld constraint: activations {da:e}, wrench {dr:e} (largest {size})");
    assert!(size > 1.0, "the elbow carries a load");
    assert!(da < 1e-6, "activations differ by {da:e}");
    assert!(dr < 1e-6 * size.max(1.0), "wrenches differ by {dr:e}");
}

#[test]
fn constraints_are_checked() {
    let base = std::fs::read_to_string(arm2d().join("model.toml")).unwrap();
    let bad = |extra: &str, field: &str, message: &str| {
        let e = parse_model(&format!("{base}\n{extra}"), "m.toml").unwrap_err();
        assert_eq!(e.field, field, "{e}");
        assert!(e.message.contains(message), "{e}");
        assert!(e.line > 0, "{e}");
    };
    let point = |b1: &str, b2: &str| {
        format!("[[point_constraint]]\nname = \"p\"\nbody_1 = \"{b1}\"\nlocation_1 = [0.0, 0.0, 0.0]\nbody_2 = \"{b2}\"\nlocation_2 = [0.0, 0.0, 0.0]\n")
    };
    bad(
        &point("humerus", "tibia"),
        "point_constraint[0].body_2",
        "unknown body `tibia`",
    );
    bad(
        &point("humerus", "humerus"),
        "point_constraint[0].body_2",
        "also body_1",
    );
    bad(
        &format!(
            "{}\n{}",
            point("humerus", "forearm"),
            point("ground", "forearm")
        ),
        "point_constraint[1].name",
        "duplicate constraint `p`",
    );
    bad(
        "[[weld_constraint]]\nname = \"w\"\nbody_1 = \"humerus\"\nlocation_1 = [0.0, 0.0, 0.0]\nbody_2 = \"forearm\"\n",
        "location_2",
        "missing field",
    );
}

/// The thoracoscapular model with its AC PointConstraint: read, converted
/// (the constraint on the clavicle and scapula at OpenSim's locations) and
/// solved on its static motion, ideal muscles and reserves of 100 N·m,
/// every frame feasible.
#[test]
fn thoracoscapular_assembles_with_its_ac_constraint() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let dir = data.join("thoracoscapular");
    let path = dir.join("ThoracoscapularShoulderModel.osim");
    let osim = read_osim(&path).unwrap();
    assert_eq!(osim.point_constraints.len(), 1);
    let model = to_model_file(&osim, &path.display().to_string()).unwrap();
    let ac = &model.point_constraint[0];
    assert_eq!(ac.name.get_ref(), "AC");
    assert_eq!(ac.body_1.get_ref(), "clavicle");
    assert_eq!(ac.body_2.get_ref(), "scapula");
    assert_eq!(ac.location_1.value(), [-0.02924, 0.02024, 0.12005]);
    assert_eq!(ac.location_2.value(), [-0.01357, 0.00011, -0.01523]);
    let motion = read_motion(&dir.join("ThorascapularShoulderModel_static.mot")).unwrap();
    let options = PrepareOptions {
        reserves: Some(100.0),
        force_model: ForceModel::Ideal,
        ..PrepareOptions::default()
    };
    // the static motion is not assembled (OpenSim's analyses would move
    // the coordinates onto the constraint): its AC points are apart
    let asm = wmido::biomech::assembly::Assembler::new(&model, Default::default()).unwrap();
    let sk = asm.skeleton();
    let mut q = vec![0.0; sk.n_q()];
    for (c, name) in sk.coordinate_names().iter().enumerate() {
        q[c] = motion.column(name).unwrap()[0];
    }
    let gaps = asm.constraint_gaps(&q).unwrap();
    eprintln!("static motion, frame 0: {gaps:?}");
    assert_eq!(gaps.len(), 1);
    assert!(gaps[0].1 > 1e-3 && gaps[0].2 == 0.0);
    let p = prepare(&model, &motion, &options).unwrap();
    let r = run(&p);
    assert_eq!(r.len(), motion.time.len());
    for (status, _, reactions) in &r {
        assert_eq!(*status, SolveStatus::Solved);
        let f: Vec<f64> = ["fx", "fy", "fz"]
            .iter()
            .map(|k| reaction(reactions, &format!("AC_on_scapula_in_ground_{k}")))
            .collect();
        eprintln!("AC force on the scapula: {f:?} N");
        assert!(f.iter().all(|v| v.is_finite()));
    }
}

/// A reference CSV of `host/tests/opensim_ref`: its `#` header lines, the
/// column labels and the rows.
fn reference(folder: &str, file: &str) -> (Vec<String>, Vec<String>, Vec<Vec<String>>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref")
        .join(folder)
        .join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let (header, rest): (Vec<&str>, Vec<&str>) = text.lines().partition(|l| l.starts_with('#'));
    let split = |l: &str| l.split(',').map(str::to_string).collect::<Vec<_>>();
    (
        header.iter().map(|h| h.to_string()).collect(),
        split(rest[0]),
        rest[1..].iter().map(|l| split(l)).collect(),
    )
}

/// Rajagopal's right knee is coupled to `knee_angle_r_beta` by a
/// CoordinateCouplerConstraint: `wmido muscle-analysis`'s moment arms
/// (the unit speed projected onto the couplers, OpenSim's
/// MomentArmSolver) against OpenSim's `computeMomentArm` over a sweep of
/// the knee (opensim/ref_coupled_moment_arms.py), about the right leg's
/// coordinates, the coupled `knee_angle_r_beta` included.
#[test]
fn rajagopal_coupled_moment_arms_match_opensim() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let path = data.join("rajagopal/Rajagopal2016.osim");
    let (header, columns, coords) = reference("coupled_moment_arms", "rajagopal_coordinates.csv");
    let digest = {
        use sha2::{Digest, Sha256};
        let d = Sha256::digest(std::fs::read(&path).unwrap());
        d.iter().map(|x| format!("{x:02x}")).collect::<String>()
    };
    assert!(
        header
            .iter()
            .any(|h| h.ends_with(&format!("sha256 {digest}"))),
        "{} changed since the references were computed: run python3 opensim/references.py",
        path.display()
    );
    let o = wmido::formats::osim::read_osim_skeleton(&path).unwrap();
    let model = to_model_file(&o, &path.display().to_string()).unwrap();
    let asm = wmido::biomech::assembly::Assembler::new(&model, Default::default()).unwrap();
    let sk = asm.skeleton();
    let n_q = sk.n_q();
    let names: Vec<String> = asm.bundles().into_iter().map(|(n, _, _)| n).collect();
    let (_, arm_columns, rows) = reference("coupled_moment_arms", "rajagopal_moment_arms.csv");
    let arm_coordinates: Vec<usize> = arm_columns[3..]
        .iter()
        .map(|c| sk.coordinate_index(c.strip_prefix("ma_").unwrap()).unwrap())
        .collect();
    let (mut lengths, mut arms) = (vec![0.0; names.len()], vec![0.0; names.len() * n_q]);
    let (mut worst_length, mut worst_arm, mut compared) = (0.0f64, 0.0f64, 0);
    for frame in &coords {
        let mut q = vec![0.0; n_q];
        for (c, v) in columns[1..].iter().zip(&frame[1..]) {
            q[sk.coordinate_index(c).unwrap()] = v.parse().unwrap();
        }
        wmido::pipeline::muscle_analysis::lengths_and_moment_arms(
            &asm,
            &q,
            &mut lengths,
            &mut arms,
        )
        .unwrap();
        for r in rows.iter().filter(|r| r[0] == frame[0]) {
            let b = names.iter().position(|n| *n == r[1]).unwrap();
            worst_length = worst_length.max((lengths[b] - r[2].parse::<f64>().unwrap()).abs());
            for (k, &j) in arm_coordinates.iter().enumerate() {
                let want: f64 = r[3 + k].parse().unwrap();
                worst_arm = worst_arm.max((arms[b * n_q + j] - want).abs());
            }
            compared += 1;
        }
    }
    eprintln!(
        "rajagopal coupled moment arms: {compared} muscle-frames, lengths {worst_length:.1e} m, moment arms {worst_arm:.1e} m"
    );
    assert_eq!(compared, rows.len());
    assert!(worst_length < 1e-6, "lengths differ by {worst_length:e} m");
    assert!(worst_arm < 1e-5, "moment arms differ by {worst_arm:e} m");
}

/// The `.osim` reader's constraints: sockets written relative
/// (`../bodyset/…`), as a joint's frame (`/jointset/<joint>/<frame>`: its
/// base body, the point constraint's location not moved by the frame's
/// offset, as OpenSim hands it to Simbody), a weld's own offset frame on a
/// massless body merged into its parent (the frame carried onto the kept
/// body), the ground; a constraint not enforced is listed as ignored.
#[test]
fn osim_constraint_sockets_and_merged_bodies() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let path = data.join("thoracoscapular/ThoracoscapularShoulderModel.osim");
    let text = std::fs::read_to_string(&path).unwrap();
    let welds = r#"<WeldConstraint name="off"><isEnforced>false</isEnforced><socket_frame1>/bodyset/hand</socket_frame1><socket_frame2>/ground</socket_frame2></WeldConstraint>
<WeldConstraint name="w2"><isEnforced>true</isEnforced><frames><PhysicalOffsetFrame name="w2_hand"><socket_parent>/bodyset/hand</socket_parent><translation>0.01 0.02 0.03</translation><orientation>0.1 0 0</orientation></PhysicalOffsetFrame></frames><socket_frame1>w2_hand</socket_frame1><socket_frame2>/ground</socket_frame2></WeldConstraint>
</objects>"#;
    let start = text.find("<ConstraintSet").unwrap();
    let end = start + text[start..].find("</objects>").unwrap();
    let set = text[start..end]
        .replace(
            "<socket_body_1>/bodyset/clavicle</socket_body_1>",
            "<socket_body_1>../bodyset/clavicle</socket_body_1>",
        )
        .replace(
            "<socket_body_2>/bodyset/scapula</socket_body_2>",
            "<socket_body_2>/jointset/GlenoHumeral/scapula_offset</socket_body_2>",
        );
    let text = format!(
        "{}{set}{welds}{}",
        &text[..start],
        &text[end + "</objects>".len()..]
    )
    .replace("<mass>0.46537615926635378</mass>", "<mass>0</mass>");
    let osim = wmido::formats::osim::parse_osim(&text, "t.osim").unwrap();
    assert!(
        osim.ignored
            .iter()
            .any(|i| i.contains("off") && i.contains("not enforced")),
        "{:?}",
        osim.ignored
    );
    let model = to_model_file(&osim, "t.osim").unwrap();
    let ac = &model.point_constraint[0];
    assert_eq!(
        (ac.body_1.get_ref().as_str(), ac.body_2.get_ref().as_str()),
        ("clavicle", "scapula")
    );
    assert_eq!(ac.location_2.value(), [-0.01357, 0.00011, -0.01523]);
    assert_eq!(model.weld_constraint.len(), 1);
    let w = &model.weld_constraint[0];
    // the hand is merged into the radius at the weld joint's offset
    assert_eq!(w.body_1.get_ref(), "radius");
    let want = [0.018 + 0.01, -0.242 + 0.02, 0.025 + 0.03];
    for (x, y) in w.location_1.value().iter().zip(want) {
        assert!((x - y).abs() < 1e-15, "{x} vs {y}");
    }
    assert_eq!(w.orientation_1.value(), [0.1, 0.0, 0.0]);
    assert_eq!(w.body_2.get_ref(), "ground");
    let asm = wmido::biomech::assembly::Assembler::new(&model, Default::default()).unwrap();
    let labels = asm.reaction_labels();
    assert!(labels.contains(&"w2_on_ground_in_ground_mz".to_string()));
}

/// A pendulum closed by a PointConstraint: a rod (mass `m`, centre of
/// mass at its body origin, `I_zz` about it) on a free joint, its point
/// `(0, d, 0)` held to the ground's origin. Swinging about z at angle `θ`
/// with rate `w` and the acceleration the pendulum has,
/// `α = −m g d sin θ / (I_zz + m d²)`, the equations of motion hold
/// (residual at rounding), the free joint carries nothing and the
/// constraint's force on the rod is `m (a_com − g)`, `a_com = α × p + ω ×
/// (ω × p)`; with any other acceleration they do not hold.
#[test]
fn a_pendulum_held_by_a_point_constraint_has_the_analytic_force() {
    let (m, izz, d, g) = (2.0, 0.05, 0.3, 9.81);
    let text = format!(
        r#"
[model]
name = "pendulum"
gravity = [0.0, -{g}, 0.0]
source = "ours: an analytic test"
[[body]]
name = "rod"
mass = {m}
com = [0.0, 0.0, 0.0]
inertia = [0.05, 0.01, {izz}]
[[joint]]
name = "free"
kind = "free"
parent = "ground"
child = "rod"
parent_location = [0.0, 0.0, 0.0]
child_location = [0.0, 0.0, 0.0]
coordinates = ["rx", "ry", "rz", "tx", "ty", "tz"]
[[point_constraint]]
name = "pivot"
body_1 = "ground"
location_1 = [0.0, 0.0, 0.0]
body_2 = "rod"
location_2 = [0.0, {d}, 0.0]
"#
    );
    let model = parse_model(&text, "pendulum.toml").unwrap();
    let asm = wmido::biomech::assembly::Assembler::new(&model, Default::default()).unwrap();
    let labels = asm.reaction_labels();
    let at = labels
        .iter()
        .position(|l| l == "pivot_on_rod_in_ground_fx")
        .unwrap();
    let solve = |theta: f64, w: f64, alpha: f64| {
        let (s, c) = theta.sin_cos();
        let p = [d * s, -d * c];
        let v = [w * d * c, w * d * s];
        let a = [alpha * d * c - w * w * d * s, alpha * d * s + w * w * d * c];
        // speeds of a free joint: ω in the parent frame, then ṗ
        let q = [0.0, 0.0, theta, p[0], p[1], 0.0];
        let u = [0.0, 0.0, w, v[0], v[1], 0.0];
        let du = [0.0, 0.0, alpha, a[0], a[1], 0.0];
        assert!(asm.constraint_gaps(&q).unwrap()[0].1 < 1e-15);
        let f = asm.frame(&q, &u, &du).unwrap();
        let dims = asm.dims();
        let n = dims.reactions + dims.bundles;
        let mat =
            nalgebra::DMatrix::from_fn(dims.equations, dims.reactions, |r, k| f.eom_mat[r * n + k]);
        let rhs = nalgebra::DVector::from_column_slice(&f.eom_rhs);
        let lambda = mat.clone().svd(true, true).solve(&rhs, 1e-12).unwrap();
        let residual = (&mat * &lambda - &rhs).norm();
        let want = [m * a[0], m * (a[1] + g), 0.0];
        (lambda, residual, want)
    };
    for (theta, w) in [(0.0, 0.0), (0.4, 0.0), (-0.7, 2.0), (1.2, -3.0)] {
        let alpha = -m * g * d * f64::sin(theta) / (izz + m * d * d);
        let (lambda, residual, want) = solve(theta, w, alpha);
        assert!(residual < 1e-12, "θ {theta}: residual {residual:e}");
        for k in 0..3 {
            assert!(
                (lambda[at + k] - want[k]).abs() < 1e-12,
                "θ {theta}: f{k} {} vs {}",
                lambda[at + k],
                want[k]
            );
        }
        for k in 0..6 {
            assert!(lambda[k].abs() < 1e-12, "free joint {k}: {}", lambda[k]);
        }
        if theta != 0.0 {
            let (_, residual, _) = solve(theta, w, alpha + 0.1);
            assert!(
                residual > 1e-3,
                "θ {theta}: a wrong α is consistent ({residual:e})"
            );
        }
    }
}
