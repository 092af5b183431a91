//! The muscle problem and window marching (issue #3), on the planar test
//! arm of `wmido_tests::arm` over a 3 s abduction at 100 Hz (301 frames).

use wmido::reference::clarabel::solve_reference;
use wmido_core::{
    ActivationDynamics, Criterion, Error, Marcher, Method, Model, Settings, SolveStatus,
};
use wmido_tests::arm::{recording, ArmFrame, ArmModel, DIMS, GH_THRESHOLD};
use wmido_tests::tight;

/// What a run gives back, per saved frame.
#[derive(Clone, Debug, Default)]
struct Run {
    index: Vec<usize>,
    window: Vec<usize>,
    status: Vec<SolveStatus>,
    a: Vec<Vec<f64>>,
    u: Vec<Vec<f64>>,
    gh_ratios: Vec<[f64; 4]>,
    gh_normal: Vec<f64>,
    cost: f64,
    windows: usize,
    active_set_windows: usize,
}

const J1: Criterion = Criterion::J1 {
    c1: 1e-3,
    c2: 100.0,
    c3: 1000.0,
};

fn run(model: Model<'_>, criterion: Criterion, method: Method, frames: &[ArmFrame]) -> Run {
    run_with(model, criterion, method, frames, Settings::default())
}

fn run_with(
    model: Model<'_>,
    criterion: Criterion,
    method: Method,
    frames: &[ArmFrame],
    settings: Settings,
) -> Run {
    let capacity = method.window;
    let gh = model.gh.is_some();
    let mut ws = vec![0.0; Marcher::workspace_len(&DIMS, gh, &method, capacity)];
    let mut ws_idx = vec![0; Marcher::index_len(&DIMS, gh, &method, capacity)];
    let mut m = Marcher::new(
        model,
        criterion,
        method,
        settings,
        capacity,
        &mut ws,
        &mut ws_idx,
    )
    .unwrap();
    let mut out = Run::default();
    let mut sink = |r: &wmido_core::FrameResult<'_>| {
        out.index.push(r.index);
        out.window.push(r.window);
        out.status.push(r.status);
        out.a.push(r.activations.to_vec());
        out.u.push(r.excitations.to_vec());
        if let Some(g) = r.gh {
            out.gh_ratios.push(g.ratios);
            out.gh_normal.push(g.normal);
        }
    };
    for f in frames {
        m.push(&f.frame(), &mut sink).unwrap();
    }
    m.finish(&mut sink);
    out.cost = m.stats().cost;
    out.windows = m.stats().windows;
    out.active_set_windows = m.stats().active_set_windows;
    assert_eq!(m.stats().failed_frames, 0, "{method:?}: failed frames");
    out
}

fn max_diff(a: &Run, b: &Run) -> f64 {
    a.a.iter()
        .zip(&b.a)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

fn ad() -> Option<ActivationDynamics> {
    Some(ActivationDynamics::default())
}

/// Without activation dynamics the frames separate: the marcher solves EID
/// and WMIDO windows frame by frame (and skips the frames a WMIDO window
/// would discard), so all three give SO's solves bit for bit.
#[test]
fn without_dynamics_so_eid_and_wmido_are_the_same_problem() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let frames = recording(301, 0.01, 0.0);
    for criterion in [J1, Criterion::J2] {
        let so = run(arm.model(), criterion, Method::so(), &frames);
        let eid = run(
            arm.model(),
            criterion,
            Method::eid(frames.len(), None),
            &frames,
        );
        let wm = run(arm.model(), criterion, Method::wmido(10, 5, None), &frames);
        assert!(so.status.iter().all(|s| *s == SolveStatus::Solved));
        for (name, other) in [("EID_c", &eid), ("WMIDO_c", &wm)] {
            assert_eq!(
                other.cost.to_bits(),
                so.cost.to_bits(),
                "{criterion:?} {name}"
            );
            assert_eq!(max_diff(&so, other), 0.0, "{criterion:?} {name}");
            assert_eq!(other.status, so.status);
        }
        assert!(so.cost > 0.0);
        assert_eq!(so.windows, 301);
        assert_eq!(eid.windows, 1);
        assert_eq!(wm.windows, 60, "windows of 5 frames, the last of 6");
    }
}

