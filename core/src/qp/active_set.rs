//! A primal–dual active-set method for the windows without coupling rows
//! whose reduced Hessian is diagonal and positive: static optimization, and
//! every window without rate rows (the marcher solves those frame by frame;
//! a window of several frames is solved here frame by frame too, each frame
//! starting from the set the frame before ended on).
//!
//! The reduced problem of such a frame is
//!
//! ```text
//! min ½ xᵀDx + gᵀx   s.t.  E x = e,  aᵣᵀx <= hᵣ (dense rows),  lo <= x <= hi
//! ```
//!
//! with `D` diagonal and positive. A *working set* names the dense rows held
//! as equalities and, per variable, whether it is free or fixed at a bound.
//! On a working set the equality-constrained QP is solved in range-space
//! form: with `A` the equalities and the held rows, `F` the free variables
//! and `t` the point with no multipliers (`−g_j/D_j` free, the bound fixed),
//!
//! ```text
//! S λ = −(b − A t),   S = A_F D_F⁻¹ A_Fᵀ,   x_F = t_F − D_F⁻¹ A_Fᵀ λ
//! ```
//!
//! Then the set changes wherever the answer breaks a condition of
//! optimality (a free variable beyond its bound, a row not held that is
//! violated, a held row or a fixed bound with a negative multiplier: the
//! rule of Hintermüller, Ito & Kunisch 2002, all changes at once), until
//! nothing changes. Each iteration is one `S` of at most `mr + p + nu`
//! rows, so the work is bounded by [`Settings::active_set_iter`] of them.
//! A row of `S` that depends on the rows before it (an equation whose
//! variables are all fixed) is taken out with a zero multiplier.
//!
//! The search starts from the working set of the last window solved, here
//! or by the interior-point method (whose point shows its set: a bound or
//! row is active where its multiplier exceeds its slack); consecutive frames
//! change little, so the default recording's SO takes 1.18 working sets a
//! frame. Before any window is solved it starts from every variable free
//! and no row held.
//!
//! The point found is written into the interior-point iterate (`s = h − Cx`,
//! zero multipliers off the working set) and judged by the interior-point
//! method's own termination test. A window it does not apply to, a set that
//! still changes after the limit, or a point that fails the test (a
//! constraint taken out did not hold) goes to the interior-point method,
//! from its usual start: the statuses are those of the interior-point
//! method.
//!
//! The answer depends on the final working set alone, not on the path to
//! it: the same frame gives the same bits from a warm or a cold start
//! whenever the two end on the same set.
//!
//! [`Settings::active_set_iter`]: crate::Settings::active_set_iter

use super::layout::storage;
use super::rows::Rows;
use super::solver::Solver;
use crate::linalg::{dot, norm_inf, solve_lower, solve_lower_t, sqrt};

storage! {
    /// The active-set method's working set (kept from one solve to the
    /// next) and scratch.
    pub(crate) struct ActiveSet<'w> |s| {
        /// `S`, then its Cholesky factor, column-major, `ra × ra` with
        /// `ra <= mr + p + nu`.
        smat: reals((s.mr + s.p + s.nu) * (s.mr + s.p + s.nu)),
        /// Multipliers `λ` of the equalities and the held rows, `ra`.
        lam: reals(s.mr + s.p + s.nu),
        /// `Aᵀλ`, `nc`.
        atl: reals(s.nc),
        /// `1/D_j` on the free variables, 0 on the fixed ones, `nc`.
        winv: reals(s.nc),
        /// The point with no multipliers, `t`, then the answer `x`, `nc`.
        xt: reals(s.nc),
        /// Per variable: [`FREE`], [`AT_LOWER`] or [`AT_UPPER`], `nc`.
        state: indices(s.nc),
        /// Per dense row: 1 when held, `p + 2·nu`.
        held: indices(s.p + 2 * s.nu),
        /// The held dense rows in increasing order, `p + nu`.
        list: indices(s.p + s.nu),
        /// Per frame, the working set of that frame of the last window solved
        /// (`state`, then `held`), `nc + p + 2·nu`.
        saved: index_frames(s.nc + s.p + 2 * s.nu),
        /// Per frame, 1 when `saved` holds a working set.
        valid: indices(s.k),
    }
}

