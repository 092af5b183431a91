//! The solver and its storage, carved from the caller's two slices
//! (`layout.rs`).

use super::active_set::ActiveSet;
use super::dims::Dims;
use super::error::{Error, SolveStatus};
use super::iterate::{Direction, Iterate, Residuals};
use super::kkt::{Kkt, KktBackend};
use super::layout::{Lens, Rest, Sizes};
use super::reduce::{QrScratch, Record, Reduced, Solution};
use super::settings::Settings;
use super::store::WindowStore;

/// Result summary of a solve. Residuals are ∞-norms relative as in clarabel:
/// `r_prim = ‖primal residual‖ / max(1, ‖rhs‖ + ‖x‖ + ‖s‖)`,
/// `r_dual = ‖Hx + c + Aᵀy + Cᵀz‖ / max(1, ‖c‖ + ‖x‖ + ‖(y, z)‖)`, measured on
/// the reduced problem (the uncoupled variables eliminated).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Info {
    /// How the solve ended.
    pub status: SolveStatus,
    /// Iterations of the method that gave the answer: when `active_set`,
    /// the working sets the active-set method solved; else the
    /// interior-point iterations.
    pub iterations: usize,
    /// Relative primal residual.
    pub r_prim: f64,
    /// Relative dual residual.
    pub r_dual: f64,
    /// Duality gap `sᵀz` (equal to primal − dual objective at a feasible point).
    pub gap: f64,
    /// Primal objective of the original window QP at the returned `x`.
    pub objective: f64,
    /// Relative residual of the last Newton-system solve after iterative
    /// refinement (`‖rhs − K d‖ / ‖rhs‖`), a diagnostic of linear-algebra
    /// accuracy.
    pub kkt_error: f64,
    /// The factorization of the interior-point method's last run (not
    /// used when `active_set`).
    pub backend: KktBackend,
    /// True when the active-set method solved the window
    /// ([`Settings::active_set`]); the residuals above are then those of
    /// its point.
    pub active_set: bool,
}

impl Info {
    /// An `Info` with `status`, no iterations, infinite residuals and a NaN
    /// objective (for a solve that did not run, or another solver that fills in
    /// what it knows).
    pub const fn empty(status: SolveStatus) -> Info {
        Info {
            status,
            iterations: 0,
            r_prim: f64::INFINITY,
            r_dual: f64::INFINITY,
            gap: f64::INFINITY,
            objective: f64::NAN,
            kkt_error: 0.0,
            backend: KktBackend::Riccati,
            active_set: false,
        }
    }
}

/// A structured interior-point solver for window QPs (see the crate docs)
/// living entirely in a borrowed workspace.
///
/// ```
/// # use wmido_core::{Dims, Settings, Solver, WindowQp, SolveStatus};
/// // one frame: min ½(x0² + x1²) s.t. x0 + x1 = 1, 0 <= x <= 1
/// let dims = Dims::new(2, 1, 0, 0, 1, 1, 1).unwrap();
/// let mut ws = vec![0.0; dims.workspace_len()];
/// let mut idx = vec![0; dims.index_len()];
/// let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut idx).unwrap();
/// let qp = WindowQp {
///     frames: 1, hess: &[1.0, 1.0], lin: &[0.0, 0.0],
///     eq_mat: &[1.0, 1.0], eq_rhs: &[1.0], ineq_mat: &[], ineq_rhs: &[],
///     lower: &[0.0, 0.0], upper: &[1.0, 1.0],
///     cpl_prev: &[], cpl_cur: &[], cpl_rhs: &[], x_prev: None, stored: None,
/// };
/// let info = solver.solve(&qp).unwrap();
/// assert_eq!(info.status, SolveStatus::Solved);
/// assert!((solver.x(0)[0] - 0.5).abs() < 1e-8);
/// ```
pub struct Solver<'w> {
    pub(crate) dims: Dims,
    pub(crate) settings: Settings,
    /// Frames of the current window.
    pub(crate) frames: usize,
    pub(crate) reduced: Reduced<'w>,
    pub(crate) qr: QrScratch<'w>,
    pub(crate) record: Record<'w>,
    pub(crate) iterate: Iterate<'w>,
    pub(crate) res: Residuals<'w>,
    pub(crate) dir: Direction<'w>,
    pub(crate) kkt: Kkt<'w>,
    pub(crate) sol: Solution<'w>,
    pub(crate) active: ActiveSet<'w>,
    pub(crate) info: Info,
}

