//! Frames for the firmware (issue #9): a prepared recording written as Rust
//! source that a `#![no_std]` build compiles in, and the host side of the
//! bit-identity check, the same WMIDO run natively with an FNV-1a hash of
//! every saved frame's results.
//!
//! Every `f64` is written with `{:?}`, the shortest decimal that reads back
//! to the same bits (rustc parses float literals correctly rounded), so the
//! firmware sees exactly the host's numbers. `tests/firmware/run.sh`
//! compares the firmware's hash on QEMU with [`march_bits`]'s.

use std::fmt::Write as _;

use wmido_core::{ActivationDynamics, Criterion, FrameResult, Method, Settings, SolveStatus};

use crate::pipeline::prepare::Prepared;

/// Default WMIDO window of an exported run, frames (the paper's).
pub const WINDOW: usize = 10;
/// WMIDO step of an exported run, frames.
pub const STEP: usize = 5;

/// The method of an exported run: WMIDO with window `k` (1 <= k),
/// `l = min(5, k)`, activation dynamics on with the default time constants.
pub fn method(window: usize) -> Method {
    Method::wmido(
        window,
        STEP.min(window),
        Some(ActivationDynamics::default()),
    )
}

/// FNV-1a 64-bit offset basis.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a 64-bit prime.
pub const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// Folds the little-endian bytes of each value's `to_bits()` into an FNV-1a
/// 64-bit hash `h`.
pub fn fnv1a_f64(mut h: u64, values: &[f64]) -> u64 {
    for v in values {
        for byte in v.to_bits().to_le_bytes() {
            h ^= u64::from(byte);
            h = h.wrapping_mul(FNV_PRIME);
        }
    }
    h
}

/// One solved window of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WindowLine {
    /// Window index.
    pub index: usize,
    /// Its solve status.
    pub status: SolveStatus,
    /// Its interior-point iterations.
    pub iterations: usize,
}

/// The results of [`march_bits`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MarchBits {
    /// Each window, in order.
    pub windows: Vec<WindowLine>,
    /// Frames saved.
    pub frames: usize,
    /// FNV-1a 64 over the bits of every saved frame's activations then
    /// reactions, frame by frame in order.
    pub hash: u64,
}

impl MarchBits {
    /// True when every window ended `Solved`.
    pub fn all_solved(&self) -> bool {
        self.windows.iter().all(|w| w.status == SolveStatus::Solved)
    }
}

/// Marches frames `first..first + count` of `prepared` with
/// [`method`]`(window)`, the model's criterion and default settings, as the
/// firmware does, and hashes the results.
///
/// # Errors
/// The frame range is out of bounds, or the marcher rejects the model or a
/// frame (the message says which).
pub fn march_bits(
    prepared: &Prepared,
    first: usize,
    count: usize,
    window: usize,
) -> Result<MarchBits, String> {
    march_bits_with(prepared, method(window), Settings::default(), first, count)
}

/// [`march_bits`] with another method and settings (the firmware's SO
/// builds march `Method::so()`, cold or with the warm start).
///
/// # Errors
/// As [`march_bits`], or invalid settings.
pub fn march_bits_with(
    prepared: &Prepared,
    method: Method,
    settings: Settings,
    first: usize,
    count: usize,
) -> Result<MarchBits, String> {
    check_range(prepared, first, count, method.window)?;
    let mut ws = prepared.workspace(&method);
    let mut marcher = prepared.marcher_with(prepared.criterion, method, settings, &mut ws)?;
    let mut out = MarchBits {
        windows: Vec::new(),
        frames: 0,
        hash: FNV_OFFSET,
    };
    let mut sink = |r: &FrameResult<'_>| {
        if out.windows.last().is_none_or(|w| w.index != r.window) {
            out.windows.push(WindowLine {
                index: r.window,
                status: r.status,
                iterations: r.iterations,
            });
        }
        out.hash = fnv1a_f64(out.hash, r.activations);
        out.hash = fnv1a_f64(out.hash, r.reactions);
        out.frames += 1;
    };
    for i in first..first + count {
        marcher
            .push(&prepared.frame(i), &mut sink)
            .map_err(|e| format!("frame {i}: {e}"))?;
    }
    marcher.finish(&mut sink);
    Ok(out)
}

fn check_range(
    prepared: &Prepared,
    first: usize,
    count: usize,
    window: usize,
) -> Result<(), String> {
    let n = prepared.frames.len();
    if count == 0 || first.checked_add(count).is_none_or(|end| end > n) || window == 0 {
        return Err(format!(
            "frames {first}..{} out of the recording's 0..{n}, or window 0",
            first.saturating_add(count)
        ));
    }
    Ok(())
}

