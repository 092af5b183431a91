//! Hill-type muscle curves and the rigid-tendon fibre state: what turns a
//! bundle's musculotendon length and lengthening speed into the force it
//! exerts along its path per unit activation.
//!
//! Two sets of normalized curves for a rigid-tendon model are provided:
//!
//! - [`Curves::DeGroote2016`] (the default): De Groote, Kinney, Rao &
//!   Fregly 2016, *Ann Biomed Eng* 44:2922, with the constants of SymPy's
//!   `sympy/physics/biomechanics/curve.py`.
//! - [`Curves::Thelen2003`]: Thelen 2003, *J Biomech Eng* 125:70–77, with
//!   the defaults of OpenSim's `Thelen2003Muscle.cpp`.
//!
//! Normalization (both papers): `l̃ = l_M / l_opt` (dimensionless fibre
//! length), `ṽ = v_M / v_max` with `v_max = 10 l_opt/s` by default
//! (dimensionless fibre velocity, positive = lengthening), forces in units
//! of the maximal isometric force `F0`.
//!
//! With a rigid tendon and constant-thickness pennation (the fibre's
//! thickness `l_M sin α` constant, as OpenSim's) the fibre state follows from the musculotendon length
//! `l_MT` and speed `v_MT` alone:
//!
//! ```text
//! l_M cos α = l_MT − l_ts,   l_M sin α = l_opt sin α_opt
//! l_M = sqrt((l_MT − l_ts)² + (l_opt sin α_opt)²),   v_M = (l_MT − l_ts) v_MT / l_M
//! F_MT = (a F0 f_L f_V + F0 f_PE) cos α
//! ```
//!
//! so `F_MT = a · active + passive` with the two [`HillFactors`]. With De
//! Groote's curves `active` does not depend on `a` and the force is linear
//! in activation, which is what the window QPs need. Thelen's force–velocity
//! relation scales its maximal shortening speed with activation, which makes
//! the fibre force nonlinear in `a` (see [`thelen_force_velocity`]).

use std::fmt;

/// The default maximal fibre shortening speed in optimal fibre lengths per
/// second (1/s): `v_max = 10 l_opt/s` (both De Groote 2016
/// and Thelen 2003).
pub const DEFAULT_V_MAX_FACTOR: f64 = 10.0;

/// De Groote 2016 active force–length constants `[b1j, b2j, b3j, b4j]` for
/// `j = 1, 2, 3` (dimensionless), SymPy `curve.py` defaults as listed in
/// De Groote et al. 2016: `f_L(l̃) = Σ_j b1j exp(−½ ((l̃ − b2j)/(b3j + b4j l̃))²)`.
pub const DE_GROOTE_FL: [[f64; 4]; 3] = [
    [0.814, 1.06, 0.162, 0.0633],
    [0.433, 0.717, -0.0299, 0.200],
    [0.100, 1.000, 0.354, 0.000],
];

/// De Groote 2016 force–velocity constants `[d1, d2, d3, d4]`
/// (dimensionless), De Groote et al. 2016:
/// `f_V(ṽ) = d1 ln((d2 ṽ + d3) + sqrt((d2 ṽ + d3)² + 1)) + d4`.
pub const DE_GROOTE_FV: [f64; 4] = [
    -0.318323436899127,
    -8.149_156_043_475_25, // −8.149156043475250 in the source
    -0.374121508647863,
    0.885644059915004,
];

/// De Groote 2016 passive force–length shape factor `kPE` (dimensionless),
/// De Groote et al. 2016.
pub const DE_GROOTE_KPE: f64 = 4.0;

/// De Groote 2016 passive fibre strain `e0` at which `f_PE = 1`
/// (dimensionless, fraction of `l_opt`), De Groote et al. 2016.
pub const DE_GROOTE_E0: f64 = 0.6;

/// Thelen 2003 active force–length shape factor `γ` (OpenSim
/// `KshapeActive`, dimensionless, used as a variance:
/// `f_L = exp(−(l̃ − 1)²/γ)`), Thelen 2003.
pub const THELEN_GAMMA: f64 = 0.45;

/// Thelen 2003 passive force–length shape factor `kPE` (OpenSim
/// `KshapePassive`, dimensionless), Thelen 2003.
pub const THELEN_KPE: f64 = 5.0;

/// Thelen 2003 passive fibre strain `ε0M` at which `f_PE = 1` (OpenSim
/// `FmaxMuscleStrain`, dimensionless; 0.5 for older adults), Thelen 2003.
pub const THELEN_E0: f64 = 0.6;

/// Thelen 2003 force–velocity shape factor `Af` (dimensionless),
/// Thelen 2003.
pub const THELEN_AF: f64 = 0.25;

/// Thelen 2003 maximal normalized fibre force while lengthening, `Flen`
/// (dimensionless, in units of `a f_L`; OpenSim default, older OpenSim used
/// 1.8), Thelen 2003.
pub const THELEN_FLEN: f64 = 1.4;

/// Which set of normalized Hill curves to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Curves {
    /// De Groote et al. 2016 (Ann Biomed Eng 44:2922), De Groote et al. 2016:
    /// smooth curves, and a force–velocity factor independent of activation
    /// (fibre force linear in activation). The default.
    #[default]
    DeGroote2016,
    /// Thelen 2003 (J Biomech Eng 125:70–77) as in OpenSim's
    /// `Thelen2003Muscle.cpp`, Thelen 2003. Its force–velocity factor
    /// depends on activation; [`Curves::force_velocity`] evaluates it at
    /// full activation, [`thelen_force_velocity`] at any activation.
    Thelen2003,
}

