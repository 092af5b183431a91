//! The core does not touch the heap after setup (issue #2): a counting
//! global allocator sees zero allocations during `Solver::solve`.
//!
//! This file is its own test binary, so the allocator counts only what this
//! thread does (`thread_local!` with a const initializer needs no heap).

use wmido_core::{Settings, SolveStatus, Solver};
use wmido_tests::{allocations, random_window, Counting, Shape};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn solve_makes_no_heap_allocation() {
    // without reaction costs short windows take the Schur path; with them
    // the Riccati path: both must stay off the heap
    let shape = Shape::PAPER;
    let costly = Shape {
        reaction_cost: true,
        ..Shape::PAPER
    };
    let dims = shape.dims(10);
    let windows: Vec<_> = (0..8)
        .map(|s| {
            let sh = if s < 4 { shape } else { costly };
            random_window(s, sh, if s % 4 == 3 { 4 } else { 10 }, s % 2 == 0, true)
        })
        .collect();
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
    // the counter itself works
    let before = allocations();
    drop(std::hint::black_box(vec![1u8; 16]));
    assert_eq!(allocations(), before + 1);
    let mut paths = std::collections::BTreeSet::new();
    for w in &windows {
        let qp = w.qp();
        let before = allocations();
        let info = solver.solve(&qp).unwrap();
        let after = allocations();
        paths.insert(format!("{:?}", info.backend));
        assert_eq!(info.status, SolveStatus::Solved);
        assert!(info.iterations > 5);
        assert_eq!(
            after - before,
            0,
            "solve allocated {} times",
            after - before
        );
    }
    assert_eq!(paths.len(), 2, "both factorizations exercised: {paths:?}");
}

/// With a window store (its backing allocated before) the solves, the
/// window's records read from the store or not, stay off the heap too.
#[test]
fn a_solve_with_a_store_makes_no_heap_allocation() {
    let dims = Shape::PAPER.dims(12).with_window_store();
    let mut backing = vec![0.0; dims.factor_store_len()];
    let mut store = wmido_core::SliceStore(&mut backing);
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut solver =
        Solver::with_window_store(dims, Settings::default(), &mut ws, &mut ws_idx, &mut store)
            .unwrap();
    for s in 0..3 {
        let w = random_window(20 + s, Shape::PAPER, 12, true, s != 1);
        let qp = w.qp();
        let before = allocations();
        let info = solver.solve(&qp).unwrap();
        let after = allocations();
        assert_eq!(info.status, SolveStatus::Solved);
        assert_eq!(
            after - before,
            0,
            "solve allocated {} times",
            after - before
        );
    }
}
