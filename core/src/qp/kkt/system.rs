//! What the Newton system's backends share: the backend choice, the data
//! they read ([`KktData`]) and the barrier weights with the row choice of
//! the current iteration ([`Weights`]).

use crate::qp::dims::Dims;
use crate::qp::layout::{storage, PerFrame};
use crate::qp::reduce::Reduced;
use crate::qp::rows::Rows;
use crate::qp::settings::Factorization;

/// Which factorization of the Newton system a solve used (chosen once per
/// window, deterministically from the structure of its data).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum KktBackend {
    /// Frame-by-frame forward sweep (`kkt/riccati.rs`): any window length.
    Riccati,
    /// Dual Schur complement over the complicating rows (`kkt/schur.rs`):
    /// short windows with a diagonal reduced Hessian.
    Schur,
}

impl Factorization {
    /// The backend for a window where the Schur backend `applies` and is
    /// `cheaper` or not.
    pub(crate) fn choose(self, applies: bool, cheaper: bool) -> KktBackend {
        match self {
            Factorization::Riccati => KktBackend::Riccati,
            Factorization::Schur if applies => KktBackend::Schur,
            Factorization::Auto if applies && cheaper => KktBackend::Schur,
            _ => KktBackend::Riccati,
        }
    }
}

/// A factorization failed: the reduced KKT matrix is not quasi-definite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct KktError;

/// `pick` of a coupled variable whose `dz` is not taken from stationarity.
pub(crate) const NO_PICK: u32 = u32::MAX;

/// What the backends read: the reduced problem and the current `s`, `z`.
pub(crate) struct KktData<'a> {
    pub(crate) dims: Dims,
    /// Frames in the window.
    pub(crate) frames: usize,
    /// [`crate::Settings::static_reg`].
    pub(crate) static_reg: f64,
    pub(crate) red: &'a Reduced<'a>,
    pub(crate) s: &'a PerFrame<'a>,
    pub(crate) z: &'a PerFrame<'a>,
}

impl<'a> KktData<'a> {
    /// The row operators with the complicating rows `aug`.
    pub(crate) fn rows(&self, aug: &'a PerFrame<'a>) -> Rows<'a> {
        Rows::new(self.dims, self.red, aug)
    }
}

storage! {
    /// The barrier weights and the row choice of the current iteration.
    pub(crate) struct Weights<'w> |s| {
        /// `w = z/s` on the diagonal rows, 0 on complicating and absent rows, `R`.
        w: frames(s.r),
        /// 1 on the rows kept in range-space form (complicating), `R`.
        aug: frames(s.r),
        /// Per frame: complicating rows (with the reduced equalities).
        complicating: indices(s.k),
        /// Per frame: rows of `J` (reduced equalities and dense rows that exist).
        j_rows: indices(s.k),
        /// Per `(t, j)`: the diagonal row whose `dz` comes from
        /// stationarity, or [`NO_PICK`].
        pick: index_frames(s.nc),
    }
}

