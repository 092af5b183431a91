//! Honest failure: infeasible and unbounded windows, bad numbers, capacity
//! and length errors, settings validation (issue #2).

use wmido_core::{Dims, Error, Settings, SolveStatus, Solver, WindowQp};
use wmido_tests::{random_window, OwnedWindow, Shape, SMALL};

fn solve(dims: Dims, w: &OwnedWindow) -> (SolveStatus, usize) {
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut s = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
    let info = s.solve(&w.qp()).unwrap();
    (info.status, info.iterations)
}

#[test]
fn primal_infeasible_window_is_reported() {
    for (k, coupled) in [(1, false), (4, false), (4, true), (10, true)] {
        for seed in 0..3 {
            let mut w = random_window(seed, SMALL, k, coupled, true);
            // an equation of motion no activations in [0, 1] can meet
            let frame = k / 2;
            w.eq_rhs[frame * SMALL.m + SMALL.m - 1] += 1e6;
            let (status, it) = solve(SMALL.dims(k), &w);
            assert_eq!(
                status,
                SolveStatus::PrimalInfeasible,
                "k {k} coupled {coupled} seed {seed} after {it}"
            );
        }
    }
}

#[test]
fn infeasible_rate_rows_are_reported() {
    // activations must jump from 0 to 1 in one frame, faster than τ_act allows
    let mut w = random_window(7, SMALL, 3, true, true);
    w.x_prev = Some(vec![0.0; SMALL.nc]);
    let n = SMALL.nu + SMALL.nc;
    for j in SMALL.nu..n {
        w.lower[j] = 0.99;
    }
    let (status, _) = solve(SMALL.dims(3), &w);
    assert_eq!(status, SolveStatus::PrimalInfeasible);
}

/// `min −x0` with `x0` free, `0 <= x1 <= 1`, one frame or several.
fn unbounded(frames: usize) -> (Dims, OwnedWindow) {
    let dims = Dims::new(2, 0, 0, 0, 0, 2, frames).unwrap();
    let mut w = OwnedWindow {
        frames,
        ..Default::default()
    };
    for _ in 0..frames {
        w.hess.extend([0.0, 1.0]);
        w.lin.extend([-1.0, 0.5]);
        w.lower.extend([f64::NEG_INFINITY, 0.0]);
        w.upper.extend([f64::INFINITY, 1.0]);
    }
    (dims, w)
}

#[test]
fn unbounded_window_is_dual_infeasible() {
    for frames in [1, 3] {
        let (dims, w) = unbounded(frames);
        let (status, it) = solve(dims, &w);
        assert_eq!(
            status,
            SolveStatus::DualInfeasible,
            "frames {frames} after {it}"
        );
    }
}

#[test]
fn bounded_twin_of_the_unbounded_window_solves() {
    // the same problem with an upper bound on x0 is fine: x0 = 5
    let (dims, mut w) = unbounded(2);
    w.upper[0] = 5.0;
    w.upper[2] = 5.0;
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut s = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
    let info = s.solve(&w.qp()).unwrap();
    assert_eq!(info.status, SolveStatus::Solved);
    assert!((s.x(1)[0] - 5.0).abs() < 1e-7, "{:?}", s.x(1));
    assert!(s.x(1)[1].abs() < 1e-7);
    assert!((info.objective + 10.0).abs() < 1e-7);
}

