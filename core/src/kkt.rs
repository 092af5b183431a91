//! The Newton (KKT) system of the reduced window QP and its block-tridiagonal
//! factorization.
//!
//! Per frame the unknowns are the step `dx_t` of the coupled variables and
//! the multipliers `ν_t` of the frame's *complicating rows* `J_t`: the
//! reduced equalities `E_t`, the dense inequality rows (general rows,
//! uncoupled-variable bounds) and the coupling rows whose barrier weight
//! dominates (at most one per variable). The other rows (bounds of `x_t`,
//! weak coupling rows) are diagonal and enter `Φ` through their weights
//! `w = z/s`:
//!
//! ```text
//! [ Φ  Jᵀ ] [dx]   [r_x]      Φ: block-tridiagonal over frames, diagonal
//! [ J  −D ] [ν ] = [r_ν]      off-diagonal blocks Ω_t; D = 0 on equalities,
//!                             s/z on inequality rows.
//! ```
//!
//! Keeping the dense and the strong rows in range-space form (with `−s/z`,
//! which tends to 0 for active rows) instead of adding `w c cᵀ` (which grows
//! without bound) keeps the factorization accurate to the end: eliminating
//! a strong coupling row between frames would cancel `d²w − (edw)²/(e²w+a)`
//! catastrophically. It also gives their `dz = ν` without cancellation.
//!
//! Frame by frame (a Riccati-like forward sweep whose "state" is the previous
//! frame's coupled variables), `S_t = K_t − B_t S_{t−1}⁻¹ B_tᵀ` with
//! `B_t = [Ω_t; Ẽ_t]` (`Ẽ_t` holds the `e` coefficients of frame `t`'s
//! complicating coupling rows). With `X = (S_{t−1}⁻¹)_xx`:
//!
//! ```text
//! Φ̂ = Φ_t − Ω X Ω = L Lᵀ,   Ĵ = J_t − Ẽ X Ω,   D̂ = D + Ẽ X Ẽᵀ,
//! Y = L⁻¹ Ĵᵀ,   YᵀY + D̂ = L_M L_Mᵀ,   X_t = L⁻ᵀ(I − Y (YᵀY + D̂)⁻¹ Yᵀ) L⁻¹.
//! ```
//!
//! Cost per frame `O(nc³)`: linear in the window length. Frames that do not
//! couple to the next skip `X` (the separable fast path). A small static
//! regularization keeps `Φ̂` positive definite; iterative refinement against
//! the unregularized operator removes its effect.

use crate::linalg::{axpy, cholesky, dot, lower_inverse, norm_inf, solve_lower, solve_lower_t};
use crate::reduce::add_reduced_hessian;
use crate::rows::{rows_of, Coef};
use crate::workspace::Solver;

/// Which factorization of the Newton system a solve used (chosen once per
/// window, deterministically from the structure of its data).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Path {
    /// Frame-by-frame forward sweep (this module): any window length.
    Riccati,
    /// Dual Schur complement over the complicating rows:
    /// short windows with a diagonal reduced Hessian.
    Schur,
}

/// A factorization failed: the reduced KKT matrix is not quasi-definite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct KktError;

/// `a += alpha · v vᵀ` on the lower triangle of column-major `a` (`n × n`).
fn rank1_lower(a: &mut [f64], n: usize, alpha: f64, v: &[f64]) {
    for c in 0..n {
        let f = alpha * v[c];
        if f != 0.0 {
            axpy(f, &v[c..], &mut a[c * n + c..(c + 1) * n]);
        }
    }
}

/// Entry `(i, j)` of a symmetric matrix stored as its lower triangle.
#[inline]
fn sym(a: &[f64], n: usize, i: usize, j: usize) -> f64 {
    if i >= j {
        a[j * n + i]
    } else {
        a[i * n + j]
    }
}

/// One frame's factor: `l` (`nc × nc`), `y` (`nc × na` column-major),
/// `lm` (`na × na`).
struct Factor<'a> {
    l: &'a [f64],
    y: &'a [f64],
    lm: &'a [f64],
    nc: usize,
    na: usize,
}

