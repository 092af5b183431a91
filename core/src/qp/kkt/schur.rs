//! The dual Schur-complement factorization of the Newton system, for short
//! windows whose reduced Hessian is diagonal (no cost on the uncoupled
//! variables, as in the muscle problem).
//!
//! Per coupled variable `j` the frames form a small banded system: the
//! variable's cost and bound weights on the diagonal, and its coupling rows
//! with their multipliers kept explicit (`c·dx − (s/z) ν = g`). Eliminating
//! `x_0, ν_{R_1}, x_1, ν_{R_2}, …` in that order only ever factors
//! `π̄ > 0` and `Q = diag(s/z)_R + e_R e_Rᵀ/π̄` (a few rows): no `z/s` of an
//! active rate row, whose elimination into the Hessian would cancel
//! catastrophically, and the multipliers come out directly. The result is
//! the per-variable tridiagonal `Φ_j = L D Lᵀ` and its inverse `G_j`.
//!
//! The complicating rows `J` (reduced equalities and dense inequality rows,
//! ~16 per frame at paper size) are then handled by
//!
//! ```text
//! M = J Φ⁻¹ Jᵀ + D,   ν_J = M⁻¹ (J u − r_J),   u = Φ_aug⁻¹ [r_x; g],
//! [dx; ν_c] = [u; ν_c(u)] − Φ_aug⁻¹ [Jᵀ ν_J; 0]
//! ```
//!
//! with `M` dense of size `Σ_t na_t`. Cost per iteration
//! `≈ k² na² nc + (k na)³/3`, far below the Riccati sweep's `k nc³` for short
//! windows; a window without coupling rows factors frame by frame.

use super::riccati::Riccati;
use super::system::{KktData, KktError, Weights};
use crate::linalg::{axpy, axpy4, cholesky, dot, solve_lower, solve_lower_t, Tri};
use crate::qp::layout::storage;
use crate::qp::rows::Coef;

storage! {
    /// The Schur backend's storage. `g`, `j`, `m` and `ell` are the Riccati
    /// backend's blocks `l`, `x`, `lm` and `omega`, lent for the solves that
    /// use this backend ([`Schur::borrow_from`]).
    pub(crate) struct Schur<'w> |s| {
        /// `G_j = Φ_j⁻¹`, all `k × k` entries per variable, `[t][s][j]`
        /// (`t >= s`); needs `k² nc` of the lent `k nc (nc + 1) / 2`.
        g: lent(Tri::packed(s.nc).len()),
        /// `J` per frame, variable-major: `J[j·na + a]` is the coefficient
        /// of `x_{t,j}` in row `a` (`na` the frame's `J` rows: its reduced
        /// equalities and dense rows); needs `nc·na` of the lent
        /// `nc (nc + 1) / 2`.
        j: lent(Tri::packed(s.nc).len()),
        /// `M = J Φ⁻¹ Jᵀ + D`: per frame (a window without coupling rows),
        /// else one `n_tot × n_tot` matrix from the start (packed lower,
        /// [`Tri::packed`]).
        m: lent(Tri::packed(s.na).len()),
        /// Multipliers `ℓ_t` of the tridiagonal `Φ_j = L D Lᵀ`, `nc`.
        ell: lent(s.nc),
        /// Full pivots `D` of `Φ_j = L D Lᵀ`, `nc`.
        pivot: frames(s.nc),
        /// Final pivots `π̄` of the per-variable eliminations, `nc`.
        pbar: frames(s.nc),
        /// Transformed right-hand sides `β` of the banded solve, `nc`.
        beta: frames(s.nc),
        /// Multiplier slots of a correction.
        corr_y: frames(s.slots),
        /// Slot of each coupling row of one frame, `q`.
        slot: indices(s.q),
        /// Frame 0's right-hand sides and `Σ_{R_1} e ν` per variable, `2 nc`.
        b0: reals(2 * s.nc),
        /// The window's `ν_J` packed contiguously.
        packed: frames(s.na),
        /// A window vector of coupled variables (a correction).
        corr_x: frames(s.nc),
    }
}

