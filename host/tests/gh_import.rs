//! GH stability on an imported model (issue #17, item 3): the glenoid
//! sidecar (`wmido solve --glenoid FILE`, `wmido::formats::glenoid`).
//!
//! - On a TOML model with its own `[glenoid]`, a sidecar holding the same
//!   section (`frame = "body"`) gives bit-identical outputs (every table).
//! - Bad sidecars are errors naming the sidecar file, line and field.
//! - On OpenSim's thoracoscapular model the shipped sidecar
//!   (`models/thoracoscapular/glenoid.toml`) measures the thoracohumeral
//!   elevation as OpenSim's script did for the generated abduction
//!   (`opensim/ref_thoracoscapular_motions.py`, `elevation.csv`).
//! - WMIDO with activation dynamics and GH stability over the whole
//!   abduction (20° → 150° → 20°, 201 frames; a few seconds in a debug
//!   build), reserves from `models/thoracoscapular/reserves.xml`: every
//!   frame feasible, the reserves' torques, every GH ratio within its
//!   threshold, the GH force against Bergmann et al. 2011.

mod common;

use std::path::{Path, PathBuf};

use wmido::biomech::assembly::Assembler;
use wmido::formats::glenoid::{osim_markers, parse_glenoid_sidecar};
use wmido::formats::model::read_model;
use wmido::formats::osim::{read_osim, to_model_file};
use wmido::pipeline::solve::{run, MethodKind, SolveOptions};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn options(model: &Path, motion: Option<&Path>, out: &Path) -> SolveOptions {
    SolveOptions {
        model: Some(model.to_path_buf()),
        motion: motion.map(Path::to_path_buf),
        method: MethodKind::So,
        window: 1,
        step: 1,
        activation_dynamics: false,
        quiet: true,
        plots: false,
        ..SolveOptions::new(out.to_path_buf())
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmido-gh-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The upper-limb model's own `[glenoid]` written as a sidecar (`{:?}`
/// prints each f64 so that it reads back to the same bits).
fn upper_limb_sidecar() -> String {
    let m = read_model(&repo().join("models/upper-limb/model.toml")).unwrap();
    let g = m.glenoid.expect("the upper-limb model has a [glenoid]");
    let t = &g.thresholds;
    format!(
        "joint = \"{}\"\nframe = \"body\"\nnormal = {:?}\nsuperior = {:?}\nanterior = {:?}\nthresholds = {{ anterior = {:?}, posterior = {:?}, superior = {:?}, inferior = {:?} }}\n",
        g.joint.get_ref(),
        g.normal.get_ref(),
        g.superior.get_ref(),
        g.anterior.get_ref(),
        t.anterior.value(),
        t.posterior.value(),
        t.superior.value(),
        t.inferior.value(),
    )
}

#[test]
fn sidecar_equal_to_the_models_glenoid_gives_bit_identical_outputs() {
    let model = repo().join("models/upper-limb/model.toml");
    let dir = tmp("same");
    let sidecar = dir.join("glenoid.toml");
    std::fs::write(&sidecar, upper_limb_sidecar()).unwrap();
    for method in [MethodKind::So, MethodKind::Wmido] {
        let (a, b) = (dir.join("own"), dir.join("sidecar"));
        let mut o = options(&model, None, &a);
        o.method = method;
        if method == MethodKind::Wmido {
            (o.window, o.step, o.activation_dynamics) = (10, 5, true);
        }
        let sa = run(&o).unwrap();
        o.out = b.clone();
        o.glenoid = Some(sidecar.clone());
        let sb = run(&o).unwrap();
        assert!(sa.peak_gh_force_n > 0.0);
        assert_eq!(sa.peak_gh_force_n.to_bits(), sb.peak_gh_force_n.to_bits());
        for f in [
            "reactions.csv",
            "activations.csv",
            "muscle_forces.csv",
            "excitations.csv",
        ] {
            let (x, y) = (
                std::fs::read(a.join(f)).unwrap(),
                std::fs::read(b.join(f)).unwrap(),
            );
            assert!(x == y, "{method:?}: {f} differs with the sidecar");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `run`'s error for the sidecar text on `model` (the upper-limb model, or
/// the thoracoscapular `.osim`).
fn sidecar_error(model: &Path, name: &str, text: &str) -> String {
    let dir = tmp(name);
    let sidecar = dir.join("bad.toml");
    std::fs::write(&sidecar, text).unwrap();
    let motion = repo().join("host/tests/opensim_ref/thoracoscapular_motions/abduction.csv");
    let osim = model.extension().is_some_and(|e| e == "osim");
    let mut o = options(model, osim.then_some(motion.as_path()), &dir.join("out"));
    o.glenoid = Some(sidecar.clone());
    let e = run(&o).expect_err("a bad sidecar is an error");
    let _ = std::fs::remove_dir_all(&dir);
    let prefix = format!("{}:", sidecar.display());
    assert!(e.starts_with(&prefix), "{e}");
    e[prefix.len()..].to_string()
}

#[test]
fn bad_sidecars_name_file_line_and_field() {
    let model = repo().join("models/upper-limb/model.toml");
    let good = upper_limb_sidecar();
    let e = sidecar_error(&model, "joint", &good.replace("\"gh\"", "\"shoulder\""));
    assert!(e.starts_with("1: joint: unknown joint `shoulder`"), "{e}");
    // superior along normal: no frame
    assert!(parse_glenoid_sidecar(&good, "x").is_ok());
    let normal = good.lines().nth(2).unwrap().replace("normal", "superior");
    let superior = good.lines().nth(3).unwrap();
    let e = sidecar_error(&model, "axes", &good.replace(superior, &normal));
    assert!(e.starts_with("4: superior: parallel to `normal`"), "{e}");
    let e = sidecar_error(
        &model,
        "markers-toml",
        &good.replace(
            "frame = \"body\"",
            "frame = \"markers\"\nmarkers = { aa = \"aa\", ts = \"ts\", ai = \"ai\" }",
        ),
    );
    assert!(
        e.starts_with("2: frame: `markers` needs an .osim model"),
        "{e}"
    );
    let e = sidecar_error(
        &model,
        "threshold",
        &good.replace("inferior = 0.55", "inferior = -1.0"),
    );
    assert!(
        e.starts_with("6: thresholds.inferior: expected a ratio >= 0"),
        "{e}"
    );
    let e = sidecar_error(
        &model,
        "unknown-field",
        &format!("{good}centre = [0.0, 0.0, 0.0]\n"),
    );
    assert!(e.starts_with("7: ") && e.contains("centre"), "{e}");
    let e = sidecar_error(
        &model,
        "elevation",
        &format!("{good}[elevation]\nbody = \"trunk\"\ndown = [0.0, -1.0, 0.0]\n"),
    );
    assert!(
        e.starts_with("8: elevation.body: unknown body `trunk`"),
        "{e}"
    );

    let Some(data) = common::opensim_data() else {
        return;
    };
    let osim = data.join("thoracoscapular/ThoracoscapularShoulderModel.osim");
    let shipped =
        std::fs::read_to_string(repo().join("models/thoracoscapular/glenoid.toml")).unwrap();
    let line_of = |key: &str| 1 + shipped.lines().position(|l| l.starts_with(key)).unwrap();
    let e = sidecar_error(
        &osim,
        "marker",
        &shipped.replace("ts = \"ts\"", "ts = \"TS\""),
    );
    assert!(
        e.starts_with(&format!(
            "{}: markers.ts: unknown marker `TS`",
            line_of("markers")
        )),
        "{e}"
    );
    let e = sidecar_error(
        &osim,
        "marker-body",
        &shipped.replace("ai = \"ai\"", "ai = \"c7\""),
    );
    assert!(
        e.starts_with(&format!(
            "{}: markers.ai: marker `c7` is on `thorax`, not on `scapula`",
            line_of("markers")
        )),
        "{e}"
    );
    let e = sidecar_error(
        &osim,
        "marker-line",
        &shipped.replace("ai = \"ai\"", "ai = \"aa\""),
    );
    assert!(
        e.starts_with(&format!(
            "{}: markers: the three markers are in a line",
            line_of("markers")
        )),
        "{e}"
    );
    let e = sidecar_error(
        &osim,
        "weld",
        &shipped.replace("\"GlenoHumeral\"", "\"rc\""),
    );
    assert!(
        e.starts_with(&format!("{}: joint: `rc` is a weld", line_of("joint"))),
        "{e}"
    );
}

/// The thoracoscapular model with the shipped sidecar applied.
fn thoracoscapular(data: &Path) -> wmido::formats::model::ModelFile {
    let path = data.join("thoracoscapular/ThoracoscapularShoulderModel.osim");
    let file = path.display().to_string();
    let mut model = to_model_file(&read_osim(&path).unwrap(), &file).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let markers = osim_markers(&text, &file).unwrap();
    let sidecar_path = repo().join("models/thoracoscapular/glenoid.toml");
    let sidecar = parse_glenoid_sidecar(
        &std::fs::read_to_string(&sidecar_path).unwrap(),
        &sidecar_path.display().to_string(),
    )
    .unwrap();
    model.glenoid = Some(sidecar.resolve(&model, Some(&markers)).unwrap());
    model
}

#[test]
fn thoracoscapular_glenoid_frame_and_elevation() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let model = thoracoscapular(&data);
    // the ISB frame of the markers: the normal (z) along TS -> AA, the
    // anterior axis (x) normal to the AI-AA-TS plane
    let path = data.join("thoracoscapular/ThoracoscapularShoulderModel.osim");
    let markers = osim_markers(&std::fs::read_to_string(&path).unwrap(), "m").unwrap();
    let at = |n: &str| markers.iter().find(|m| m.0 == n).unwrap().2;
    let (aa, ts, ai) = (at("aa"), at("ts"), at("ai"));
    let d = [aa[0] - ts[0], aa[1] - ts[1], aa[2] - ts[2]];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let g = model.glenoid.as_ref().unwrap();
    for k in 0..3 {
        assert!((g.normal.get_ref()[k] - d[k] / len).abs() < 1e-15);
    }
    let (u, v) = (
        [ai[0] - aa[0], ai[1] - aa[1], ai[2] - aa[2]],
        [ts[0] - aa[0], ts[1] - aa[1], ts[2] - aa[2]],
    );
    let x = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let a = g.anterior.get_ref();
    let cos = (a[0] * x[0] + a[1] * x[1] + a[2] * x[2])
        / (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    assert!((cos - 1.0).abs() < 1e-15, "{cos}");
    let asm = Assembler::new(&model, Default::default()).unwrap();
    let names = asm.skeleton().coordinate_names().to_vec();
    let motion = common::reference_rows("thoracoscapular_motions", "abduction.csv");
    let header = {
        let p = repo().join("host/tests/opensim_ref/thoracoscapular_motions/abduction.csv");
        let t = std::fs::read_to_string(p).unwrap();
        t.lines()
            .find(|l| !l.starts_with('#'))
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let elevation: Vec<f64> = common::reference_rows("thoracoscapular_motions", "elevation.csv")
        .iter()
        .filter(|r| r[0] == "abduction")
        .map(|r| common::num(&r[2]))
        .collect();
    assert_eq!(elevation.len(), motion.len());
    let zero = vec![0.0; names.len()];
    let mut worst: f64 = 0.0;
    for (row, want) in motion.iter().zip(&elevation).step_by(10) {
        let q: Vec<f64> = names
            .iter()
            .map(|n| {
                let k = header.iter().position(|h| h == n).unwrap();
                common::num(&row[k])
            })
            .collect();
        let f = asm.frame(&q, &zero, &zero).unwrap();
        let got = f.elevation_deg.expect("an elevation");
        worst = worst.max((got - want).abs());
        // the glenoid normal faces laterally (+z, the right side) and the
        // superior axis upwards
        let g = f.glenoid.unwrap();
        assert!(g.normal[2] > 0.5 && g.directions[2][1] > 0.5, "{g:?}");
    }
    eprintln!("elevation against OpenSim's: worst {worst:.2e} deg");
    assert!(worst < 1e-9, "worst {worst} deg");
}

/// The body weight the thoracoscapular model's arm implies, N: its arm
/// segments (humerus, ulna, radius, hand: 3.532 kg) over de Leva's (1996)
/// arm mass fraction (upper arm 0.0271 + forearm 0.0162 + hand 0.0061),
/// times 9.80665 (the model's thorax, 20.5 kg, is not the whole trunk).
fn body_weight_n(model: &wmido::formats::model::ModelFile) -> f64 {
    let arm: f64 = model
        .body
        .iter()
        .filter(|b| ["humerus", "ulna", "radius", "hand"].contains(&b.name.get_ref().as_str()))
        .map(|b| b.mass.get_ref().value())
        .sum();
    assert!((arm - 3.532).abs() < 1e-3, "arm mass {arm}");
    arm / (0.0271 + 0.0162 + 0.0061) * 9.80665
}

/// A table written by `wmido solve` (`#` lines skipped): rows by column.
fn table(path: &Path) -> Vec<std::collections::BTreeMap<String, f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(|x| x.parse::<f64>().unwrap_or(f64::NAN)))
                .collect()
        })
        .collect()
}

/// `wmido solve --method wmido --activation-dynamics on --criterion sumsq
/// --actuators models/thoracoscapular/reserves.xml --glenoid
/// models/thoracoscapular/glenoid.toml` over the whole abduction, into
/// `out`.
fn wmido_abduction(data: &Path, out: &Path) -> wmido::pipeline::solve::Summary {
    let osim = data.join("thoracoscapular/ThoracoscapularShoulderModel.osim");
    let motion = repo().join("host/tests/opensim_ref/thoracoscapular_motions/abduction.csv");
    let mut o = options(&osim, Some(&motion), out);
    (o.method, o.window, o.step, o.activation_dynamics) = (MethodKind::Wmido, 10, 5, true);
    o.criterion = Some(wmido_core::Criterion::SumSquares);
    o.actuators = Some(repo().join("models/thoracoscapular/reserves.xml"));
    o.glenoid = Some(repo().join("models/thoracoscapular/glenoid.toml"));
    // no activation floor: OpenSim's 0.01 for Millard muscles is what its
    // forward simulations with elastic tendons need, not physiology; with
    // it the 33 muscles' co-contraction adds ~340 N at the top of the arc
    o.min_activation = Some(0.0);
    run(&o).unwrap()
}

/// The README's thoracoscapular abduction (its numbers are this test's).
///
/// In-vivo band, Bergmann et al. 2011 (J Biomech 44:1543–1552; six
/// patients with instrumented shoulder implants, straight-arm abduction and
/// flexion; abstract): forces up to 238 % BW over all their trials, rising
/// further above 90° of elevation. Asserted: every frame <= 2.38 BW; at
/// elevations >= 80° at least 0.6 BW (the lower end of "≈ 0.9 BW at 90°
/// unloaded abduction", Poppen & Walker 1978 as summarised; see
/// /work/shared/research/model-facts.md §8); the force at the top of the
/// arc above the force near 90°.
#[test]
fn wmido_with_activation_dynamics_and_gh_stability_solves_the_whole_abduction() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let dir = tmp("wmido");
    let s = wmido_abduction(&data, &dir);
    assert_eq!((s.frames, s.infeasible_frames), (201, 0));
    let rows = table(&dir.join("reactions.csv"));
    let acts = table(&dir.join("activations.csv"));
    // every frame's GH ratios within the sidecar's thresholds (A/P 0.30,
    // S/I 0.55), with compression
    let th = [
        ("anterior", 0.30),
        ("posterior", 0.30),
        ("superior", 0.55),
        ("inferior", 0.55),
    ];
    let mut worst = [f64::NEG_INFINITY; 4];
    for r in &rows {
        assert!(r["gh_normal"] > 0.0, "no compression at t = {}", r["time"]);
        for (k, (d, t)) in th.iter().enumerate() {
            let ratio = r[&format!("gh_ratio_{d}")];
            worst[k] = worst[k].max(ratio);
            assert!(
                ratio <= t + 1e-6,
                "{d} ratio {ratio} > {t} at t = {}",
                r["time"]
            );
        }
    }
    eprintln!("worst GH ratios (anterior, posterior, superior, inferior): {worst:?}");
    // reserves (the actuator file's, torque = control · optimal force):
    // the thorax residuals carry the trunk (~20 N·m), the shoulder
    // girdle's and the GH joint's stay below 0.5 N·m (5 % of the largest
    // GH elevation moment of inverse dynamics, 10 N·m)
    for k in acts[0].keys().filter(|k| k.ends_with("_reserve")) {
        let strength = if k.starts_with("ground_thorax") {
            100.0
        } else {
            1.0
        };
        let peak = acts
            .iter()
            .map(|r| (r[k] * strength).abs())
            .fold(0.0, f64::max);
        eprintln!("{k}: peak {peak:.3} N·m");
        if !k.starts_with("ground_thorax") {
            assert!(peak < 0.5, "{k}: {peak} N·m");
        }
    }
    // the GH force in body weights against Bergmann et al. 2011
    let bw = body_weight_n(&thoracoscapular(&data));
    let elevation: Vec<f64> = common::reference_rows("thoracoscapular_motions", "elevation.csv")
        .iter()
        .filter(|r| r[0] == "abduction")
        .map(|r| common::num(&r[2]))
        .collect();
    assert_eq!(elevation.len(), rows.len());
    let f: Vec<f64> = rows.iter().map(|r| r["gh_magnitude"] / bw).collect();
    for (fi, e) in f.iter().zip(&elevation) {
        assert!(*fi <= 2.38, "{fi:.2} BW at {e:.1}°");
        if *e >= 80.0 {
            assert!(*fi >= 0.6, "{fi:.2} BW at {e:.1}°");
        }
    }
    let near_90 = f[elevation.iter().position(|e| *e >= 90.0).unwrap()];
    let top = f[elevation
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap()
        .0];
    assert!(
        top > near_90,
        "{top:.2} BW at the top, {near_90:.2} BW near 90°"
    );
    assert!((s.peak_gh_force_n / bw - f.iter().cloned().fold(0.0, f64::max)).abs() < 1e-9);
    eprintln!(
        "GH force {:.2}..{:.2} BW (BW {bw:.0} N), {near_90:.2} BW near 90°, {top:.2} BW at 150°",
        f.iter().cloned().fold(f64::INFINITY, f64::min),
        s.peak_gh_force_n / bw
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// On the command line: `wmido solve --glenoid` with a bad sidecar exits
/// with status 2 and one line naming the sidecar, its line and field.
#[test]
fn cli_reports_a_bad_sidecar_in_one_line() {
    let dir = tmp("cli");
    let sidecar = dir.join("g.toml");
    std::fs::write(
        &sidecar,
        upper_limb_sidecar().replace("\"gh\"", "\"elbow_x\""),
    )
    .unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
        .args(["solve", "--method", "so", "--plots", "off", "--glenoid"])
        .arg(&sidecar)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let line = format!("{}:1: joint: unknown joint `elbow_x`", sidecar.display());
    assert!(err.contains(&line), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--speeds mobilizers` reaches the pipeline: on the thoracoscapular
/// abduction (SO) the summary says which speeds, and the GH reaction
/// moves (the scapulothoracic joint's speeds are not its coordinates'
/// rates; `so_thoracoscapular.rs` shows only the mobilizers' meet the AC
/// constraint's velocity equation and OpenSim's JointReaction).
#[test]
fn speeds_mobilizers_reach_the_solve() {
    let Some(data) = common::opensim_data() else {
        return;
    };
    let osim = data.join("thoracoscapular/ThoracoscapularShoulderModel.osim");
    let motion = repo().join("host/tests/opensim_ref/thoracoscapular_motions/abduction.csv");
    let run_with = |mobilizers: bool| {
        let dir = tmp(if mobilizers { "mobilizers" } else { "rates" });
        let mut o = options(&osim, Some(&motion), &dir);
        o.criterion = Some(wmido_core::Criterion::SumSquares);
        o.actuators = Some(repo().join("models/thoracoscapular/reserves.xml"));
        o.glenoid = Some(repo().join("models/thoracoscapular/glenoid.toml"));
        o.mobility_speeds = mobilizers;
        let s = run(&o).unwrap();
        assert_eq!((s.frames, s.infeasible_frames), (201, 0));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        (json["speeds"].clone(), table(&dir.join("reactions.csv")))
    };
    let (speeds_r, rates) = run_with(false);
    let (speeds_m, mobilizers) = run_with(true);
    assert_eq!(
        (speeds_r.as_str(), speeds_m.as_str()),
        (Some("rates"), Some("mobilizers"))
    );
    let moved = rates
        .iter()
        .zip(&mobilizers)
        .map(|(a, b)| (a["gh_magnitude"] - b["gh_magnitude"]).abs())
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "the GH force moved by {moved} N at most");
    eprintln!("GH force, mobilizers' speeds against the rates: up to {moved:.3} N apart");
}
