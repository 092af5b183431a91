//! # wmido (host)
//!
//! The std side of wmido: model and motion files, the biomechanics that
//! turns them into per-frame equations of motion, the pipeline that
//! prepares a recording and marches the `wmido-core` solver over it, and the
//! clarabel reference it is checked against. The `wmido` command line
//! (`src/cli/`) is a thin layer on top.
//!
//! The layers, each a folder; a module uses only its own layer and the
//! layers below it:
//!
//! ```text
//! cli (binary)  ->  pipeline  ->  biomech  ->  formats
//!                       |
//!                       +------>  reference   (clarabel, synthetic windows, KKT check)
//! ```
//!
//! - [`formats`]: the files: model TOML, OpenSim `.osim`, motions, result
//!   tables and plots, spools, and the embedded default model.
//! - [`biomech`]: kinematics, muscle paths and wrapping, the scapulohumeral
//!   rhythm, Hill muscle curves and the Newton–Euler assembly.
//! - [`pipeline`]: smoothing, preparation, and the runs behind each command
//!   (solve, compare, inverse dynamics, frame export, verification).
//! - [`reference`](mod@reference): the window QP solved by clarabel, seeded synthetic
//!   windows and an independent KKT check; it uses only `wmido-core`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

/// A note on stderr, like `eprintln!` but never a panic: a stderr whose
/// reader has gone (a closed pipe) loses the note, not the run.
#[macro_export]
macro_rules! note {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

pub mod biomech;
pub mod formats;
pub mod pipeline;
pub mod reference;
