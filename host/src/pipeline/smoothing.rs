//! Smoothing and differentiation of sampled coordinates: a 3rd-order
//! Butterworth low-pass applied forward and backward (zero phase, as
//! OpenSim's and scipy's `filtfilt`), and first and second derivatives by
//! three-point finite differences valid on uneven sampling.
//!
//! Two forms of the same computation: over a series in memory
//! ([`smooth_and_differentiate`], the reference, checked against scipy),
//! and over a recording of any length on spools ([`SmoothedStream`]:
//! [`filtfilt_spool`] and [`Differentiator`]), which gives the same values
//! to the bit in memory that does not grow with the recording. OpenSim's
//! way of differentiating, the natural quintic spline
//! ([`quintic_spline_derivatives`], [`Derivatives::QuinticSpline`]), is a
//! global solve over the series in memory.

use std::fmt;
use std::io;

use crate::formats::spool::{Cursor, Direction, Spool, Storage};

/// Coefficients of a 3rd-order IIR filter
/// `H(z) = (b0 + b1 z⁻¹ + b2 z⁻² + b3 z⁻³) / (a0 + a1 z⁻¹ + a2 z⁻² + a3 z⁻³)`
/// with `a[0] = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coeffs {
    /// Numerator (feed-forward) coefficients `b0..b3`.
    pub b: [f64; 4],
    /// Denominator (feedback) coefficients `a0..a3`, `a0 = 1`.
    pub a: [f64; 4],
}

impl Coeffs {
    /// The magnitude response `|H(e^{jω})|` at the normalized angular
    /// frequency `omega = 2π f / f_s` (radians per sample).
    pub fn magnitude(&self, omega: f64) -> f64 {
        let eval = |c: &[f64; 4]| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, ck) in c.iter().enumerate() {
                let w = omega * k as f64;
                re += ck * w.cos();
                im -= ck * w.sin();
            }
            re.hypot(im)
        };
        eval(&self.b) / eval(&self.a)
    }
}

/// The 3rd-order digital Butterworth low-pass with cut-off `cutoff_hz` at
/// sampling rate `sample_hz`, by the bilinear transform with frequency
/// pre-warping (the same filter as `scipy.signal.butter(3, fc / (fs/2))`).
///
/// With the pre-warped cut-off `K = tan(π f_c / f_s)`, the analog prototype
/// `1 / (s³ + 2s² + 2s + 1)` under `s = (1/K)(1 − z⁻¹)/(1 + z⁻¹)` becomes
///
/// ```text
/// b = K³ [1, 3, 3, 1] / d0
/// a = [d0, d1, d2, d3] / d0,   d0 =  1 + 2K + 2K² +  K³
///                              d1 = -3 - 2K + 2K² + 3K³
///                              d2 =  3 - 2K - 2K² + 3K³
///                              d3 = -1 + 2K - 2K² +  K³
/// ```
///
/// so that the gain is exactly 1 at DC and `1/√2` at `f_c`.
///
/// # Panics
///
/// If the cut-off is not in `(0, sample_hz / 2)` (or either is not finite).
pub fn butterworth3_lowpass(cutoff_hz: f64, sample_hz: f64) -> Coeffs {
    assert!(
        cutoff_hz.is_finite()
            && sample_hz.is_finite()
            && cutoff_hz > 0.0
            && cutoff_hz < 0.5 * sample_hz,
        "cut-off {cutoff_hz} Hz must lie strictly between 0 and the Nyquist frequency {} Hz",
        0.5 * sample_hz
    );
    let k = (std::f64::consts::PI * cutoff_hz / sample_hz).tan();
    let (k2, k3) = (k * k, k * k * k);
    let d0 = 1.0 + 2.0 * k + 2.0 * k2 + k3;
    let d1 = -3.0 - 2.0 * k + 2.0 * k2 + 3.0 * k3;
    let d2 = 3.0 - 2.0 * k - 2.0 * k2 + 3.0 * k3;
    let d3 = -1.0 + 2.0 * k - 2.0 * k2 + k3;
    let g = k3 / d0;
    Coeffs {
        b: [g, 3.0 * g, 3.0 * g, g],
        a: [1.0, d1 / d0, d2 / d0, d3 / d0],
    }
}

/// The steady-state initial conditions of the transposed direct form II for
/// a unit step (scipy's `lfilter_zi`): with the DC gain `G = Σb / Σa`,
/// `z2 = b3 − a3 G`, `z1 = b2 − a2 G + z2`, `z0 = b1 − a1 G + z1`.
fn lfilter_zi(c: &Coeffs) -> [f64; 3] {
    let (b, a) = (&c.b, &c.a);
    let g = b.iter().sum::<f64>() / a.iter().sum::<f64>();
    let z2 = b[3] - a[3] * g;
    let z1 = b[2] - a[2] * g + z2;
    let z0 = b[1] - a[1] * g + z1;
    [z0, z1, z2]
}

/// One channel of the filter in transposed direct form II (as scipy's
/// `lfilter`): its coefficients and its three delays.
#[derive(Clone, Copy, Debug)]
struct Iir3 {
    c: Coeffs,
    z: [f64; 3],
}

impl Iir3 {
    /// At rest for a constant input `v` (the state `lfilter_zi · v`).
    fn at_rest(c: &Coeffs, v: f64) -> Iir3 {
        let zi = lfilter_zi(c);
        Iir3 {
            c: *c,
            z: [zi[0] * v, zi[1] * v, zi[2] * v],
        }
    }

    /// Filters one sample.
    fn step(&mut self, xn: f64) -> f64 {
        let (b, a, z) = (&self.c.b, &self.c.a, &mut self.z);
        let y = b[0] * xn + z[0];
        z[0] = b[1] * xn - a[1] * y + z[1];
        z[1] = b[2] * xn - a[2] * y + z[2];
        z[2] = b[3] * xn - a[3] * y;
        y
    }
}

/// Filters `x` from rest at the constant input `v` (see [`Iir3::at_rest`]).
fn lfilter(c: &Coeffs, x: impl Iterator<Item = f64>, v: f64) -> Vec<f64> {
    let mut f = Iir3::at_rest(c, v);
    x.map(|xn| f.step(xn)).collect()
}

