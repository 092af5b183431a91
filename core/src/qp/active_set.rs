//! A primal–dual active-set method for the windows whose reduced Hessian
//! is diagonal and positive: static optimization, the windows without rate
//! rows, and the windows with them (activation dynamics), whose rate rows
//! couple a variable to itself in the frame before.
//!
//! The reduced problem of such a window is
//!
//! ```text
//! min ½ xᵀDx + gᵀx   s.t.  E_t x_t = e_t,  aᵣᵀx_t <= hᵣ (dense rows),
//!                          e_l x_{t−1,j} + d_l x_{t,j} <= f_l (rate rows),
//!                          lo <= x <= hi
//! ```
//!
//! with `D` diagonal and positive. A *working set* names, per frame, the
//! dense and rate rows held as equalities and, per variable, whether it is
//! free or fixed at a bound. On a working set the equality-constrained QP
//! is solved in range-space form: with `A` the equalities and the held
//! rows, `F` the free variables and `t` the point with no multipliers
//! (`−g_j/D_j` free, the bound fixed),
//!
//! ```text
//! S λ = −(b − A t),   S = A_F D_F⁻¹ A_Fᵀ,   x_F = t_F − D_F⁻¹ A_Fᵀ λ
//! ```
//!
//! Ordered by frame (frame `t`'s equalities, its held dense rows, then its
//! held rate rows), `S` is block-tridiagonal: only a rate row reaches into
//! the frame before. It is factored block by block,
//! `L_t L_tᵀ = S_tt − C_t C_tᵀ` with `C_t = S_{t,t−1} L_{t−1}⁻ᵀ` (rows of
//! the rate rows only), in `O(k b³)` for blocks of `b` rows; a window
//! without held rate rows factors frame by frame. `C_t` is formed for its
//! frame alone: the backward solve applies `C_{t+1}ᵀ` as `L_t⁻¹` times the
//! rate rows' `S_{t+1,t}` entries, which come from the rows' coefficients. A row of `S` that depends
//! on the rows before it (an equation whose variables are all fixed) is
//! taken out with a zero multiplier.
//!
//! Then the set changes wherever the answer breaks a condition of
//! optimality (a free variable beyond its bound, a row not held that is
//! violated, a held row or a fixed bound with a negative multiplier: the
//! rule of Hintermüller, Ito & Kunisch 2002, all changes at once), until
//! nothing changes, at most [`Settings::active_set_iter`] working sets, each
//! one block factorization: the work is bounded.
//!
//! The search starts from the working sets of the last window solved, here
//! or by the interior-point method (whose point shows its set: a bound or
//! row is active where its multiplier exceeds its slack), moved with their
//! frames when the window slides ([`Solver::slide`]); a frame without one
//! takes the set of the frame before; the first frame of a solver starts
//! from every variable free and no row held. Consecutive frames change
//! little: the default recording's SO takes 1.18 working sets a frame.
//!
//! The point found is written into the interior-point iterate (`s = h − Cx`,
//! zero multipliers off the working set) and judged by the interior-point
//! method's own termination test. A window it does not apply to, a set that
//! still changes after the limit or holds more rows than the storage takes,
//! or a point that fails the test (a constraint taken out did not hold)
//! goes to the interior-point method, from its usual start: the statuses are
//! those of the interior-point method.
//!
//! The answer depends on the final working set alone, not on the path to
//! it: the same window gives the same bits from a warm or a cold start
//! whenever the two end on the same set.
//!
//! Storage: the working sets, the block rows and the vectors are the
//! method's own; the blocks `L_t` live in the Newton system's `L_M`
//! block and the one `C_t` of the frame being factored in the Riccati
//! backend's one-frame scratch, both lent for the solve ([`Kkt::lend`]).
//! A block holds at most the equalities, the general rows, one bound per
//! bounded uncoupled variable and one rate row per variable (the lists'
//! size; no more than the lent `L_t` takes), a `C_t` at most `nc·na`
//! entries (beyond either, the window goes to the interior-point method).
//!
//! [`Settings::active_set_iter`]: crate::Settings::active_set_iter
//! [`Kkt::lend`]: super::kkt::Kkt::lend

use super::dims::{Dims, RowStarts};
use super::layout::{storage, PerFrame};
use super::reduce::Reduced;
use super::rows::{Coef, Rows};
use super::solver::Solver;
use crate::linalg::{axpy, dot, norm_inf, solve_lower, solve_lower_t, sqrt, Tri};