impl Curves {
    /// The active force–length factor `f_L(l̃)` (dimensionless, 1 at the
    /// optimum) at the normalized fibre length `l_norm = l_M / l_opt`
    /// (dimensionless).
    ///
    /// - De Groote: the sum of three Gaussians of De Groote et al. 2016 With these
    ///   three-digit constants the maximum is 0.9965 at `l̃ ≈ 1.020` and
    ///   `f_L(1) = 0.9941`.
    /// - Thelen: `exp(−(l̃ − 1)²/γ)`, `γ = 0.45` (exactly 1 at `l̃ = 1`).
    ///
    /// A NaN input gives NaN.
    pub fn active_force_length(&self, l_norm: f64) -> f64 {
        match self {
            Curves::DeGroote2016 => DE_GROOTE_FL
                .iter()
                .map(|&[b1, b2, b3, b4]| {
                    let z = (l_norm - b2) / (b3 + b4 * l_norm);
                    b1 * (-0.5 * z * z).exp()
                })
                .sum(),
            Curves::Thelen2003 => thelen_force_length(l_norm, THELEN_GAMMA),
        }
    }

    /// The passive force–length factor `f_PE(l̃)` (dimensionless, in units
    /// of `F0`) at the normalized fibre length `l_norm = l_M / l_opt`
    /// (dimensionless): `(exp(kPE (l̃ − 1)/e0) − 1) / (exp(kPE) − 1)`, which
    /// is 1 at `l̃ = 1 + e0` (De Groote et al. 2016; Thelen 2003).
    ///
    /// - De Groote (`kPE = 4`, `e0 = 0.6`): the formula is slightly negative
    ///   below `l̃ = 1` (down to `−1/(e⁴ − 1) ≈ −0.019`); it is clamped at 0
    ///   here, so a slack fibre never pushes.
    /// - Thelen (`kPE = 5`, `ε0M = 0.6`): 0 for `l̃ ≤ 1` by definition.
    ///
    /// Grows exponentially (and overflows to `+∞` for absurd `l̃`); a NaN
    /// input gives NaN.
    pub fn passive_force_length(&self, l_norm: f64) -> f64 {
        let (kpe, e0) = match self {
            Curves::DeGroote2016 => (DE_GROOTE_KPE, DE_GROOTE_E0),
            Curves::Thelen2003 => (THELEN_KPE, THELEN_E0),
        };
        if l_norm <= 1.0 {
            // De Groote's formula is negative here (clamped); Thelen's is
            // defined as zero. Both give exactly 0 at l̃ = 1.
            return 0.0;
        }
        (kpe * (l_norm - 1.0) / e0).exp_m1() / kpe.exp_m1()
    }

    /// The force–velocity factor `f_V(ṽ)` (dimensionless, in units of
    /// `a F0 f_L`) at the normalized fibre velocity `v_norm = v_M / v_max`
    /// (dimensionless, positive = lengthening, `v_max = 10 l_opt/s` by
    /// default).
    ///
    /// - De Groote (De Groote et al. 2016):
    ///   `d1 asinh(d2 ṽ + d3) + d4` (the `ln(x + sqrt(x² + 1))` of the
    ///   source, evaluated without cancellation), `f_V(0) ≈ 1.002`,
    ///   `f_V(−1) ≈ 0.011`, 1.79 at `ṽ = 1` (growing logarithmically beyond),
    ///   and crossing 0 at `ṽ ≈ −1.03`.
    /// - Thelen: the forward form of Thelen 2003 **evaluated at full
    ///   activation `a = 1`** (so `k = v_max`). This is the one to use where
    ///   the fibre force has to be linear in activation; the activation-
    ///   dependent factor is [`thelen_force_velocity`]. 1 at `ṽ = 0`, 0 at
    ///   `ṽ = −1`, → `Flen = 1.4` for fast lengthening.
    ///
    /// Both are clamped at 0 where the formula would go negative (shortening
    /// faster than the zero crossing): a fibre cannot push. A NaN input
    /// gives NaN.
    pub fn force_velocity(&self, v_norm: f64) -> f64 {
        match self {
            Curves::DeGroote2016 => {
                let [d1, d2, d3, d4] = DE_GROOTE_FV;
                clamp_nonnegative(d1 * (d2 * v_norm + d3).asinh() + d4)
            }
            Curves::Thelen2003 => thelen_force_velocity_normalized(v_norm, 1.0),
        }
    }