/// Zero-phase filtering: `x` filtered forward, then the result filtered
/// backward, so the phase cancels and the magnitude response is `|H|²`
/// (for the Butterworth: −6 dB at the cut-off). The same as
/// `scipy.signal.filtfilt(b, a, x, padtype='odd', padlen=p)`:
///
/// * the signal is extended at both ends by `p = min(3·(order+1), n−1) =
///   min(12, n−1)` samples of odd reflection, `2·x[0] − x[p−i]` before
///   (`i = 0..p`) and `2·x[n−1] − x[n−2−i]` after, which keeps the value
///   and the slope continuous at the ends;
/// * each pass starts from the filter's steady state for a constant input
///   equal to the first sample of what it filters (`lfilter_zi` times that
///   sample), so there is no start-up transient and a constant signal comes
///   out constant (to rounding);
/// * the extension is cut off again, so the result has `n` samples.
///
/// An empty signal gives an empty result.
pub fn filtfilt(x: &[f64], c: &Coeffs) -> Vec<f64> {
    filtfilt_padded(x, c, 3 * 4)
}

/// [`filtfilt`] with `pad` samples of odd extension at each end (at most
/// `n − 1`; `scipy.signal.filtfilt(…, padtype='odd', padlen=pad)`).
pub fn filtfilt_padded(x: &[f64], c: &Coeffs, pad: usize) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let pad = pad.min(n - 1);
    filtfilt_extended(x, c, pad).drain(pad..pad + n).collect()
}

/// [`filtfilt_padded`] returning the whole filtered extension: `pad`
/// filtered padding samples, the `n` filtered samples, `pad` more
/// (`pad <= n − 1`, `n >= 1`).
fn filtfilt_extended(x: &[f64], c: &Coeffs, pad: usize) -> Vec<f64> {
    let n = x.len();
    let (first, last) = (x[0], x[n - 1]);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((0..pad).map(|i| 2.0 * first - x[pad - i]));
    ext.extend_from_slice(x);
    ext.extend((0..pad).map(|i| 2.0 * last - x[n - 2 - i]));
    let fwd = lfilter(c, ext.iter().copied(), ext[0]);
    let y0 = fwd[fwd.len() - 1];
    let mut back = lfilter(c, fwd.iter().rev().copied(), y0);
    back.reverse();
    back
}

/// [`filtfilt_padded`] of every column `skip..` of the records of `raw`
/// (one record per sample, in order), on spools instead of in memory, and
/// bit for bit the same result: the same operations on the same values in
/// the same order, only the storage differs. With `n` samples and `p =
/// min(pad, n − 1)`:
///
/// 1. *forward*: each column's filter starts at rest at the first value of
///    the odd extension and runs over the start extension `2·x[0] − x[j]`
///    (`j = p, …, 1`: records read backwards), the samples, and the end
///    extension `2·x[n−1] − x[j]` (`j = n−2, …, n−1−p`, backwards); the
///    `n + p` outputs from the first sample on go to a spool (those of the
///    start extension only feed the filter's state: the backward pass
///    would reach them after the samples, and they are cut off);
/// 2. *backward*: from rest at the last forward output, over that spool
///    backwards; the outputs of the `n` samples go to the spool returned.
///
/// The result is therefore in **reverse order**: its record `r` is sample
/// `n − 1 − r` (read it with a [`Direction::Backward`] cursor). Memory: one
/// block per cursor whatever `n`; storage: `2n + p` records of `width −
/// skip` values besides `raw`.
///
/// # Errors
/// Reading or writing a spool failed.
pub fn filtfilt_spool(
    raw: &mut Spool,
    skip: usize,
    c: &Coeffs,
    pad: usize,
    storage: Storage,
) -> io::Result<Spool> {
    let w = raw.width() - skip;
    let n = raw.len();
    let mut out = Spool::new(w, storage)?;
    if n == 0 {
        return Ok(out);
    }
    let pad = pad.min(n - 1);
    let record = |raw: &mut Spool, i: usize| -> io::Result<Vec<f64>> {
        let mut cur = raw.cursor(i..i + 1, Direction::Forward);
        let r = cur.next(raw)?.map(|r| r[skip..].to_vec());
        r.ok_or_else(|| io::Error::other("spool shorter than its length"))
    };
    let (first, last) = (record(raw, 0)?, record(raw, n - 1)?);
    let start = if pad > 0 {
        let xp = record(raw, pad)?;
        (0..w).map(|j| 2.0 * first[j] - xp[j]).collect()
    } else {
        first.clone()
    };
    let mut f: Vec<Iir3> = start.iter().map(|&v| Iir3::at_rest(c, v)).collect();
    let mut fwd = Spool::new(w, storage)?;
    let mut y = vec![0.0; w];
    // the start extension: samples pad, …, 1
    let mut cur = raw.cursor(1..pad + 1, Direction::Backward);
    while let Some(r) = cur.next(raw)? {
        for j in 0..w {
            f[j].step(2.0 * first[j] - r[skip + j]);
        }
    }
    // the samples
    let mut cur = raw.cursor(0..n, Direction::Forward);
    while let Some(r) = cur.next(raw)? {
        for j in 0..w {
            y[j] = f[j].step(r[skip + j]);
        }
        fwd.push(&y)?;
    }
    // the end extension: samples n − 2, …, n − 1 − pad
    let mut cur = raw.cursor(n - 1 - pad..n - 1, Direction::Backward);
    while let Some(r) = cur.next(raw)? {
        for j in 0..w {
            y[j] = f[j].step(2.0 * last[j] - r[skip + j]);
        }
        fwd.push(&y)?;
    }
    // backwards from the last forward output; y holds it
    let mut b: Vec<Iir3> = y.iter().map(|&v| Iir3::at_rest(c, v)).collect();
    let total = fwd.len();
    let mut cur = fwd.cursor(0..total, Direction::Backward);
    let mut e = total;
    while let Some(r) = cur.next(&mut fwd)? {
        e -= 1;
        for j in 0..w {
            y[j] = b[j].step(r[j]);
        }
        if e < n {
            out.push(&y)?;
        }
    }
    Ok(out)
}

/// The odd extension [`smooth_and_differentiate`] gives a series of `n`
/// samples at each end: `max(12, n/2)`, at most `n − 1`.
pub fn smoothing_pad(n: usize) -> usize {
    (n / 2).max(12).min(n.saturating_sub(1))
}

/// The sampling checks of [`smooth_and_differentiate`] when it filters,
/// for a series known by its first and last times and its length: every
/// step must be within 1 % of the mean step, whose inverse is the
/// sampling rate, and the cut-off below its Nyquist frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformSampling {
    /// `(t[n−1] − t[0]) / (n − 1)`, s.
    pub mean_step: f64,
}

impl UniformSampling {
    /// For `n >= 2` samples from `first` to `last` (s).
    pub fn new(first: f64, last: f64, n: usize) -> UniformSampling {
        UniformSampling {
            mean_step: (last - first) / (n - 1) as f64,
        }
    }

