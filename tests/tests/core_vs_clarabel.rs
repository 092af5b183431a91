//! The core against clarabel on seeded random feasible windows (issue #2):
//! objective to 1e-7 relative, `x` to 1e-6·(1 + |x|), and the core's own KKT
//! residuals on the original problem <= 1e-8.
//!
//! Tolerances: a relative gap of 1e-8 (the default of both solvers) fixes
//! the objective to ~1e-8 but `x` only to ~sqrt(gap / curvature), about
//! 1e-5 on these problems, for clarabel as for the core. So the `x`
//! comparison runs the core at 1e-11 and clarabel at 1e-12; the objective and KKT checks run the
//! core at its defaults.

use clarabel::solver::SolverStatus;
use wmido::reference::clarabel::solve_reference;
use wmido_core::{Settings, SolveStatus, Solver};
use wmido_tests::{kkt_of, random_window, tight, Shape, SMALL};

fn check(seed: u64, shape: Shape, frames: usize, coupled: bool, with_prev: bool) {
    let dims = shape.dims(frames);
    let win = random_window(seed, shape, frames, coupled, with_prev);
    let qp = win.qp();
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
    let info = solver.solve(&qp).unwrap();
    // the yardstick runs tighter than the core (1e-8), so that the
    // comparison measures the core's error, not clarabel's
    let reference = solve_reference(&dims, &qp, 1e-12).unwrap();
    let tag = format!("seed {seed} shape {shape:?} k {frames} coupled {coupled} prev {with_prev}");
    assert_eq!(info.status, SolveStatus::Solved, "{tag}: {info:?}");
    assert!(
        matches!(
            reference.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ),
        "{tag}: clarabel {:?}",
        reference.status
    );
    let rel = (info.objective - reference.objective).abs() / reference.objective.abs().max(1.0);
    assert!(
        rel <= 1e-7,
        "{tag}: objective {} vs clarabel {} (rel {rel:e})",
        info.objective,
        reference.objective
    );
    let kkt = kkt_of(&dims, &qp, &solver);
    assert!(kkt.primal <= 1e-8, "{tag}: primal KKT residual {kkt:?}");
    assert!(kkt.dual <= 1e-8, "{tag}: dual KKT residual {kkt:?}");
    assert!(
        kkt.complementarity <= 1e-8,
        "{tag}: complementarity {kkt:?}"
    );

    solver.set_settings(tight()).unwrap();
    let info = solver.solve(&qp).unwrap();
    assert_eq!(info.status, SolveStatus::Solved, "{tag} at 1e-11: {info:?}");
    let n = dims.n();
    let mut worst = 0.0f64;
    let mut active = 0usize;
    for t in 0..frames {
        for (j, v) in solver.x(t).iter().enumerate() {
            let r = reference.x[t * n + j];
            worst = worst.max((v - r).abs() / (1.0 + r.abs()));
        }
        let multipliers = solver
            .z_lower(t)
            .iter()
            .chain(solver.z_upper(t))
            .chain(solver.z_coupling(t));
        active += multipliers.filter(|z| **z > 1e-6).count();
    }
    // 1e-6, or what the two solves pin down: with the Hessian's smallest
    // entry h_min = 0.5 (generator) and a feasible x, |x − x*|² <= 2 (f(x) − f*)/h_min
    // and f(x) − f* <= the gap sᵀz, for the core (its own gap) and for
    // clarabel (its 1e-12 relative tolerance). At |f| ~ 500 (k = 10 at paper
    // size) this can reach ~1e-4; for most windows it stays at 1e-6.
    let bound = |gap: f64| (2.0 * gap / 0.5).sqrt();
    let resolvable = bound(info.gap) + bound(1e-12 * reference.objective.abs().max(1.0));
    let x_tol = 1e-6f64.max(resolvable);
    assert!(
        worst <= x_tol,
        "{tag}: x differs from clarabel by {worst:e}·(1+|x|) > {x_tol:e}"
    );
    // the generated problems are meant to have many active bounds or rate rows
    assert!(
        active * 5 >= frames * shape.nc,
        "{tag}: only {active} active bounds"
    );
}

