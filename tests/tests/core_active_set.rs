//! The active-set method of the core (`qp/active_set.rs`, issue #18) on
//! seeded random windows without reaction costs, the windows it is made
//! for: a second solve of a window starts from the working set of the first
//! (whether the active-set or the interior-point method solved that one)
//! and must be taken by the active-set method at clarabel's optimum
//! (objective 1e-9 relative against clarabel at 1e-12, `x` 1e-6·(1 + |x|),
//! the original problem's KKT residuals <= 1e-9; the interior-point method
//! at its defaults stops at 1e-8): one-frame windows in one working set,
//! windows of several frames without rate rows, and windows of 1, 3 and 10
//! frames with rate rows (the block-tridiagonal working-set system); a
//! slide of the working sets ([`Solver::slide`]) changes the start, never
//! the answer. Windows with reaction costs never take it.

use clarabel::solver::SolverStatus;
use wmido::reference::clarabel::solve_reference;
use wmido_core::{Dims, Info, Settings, SolveStatus, Solver, WindowQp};
use wmido_tests::{kkt_of, random_window, Shape};

fn shapes() -> [Shape; 3] {
    [
        Shape {
            nu: 3,
            nc: 8,
            m: 5,
            p: 2,
            reaction_cost: false,
        },
        Shape {
            nu: 10,
            nc: 40,
            m: 16,
            p: 4,
            reaction_cost: false,
        },
        // the default model's size: 21 reactions, 74 bundles, 30 equations
        Shape {
            nu: 21,
            nc: 74,
            m: 30,
            p: 6,
            reaction_cost: false,
        },
    ]
}

/// The solve that gave `info` was the active set's, `Solved`, with
/// clarabel's objective to 1e-9 and the original problem's KKT residuals
/// <= 1e-9.
fn exact_by_the_active_set(
    tag: &str,
    dims: &Dims,
    qp: &WindowQp<'_>,
    solver: &Solver<'_>,
    info: &Info,
    reference_objective: f64,
) {
    assert!(info.active_set, "{tag}: {info:?}");
    assert_eq!(info.status, SolveStatus::Solved, "{tag}");
    let rel = (info.objective - reference_objective).abs() / reference_objective.abs().max(1.0);
    assert!(rel <= 1e-9, "{tag}: objective rel {rel:e}");
    let kkt = kkt_of(dims, qp, solver);
    assert!(
        kkt.primal <= 1e-9 && kkt.dual <= 1e-9 && kkt.complementarity <= 1e-9,
        "{tag}: {kkt:?}"
    );
}

#[test]
fn a_repeated_window_is_solved_exactly_from_its_working_set() {
    let mut first_by_active_set = 0;
    let mut cases = 0;
    for shape in shapes() {
        let dims = shape.dims(1);
        let mut ws = vec![0.0; dims.workspace_len()];
        let mut idx = vec![0; dims.index_len()];
        let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut idx).unwrap();
        for seed in 0..40u64 {
            let win = random_window(1000 + seed, shape, 1, false, false);
            let qp = win.qp();
            let reference = solve_reference(&dims, &qp, 1e-12).unwrap();
            if reference.status != SolverStatus::Solved {
                continue;
            }
            cases += 1;
            let tag = format!("seed {seed} {shape:?}");
            let first = solver.solve(&qp).unwrap();
            assert_eq!(first.status, SolveStatus::Solved, "{tag}: {first:?}");
            first_by_active_set += usize::from(first.active_set);
            let again = solver.solve(&qp).unwrap();
            exact_by_the_active_set(&tag, &dims, &qp, &solver, &again, reference.objective);
            assert_eq!(
                again.iterations, 1,
                "{tag}: the first solve's set is optimal"
            );
            let worst = solver
                .x(0)
                .iter()
                .zip(&reference.x)
                .map(|(a, b)| (a - b).abs() / (1.0 + b.abs()))
                .fold(0.0, f64::max);
            assert!(worst <= 1e-6, "{tag}: x differs by {worst:e}");
        }
    }
    assert!(cases >= 100, "{cases} solvable cases");
    // the windows follow each other unrelated: a cold or a far warm start
    // may fail and leave the window to the interior-point method; what it
    // does take is right (above)
    eprintln!("{first_by_active_set} of {cases} unrelated windows by the active set");
}

/// Solves each solvable window of `seeds` (`frames` frames, with rate rows
/// or not) twice on one solver: the second solve must be the active set's
/// exact optimum ([`exact_by_the_active_set`]). Returns the solvable cases.
fn second_solves_exact(
    shape: Shape,
    frames: usize,
    seeds: std::ops::Range<u64>,
    coupled: bool,
) -> usize {
    let dims = shape.dims(frames);
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut idx = vec![0; dims.index_len()];
    let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut idx).unwrap();
    let mut cases = 0;
    for seed in seeds {
        let win = random_window(seed, shape, frames, coupled, true);
        let qp = win.qp();
        let reference = solve_reference(&dims, &qp, 1e-12).unwrap();
        if reference.status != SolverStatus::Solved {
            continue;
        }
        cases += 1;
        let tag = format!("seed {seed} k {frames} coupled {coupled} {shape:?}");
        let first = solver.solve(&qp).unwrap();
        assert_eq!(first.status, SolveStatus::Solved, "{tag}: {first:?}");
        let again = solver.solve(&qp).unwrap();
        exact_by_the_active_set(&tag, &dims, &qp, &solver, &again, reference.objective);
    }
    cases
}

