//! `[[actuator]]` columns (issue #17 item 2) against analytic equations: a
//! pendulum without muscles whose one actuator must carry its inverse
//! dynamics moment `(I_z + m l²) θ̈ + m g l sin θ` alone (a
//! CoordinateActuator, a TorqueActuator about the hinge axis, a
//! PointActuator at the rod's tip), the control bounds, and OpenSim's
//! actuator classes read from a `.osim` ForceSet.

mod common;

use wmido::biomech::assembly::Assembler;
use wmido::formats::model::{parse_model, ModelFile};
use wmido::formats::osim::{parse_osim, to_model_file};
use wmido_core::{Criterion, FrameResult, Marcher, Method, Model, Settings, SolveStatus};

/// A rod on a hinge about z at (0, 1, 0), its COM 0.4 m below.
const PENDULUM: &str = r#"
[model]
name = "pendulum"
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "rod"
mass = 2.0
com = [0.0, -0.4, 0.0]
inertia = [0.05, 0.03, 0.07]

[[joint]]
name = "pivot"
kind = "hinge"
parent = "ground"
child = "rod"
parent_location = [0.0, 1.0, 0.0]
child_location = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
coordinates = ["theta"]
"#;

const M: f64 = 2.0;
const L: f64 = 0.4;
const IZ: f64 = 0.07;
const G: f64 = 9.81;

/// The pendulum's inverse-dynamics moment about z, N·m.
fn moment(th: f64, thdd: f64) -> f64 {
    (IZ + M * L * L) * thdd + M * G * L * th.sin()
}

fn pendulum(actuators: &str) -> ModelFile {
    parse_model(&format!("{PENDULUM}\n{actuators}"), "pendulum.toml").unwrap()
}

/// SO (Σ a²) of one frame `(θ, θ̇, θ̈)` of `model`: status and controls.
fn solve(model: &ModelFile, th: f64, thd: f64, thdd: f64) -> (SolveStatus, Vec<f64>) {
    let asm = Assembler::new(model, Default::default()).unwrap();
    let frame = asm.frame(&[th], &[thd], &[thdd]).unwrap();
    let dims = asm.dims();
    let bundles = asm.bundles();
    let volume: Vec<f64> = bundles.iter().map(|b| b.1).collect();
    let pcsa: Vec<f64> = bundles.iter().map(|b| b.2).collect();
    let weight = vec![1.0; dims.bundles];
    let (lower, upper) = asm.activation_bounds();
    let model = Model {
        dims,
        volume: &volume,
        pcsa: &pcsa,
        weight: &weight,
        nonnegative: &[],
        gh: None,
    };
    let method = Method::so();
    let mut ws = vec![0.0; Marcher::workspace_len(&dims, false, &method, 1)];
    let mut idx = vec![0; Marcher::index_len(&dims, false, &method, 1)];
    let mut m = Marcher::new(
        model,
        Criterion::SumSquares,
        method,
        Settings::default(),
        1,
        &mut ws,
        &mut idx,
    )
    .unwrap()
    .with_activation_bounds(&lower, &upper)
    .unwrap();
    let mut out = None;
    let mut sink = |r: &FrameResult<'_>| out = Some((r.status, r.activations.to_vec()));
    let f = wmido::pipeline::prepare::Problem::frame(0.0, &frame);
    m.push(&f, &mut sink).unwrap();
    m.finish(&mut sink);
    out.unwrap()
}

const POSES: [(f64, f64, f64); 3] = [(0.3, 1.2, -2.0), (-1.1, -0.4, 3.5), (2.0, 0.0, 0.0)];

#[test]
fn a_coordinate_actuator_carries_the_inverse_dynamics_moment() {
    let model = pendulum(
        r#"
[[actuator]]
name = "drive"
kind = "coordinate"
coordinate = "theta"
optimal_force = 5.0
"#,
    );
    for (th, thd, thdd) in POSES {
        let (status, a) = solve(&model, th, thd, thdd);
        assert_eq!(status, SolveStatus::Solved);
        let want = moment(th, thdd);
        assert!(
            (a[0] * 5.0 - want).abs() < 1e-6 * want.abs().max(1.0),
            "{a:?}·5 vs {want}"
        );
    }
}

