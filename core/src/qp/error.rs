//! Errors (bad structure, caught before any arithmetic) and the solver status
//! (what happened to the numbers).

use core::fmt;

/// A structural problem with the solver's inputs: sizes, capacities,
/// settings. Numeric trouble is never an `Error`; it is a [`SolveStatus`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Error {
    /// The dimensions break an invariant of [`crate::Dims::new`].
    InvalidDims,
    /// The workspace slice is shorter than [`crate::Dims::workspace_len`].
    WorkspaceTooSmall {
        /// `f64` needed.
        needed: usize,
        /// `f64` given.
        given: usize,
    },
    /// The index workspace slice is shorter than [`crate::Dims::index_len`].
    IndexWorkspaceTooSmall {
        /// `u32` needed.
        needed: usize,
        /// `u32` given.
        given: usize,
    },
    /// The window has more frames than the capacity the solver was made for,
    /// or none.
    WindowTooLarge {
        /// Frames in the window.
        frames: usize,
        /// Capacity.
        capacity: usize,
    },
    /// A data slice of the window QP has the wrong length.
    DataLength {
        /// Which slice.
        field: &'static str,
    },
    /// A setting is out of its documented range.
    InvalidSettings {
        /// Which setting.
        field: &'static str,
    },
    /// A model constant is out of range (non-positive volume, index out of
    /// bounds, …).
    InvalidModel {
        /// Which field.
        field: &'static str,
    },
    /// The method's window and step break `1 <= step <= window`, or the
    /// window exceeds the capacity the marcher was made for.
    InvalidMethod {
        /// What is wrong.
        field: &'static str,
    },
    /// A frame's time stamp is not after the previous one's (or not finite).
    TimeNotIncreasing {
        /// Index of the offending frame in the recording.
        frame: usize,
    },
    /// The window store ([`crate::WindowStore`]) failed to keep a frame;
    /// the store says why.
    StoreFailed,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidDims => write!(f, "invalid window dimensions"),
            Error::WorkspaceTooSmall { needed, given } => {
                write!(f, "workspace too small: {given} f64 given, {needed} needed")
            }
            Error::IndexWorkspaceTooSmall { needed, given } => {
                write!(
                    f,
                    "index workspace too small: {given} u32 given, {needed} needed"
                )
            }
            Error::WindowTooLarge { frames, capacity } => {
                write!(
                    f,
                    "window of {frames} frames does not fit capacity {capacity}"
                )
            }
            Error::DataLength { field } => write!(f, "window data `{field}` has the wrong length"),
            Error::InvalidSettings { field } => write!(f, "setting `{field}` is out of range"),
            Error::InvalidModel { field } => write!(f, "model field `{field}` is out of range"),
            Error::InvalidMethod { field } => write!(f, "invalid method: {field}"),
            Error::TimeNotIncreasing { frame } => {
                write!(
                    f,
                    "frame {frame}: time stamp not after the previous frame's"
                )
            }
            Error::StoreFailed => write!(f, "the window store failed to keep a frame"),
        }
    }
}

impl core::error::Error for Error {}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum SolveStatus {
    /// Primal residual, dual residual and gap are within tolerance.
    Solved,
    /// `max_iter` iterations were done without meeting the tolerances; the
    /// last iterate is returned.
    MaxIterations,
    /// A certificate `(y, z >= 0)` with `Aᵀy + Cᵀz ≈ 0`, `bᵀy + hᵀz < 0` was
    /// found: no point satisfies the constraints. (To `tol_infeas`, or to
    /// `√tol_infeas` when the iterations ran out or stalled while still
    /// primal infeasible.)
    PrimalInfeasible,
    /// A direction `d` with `H d ≈ 0`, `A d ≈ 0`, `C d <= 0`, `cᵀd < 0` was
    /// found: the objective is unbounded below.
    DualInfeasible,
    /// A factorization failed or the iterates stopped making progress.
    NumericalError,
    /// The data hold NaN, an infinity where none is allowed, `lower > upper`,
    /// a negative Hessian entry, more finite bounds on the uncoupled
    /// variables of a frame than [`crate::Dims::uncoupled_bounds`], or
    /// equality columns of the uncoupled variables that are rank deficient.
    InvalidInput,
}

impl fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            SolveStatus::Solved => "solved",
            SolveStatus::MaxIterations => "maximum iterations reached",
            SolveStatus::PrimalInfeasible => "primal infeasible",
            SolveStatus::DualInfeasible => "dual infeasible (unbounded)",
            SolveStatus::NumericalError => "numerical error",
            SolveStatus::InvalidInput => "invalid input data",
        };
        f.write_str(s)
    }
}