/// A float literal that reads back to the same bits.
fn lit(v: f64) -> String {
    if v.is_finite() {
        let s = format!("{v:?}");
        debug_assert_eq!(s.parse::<f64>().map(f64::to_bits), Ok(v.to_bits()));
        s
    } else if v.is_nan() {
        "f64::NAN".to_string()
    } else if v > 0.0 {
        "f64::INFINITY".to_string()
    } else {
        "f64::NEG_INFINITY".to_string()
    }
}

fn list(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| lit(*v))
        .collect::<Vec<_>>()
        .join(", ")
}

fn static_vec(out: &mut String, doc: &str, name: &str, values: &[f64]) {
    let _ = writeln!(out, "/// {doc}");
    let _ = writeln!(
        out,
        "pub static {name}: [f64; {}] = [{}];",
        values.len(),
        list(values)
    );
}

/// One `static` array of per-frame arrays, `row` values a line.
fn per_frame(
    out: &mut String,
    first: usize,
    doc: &str,
    name: &str,
    len: &str,
    row: usize,
    values: &[Vec<f64>],
) {
    let _ = writeln!(
        out,
        "/// {doc}\npub static {name}: [[f64; {len}]; FRAMES] = ["
    );
    for (t, v) in values.iter().enumerate() {
        let _ = writeln!(out, "    // frame {}\n    [", first + t);
        for chunk in v.chunks(row.max(1)) {
            let _ = writeln!(out, "        {},", list(chunk));
        }
        out.push_str("    ],\n");
    }
    out.push_str("];\n");
}

/// Writes frames `first..first + count` of `prepared` (at most the
/// recording's length) as a Rust module for `tests/firmware/src/frames.rs`:
/// the muscle dims, the model constants, the criterion, the method
/// ([`method`]`(window)`) and per frame its time, `A`,
/// `b`, active and passive forces and glenoid axes. The frame data are
/// `static`s (one copy in flash) of fixed-size arrays.
///
/// # Panics
/// When the frame range is empty or out of bounds.
pub fn export_frames_rust(
    prepared: &Prepared,
    first: usize,
    count: usize,
    window: usize,
) -> String {
    if let Err(e) = check_range(prepared, first, count, window) {
        panic!("export_frames_rust: {e}");
    }
    let d = prepared.dims;
    let (nr, na, m, nn) = (d.reactions, d.bundles, d.equations, d.nonnegative);
    let n = nr + na;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "//! Frames {first}..{} of a prepared recording ({} frames), for the firmware.",
        first + count,
        prepared.frames.len()
    );
    o.push_str(
        "//! GENERATED by `wmido::pipeline::export::export_frames_rust` (regenerate with\n\
         //! `WMIDO_REGENERATE=1 cargo test -p wmido --test firmware_bits`); do not edit.\n\
         //! Every f64 is written with `{:?}`, so it reads back to the host's bits.\n\
         #![allow(dead_code)]\n\
         #![allow(clippy::all)]\n\n\
         use wmido_core::{ActivationDynamics, Criterion, GhModel, Glenoid, Method, MuscleDims};\n\n",
    );
    let _ = writeln!(
        o,
        "/// Problem sizes.\npub const DIMS: MuscleDims = MuscleDims {{ reactions: {nr}, bundles: {na}, equations: {m}, nonnegative: {nn} }};"
    );
    let _ = writeln!(
        o,
        "/// Joint-reaction components.\npub const NR: usize = {nr};\n/// Bundles.\npub const NA: usize = {na};\n/// Equations of motion per frame.\npub const M: usize = {m};\n/// Variables per frame.\npub const N: usize = {n};"
    );
    let _ = writeln!(
        o,
        "/// Index of the first exported frame in the recording.\npub const FIRST: usize = {first};\n/// Frames exported.\npub const FRAMES: usize = {count};\n"
    );
    model_constants(&mut o, prepared);
    method_constants(&mut o, window);
    frame_statics(&mut o, prepared, first, count);
    o
}