#[test]
fn a_repeated_coupled_window_is_solved_exactly_from_its_working_set() {
    let mut cases = 0;
    for shape in shapes() {
        for frames in [1usize, 3, 10] {
            cases += second_solves_exact(shape, frames, 300..306, true);
        }
    }
    assert!(cases >= 30, "{cases} solvable cases");
}

/// However far the working sets were slid ([`Solver::slide`]) before it,
/// a coupled window ends `Solved` at clarabel's optimum (by either
/// method); slid by nothing, it is the active set's.
#[test]
fn a_slide_changes_the_start_not_the_answer() {
    let shape = shapes()[1];
    let frames = 6;
    let dims = shape.dims(frames);
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut idx = vec![0; dims.index_len()];
    let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut idx).unwrap();
    let mut cases = 0;
    for seed in 0..6u64 {
        let win = random_window(700 + seed, shape, frames, true, true);
        let qp = win.qp();
        let reference = solve_reference(&dims, &qp, 1e-12).unwrap();
        if reference.status != SolverStatus::Solved {
            continue;
        }
        cases += 1;
        for slide in [0, 1, 3, frames] {
            let tag = format!("seed {seed} slide {slide}");
            solver.forget();
            solver.solve(&qp).unwrap();
            solver.slide(slide);
            let info = solver.solve(&qp).unwrap();
            assert_eq!(info.status, SolveStatus::Solved, "{tag}: {info:?}");
            let rel =
                (info.objective - reference.objective).abs() / reference.objective.abs().max(1.0);
            assert!(rel <= 1e-7, "{tag}: objective rel {rel:e}");
            if slide == 0 {
                exact_by_the_active_set(&tag, &dims, &qp, &solver, &info, reference.objective);
            }
        }
    }
    assert!(cases >= 4, "{cases} solvable cases");
}

#[test]
fn windows_with_reaction_costs_go_to_the_interior_point_method() {
    let shape = Shape {
        reaction_cost: true,
        ..shapes()[1]
    };
    for (frames, coupled) in [(1, false), (3, true)] {
        let dims = shape.dims(frames);
        let mut ws = vec![0.0; dims.workspace_len()];
        let mut idx = vec![0; dims.index_len()];
        let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut idx).unwrap();
        for seed in 0..5u64 {
            let win = random_window(seed, shape, frames, coupled, true);
            for _ in 0..2 {
                let info = solver.solve(&win.qp()).unwrap();
                assert!(!info.active_set, "{shape:?} k {frames} coupled {coupled}");
                assert!(info.iterations > 1);
            }
        }
    }
}

#[test]
fn a_window_of_separate_frames_is_solved_frame_by_frame() {
    for frames in [2, 5, 10] {
        second_solves_exact(shapes()[2], frames, 50..54, false);
    }
}

#[test]
fn forget_gives_the_bits_of_a_new_solver() {
    let shape = shapes()[2];
    let dims = shape.dims(1);
    let (a, b) = (
        random_window(3, shape, 1, false, false),
        random_window(4, shape, 1, false, false),
    );
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut idx = vec![0; dims.index_len()];
    let mut used = Solver::new(dims, Settings::default(), &mut ws, &mut idx).unwrap();
    used.solve(&a.qp()).unwrap();
    used.forget();
    let info = used.solve(&b.qp()).unwrap();
    let mut ws2 = vec![0.0; dims.workspace_len()];
    let mut idx2 = vec![0; dims.index_len()];
    let mut new = Solver::new(dims, Settings::default(), &mut ws2, &mut idx2).unwrap();
    let fresh = new.solve(&b.qp()).unwrap();
    assert_eq!(info.status, SolveStatus::Solved);
    assert_eq!(info.iterations, fresh.iterations);
    assert_eq!(info.active_set, fresh.active_set);
    for (x, y) in used.x(0).iter().zip(new.x(0)) {
        assert_eq!(x.to_bits(), y.to_bits());
    }
}

#[test]
fn off_it_never_runs() {
    let shape = shapes()[1];
    let dims = shape.dims(1);
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut idx = vec![0; dims.index_len()];
    let settings = Settings {
        active_set: false,
        ..Settings::default()
    };
    let mut solver = Solver::new(dims, settings, &mut ws, &mut idx).unwrap();
    let win = random_window(7, shape, 1, false, false);
    for _ in 0..2 {
        let info = solver.solve(&win.qp()).unwrap();
        assert!(!info.active_set);
        assert_eq!(info.status, SolveStatus::Solved);
    }
}
