//! Millard 2012 muscle curves and rigid-tendon force, as OpenSim 4.6's
//! `Millard2012EquilibriumMuscle` builds them (Millard et al. 2013,
//! *J Biomech Eng* 135:021005).
//!
//! Each curve is a chain of quintic Bézier "corners" (OpenSim's
//! `SmoothSegmentedFunction` from `SmoothSegmentedFunctionFactory`): a
//! corner joins two points with prescribed slopes; its six control points
//! are the two ends and, twice each, the points a fraction `c` of the way
//! from each end to the intersection of the two tangent lines. Outside its
//! first and last knots a curve continues linearly with its end slopes.
//! Written from the geometry of that construction (OpenSim's sources and
//! `../shared/research/opensim-muscles.md` §2), not from OpenSim's code.
//!
//! The curves depend on the muscle's configuration: OpenSim forces the
//! active curve's minimum and the force–velocity end slopes, see
//! [`adjusted`]. Pennation is OpenSim's `MuscleFixedWidthPennationModel`
//! (constant parallelogram height `h = l_opt sin α_opt`, `α ≤ α_max`), see
//! [`rigid_tendon_state`].

use std::fmt;

use crate::biomech::hill::HillFactors;
use crate::formats::model::MillardShape;

/// Below this `fiber_damping` OpenSim treats the muscle as undamped
/// (`MIN_NONZERO_DAMPING_COEFFICIENT`, dimensionless).
pub const MIN_NONZERO_DAMPING: f64 = 0.001;

/// One `SmoothSegmentedFunction`: `n` quintic Bézier segments, each with
/// six `x` and six `y` control points, `x` increasing along the curve;
/// linear with the end slopes beyond the first and last knots.
#[derive(Clone, Debug, PartialEq)]
pub struct Segmented {
    /// Control-point abscissae per segment (`x[i][5] == x[i + 1][0]`).
    x: Vec<[f64; 6]>,
    /// Control-point ordinates per segment.
    y: Vec<[f64; 6]>,
    /// Slopes at the first and last knots (the extrapolation slopes).
    end_slopes: [f64; 2],
}

/// Bernstein weights of degree 5 at `u`.
fn bernstein5(u: f64) -> [f64; 6] {
    let v = 1.0 - u;
    let (u2, v2) = (u * u, v * v);
    [
        v2 * v2 * v,
        5.0 * u * v2 * v2,
        10.0 * u2 * v2 * v,
        10.0 * u2 * u * v2,
        5.0 * u2 * u2 * v,
        u2 * u2 * u,
    ]
}

/// `Σ B_i(u) p_i` and its `u`-derivative `5 Σ B_{i,4}(u) (p_{i+1} − p_i)`.
fn bezier(p: &[f64; 6], u: f64) -> [f64; 2] {
    let b = bernstein5(u);
    let value = (0..6).map(|i| b[i] * p[i]).sum();
    let v = 1.0 - u;
    let (u2, v2) = (u * u, v * v);
    let b4 = [
        v2 * v2,
        4.0 * u * v2 * v,
        6.0 * u2 * v2,
        4.0 * u2 * u * v,
        u2 * u2,
    ];
    let slope = 5.0 * (0..5).map(|i| b4[i] * (p[i + 1] - p[i])).sum::<f64>();
    [value, slope]
}

impl Segmented {
    /// The curve's value and first derivative `[y(x), dy/dx(x)]` at `x`
    /// (both in the curve's units). Inside a segment the Bézier parameter
    /// `u ∈ [0, 1]` with `x(u) = x` is found by Newton's method safeguarded
    /// by bisection (each segment's `x(u)` is monotone), to the last bit.
    pub fn eval(&self, x: f64) -> [f64; 2] {
        let n = self.x.len();
        let (x_lo, x_hi) = (self.x[0][0], self.x[n - 1][5]);
        if x < x_lo {
            let y0 = self.y[0][0];
            return [y0 + self.end_slopes[0] * (x - x_lo), self.end_slopes[0]];
        }
        if x > x_hi {
            let y1 = self.y[n - 1][5];
            return [y1 + self.end_slopes[1] * (x - x_hi), self.end_slopes[1]];
        }
        let i = (0..n).find(|&i| x < self.x[i][5]).unwrap_or(n - 1);
        let (px, py) = (&self.x[i], &self.y[i]);
        let u = solve_u(px, x);
        let [yv, dy] = bezier(py, u);
        let [_, dx] = bezier(px, u);
        [yv, dy / dx]
    }
}

/// The `u ∈ [0, 1]` with `x(u) = x` for the monotone control abscissae `p`.
fn solve_u(p: &[f64; 6], x: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut u = ((x - p[0]) / (p[5] - p[0])).clamp(0.0, 1.0);
    for _ in 0..200 {
        let [xv, dx] = bezier(p, u);
        let r = xv - x;
        if r == 0.0 {
            return u;
        }
        if r < 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        let newton = u - r / dx;
        let next = if dx > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if next == u || hi - lo <= f64::EPSILON * 0.5 {
            return next;
        }
        u = next;
    }
    u
}

