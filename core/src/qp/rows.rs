//! The inequality rows of the reduced problem and their operators `C v` and
//! `Cᵀ w`.
//!
//! Per frame the rows are, in order (`R = p + 2n + q`):
//!
//! | rows | coefficients on the coupled variables `x_t` |
//! |---|---|
//! | `0 .. p` | `G̃ = G_c − G_u T` |
//! | `p .. p+nu` | `σ_i T_i` (lower bound of uncoupled `u_i = ū_i − T_i x_t`) |
//! | `p+nu .. p+2nu` | `−σ_i T_i` (its upper bound) |
//! | `p+2nu .. p+2nu+nc` | `−e_j` (lower bound of `x_j`) |
//! | `.. p+2n` | `+e_j` (upper bound) |
//! | `p+2n .. R` | `d_l` on `x_t`, `e_l` on `x_{t−1}` (coupling) |
//!
//! Absent rows (`mask = 0`) give 0 and take no multiplier.

use super::dims::Dims;
use super::layout::PerFrame;
use super::reduce::Reduced;
use crate::linalg::{axpy, dot};

/// Borrowed view of the row data of a window.
pub(crate) struct Rows<'a> {
    dims: Dims,
    tmat: &'a PerFrame<'a>,
    gmat: &'a PerFrame<'a>,
    mask: &'a PerFrame<'a>,
    cpe: &'a PerFrame<'a>,
    cpd: &'a PerFrame<'a>,
    aug: &'a PerFrame<'a>,
    /// Per frame: the scale of each uncoupled-bound row pair (`nu`), see
    /// [`Reduced::reduce`].
    tscale: &'a PerFrame<'a>,
    /// Per frame: the number of coupling rows that exist.
    cpl_count: &'a [u32],
}

/// Coefficients of one row on the window's coupled variables.
#[derive(Clone, Copy)]
pub(crate) enum Coef<'a> {
    /// `sign · vec · x_t`.
    Dense(&'a [f64], f64),
    /// `e x_{t−1,j} + d x_{t,j}` (`e` ignored for frame 0).
    Coupling { j: usize, e: f64, d: f64 },
}

