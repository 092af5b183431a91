//! Bare-metal executable that links the solver: every symbol it reaches
//! (core, compiler_builtins, libm) must resolve. Built, never run.
#![no_std]
#![no_main]

use core::hint::black_box;
use wmido_core::{Dims, WindowQp};

#[no_mangle]
pub extern "C" fn _start() -> ! {
    // One frame, two variables (one coupled), one equality row.
    let frames = 1;
    let dims = match Dims::new(2, 1, 1, 1, 1, 1, frames) {
        Ok(dims) => dims,
        Err(_) => halt(),
    };
    let mut ws = [0.0f64; 4096];
    let mut idx = [0u32; 256];
    if ws.len() < dims.workspace_len() || idx.len() < dims.index_len() {
        halt();
    }
    let inf = f64::INFINITY;
    let hess = black_box([1.0, 1.0]);
    let lin = black_box([-1.0, 0.5]);
    let eq_mat = black_box([1.0, 1.0]);
    let eq_rhs = black_box([1.0]);
    let ineq_mat = black_box([1.0, -1.0]);
    let ineq_rhs = black_box([2.0]);
    let lower = black_box([0.0, -inf]);
    let upper = black_box([1.0, inf]);
    let cpl_prev = black_box([-1.0]);
    let cpl_cur = black_box([1.0]);
    let cpl_rhs = black_box([0.1]);
    let x_prev = black_box([0.0]);
    let qp = WindowQp {
        frames,
        hess: &hess,
        lin: &lin,
        eq_mat: &eq_mat,
        eq_rhs: &eq_rhs,
        ineq_mat: &ineq_mat,
        ineq_rhs: &ineq_rhs,
        lower: &lower,
        upper: &upper,
        cpl_prev: &cpl_prev,
        cpl_cur: &cpl_cur,
        cpl_rhs: &cpl_rhs,
        x_prev: Some(&x_prev),
        stored: None,
    };
    let _ = black_box(wmido_nostd_check::solve(dims, &mut ws, &mut idx, &qp));
    halt()
}

fn halt() -> ! {
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    halt()
}