    /// Checks the step from `time[index]` to `time[index + 1]` (s).
    ///
    /// # Errors
    /// [`SmoothingError::UnevenSampling`] if it is more than 1 % off the
    /// mean.
    pub fn check_step(&self, index: usize, step: f64) -> Result<(), SmoothingError> {
        if (step - self.mean_step).abs() > 0.01 * self.mean_step {
            return Err(SmoothingError::UnevenSampling {
                index,
                step,
                mean_step: self.mean_step,
            });
        }
        Ok(())
    }

    /// The filter for `cutoff_hz` at the mean sampling rate.
    ///
    /// # Errors
    /// [`SmoothingError::InvalidCutoff`] unless `0 < cutoff_hz < f_s/2`.
    pub fn lowpass(&self, cutoff_hz: f64) -> Result<Coeffs, SmoothingError> {
        let fs = 1.0 / self.mean_step;
        if !(cutoff_hz > 0.0 && cutoff_hz < 0.5 * fs && cutoff_hz.is_finite()) {
            return Err(SmoothingError::InvalidCutoff {
                cutoff_hz,
                nyquist_hz: 0.5 * fs,
            });
        }
        Ok(butterworth3_lowpass(cutoff_hz, fs))
    }
}

/// Weights of the derivatives of orders 0, 1, 2 at `z` of the polynomial
/// interpolating on `nodes` (Fornberg 1988); `w[k][j]` weighs node `j` for
/// derivative `k`. Up to four nodes.
fn fd_weights(z: f64, nodes: &[f64]) -> [[f64; 4]; 3] {
    let mut c = [[0.0f64; 4]; 3];
    let n = nodes.len().min(4);
    if n == 0 {
        return c;
    }
    c[0][0] = 1.0;
    let mut c1 = 1.0;
    let mut c4 = nodes[0] - z;
    for i in 1..n {
        let mn = i.min(2);
        let mut c2 = 1.0;
        let c5 = c4;
        c4 = nodes[i] - z;
        for j in 0..i {
            let c3 = nodes[i] - nodes[j];
            c2 *= c3;
            if j == i - 1 {
                for k in (1..=mn).rev() {
                    c[k][i] = c1 * (k as f64 * c[k - 1][i - 1] - c5 * c[k][i - 1]) / c2;
                }
                c[0][i] = -c1 * c5 * c[0][i - 1] / c2;
            }
            for k in (1..=mn).rev() {
                c[k][j] = (c4 * c[k][j] - k as f64 * c[k - 1][j]) / c3;
            }
            c[0][j] = c4 * c[0][j] / c3;
        }
        c1 = c2;
    }
    c
}

/// Applies derivative `order` weights on the stencil starting at `start`.
fn apply(time: &[f64], x: &[f64], at: usize, start: usize, len: usize, order: usize) -> f64 {
    let w = fd_weights(time[at], &time[start..start + len]);
    (0..len).map(|j| w[order][j] * x[start + j]).sum()
}

/// First and second derivatives of `x(time)` by finite differences that are
/// valid for uneven spacing.
///
/// Inside, with `h1 = t[i] − t[i−1]` and `h2 = t[i+1] − t[i]`, the
/// three-point formulas (exact for quadratics, second order accurate for
/// the first derivative, and for the second when the spacing is even):
///
/// ```text
/// x'  = −h2/(h1(h1+h2)) x[i−1] + (h2−h1)/(h1 h2) x[i] + h1/(h2(h1+h2)) x[i+1]
/// x'' = 2 ( x[i−1]/(h1(h1+h2)) − x[i]/(h1 h2) + x[i+1]/(h2(h1+h2)) )
/// ```
///
/// At each end, one-sided second-order formulas: the first derivative from
/// the three end samples, the second from the four end samples (three if
/// there are only three). The weights are computed by Fornberg's algorithm,
/// which gives exactly these formulas. Two samples give the slope and a
/// zero second derivative; one sample gives zeros.
///
/// `time` must be strictly increasing.
///
/// # Panics
///
/// If `time` and `x` differ in length.
pub fn derivatives(time: &[f64], x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    assert_eq!(time.len(), x.len(), "time and values differ in length");
    let n = x.len();
    match n {
        0 => return (Vec::new(), Vec::new()),
        1 => return (vec![0.0], vec![0.0]),
        2 => {
            let s = (x[1] - x[0]) / (time[1] - time[0]);
            return (vec![s; 2], vec![0.0; 2]);
        }
        _ => {}
    }
    (0..n).map(|i| derivatives_at(time, x, 0, n, i)).unzip()
}

/// The samples `lo..hi` that [`derivatives`] uses at sample `i` of `n`
/// (`n >= 3`): `i − 1..i + 2` inside, the first three or four at the start
/// and the last three or four at the end.
fn stencil(n: usize, i: usize) -> (usize, usize) {
    let end2 = n.min(4);
    if i == 0 {
        (0, end2)
    } else if i == n - 1 {
        (n - end2, n)
    } else {
        (i - 1, i + 2)
    }
}

/// Velocity and acceleration at sample `i` of a series of `n` samples, as
/// [`derivatives`] gives them, from a window of it: `time[j]` and `x[j]`
/// are sample `offset + j`, and the window must hold the samples the
/// formula at `i` uses (all of them for `n < 3`, else [`stencil`]).
fn derivatives_at(time: &[f64], x: &[f64], offset: usize, n: usize, i: usize) -> (f64, f64) {
    match n {
        0 | 1 => return (0.0, 0.0),
        2 => return ((x[1] - x[0]) / (time[1] - time[0]), 0.0),
        _ => {}
    }
    let at = i - offset;
    if i == 0 || i == n - 1 {
        let end2 = n.min(4);
        let (v0, a0) = if i == 0 { (0, 0) } else { (n - 3, n - end2) };
        (
            apply(time, x, at, v0 - offset, 3, 1),
            apply(time, x, at, a0 - offset, end2, 2),
        )
    } else {
        let w = fd_weights(time[at], &time[at - 1..at + 2]);
        (
            (0..3).map(|j| w[1][j] * x[at - 1 + j]).sum(),
            (0..3).map(|j| w[2][j] * x[at - 1 + j]).sum(),
        )
    }
}

/// Samples that must be seen around one being differentiated: the widest
/// [`stencil`] is four samples, plus the newest.
const WINDOW: usize = 5;

/// [`derivatives`] of several columns sample by sample, from samples given
/// in order, bit for bit the same values, holding at most five samples:
/// give samples with [`Differentiator::give`] until
/// [`Differentiator::wanted`] are in, then [`Differentiator::take`] the
/// next sample's position, velocity and acceleration.
pub struct Differentiator {
    n: usize,
    /// Recording index of the window's first sample.
    offset: usize,
    time: Vec<f64>,
    /// Per column, the window's values.
    cols: Vec<Vec<f64>>,
    /// The next sample to differentiate.
    next: usize,
}

