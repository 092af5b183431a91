//! Exact elimination of the uncoupled variables, once per window, before the
//! iterations.
//!
//! Per frame, with `u` the uncoupled and `c` the coupled variables and
//! `A = [A_u A_c]`, a Householder QR `A_u = Q [R; 0]` (`R` is `nu × nu`,
//! nonsingular by the structural precondition) turns the equalities into
//!
//! ```text
//! u = ū − T c,   ū = R⁻¹ Q₁ᵀ b,  T = R⁻¹ Q₁ᵀ A_c      (nu rows, solved)
//! E c = e,       E = Q₂ᵀ A_c,    e = Q₂ᵀ b            (m − nu rows, kept)
//! ```
//!
//! Substituting `u` gives a QP in `c` alone with Hessian
//! `H_c + Tᵀ H_u T`, linear term `g_c − Tᵀ(H_u ū + g_u)`, rows
//! `G̃ = G_c − G_u T` and the bounds of `u` as rows `±T`. The coupling rows
//! touch `c` only, so they keep their diagonal structure. After the solve,
//! `u` and the multipliers of the original equalities are recovered.

use super::dims::Dims;
use super::error::SolveStatus;
use super::iterate::Iterate;
use super::layout::storage;
use super::problem::{FrameQp, WindowQp};
use super::store::Store;
use crate::linalg::{axpy, dot, norm_inf, sqrt};

storage! {
    /// The reduced problem of every frame of the window (built by
    /// [`Reduced::reduce`]) and the data of its inequality rows (laid out
    /// as in `rows.rs`).
    pub(crate) struct Reduced<'w> |s| {
        /// `T = R⁻¹ Q₁ᵀ A_c`, row-major `nu × nc`: `u = ū − T c`.
        tmat: frames(s.nu * s.nc),
        /// `ū = R⁻¹ Q₁ᵀ b`, `nu`.
        ubar: frames(s.nu),
        /// Hessian diagonal and linear cost of the uncoupled variables, `nu`.
        hu: frames(s.nu),
        gu: frames(s.nu),
        /// Reduced equalities `E c = e` (row-major `mr × nc`, each row
        /// scaled to unit ∞-norm) and `e`, `mr`.
        emat: frames(s.mr * s.nc),
        erhs: frames(s.mr),
        /// General rows `G̃ = G_c − G_u T`, row-major `p × nc`, scaled.
        gmat: frames(s.p * s.nc),
        /// Reduced Hessian diagonal `H_c` and linear term `g̃`, `nc`.
        hc: frames(s.nc),
        gc: frames(s.nc),
        /// Right-hand side of every inequality row, `R`.
        rhs: frames(s.r),
        /// 1 on the rows that exist, 0 on absent rows, `R`.
        mask: frames(s.r),
        /// Coupling coefficients on the previous and the current frame, `q`.
        cpe: frames(s.q),
        cpd: frames(s.q),
        /// Constant of the objective from `ū`, 1.
        konst: frames(1),
        /// Row scales (equilibration): `nu` uncoupled-bound pairs.
        tscale: frames(s.nu),
        /// Row scales: `p` general rows, then `mr` reduced equalities.
        gscale: frames(s.p + s.mr),
        /// Per frame: how many of its coupling rows exist (0 lets the row
        /// operators skip the block: SO and windows without rate rows).
        cpl_count: indices(s.k),
    }
}

storage! {
    /// Scratch of the per-frame QR of the uncoupled equality columns.
    pub(crate) struct QrScratch<'w> |s| {
        /// `A_u`, column-major `m × nu`, then its Householder QR.
        qr: reals(s.m * s.nu),
        /// First entries of the reflectors, `nu`.
        v0: reals(s.nu),
        /// `Qᵀ A_c`, row-major `m × nc`.
        qac: reals(s.m * s.nc),
        /// Four partial sums and the factor of each column of `qac` for one
        /// reflector ([`reflect_rows`]), `5·nc`.
        acc: reals(5 * s.nc),
        /// `Qᵀ b`, `m`.
        qb: reals(s.m),
    }
}

storage! {
    /// One frame's record of window-QP data read from the store
    /// ([`WindowQp::stored`]); nothing without a store.
    pub(crate) struct Record<'w> |s| {
        buf: reals(s.qp_record),
    }
}

