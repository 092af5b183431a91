//! First-order activation dynamics (paper Eq. 4–6) as linear rate rows, and
//! the excitations recovered from the activations.
//!
//! With `T1 = 1/τ_act − 1/τ_deact` and `T2 = 1/τ_deact`, the rising branch
//! `ȧ = (u − a)(T1 u + T2)` and the falling branch `ȧ = (u − a) T2` make the
//! excitation monotone in `ȧ`, so `0 <= u <= 1` is exactly
//! `−a/τ_deact <= ȧ <= (1 − a)/τ_act`. With the backward difference
//! `ȧ_t = (a_t − a_{t−1})/Δt` both bounds are linear in `(a_{t−1}, a_t)`:
//!
//! ```text
//! a_t (1/Δt + 1/τ_act) − a_{t−1}/Δt <= 1/τ_act        (u <= 1)
//! −a_t (1/Δt + 1/τ_deact) + a_{t−1}/Δt <= 0            (u >= 0)
//! ```

use crate::linalg::sqrt;

/// Activation and deactivation time constants, s.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ActivationDynamics {
    /// `τ_act`, s (default 10 ms).
    pub tau_act: f64,
    /// `τ_deact`, s (default 50 ms), `>= τ_act`.
    pub tau_deact: f64,
}

impl Default for ActivationDynamics {
    fn default() -> Self {
        ActivationDynamics {
            tau_act: 0.010,
            tau_deact: 0.050,
        }
    }
}

impl ActivationDynamics {
    /// True for finite `0 < τ_act <= τ_deact`.
    pub fn is_valid(&self) -> bool {
        self.tau_act.is_finite()
            && self.tau_deact.is_finite()
            && self.tau_act > 0.0
            && self.tau_act <= self.tau_deact
    }

    /// The two rate rows for a step of `dt` s: `(e, d, f)` of
    /// `e·a_{t−1} + d·a_t <= f` for `u <= 1`, then for `u >= 0`.
    pub(crate) fn rate_rows(&self, dt: f64) -> [(f64, f64, f64); 2] {
        let inv = 1.0 / dt;
        [
            (-inv, inv + 1.0 / self.tau_act, 1.0 / self.tau_act),
            (inv, -(inv + 1.0 / self.tau_deact), 0.0),
        ]
    }

    /// Excitation (Eq. 5 solved for `u`) for activation `a` and rate `ȧ`, 1/s.
    pub fn excitation(&self, a: f64, adot: f64) -> f64 {
        let t1 = 1.0 / self.tau_act - 1.0 / self.tau_deact;
        let t2 = 1.0 / self.tau_deact;
        if adot < 0.0 || t1 == 0.0 {
            return a + adot / t2;
        }
        // T1 u² + (T2 − T1 a) u − (T2 a + ȧ) = 0, the non-negative root
        let b = t2 - t1 * a;
        let c = t2 * a + adot;
        let disc = b * b + 4.0 * t1 * c;
        // written to avoid cancellation when b > 0: u = 2c / (b + √disc)
        let root = sqrt(disc.max(0.0));
        if b >= 0.0 {
            2.0 * c / (b + root)
        } else {
            (-b + root) / (2.0 * t1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn excitation_inverts_the_dynamics() {
        let ad = ActivationDynamics::default();
        let t1 = 1.0 / ad.tau_act - 1.0 / ad.tau_deact;
        let t2 = 1.0 / ad.tau_deact;
        for a in [0.0, 0.1, 0.5, 0.99] {
            for u in [0.0, 0.2, 0.5, 1.0] {
                let adot = if u >= a {
                    (u - a) * (t1 * u + t2)
                } else {
                    (u - a) * t2
                };
                let back = ad.excitation(a, adot);
                assert!((back - u).abs() < 1e-12, "a {a} u {u} -> {back}");
            }
        }
        // the rate bounds are exactly u = 1 and u = 0
        for a in [0.0, 0.3, 1.0] {
            assert!((ad.excitation(a, (1.0 - a) / ad.tau_act) - 1.0).abs() < 1e-12);
            assert!(ad.excitation(a, -a / ad.tau_deact).abs() < 1e-12);
        }
    }

    #[test]
    fn rate_rows_are_the_excitation_bounds() {
        let ad = ActivationDynamics::default();
        let dt = 0.01;
        let [up, down] = ad.rate_rows(dt);
        let prev = 0.3;
        // the largest a_t allowed by the upper row gives u = 1
        let a_max = (up.2 - up.0 * prev) / up.1;
        assert!((ad.excitation(a_max, (a_max - prev) / dt) - 1.0).abs() < 1e-12);
        let a_min = (down.2 - down.0 * prev) / down.1;
        assert!(ad.excitation(a_min, (a_min - prev) / dt).abs() < 1e-12);
    }
}
