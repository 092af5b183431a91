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
    /// OpenSim `PiecewiseLinearFunction`: see [`PiecewiseLinear`].
    PiecewiseLinear(PiecewiseLinear),
    /// OpenSim `GCVSpline` with error variance 0: see [`GcvSpline`].
    GcvSpline(GcvSpline),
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

/// OpenSim's `PiecewiseLinearFunction`: straight segments through the
/// knots `(x_i, y_i)`.
///
/// - On `[x_k, x_{k+1}]`: `f = y_k + b_k (x − x_k)`, `b_k` the segment's
///   slope (gaps below 1e-7 taken as 1e-7, as OpenSim does); `k` is found
///   by OpenSim's bisection, so at an interior knot `f'` is the slope of
///   whichever neighbour the bisection meets first.
/// - Within 2e-13 of an end knot: `f = y` of that knot, `f'` the end
///   segment's slope.
/// - Outside `[x_0, x_{n−1}]`: the end segments continued.
/// - `f'' = 0` everywhere.
///
/// Invariants (kept by [`Function::piecewise_linear`]): `n ≥ 2` knots,
/// `x` strictly increasing, everything finite; `b` has `n` slopes, the
/// last repeating the one before (as OpenSim stores them).
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseLinear {
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
}

/// The interpolating natural spline of odd degree `2m − 1` through the
/// knots `(x_i, y_i)`, `m` = half order 1 to 4: what OpenSim's `GCVSpline`
/// evaluates (simbody's GCVSPL, Woltring 1986) with error variance 0, the
/// setting of every OpenSim tool.
///
/// - Between knots a polynomial of degree `2m − 1`; derivatives up to
///   order `2m − 2` continuous; `f(x_i) = y_i`; derivatives of orders
///   `m … 2m − 2` are 0 at both end knots (the natural conditions). The
///   spline is unique; it is found here by a banded solve for the
///   derivatives `1 … m − 1` at every knot (Hermite form).
/// - Outside `[x_0, x_{n−1}]`: the end polynomial of degree `m − 1`
///   (constant for degree 1, linear for 3, quadratic for 5, cubic for 7).
/// - The segment of `x` is the one with `x_k ≤ x < x_{k+1}` (as GCVSPL's
///   search), so for degree 1 `f'` at a knot is the right-hand slope and
///   at and beyond `x_{n−1}` it is 0.
///
/// Invariants (kept by [`Function::gcv_spline`]): `n ≥ 2m` knots (GCVSPL's
/// minimum), `x` strictly increasing, everything finite; `segments` has
/// `n + 1` rows of 8 coefficients in powers of `x − base`, lowest first:
/// row 0 the left extension (base `x_0`), row `k` (1 ≤ k < n) the
/// polynomial on `[x_{k−1}, x_k)` (base `x_{k−1}`), row `n` the right
/// extension (base `x_{n−1}`).
#[derive(Clone, Debug, PartialEq)]
pub struct GcvSpline {
    half_order: usize,
    x: Vec<f64>,
    y: Vec<f64>,
    segments: Vec<[f64; 8]>,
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
/// `{ simm_spline = { x = [x0, …], y = [y0, …] } }`,
/// `{ piecewise_linear = { x = […], y = […] } }`,
/// `{ gcv_spline = { degree = 5, x = […], y = […] } }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum Spec {
    Constant(f64),
    Linear([f64; 2]),
    Polynomial(Vec<f64>),
    Multiplier {
        scale: f64,
        function: Box<Spec>,
    },
    SimmSpline {
        x: Vec<f64>,
        y: Vec<f64>,
    },
    PiecewiseLinear {
        x: Vec<f64>,
        y: Vec<f64>,
    },
    GcvSpline {
        degree: usize,
        x: Vec<f64>,
        y: Vec<f64>,
    },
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
            Spec::PiecewiseLinear { x, y } => Function::piecewise_linear(x, y)?,
            Spec::GcvSpline { degree, x, y } => Function::gcv_spline(degree, x, y)?,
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

impl PiecewiseLinear {
    fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        let n = x.len();
        let mut b: Vec<f64> = (0..n - 1)
            .map(|i| (y[i + 1] - y[i]) / (x[i + 1] - x[i]).max(TINY_GAP))
            .collect();
        b.push(b[n - 2]);
        Self { x, y, b }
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
        let (x, y, b) = (&self.x, &self.y, &self.b);
        let last = x.len() - 1;
        if t < x[0] {
            return [y[0] + (t - x[0]) * b[0], b[0], 0.0];
        }
        if t > x[last] {
            return [y[last] + (t - x[last]) * b[last], b[last], 0.0];
        }
        for k in [0, last] {
            if (t - x[k]).abs() <= AT_END {
                return [y[k], b[k], 0.0];
            }
        }
        let k = bisect(x, t);
        [y[k] + (t - x[k]) * b[k], b[k], 0.0]
    }
}

