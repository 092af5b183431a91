//! Per-window solve time: the core against clarabel (built fresh per window,
//! and reused through its data-update calls with presolve off), on
//! identical paper-size synthetic windows (21 reactions + 74 activations,
//! 30 equations, 6 inequalities per frame), `k` = 4, 10, 20, activation
//! dynamics off and on, all at tolerance 1e-8. The core runs with its
//! default factorization choice and forced onto the Riccati sweep. The
//! results are checked equal (objective to 1e-7 relative) before anything
//! is timed.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::Duration;
use wmido::reference::clarabel::{reference_settings, ReferenceSolver};
use wmido::reference::synthetic::{random_window, Shape};
use wmido_benches::bench_solvers;
use wmido_core::{Factorization, Settings, SolveStatus, Solver};

fn windows(c: &mut Criterion) {
    let shape = Shape::PAPER;
    let mut group = c.benchmark_group("window");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for k in [4usize, 10, 20] {
        for coupled in [false, true] {
            let label = format!("k{k}_{}", if coupled { "coupled" } else { "uncoupled" });
            let dims = shape.dims(k);
            let w = random_window(42 + k as u64, shape, k, coupled, true);
            let qp = w.qp();
            let mut ws = vec![0.0; dims.workspace_len()];
            let mut ws_idx = vec![0; dims.index_len()];
            let mut core = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
            let info = core.solve(&qp).unwrap();
            assert_eq!(info.status, SolveStatus::Solved);
            let mut reused =
                ReferenceSolver::new(&dims, &qp, reference_settings(false, 1e-8)).unwrap();
            let r = reused.solve(&dims, k);
            let rel = (info.objective - r.objective).abs() / r.objective.abs().max(1.0);
            assert!(
                rel <= 1e-7,
                "{label}: core {} vs clarabel {}",
                info.objective,
                r.objective
            );

            // the same core forced onto the frame-by-frame Riccati sweep
            let mut ws_r = vec![0.0; dims.workspace_len()];
            let mut ws_r_idx = vec![0; dims.index_len()];
            let riccati = Settings {
                factorization: Factorization::Riccati,
                ..Settings::default()
            };
            let mut core_r = Solver::new(dims, riccati, &mut ws_r, &mut ws_r_idx).unwrap();
            assert_eq!(core_r.solve(&qp).unwrap().status, SolveStatus::Solved);
            group.bench_function(BenchmarkId::new("core_riccati", &label), |b| {
                b.iter(|| black_box(core_r.solve(black_box(&qp)).unwrap()))
            });
            bench_solvers(
                &mut group,
                &label,
                &dims,
                &qp,
                &mut core,
                || reference_settings(true, 1e-8),
                &mut reused,
            );
        }
    }
    group.finish();
}

// criterion's HTML plots off: the host enables plotters' ab_glyph text,
// which needs a registered font that criterion's plot code does not register
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = windows
}
criterion_main!(benches);