/// WMIDO_ac (10, 5) and MSO by the active-set method over windows with
/// rate rows (the default) against the interior-point method alone at
/// 1e-11, on the arm with GH stability rows: at least 90 % of the windows
/// by the active set, every frame Solved, the same activations to 1e-6 and
/// the same cost to 1e-9 relative.
#[test]
fn wmido_ac_by_the_active_set_is_wmido_ac_by_the_interior_point_method() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let frames = recording(301, 0.01, 0.0);
    let tc = ActivationDynamics::default();
    for method in [Method::wmido(10, 5, Some(tc)), Method::mso(tc)] {
        let fast = run(arm.model(), J1, method, &frames);
        let ipm = run_with(
            arm.model(),
            J1,
            method,
            &frames,
            Settings {
                active_set: false,
                ..tight()
            },
        );
        assert_eq!(ipm.active_set_windows, 0);
        let windows = fast.status.len().div_ceil(method.step);
        assert!(
            fast.active_set_windows * 10 >= windows * 9,
            "{method:?}: {} of {windows} windows by the active set",
            fast.active_set_windows
        );
        let diff = max_diff(&fast, &ipm);
        let rel = (fast.cost - ipm.cost).abs() / ipm.cost;
        eprintln!(
            "{method:?}: {} of {windows} windows by the active set, activations {diff:e}, cost {rel:e}",
            fast.active_set_windows
        );
        assert!(diff <= 1e-6, "{method:?}: activations differ by {diff:e}");
        assert!(rel <= 1e-9, "{method:?}: cost rel {rel:e}");
        assert!(fast.status.iter().all(|s| *s == SolveStatus::Solved));
    }
}

/// SO by the active-set method (the default: every frame after the first
/// starts from the working set of the frame before) against the
/// interior-point method alone at 1e-11: at least 98 % of the frames by the
/// active set (the first frame and one other here go to the interior-point
/// method), the same activations to 1e-7 and
/// the same cost to 1e-9 relative (the interior-point run stops at its
/// tolerance), on the arm with GH stability rows.
#[test]
fn so_by_the_active_set_is_so_by_the_interior_point_method() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let frames = recording(301, 0.01, 0.0);
    for criterion in [J1, Criterion::J2] {
        let fast = run(arm.model(), criterion, Method::so(), &frames);
        let ipm = run_with(
            arm.model(),
            criterion,
            Method::so(),
            &frames,
            Settings {
                active_set: false,
                ..tight()
            },
        );
        assert_eq!(ipm.active_set_windows, 0);
        assert!(
            fast.active_set_windows >= 295,
            "{criterion:?}: {} of 301 frames by the active set",
            fast.active_set_windows
        );
        let diff = max_diff(&fast, &ipm);
        assert!(
            diff <= 1e-7,
            "{criterion:?}: activations differ by {diff:e}"
        );
        let rel = (fast.cost - ipm.cost).abs() / ipm.cost;
        assert!(rel <= 1e-9, "{criterion:?}: cost rel {rel:e}");
        assert!(fast.status.iter().all(|s| *s == SolveStatus::Solved));
    }
}

/// EID with activation dynamics is one 301-frame window QP; clarabel solves
/// the same QP. (Without activation dynamics the window separates and the
/// marcher solves it frame by frame, as SO: `separable_window_is_so`.)
#[test]
fn eid_matches_clarabel_on_the_whole_recording() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let frames = recording(301, 0.01, 0.0);
    for method in [Method::eid(301, ad())] {
        let mut ws = vec![0.0; Marcher::workspace_len(&DIMS, true, &method, 301)];
        let mut ws_idx = vec![0; Marcher::index_len(&DIMS, true, &method, 301)];
        let mut m =
            Marcher::new(arm.model(), J1, method, tight(), 301, &mut ws, &mut ws_idx).unwrap();
        let mut objective_core = 0.0;
        let mut a_core = Vec::new();
        let mut sink = |r: &wmido_core::FrameResult<'_>| {
            objective_core += r.cost;
            a_core.extend_from_slice(r.activations);
        };
        for f in &frames {
            m.push(&f.frame(), &mut sink).unwrap();
        }
        m.finish(&mut sink);
        let (dims, qp) = m.last_window();
        let reference = solve_reference(&dims, &qp, 1e-12).unwrap();
        // the window QP carries the marcher's objective scale; compare the
        // criterion itself at clarabel's activations
        let mut objective_ref = 0.0;
        for (t, f) in frames.iter().enumerate() {
            let a = &reference.x[t * dims.n() + DIMS.reactions..(t + 1) * dims.n()];
            objective_ref += J1.frame_cost(&arm.model(), &f.active_force, 0.0, a);
        }
        let rel = (objective_core - objective_ref).abs() / objective_ref.abs();
        assert!(
            rel <= 1e-7,
            "{method:?}: objective {objective_core} vs clarabel {objective_ref}"
        );
        let n = dims.n();
        let mut worst = 0.0f64;
        for t in 0..301 {
            for b in 0..DIMS.bundles {
                worst = worst.max(
                    (a_core[t * DIMS.bundles + b] - reference.x[t * n + DIMS.reactions + b]).abs(),
                );
            }
        }
        assert!(
            worst <= 1e-6,
            "{method:?}: activations differ from clarabel by {worst:e}"
        );
    }
}

