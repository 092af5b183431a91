//! Biomechanics: from a model and one instant of motion to the equations of
//! motion the core solves: forward kinematics, muscle paths (via points,
//! obstacles and OpenSim's wrapping), passive forces along paths (ligaments,
//! point springs) and bushings, the default model's scapulohumeral
//! rhythm, Hill-type muscle curves and the Newton–Euler assembly.

pub mod assembly;
pub mod bushing;
pub mod degroote;
pub mod dynamics;
pub mod geometry;
pub mod hill;
pub mod kinematics;
pub mod millard;
pub mod path;
pub mod path_force;
pub mod path_wrap;
pub mod rhythm;
