//! The equations of motion of the general joints (any joint but a classic
//! hinge, spherical or weld: the whole wrench as unknowns and one
//! generalized-force row per free coordinate, `H_jᵀ W_J = τ_j`) against
//! the classic reduced reactions: arm2d with its two hinges written as
//! `custom` joints (one rotation about z, constant zeros elsewhere) is the
//! same mechanical system, so every method must give the same muscle
//! solution, and the reaction forces must be the same forces.

use std::path::{Path, PathBuf};
use std::process::Command;

use wmido::formats::motion::read_motion;

fn arm2d() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d")
}

/// arm2d's model text with every hinge a `custom` joint.
fn arm2d_custom() -> String {
    let text = std::fs::read_to_string(arm2d().join("model.toml")).unwrap();
    let custom = r#"kind = "custom"
transform = [
  { axis = [0.0, 0.0, 1.0], coordinate = "COORD", function = { linear = [1.0, 0.0] } },
  { axis = [1.0, 0.0, 0.0], function = { constant = 0.0 } },
  { axis = [0.0, 1.0, 0.0], function = { constant = 0.0 } },
  { axis = [1.0, 0.0, 0.0], function = { constant = 0.0 } },
  { axis = [0.0, 1.0, 0.0], function = { constant = 0.0 } },
  { axis = [0.0, 0.0, 1.0], function = { constant = 0.0 } },
]"#;
    let mut out = String::new();
    let mut pending: Option<String> = None;
    for line in text.lines() {
        if line.trim() == "kind = \"hinge\"" {
            pending = Some(String::new());
            continue;
        }
        if let Some(p) = &mut pending {
            if line.starts_with("axis") {
                continue;
            }
            if let Some(c) = line.strip_prefix("coordinates = [\"") {
                let coord = c.trim_end_matches("\"]");
                out.push_str(&custom.replace("COORD", coord));
                out.push('\n');
                out.push_str(line);
                out.push('\n');
                *p = coord.to_string();
                pending = None;
                continue;
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    assert_eq!(out.matches("kind = \"custom\"").count(), 2, "{out}");
    out.replace("default_motion = \"abduction.csv\"\n", "")
}

fn solve(model: &Path, out: &Path, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_wmido"))
        .arg("solve")
        .arg("--model")
        .arg(model)
        .arg("--motion")
        .arg(arm2d().join("abduction.csv"))
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--plots", "off"])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Largest difference between the columns of two tables that both have
/// (by label), and how many there were.
fn max_diff(a: &Path, b: &Path, select: impl Fn(&str) -> bool) -> (f64, usize) {
    let (a, b) = (read_motion(a).unwrap(), read_motion(b).unwrap());
    assert_eq!(a.time, b.time);
    let mut worst = 0.0f64;
    let mut n = 0;
    for (ci, name) in a.names.iter().enumerate() {
        if !select(name) {
            continue;
        }
        let Some(cj) = b.names.iter().position(|x| x == name) else {
            continue;
        };
        n += 1;
        for (x, y) in a.values[ci].iter().zip(&b.values[cj]) {
            worst = worst.max((x - y).abs());
        }
    }
    (worst, n)
}

#[test]
fn custom_joints_give_the_hinges_solution() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("custom.toml");
    std::fs::write(&model, arm2d_custom()).unwrap();
    for (tag, args) in [
        ("so", vec!["--method", "so"]),
        (
            "wmido",
            vec!["--method", "wmido", "--window", "5", "--step", "2"],
        ),
    ] {
        let (hinge, custom) = (
            dir.path().join(format!("hinge-{tag}")),
            dir.path().join(format!("custom-{tag}")),
        );
        solve(&arm2d().join("model.toml"), &hinge, &args);
        solve(&model, &custom, &args);
        let (da, na) = max_diff(
            &hinge.join("activations.sto"),
            &custom.join("activations.sto"),
            |_| true,
        );
        let (df, nf) = max_diff(
            &hinge.join("muscle_forces.sto"),
            &custom.join("muscle_forces.sto"),
            |_| true,
        );
        // the joints' forces (fx, fy, fz at the joint centre, ground axes)
        // and the GH force
        let (dr, nr) = max_diff(
            &hinge.join("reactions.sto"),
            &custom.join("reactions.sto"),
            |n| {
                n.ends_with("_fx")
                    || n.ends_with("_fy")
                    || n.ends_with("_fz")
                    || n.starts_with("gh_")
            },
        );
        eprintln!("{tag}: activations {da:.2e} ({na}), forces {df:.2e} N ({nf}), reaction forces {dr:.2e} N ({nr})");
        assert_eq!(na, 8);
        assert!(nr >= 6, "{nr} reaction columns compared");
        // both solved to the core's tolerances (gap 1e-8) from differently
        // conditioned but equivalent equations: measured 1.2e-6 (SO), the
        // forces 8.7e-4 N of up to ~900 N
        assert!(da < 1e-5, "{tag}: activations differ by {da:e}");
        assert!(df < 1e-2, "{tag}: muscle forces differ by {df:e} N");
        assert!(dr < 1e-2, "{tag}: reaction forces differ by {dr:e} N");
    }
}
