//! wmido against OpenSim's own results for its arm26 model (issue #7): the
//! `.osim` import, inverse dynamics, static optimization with ideal and
//! physiological muscles, path geometry by virtual work, and the CLI.
//!
//! The data stay outside the repository: `$WMIDO_OPENSIM_DATA`, default
//! `../shared/opensim` beside the checkout (see its SOURCES.md). Without
//! them a test prints why and passes, except under `CI=true`, where a
//! missing folder fails.

mod common;

use std::path::{Path, PathBuf};

use wmido::biomech::assembly::{Assembler, ForceModel};
use wmido::formats::motion::{read_motion, Motion};
use wmido::formats::osim::{parse_osim, read_osim, to_model_file};
use wmido::pipeline::inverse_dynamics::joint_moments;
use wmido::pipeline::prepare::{prepare, PrepareOptions};
use wmido::pipeline::smoothing::Derivatives;

fn data() -> Option<PathBuf> {
    common::arm26_dir()
}

fn arm26(dir: &Path) -> wmido::formats::model::ModelFile {
    let path = dir.join("arm26.osim");
    let o = read_osim(&path).expect("arm26 reads");
    to_model_file(&o, &path.display().to_string()).expect("arm26 converts")
}

/// arm26 as the OpenSim that made the shipped StaticOptimization results
/// had it: its muscles' activations floored at 0 (OpenSim 4.6's
/// Thelen2003Muscle, and wmido reading a file without `min_control`,
/// floor them at 0.01; see `ref_so_bounds.py` for OpenSim 4.6's own SO).
fn arm26_as_shipped(dir: &Path) -> wmido::formats::model::ModelFile {
    let mut model = arm26(dir);
    for b in model.muscle.iter_mut().flat_map(|m| &mut m.bundle) {
        b.min_control = Some(toml::Spanned::new(0..0, 0.0));
    }
    model
}

/// OpenSim's tools' preprocessing: 3rd-order Butterworth at `cutoff_hz`
/// forward and backward after odd padding, quintic-spline derivatives.
fn opensim_preprocessing(cutoff_hz: Option<f64>) -> PrepareOptions {
    PrepareOptions {
        cutoff_hz,
        derivatives: Derivatives::QuinticSpline,
        ..PrepareOptions::default()
    }
}

fn motion(dir: &Path) -> Motion {
    read_motion(&dir.join("arm26_InverseKinematics.mot")).expect("motion reads")
}

/// Linear interpolation of `column` of `reference` at `t` (`None` outside
/// its time range).
fn at(reference: &Motion, column: &str, t: f64) -> Option<f64> {
    let x = reference.column(column)?;
    let ts = &reference.time;
    let k = ts.windows(2).position(|w| w[0] <= t && t <= w[1])?;
    let w = (t - ts[k]) / (ts[k + 1] - ts[k]);
    Some(x[k] * (1.0 - w) + x[k + 1] * w)
}

/// RMS of `ours[t] − reference(time[t])` over the common time range, and
/// the number of frames in it.
fn rms(reference: &Motion, column: &str, time: &[f64], ours: &[f64]) -> (f64, usize) {
    let mut se = 0.0;
    let mut n = 0;
    for (t, v) in time.iter().zip(ours) {
        if let Some(r) = at(reference, column, *t) {
            se += (v - r) * (v - r);
            n += 1;
        }
    }
    assert!(n > 0, "{column}: no common time");
    ((se / n as f64).sqrt(), n)
}

#[test]
fn import_reads_arm26_and_merges_the_welded_base() {
    let Some(dir) = data() else { return };
    let o = read_osim(&dir.join("arm26.osim")).unwrap();
    assert_eq!(o.bodies.len(), 3);
    assert_eq!(o.joints.len(), 3);
    assert_eq!(o.muscles.len(), 6);
    assert_eq!(o.wrap_objects.len(), 4);
    assert_eq!(o.gravity, [0.0, -9.8066, 0.0]);
    assert_eq!(o.ignored, vec!["MarkerSet (3 objects)".to_string()]);
    let tri = &o.muscles[0];
    assert_eq!(tri.name, "TRIlong");
    assert_eq!(tri.max_isometric_force, 798.52);
    assert_eq!(tri.points.len(), 5);
    assert_eq!(tri.wraps.len(), 3);
    let m = arm26(&dir);
    // the massless base welded to the ground is part of the ground now
    let names: Vec<&str> = m.body.iter().map(|b| b.name.get_ref().as_str()).collect();
    assert_eq!(names, ["r_humerus", "r_ulna_radius_hand"]);
    assert_eq!(m.joint[0].parent.get_ref(), "ground");
    // shoulder centre: ground offset (0, 0.8, 0) + base offset
    let c = m.joint[0].parent_location.value();
    assert!((c[0] + 0.017545).abs() < 1e-15 && (c[1] - 0.793).abs() < 1e-15);
    assert_eq!(m.muscle.len(), 6);
    assert_eq!(m.wrap_object.len(), 4);
}

