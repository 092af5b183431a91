//! The scapulohumeral rhythm of de Groot & Brand 2001 (Clin Biomech
//! 16:735–743) and the generated frontal-plane abduction of the default
//! upper-limb model (`models/upper-limb/`, issue #5).
//!
//! # The regression
//!
//! De Groot & Brand give the clavicle and scapula orientations relative to
//! the **thorax** as linear functions of the humerothoracic plane of
//! elevation `Hy` and elevation `Hz` (degrees, DSEM frames: X lateral,
//! Y superior, Z posterior), with the subject's rest angles `C0`, `S0`
//! (the coefficients as in the DAS3 file `estimate_shoulder_angles.m`,
//! de Groot & Brand 2001 regression):
//!
//! ```text
//! Cy = −4.983 + 0.120·Hy − 0.242·Hz + 0.851·C0_y
//! Cz =  3.917 − 0.046·Hy + 0.123·Hz + 0.493·C0_z
//! Sy = −1.203 + 0.140·Hy − 0.049·Hz + 0.901·S0_y
//! Sz =  3.095 − 0.079·Hy + 0.396·Hz + 0.414·S0_z
//! Sx =  0.659 − 0.028·Hy + 0.184·Hz + 0.886·S0_x
//! ```
//!
//! with the DSEM average rest angles `C0 = (−28.573, 11.680, 7.482)°`,
//! `S0 = (32.047, 10.669, −10.320)°`. The clavicle's axial rotation is not
//! in the regression; **our choice** keeps it at `C0_x = 7.482°`.
//!
//! **Our choice: limited clavicle retraction.** Extrapolated to 150° the
//! regression retracts the clavicle by `0.242 · 150 = 36°`, which with the
//! DSEM clavicle (AC 0.208 m from SC) moves the GH centre 11 cm medially
//! (5.9 cm already at 90°) — far more than observed. [`abduction`] therefore
//! uses [`limited_girdle`]: the retraction increment `−0.242·Hz` becomes
//! `−15°·tanh(0.242·Hz / 15°)` (same slope at rest, at most 15° more
//! retraction), which keeps the medial GH shift under 5 cm over the whole
//! motion (4.8 cm at 150°; the test `gh_centre_moves_less_than_5_cm_medially`
//! checks it). The other four angles are the regression's.
//!
//! # From thorax angles to the model's joint angles
//!
//! The model's joints are relative (body-fixed sequences,
//! `R = R_a R_b R_c` for `"abc"`, see [`crate::biomech::kinematics`]):
//!
//! * SC (`"yzx"`, thorax → clavicle): the clavicle angles themselves
//!   (with the limited retraction),
//!   `sc = (Cy, Cz, Cx)`.
//! * AC (`"yzx"`, clavicle → scapula): `R_AC = R_Cᵀ R_S` with
//!   `R_C = R_yzx(Cy, Cz, Cx)`, `R_S = R_yzx(Sy, Sz, Sx)`, decomposed again
//!   as Y–Z–X (no gimbal problem: the middle angle stays far from ±90°).
//! * GH (`"yzy"`, scapula → humerus): the humerus relative to the thorax is
//!   `R_H = R_z(Hz)` (plane of elevation `Hy = 0`, the frontal plane, and
//!   **our choice** of zero humerothoracic axial rotation), so the target is
//!   `R_GH = R_Sᵀ R_H`: the thorax–humerus elevation minus the scapular
//!   contribution. Its exact Y–Z–Y decomposition is singular where the GH
//!   elevation passes through zero (near `Hz ≈ 12°`, where the humerus
//!   crosses the scapula's Y axis): the plane of elevation would swing by up
//!   to 180° within a few frames, which the 6 Hz smoothing of
//!   [`crate::pipeline::prepare`] cannot follow. **Approximation:** `gh_y` is the exact plane of
//!   elevation of `R_GH` at elevations clearly above the singularity and is
//!   held (with a smooth blend, [`gh_plane`]) at its value at 30° below
//!   that, where the GH elevation is under 13° and the plane hardly matters;
//!   `gh_z` is the angle of the humeral long axis (in the scapula frame)
//!   projected on that plane, measured from the scapula's −Y axis, so the
//!   elevation is exact in that plane; `gh_yy` is the Y rotation closest to
//!   the remaining rotation `(R_y(gh_y) R_z(gh_z))ᵀ R_GH`. Above about
//!   45° the humerus orientation is exact; below, the humeral long axis
//!   leaves the thorax's frontal plane by at most a few degrees (the tests
//!   bound it: its thorax Z component stays below 20 % of its length, and
//!   the elevation reaches the peak).
//!
//! # The motion
//!
//! [`abduction`] raises the arm from the side (`Hz = 0`) to
//! `peak_elevation_deg` and back with a raised cosine,
//! `Hz(t) = peak · (1 − cos 2πt/T) / 2`, sampled at `rate_hz` from 0 to `T`
//! inclusive (7 s at 100 Hz: 701 frames), elbow extended
//! (`elbow_flexion = 0`) and forearm at `pro_sup = 0` (our choice of
//! neutral). [`to_mot`] writes it as OpenSim `.mot` text with fixed
//! formatting, so `models/upper-limb/abduction.mot` is rebuilt bit for bit
//! (`WMIDO_REGENERATE=1 cargo test -p wmido --lib rhythm`).

