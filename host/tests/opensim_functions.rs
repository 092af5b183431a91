//! Every function OpenSim 4.6 evaluated for `opensim/ref_functions.py`
//! (value, first and second derivative), against `Function::eval`: the
//! synthetic cases of every kind and every distinct function of the four
//! models, at their knots, midpoints, points within 1e-13 of the end knots
//! and outside the range. The definitions are read in wmido's TOML form
//! (`definitions.toml`, numbers as OpenSim parsed them).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use wmido::formats::function::Function;

#[derive(Deserialize)]
struct Definitions {
    case: Vec<Case>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    source: String,
    /// OpenSim's class, as it read the element.
    kind: String,
    f: Function,
}

/// Relative tolerance of the kinds evaluated by the same arithmetic as
/// OpenSim's (against the value itself, with an absolute floor).
const REL: f64 = 1e-12;
const ABS: f64 = 1e-15;
/// GCVSpline: OpenSim's comes from GCVSPL's B-spline solve (with a
/// smoothing parameter of 1e-15 relative), ours from a Hermite-form solve;
/// the error is measured against the largest magnitude of that quantity
/// over the case's points (met: 1.5e-12).
const GCV_REL: f64 = 1e-11;

#[test]
fn every_function_matches_opensim() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/opensim_ref/functions");
    let text = std::fs::read_to_string(dir.join("definitions.toml")).unwrap();
    let defs: Definitions = toml::from_str(&text).unwrap();
    let cases: BTreeMap<&str, &Case> = defs.case.iter().map(|c| (c.name.as_str(), c)).collect();
    let csv = std::fs::read_to_string(dir.join("functions.csv")).unwrap();
    // (case, x, [value, d1, d2]) rows
    let mut rows: Vec<(&Case, f64, [f64; 3])> = Vec::new();
    for (n, line) in csv.lines().enumerate() {
        if line.starts_with('#') || line.starts_with("case,") {
            continue;
        }
        let v: Vec<&str> = line.split(',').collect();
        assert_eq!(v.len(), 5, "functions.csv:{}: {line}", n + 1);
        let num = |s: &str| s.parse::<f64>().unwrap();
        let case = cases
            .get(v[0])
            .unwrap_or_else(|| panic!("functions.csv:{}: no case {}", n + 1, v[0]));
        rows.push((case, num(v[1]), [num(v[2]), num(v[3]), num(v[4])]));
    }
    assert!(rows.len() > 1000, "{} rows", rows.len());
    // each case's largest magnitude per quantity (the GCV scale)
    let mut scale: BTreeMap<&str, [f64; 3]> = BTreeMap::new();
    for (c, _, want) in &rows {
        let s = scale.entry(c.name.as_str()).or_insert([0.0; 3]);
        for k in 0..3 {
            s[k] = s[k].max(want[k].abs());
        }
    }
    // per kind: rows, max abs error, max rel error (as the tolerance
    // measures it), and the worst row
    let mut report: BTreeMap<&str, (usize, f64, f64, String)> = BTreeMap::new();
    let mut failures = Vec::new();
    for (c, x, want) in &rows {
        let got = c.f.eval(*x);
        let gcv = matches!(c.f, Function::GcvSpline(_));
        let r = report
            .entry(c.kind.as_str())
            .or_insert((0, 0.0, 0.0, String::new()));
        r.0 += 1;
        for k in 0..3 {
            let err = (got[k] - want[k]).abs();
            let (rel, ok) = if gcv {
                let s = scale[c.name.as_str()][k].max(f64::MIN_POSITIVE);
                (err / s, err <= GCV_REL * s)
            } else {
                (
                    err / want[k].abs().max(ABS / REL),
                    err <= REL * want[k].abs() + ABS,
                )
            };
            r.1 = r.1.max(err);
            if rel > r.2 {
                r.2 = rel;
                r.3 = format!("{} ({}) x = {x} d{k}", c.name, c.source);
            }
            if !ok {
                failures.push(format!(
                    "{} {} ({}) x = {x}: d{k} = {}, OpenSim {} (error {err:e})",
                    c.kind, c.name, c.source, got[k], want[k]
                ));
            }
        }
    }
    for (kind, (n, abs, rel, worst)) in &report {
        println!("{kind:24} {n:4} points  max abs {abs:.2e}  max rel {rel:.2e}  worst {worst}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    for kind in [
        "SimmSpline",
        "PiecewiseLinearFunction",
        "GCVSpline",
        "Constant",
        "LinearFunction",
        "PolynomialFunction",
        "MultiplierFunction",
    ] {
        assert!(report.contains_key(kind), "no {kind} case");
    }
}