#[test]
fn inverse_dynamics_matches_opensim() {
    let Some(dir) = data() else { return };
    let id = joint_moments(
        &arm26(&dir),
        &motion(&dir),
        &opensim_preprocessing(Some(6.0)),
    )
    .unwrap();
    let reference = read_motion(&dir.join("id_filtered/arm26_InverseDynamics.sto")).unwrap();
    assert_eq!(id.coordinates, ["r_shoulder_elev", "r_elbow_flex"]);
    for (j, c) in id.coordinates.iter().enumerate() {
        let ours: Vec<f64> = id.moments.iter().map(|m| m[j]).collect();
        let (e, n) = rms(&reference, &format!("{c}_moment"), &id.time, &ours);
        eprintln!("{c}: RMS {e:.2e} N·m over {n} frames");
        assert!(n >= 119, "{c}: {n} common frames");
        assert!(e < 1e-2, "{c}: RMS {e} N·m");
    }
}

/// Bundle names, times, activations and forces per frame.
type SoRun = (Vec<String>, Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>);

fn so(dir: &Path, force_model: ForceModel) -> SoRun {
    let options = PrepareOptions {
        force_model,
        ..opensim_preprocessing(Some(6.0))
    };
    let p = prepare(&arm26_as_shipped(dir), &motion(dir), &options).unwrap();
    let (act, force) = common::so_march(&p);
    (p.bundle_names.clone(), p.time.clone(), act, force)
}

fn check_so(folder: &str, force_model: ForceModel) -> Vec<(String, f64, f64)> {
    let Some(dir) = data() else { return Vec::new() };
    let (names, time, act, force) = so(&dir, force_model);
    let ra = read_motion(
        &dir.join(folder)
            .join("arm26_StaticOptimization_activation.sto"),
    )
    .unwrap();
    let rf = read_motion(&dir.join(folder).join("arm26_StaticOptimization_force.sto")).unwrap();
    let mut out = Vec::new();
    for (i, name) in names.iter().enumerate() {
        let a: Vec<f64> = act.iter().map(|r| r[i]).collect();
        let f: Vec<f64> = force.iter().map(|r| r[i]).collect();
        let (ea, n) = rms(&ra, name, &time, &a);
        let (ef, _) = rms(&rf, name, &time, &f);
        eprintln!("{folder} {name}: RMS activation {ea:.4}, force {ef:.2} N over {n} frames");
        assert!(n >= 119);
        assert!(ea <= 0.025, "{name}: activation RMS {ea}");
        assert!(ef <= 4.0, "{name}: force RMS {ef} N");
        out.push((name.clone(), ea, ef));
    }
    assert_eq!(out.len(), 6);
    out
}

#[test]
fn static_optimization_ideal_matches_opensim() {
    check_so("so_nonphysiological", ForceModel::Ideal);
}

#[test]
fn static_optimization_physiological_matches_opensim() {
    check_so("so_physiological", ForceModel::Physiological);
}

