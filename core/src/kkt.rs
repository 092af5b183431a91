//! The Newton (KKT) system of the reduced window QP and its block-tridiagonal
//! factorization.
//!
//! With the inequality multipliers eliminated (`W = Z S⁻¹`), each iteration
//! solves
//!
//! ```text
//! [ Φ  Eᵀ ] [dx]   [r_x]      Φ = H̃ + Cᵀ W C: block-tridiagonal over frames,
//! [ E  0  ] [dy] = [r_y]      with diagonal off-diagonal blocks Ω_t
//! ```
//!
//! Frame by frame (a Riccati-like forward sweep whose "state" is the previous
//! frame's coupled variables), `S_t = K_t − B_t S_{t−1}⁻¹ B_t`, where only the
//! `Φ` block changes: `Φ̂_t = Φ_t − Ω_t X_{t−1} Ω_t` with `X = (S⁻¹)_xx`. Each
//! `S_t` is factored in range-space form: `Φ̂ = L Lᵀ`, `Y = L⁻¹ Eᵀ`,
//! `YᵀY = L_M L_Mᵀ`. Then `X = L⁻ᵀ (I − Y M⁻¹ Yᵀ) L⁻¹` and, with
//! `J = L⁻¹ Ω` and `U = L_M⁻¹ Yᵀ J`, `Ω X Ω = JᵀJ − UᵀU`.
//! Cost per frame `O(nc³)`: linear in the window length. Frames without
//! coupling to the next skip `X` entirely (the separable fast path).
//!
//! A small static regularization keeps `Φ̂` positive definite; iterative
//! refinement against the unregularized operator removes its effect.

use crate::linalg::{axpy, cholesky, dot, lower_inverse_scaled, norm_inf, solve_lower, solve_lower_t};
use crate::rows::rows_of;
use crate::workspace::Solver;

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

/// `[r1; r2] = S⁻¹ [r1; r2]` for one frame's factor (`l`: `nc × nc`,
/// `y`: `nc × mr` column-major, `lm`: `mr × mr`).
fn s_inv(l: &[f64], y: &[f64], lm: &[f64], nc: usize, mr: usize, r1: &mut [f64], r2: &mut [f64]) {
    solve_lower(l, nc, r1);
    if mr > 0 {
        for r in 0..mr {
            r2[r] = dot(&y[r * nc..(r + 1) * nc], r1) - r2[r];
        }
        solve_lower(lm, mr, r2);
        solve_lower_t(lm, mr, r2);
        for r in 0..mr {
            if r2[r] != 0.0 {
                axpy(-r2[r], &y[r * nc..(r + 1) * nc], r1);
            }
        }
    }
    solve_lower_t(l, nc, r1);
}