use crate::formats::motion::Motion;

type M3 = [[f64; 3]; 3];

/// The DSEM average rest angles of the clavicle (Y, Z, X), degrees.
pub const CLAVICLE_REST_DEG: [f64; 3] = [-28.573, 11.680, 7.482];
/// The DSEM average rest angles of the scapula (Y, Z, X), degrees.
pub const SCAPULA_REST_DEG: [f64; 3] = [32.047, 10.669, -10.320];

/// The model's coordinate names, in the column order of [`abduction`].
pub const COORDINATES: [&str; 11] = [
    "sc_y",
    "sc_z",
    "sc_x",
    "ac_y",
    "ac_z",
    "ac_x",
    "gh_y",
    "gh_z",
    "gh_yy",
    "elbow_flexion",
    "pro_sup",
];

/// Clavicle and scapula orientations relative to the thorax, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GirdleAngles {
    /// Clavicle (Y, Z, X): protraction/retraction, elevation, axial.
    pub clavicle: [f64; 3],
    /// Scapula (Y, Z, X): protraction, lateral (upward) rotation, tilt.
    pub scapula: [f64; 3],
}

/// The de Groot & Brand 2001 regression at humerothoracic plane of
/// elevation `hy_deg` and elevation `hz_deg`, with the DSEM rest angles;
/// the clavicle's axial rotation is held at its rest value (our choice).
pub fn de_groot_brand(hy_deg: f64, hz_deg: f64) -> GirdleAngles {
    let (c0, s0) = (CLAVICLE_REST_DEG, SCAPULA_REST_DEG);
    let (hy, hz) = (hy_deg, hz_deg);
    GirdleAngles {
        clavicle: [
            -4.983 + 0.120 * hy - 0.242 * hz + 0.851 * c0[0],
            3.917 - 0.046 * hy + 0.123 * hz + 0.493 * c0[1],
            c0[2],
        ],
        scapula: [
            -1.203 + 0.140 * hy - 0.049 * hz + 0.901 * s0[0],
            3.095 - 0.079 * hy + 0.396 * hz + 0.414 * s0[1],
            0.659 - 0.028 * hy + 0.184 * hz + 0.886 * s0[2],
        ],
    }
}

/// Largest clavicle retraction (degrees, beyond the regression's value at
/// `Hz = 0`) that the generated motion uses; see [`limited_girdle`].
pub const CLAVICLE_RETRACTION_LIMIT_DEG: f64 = 15.0;

/// The girdle angles used by [`abduction`] at frontal-plane elevation
/// `hz_deg`: [`de_groot_brand`] with the clavicle retraction increment
/// `−0.242·Hz` replaced by the smooth saturation
/// `−L·tanh(0.242·Hz / L)`, `L =` [`CLAVICLE_RETRACTION_LIMIT_DEG`]
/// (**our choice**, see the module docs).
pub fn limited_girdle(hz_deg: f64) -> GirdleAngles {
    let mut g = de_groot_brand(0.0, hz_deg);
    let l = CLAVICLE_RETRACTION_LIMIT_DEG;
    let rest = de_groot_brand(0.0, 0.0).clavicle[0];
    g.clavicle[0] = rest - l * (0.242 * hz_deg / l).tanh();
    g
}

