//! Shared helpers of the wmido integration tests: re-exports of the host's
//! synthetic window generator and KKT check, and the planar test arm.

pub mod arm;

pub use wmido::check::{kkt_of, Kkt};
pub use wmido::synthetic::{random_window, OwnedWindow, Rng, Shape, DT, TAU_ACT, TAU_DEACT};