storage! {
    /// The active-set method's working sets (kept from one solve to the
    /// next), the rows of its blocks, and the two lent blocks.
    pub(crate) struct ActiveSet<'w> |s| {
        /// Per frame, the working set of that frame of the last window:
        /// per coupled variable [`FREE`], [`AT_LOWER`] or [`AT_UPPER`]
        /// (`nc`), then per dense row and per coupling row 1 when held
        /// (`p + 2·nu + q`). The current window's set while it is solved.
        saved: index_frames(s.nc + s.p + 2 * s.nu + s.q),
        /// Per frame, 1 when `saved` holds a working set.
        valid: indices(s.k),
        /// Per frame, the rows of its block of `S` in order: equality `a`
        /// as `a`, inequality row `r` as `mr + r`; [`DROPPED`] marks a row
        /// taken out. At most `block` (`layout::Sizes`).
        list: index_frames(s.block),
        /// Per frame, the rows of its block and, of them, the held coupling
        /// rows (the last ones).
        size: indices(s.k),
        coupled: indices(s.k),
        /// Per frame and coupled variable, the place in the block of its
        /// held coupling row ([`NONE`] without one; one at a time).
        pos: index_frames(s.nc),
        /// Per frame: `t`, then the answer `x` (`nc`); `1/D_j` on the free
        /// variables, 0 on the fixed ones (`nc`); `Aᵀλ` (`nc`); the
        /// right-hand side, then `λ`, of the block's rows, and `S`'s
        /// diagonal on them (a list's length each).
        vecs: frames(3 * s.nc + 2 * s.block),
        /// Lent, per frame: `L_t`, `b × b` packed lower ([`Tri::packed`],
        /// `b <= block <= na`).
        mats: lent(Tri::packed(s.na).len()),
        /// Lent, one frame's: `C_t`, row-major, a row per held coupling
        /// row over the frame before's block (`<= nc·na` entries), while
        /// `L_t` is formed.
        cmat: lent(s.nc * s.na),
    }
}

/// A free variable.
const FREE: u32 = 0;
/// A variable fixed at its lower bound.
const AT_LOWER: u32 = 1;
/// A variable fixed at its upper bound.
const AT_UPPER: u32 = 2;

/// No held coupling row ([`ActiveSet::pos`]).
const NONE: u32 = u32::MAX;

/// Marks a row of a block taken out as dependent.
const DROPPED: u32 = 1 << 31;

/// A violation below this (relative to `1 + |bound|`, in the scaled rows'
/// units) or a multiplier above `−ZERO` (relative to the terms it is made
/// of) does not change the working set: rounding must not make it cycle.
/// Far below the interior-point tolerances that then judge the point.
const ZERO: f64 = 1e-12;

/// From the third working set on, more changes than this and than at the
/// working set before stop the search: it diverges (our choice, from the
/// default recording's WMIDO_ac windows: from their third working set on,
/// those that settle change fewer rows and bounds each time, those that do
/// not grow past 100 within a few working sets).
const DIVERGING: usize = 50;

/// A pivot of `S` that keeps at most this fraction of its row's own
/// weight marks the row as dependent on the rows before it.
const DEPENDENT: f64 = 1e-10;

/// One row of the working-set system: its coefficients ([`Rows::coef`];
/// a coupling row's `e` is not read in frame 0, where `x_prev` is in
/// `rhs`) and right-hand side.
#[derive(Clone, Copy)]
struct Row<'a> {
    coef: Coef<'a>,
    rhs: f64,
}

impl Row<'_> {
    /// The row's value at `x_t` (and `x_{t−1}`, when the frame has one).
    fn value(&self, x: &[f64], x_prev: Option<&[f64]>) -> f64 {
        match self.coef {
            Coef::Dense(vec, sign) => sign * dot(vec, x),
            Coef::Coupling { j, e, d } => d * x[j] + x_prev.map_or(0.0, |xp| e * xp[j]),
        }
    }
    /// Coefficient on `x_{t,j}`.
    fn on(&self, j: usize) -> f64 {
        match self.coef {
            Coef::Dense(vec, sign) => sign * vec[j],
            Coef::Coupling { j: c, d, .. } => {
                if c == j {
                    d
                } else {
                    0.0
                }
            }
        }
    }
}

/// The rows of a window as the method sees them.
struct WindowRows<'a> {
    dims: Dims,
    red: &'a Reduced<'a>,
    rows: Rows<'a>,
}

