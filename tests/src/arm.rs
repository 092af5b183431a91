//! A small synthetic test model for the muscle problem: a planar two-link
//! arm (upper arm and forearm in the frontal plane, shoulder fixed), eight
//! straight-line muscle bundles (three one-joint shoulder muscles, a
//! rotator-cuff-like compressor, two elbow muscles, two two-joint muscles),
//! and a GH-like shoulder reaction with a glenoid frame.
//!
//! The equations are Newton–Euler for the two moving bodies, written with a
//! z-force row each so that the shoulder reaction has the three components
//! the GH rows expect (the z rows make them zero). All numbers are our own
//! choices for a test (lengths, masses and forces of an adult arm in round
//! figures), not data.

use std::f64::consts::PI;

use wmido_core::{Frame, GhModel, Glenoid, Model, MuscleDims};

/// Upper-arm and forearm lengths, m.
pub const L1: f64 = 0.30;
/// Forearm length, m.
pub const L2: f64 = 0.35;
const M1: f64 = 2.0;
const M2: f64 = 1.5;
const G: f64 = 9.81;

/// Problem sizes: λ = shoulder (3) + elbow (3), 8 bundles, 8 equations.
pub const DIMS: MuscleDims = MuscleDims {
    reactions: 6,
    bundles: 8,
    equations: 8,
    nonnegative: 0,
};

/// Bundle attachments: `(origin body, origin local, insertion body,
/// insertion local)`; body 0 is the fixed ground (global coordinates),
/// bodies 1 and 2 use `(u along the segment from its proximal joint, v
/// perpendicular)`.
const BUNDLES: [(usize, [f64; 2], usize, [f64; 2]); 8] = [
    (0, [0.03, 0.06], 1, [0.12, 0.02]),    // deltoid-like abductor
    (0, [-0.04, 0.03], 1, [0.01, 0.025]),  // supraspinatus-like compressor
    (0, [-0.06, -0.10], 1, [0.10, -0.01]), // pectoral-like adductor
    (0, [0.01, 0.02], 2, [0.04, 0.015]),   // biceps-like, two joints
    (1, [0.18, 0.01], 2, [0.035, 0.01]),   // brachialis-like
    (1, [0.12, -0.015], 2, [-0.025, 0.0]), // triceps-like
    (0, [-0.01, -0.03], 2, [-0.025, 0.0]), // triceps long head, two joints
    (0, [-0.03, -0.05], 1, [0.05, -0.02]), // teres-like
];

/// Maximal isometric forces, N.
pub const F0: [f64; 8] = [900.0, 400.0, 700.0, 500.0, 700.0, 900.0, 600.0, 400.0];

/// Owned per-bundle constants and the GH model.
pub struct ArmModel {
    /// m³: PCSA × 0.1 m.
    pub volume: Vec<f64>,
    /// m²: F0 / 0.3 MPa.
    pub pcsa: Vec<f64>,
    /// 1 for every bundle.
    pub weight: Vec<f64>,
    /// Anterior, posterior, superior, inferior shear limits (our choice,
    /// the polynomial rim fit of Hasan et al. 2025, IEEE TNSRE, rounded).
    pub gh: Option<GhModel>,
}

impl ArmModel {
    /// The model with GH rows of the given thresholds (or none).
    pub fn new(gh_threshold: Option<[f64; 4]>) -> Self {
        let pcsa: Vec<f64> = F0.iter().map(|f| f / 3.0e5).collect();
        ArmModel {
            volume: pcsa.iter().map(|a| a * 0.1).collect(),
            pcsa,
            weight: vec![1.0; 8],
            gh: gh_threshold.map(|threshold| GhModel {
                index: [0, 1, 2],
                threshold,
            }),
        }
    }

    /// Borrowed view.
    pub fn model(&self) -> Model<'_> {
        Model {
            dims: DIMS,
            volume: &self.volume,
            pcsa: &self.pcsa,
            weight: &self.weight,
            nonnegative: &[],
            gh: self.gh,
        }
    }
}

/// The default GH thresholds of the test: 0.30, 0.30, 0.55, 0.55.
pub const GH_THRESHOLD: [f64; 4] = [0.30, 0.30, 0.55, 0.55];

/// One owned frame.
#[derive(Clone, Debug)]
pub struct ArmFrame {
    /// s.
    pub time: f64,
    /// `8 × 14` row-major.
    pub eom_mat: Vec<f64>,
    /// 8.
    pub eom_rhs: Vec<f64>,
    /// N per unit activation.
    pub active_force: Vec<f64>,
    /// N.
    pub passive_force: Vec<f64>,
}

/// The scapula (ground) fixed glenoid: normal lateral (+x), then anterior
/// (+z), posterior, superior (+y), inferior.
pub const GLENOID: Glenoid = Glenoid {
    normal: [1.0, 0.0, 0.0],
    directions: [
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
    ],
};

impl ArmFrame {
    /// Borrowed view.
    pub fn frame(&self) -> Frame<'_> {
        Frame {
            time: self.time,
            eom_mat: &self.eom_mat,
            eom_rhs: &self.eom_rhs,
            active_force: &self.active_force,
            passive_force: &self.passive_force,
            glenoid: GLENOID,
        }
    }
}