const MID: Shape = Shape {
    nu: 10,
    nc: 40,
    m: 16,
    p: 4,
    reaction_cost: false,
};

#[test]
fn small_windows_match_clarabel() {
    for k in [1, 2, 5, 10, 20] {
        for coupled in [false, true] {
            for seed in 0..4 {
                check(seed, SMALL, k, coupled, seed % 2 == 0);
            }
        }
    }
}

#[test]
fn mid_windows_match_clarabel() {
    for k in [1, 2, 5, 10] {
        for coupled in [false, true] {
            check(100 + k as u64, MID, k, coupled, true);
        }
    }
}

#[test]
fn paper_size_windows_match_clarabel() {
    for (k, coupled) in [
        (1, false),
        (2, true),
        (5, false),
        (5, true),
        (10, true),
        (20, false),
    ] {
        // without reaction costs (the muscle problem; short windows take the
        // Schur path) and with them (always the Riccati path)
        check(1000 + k as u64, Shape::PAPER, k, coupled, true);
        let costly = Shape {
            reaction_cost: true,
            ..Shape::PAPER
        };
        check(2000 + k as u64, costly, k, coupled, true);
    }
}

/// The two factorizations solve the same problem: on windows where both
/// apply they agree with each other (and so with clarabel, checked above).
#[test]
fn riccati_and_schur_agree() {
    use wmido_core::{Factorization, KktBackend};
    for (seed, k, coupled) in [(1, 1, false), (2, 4, true), (3, 10, true), (4, 6, false)] {
        let shape = Shape::PAPER;
        let dims = shape.dims(k);
        let w = random_window(seed, shape, k, coupled, true);
        let mut sols = Vec::new();
        for f in [Factorization::Riccati, Factorization::Schur] {
            let mut ws = vec![0.0; dims.workspace_len()];
            let mut ws_idx = vec![0; dims.index_len()];
            let st = Settings {
                factorization: f,
                ..tight()
            };
            let mut s = Solver::new(dims, st, &mut ws, &mut ws_idx).unwrap();
            let info = s.solve(&w.qp()).unwrap();
            assert_eq!(info.status, SolveStatus::Solved, "{f:?} k {k}");
            let want = if f == Factorization::Schur {
                KktBackend::Schur
            } else {
                KktBackend::Riccati
            };
            assert_eq!(info.backend, want);
            let x: Vec<f64> = (0..k).flat_map(|t| s.x(t).to_vec()).collect();
            sols.push((info.objective, x));
        }
        let (f0, x0) = &sols[0];
        let (f1, x1) = &sols[1];
        assert!(
            (f0 - f1).abs() <= 1e-10 * f0.abs().max(1.0),
            "k {k}: {f0} vs {f1}"
        );
        let worst = x0
            .iter()
            .zip(x1)
            .map(|(a, b)| (a - b).abs() / (1.0 + b.abs()))
            .fold(0.0, f64::max);
        assert!(worst <= 1e-6, "k {k}: x differs by {worst:e}");
    }
}