#[test]
fn a_torque_actuator_carries_the_moment_about_its_axis() {
    // global axis −z on the rod: the control is minus the moment; in the
    // rod's frame (torque_is_global false) the same, the hinge's axis is z
    // in both frames
    for global in [true, false] {
        let model = pendulum(&format!(
            r#"
[[actuator]]
name = "motor"
kind = "torque"
body_a = "rod"
axis = [0.0, 0.0, -2.0]
torque_is_global = {global}
optimal_force = 4.0
"#
        ));
        for (th, thd, thdd) in POSES {
            let (status, a) = solve(&model, th, thd, thdd);
            assert_eq!(status, SolveStatus::Solved);
            let want = -moment(th, thdd);
            assert!(
                (a[0] * 4.0 - want).abs() < 1e-6 * want.abs().max(1.0),
                "{a:?}·4 vs {want}"
            );
        }
    }
    // ground as body_a, the rod as body_b: the couple on the rod is −T
    let model = pendulum(
        r#"
[[actuator]]
name = "motor"
kind = "torque"
body_a = "ground"
body_b = "rod"
optimal_force = 4.0
"#,
    );
    let (th, _, thdd) = POSES[0];
    let (_, a) = solve(&model, th, 0.0, thdd);
    assert!((a[0] * 4.0 + moment(th, thdd)).abs() < 1e-6);
}

#[test]
fn a_point_actuator_at_the_tip_carries_the_moment() {
    // a force along the rod's x at its tip (0, −2l, 0): moment about z of
    // x̂ × (−2l ŷ)… r × f = (0, −2l, 0) × (F, 0, 0) = (0, 0, 2lF)
    let model = pendulum(
        r#"
[[actuator]]
name = "push"
kind = "point"
body = "rod"
point = [0.0, -0.8, 0.0]
direction = [1.0, 0.0, 0.0]
optimal_force = 10.0
"#,
    );
    for (th, thd, thdd) in POSES {
        let (status, a) = solve(&model, th, thd, thdd);
        assert_eq!(status, SolveStatus::Solved);
        let want = moment(th, thdd) / (2.0 * L);
        assert!(
            (a[0] * 10.0 - want).abs() < 1e-6 * want.abs().max(1.0),
            "{a:?}·10 vs {want}"
        );
    }
    // a ground-fixed horizontal force at the tip's place: moment 2l cos θ F
    let (th, _, thdd) = POSES[0];
    let tip = [2.0 * L * th.sin(), 1.0 - 2.0 * L * th.cos(), 0.0];
    let model = pendulum(&format!(
        r#"
[[actuator]]
name = "push"
kind = "point"
body = "rod"
point = [{}, {}, 0.0]
point_is_global = true
direction = [1.0, 0.0, 0.0]
force_is_global = true
"#,
        tip[0], tip[1]
    ));
    let (_, a) = solve(&model, th, 0.0, thdd);
    let want = moment(th, thdd) / (2.0 * L * th.cos());
    assert!(
        (a[0] - want).abs() < 1e-6 * want.abs().max(1.0),
        "{a:?} vs {want}"
    );
}

#[test]
fn two_actuators_share_as_sum_of_squares_and_bounds_hold() {
    // two coordinate actuators of 1 and 3 N·m: min a1² + a2² s.t. a1 + 3 a2
    // = τ gives a = τ (1, 3) / 10
    let two = r#"
[[actuator]]
name = "weak"
kind = "coordinate"
coordinate = "theta"
optimal_force = 1.0

[[actuator]]
name = "strong"
kind = "coordinate"
coordinate = "theta"
optimal_force = 3.0
"#;
    let (th, thd, thdd) = POSES[0];
    let tau = moment(th, thdd);
    let (_, a) = solve(&pendulum(two), th, thd, thdd);
    assert!(
        (a[0] - tau / 10.0).abs() < 1e-6 && (a[1] - 3.0 * tau / 10.0).abs() < 1e-6,
        "{a:?}"
    );
    // the strong one capped at |a| <= 0.1 · |τ|/3: the weak one takes the rest
    let cap = 0.1 * tau.abs() / 3.0;
    let bounded = two.replace(
        "optimal_force = 3.0",
        &format!(
            "optimal_force = 3.0\nmin_control = {}\nmax_control = {cap}",
            -cap
        ),
    );
    let (status, a) = solve(&pendulum(&bounded), th, thd, thdd);
    assert_eq!(status, SolveStatus::Solved);
    assert!((a[1].abs() - cap).abs() < 1e-6, "{a:?}");
    assert!((a[0] + 3.0 * a[1] - tau).abs() < 1e-6, "{a:?}");
}