/// A free variable.
const FREE: u32 = 0;
/// A variable fixed at its lower bound.
const AT_LOWER: u32 = 1;
/// A variable fixed at its upper bound.
const AT_UPPER: u32 = 2;

/// A violation below this (relative to `1 + |bound|`, in the scaled rows'
/// units) or a multiplier above `−ZERO` (relative to the terms it is made
/// of) does not change the working set: rounding must not make it cycle.
/// Far below the interior-point tolerances that then judge the point.
const ZERO: f64 = 1e-12;

/// One row of the working-set system: coefficients `sign · vec` on the
/// coupled variables, right-hand side `rhs`.
#[derive(Clone, Copy)]
struct Row<'a> {
    vec: &'a [f64],
    sign: f64,
    rhs: f64,
}

/// A pivot of `S` that keeps at most this fraction of its row's own
/// weight marks the row as dependent on the rows before it.
const DEPENDENT: f64 = 1e-10;

/// Cholesky factor `S = L Lᵀ` in place (column-major `n × n`, both
/// triangles of `S` given; `L` in the lower one) of the rows that are
/// independent of the rows before them: a dependent row (its pivot at most
/// [`DEPENDENT`] of its diagonal, e.g. an equation of motion whose
/// variables are all fixed or absent) is taken out, its row and column of
/// `L` zero but for a unit diagonal and its entry of `w` zero, so that the
/// solves with `L` give it a zero multiplier. Whether the constraints
/// left out hold is for the termination test to say.
fn factor_dropping(s: &mut [f64], n: usize, w: &mut [f64]) {
    for j in 0..n {
        let ajj = s[j * n + j];
        let mut d = ajj;
        for k in 0..j {
            let l = s[k * n + j];
            d -= l * l;
        }
        if !(d > DEPENDENT * ajj) {
            for k in 0..j {
                s[k * n + j] = 0.0;
            }
            let col = &mut s[j * n..(j + 1) * n];
            col[j..].fill(0.0);
            col[j] = 1.0;
            w[j] = 0.0;
            continue;
        }
        let ljj = sqrt(d);
        s[j * n + j] = ljj;
        for i in j + 1..n {
            let mut v = s[j * n + i];
            for k in 0..j {
                v -= s[k * n + i] * s[k * n + j];
            }
            s[j * n + i] = v / ljj;
        }
    }
}

impl<'w> Solver<'w> {
    /// Solves the current window, one [`Solver::active_set_applies`] to, by
    /// the active-set method; true when its point passed the termination test (the iterate then
    /// holds it, `info` its measures and, as `iterations`, the most working
    /// sets a frame took).
    pub(super) fn active_set(&mut self) -> bool {
        let nc = self.dims.coupled_len();
        self.info.iterations = 0;
        // frame by frame (the frames of a window without rate rows are
        // separate problems), each from its frame's set in the last window
        // solved, else from the set of the frame before, else cold
        for t in 0..self.frames {
            if self.active.valid[t] != 0 {
                let (state, held) = self.active.saved.at(t).split_at(nc);
                self.active.state.copy_from_slice(state);
                self.active.held.copy_from_slice(held);
            } else if t == 0 {
                self.active.state.fill(FREE);
                self.active.held.fill(0);
            }
            if !self.solve_frame(t) {
                return false;
            }
            let (state, held) = self.active.saved.at_mut(t).split_at_mut(nc);
            state.copy_from_slice(self.active.state);
            held.copy_from_slice(self.active.held);
        }
        let m = self.measure();
        self.info.record(&m);
        self.info.kkt_error = 0.0;
        let solved = m.meets(&self.settings);
        let frames = self.frames;
        // the sets of a window that failed are kept where valid ones were
        // (a frame's set is a start, not a claim)
        for v in &mut self.active.valid[..frames] {
            *v |= u32::from(solved);
        }
        solved
    }