/// Most coupling rows per variable and frame the banded elimination takes.
pub(crate) const MAX_ROWS_PER_VAR: usize = 4;

/// The coupling rows of one variable in one frame: `e` (0 in frame 0), `d`,
/// `σ = s/z`, and their slots in the frame's multiplier vector.
#[derive(Clone, Copy)]
struct VarRows {
    n: usize,
    e: [f64; MAX_ROWS_PER_VAR],
    d: [f64; MAX_ROWS_PER_VAR],
    sig: [f64; MAX_ROWS_PER_VAR],
    slot: [usize; MAX_ROWS_PER_VAR],
}

impl VarRows {
    /// Cholesky factor of `Q = diag(σ) + e eᵀ / π̄` (lower, `n × n`).
    fn q_factor(&self, pbar: f64) -> Result<[f64; MAX_ROWS_PER_VAR * MAX_ROWS_PER_VAR], KktError> {
        let n = self.n;
        let mut q = [0.0f64; MAX_ROWS_PER_VAR * MAX_ROWS_PER_VAR];
        for c in 0..n {
            for r in c..n {
                q[c * n + r] =
                    self.e[r] * self.e[c] / pbar + if r == c { self.sig[r] } else { 0.0 };
            }
        }
        cholesky(&mut q[..n * n], Tri::full(n)).map_err(|_| KktError)?;
        Ok(q)
    }
}

/// Number of rows of `J` in frame `t`: reduced equalities and the dense
/// rows that exist. They are the first slots of the frame's multipliers.
#[inline]
fn j_count(wt: &Weights<'_>, t: usize) -> usize {
    wt.j_rows[t] as usize
}

/// `Σ_t` [`j_count`]: the order of `M`.
fn schur_size(kd: &KktData<'_>, wt: &Weights<'_>) -> usize {
    (0..kd.frames).map(|t| j_count(wt, t)).sum()
}

/// [`schur_size`] from the masks, before the counts are set, and the most
/// [`j_count`] of a frame.
fn schur_size_from_masks(kd: &KktData<'_>) -> (usize, usize) {
    let d = kd.dims;
    let dense = d.dense_rows().end;
    (0..kd.frames)
        .map(|t| {
            d.reduced_m()
                + kd.red.mask.at(t)[..dense]
                    .iter()
                    .filter(|m| **m != 0.0)
                    .count()
        })
        .fold((0, 0), |(sum, most), rows| (sum + rows, most.max(rows)))
}

/// The own diagonal of `x_{t,j}`: cost, bound weights, regularization.
fn own_diag(kd: &KktData<'_>, wt: &Weights<'_>, t: usize, j: usize) -> f64 {
    let d = kd.dims;
    let (lower, upper) = (d.coupled_lower_rows().start, d.coupled_upper_rows().start);
    let w = wt.w.at(t);
    let a = kd.red.hc.at(t)[j] + w[lower + j] + w[upper + j];
    a + kd.static_reg * (a + 1.0)
}

impl<'w> Schur<'w> {
    /// Takes the Riccati backend's factor blocks for the solves on this
    /// backend.
    pub(crate) fn borrow_from(&mut self, r: &mut Riccati<'w>) {
        // a lent block is cut into frames with the borrower's stride
        debug_assert_eq!(
            [self.g.stride, self.j.stride, self.m.stride, self.ell.stride],
            [r.l.stride, r.x.stride, r.lm.stride, r.omega.stride]
        );
        self.g.data = core::mem::take(&mut r.l.data);
        self.j.data = core::mem::take(&mut r.x.data);
        self.m.data = core::mem::take(&mut r.lm.data);
        self.ell.data = core::mem::take(&mut r.omega.data);
    }

    /// Gives the blocks of [`Schur::borrow_from`] back.
    pub(crate) fn give_back(&mut self, r: &mut Riccati<'w>) {
        r.l.data = core::mem::take(&mut self.g.data);
        r.x.data = core::mem::take(&mut self.j.data);
        r.lm.data = core::mem::take(&mut self.m.data);
        r.omega.data = core::mem::take(&mut self.ell.data);
    }
}