/// Random shapes drawn from a seeded generator, `cases` windows: the core
/// must meet its KKT conditions on every one, and match clarabel's
/// objective to 1e-7 wherever clarabel (at 1e-10) reports `Solved` (on
/// the larger coupled windows clarabel often ends `NumericalError` there).
///
/// `warm`: the solver has `warm_start` on and first solves another window
/// of the same shape (the next seed), so the checked window starts from
/// that window's solution: a far harder warm start than a march's
/// neighbouring frames.
fn stress(seed: u64, cases: usize, max: Shape, max_frames: usize, warm: bool) {
    let mut rng = wmido_tests::Rng::new(seed);
    let mut draw = |hi: usize| (rng.uniform() * hi as f64) as usize;
    let mut failures = Vec::new();
    for case in 0..cases {
        let window_seed = draw(1_000_000) as u64;
        let nu = draw(max.nu + 1);
        let nc = 2 + draw(max.nc - 1);
        let extra = (1 + draw(max.m - max.nu)).min(nc - 1);
        let p = draw(max.p + 1);
        let k = 1 + draw(max_frames);
        let (coupled, prev, cost) = (draw(10) < 6, draw(2) == 1, draw(2) == 1);
        let shape = Shape {
            nu,
            nc,
            m: nu + extra,
            p,
            reaction_cost: cost,
        };
        let w = random_window(window_seed, shape, k, coupled, prev);
        let (dims, qp) = (shape.dims(k), w.qp());
        let mut ws = vec![0.0; dims.workspace_len()];
        let mut ws_idx = vec![0; dims.index_len()];
        let settings = Settings {
            warm_start: warm,
            ..Settings::default()
        };
        let mut solver = Solver::new(dims, settings, &mut ws, &mut ws_idx).unwrap();
        if warm {
            let before = random_window(window_seed + 1, shape, k, coupled, prev);
            solver.solve(&before.qp()).unwrap();
        }
        let info = solver.solve(&qp).unwrap();
        let kkt = kkt_of(&dims, &qp, &solver);
        let r = solve_reference(&dims, &qp, 1e-10).unwrap();
        let rel = (info.objective - r.objective).abs() / r.objective.abs().max(1.0);
        let agrees = r.status != SolverStatus::Solved || rel <= 1e-7;
        if info.status != SolveStatus::Solved
            || kkt.primal > 1e-8
            || kkt.dual > 1e-8
            || kkt.complementarity > 1e-8
            || !agrees
        {
            failures.push(format!(
                "case {case}: seed {window_seed} {shape:?} k {k} coupled {coupled} prev {prev}: \
                 {:?} {kkt:?}, objective rel {rel:e}, clarabel {:?}",
                info.status, r.status
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The largest shape of the small stress windows.
const STRESS_SMALL: Shape = Shape {
    nu: 5,
    nc: 13,
    m: 8,
    p: 3,
    reaction_cost: true,
};

/// The largest shape of the large stress windows (110 variables, 40
/// equations).
const STRESS_LARGE: Shape = Shape {
    nu: 29,
    nc: 81,
    m: 39,
    p: 6,
    reaction_cost: true,
};

/// 3,000 small random windows. On demand (`cargo test --release -p
/// wmido-tests --test core_vs_clarabel -- --ignored`, about 4 s).
#[test]
#[ignore = "stress run, on demand"]
fn stress_small_random_windows() {
    let max = STRESS_SMALL;
    stress(20_261_213, 3000, max, 8, false);
}

/// 1,200 random windows up to 110 variables, 40 equations and 20 frames.
/// On demand (about 50 s in release).
#[test]
#[ignore = "stress run, on demand"]
fn stress_large_random_windows() {
    let max = STRESS_LARGE;
    stress(20_261_214, 1200, max, 20, false);
}

/// The 3,000 small windows of [`stress_small_random_windows`], each solved
/// with `warm_start` on, starting from the solution of another window of
/// its shape. On demand (about 6 s in release).
#[test]
#[ignore = "stress run, on demand"]
fn stress_small_random_windows_warm() {
    let max = STRESS_SMALL;
    stress(20_261_213, 3000, max, 8, true);
}

/// The 1,200 windows of [`stress_large_random_windows`] with `warm_start`
/// on, as [`stress_small_random_windows_warm`]. On demand.
#[test]
#[ignore = "stress run, on demand"]
fn stress_large_random_windows_warm() {
    let max = STRESS_LARGE;
    stress(20_261_214, 1200, max, 20, true);
}

/// 300 small windows warm (always run): as
/// [`stress_small_random_windows_warm`], on a seed of their own.
#[test]
fn random_windows_warm() {
    let max = STRESS_SMALL;
    stress(20_261_215, 300, max, 8, true);
}