#[test]
fn nan_and_infinity_are_invalid_input() {
    let base = random_window(3, SMALL, 2, true, true);
    type Corruption = Box<dyn Fn(&mut OwnedWindow)>;
    let cases: Vec<(&str, Corruption)> = vec![
        ("NaN in A", Box::new(|w| w.eq_mat[4] = f64::NAN)),
        ("inf in b", Box::new(|w| w.eq_rhs[0] = f64::INFINITY)),
        ("NaN in cost", Box::new(|w| w.lin[5] = f64::NAN)),
        ("negative Hessian", Box::new(|w| w.hess[5] = -1.0)),
        ("lower > upper", Box::new(|w| w.lower[5] = 2.0)),
        ("lower = +inf", Box::new(|w| w.lower[5] = f64::INFINITY)),
        ("NaN bound", Box::new(|w| w.upper[5] = f64::NAN)),
        ("-inf rhs", Box::new(|w| w.ineq_rhs[0] = f64::NEG_INFINITY)),
        ("NaN coupling", Box::new(|w| w.cpl_cur[3] = f64::NAN)),
        (
            "NaN x_prev",
            Box::new(|w| w.x_prev.as_mut().unwrap()[0] = f64::NAN),
        ),
        (
            "rank-deficient reactions",
            Box::new(|w| {
                let n = SMALL.nu + SMALL.nc;
                for r in 0..SMALL.m {
                    w.eq_mat[r * n + 1] = w.eq_mat[r * n];
                }
            }),
        ),
    ];
    let dims = SMALL.dims(2);
    for (name, corrupt) in cases {
        let mut w = base.clone();
        corrupt(&mut w);
        let mut ws = vec![0.0; dims.workspace_len()];
        let mut ws_idx = vec![0; dims.index_len()];
        let mut s = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
        let info = s.solve(&w.qp()).unwrap();
        assert_eq!(info.status, SolveStatus::InvalidInput, "{name}");
        assert!(
            s.x(0).iter().all(|v| v.is_nan()),
            "{name}: no silent numbers"
        );
    }
}

#[test]
fn structural_errors_are_errors() {
    let dims = SMALL.dims(4);
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let mut s = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
    let big = random_window(1, SMALL, 5, false, false);
    assert_eq!(
        s.solve(&big.qp()).unwrap_err(),
        Error::WindowTooLarge {
            frames: 5,
            capacity: 4
        }
    );
    let ok = random_window(1, SMALL, 3, false, false);
    let mut qp: WindowQp<'_> = ok.qp();
    qp.lin = &ok.lin[1..];
    assert_eq!(
        s.solve(&qp).unwrap_err(),
        Error::DataLength { field: "lin" }
    );
    let mut qp = ok.qp();
    qp.frames = 0;
    assert!(matches!(
        s.solve(&qp),
        Err(Error::WindowTooLarge { frames: 0, .. })
    ));
    // the solver still works after rejected input
    assert_eq!(s.solve(&ok.qp()).unwrap().status, SolveStatus::Solved);

    let mut small = vec![0.0; dims.workspace_len() - 1];
    let mut small_idx = vec![0; dims.index_len()];
    assert!(matches!(
        Solver::new(dims, Settings::default(), &mut small, &mut small_idx),
        Err(Error::WorkspaceTooSmall { .. })
    ));
    assert_eq!(
        Dims::new(4, 1, 0, 0, 2, 2, 1).unwrap_err(),
        Error::InvalidDims,
        "2 reactions, 1 equation"
    );
    assert_eq!(
        Dims::new(4, 3, 0, 2, 0, 0, 1).unwrap_err(),
        Error::InvalidDims,
        "coupling without coupled vars"
    );
    assert_eq!(
        Dims::new(4, 3, 0, 0, 3, 2, 1).unwrap_err(),
        Error::InvalidDims,
        "range outside n"
    );
    assert_eq!(
        Dims::new(4, 3, 0, 0, 2, 2, 0).unwrap_err(),
        Error::InvalidDims,
        "zero capacity"
    );
}