impl Factor<'_> {
    /// `[r1; r2] = S⁻¹ [r1; r2]`.
    fn solve(&self, r1: &mut [f64], r2: &mut [f64]) {
        let (nc, na) = (self.nc, self.na);
        solve_lower(self.l, nc, r1);
        if na > 0 {
            let r2 = &mut r2[..na];
            for r in 0..na {
                r2[r] = dot(&self.y[r * nc..(r + 1) * nc], r1) - r2[r];
            }
            solve_lower(self.lm, na, r2);
            solve_lower_t(self.lm, na, r2);
            for r in 0..na {
                if r2[r] != 0.0 {
                    axpy(-r2[r], &self.y[r * nc..(r + 1) * nc], r1);
                }
            }
        }
        solve_lower_t(self.l, nc, r1);
    }
}

impl Solver<'_> {
    /// Number of complicating rows of frame `t` this iteration.
    pub(crate) fn complicating_count(&self, t: usize) -> usize {
        // cached by `update_weights` (a small integer, exact in an f64)
        self.counts.at(t)[0] as usize
    }

    /// True when frame `t` (`t >= 1`) couples to frame `t − 1` this iteration.
    fn couples(&self, t: usize) -> bool {
        let d = self.dims;
        let oc = d.p() + 2 * d.n();
        self.omega.at(t).iter().any(|v| *v != 0.0) || self.aug.at(t)[oc..].iter().any(|v| *v != 0.0)
    }

    fn factor_of(&self, t: usize) -> Factor<'_> {
        let na = self.complicating_count(t);
        let nc = self.dims.coupled_len();
        Factor {
            l: self.lfac.at(t),
            y: &self.yfac.at(t)[..nc * na],
            lm: &self.mfac.at(t)[..na * na],
            nc,
            na,
        }
    }

    /// Chooses the complicating rows and sets `w = z / s` on the others
    /// (0 on complicating and absent rows).
    ///
    /// A coupling row is complicating when its weight dominates the own
    /// diagonal (cost and bounds) of the variable it touches in either frame;
    /// of the rows on one variable only the one with the largest weight.
    pub(crate) fn update_weights(&mut self) {
        self.select_rows();
        let mr = self.dims.reduced_m();
        for t in 0..self.frames {
            let dense = self.dims.p() + 2 * self.dims.uncoupled_len();
            let (aug, mask) = (self.aug.at(t), self.mask.at(t));
            let na = aug.iter().filter(|a| **a != 0.0).count();
            let nj = mask[..dense].iter().filter(|m| **m != 0.0).count();
            let c = self.counts.at_mut(t);
            c[0] = (mr + na) as f64;
            c[1] = (mr + nj) as f64;
        }
        crate::ipm::choose_picks(self);
    }

    fn select_rows(&mut self) {
        let k = self.frames;
        let d = self.dims;
        let (p, nc, nu, q) = (d.p(), d.coupled_len(), d.uncoupled_len(), d.q());
        let first_diag = p + 2 * nu;
        let oc = p + 2 * d.n();
        for t in 0..k {
            let (s, z, mask) = (self.s.at(t), self.z.at(t), self.mask.at(t));
            let w = self.w.at_mut(t);
            let aug = self.aug.at_mut(t);
            for i in 0..w.len() {
                let active = mask[i] != 0.0;
                aug[i] = if active && i < first_diag { 1.0 } else { 0.0 };
                w[i] = if active && i >= first_diag {
                    z[i] / s[i]
                } else {
                    0.0
                };
            }
        }
        if q == 0 {
            return;
        }
        if self.path == Path::Schur {
            // every coupling row keeps its multiplier (banded elimination)
            for t in 0..k {
                let mask = self.mask.at(t);
                let (aug, w) = (self.aug.at_mut(t), self.w.at_mut(t));
                for i in oc..oc + q {
                    if mask[i] != 0.0 {
                        aug[i] = 1.0;
                        w[i] = 0.0;
                    }
                }
            }
            return;
        }
        let o = p + 2 * nu;
        for t in 0..k {
            for j in 0..nc {
                let own = |tt: usize, w: &[f64]| self.hc.at(tt)[j] + w[o + j] + w[o + nc + j];
                let w = self.w.at(t);
                let own_t = own(t, w);
                let own_prev = if t > 0 {
                    own(t - 1, self.w.at(t - 1))
                } else {
                    0.0
                };
                let (ce, cd) = (self.cpe.at(t), self.cpd.at(t));
                let mut best: Option<(usize, f64)> = None;
                for l in (j..q).step_by(nc) {
                    let wl = w[oc + l];
                    if wl == 0.0 {
                        continue;
                    }
                    let strong =
                        wl * cd[l] * cd[l] > own_t || (t > 0 && wl * ce[l] * ce[l] > own_prev);
                    if strong && best.is_none_or(|(_, b)| wl > b) {
                        best = Some((l, wl));
                    }
                }
                if let Some((l, _)) = best {
                    self.aug.at_mut(t)[oc + l] = 1.0;
                    self.w.at_mut(t)[oc + l] = 0.0;
                }
            }
        }
    }

    /// Factors the Newton system for the current iterate.
    pub(crate) fn factor(&mut self) -> Result<(), KktError> {
        match self.path {
            Path::Riccati => self.factor_riccati(),
            Path::Schur => self.factor_schur(),
        }
    }

    fn factor_riccati(&mut self) -> Result<(), KktError> {
        let d = self.dims;
        let k = self.frames;
        let (p, q, n) = (d.p(), d.q(), d.n());
        let (nc, nu, mr) = (d.coupled_len(), d.uncoupled_len(), d.reduced_m());
        let o_cpl = p + 2 * n;
        for t in 0..k {
            let om = self.omega.at_mut(t);
            om.fill(0.0);
            if t > 0 {
                let (w, ce, cd) = (self.w.at(t), self.cpe.at(t), self.cpd.at(t));
                for l in 0..q {
                    om[l % nc] += ce[l] * cd[l] * w[o_cpl + l];
                }
            }
        }
        // `pmat` holds X_{t−1} (lower) when `have_x`
        let mut have_x = false;
        for t in 0..k {
            let next_couples = t + 1 < k && self.couples(t + 1);
            let w = self.w.at(t);
            let lf = self.lfac.at_mut(t);
            lf.fill(0.0);
            let hc = self.hc.at(t);
            for j in 0..nc {
                lf[j * nc + j] = hc[j];
            }
            let tm = self.tmat.at(t);
            let hu = self.hu.at(t);
            for i in 0..nu {
                if hu[i] != 0.0 {
                    rank1_lower(lf, nc, hu[i], &tm[i * nc..(i + 1) * nc]);
                }
            }
            let o = p + 2 * nu;
            for j in 0..nc {
                lf[j * nc + j] += w[o + j] + w[o + nc + j];
            }
            let cd = self.cpd.at(t);
            for l in 0..q {
                let j = l % nc;
                lf[j * nc + j] += cd[l] * cd[l] * w[o_cpl + l];
            }
            if t + 1 < k {
                let (wn, ce) = (self.w.at(t + 1), self.cpe.at(t + 1));
                for l in 0..q {
                    let j = l % nc;
                    lf[j * nc + j] += ce[l] * ce[l] * wn[o_cpl + l];
                }
            }
            // relative to each pivot (a harmless rescaling), with an absolute
            // floor for variables that have neither cost nor bounds
            let reg = self.settings.static_reg;
            for j in 0..nc {
                lf[j * nc + j] += reg * (lf[j * nc + j] + 1.0);
            }
            let om = self.omega.at(t);
            if have_x {
                for c in 0..nc {
                    if om[c] == 0.0 {
                        continue;
                    }
                    for r in c..nc {
                        lf[c * nc + r] -= om[r] * self.pmat[c * nc + r] * om[c];
                    }
                }
            }
            cholesky(lf, nc).map_err(|_| KktError)?;

            // range-space factor of the complicating rows: Y = L⁻¹ Ĵᵀ
            let rows = rows_of!(self);
            let lf = self.lfac.at(t);
            let em = self.emat.at(t);
            let (s, z) = (self.s.at(t), self.z.at(t));
            let yf = self.yfac.at_mut(t);
            let mut na = 0;
            for r in 0..mr {
                let col = &mut yf[na * nc..(na + 1) * nc];
                col.copy_from_slice(&em[r * nc..(r + 1) * nc]);
                solve_lower(lf, nc, col);
                na += 1;
            }
            for row in rows.complicating(t) {
                let col = &mut yf[na * nc..(na + 1) * nc];
                match rows.coef(t, row) {
                    Coef::Dense(v, sign) => {
                        for (c, vi) in col.iter_mut().zip(v) {
                            *c = sign * *vi;
                        }
                    }
                    Coef::Coupling { j, e, d } => {
                        col.fill(0.0);
                        col[j] = d;
                        if t > 0 && have_x {
                            // − e (X Ω)_{j,:}
                            for c in 0..nc {
                                col[c] -= e * sym(self.pmat, nc, j, c) * om[c];
                            }
                        }
                    }
                }
                solve_lower(lf, nc, col);
                na += 1;
            }
            let yf = &self.yfac.at(t)[..na * nc];
            let mf = &mut self.mfac.at_mut(t)[..na * na];
            let mut mmax = 0.0f64;
            for c in 0..na {
                for r in c..na {
                    mf[c * na + r] = dot(&yf[r * nc..(r + 1) * nc], &yf[c * nc..(c + 1) * nc]);
                }
                mmax = mmax.max(mf[c * na + c]);
            }
            // D̂ = D + Ẽ X Ẽᵀ
            for (a, row) in rows.complicating(t).enumerate() {
                let c = mr + a;
                mf[c * na + c] += s[row] / z[row];
                if let (true, Coef::Coupling { j, e, .. }) = (t > 0 && have_x, rows.coef(t, row)) {
                    for (b, row2) in rows.complicating(t).enumerate().skip(a) {
                        if let Coef::Coupling { j: j2, e: e2, .. } = rows.coef(t, row2) {
                            mf[c * na + mr + b] += e * sym(self.pmat, nc, j, j2) * e2;
                        }
                    }
                }
            }
            for c in 0..mr {
                mf[c * na + c] += 1e-13 * mmax;
                // an equation with no coefficients (0 = b): its multiplier
                // decouples; a non-zero b then shows up as infeasibility
                if mf[c * na + c] <= 0.0 {
                    mf[c * na + c] = 1.0;
                }
            }
            cholesky(mf, na).map_err(|_| KktError)?;

            // X_t for the next frame
            have_x = false;
            if next_couples {
                have_x = true;
                let mf = &self.mfac.at(t)[..na * na];
                lower_inverse(lf, nc, self.jmat);
                let jm: &[f64] = self.jmat;
                // V = L_M⁻¹ Yᵀ, row r contiguous
                for r in 0..na {
                    let (done, cur) = self.vmat.split_at_mut(r * nc);
                    let vr = &mut cur[..nc];
                    vr.copy_from_slice(&yf[r * nc..(r + 1) * nc]);
                    for s in 0..r {
                        let c = mf[s * na + r];
                        if c != 0.0 {
                            axpy(-c, &done[s * nc..(s + 1) * nc], vr);
                        }
                    }
                    let inv = 1.0 / mf[r * na + r];
                    for v in vr.iter_mut() {
                        *v *= inv;
                    }
                }
                // U = V L⁻¹, row r contiguous
                for r in 0..na {
                    let vr = &self.vmat[r * nc..(r + 1) * nc];
                    let ur = &mut self.umat[r * nc..(r + 1) * nc];
                    for a in 0..nc {
                        ur[a] = dot(&jm[a * nc + a..(a + 1) * nc], &vr[a..]);
                    }
                }
                // X = L⁻ᵀL⁻¹ − UᵀU (lower)
                for b in 0..nc {
                    let jb = &jm[b * nc..(b + 1) * nc];
                    for a in b..nc {
                        self.pmat[b * nc + a] = dot(&jm[a * nc + a..(a + 1) * nc], &jb[a..]);
                    }
                }
                for r in 0..na {
                    let ur = &self.umat[r * nc..(r + 1) * nc];
                    rank1_lower(self.pmat, nc, -1.0, ur);
                }
            }
        }
        Ok(())
    }

    /// `out += B_{t}ᵀ [vx; vν]`: what frame `t`'s unknowns contribute to the
    /// equations of frame `t − 1`'s coupled variables.
    fn coupling_back(&self, t: usize, vx: &[f64], vnu: &[f64], out: &mut [f64]) {
        let mr = self.dims.reduced_m();
        let om = self.omega.at(t);
        for j in 0..out.len() {
            out[j] += om[j] * vx[j];
        }
        let rows = rows_of!(self);
        for (a, row) in rows.complicating(t).enumerate() {
            if let Coef::Coupling { j, e, .. } = rows.coef(t, row) {
                if row >= self.dims.p() + 2 * self.dims.n() {
                    out[j] += e * vnu[mr + a];
                }
            }
        }
    }

    /// `[wx; wν] −= B_t v`: what frame `t − 1`'s coupled variables `v`
    /// contribute to the equations of frame `t`.
    fn coupling_forward(&self, t: usize, v: &[f64], wx: &mut [f64], wnu: &mut [f64]) {
        let mr = self.dims.reduced_m();
        let om = self.omega.at(t);
        for j in 0..wx.len() {
            wx[j] -= om[j] * v[j];
        }
        let rows = rows_of!(self);
        for (a, row) in rows.complicating(t).enumerate() {
            if let Coef::Coupling { j, e, .. } = rows.coef(t, row) {
                if row >= self.dims.p() + 2 * self.dims.n() {
                    wnu[mr + a] -= e * v[j];
                }
            }
        }
    }

    /// Solves the factored system (the path's factorization) in place on
    /// one pair of buffers.
    fn tri_solve(&mut self, which: Buffers) {
        let (bx, by) = match which {
            Buffers::Step => (
                core::mem::take(&mut self.dx.data),
                core::mem::take(&mut self.dy.data),
            ),
            Buffers::Correction => (
                core::mem::take(&mut self.ex.data),
                core::mem::take(&mut self.ey.data),
            ),
        };
        let (sx, sy) = (self.dx.stride, self.dy.stride);
        if self.path == Path::Schur {
            self.solve_schur(bx, by, sy);
        } else {
            self.riccati_solve(bx, by, sx, sy);
        }
        match which {
            Buffers::Step => {
                self.dx.data = bx;
                self.dy.data = by;
            }
            Buffers::Correction => {
                self.ex.data = bx;
                self.ey.data = by;
            }
        }
    }

    /// The Riccati path's forward and backward sweeps over the frames, in
    /// place on `bx` (frame stride `sx`) and `by` (stride `sy`).
    fn riccati_solve(&mut self, bx: &mut [f64], by: &mut [f64], sx: usize, sy: usize) {
        let k = self.frames;
        let nc = self.dims.coupled_len();
        for t in 0..k {
            if t > 0 && self.couples(t) {
                let (prev, cur) = bx.split_at_mut(t * sx);
                self.coupling_forward(
                    t,
                    &prev[(t - 1) * sx..],
                    &mut cur[..sx],
                    &mut by[t * sy..(t + 1) * sy],
                );
            }
            self.factor_of(t)
                .solve(&mut bx[t * sx..(t + 1) * sx], &mut by[t * sy..(t + 1) * sy]);
        }
        let tvec = core::mem::take(&mut self.tvec);
        for t in (0..k.saturating_sub(1)).rev() {
            if !self.couples(t + 1) {
                continue;
            }
            let (tx, ty) = tvec.split_at_mut(nc);
            tx.fill(0.0);
            ty.fill(0.0);
            self.coupling_back(
                t + 1,
                &bx[(t + 1) * sx..(t + 2) * sx],
                &by[(t + 1) * sy..(t + 2) * sy],
                tx,
            );
            self.factor_of(t).solve(tx, ty);
            axpy(-1.0, tx, &mut bx[t * sx..(t + 1) * sx]);
            axpy(-1.0, ty, &mut by[t * sy..t * sy + ty.len()]);
        }
        self.tvec = tvec;
    }

    /// `(ex, ey) = (kx, ky) − K (dx, dy)` with the unregularized operator.
    fn kkt_residual(&mut self) {
        let d = self.dims;
        let k = self.frames;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        {
            let rows = rows_of!(self);
            for t in 0..k {
                rows.apply(t, self.dx.window(k), self.cv.at_mut(t));
            }
        }
        let w = self.w.window(k);
        for (c, wi) in self.cv.window_mut(k).iter_mut().zip(w) {
            *c *= *wi;
        }
        self.ex.window_mut(k).fill(0.0);
        {
            let rows = rows_of!(self);
            rows.apply_t(k, self.cv.window(k), self.ex.window_mut(k));
        }
        let ex_all = core::mem::take(&mut self.ex.data);
        for t in 0..k {
            let rows = rows_of!(self);
            let (v, nu_t) = (self.dx.at(t), self.dy.at(t));
            let (before, cur) = ex_all.split_at_mut(t * nc);
            let ex = &mut cur[..nc];
            add_reduced_hessian(self.hc.at(t), self.hu.at(t), self.tmat.at(t), v, ex);
            let em = self.emat.at(t);
            let ey = self.ey.at_mut(t);
            for rr in 0..mr {
                let er = &em[rr * nc..(rr + 1) * nc];
                if nu_t[rr] != 0.0 {
                    axpy(nu_t[rr], er, ex);
                }
                ey[rr] = dot(er, v);
            }
            let (s, z) = (self.s.at(t), self.z.at(t));
            let mut na = mr;
            for row in rows.complicating(t) {
                let nv = nu_t[na];
                let cx = match rows.coef(t, row) {
                    Coef::Dense(vec, sign) => {
                        if nv != 0.0 {
                            axpy(sign * nv, vec, ex);
                        }
                        sign * dot(vec, v)
                    }
                    Coef::Coupling { j, e, d } => {
                        ex[j] += d * nv;
                        let mut cx = d * v[j];
                        if t > 0 {
                            before[(t - 1) * nc + j] += e * nv;
                            cx += e * self.dx.at(t - 1)[j];
                        }
                        cx
                    }
                };
                ey[na] = cx - s[row] / z[row] * nv;
                na += 1;
            }
            let ky = self.ky.at(t);
            for c in 0..na {
                ey[c] = ky[c] - ey[c];
            }
            ey[na..].fill(0.0);
        }
        for (e, kx) in ex_all[..k * nc].iter_mut().zip(self.kx.window(k)) {
            *e = *kx - *e;
        }
        self.ex.data = ex_all;
    }

    /// Solves `K (dx, ν) = (kx, ky)` with the current factorization and
    /// iterative refinement: at most `refine_steps` steps, taken while the
    /// residual exceeds `1e-13·‖(kx, ky)‖` and each step reduces it.
    ///
    /// Near a degenerate vertex (more active rows on a frame than it has
    /// variables) the regularized factorization is a poor inverse and one
    /// or two steps leave the equality rows visibly off; the step count is
    /// a ceiling, not a fixed cost (well-conditioned solves stop at zero).
    pub(crate) fn kkt_solve(&mut self) {
        let k = self.frames;
        self.dx.window_mut(k).copy_from_slice(self.kx.window(k));
        self.dy.window_mut(k).copy_from_slice(self.ky.window(k));
        self.tri_solve(Buffers::Step);
        let scale = norm_inf(self.kx.window(k))
            .max(norm_inf(self.ky.window(k)))
            .max(f64::MIN_POSITIVE);
        let mut res = f64::INFINITY;
        for step in 0..=self.settings.refine_steps {
            self.kkt_residual();
            let new = norm_inf(self.ex.window(k)).max(norm_inf(self.ey.window(k)));
            let stalled = !(new < res);
            res = new;
            if step == self.settings.refine_steps || !(res > 1e-13 * scale) || stalled {
                break;
            }
            self.tri_solve(Buffers::Correction);
            axpy(1.0, self.ex.window(k), self.dx.window_mut(k));
            axpy(1.0, self.ey.window(k), self.dy.window_mut(k));
        }
        self.info.kkt_error = res / scale;
    }
}

/// Which buffer pair [`Solver::tri_solve`] works on.
#[derive(Clone, Copy)]
enum Buffers {
    Step,
    Correction,
}