/// `n!` for small `n`, exactly.
fn factorial(n: usize) -> f64 {
    (1..=n).map(|i| i as f64).product()
}

/// `k! / (k − j)!`, the factor of `t^{k−j}` in the `j`th derivative of
/// `t^k` (0 when `j > k`).
fn falling(k: usize, j: usize) -> f64 {
    if j > k {
        0.0
    } else {
        ((k - j + 1)..=k).map(|i| i as f64).product()
    }
}

/// A square system `A z = r` of `n` unknowns with `lo` sub- and `hi`
/// super-diagonals, solved by Gaussian elimination with partial pivoting
/// in band storage: row `i` keeps columns `i − lo ..= i + lo + hi` (room
/// for the fill the row exchanges bring).
struct Band {
    n: usize,
    lo: usize,
    hi: usize,
    a: Vec<f64>,
}

impl Band {
    fn new(n: usize, lo: usize, hi: usize) -> Self {
        Self {
            n,
            lo,
            hi,
            a: vec![0.0; n * (2 * lo + hi + 1)],
        }
    }

    /// Entry `(i, j)`, `j` within the row's storage.
    fn at(&mut self, i: usize, j: usize) -> &mut f64 {
        let w = 2 * self.lo + self.hi + 1;
        &mut self.a[i * w + j + self.lo - i]
    }

    /// `r` ← `A⁻¹ r`. `Err` when a pivot is 0 (a singular system).
    fn solve(mut self, r: &mut [f64]) -> Result<(), String> {
        let (n, lo, hi) = (self.n, self.lo, self.hi);
        for k in 0..n {
            let rows = k..(k + lo + 1).min(n);
            let p = rows
                .max_by(|&i, &j| self.at(i, k).abs().total_cmp(&self.at(j, k).abs()))
                .unwrap_or(k);
            let top = (k + lo + hi).min(n - 1);
            if *self.at(p, k) == 0.0 {
                return Err("singular system".into());
            }
            if p != k {
                for j in k..=top {
                    let (u, v) = (*self.at(k, j), *self.at(p, j));
                    *self.at(k, j) = v;
                    *self.at(p, j) = u;
                }
                r.swap(k, p);
            }
            let pivot = *self.at(k, k);
            for i in k + 1..(k + lo + 1).min(n) {
                let l = *self.at(i, k) / pivot;
                if l == 0.0 {
                    continue;
                }
                for j in k..=top {
                    let u = *self.at(k, j);
                    *self.at(i, j) -= l * u;
                }
                r[i] -= l * r[k];
            }
        }
        for k in (0..n).rev() {
            let top = (k + lo + hi).min(n - 1);
            let mut s = r[k];
            for j in k + 1..=top {
                s -= *self.at(k, j) * r[j];
            }
            r[k] = s / *self.at(k, k);
        }
        Ok(())
    }
}