/// A knot of a curve: `(x, y, dy/dx)`.
type Knot = [f64; 3];

/// OpenSim's user curviness `k ∈ [0, 1]` to the corner fraction
/// `0.1 + 0.8 k`.
fn scale_curviness(k: f64) -> f64 {
    0.1 + 0.8 * k
}

/// The quintic Bézier corner from knot `a` to knot `b` with corner
/// fraction `c`: control points `a, a + c(C − a) (twice), b + c(C − b)
/// (twice), b`, `C` the intersection of the two tangent lines (the
/// midpoint abscissa on `b`'s line when the slopes differ by ≤ √ε).
fn corner(
    a: Knot,
    b: Knot,
    c: f64,
    what: &'static str,
) -> Result<([f64; 6], [f64; 6]), MillardError> {
    let [x0, y0, d0] = a;
    let [x1, y1, d1] = b;
    let xc = if (d0 - d1).abs() > f64::EPSILON.sqrt() {
        (y1 - y0 - x1 * d1 + x0 * d0) / (d0 - d1)
    } else {
        0.5 * (x1 + x0)
    };
    let yc = (xc - x1) * d1 + y1;
    let to_a = (xc - x0).powi(2) + (yc - y0).powi(2);
    let to_b = (xc - x1).powi(2) + (yc - y1).powi(2);
    let ab = (x1 - x0).powi(2) + (y1 - y0).powi(2);
    if !(ab > to_a && ab > to_b) {
        return Err(MillardError::Corner { curve: what });
    }
    let xa = x0 + c * (xc - x0);
    let ya = y0 + c * (yc - y0);
    let xb = x1 + c * (xc - x1);
    let yb = y1 + c * (yc - y1);
    Ok(([x0, xa, xa, xb, xb, x1], [y0, ya, ya, yb, yb, y1]))
}

/// The curve through `knots` (corner `i` with fraction `c[i]`), linear
/// with `end_slopes` outside.
fn chain(
    knots: &[Knot],
    c: &[f64],
    end_slopes: [f64; 2],
    what: &'static str,
) -> Result<Segmented, MillardError> {
    let mut x = Vec::with_capacity(knots.len() - 1);
    let mut y = Vec::with_capacity(knots.len() - 1);
    for (i, w) in knots.windows(2).enumerate() {
        let (px, py) = corner(w[0], w[1], c[i], what)?;
        x.push(px);
        y.push(py);
    }
    Ok(Segmented { x, y, end_slopes })
}

/// A Millard bundle's four curves, each as
/// [`Segmented::eval`]`(x) = [value, derivative]`:
/// - `active`: active force–length `f_L(l̃)`, `l̃ = l_M/l_opt`;
/// - `velocity`: force–velocity `f_V(ṽ)`, `ṽ = v_M/(v_max_factor l_opt)`,
///   lengthening positive;
/// - `fiber`: passive fibre force–length `f_PE(l̃)`;
/// - `tendon`: tendon force–length `f_SE(l_T/l_ts)`.
///
/// All values are normalized forces (per `F0`), dimensionless.
#[derive(Clone, Debug, PartialEq)]
pub struct MillardCurves {
    /// `ActiveForceLengthCurve`.
    pub active: Segmented,
    /// `ForceVelocityCurve`.
    pub velocity: Segmented,
    /// `FiberForceLengthCurve`.
    pub fiber: Segmented,
    /// `TendonForceLengthCurve`.
    pub tendon: Segmented,
}

/// The shape with OpenSim's configuration adjustments applied
/// (`Millard2012EquilibriumMuscle::extendFinalizeFromProperties`):
/// - elastic tendon and no damping (`fiber_damping < 0.001`): the active
///   curve's minimum raised to at least 0.1, each force–velocity slope at
///   `±v_max` raised to at least half the slope near it;
/// - otherwise (rigid tendon or damped, the default): the active curve's
///   minimum set to 0 and both slopes at `±v_max` set to 0.
pub fn adjusted(shape: &MillardShape) -> MillardShape {
    let mut s = *shape;
    let v = &mut s.force_velocity;
    let a = &mut s.active_force_length;
    if !shape.ignore_tendon_compliance && shape.fiber_damping < MIN_NONZERO_DAMPING {
        a.minimum_value = a.minimum_value.max(0.1);
        if v.concentric_slope_at_vmax < 0.5 * v.concentric_slope_near_vmax {
            v.concentric_slope_at_vmax = 0.5 * v.concentric_slope_near_vmax;
        }
        if v.eccentric_slope_at_vmax < 0.5 * v.eccentric_slope_near_vmax {
            v.eccentric_slope_at_vmax = 0.5 * v.eccentric_slope_near_vmax;
        }
    } else {
        a.minimum_value = 0.0;
        v.concentric_slope_at_vmax = 0.0;
        v.eccentric_slope_at_vmax = 0.0;
    }
    s
}