/// Frame `t` of `qp`: from its slices, or read from the store into `rec`
/// (`NumericalError` when the store fails).
fn frame_of<'a>(
    d: &Dims,
    qp: &'a WindowQp<'a>,
    t: usize,
    rec: &'a mut [f64],
    store: &mut Store<'_, '_>,
) -> Result<FrameQp<'a>, SolveStatus> {
    let Some(at) = qp.stored else {
        return Ok(qp.frame(d, t));
    };
    // `WindowQp::check` let `stored` through only for a solver with a store
    let st = store.as_deref_mut().ok_or(SolveStatus::InvalidInput)?;
    st.read(at + t * d.qp_record_len(), rec)
        .map_err(|_| SolveStatus::NumericalError)?;
    Ok(FrameQp::from_record(d, rec))
}

storage! {
    /// The solution in original coordinates, per frame.
    pub(crate) struct Solution<'w> |s| {
        /// `x`, `n`.
        x: frames(s.n),
        /// Equality multipliers, `m`.
        y: frames(s.m),
        /// General-row, lower-bound, upper-bound and coupling multipliers.
        z_ineq: frames(s.p),
        z_lower: frames(s.n),
        z_upper: frames(s.n),
        z_coupling: frames(s.q),
    }
}

impl Solution<'_> {
    /// Sets every output of the first `frames` frames to NaN.
    pub(crate) fn fill_nan(&mut self, frames: usize) {
        for out in [
            &mut self.x,
            &mut self.y,
            &mut self.z_ineq,
            &mut self.z_lower,
            &mut self.z_upper,
            &mut self.z_coupling,
        ] {
            out.window_mut(frames).fill(f64::NAN);
        }
    }
}

/// `out += H̃ v` for one frame, `H̃ = diag(hc) + Tᵀ diag(hu) T` (`T` row-major
/// `nu × nc`).
fn add_reduced_hessian(hc: &[f64], hu: &[f64], tmat: &[f64], v: &[f64], out: &mut [f64]) {
    let nc = hc.len();
    for j in 0..nc {
        out[j] += hc[j] * v[j];
    }
    for (i, h) in hu.iter().enumerate() {
        if *h != 0.0 {
            let ti = &tmat[i * nc..(i + 1) * nc];
            axpy(*h * dot(ti, v), ti, out);
        }
    }
}

/// Copies the equality columns of the uncoupled variables of one frame
/// (`a`: `m × n` row-major) into column-major `qr` (`m × nu`).
fn gather_uncoupled(d: &Dims, a: &[f64], qr: &mut [f64]) {
    let (m, n) = (d.m(), d.n());
    for i in 0..d.uncoupled_len() {
        let col = d.uncoupled_index(i);
        for r in 0..m {
            qr[i * m + r] = a[r * n + col];
        }
    }
}

/// Householder QR of the column-major `m × nu` matrix in `qr`, in place:
/// on return the upper triangle holds `R`, the strict lower part of column
/// `j` holds `v_j[1..]` and `v0[j]` holds `v_j[0]`, with
/// `H_j = I − 2 v vᵀ / (vᵀv)`. Each reflector is also applied to the
/// `nc` columns of `other` (row-major `m × nc`) as it is made, with `acc`
/// (`5·nc`) as scratch ([`reflect_rows`]).
///
/// Returns false when a column is (numerically) dependent on the ones
/// before it.
fn householder_qr(
    qr: &mut [f64],
    v0: &mut [f64],
    (m, nu): (usize, usize),
    (other, nc): (&mut [f64], usize),
    acc: &mut [f64],
) -> bool {
    let mut scale = 0.0f64;
    for j in 0..nu {
        let c = &qr[j * m..(j + 1) * m];
        scale = scale.max(sqrt(dot(c, c)));
    }
    if nu > 0 && !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    for j in 0..nu {
        let (left, right) = qr.split_at_mut((j + 1) * m);
        let col = &mut left[j * m..];
        let x = &mut col[j..m];
        let alpha = sqrt(dot(x, x));
        if !(alpha > 1e-13 * scale) {
            return false;
        }
        let beta = if x[0] > 0.0 { -alpha } else { alpha };
        x[0] -= beta;
        let vtv = dot(x, x);
        let v: &[f64] = x;
        let reflect = |y: &mut [f64]| {
            let f = 2.0 * dot(v, y) / vtv;
            if f != 0.0 {
                axpy(-f, v, y);
            }
        };
        for cc in right.chunks_exact_mut(m) {
            reflect(&mut cc[j..]);
        }
        if nc > 0 {
            reflect_rows(v, vtv, &mut other[j * nc..m * nc], nc, acc);
        }
        v0[j] = x[0];
        col[j] = beta;
    }
    true
}

