//! Solver settings: plain data with documented defaults.

use super::error::Error;

/// Which factorization of the Newton system to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Factorization {
    /// The cheaper of the two by a flop estimate, where the Schur backend
    /// applies (the default).
    Auto,
    /// Always the frame-by-frame Riccati sweep.
    Riccati,
    /// The dual Schur complement wherever it applies (no cost on the
    /// uncoupled variables, `M` fits the workspace), else Riccati.
    Schur,
}

/// Interior-point settings. Tolerances are relative, as in clarabel 0.11,
/// measured in the ∞-norm (see [`crate::qp::Info`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Settings {
    /// Iteration limit; bounds the worst-case time. Default 50.
    pub max_iter: usize,
    /// Relative primal and dual residual tolerance. Default 1e-8.
    pub tol_feas: f64,
    /// Absolute duality-gap tolerance. Default 1e-8.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance. Default 1e-8.
    pub tol_gap_rel: f64,
    /// Infeasibility certificate tolerance. Default 1e-8.
    pub tol_infeas: f64,
    /// Fraction of the way to the boundary a step may go, in (0, 1). Default 0.99.
    pub max_step_fraction: f64,
    /// Static primal regularization: each reduced-Hessian pivot `φ` becomes
    /// `φ + static_reg·(φ + 1)`; iterative refinement removes its effect.
    /// Default 1e-12.
    pub static_reg: f64,
    /// Most iterative-refinement steps on one KKT solve, taken only while
    /// the relative residual exceeds 1e-13 and each step reduces it. At most 50. Default 10 (a well-conditioned solve takes none;
    /// near a degenerate vertex two were not enough for 1e-8 accuracy).
    pub refine_steps: usize,
    /// Which factorization of the Newton system. Default [`Factorization::Auto`].
    pub factorization: Factorization,
    /// Start from the previous solve's point instead of the least-squares
    /// point, when the previous solve of this solver ended `Solved` on a
    /// window of as many frames (consecutive SO frames): its `x` and
    /// multipliers, the slacks of the new rows at that `x`, each slack and
    /// multiplier raised to at least `warm_floor`, if that point is within
    /// `warm_radius`. Frame `t` starts from the previous window's frame `t`:
    /// overlapping windows are not shifted onto each other (made for k = 1).
    /// The iteration limit and the statuses are those of a cold start.
    /// Default `false`. With the active-set method on ([`Settings::active_set`])
    /// it touches only the windows that method leaves to the interior-point
    /// method.
    pub warm_start: bool,
    /// Least slack and multiplier of a warm start (`warm_start`), in the
    /// scaled rows' units (each row has unit ∞-norm), `> 0`. Default 1e-2.
    pub warm_floor: f64,
    /// Largest relative primal and dual residual (as in [`crate::qp::Info`])
    /// of the warm point for it to be taken; a farther one starts cold.
    /// `> 0`. Default 0.1.
    pub warm_radius: f64,
    /// Try the active-set method (`qp/active_set.rs`) first on a window
    /// whose reduced Hessian is diagonal and positive (SO, WMIDO and EID
    /// without reaction costs, with or without rate rows), starting from
    /// the working sets of the last window solved; the interior-point
    /// method takes the window when it does not apply or does not end on a
    /// point that passes the termination test. Default `true`.
    pub active_set: bool,
    /// Most working sets the active-set method solves on one window,
    /// `>= 1`; each is one block-tridiagonal Cholesky factorization of
    /// the window's equalities and held rows. Default 12.
    pub active_set_iter: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iter: 50,
            tol_feas: 1e-8,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_infeas: 1e-8,
            max_step_fraction: 0.99,
            static_reg: 1e-12,
            refine_steps: 10,
            factorization: Factorization::Auto,
            warm_start: false,
            warm_floor: 1e-2,
            warm_radius: 0.1,
            active_set: true,
            active_set_iter: 12,
        }
    }
}

impl Settings {
    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`Error::InvalidSettings`] naming the first bad field.
    pub fn validate(&self) -> Result<(), Error> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if self.max_iter == 0 {
            return Err(Error::InvalidSettings { field: "max_iter" });
        }
        if !pos(self.tol_feas) {
            return Err(Error::InvalidSettings { field: "tol_feas" });
        }
        if !pos(self.tol_gap_abs) {
            return Err(Error::InvalidSettings {
                field: "tol_gap_abs",
            });
        }
        if !pos(self.tol_gap_rel) {
            return Err(Error::InvalidSettings {
                field: "tol_gap_rel",
            });
        }
        if !pos(self.tol_infeas) {
            return Err(Error::InvalidSettings {
                field: "tol_infeas",
            });
        }
        if !(self.max_step_fraction > 0.0 && self.max_step_fraction < 1.0) {
            return Err(Error::InvalidSettings {
                field: "max_step_fraction",
            });
        }
        if !(self.static_reg.is_finite() && self.static_reg >= 0.0 && self.static_reg < 1e-2) {
            return Err(Error::InvalidSettings {
                field: "static_reg",
            });
        }
        if !pos(self.warm_floor) {
            return Err(Error::InvalidSettings {
                field: "warm_floor",
            });
        }
        if !pos(self.warm_radius) {
            return Err(Error::InvalidSettings {
                field: "warm_radius",
            });
        }
        if self.active_set_iter == 0 {
            return Err(Error::InvalidSettings {
                field: "active_set_iter",
            });
        }
        if self.refine_steps > 50 {
            return Err(Error::InvalidSettings {
                field: "refine_steps",
            });
        }
        Ok(())
    }
}
