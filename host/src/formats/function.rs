//! OpenSim's functions of one variable, as a model file states them and as
//! OpenSim evaluates them (value, first and second derivative): the
//! transform axes of a `CustomJoint`, `MovingPathPoint` locations and
//! coordinate couplers are made of them.
//!
//! What OpenSim computes for each kind is in the doc of its variant; the
//! sources are OpenSim 4.6's `OpenSim/Common/*.cpp` and simbody's
//! `SimTKmath/Geometry` (read, not copied: the code here is written from
//! the mathematics they state).

use serde::Deserialize;

/// A function `f(x)` of one real variable.
///
/// Built by the constructors, which check the data ([`Function::simm_spline`]
/// and the other splines need strictly increasing knots); evaluated by
/// [`Function::eval`].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields, try_from = "Spec")]
pub enum Function {
    /// `f = value` (OpenSim `Constant`).
    Constant(f64),
    /// `f = slope · x + intercept` (OpenSim `LinearFunction`, coefficients
    /// `[slope, intercept]`).
    Linear {
        /// df/dx.
        slope: f64,
        /// f(0).
        intercept: f64,
    },
    /// `f = c0 xⁿ + … + cn` (OpenSim `PolynomialFunction`, coefficients
    /// highest power first).
    Polynomial(Vec<f64>),
    /// `f = scale · g(x)`, every derivative scaled alike (OpenSim
    /// `MultiplierFunction`).
    Multiplier {
        /// The factor.
        scale: f64,
        /// `g`.
        function: Box<Function>,
    },
    /// OpenSim `SimmSpline` (also read for the tags `NaturalCubicSpline`
    /// and `natCubicSpline`, as OpenSim 4 does): see [`SimmSpline`].
    SimmSpline(SimmSpline),
}

/// OpenSim's `SimmSpline`: the Forsythe–Malcolm–Moler interpolating cubic
/// through the knots `(x_i, y_i)` (not a natural spline).
///
/// - Its end conditions set the third derivative on the first (last)
///   interval to that of the cubic through the first (last) four knots;
///   with 3 knots the second derivative is constant on both intervals
///   (a parabola); with 2 knots it is the straight line.
/// - On `[x_k, x_{k+1}]`: `f = y_k + b_k t + c_k t² + d_k t³`,
///   `t = x − x_k`; `k` is found by OpenSim's bisection (at an interior
///   knot either neighbour, the one the bisection meets first).
/// - Within 2e-13 of an end knot: `f = y`, `f' = b`, `f'' = 2c` of that
///   knot.
/// - Outside `[x_0, x_{n−1}]`: the straight line with the end slope
///   (`f'' = 0`).
/// - Knot gaps below 1e-7 are taken as 1e-7 in the coefficients, as
///   OpenSim does (the knots themselves are kept for evaluation).
///
/// Invariants (kept by [`Function::simm_spline`]): `n ≥ 2` knots, `x`
/// strictly increasing, everything finite, `b`, `c`, `d` of length `n`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimmSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

/// OpenSim's smallest knot gap in coefficients (`TINY_NUMBER`).
const TINY_GAP: f64 = 1e-7;
/// OpenSim's distance within which `x` is at an end knot
/// (`ROUNDOFF_ERROR`).
const AT_END: f64 = 2e-13;

/// How a model file writes a function (TOML):
/// `{ constant = 0.5 }`, `{ linear = [slope, intercept] }`,
/// `{ polynomial = [c0, …, cn] }`,
/// `{ multiplier = { scale = s, function = { … } } }`,
/// `{ simm_spline = { x = [x0, …], y = [y0, …] } }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum Spec {
    Constant(f64),
    Linear([f64; 2]),
    Polynomial(Vec<f64>),
    Multiplier { scale: f64, function: Box<Spec> },
    SimmSpline { x: Vec<f64>, y: Vec<f64> },
}

impl TryFrom<Spec> for Function {
    type Error = String;
    fn try_from(s: Spec) -> Result<Self, String> {
        Ok(match s {
            Spec::Constant(v) => Function::constant(v)?,
            Spec::Linear([slope, intercept]) => Function::linear(slope, intercept)?,
            Spec::Polynomial(c) => Function::polynomial(c)?,
            Spec::Multiplier { scale, function } => {
                Function::multiplier(scale, Function::try_from(*function)?)?
            }
            Spec::SimmSpline { x, y } => Function::simm_spline(x, y)?,
        })
    }
}