/// At poses across the motion's range, each bundle's generalized forces
/// from its path (Σ f·∂x/∂q over the force points, what the equations of
/// motion use, as OpenSim's) against −∂l/∂q by central differences of the
/// path length. Exact (1e-6 relative) for straight paths. Not exact for
/// wrapped ones, by OpenSim's own constructions, which wmido follows: a
/// cylinder wrap's tangent points are OpenSim's (2-D tangents slid to a
/// plane), not the geodesic's, so the length is not stationary in them; an
/// ellipsoid wrap lies in a chosen plane, its tangent points iterated to
/// OpenSim's tolerance and its arc a 1 mm polyline; several wrap objects
/// on one path are iterated only to OpenSim's 0.5 mm, and the path's
/// straight parts use tangent points where it first saw them. The
/// measured mismatches are bounded (relative to max(|∂l/∂q|, 1 mm)).
#[test]
fn moment_arms_are_consistent_with_the_wrapped_lengths() {
    let Some(dir) = data() else { return };
    let model = arm26(&dir);
    let asm = Assembler::new(&model, Default::default()).unwrap();
    let sk = asm.skeleton();
    let n_bundles = model.muscle.len();
    let ellipsoid: Vec<bool> = model
        .wrap_object
        .iter()
        .map(|w| w.kind == wmido::formats::model::WrapObjectKind::Ellipsoid)
        .collect();
    let (mut cylinder_wraps, mut ellipsoid_wraps) = (0, 0);
    let (mut worst_straight, mut worst_cylinder, mut worst_ellipsoid) = (0.0f64, 0.0f64, 0.0f64);
    let h = 1e-6;
    for (shoulder, elbow) in [
        (0.0, 0.05),
        (0.3, 0.6),
        (0.7, 1.2),
        (1.2, 1.55),
        (0.05, 2.0),
    ] {
        let q = [shoulder, elbow];
        let st = sk.state(&q, &[0.0; 2], &[0.0; 2]).unwrap();
        for b in 0..n_bundles {
            let path = asm.bundle_path(&st, &q, &[0.0; 2], b).unwrap();
            let contacts = path.segments.iter().filter(|s| s.contact.is_some()).count();
            // a bundle that may wrap an ellipsoid, wrapping something here
            let on_ellipsoid = contacts > 0
                && model.muscle[b].bundle[0].path_wrap.iter().any(|w| {
                    ellipsoid[model
                        .wrap_object
                        .iter()
                        .position(|o| o.name.get_ref() == w.object.get_ref())
                        .unwrap()]
                });
            if on_ellipsoid {
                ellipsoid_wraps += 1;
            } else {
                cylinder_wraps += contacts;
            }
            for j in 0..2 {
                let len = |d: f64| {
                    let mut qq = q;
                    qq[j] += d;
                    let s = sk.state(&qq, &[0.0; 2], &[0.0; 2]).unwrap();
                    asm.bundle_path(&s, &qq, &[0.0; 2], b).unwrap().length
                };
                let dl = (len(h) - len(-h)) / (2.0 * h);
                // generalized force of a unit tension: velocity of each force
                // point for q̇_j = 1 dotted with its direction
                let mut qd = [0.0; 2];
                qd[j] = 1.0;
                let sv = sk.state(&q, &qd, &[0.0; 2]).unwrap();
                let gen: f64 = path
                    .forces
                    .iter()
                    .map(|f| {
                        let v = if f.body == 0 {
                            [0.0; 3]
                        } else {
                            sv[f.body - 1].velocity_of(f.point)
                        };
                        v[0] * f.direction[0] + v[1] * f.direction[1] + v[2] * f.direction[2]
                    })
                    .sum();
                let err = (gen + dl).abs();
                let what = format!(
                    "bundle {b} q {q:?} coordinate {j}: generalized force {gen} vs −dl/dq {}",
                    -dl
                );
                if contacts == 0 {
                    worst_straight = worst_straight.max(err / (1.0 + dl.abs()));
                    assert!(err < 1e-6 * (1.0 + dl.abs()), "{what}");
                    continue;
                }
                let rel = err / dl.abs().max(1e-3);
                let (worst, bound) = if on_ellipsoid {
                    (&mut worst_ellipsoid, ELLIPSOID_MISMATCH)
                } else {
                    (&mut worst_cylinder, CYLINDER_MISMATCH)
                };
                *worst = worst.max(rel);
                assert!(rel < bound, "{what}");
            }
        }
    }
    eprintln!(
        "cylinder contacts {cylinder_wraps}, paths of ellipsoid bundles wrapped {ellipsoid_wraps}; worst mismatch {worst_straight:.2e} (straight), {worst_cylinder:.2e} (cylinder), {worst_ellipsoid:.2e} (ellipsoid bundles)"
    );
    // both kinds of wrap are exercised
    assert!(
        cylinder_wraps >= 5 && ellipsoid_wraps >= 1,
        "{cylinder_wraps} {ellipsoid_wraps}"
    );
}

/// Measured bounds of the wrapped mismatches above (relative), rounded up:
/// cylinder-wrapped paths 9.19e-3 (BRA, TRIlat, TRImed); paths of the
/// bundles with an ellipsoid 8.71e-2 (BIClong; TRIlong, whose straight
/// parts run between tangent points where OpenSim's path first saw them,
/// not where its last pass put them: `path_wrap`'s `Seen`). wmido's
/// moment arms equal OpenSim's there (tests/opensim_kinematics.rs).
const CYLINDER_MISMATCH: f64 = 1e-2;
const ELLIPSOID_MISMATCH: f64 = 9e-2;