impl<'a> WindowRows<'a> {
    /// Row `entry` of frame `t`'s block ([`ActiveSet::list`]'s encoding).
    fn row(&self, t: usize, entry: u32) -> Row<'a> {
        let (nc, mr) = (self.dims.coupled_len(), self.dims.reduced_m());
        let a = (entry & !DROPPED) as usize;
        if a < mr {
            Row {
                coef: Coef::Dense(&self.red.emat.at(t)[a * nc..(a + 1) * nc], 1.0),
                rhs: self.red.erhs.at(t)[a],
            }
        } else {
            Row {
                coef: self.rows.coef(t, a - mr),
                rhs: self.red.rhs.at(t)[a - mr],
            }
        }
    }
}

/// Adds `f` times the row of `S_{t,t−1}` of frame `t`'s held rate row
/// `entry` into `out` (over the frame before's block: its rows `list`, the
/// first `nd` not rate rows, `pos` the place of each variable's held rate
/// row): `x_{t−1,j}`'s coefficients in that block, its dense rows' and its
/// own rate row's, times `e · D_j⁻¹` (`winv` the frame before's).
fn coupling_row(
    wr: &WindowRows<'_>,
    t: usize,
    entry: u32,
    winv: &[f64],
    (list, pos, nd): (&[u32], &[u32], usize),
    f: f64,
    out: &mut [f64],
) {
    if let Coef::Coupling { j, e, .. } = wr.row(t, entry).coef {
        let fe = f * e * winv[j];
        for c in 0..nd {
            out[c] += fe * wr.row(t - 1, list[c]).on(j);
        }
        if pos[j] != NONE {
            let c = pos[j] as usize;
            out[c] += fe * wr.row(t - 1, list[c]).on(j);
        }
    }
}

/// Cholesky factor `S = L Lᵀ` in place (laid out as `t`; the lower
/// triangle of `S` given, `L` in it) of the rows that are independent of
/// the rows before them: a row whose pivot is at most [`DEPENDENT`] of its
/// own weight `own` (its diagonal before any update, e.g. an equation of
/// motion whose variables are all fixed or absent) is taken out, marked
/// [`DROPPED`] in `list`, its row and column of `L` zero but for a unit
/// diagonal, so that the solves with `L` give it a zero multiplier when its
/// right-hand side is zeroed. Whether the constraints left out hold is for
/// the termination test to say.
fn factor_dropping(s: &mut [f64], t: Tri, own: &[f64], list: &mut [u32]) {
    // right-looking, a column at a time over contiguous column segments:
    // every entry sees the updates of columns 0, 1, … in order, as in the
    // row-wise (left-looking) form (an update by a zero entry is skipped)
    let n = t.n;
    let mut dj = 0;
    for j in 0..n {
        let next = t.next_diag(dj, j);
        if !(s[dj] > DEPENDENT * own[j]) {
            // row j of the columns before, and column j
            let mut dk = 0;
            for k in 0..j {
                s[dk + j - k] = 0.0;
                dk = t.next_diag(dk, k);
            }
            s[dj..dj + n - j].fill(0.0);
            s[dj] = 1.0;
            list[j] |= DROPPED;
            dj = next;
            continue;
        }
        let ljj = sqrt(s[dj]);
        s[dj] = ljj;
        for v in &mut s[dj + 1..dj + n - j] {
            *v /= ljj;
        }
        let base = t.start(j + 1);
        let (left, right) = s.split_at_mut(base);
        let col = &left[dj..dj + n - j];
        // `dc`: the diagonal entry of column c
        let mut dc = next;
        for c in j + 1..n {
            let l = col[c - j];
            if l != 0.0 {
                axpy(-l, &col[c - j..], &mut right[dc - base..dc - base + n - c]);
            }
            dc = t.next_diag(dc, c);
        }
        dj = next;
    }
}

/// Zeroes the entries of `w` whose rows `list` marks [`DROPPED`].
fn zero_dropped(list: &[u32], w: &mut [f64]) {
    for (v, e) in w.iter_mut().zip(list) {
        if e & DROPPED != 0 {
            *v = 0.0;
        }
    }
}

/// Index into a frame's `held` flags of inequality row `r` (a dense or a
/// coupling row).
fn held_slot(d: &Dims, r: usize) -> usize {
    let dense = d.dense_rows().end;
    if r < dense {
        r
    } else {
        dense + r - d.coupling_rows().start
    }
}