impl Schur<'_> {
    /// `(applies, cheaper)`: whether the Schur backend can take the window
    /// of `kd` (no Hessian on the uncoupled variables, at most
    /// [`MAX_ROWS_PER_VAR`] coupling rows per variable, `M`, the
    /// tridiagonal inverses and each frame's `J` fit the factor blocks it
    /// borrows), and whether a
    /// flop estimate says it is cheaper. `couples`: the window has a
    /// coupling row.
    pub(crate) fn fits(kd: &KktData<'_>, couples: bool) -> (bool, bool) {
        let d = kd.dims;
        let k = kd.frames;
        let nc = d.coupled_len();
        // with a window store its blocks (the lent factors) are not there
        if d.window_store()
            || nc == 0
            || kd.red.hu.window(k).iter().any(|h| *h != 0.0)
            || d.q() > MAX_ROWS_PER_VAR * nc
        {
            return (false, false);
        }
        let (n_tot, most) = schur_size_from_masks(kd);
        let separable = !couples;
        let m_need = if separable {
            0
        } else {
            Tri::packed(n_tot).len()
        };
        let (m_capacity, g_capacity) = Riccati::factor_capacity(&d);
        if m_need > m_capacity || k * k * nc > g_capacity || most * nc > Tri::packed(nc).len() {
            return (false, false);
        }
        let na = (n_tot as f64) / (k as f64);
        let (kf, ncf, nt) = (k as f64, nc as f64, n_tot as f64);
        let schur = if separable {
            kf * (na * na * ncf + na * na * na / 3.0)
        } else {
            kf * kf * na * na * ncf + nt * nt * nt / 3.0
        };
        let strong = if separable { 0.0 } else { ncf / 4.0 };
        let sweep = if separable {
            0.0
        } else {
            kf * (2.0 * ncf * ncf * ncf / 3.0 + 2.0 * (na + strong) * ncf * ncf)
        };
        let riccati = kf * (ncf * ncf * ncf / 3.0 + (na + strong) * ncf * ncf) + sweep;
        (true, schur <= riccati)
    }

    /// Fills `slot` with the multiplier slot of every coupling row of frame
    /// `t` that exists (they follow the `J` rows in slot order).
    fn coupling_slots(&mut self, kd: &KktData<'_>, wt: &Weights<'_>, t: usize) {
        let d = kd.dims;
        let oc = d.coupling_rows().start;
        let mut slot = j_count(wt, t) as u32;
        let mask = kd.red.mask.at(t);
        for l in 0..d.q() {
            if mask[oc + l] != 0.0 {
                self.slot[l] = slot;
                slot += 1;
            }
        }
    }

    /// The coupling rows of variable `j` in frame `t` (after
    /// [`Self::coupling_slots`] for `t`).
    fn var_rows(&self, kd: &KktData<'_>, t: usize, j: usize) -> VarRows {
        let d = kd.dims;
        let (nc, q) = (d.coupled_len(), d.q());
        let oc = d.coupling_rows().start;
        let (mask, s, z) = (kd.red.mask.at(t), kd.s.at(t), kd.z.at(t));
        let (ce, cd) = (kd.red.cpe.at(t), kd.red.cpd.at(t));
        let mut v = VarRows {
            n: 0,
            e: [0.0; MAX_ROWS_PER_VAR],
            d: [0.0; MAX_ROWS_PER_VAR],
            sig: [0.0; MAX_ROWS_PER_VAR],
            slot: [0; MAX_ROWS_PER_VAR],
        };
        for l in (j..q).step_by(nc) {
            if mask[oc + l] != 0.0 {
                let i = v.n;
                v.e[i] = if t > 0 { ce[l] } else { 0.0 };
                v.d[i] = cd[l];
                v.sig[i] = s[oc + l] / z[oc + l];
                v.slot[i] = self.slot[l] as usize;
                v.n += 1;
            }
        }
        v
    }

    /// Factors the Newton system on this backend: the per-variable
    /// tridiagonals, `J`, then `M` (per frame without coupling rows, else
    /// for the whole window through `G_j = Φ_j⁻¹`).
    ///
    /// `J` depends only on the reduced problem and its masks (its rows are
    /// the reduced equalities and the dense rows that exist), not on the
    /// iterate: it is built when `*j_ready` is false (the first factor of a
    /// solve), which then becomes true.
    pub(crate) fn factor(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        couples: bool,
        j_ready: &mut bool,
    ) -> Result<(), KktError> {
        self.tridiagonals(kd, wt, couples)?;
        if !*j_ready {
            self.j_blocks(kd, wt);
            *j_ready = true;
        }
        if !couples {
            return self.m_per_frame(kd, wt);
        }
        self.inverses(kd);
        self.m_window(kd, wt)
    }

    /// Per variable: pivots π̄ (`pbar`), full pivots D (`pivot`) and
    /// multipliers ℓ (`ell`) of the tridiagonal `Φ_j = L D Lᵀ`.
    fn tridiagonals(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        couples: bool,
    ) -> Result<(), KktError> {
        let (k, nc) = (kd.frames, kd.dims.coupled_len());
        for t in 0..k {
            if !couples {
                for j in 0..nc {
                    let p = own_diag(kd, wt, t, j);
                    if !(p > 0.0 && p.is_finite()) {
                        return Err(KktError);
                    }
                    self.pivot.at_mut(t)[j] = p;
                    self.pbar.at_mut(t)[j] = p;
                    self.ell.at_mut(t)[j] = 0.0;
                }
                continue;
            }
            self.coupling_slots(kd, wt, t);
            for j in 0..nc {
                let rows = self.var_rows(kd, t, j);
                let own = own_diag(kd, wt, t, j);
                let (delta, ell, full_prev) = if t == 0 || rows.n == 0 {
                    let mut s = 0.0;
                    for r in 0..rows.n {
                        s += rows.d[r] * rows.d[r] / rows.sig[r];
                    }
                    let full_prev = if t > 0 { self.pbar.at(t - 1)[j] } else { 0.0 };
                    (s, 0.0, full_prev)
                } else {
                    let pbar = self.pbar.at(t - 1)[j];
                    let qf = rows.q_factor(pbar)?;
                    let mut v = rows.d;
                    solve_lower(&qf[..rows.n * rows.n], Tri::full(rows.n), &mut v[..rows.n]);
                    let delta = dot(&v[..rows.n], &v[..rows.n]);
                    let (mut num, mut den) = (0.0, pbar);
                    for r in 0..rows.n {
                        num += rows.e[r] * rows.d[r] / rows.sig[r];
                        den += rows.e[r] * rows.e[r] / rows.sig[r];
                    }
                    (delta, num / den, den)
                };
                if t > 0 {
                    self.pivot.at_mut(t - 1)[j] = full_prev;
                }
                self.ell.at_mut(t)[j] = ell;
                let pbar = own + delta;
                if !(pbar > 0.0 && pbar.is_finite()) {
                    return Err(KktError);
                }
                self.pbar.at_mut(t)[j] = pbar;
            }
        }
        for j in 0..nc {
            let p = self.pbar.at(k - 1)[j];
            self.pivot.at_mut(k - 1)[j] = p;
        }
        Ok(())
    }

    /// `J` per frame, variable-major: `J[j·na + a]` is the coefficient of
    /// `x_{t,j}` in row `a` (so products vectorize over rows).
    fn j_blocks(&mut self, kd: &KktData<'_>, wt: &Weights<'_>) {
        let (k, nc, mr) = (kd.frames, kd.dims.coupled_len(), kd.dims.reduced_m());
        for t in 0..k {
            let na = j_count(wt, t);
            let rows = kd.rows(&wt.aug);
            let em = kd.red.emat.at(t);
            let jf = self.j.at_mut(t);
            for r in 0..mr {
                for j in 0..nc {
                    jf[j * na + r] = em[r * nc + j];
                }
            }
            for (a, row) in rows.complicating(t).enumerate() {
                if let Coef::Dense(v, sign) = rows.coef(t, row) {
                    for j in 0..nc {
                        jf[j * na + mr + a] = sign * v[j];
                    }
                }
            }
        }
    }

    /// `M_t = J_t Φ⁻¹ J_tᵀ + D_t` per frame of a window without coupling
    /// rows (`Φ` diagonal), one rank-1 update per variable, and its
    /// Cholesky factor (packed lower triangle).
    fn m_per_frame(&mut self, kd: &KktData<'_>, wt: &Weights<'_>) -> Result<(), KktError> {
        let (k, nc) = (kd.frames, kd.dims.coupled_len());
        for t in 0..k {
            let na = j_count(wt, t);
            let dd = self.pivot.at(t);
            let jf = self.j.at(t);
            let tm = Tri::packed(na);
            let mf = &mut self.m.at_mut(t)[..tm.len()];
            mf.fill(0.0);
            // four variables per pass over a column, in order: every entry
            // sees the terms of variables 0, 1, … one after the other (a zero
            // term leaves a finite entry as it is)
            let mut j0 = 0;
            while j0 < nc {
                let jb = (nc - j0).min(4);
                let jj = |c: usize| j0 + c.min(jb - 1);
                let mut inv = [0.0f64; 4];
                for c in 0..jb {
                    inv[c] = 1.0 / dd[j0 + c];
                }
                for b in 0..na {
                    let mut f = [0.0f64; 4];
                    for c in 0..jb {
                        f[c] = jf[(j0 + c) * na + b] * inv[c];
                    }
                    if f.iter().all(|v| *v == 0.0) {
                        continue;
                    }
                    let x = |c: usize| &jf[jj(c) * na + b..(jj(c) + 1) * na];
                    axpy4(f, [x(0), x(1), x(2), x(3)], &mut mf[tm.col(b, b)]);
                }
                j0 += jb;
            }
            self.finish_m_block(kd, wt, t, 0, na, true);
            cholesky(&mut self.m.at_mut(t)[..tm.len()], tm).map_err(|_| KktError)?;
        }
        Ok(())
    }

    /// `G_j = Φ_j⁻¹`, all `k × k` entries, stored `[t][s][j]` (`t >= s`) in `g`.
    fn inverses(&mut self, kd: &KktData<'_>) {
        let (k, nc) = (kd.frames, kd.dims.coupled_len());
        let g = &mut self.g.data[..k * k * nc];
        {
            let dd = |t: usize| &self.pivot.data[t * nc..(t + 1) * nc];
            let ell = |t: usize| &self.ell.data[t * nc..(t + 1) * nc];
            for t in (0..k).rev() {
                let (dt, gt) = (dd(t), t * k * nc + t * nc);
                for j in 0..nc {
                    let mut v = 1.0 / dt[j];
                    if t + 1 < k {
                        let l1 = ell(t + 1)[j];
                        v += l1 * l1 * g[(t + 1) * k * nc + (t + 1) * nc + j];
                    }
                    g[gt + j] = v;
                }
                // G_{s,t} = −ℓ_{s+1} G_{s+1,t} for s < t, stored at [t][s]
                for s in (0..t).rev() {
                    let l1 = ell(s + 1);
                    for j in 0..nc {
                        let next = g[t * k * nc + (s + 1) * nc + j];
                        g[t * k * nc + s * nc + j] = -l1[j] * next;
                    }
                }
            }
        }
    }

    /// `M = J Φ⁻¹ Jᵀ + D` for the whole window, one rank-1 update per
    /// variable and pair of frames, and its Cholesky factor.
    fn m_window(&mut self, kd: &KktData<'_>, wt: &Weights<'_>) -> Result<(), KktError> {
        let (k, nc) = (kd.frames, kd.dims.coupled_len());
        let n_tot = schur_size(kd, wt);
        let tm = Tri::packed(n_tot);
        self.m.data[..tm.len()].fill(0.0);
        let mut off_t = 0;
        for t in 0..k {
            let na_t = j_count(wt, t);
            let mut off_s = 0;
            for s in 0..=t {
                let na_s = j_count(wt, s);
                let gts = &self.g.data[t * k * nc + s * nc..t * k * nc + (s + 1) * nc];
                let (jt, js) = (self.j.at(t), self.j.at(s));
                let mf = &mut self.m.data[..tm.len()];
                // column (s, b), rows (t, a): lower triangle since t >= s;
                // four variables per pass, in order
                let mut j0 = 0;
                while j0 < nc {
                    let jb = (nc - j0).min(4);
                    let jj = |c: usize| j0 + c.min(jb - 1);
                    for b in 0..na_s {
                        let mut f = [0.0f64; 4];
                        for c in 0..jb {
                            f[c] = js[jj(c) * na_s + b] * gts[jj(c)];
                        }
                        if f.iter().all(|v| *v == 0.0) {
                            continue;
                        }
                        let a0 = if s == t { b } else { 0 };
                        let start = tm.at(off_t + a0, off_s + b);
                        let x = |c: usize| &jt[jj(c) * na_t + a0..(jj(c) + 1) * na_t];
                        axpy4(
                            f,
                            [x(0), x(1), x(2), x(3)],
                            &mut mf[start..start + na_t - a0],
                        );
                    }
                    j0 += jb;
                }
                off_s += na_s;
            }
            off_t += na_t;
        }
        let mut off = 0;
        for t in 0..k {
            self.finish_m_block(kd, wt, t, off, n_tot, false);
            off += j_count(wt, t);
        }
        cholesky(&mut self.m.data[..tm.len()], tm).map_err(|_| KktError)
    }

    /// Adds `D` (`s/z` of the dense rows, and a tiny dual regularization of
    /// the equality rows) to frame `t`'s diagonal block of `M`, which starts
    /// at slot `off` of an `n × n` matrix (`own`: the frame's own block in
    /// `m.at(t)`, `off = 0`).
    fn finish_m_block(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        t: usize,
        off: usize,
        n: usize,
        own: bool,
    ) {
        let d = kd.dims;
        let mr = d.reduced_m();
        let dense = d.dense_rows().end;
        let na = j_count(wt, t);
        let (s, z, mask) = (kd.s.at(t), kd.z.at(t), kd.red.mask.at(t));
        let tm = Tri::packed(if own { na } else { n });
        let mf = if own {
            &mut self.m.at_mut(t)[..tm.len()]
        } else {
            &mut self.m.data[..tm.len()]
        };
        let diag = |a: usize| tm.at(off + a, off + a);
        let mut mmax = 0.0f64;
        for a in 0..na {
            mmax = mmax.max(mf[diag(a)]);
        }
        for a in 0..mr {
            mf[diag(a)] += 1e-13 * mmax;
            // an equation with no coefficients (0 = b): its multiplier
            // decouples; a non-zero b then shows up as infeasibility
            if mf[diag(a)] <= 0.0 {
                mf[diag(a)] = 1.0;
            }
        }
        let mut c = mr;
        for row in 0..dense {
            if mask[row] != 0.0 {
                mf[diag(c)] += s[row] / z[row];
                c += 1;
            }
        }
    }

    /// Solves the per-variable banded systems in place: on entry `x` holds
    /// the right-hand sides of the coupled variables' equations (window) and
    /// the coupling slots of `y` (frame `t` at `t · sy`) those of the
    /// coupling rows; on return `x` and the coupling multipliers.
    fn banded_solve(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        couples: bool,
        x: &mut [f64],
        y: &mut [f64],
        sy: usize,
    ) -> Result<(), KktError> {
        let k = kd.frames;
        let nc = kd.dims.coupled_len();
        if !couples {
            // no rate rows: Φ is diagonal
            for t in 0..k {
                let dd = self.pivot.at(t);
                for (v, dv) in x[t * nc..(t + 1) * nc].iter_mut().zip(dd) {
                    *v /= *dv;
                }
            }
            return Ok(());
        }
        self.banded_forward(kd, wt, x, y, sy)?;
        self.banded_backward(kd, wt, x, y, sy)
    }

    /// The forward sweep of [`Schur::banded_solve`]: `β_t` (in `beta`)
    /// with `π̄_t x_t + Σ_{R_{t+1}} e ν = β_t`.
    fn banded_forward(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        x: &[f64],
        y: &[f64],
        sy: usize,
    ) -> Result<(), KktError> {
        let (k, nc) = (kd.frames, kd.dims.coupled_len());
        for t in 0..k {
            self.coupling_slots(kd, wt, t);
            for j in 0..nc {
                let rows = self.var_rows(kd, t, j);
                let b = x[t * nc + j];
                if t == 0 {
                    self.b0[j] = b;
                    self.b0[nc + j] = 0.0;
                }
                let gt = &y[t * sy..(t + 1) * sy];
                let beta = if t == 0 || rows.n == 0 {
                    let mut s = b;
                    for r in 0..rows.n {
                        s += rows.d[r] * gt[rows.slot[r]] / rows.sig[r];
                    }
                    s
                } else {
                    let pbar = self.pbar.at(t - 1)[j];
                    let bprev = self.beta.at(t - 1)[j];
                    let qf = rows.q_factor(pbar)?;
                    let n = rows.n;
                    let mut v = [0.0f64; MAX_ROWS_PER_VAR];
                    for r in 0..n {
                        v[r] = gt[rows.slot[r]] - rows.e[r] * bprev / pbar;
                    }
                    solve_lower(&qf[..n * n], Tri::full(n), &mut v[..n]);
                    solve_lower_t(&qf[..n * n], Tri::full(n), &mut v[..n]);
                    b + dot(&rows.d[..n], &v[..n])
                };
                self.beta.at_mut(t)[j] = beta;
            }
        }
        Ok(())
    }

    /// The backward sweep of [`Schur::banded_solve`]: `x_t`, then `ν_{R_t}`
    /// and `x_{t−1}`.
    fn banded_backward(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        x: &mut [f64],
        y: &mut [f64],
        sy: usize,
    ) -> Result<(), KktError> {
        let (k, nc) = (kd.frames, kd.dims.coupled_len());
        for j in 0..nc {
            x[(k - 1) * nc + j] = self.beta.at(k - 1)[j] / self.pbar.at(k - 1)[j];
        }
        for t in (0..k).rev() {
            self.coupling_slots(kd, wt, t);
            for j in 0..nc {
                let rows = self.var_rows(kd, t, j);
                if rows.n == 0 {
                    if t > 0 {
                        x[(t - 1) * nc + j] = self.beta.at(t - 1)[j] / self.pbar.at(t - 1)[j];
                    }
                    continue;
                }
                let n = rows.n;
                let xt = x[t * nc + j];
                let gt = &mut y[t * sy..(t + 1) * sy];
                if t == 0 {
                    // ν = (d x_0 − g)/σ, but the dominant row from x_0's own
                    // equation a x_0 + Σ d ν + Σ_{R_1} e ν = b, which has no
                    // 1/σ amplification of the error in x_0
                    let mut s = 0;
                    let mut total = own_diag(kd, wt, 0, j);
                    for r in 0..n {
                        gt[rows.slot[r]] = (rows.d[r] * xt - gt[rows.slot[r]]) / rows.sig[r];
                        let wr = rows.d[r] * rows.d[r] / rows.sig[r];
                        total += wr;
                        if wr > rows.d[s] * rows.d[s] / rows.sig[s] {
                            s = r;
                        }
                    }
                    let ws = rows.d[s] * rows.d[s] / rows.sig[s];
                    if ws > total - ws {
                        let mut rest = own_diag(kd, wt, 0, j) * xt + self.b0[nc + j];
                        for r in 0..n {
                            if r != s {
                                rest += rows.d[r] * gt[rows.slot[r]];
                            }
                        }
                        gt[rows.slot[s]] = (self.b0[j] - rest) / rows.d[s];
                    }
                } else {
                    let pbar = self.pbar.at(t - 1)[j];
                    let bprev = self.beta.at(t - 1)[j];
                    let qf = rows.q_factor(pbar)?;
                    let mut v = [0.0f64; MAX_ROWS_PER_VAR];
                    for r in 0..n {
                        v[r] = rows.d[r] * xt - gt[rows.slot[r]] + rows.e[r] * bprev / pbar;
                    }
                    solve_lower(&qf[..n * n], Tri::full(n), &mut v[..n]);
                    solve_lower_t(&qf[..n * n], Tri::full(n), &mut v[..n]);
                    let mut ev = 0.0;
                    for r in 0..n {
                        gt[rows.slot[r]] = v[r];
                        ev += rows.e[r] * v[r];
                    }
                    if t == 1 {
                        self.b0[nc + j] = ev;
                    }
                    x[(t - 1) * nc + j] = (bprev - ev) / pbar;
                }
            }
        }
        Ok(())
    }

    /// Solves `[Φ_aug Jᵀ; J −D] [x; ν] = [bx; by]` in place on the Schur
    /// path; `by` holds frame `t`'s slots (`J` rows, then coupling rows) at
    /// `t · sy`.
    pub(crate) fn solve(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        couples: bool,
        bx: &mut [f64],
        by: &mut [f64],
        sy: usize,
    ) {
        let k = kd.frames;
        let nc = kd.dims.coupled_len();
        let bx = &mut bx[..k * nc];
        // (u, ν_c) = Φ_aug⁻¹ [bx; g]; the J right-hand side becomes J u − bJ
        if self.banded_solve(kd, wt, couples, bx, by, sy).is_err() {
            return;
        }
        let separable = !couples;
        let n_tot = schur_size(kd, wt);
        let mut off = 0;
        for t in 0..k {
            let na = j_count(wt, t);
            let jf = self.j.at(t);
            let u = &bx[t * nc..(t + 1) * nc];
            let yt = &mut by[t * sy..t * sy + na];
            for v in yt.iter_mut() {
                *v = -*v;
            }
            for j in 0..nc {
                if u[j] != 0.0 {
                    axpy(u[j], &jf[j * na..(j + 1) * na], yt);
                }
            }
            if separable {
                let tm = Tri::packed(na);
                let mf = &self.m.at(t)[..tm.len()];
                solve_lower(mf, tm, yt);
                solve_lower_t(mf, tm, yt);
            } else {
                self.packed.data[off..off + na].copy_from_slice(yt);
            }
            off += na;
        }
        if !separable {
            let tm = Tri::packed(n_tot);
            let mf = &self.m.data[..tm.len()];
            let nu = &mut self.packed.data[..n_tot];
            solve_lower(mf, tm, nu);
            solve_lower_t(mf, tm, nu);
            let mut off = 0;
            for t in 0..k {
                let na = j_count(wt, t);
                by[t * sy..t * sy + na].copy_from_slice(&self.packed.data[off..off + na]);
                off += na;
            }
        }
        // [x; ν_c] −= Φ_aug⁻¹ [Jᵀ ν_J; 0]
        let corr = core::mem::take(&mut self.corr_x.data);
        let cy = core::mem::take(&mut self.corr_y.data);
        cy[..k * sy].fill(0.0);
        for t in 0..k {
            let na = j_count(wt, t);
            let jf = self.j.at(t);
            let c = &mut corr[t * nc..(t + 1) * nc];
            let nu_t = &by[t * sy..t * sy + na];
            for j in 0..nc {
                c[j] = dot(&jf[j * na..(j + 1) * na], nu_t);
            }
        }
        let ok = self
            .banded_solve(kd, wt, couples, &mut corr[..k * nc], cy, sy)
            .is_ok();
        if ok {
            axpy(-1.0, &corr[..k * nc], bx);
            for t in 0..k {
                let na = j_count(wt, t);
                for i in t * sy + na..(t + 1) * sy {
                    by[i] -= cy[i];
                }
            }
        }
        self.corr_x.data = corr;
        self.corr_y.data = cy;
    }
}