impl GcvSpline {
    /// The natural spline of half order `m` (1 to 4) through `n ≥ 2m`
    /// checked knots.
    fn new(m: usize, x: Vec<f64>, y: Vec<f64>) -> Result<Self, String> {
        let n = x.len();
        let deg = 2 * m - 1;
        // On [x_i, x_i + h], g(s) = f(x_i + h s) = Σ a_k s^k, s ∈ [0, 1].
        // Lower coefficients from the data at s = 0:
        //   a_j = h^j f⁽ʲ⁾(x_i) / j!, j < m;
        // upper ones from the data at s = 1 (j < m):
        //   Σ_{k ≥ m} a_k k!/(k−j)! = h^j f⁽ʲ⁾(x_{i+1}) − Σ_{k < m} a_k k!/(k−j)!,
        // a fixed m×m system `upper`, inverted once.
        let mut inv = [[0.0; 4]; 4];
        {
            let mut a = [[0.0; 8]; 4];
            for j in 0..m {
                for k in 0..m {
                    a[j][k] = falling(m + k, j);
                }
                a[j][m + j] = 1.0;
            }
            // Gauss–Jordan with partial pivoting on [upper | I]
            for c in 0..m {
                let p = (c..m)
                    .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
                    .unwrap_or(c);
                a.swap(c, p);
                let d = a[c][c];
                for v in a[c].iter_mut() {
                    *v /= d;
                }
                for i in 0..m {
                    if i != c {
                        let l = a[i][c];
                        let row = a[c];
                        for (v, u) in a[i].iter_mut().zip(row) {
                            *v -= l * u;
                        }
                    }
                }
            }
            for j in 0..m {
                inv[j][..m].copy_from_slice(&a[j][m..2 * m]);
            }
        }
        // The unknowns: z_{i,j} = H^j f⁽ʲ⁾(x_i), j = 1 … m−1, at index
        // i(m−1) + j − 1, H the mean gap (for scale). `local(i, h)` maps
        // the data at both ends of interval i (value and z) to its a_k:
        // a = A v, v = [f(x_i), z_{i,1…}, f(x_{i+1}), z_{i+1,1…}].
        let big_h = (x[n - 1] - x[0]) / (n - 1) as f64;
        let local = |h: f64| -> [[f64; 8]; 8] {
            let r = h / big_h;
            // v entries in the s scale: h^j f⁽ʲ⁾ = r^j z_j
            let scale: Vec<f64> = (0..m).map(|j| r.powi(j as i32)).collect();
            let mut a = [[0.0; 8]; 8];
            for j in 0..m {
                a[j][j] = scale[j] / factorial(j);
            }
            for (u, inv_u) in inv.iter().enumerate().take(m) {
                for (j, &w) in inv_u.iter().enumerate().take(m) {
                    // row j of the right-hand side: r^j v_{m+j} − Σ_k falling(k, j) a_k
                    a[m + u][m + j] += w * scale[j];
                    for k in j..m {
                        a[m + u][k] -= w * falling(k, j) * scale[k] / factorial(k);
                    }
                }
            }
            a
        };
        // f⁽ʲ⁾ at s = 0 and s = 1 of an interval as rows over v, in units
        // H^j (so equations are O(1) for even gaps)
        let ends = |h: f64, at_one: bool, j: usize| -> [f64; 8] {
            let a = local(h);
            let mut row = [0.0; 8];
            let f = (big_h / h).powi(j as i32);
            for k in j..2 * m {
                let c = if at_one {
                    falling(k, j)
                } else if k == j {
                    factorial(j)
                } else {
                    0.0
                };
                if c != 0.0 {
                    for (q, v) in row.iter_mut().enumerate() {
                        *v += f * c * a[k][q];
                    }
                }
            }
            row
        };
        let u = m - 1;
        let mut z = vec![0.0; n * u];
        if u > 0 {
            let mut band = Band::new(n * u, 2 * u - 1, 2 * u - 1);
            // equation e (0 … m−2) at knot i is row i(m−1) + e, for the
            // derivative of order m + e: continuity inside, 0 at the ends
            let add =
                |band: &mut Band, z: &mut [f64], row: usize, seg: usize, w: [f64; 8], sign: f64| {
                    for (q, &c) in w.iter().enumerate().take(2 * m) {
                        let (knot, j) = (seg + q / m, q % m);
                        if j == 0 {
                            z[row] -= sign * c * y[knot];
                        } else {
                            *band.at(row, knot * u + j - 1) += sign * c;
                        }
                    }
                };
            for i in 0..n {
                for e in 0..u {
                    let row = i * u + e;
                    if i > 0 {
                        let w = ends(x[i] - x[i - 1], true, m + e);
                        add(&mut band, &mut z, row, i - 1, w, 1.0);
                    }
                    if i + 1 < n {
                        let w = ends(x[i + 1] - x[i], false, m + e);
                        add(&mut band, &mut z, row, i, w, -1.0);
                    }
                }
            }
            band.solve(&mut z)?;
        }
        // the pieces, in powers of (x − base) with physical units
        let data = |i: usize, j: usize| if j == 0 { y[i] } else { z[i * u + j - 1] };
        let mut segments = Vec::with_capacity(n + 1);
        let taylor = |i: usize| {
            let mut c = [0.0; 8];
            for (j, cj) in c.iter_mut().enumerate().take(m) {
                *cj = data(i, j) / (big_h.powi(j as i32) * factorial(j));
            }
            c
        };
        segments.push(taylor(0));
        for i in 0..n - 1 {
            let h = x[i + 1] - x[i];
            let a = local(h);
            let mut c = [0.0; 8];
            for (k, ck) in c.iter_mut().enumerate().take(deg + 1) {
                let s: f64 = (0..2 * m).map(|q| a[k][q] * data(i + q / m, q % m)).sum();
                *ck = s / h.powi(k as i32);
            }
            segments.push(c);
        }
        segments.push(taylor(n - 1));
        Ok(Self {
            half_order: m,
            x,
            y,
            segments,
        })
    }