#[test]
fn activation_dynamics_keep_excitations_in_range_at_near_eid_cost() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let frames = recording(301, 0.01, 0.0);
    let eid = run(arm.model(), J1, Method::eid(301, ad()), &frames);
    let wm = run(arm.model(), J1, Method::wmido(10, 5, ad()), &frames);
    for r in [&eid, &wm] {
        for (t, u) in r.u.iter().enumerate() {
            for v in u {
                assert!(*v >= -1e-9 && *v <= 1.0 + 1e-9, "frame {t}: excitation {v}");
            }
        }
    }
    assert!(
        wm.cost >= eid.cost * (1.0 - 1e-8),
        "WMIDO {} below EID {}",
        wm.cost,
        eid.cost
    );
    assert!(
        wm.cost <= eid.cost * 1.01,
        "WMIDO {} more than 1 % above EID {}",
        wm.cost,
        eid.cost
    );
    // without the rate rows, SO violates 0 <= u <= 1 somewhere on this motion
    let so = run(arm.model(), J1, Method::so(), &frames);
    let worst =
        so.u.iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(-v).max(v - 1.0));
    assert!(
        worst > 1e-3,
        "SO excitations stay in range ({worst}): the test would not show anything"
    );
    // k = l = n is EID; k = l = 1 is MSO
    let whole = run(arm.model(), J1, Method::wmido(301, 301, ad()), &frames);
    assert_eq!(whole.a, eid.a);
    let one = run(arm.model(), J1, Method::wmido(1, 1, ad()), &frames);
    let mso = run(
        arm.model(),
        J1,
        Method::mso(ActivationDynamics::default()),
        &frames,
    );
    assert_eq!(one.a, mso.a);
    assert!(mso.cost >= eid.cost * (1.0 - 1e-8));
}

#[test]
fn the_papers_sweeps_run() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let frames = recording(301, 0.01, 0.0);
    let eid = run(arm.model(), J1, Method::eid(301, ad()), &frames);
    for (k, l) in [(4, 2), (10, 5), (20, 10), (10, 1), (10, 10)] {
        let r = run(arm.model(), J1, Method::wmido(k, l, ad()), &frames);
        assert_eq!(r.index, (0..301).collect::<Vec<_>>());
        let rel = (r.cost - eid.cost) / eid.cost;
        assert!(
            (-1e-8..=0.01).contains(&rel),
            "k {k} l {l}: cost {rel:e} relative to EID"
        );
    }
}

#[test]
fn bad_methods_are_rejected() {
    let arm = ArmModel::new(None);
    let mut ws = vec![0.0; Marcher::workspace_len(&DIMS, false, &Method::wmido(10, 5, ad()), 10)];
    let mut ws_idx = vec![0; Marcher::index_len(&DIMS, false, &Method::wmido(10, 5, ad()), 10)];
    for (method, what) in [
        (Method::wmido(5, 6, None), "step must not exceed the window"),
        (Method::wmido(5, 0, None), "step must be >= 1"),
        (Method::wmido(0, 0, None), "window must be >= 1"),
        (
            Method::wmido(11, 5, None),
            "window exceeds the marcher's capacity",
        ),
    ] {
        let err = Marcher::new(
            arm.model(),
            J1,
            method,
            Settings::default(),
            10,
            &mut ws,
            &mut ws_idx,
        )
        .err();
        assert_eq!(
            err,
            Some(Error::InvalidMethod { field: what }),
            "{method:?}"
        );
    }
    let bad_tau = ActivationDynamics {
        tau_act: 0.05,
        tau_deact: 0.01,
    };
    assert!(Marcher::new(
        arm.model(),
        J1,
        Method::mso(bad_tau),
        Settings::default(),
        10,
        &mut ws,
        &mut ws_idx
    )
    .is_err());
}

#[test]
fn every_frame_is_saved_once_and_in_order() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    for n in [1usize, 2, 7, 10, 11, 23, 24] {
        let frames = recording(n, 0.01, 0.5);
        for method in [
            Method::wmido(10, 5, ad()),
            Method::wmido(4, 3, None),
            Method::so(),
        ] {
            let r = run(arm.model(), J1, method, &frames);
            assert_eq!(r.index, (0..n).collect::<Vec<_>>(), "n {n} {method:?}");
            // windows are numbered in order, each saves contiguous frames
            assert!(r
                .window
                .windows(2)
                .all(|w| w[1] == w[0] || w[1] == w[0] + 1));
        }
    }
}