fn finite(what: &str, v: &[f64]) -> Result<(), String> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(format!("{what}: {x} is not a finite number")),
        None => Ok(()),
    }
}

/// Checks the knots of a spline `what`: as many `y` as `x`, at least
/// `min` of them, all finite, `x` strictly increasing.
fn knots(what: &str, x: &[f64], y: &[f64], min: usize) -> Result<(), String> {
    if x.len() != y.len() {
        return Err(format!(
            "{what}: {} x values but {} y values",
            x.len(),
            y.len()
        ));
    }
    if x.len() < min {
        return Err(format!("{what}: {} knots, at least {min} needed", x.len()));
    }
    finite(&format!("{what} x"), x)?;
    finite(&format!("{what} y"), y)?;
    match x.windows(2).position(|w| w[0] >= w[1]) {
        Some(i) => Err(format!(
            "{what}: x must increase strictly, but x[{i}] = {} and x[{}] = {}",
            x[i],
            i + 1,
            x[i + 1]
        )),
        None => Ok(()),
    }
}

/// OpenSim's bisection for the interval `k` with `x_k ≤ t ≤ x_{k+1}`,
/// for `x_0 < t < x_{n−1}` (`n ≥ 2`); an interior knot ends in whichever
/// neighbour it meets first. A NaN `t` ends at once.
fn bisect(x: &[f64], t: f64) -> usize {
    let n = x.len();
    let (mut i, mut j) = (0, n);
    loop {
        let k = (i + j) / 2;
        if t < x[k] {
            j = k;
        } else if k + 1 < n && t > x[k + 1] {
            i = k;
        } else {
            return k.min(n - 2);
        }
    }
}

impl SimmSpline {
    fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        let n = x.len();
        let gap = |i: usize| (x[i + 1] - x[i]).max(TINY_GAP);
        let span = |i: usize, j: usize| (x[j] - x[i]).max(TINY_GAP);
        let (mut b, mut c, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        if n == 2 {
            let s = (y[1] - y[0]) / gap(0);
            return Self {
                b: vec![s, s],
                c,
                d,
                x,
                y,
            };
        }
        let last = n - 1;
        // the tridiagonal system for σ_i = f''(x_i)/6: diagonal b,
        // off-diagonal d (the gaps), right-hand side c (differences of
        // the divided differences)
        d[0] = gap(0);
        c[1] = (y[1] - y[0]) / d[0];
        for i in 1..last {
            d[i] = gap(i);
            b[i] = 2.0 * (d[i - 1] + d[i]);
            c[i + 1] = (y[i + 1] - y[i]) / d[i];
            c[i] = c[i + 1] - c[i];
        }
        // end rows: the third derivative of the end interval equals the
        // third divided difference of the end four knots
        b[0] = -d[0];
        b[last] = -d[last - 1];
        c[0] = 0.0;
        c[last] = 0.0;
        if n > 3 {
            let first = c[2] / span(1, 3) - c[1] / span(0, 2);
            let end = c[last - 1] / span(n - 3, last) - c[n - 3] / span(n - 4, last - 1);
            c[0] = first * d[0] * d[0] / span(0, 3);
            c[last] = -end * d[last - 1] * d[last - 1] / span(n - 4, last);
        }
        // elimination without pivoting, then back substitution
        for i in 1..n {
            let t = d[i - 1] / b[i - 1];
            b[i] -= t * d[i - 1];
            c[i] -= t * c[i - 1];
        }
        c[last] /= b[last];
        for i in (0..last).rev() {
            c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
        }
        // the cubic's coefficients from σ
        b[last] =
            (y[last] - y[last - 1]) / d[last - 1] + d[last - 1] * (c[last - 1] + 2.0 * c[last]);
        for i in 0..last {
            b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
            d[i] = (c[i + 1] - c[i]) / d[i];
            c[i] *= 3.0;
        }
        c[last] *= 3.0;
        d[last] = d[last - 1];
        Self { x, y, b, c, d }
    }

    /// The knots' abscissae (strictly increasing).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The knots' values.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    fn eval(&self, t: f64) -> [f64; 3] {
        let (x, y, b, c, d) = (&self.x, &self.y, &self.b, &self.c, &self.d);
        let last = x.len() - 1;
        if t < x[0] {
            return [y[0] + (t - x[0]) * b[0], b[0], 0.0];
        }
        if t > x[last] {
            return [y[last] + (t - x[last]) * b[last], b[last], 0.0];
        }
        for k in [0, last] {
            if (t - x[k]).abs() <= AT_END {
                return [y[k], b[k], 2.0 * c[k]];
            }
        }
        let k = if last == 1 { 0 } else { bisect(x, t) };
        let h = t - x[k];
        [
            y[k] + h * (b[k] + h * (c[k] + h * d[k])),
            b[k] + h * (2.0 * c[k] + 3.0 * h * d[k]),
            2.0 * c[k] + 6.0 * h * d[k],
        ]
    }
}