#[test]
fn bad_actuator_tables_are_errors_naming_the_field() {
    for (table, field) in [
        (
            "kind = \"coordinate\"\noptimal_force = 1.0",
            "actuator[0].coordinate",
        ),
        (
            "kind = \"coordinate\"\ncoordinate = \"theta\"\noptimal_force = -1.0",
            "actuator[0].optimal_force",
        ),
        (
            "kind = \"coordinate\"\ncoordinate = \"theta\"\nmin_control = 1.0\nmax_control = 0.0",
            "actuator[0].min_control",
        ),
        (
            "kind = \"coordinate\"\ncoordinate = \"theta\"\nbody = \"rod\"",
            "actuator[0].body",
        ),
        (
            "kind = \"torque\"\nbody_a = \"nowhere\"",
            "actuator[0].body_a",
        ),
        (
            "kind = \"point\"\nbody = \"rod\"\ndirection = [0.0, 0.0, 0.0]",
            "actuator[0].direction",
        ),
    ] {
        let text = format!("{PENDULUM}\n[[actuator]]\nname = \"x\"\n{table}\n");
        let e = parse_model(&text, "pendulum.toml").unwrap_err();
        assert_eq!(e.field, field, "{e}");
        assert!(e.line > 0, "{e}");
    }
    let model =
        pendulum("[[actuator]]\nname = \"x\"\nkind = \"coordinate\"\ncoordinate = \"phi\"\n");
    let e = Assembler::new(&model, Default::default()).err().unwrap();
    assert!(
        e.to_string().contains("phi") && e.to_string().contains("`x`"),
        "{e}"
    );
}

/// A one-body OpenSim model: a rod on a PinJoint about z, with `forces`
/// in its ForceSet.
fn osim_pendulum(forces: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
<Model name="pendulum">
<gravity>0 -9.81 0</gravity>
<BodySet><objects>
<Body name="rod"><mass>2</mass><mass_center>0 -0.4 0</mass_center><inertia>0.05 0.03 0.07 0 0 0</inertia></Body>
</objects></BodySet>
<JointSet><objects>
<PinJoint name="pivot">
<socket_parent_frame>ground_offset</socket_parent_frame>
<socket_child_frame>rod_offset</socket_child_frame>
<coordinates><Coordinate name="theta"><range>-3 3</range></Coordinate></coordinates>
<frames>
<PhysicalOffsetFrame name="ground_offset"><socket_parent>/ground</socket_parent><translation>0 1 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
<PhysicalOffsetFrame name="rod_offset"><socket_parent>/bodyset/rod</socket_parent><translation>0 0 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
</frames>
</PinJoint>
</objects></JointSet>
<ForceSet><objects>
{forces}
</objects></ForceSet>
</Model>
</OpenSimDocument>
"#
    )
}

