//! The window QP data, borrowed from the caller.
//!
//! For frames `t = 0 .. k` of a window (`k <= max_frames`):
//!
//! ```text
//! min  Σ_t ½ x_tᵀ diag(hess_t) x_t + lin_tᵀ x_t
//! s.t. A_t x_t = b_t                         (m rows, `eq_mat`, `eq_rhs`)
//!      G_t x_t <= h_t                        (p rows, `ineq_mat`, `ineq_rhs`)
//!      lower_t <= x_t <= upper_t             (bounds, may be ±∞)
//!      e_tj x_{t-1,i} + d_tj x_{t,i} <= f_tj (q rows, i = coupled_start + j % coupled_len)
//! ```
//!
//! Layout: frame-major. Per-frame vectors of length `n` are stored at
//! `t*n .. (t+1)*n`; matrices are row-major per frame, so entry `(r, j)` of
//! frame `t`'s `A` is `eq_mat[(t*m + r)*n + j]`.
//!
//! An inequality or coupling row whose right-hand side is `+∞` is absent.
//! The coupling rows of frame 0 use `x_prev` (the coupled variables of the
//! frame before the window) as a constant; without `x_prev` they are absent.
//!
//! A window too long for its data to stay in memory (EID over a long
//! recording) may leave them in the solver's [`crate::WindowStore`]
//! instead ([`WindowQp::stored`]): frame `t`'s *record* of
//! [`Dims::qp_record_len`] values holds, in this order, its `A`, `b`, `G`,
//! `h`, `hess`, `lin`, `lower`, `upper`, `cpl_prev`, `cpl_cur` and
//! `cpl_rhs`, shaped as above for one frame.

use super::dims::Dims;
use super::error::Error;
use super::store::{StoreError, WindowStore};

/// Borrowed data of one window QP. Shapes are in the module documentation.
#[derive(Clone, Copy, Debug)]
pub struct WindowQp<'a> {
    /// Frames in this window, `1 ..= max_frames`.
    pub frames: usize,
    /// Hessian diagonal, `frames·n`, every entry `>= 0`.
    pub hess: &'a [f64],
    /// Linear cost, `frames·n`.
    pub lin: &'a [f64],
    /// Equality matrices, `frames·m·n`, row-major per frame.
    pub eq_mat: &'a [f64],
    /// Equality right-hand sides, `frames·m`.
    pub eq_rhs: &'a [f64],
    /// Inequality matrices, `frames·p·n`, row-major per frame.
    pub ineq_mat: &'a [f64],
    /// Inequality right-hand sides, `frames·p`; `+∞` marks an absent row.
    pub ineq_rhs: &'a [f64],
    /// Lower bounds, `frames·n`; `-∞` for none.
    pub lower: &'a [f64],
    /// Upper bounds, `frames·n`; `+∞` for none.
    pub upper: &'a [f64],
    /// Coupling coefficients on the previous frame, `frames·q`.
    pub cpl_prev: &'a [f64],
    /// Coupling coefficients on the current frame, `frames·q`.
    pub cpl_cur: &'a [f64],
    /// Coupling right-hand sides, `frames·q`; `+∞` marks an absent row.
    pub cpl_rhs: &'a [f64],
    /// Coupled variables of the frame before the window, `coupled_len`.
    pub x_prev: Option<&'a [f64]>,
    /// `Some(at)`: the per-frame data are not in the slices above (all
    /// empty) but in the solver's [`crate::WindowStore`], frame `t`'s
    /// record (module documentation) at `at + t·`[`Dims::qp_record_len`],
    /// outside the solver's own [`Dims::factor_store_len`] values; only for
    /// dimensions [`Dims::with_window_store`]. `None`: in the slices.
    pub stored: Option<usize>,
}

/// One frame's data of a window QP (shapes as in the module documentation,
/// for one frame).
pub(crate) struct FrameQp<'a> {
    pub(crate) eq_mat: &'a [f64],
    pub(crate) eq_rhs: &'a [f64],
    pub(crate) ineq_mat: &'a [f64],
    pub(crate) ineq_rhs: &'a [f64],
    pub(crate) hess: &'a [f64],
    pub(crate) lin: &'a [f64],
    pub(crate) lower: &'a [f64],
    pub(crate) upper: &'a [f64],
    pub(crate) cpl_prev: &'a [f64],
    pub(crate) cpl_cur: &'a [f64],
    pub(crate) cpl_rhs: &'a [f64],
}

