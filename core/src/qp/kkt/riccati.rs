//! The Riccati backend: a block-tridiagonal factorization of the Newton
//! system frame by frame, for any window length.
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
//! Kept per frame for the sweeps of the solves: `L`, `L_M` and `X_{t−1}`
//! (packed triangles). `Y` is formed one frame at a time for `L_M` and
//! `X_t` only; the solves apply it as `L⁻¹ Ĵᵀ`, with `Ĵ` from the rows'
//! coefficients, `Ω_t` and `X_{t−1}` (`nc (nc + 1) / 2` values a frame
//! instead of `Y`'s `nc·na`).
//!
//! Cost per frame `O(nc³)`: linear in the window length. Frames that do not
//! couple to the next skip `X` (the separable fast path). A small static
//! regularization keeps `Φ̂` positive definite; iterative refinement against
//! the unregularized operator removes its effect.

use super::system::{KktData, KktError, Weights};
use crate::linalg::{
    axpy, cholesky, dot, lower_inverse, rank1_lower, solve_lower, solve_lower_t, Tri,
};
use crate::qp::dims::Dims;
use crate::qp::layout::storage;
use crate::qp::rows::Coef;
use crate::qp::store::{Store, WindowStore, RESIDENT};

/// The slot of frame `t`'s factors: `t`, or `t % RESIDENT` with a window
/// store, whose records hold the others.
#[inline]
fn slot(d: &Dims, t: usize) -> usize {
    if d.window_store() {
        t % RESIDENT
    } else {
        t
    }
}

storage! {
    /// The Riccati backend's storage. The per-frame factors are lent to
    /// [`super::schur::Schur`] while that backend runs (they are the only
    /// large blocks, and only one backend runs per solve).
    pub(crate) struct Riccati<'w> |s| {
        /// `L` of `Φ̂_t = L Lᵀ`, packed lower ([`Tri::packed`]); frame `t`
        /// in slot [`slot`]`(t)` (with a window store, [`RESIDENT`] slots).
        l: resident(Tri::packed(s.nc).len()),
        /// `L_M` of `YᵀY + D̂ = L_M L_Mᵀ`, packed lower ([`Tri::packed`]).
        lm: resident(Tri::packed(s.na).len()),
        /// `Ω_t`: the diagonal block coupling frame `t − 1` to `t`, `nc`.
        omega: frames(s.nc),
        /// At frame `t`: `X_{t−1} = (S_{t−1}⁻¹)_xx` when frame `t` couples
        /// to `t − 1`, packed lower (symmetric); `L_{t−1}⁻¹` while
        /// [`Riccati::next_x`] builds it.
        x: resident(Tri::packed(s.nc).len()),
        /// The frame being factored: `Y = L⁻¹ Ĵᵀ`, then `V = L_M⁻¹ Yᵀ`,
        /// then `U = V L⁻¹`, in place, row `r` of `nc` values.
        v: reals(s.na * s.nc),
        /// One frame's right-hand side `[x; ν]` in the backward sweep.
        tvec: reals(s.nc + s.na),
        /// Four `nc` vectors of a frame's solve.
        svec: reals(4 * s.nc),
    }
}

