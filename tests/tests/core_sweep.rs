//! A seeded sweep over many window shapes (issue #2): every window solves,
//! its objective matches clarabel's to 1e-7 relative and its KKT residuals
//! on the original problem are <= 1e-8. Windows where clarabel itself fails
//! are counted and must stay rare.

use clarabel::solver::SolverStatus;
use wmido::reference::clarabel::solve_reference;
use wmido_core::{Settings, SolveStatus, Solver};
use wmido_tests::{kkt_of, random_window, Shape};

#[test]
fn seeded_sweep_of_shapes() {
    let shapes = [
        Shape {
            nu: 3,
            nc: 8,
            m: 5,
            p: 2,
            reaction_cost: true,
        },
        Shape {
            nu: 10,
            nc: 40,
            m: 16,
            p: 4,
            reaction_cost: false,
        },
        Shape {
            nu: 0,
            nc: 6,
            m: 2,
            p: 0,
            reaction_cost: true,
        },
        Shape {
            nu: 5,
            nc: 5,
            m: 5,
            p: 3,
            reaction_cost: false,
        },
        Shape {
            nu: 2,
            nc: 12,
            m: 2,
            p: 1,
            reaction_cost: true,
        },
    ];
    let (mut total, mut reference_failed, mut max_iter) = (0, 0, 0);
    for seed in 0..12u64 {
        for (si, shape) in shapes.iter().enumerate() {
            for k in [1usize, 3, 8] {
                for coupled in [false, true] {
                    let prev = seed % 3 != 0;
                    let dims = shape.dims(k);
                    let w = random_window(seed * 7919 + si as u64, *shape, k, coupled, prev);
                    let qp = w.qp();
                    let mut ws = vec![0.0; dims.workspace_len()];
                    let mut ws_idx = vec![0; dims.index_len()];
                    let mut s =
                        Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
                    let info = s.solve(&qp).unwrap();
                    let tag =
                        format!("seed {seed} shape {shape:?} k {k} coupled {coupled} prev {prev}");
                    assert_eq!(info.status, SolveStatus::Solved, "{tag}: {info:?}");
                    let kkt = kkt_of(&dims, &qp, &s);
                    assert!(
                        kkt.primal <= 1e-8 && kkt.dual <= 1e-8 && kkt.complementarity <= 1e-8,
                        "{tag}: {kkt:?}"
                    );
                    max_iter = max_iter.max(info.iterations);
                    total += 1;
                    let r = solve_reference(&dims, &qp, 1e-10).unwrap();
                    if r.status != SolverStatus::Solved {
                        reference_failed += 1;
                        continue;
                    }
                    let rel = (info.objective - r.objective).abs() / r.objective.abs().max(1.0);
                    assert!(
                        rel <= 1e-7,
                        "{tag}: objective {} vs clarabel {}",
                        info.objective,
                        r.objective
                    );
                }
            }
        }
    }
    assert_eq!(total, 360);
    assert!(
        reference_failed <= 3,
        "clarabel failed on {reference_failed} windows"
    );
    assert!(max_iter <= 30, "an iteration count of {max_iter}");
}