#[test]
fn time_must_increase() {
    let arm = ArmModel::new(None);
    let frames = recording(3, 0.01, 0.0);
    let mut ws = vec![0.0; Marcher::workspace_len(&DIMS, false, &Method::wmido(10, 5, ad()), 10)];
    let mut ws_idx = vec![0; Marcher::index_len(&DIMS, false, &Method::wmido(10, 5, ad()), 10)];
    let mut m = Marcher::new(
        arm.model(),
        J1,
        Method::wmido(10, 5, ad()),
        Settings::default(),
        10,
        &mut ws,
        &mut ws_idx,
    )
    .unwrap();
    let mut sink = |_: &wmido_core::FrameResult<'_>| {};
    m.push(&frames[1].frame(), &mut sink).unwrap();
    assert_eq!(
        m.push(&frames[0].frame(), &mut sink),
        Err(Error::TimeNotIncreasing { frame: 1 })
    );
    assert_eq!(
        m.push(&frames[1].frame(), &mut sink),
        Err(Error::TimeNotIncreasing { frame: 1 })
    );
    m.push(&frames[2].frame(), &mut sink).unwrap();
}

#[test]
fn gh_limits_hold_and_infinite_limits_change_nothing() {
    let frames = recording(301, 0.01, 0.0);
    let limited = ArmModel::new(Some(GH_THRESHOLD));
    let r = run(limited.model(), J1, Method::wmido(10, 5, ad()), &frames);
    for (t, (ratios, normal)) in r.gh_ratios.iter().zip(&r.gh_normal).enumerate() {
        assert!(*normal > 0.0, "frame {t}: no compression");
        for d in 0..4 {
            assert!(
                ratios[d] <= GH_THRESHOLD[d] + 1e-7,
                "frame {t} direction {d}: {}",
                ratios[d]
            );
        }
    }
    // the limits are active somewhere, or this test shows nothing
    let worst = r
        .gh_ratios
        .iter()
        .map(|x| x[3] / GH_THRESHOLD[3])
        .fold(0.0, f64::max);
    assert!(
        worst > 0.999,
        "inferior shear never reaches its limit ({worst})"
    );

    let free = ArmModel::new(None);
    let open = ArmModel::new(Some([f64::INFINITY; 4]));
    let a = run_with(
        free.model(),
        J1,
        Method::wmido(10, 5, ad()),
        &frames,
        tight(),
    );
    let b = run_with(
        open.model(),
        J1,
        Method::wmido(10, 5, ad()),
        &frames,
        tight(),
    );
    let d = max_diff(&a, &b);
    assert!(
        d <= 1e-6,
        "infinite thresholds differ from no GH rows by {d:e}"
    );
    assert!((a.cost - b.cost).abs() <= 1e-8 * a.cost);
    assert!(
        b.gh_normal.iter().all(|n| *n > 0.0),
        "compression holds by itself"
    );
}

#[test]
fn j2_follows_the_frames_own_time_stamps() {
    // the same motion sampled evenly at 100 Hz and unevenly (every other
    // frame dropped in the first half): the trapezoid integral agrees to the
    // rule's accuracy, while a per-frame sum would be off by ~25 %
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let even = recording(301, 0.01, 0.0);
    let uneven: Vec<ArmFrame> = even
        .iter()
        .enumerate()
        .filter(|(i, _)| *i >= 150 || i % 2 == 0)
        .map(|(_, f)| f.clone())
        .collect();
    assert_eq!(uneven.len(), 226);
    let a = run(arm.model(), Criterion::J2, Method::so(), &even);
    let b = run(arm.model(), Criterion::J2, Method::so(), &uneven);
    let rel = (a.cost - b.cost).abs() / a.cost;
    assert!(
        rel < 5e-3,
        "J2 even {} vs uneven {} (rel {rel:e})",
        a.cost,
        b.cost
    );
    // the sum of squares with unit weights is OpenSim's Σ a²
    let ones = run(arm.model(), Criterion::SumSquares, Method::so(), &even);
    let total: f64 = ones
        .a
        .iter()
        .map(|a| a.iter().map(|v| v * v).sum::<f64>())
        .sum();
    assert!(
        (ones.cost - total).abs() <= 1e-12 * total,
        "Σ a² with unit weights"
    );
}