#[test]
fn unsupported_elements_are_named() {
    let doc = |body: &str| {
        format!(
            "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"40000\">\n<Model name=\"m\">\n<gravity>0 -9.81 0</gravity>\n{body}\n</Model>\n</OpenSimDocument>\n"
        )
    };
    let e = parse_osim(
        &doc("<ForceSet><objects>\n<ElasticFoundationForce name=\"r\"/></objects></ForceSet>"),
        "m.osim",
    )
    .unwrap_err();
    assert_eq!((e.file.as_str(), e.line), ("m.osim", 6));
    assert!(e.field.contains("ElasticFoundationForce `r`"), "{e}");
    assert!(e.message.contains("unsupported force"), "{e}");
    let e = parse_osim(
        &doc("<JointSet><objects>\n<EllipsoidJoint name=\"b\"/></objects></JointSet>"),
        "m.osim",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("m.osim:6: EllipsoidJoint `b`: unsupported joint"),
        "{e}"
    );
    let e = parse_osim(
        &doc("<BodySet><objects>\n<Body name=\"b\">\n<mass>x</mass></Body></objects></BodySet>"),
        "m.osim",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("m.osim:7: Body `b`/mass: `x` is not a number"),
        "{e}"
    );
    let e = parse_osim(
        "<OpenSimDocument Version=\"30000\"><Model name=\"m\"/></OpenSimDocument>",
        "old.osim",
    )
    .unwrap_err();
    assert!(e.message.contains("4.0"), "{e}");
    let e = parse_osim("<OpenSimDocument", "bad.osim").unwrap_err();
    assert_eq!(e.field, "XML");
}

#[test]
fn inverse_dynamics_unfiltered_matches_opensim() {
    let Some(dir) = data() else { return };
    let id = joint_moments(&arm26(&dir), &motion(&dir), &opensim_preprocessing(None)).unwrap();
    let reference = read_motion(&dir.join("id_unfiltered/arm26_InverseDynamics.sto")).unwrap();
    for (j, c) in id.coordinates.iter().enumerate() {
        let ours: Vec<f64> = id.moments.iter().map(|m| m[j]).collect();
        let (e, n) = rms(&reference, &format!("{c}_moment"), &id.time, &ours);
        eprintln!("unfiltered {c}: RMS {e:.2e} N·m over {n} frames");
        // the same equations and the same spline: equal to OpenSim's
        // 8-digit output
        assert!(n == 121 && e < 1e-6, "{c}: RMS {e} N·m over {n} frames");
    }
}

/// `wmido solve --model arm26.osim --motion …` with every method (WMIDO
/// and EID with activation dynamics) and OpenSim's physiological muscles:
/// every frame solved, and `wmido inverse-dynamics --derivatives spline`
/// writes OpenSim's moments.
#[test]
fn cli_solves_arm26_with_every_method() {
    let Some(dir) = data() else { return };
    let tmp = std::env::temp_dir().join(format!("wmido-arm26-{}", std::process::id()));
    // runs `wmido <args> --model arm26.osim --motion … --out <out>`
    let wmido = |args: &[&str], out: &Path| {
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
            .args(args)
            .arg("--model")
            .arg(dir.join("arm26.osim"))
            .arg("--motion")
            .arg(dir.join("arm26_InverseKinematics.mot"))
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
    };
    let mut costs = Vec::new();
    for method in ["so", "mso", "eid", "wmido"] {
        let out = tmp.join(method);
        wmido(
            &[
                "solve",
                "--method",
                method,
                "--criterion",
                "sumsq",
                "--muscle-model",
                "physiological",
                "--derivatives",
                "spline",
            ],
            &out,
        );
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s["frames"], 121, "{method}");
        assert_eq!(s["infeasible_frames"], 0, "{method}");
        assert_eq!(s["muscle_model"], "physiological");
        let csv = std::fs::read_to_string(out.join("activations.csv")).unwrap();
        assert_eq!(csv.lines().count(), 122, "{method}");
        assert_eq!(
            csv.lines().next().unwrap(),
            "time,TRIlong,TRIlat,TRImed,BIClong,BICshort,BRA"
        );
        costs.push(s["total_cost"].as_f64().unwrap());
    }
    // SO is the least Σ a² (no rate limits); MSO, EID and WMIDO with
    // activation dynamics pay a little for them (or nothing, where the
    // rate limits are not reached: then equal within the solvers'
    // tolerance, which with the activations floored at OpenSim's 0.01 is
    // 6e-8 of the cost for MSO)
    for (m, c) in ["mso", "eid", "wmido"].iter().zip(&costs[1..]) {
        assert!(
            *c >= costs[0] * (1.0 - 1e-6) && *c < costs[0] * 1.05,
            "{m}: {c} vs SO {}",
            costs[0]
        );
    }
    let out = tmp.join("id");
    wmido(
        &[
            "inverse-dynamics",
            "--derivatives",
            "spline",
            "--cutoff-hz",
            "off",
        ],
        &out,
    );
    let ours = read_motion(&out.join("inverse_dynamics.sto")).unwrap();
    let reference = read_motion(&dir.join("id_unfiltered/arm26_InverseDynamics.sto")).unwrap();
    for c in ["r_shoulder_elev_moment", "r_elbow_flex_moment"] {
        let (e, n) = rms(&reference, c, &ours.time, ours.column(c).unwrap());
        assert!(n == 121 && e < 1e-6, "{c}: {e} over {n}");
    }
    std::fs::remove_dir_all(&tmp).ok();
}