impl MillardCurves {
    /// The four curves of `shape` as OpenSim builds them for a muscle of
    /// that configuration (`shape` is passed through [`adjusted`] first).
    ///
    /// # Errors
    /// [`MillardError::Parameter`] for properties OpenSim refuses (its
    /// factories' range checks), [`MillardError::Corner`] if a corner's
    /// tangent lines do not meet between its ends.
    pub fn new(shape: &MillardShape) -> Result<Self, MillardError> {
        let s = adjusted(shape);
        Ok(MillardCurves {
            active: active_curve(&s)?,
            velocity: velocity_curve(&s)?,
            fiber: fiber_curve(&s)?,
            tendon: tendon_curve(&s)?,
        })
    }
}

fn require(ok: bool, curve: &'static str, requirement: &'static str) -> Result<(), MillardError> {
    if ok {
        Ok(())
    } else {
        Err(MillardError::Parameter { curve, requirement })
    }
}

/// `createFiberActiveForceLengthCurve`: five corners through the minimum
/// at `x0`, the steep ascending limb, the shallow plateau, the peak (1, 1)
/// and the descending limb to `x3`; curviness 1 (fraction 0.9).
fn active_curve(s: &MillardShape) -> Result<Segmented, MillardError> {
    let what = "ActiveForceLengthCurve";
    let a = &s.active_force_length;
    let (x0, x1, x2, x3) = (
        a.min_norm_active_fiber_length,
        a.transition_norm_fiber_length,
        1.0,
        a.max_norm_active_fiber_length,
    );
    let (ylow, slope) = (a.minimum_value, a.shallow_ascending_slope);
    let gap = f64::EPSILON.sqrt();
    require(
        x0 >= 0.0 && x1 > x0 + gap && x2 > x1 + gap && x3 > x2 + gap,
        what,
        "0 ≤ min_norm_active_fiber_length < transition_norm_fiber_length < 1 < max_norm_active_fiber_length",
    )?;
    require(ylow >= 0.0, what, "minimum_value ≥ 0")?;
    require(
        slope >= 0.0 && slope < (1.0 - ylow) / (x2 - x1),
        what,
        "0 ≤ shallow_ascending_slope < (1 − minimum_value)/(1 − transition_norm_fiber_length)",
    )?;
    let c = scale_curviness(1.0);
    let delta = 0.05 * x2;
    let xs = x2 - delta;
    let y1 = 1.0 - slope * (xs - x1);
    let d01 = 1.25 * y1 / (x1 - x0);
    let k01 = [x0 + 0.5 * (x1 - x0), 0.5 * y1, d01];
    let k1s = [x1 + 0.5 * (xs - x1), y1 + 0.5 * (1.0 - y1), slope];
    let x23 = (x2 + delta) + 0.5 * (x3 - (x2 + delta));
    let d23 = -1.0 / ((x3 - delta) - (x2 + delta));
    let knots = [
        [x0, ylow, 0.0],
        k01,
        k1s,
        [x2, 1.0, 0.0],
        [x23, 0.5, d23],
        [x3, ylow, 0.0],
    ];
    chain(&knots, &[c; 5], [0.0, 0.0], what)
}

/// `createFiberForceVelocityCurve`: four corners through (−1, 0),
/// (−0.9, ·), (0, 1), (0.9, ·), (1, f_E) with the five slopes.
fn velocity_curve(s: &MillardShape) -> Result<Segmented, MillardError> {
    let what = "ForceVelocityCurve";
    let v = &s.force_velocity;
    let (dc, dnc, diso, de, dne, fe) = (
        v.concentric_slope_at_vmax,
        v.concentric_slope_near_vmax,
        v.isometric_slope,
        v.eccentric_slope_at_vmax,
        v.eccentric_slope_near_vmax,
        v.max_eccentric_velocity_force_multiplier,
    );
    require(
        dnc >= f64::EPSILON.sqrt() && dne >= f64::EPSILON.sqrt(),
        what,
        "concentric_slope_near_vmax and eccentric_slope_near_vmax ≥ 1.49e-8",
    )?;
    require(
        fe > 1.0,
        what,
        "max_eccentric_velocity_force_multiplier > 1",
    )?;
    require(
        (0.0..1.0).contains(&dc),
        what,
        "0 ≤ concentric_slope_at_vmax < 1",
    )?;
    require(
        dnc > dc && dnc <= 1.0,
        what,
        "concentric_slope_at_vmax < concentric_slope_near_vmax ≤ 1",
    )?;
    require(diso > 1.0, what, "isometric_slope > 1")?;
    require(
        de >= 0.0 && de < fe - 1.0,
        what,
        "0 ≤ eccentric_slope_at_vmax < max_eccentric_velocity_force_multiplier − 1",
    )?;
    require(dne >= de && dne < fe - 1.0, what, "eccentric_slope_at_vmax ≤ eccentric_slope_near_vmax < max_eccentric_velocity_force_multiplier − 1")?;
    let curv = [v.concentric_curviness, v.eccentric_curviness];
    require(
        curv.iter().all(|k| (0.0..=1.0).contains(k)),
        what,
        "curviness in [0, 1]",
    )?;
    let (cc, ce) = (scale_curviness(curv[0]), scale_curviness(curv[1]));
    let y_nc = 0.5 * dnc * (-0.9 + 1.0) + 0.5 * dc * (-0.9 + 1.0);
    let y_ne = fe + 0.5 * dne * (0.9 - 1.0) + 0.5 * de * (0.9 - 1.0);
    let knots = [
        [-1.0, 0.0, dc],
        [-0.9, y_nc, dnc],
        [0.0, 1.0, diso],
        [0.9, y_ne, dne],
        [1.0, fe, de],
    ];
    chain(&knots, &[cc, cc, ce, ce], [dc, de], what)
}

