//! Compiles `wmido-core` as a dependency of a `#![no_std]` crate for a
//! bare-metal target. Nothing here runs; see `.ci/nostd-build.sh`.
#![no_std]

use wmido_core::{Dims, Error, Info, Settings, Solver, WindowQp};

/// Workspace length for a frame shape, `None` for invalid dimensions.
pub fn workspace_len(
    n: usize,
    m: usize,
    p: usize,
    q: usize,
    coupled_start: usize,
    coupled_len: usize,
    max_frames: usize,
) -> Option<usize> {
    Dims::new(n, m, p, q, coupled_start, coupled_len, max_frames)
        .ok()
        .map(|dims| dims.workspace_len())
}

/// Solves one window with default settings in caller-provided workspaces.
pub fn solve(
    dims: Dims,
    workspace: &mut [f64],
    indices: &mut [u32],
    qp: &WindowQp<'_>,
) -> Result<Info, Error> {
    let mut solver = Solver::new(dims, Settings::default(), workspace, indices)?;
    solver.solve(qp)
}
