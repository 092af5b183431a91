//! One solve of one window of the default recording (k = 10, activation
//! dynamics on, the first window at or after frame 190), by the core or by
//! clarabel, for instruction counts under callgrind (issue #8):
//!
//! ```sh
//! cargo build --release -p wmido-benches --example one_window
//! valgrind --tool=callgrind --toggle-collect='*solve_once*' \
//!     target/release/examples/one_window core      # or: clarabel
//! ```
//!
//! Only `solve_once_core` / `solve_once_clarabel` are counted (setup,
//! preprocessing and clarabel's construction outside them are not; clarabel
//! is built fresh inside, as `clarabel_fresh` in the criterion bench).
//!
//! `so` instead marches all 701 frames of the default recording with SO
//! (k = 1, one QP a frame) inside `solve_once_so`, for the instructions of
//! an SO frame (issue #18): the count over 701.

use std::hint::black_box;
use wmido::reference::clarabel::{model_run_settings, ReferenceSolver};
use wmido::reference::synthetic::OwnedWindow;
use wmido_core::{Dims, Method, Settings, Solver};

#[inline(never)]
fn solve_once_core(solver: &mut Solver<'_>, w: &OwnedWindow) -> f64 {
    solver.solve(&w.qp()).expect("window fits").objective
}

#[inline(never)]
fn solve_once_clarabel(dims: &Dims, w: &OwnedWindow) -> f64 {
    let qp = w.qp();
    let mut s = ReferenceSolver::new(dims, &qp, model_run_settings(1e-8)).expect("clarabel builds");
    s.solve(dims, qp.frames).objective
}

#[inline(never)]
fn solve_once_so(
    p: &wmido::pipeline::prepare::Prepared,
    ws: &mut wmido::pipeline::prepare::Workspace,
) -> f64 {
    let mut m = p
        .marcher(p.criterion, Method::so(), ws)
        .expect("the default model marches");
    let mut sink = |r: &wmido_core::FrameResult<'_>| {
        assert_eq!(r.status, wmido_core::SolveStatus::Solved);
    };
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).expect("frame pushes");
    }
    m.finish(&mut sink);
    assert_eq!(m.stats().failed_frames, 0);
    m.stats().cost
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "core".into());
    let p = wmido_benches::default_recording();
    if which == "so" {
        let mut ws = p.workspace(&Method::so());
        let cost = solve_once_so(&p, &mut ws);
        println!("so: {} frames, cost {cost:.12e}", p.frames.len());
        return;
    }
    let (dims, w) = wmido_benches::recording_window(&p, 10, 190);
    let f = match which.as_str() {
        "core" => {
            let mut ws = vec![0.0; dims.workspace_len()];
            let mut ws_idx = vec![0; dims.index_len()];
            let mut solver =
                Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).expect("solver");
            solve_once_core(&mut solver, black_box(&w))
        }
        "clarabel" => solve_once_clarabel(&dims, black_box(&w)),
        other => {
            eprintln!("one_window: expected core, clarabel or so, got {other}");
            std::process::exit(2);
        }
    };
    println!("{which}: objective {f:.12e}");
}