/// Applies `H = I − 2 v vᵀ / vtv` to every column of the row-major
/// `v.len() × nc` matrix `y`, all columns in one pass per row (contiguous
/// memory), `acc` (`5·nc`) holding each column's four partial sums and
/// factor. Every column sees the operations of `f = 2·dot(v, y)/vtv`,
/// `y += (−f)·v` (skipped for `f = 0`) in their order, [`dot`]'s four
/// partial sums included, so the bits are those of one column at a time.
fn reflect_rows(v: &[f64], vtv: f64, y: &mut [f64], nc: usize, acc: &mut [f64]) {
    let len = v.len();
    let (sums, rest) = acc.split_at_mut(4 * nc);
    let f = &mut rest[..nc];
    sums.fill(0.0);
    let full = len / 4 * 4;
    for (i, vi) in v.iter().enumerate() {
        let part = if i < full { i % 4 } else { 0 };
        let sk = &mut sums[part * nc..(part + 1) * nc];
        for (s, yc) in sk.iter_mut().zip(&y[i * nc..(i + 1) * nc]) {
            *s += vi * yc;
        }
    }
    for (c, fc) in f.iter_mut().enumerate() {
        let d = (sums[c] + sums[nc + c]) + (sums[2 * nc + c] + sums[3 * nc + c]);
        *fc = 2.0 * d / vtv;
    }
    for (i, vi) in v.iter().enumerate() {
        for (yc, fc) in y[i * nc..(i + 1) * nc].iter_mut().zip(f.iter()) {
            // a select, not a branch, so that the loop vectorizes
            let updated = *yc + -fc * vi;
            *yc = if *fc != 0.0 { updated } else { *yc };
        }
    }
}

/// Solves `R w = w` in place, `R` the upper triangle of column-major `qr`
/// (`m` rows).
fn solve_upper(qr: &[f64], m: usize, nu: usize, w: &mut [f64]) {
    for i in (0..nu).rev() {
        let mut s = w[i];
        for l in (i + 1)..nu {
            s -= qr[l * m + i] * w[l];
        }
        w[i] = s / qr[i * m + i];
    }
}

/// Solves `R W = W` in place for the row-major `nu × nc` matrix `W`
/// (`tm`), `R` the upper triangle of column-major `qr` (`m` rows): row by
/// row from the last, each row one pass per term over contiguous memory.
/// Every element sees the operations of [`solve_upper`] on its column, in
/// its order (`w_i − R_il w_l` for `l` rising, then `/ R_ii`), so the bits
/// are the same.
fn solve_upper_rows(qr: &[f64], m: usize, nu: usize, tm: &mut [f64], nc: usize) {
    for i in (0..nu).rev() {
        let (head, tail) = tm.split_at_mut((i + 1) * nc);
        let row = &mut head[i * nc..];
        for l in (i + 1)..nu {
            let r = qr[l * m + i];
            axpy(-r, &tail[(l - i - 1) * nc..(l - i) * nc], row);
        }
        let d = qr[i * m + i];
        for v in row.iter_mut() {
            *v /= d;
        }
    }
}

/// The scale that takes a row of ∞-norm `mx` to unit norm (1 for a zero or
/// non-finite row).
#[inline]
fn unit_scale(mx: f64) -> f64 {
    if mx > 0.0 && mx.is_finite() {
        1.0 / mx
    } else {
        1.0
    }
}

