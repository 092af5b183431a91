//! The pipeline: a recording smoothed and prepared into per-frame equations,
//! and the runs over it that the command line offers (solve, compare,
//! inverse dynamics, frame export, verification against clarabel).

pub mod batch;
pub mod compare;
pub mod export;
pub mod input;
pub mod inverse_dynamics;
pub mod muscle_analysis;
pub mod prepare;
pub mod smoothing;
pub mod solve;
pub mod verify;
