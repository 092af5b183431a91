//! Issue #16, formats: OpenSim's files as OpenSim 4.0–4.6 write them, and
//! the `.osim` reader's promises (every problem names file, line and
//! element; never a panic). The files are arm26's, edited in memory: the
//! data stay outside the repository (`$WMIDO_OPENSIM_DATA`, default
//! `../shared/opensim`); without them a test prints why and passes, except
//! under `CI=true`.

mod common;

use std::path::PathBuf;

use wmido::formats::motion::{parse_motion, MotionReader};
use wmido::formats::osim::{parse_osim, to_model_file};
use wmido::pipeline::inverse_dynamics::joint_moments;
use wmido::pipeline::prepare::PrepareOptions;

fn data() -> Option<PathBuf> {
    common::arm26_dir()
}

/// arm26's model and motion, as text.
fn texts() -> Option<(String, String)> {
    let dir = data()?;
    Some((
        std::fs::read_to_string(dir.join("arm26.osim")).unwrap(),
        std::fs::read_to_string(dir.join("arm26_InverseKinematics.mot")).unwrap(),
    ))
}

/// The 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    1 + text
        .lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no `{needle}`"))
}

/// A scratch folder of this test process.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmido-formats-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `wmido inverse-dynamics` on the model and motion texts; its
/// status and stderr.
fn inverse_dynamics(name: &str, osim: &str, mot: &str) -> (bool, String, PathBuf) {
    let d = scratch(name);
    let (m, q, out) = (d.join("m.osim"), d.join("q.mot"), d.join("out"));
    std::fs::write(&m, osim).unwrap();
    std::fs::write(&q, mot).unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_wmido"))
        .arg("inverse-dynamics")
        .arg("--model")
        .arg(&m)
        .arg("--motion")
        .arg(&q)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (
        run.status.success(),
        String::from_utf8_lossy(&run.stderr).into_owned(),
        d,
    )
}