impl Solver<'_> {
    /// Sets `w = z / s` on the active rows (0 elsewhere).
    pub(crate) fn update_weights(&mut self) {
        let k = self.frames;
        let (s, z, mask) = (self.s.window(k), self.z.window(k), self.mask.window(k));
        for (i, w) in self.w.window_mut(k).iter_mut().enumerate() {
            *w = if mask[i] != 0.0 { z[i] / s[i] } else { 0.0 };
        }
    }

    /// Factors the Newton system for the current weights `w`.
    pub(crate) fn factor(&mut self) -> Result<(), KktError> {
        let d = self.dims;
        let k = self.frames;
        let (p, q, n) = (d.p(), d.q(), d.n());
        let (nc, nu, mr) = (d.coupled_len(), d.uncoupled_len(), d.reduced_m());
        let o_cpl = p + 2 * n;
        for t in 0..k {
            let om = self.omega.at_mut(t);
            om.fill(0.0);
            if t > 0 {
                let (w, ce, cd, mask) = (self.w.at(t), self.cpe.at(t), self.cpd.at(t), self.mask.at(t));
                for l in 0..q {
                    if mask[o_cpl + l] != 0.0 {
                        om[l % nc] += ce[l] * cd[l] * w[o_cpl + l];
                    }
                }
            }
        }
        let mut pending = false;
        for t in 0..k {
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
                let wt = hu[i] + w[p + i] + w[p + nu + i];
                if wt != 0.0 {
                    rank1_lower(lf, nc, wt, &tm[i * nc..(i + 1) * nc]);
                }
            }
            let gm = self.gmat.at(t);
            for r in 0..p {
                if w[r] != 0.0 {
                    rank1_lower(lf, nc, w[r], &gm[r * nc..(r + 1) * nc]);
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
            if pending {
                for c in 0..nc {
                    for r in c..nc {
                        lf[c * nc + r] -= self.pmat[c * nc + r];
                    }
                }
            }
            cholesky(lf, nc).map_err(|_| KktError)?;
            let lf = self.lfac.at(t);

            // range-space factor of the equalities
            let em = self.emat.at(t);
            let yf = self.yfac.at_mut(t);
            for r in 0..mr {
                let col = &mut yf[r * nc..(r + 1) * nc];
                col.copy_from_slice(&em[r * nc..(r + 1) * nc]);
                solve_lower(lf, nc, col);
            }
            let mf = self.mfac.at_mut(t);
            let mut mmax = 0.0f64;
            for c in 0..mr {
                for r in c..mr {
                    mf[c * mr + r] = dot(&yf[r * nc..(r + 1) * nc], &yf[c * nc..(c + 1) * nc]);
                }
                mmax = mmax.max(mf[c * mr + c]);
            }
            for c in 0..mr {
                mf[c * mr + c] += 1e-13 * mmax;
            }
            cholesky(mf, mr).map_err(|_| KktError)?;

            // P_{t+1} = Ω X Ω for the next frame
            pending = false;
            if t + 1 < k {
                let om = self.omega.at(t + 1);
                if om.iter().any(|v| *v != 0.0) {
                    pending = true;
                    let yf = self.yfac.at(t);
                    let mf = self.mfac.at(t);
                    lower_inverse_scaled(lf, nc, om, self.jmat);
                    let jm: &[f64] = self.jmat;
                    // V = L_M⁻¹ Yᵀ, row r contiguous
                    for r in 0..mr {
                        let (done, cur) = self.vmat.split_at_mut(r * nc);
                        let vr = &mut cur[..nc];
                        vr.copy_from_slice(&yf[r * nc..(r + 1) * nc]);
                        for s in 0..r {
                            let c = mf[s * mr + r];
                            if c != 0.0 {
                                axpy(-c, &done[s * nc..(s + 1) * nc], vr);
                            }
                        }
                        let inv = 1.0 / mf[r * mr + r];
                        for v in vr.iter_mut() {
                            *v *= inv;
                        }
                    }
                    // U = V J, row r contiguous
                    for r in 0..mr {
                        let vr = &self.vmat[r * nc..(r + 1) * nc];
                        let ur = &mut self.umat[r * nc..(r + 1) * nc];
                        for a in 0..nc {
                            ur[a] = dot(&jm[a * nc + a..(a + 1) * nc], &vr[a..]);
                        }
                    }
                    // P = JᵀJ − UᵀU (lower)
                    for b in 0..nc {
                        let jb = &jm[b * nc..(b + 1) * nc];
                        for a in b..nc {
                            self.pmat[b * nc + a] = dot(&jm[a * nc + a..(a + 1) * nc], &jb[a..]);
                        }
                    }
                    for r in 0..mr {
                        let ur = &self.umat[r * nc..(r + 1) * nc];
                        rank1_lower(self.pmat, nc, -1.0, ur);
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves the factored block-tridiagonal system in place on `(bx, by)`,
    /// which hold `frames · nc` and `frames · mr` values.
    fn tri_solve(&mut self, which: Buffers) {
        let d = self.dims;
        let k = self.frames;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        let (bx, by) = match which {
            Buffers::Step => (&mut self.dx, &mut self.dy),
            Buffers::Correction => (&mut self.ex, &mut self.ey),
        };
        for t in 0..k {
            if t > 0 {
                let om = self.omega.at(t);
                let (prev, cur) = bx.data.split_at_mut(t * nc);
                let pv = &prev[(t - 1) * nc..];
                for j in 0..nc {
                    cur[j] -= om[j] * pv[j];
                }
            }
            s_inv(
                self.lfac.at(t),
                self.yfac.at(t),
                self.mfac.at(t),
                nc,
                mr,
                bx.at_mut(t),
                by.at_mut(t),
            );
        }
        for t in (0..k.saturating_sub(1)).rev() {
            let om = self.omega.at(t + 1);
            if om.iter().all(|v| *v == 0.0) {
                continue;
            }
            let (tx, ty) = self.tvec.split_at_mut(nc);
            let next = bx.at(t + 1);
            for j in 0..nc {
                tx[j] = om[j] * next[j];
            }
            ty.fill(0.0);
            s_inv(self.lfac.at(t), self.yfac.at(t), self.mfac.at(t), nc, mr, tx, ty);
            axpy(-1.0, tx, bx.at_mut(t));
            axpy(-1.0, ty, by.at_mut(t));
        }
    }

    /// `(ex, ey) = (kx, ky) − K (dx, dy)` with the unregularized operator.
    fn kkt_residual(&mut self) {
        let d = self.dims;
        let k = self.frames;
        let (nc, nu, mr, r) = (d.coupled_len(), d.uncoupled_len(), d.reduced_m(), d.rows());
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
        debug_assert_eq!(self.cv.window(k).len(), k * r);
        let ex = self.ex.window_mut(k);
        ex.fill(0.0);
        {
            let rows = rows_of!(self);
            rows.apply_t(k, self.cv.window(k), self.ex.window_mut(k));
        }
        for t in 0..k {
            let (v, yv) = (self.dx.at(t), self.dy.at(t));
            let ex = self.ex.at_mut(t);
            let hc = self.hc.at(t);
            for j in 0..nc {
                ex[j] += hc[j] * v[j];
            }
            let (hu, tm) = (self.hu.at(t), self.tmat.at(t));
            for i in 0..nu {
                if hu[i] != 0.0 {
                    let ti = &tm[i * nc..(i + 1) * nc];
                    axpy(hu[i] * dot(ti, v), ti, ex);
                }
            }
            let em = self.emat.at(t);
            let ey = self.ey.at_mut(t);
            for rr in 0..mr {
                let er = &em[rr * nc..(rr + 1) * nc];
                if yv[rr] != 0.0 {
                    axpy(yv[rr], er, ex);
                }
                ey[rr] = dot(er, v);
            }
            let (kx, ky) = (self.kx.at(t), self.ky.at(t));
            for j in 0..nc {
                ex[j] = kx[j] - ex[j];
            }
            for rr in 0..mr {
                ey[rr] = ky[rr] - ey[rr];
            }
        }
    }

    /// Solves `K (dx, dy) = (kx, ky)` with the current factorization and
    /// `refine_steps` steps of iterative refinement.
    pub(crate) fn kkt_solve(&mut self) {
        let k = self.frames;
        self.dx.window_mut(k).copy_from_slice(self.kx.window(k));
        self.dy.window_mut(k).copy_from_slice(self.ky.window(k));
        self.tri_solve(Buffers::Step);
        let scale = norm_inf(self.kx.window(k)).max(norm_inf(self.ky.window(k))).max(f64::MIN_POSITIVE);
        let mut res = 0.0;
        for step in 0..=self.settings.refine_steps {
            self.kkt_residual();
            res = norm_inf(self.ex.window(k)).max(norm_inf(self.ey.window(k)));
            if step == self.settings.refine_steps || !(res > 1e-15 * scale) {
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