#[test]
fn opensim_actuators_are_read_from_the_force_set() {
    let text = osim_pendulum(
        r#"<CoordinateActuator name="drive"><coordinate>theta</coordinate><optimal_force>5</optimal_force><min_control>-Inf</min_control><max_control>Inf</max_control></CoordinateActuator>
<TorqueActuator name="motor"><bodyA>rod</bodyA><bodyB>ground</bodyB><axis>0 0 1</axis><optimal_force>2</optimal_force><min_control>-1</min_control><max_control>1</max_control></TorqueActuator>
<PointActuator name="push"><appliesForce>false</appliesForce><body>rod</body></PointActuator>
<ExpressionBasedCoordinateForce name="spring"><appliesForce>false</appliesForce></ExpressionBasedCoordinateForce>
<Thelen2003Muscle name="off"><appliesForce>false</appliesForce></Thelen2003Muscle>"#,
    );
    let o = parse_osim(&text, "pendulum.osim").unwrap();
    assert_eq!(o.actuators.len(), 2);
    assert!(o
        .ignored
        .iter()
        .any(|s| s.contains("push") && s.contains("appliesForce false")));
    assert!(o
        .ignored
        .iter()
        .any(|s| s.contains("spring") && s.contains("appliesForce false")));
    assert!(o
        .ignored
        .iter()
        .any(|s| s.contains("Thelen2003Muscle `off`") && s.contains("appliesForce false")));
    assert!(o.muscles.is_empty());
    let model = to_model_file(&o, "pendulum.osim").unwrap();
    assert_eq!(model.actuator.len(), 2);
    let asm = Assembler::new(&model, Default::default()).unwrap();
    let (lo, hi) = asm.activation_bounds();
    assert_eq!(lo, [f64::NEG_INFINITY, -1.0]);
    assert_eq!(hi, [f64::INFINITY, 1.0]);
    // Σ a²: min a1² + a2² s.t. 5 a1 + 2 a2 = τ → a = τ (5, 2) / 29
    let (th, thd, thdd) = POSES[0];
    let tau = moment(th, thdd);
    let (status, a) = solve(&model, th, thd, thdd);
    assert_eq!(status, SolveStatus::Solved);
    assert!(
        (a[0] - 5.0 * tau / 29.0).abs() < 1e-6 && (a[1] - 2.0 * tau / 29.0).abs() < 1e-6,
        "{a:?}"
    );
    // an unsupported force is still refused, by name and line
    let e = parse_osim(
        &osim_pendulum("<ElasticFoundationForce name=\"spring\"/>"),
        "p.osim",
    )
    .unwrap_err();
    assert!(e.to_string().contains("spring") && e.line > 0, "{e}");
    // a bad actuator is an error naming file, line and element
    let e = parse_osim(
        &osim_pendulum("<CoordinateActuator name=\"drive\"><coordinate>theta</coordinate><min_control>2</min_control><max_control>1</max_control></CoordinateActuator>"),
        "p.osim",
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("drive") && e.field.contains("min_control") && e.line > 0,
        "{e}"
    );
}

