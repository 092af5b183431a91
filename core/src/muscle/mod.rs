//! The muscle-force problem of Quental et al. (2016) on top of the window-QP
//! solver ([`crate::qp`]): the upper layer of the crate.
//!
//! Modules, each using only those listed before it (and `qp`): `model`
//! (sizes, model constants, the glenoid axes, a frame); `criterion` (J1, J2,
//! `Σ a²`, Eq. 7); `activation` (activation dynamics as rate rows, Eq. 4–6);
//! `glenoid` (the GH stability rows, Eq. 3d); `method` (SO, MSO, EID,
//! WMIDO); `queue` (the frames waiting for a window); `window` (building a
//! window QP from them); `march` (the [`Marcher`] and the [`WindowSolver`]
//! trait it is generic over).

mod activation;
mod criterion;
mod glenoid;
mod march;
mod method;
mod model;
mod queue;
mod window;

pub use activation::ActivationDynamics;
pub use criterion::Criterion;
pub use glenoid::GhForce;
pub use march::{FrameResult, MarchStats, Marcher, StoredSizes, WindowSolver};
pub use method::Method;
pub use model::{Frame, GhModel, Glenoid, Model, MuscleDims};
pub use window::window_dims;