    /// The inverse of [`Curves::force_velocity`]: the normalized fibre
    /// velocity `ṽ = v_M / v_max` (dimensionless, positive = lengthening)
    /// at which the force–velocity factor equals `f_v` (dimensionless).
    ///
    /// - De Groote (De Groote et al. 2016, DERIVED):
    ///   `ṽ = (sinh((f_V − d4)/d1) − d3) / d2`, defined for every real `f_v`
    ///   (values of `f_v ≤ 0` give the velocities of the unclamped formula,
    ///   beyond the zero crossing at `ṽ ≈ −1.03`).
    /// - Thelen at `a = 1` (Thelen's own inverse form, Thelen 2003, with
    ///   `a f_L = 1`): `ṽ = (f_V − 1)/b`, `b = 1 + f_V/Af` for `f_V ≤ 1` and
    ///   `b = (2 + 2/Af)(Flen − f_V)/(Flen − 1)` above. Returns `+∞` for
    ///   `f_v ≥ Flen` and `−∞` for `f_v ≤ −Af` (the unclamped curve's
    ///   asymptotes).
    ///
    /// A NaN input gives NaN.
    pub fn force_velocity_inverse(&self, f_v: f64) -> f64 {
        match self {
            Curves::DeGroote2016 => {
                let [d1, d2, d3, d4] = DE_GROOTE_FV;
                (((f_v - d4) / d1).sinh() - d3) / d2
            }
            Curves::Thelen2003 => {
                if f_v.is_nan() {
                    f64::NAN
                } else if f_v >= THELEN_FLEN {
                    f64::INFINITY
                } else if f_v <= -THELEN_AF {
                    f64::NEG_INFINITY
                } else if f_v <= 1.0 {
                    (f_v - 1.0) / (1.0 + f_v / THELEN_AF)
                } else {
                    (f_v - 1.0) / (thelen_c(THELEN_AF, THELEN_FLEN) * (THELEN_FLEN - f_v))
                }
            }
        }
    }
}

/// `c = (2 + 2/Af)/(Flen − 1)` of the Thelen forward form (dimensionless),
/// Thelen 2003.
/// Thelen's lengthening-branch constant `(2 + 2/Af) / (Flen − 1)`.
fn thelen_c(af: f64, flen: f64) -> f64 {
    (2.0 + 2.0 / af) / (flen - 1.0)
}

/// `x` if it is not negative (NaN stays NaN, unlike `f64::max`), else 0.
fn clamp_nonnegative(x: f64) -> f64 {
    if x < 0.0 {
        0.0
    } else {
        x
    }
}

/// Thelen 2003's activation-dependent force–velocity factor
/// `f_V = F̄ / (a f_L)` (dimensionless) at the normalized fibre velocity
/// `v_norm = v_M / v_max` (dimensionless, positive = lengthening) and the
/// activation `activation` (dimensionless, in `[0, 1]`).
///
/// This is [`thelen_force_velocity`] with the velocity already normalized by
/// `v_max` (any `v_max`, e.g. `MuscleParams::v_max_factor · l_opt`). Outside
/// `activation ∈ [0, 1]` or for a NaN argument the result is NaN.
pub fn thelen_force_velocity_normalized(v_norm: f64, activation: f64) -> f64 {
    thelen_force_velocity_shaped(v_norm, activation, THELEN_AF, THELEN_FLEN)
}

/// Thelen 2003's active force–length factor `exp(−(l̃ − 1)²/γ)` with the
/// shape `gamma` (OpenSim `KshapeActive`, dimensionless, > 0) at the
/// normalized fibre length `l_norm`.
pub fn thelen_force_length(l_norm: f64, gamma: f64) -> f64 {
    let d = l_norm - 1.0;
    (-d * d / gamma).exp()
}

/// [`thelen_force_velocity_normalized`] with the shape factors `af`
/// (OpenSim `Af`, > 0) and `flen` (OpenSim `Flen`, > 1) of one muscle.
pub fn thelen_force_velocity_shaped(v_norm: f64, activation: f64, af: f64, flen: f64) -> f64 {
    if !(0.0..=1.0).contains(&activation) || v_norm.is_nan() {
        return f64::NAN;
    }
    // x = v_M / k with k = (0.25 + 0.75 a) v_max (Thelen 2003).
    let x = v_norm / (0.25 + 0.75 * activation);
    if x <= -1.0 {
        // Shortening at or beyond the (activation-scaled) maximal speed:
        // the formula's value is ≤ 0 there; a fibre cannot push.
        0.0
    } else if x <= 0.0 {
        (1.0 + x) / (1.0 - x / af)
    } else {
        // (k + c Flen v)/(k + c v) = Flen − (Flen − 1)/(1 + c v/k): the same
        // value, and finite (→ Flen) for infinite v.
        flen - (flen - 1.0) / (1.0 + thelen_c(af, flen) * x)
    }
}

/// Thelen 2003's force–velocity factor at activation `activation`
/// (dimensionless, in `[0, 1]`): the normalized active fibre force
/// `F̄ = F_CE / F0` divided by `a f_L` (dimensionless), at the fibre
/// velocity `v_m_per_s` (m/s, positive = lengthening) of a fibre with
/// optimal length `l_opt` (m), with `v_max = 10 l_opt/s`
/// ([`DEFAULT_V_MAX_FACTOR`]).
///
/// Thelen (and OpenSim's `Thelen2003Muscle.cpp`) give the relation in
/// inverse form, `v_M = k (F̄ − a f_L)/b` with `k = (0.25 + 0.75 a) v_max`
/// and two `b`'s for shortening and lengthening; this evaluates the DERIVED
/// forward form of Thelen 2003 (`c = (2 + 2/Af)/(Flen − 1)`):
///
/// ```text
/// v_M ≤ 0:  F̄ = a f_L (1 + v_M/k) / (1 − v_M/(k Af))    (0 at v_M = −k)
/// v_M > 0:  F̄ = a f_L (k + c Flen v_M) / (k + c v_M)     (→ Flen a f_L)
/// ```
///
/// so that `F_CE = a F0 f_L f_V` with the returned `f_V`. Because `k`
/// depends on `a`, `f_V` does too, and `F_CE` is **nonlinear in `a`**
/// (except at `v_M = 0`, where `f_V = 1`). For shortening faster than `k`
/// the result is clamped at 0.
///
/// Both branches are ratios of expressions homogeneous of degree one in
/// `(F̄, a f_L)`, so `F̄ / (a f_L)` does not in fact depend on `f_l`
/// (dimensionless active force–length factor): it is only checked to be
/// finite and non-negative. Any NaN argument, `l_opt ≤ 0`, `activation`
/// outside `[0, 1]` or a negative `f_l` gives NaN.
pub fn thelen_force_velocity(v_m_per_s: f64, l_opt: f64, activation: f64, f_l: f64) -> f64 {
    if !(l_opt > 0.0 && l_opt.is_finite() && f_l >= 0.0 && f_l.is_finite()) {
        return f64::NAN;
    }
    thelen_force_velocity_normalized(v_m_per_s / (DEFAULT_V_MAX_FACTOR * l_opt), activation)
}

