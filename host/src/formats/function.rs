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
///   spline is unique; it is found here in a B-spline basis (a banded
///   solve, see `GcvSpline::new`), not by GCVSPL's route (a smoothing
///   spline whose parameter is driven to 1e-15 relative), so the two agree
///   to rounding, not bit for bit.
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

/// The B-splines of order `k` on the knot sequence `t`, at `x` in the
/// non-empty interval `t[mu] ≤ x ≤ t[mu + 1]`: row `d` of the result holds
/// the `d`th derivative (`d < k`) of the `k` splines `B_{mu−k+1} … B_mu`
/// that are not zero there (Cox–de Boor recurrence for the values of every
/// order, then the derivative's map from order `o` to `o − 1` on the
/// coefficients: `c'_i = (o − 1)(c_i − c_{i−1}) / (t_{i+o−1} − t_i)`).
fn bsplines(t: &[f64], k: usize, mu: usize, x: f64) -> [[f64; 8]; 8] {
    // vals[o][q]: B_{mu−o+1+q} of order o (1-based o, q < o)
    let mut vals = [[0.0; 8]; 9];
    vals[1][0] = 1.0;
    for o in 1..k {
        // order o + 1 from order o: B_{i,o+1} = w_i B_{i,o} + (1 − w_{i+1}) B_{i+1,o}
        for q in 0..=o {
            let i = mu + q - o; // global index of the new spline
            let mut v = 0.0;
            if q >= 1 {
                // B_{i,o} is active: local index q − 1 at order o
                v += (x - t[i]) / (t[i + o] - t[i]) * vals[o][q - 1];
            }
            if q < o {
                v += (t[i + o + 1] - x) / (t[i + o + 1] - t[i + 1]) * vals[o][q];
            }
            vals[o + 1][q] = v;
        }
    }
    let mut out = [[0.0; 8]; 8];
    for q in 0..k {
        // the unit coefficient of B_{mu−k+1+q}, differentiated d times
        let mut c = [0.0; 8];
        c[q] = 1.0;
        for d in 0..k {
            let o = k - d;
            out[d][q] = (0..o).map(|j| c[j] * vals[o][j]).sum();
            if o == 1 {
                break;
            }
            // order o (indices mu−o+1+j) to order o − 1 (mu−o+2+j)
            let mut next = [0.0; 8];
            for (j, n) in next.iter_mut().enumerate().take(o - 1) {
                let i = mu + 2 + j - o;
                *n = (o - 1) as f64 * (c[j + 1] - c[j]) / (t[i + o - 1] - t[i]);
            }
            c = next;
        }
    }
    out
}