impl Differentiator {
    /// For a series of `n` samples of `width` columns.
    pub fn new(n: usize, width: usize) -> Differentiator {
        Differentiator {
            n,
            offset: 0,
            time: Vec::with_capacity(WINDOW),
            cols: vec![Vec::with_capacity(WINDOW); width],
            next: 0,
        }
    }

    /// Samples given so far.
    pub fn given(&self) -> usize {
        self.offset + self.time.len()
    }

    /// How many samples must have been given before the next one can be
    /// taken; `None` once all `n` have been taken.
    pub fn wanted(&self) -> Option<usize> {
        match (self.next, self.n) {
            (i, n) if i >= n => None,
            (_, n) if n < 3 => Some(n),
            (i, n) => Some(stencil(n, i).1),
        }
    }

    /// Gives the next sample: its time (s) and one value per column.
    pub fn give(&mut self, time: f64, x: &[f64]) {
        debug_assert_eq!(x.len(), self.cols.len());
        if self.time.len() == WINDOW && self.n >= 3 {
            self.time.remove(0);
            for c in &mut self.cols {
                c.remove(0);
            }
            self.offset += 1;
        }
        self.time.push(time);
        for (c, v) in self.cols.iter_mut().zip(x) {
            c.push(*v);
        }
    }

    /// The next sample's time (s), with its values, velocities and
    /// accelerations written to `q`, `qd`, `qdd` (one per column); `None`
    /// if [`Differentiator::wanted`] samples are not in yet, or all have
    /// been taken.
    pub fn take(&mut self, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> Option<f64> {
        let i = self.next;
        if self.given() < self.wanted()? {
            return None;
        }
        let at = i - self.offset;
        for (c, x) in self.cols.iter().enumerate() {
            q[c] = x[at];
            (qd[c], qdd[c]) = derivatives_at(&self.time, x, self.offset, self.n, i);
        }
        self.next += 1;
        Some(self.time[at])
    }
}

/// The positions, velocities and accelerations of a recording's columns,
/// sample by sample, from a spool of its raw samples: what
/// [`smooth_and_differentiate`] gives each column (bit for bit), in
/// memory that does not grow with the recording (the filtered series is
/// spooled, see [`filtfilt_spool`]; the derivatives need five samples, see
/// [`Differentiator`]). The sampling checks are the caller's (see
/// [`UniformSampling`]).
pub struct SmoothedStream {
    raw: Spool,
    /// The filtered positions, last sample first; `None`: unfiltered.
    filtered: Option<Spool>,
    times: Cursor,
    positions: Cursor,
    diff: Differentiator,
    x: Vec<f64>,
}

impl SmoothedStream {
    /// `raw` holds one record per sample, `[t, x_0, …, x_{w−1}]` (s, then
    /// the columns' values), in order; `filter` is the low-pass and the odd
    /// extension at each end (see [`filtfilt_padded`]), or `None` to
    /// differentiate the raw values.
    ///
    /// # Errors
    /// Reading or writing a spool failed.
    pub fn new(
        mut raw: Spool,
        filter: Option<(&Coeffs, usize)>,
        storage: Storage,
    ) -> io::Result<SmoothedStream> {
        let n = raw.len();
        let w = raw.width().saturating_sub(1);
        let filtered = match filter {
            Some((c, pad)) => Some(filtfilt_spool(&mut raw, 1, c, pad, storage)?),
            None => None,
        };
        let positions = match &filtered {
            Some(f) => f.cursor(0..n, Direction::Backward),
            None => raw.cursor(0..n, Direction::Forward),
        };
        Ok(SmoothedStream {
            times: raw.cursor(0..n, Direction::Forward),
            raw,
            filtered,
            positions,
            diff: Differentiator::new(n, w),
            x: vec![0.0; w],
        })
    }

    /// Samples in the recording.
    pub fn len(&self) -> usize {
        self.raw.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }

    /// The next sample's time (s), with each column's position, velocity
    /// and acceleration in `q`, `qd`, `qdd`; `None` after the last.
    ///
    /// # Errors
    /// Reading a spool failed.
    pub fn next(
        &mut self,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> io::Result<Option<f64>> {
        let Some(wanted) = self.diff.wanted() else {
            return Ok(None);
        };
        while self.diff.given() < wanted {
            let missing = || io::Error::other("spool shorter than its length");
            let t = self.times.next(&mut self.raw)?.ok_or_else(missing)?[0];
            match &mut self.filtered {
                Some(f) => {
                    let p = self.positions.next(f)?.ok_or_else(missing)?;
                    self.x.copy_from_slice(p);
                }
                None => {
                    let p = self.positions.next(&mut self.raw)?.ok_or_else(missing)?;
                    self.x.copy_from_slice(&p[1..]);
                }
            }
            self.diff.give(t, &self.x);
        }
        Ok(self.diff.take(q, qd, qdd))
    }
}

/// How [`smooth_and_differentiate_with`] takes the derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Derivatives {
    /// Three-point finite differences ([`derivatives`]). The default.
    #[default]
    Differences,
    /// Derivatives of the interpolating natural quintic spline through the
    /// samples ([`quintic_spline_derivatives`]), as OpenSim's tools take
    /// them (`GCVSplineSet(5, …)` with zero error variance); after
    /// filtering, the spline runs over the filtered series including its
    /// padding, as OpenSim's runs over its padded storage.
    QuinticSpline,
}

/// First and second derivatives at the knots of the natural quintic spline
/// that interpolates `(time[i], x[i])`: piecewise quintic, `C⁴`, with the
/// third and fourth derivatives zero at both ends (the minimizer of the
/// integral of the squared third derivative, which is what Woltring's
/// GCVSPL gives for zero smoothing). The unknowns are the first and second
/// derivatives at every knot; continuity of the third and fourth
/// derivatives at the interior knots and the end conditions give a
/// block-tridiagonal system with 2 × 2 blocks, solved by block elimination
/// in time scaled by the mean step. Cost `O(n)`.
///
/// `time` must be strictly increasing; with fewer than three samples (or a
/// singular block) [`derivatives`] is returned.
pub fn quintic_spline_derivatives(time: &[f64], x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    use nalgebra::{Matrix2, Vector2};
    let n = x.len();
    if n < 3 || time.len() != n {
        return derivatives(time, x);
    }
    let hbar = (time[n - 1] - time[0]) / (n - 1) as f64;
    // On interval i (scaled step h), with d = h x', s = h² x'' at its ends,
    // A = Δy − d0 − s0/2, B = d1 − d0 − s0, C = s1 − s0, the quintic's
    // third derivative is (60A − 24B + 3C)/h³ at its start and
    // (60A − 36B + 9C)/h³ at its end, its fourth (−360A + 168B − 24C)/h⁴ and
    // (360A − 192B + 36C)/h⁴. `combo` gives αA + βB + γC over h^p as
    // (coefficients of (x'_i, x''_i), of (x'_{i+1}, x''_{i+1}), constant).
    let combo = |i: usize, al: f64, be: f64, ga: f64, p: i32| {
        let h = (time[i + 1] - time[i]) / hbar;
        let dy = x[i + 1] - x[i];
        let a = [-h, -0.5 * h * h, 0.0, 0.0];
        let b = [-h, -h * h, h, 0.0];
        let c = [0.0, -h * h, 0.0, h * h];
        let s = h.powi(-p);
        let k: [f64; 4] = core::array::from_fn(|j| s * (al * a[j] + be * b[j] + ga * c[j]));
        ([k[0], k[1]], [k[2], k[3]], s * al * dy)
    };
    const START3: (f64, f64, f64, i32) = (60.0, -24.0, 3.0, 3);
    const START4: (f64, f64, f64, i32) = (-360.0, 168.0, -24.0, 4);
    const END3: (f64, f64, f64, i32) = (60.0, -36.0, 9.0, 3);
    const END4: (f64, f64, f64, i32) = (360.0, -192.0, 36.0, 4);
    // block row i: L u_{i-1} + D u_i + U u_{i+1} = r, u = (x', x'')
    let mut lo = vec![Matrix2::<f64>::zeros(); n];
    let mut di = vec![Matrix2::<f64>::zeros(); n];
    let mut up = vec![Matrix2::<f64>::zeros(); n];
    let mut rhs = vec![Vector2::<f64>::zeros(); n];
    let add = |m: &mut Matrix2<f64>, row: usize, k: [f64; 2], sign: f64| {
        m[(row, 0)] += sign * k[0];
        m[(row, 1)] += sign * k[1];
    };
    for (row, (al, be, ga, p)) in [START3, START4].into_iter().enumerate() {
        // third and fourth derivatives zero at the first knot
        let (ka, kb, k) = combo(0, al, be, ga, p);
        add(&mut di[0], row, ka, 1.0);
        add(&mut up[0], row, kb, 1.0);
        rhs[0][row] = -k;
    }
    for i in 1..n - 1 {
        // third and fourth derivatives continuous at knot i
        for (row, (l, r)) in [(END3, START3), (END4, START4)].into_iter().enumerate() {
            let (la, lb, kl) = combo(i - 1, l.0, l.1, l.2, l.3);
            let (ra, rb, kr) = combo(i, r.0, r.1, r.2, r.3);
            add(&mut lo[i], row, la, 1.0);
            add(&mut di[i], row, lb, 1.0);
            add(&mut di[i], row, ra, -1.0);
            add(&mut up[i], row, rb, -1.0);
            rhs[i][row] = kr - kl;
        }
    }
    for (row, (al, be, ga, p)) in [END3, END4].into_iter().enumerate() {
        // and zero at the last knot
        let (ka, kb, k) = combo(n - 2, al, be, ga, p);
        add(&mut lo[n - 1], row, ka, 1.0);
        add(&mut di[n - 1], row, kb, 1.0);
        rhs[n - 1][row] = -k;
    }
    let mut cp = vec![Matrix2::<f64>::zeros(); n];
    let mut dp = vec![Vector2::<f64>::zeros(); n];
    for i in 0..n {
        let (m, r) = if i == 0 {
            (di[0], rhs[0])
        } else {
            (di[i] - lo[i] * cp[i - 1], rhs[i] - lo[i] * dp[i - 1])
        };
        let Some(inv) = m.try_inverse() else {
            return derivatives(time, x);
        };
        cp[i] = inv * up[i];
        dp[i] = inv * r;
    }
    let mut u = vec![Vector2::<f64>::zeros(); n];
    u[n - 1] = dp[n - 1];
    for i in (0..n - 1).rev() {
        u[i] = dp[i] - cp[i] * u[i + 1];
    }
    (
        u.iter().map(|v| v[0] / hbar).collect(),
        u.iter().map(|v| v[1] / (hbar * hbar)).collect(),
    )
}

/// Why [`smooth_and_differentiate`] refused its input.
#[derive(Clone, Debug, PartialEq)]
pub enum SmoothingError {
    /// `time` and the values differ in length.
    LengthMismatch {
        /// Number of times.
        time: usize,
        /// Number of values.
        values: usize,
    },
    /// Fewer than three samples (the three-point formulas need three).
    TooFewSamples {
        /// Number of samples given.
        samples: usize,
    },
    /// A time or value is NaN or infinite.
    NonFinite {
        /// Index of the first such sample.
        index: usize,
    },
    /// `time[index + 1]` is not after `time[index]`.
    TimeNotIncreasing {
        /// Index of the earlier sample.
        index: usize,
    },
    /// Filtering needs nearly uniform sampling: a step differs from the
    /// mean step by more than 1 %.
    UnevenSampling {
        /// Index of the first step (from `time[index]` to
        /// `time[index + 1]`) that does.
        index: usize,
        /// That step, in seconds.
        step: f64,
        /// The mean step, in seconds.
        mean_step: f64,
    },
    /// The cut-off is not strictly between 0 and the Nyquist frequency.
    InvalidCutoff {
        /// The cut-off asked for, Hz.
        cutoff_hz: f64,
        /// Half the (mean) sampling rate, Hz.
        nyquist_hz: f64,
    },
}

impl fmt::Display for SmoothingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::LengthMismatch { time, values } => {
                write!(f, "{time} times but {values} values")
            }
            Self::TooFewSamples { samples } => {
                write!(f, "{samples} samples, at least 3 are needed")
            }
            Self::NonFinite { index } => write!(f, "sample {index} is NaN or infinite"),
            Self::TimeNotIncreasing { index } => write!(
                f,
                "time does not increase from sample {index} to sample {}",
                index + 1
            ),
            Self::UnevenSampling {
                index,
                step,
                mean_step,
            } => write!(
                f,
                "filtering needs uniform sampling: step {index} is {step} s, \
                 the mean step {mean_step} s (more than 1 % apart)"
            ),
            Self::InvalidCutoff {
                cutoff_hz,
                nyquist_hz,
            } => write!(
                f,
                "cut-off {cutoff_hz} Hz must lie strictly between 0 and the Nyquist frequency {nyquist_hz} Hz"
            ),
        }
    }
}

impl std::error::Error for SmoothingError {}