/// `createFiberForceLengthCurve`: two corners from (1 + e0, 0) through a
/// low-force knot to (1 + e1, 1); with OpenSim's fitted stiffnesses and
/// curviness when the file gives none.
fn fiber_curve(s: &MillardShape) -> Result<Segmented, MillardError> {
    let what = "FiberForceLengthCurve";
    let f = &s.fiber_force_length;
    let (e0, e1) = (f.strain_at_zero_force, f.strain_at_one_norm_force);
    require(
        e1 > e0,
        what,
        "strain_at_one_norm_force > strain_at_zero_force",
    )?;
    let (k_low, k_iso, curv) = match (
        f.stiffness_at_low_force,
        f.stiffness_at_one_norm_force,
        f.curviness,
    ) {
        (Some(a), Some(b), Some(c)) => (a, b, c),
        _ => (0.2, 2.0 / (e1 - e0), 0.75),
    };
    require(
        k_iso > 1.0 / (e1 - e0),
        what,
        "stiffness_at_one_norm_force > 1/(strain_at_one_norm_force − strain_at_zero_force)",
    )?;
    require(
        k_low > 0.0 && k_low < 1.0 / (e1 - e0),
        what,
        "0 < stiffness_at_low_force < 1/(strain_at_one_norm_force − strain_at_zero_force)",
    )?;
    require((0.0..=1.0).contains(&curv), what, "curviness in [0, 1]")?;
    let c = scale_curviness(curv);
    let (x_zero, x_iso) = (1.0 + e0, 1.0 + e1);
    let delta = (0.1 * (1.0 / k_iso)).min(0.1 * (x_iso - x_zero));
    let x_low = x_zero + delta;
    let x_foot = x_zero + 0.5 * (x_low - x_zero);
    let y_low = k_low * (x_low - x_foot);
    let knots = [
        [x_zero, 0.0, 0.0],
        [x_low, y_low, k_low],
        [x_iso, 1.0, k_iso],
    ];
    chain(&knots, &[c, c], [0.0, k_iso], what)
}

/// `createTendonForceLengthCurve`: two corners from (1, 0) through a toe
/// knot to the end of the toe region, then linear with slope `k_iso`
/// through (1 + e, 1); with OpenSim's fitted stiffness, toe force and
/// curviness when the file gives none.
fn tendon_curve(s: &MillardShape) -> Result<Segmented, MillardError> {
    let what = "TendonForceLengthCurve";
    let t = &s.tendon_force_length;
    let e = t.strain_at_one_norm_force;
    require(e > 0.0, what, "strain_at_one_norm_force > 0")?;
    let (k_iso, f_toe, curv) = match (
        t.stiffness_at_one_norm_force,
        t.norm_force_at_toe_end,
        t.curviness,
    ) {
        (Some(a), Some(b), Some(c)) => (a, b, c),
        _ => (1.375 / e, 2.0 / 3.0, 0.5),
    };
    require(
        k_iso > 1.0 / e,
        what,
        "stiffness_at_one_norm_force > 1/strain_at_one_norm_force",
    )?;
    require(
        f_toe > 0.0 && f_toe < 1.0,
        what,
        "0 < norm_force_at_toe_end < 1",
    )?;
    require((0.0..=1.0).contains(&curv), what, "curviness in [0, 1]")?;
    let c = scale_curviness(curv);
    let x_iso = 1.0 + e;
    let x_toe = (f_toe - 1.0) / k_iso + x_iso;
    let x_foot = 1.0 + (x_toe - 1.0) / 10.0;
    let y_mid = f_toe * 0.5;
    let x_mid = (y_mid - 1.0) / k_iso + x_iso;
    let d_mid = y_mid / (x_mid - x_foot);
    let x_ctrl = x_foot + 0.5 * (x_mid - x_foot);
    let y_ctrl = d_mid * (x_ctrl - x_foot);
    let knots = [
        [1.0, 0.0, 0.0],
        [x_ctrl, y_ctrl, d_mid],
        [x_toe, f_toe, k_iso],
    ];
    chain(&knots, &[c, c], [0.0, k_iso], what)
}