impl GcvSpline {
    /// The natural spline of half order `m` (1 to 4) through `n ≥ 2m`
    /// checked knots.
    ///
    /// Solved in the B-spline basis of order `k = 2m` on the knots with
    /// `x_0` and `x_{n−1}` repeated `k` times (`n − 2 + k` coefficients):
    /// `n` interpolation rows and `m − 1` natural rows at each end (scaled
    /// by the end gap to the derivative's order), a banded system solved
    /// by Gaussian elimination with partial pivoting; the pieces are then
    /// the Taylor coefficients at each interval's left knot.
    fn new(m: usize, x: Vec<f64>, y: Vec<f64>) -> Result<Self, String> {
        let n = x.len();
        let k = 2 * m;
        let count = n - 2 + k;
        let mut t = vec![x[0]; k];
        t.extend_from_slice(&x[1..n - 1]);
        t.extend(std::iter::repeat_n(x[n - 1], k));
        // the interval of data interval i (x_i to x_{i+1}) in t
        let mu = |i: usize| k - 1 + i;
        // rows in order of their first column: interpolation at x_0, the
        // left natural rows, the interior interpolations, the right
        // natural rows, interpolation at x_{n−1}
        let mut rows: Vec<(usize, [f64; 8], f64)> = Vec::with_capacity(count);
        let (h0, hl) = (x[1] - x[0], x[n - 1] - x[n - 2]);
        let left = bsplines(&t, k, mu(0), x[0]);
        rows.push((0, left[0], y[0]));
        for d in m..k - 1 {
            let s = h0.powi(d as i32);
            rows.push((0, left[d].map(|v| v * s), 0.0));
        }
        for i in 1..n - 1 {
            rows.push((mu(i) + 1 - k, bsplines(&t, k, mu(i), x[i])[0], y[i]));
        }
        let right = bsplines(&t, k, mu(n - 2), x[n - 1]);
        for d in m..k - 1 {
            let s = hl.powi(d as i32);
            rows.push((count - k, right[d].map(|v| v * s), 0.0));
        }
        rows.push((count - k, right[0], y[n - 1]));
        let (mut lo, mut hi) = (0, 0);
        for (r, (first, _, _)) in rows.iter().enumerate() {
            lo = lo.max(r.saturating_sub(*first));
            hi = hi.max((first + k - 1).saturating_sub(r));
        }
        let mut band = Band::new(count, lo, hi);
        let mut alpha: Vec<f64> = rows.iter().map(|(_, _, v)| *v).collect();
        for (r, (first, w, _)) in rows.iter().enumerate() {
            for (q, &v) in w.iter().enumerate().take(k) {
                if v != 0.0 {
                    *band.at(r, first + q) = v;
                }
            }
        }
        band.solve(&mut alpha)?;
        // Taylor coefficients f⁽ᵈ⁾(x_i)/d! of each interval, from the right
        let piece = |i: usize, at: f64| {
            let b = bsplines(&t, k, mu(i), at);
            let first = mu(i) + 1 - k;
            let mut c = [0.0; 8];
            for (d, cd) in c.iter_mut().enumerate().take(k) {
                let s: f64 = (0..k).map(|q| b[d][q] * alpha[first + q]).sum();
                *cd = s / factorial(d);
            }
            c
        };
        let truncate = |mut c: [f64; 8]| {
            c[m..].fill(0.0);
            c
        };
        let mut segments = Vec::with_capacity(n + 1);
        let pieces: Vec<[f64; 8]> = (0..n - 1).map(|i| piece(i, x[i])).collect();
        segments.push(truncate(pieces[0]));
        segments.extend_from_slice(&pieces);
        segments.push(truncate(piece(n - 2, x[n - 1])));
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
    /// coefficients (a constant has slope 0). The splines are `None` even
    /// when straight (2 knots, or knots on a line): their value at a knot
    /// is that knot's `y` exactly, which `slope · x + intercept` need not
    /// round to.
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
        let e =
            toml::from_str::<W>("f = { simm_spline = { x = [0.0, 1.0], y = [1.0, 2.0], z = 1 } }")
                .err()
                .unwrap();
        assert!(e.to_string().contains("unexpected keys in table: z"), "{e}");
        let w: W = toml::from_str(
            "f = { gcv_spline = { degree = 5, x = [0, 1, 2, 3, 4, 5.0], y = [0, 1, 4, 9, 16, 25.0] } }",
        )
        .unwrap();
        assert!(close(w.f.eval(6.0)[0], 36.0, 1e-12));
        let w: W = toml::from_str("f = { piecewise_linear = { x = [0.0, 2.0], y = [1.0, 2.0] } }")
            .unwrap();
        assert_eq!(w.f.eval(1.0), [1.5, 0.5, 0.0]);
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

    #[test]
    fn splines_give_nan_for_nan_without_panicking() {
        let (x, y) = (vec![0.0, 1.0, 2.5, 3.0], vec![1.0, 0.0, 2.0, 1.0]);
        for f in [
            Function::simm_spline(x.clone(), y.clone()).unwrap(),
            Function::piecewise_linear(x.clone(), y.clone()).unwrap(),
            Function::gcv_spline(3, x, y).unwrap(),
        ] {
            assert!(f.eval(f64::NAN)[0].is_nan(), "{f:?}");
        }
    }
}