/// Position, velocity and acceleration, sample by sample, as returned by
/// [`smooth_and_differentiate`].
pub type Smoothed = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Position, velocity and acceleration of a sampled coordinate: `x`
/// low-pass filtered forward and backward with [`butterworth3_lowpass`] at
/// `cutoff_hz` (if given), then differentiated by [`derivatives`].
///
/// Filtering needs nearly uniform sampling: every step must be within 1 %
/// of the mean step `(t[n−1] − t[0])/(n−1)`, whose inverse is taken as the
/// sampling rate; without a cut-off any strictly increasing times are
/// accepted.
///
/// The filter pass is [`filtfilt_padded`] with `max(12, n/2)` samples of
/// odd extension at each end (at most `n − 1`), as OpenSim's tools do
/// (`Storage::pad(getSize()/2)` before `lowpassIIR`): scipy's default of 12
/// samples (plain [`filtfilt`]) leaves a start-up transient that is still
/// visible 0.2 s into the signal (on the test below it triples the velocity
/// error there, 2.2e-3, and makes the acceleration error 7.3e-3).
///
/// Accuracy (test `analytic_motion_derivatives`, measured): for `x =
/// sin(2π·0.5 t) + 0.5 sin(2π·1.3 t)` sampled at 100 Hz for 5 s and
/// filtered at 6 Hz, away from the first and last 0.2 s, the largest
/// errors relative to the amplitude of each analytic signal are 3.2e-5 in
/// position, 7.5e-4 in velocity and 5.2e-4 in acceleration. Both
/// derivative errors are mostly the central differences' own truncation
/// error (`h²ω²/6` and `h²ω²/12`: 6.9e-4 and 4.5e-4 without filtering),
/// the rest the filter's attenuation of the 1.3 Hz component (`|H|² ≈ 1 −
/// 1e-4` there). With a
/// phase (`sin(2π·1.3 t + 0.3)`) the signal is curved at its ends, which
/// the odd extension cannot follow (it flips the curvature), and the
/// acceleration error at 0.2 s grows to 4.1e-3 (position 8.5e-5, velocity
/// still 7.5e-4); from 0.5 s on it is back to 5.2e-4.
pub fn smooth_and_differentiate(
    time: &[f64],
    x: &[f64],
    cutoff_hz: Option<f64>,
) -> Result<Smoothed, SmoothingError> {
    smooth_and_differentiate_with(time, x, cutoff_hz, Derivatives::Differences)
}