/// One muscle bundle's Hill-model parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuscleParams {
    /// Maximal isometric fibre force `F0` (N), finite and positive.
    pub f0: f64,
    /// Optimal fibre length `l_opt` (m), finite and positive.
    pub l_opt: f64,
    /// Tendon slack length `l_ts` (m), finite and non-negative (0 allowed:
    /// no tendon). With a rigid tendon this is the tendon's length.
    pub l_tendon_slack: f64,
    /// Pennation angle at optimal fibre length `α_opt` (rad), in
    /// `[0, π/2)`.
    pub pennation_opt_rad: f64,
    /// Maximal fibre shortening speed in optimal lengths per second (1/s):
    /// `v_max = v_max_factor · l_opt` (m/s). Finite and positive; default
    /// [`DEFAULT_V_MAX_FACTOR`] = 10.
    pub v_max_factor: f64,
}

impl MuscleParams {
    /// Parameters with the default `v_max = 10 l_opt/s`: maximal isometric
    /// force `f0` (N), optimal fibre length `l_opt` (m), tendon slack length
    /// `l_tendon_slack` (m) and pennation at optimal length
    /// `pennation_opt_rad` (rad). Not validated here; see
    /// [`MuscleParams::validate`].
    pub fn new(f0: f64, l_opt: f64, l_tendon_slack: f64, pennation_opt_rad: f64) -> Self {
        MuscleParams {
            f0,
            l_opt,
            l_tendon_slack,
            pennation_opt_rad,
            v_max_factor: DEFAULT_V_MAX_FACTOR,
        }
    }

    /// The maximal fibre shortening speed `v_max = v_max_factor · l_opt`
    /// (m/s).
    pub fn v_max(&self) -> f64 {
        self.v_max_factor * self.l_opt
    }

    /// Checks every parameter against the ranges documented on its field.
    pub fn validate(&self) -> Result<(), HillError> {
        let positive = |name, value: f64| {
            if value > 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(HillError::InvalidParameter {
                    name,
                    value,
                    requirement: "finite and positive",
                })
            }
        };
        positive("f0", self.f0)?;
        positive("l_opt", self.l_opt)?;
        positive("v_max_factor", self.v_max_factor)?;
        if !(self.l_tendon_slack >= 0.0 && self.l_tendon_slack.is_finite()) {
            return Err(HillError::InvalidParameter {
                name: "l_tendon_slack",
                value: self.l_tendon_slack,
                requirement: "finite and non-negative",
            });
        }
        if !(self.pennation_opt_rad >= 0.0 && self.pennation_opt_rad < std::f64::consts::FRAC_PI_2)
        {
            return Err(HillError::InvalidParameter {
                name: "pennation_opt_rad",
                value: self.pennation_opt_rad,
                requirement: "in [0, π/2) rad",
            });
        }
        Ok(())
    }
}

/// The fibre's state under a rigid tendon with constant-thickness
/// pennation (the fibre's thickness `l_M sin α` constant).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FibreState {
    /// Fibre length `l_M` (m).
    pub l_m: f64,
    /// Pennation angle `α` (rad), in `[0, π/2)`.
    pub alpha: f64,
    /// `cos α` (dimensionless), computed as `(l_MT − l_ts)/l_M` (exact,
    /// rather than `alpha.cos()`).
    pub cos_alpha: f64,
    /// Fibre velocity `v_M` (m/s), positive = lengthening.
    pub v_m: f64,
    /// Normalized fibre length `l̃ = l_M / l_opt` (dimensionless).
    pub l_norm: f64,
    /// Normalized fibre velocity `ṽ = v_M / v_max` (dimensionless), with
    /// `v_max = v_max_factor · l_opt`.
    pub v_norm: f64,
}

