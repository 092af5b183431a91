//! The optimization criteria (paper Eq. 7), all convex quadratics with a
//! diagonal Hessian in the activations.

use super::model::Model;

/// What the muscle forces minimize. Per bundle `b` with volume `V`, PCSA
/// and active force per unit activation `F_a = F0·f_L·f_V`:
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Criterion {
    /// J1, a Praagman-type energy (Eq. 7a), summed over frames:
    /// `Σ_b c1·V·F_CE/PCSA + c2·V·a + c3·V·a²` with `F_CE = F_a·a`.
    /// Units: `c1` in 1/Pa·(1/m³)… the weights are the caller's choice and
    /// absorb the units; see the model file for their source.
    J1 {
        /// Weight of the stress term.
        c1: f64,
        /// Weight of the activation term.
        c2: f64,
        /// Weight of the activation-squared term.
        c3: f64,
    },
    /// J2, integral effort (Eq. 7b): `Σ_b V ∫ a² dt`, trapezoid rule over
    /// the frames' own time stamps (so uneven sampling is weighted right).
    J2,
    /// `Σ_b w_b a²` with the model's `weight` (OpenSim's static optimization
    /// criterion with all weights 1), summed over frames.
    SumSquares,
}

impl Criterion {
    /// Diagonal Hessian and linear term of one frame over the activations
    /// (`hess`, `lin` of length `na`), with `dt_weight` the frame's
    /// trapezoid weight in s (used by J2 only): the frame's cost is
    /// `½ Σ h a² + Σ g a`.
    pub(crate) fn frame_terms(
        &self,
        model: &Model<'_>,
        active_force: &[f64],
        dt_weight: f64,
        hess: &mut [f64],
        lin: &mut [f64],
    ) {
        for b in 0..model.dims.bundles {
            let v = model.volume[b];
            let (h, g) = match *self {
                Criterion::J1 { c1, c2, c3 } => (
                    2.0 * c3 * v,
                    c1 * v * active_force[b] / model.pcsa[b] + c2 * v,
                ),
                Criterion::J2 => (2.0 * v * dt_weight, 0.0),
                Criterion::SumSquares => (2.0 * model.weight[b], 0.0),
            };
            hess[b] = h;
            lin[b] = g;
        }
    }

    /// The criterion's value for one frame's activations.
    pub fn frame_cost(
        &self,
        model: &Model<'_>,
        active_force: &[f64],
        dt_weight: f64,
        a: &[f64],
    ) -> f64 {
        let mut cost = 0.0;
        for b in 0..model.dims.bundles {
            let v = model.volume[b];
            cost += match *self {
                Criterion::J1 { c1, c2, c3 } => {
                    c1 * v * active_force[b] * a[b] / model.pcsa[b]
                        + c2 * v * a[b]
                        + c3 * v * a[b] * a[b]
                }
                Criterion::J2 => v * dt_weight * a[b] * a[b],
                Criterion::SumSquares => model.weight[b] * a[b] * a[b],
            };
        }
        cost
    }

    /// True when the criterion's weights are finite (J1's may be any sign
    /// on the linear terms; the quadratic weight must be `>= 0`).
    pub(crate) fn is_valid(&self) -> bool {
        match *self {
            Criterion::J1 { c1, c2, c3 } => {
                c1.is_finite() && c2.is_finite() && c3.is_finite() && c3 >= 0.0
            }
            Criterion::J2 | Criterion::SumSquares => true,
        }
    }
}

/// Trapezoid weight of frame `i` with neighbours at `prev` and `next` (None
/// at the ends of a recording): half the interval on each side, s.
pub(crate) fn trapezoid_weight(prev: Option<f64>, time: f64, next: Option<f64>) -> f64 {
    let left = prev.map_or(0.0, |p| 0.5 * (time - p));
    let right = next.map_or(0.0, |n| 0.5 * (n - time));
    left + right
}