    /// Runs the active-set iterations on frame `t` from the working set in
    /// `state` and `held`, and writes its answer into the iterate; false
    /// when the set still changes after [`Settings::active_set_iter`]
    /// working sets or holds more rows than the storage takes.
    ///
    /// [`Settings::active_set_iter`]: crate::Settings::active_set_iter
    fn solve_frame(&mut self, t: usize) -> bool {
        // a held row or a fixed bound that no longer exists is let go
        self.drop_absent(t);
        for iter in 1..=self.settings.active_set_iter {
            let Some(held) = self.solve_working_set(t) else {
                return false;
            };
            if !self.change_working_set(t, held) {
                self.info.iterations = self.info.iterations.max(iter);
                self.write_iterate(t, held);
                return true;
            }
        }
        false
    }

    /// After the interior-point method solved a window the active-set method
    /// applies to, keeps the working set its point shows (a row is held, a
    /// bound fixed, where the multiplier exceeds the slack) for the next
    /// window to start from.
    pub(super) fn keep_working_set(&mut self) {
        let d = self.dims;
        let rs = d.row_starts();
        let nc = d.coupled_len();
        for t in 0..self.frames {
            let (mask, s, z) = (
                self.reduced.mask.at(t),
                self.iterate.s.at(t),
                self.iterate.z.at(t),
            );
            let active = |r: usize| mask[r] != 0.0 && z[r] > s[r];
            let (state, held) = self.active.saved.at_mut(t).split_at_mut(nc);
            for (j, st) in state.iter_mut().enumerate() {
                *st = if active(rs.lo_c + j) {
                    AT_LOWER
                } else if active(rs.hi_c + j) {
                    AT_UPPER
                } else {
                    FREE
                };
            }
            for (r, h) in held.iter_mut().enumerate() {
                *h = u32::from(active(r));
            }
            self.active.valid[t] = 1;
        }
    }

    /// Whether the active-set method takes the current (reduced) window: it
    /// is on, and every frame has no coupling rows and `H̃` diagonal and
    /// positive. When not, the working sets kept are forgotten (the next
    /// window it takes would not follow this one).
    pub(super) fn active_set_applies(&mut self) -> bool {
        let red = &self.reduced;
        let applies = self.settings.active_set
            && (0..self.frames).all(|t| {
                red.cpl_count[t] == 0
                    && red.hc.at(t).iter().all(|h| *h > 0.0)
                    && red.hu.at(t).iter().all(|h| *h == 0.0)
            });
        if !applies {
            self.active.valid.fill(0);
        }
        applies
    }

    /// Lets go of held rows and fixed bounds that this window does not have.
    fn drop_absent(&mut self, t: usize) {
        let d = self.dims;
        let mask = self.reduced.mask.at(t);
        let rs = d.row_starts();
        for (r, h) in self.active.held.iter_mut().enumerate() {
            if mask[r] == 0.0 {
                *h = 0;
            }
        }
        for (j, st) in self.active.state.iter_mut().enumerate() {
            let row = match *st {
                AT_LOWER => rs.lo_c + j,
                AT_UPPER => rs.hi_c + j,
                _ => continue,
            };
            if mask[row] == 0.0 {
                *st = FREE;
            }
        }
    }

    /// Bounds of coupled variable `j`: `(lo, hi)`, `±∞` where absent.
    fn bounds(&self, t: usize, j: usize) -> (f64, f64) {
        let rs = self.dims.row_starts();
        let (mask, rhs) = (self.reduced.mask.at(t), self.reduced.rhs.at(t));
        let lo = if mask[rs.lo_c + j] != 0.0 {
            -rhs[rs.lo_c + j]
        } else {
            f64::NEG_INFINITY
        };
        let hi = if mask[rs.hi_c + j] != 0.0 {
            rhs[rs.hi_c + j]
        } else {
            f64::INFINITY
        };
        (lo, hi)
    }