impl<'a> FrameQp<'a> {
    /// The frame laid out as a record ([`Dims::qp_record_len`] values).
    pub(crate) fn from_record(d: &Dims, rec: &'a [f64]) -> FrameQp<'a> {
        let (n, m, p, q) = (d.n(), d.m(), d.p(), d.q());
        let mut rest = rec;
        let mut cut = |len: usize| {
            let (head, tail) = rest.split_at(len);
            rest = tail;
            head
        };
        FrameQp {
            eq_mat: cut(m * n),
            eq_rhs: cut(m),
            ineq_mat: cut(p * n),
            ineq_rhs: cut(p),
            hess: cut(n),
            lin: cut(n),
            lower: cut(n),
            upper: cut(n),
            cpl_prev: cut(q),
            cpl_cur: cut(q),
            cpl_rhs: cut(q),
        }
    }

    /// The frame's parts in record order ([`FrameQp::from_record`]).
    pub(crate) fn parts(&self) -> [&'a [f64]; 11] {
        [
            self.eq_mat,
            self.eq_rhs,
            self.ineq_mat,
            self.ineq_rhs,
            self.hess,
            self.lin,
            self.lower,
            self.upper,
            self.cpl_prev,
            self.cpl_cur,
            self.cpl_rhs,
        ]
    }

    /// Writes the parts from `first` on to `store` from `at` on, in record
    /// order (`first` = 2: all but `A` and `b`, which the record holds
    /// first).
    pub(crate) fn write_parts(
        &self,
        first: usize,
        store: &mut dyn WindowStore,
        at: usize,
    ) -> Result<(), StoreError> {
        let mut at = at;
        for part in &self.parts()[first..] {
            store.write(at, part)?;
            at += part.len();
        }
        Ok(())
    }

    /// True when every number is allowed: finite, except bounds (`-∞` below,
    /// `+∞` above) and right-hand sides of absent rows (`+∞`); Hessian
    /// entries `>= 0`; `lower <= upper`; no more finite bounds on the
    /// uncoupled variables than [`Dims::uncoupled_bounds`].
    pub(crate) fn values_ok(&self, dims: &Dims) -> bool {
        let finite = |s: &[f64]| s.iter().all(|v| v.is_finite());
        let no_nan_or_neg_inf =
            |s: &[f64]| s.iter().all(|v| !v.is_nan() && *v != f64::NEG_INFINITY);
        finite(self.hess)
            && self.hess.iter().all(|h| *h >= 0.0)
            && finite(self.lin)
            && finite(self.eq_mat)
            && finite(self.eq_rhs)
            && finite(self.ineq_mat)
            && no_nan_or_neg_inf(self.ineq_rhs)
            && self
                .lower
                .iter()
                .all(|v| !v.is_nan() && *v != f64::INFINITY)
            && self
                .upper
                .iter()
                .all(|v| !v.is_nan() && *v != f64::NEG_INFINITY)
            && self.lower.iter().zip(self.upper).all(|(l, u)| l <= u)
            && finite(self.cpl_prev)
            && finite(self.cpl_cur)
            && no_nan_or_neg_inf(self.cpl_rhs)
            && self.uncoupled_bounds_fit(dims)
    }

    /// True when the frame has no more finite bounds on its uncoupled
    /// variables than [`Dims::uncoupled_bounds`].
    fn uncoupled_bounds_fit(&self, dims: &Dims) -> bool {
        if dims.uncoupled_bounds() == 2 * dims.uncoupled_len() {
            return true;
        }
        let finite = (0..dims.uncoupled_len())
            .map(|i| {
                let col = dims.uncoupled_index(i);
                usize::from(self.lower[col].is_finite()) + usize::from(self.upper[col].is_finite())
            })
            .sum::<usize>();
        finite <= dims.uncoupled_bounds()
    }
}

impl<'a> WindowQp<'a> {
    /// A window of `frames` frames whose data are in the solver's
    /// [`crate::WindowStore`], frame `t`'s record at `at +
    /// t·`[`Dims::qp_record_len`] ([`WindowQp::stored`]), with `x_prev`.
    pub const fn in_store(frames: usize, x_prev: Option<&'a [f64]>, at: usize) -> WindowQp<'a> {
        WindowQp {
            frames,
            hess: &[],
            lin: &[],
            eq_mat: &[],
            eq_rhs: &[],
            ineq_mat: &[],
            ineq_rhs: &[],
            lower: &[],
            upper: &[],
            cpl_prev: &[],
            cpl_cur: &[],
            cpl_rhs: &[],
            x_prev,
            stored: Some(at),
        }
    }
}

impl WindowQp<'_> {
    /// Checks every slice length against `dims`.
    ///
    /// # Errors
    /// [`Error::WindowTooLarge`] for `frames` outside `1 ..= max_frames`;
    /// [`Error::DataLength`] naming the first slice of the wrong length
    /// (`"stored"` for [`WindowQp::stored`] without a window store).
    pub fn check(&self, dims: &Dims) -> Result<(), Error> {
        let k = self.frames;
        if k == 0 || k > dims.max_frames() {
            return Err(Error::WindowTooLarge {
                frames: k,
                capacity: dims.max_frames(),
            });
        }
        if self.stored.is_some() && !dims.window_store() {
            return Err(Error::DataLength { field: "stored" });
        }
        // with the data in the store, the slices are empty
        let k = if self.stored.is_some() { 0 } else { k };
        let (n, m, p, q) = (dims.n(), dims.m(), dims.p(), dims.q());
        let fields: [(&'static str, usize, usize); 11] = [
            ("hess", self.hess.len(), k * n),
            ("lin", self.lin.len(), k * n),
            ("eq_mat", self.eq_mat.len(), k * m * n),
            ("eq_rhs", self.eq_rhs.len(), k * m),
            ("ineq_mat", self.ineq_mat.len(), k * p * n),
            ("ineq_rhs", self.ineq_rhs.len(), k * p),
            ("lower", self.lower.len(), k * n),
            ("upper", self.upper.len(), k * n),
            ("cpl_prev", self.cpl_prev.len(), k * q),
            ("cpl_cur", self.cpl_cur.len(), k * q),
            ("cpl_rhs", self.cpl_rhs.len(), k * q),
        ];
        for (field, got, want) in fields {
            if got != want {
                return Err(Error::DataLength { field });
            }
        }
        if let Some(xp) = self.x_prev {
            if xp.len() != dims.coupled_len() {
                return Err(Error::DataLength { field: "x_prev" });
            }
        }
        Ok(())
    }

    /// Writes the window's data as records to `store`, frame `t`'s at `at +
    /// t·`[`Dims::qp_record_len`]: what [`WindowQp::stored`] reads (for a
    /// caller that builds its windows itself; the marcher writes its own).
    /// The data must be in the slices.
    ///
    /// # Errors
    /// [`StoreError`] from the store.
    pub fn write_records(
        &self,
        dims: &Dims,
        store: &mut dyn WindowStore,
        at: usize,
    ) -> Result<(), StoreError> {
        for t in 0..self.frames {
            self.frame(dims, t)
                .write_parts(0, store, at + t * dims.qp_record_len())?;
        }
        Ok(())
    }

    /// Frame `t` of data in the slices ([`WindowQp::stored`] `None`).
    pub(crate) fn frame(&self, d: &Dims, t: usize) -> FrameQp<'_> {
        let (n, m, p, q) = (d.n(), d.m(), d.p(), d.q());
        FrameQp {
            eq_mat: &self.eq_mat[t * m * n..(t + 1) * m * n],
            eq_rhs: &self.eq_rhs[t * m..(t + 1) * m],
            ineq_mat: &self.ineq_mat[t * p * n..(t + 1) * p * n],
            ineq_rhs: &self.ineq_rhs[t * p..(t + 1) * p],
            hess: &self.hess[t * n..(t + 1) * n],
            lin: &self.lin[t * n..(t + 1) * n],
            lower: &self.lower[t * n..(t + 1) * n],
            upper: &self.upper[t * n..(t + 1) * n],
            cpl_prev: &self.cpl_prev[t * q..(t + 1) * q],
            cpl_cur: &self.cpl_cur[t * q..(t + 1) * q],
            cpl_rhs: &self.cpl_rhs[t * q..(t + 1) * q],
        }
    }

    /// True when `x_prev` is finite and every frame in the slices passes
    /// [`FrameQp::values_ok`] (frames in the store are checked as they are
    /// read).
    pub(crate) fn values_ok(&self, dims: &Dims) -> bool {
        self.x_prev.is_none_or(|x| x.iter().all(|v| v.is_finite()))
            && (self.stored.is_some()
                || (0..self.frames).all(|t| self.frame(dims, t).values_ok(dims)))
    }
}
