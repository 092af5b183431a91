//! Dimensions of a window QP and the size of its workspace.
//!
//! A window holds up to `max_frames` frames. Every frame has the same shape:
//! `n` variables, `m` equality rows, `p` general inequality rows and `q`
//! coupling rows. Variables `coupled_start .. coupled_start + coupled_len`
//! are the frame's *coupled* (state) variables: the only ones that coupling
//! rows touch (the muscle activations). The others are *uncoupled* (the joint
//! reactions); the solver eliminates them exactly through the equalities, so
//! the equality columns of the uncoupled variables must have full column rank
//! (`n - coupled_len <= m`).
//!
//! Few of the uncoupled variables may have bounds (the joint reactions of
//! the muscle problem are free but for the contact forces):
//! [`Dims::with_uncoupled_bounds`] says how many can be finite in a frame,
//! and the workspace is sized for no more of their rows.

use core::ops::Range;

use super::error::Error;

/// Where each kind of inequality row of a frame starts, in the order of
/// `rows.rs`: general rows at 0, then these.
#[derive(Clone, Copy)]
pub(crate) struct RowStarts {
    /// Lower and upper bounds of the uncoupled variables.
    pub(crate) lo_u: usize,
    pub(crate) hi_u: usize,
    /// Lower and upper bounds of the coupled variables.
    pub(crate) lo_c: usize,
    pub(crate) hi_c: usize,
    /// Coupling rows.
    pub(crate) cpl: usize,
}

/// Shape of every frame of a window, and the window capacity.
///
/// All sizes are counts. Build with [`Dims::new`], which checks the invariants
/// stated in the module documentation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Dims {
    n: usize,
    m: usize,
    p: usize,
    q: usize,
    coupled_start: usize,
    coupled_len: usize,
    max_frames: usize,
    /// Most finite bounds of the uncoupled variables in a frame.
    uncoupled_bounds: usize,
    /// Whether the Riccati factors live in a caller's [`crate::WindowStore`].
    window_store: bool,
}

impl Dims {
    /// Checks and builds the dimensions.
    ///
    /// * `n` variables per frame, `m` equality rows, `p` general inequality rows;
    /// * `coupled_start`, `coupled_len`: the coupled variable range;
    /// * `q` coupling rows per frame; row `j` acts on coupled variable
    ///   `coupled_start + j % coupled_len`;
    /// * `max_frames >= 1`: the window capacity.
    ///
    /// # Errors
    /// [`Error::InvalidDims`] when the range leaves `0..n`, when coupling rows
    /// exist without coupled variables, when there are more uncoupled
    /// variables than equalities, or when `max_frames` is zero.
    ///
    /// ```
    /// # use wmido_core::Dims;
    /// let dims = Dims::new(95, 30, 6, 148, 21, 74, 10).unwrap();
    /// assert_eq!(dims.uncoupled_len(), 21);
    /// ```
    pub const fn new(
        n: usize,
        m: usize,
        p: usize,
        q: usize,
        coupled_start: usize,
        coupled_len: usize,
        max_frames: usize,
    ) -> Result<Dims, Error> {
        if coupled_start > n
            || coupled_len > n - coupled_start
            || (q > 0 && coupled_len == 0)
            || n - coupled_len > m
            || max_frames == 0
        {
            return Err(Error::InvalidDims);
        }
        Ok(Dims {
            n,
            m,
            p,
            q,
            coupled_start,
            coupled_len,
            max_frames,
            uncoupled_bounds: 2 * (n - coupled_len),
            window_store: false,
        })
    }

    /// The same shape with at most `rows` of the `2 (n − coupled_len)`
    /// bounds of the uncoupled variables finite in any frame (0: they are
    /// free, as the joint reactions of the muscle problem, whose
    /// non-negative contact forces take one each). A frame with more makes
    /// the solve [`crate::SolveStatus::InvalidInput`]. Only that many bound
    /// rows can be complicating, so [`Dims::complicating_rows`] and the
    /// workspace count no more.
    ///
    /// # Errors
    /// [`Error::InvalidDims`] when `rows > 2 (n − coupled_len)`.
    ///
    /// ```
    /// # use wmido_core::Dims;
    /// let dims = Dims::new(95, 30, 6, 148, 21, 74, 10).unwrap();
    /// assert_eq!(dims.complicating_rows(), 131);
    /// assert_eq!(dims.with_uncoupled_bounds(2).unwrap().complicating_rows(), 91);
    /// ```
    pub const fn with_uncoupled_bounds(self, rows: usize) -> Result<Dims, Error> {
        if rows > 2 * self.uncoupled_len() {
            return Err(Error::InvalidDims);
        }
        Ok(Dims {
            uncoupled_bounds: rows,
            ..self
        })
    }