    /// The degree `2m − 1` (1, 3, 5 or 7).
    pub fn degree(&self) -> usize {
        2 * self.half_order - 1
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
        let k = self.x.partition_point(|&v| v <= t);
        let base = self.x[k.saturating_sub(1)];
        let h = t - base;
        let (mut p, mut d1, mut d2) = (0.0, 0.0, 0.0);
        for &c in self.segments[k].iter().rev() {
            d2 = d2 * h + 2.0 * d1;
            d1 = d1 * h + p;
            p = p * h + c;
        }
        [p, d1, d2]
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

    /// OpenSim's `PiecewiseLinearFunction` through the knots `(x_i, y_i)`
    /// (see [`PiecewiseLinear`]).
    ///
    /// # Errors
    /// Fewer than 2 knots, lengths differ, a value is not finite, or `x`
    /// does not increase strictly.
    pub fn piecewise_linear(x: Vec<f64>, y: Vec<f64>) -> Result<Self, String> {
        knots("PiecewiseLinearFunction", &x, &y, 2)?;
        Ok(Self::PiecewiseLinear(PiecewiseLinear::new(x, y)))
    }

    /// OpenSim's `GCVSpline` of odd `degree` (1, 3, 5 or 7) with error
    /// variance 0: the interpolating natural spline (see [`GcvSpline`]).
    ///
    /// # Errors
    /// `degree` is not 1, 3, 5 or 7; fewer than `degree + 1` knots (GCVSPL's
    /// minimum); lengths differ, a value is not finite, or `x` does not
    /// increase strictly.
    pub fn gcv_spline(degree: usize, x: Vec<f64>, y: Vec<f64>) -> Result<Self, String> {
        if !matches!(degree, 1 | 3 | 5 | 7) {
            return Err(format!("GCVSpline: degree {degree}, expected 1, 3, 5 or 7"));
        }
        knots("GCVSpline", &x, &y, degree + 1)?;
        let s = GcvSpline::new(degree.div_ceil(2), x, y).map_err(|e| format!("GCVSpline: {e}"))?;
        Ok(Self::GcvSpline(s))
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
            Self::PiecewiseLinear(s) => s.eval(x),
            Self::GcvSpline(s) => s.eval(x),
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
            Self::Polynomial(_)
            | Self::SimmSpline(_)
            | Self::PiecewiseLinear(_)
            | Self::GcvSpline(_) => None,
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

    #[test]
    fn gcv_spline_reproduces_polynomials_below_its_half_order_everywhere() {
        // a natural spline of half order m reproduces degree < m exactly,
        // inside and in its extensions (degree m − 1)
        let x = vec![-1.0, -0.4, 0.3, 0.45, 1.2, 2.0, 2.1, 3.0, 3.7];
        for (degree, p) in [(3, [0.5, -2.0, 0.0, 0.0]), (5, [0.5, -2.0, 1.5, 0.0])] {
            let poly = |t: f64| {
                let v = p[0] + t * (p[1] + t * (p[2] + t * p[3]));
                let d1 = p[1] + t * (2.0 * p[2] + 3.0 * t * p[3]);
                [v, d1, 2.0 * p[2] + 6.0 * t * p[3]]
            };
            let y = x.iter().map(|&t| poly(t)[0]).collect();
            let f = Function::gcv_spline(degree, x.clone(), y).unwrap();
            for t in [-3.0, -1.0, -0.7, 0.3, 1.0, 2.05, 3.7, 5.0] {
                let (got, want) = (f.eval(t), poly(t));
                for k in 0..3 {
                    assert!(
                        close(got[k], want[k], 1e-11),
                        "{degree} {t} {k}: {got:?} {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn gcv_spline_natural_ends_and_degree_one() {
        let x = vec![0.0, 0.4, 1.0, 1.3, 2.0];
        let y = vec![0.0, 1.0, -1.0, 0.5, 2.0];
        let f = Function::gcv_spline(3, x.clone(), y.clone()).unwrap();
        for (i, (&t, &v)) in x.iter().zip(&y).enumerate() {
            assert!(close(f.eval(t)[0], v, 1e-14), "knot {i}");
        }
        // natural cubic: f'' = 0 at the ends, straight beyond
        assert!(f.eval(0.0)[2].abs() < 1e-13 && f.eval(2.0)[2].abs() < 1e-13);
        let [v, d1, _] = f.eval(2.0);
        let out = f.eval(3.0);
        assert!(close(out[0], v + d1, 1e-13) && close(out[1], d1, 1e-13));
        // degree 1: the broken line, constant outside, right-hand slopes
        let g = Function::gcv_spline(1, x, y).unwrap();
        assert_eq!(g.eval(0.2), [0.5, 2.5, 0.0]);
        assert_eq!(g.eval(0.4), [1.0, -1.0 / 0.3, 0.0]);
        assert_eq!(g.eval(-1.0), [0.0, 0.0, 0.0]);
        assert_eq!(g.eval(2.0), [2.0, 0.0, 0.0]);
    }

    #[test]
    fn gcv_spline_refuses_bad_degrees_and_too_few_knots() {
        let x = vec![0.0, 1.0, 2.0, 3.0];
        let e = Function::gcv_spline(4, x.clone(), x.clone()).unwrap_err();
        assert_eq!(e, "GCVSpline: degree 4, expected 1, 3, 5 or 7");
        let e = Function::gcv_spline(5, x.clone(), x.clone()).unwrap_err();
        assert_eq!(e, "GCVSpline: 4 knots, at least 6 needed");
        let e = Function::piecewise_linear(vec![0.0, 1.0], vec![f64::INFINITY, 0.0]).unwrap_err();
        assert_eq!(e, "PiecewiseLinearFunction y: inf is not a finite number");
        assert!(Function::gcv_spline(3, x.clone(), x)
            .unwrap()
            .as_linear()
            .is_none());
    }
}
