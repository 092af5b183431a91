//! Property tests of the core (issue #10, part): random feasible windows
//! have small KKT residuals; scaling the objective leaves `x` unchanged;
//! permuting the frames of a separable window permutes the solution.

use proptest::prelude::*;
use wmido_core::{Settings, SolveStatus, Solver};
use wmido_tests::{kkt_of, random_window, tight, OwnedWindow, Shape};

fn shape(nu: usize, nc: usize, extra_m: usize, p: usize, cost: bool) -> Shape {
    Shape {
        nu,
        nc,
        m: nu + extra_m,
        p,
        reaction_cost: cost,
    }
}

fn solve(s: Shape, w: &OwnedWindow, settings: Settings) -> (SolveStatus, Vec<Vec<f64>>, f64) {
    let dims = s.dims(w.frames);
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut solver = Solver::new(dims, settings, &mut ws, &mut ws_idx).unwrap();
    let info = solver.solve(&w.qp()).unwrap();
    let x = (0..w.frames).map(|t| solver.x(t).to_vec()).collect();
    (info.status, x, info.objective)
}

proptest! {
    // A fixed RNG seed: the same commit always tests the same cases (a
    // random seed found the window of `degenerate_coupled_window_386089`
    // in one CI run and passed in the others).
    #![proptest_config(ProptestConfig {
        cases: 32,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_2026),
        .. ProptestConfig::default()
    })]

    #[test]
    fn random_feasible_windows_meet_the_kkt_conditions(
        seed in 0u64..1_000_000, nu in 0usize..6, nc in 2usize..14, extra in 1usize..4,
        p in 0usize..4, k in 1usize..7, coupled: bool, prev: bool, cost: bool,
    ) {
        let s = shape(nu, nc, extra.min(nc - 1), p, cost);
        let w = random_window(seed, s, k, coupled, prev);
        let dims = s.dims(k);
        let mut ws = vec![0.0; dims.workspace_len()];
        let mut ws_idx = vec![0; dims.index_len()];
        let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
        let info = solver.solve(&w.qp()).unwrap();
        prop_assert_eq!(info.status, SolveStatus::Solved);
        let kkt = kkt_of(&dims, &w.qp(), &solver);
        prop_assert!(kkt.primal <= 1e-8 && kkt.dual <= 1e-8 && kkt.complementarity <= 1e-8, "{:?}", kkt);
    }

    #[test]
    fn scaling_the_objective_leaves_x_unchanged(
        seed in 0u64..1_000_000, k in 1usize..5, coupled: bool, exp in -3i32..4,
    ) {
        let s = shape(3, 8, 2, 2, false);
        let w = random_window(seed, s, k, coupled, true);
        let mut scaled = w.clone();
        let c = 10f64.powi(exp);
        for v in scaled.hess.iter_mut().chain(scaled.lin.iter_mut()) {
            *v *= c;
        }
        let (s0, x0, f0) = solve(s, &w, tight());
        let (s1, x1, f1) = solve(s, &scaled, tight());
        prop_assert_eq!(s0, SolveStatus::Solved);
        prop_assert_eq!(s1, SolveStatus::Solved);
        prop_assert!((f1 - c * f0).abs() <= 1e-8 * (c * f0).abs().max(c));
        for (a, b) in x0.iter().flatten().zip(x1.iter().flatten()) {
            prop_assert!((a - b).abs() <= 1e-5 * (1.0 + a.abs()), "{} vs {}", a, b);
        }
    }

    #[test]
    fn permuting_a_separable_window_permutes_the_solution(
        seed in 0u64..1_000_000, k in 2usize..7, rot in 1usize..6,
    ) {
        let s = shape(3, 8, 2, 2, true);
        let w = random_window(seed, s, k, false, false);
        // rotate the frames by `rot`
        let r = rot % k;
        let n = s.nu + s.nc;
        let per = |v: &Vec<f64>, len: usize| -> Vec<f64> {
            (0..k).flat_map(|t| v[((t + r) % k) * len..((t + r) % k + 1) * len].to_vec()).collect()
        };
        let q = 2 * s.nc;
        let permuted = OwnedWindow {
            frames: k,
            hess: per(&w.hess, n),
            lin: per(&w.lin, n),
            eq_mat: per(&w.eq_mat, s.m * n),
            eq_rhs: per(&w.eq_rhs, s.m),
            ineq_mat: per(&w.ineq_mat, s.p * n),
            ineq_rhs: per(&w.ineq_rhs, s.p),
            lower: per(&w.lower, n),
            upper: per(&w.upper, n),
            cpl_prev: per(&w.cpl_prev, q),
            cpl_cur: per(&w.cpl_cur, q),
            cpl_rhs: per(&w.cpl_rhs, q),
            x_prev: None,
        };
        let (s0, x0, f0) = solve(s, &w, tight());
        let (s1, x1, f1) = solve(s, &permuted, tight());
        prop_assert_eq!(s0, SolveStatus::Solved);
        prop_assert_eq!(s1, SolveStatus::Solved);
        prop_assert!((f0 - f1).abs() <= 1e-9 * f0.abs().max(1.0));
        for t in 0..k {
            for (a, b) in x1[t].iter().zip(&x0[(t + r) % k]) {
                prop_assert!((a - b).abs() <= 1e-6 * (1.0 + b.abs()), "frame {}: {} vs {}", t, a, b);
            }
        }
    }
}

/// Found by `random_feasible_windows_meet_the_kkt_conditions` (seed 386089,
/// nu = 2, nc = 3, m = 4, p = 1, k = 6, coupled, no previous frame; Riccati
/// path). The last frame ends at a degenerate vertex: two rate rows and two
/// reduced equalities on three coupled variables. With the former fixed two
/// refinement steps per KKT solve the equality rows drifted to 2.4e-7 of
/// max |b| = 1115 while the core reported `Solved` (objective −2.264 against
/// clarabel's −2.082); refinement now continues while it helps.
#[test]
fn degenerate_coupled_window_386089() {
    let s = shape(2, 3, 2, 1, false);
    let w = random_window(386_089, s, 6, true, false);
    let dims = s.dims(6);
    let (status, _, f) = solve(s, &w, Settings::default());
    assert_eq!(status, SolveStatus::Solved);
    let r = wmido::reference::clarabel::solve_reference(&dims, &w.qp(), 1e-10).unwrap();
    assert!(
        (f - r.objective).abs() <= 1e-7 * r.objective.abs().max(1.0),
        "core {f}, clarabel {}",
        r.objective
    );
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut solver = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
    solver.solve(&w.qp()).unwrap();
    let kkt = kkt_of(&dims, &w.qp(), &solver);
    assert!(kkt.primal <= 1e-8, "{kkt:?}");
}