/// `wmido solve --actuators FILE` on arm26: the file's actuators become
/// columns of the outputs and are listed in summary.json; a bad file is an
/// error naming the file, line and element.
#[test]
fn cli_adds_an_actuator_file() {
    let Some(dir) = common::arm26_dir() else {
        return;
    };
    let tmp = std::env::temp_dir().join(format!("wmido-actuators-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref/so_bounds/arm26_actuators.xml");
    let run = |actuators: &std::path::Path, out: &std::path::Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
            .args(["solve", "--method", "so", "--criterion", "sumsq"])
            .args([
                "--muscle-model",
                "physiological",
                "--plots",
                "off",
                "--quiet",
            ])
            .arg("--model")
            .arg(dir.join("arm26.osim"))
            .arg("--motion")
            .arg(dir.join("arm26_InverseKinematics.mot"))
            .arg("--actuators")
            .arg(actuators)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap()
    };
    let out = tmp.join("ok");
    let r = run(&file, &out);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(out.join("activations.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "time,TRIlong,TRIlat,TRImed,BIClong,BICshort,BRA,shoulder_reserve,elbow_motor,hand_push"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["infeasible_frames"], 0);
    assert_eq!(s["actuators"][1]["name"], "elbow_motor");
    assert_eq!(s["actuators"][1]["kind"], "torque");
    assert_eq!(s["actuators"][1]["max_control"], 0.03);
    assert_eq!(s["actuators"][0]["min_control"], serde_json::Value::Null);
    // an unknown coordinate: file, line, element
    let bad = tmp.join("bad.xml");
    let text = std::fs::read_to_string(&file).unwrap().replace(
        "<coordinate>r_shoulder_elev</coordinate>",
        "<coordinate>r_knee</coordinate>",
    );
    std::fs::write(&bad, text).unwrap();
    let r = run(&bad, &tmp.join("bad"));
    assert!(!r.status.success());
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(
        e.contains("bad.xml")
            && e.contains(":5")
            && e.contains("shoulder_reserve")
            && e.contains("r_knee"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}

/// A pendulum held still at θ = −0.5 rad by a CoordinateActuator (a
/// constant negative control, `−m g l sin 0.5 / 5`) with WMIDO and
/// activation dynamics: the actuator has no rate rows (a muscle's would
/// let a negative activation only rise), every frame is solved with it.
#[test]
fn actuators_hold_negative_controls_under_activation_dynamics() {
    use wmido::formats::motion::read_motion;
    use wmido::pipeline::prepare::{prepare, PrepareOptions};
    let model = pendulum(
        "[[actuator]]\nname = \"drive\"\nkind = \"coordinate\"\ncoordinate = \"theta\"\noptimal_force = 5.0\n",
    );
    let dir = std::env::temp_dir().join(format!("wmido-act-ad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut text = String::from(
        "still\nversion=1\nnRows=50\nnColumns=2\ninDegrees=no\nendheader\ntime\ttheta\n",
    );
    for k in 0..50 {
        text.push_str(&format!("{}\t-0.5\n", k as f64 * 0.01));
    }
    let path = dir.join("still.mot");
    std::fs::write(&path, text).unwrap();
    let motion = read_motion(&path).unwrap();
    let p = prepare(&model, &motion, &PrepareOptions::default()).unwrap();
    let method = Method::wmido(10, 5, Some(Default::default()));
    let mut ws = p.workspace(&method);
    let mut m = p.marcher(Criterion::SumSquares, method, &mut ws).unwrap();
    let want = -M * G * L * 0.5f64.sin() / 5.0;
    let mut n = 0;
    let mut sink = |r: &FrameResult<'_>| {
        assert_eq!(r.status, SolveStatus::Solved, "frame {}", r.index);
        assert!(
            (r.activations[0] - want).abs() < 1e-6,
            "{:?} vs {want}",
            r.activations
        );
        n += 1;
    };
    for t in 0..p.frames.len() {
        m.push(&p.frame(t), &mut sink).unwrap();
    }
    m.finish(&mut sink);
    assert_eq!(n, 50);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A CoordinateActuator on a locked coordinate (Rajagopal2016's four wrist
/// actuators) enters no equation, as in OpenSim's SO, whose equations
/// leave locked coordinates out: its column is zero, every other
/// actuator's is not (it was a panic).
#[test]
fn an_actuator_on_a_locked_coordinate_enters_no_equation() {
    let Some(dir) = common::opensim_data() else {
        return;
    };
    let path = dir.join("rajagopal/Rajagopal2016.osim");
    let o = wmido::formats::osim::read_osim(&path).unwrap();
    let model = to_model_file(&o, &path.display().to_string()).unwrap();
    let asm = Assembler::new(&model, Default::default()).unwrap();
    let n = asm.skeleton().n_q();
    let f = asm
        .frame(&vec![0.0; n], &vec![0.0; n], &vec![0.0; n])
        .unwrap();
    let m = f.eom_rhs.len();
    let columns = f.eom_mat.len() / m;
    let nr = columns - asm.actuator_columns().end - asm.reserve_columns();
    let zero: Vec<&str> = asm
        .actuator_columns()
        .filter(|&c| (0..m).all(|r| f.eom_mat[r * columns + nr + c] == 0.0))
        .map(|c| {
            model.actuator[c - asm.actuator_columns().start]
                .name
                .get_ref()
                .as_str()
        })
        .collect();
    assert_eq!(asm.actuator_columns().len(), model.actuator.len());
    assert!(model.actuator.len() > 4);
    assert_eq!(
        zero,
        ["wrist_flex_r", "wrist_dev_r", "wrist_flex_l", "wrist_dev_l"]
    );
}

/// `[[coordinate_force]]` on the right-hand side: with a spring (`Q = −k
/// (θ − θ₀) − c θ̇`) or a limit force beyond its transition (`Q = −k_u
/// (θ − θ_u) − c θ̇`, OpenSim's degree-based properties converted), the
/// actuator carries the inverse-dynamics moment minus `Q`.
#[test]
fn coordinate_forces_take_their_share_of_the_moment() {
    let drive = r#"
[[actuator]]
name = "drive"
kind = "coordinate"
coordinate = "theta"
optimal_force = 5.0
"#;
    let deg = std::f64::consts::PI / 180.0;
    let spring = format!(
        "{drive}\n[[coordinate_force]]\nname = \"spring\"\nkind = \"spring\"\ncoordinate = \"theta\"\nstiffness = 3.0\nrest_length = 0.2\nviscosity = 0.5\n"
    );
    // upper limit 10°, stiffness 0.5 N·m/deg from 12°; lower far away
    let limit = format!(
        "{drive}\n[[coordinate_force]]\nname = \"stop\"\nkind = \"limit\"\ncoordinate = \"theta\"\nupper_stiffness = 0.5\nupper_limit = 10.0\nlower_limit = -170.0\ndamping = 0.02\ntransition = 2.0\n"
    );
    // SI units, no degree conversion
    let expression = format!(
        "{drive}\n[[coordinate_force]]\nname = \"law\"\nkind = \"expression\"\ncoordinate = \"theta\"\nexpression = \"-2*(q - 0.1)^3 - max(-1, min(1, 0.4*qdot))\"\n"
    );
    // (model text, Q(θ, θ̇), poses)
    type Case<'a> = (&'a str, &'a dyn Fn(f64, f64) -> f64, &'a [(f64, f64, f64)]);
    let cases: [Case<'_>; 3] = [
        (&spring, &|th, thd| -3.0 * (th - 0.2) - 0.5 * thd, &POSES),
        (
            &expression,
            &|th, thd| -2.0 * (th - 0.1f64).powi(3) - (0.4 * thd).clamp(-1.0, 1.0),
            &[(0.3, 1.2, -2.0), (2.0, 0.0, 0.0), (0.5, -7.0, 1.5)],
        ),
        (
            &limit,
            &|th, thd| -0.5 / deg * (th - 10.0 * deg) - 0.02 / deg * thd,
            &[(0.3, 1.2, -2.0), (2.0, 0.0, 0.0), (0.5, -0.7, 1.5)],
        ),
    ];
    for (text, q, poses) in cases {
        let model = pendulum(text);
        for &(th, thd, thdd) in poses {
            let (status, a) = solve(&model, th, thd, thdd);
            assert_eq!(status, SolveStatus::Solved);
            let want = moment(th, thdd) - q(th, thd);
            assert!(
                (a[0] * 5.0 - want).abs() < 1e-6 * want.abs().max(1.0),
                "{a:?}·5 vs {want}"
            );
        }
    }
}

#[test]
fn bad_coordinate_force_tables_are_errors_naming_the_field() {
    for (table, field) in [
        (
            "kind = \"limit\"\ntransition = 0.0",
            "coordinate_force[0].transition",
        ),
        (
            "kind = \"limit\"\nlower_stiffness = 0.0",
            "coordinate_force[0].lower_stiffness",
        ),
        (
            "kind = \"limit\"\nupper_limit = -1.0\nlower_limit = 1.0",
            "coordinate_force[0].lower_limit",
        ),
        (
            "kind = \"spring\"\ndamping = 1.0",
            "coordinate_force[0].damping",
        ),
        (
            "kind = \"limit\"\nviscosity = 1.0",
            "coordinate_force[0].viscosity",
        ),
        (
            "kind = \"spring\"\nexpression = \"q\"",
            "coordinate_force[0].expression",
        ),
        (
            "kind = \"expression\"\nstiffness = 1.0",
            "coordinate_force[0].stiffness",
        ),
        (
            "kind = \"expression\"\nexpression = \"-q*\"",
            "coordinate_force[0].expression: `-q*`: at byte 3: expected a number",
        ),
        (
            "kind = \"expression\"\nexpression = \"-k*q\"",
            "coordinate_force[0].expression: `-k*q`: at byte 1: expected the variable `q` or `qdot`",
        ),
    ] {
        let text = format!(
            "{PENDULUM}\n[[coordinate_force]]\nname = \"f\"\ncoordinate = \"theta\"\n{table}\n"
        );
        let e = parse_model(&text, "pendulum.toml").unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
    let model =
        pendulum("[[coordinate_force]]\nname = \"f\"\nkind = \"spring\"\ncoordinate = \"phi\"\n");
    let e = Assembler::new(&model, Default::default())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("coordinate force `f`") && e.contains("phi"),
        "{e}"
    );
}