/// The fibre state of a bundle with rigid tendon and constant-thickness
/// pennation, at musculotendon length `l_mt` (m) and lengthening speed
/// `v_mt` (m/s, positive = lengthening):
///
/// ```text
/// l_M cos α = l_MT − l_ts,   l_M sin α = l_opt sin α_opt   (constant thickness)
/// l_M = hypot(l_MT − l_ts, l_opt sin α_opt),  α = atan2(l_opt sin α_opt, l_MT − l_ts)
/// v_M = dl_M/dt = (l_MT − l_ts) v_MT / l_M = cos α · v_MT
/// ```
///
/// (the fibre's thickness `l_M sin α` constant).
///
/// # Errors
///
/// [`HillError::InvalidParameter`] if a parameter is out of range (see
/// [`MuscleParams::validate`]), [`HillError::InvalidInput`] if `l_mt` or
/// `v_mt` is not finite, [`HillError::ShorterThanTendon`] if
/// `l_mt ≤ l_tendon_slack` (the fibre's projection on the path would be
/// zero or negative: no fibre length, or a pennation of 90° or more, is
/// possible), [`HillError::NonFiniteResult`] on overflow.
pub fn rigid_tendon_state(p: &MuscleParams, l_mt: f64, v_mt: f64) -> Result<FibreState, HillError> {
    p.validate()?;
    if !l_mt.is_finite() {
        return Err(HillError::InvalidInput {
            name: "l_mt",
            value: l_mt,
            requirement: "finite",
        });
    }
    if !v_mt.is_finite() {
        return Err(HillError::InvalidInput {
            name: "v_mt",
            value: v_mt,
            requirement: "finite",
        });
    }
    let along = l_mt - p.l_tendon_slack;
    if !(along > 0.0) {
        return Err(HillError::ShorterThanTendon {
            l_mt,
            l_tendon_slack: p.l_tendon_slack,
        });
    }
    let height = p.l_opt * p.pennation_opt_rad.sin();
    let l_m = along.hypot(height);
    let alpha = height.atan2(along);
    let cos_alpha = along / l_m;
    let v_m = cos_alpha * v_mt;
    let state = FibreState {
        l_m,
        alpha,
        cos_alpha,
        v_m,
        l_norm: l_m / p.l_opt,
        v_norm: v_m / p.v_max(),
    };
    let finite = [
        state.l_m,
        state.alpha,
        state.cos_alpha,
        state.v_m,
        state.l_norm,
        state.v_norm,
    ]
    .iter()
    .all(|x| x.is_finite());
    if finite && state.l_m > 0.0 {
        Ok(state)
    } else {
        Err(HillError::NonFiniteResult)
    }
}

/// A bundle's force along its path, split into the part proportional to
/// activation and the passive part: `F_MT = a · active + passive` (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HillFactors {
    /// `F0 f_L f_V cos α`: the musculotendon force along the path per unit
    /// activation (N per unit activation), non-negative.
    pub active: f64,
    /// `F0 f_PE cos α`: the passive musculotendon force along the path (N),
    /// non-negative.
    pub passive: f64,
}

/// The active and passive force factors of a bundle in the fibre state
/// `state` (from [`rigid_tendon_state`] with the same `p`), with the curves
/// `curves` (`F_MT = (a F0 f_L f_V + F0 f_PE) cos α`).
///
/// With [`Curves::DeGroote2016`] `activation_for_thelen` is ignored and
/// `active` is independent of activation (`F_MT` linear in `a`). With
/// [`Curves::Thelen2003`] `f_V` is [`thelen_force_velocity_normalized`] at
/// `activation_for_thelen` (dimensionless, in `[0, 1]`), so `active` is the
/// force per unit activation *at that activation*; pass 1 to get the
/// linear, full-activation variant of [`Curves::force_velocity`].
///
/// # Errors
///
/// [`HillError::InvalidParameter`] for out-of-range parameters,
/// [`HillError::InvalidInput`] for a non-finite or out-of-range field of
/// `state` (`l_m`, `l_norm` ≤ 0, `cos_alpha` outside `(0, 1]`) or, with
/// Thelen's curves, an activation outside `[0, 1]`;
/// [`HillError::NonFiniteResult`] if a factor overflows (passive force of an
/// absurdly stretched fibre).
pub fn factors(
    curves: Curves,
    p: &MuscleParams,
    state: &FibreState,
    activation_for_thelen: f64,
) -> Result<HillFactors, HillError> {
    p.validate()?;
    let check = |name, value: f64, ok: bool, requirement| {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(HillError::InvalidInput {
                name,
                value,
                requirement,
            })
        }
    };
    check(
        "state.l_norm",
        state.l_norm,
        state.l_norm > 0.0,
        "finite and positive",
    )?;
    check("state.v_norm", state.v_norm, true, "finite")?;
    check(
        "state.cos_alpha",
        state.cos_alpha,
        state.cos_alpha > 0.0 && state.cos_alpha <= 1.0,
        "in (0, 1]",
    )?;
    let f_l = curves.active_force_length(state.l_norm);
    let f_v = match curves {
        Curves::DeGroote2016 => curves.force_velocity(state.v_norm),
        Curves::Thelen2003 => {
            check(
                "activation_for_thelen",
                activation_for_thelen,
                (0.0..=1.0).contains(&activation_for_thelen),
                "in [0, 1]",
            )?;
            thelen_force_velocity_normalized(state.v_norm, activation_for_thelen)
        }
    };
    let f_pe = curves.passive_force_length(state.l_norm);
    let out = HillFactors {
        active: p.f0 * f_l * f_v * state.cos_alpha,
        passive: p.f0 * f_pe * state.cos_alpha,
    };
    if out.active.is_finite() && out.passive.is_finite() {
        Ok(out)
    } else {
        Err(HillError::NonFiniteResult)
    }
}