/// A Millard bundle's fibre under a rigid tendon (`l_T = l_ts`) with
/// OpenSim's `MuscleFixedWidthPennationModel`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MillardFibre {
    /// Fibre length `l_M` (m): `√(h² + (l_MT − l_ts)²)`, or the pennation
    /// model's minimum when `l_MT − l_ts` is below its projection.
    pub l_m: f64,
    /// `cos α` (dimensionless) of the pennation `α = asin(h/l_M)`, capped
    /// at `maximum_pennation_angle`.
    pub cos_alpha: f64,
    /// `cos φ′` (dimensionless) of OpenSim's static optimization
    /// (`calcInextensibleTendonActiveFiberForce`): the pennation model
    /// evaluated at the *normalized* length `l̃` in place of `l_M`, i.e.
    /// `φ′ = asin(h/l̃)` with `h` in metres (OpenSim issue #4390).
    pub cos_alpha_so: f64,
    /// Fibre velocity `v_M = v_MT cos α` (m/s, lengthening positive).
    pub v_m: f64,
    /// `l̃ = l_M / l_opt`.
    pub l_norm: f64,
    /// `ṽ = v_M / (v_max_factor l_opt)`.
    pub v_norm: f64,
    /// `l_M` at or below the muscle's minimum fibre length
    /// `max(min_norm_active_fiber_length l_opt, h / sin α_max)`: OpenSim's
    /// rigid-tendon active force is then 0.
    pub at_minimum: bool,
}

/// OpenSim's fixed-width pennation angle at fibre length `l` (any unit
/// consistent with `h`): 0 without pennation, `asin(h/l)` while `l` is
/// above the minimum `l_min` and `h/l < sin α_max`, `α_max` otherwise.
fn pennation(h: f64, l: f64, l_min: f64, alpha_opt: f64, alpha_max: f64) -> f64 {
    if alpha_opt <= f64::EPSILON {
        0.0
    } else if l > l_min && h / l < alpha_max.sin() {
        (h / l).asin()
    } else {
        alpha_max
    }
}

/// The fibre of a Millard bundle of settings `shape` (its pennation limit,
/// `min_norm_active_fiber_length`, `max_contraction_velocity`), optimal
/// fibre length `l_opt` (m), tendon slack length `l_ts` (m),
/// pennation at optimal length `alpha_opt` (rad), at musculotendon length
/// `l_mt` (m) and lengthening speed `v_mt` (m/s), as OpenSim's rigid-tendon
/// Millard muscle computes it (`MuscleFixedWidthPennationModel`,
/// `calcInextensibleTendonActiveFiberForce`).
///
/// # Errors
/// [`MillardError::Input`] if `l_mt` or `v_mt` is not finite.
pub fn rigid_tendon_state(
    shape: &MillardShape,
    l_opt: f64,
    l_ts: f64,
    alpha_opt: f64,
    l_mt: f64,
    v_mt: f64,
) -> Result<MillardFibre, MillardError> {
    if !(l_mt.is_finite() && v_mt.is_finite()) {
        return Err(MillardError::Input { l_mt, v_mt });
    }
    let alpha_max = shape.maximum_pennation_angle;
    let (h, l_min_pennation) = pennation_limits(shape, l_opt, alpha_opt);
    let along = l_mt - l_ts;
    let l_m = if along >= l_min_pennation * alpha_max.cos() {
        (h * h + along * along).sqrt()
    } else {
        l_min_pennation
    };
    let alpha = pennation(h, l_m, l_min_pennation, alpha_opt, alpha_max);
    let l_norm = l_m / l_opt;
    let phi = pennation(h, l_norm, l_min_pennation, alpha_opt, alpha_max);
    let l_min_muscle = (1e-14f64)
        .max(shape.active_force_length.min_norm_active_fiber_length * l_opt)
        .max(l_min_pennation);
    let v_m = v_mt * alpha.cos();
    Ok(MillardFibre {
        l_m,
        cos_alpha: alpha.cos(),
        cos_alpha_so: phi.cos(),
        v_m,
        l_norm,
        v_norm: v_m / (shape.max_contraction_velocity * l_opt),
        at_minimum: l_m <= l_min_muscle,
    })
}

/// The fixed-width pennation model's height `h = l_opt sin α_opt` (m) and
/// its shortest fibre `h / sin α_max` (m; `0.01 l_opt` without a
/// pennation limit), as OpenSim's `MuscleFixedWidthPennationModel`.
fn pennation_limits(shape: &MillardShape, l_opt: f64, alpha_opt: f64) -> (f64, f64) {
    let alpha_max = shape.maximum_pennation_angle;
    let h = l_opt * alpha_opt.sin();
    let l_min_pennation = if alpha_max > 1e-14 {
        h / alpha_max.sin()
    } else {
        0.01 * l_opt
    };
    (h, l_min_pennation)
}