impl Function {
    /// `f = v`.
    ///
    /// # Errors
    /// `v` is not finite.
    pub fn constant(v: f64) -> Result<Self, String> {
        finite("Constant", &[v])?;
        Ok(Self::Constant(v))
    }

    /// `f = slope · x + intercept`.
    ///
    /// # Errors
    /// A coefficient is not finite.
    pub fn linear(slope: f64, intercept: f64) -> Result<Self, String> {
        finite("LinearFunction", &[slope, intercept])?;
        Ok(Self::Linear { slope, intercept })
    }

    /// A polynomial, coefficients highest power first.
    ///
    /// # Errors
    /// No coefficient, or one is not finite.
    pub fn polynomial(coefficients: Vec<f64>) -> Result<Self, String> {
        if coefficients.is_empty() {
            return Err("PolynomialFunction: no coefficients".into());
        }
        finite("PolynomialFunction", &coefficients)?;
        Ok(Self::Polynomial(coefficients))
    }

    /// `f = scale · g`.
    ///
    /// # Errors
    /// `scale` is not finite.
    pub fn multiplier(scale: f64, g: Function) -> Result<Self, String> {
        finite("MultiplierFunction", &[scale])?;
        Ok(Self::Multiplier {
            scale,
            function: Box::new(g),
        })
    }

    /// OpenSim's `SimmSpline` through the knots `(x_i, y_i)` (see
    /// [`SimmSpline`]).
    ///
    /// # Errors
    /// Fewer than 2 knots, lengths differ, a value is not finite, or `x`
    /// does not increase strictly.
    pub fn simm_spline(x: Vec<f64>, y: Vec<f64>) -> Result<Self, String> {
        knots("SimmSpline", &x, &y, 2)?;
        Ok(Self::SimmSpline(SimmSpline::new(x, y)))
    }

    /// `[f(x), f'(x), f''(x)]`.
    pub fn eval(&self, x: f64) -> [f64; 3] {
        match self {
            Self::Constant(v) => [*v, 0.0, 0.0],
            Self::Linear { slope, intercept } => [slope * x + intercept, *slope, 0.0],
            Self::Polynomial(c) => {
                // Horner for the value and both derivatives
                let (mut p, mut d1, mut d2) = (0.0, 0.0, 0.0);
                for &ci in c {
                    d2 = d2 * x + 2.0 * d1;
                    d1 = d1 * x + p;
                    p = p * x + ci;
                }
                [p, d1, d2]
            }
            Self::Multiplier { scale, function } => {
                let [v, d1, d2] = function.eval(x);
                [scale * v, scale * d1, scale * d2]
            }
            Self::SimmSpline(s) => s.eval(x),
        }
    }

    /// `Some(c)` when `f` is the constant `c` whatever `x`.
    pub fn as_constant(&self) -> Option<f64> {
        match self {
            Self::Constant(v) => Some(*v),
            Self::Multiplier { scale, function } => function.as_constant().map(|c| scale * c),
            _ => None,
        }
    }