/// Storage of a solver: every group, in carving order.
const fn lens(s: &Sizes) -> Lens {
    Reduced::lens(s)
        .add(QrScratch::lens(s))
        .add(Record::lens(s))
        .add(Iterate::lens(s))
        .add(Residuals::lens(s))
        .add(Direction::lens(s))
        .add(Kkt::lens(s))
        .add(Solution::lens(s))
        .add(ActiveSet::lens(&s.all_factors()))
}

impl Dims {
    /// Number of `f64` a solver workspace for these dimensions needs.
    ///
    /// A firmware can size a `static` array with it; a host can allocate a
    /// `Vec` of this length once.
    ///
    /// ```
    /// # use wmido_core::Dims;
    /// let dims = Dims::new(4, 3, 1, 2, 2, 2, 5).unwrap();
    /// let mut ws = vec![0.0; dims.workspace_len()];
    /// assert!(ws.len() > 0);
    /// ```
    pub const fn workspace_len(&self) -> usize {
        lens(&Sizes::of(self)).reals
    }

    /// Number of `u32` a solver's index workspace (row counts, row picks
    /// and slots) for these dimensions needs.
    pub const fn index_len(&self) -> usize {
        lens(&Sizes::of(self)).indices
    }
}

/// One accessor per field of [`Solution`], frame `t`'s block.
macro_rules! outputs {
    ($($(#[$doc:meta])* $name:ident;)*) => {
        $(
            $(#[$doc])*
            pub fn $name(&self, t: usize) -> &[f64] {
                self.sol.$name.at(t)
            }
        )*
    };
}

impl<'w> Solver<'w> {
    /// Makes a solver for `dims` in `workspace` (at least
    /// [`Dims::workspace_len`] values) and `indices` (at least
    /// [`Dims::index_len`]); the rest of either is unused. Zeroes both. No
    /// allocation, here or later.
    ///
    /// # Errors
    /// [`Error::WorkspaceTooSmall`], [`Error::IndexWorkspaceTooSmall`], or
    /// [`Error::InvalidSettings`] from [`Settings::validate`].
    pub fn new(
        dims: Dims,
        settings: Settings,
        workspace: &'w mut [f64],
        indices: &'w mut [u32],
    ) -> Result<Self, Error> {
        if dims.window_store() {
            return Err(Error::InvalidSettings {
                field: "window_store",
            });
        }
        Self::carve(dims, settings, workspace, indices)
    }

    /// [`Solver::new`] for dimensions [`Dims::with_window_store`]: the
    /// Riccati factors of all frames but two go to `store` (at least
    /// [`Dims::factor_store_len`] values), the workspace
    /// ([`Dims::workspace_len`]) holds the rest. Only the interior-point
    /// method with the Riccati sweep runs; a failing store ends a solve
    /// [`SolveStatus::NumericalError`].
    ///
    /// # Errors
    /// As [`Solver::new`]; [`Error::InvalidSettings`] (`"window_store"`)
    /// for dimensions without a window store.
    pub fn with_window_store(
        dims: Dims,
        settings: Settings,
        workspace: &'w mut [f64],
        indices: &'w mut [u32],
        store: &'w mut dyn WindowStore,
    ) -> Result<Self, Error> {
        if !dims.window_store() {
            return Err(Error::InvalidSettings {
                field: "window_store",
            });
        }
        let mut solver = Self::carve(dims, settings, workspace, indices)?;
        solver.kkt.store = Some(store);
        Ok(solver)
    }

    /// The solver's storage carved from the caller's slices.
    fn carve(
        dims: Dims,
        settings: Settings,
        workspace: &'w mut [f64],
        indices: &'w mut [u32],
    ) -> Result<Self, Error> {
        settings.validate()?;
        let sizes = Sizes::of(&dims);
        let need = lens(&sizes);
        if workspace.len() < need.reals {
            return Err(Error::WorkspaceTooSmall {
                needed: need.reals,
                given: workspace.len(),
            });
        }
        if indices.len() < need.indices {
            return Err(Error::IndexWorkspaceTooSmall {
                needed: need.indices,
                given: indices.len(),
            });
        }
        let reals = &mut workspace[..need.reals];
        reals.fill(0.0);
        let indices = &mut indices[..need.indices];
        indices.fill(0);
        let mut rest = Rest { reals, indices };
        let solver = Solver {
            dims,
            settings,
            frames: 0,
            reduced: Reduced::carve(&mut rest, &sizes),
            qr: QrScratch::carve(&mut rest, &sizes),
            record: Record::carve(&mut rest, &sizes),
            iterate: Iterate::carve(&mut rest, &sizes),
            res: Residuals::carve(&mut rest, &sizes),
            dir: Direction::carve(&mut rest, &sizes),
            kkt: Kkt::carve(&mut rest, &sizes),
            sol: Solution::carve(&mut rest, &sizes),
            active: ActiveSet::carve(&mut rest, &sizes.all_factors()),
            info: Info::empty(SolveStatus::InvalidInput),
        };
        debug_assert!(rest.reals.is_empty() && rest.indices.is_empty());
        Ok(solver)
    }

    /// The window store of [`Solver::with_window_store`], if any: a caller
    /// writes its window QPs' records there ([`crate::WindowQp::stored`]) after
    /// the solver's own [`Dims::factor_store_len`] values.
    pub fn store(&mut self) -> Option<&mut dyn WindowStore> {
        match &mut self.kkt.store {
            Some(s) => Some(&mut **s),
            None => None,
        }
    }

    /// The dimensions the solver was made for.
    pub fn dims(&self) -> &Dims {
        &self.dims
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Replaces the settings.
    ///
    /// # Errors
    /// [`Error::InvalidSettings`] from [`Settings::validate`]; the old
    /// settings stay.
    pub fn set_settings(&mut self, settings: Settings) -> Result<(), Error> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// Forgets what earlier solves leave for the next one: the point of an
    /// interior-point warm start ([`Settings::warm_start`]) and the working
    /// sets of the active-set method ([`Settings::active_set`]). The next
    /// solve starts cold, as on a new solver, with the same bits.
    pub fn forget(&mut self) {
        self.info = Info::empty(SolveStatus::InvalidInput);
        self.active.valid.fill(0);
    }

    /// Summary of the last solve.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// Frames in the last solved window.
    pub fn frames(&self) -> usize {
        self.frames
    }

    outputs! {
        /// Primal solution of frame `t` (length `n`). This and the
        /// multiplier accessors below panic if `t >= max_frames`.
        x;
        /// Equality multipliers of frame `t` (length `m`); the Lagrangian is
        /// `f + yᵀ(Ax − b) + z_Gᵀ(Gx − h) + z_loᵀ(lo − x) + z_hiᵀ(x − hi) + z_cᵀ(coupling − f)`.
        y;
        /// Inequality multipliers of frame `t` (length `p`, `>= 0`).
        z_ineq;
        /// Lower-bound multipliers of frame `t` (length `n`, `>= 0`).
        z_lower;
        /// Upper-bound multipliers of frame `t` (length `n`, `>= 0`).
        z_upper;
        /// Coupling-row multipliers of frame `t` (length `q`, `>= 0`).
        z_coupling;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn carve_uses_exactly_the_declared_length() {
        for (n, m, p, q, c0, nc, k) in [
            (95, 30, 6, 148, 21, 74, 10),
            (4, 3, 1, 2, 2, 2, 5),
            (3, 3, 0, 0, 0, 0, 1),
            (7, 5, 2, 6, 1, 3, 3),
        ] {
            let dims = Dims::new(n, m, p, q, c0, nc, k).unwrap();
            let mut ws = vec![0.0; dims.workspace_len()];
            let mut idx = vec![0; dims.index_len()];
            let s = Solver::new(dims, Settings::default(), &mut ws, &mut idx);
            assert!(s.is_ok());
            let mut small = vec![0.0; dims.workspace_len() - 1];
            assert!(matches!(
                Solver::new(dims, Settings::default(), &mut small, &mut idx),
                Err(Error::WorkspaceTooSmall { .. })
            ));
            if dims.index_len() > 0 {
                let mut few = vec![0; dims.index_len() - 1];
                assert!(matches!(
                    Solver::new(dims, Settings::default(), &mut ws, &mut few),
                    Err(Error::IndexWorkspaceTooSmall { .. })
                ));
            }
        }
    }
}