/// [`smooth_and_differentiate`] with the derivatives taken as `how` says.
///
/// # Errors
/// As [`smooth_and_differentiate`].
pub fn smooth_and_differentiate_with(
    time: &[f64],
    x: &[f64],
    cutoff_hz: Option<f64>,
    how: Derivatives,
) -> Result<Smoothed, SmoothingError> {
    let n = time.len();
    if x.len() != n {
        return Err(SmoothingError::LengthMismatch {
            time: n,
            values: x.len(),
        });
    }
    if n < 3 {
        return Err(SmoothingError::TooFewSamples { samples: n });
    }
    if let Some(index) = (0..n).find(|&i| !time[i].is_finite() || !x[i].is_finite()) {
        return Err(SmoothingError::NonFinite { index });
    }
    if let Some(index) = (0..n - 1).find(|&i| !(time[i + 1] > time[i])) {
        return Err(SmoothingError::TimeNotIncreasing { index });
    }
    let mut padded = None;
    let pos = match cutoff_hz {
        None => x.to_vec(),
        Some(fc) => {
            let sampling = UniformSampling::new(time[0], time[n - 1], n);
            for i in 0..n - 1 {
                sampling.check_step(i, time[i + 1] - time[i])?;
            }
            let pad = smoothing_pad(n);
            let ext = filtfilt_extended(x, &sampling.lowpass(fc)?, pad);
            let pos = ext[pad..pad + n].to_vec();
            padded = Some((pad, ext));
            pos
        }
    };
    let (vel, acc) = match (how, padded) {
        (Derivatives::Differences, _) => derivatives(time, &pos),
        (Derivatives::QuinticSpline, None) => quintic_spline_derivatives(time, &pos),
        (Derivatives::QuinticSpline, Some((pad, ext))) => {
            // the filter's extension continues the sampling evenly
            let step = (time[n - 1] - time[0]) / (n - 1) as f64;
            let t: Vec<f64> = (0..ext.len())
                .map(|i| time[0] + (i as f64 - pad as f64) * step)
                .collect();
            let (v, a) = quintic_spline_derivatives(&t, &ext);
            (v[pad..pad + n].to_vec(), a[pad..pad + n].to_vec())
        }
    };
    Ok((pos, vel, acc))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn butterworth_gain_at_dc_and_cutoff() {
        // (very low fc/fs, e.g. 1/1000, cannot be checked to 1e-9 this way:
        // evaluating A(e^{jω}) near DC cancels to ~K³ ≈ 3e-8)
        for (fc, fs) in [(6.0, 100.0), (6.0, 120.0), (10.0, 200.0), (20.0, 50.0)] {
            let c = butterworth3_lowpass(fc, fs);
            assert_eq!(c.a[0], 1.0);
            assert!((c.magnitude(0.0) - 1.0).abs() < 1e-12, "{fc}/{fs}");
            let at = c.magnitude(2.0 * PI * fc / fs);
            assert!((at - 0.5f64.sqrt()).abs() < 1e-9, "{fc}/{fs}: {at}");
            // monotone decay, nothing passes at Nyquist
            assert!(c.magnitude(PI * fc / fs + 0.5 * PI) < at); // half-way to Nyquist
            assert!(c.magnitude(PI) < 1e-12);
        }
        // scipy.signal.butter(3, 6/50): b ≈ 0.00475052, a ≈ [1, -2.25008508, 1.75640138, -0.46831211]
        let c = butterworth3_lowpass(6.0, 100.0);
        assert!((c.b[0] - 0.00475052).abs() < 1e-8);
        assert!((c.a[1] + 2.25008508).abs() < 1e-8);
        assert!((c.a[2] - 1.75640138).abs() < 1e-8);
        assert!((c.a[3] + 0.46831211).abs() < 1e-8);
    }

    #[test]
    #[should_panic(expected = "Nyquist")]
    fn butterworth_rejects_cutoff_above_nyquist() {
        butterworth3_lowpass(60.0, 100.0);
    }

    #[test]
    fn constant_stays_constant() {
        let c = butterworth3_lowpass(6.0, 100.0);
        for n in [1usize, 2, 5, 13, 14, 300] {
            let x = vec![3.7; n];
            let y = filtfilt(&x, &c);
            assert_eq!(y.len(), n);
            for v in y {
                assert!((v - 3.7).abs() < 1e-12, "n = {n}: {v}");
            }
        }
        assert!(filtfilt(&[], &c).is_empty());
        for v in filtfilt_padded(&[3.7; 40], &c, 1000) {
            assert!((v - 3.7).abs() < 1e-12);
        }
    }

    #[test]
    fn filtfilt_matches_scipy() {
        // python3 -c "import numpy as np, scipy.signal as s; b,a=s.butter(3,6/(100/2)); \
        //   i=np.arange(201); x=np.sin(0.1*i)+0.5*np.sin(1.7*i); \
        //   y=s.filtfilt(b,a,x,padtype='odd',padlen=12); print([repr(float(y[k])) for k in (0,1,100,199,200)])"
        // (scipy 1.17.1)
        let expected = [
            (0usize, 0.009737602775270793),
            (1, 0.10462103410660939),
            (100, -0.543840041724745),
            (199, 1.1145936204584785),
            (200, 1.2624981463058065),
        ];
        let x: Vec<f64> = (0..=200)
            .map(|i| {
                let i = i as f64;
                (0.1 * i).sin() + 0.5 * (1.7 * i).sin()
            })
            .collect();
        let y = filtfilt(&x, &butterworth3_lowpass(6.0, 100.0));
        assert_eq!(y.len(), 201);
        for (k, want) in expected {
            assert!(
                (y[k] - want).abs() < 1e-9,
                "y[{k}] = {} vs scipy {want}",
                y[k]
            );
        }
    }

    /// Largest absolute value.
    fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
        v.fold(0.0, |m, x| m.max(x.abs()))
    }

    #[test]
    fn analytic_motion_derivatives() {
        // (phase, measured error bounds for position, velocity, acceleration)
        for (phi, tol) in [(0.0, [4e-5, 8e-4, 6e-4]), (0.3, [1e-4, 8e-4, 4.5e-3])] {
            let (w1, w2) = (2.0 * PI * 0.5, 2.0 * PI * 1.3);
            let time: Vec<f64> = (0..=500).map(|i| i as f64 / 100.0).collect();
            let f = |t: f64| (w1 * t).sin() + 0.5 * (w2 * t + phi).sin();
            let df = |t: f64| w1 * (w1 * t).cos() + 0.5 * w2 * (w2 * t + phi).cos();
            let ddf = |t: f64| -w1 * w1 * (w1 * t).sin() - 0.5 * w2 * w2 * (w2 * t + phi).sin();
            let x: Vec<f64> = time.iter().map(|&t| f(t)).collect();
            let (pos, vel, acc) = smooth_and_differentiate(&time, &x, Some(6.0)).unwrap();
            let inner: Vec<usize> = (0..time.len())
                .filter(|&i| time[i] >= 0.2 - 1e-9 && time[i] <= 4.8 + 1e-9)
                .collect();
            let rel = |est: &[f64], g: &dyn Fn(f64) -> f64| {
                let amp = max_abs(time.iter().map(|&t| g(t)));
                max_abs(inner.iter().map(|&i| est[i] - g(time[i]))) / amp
            };
            let err = [rel(&pos, &f), rel(&vel, &df), rel(&acc, &ddf)];
            println!(
                "phase {phi}: relative errors position {:.2e}, velocity {:.2e}, acceleration {:.2e}",
                err[0], err[1], err[2]
            );
            for k in 0..3 {
                assert!(err[k] < tol[k], "phase {phi}, derivative {k}: {:e}", err[k]);
            }
        }
    }

    /// A tiny LCG in [0, 1).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn uneven_differences_exact_on_quadratic() {
        let dt = 0.01;
        let mut seed = 2016u64;
        let time: Vec<f64> = (0..200)
            .map(|i| i as f64 * dt + 0.2 * dt * (2.0 * lcg(&mut seed) - 1.0))
            .collect();
        let (p0, p1, p2) = (0.7, -1.3, 2.9);
        let x: Vec<f64> = time.iter().map(|t| p0 + p1 * t + p2 * t * t).collect();
        let (pos, vel, acc) = smooth_and_differentiate(&time, &x, None).unwrap();
        assert_eq!(pos, x);
        let (mut ev, mut ea) = (0.0f64, 0.0f64);
        for i in 0..time.len() {
            ev = ev.max((vel[i] - (p1 + 2.0 * p2 * time[i])).abs());
            ea = ea.max((acc[i] - 2.0 * p2).abs());
        }
        println!("quadratic on uneven grid: velocity error {ev:.1e}, acceleration {ea:.1e}");
        assert!(ev < 1e-9, "velocity {ev:e}");
        assert!(ea < 1e-6, "acceleration {ea:e}");
        // a cubic: the four-point end formula gets the second derivative
        // exactly at the ends as well
        let x: Vec<f64> = time.iter().map(|t| t * t * t).collect();
        let (_, acc) = derivatives(&time, &x);
        for i in [0, time.len() - 1] {
            assert!((acc[i] - 6.0 * time[i]).abs() < 1e-6, "{i}");
        }
    }

    #[test]
    fn short_signals() {
        let (v, a) = derivatives(&[0.0, 2.0], &[1.0, 5.0]);
        assert_eq!((v, a), (vec![2.0, 2.0], vec![0.0, 0.0]));
        let (v, a) = derivatives(&[1.0], &[1.0]);
        assert_eq!((v, a), (vec![0.0], vec![0.0]));
        let t = [0.0, 0.1, 0.3];
        let x: Vec<f64> = t.iter().map(|t| 1.0 + t + t * t).collect();
        let (v, a) = derivatives(&t, &x);
        for i in 0..3 {
            assert!((v[i] - (1.0 + 2.0 * t[i])).abs() < 1e-12);
            assert!((a[i] - 2.0).abs() < 1e-10);
        }
    }

    #[test]
    fn smoothing_errors() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        let x = vec![0.0; 50];
        let e = smooth_and_differentiate(&t, &x[..49], None).unwrap_err();
        assert_eq!(
            e,
            SmoothingError::LengthMismatch {
                time: 50,
                values: 49
            }
        );
        let e = smooth_and_differentiate(&t[..2], &x[..2], None).unwrap_err();
        assert_eq!(e, SmoothingError::TooFewSamples { samples: 2 });
        let mut bad = t.clone();
        bad[10] = bad[9];
        let e = smooth_and_differentiate(&bad, &x, None).unwrap_err();
        assert_eq!(e, SmoothingError::TimeNotIncreasing { index: 9 });
        let mut nan = x.clone();
        nan[3] = f64::NAN;
        let e = smooth_and_differentiate(&t, &nan, None).unwrap_err();
        assert_eq!(e, SmoothingError::NonFinite { index: 3 });
        // 2 % jitter on one step: fine without filtering, refused with
        let mut jit = t.clone();
        jit[20] += 0.0002;
        assert!(smooth_and_differentiate(&jit, &x, None).is_ok());
        match smooth_and_differentiate(&jit, &x, Some(6.0)) {
            Err(SmoothingError::UnevenSampling { index: 19, .. }) => {}
            other => panic!("{other:?}"),
        }
        // 0.5 % is accepted
        let mut ok = t.clone();
        ok[20] += 0.00005;
        assert!(smooth_and_differentiate(&ok, &x, Some(6.0)).is_ok());
        for fc in [0.0, -1.0, 50.0, 80.0, f64::NAN, f64::INFINITY] {
            match smooth_and_differentiate(&t, &x, Some(fc)) {
                Err(SmoothingError::InvalidCutoff { .. }) => {}
                other => panic!("{fc}: {other:?}"),
            }
        }
        assert!(!SmoothingError::TooFewSamples { samples: 1 }
            .to_string()
            .is_empty());
    }

    /// The natural quintic spline reproduces a quadratic exactly (its third
    /// and fourth derivatives vanish, as the end conditions ask), on even
    /// and uneven knots; on a sampled sine its interior derivatives are
    /// accurate far beyond the three-point differences.
    #[test]
    fn quintic_spline_derivatives_are_exact_for_quadratics() {
        let even: Vec<f64> = (0..50).map(|i| i as f64 / 120.0).collect();
        let uneven: Vec<f64> = (0..50)
            .map(|i| i as f64 / 120.0 + 0.002 * ((i * 7 % 5) as f64 - 2.0) / 120.0)
            .collect();
        for t in [even, uneven] {
            let x: Vec<f64> = t.iter().map(|&t| 0.3 - 1.5 * t + 4.0 * t * t).collect();
            let (v, a) = quintic_spline_derivatives(&t, &x);
            for i in 0..t.len() {
                assert!(
                    (v[i] - (-1.5 + 8.0 * t[i])).abs() < 1e-9,
                    "v[{i}] = {}",
                    v[i]
                );
                assert!((a[i] - 8.0).abs() < 1e-6, "a[{i}] = {}", a[i]);
            }
        }
        let t: Vec<f64> = (0..241).map(|i| i as f64 / 120.0).collect();
        let w = 2.0 * PI * 1.5;
        let x: Vec<f64> = t.iter().map(|&t| (w * t).sin()).collect();
        let (v, a) = quintic_spline_derivatives(&t, &x);
        let (vd, ad) = derivatives(&t, &x);
        let (mut ev, mut ea, mut edv, mut eda) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for i in 60..181 {
            ev = ev.max((v[i] - w * (w * t[i]).cos()).abs() / w);
            ea = ea.max((a[i] + w * w * (w * t[i]).sin()).abs() / (w * w));
            edv = edv.max((vd[i] - w * (w * t[i]).cos()).abs() / w);
            eda = eda.max((ad[i] + w * w * (w * t[i]).sin()).abs() / (w * w));
        }
        // measured: 4.7e-11 and 5.3e-8 against 1.0e-3 and 5.1e-4
        assert!(ev < 1e-9 && ea < 1e-6, "spline {ev:e} {ea:e}");
        assert!(edv > 1e-4 && eda > 1e-4, "differences {edv:e} {eda:e}");
    }

    /// The streamed smoothing ([`SmoothedStream`]: spooled two-pass
    /// filtfilt, five-sample derivatives) gives every sample of every
    /// column bit for bit what [`smooth_and_differentiate`] gives over the
    /// whole series: tolerance 0, as the same operations run on the same
    /// values in the same order. Checked at every sample, so at both ends
    /// (where the odd extension and the one-sided formulas act) and across
    /// block boundaries (blocks of 7 records against series of up to 2,503
    /// samples with 1,251 samples of extension: hundreds of boundaries, in
    /// both directions), for memory and file spools, short series (n = 3,
    /// 4, 5 and around the 12-sample minimum extension) and without a
    /// filter.
    #[test]
    fn streamed_smoothing_equals_whole_series() {
        let mut seed = 8u64;
        for n in [3usize, 4, 5, 12, 13, 24, 25, 26, 1001, 2503] {
            let time: Vec<f64> = (0..n)
                .map(|i| i as f64 * 0.01 + 1e-5 * lcg(&mut seed))
                .collect();
            let cols: Vec<Vec<f64>> = vec![
                time.iter()
                    .map(|t| (3.1 * t).sin() + 0.3 * (17.0 * t).cos())
                    .collect(),
                (0..n).map(|_| 2.0 * lcg(&mut seed) - 1.0).collect(),
                vec![-0.7; n],
            ];
            for cutoff in [Some(6.0), None] {
                let want: Vec<Smoothed> = cols
                    .iter()
                    .map(|x| smooth_and_differentiate(&time, x, cutoff).unwrap())
                    .collect();
                for storage in [
                    Storage::Memory { block: 7 },
                    Storage::TempFile { block: 7 },
                    Storage::TEMP_FILE,
                ] {
                    let mut raw = Spool::new(1 + cols.len(), storage).unwrap();
                    for i in 0..n {
                        raw.push(&[time[i], cols[0][i], cols[1][i], cols[2][i]])
                            .unwrap();
                    }
                    let sampling = UniformSampling::new(time[0], time[n - 1], n);
                    let c = cutoff.map(|fc| sampling.lowpass(fc).unwrap());
                    let filter = c.as_ref().map(|c| (c, smoothing_pad(n)));
                    let mut st = SmoothedStream::new(raw, filter, storage).unwrap();
                    assert_eq!(st.len(), n);
                    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
                    let mut i = 0;
                    while let Some(t) = st.next(&mut q, &mut qd, &mut qdd).unwrap() {
                        assert_eq!(t.to_bits(), time[i].to_bits());
                        for c in 0..3 {
                            let (p, v, a) = (&want[c].0, &want[c].1, &want[c].2);
                            let ctx =
                                format!("n {n}, {cutoff:?}, {storage:?}, column {c}, sample {i}");
                            assert_eq!(q[c].to_bits(), p[i].to_bits(), "position, {ctx}");
                            assert_eq!(qd[c].to_bits(), v[i].to_bits(), "velocity, {ctx}");
                            assert_eq!(qdd[c].to_bits(), a[i].to_bits(), "acceleration, {ctx}");
                        }
                        i += 1;
                    }
                    assert_eq!(i, n, "samples streamed");
                }
            }
        }
    }
}