/// What the wmido model used to refuse is represented (products of
/// inertia, a scaled coordinate, an oriented frame merged into the
/// ground), and the equations of motion take it.
#[test]
fn conversion_represents_what_used_to_be_refused() {
    let Some(dir) = data() else { return };
    let text = std::fs::read_to_string(dir.join("arm26.osim")).unwrap();
    let convert = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        let o = parse_osim(&text.replacen(from, to, 1), "arm26.osim").unwrap();
        to_model_file(&o, "arm26.osim").unwrap()
    };
    let m = convert(
        "<inertia>0.01481 0.0045510000000000004 0.013193 0 0 0</inertia>",
        "<inertia>0.01481 0.0045510000000000004 0.013193 0.001 0 0</inertia>",
    );
    assert_eq!(
        m.body[0].products.as_ref().map(|p| p.value()),
        Some([0.001, 0.0, 0.0])
    );
    // the equations of motion take them (the inertia tensor with its
    // products; tests/general_joints.rs and the inverse-dynamics tests
    // check the mechanics)
    let asm = Assembler::new(&m, Default::default()).unwrap();
    let f = asm.frame(&[0.3, 0.6], &[1.0, -1.0], &[2.0, 1.0]).unwrap();
    assert!(f.eom_rhs.iter().chain(&f.eom_mat).all(|x| x.is_finite()));
    let m = convert(
        "<coefficients> 1 0</coefficients>",
        "<coefficients> 2 0</coefficients>",
    );
    assert_eq!(m.joint[0].kind, wmido::formats::model::JointKind::Custom);
    // a general joint: its whole wrench and one generalized-force row
    let asm = Assembler::new(&m, Default::default()).unwrap();
    assert_eq!(asm.dims().equations, 6 * asm.skeleton().n_bodies() + 1);
    assert!(asm
        .reaction_labels()
        .contains(&"r_shoulder_on_r_humerus_in_ground_mz".to_string()));
    // the welded base's frame turned by 0.1 rad about y: the shoulder's
    // frame in the ground is turned alike
    let m = convert(
        "<orientation>0 0 0</orientation>",
        "<orientation>0 0.1 0</orientation>",
    );
    let o = m.joint[0].parent_orientation.as_ref().unwrap().value();
    assert!(
        (o[0]).abs() < 1e-15 && (o[1] - 0.1).abs() < 1e-15 && o[2].abs() < 1e-15,
        "{o:?}"
    );
    // a mechanical element the reader does not know stops the import
    let e = parse_osim(
        &text
            .replacen(
                "<PathPoint name=\"TRIlong-P2\">",
                "<WrapPathPoint name=\"TRIlong-P2\">",
                1,
            )
            .replacen(
                "</PathPoint>\n\t\t\t\t\t\t\t\t<PathPoint name=\"TRIlong-P3\">",
                "</WrapPathPoint>\n\t\t\t\t\t\t\t\t<PathPoint name=\"TRIlong-P3\">",
                1,
            ),
        "arm26.osim",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("WrapPathPoint `TRIlong-P2`: unsupported path point"),
        "{e}"
    );
}

