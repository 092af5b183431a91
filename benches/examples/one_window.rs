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
//! (k = 1, one QP a frame, default settings) inside `solve_once_so`, for
//! the instructions of an SO frame (issue #18): the count over 701.
//! `so-warm` marches cold first, then with `warm_start` (the second call
//! of `solve_once_so`; callgrind counts both, subtract `so`'s), and prints
//! the iterations of each and the largest activation difference.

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

/// What an SO march gives: total cost, iterations, and every frame's
/// activations (for comparing a warm march with a cold one).
struct SoRun {
    cost: f64,
    iterations: usize,
    activations: Vec<f64>,
}

#[inline(never)]
fn solve_once_so(
    p: &wmido::pipeline::prepare::Prepared,
    ws: &mut wmido::pipeline::prepare::Workspace,
    settings: Settings,
    run: &mut SoRun,
) {
    let mut m = wmido_core::Marcher::new(
        p.model(),
        p.criterion,
        Method::so(),
        settings,
        1,
        &mut ws.reals,
        &mut ws.indices,
    )
    .expect("the default model marches");
    let mut sink = |r: &wmido_core::FrameResult<'_>| {
        assert_eq!(r.status, wmido_core::SolveStatus::Solved);
        run.iterations += r.iterations;
        run.activations.extend_from_slice(r.activations);
    };
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).expect("frame pushes");
    }
    m.finish(&mut sink);
    assert_eq!(m.stats().failed_frames, 0);
    run.cost = m.stats().cost;
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "core".into());
    let p = wmido_benches::default_recording();
    if which == "so" || which == "so-warm" {
        let frames = p.frames.len();
        let mut ws = p.workspace(&Method::so());
        let mut run = |settings: Settings| {
            let mut r = SoRun {
                cost: 0.0,
                iterations: 0,
                activations: Vec::with_capacity(frames * 80),
            };
            solve_once_so(&p, &mut ws, settings, &mut r);
            r
        };
        let cold = run(Settings::default());
        let mut r = cold;
        if which == "so-warm" {
            let warm_floor = std::env::var("WARM_FLOOR")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(Settings::default().warm_floor);
            let warm_radius = std::env::var("WARM_RADIUS")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(Settings::default().warm_radius);
            let warm = run(Settings {
                warm_start: true,
                warm_floor,
                warm_radius,
                ..Settings::default()
            });
            let diff = warm
                .activations
                .iter()
                .zip(&r.activations)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            println!(
                "cold: {} iterations, cost {:.12e}; warm: max |a_warm - a_cold| {diff:.3e}",
                r.iterations, r.cost
            );
            r = warm;
        }
        println!(
            "{which}: {frames} frames, {} iterations ({:.2} a frame), cost {:.12e}",
            r.iterations,
            r.iterations as f64 / frames as f64,
            r.cost
        );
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