fn rx(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

fn ry(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

fn rz(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

fn mul(a: &M3, b: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

fn transpose(a: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[j][i];
        }
    }
    r
}

fn yzx(a: [f64; 3]) -> M3 {
    mul(&mul(&ry(a[0]), &rz(a[1])), &rx(a[2]))
}

/// Y–Z–X angles (rad) of `r = R_y(a) R_z(b) R_x(c)`, `|b| < 90°`.
fn to_yzx(r: &M3) -> [f64; 3] {
    let b = r[1][0].clamp(-1.0, 1.0).asin();
    let a = (-r[2][0]).atan2(r[0][0]);
    let c = (-r[1][2]).atan2(r[1][1]);
    [a, b, c]
}

/// The plane of elevation (rad) of the humeral long axis `d` (scapula
/// frame) for `R_y(a) R_z(b)`: `d = (cos a sin b, −cos b, −sin a sin b)`.
fn plane_of(d: [f64; 3]) -> f64 {
    (-d[2]).atan2(d[0])
}

/// The joint angles (degrees, in [`COORDINATES`] order without the elbow
/// and forearm) for frontal-plane humerothoracic elevation `hz_deg`, with
/// the GH plane of elevation held at `gh_plane_rad` (see the module docs).
fn shoulder_angles(hz_deg: f64, gh_plane_rad: f64) -> [f64; 9] {
    let d2r = std::f64::consts::PI / 180.0;
    let g = limited_girdle(hz_deg);
    let rc = yzx(g.clavicle.map(|x| x * d2r));
    let rs = yzx(g.scapula.map(|x| x * d2r));
    let ac = to_yzx(&mul(&transpose(&rc), &rs));
    let target = mul(&transpose(&rs), &rz(hz_deg * d2r));
    // humeral long axis (−Y of the humerus) in the scapula frame
    let d = [-target[0][1], -target[1][1], -target[2][1]];
    let a = gh_plane_rad;
    let n0 = [a.cos(), 0.0, -a.sin()];
    let b = (d[0] * n0[0] + d[2] * n0[2]).atan2(-d[1]);
    let rest = mul(&transpose(&mul(&ry(a), &rz(b))), &target);
    let c = (rest[0][2] - rest[2][0]).atan2(rest[0][0] + rest[2][2]);
    let r2d = 1.0 / d2r;
    [
        g.clavicle[0],
        g.clavicle[1],
        g.clavicle[2],
        ac[0] * r2d,
        ac[1] * r2d,
        ac[2] * r2d,
        a * r2d,
        b * r2d,
        c * r2d,
    ]
}

/// The exact GH plane of elevation (rad) at frontal-plane humerothoracic
/// elevation `hz_deg` (valid where the GH elevation is clearly positive,
/// i.e. above about 20°).
fn exact_gh_plane(hz_deg: f64) -> f64 {
    let d2r = std::f64::consts::PI / 180.0;
    let g = limited_girdle(hz_deg);
    let rs = yzx(g.scapula.map(|x| x * d2r));
    let target = mul(&transpose(&rs), &rz(hz_deg * d2r));
    plane_of([-target[0][1], -target[1][1], -target[2][1]])
}

/// Elevation (degrees) below which the GH plane of elevation is held.
pub const PLANE_HOLD_DEG: f64 = 30.0;

/// The GH plane of elevation (rad) used at frontal-plane humerothoracic
/// elevation `hz_deg`: the exact plane at a smooth maximum of `hz_deg` and
/// [`PLANE_HOLD_DEG`], `h = 30 + 5 ln(1 + exp((hz − 30)/5))` (see the
/// module docs).
pub fn gh_plane(hz_deg: f64) -> f64 {
    let w = 5.0;
    let x = (hz_deg - PLANE_HOLD_DEG) / w;
    // ln(1 + e^x) without overflow
    let softplus = if x > 30.0 { x } else { x.exp().ln_1p() };
    exact_gh_plane(PLANE_HOLD_DEG + w * softplus)
}

/// A frontal-plane abduction of `duration_s` seconds sampled at `rate_hz`
/// (frames at `i / rate_hz`, `i = 0 ..= round(duration_s · rate_hz)`):
/// humerothoracic elevation `peak · (1 − cos 2πt/T) / 2` (degrees), the
/// shoulder girdle from [`limited_girdle`], GH angles as in the module
/// docs, elbow extended and `pro_sup = 0`. Columns are [`COORDINATES`], in
/// degrees.
pub fn abduction(duration_s: f64, rate_hz: f64, peak_elevation_deg: f64) -> Motion {
    let n = (duration_s * rate_hz).round() as usize + 1;
    let mut values = vec![Vec::with_capacity(n); COORDINATES.len()];
    let mut time = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / rate_hz;
        let phase = 2.0 * std::f64::consts::PI * t / duration_s;
        let hz = peak_elevation_deg * 0.5 * (1.0 - phase.cos());
        let q = shoulder_angles(hz, gh_plane(hz));
        for (c, v) in q.iter().enumerate() {
            values[c].push(*v);
        }
        values[9].push(0.0);
        values[10].push(0.0);
        time.push(t);
    }
    Motion {
        names: COORDINATES.iter().map(|s| s.to_string()).collect(),
        time,
        values,
        in_degrees: true,
        labels_at: None,
    }
}

/// OpenSim `.mot` text of `m`: a header (`nRows`, `nColumns` counting
/// `time`, `inDegrees`, `endheader`), the column labels, then one row per
/// frame, tab-separated, times with 6 decimals and values with 8 (fixed
/// formatting: the same motion always gives the same bytes).
pub fn to_mot(m: &Motion) -> String {
    let mut s = String::new();
    s.push_str("abduction\nversion=1\n");
    s.push_str(&format!("nRows={}\n", m.frames()));
    s.push_str(&format!("nColumns={}\n", m.names.len() + 1));
    s.push_str(&format!(
        "inDegrees={}\n",
        if m.in_degrees { "yes" } else { "no" }
    ));
    s.push_str(
        "# generated by wmido::biomech::rhythm::abduction (de Groot & Brand 2001 rhythm, clavicle retraction limited to 15 deg, frontal-plane abduction)\n",
    );
    s.push_str("endheader\ntime");
    for n in &m.names {
        s.push('\t');
        s.push_str(n);
    }
    s.push('\n');
    for i in 0..m.frames() {
        s.push_str(&format!("{:.6}", m.time[i]));
        for c in &m.values {
            let v = c[i];
            // no "-0.00000000"
            let v = if v == 0.0 { 0.0 } else { v };
            s.push_str(&format!("\t{:.8}", v));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::biomech::kinematics::Skeleton;
    use crate::formats::model::read_model;
    use std::path::PathBuf;

    fn model_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/upper-limb")
    }

    fn skeleton() -> Skeleton {
        let model = read_model(&model_dir().join("model.toml")).unwrap();
        Skeleton::new(&model).unwrap()
    }

    /// Thorax positions of the AC, GH and elbow centres for coordinates `q`
    /// (degrees, [`COORDINATES`] order).
    fn centres(sk: &Skeleton, q_deg: &[f64]) -> [[f64; 3]; 3] {
        let mut q = vec![0.0; sk.n_q()];
        for (i, name) in COORDINATES.iter().enumerate() {
            q[sk.coordinate_index(name).unwrap()] = q_deg[i].to_radians();
        }
        let z = vec![0.0; sk.n_q()];
        let st = sk.state(&q, &z, &z).unwrap();
        let b = |n: &str| sk.body_index(n).unwrap();
        [
            st[b("scapula")].origin,
            st[b("humerus")].origin,
            st[b("ulna")].origin,
        ]
    }

    #[test]
    fn regression_matches_hand_values() {
        // Hz = 0: Cy = -4.983 + 0.851 * -28.573 = -29.298623
        let g = de_groot_brand(0.0, 0.0);
        assert!((g.clavicle[0] - (-29.298623)).abs() < 1e-9);
        // Hz = 90: Cz = 3.917 + 0.123 * 90 + 0.493 * 11.680 = 20.74524
        let g = de_groot_brand(0.0, 90.0);
        assert!((g.clavicle[1] - 20.74524).abs() < 1e-9);
        // Sz = 3.095 + 0.396 * 90 + 0.414 * 10.669 = 43.151966
        assert!((g.scapula[1] - 43.151966).abs() < 1e-9);
        // Sy = -1.203 - 0.049 * 90 + 0.901 * 32.047 = 23.261347
        assert!((g.scapula[0] - 23.261347).abs() < 1e-9);
        // Hy = 30, Hz = 60: Sx = 0.659 - 0.84 + 11.04 + 0.886 * -10.32 = 1.71548
        let g = de_groot_brand(30.0, 60.0);
        assert!((g.scapula[2] - 1.71548).abs() < 1e-9);
    }

    #[test]
    fn rest_pose_matches_the_derived_joint_centres() {
        // DAS3 rest angles (rad), elbow and forearm at 0
        let rest = [
            -0.5844, 0.0873, 0.5745, 0.7954, 0.0080, -0.2105, 0.7656, -0.0038, -0.6049,
        ];
        let mut q: Vec<f64> = rest.iter().map(|x: &f64| x.to_degrees()).collect();
        q.extend([0.0, 0.0]);
        let c = centres(&skeleton(), &q);
        let want = [
            [0.162, -0.012, 0.137],
            [0.164, -0.026, 0.090],
            [0.274, -0.287, 0.026],
        ];
        for (got, want) in c.iter().zip(want) {
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1.5e-3, "{got:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn motion_has_701_rows_and_increasing_time() {
        let m = abduction(7.0, 100.0, 150.0);
        assert_eq!(m.frames(), 701);
        assert_eq!(m.names.len(), 11);
        assert!(m.time.windows(2).all(|w| w[1] > w[0]));
        assert!((m.time[700] - 7.0).abs() < 1e-12);
        assert!(m.values.iter().all(|c| c.len() == 701));
    }

    #[test]
    fn humerus_reaches_150_deg_in_the_frontal_plane() {
        let sk = skeleton();
        let m = abduction(7.0, 100.0, 150.0);
        let mut peak: f64 = 0.0;
        for i in 0..m.frames() {
            let q: Vec<f64> = m.values.iter().map(|c| c[i]).collect();
            let [_, gh, el] = centres(&sk, &q);
            let d = [el[0] - gh[0], el[1] - gh[1], el[2] - gh[2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let elev = (-d[1] / len).acos().to_degrees();
            peak = peak.max(elev);
            assert!(d[2].abs() < 0.2 * len, "frame {i}: z {} of {len}", d[2]);
            if i == 350 {
                assert!((elev - 150.0).abs() < 5.0, "elevation {elev}");
            }
        }
        assert!(peak > 145.0 && peak < 155.0, "peak {peak}");
    }

    #[test]
    fn gh_centre_moves_less_than_5_cm_medially() {
        let sk = skeleton();
        let m = abduction(7.0, 100.0, 150.0);
        let q = |i: usize| -> Vec<f64> { m.values.iter().map(|c| c[i]).collect() };
        let x0 = centres(&sk, &q(0))[1][0];
        let mut worst: f64 = 0.0;
        for i in 0..m.frames() {
            worst = worst.max(x0 - centres(&sk, &q(i))[1][0]);
        }
        assert!(worst < 0.05 && worst > 0.04, "medial shift {worst}");
    }

    #[test]
    fn committed_motion_is_reproduced() {
        let text = to_mot(&abduction(7.0, 100.0, 150.0));
        let path = model_dir().join("abduction.mot");
        if std::env::var("WMIDO_REGENERATE").as_deref() == Ok("1") {
            std::fs::write(&path, &text).unwrap();
        }
        let file = std::fs::read_to_string(&path).unwrap();
        assert!(
            file == text,
            "abduction.mot differs from a fresh generation"
        );
        let parsed = crate::formats::motion::parse_motion(&file, "abduction.mot").unwrap();
        assert_eq!(parsed.frames(), 701);
    }
}