impl Riccati<'_> {
    /// `(M, G)` capacity, in `f64`, of the factor blocks `lm` and `l` that
    /// the Schur backend borrows.
    pub(crate) const fn factor_capacity(d: &Dims) -> (usize, usize) {
        let (k, nc, na) = (d.max_frames(), d.coupled_len(), d.complicating_rows());
        (k * Tri::packed(na).len(), k * Tri::packed(nc).len())
    }

    /// True when frame `t` (`t >= 1`) couples to frame `t − 1` this iteration.
    fn couples(&self, kd: &KktData<'_>, wt: &Weights<'_>, t: usize) -> bool {
        let oc = kd.dims.coupling_rows().start;
        self.omega.at(t).iter().any(|v| *v != 0.0) || wt.aug.at(t)[oc..].iter().any(|v| *v != 0.0)
    }

    /// `[r1; r2] = S_t⁻¹ [r1; r2]` for frame `t` (`t >= 1` couples to
    /// `t − 1` when `have_x`), with `Y = L⁻¹ Ĵᵀ` applied through `Ĵ`:
    /// `u = Φ̂⁻¹ r1`, `r2 = L_M⁻ᵀ L_M⁻¹ (Ĵ u − r2)`,
    /// `r1 = Φ̂⁻¹ (r1 − Ĵᵀ r2)`.
    fn frame_solve(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        t: usize,
        have_x: bool,
        r1: &mut [f64],
        r2: &mut [f64],
    ) {
        let nc = kd.dims.coupled_len();
        let na = wt.complicating[t] as usize;
        let tc = Tri::packed(nc);
        let st = slot(&kd.dims, t);
        let l = self.l.at(st);
        solve_lower(l, tc, r1);
        if na > 0 {
            let r2 = &mut r2[..na];
            let (u, rest) = self.svec.split_at_mut(nc);
            let (g, rest) = rest.split_at_mut(nc);
            let (w, p) = rest.split_at_mut(nc);
            u.copy_from_slice(r1);
            solve_lower_t(l, tc, u);
            let jhat = Jhat {
                kd,
                wt,
                t,
                x: have_x.then(|| self.x.at(st)),
                omega: self.omega.at(t),
            };
            jhat.times(u, [w, p], r2);
            let tm = Tri::packed(na);
            let lm = &self.lm.at(st)[..tm.len()];
            solve_lower(lm, tm, r2);
            solve_lower_t(lm, tm, r2);
            jhat.transposed_times(r2, [w, p], g);
            solve_lower(l, tc, g);
            axpy(-1.0, g, r1);
        }
        solve_lower_t(l, tc, r1);
    }

    /// Factors the Newton system for the current iterate and weights,
    /// frame by frame: `Φ̂_t = L Lᵀ`, then the range-space factor of the
    /// complicating rows, then `X_t` when frame `t + 1` couples to `t`.
    ///
    /// With a `store`, frame `t`'s record goes to it once its `X_t` is
    /// formed; the store failing fails the factorization.
    pub(crate) fn factor(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        mut store: Store<'_, '_>,
    ) -> Result<(), KktError> {
        let k = kd.frames;
        self.couplings(kd, wt);
        // `x` of frame t holds X_{t−1} (lower) when `have_x`
        let mut have_x = false;
        for t in 0..k {
            let next_couples = t + 1 < k && self.couples(kd, wt, t + 1);
            self.pivot_block(kd, wt, t, have_x)?;
            let na = self.range_space(kd, wt, t, have_x)?;
            if next_couples {
                self.next_x(&kd.dims, t, na);
            }
            if let Some(st) = store.as_deref_mut() {
                self.record(&kd.dims, t, na, have_x, Transfer::Out(st))?;
            }
            have_x = next_couples;
        }
        Ok(())
    }

    /// Moves frame `t`'s record (`L`, `X_{t−1}` when `have_x`, `L_M` of its
    /// `na` complicating rows) between its slot and the store, at
    /// `t·`[`Dims::factor_record_len`]: `L`, then `X`, then `L_M`.
    fn record(
        &mut self,
        d: &Dims,
        t: usize,
        na: usize,
        have_x: bool,
        dir: Transfer<'_, '_>,
    ) -> Result<(), KktError> {
        let (st, tc) = (slot(d, t), Tri::packed(d.coupled_len()).len());
        let at = t * d.factor_record_len();
        let lm = Tri::packed(na).len();
        let parts: [(usize, &mut [f64]); 3] = [
            (at, self.l.at_mut(st)),
            (at + tc, if have_x { self.x.at_mut(st) } else { &mut [] }),
            (at + 2 * tc, &mut self.lm.at_mut(st)[..lm]),
        ];
        let ok = match dir {
            Transfer::Out(store) => parts.into_iter().all(|(a, v)| store.write(a, v).is_ok()),
            Transfer::In(store) => parts.into_iter().all(|(a, v)| store.read(a, v).is_ok()),
        };
        ok.then_some(()).ok_or(KktError)
    }

    /// `Ω_t` of every frame: the diagonal coupling of frame `t − 1`'s
    /// variables to frame `t`'s through the weighted coupling rows.
    fn couplings(&mut self, kd: &KktData<'_>, wt: &Weights<'_>) {
        let d = kd.dims;
        let (k, q, nc) = (kd.frames, d.q(), d.coupled_len());
        let rs = d.row_starts();
        for t in 0..k {
            let om = self.omega.at_mut(t);
            om.fill(0.0);
            if t > 0 {
                let (w, ce, cd) = (wt.w.at(t), kd.red.cpe.at(t), kd.red.cpd.at(t));
                for l in 0..q {
                    om[l % nc] += ce[l] * cd[l] * w[rs.cpl + l];
                }
            }
        }
    }

    /// `Φ̂_t = Φ_t − Ω X Ω = L Lᵀ` (`X = X_{t−1}` when `have_x`).
    fn pivot_block(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        t: usize,
        have_x: bool,
    ) -> Result<(), KktError> {
        let d = kd.dims;
        let (k, q) = (kd.frames, d.q());
        let (nc, nu) = (d.coupled_len(), d.uncoupled_len());
        let rs = d.row_starts();
        let w = wt.w.at(t);
        let tc = Tri::packed(nc);
        let st = slot(&d, t);
        let lf = self.l.at_mut(st);
        lf.fill(0.0);
        let hc = kd.red.hc.at(t);
        for j in 0..nc {
            lf[tc.at(j, j)] = hc[j];
        }
        let tm = kd.red.tmat.at(t);
        let hu = kd.red.hu.at(t);
        for i in 0..nu {
            if hu[i] != 0.0 {
                rank1_lower(lf, tc, hu[i], &tm[i * nc..(i + 1) * nc]);
            }
        }
        for j in 0..nc {
            lf[tc.at(j, j)] += w[rs.lo_c + j] + w[rs.hi_c + j];
        }
        let cd = kd.red.cpd.at(t);
        for l in 0..q {
            let j = l % nc;
            lf[tc.at(j, j)] += cd[l] * cd[l] * w[rs.cpl + l];
        }
        if t + 1 < k {
            let (wn, ce) = (wt.w.at(t + 1), kd.red.cpe.at(t + 1));
            for l in 0..q {
                let j = l % nc;
                lf[tc.at(j, j)] += ce[l] * ce[l] * wn[rs.cpl + l];
            }
        }
        // relative to each pivot (a harmless rescaling), with an absolute
        // floor for variables that have neither cost nor bounds
        let reg = kd.static_reg;
        for j in 0..nc {
            lf[tc.at(j, j)] += reg * (lf[tc.at(j, j)] + 1.0);
        }
        let om = self.omega.at(t);
        if have_x {
            let xp = self.x.at(st);
            for c in 0..nc {
                if om[c] == 0.0 {
                    continue;
                }
                for r in c..nc {
                    lf[tc.at(r, c)] -= om[r] * xp[tc.at(r, c)] * om[c];
                }
            }
        }
        cholesky(lf, tc).map_err(|_| KktError)?;
        Ok(())
    }

    /// `Y = L⁻¹ Ĵᵀ` and `YᵀY + D̂ = L_M L_Mᵀ` for frame `t`; returns the
    /// number of complicating rows `na`.
    fn range_space(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        t: usize,
        have_x: bool,
    ) -> Result<usize, KktError> {
        let (nc, mr) = (kd.dims.coupled_len(), kd.dims.reduced_m());
        let om = self.omega.at(t);
        // range-space factor of the complicating rows: Y = L⁻¹ Ĵᵀ
        let rows = kd.rows(&wt.aug);
        let st = slot(&kd.dims, t);
        let lf = self.l.at(st);
        let em = kd.red.emat.at(t);
        let (s, z) = (kd.s.at(t), kd.z.at(t));
        let xp = self.x.at(st);
        let yf = &mut *self.v;
        let tc = Tri::packed(nc);
        let mut na = 0;
        for r in 0..mr {
            let col = &mut yf[na * nc..(na + 1) * nc];
            col.copy_from_slice(&em[r * nc..(r + 1) * nc]);
            solve_lower(lf, tc, col);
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
                            col[c] -= e * tc.sym(xp, j, c) * om[c];
                        }
                    }
                }
            }
            solve_lower(lf, tc, col);
            na += 1;
        }
        let yf = &self.v[..na * nc];
        let tm = Tri::packed(na);
        let mf = &mut self.lm.at_mut(st)[..tm.len()];
        let mut mmax = 0.0f64;
        for c in 0..na {
            for r in c..na {
                mf[tm.at(r, c)] = dot(&yf[r * nc..(r + 1) * nc], &yf[c * nc..(c + 1) * nc]);
            }
            mmax = mmax.max(mf[tm.at(c, c)]);
        }
        // D̂ = D + Ẽ X Ẽᵀ
        for (a, row) in rows.complicating(t).enumerate() {
            let c = mr + a;
            mf[tm.at(c, c)] += s[row] / z[row];
            if let (true, Coef::Coupling { j, e, .. }) = (t > 0 && have_x, rows.coef(t, row)) {
                for (b, row2) in rows.complicating(t).enumerate().skip(a) {
                    if let Coef::Coupling { j: j2, e: e2, .. } = rows.coef(t, row2) {
                        mf[tm.at(mr + b, c)] += e * tc.sym(xp, j, j2) * e2;
                    }
                }
            }
        }
        for c in 0..mr {
            let cc = tm.at(c, c);
            mf[cc] += 1e-13 * mmax;
            // an equation with no coefficients (0 = b): its multiplier
            // decouples; a non-zero b then shows up as infeasibility
            if mf[cc] <= 0.0 {
                mf[cc] = 1.0;
            }
        }
        cholesky(mf, tm).map_err(|_| KktError)?;
        Ok(na)
    }

    /// `X_t = L⁻ᵀ(I − Y (YᵀY + D̂)⁻¹ Yᵀ) L⁻¹` into frame `t + 1`'s `x`
    /// (`na` complicating rows in frame `t`, `Y` in `v`): `L⁻¹` first, in
    /// that `x`; `V` over `Y`, `U` over `V`, and `L⁻ᵀL⁻¹` over `L⁻¹`, each
    /// entry written after the last read of the one it replaces.
    fn next_x(&mut self, d: &Dims, t: usize, na: usize) {
        let nc = d.coupled_len();
        let (st, next) = (slot(d, t), slot(d, t + 1));
        let lf = self.l.at(st);
        let (tm, tc) = (Tri::packed(na), Tri::packed(nc));
        let mf = &self.lm.at(st)[..tm.len()];
        let jm = self.x.at_mut(next);
        lower_inverse(lf, tc, jm, tc);
        // V = L_M⁻¹ Yᵀ, row r contiguous
        for r in 0..na {
            let (done, cur) = self.v.split_at_mut(r * nc);
            let vr = &mut cur[..nc];
            for s in 0..r {
                let c = mf[tm.at(r, s)];
                if c != 0.0 {
                    axpy(-c, &done[s * nc..(s + 1) * nc], vr);
                }
            }
            let inv = 1.0 / mf[tm.at(r, r)];
            for v in vr.iter_mut() {
                *v *= inv;
            }
        }
        // U = V L⁻¹, row r contiguous: u_a reads v_a.. only
        for r in 0..na {
            let vr = &mut self.v[r * nc..(r + 1) * nc];
            for a in 0..nc {
                vr[a] = dot(&jm[tc.col(a, a)], &vr[a..]);
            }
        }
        // X = L⁻ᵀL⁻¹ − UᵀU (lower): X_ab reads columns a and b of L⁻¹
        // from row a on, so column by column, top down, overwrites only
        // what no later entry reads
        for b in 0..nc {
            for a in b..nc {
                jm[tc.at(a, b)] = dot(&jm[tc.col(a, a)], &jm[tc.col(b, a)]);
            }
        }
        for r in 0..na {
            let ur = &self.v[r * nc..(r + 1) * nc];
            rank1_lower(jm, tc, -1.0, ur);
        }
    }

    /// The slot (in the frame's multipliers), variable and `e` of every
    /// complicating coupling row of frame `t`: the rows of `Ẽ_t`.
    fn strong_coupling<'a>(
        kd: &'a KktData<'a>,
        wt: &'a Weights<'a>,
        t: usize,
    ) -> impl Iterator<Item = (usize, usize, f64)> + 'a {
        let (mr, oc) = (kd.dims.reduced_m(), kd.dims.coupling_rows().start);
        let rows = kd.rows(&wt.aug);
        rows.complicating(t)
            .enumerate()
            .filter_map(move |(a, row)| match rows.coef(t, row) {
                Coef::Coupling { j, e, .. } if row >= oc => Some((mr + a, j, e)),
                _ => None,
            })
    }

    /// The forward and backward sweeps over the frames, in
    /// place on `bx` (frame stride `sx`) and `by` (stride `sy`); with a
    /// `store`, each frame's record is read back before its step of each
    /// sweep, and the store failing fails the solve.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        kd: &KktData<'_>,
        wt: &Weights<'_>,
        bx: &mut [f64],
        by: &mut [f64],
        sx: usize,
        sy: usize,
        mut store: Store<'_, '_>,
    ) -> Result<(), KktError> {
        let k = kd.frames;
        let nc = kd.dims.coupled_len();
        for t in 0..k {
            let have_x = t > 0 && self.couples(kd, wt, t);
            if let Some(st) = store.as_deref_mut() {
                let na = wt.complicating[t] as usize;
                self.record(&kd.dims, t, na, have_x, Transfer::In(st))?;
            }
            if have_x {
                let (prev, cur) = bx.split_at_mut(t * sx);
                // [wx; wν] −= B_t v: what frame t − 1's coupled variables v
                // contribute to the equations of frame t
                let (v, wx) = (&prev[(t - 1) * sx..], &mut cur[..sx]);
                let wnu = &mut by[t * sy..(t + 1) * sy];
                let om = self.omega.at(t);
                for j in 0..wx.len() {
                    wx[j] -= om[j] * v[j];
                }
                for (slot, j, e) in Self::strong_coupling(kd, wt, t) {
                    wnu[slot] -= e * v[j];
                }
            }
            self.frame_solve(
                kd,
                wt,
                t,
                have_x,
                &mut bx[t * sx..(t + 1) * sx],
                &mut by[t * sy..(t + 1) * sy],
            );
        }
        let tvec = core::mem::take(&mut self.tvec);
        let mut read = Ok(());
        // whether frame t + 1 couples to t; frame t's own is the next one's
        let mut next_couples = k > 1 && self.couples(kd, wt, k - 1);
        for t in (0..k.saturating_sub(1)).rev() {
            let have_x = t > 0 && self.couples(kd, wt, t);
            if !core::mem::replace(&mut next_couples, have_x) {
                continue;
            }
            if let Some(st) = store.as_deref_mut() {
                let na = wt.complicating[t] as usize;
                read = self.record(&kd.dims, t, na, have_x, Transfer::In(st));
                if read.is_err() {
                    break;
                }
            }
            let (tx, ty) = tvec.split_at_mut(nc);
            tx.fill(0.0);
            ty.fill(0.0);
            // t_x = B_{t+1}ᵀ [x; ν]_{t+1}: what frame t + 1's unknowns
            // contribute to the equations of frame t's coupled variables
            let vx = &bx[(t + 1) * sx..(t + 2) * sx];
            let vnu = &by[(t + 1) * sy..(t + 2) * sy];
            let om = self.omega.at(t + 1);
            for j in 0..tx.len() {
                tx[j] += om[j] * vx[j];
            }
            for (slot, j, e) in Self::strong_coupling(kd, wt, t + 1) {
                tx[j] += e * vnu[slot];
            }
            self.frame_solve(kd, wt, t, have_x, tx, ty);
            axpy(-1.0, tx, &mut bx[t * sx..(t + 1) * sx]);
            axpy(-1.0, ty, &mut by[t * sy..t * sy + ty.len()]);
        }
        self.tvec = tvec;
        read
    }
}