impl<'w> Solver<'w> {
    /// The window's rows as the method sees them and its storage
    /// (disjoint borrows).
    fn active_parts(&mut self) -> (WindowRows<'_>, &mut ActiveSet<'w>) {
        let wr = WindowRows {
            dims: self.dims,
            red: &self.reduced,
            rows: Rows::new(self.dims, &self.reduced, &self.kkt.weights.aug),
        };
        (wr, &mut self.active)
    }

    /// Solves the current window, one [`Solver::active_set_applies`] to, by
    /// the active-set method; true when its point passed the termination
    /// test (the iterate then holds it, `info` its measures and, as
    /// `iterations`, the working sets solved).
    pub(super) fn active_set(&mut self) -> bool {
        self.kkt.lend(&mut self.active);
        let solved = self.search();
        self.kkt.take_back(&mut self.active);
        solved
    }

    /// The iterations of [`Solver::active_set`], with the blocks lent.
    fn search(&mut self) -> bool {
        let stride = self.active.saved.stride;
        for t in 0..self.frames {
            if self.active.valid[t] == 0 {
                if t == 0 {
                    // every variable free, no row held
                    self.active.saved.at_mut(0).fill(FREE);
                } else {
                    let data = &mut self.active.saved.data;
                    data.copy_within((t - 1) * stride..t * stride, t * stride);
                }
            }
            // a held row or a fixed bound that no longer exists is let go
            self.drop_absent(t);
        }
        self.info.iterations = 0;
        let mut changes_before = usize::MAX;
        for iter in 1..=self.settings.active_set_iter {
            if !self.solve_working_set() {
                return false;
            }
            let changes = self.change_working_set();
            if iter >= 3 && changes > DIVERGING && changes > changes_before {
                // the changes grow: the search diverges
                return false;
            }
            changes_before = changes;
            if changes == 0 {
                self.info.iterations = iter;
                self.write_iterate();
                let m = self.measure();
                self.info.record(&m);
                self.info.kkt_error = 0.0;
                let solved = m.meets(&self.settings);
                // the sets of a window that failed stay starts where valid
                // ones were (a frame's set is a start, not a claim)
                for v in &mut self.active.valid[..self.frames] {
                    *v |= u32::from(solved);
                }
                return solved;
            }
        }
        false
    }