/// The fibre of a Millard bundle whose tendon is compliant, in static
/// equilibrium at activation `activation` (dimensionless): the fibre length
/// `l_M` at which the tendon force equals the fibre force along the
/// tendon with the fibre at rest (`f_V(0) = 1`, no damping),
///
/// ```text
/// f_T((l_MT − l_M cos α) / l_ts) = (a f_L(l_M/l_opt) + f_PE(l_M/l_opt)) cos α,
/// l_M sin α = h (fixed width, α ≤ α_max),
/// ```
///
/// what OpenSim's `computeInitialFiberEquilibrium` solves at zero speed
/// (wmido's `--tendon equilibrium` at the muscle's `default_activation`).
/// Found by bisection between the shortest fibre and the rigid tendon's
/// (tendon at slack: there the tendon pulls nothing), to the last bits;
/// a fibre that the tendon cannot stretch even at its shortest stays
/// there ([`MillardFibre::at_minimum`]). The fibre velocity follows from
/// the equilibrium's derivative along the musculotendon length (implicit
/// function theorem, exact for a quasi-static fibre): `v_M = cos α ·
/// (∂x/∂l_MT) v_MT` with `x = l_M cos α`, the rigid tendon's `v_MT cos α`
/// where the tendon is slack. [`MillardFibre::cos_alpha_so`] is the true
/// `cos α` here (OpenSim's SO quirk belongs to its rigid-tendon force).
///
/// # Errors
/// [`MillardError::Input`] if `l_mt`, `v_mt` or `activation` is not
/// finite.
#[allow(clippy::too_many_arguments)]
pub fn equilibrium_state(
    shape: &MillardShape,
    curves: &MillardCurves,
    l_opt: f64,
    l_ts: f64,
    alpha_opt: f64,
    l_mt: f64,
    v_mt: f64,
    activation: f64,
) -> Result<MillardFibre, MillardError> {
    if !(l_mt.is_finite() && v_mt.is_finite() && activation.is_finite()) {
        return Err(MillardError::Input { l_mt, v_mt });
    }
    let alpha_max = shape.maximum_pennation_angle;
    let (h, l_min_pennation) = pennation_limits(shape, l_opt, alpha_opt);
    let l_min_muscle = (1e-14f64)
        .max(shape.active_force_length.min_norm_active_fiber_length * l_opt)
        .max(l_min_pennation);
    // x = l_M cos α, the fibre's projection on the tendon
    let x_min = (l_min_muscle * l_min_muscle - h * h).max(0.0).sqrt();
    let fibre_of = |x: f64| (h * h + x * x).sqrt();
    // tendon force minus fibre force along the tendon, per F0: decreasing
    // in x where it matters (a longer fibre, a shorter tendon)
    let residual = |x: f64| {
        let l_m = fibre_of(x);
        let l_norm = l_m / l_opt;
        let fibre = activation * curves.active.eval(l_norm)[0] + curves.fiber.eval(l_norm)[0];
        curves.tendon.eval((l_mt - x) / l_ts)[0] - fibre * x / l_m
    };
    let x_rigid = l_mt - l_ts;
    let x = if x_rigid <= x_min || residual(x_min) <= 0.0 {
        x_min
    } else if residual(x_rigid) >= 0.0 {
        x_rigid
    } else {
        let (mut lo, mut hi) = (x_min, x_rigid);
        loop {
            let mid = 0.5 * (lo + hi);
            if !(lo < mid && mid < hi) {
                break lo;
            }
            if residual(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    };
    let l_m = fibre_of(x);
    let alpha = pennation(h, l_m, l_min_pennation, alpha_opt, alpha_max);
    let l_norm = l_m / l_opt;
    let cos = if l_m > 0.0 { x / l_m } else { 1.0 };
    // ∂x/∂l_MT from ∂r/∂l_MT + ∂r/∂x ∂x/∂l_MT = 0
    let k_t = curves.tendon.eval((l_mt - x) / l_ts)[1] / l_ts;
    let dx = if x > x_min && k_t > 0.0 {
        let f_a = curves.active.eval(l_norm);
        let f_p = curves.fiber.eval(l_norm);
        let fibre = activation * f_a[0] + f_p[0];
        let slope = (activation * f_a[1] + f_p[1]) / l_opt;
        // d(fibre · x/l_M)/dx, with dl_M/dx = x/l_M and d(x/l_M)/dx = h²/l_M³
        let d_fibre = slope * cos * cos + fibre * h * h / (l_m * l_m * l_m);
        k_t / (k_t + d_fibre)
    } else if x > x_min {
        1.0
    } else {
        0.0
    };
    let v_m = cos * dx * v_mt;
    Ok(MillardFibre {
        l_m,
        cos_alpha: alpha.cos(),
        cos_alpha_so: alpha.cos(),
        v_m,
        l_norm,
        v_norm: v_m / (shape.max_contraction_velocity * l_opt),
        at_minimum: l_m <= l_min_muscle,
    })
}

/// The force factors of a Millard bundle of maximal isometric force `f0`
/// (N) in fibre state `fibre`:
/// - `static_optimization` true: OpenSim's static optimization
///   (`calcInextensibleTendonActiveFiberForce` at activation 1):
///   `active = F0 f_L(l̃) f_V(ṽ) cos φ′` (see
///   [`MillardFibre::cos_alpha_so`]), `passive = 0`;
/// - false: `active = F0 f_L f_V cos α`, `passive = F0 f_PE(l̃) cos α`
///   (the elastic passive fibre force; fibre damping `β ṽ` is not
///   included).
///
/// Both are 0 when the fibre is at its minimum length.
pub fn factors(
    curves: &MillardCurves,
    f0: f64,
    fibre: &MillardFibre,
    static_optimization: bool,
) -> HillFactors {
    if fibre.at_minimum {
        return HillFactors {
            active: 0.0,
            passive: 0.0,
        };
    }
    let f_l = curves.active.eval(fibre.l_norm)[0];
    let f_v = curves.velocity.eval(fibre.v_norm)[0];
    if static_optimization {
        HillFactors {
            active: f0 * f_l * f_v * fibre.cos_alpha_so,
            passive: 0.0,
        }
    } else {
        let f_pe = curves.fiber.eval(fibre.l_norm)[0];
        HillFactors {
            active: f0 * f_l * f_v * fibre.cos_alpha,
            passive: f0 * f_pe * fibre.cos_alpha,
        }
    }
}

/// Why Millard curves or a fibre state could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MillardError {
    /// A curve property outside the range OpenSim accepts.
    Parameter {
        /// The curve (`ActiveForceLengthCurve`, …).
        curve: &'static str,
        /// What must hold.
        requirement: &'static str,
    },
    /// A corner's tangent lines do not meet between its two ends.
    Corner {
        /// The curve.
        curve: &'static str,
    },
    /// A non-finite musculotendon length (m) or speed (m/s).
    Input {
        /// m.
        l_mt: f64,
        /// m/s.
        v_mt: f64,
    },
}

impl fmt::Display for MillardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MillardError::Parameter { curve, requirement } => {
                write!(f, "Millard {curve}: expected {requirement}")
            }
            MillardError::Corner { curve } => write!(
                f,
                "Millard {curve}: the slopes do not form a corner between two knots"
            ),
            MillardError::Input { l_mt, v_mt } => write!(
                f,
                "Millard fibre: musculotendon length {l_mt} m and speed {v_mt} m/s must be finite"
            ),
        }
    }
}

