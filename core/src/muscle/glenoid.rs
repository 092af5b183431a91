//! Glenohumeral stability (paper Eq. 3d): linear rows on the GH reaction,
//! and the reaction expressed in the glenoid frame for output.

use super::model::{GhModel, Glenoid};

/// Number of GH rows: four directional limits and compression.
pub(crate) const GH_ROWS: usize = 5;

/// Writes the five GH rows of one frame over `x = [λ; a]` (`row`: `5 × n`
/// row-major, zeroed by the caller) and their right-hand sides:
/// `(τ_d − th_d n)ᵀ f <= 0` (absent, `+∞`, when `th_d` is infinite) and
/// `−nᵀ f <= 0`.
pub(crate) fn gh_rows(gh: &GhModel, g: &Glenoid, n: usize, rows: &mut [f64], rhs: &mut [f64]) {
    for d in 0..4 {
        let th = gh.threshold[d];
        if th.is_finite() {
            for c in 0..3 {
                rows[d * n + gh.index[c]] = g.directions[d][c] - th * g.normal[c];
            }
            rhs[d] = 0.0;
        } else {
            rhs[d] = f64::INFINITY;
        }
    }
    for c in 0..3 {
        rows[4 * n + gh.index[c]] = -g.normal[c];
    }
    rhs[4] = 0.0;
}

/// The GH reaction in the glenoid frame.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GhForce {
    /// `|f|`, N.
    pub magnitude: f64,
    /// Compressive component `nᵀ f`, N.
    pub normal: f64,
    /// Components towards the anterior, posterior, superior, inferior rim, N.
    pub shear: [f64; 4],
    /// `shear_d / normal`, to compare with the thresholds (NaN without
    /// compression).
    pub ratios: [f64; 4],
}

impl GhForce {
    /// From the GH force components `f` (N) and the frame's glenoid axes.
    pub fn new(f: [f64; 3], g: &Glenoid) -> GhForce {
        let dot = |u: &[f64; 3]| u[0] * f[0] + u[1] * f[1] + u[2] * f[2];
        let normal = dot(&g.normal);
        let mut shear = [0.0; 4];
        let mut ratios = [f64::NAN; 4];
        for d in 0..4 {
            shear[d] = dot(&g.directions[d]);
            if normal > 0.0 {
                ratios[d] = shear[d] / normal;
            }
        }
        GhForce {
            magnitude: crate::linalg::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]),
            normal,
            shear,
            ratios,
        }
    }
}
