//! # wmido-core
//!
//! A `no_std`, allocation-free, deterministic interior-point solver for the
//! window QPs of WMIDO (Quental, Folgado & Ambrósio 2016) and its reference
//! methods SO and EID.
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
//! `u32` slice of [`Dims::index_len`] values, so a firmware can keep them
//! in `static`s and a host in `Vec`s. After
//! [`Solver::new`] nothing allocates, prints or panics on numeric data:
//! NaN in gives [`SolveStatus::InvalidInput`] out.
//!
//! How: the uncoupled variables (joint reactions) are eliminated exactly by a
//! QR of their equality columns; a Mehrotra predictor–corrector iterates on
//! the reduced QP, whose Newton systems are factored either by a
//! frame-by-frame Riccati sweep (cost linear in `k`) or, for short windows
//! with a diagonal reduced Hessian, by a dual Schur complement over the
//! few complicating rows per frame. The same source gives the same bits on
//! every target (no FMA, fixed reduction order, `libm::sqrt`).
//!
//! On top of the solver sits the muscle problem of the paper: a [`Model`]
//! (volumes, PCSA, GH stability, non-negative contact forces), per-frame
//! [`Frame`]s (equations of motion over `[λ; a]`, force factors, glenoid
//! axes), a [`Criterion`] (J1, J2, `Σ a²`) and a [`Method`] (SO, MSO, EID,
//! WMIDO with window `k` and step `l`, activation dynamics on or off). A
//! [`Marcher`] streams frames through windows in fixed memory and hands
//! back one [`FrameResult`] per frame, in order.
//!
//! Two layers, each a module: [`qp`], the window-QP interior-point solver,
//! which knows nothing of muscles; and [`muscle`], the muscle problem, which
//! builds window QPs and solves them through the [`WindowSolver`] trait
//! (implemented by [`Solver`], and on the host by a reference solver). The
//! dense kernels both use are in a private `linalg` module. The items of
//! both layers are re-exported here, flat, for short paths.
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod linalg;
pub mod muscle;
pub mod qp;

pub use muscle::{
    window_dims, ActivationDynamics, Criterion, Frame, FrameResult, GhForce, GhModel, Glenoid,
    MarchStats, Marcher, Method, Model, MuscleDims, StoredSizes, WindowSolver,
};
pub use qp::{
    Dims, Error, Factorization, Info, KktBackend, Settings, SliceStore, SolveStatus, Solver,
    StoreError, WindowQp, WindowStore,
};
