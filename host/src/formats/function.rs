//! OpenSim's functions of one variable, as a model file states them and as
//! OpenSim evaluates them (value, first and second derivative): the
//! transform axes of a `CustomJoint`, `MovingPathPoint` locations and
//! coordinate couplers are made of them.
//!
//! What OpenSim computes for each kind is in the doc of its variant; the
//! sources are OpenSim 4.6's `OpenSim/Common/*.cpp` (read, not copied).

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
}

/// How a model file writes a function (TOML):
/// `{ constant = 0.5 }`, `{ linear = [slope, intercept] }`,
/// `{ polynomial = [c0, …, cn] }`,
/// `{ multiplier = { scale = s, function = { … } } }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum Spec {
    Constant(f64),
    Linear([f64; 2]),
    Polynomial(Vec<f64>),
    Multiplier { scale: f64, function: Box<Spec> },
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
        })
    }
}

fn finite(what: &str, v: &[f64]) -> Result<(), String> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(format!("{what}: {x} is not a finite number")),
        None => Ok(()),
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
            Self::Polynomial(_) => None,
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
}