/// The model's constants: volumes, PCSAs, weights, the non-negative
/// reactions, the GH model and the criterion.
fn model_constants(o: &mut String, prepared: &Prepared) {
    let _ = writeln!(
        o,
        "/// Muscle volume, m³.\npub const VOLUME: [f64; NA] = [{}];",
        list(&prepared.volume)
    );
    let _ = writeln!(
        o,
        "/// Physiological cross-sectional area, m².\npub const PCSA: [f64; NA] = [{}];",
        list(&prepared.pcsa)
    );
    let _ = writeln!(
        o,
        "/// Sum-of-squares weights.\npub const WEIGHT: [f64; NA] = [{}];",
        list(&prepared.weight)
    );
    let _ = writeln!(
        o,
        "/// Reaction components that must be >= 0.\npub const NONNEGATIVE: [usize; {}] = [{}];",
        prepared.nonnegative.len(),
        prepared
            .nonnegative
            .iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let gh = match prepared.gh {
        None => "None".to_string(),
        Some(g) => format!(
            "Some(GhModel {{ index: [{}, {}, {}], threshold: [{}] }})",
            g.index[0],
            g.index[1],
            g.index[2],
            list(&g.threshold)
        ),
    };
    let _ = writeln!(
        o,
        "/// Glenohumeral stability rows.\npub const GH: Option<GhModel> = {gh};"
    );
    let crit = match prepared.criterion {
        Criterion::J1 { c1, c2, c3 } => format!(
            "Criterion::J1 {{ c1: {}, c2: {}, c3: {} }}",
            lit(c1),
            lit(c2),
            lit(c3)
        ),
        Criterion::J2 => "Criterion::J2".to_string(),
        Criterion::SumSquares => "Criterion::SumSquares".to_string(),
    };
    let _ = writeln!(
        o,
        "/// The model's criterion.\npub const CRITERION: Criterion = {crit};"
    );
}

/// The exported run's method, [`method`]`(window)`.
fn method_constants(o: &mut String, window: usize) {
    let meth = method(window);
    let ad = match meth.activation_dynamics {
        None => "None".to_string(),
        Some(ad) => format!(
            "Some(ActivationDynamics {{ tau_act: {}, tau_deact: {} }})",
            lit(ad.tau_act),
            lit(ad.tau_deact)
        ),
    };
    let _ = writeln!(
        o,
        "/// WMIDO window k.\npub const WINDOW: usize = {};\n/// WMIDO step l.\npub const STEP: usize = {};\n/// WMIDO k = {}, l = {}, activation dynamics {}.\npub const METHOD: Method = Method::wmido(WINDOW, STEP, {ad});\n",
        meth.window,
        meth.step,
        meth.window,
        meth.step,
        if meth.activation_dynamics.is_some() { "on" } else { "off" }
    );
}

/// Per frame: its time, `A`, `b`, active and passive forces and glenoid
/// axes.
fn frame_statics(o: &mut String, prepared: &Prepared, first: usize, count: usize) {
    let d = prepared.dims;
    let (nr, na, m) = (d.reactions, d.bundles, d.equations);
    let n = nr + na;
    let frames: Vec<_> = (first..first + count).map(|i| prepared.frame(i)).collect();
    let time: Vec<f64> = frames.iter().map(|f| f.time).collect();
    static_vec(o, "Time stamps, s.", "TIME", &time);
    let rows = |get: for<'f> fn(&wmido_core::Frame<'f>) -> &'f [f64]| -> Vec<Vec<f64>> {
        frames.iter().map(|f| get(f).to_vec()).collect()
    };
    per_frame(
        o,
        first,
        "Equations of motion A, m × n row-major, per frame.",
        "EOM_MAT",
        "M * N",
        n,
        &rows(|f| f.eom_mat),
    );
    per_frame(
        o,
        first,
        "Right-hand sides b, per frame.",
        "EOM_RHS",
        "M",
        m,
        &rows(|f| f.eom_rhs),
    );
    per_frame(
        o,
        first,
        "Active force per unit activation, N, per frame.",
        "ACTIVE_FORCE",
        "NA",
        na,
        &rows(|f| f.active_force),
    );
    per_frame(
        o,
        first,
        "Passive fibre force, N, per frame.",
        "PASSIVE_FORCE",
        "NA",
        na,
        &rows(|f| f.passive_force),
    );
    o.push_str("/// Glenoid axes per frame.\npub static GLENOID: [Glenoid; FRAMES] = [\n");
    for f in &frames {
        let g = f.glenoid;
        let dirs: Vec<String> = g
            .directions
            .iter()
            .map(|d| format!("[{}]", list(d)))
            .collect();
        let _ = writeln!(
            o,
            "    Glenoid {{ normal: [{}], directions: [{}] }},",
            list(&g.normal),
            dirs.join(", ")
        );
    }
    o.push_str("];\n");
}
