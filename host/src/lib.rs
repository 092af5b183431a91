//! # wmido (host)
//!
//! The std side of wmido: the clarabel reference solver for the window QPs
//! of `wmido-core`, and (as the project grows) model and motion files,
//! preprocessing into per-frame equations, the command line, outputs and plots.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod assembly;
pub mod check;
pub mod compare;
pub mod default_model;
pub mod export;
pub mod file_error;
pub mod hill;
pub mod inverse_dynamics;
pub mod kinematics;
pub mod model;
pub mod motion;
pub mod osim;
pub mod output;
pub mod path;
pub mod path_wrap;
pub mod plot;
pub mod prepare;
pub mod reference;
pub mod rhythm;
pub mod smoothing;
pub mod solve;
pub mod spool;
pub mod synthetic;
pub mod verify;