#[test]
fn weights_scale_the_criterion_not_the_solution() {
    let frames = recording(60, 0.01, 0.0);
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let mut heavy = ArmModel::new(Some(GH_THRESHOLD));
    heavy.weight = vec![3.0; 8];
    let a = run_with(
        arm.model(),
        Criterion::SumSquares,
        Method::so(),
        &frames,
        tight(),
    );
    let b = run_with(
        heavy.model(),
        Criterion::SumSquares,
        Method::so(),
        &frames,
        tight(),
    );
    assert!(max_diff(&a, &b) <= 1e-7);
    assert!((b.cost - 3.0 * a.cost).abs() <= 1e-9 * b.cost);
    // unequal weights move the load
    let mut skewed = ArmModel::new(Some(GH_THRESHOLD));
    skewed.weight[4] = 10.0;
    let c = run_with(
        skewed.model(),
        Criterion::SumSquares,
        Method::so(),
        &frames,
        tight(),
    );
    let sum4 = |r: &Run| r.a.iter().map(|a| a[4]).sum::<f64>();
    assert!(
        sum4(&c) < 0.9 * sum4(&a),
        "a heavier weight lowers that bundle's activation"
    );
}

#[test]
fn an_infeasible_window_is_reported_and_does_not_spoil_later_ones() {
    // muscles 50 times too weak between 1.0 s and 1.2 s: those frames cannot
    // meet the equations of motion; the rest of the recording still solves
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let mut frames = recording(301, 0.01, 0.0);
    for f in frames.iter_mut().skip(100).take(21) {
        let n = DIMS.n();
        for r in 0..DIMS.equations {
            for b in 0..DIMS.bundles {
                f.eom_mat[r * n + DIMS.reactions + b] *= 0.02;
            }
        }
        for v in f.active_force.iter_mut() {
            *v *= 0.02;
        }
    }
    for method in [Method::so(), Method::wmido(10, 5, ad())] {
        let capacity = method.window;
        let mut ws = vec![0.0; Marcher::workspace_len(&DIMS, true, &method, capacity)];
        let mut ws_idx = vec![0; Marcher::index_len(&DIMS, true, &method, capacity)];
        let mut m = Marcher::new(
            arm.model(),
            J1,
            method,
            Settings::default(),
            capacity,
            &mut ws,
            &mut ws_idx,
        )
        .unwrap();
        let mut status = Vec::new();
        let mut sink = |r: &wmido_core::FrameResult<'_>| status.push(r.status);
        for f in &frames {
            m.push(&f.frame(), &mut sink).unwrap();
        }
        m.finish(&mut sink);
        assert_eq!(status.len(), 301);
        let bad: Vec<usize> = (0..301)
            .filter(|i| status[*i] != SolveStatus::Solved)
            .collect();
        assert!(!bad.is_empty(), "{method:?}: the weak frames must fail");
        assert!(
            bad.iter().all(|i| (90..=130).contains(i)),
            "{method:?}: failures outside the weak span: {bad:?}"
        );
        // a coupled window mixing weak and normal frames converges to its
        // certificate slowly; at the iteration limit a certificate good to
        // √tol_infeas still says infeasible
        let want: &[SolveStatus] = &[SolveStatus::PrimalInfeasible];
        assert!(
            bad.iter().all(|i| want.contains(&status[*i])),
            "{method:?}: {:?}",
            bad.iter().map(|i| status[*i]).collect::<Vec<_>>()
        );
        assert!(
            status[140..].iter().all(|s| *s == SolveStatus::Solved),
            "{method:?}: later windows spoiled"
        );
        assert_eq!(m.stats().failed_frames, bad.len());
    }
}

/// SO with `warm_start` (each frame from the previous frame's solution)
/// solves the same problems as cold SO: every frame `Solved`, the same cost
/// to 1e-9 and the same activations to 1e-6, both at tolerance 1e-11 (at
/// the default 1e-8 the activations are only fixed to ~1e-4 on this arm,
/// either way).
#[test]
fn so_warm_started_solves_the_same_frames() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let frames = recording(301, 0.01, 0.0);
    for criterion in [J1, Criterion::J2] {
        let cold = run_with(arm.model(), criterion, Method::so(), &frames, tight());
        let warm_settings = Settings {
            warm_start: true,
            ..tight()
        };
        let warm = run_with(arm.model(), criterion, Method::so(), &frames, warm_settings);
        assert!(warm.status.iter().all(|s| *s == SolveStatus::Solved));
        let rel = (warm.cost - cold.cost).abs() / cold.cost;
        assert!(rel <= 1e-9, "{criterion:?}: cost rel {rel:e}");
        let d = max_diff(&cold, &warm);
        assert!(d <= 1e-6, "{criterion:?}: activations differ by {d:e}");
    }
}
