//! What the host's test files share: where the OpenSim data are, the
//! files of an output folder, a heap-peak allocator (`peak`).

use std::path::{Path, PathBuf};

#[allow(dead_code)] // only the memory tests install it
pub mod peak;

/// The OpenSim data folder (`$WMIDO_OPENSIM_DATA`, default
/// `../shared/opensim` beside the checkout), when it holds arm26. Without
/// it a test prints why and passes, except under `CI=true`, where it panics:
/// CI has the data, so their absence is a fault, not a skip.
pub fn opensim_data() -> Option<PathBuf> {
    let dir = std::env::var_os("WMIDO_OPENSIM_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/opensim"));
    if dir.join("arm26/arm26.osim").is_file() {
        return Some(dir);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "OpenSim reference data not found at {} (set WMIDO_OPENSIM_DATA)",
            dir.display()
        );
    }
    eprintln!("skipped: no OpenSim data at {}", dir.display());
    None
}

/// arm26's folder in [`opensim_data`].
#[allow(dead_code)] // not every test file uses it
pub fn arm26_dir() -> Option<PathBuf> {
    opensim_data().map(|d| d.join("arm26"))
}

/// The data rows of the reference CSV `host/tests/opensim_ref/<folder>/<name>`
/// (after its `#` header and its column names), split at commas.
#[allow(dead_code)] // not every test file uses it
pub fn reference_rows(folder: &str, name: &str) -> Vec<Vec<String>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/opensim_ref")
        .join(folder)
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// A reference field as a number.
#[allow(dead_code)] // not every test file uses it
pub fn num(s: &str) -> f64 {
    s.parse()
        .unwrap_or_else(|_| panic!("`{s}` is not a number"))
}

/// `|a − b| / max(1, |b|)`: relative, absolute below one (curve values and
/// forces pass through 0).
#[allow(dead_code)] // not every test file uses it
pub fn err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// SO (Σ a² over muscles and actuators) on every frame of `p`, each frame
/// `Solved`: the activations and forces (N, N·m) per frame, in bundle order.
#[allow(dead_code)] // not every test file uses it
pub fn so_march(p: &wmido::pipeline::prepare::Prepared) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let method = wmido_core::Method::so();
    let mut ws = p.workspace(&method);
    let mut marcher = p
        .marcher(wmido_core::Criterion::SumSquares, method, &mut ws)
        .unwrap();
    let (mut act, mut force) = (Vec::new(), Vec::new());
    let mut sink = |r: &wmido_core::FrameResult<'_>| {
        assert_eq!(
            r.status,
            wmido_core::SolveStatus::Solved,
            "frame {}",
            r.index
        );
        act.push(r.activations.to_vec());
        force.push(r.muscle_forces.to_vec());
    };
    for t in 0..p.frames.len() {
        marcher.push(&p.frame(t), &mut sink).unwrap();
    }
    marcher.finish(&mut sink);
    assert_eq!(act.len(), p.time.len());
    (act, force)
}

/// Linear interpolation of column `c` of `rows` (time in column 0) at `t`;
/// `None` outside their time span.
#[allow(dead_code)] // not every test file uses it
pub fn interpolate(rows: &[Vec<f64>], c: usize, t: f64) -> Option<f64> {
    let k = rows.windows(2).position(|w| w[0][0] <= t && t <= w[1][0])?;
    let w = (t - rows[k][0]) / (rows[k + 1][0] - rows[k][0]);
    Some(rows[k][c] * (1.0 - w) + rows[k + 1][c] * w)
}

/// The files of a folder, sorted; summary.json without its wall-time lines.
#[allow(dead_code)] // not every test file uses it
pub fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let mut bytes = std::fs::read(&p).unwrap();
            if name == "summary.json" {
                let text = String::from_utf8(bytes).unwrap();
                bytes = text
                    .lines()
                    .filter(|l| !l.contains("wall_seconds") && !l.contains("realtime_factor"))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes();
            }
            (name, bytes)
        })
        .collect();
    v.sort();
    v
}