impl std::error::Error for MillardError {}

#[cfg(test)]
mod tests {
    use super::*;

    /// The equilibrium's fibre velocity is the derivative of its fibre
    /// length along the path (central differences of the bisection's
    /// lengths), at activations 0.05, 0.5 and 1 over a stretch that takes
    /// the tendon from slack through its toe region; with the tendon slack
    /// and the fibre force zero the fibre is the rigid tendon's.
    #[test]
    fn equilibrium_velocity_is_the_derivative_of_its_length() {
        let shape = MillardShape::default();
        let c = MillardCurves::new(&shape).unwrap();
        let (l_opt, l_ts, alpha) = (0.1, 0.2, 0.3);
        let at = |l_mt: f64, v: f64, a: f64| {
            equilibrium_state(&shape, &c, l_opt, l_ts, alpha, l_mt, v, a).unwrap()
        };
        for a in [0.05, 0.5, 1.0] {
            for k in 0..20 {
                let l_mt = 0.27 + 0.005 * k as f64;
                let h = 1e-6;
                let dl = (at(l_mt + h, 0.0, a).l_m - at(l_mt - h, 0.0, a).l_m) / (2.0 * h);
                let f = at(l_mt, 0.7, a);
                assert!(
                    (f.v_m - 0.7 * dl).abs() <= 1e-6,
                    "a {a} l_mt {l_mt}: v_m {} vs {}",
                    f.v_m,
                    0.7 * dl
                );
            }
        }
        // a short path: tendon slack, fibre slack, at rest: the rigid fibre
        let rigid = rigid_tendon_state(&shape, l_opt, l_ts, alpha, 0.27, 0.4).unwrap();
        let f = at(0.27, 0.4, 0.0);
        assert_eq!(
            (f.l_m, f.v_m, f.cos_alpha),
            (rigid.l_m, rigid.v_m, rigid.cos_alpha)
        );
    }