/// Why a fibre state or force factors could not be computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HillError {
    /// A [`MuscleParams`] field is out of range.
    InvalidParameter {
        /// The field's name.
        name: &'static str,
        /// Its value (unit of the field).
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// An input (musculotendon length or speed, fibre state, activation) is
    /// non-finite or out of range.
    InvalidInput {
        /// The input's name.
        name: &'static str,
        /// Its value (unit of the input).
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The musculotendon length is not longer than the (rigid) tendon, so
    /// the fibre would have zero or negative length along the path.
    ShorterThanTendon {
        /// Musculotendon length `l_MT` (m).
        l_mt: f64,
        /// Tendon slack length `l_ts` (m).
        l_tendon_slack: f64,
    },
    /// The computation overflowed (inputs of absurd magnitude).
    NonFiniteResult,
}

impl fmt::Display for HillError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            HillError::InvalidParameter {
                name,
                value,
                requirement,
            } => write!(f, "muscle parameter {name} = {value} must be {requirement}"),
            HillError::InvalidInput {
                name,
                value,
                requirement,
            } => write!(f, "{name} = {value} must be {requirement}"),
            HillError::ShorterThanTendon {
                l_mt,
                l_tendon_slack,
            } => write!(
                f,
                "musculotendon length {l_mt} m is not longer than the rigid tendon's \
                 slack length {l_tendon_slack} m, so no fibre length fits"
            ),
            HillError::NonFiniteResult => {
                write!(f, "the muscle force computation overflowed")
            }
        }
    }
}

impl std::error::Error for HillError {}

#[cfg(test)]
mod tests {
    use super::*;

    const DG: Curves = Curves::DeGroote2016;
    const TH: Curves = Curves::Thelen2003;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// The maximum of De Groote's f_L on a fine grid over [0.5, 1.5].
    fn de_groote_fl_max() -> (f64, f64) {
        let n = 100_000;
        let mut best = (f64::NEG_INFINITY, f64::NAN);
        for i in 0..=n {
            let l = 0.5 + i as f64 / n as f64;
            let f = DG.active_force_length(l);
            if f > best.0 {
                best = (f, l);
            }
        }
        best
    }

    #[test]
    fn hill_default_is_de_groote() {
        assert_eq!(Curves::default(), Curves::DeGroote2016);
    }

    #[test]
    fn hill_de_groote_force_length_peak() {
        let (f_max, l_at) = de_groote_fl_max();
        eprintln!("De Groote f_L max = {f_max:.6} at l~ = {l_at:.5}");
        assert!(close(f_max, 1.0, 0.01), "f_L max {f_max}");
        assert!(close(l_at, 1.0, 0.05), "f_L max at {l_at}");
        // The same scan in Python (independent code): 0.996482 at 1.01959
        // with SymPy's three-digit constants (f_L(1) = 0.994140).
        assert!(close(f_max, 0.996482, 1e-6), "f_L max {f_max}");
        assert!(close(l_at, 1.01959, 2e-5), "f_L max at {l_at}");
        assert!(close(DG.active_force_length(1.0), 0.994140, 1e-6));
        // The curve falls away on both sides.
        assert!(DG.active_force_length(0.5) < 0.5 * f_max);
        assert!(DG.active_force_length(1.5) < 0.5 * f_max);
    }

    #[test]
    fn hill_de_groote_force_velocity() {
        let f0 = DG.force_velocity(0.0);
        let fm1 = DG.force_velocity(-1.0);
        eprintln!("De Groote f_V(0) = {f0:.6}, f_V(-1) = {fm1:.6}");
        assert!(close(f0, 1.002, 5e-4), "f_V(0) = {f0}");
        // Python, with the ln(x + sqrt(x² + 1)) form of the source:
        // f_V(0) = 1.0021192, f_V(−1) = 0.0108355, f_V(1) = 1.7894827.
        assert!(close(f0, 1.0021192, 1e-7), "f_V(0) = {f0}");
        assert!(close(fm1, 0.0108355, 1e-7), "f_V(-1) = {fm1}");
        assert!(fm1.abs() < 0.02);
        // Monotone increasing over [−1, 1].
        let n = 2000;
        let mut prev = DG.force_velocity(-1.0);
        for i in 1..=n {
            let v = -1.0 + 2.0 * i as f64 / n as f64;
            let f = DG.force_velocity(v);
            assert!(f > prev, "f_V not increasing at {v}: {f} <= {prev}");
            prev = f;
        }
        // Fast lengthening: about 1.79 at ṽ = 1, still growing.
        assert!(close(DG.force_velocity(1.0), 1.7894827, 1e-7));
        // Clamped, not negative, beyond the zero crossing.
        assert_eq!(DG.force_velocity(-1.5), 0.0);
        // Inverse recovers ṽ.
        for i in 0..=200 {
            let v = -1.0 + 2.0 * i as f64 / 200.0;
            let back = DG.force_velocity_inverse(DG.force_velocity(v));
            assert!(close(back, v, 1e-12), "inverse at {v}: {back}");
        }
        // The zero crossing, from the inverse.
        let v0 = DG.force_velocity_inverse(0.0);
        assert!(v0 < -1.0 && v0 > -1.05, "zero crossing {v0}");
    }

    #[test]
    fn hill_de_groote_passive() {
        assert_eq!(DG.passive_force_length(1.0), 0.0);
        assert_eq!(DG.passive_force_length(0.7), 0.0); // clamped (formula ≈ −0.016)
        assert!(close(DG.passive_force_length(1.6), 1.0, 1e-12));
        // (e^{4·0.1/0.6} − 1)/(e^4 − 1) by hand.
        let by_hand = ((4.0f64 * 0.1 / 0.6).exp() - 1.0) / (4.0f64.exp() - 1.0);
        assert!(close(DG.passive_force_length(1.1), by_hand, 1e-15));
        assert!(close(by_hand, 0.0177, 1e-4));
    }

