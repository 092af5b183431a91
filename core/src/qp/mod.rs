//! The window-QP interior-point solver: the lower layer of the crate, which
//! knows nothing of muscles.
//!
//! A window holds `k` frames; every frame has the same shape ([`Dims`]):
//!
//! ```text
//! min  Σ_t ½ x_tᵀ H_t x_t + c_tᵀ x_t        H_t diagonal, >= 0
//! s.t. A_t x_t = b_t,  G_t x_t <= h_t,  lo_t <= x_t <= hi_t
//!      E_t x_{t−1} + D_t x_t <= f_t          (diagonal, coupled variables only)
//! ```
//!
//! The data are borrowed as a [`WindowQp`]; all other memory is one
//! caller-provided `f64` slice of [`Dims::workspace_len`] values and one
//! `u32` slice of [`Dims::index_len`] values (`layout.rs`).
//!
//! Modules, each using only those listed before it: `error` (structural
//! errors, [`SolveStatus`]); `dims` (shapes and named row ranges);
//! `settings`; `problem` (the borrowed data); `layout` (how storage is
//! counted and carved); `iterate` (the primal–dual point, residuals, step);
//! `reduce` (elimination of the uncoupled variables and recovery); `rows`
//! (the inequality operators `C v`, `Cᵀ w`); `kkt` (the Newton system with
//! its two backends, `kkt/riccati.rs` and `kkt/schur.rs`); `solver` (the
//! [`Solver`] and its storage); `ipm` (the Mehrotra loop); `active_set`
//! (the active-set method tried first on windows with a diagonal reduced
//! Hessian, with or without rate rows); `store` (the caller's out-of-core
//! storage of the Riccati factors of long windows).

mod active_set;
mod dims;
mod error;
mod ipm;
mod iterate;
mod kkt;
pub(crate) mod layout;
mod problem;
mod reduce;
mod rows;
mod settings;
mod solver;
mod store;

pub use dims::Dims;
pub use error::{Error, SolveStatus};
pub use kkt::KktBackend;
pub(crate) use problem::FrameQp;
pub use problem::WindowQp;
pub use settings::{Factorization, Settings};
pub use solver::{Info, Solver};
pub use store::{SliceStore, StoreError, WindowStore};
