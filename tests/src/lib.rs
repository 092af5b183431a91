//! Shared helpers of the wmido integration tests: re-exports of the host's
//! synthetic window generator and KKT check, and the planar test arm.

pub mod arm;

pub use wmido::reference::check::{kkt_of, Kkt};
pub use wmido::reference::synthetic::{
    random_window, OwnedWindow, Rng, Shape, DT, TAU_ACT, TAU_DEACT,
};

/// Solver settings at tolerance 1e-11: for comparisons of `x` between
/// problems that are the same (at the default 1e-8 the activations are only
/// fixed to ~1e-5, for the core as for clarabel).
pub fn tight() -> wmido_core::Settings {
    wmido_core::Settings {
        tol_feas: 1e-11,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        ..wmido_core::Settings::default()
    }
}

/// A small window shape (3 uncoupled + 8 coupled variables, 5 equalities,
/// 2 inequalities, reaction costs on) for status and property tests.
pub const SMALL: Shape = Shape {
    nu: 3,
    nc: 8,
    m: 5,
    p: 2,
    reaction_cost: true,
};

/// A global allocator that counts allocations per thread, for the tests
/// that prove a loop stays off the heap. A test binary installs it with
/// `#[global_allocator] static GLOBAL: Counting = Counting;` and reads
/// [`allocations`]; `thread_local!` with a const initializer needs no heap.
pub struct Counting;

thread_local! {
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Allocations (and reallocations) made by this thread so far.
pub fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

// SAFETY: forwards every call to the system allocator unchanged; only
// counts on the side.
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}