#[test]
fn mot_without_in_degrees_is_read_as_degrees_as_opensim_does() {
    let Some((osim, mot)) = texts() else { return };
    // OpenSim's Storage: a .mot of no version (SIMM's) is in degrees; a
    // file of version 1 without inDegrees in radians (its default)
    let v1 = mot.replace("inDegrees=yes\n", "");
    assert_ne!(v1, mot);
    let r = MotionReader::from_text(&v1, "q.mot").unwrap();
    assert!(!r.in_degrees());
    assert_eq!(
        r.note(),
        Some("q.mot: no inDegrees line; angles read as radians, as OpenSim does (a file of version 1 or later)")
    );
    let bare = v1.replace("version=1\n", "");
    assert_ne!(bare, v1);
    // a .sto of no version: as its `Angles are in degrees.` line says, else
    // radians
    let r = MotionReader::from_text(&bare, "q.sto").unwrap();
    assert!(r.in_degrees(), "{:?}", r.note());
    let no_angles = bare.replace("Angles are in degrees.\n", "");
    let r = MotionReader::from_text(&no_angles, "q.sto").unwrap();
    assert!(!r.in_degrees(), "{:?}", r.note());
    let r = MotionReader::from_text(&bare, "q.mot").unwrap();
    assert!(r.in_degrees());
    assert_eq!(
        r.note(),
        Some("q.mot: no inDegrees line; angles read as degrees, as OpenSim does")
    );
    assert_eq!(MotionReader::from_text(&mot, "q.mot").unwrap().note(), None);
    // the same moments as the file that says so
    let model = to_model_file(&parse_osim(&osim, "m.osim").unwrap(), "m.osim").unwrap();
    let opts = PrepareOptions::default();
    let said = joint_moments(&model, &parse_motion(&mot, "q.mot").unwrap(), &opts).unwrap();
    let assumed = joint_moments(&model, &parse_motion(&bare, "q.mot").unwrap(), &opts).unwrap();
    assert_eq!(said.moments, assumed.moments);
    // and the CLI says so on stderr
    let (ok, stderr, d) = inverse_dynamics("degrees", &osim, &bare);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("q.mot: no inDegrees line; angles read as degrees, as OpenSim does"),
        "{stderr}"
    );
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn motion_columns_by_opensim_4_state_path() {
    let Some((osim, mot)) = texts() else { return };
    let labels = "time\tr_shoulder_elev\tr_elbow_flex";
    assert!(mot.contains(labels));
    let paths = mot.replace(
        labels,
        "time\t/jointset/r_shoulder/r_shoulder_elev/value\t/jointset/r_elbow/r_elbow_flex/value",
    );
    let model = to_model_file(&parse_osim(&osim, "m.osim").unwrap(), "m.osim").unwrap();
    let opts = PrepareOptions::default();
    let by_name = joint_moments(&model, &parse_motion(&mot, "q.mot").unwrap(), &opts).unwrap();
    let by_path = joint_moments(&model, &parse_motion(&paths, "q.mot").unwrap(), &opts).unwrap();
    assert_eq!(by_name.moments, by_path.moments);
    // speed columns (as in a states file) are recognised and set aside
    let speeds = paths.replace("nColumns=3", "nColumns=4").replace(
        "/jointset/r_elbow/r_elbow_flex/value",
        "/jointset/r_elbow/r_elbow_flex/value\t/jointset/r_elbow/r_elbow_flex/speed",
    );
    let speeds: String = speeds
        .lines()
        .map(|l| {
            let starts_numeric = l
                .trim_start()
                .starts_with(|c: char| c.is_ascii_digit() || c == '-');
            if starts_numeric && l.split_whitespace().count() == 3 {
                format!("{l}\t0\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let m = parse_motion(&speeds, "q.mot").unwrap();
    assert_eq!(m.names.len(), 3);
    let with_speed = joint_moments(&model, &m, &opts).unwrap();
    assert_eq!(by_name.moments, with_speed.moments);
    let (ok, stderr, d) = inverse_dynamics("speeds", &osim, &speeds);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("ignored: 1 speed column (/jointset/r_elbow/r_elbow_flex/speed"),
        "{stderr}"
    );
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn a_column_mismatch_lists_every_missing_coordinate_and_unused_column() {
    let Some((osim, mot)) = texts() else { return };
    let wrong = mot.replace(
        "time\tr_shoulder_elev\tr_elbow_flex",
        "time\tshoulder_elev\telbow_flex",
    );
    let line = line_of(&wrong, "time\t");
    let (ok, stderr, d) = inverse_dynamics("mismatch", &osim, &wrong);
    assert!(!ok);
    let want = format!(
        "q.mot:{line}: column labels: motion: no column for coordinates `r_shoulder_elev`, `r_elbow_flex`"
    );
    assert!(stderr.contains(&want), "{stderr}");
    assert!(
        stderr.contains("unused columns: `shoulder_elev`, `elbow_flex`"),
        "{stderr}"
    );
    let errors = stderr.lines().filter(|l| l.starts_with("wmido ")).count();
    assert_eq!(errors, 1, "one message: {stderr}");
    assert!(!d.join("out").exists(), "nothing written");
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn an_opensim_3_model_is_refused_with_the_remedy() {
    let Some((osim, _)) = texts() else { return };
    let old = osim.replace(
        "<OpenSimDocument Version=\"40000\">",
        "<OpenSimDocument Version=\"30000\">",
    );
    assert_ne!(old, osim);
    let e = parse_osim(&old, "arm26.osim").unwrap_err();
    assert_eq!(e.line, line_of(&old, "<OpenSimDocument"));
    assert!(
        e.message.starts_with("OpenSim 3.x model (Version 30000); "),
        "{e}"
    );
    assert!(
        e.message.ends_with(
            "OpenSim 4 upgrades it when it loads and saves it: python -c \"import opensim as o; o.Model('arm26.osim').printToXML('arm26_v4.osim')\""
        ),
        "{e}"
    );
    assert!(!e.to_string().contains('\n'));
    let e = parse_osim(
        &osim.replace("Version=\"40000\"", "Version=\"20302\""),
        "x.osim",
    )
    .unwrap_err();
    assert!(
        e.message.starts_with("OpenSim 2.x model (Version 20302)"),
        "{e}"
    );
}

/// `text` with the element `<tag name="name">…</tag>` renamed `new`.
fn retag(text: &str, tag: &str, name: &str, new: &str) -> String {
    let open = format!("<{tag} name=\"{name}\">");
    let at = text.find(&open).unwrap_or_else(|| panic!("no {open}"));
    let close = format!("</{tag}>");
    let end = at + text[at..].find(&close).unwrap();
    format!(
        "{}<{new} name=\"{name}\">{}</{new}>{}",
        &text[..at],
        &text[at + open.len()..end],
        &text[end + close.len()..]
    )
}

#[test]
fn every_unsupported_element_in_one_report() {
    let Some((osim, _)) = texts() else { return };
    let t = osim.replace("CustomJoint", "EllipsoidJoint");
    let t = retag(&t, "PathPoint", "TRIlong-P2", "ConditionalPathPoint");
    let t = retag(&t, "PathPoint", "BIClong-P1", "MovingPathPoint");
    let e = parse_osim(&t, "m.osim").unwrap_err();
    let (s, e1, e2) = (
        line_of(&t, "<EllipsoidJoint name=\"r_shoulder\""),
        line_of(&t, "<EllipsoidJoint name=\"r_elbow\""),
        line_of(&t, "name=\"TRIlong-P2\""),
    );
    let b = line_of(&t, "name=\"BIClong-P1\"");
    assert_eq!((e.file.as_str(), e.line), ("m.osim", s));
    assert_eq!(e.field, "unsupported elements");
    let want = format!(
        "4 unsupported elements of 3 kinds, nothing read: joint `EllipsoidJoint` ×2 (`r_shoulder` line {s}, `r_elbow` line {e1}); path point `ConditionalPathPoint` ×1 (`TRIlong-P2` line {e2}); path point `MovingPathPoint` ×1 (`BIClong-P1` line {b})"
    );
    assert_eq!(e.message, want);
    // locked coordinates are read, and held at their defaults
    let t = osim.replace("<locked>false</locked>", "<locked>true</locked>");
    let m = to_model_file(&parse_osim(&t, "m.osim").unwrap(), "m.osim").unwrap();
    let locked: Vec<&str> = m
        .coordinate
        .iter()
        .filter(|c| c.locked)
        .map(|c| c.name.get_ref().as_str())
        .collect();
    assert_eq!(locked, ["r_shoulder_elev", "r_elbow_flex"]);
    // which solve refuses by name (a locked coordinate's reaction is not
    // in its rows)
    let Err(e) = wmido::biomech::assembly::Assembler::new(&m, Default::default()) else {
        panic!("solve must refuse locked coordinates")
    };
    assert!(
        e.to_string()
            .contains("not yet supported by solve (the joint reactions of the Newton–Euler assembly): coordinate `r_shoulder_elev` (locked), coordinate `r_elbow_flex` (locked)"),
        "{e}"
    );
    // functions are named by their joint and axis
    let t = osim
        .replace("<LinearFunction", "<StepFunction")
        .replace("</LinearFunction>", "</StepFunction>");
    let e = parse_osim(&t, "m.osim").unwrap_err();
    assert!(e.message.contains("function `StepFunction` ×"), "{e}");
    assert!(e.message.contains("`r_shoulder/rotation1` line "), "{e}");
    assert!(e.message.contains("`r_elbow/rotation1` line "), "{e}");
    // one alone keeps its own message
    let t = retag(&osim, "PathPoint", "TRIlong-P2", "ConditionalPathPoint");
    let e = parse_osim(&t, "m.osim").unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "m.osim:{}: ConditionalPathPoint `TRIlong-P2`: unsupported path point `ConditionalPathPoint`",
            line_of(&t, "name=\"TRIlong-P2\"")
        )
    );
}

#[test]
fn every_part_the_conversion_cannot_represent_in_one_report() {
    let Some((osim, _)) = texts() else { return };
    // oriented joint frames are represented
    let t = osim.replace(
        "<orientation>0 0 0</orientation>",
        "<orientation>0 0 0.5</orientation>",
    );
    let m = to_model_file(&parse_osim(&t, "m.osim").unwrap(), "m.osim").unwrap();
    assert!(m
        .joint
        .iter()
        .all(|j| j.parent_orientation.as_ref().map(|o| o.value()) == Some([0.0, 0.0, 0.5])));
    // frames on unknown bodies are not
    let t = osim.replace(
        "<socket_parent>/bodyset/r_humerus</socket_parent>",
        "<socket_parent>/bodyset/nowhere</socket_parent>",
    );
    let o = parse_osim(&t, "m.osim").unwrap();
    let e = to_model_file(&o, "m.osim").unwrap_err();
    assert_eq!(e.field, "unsupported model", "{e}");
    assert!(
        e.message
            .contains("parts wmido cannot represent, nothing read: line "),
        "{e}"
    );
    for (joint, frame) in [("r_shoulder", "child"), ("r_elbow", "parent")] {
        let line = line_of(&t, &format!("<CustomJoint name=\"{joint}\""));
        assert!(
            e.message.contains(&format!(
                "line {line}: Joint `{joint}`/{frame} frame: unknown body or frame `nowhere`"
            )),
            "{e}"
        );
    }
}

#[test]
fn socket_paths_in_every_form_opensim_writes() {
    let Some((osim, _)) = texts() else { return };
    let base = to_model_file(&parse_osim(&osim, "m.osim").unwrap(), "m.osim").unwrap();
    let forms = [
        // relative, as a model OpenSim upgraded and saved
        osim.replace("<socket_parent>/bodyset/", "<socket_parent>../../bodyset/")
            .replace("<socket_parent>/ground", "<socket_parent>../../ground"),
        // bare body names
        osim.replace("<socket_parent_frame>/bodyset/", "<socket_parent_frame>")
            .replace("<socket_parent>/bodyset/", "<socket_parent>"),
        // absolute paths to the joints' own frames
        osim.replace(
            "<socket_parent_frame>r_humerus_offset<",
            "<socket_parent_frame>/jointset/r_elbow/r_humerus_offset<",
        )
        .replace(
            "<socket_child_frame>r_humerus_offset<",
            "<socket_child_frame>/jointset/r_shoulder/r_humerus_offset<",
        )
        .replace(
            "<socket_parent_frame>/bodyset/r_humerus<",
            "<socket_parent_frame>../../../../bodyset/r_humerus<",
        ),
    ];
    for (k, t) in forms.iter().enumerate() {
        assert_ne!(*t, osim, "form {k} changed nothing");
        let m = to_model_file(&parse_osim(t, "m.osim").unwrap(), "m.osim")
            .unwrap_or_else(|e| panic!("form {k}: {e}"));
        assert_eq!(format!("{m:?}"), format!("{base:?}"), "form {k}");
    }
    // an unknown socket names the joint
    let t = osim.replace(
        "<socket_parent>/bodyset/base</socket_parent>",
        "<socket_parent>/bodyset/nowhere</socket_parent>",
    );
    let e = to_model_file(&parse_osim(&t, "m.osim").unwrap(), "m.osim").unwrap_err();
    assert!(e.message.contains("unknown body or frame `nowhere`"), "{e}");
    assert!(
        e.to_string()
            .contains(": Joint `r_shoulder`/parent frame: "),
        "{e}"
    );
}

#[test]
fn values_no_body_can_have_are_named() {
    let Some((osim, _)) = texts() else { return };
    let mass = "<mass>1.8645719999999999</mass>";
    let at = line_of(&osim, mass);
    for (from, to, field, says) in [
        (
            mass,
            "<mass>1e308</mass>",
            "Body `r_humerus`/mass",
            "1e308 kg is not a mass",
        ),
        (
            mass,
            "<mass>50000</mass>",
            "Body `r_humerus`/mass",
            "50000 kg is not a mass",
        ),
        (
            mass,
            "<mass>-1</mass>",
            "Body `r_humerus`/mass",
            "-1 kg is not a mass",
        ),
    ] {
        let e = parse_osim(&osim.replacen(from, to, 1), "m.osim").unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (at, field), "{e}");
        assert!(e.message.starts_with(says), "{e}");
        assert!(e.message.contains("our limits: 0 to 10000 kg"), "{e}");
    }
    let g = "<gravity>0 -9.8065999999999995 0</gravity>";
    let e = parse_osim(&osim.replace(g, "<gravity>0 -1e308 0</gravity>"), "m.osim").unwrap_err();
    assert_eq!(e.line, line_of(&osim, g));
    assert!(
        e.to_string()
            .contains("Model `arm26`/gravity: -1e308 m/s² is not a gravity"),
        "{e}"
    );
    // an inertia, a length
    let first = osim.find("<inertia>").unwrap();
    let end = first + osim[first..].find("</inertia>").unwrap();
    let t = format!("{}<inertia>1e308 1 1 0 0 0{}", &osim[..first], &osim[end..]);
    let e = parse_osim(&t, "m.osim").unwrap_err();
    assert!(
        e.message
            .starts_with("1e308 kg·m² is not a moment of inertia"),
        "{e}"
    );
    assert!(e.field.ends_with("/inertia"), "{e}");
    let at = osim.find("<location>").unwrap();
    let end = at + osim[at..].find("</location>").unwrap();
    let t = format!("{}<location>0 1e308 0{}", &osim[..at], &osim[end..]);
    let e = parse_osim(&t, "m.osim").unwrap_err();
    assert!(
        e.message.starts_with("1e308 m is not a length or position"),
        "{e}"
    );
    assert!(e.field.ends_with("/location"), "{e}");
    assert_eq!(e.line, line_of(&t, "<location>0 1e308 0"));
}

#[test]
fn truncated_and_corrupted_models_are_errors_never_panics() {
    let Some((osim, _)) = texts() else { return };
    let mut cuts = 0;
    for n in (0..osim.len()).step_by(997) {
        if !osim.is_char_boundary(n) {
            continue;
        }
        let e = parse_osim(&osim[..n], "m.osim").unwrap_err();
        assert_eq!(e.file, "m.osim");
        cuts += 1;
    }
    assert!(cuts > 40, "{cuts}");
    for bad in ["NaN", "inf", "-inf", "1e999"] {
        let t = osim.replacen(
            "<mass>1.8645719999999999</mass>",
            &format!("<mass>{bad}</mass>"),
            1,
        );
        let e = parse_osim(&t, "m.osim").unwrap_err();
        assert!(e.field.contains("mass"), "{bad}: {e}");
    }
}