    #[test]
    fn hill_thelen_static_curves() {
        assert_eq!(TH.active_force_length(1.0), 1.0);
        let e = (-1.0f64).exp();
        let s = 0.45f64.sqrt();
        assert!(close(TH.active_force_length(1.0 + s), e, 1e-15));
        assert!(close(TH.active_force_length(1.0 - s), e, 1e-15));
        assert!(close(TH.passive_force_length(1.6), 1.0, 1e-12));
        for l in [0.3, 0.8, 0.999, 1.0] {
            assert_eq!(TH.passive_force_length(l), 0.0);
        }
        assert!(TH.passive_force_length(1.001) > 0.0);
    }

    /// Thelen's inverse form (Thelen 2003): v_M from F̄.
    fn thelen_inverse(f_bar: f64, a: f64, f_l: f64, v_max: f64) -> f64 {
        let afl = a * f_l;
        let k = (0.25 + 0.75 * a) * v_max;
        let b = if f_bar <= afl {
            afl + f_bar / THELEN_AF
        } else {
            (2.0 + 2.0 / THELEN_AF) * (afl * THELEN_FLEN - f_bar) / (THELEN_FLEN - 1.0)
        };
        k * (f_bar - afl) / b
    }

    #[test]
    fn hill_thelen_force_velocity() {
        let l_opt = 0.12;
        let v_max = 10.0 * l_opt;
        for a in [0.0, 0.05, 0.3, 0.7, 1.0] {
            for f_l in [0.2, 0.8, 1.0] {
                let afl = a * f_l;
                let fbar = |v: f64| afl * thelen_force_velocity(v, l_opt, a, f_l);
                assert!(close(fbar(0.0), afl, 1e-15));
                let k = (0.25 + 0.75 * a) * v_max;
                assert!(close(fbar(-k), 0.0, 1e-15), "a {a}: {}", fbar(-k));
                assert_eq!(fbar(-1.5 * k), 0.0);
                assert!(close(fbar(1e6 * l_opt), 1.4 * afl, 1e-3));
                assert!(close(
                    thelen_force_velocity(f64::MAX, l_opt, a, f_l),
                    1.4,
                    1e-15
                ));
                if afl == 0.0 {
                    continue;
                }
                // Forward then Thelen's inverse gives back v, shortening and
                // lengthening.
                for i in 1..=79 {
                    let v = -k + (i as f64 / 40.0) * k * 1.5; // (−k, 2k)
                    let back = thelen_inverse(fbar(v), a, f_l, v_max);
                    assert!(
                        (back - v).abs() <= 1e-9 * v.abs().max(1e-3 * v_max),
                        "a {a} f_l {f_l} v {v}: {back}"
                    );
                }
            }
        }
        // f_V does not depend on f_L (homogeneity of Thelen's form).
        let v = -0.3;
        assert_eq!(
            thelen_force_velocity(v, l_opt, 0.6, 0.3),
            thelen_force_velocity(v, l_opt, 0.6, 1.0)
        );
        // At a = 1 it is Curves::force_velocity, whose inverse recovers ṽ.
        for i in 0..=100 {
            let vn = -0.99 + 2.0 * i as f64 / 100.0;
            let f = TH.force_velocity(vn);
            assert!(close(
                f,
                thelen_force_velocity(vn * v_max, l_opt, 1.0, 1.0),
                1e-15
            ));
            assert!(close(TH.force_velocity_inverse(f), vn, 1e-12));
        }
        // Nonlinear in a: at a shortening speed F̄ / a changes with a.
        let per_a = |a: f64| thelen_force_velocity(-0.2 * v_max, l_opt, a, 1.0);
        assert!(
            per_a(0.2) < per_a(1.0) - 0.1,
            "{} {}",
            per_a(0.2),
            per_a(1.0)
        );
        // Bad inputs give NaN rather than a number.
        assert!(thelen_force_velocity(0.0, 0.0, 0.5, 1.0).is_nan());
        assert!(thelen_force_velocity(0.0, l_opt, 1.1, 1.0).is_nan());
        assert!(thelen_force_velocity(f64::NAN, l_opt, 0.5, 1.0).is_nan());
    }

    fn params(alpha_deg: f64) -> MuscleParams {
        MuscleParams::new(500.0, 0.1, 0.2, alpha_deg.to_radians())
    }

    #[test]
    fn hill_rigid_tendon_geometry() {
        // No pennation: the fibre is the MTU minus the tendon.
        let p = params(0.0);
        let s = rigid_tendon_state(&p, 0.31, -0.05).unwrap();
        assert!(close(s.l_m, 0.11, 1e-15));
        assert_eq!(s.v_m, -0.05);
        assert_eq!(s.alpha, 0.0);
        assert!(close(s.l_norm, 1.1, 1e-14));
        assert!(close(s.v_norm, -0.05, 1e-15)); // v_max = 1 m/s

        // 20° at optimal length.
        let p = params(20.0);
        let a0 = p.pennation_opt_rad;
        let l_mt = p.l_tendon_slack + p.l_opt * a0.cos();
        let v_mt = 0.3;
        let s = rigid_tendon_state(&p, l_mt, v_mt).unwrap();
        assert!(close(s.l_m, p.l_opt, 1e-15));
        assert!(close(s.alpha, a0, 1e-15));
        assert!(close(s.l_m * s.alpha.sin(), p.l_opt * a0.sin(), 1e-12));
        assert!(close(s.l_m * s.alpha.cos() + p.l_tendon_slack, l_mt, 1e-12));
        assert!(close(s.cos_alpha, s.alpha.cos(), 1e-15));
        // v_M against a central difference of l_M(l_MT).
        let h = 1e-6;
        let lm = |l: f64| rigid_tendon_state(&p, l, 0.0).unwrap().l_m;
        let fd = (lm(l_mt + h) - lm(l_mt - h)) / (2.0 * h) * v_mt;
        assert!(close(s.v_m, fd, 1e-7), "{} vs {fd}", s.v_m);
        assert!(s.v_m < v_mt); // pennated fibres move less than the MTU

        // Shorter MTU: more pennation, same thickness.
        let s2 = rigid_tendon_state(&p, l_mt - 0.03, 0.0).unwrap();
        assert!(s2.alpha > a0 && s2.l_m < p.l_opt);
        assert!(close(s2.l_m * s2.alpha.sin(), p.l_opt * a0.sin(), 1e-12));
    }