    /// Solves the equality-constrained QP of the working set into
    /// `xt` (the answer), `lam` and `atl`, the held rows listed in `list`;
    /// returns how many rows are held, `None` when more than the storage
    /// takes (`p + nu`).
    fn solve_working_set(&mut self, t: usize) -> Option<usize> {
        let d = self.dims;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        // the held rows, in increasing order
        let mut nw = 0;
        for r in d.dense_rows() {
            if self.active.held[r] != 0 {
                if nw == self.active.list.len() {
                    return None;
                }
                self.active.list[nw] = r as u32;
                nw += 1;
            }
        }
        let ra = mr + nw;
        // t and the weights of the free variables
        let (hc, gc) = (self.reduced.hc.at(t), self.reduced.gc.at(t));
        for j in 0..nc {
            let (lo, hi) = self.bounds(t, j);
            let (t, w) = match self.active.state[j] {
                AT_LOWER => (lo, 0.0),
                AT_UPPER => (hi, 0.0),
                _ => (-gc[j] / hc[j], 1.0 / hc[j]),
            };
            self.active.xt[j] = t;
            self.active.winv[j] = w;
        }
        let rows = Rows::new(d, &self.reduced, &self.kkt.weights.aug);
        let (emat, erhs) = (self.reduced.emat.at(t), self.reduced.erhs.at(t));
        let rhs = self.reduced.rhs.at(t);
        let list = &self.active.list[..nw];
        let row = |a: usize| -> Row<'_> {
            if a < mr {
                Row {
                    vec: &emat[a * nc..(a + 1) * nc],
                    sign: 1.0,
                    rhs: erhs[a],
                }
            } else {
                let r = list[a - mr] as usize;
                let (vec, sign) = rows.dense(t, r);
                Row {
                    vec,
                    sign,
                    rhs: rhs[r],
                }
            }
        };
        let (winv, xt) = (&self.active.winv[..], &self.active.xt[..]);
        let s = &mut self.active.smat[..ra * ra];
        let lam = &mut self.active.lam[..ra];
        for a in 0..ra {
            let ra_ = row(a);
            lam[a] = -(ra_.rhs - ra_.sign * dot(ra_.vec, xt));
            for b in a..ra {
                let rb = row(b);
                let mut v = 0.0;
                for j in 0..nc {
                    v += ra_.vec[j] * winv[j] * rb.vec[j];
                }
                let v = ra_.sign * rb.sign * v;
                s[a * ra + b] = v;
                s[b * ra + a] = v;
            }
        }
        factor_dropping(s, ra, lam);
        solve_lower(s, ra, lam);
        solve_lower_t(s, ra, lam);
        // x_F = t_F − D_F⁻¹ Aᵀλ
        let atl = &mut self.active.atl[..];
        atl.fill(0.0);
        for (a, l) in lam.iter().enumerate() {
            let r = row(a);
            let f = r.sign * l;
            if f != 0.0 {
                for j in 0..nc {
                    atl[j] += f * r.vec[j];
                }
            }
        }
        let xt = &mut self.active.xt[..];
        for j in 0..nc {
            xt[j] -= self.active.winv[j] * atl[j];
        }
        Some(nw)
    }

    /// Changes the working set (with `nw` rows held) where its answer
    /// breaks a condition of optimality; false when nothing changed.
    fn change_working_set(&mut self, t: usize, nw: usize) -> bool {
        let d = self.dims;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        let mut changed = false;
        let (hc, gc) = (self.reduced.hc.at(t), self.reduced.gc.at(t));
        for j in 0..nc {
            let (lo, hi) = self.bounds(t, j);
            let x = self.active.xt[j];
            let grad = hc[j] * x + gc[j] + self.active.atl[j];
            let scale = 1.0 + (hc[j] * x).abs() + gc[j].abs() + self.active.atl[j].abs();
            let st = &mut self.active.state[j];
            let next = match *st {
                // z_lo = grad, z_hi = −grad
                AT_LOWER if grad < -ZERO * scale => FREE,
                AT_UPPER if -grad < -ZERO * scale => FREE,
                FREE if x < lo - ZERO * (1.0 + lo.abs()) => AT_LOWER,
                FREE if x > hi + ZERO * (1.0 + hi.abs()) => AT_UPPER,
                other => other,
            };
            changed |= next != *st;
            *st = next;
        }
        // the held rows: in `list` order, their multipliers after the mr
        // equalities
        let lam_n = norm_inf(&self.active.lam[mr..mr + nw]);
        for a in 0..nw {
            let r = self.active.list[a] as usize;
            if self.active.lam[mr + a] < -ZERO * (1.0 + lam_n) {
                self.active.held[r] = 0;
                changed = true;
            }
        }
        let rows = Rows::new(d, &self.reduced, &self.kkt.weights.aug);
        let (mask, rhs) = (self.reduced.mask.at(t), self.reduced.rhs.at(t));
        for r in d.dense_rows() {
            if mask[r] == 0.0 || self.active.held[r] != 0 {
                continue;
            }
            let (vec, sign) = rows.dense(t, r);
            if sign * dot(vec, self.active.xt) > rhs[r] + ZERO * (1.0 + rhs[r].abs()) {
                self.active.held[r] = 1;
                changed = true;
            }
        }
        changed
    }

    /// Writes the working set's answer (with `nw` rows held) as an
    /// interior-point iterate: `x`, `y = λ_E`, `z` the multipliers of the
    /// held rows and fixed bounds (0 elsewhere), `s = max(h − Cx, 0)` on
    /// the rows that exist.
    fn write_iterate(&mut self, t: usize, nw: usize) {
        let d = self.dims;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        let rs = d.row_starts();
        self.iterate.x.at_mut(t).copy_from_slice(self.active.xt);
        self.iterate
            .y
            .at_mut(t)
            .copy_from_slice(&self.active.lam[..mr]);
        let z = self.iterate.z.at_mut(t);
        z.fill(0.0);
        for a in 0..nw {
            z[self.active.list[a] as usize] = self.active.lam[mr + a];
        }
        let (hc, gc) = (self.reduced.hc.at(t), self.reduced.gc.at(t));
        for j in 0..nc {
            let grad = hc[j] * self.active.xt[j] + gc[j] + self.active.atl[j];
            match self.active.state[j] {
                AT_LOWER => z[rs.lo_c + j] = grad,
                AT_UPPER => z[rs.hi_c + j] = -grad,
                _ => {}
            }
        }
        {
            let rows = Rows::new(d, &self.reduced, &self.kkt.weights.aug);
            rows.apply(t, self.iterate.x.window(self.frames), self.res.cv.at_mut(t));
        }
        let (mask, rhs) = (self.reduced.mask.at(t), self.reduced.rhs.at(t));
        let cv = self.res.cv.at(t);
        let s = self.iterate.s.at_mut(t);
        for i in 0..mask.len() {
            s[i] = if mask[i] != 0.0 {
                (rhs[i] - cv[i]).max(0.0)
            } else {
                1.0
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Dims, Settings, SolveStatus, Solver, WindowQp};

    /// u + c0 = 0.3, c0 + c1 = 1.5, min ½(c0² + c1²), 0 <= c <= hi: the
    /// answer on the segment, exactly.
    #[test]
    fn solves_a_bounded_frame_exactly() {
        let dims = Dims::new(3, 2, 0, 0, 1, 2, 1).unwrap();
        let mut ws = vec![0.0; dims.workspace_len()];
        let mut idx = vec![0; dims.index_len()];
        let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut idx).unwrap();
        for (hi, want) in [(1.0, [0.75, 0.75]), (0.6, [0.9, 0.6])] {
            let qp = WindowQp {
                frames: 1,
                hess: &[0.0, 1.0, 1.0],
                lin: &[0.0; 3],
                eq_mat: &[1.0, 1.0, 0.0, 0.0, 1.0, 1.0],
                eq_rhs: &[0.3, 1.5],
                ineq_mat: &[],
                ineq_rhs: &[],
                lower: &[f64::NEG_INFINITY, 0.0, 0.0],
                upper: &[f64::INFINITY, 1.0, hi],
                cpl_prev: &[],
                cpl_cur: &[],
                cpl_rhs: &[],
                x_prev: None,
            };
            let info = solver.solve(&qp).unwrap();
            assert_eq!(info.status, SolveStatus::Solved);
            assert!(info.active_set, "{info:?}");
            let x = solver.x(0);
            assert!(
                (x[1] - want[0]).abs() < 1e-15 && (x[2] - want[1]).abs() < 1e-15,
                "{x:?}"
            );
            assert!((x[0] - (0.3 - want[0])).abs() < 1e-15);
        }
    }
}