    /// Most finite bounds of the uncoupled variables in a frame:
    /// `2 (n − coupled_len)` unless [`Dims::with_uncoupled_bounds`] said less.
    pub const fn uncoupled_bounds(&self) -> usize {
        self.uncoupled_bounds
    }

    /// The same shape with the Riccati factors of every frame but
    /// two in a caller's [`crate::WindowStore`] of
    /// [`Dims::factor_store_len`] values ([`crate::Solver::with_window_store`]):
    /// the workspace then grows by the factors of two frames, not of
    /// `max_frames`, and by a one-frame buffer for window QPs whose data
    /// are in the store too ([`crate::WindowQp::stored`]). The Schur backend
    /// and the active-set method, which need every frame's factors at once,
    /// are not sized and do not run; the interior-point method with the
    /// Riccati sweep gives the same bits as without a store under
    /// [`crate::Factorization::Riccati`] and `active_set: false`.
    ///
    /// ```
    /// # use wmido_core::Dims;
    /// let dims = Dims::new(95, 30, 5, 148, 21, 74, 701).unwrap();
    /// let stored = dims.with_window_store();
    /// assert!(stored.workspace_len() < dims.workspace_len() / 2);
    /// ```
    pub const fn with_window_store(self) -> Dims {
        Dims {
            window_store: true,
            ..self
        }
    }

    /// Whether [`Dims::with_window_store`] made these dimensions.
    pub const fn window_store(&self) -> bool {
        self.window_store
    }

    /// `f64` a frame's record takes in a [`crate::WindowStore`]: `L_t` and
    /// `X_{t−1}` (`nc (nc + 1) / 2` each) and `L_M,t` (`na (na + 1) / 2`,
    /// `na` = [`Dims::complicating_rows`]).
    pub(crate) const fn factor_record_len(&self) -> usize {
        let (nc, na) = (self.coupled_len, self.complicating_rows());
        nc * (nc + 1) + na * (na + 1) / 2
    }

    /// `f64` of a frame's record of window-QP data in a
    /// [`crate::WindowStore`] ([`crate::WindowQp::stored`]): `m·n + m +
    /// p·n + p + 4 n + 3 q`.
    pub const fn qp_record_len(&self) -> usize {
        let (n, m, p, q) = (self.n, self.m, self.p, self.q);
        m * n + m + p * n + p + 4 * n + 3 * q
    }

    /// `f64` the [`crate::WindowStore`] of a solver with these dimensions
    /// must hold: a record per frame of `max_frames` (0 without
    /// [`Dims::with_window_store`]).
    pub const fn factor_store_len(&self) -> usize {
        if self.window_store {
            self.max_frames * self.factor_record_len()
        } else {
            0
        }
    }

    /// Variables per frame.
    pub const fn n(&self) -> usize {
        self.n
    }
    /// Equality rows per frame.
    pub const fn m(&self) -> usize {
        self.m
    }
    /// General inequality rows per frame.
    pub const fn p(&self) -> usize {
        self.p
    }
    /// Coupling rows per frame.
    pub const fn q(&self) -> usize {
        self.q
    }
    /// First coupled variable.
    pub const fn coupled_start(&self) -> usize {
        self.coupled_start
    }
    /// Number of coupled variables.
    pub const fn coupled_len(&self) -> usize {
        self.coupled_len
    }
    /// Window capacity in frames.
    pub const fn max_frames(&self) -> usize {
        self.max_frames
    }
    /// Number of uncoupled variables, `n - coupled_len`.
    pub const fn uncoupled_len(&self) -> usize {
        self.n - self.coupled_len
    }
    /// Equality rows left after the uncoupled variables are eliminated.
    pub const fn reduced_m(&self) -> usize {
        self.m - self.uncoupled_len()
    }
    /// Inequality rows per frame in the reduced problem:
    /// `p` general, `2 (n - coupled_len)` uncoupled bounds, `2 coupled_len`
    /// coupled bounds and `q` coupling rows.
    pub const fn rows(&self) -> usize {
        self.p + 2 * self.n + self.q
    }
    /// Original variable index of uncoupled variable `i`.
    pub(crate) const fn uncoupled_index(&self, i: usize) -> usize {
        if i < self.coupled_start {
            i
        } else {
            i + self.coupled_len
        }
    }

