//! The core does not touch the heap after setup (issue #2): a counting
//! global allocator sees zero allocations during `Solver::solve`.
//!
//! This file is its own test binary, so the allocator counts only what this
//! thread does (`thread_local!` with a const initializer needs no heap).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use wmido_core::{Settings, SolveStatus, Solver};
use wmido_tests::{random_window, Shape};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards every call to the system allocator unchanged; only
// counts on the side.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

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
    let mut solver = Solver::new(dims, Settings::default(), &mut ws).unwrap();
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
        paths.insert(format!("{:?}", info.path));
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