    /// The next window starts `frames` frames after the current one's
    /// first: the working sets kept by the active-set method
    /// ([`crate::Settings::active_set`]) move with their frames (frame `t`
    /// takes frame `t + frames`'s, the frames beyond the last take the
    /// last one's). A hint: without it each frame starts from the same
    /// frame of the window before.
    pub fn slide(&mut self, frames: usize) {
        let k = self.frames;
        // with a window store there are no working sets
        if frames == 0 || k == 0 || self.dims.window_store() {
            return;
        }
        let stride = self.active.saved.stride;
        for t in 0..k {
            let from = (t + frames).min(k - 1);
            if from != t {
                let data = &mut self.active.saved.data;
                data.copy_within(from * stride..(from + 1) * stride, t * stride);
                self.active.valid[t] = self.active.valid[from];
            }
        }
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
            for r in d.dense_rows().chain(d.coupling_rows()) {
                held[held_slot(&d, r)] = u32::from(active(r));
            }
            self.active.valid[t] = 1;
        }
    }

    /// Whether the active-set method takes the current (reduced) window: it
    /// is on, and every frame has `H̃` diagonal and positive. When not, the
    /// working sets kept are forgotten (the next window it takes would not
    /// follow this one).
    pub(super) fn active_set_applies(&mut self) -> bool {
        let red = &self.reduced;
        // with a window store its blocks are not sized (`Sizes::all_factors`)
        let applies = self.settings.active_set
            && !self.dims.window_store()
            && (0..self.frames).all(|t| {
                red.hc.at(t).iter().all(|h| *h > 0.0) && red.hu.at(t).iter().all(|h| *h == 0.0)
            });
        if !applies {
            self.active.valid.fill(0);
        }
        applies
    }

    /// Lets go of held rows and fixed bounds that frame `t` does not have.
    fn drop_absent(&mut self, t: usize) {
        let d = self.dims;
        let nc = d.coupled_len();
        let mask = self.reduced.mask.at(t);
        let rs = d.row_starts();
        let (state, held) = self.active.saved.at_mut(t).split_at_mut(nc);
        for r in d.dense_rows().chain(d.coupling_rows()) {
            if mask[r] == 0.0 {
                held[held_slot(&d, r)] = 0;
            }
        }
        for (j, st) in state.iter_mut().enumerate() {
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

    /// Solves the equality-constrained QP of the working set: per frame
    /// the answer `x`, `λ` and `Aᵀλ` (in `vecs`), the rows of its block in
    /// `list`; false when a block holds more rows than the storage takes.
    fn solve_working_set(&mut self) -> bool {
        let d = self.dims;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        let (k, rs) = (self.frames, d.row_starts());
        let (wr, active) = self.active_parts();
        // most rows of a block (the lent `L_t` holds that many: block <= na)
        let cap = active.list.stride;
        let reduced = wr.red;
        let dense = d.dense_rows().end;
        // per frame: t, the weights of the free variables, the block's rows
        for t in 0..k {
            let (state, held) = active.saved.at_mut(t).split_at_mut(nc);
            let (hc, gc) = (reduced.hc.at(t), reduced.gc.at(t));
            let (mask, rhs) = (reduced.mask.at(t), reduced.rhs.at(t));
            let v = Vecs::of(active.vecs.at_mut(t), nc);
            for j in 0..nc {
                let (lo, hi) = bounds(&rs, mask, rhs, j);
                let (x, w) = match state[j] {
                    AT_LOWER if lo.is_finite() => (lo, 0.0),
                    AT_UPPER if hi.is_finite() => (hi, 0.0),
                    _ => (-gc[j] / hc[j], 1.0 / hc[j]),
                };
                v.x[j] = x;
                v.winv[j] = w;
            }
            let list = active.list.at_mut(t);
            for (a, e) in list[..mr].iter_mut().enumerate() {
                *e = a as u32;
            }
            let pos = active.pos.at_mut(t);
            pos.fill(NONE);
            let (mut b, mut nh) = (mr, 0);
            for r in d.dense_rows().chain(d.coupling_rows()) {
                let slot = held_slot(&d, r);
                if held[slot] == 0 {
                    continue;
                }
                if r >= dense {
                    // one rate row of a variable at a time (a second, as
                    // an interior-point set may show, is let go)
                    let j = (r - d.coupling_rows().start) % nc;
                    if pos[j] != NONE {
                        held[slot] = 0;
                        continue;
                    }
                    pos[j] = b as u32;
                    nh += 1;
                }
                if b == cap {
                    return false;
                }
                list[b] = (mr + r) as u32;
                b += 1;
            }
            active.size[t] = b as u32;
            active.coupled[t] = nh as u32;
        }
        // the blocks in frame order: S_tt − C_t C_tᵀ = L_t L_tᵀ, and the
        // forward solve L y = −(b − A t)
        for t in 0..k {
            let (b, nh) = (active.size[t] as usize, active.coupled[t] as usize);
            let (v_prev, v_t) = frame_and_before(&mut active.vecs, t);
            let (p_prev, p_t) = frame_and_before(&mut active.mats, t);
            let prev = v_prev.map(|v| Vecs::of(v, nc));
            let v = Vecs::of(v_t, nc);
            let tb = Tri::packed(b);
            let lmat = &mut p_t[..tb.len()];
            let cmat = &mut *active.cmat.data;
            let list = active.list.at(t);
            let (x_prev, w_prev) = match &prev {
                Some(p) => (Some(&*p.x), Some(&*p.winv)),
                None => (None, None),
            };
            // the rate rows (the last nh) share no variable with one
            // another: their block of S_tt is diagonal
            let nd = b - nh;
            for a in 0..b {
                let ra = wr.row(t, list[a]);
                v.lam[a] = -(ra.rhs - ra.value(v.x, x_prev));
                if a < nd {
                    for c in a..b {
                        let rc = wr.row(t, list[c]);
                        lmat[tb.at(c, a)] = weighted(&ra, &rc, v.winv, w_prev);
                    }
                } else {
                    let col = tb.col(a, a);
                    lmat[col.start] = weighted(&ra, &ra, v.winv, w_prev);
                    lmat[col.start + 1..col.end].fill(0.0);
                }
                v.own[a] = lmat[tb.at(a, a)];
            }
            if let (Some(p), Some(p_mats), true) = (&prev, p_prev, nh > 0) {
                let bp = active.size[t - 1] as usize;
                if nh * bp > cmat.len() {
                    return false;
                }
                let list_p = active.list.at(t - 1);
                let (pos_p, nd_p) = (active.pos.at(t - 1), bp - active.coupled[t - 1] as usize);
                let tp = Tri::packed(bp);
                let l_prev = &p_mats[..tp.len()];
                for i in 0..nh {
                    let a = b - nh + i;
                    let crow = &mut cmat[i * bp..(i + 1) * bp];
                    crow.fill(0.0);
                    coupling_row(&wr, t, list[a], p.winv, (list_p, pos_p, nd_p), 1.0, crow);
                    zero_dropped(list_p, crow);
                    solve_lower(l_prev, tp, crow);
                    v.lam[a] -= dot(crow, &p.lam[..bp]);
                }
                for i in 0..nh {
                    for c in i..nh {
                        let s = dot(&cmat[i * bp..(i + 1) * bp], &cmat[c * bp..(c + 1) * bp]);
                        lmat[tb.at(b - nh + c, b - nh + i)] -= s;
                    }
                }
            }
            let list = active.list.at_mut(t);
            factor_dropping(lmat, tb, v.own, &mut list[..b]);
            zero_dropped(&list[..b], v.lam);
            solve_lower(lmat, tb, &mut v.lam[..b]);
        }
        // the backward solve Lᵀ λ = y: λ_t −= C_{t+1}ᵀ λ_{t+1} =
        // L_t⁻¹ Σ_i λ_{t+1,i} s_i over the held rate rows i of frame t + 1
        // (`C_{t+1}` itself was one frame's scratch); `own`, dead since
        // the factorization, holds the sum
        for t in (0..k).rev() {
            let b = active.size[t] as usize;
            if t + 1 < k && active.coupled[t + 1] > 0 {
                let (bn, nhn) = (active.size[t + 1] as usize, active.coupled[t + 1] as usize);
                let (v_t, v_next) = active.vecs.pair_mut(t + 1);
                let (v, next) = (Vecs::of(v_t, nc), Vecs::of(v_next, nc));
                let (list, list_n) = (active.list.at(t), active.list.at(t + 1));
                let (pos, nd) = (active.pos.at(t), b - active.coupled[t] as usize);
                let sum = &mut v.own[..b];
                sum.fill(0.0);
                for i in 0..nhn {
                    let a = bn - nhn + i;
                    let f = next.lam[a];
                    coupling_row(&wr, t + 1, list_n[a], v.winv, (list, pos, nd), f, sum);
                }
                zero_dropped(list, sum);
                let tb = Tri::packed(b);
                solve_lower(&active.mats.at(t)[..tb.len()], tb, sum);
                axpy(-1.0, sum, &mut v.lam[..b]);
            }
            let v = Vecs::of(active.vecs.at_mut(t), nc);
            let list = &active.list.at(t)[..b];
            zero_dropped(list, v.lam);
            let tb = Tri::packed(b);
            solve_lower_t(&active.mats.at(t)[..tb.len()], tb, &mut v.lam[..b]);
        }
        // Aᵀλ, then x_F = t_F − D_F⁻¹ Aᵀλ
        for t in 0..k {
            Vecs::of(active.vecs.at_mut(t), nc).atl.fill(0.0);
        }
        for t in 0..k {
            let b = active.size[t] as usize;
            let list = active.list.at(t);
            let (v_prev, v_t) = frame_and_before(&mut active.vecs, t);
            let mut prev = v_prev.map(|v| Vecs::of(v, nc));
            let v = Vecs::of(v_t, nc);
            for a in 0..b {
                let l = v.lam[a];
                match wr.row(t, list[a]).coef {
                    Coef::Dense(vec, sign) => {
                        let f = sign * l;
                        if f != 0.0 {
                            axpy(f, vec, v.atl);
                        }
                    }
                    Coef::Coupling { j, e, d } => {
                        v.atl[j] += d * l;
                        if let Some(p) = prev.as_mut() {
                            p.atl[j] += e * l;
                        }
                    }
                }
            }
        }
        for t in 0..k {
            let v = Vecs::of(active.vecs.at_mut(t), nc);
            for j in 0..nc {
                v.x[j] -= v.winv[j] * v.atl[j];
            }
        }
        true
    }

    /// Changes the working set where its answer breaks a condition of
    /// optimality; returns how many changes it made (0: the set is optimal).
    ///
    /// Frame by frame in order, so that a rate row can decide its frame's
    /// variable before the next frame is looked at: where a rate row is
    /// violated by a variable fixed at a bound (or is held but taken out as
    /// dependent on that bound), the bound contradicts it, the variable is
    /// freed and its value taken from the row. An activation that decays
    /// at the largest rate through a window (most muscles that are off)
    /// thus enters the working set in one change, not one frame a change.
    fn change_working_set(&mut self) -> usize {
        let d = self.dims;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        let (k, rs) = (self.frames, d.row_starts());
        let (wr, active) = self.active_parts();
        let reduced = wr.red;
        let mut changed = 0;
        for t in 0..k {
            let (hc, gc) = (reduced.hc.at(t), reduced.gc.at(t));
            let (mask, rhs) = (reduced.mask.at(t), reduced.rhs.at(t));
            let (v_prev, v_t) = frame_and_before(&mut active.vecs, t);
            let x_prev = v_prev.map(|v| &v[..nc]);
            let v = Vecs::of(v_t, nc);
            let (state, held) = active.saved.at_mut(t).split_at_mut(nc);
            for j in 0..nc {
                let (lo, hi) = bounds(&rs, mask, rhs, j);
                let (x, atl) = (v.x[j], v.atl[j]);
                let grad = hc[j] * x + gc[j] + atl;
                let scale = 1.0 + (hc[j] * x).abs() + gc[j].abs() + atl.abs();
                let next = match state[j] {
                    // z_lo = grad, z_hi = −grad
                    AT_LOWER if grad < -ZERO * scale => FREE,
                    AT_UPPER if -grad < -ZERO * scale => FREE,
                    FREE if x < lo - ZERO * (1.0 + lo.abs()) => AT_LOWER,
                    FREE if x > hi + ZERO * (1.0 + hi.abs()) => AT_UPPER,
                    other => other,
                };
                changed += usize::from(next != state[j]);
                state[j] = next;
            }
            // the held rows: their multipliers after the mr equalities; one
            // taken out as dependent is let go where it holds
            let b = active.size[t] as usize;
            let lam_n = norm_inf(&v.lam[mr..b]);
            for a in mr..b {
                let e = active.list.at(t)[a];
                let slot = held_slot(&d, (e & !DROPPED) as usize - mr);
                if e & DROPPED != 0 {
                    // (a dense row that does not hold changes nothing: the
                    // point then fails the termination test)
                    let row = wr.row(t, e);
                    match (violated(&row, v.x, x_prev), row.coef) {
                        (true, Coef::Coupling { .. }) => {
                            row_decides(&row, state, v.x, x_prev);
                            changed += 1;
                        }
                        (true, Coef::Dense(..)) => {}
                        (false, _) => {
                            held[slot] = 0;
                            changed += 1;
                        }
                    }
                } else if v.lam[a] < -ZERO * (1.0 + lam_n) {
                    held[slot] = 0;
                    changed += 1;
                }
            }
            for r in d.dense_rows().chain(d.coupling_rows()) {
                let slot = held_slot(&d, r);
                if mask[r] == 0.0 || held[slot] != 0 {
                    continue;
                }
                let row = wr.row(t, (mr + r) as u32);
                if violated(&row, v.x, x_prev) {
                    held[slot] = 1;
                    changed += 1;
                    if let Coef::Coupling { j, .. } = row.coef {
                        // one rate row of a variable at a time
                        let dense = d.dense_rows().end;
                        for other in (j..d.q()).step_by(nc) {
                            if dense + other != slot {
                                held[dense + other] = 0;
                            }
                        }
                        if state[j] != FREE {
                            row_decides(&row, state, v.x, x_prev);
                        }
                    }
                }
            }
        }
        changed
    }

    /// Writes the working set's answer as an interior-point iterate: `x`,
    /// `y = λ_E`, `z` the multipliers of the held rows and fixed bounds (0
    /// elsewhere), `s = max(h − Cx, 0)` on the rows that exist.
    fn write_iterate(&mut self) {
        let d = self.dims;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        let rs = d.row_starts();
        for t in 0..self.frames {
            let v = Vecs::of(self.active.vecs.at_mut(t), nc);
            let (x, atl, lam) = (&*v.x, &*v.atl, &*v.lam);
            self.iterate.x.at_mut(t).copy_from_slice(x);
            self.iterate.y.at_mut(t).copy_from_slice(&lam[..mr]);
            let z = self.iterate.z.at_mut(t);
            z.fill(0.0);
            let b = self.active.size[t] as usize;
            for (a, e) in self.active.list.at(t)[..b].iter().enumerate().skip(mr) {
                z[(e & !DROPPED) as usize - mr] = lam[a];
            }
            let (hc, gc) = (self.reduced.hc.at(t), self.reduced.gc.at(t));
            let state = &self.active.saved.at(t)[..nc];
            for j in 0..nc {
                let grad = hc[j] * x[j] + gc[j] + atl[j];
                match state[j] {
                    AT_LOWER => z[rs.lo_c + j] = grad,
                    AT_UPPER => z[rs.hi_c + j] = -grad,
                    _ => {}
                }
            }
        }
        let rows = Rows::new(d, &self.reduced, &self.kkt.weights.aug);
        for t in 0..self.frames {
            rows.apply(t, self.iterate.x.window(self.frames), self.res.cv.at_mut(t));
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
}

/// `Σ_v a_v w_v c_v` of two rows of one block: `w` the weights of the
/// frame's variables, `w_prev` those of the frame before (which only two
/// coupling rows of the same variable share).
fn weighted(a: &Row<'_>, c: &Row<'_>, w: &[f64], w_prev: Option<&[f64]>) -> f64 {
    match (a.coef, c.coef) {
        (Coef::Dense(va, sa), Coef::Dense(vc, sc)) => {
            let mut v = 0.0;
            for j in 0..w.len() {
                v += va[j] * w[j] * vc[j];
            }
            sa * sc * v
        }
        (Coef::Dense(vec, sign), Coef::Coupling { j, d, .. })
        | (Coef::Coupling { j, d, .. }, Coef::Dense(vec, sign)) => sign * vec[j] * w[j] * d,
        (
            Coef::Coupling {
                j: ja,
                e: ea,
                d: da,
            },
            Coef::Coupling {
                j: jc,
                e: ec,
                d: dc,
            },
        ) => {
            if ja != jc {
                0.0
            } else {
                da * dc * w[ja] + w_prev.map_or(0.0, |wp| ea * ec * wp[ja])
            }
        }
    }
}

/// Bounds of coupled variable `j` of a frame (its `mask` and `rhs`):
/// `(lo, hi)`, `±∞` where absent.
fn bounds(rs: &RowStarts, mask: &[f64], rhs: &[f64], j: usize) -> (f64, f64) {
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

/// Whether `row` is violated at `x` (and `x_prev`) beyond rounding.
fn violated(row: &Row<'_>, x: &[f64], x_prev: Option<&[f64]>) -> bool {
    row.value(x, x_prev) > row.rhs + ZERO * (1.0 + row.rhs.abs())
}

/// A rate row that a bound of its frame's variable contradicts decides
/// it: the variable is freed, its value the row's.
fn row_decides(row: &Row<'_>, state: &mut [u32], x: &mut [f64], x_prev: Option<&[f64]>) {
    if let Coef::Coupling { j, e, d } = row.coef {
        state[j] = FREE;
        x[j] = (row.rhs - x_prev.map_or(0.0, |xp| e * xp[j])) / d;
    }
}

/// Frame `t − 1` (none for `t = 0`) and frame `t` of `pf`, both mutable.
fn frame_and_before<'a>(
    pf: &'a mut PerFrame<'_>,
    t: usize,
) -> (Option<&'a mut [f64]>, &'a mut [f64]) {
    if t == 0 {
        (None, pf.at_mut(0))
    } else {
        let (p, c) = pf.pair_mut(t);
        (Some(p), c)
    }
}

/// One frame's part of [`ActiveSet::vecs`].
struct Vecs<'a> {
    /// `t`, then the answer `x`, `nc`.
    x: &'a mut [f64],
    /// `1/D_j` on the free variables, 0 on the fixed ones, `nc`.
    winv: &'a mut [f64],
    /// `Aᵀλ` on this frame's variables, `nc`.
    atl: &'a mut [f64],
    /// The right-hand side, then `λ`, of the block's rows (a list's length).
    lam: &'a mut [f64],
    /// `S`'s diagonal on the block's rows (a list's length).
    own: &'a mut [f64],
}

impl<'a> Vecs<'a> {
    /// Frame `v` of `vecs` cut into its parts (`lam` and `own` take half
    /// of what follows the three `nc` parts each).
    fn of(v: &'a mut [f64], nc: usize) -> Vecs<'a> {
        let (x, v) = v.split_at_mut(nc);
        let (winv, v) = v.split_at_mut(nc);
        let (atl, v) = v.split_at_mut(nc);
        let (lam, own) = v.split_at_mut(v.len() / 2);
        Vecs {
            x,
            winv,
            atl,
            lam,
            own,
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
                stored: None,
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