    /// `Some((slope, intercept))` when `f` is linear with those
    /// coefficients (a constant has slope 0).
    pub fn as_linear(&self) -> Option<(f64, f64)> {
        match self {
            Self::Constant(v) => Some((0.0, *v)),
            Self::Linear { slope, intercept } => Some((*slope, *intercept)),
            Self::Multiplier { scale, function } => {
                function.as_linear().map(|(s, i)| (scale * s, scale * i))
            }
            Self::Polynomial(_) | Self::SimmSpline(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_derivatives_by_horner() {
        // 2x³ − x + 4 at x = 1.5: 9.25, 12.5, 18
        let f = Function::polynomial(vec![2.0, 0.0, -1.0, 4.0]).unwrap();
        let [v, d1, d2] = f.eval(1.5);
        assert!((v - 9.25).abs() < 1e-14);
        assert!((d1 - 12.5).abs() < 1e-14);
        assert!((d2 - 18.0).abs() < 1e-14);
    }

    #[test]
    fn multiplier_scales_every_derivative_and_reads_from_toml() {
        #[derive(Deserialize)]
        struct W {
            f: Function,
        }
        let w: W = toml::from_str(
            "f = { multiplier = { scale = 2.0, function = { linear = [3.0, 1.0] } } }",
        )
        .unwrap();
        assert_eq!(w.f.eval(2.0), [14.0, 6.0, 0.0]);
        assert_eq!(w.f.as_linear(), Some((6.0, 2.0)));
        assert!(toml::from_str::<W>("f = { constant = nan }").is_err());
    }

    /// `|a − b| ≤ tol · (1 + |b|)`.
    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn simm_spline_reproduces_the_cubic_through_its_knots() {
        // the end conditions take the third derivative of the end four
        // knots' cubic, so a cubic is reproduced exactly (FMM's property)
        let p = |t: f64| {
            [
                0.5 * t * t * t - t * t + 2.0 * t - 1.0,
                1.5 * t * t - 2.0 * t + 2.0,
                3.0 * t - 2.0,
            ]
        };
        let x = vec![-1.0, -0.3, 0.2, 1.1, 1.5, 2.7];
        let y = x.iter().map(|&t| p(t)[0]).collect();
        let f = Function::simm_spline(x, y).unwrap();
        for t in [-1.0, -0.7, -0.3, 0.0, 0.2, 0.9, 1.5, 2.0, 2.7] {
            let (got, want) = (f.eval(t), p(t));
            for k in 0..3 {
                assert!(close(got[k], want[k], 1e-12), "{t} {k}: {got:?} {want:?}");
            }
        }
        // outside: the end tangent, f'' = 0
        let [v, d1, d2] = f.eval(3.0);
        let e = p(2.7);
        assert!(close(v, e[0] + 0.3 * e[1], 1e-12) && close(d1, e[1], 1e-12));
        assert_eq!(d2, 0.0);
        assert_eq!(f.as_linear(), None);
    }

    #[test]
    fn simm_spline_with_three_knots_is_the_parabola_and_with_two_the_line() {
        let f = Function::simm_spline(vec![0.0, 1.0, 3.0], vec![1.0, 2.0, 10.0]).unwrap();
        // y = x² + 1
        let [v, d1, d2] = f.eval(2.0);
        assert!(close(v, 5.0, 1e-14) && close(d1, 4.0, 1e-14) && close(d2, 2.0, 1e-14));
        let g = Function::simm_spline(vec![1.0, 3.0], vec![1.0, 2.0]).unwrap();
        assert_eq!(g.eval(2.0), [1.5, 0.5, 0.0]);
        assert_eq!(g.eval(0.0), [0.5, 0.5, 0.0]);
        assert_eq!(g.eval(3.0 - 1e-13), [2.0, 0.5, 0.0]);
    }

    #[test]
    fn splines_refuse_bad_knots() {
        let e = Function::simm_spline(vec![0.0, 2.0, 1.0], vec![0.0; 3]).unwrap_err();
        assert_eq!(
            e,
            "SimmSpline: x must increase strictly, but x[1] = 2 and x[2] = 1"
        );
        let e = Function::simm_spline(vec![0.0, 1.0, 1.0], vec![0.0; 3]).unwrap_err();
        assert!(e.contains("x[1] = 1 and x[2] = 1"), "{e}");
        let e = Function::simm_spline(vec![0.0, 1.0], vec![0.0, f64::NAN]).unwrap_err();
        assert_eq!(e, "SimmSpline y: NaN is not a finite number");
        let e = Function::simm_spline(vec![0.0, 1.0], vec![0.0]).unwrap_err();
        assert_eq!(e, "SimmSpline: 2 x values but 1 y values");
        let e = Function::simm_spline(vec![0.0], vec![0.0]).unwrap_err();
        assert_eq!(e, "SimmSpline: 1 knots, at least 2 needed");
    }

    #[test]
    fn splines_read_from_toml() {
        #[derive(Deserialize)]
        struct W {
            f: Function,
        }
        let w: W =
            toml::from_str("f = { simm_spline = { x = [0.0, 1.0, 3.0], y = [1.0, 2.0, 10.0] } }")
                .unwrap();
        assert!(close(w.f.eval(2.0)[0], 5.0, 1e-14));
        let e = toml::from_str::<W>("f = { simm_spline = { x = [0.0, 0.0], y = [1.0, 2.0] } }")
            .err()
            .unwrap();
        assert!(e.to_string().contains("x must increase strictly"), "{e}");
    }
}