    /// Values from OpenSim 4.6 (`../shared/research/opensim-muscles.md`
    /// §2.5, 6 decimals) for the default curves of a damped muscle.
    #[test]
    fn default_curves_match_opensim_table() {
        let c = MillardCurves::new(&MillardShape::default()).unwrap();
        for (x, y) in [
            (0.5, 0.098532),
            (0.6, 0.451102),
            (0.8, 0.870677),
            (1.0, 1.0),
            (1.2, 0.823681),
            (1.5, 0.403345),
            (0.3, 0.0),
            (1.9, 0.0),
        ] {
            assert!((c.active.eval(x)[0] - y).abs() < 5e-7, "f_L({x})");
        }
        for (x, y) in [
            (-1.2, 0.0),
            (-0.9, 0.0125),
            (-0.5, 0.158086),
            (0.0, 1.0),
            (0.1, 1.225154),
            (0.5, 1.331132),
            (0.9, 1.3925),
            (1.1, 1.4),
        ] {
            assert!((c.velocity.eval(x)[0] - y).abs() < 5e-7, "f_V({x})");
        }
        for (x, y) in [
            (1.0, 0.0),
            (1.05, 0.006505),
            (1.3, 0.126111),
            (1.7, 1.0),
            (1.8, 1.285714),
        ] {
            assert!((c.fiber.eval(x)[0] - y).abs() < 5e-7, "f_PE({x})");
        }
        for (x, y) in [
            (1.0, 0.0),
            (1.01, 0.099678),
            (1.03, 0.479399),
            (1.049, 1.0),
            (1.06, 1.308673),
        ] {
            assert!((c.tendon.eval(x)[0] - y).abs() < 5e-7, "f_SE({x})");
        }
    }

    /// The classic (elastic, undamped) configuration keeps a 0.1 floor.
    #[test]
    fn undamped_elastic_floor() {
        let s = MillardShape {
            fiber_damping: 0.0,
            ..MillardShape::default()
        };
        let c = MillardCurves::new(&s).unwrap();
        assert!((c.active.eval(0.5)[0] - 0.117653).abs() < 5e-7);
        assert_eq!(c.active.eval(0.3)[0], 0.1);
    }

    /// The fixed-width fibre: `l_M = √(h² + (l_MT − l_ts)²)`, `cos α =
    /// (l_MT − l_ts)/l_M`, SO's `φ′ = asin(h/l̃)`; a path shorter than the
    /// tendon leaves the fibre at its minimum, with no force.
    #[test]
    fn fixed_width_fibre() {
        let s = MillardShape::default();
        let (l_opt, l_ts, a0) = (0.1, 0.2, 0.4);
        let h = l_opt * f64::sin(a0);
        let f = rigid_tendon_state(&s, l_opt, l_ts, a0, 0.29, -0.3).unwrap();
        let along = 0.29 - l_ts;
        let l_m = (h * h + along * along).sqrt();
        assert!((f.l_m - l_m).abs() < 1e-16);
        assert!((f.cos_alpha - along / l_m).abs() < 1e-15);
        assert!((f.cos_alpha_so - (h / (l_m / l_opt)).asin().cos()).abs() < 1e-15);
        assert!((f.v_norm - (-0.3 * along / l_m) / (10.0 * l_opt)).abs() < 1e-15);
        let c = MillardCurves::new(&s).unwrap();
        let so = factors(&c, 1000.0, &f, true);
        let fl = c.active.eval(f.l_norm)[0] * c.velocity.eval(f.v_norm)[0];
        assert!((so.active - 1000.0 * fl * f.cos_alpha_so).abs() < 1e-10);
        assert_eq!(so.passive, 0.0);
        for l_mt in [0.19, 0.2 + 0.01 * h] {
            let f = rigid_tendon_state(&s, l_opt, l_ts, a0, l_mt, 1.0).unwrap();
            assert!(f.at_minimum, "{l_mt}");
            let h = factors(&c, 1000.0, &f, false);
            assert_eq!((h.active, h.passive), (0.0, 0.0));
        }
        assert!(rigid_tendon_state(&s, l_opt, l_ts, a0, f64::NAN, 0.0).is_err());
    }

    /// Properties OpenSim refuses are errors naming the curve.
    #[test]
    fn refused_properties() {
        let mut s = MillardShape::default();
        s.active_force_length.shallow_ascending_slope = 4.0;
        assert!(matches!(
            MillardCurves::new(&s),
            Err(MillardError::Parameter {
                curve: "ActiveForceLengthCurve",
                ..
            })
        ));
        let mut s = MillardShape::default();
        s.force_velocity.max_eccentric_velocity_force_multiplier = 1.1;
        let e = MillardCurves::new(&s).unwrap_err();
        assert!(e.to_string().contains("ForceVelocityCurve"), "{e}");
    }

    /// Derivatives agree with central differences of the values.
    #[test]
    fn derivative_is_slope() {
        let c = MillardCurves::new(&MillardShape::default()).unwrap();
        for curve in [&c.active, &c.velocity, &c.fiber, &c.tendon] {
            for k in 0..40 {
                let x = -1.1 + 0.07 * k as f64;
                let h = 1e-6;
                let fd = (curve.eval(x + h)[0] - curve.eval(x - h)[0]) / (2.0 * h);
                assert!(
                    (curve.eval(x)[1] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "x {x}"
                );
            }
        }
    }
}