    /// Largest number of *complicating rows* of a frame: the reduced
    /// equalities, the dense inequality rows (general rows and the bounds of
    /// the uncoupled variables) and at most one coupling row per coupled
    /// variable, which the KKT factorization keeps in range-space form.
    /// Of the uncoupled variables' bounds only [`Dims::uncoupled_bounds`]
    /// count.
    pub const fn complicating_rows(&self) -> usize {
        self.reduced_m()
            + self.p
            + self.uncoupled_bounds
            + if self.q > 0 { self.coupled_len } else { 0 }
    }

    /// Multiplier slots of a frame in the Newton step: the reduced
    /// equalities, the dense rows that can exist and the coupling rows.
    pub(crate) const fn slots(&self) -> usize {
        self.reduced_m() + self.p + self.uncoupled_bounds + self.q
    }

    /// The general rows `G̃` among a frame's [`Dims::rows`] inequality rows.
    pub(crate) const fn general_rows(&self) -> Range<usize> {
        0..self.p
    }
    /// The lower-bound rows of the uncoupled variables (`σ_i T_i`).
    pub(crate) const fn uncoupled_lower_rows(&self) -> Range<usize> {
        self.p..self.p + self.uncoupled_len()
    }
    /// The upper-bound rows of the uncoupled variables (`−σ_i T_i`).
    pub(crate) const fn uncoupled_upper_rows(&self) -> Range<usize> {
        self.p + self.uncoupled_len()..self.p + 2 * self.uncoupled_len()
    }
    /// The dense rows: general rows, then the uncoupled bounds.
    pub(crate) const fn dense_rows(&self) -> Range<usize> {
        0..self.p + 2 * self.uncoupled_len()
    }
    /// The lower-bound rows of the coupled variables (`−x_j`); the first
    /// diagonal row.
    pub(crate) const fn coupled_lower_rows(&self) -> Range<usize> {
        let o = self.p + 2 * self.uncoupled_len();
        o..o + self.coupled_len
    }
    /// The upper-bound rows of the coupled variables (`+x_j`).
    pub(crate) const fn coupled_upper_rows(&self) -> Range<usize> {
        let o = self.p + 2 * self.uncoupled_len() + self.coupled_len;
        o..o + self.coupled_len
    }
    /// The starts of [`Dims::uncoupled_lower_rows`] … [`Dims::coupling_rows`].
    pub(crate) const fn row_starts(&self) -> RowStarts {
        RowStarts {
            lo_u: self.uncoupled_lower_rows().start,
            hi_u: self.uncoupled_upper_rows().start,
            lo_c: self.coupled_lower_rows().start,
            hi_c: self.coupled_upper_rows().start,
            cpl: self.coupling_rows().start,
        }
    }
    /// The coupling rows, `d_l x_t + e_l x_{t−1}`; the last rows of a frame.
    pub(crate) const fn coupling_rows(&self) -> Range<usize> {
        self.p + 2 * self.n..self.p + 2 * self.n + self.q
    }

    /// The same shape (and [`Dims::uncoupled_bounds`]) with another window
    /// capacity.
    ///
    /// # Errors
    /// [`Error::InvalidDims`] when `max_frames` is zero.
    pub const fn with_max_frames(self, max_frames: usize) -> Result<Dims, Error> {
        if max_frames == 0 {
            return Err(Error::InvalidDims);
        }
        Ok(Dims { max_frames, ..self })
    }
}
