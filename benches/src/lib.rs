//! Bench helpers: window QPs of the default recording, and the timing of
//! one window by the core and by clarabel.

use std::hint::black_box;

use clarabel::solver::DefaultSettings;
use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, BenchmarkId};
use wmido::pipeline::prepare::Prepared;
use wmido::reference::clarabel::ReferenceSolver;
use wmido::reference::synthetic::OwnedWindow;
use wmido_core::{ActivationDynamics, Dims, Method, Solver, WindowQp};

/// Times one window `qp` under `label`: `core` (the core as given, each
/// solve after a solve of the same window), `core_cold` (each solve after
/// [`Solver::forget`]: as on a new solver),
/// `clarabel_fresh` (built per solve with `fresh()`) and `clarabel_reused`
/// (`reused`, updated through clarabel's data-update calls). The caller has
/// checked the solvers agree.
pub fn bench_solvers(
    group: &mut BenchmarkGroup<'_, WallTime>,
    label: &str,
    dims: &Dims,
    qp: &WindowQp<'_>,
    core: &mut Solver<'_>,
    fresh: impl Fn() -> DefaultSettings<f64>,
    reused: &mut ReferenceSolver,
) {
    let k = qp.frames;
    group.bench_function(BenchmarkId::new("core", label), |b| {
        b.iter(|| black_box(core.solve(black_box(qp)).unwrap()))
    });
    // each solve as on a new solver: without the working sets the
    // active-set method keeps from the solve before (of the same window)
    group.bench_function(BenchmarkId::new("core_cold", label), |b| {
        b.iter(|| {
            core.forget();
            black_box(core.solve(black_box(qp)).unwrap())
        })
    });
    group.bench_function(BenchmarkId::new("clarabel_fresh", label), |b| {
        b.iter(|| {
            let mut s = ReferenceSolver::new(dims, black_box(qp), fresh()).unwrap();
            black_box(s.solve(dims, k).objective)
        })
    });
    group.bench_function(BenchmarkId::new("clarabel_reused", label), |b| {
        b.iter(|| {
            reused.update(dims, black_box(qp)).unwrap();
            black_box(reused.solve(dims, k).objective)
        })
    });
}

/// The default model prepared on its 701-frame abduction.
pub fn default_recording() -> Prepared {
    wmido::pipeline::input::prepare_default(None).expect("the embedded default prepares")
}

/// The WMIDO window of `k` frames (activation dynamics on, `l = k / 2`)
/// that the marcher solves first at or after frame `from` of the default
/// recording, as the marcher built it, with its dimensions.
pub fn recording_window(p: &Prepared, k: usize, from: usize) -> (Dims, OwnedWindow) {
    let method = Method::wmido(k, (k / 2).max(1), Some(ActivationDynamics::default()));
    let mut ws = p.workspace(&method);
    let mut m = p
        .marcher(p.criterion, method, &mut ws)
        .expect("the default model marches");
    let mut sink = |_: &wmido_core::FrameResult<'_>| {};
    let mut windows = 0;
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).expect("frame pushes");
        if m.stats().windows > windows {
            windows = m.stats().windows;
            // the window just solved started at the first unsaved frame
            let start = m.stats().frames - method.step;
            if start >= from {
                let (d, qp) = m.last_window();
                return (d, OwnedWindow::from_qp(&qp));
            }
        }
    }
    panic!("no window of {k} frames starts at or after frame {from}");
}