/// A truncated or corrupted `.osim` gives an error naming the file and a
/// line, never a panic; NaN or an overflowing number is named.
#[test]
fn broken_osim_files_are_errors() {
    let Some(dir) = data() else { return };
    let text = std::fs::read_to_string(dir.join("arm26.osim")).unwrap();
    let mut cut = 0;
    let mut checked = 0;
    while cut < text.len() {
        if text.is_char_boundary(cut) {
            let r =
                parse_osim(&text[..cut], "cut.osim").and_then(|o| to_model_file(&o, "cut.osim"));
            let e = r.expect_err("a truncated model is an error");
            assert_eq!(e.file, "cut.osim");
            checked += 1;
        }
        cut += 613;
    }
    assert!(checked > 100, "{checked}");
    for bad in ["nan", "1e999", "-inf", "0x12"] {
        let t = text.replacen(
            "<mass>1.8645719999999999</mass>",
            &format!("<mass>{bad}</mass>"),
            1,
        );
        let e = parse_osim(&t, "m.osim").unwrap_err();
        assert!(
            e.field.contains("Body `r_humerus`/mass") && e.line == 226,
            "{bad}: {e}"
        );
    }
    let t = text.replacen(
        "<max_isometric_force>798.51999999999998</max_isometric_force>",
        "<max_isometric_force>-1</max_isometric_force>",
        1,
    );
    let e = parse_osim(&t, "m.osim").unwrap_err();
    assert!(
        e.to_string()
            .contains("Thelen2003Muscle `TRIlong`/max_isometric_force: must be positive"),
        "{e}"
    );
    // a PathWrap method OpenSim does not know: named with its muscle
    let t = text.replacen("<method>hybrid</method>", "<method>fan</method>", 1);
    let e = parse_osim(&t, "m.osim")
        .and_then(|o| to_model_file(&o, "m.osim"))
        .unwrap_err();
    assert!(
        e.file == "m.osim"
            && e.line > 0
            && e.to_string().contains("TRIlong")
            && e.to_string().contains("unknown method `fan`"),
        "{e}"
    );
}

/// The larger models, cut at many points and with their spline and joint
/// numbers corrupted, are errors naming the file (or, read whole, models),
/// never a panic: the readers of joints, functions, couplers and path
/// points of #16 under the promise of #10.
#[test]
fn broken_large_models_are_errors_not_panics() {
    let Some(dir) = data() else { return };
    let shared = dir.parent().unwrap().to_path_buf();
    for rel in [
        "gait10dof18musc/subject01.osim",
        "thoracoscapular/ThoracoscapularShoulderModel.osim",
        "rajagopal/Rajagopal2016.osim",
    ] {
        let text = std::fs::read_to_string(shared.join(rel)).unwrap();
        let read = |t: &str| {
            wmido::formats::osim::parse_osim_skeleton(t, "cut.osim")
                .and_then(|o| to_model_file(&o, "cut.osim"))
        };
        assert!(read(&text).is_ok(), "{rel} reads whole");
        let mut checked = 0;
        let step = text.len() / 157;
        let mut cut = step;
        while cut < text.len() {
            if text.is_char_boundary(cut) {
                // a cut inside a comment or after the model's last element
                // may still be well-formed; any error names the file
                if let Err(e) = read(&text[..cut]) {
                    assert_eq!(e.file, "cut.osim");
                    checked += 1;
                }
            }
            cut += step;
        }
        assert!(checked > 100, "{rel}: {checked}");
        // corrupted numbers inside the joints' splines, axes and ranges
        // (the first of each after the JointSet: what the reader reads)
        let joints = text.find("<JointSet").unwrap();
        let mut corrupted = 0;
        for (needle, bad) in [
            ("<x>", "<x> nan"),
            ("<y>", "<y> 1e999"),
            ("<axis>", "<axis>0 0 0 "),
            ("<range>", "<range>2 1 "),
        ] {
            if let Some(at) = text[joints..].find(needle).map(|a| a + joints) {
                let t = format!("{}{}{}", &text[..at], bad, &text[at + needle.len()..]);
                let Err(e) = read(&t) else {
                    panic!("{rel}: `{bad}` at the first `{needle}` is read without an error")
                };
                assert_eq!(e.file, "cut.osim", "{rel} {bad}: {e}");
                assert!(e.line > 0, "{rel} {bad}: {e}");
                corrupted += 1;
            }
        }
        assert!(corrupted >= 2, "{rel}");
    }
}