/// Joint angles and derivatives: absolute upper-arm angle from +x
/// (`−90°` hanging), elbow flexion. Abduction to 70° and back over
/// `period` s, with a small elbow oscillation.
fn angles(t: f64, period: f64) -> [[f64; 3]; 2] {
    let w = 2.0 * PI / period;
    let amp = 35.0f64.to_radians();
    let phi1 = [
        -PI / 2.0 + amp * (1.0 - (w * t).cos()),
        amp * w * (w * t).sin(),
        amp * w * w * (w * t).cos(),
    ];
    let w2 = 2.0 * w;
    let a2 = 15.0f64.to_radians();
    let q2 = [
        20.0f64.to_radians() + a2 * (w2 * t).sin(),
        a2 * w2 * (w2 * t).cos(),
        -a2 * w2 * w2 * (w2 * t).sin(),
    ];
    [phi1, q2]
}

fn cross(r: [f64; 2], f: [f64; 2]) -> f64 {
    r[0] * f[1] - r[1] * f[0]
}

/// `frames` frames at spacing `dt` (s) starting at `t0`.
pub fn recording(frames: usize, dt: f64, t0: f64) -> Vec<ArmFrame> {
    (0..frames)
        .map(|i| frame_at(t0 + i as f64 * dt, 3.0))
        .collect()
}

/// The frame at time `t` of a motion of the given period (s).
pub fn frame_at(t: f64, period: f64) -> ArmFrame {
    let [p1, q2] = angles(t, period);
    let (phi1, w1, al1) = (p1[0], p1[1], p1[2]);
    let (phi2, w2, al2) = (p1[0] + q2[0], p1[1] + q2[1], p1[2] + q2[2]);
    let e1 = [phi1.cos(), phi1.sin()];
    let n1 = [-phi1.sin(), phi1.cos()];
    let e2 = [phi2.cos(), phi2.sin()];
    let n2 = [-phi2.sin(), phi2.cos()];
    let o = [0.0, 0.0];
    let el = [L1 * e1[0], L1 * e1[1]];
    let c1 = [0.5 * L1 * e1[0], 0.5 * L1 * e1[1]];
    let c2 = [el[0] + 0.5 * L2 * e2[0], el[1] + 0.5 * L2 * e2[1]];
    let acc = |r: f64, al: f64, w: f64, e: [f64; 2], n: [f64; 2]| {
        [
            r * (al * n[0] - w * w * e[0]),
            r * (al * n[1] - w * w * e[1]),
        ]
    };
    let a_c1 = acc(0.5 * L1, al1, w1, e1, n1);
    let a_el = acc(L1, al1, w1, e1, n1);
    let a_rel = acc(0.5 * L2, al2, w2, e2, n2);
    let a_c2 = [a_el[0] + a_rel[0], a_el[1] + a_rel[1]];
    let (i1, i2) = (M1 * L1 * L1 / 12.0, M2 * L2 * L2 / 12.0);
    let point = |body: usize, loc: [f64; 2]| -> [f64; 2] {
        match body {
            0 => loc,
            1 => [
                o[0] + loc[0] * e1[0] + loc[1] * n1[0],
                o[1] + loc[0] * e1[1] + loc[1] * n1[1],
            ],
            _ => [
                el[0] + loc[0] * e2[0] + loc[1] * n2[0],
                el[1] + loc[0] * e2[1] + loc[1] * n2[1],
            ],
        }
    };
    let n = DIMS.n();
    let mut a = vec![0.0; 8 * n];
    let mut set = |row: usize, col: usize, v: f64| a[row * n + col] += v;
    // shoulder λ_s (cols 0..3) on body 1 at O; elbow λ_e (3..6) on body 2 at
    // E, minus on body 1
    set(0, 0, 1.0);
    set(1, 1, 1.0);
    set(2, 2, 1.0);
    set(3, 0, -(o[1] - c1[1]));
    set(3, 1, o[0] - c1[0]);
    set(0, 3, -1.0);
    set(1, 4, -1.0);
    set(2, 5, -1.0);
    set(3, 3, el[1] - c1[1]);
    set(3, 4, -(el[0] - c1[0]));
    set(4, 3, 1.0);
    set(5, 4, 1.0);
    set(6, 5, 1.0);
    set(7, 3, -(el[1] - c2[1]));
    set(7, 4, el[0] - c2[0]);
    let mut active = vec![0.0; 8];
    for (b, &(ob, ol, ib, il)) in BUNDLES.iter().enumerate() {
        let (po, pi) = (point(ob, ol), point(ib, il));
        let dv = [po[0] - pi[0], po[1] - pi[1]];
        let len = (dv[0] * dv[0] + dv[1] * dv[1]).sqrt();
        let u = [dv[0] / len, dv[1] / len];
        // a smooth stand-in for f_L·f_V
        let fa = F0[b] * (0.9 + 0.1 * (1.3 * t + b as f64).sin());
        active[b] = fa;
        let col = 6 + b;
        let body_rows = |body: usize| {
            if body == 1 {
                (0, 1, 3, c1)
            } else {
                (4, 5, 7, c2)
            }
        };
        // on the insertion body: +F u at pi; on the origin body: −F u at po
        for (body, p, sign) in [(ib, pi, 1.0), (ob, po, -1.0)] {
            if body == 0 {
                continue;
            }
            let (rx, ry, rm, c) = body_rows(body);
            let f = [sign * fa * u[0], sign * fa * u[1]];
            set(rx, col, f[0]);
            set(ry, col, f[1]);
            set(rm, col, cross([p[0] - c[0], p[1] - c[1]], f));
        }
    }
    // Σ F = m a − m g, Σ M = I α
    let rhs = vec![
        M1 * a_c1[0],
        M1 * (a_c1[1] + G),
        0.0,
        i1 * al1,
        M2 * a_c2[0],
        M2 * (a_c2[1] + G),
        0.0,
        i2 * al2,
    ];
    ArmFrame {
        time: t,
        eom_mat: a,
        eom_rhs: rhs,
        active_force: active,
        passive_force: vec![0.0; 8],
    }
}