impl<'a> Rows<'a> {
    /// The rows of the reduced problem `red` with the complicating rows `aug`.
    pub(crate) fn new(dims: Dims, red: &'a Reduced<'a>, aug: &'a PerFrame<'a>) -> Rows<'a> {
        Rows {
            dims,
            tmat: &red.tmat,
            gmat: &red.gmat,
            mask: &red.mask,
            cpe: &red.cpe,
            cpd: &red.cpd,
            aug,
            tscale: &red.tscale,
            cpl_count: &red.cpl_count[..],
        }
    }

    /// The inequality rows of frame `t` kept in range-space form (complicating
    /// rows) this iteration, in increasing order: the dense rows that exist,
    /// then the selected coupling rows.
    pub(crate) fn complicating(&self, t: usize) -> impl Iterator<Item = usize> + 'a {
        let aug = self.aug.at(t);
        // the coupled bounds between the dense and the coupling rows are
        // never complicating; the coupling rows only where some exist
        let (dense, cpl) = (self.dims.dense_rows().end, self.dims.coupling_rows());
        let cpl_end = if self.cpl_count[t] > 0 {
            cpl.end
        } else {
            cpl.start
        };
        (0..dense)
            .chain(cpl.start..cpl_end)
            .filter(move |r| aug[*r] != 0.0)
    }

    /// Coefficients `(vec, sign)` of dense row `row` of frame `t` (a
    /// general row or an uncoupled bound, `row < dense_rows().end`): the row
    /// is `sign · vec · x_t`.
    pub(crate) fn dense(&self, t: usize, row: usize) -> (&'a [f64], f64) {
        let d = &self.dims;
        let (nc, nu) = (d.coupled_len(), d.uncoupled_len());
        let lo_u = d.uncoupled_lower_rows();
        debug_assert!(row < d.dense_rows().end);
        if row < lo_u.start {
            (&self.gmat.at(t)[row * nc..(row + 1) * nc], 1.0)
        } else {
            let i = (row - lo_u.start) % nu;
            let sign = if row < lo_u.end { 1.0 } else { -1.0 };
            (
                &self.tmat.at(t)[i * nc..(i + 1) * nc],
                sign * self.tscale.at(t)[i],
            )
        }
    }

    /// Coefficients of row `row` of frame `t`.
    pub(crate) fn coef(&self, t: usize, row: usize) -> Coef<'a> {
        let d = &self.dims;
        let nc = d.coupled_len();
        let oc = d.coupling_rows().start;
        if row < d.dense_rows().end {
            let (vec, sign) = self.dense(t, row);
            Coef::Dense(vec, sign)
        } else if row >= oc {
            let l = row - oc;
            Coef::Coupling {
                j: l % nc,
                e: self.cpe.at(t)[l],
                d: self.cpd.at(t)[l],
            }
        } else {
            // coupled-variable bounds: never complicating
            let lo_c = d.coupled_lower_rows();
            let j = (row - lo_c.start) % nc;
            let d = if row < lo_c.end { -1.0 } else { 1.0 };
            Coef::Coupling { j, e: 0.0, d }
        }
    }

    /// `out = (C v)_t` for frame `t`; `v` is the window's coupled-variable
    /// vector (`frames · nc`), `out` has `R` entries.
    pub(crate) fn apply(&self, t: usize, v: &[f64], out: &mut [f64]) {
        let d = &self.dims;
        let (nc, nu) = (d.coupled_len(), d.uncoupled_len());
        let rs = d.row_starts();
        let vt = &v[t * nc..(t + 1) * nc];
        let mask = self.mask.at(t);
        let g = self.gmat.at(t);
        for r in d.general_rows() {
            out[r] = if mask[r] != 0.0 {
                dot(&g[r * nc..(r + 1) * nc], vt)
            } else {
                0.0
            };
        }
        let (tm, ts) = (self.tmat.at(t), self.tscale.at(t));
        for i in 0..nu {
            let need = mask[rs.lo_u + i] != 0.0 || mask[rs.hi_u + i] != 0.0;
            let tv = if need {
                ts[i] * dot(&tm[i * nc..(i + 1) * nc], vt)
            } else {
                0.0
            };
            out[rs.lo_u + i] = if mask[rs.lo_u + i] != 0.0 { tv } else { 0.0 };
            out[rs.hi_u + i] = if mask[rs.hi_u + i] != 0.0 { -tv } else { 0.0 };
        }
        for j in 0..nc {
            out[rs.lo_c + j] = if mask[rs.lo_c + j] != 0.0 {
                -vt[j]
            } else {
                0.0
            };
            out[rs.hi_c + j] = if mask[rs.hi_c + j] != 0.0 { vt[j] } else { 0.0 };
        }
        if self.cpl_count[t] == 0 {
            out[rs.cpl..rs.cpl + d.q()].fill(0.0);
            return;
        }
        let (ce, cd) = (self.cpe.at(t), self.cpd.at(t));
        // row l acts on variable l % nc: j cycles through 0..nc
        let mut j = 0;
        for l in 0..d.q() {
            out[rs.cpl + l] = if mask[rs.cpl + l] != 0.0 {
                let mut val = cd[l] * vt[j];
                if t > 0 {
                    val += ce[l] * v[(t - 1) * nc + j];
                }
                val
            } else {
                0.0
            };
            j = if j + 1 == nc { 0 } else { j + 1 };
        }
    }

    /// `out += Cᵀ w` over the whole window; `w` has `frames · R` entries,
    /// `out` has `frames · nc`.
    pub(crate) fn apply_t(&self, frames: usize, w: &[f64], out: &mut [f64]) {
        let nc = self.dims.coupled_len();
        for t in 0..frames {
            self.apply_t_frame(t, frames, w, &mut out[t * nc..(t + 1) * nc]);
        }
    }

    /// `out += (Cᵀ w)_t`, the part of `Cᵀ w` on frame `t`'s variables: its
    /// own rows, and the `e` terms of frame `t + 1`'s coupling rows.
    pub(crate) fn apply_t_frame(&self, t: usize, frames: usize, w: &[f64], out: &mut [f64]) {
        let d = &self.dims;
        let (nc, nu, r, q) = (d.coupled_len(), d.uncoupled_len(), d.rows(), d.q());
        let rs = d.row_starts();
        let wt = &w[t * r..(t + 1) * r];
        let mask = self.mask.at(t);
        let g = self.gmat.at(t);
        for row in d.general_rows() {
            if mask[row] != 0.0 && wt[row] != 0.0 {
                axpy(wt[row], &g[row * nc..(row + 1) * nc], out);
            }
        }
        let (tm, ts) = (self.tmat.at(t), self.tscale.at(t));
        for i in 0..nu {
            let c =
                ts[i] * (mask[rs.lo_u + i] * wt[rs.lo_u + i] - mask[rs.hi_u + i] * wt[rs.hi_u + i]);
            if c != 0.0 {
                axpy(c, &tm[i * nc..(i + 1) * nc], out);
            }
        }
        for j in 0..nc {
            out[j] += mask[rs.hi_c + j] * wt[rs.hi_c + j] - mask[rs.lo_c + j] * wt[rs.lo_c + j];
        }
        // row l acts on variable l % nc: j cycles through 0..nc
        let cd = self.cpd.at(t);
        let mut j = 0;
        for l in 0..if self.cpl_count[t] > 0 { q } else { 0 } {
            if mask[rs.cpl + l] != 0.0 {
                out[j] += cd[l] * wt[rs.cpl + l];
            }
            j = if j + 1 == nc { 0 } else { j + 1 };
        }
        if t + 1 < frames && self.cpl_count[t + 1] > 0 {
            let (mn, ce) = (self.mask.at(t + 1), self.cpe.at(t + 1));
            let wn = &w[(t + 1) * r..(t + 2) * r];
            let mut j = 0;
            for l in 0..q {
                if mn[rs.cpl + l] != 0.0 {
                    out[j] += ce[l] * wn[rs.cpl + l];
                }
                j = if j + 1 == nc { 0 } else { j + 1 };
            }
        }
    }
}

/// Coefficient on `x_{t,j}` of the diagonal row `row` of frame `t` (a
/// coupled bound or a coupling row).
pub(crate) fn diagonal_coef(d: &Dims, red: &Reduced<'_>, t: usize, row: usize) -> f64 {
    let oc = d.coupling_rows().start;
    if row >= oc {
        red.cpd.at(t)[row - oc]
    } else if row < d.coupled_lower_rows().end {
        -1.0
    } else {
        1.0
    }
}