/// Which way [`Riccati::record`] moves a record.
enum Transfer<'a, 's> {
    /// From the slot to the store.
    Out(&'a mut (dyn WindowStore + 's)),
    /// From the store to the slot.
    In(&'a mut (dyn WindowStore + 's)),
}

/// Frame `t`'s `Ĵ = J_t − Ẽ X Ω` (rows: the reduced equalities, then the
/// complicating rows in order; a coupling row on `x_j` is `d e_jᵀ −
/// e (X Ω)_{j,:}`, its second term only when `x` is `X_{t−1}`).
struct Jhat<'a> {
    kd: &'a KktData<'a>,
    wt: &'a Weights<'a>,
    t: usize,
    x: Option<&'a [f64]>,
    omega: &'a [f64],
}

impl Jhat<'_> {
    /// `out = Ĵ u − out`; `w` and `p` are scratch (`nc`).
    fn times(&self, u: &[f64], [w, p]: [&mut [f64]; 2], out: &mut [f64]) {
        let (kd, t) = (self.kd, self.t);
        let (nc, mr) = (kd.dims.coupled_len(), kd.dims.reduced_m());
        let em = kd.red.emat.at(t);
        for r in 0..mr {
            out[r] = dot(&em[r * nc..(r + 1) * nc], u) - out[r];
        }
        // p = X (Ω ∘ u), when some coupling row needs it
        if let Some(x) = self.x {
            for (wj, (o, uj)) in w.iter_mut().zip(self.omega.iter().zip(u)) {
                *wj = o * uj;
            }
            sym_times(x, Tri::packed(nc), w, p);
        }
        let rows = kd.rows(&self.wt.aug);
        for (a, row) in rows.complicating(t).enumerate() {
            let o = &mut out[mr + a];
            *o = match rows.coef(t, row) {
                Coef::Dense(v, sign) => sign * dot(v, u),
                Coef::Coupling { j, e, d } => match self.x {
                    Some(_) => d * u[j] - e * p[j],
                    None => d * u[j],
                },
            } - *o;
        }
    }

    /// `g = Ĵᵀ r`; `h` and `p` are scratch (`nc`).
    fn transposed_times(&self, r: &[f64], [h, p]: [&mut [f64]; 2], g: &mut [f64]) {
        let (kd, t) = (self.kd, self.t);
        let (nc, mr) = (kd.dims.coupled_len(), kd.dims.reduced_m());
        let em = kd.red.emat.at(t);
        g.fill(0.0);
        for a in 0..mr {
            if r[a] != 0.0 {
                axpy(r[a], &em[a * nc..(a + 1) * nc], g);
            }
        }
        // h_j = Σ e r over the coupling rows on x_j
        h.fill(0.0);
        let rows = kd.rows(&self.wt.aug);
        for (a, row) in rows.complicating(t).enumerate() {
            let ra = r[mr + a];
            match rows.coef(t, row) {
                Coef::Dense(v, sign) => {
                    if ra != 0.0 {
                        axpy(sign * ra, v, g);
                    }
                }
                Coef::Coupling { j, e, d } => {
                    g[j] += d * ra;
                    h[j] += e * ra;
                }
            }
        }
        if let Some(x) = self.x {
            sym_times(x, Tri::packed(nc), h, p);
            for (gj, (o, pj)) in g.iter_mut().zip(self.omega.iter().zip(p.iter())) {
                *gj -= o * pj;
            }
        }
    }
}

/// `out = X w` for a symmetric `X` stored as its packed lower triangle,
/// column by column.
fn sym_times(x: &[f64], tc: Tri, w: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for c in 0..tc.n {
        let col = &x[tc.col(c, c)];
        out[c] += col[0] * w[c] + dot(&col[1..], &w[c + 1..]);
        if w[c] != 0.0 {
            axpy(w[c], &col[1..], &mut out[c + 1..]);
        }
    }
}