#[test]
fn settings_are_validated() {
    let bad = [
        Settings {
            max_iter: 0,
            ..Settings::default()
        },
        Settings {
            tol_feas: 0.0,
            ..Settings::default()
        },
        Settings {
            tol_gap_rel: f64::NAN,
            ..Settings::default()
        },
        Settings {
            max_step_fraction: 1.0,
            ..Settings::default()
        },
        Settings {
            static_reg: -1.0,
            ..Settings::default()
        },
        Settings {
            refine_steps: 51,
            ..Settings::default()
        },
        Settings {
            warm_floor: 0.0,
            ..Settings::default()
        },
        Settings {
            warm_radius: f64::INFINITY,
            ..Settings::default()
        },
    ];
    let dims = SMALL.dims(1);
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    for s in bad {
        assert!(
            matches!(s.validate(), Err(Error::InvalidSettings { .. })),
            "{s:?}"
        );
        assert!(matches!(
            Solver::new(dims, s, &mut ws, &mut ws_idx),
            Err(Error::InvalidSettings { .. })
        ));
    }
    assert!(Settings::default().validate().is_ok());
}

#[test]
fn iteration_limit_is_reported() {
    let w = random_window(2, Shape::PAPER, 3, true, true);
    let dims = Shape::PAPER.dims(3);
    let mut ws = vec![0.0; dims.workspace_len()];
    let mut ws_idx = vec![0; dims.index_len()];
    let st = Settings {
        max_iter: 3,
        ..Settings::default()
    };
    let mut s = Solver::new(dims, st, &mut ws, &mut ws_idx).unwrap();
    let info = s.solve(&w.qp()).unwrap();
    assert_eq!(info.status, SolveStatus::MaxIterations);
    assert_eq!(info.iterations, 3);
}

#[test]
fn an_equation_without_coefficients() {
    // found by the property tests: 0·x = 0 is harmless, 0·x = 1 infeasible
    let s = Shape {
        nu: 0,
        nc: 3,
        m: 1,
        p: 0,
        reaction_cost: false,
    };
    let mut w = random_window(711_966, s, 1, false, false);
    w.eq_mat.fill(0.0);
    w.eq_rhs[0] = 0.0;
    assert_eq!(solve(s.dims(1), &w).0, SolveStatus::Solved);
    w.eq_rhs[0] = 1.0;
    assert_eq!(solve(s.dims(1), &w).0, SolveStatus::PrimalInfeasible);
}

#[test]
fn declared_uncoupled_bounds_size_the_workspace_and_are_checked() {
    // the random windows bound one uncoupled variable (x0 <= 2000) a frame
    for (k, coupled) in [(1, false), (4, true)] {
        let w = random_window(5, SMALL, k, coupled, true);
        let all = SMALL.dims(k);
        let one = all.with_uncoupled_bounds(1).unwrap();
        assert_eq!(all.uncoupled_bounds(), 2 * SMALL.nu);
        assert_eq!(
            all.complicating_rows() - one.complicating_rows(),
            2 * SMALL.nu - 1
        );
        assert!(one.workspace_len() < all.workspace_len());
        let run = |dims: Dims| {
            let mut ws = vec![0.0; dims.workspace_len()];
            let mut ws_idx = vec![0; dims.index_len()];
            let mut s = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
            let info = s.solve(&w.qp()).unwrap();
            let x: Vec<u64> = (0..k)
                .flat_map(|t| s.x(t).to_vec())
                .map(f64::to_bits)
                .collect();
            (info.status, info.iterations, x)
        };
        let (status, iterations, x) = run(all);
        assert_eq!(status, SolveStatus::Solved, "k {k}");
        // the same arithmetic in less storage: the same bits
        assert_eq!(run(one), (status, iterations, x), "k {k}");
        // a frame with more finite bounds than declared is refused
        let (status, iterations, x) = run(all.with_uncoupled_bounds(0).unwrap());
        assert_eq!(
            (status, iterations),
            (SolveStatus::InvalidInput, 0),
            "k {k}"
        );
        assert!(x.iter().all(|b| f64::from_bits(*b).is_nan()), "k {k}");
    }
    assert_eq!(
        SMALL.dims(1).with_uncoupled_bounds(2 * SMALL.nu + 1),
        Err(Error::InvalidDims)
    );
}