impl Reduced<'_> {
    /// Per frame, the window positions (frame `t`'s row `i` at `t·R + i`)
    /// of the rows that may exist: every row of the frame, except its
    /// coupling rows when none of them exists. The rows left out have
    /// `mask = 0`.
    pub(crate) fn live_spans(
        &self,
        d: &Dims,
        frames: usize,
    ) -> impl Iterator<Item = core::ops::Range<usize>> + '_ {
        let (r, cpl) = (d.rows(), d.coupling_rows().start);
        (0..frames).map(move |t| {
            let end = if self.cpl_count[t] > 0 { r } else { cpl };
            t * r..t * r + end
        })
    }

    /// `out += H̃_t v` for frame `t` ([`add_reduced_hessian`]).
    #[inline]
    pub(crate) fn add_hessian(&self, t: usize, v: &[f64], out: &mut [f64]) {
        add_reduced_hessian(self.hc.at(t), self.hu.at(t), self.tmat.at(t), v, out);
    }

    /// Builds the reduced problem of every frame of `qp` and the row data.
    /// Returns `InvalidInput` when the uncoupled equality columns of a frame
    /// are rank deficient or the reduction overflows, `PrimalInfeasible` for
    /// a reduced equation with no coefficients and a non-zero right-hand side.
    /// Frames in the store ([`WindowQp::stored`]) are read one at a time
    /// into `rec`; `NumericalError` when the store fails.
    pub(crate) fn reduce(
        &mut self,
        d: Dims,
        sc: &mut QrScratch<'_>,
        rec: &mut Record<'_>,
        qp: &WindowQp<'_>,
        mut store: Store<'_, '_>,
    ) -> Result<(), SolveStatus> {
        for t in 0..qp.frames {
            let f = frame_of(&d, qp, t, rec.buf, &mut store)?;
            // the slices' frames were checked before the reduction, the
            // store's are checked as they come
            if qp.stored.is_some() && !f.values_ok(&d) {
                return Err(SolveStatus::InvalidInput);
            }
            self.eliminate(&d, t, sc, &f)?;
            self.equilibrate_equalities(&d, t, &f)?;
            self.costs(&d, t, &f);
            self.general_rows(&d, t, &f);
            self.bound_rows(&d, t, &f);
            self.coupling_rows(&d, t, &f, qp.x_prev);
            let all_finite = norm_inf(self.tmat.at(t)).is_finite()
                && norm_inf(self.ubar.at(t)).is_finite()
                && norm_inf(self.gc.at(t)).is_finite()
                && norm_inf(self.gmat.at(t)).is_finite()
                && norm_inf(self.rhs.at(t)).is_finite()
                && norm_inf(self.emat.at(t)).is_finite()
                && norm_inf(self.erhs.at(t)).is_finite();
            if !all_finite {
                return Err(SolveStatus::InvalidInput);
            }
        }
        Ok(())
    }

    /// Frame `t`'s QR of the uncoupled equality columns, and from it
    /// `T = R⁻¹ Q₁ᵀ A_c` (row-major `nu × nc`), `E = Q₂ᵀ A_c`, `ū` and `e`.
    fn eliminate(
        &mut self,
        d: &Dims,
        t: usize,
        sc: &mut QrScratch<'_>,
        f: &FrameQp<'_>,
    ) -> Result<(), SolveStatus> {
        let (n, m, c0) = (d.n(), d.m(), d.coupled_start());
        let (nc, nu, mr) = (d.coupled_len(), d.uncoupled_len(), d.reduced_m());
        let a = f.eq_mat;
        gather_uncoupled(d, a, sc.qr);
        for r in 0..m {
            sc.qac[r * nc..(r + 1) * nc].copy_from_slice(&a[r * n + c0..r * n + c0 + nc]);
        }
        sc.qb.copy_from_slice(f.eq_rhs);
        if !householder_qr(sc.qr, sc.v0, (m, nu), (sc.qac, nc), sc.acc) {
            return Err(SolveStatus::InvalidInput);
        }
        householder_qr_apply(sc.qr, sc.v0, m, nu, sc.qb);
        let tm = self.tmat.at_mut(t);
        tm.copy_from_slice(&sc.qac[..nu * nc]);
        solve_upper_rows(sc.qr, m, nu, tm, nc);
        self.emat
            .at_mut(t)
            .copy_from_slice(&sc.qac[nu * nc..(nu + mr) * nc]);
        solve_upper(sc.qr, m, nu, &mut sc.qb[..nu]);
        self.ubar.at_mut(t).copy_from_slice(&sc.qb[..nu]);
        self.erhs.at_mut(t).copy_from_slice(&sc.qb[nu..]);
        Ok(())
    }

    /// Scales every reduced equality of frame `t` to unit ∞-norm (the
    /// equations of motion mix N and N·m; clarabel equilibrates too).
    fn equilibrate_equalities(
        &mut self,
        d: &Dims,
        t: usize,
        f: &FrameQp<'_>,
    ) -> Result<(), SolveStatus> {
        let (p, nc) = (d.p(), d.coupled_len());
        let (em, er) = (self.emat.at_mut(t), self.erhs.at_mut(t));
        let gs = self.gscale.at_mut(t);
        let b_scale = norm_inf(f.eq_rhs).max(1.0);
        for r in 0..d.reduced_m() {
            let row = &mut em[r * nc..(r + 1) * nc];
            let mx = norm_inf(row);
            // 0 = b with b well above rounding: no point is feasible
            if !(mx > 0.0) && er[r].abs() > 1e-9 * b_scale {
                return Err(SolveStatus::PrimalInfeasible);
            }
            let scale = unit_scale(mx);
            for v in row.iter_mut() {
                *v *= scale;
            }
            er[r] *= scale;
            gs[p + r] = scale;
        }
        Ok(())
    }

    /// Frame `t`'s costs in the coupled variables: `H_c`, `H_u`, `g_u`,
    /// `g̃ = g_c − Tᵀ(H_u ū + g_u)` and the constant from `ū`.
    fn costs(&mut self, d: &Dims, t: usize, f: &FrameQp<'_>) {
        let (c0, nc, nu) = (d.coupled_start(), d.coupled_len(), d.uncoupled_len());
        let (h, g) = (f.hess, f.lin);
        let ub = self.ubar.at(t);
        let (hu, gu) = (self.hu.at_mut(t), self.gu.at_mut(t));
        let mut konst = 0.0;
        for i in 0..nu {
            let col = d.uncoupled_index(i);
            hu[i] = h[col];
            gu[i] = g[col];
            konst += 0.5 * h[col] * ub[i] * ub[i] + g[col] * ub[i];
        }
        self.konst.at_mut(t)[0] = konst;
        self.hc.at_mut(t).copy_from_slice(&h[c0..c0 + nc]);
        let gc = self.gc.at_mut(t);
        gc.copy_from_slice(&g[c0..c0 + nc]);
        let tm = self.tmat.at(t);
        for i in 0..nu {
            let w = hu[i] * ub[i] + gu[i];
            if w != 0.0 {
                axpy(-w, &tm[i * nc..(i + 1) * nc], gc);
            }
        }
    }

    /// Frame `t`'s general rows `G̃ = G_c − G_u T`, `h − G_u ū`, each scaled
    /// to unit ∞-norm.
    fn general_rows(&mut self, d: &Dims, t: usize, f: &FrameQp<'_>) {
        let (n, c0) = (d.n(), d.coupled_start());
        let (nc, nu) = (d.coupled_len(), d.uncoupled_len());
        let (tm, ub) = (self.tmat.at(t), self.ubar.at(t));
        let (rhs, mask) = (self.rhs.at_mut(t), self.mask.at_mut(t));
        let gm = self.gmat.at_mut(t);
        let gi = f.ineq_mat;
        for r in d.general_rows() {
            let grow = &gi[r * n..(r + 1) * n];
            let out = &mut gm[r * nc..(r + 1) * nc];
            out.copy_from_slice(&grow[c0..c0 + nc]);
            let mut hr = f.ineq_rhs[r];
            for i in 0..nu {
                let gv = grow[d.uncoupled_index(i)];
                if gv != 0.0 {
                    axpy(-gv, &tm[i * nc..(i + 1) * nc], out);
                    hr -= gv * ub[i];
                }
            }
            let active = f.ineq_rhs[r].is_finite();
            let scale = unit_scale(norm_inf(out));
            for v in out.iter_mut() {
                *v *= scale;
            }
            self.gscale.at_mut(t)[r] = scale;
            mask[r] = if active { 1.0 } else { 0.0 };
            rhs[r] = if active { hr * scale } else { 0.0 };
        }
    }

    /// Frame `t`'s bounds as rows: those of the uncoupled variables
    /// (`±σ_i T_i`, scaled) and of the coupled ones (`∓x_j`).
    fn bound_rows(&mut self, d: &Dims, t: usize, f: &FrameQp<'_>) {
        let (c0, nc) = (d.coupled_start(), d.coupled_len());
        let (lo_u, hi_u) = (d.uncoupled_lower_rows(), d.uncoupled_upper_rows());
        let (lo_c, hi_c) = (d.coupled_lower_rows(), d.coupled_upper_rows());
        let (tm, ub) = (self.tmat.at(t), self.ubar.at(t));
        let (rhs, mask) = (self.rhs.at_mut(t), self.mask.at_mut(t));
        let (lo, hi) = (f.lower, f.upper);
        let ts = self.tscale.at_mut(t);
        for i in 0..d.uncoupled_len() {
            let col = d.uncoupled_index(i);
            let (l, u) = (lo[col], hi[col]);
            let scale = unit_scale(norm_inf(&tm[i * nc..(i + 1) * nc]));
            ts[i] = scale;
            let (rl, ru) = (lo_u.start + i, hi_u.start + i);
            mask[rl] = if l.is_finite() { 1.0 } else { 0.0 };
            rhs[rl] = if l.is_finite() {
                (ub[i] - l) * scale
            } else {
                0.0
            };
            mask[ru] = if u.is_finite() { 1.0 } else { 0.0 };
            rhs[ru] = if u.is_finite() {
                (u - ub[i]) * scale
            } else {
                0.0
            };
        }
        for j in 0..nc {
            let (l, u) = (lo[c0 + j], hi[c0 + j]);
            let (rl, ru) = (lo_c.start + j, hi_c.start + j);
            mask[rl] = if l.is_finite() { 1.0 } else { 0.0 };
            rhs[rl] = if l.is_finite() { -l } else { 0.0 };
            mask[ru] = if u.is_finite() { 1.0 } else { 0.0 };
            rhs[ru] = if u.is_finite() { u } else { 0.0 };
        }
    }

    /// Frame `t`'s coupling rows; frame 0's take `x_prev` as a constant, and
    /// are absent without it.
    fn coupling_rows(&mut self, d: &Dims, t: usize, f: &FrameQp<'_>, x_prev: Option<&[f64]>) {
        let (q, nc) = (d.q(), d.coupled_len());
        let rows = d.coupling_rows();
        debug_assert_eq!(rows.end, d.rows());
        let (rhs, mask) = (self.rhs.at_mut(t), self.mask.at_mut(t));
        self.cpe.at_mut(t).copy_from_slice(f.cpl_prev);
        self.cpd.at_mut(t).copy_from_slice(f.cpl_cur);
        let mut count = 0;
        for l in 0..q {
            let rhs_l = f.cpl_rhs[l];
            let (active, val) = if !rhs_l.is_finite() {
                (false, 0.0)
            } else if t > 0 {
                (true, rhs_l)
            } else if let Some(xp) = x_prev {
                (true, rhs_l - f.cpl_prev[l] * xp[l % nc])
            } else {
                (false, 0.0)
            };
            mask[rows.start + l] = if active { 1.0 } else { 0.0 };
            rhs[rows.start + l] = val;
            count += u32::from(active);
        }
        self.cpl_count[t] = count;
    }

    /// Writes the solution in original coordinates: `x`, and the
    /// multipliers `y`, `z_G`, `z_lower`, `z_upper`, `z_coupling`.
    /// Returns the original objective; frames in the store are read again
    /// into `rec` (the store failing gives `NumericalError`).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn recover(
        &self,
        d: Dims,
        qp: &WindowQp<'_>,
        it: &Iterate<'_>,
        sc: &mut QrScratch<'_>,
        rec: &mut Record<'_>,
        mut store: Store<'_, '_>,
        sol: &mut Solution<'_>,
    ) -> Result<f64, SolveStatus> {
        let (n, c0, nc) = (d.n(), d.coupled_start(), d.coupled_len());
        let mut objective = 0.0;
        for t in 0..qp.frames {
            let f = frame_of(&d, qp, t, rec.buf, &mut store)?;
            // x: the coupled variables, and u = ū − T c
            let xc = it.x.at(t);
            let (tm, ub) = (self.tmat.at(t), self.ubar.at(t));
            let xo = sol.x.at_mut(t);
            xo[c0..c0 + nc].copy_from_slice(xc);
            for i in 0..d.uncoupled_len() {
                xo[d.uncoupled_index(i)] = ub[i] - dot(&tm[i * nc..(i + 1) * nc], xc);
            }
            let (h, g) = (f.hess, f.lin);
            for j in 0..n {
                objective += 0.5 * h[j] * xo[j] * xo[j] + g[j] * xo[j];
            }
            self.recover_z(&d, t, it, sol);
            self.recover_y(&d, t, &f, it, sc, sol);
        }
        Ok(objective)
    }

    /// Frame `t`'s inequality multipliers; those of scaled rows are
    /// `z_original = σ z_scaled`.
    fn recover_z(&self, d: &Dims, t: usize, it: &Iterate<'_>, sol: &mut Solution<'_>) {
        let (c0, nc) = (d.coupled_start(), d.coupled_len());
        let z = it.z.at(t);
        let (gs, ts) = (self.gscale.at(t), self.tscale.at(t));
        let zg = sol.z_ineq.at_mut(t);
        for r in d.general_rows() {
            zg[r] = gs[r] * z[r];
        }
        let (zlo, zhi) = (sol.z_lower.at_mut(t), sol.z_upper.at_mut(t));
        let rs = d.row_starts();
        for i in 0..d.uncoupled_len() {
            zlo[d.uncoupled_index(i)] = ts[i] * z[rs.lo_u + i];
            zhi[d.uncoupled_index(i)] = ts[i] * z[rs.hi_u + i];
        }
        zlo[c0..c0 + nc].copy_from_slice(&z[d.coupled_lower_rows()]);
        zhi[c0..c0 + nc].copy_from_slice(&z[d.coupled_upper_rows()]);
        sol.z_coupling
            .at_mut(t)
            .copy_from_slice(&z[d.coupling_rows()]);
    }

    /// Frame `t`'s equality multipliers:
    /// `ỹ₁ = −R⁻ᵀ(H_u u + g_u + G_uᵀ z_G − z_lo,u + z_hi,u)`, `ỹ₂` the
    /// reduced equalities' (unscaled), then `y = Q ỹ`.
    fn recover_y(
        &self,
        d: &Dims,
        t: usize,
        f: &FrameQp<'_>,
        it: &Iterate<'_>,
        sc: &mut QrScratch<'_>,
        sol: &mut Solution<'_>,
    ) {
        let (n, m, p, nu) = (d.n(), d.m(), d.p(), d.uncoupled_len());
        gather_uncoupled(d, f.eq_mat, sc.qr);
        // the QR of this frame succeeded in `reduce`, so it succeeds again
        let _ = householder_qr(sc.qr, sc.v0, (m, nu), (&mut [], 0), &mut []);
        let (h, g, gi) = (f.hess, f.lin, f.ineq_mat);
        let (xo, zlo, zhi) = (sol.x.at(t), sol.z_lower.at(t), sol.z_upper.at(t));
        let zg = sol.z_ineq.at(t);
        let yt = sol.y.at_mut(t);
        for i in 0..nu {
            let col = d.uncoupled_index(i);
            let mut v = h[col] * xo[col] + g[col] - zlo[col] + zhi[col];
            for r in 0..p {
                v += gi[r * n + col] * zg[r];
            }
            yt[i] = -v;
        }
        // forward substitution with Rᵀ
        for i in 0..nu {
            let mut s = yt[i];
            for l in 0..i {
                s -= sc.qr[i * m + l] * yt[l];
            }
            yt[i] = s / sc.qr[i * m + i];
        }
        let gs = self.gscale.at(t);
        for (r, v) in it.y.at(t).iter().enumerate() {
            yt[nu + r] = gs[p + r] * v;
        }
        for j in (0..nu).rev() {
            reflect(sc.qr, sc.v0, m, j, yt);
        }
    }
}

/// Applies the reflectors stored by [`householder_qr`] to one vector: `b = Qᵀ b`.
fn householder_qr_apply(qr: &[f64], v0: &[f64], m: usize, nu: usize, b: &mut [f64]) {
    for j in 0..nu {
        reflect(qr, v0, m, j, b);
    }
}

/// Applies reflector `j` stored by [`householder_qr`] to `b`:
/// `b = H_j b`, `H_j = I − 2 v vᵀ / (vᵀv)`.
fn reflect(qr: &[f64], v0: &[f64], m: usize, j: usize, b: &mut [f64]) {
    let col = &qr[j * m..(j + 1) * m];
    let vtv = v0[j] * v0[j] + dot(&col[j + 1..], &col[j + 1..]);
    let s = v0[j] * b[j] + dot(&col[j + 1..], &b[j + 1..]);
    let f = 2.0 * s / vtv;
    b[j] -= f * v0[j];
    axpy(-f, &col[j + 1..], &mut b[j + 1..]);
}