impl Weights<'_> {
    /// Chooses the complicating rows and sets `w = z / s` on the others
    /// (0 on complicating and absent rows), with the per-frame counts and
    /// the stationarity picks.
    ///
    /// A coupling row is complicating when its weight dominates the own
    /// diagonal (cost and bounds) of the variable it touches in either frame;
    /// of the rows on one variable only the one with the largest weight.
    pub(crate) fn update(&mut self, kd: &KktData<'_>, backend: KktBackend) {
        self.select_rows(kd, backend);
        let d = kd.dims;
        let mr = d.reduced_m();
        let dense = d.dense_rows().end;
        for t in 0..kd.frames {
            let (aug, mask) = (self.aug.at(t), kd.red.mask.at(t));
            let na = aug.iter().filter(|a| **a != 0.0).count();
            let nj = mask[..dense].iter().filter(|m| **m != 0.0).count();
            self.complicating[t] = (mr + na) as u32;
            self.j_rows[t] = (mr + nj) as u32;
        }
        self.choose_picks(kd);
    }

    fn select_rows(&mut self, kd: &KktData<'_>, backend: KktBackend) {
        let k = kd.frames;
        let d = kd.dims;
        let (nc, q) = (d.coupled_len(), d.q());
        // the first diagonal row: the dense rows before it are complicating
        let first_diag = d.dense_rows().end;
        let rs = d.row_starts();
        for t in 0..k {
            let (s, z, mask) = (kd.s.at(t), kd.z.at(t), kd.red.mask.at(t));
            let w = self.w.at_mut(t);
            let aug = self.aug.at_mut(t);
            // without coupling rows in the frame, its coupling block stays
            // as `Kkt::choose` left it: 0
            let end = if kd.red.cpl_count[t] > 0 {
                w.len()
            } else {
                rs.cpl
            };
            for i in 0..end {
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
        if backend == KktBackend::Schur {
            // every coupling row keeps its multiplier (banded elimination)
            for t in 0..k {
                let mask = kd.red.mask.at(t);
                let (aug, w) = (self.aug.at_mut(t), self.w.at_mut(t));
                for i in rs.cpl..rs.cpl + q {
                    if mask[i] != 0.0 {
                        aug[i] = 1.0;
                        w[i] = 0.0;
                    }
                }
            }
            return;
        }
        for t in 0..k {
            for j in 0..nc {
                let own =
                    |tt: usize, w: &[f64]| kd.red.hc.at(tt)[j] + w[rs.lo_c + j] + w[rs.hi_c + j];
                let w = self.w.at(t);
                let own_t = own(t, w);
                let own_prev = if t > 0 {
                    own(t - 1, self.w.at(t - 1))
                } else {
                    0.0
                };
                let (ce, cd) = (kd.red.cpe.at(t), kd.red.cpd.at(t));
                let mut best: Option<(usize, f64)> = None;
                for l in (j..q).step_by(nc) {
                    let wl = w[rs.cpl + l];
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
                    self.aug.at_mut(t)[rs.cpl + l] = 1.0;
                    self.w.at_mut(t)[rs.cpl + l] = 0.0;
                }
            }
        }
    }

    /// Chooses, with the current weights, the row whose `dz` each
    /// `(t, j)` takes from its stationarity row; stored in `pick` as the row
    /// index or [`NO_PICK`].
    fn choose_picks(&mut self, kd: &KktData<'_>) {
        let k = kd.frames;
        let nc = kd.dims.coupled_len();
        for t in 0..k {
            for j in 0..nc {
                let pick = match self.dominant_row(kd, t, j) {
                    Some((row, _)) => row as u32,
                    None => NO_PICK,
                };
                self.pick.at_mut(t)[j] = pick;
            }
        }
    }

    /// The diagonal row (a bound of `x_{t,j}` or a rate row of frame `t` on
    /// `j` that is not a complicating row) whose `w c²` dominates the diagonal of
    /// `Φ` at `(t, j)`, with its coefficient `c` on `x_{t,j}`; or `None`.
    fn dominant_row(&self, kd: &KktData<'_>, t: usize, j: usize) -> Option<(usize, f64)> {
        let d = kd.dims;
        let (nc, q) = (d.coupled_len(), d.q());
        let rs = d.row_starts();
        let (mask, w, aug) = (kd.red.mask.at(t), self.w.at(t), self.aug.at(t));
        let mut total = kd.red.hc.at(t)[j];
        let mut best: Option<(usize, f64, f64)> = None;
        let mut consider = |row: usize, c: f64| {
            if mask[row] == 0.0 || aug[row] != 0.0 {
                return;
            }
            let v = w[row] * c * c;
            total += v;
            if best.is_none_or(|(_, _, b)| v > b) {
                best = Some((row, c, v));
            }
        };
        consider(rs.lo_c + j, -1.0);
        consider(rs.hi_c + j, 1.0);
        let cd = kd.red.cpd.at(t);
        for l in (j..q).step_by(nc.max(1)) {
            consider(rs.cpl + l, cd[l]);
        }
        if t + 1 < kd.frames {
            let (wn, ce) = (self.w.at(t + 1), kd.red.cpe.at(t + 1));
            for l in (j..q).step_by(nc.max(1)) {
                total += ce[l] * ce[l] * wn[rs.cpl + l];
            }
        }
        match best {
            Some((row, c, v)) if v > total - v => Some((row, c)),
            _ => None,
        }
    }
}
