//! Reference checks, independent of the core's own algorithm: the same
//! window QP solved by clarabel, seeded synthetic windows of paper size, and
//! a check of a solution against the KKT conditions of the original QP.

pub mod check;
pub mod clarabel;
pub mod synthetic;
