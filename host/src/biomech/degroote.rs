//! De Groote et al. 2016 muscle curves and rigid-tendon force as OpenSim
//! 4.6's `DeGrooteFregly2016Muscle` computes them (De Groote, Kinney,
//! Rao, Fregly 2016, *Ann Biomed Eng* 44:2922–2936), with OpenSim's
//! constants (`DeGrooteFregly2016Muscle.h`: `b11` and `d1`, `d4` re-solved
//! so that `f_L(1) = 1`, `f_V(−1) = 0`, `f_V(0) = 1`), not the rounded
//! paper values of [`crate::biomech::hill::Curves::DeGroote2016`].
//!
//! Pennation: constant fibre width `w = l_opt sin α_opt`, no maximum
//! angle and no clamping: `l_M = √((l_MT − l_ts)² + w²)`, `cos α =
//! (l_MT − l_ts)/l_M` (negative when the path is shorter than the tendon).
//! Written from those formulas (OpenSim's sources and
//! `../shared/research/opensim-muscles.md` §4), not from OpenSim's code.

use crate::biomech::hill::HillFactors;
use crate::formats::model::DeGrooteShape;

/// Active force–length Gaussians `[b1, b2, b3, b4]` (dimensionless),
/// OpenSim 4.6's constants: `Σ b1 exp(−½ (x − b2)²/(b3 + b4 x)²)`.
pub const FL: [[f64; 4]; 3] = [
    [
        0.8150671134243542,
        1.055033428970575,
        0.162384573599574,
        0.063303448465465,
    ],
    [
        0.433004984392647,
        0.716775413397760,
        -0.029947116970696,
        0.200356847296188,
    ],
    [0.1, 1.0, 0.353553390593274, 0.0],
];

/// Force–velocity constants `[d1, d2, d3, d4]` (dimensionless), OpenSim
/// 4.6's: `f_V = d1 ln(d2 ṽ + d3 + √((d2 ṽ + d3)² + 1)) + d4`.
pub const FV: [f64; 4] = [-0.3211346127989808, -8.149, -0.374, 0.8825327733249912];

/// Passive force–length exponent `kPE` (dimensionless).
pub const KPE: f64 = 4.0;

/// The normalized fibre length where the passive curve is 0
/// (`m_minNormFiberLength`).
pub const MIN_NORM_FIBER_LENGTH: f64 = 0.2;

/// `f_L(l̃)` with the width scale `w ≥ 1`: the Gaussians at
/// `x = (l̃ − 1)/w + 1` (dimensionless).
pub fn active_force_length(shape: &DeGrooteShape, l_norm: f64) -> f64 {
    let x = (l_norm - 1.0) / shape.active_force_width_scale + 1.0;
    FL.iter()
        .map(|[b1, b2, b3, b4]| {
            let s = b3 + b4 * x;
            b1 * (-0.5 * (x - b2) * (x - b2) / (s * s)).exp()
        })
        .sum()
}

/// `f_V(ṽ)`, `ṽ = v_M/(v_max_factor l_opt)` lengthening positive
/// (dimensionless, no clamping).
pub fn force_velocity(v_norm: f64) -> f64 {
    let [d1, d2, d3, d4] = FV;
    let t = d2 * v_norm + d3;
    d1 * (t + (t * t + 1.0).sqrt()).ln() + d4
}

/// `f_PE(l̃) = (exp(kPE (l̃ − 1)/e0) − o)/(exp(kPE) − o)`, `o = exp(kPE
/// (0.2 − 1)/e0)`: 0 at `l̃ = 0.2`, negative below; 0 everywhere with
/// `ignore_passive_fiber_force` (dimensionless).
pub fn passive_force_length(shape: &DeGrooteShape, l_norm: f64) -> f64 {
    if shape.ignore_passive_fiber_force {
        return 0.0;
    }
    let e0 = shape.passive_fiber_strain_at_one_norm_force;
    let offset = (KPE * (MIN_NORM_FIBER_LENGTH - 1.0) / e0).exp();
    ((KPE * (l_norm - 1.0) / e0).exp() - offset) / (KPE.exp() - offset)
}

/// The force factors of a De Groote bundle of maximal isometric force
/// `f0` (N), optimal fibre length `l_opt` (m), tendon slack length `l_ts`
/// (m) and pennation at optimal length `alpha_opt` (rad), at path length
/// `l_mt` (m) and lengthening speed `v_mt` (m/s), rigid tendon:
/// - `static_optimization` true: OpenSim's
///   `calcInextensibleTendonActiveFiberForce` at activation 1, the active
///   force *along the fibre*, `F0 f_L f_V` (no `cos α`), no passive force;
/// - false: along the tendon, `active = F0 f_L f_V cos α`, `passive = F0
///   f_PE cos α` (fibre damping not included).
///
/// Not finite when `l_M = 0` (no width and `l_MT = l_ts`), as in OpenSim.
pub fn factors(
    shape: &DeGrooteShape,
    [f0, l_opt, l_ts, alpha_opt]: [f64; 4],
    l_mt: f64,
    v_mt: f64,
    static_optimization: bool,
) -> HillFactors {
    let width = l_opt * alpha_opt.sin();
    let along = l_mt - l_ts;
    let l_m = (along * along + width * width).sqrt();
    let cos_alpha = along / l_m;
    let l_norm = l_m / l_opt;
    let v_norm = v_mt * cos_alpha / (shape.max_contraction_velocity * l_opt);
    let active = f0 * active_force_length(shape, l_norm) * force_velocity(v_norm);
    if static_optimization {
        HillFactors {
            active,
            passive: 0.0,
        }
    } else {
        HillFactors {
            active: active * cos_alpha,
            passive: f0 * passive_force_length(shape, l_norm) * cos_alpha,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values of `../shared/research/opensim-muscles.md` §4.2 (OpenSim
    /// 4.6, 6 decimals).
    #[test]
    fn curves_match_opensim_table() {
        let s = DeGrooteShape::default();
        for (x, y) in [
            (0.5, 0.054112),
            (0.75, 0.778113),
            (1.0, 1.0),
            (1.5, 0.226149),
        ] {
            assert!((active_force_length(&s, x) - y).abs() < 5e-7, "{x}");
        }
        assert!((active_force_length(&s, 1.0) - 1.0).abs() < 1e-15);
        for (x, y) in [(-0.5, 0.234036), (0.25, 1.400766), (1.0, 1.794343)] {
            assert!((force_velocity(x) - y).abs() < 5e-7, "{x}");
        }
        assert!(force_velocity(-1.0).abs() < 1e-15 && (force_velocity(0.0) - 1.0).abs() < 1e-15);
        for (x, y) in [(1.0, 0.018229), (1.4, 0.263532), (1.6, 1.0)] {
            assert!((passive_force_length(&s, x) - y).abs() < 5e-7, "{x}");
        }
    }
}