    #[test]
    fn hill_factors_values() {
        let p = params(0.0);
        // At l̃ = 1, isometric: active = F0 f_L(1) f_V(0).
        let s = rigid_tendon_state(&p, 0.3, 0.0).unwrap();
        let f = factors(DG, &p, &s, f64::NAN).unwrap();
        let expect = 500.0 * DG.active_force_length(1.0) * DG.force_velocity(0.0);
        assert!(close(f.active, expect, 1e-12));
        assert!(close(f.active, 498.1, 0.5), "{}", f.active); // 500 · 0.9942 · 1.002
        assert_eq!(f.passive, 0.0);
        let f = factors(TH, &p, &s, 0.4).unwrap();
        assert!(close(f.active, 500.0, 1e-12));

        // Pennated and stretched to l̃ = 1.6: passive = F0 cos α.
        let p = params(20.0);
        let height = p.l_opt * p.pennation_opt_rad.sin();
        let along = ((1.6 * p.l_opt).powi(2) - height * height).sqrt();
        let s = rigid_tendon_state(&p, p.l_tendon_slack + along, 0.0).unwrap();
        assert!(close(s.l_norm, 1.6, 1e-12));
        for c in [DG, TH] {
            let f = factors(c, &p, &s, 1.0).unwrap();
            assert!(close(f.passive, 500.0 * along / (1.6 * p.l_opt), 1e-9));
        }

        // Thelen's factor depends on the activation given, De Groote's not.
        let s = rigid_tendon_state(&p, 0.29, -0.3).unwrap();
        let th = |a| factors(TH, &p, &s, a).unwrap().active;
        let dg = |a| factors(DG, &p, &s, a).unwrap().active;
        assert!(th(0.2) < th(1.0));
        assert_eq!(dg(0.2), dg(1.0));
    }

    #[test]
    fn hill_errors() {
        let p = params(10.0);
        let e = rigid_tendon_state(&p, 0.19, 0.0).unwrap_err();
        assert!(matches!(e, HillError::ShorterThanTendon { .. }));
        assert!(e.to_string().contains("slack length 0.2 m"), "{e}");
        assert!(rigid_tendon_state(&p, 0.2, 0.0).is_err());
        assert!(rigid_tendon_state(&p, f64::NAN, 0.0).is_err());
        assert!(rigid_tendon_state(&p, 0.3, f64::NAN).is_err());
        assert!(rigid_tendon_state(&p, f64::INFINITY, 0.0).is_err());

        let mut bad = p;
        bad.f0 = -1.0;
        let e = rigid_tendon_state(&bad, 0.3, 0.0).unwrap_err();
        assert!(e.to_string().contains("f0 = -1"), "{e}");
        for edit in [
            |q: &mut MuscleParams| q.f0 = f64::NAN,
            |q: &mut MuscleParams| q.l_opt = 0.0,
            |q: &mut MuscleParams| q.l_opt = f64::NAN,
            |q: &mut MuscleParams| q.l_tendon_slack = -0.1,
            |q: &mut MuscleParams| q.l_tendon_slack = f64::NAN,
            |q: &mut MuscleParams| q.pennation_opt_rad = -0.1,
            |q: &mut MuscleParams| q.pennation_opt_rad = std::f64::consts::FRAC_PI_2,
            |q: &mut MuscleParams| q.pennation_opt_rad = f64::NAN,
            |q: &mut MuscleParams| q.v_max_factor = 0.0,
        ] {
            let mut q = p;
            edit(&mut q);
            assert!(q.validate().is_err(), "{q:?}");
            assert!(rigid_tendon_state(&q, 0.3, 0.0).is_err(), "{q:?}");
        }

        let s = rigid_tendon_state(&p, 0.3, 0.1).unwrap();
        assert!(factors(DG, &bad, &s, 1.0).is_err());
        assert!(factors(TH, &p, &s, f64::NAN).is_err());
        assert!(factors(TH, &p, &s, 1.5).is_err());
        assert!(factors(TH, &p, &s, -0.1).is_err());
        let mut ns = s;
        ns.l_norm = f64::NAN;
        assert!(factors(DG, &p, &ns, 1.0).is_err());
        let mut ns = s;
        ns.cos_alpha = 0.0;
        assert!(factors(DG, &p, &ns, 1.0).is_err());
        // Absurd stretch: the passive force overflows, reported, not ∞.
        let huge = rigid_tendon_state(&p, 1e3, 0.0).unwrap();
        assert_eq!(
            factors(DG, &p, &huge, 1.0).unwrap_err(),
            HillError::NonFiniteResult
        );
        // Zero tendon is allowed.
        let mut no_tendon = p;
        no_tendon.l_tendon_slack = 0.0;
        assert!(rigid_tendon_state(&no_tendon, 0.1, 0.0).is_ok());
    }
}
