//! Issue #8 on the default model and its 701-frame abduction.
//!
//! `recording_window`: the window QPs the marcher builds from the default
//! recording (the first window starting at or after frame 190, the arm near
//! 90° of elevation, GH stability active), `k` = 4, 10, 20, with the rate
//! rows of activation dynamics and without them, solved by the core, by
//! clarabel built fresh and by clarabel reused through its data-update
//! calls (presolve off), all at tolerance 1e-8 (clarabel with the static
//! regularization `model_run_settings` uses on real windows), results
//! checked equal before timing.
//!
//! `recording`: whole-recording runs (preprocessing excluded) of SO, EID_c,
//! EID_ac, WMIDO_c and WMIDO_ac (k = 10, l = 5) for J1 and J2 (the paper's
//! Fig. 4), EID_ac with its window store in a temporary file (J1, as
//! `wmido solve --method eid` runs it) and the Fig. 7 sweeps of WMIDO_ac.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::Duration;
use wmido::reference::clarabel::{model_run_settings, ReferenceSolver};
use wmido_benches::{bench_solvers, default_recording, recording_window};
use wmido_core::{ActivationDynamics, Criterion as Crit, Method, Settings, SolveStatus, Solver};

fn windows(c: &mut Criterion) {
    let p = default_recording();
    let mut group = c.benchmark_group("recording_window");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for k in [4usize, 10, 20] {
        let (dims, coupled) = recording_window(&p, k, 190);
        // the window the marcher solved before this one (l = k / 2 earlier)
        let (_, before) = recording_window(&p, k, 190 - (k / 2).max(1));
        for (tag, w, prev) in [
            ("coupled", coupled.clone(), before.clone()),
            (
                "uncoupled",
                coupled.without_coupling(),
                before.without_coupling(),
            ),
        ] {
            let label = format!("k{k}_{tag}");
            let qp = w.qp();
            let mut ws = vec![0.0; dims.workspace_len()];
            let mut ws_idx = vec![0; dims.index_len()];
            let mut core = Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).unwrap();
            let info = core.solve(&qp).unwrap();
            assert_eq!(info.status, SolveStatus::Solved, "{label}");
            let mut nopre = model_run_settings(1e-8);
            nopre.presolve_enable = false;
            let mut reused = ReferenceSolver::new(&dims, &qp, nopre).unwrap();
            let r = reused.solve(&dims, k);
            assert!(
                matches!(r.status, clarabel::solver::SolverStatus::Solved),
                "{label}: clarabel {:?}",
                r.status
            );
            let rel = (info.objective - r.objective).abs() / r.objective.abs().max(1e-12);
            assert!(
                rel <= 1e-6,
                "{label}: core {} vs clarabel {}",
                info.objective,
                r.objective
            );
            bench_solvers(
                &mut group,
                &label,
                &dims,
                &qp,
                &mut core,
                || model_run_settings(1e-8),
                &mut reused,
            );
            // as in a march: each solve after a cold solve of the window
            // before it (not timed), whose working sets it starts from,
            // moved by the slide of l = k / 2 frames
            let prev_qp = prev.qp();
            let slide = (k / 2).max(1);
            let core = std::cell::RefCell::new(core);
            group.bench_function(BenchmarkId::new("core_after_previous", &label), |b| {
                b.iter_batched(
                    || {
                        let mut c = core.borrow_mut();
                        c.forget();
                        c.solve(&prev_qp).unwrap();
                        c.slide(slide);
                    },
                    |_| black_box(core.borrow_mut().solve(black_box(&qp)).unwrap()),
                    criterion::BatchSize::PerIteration,
                )
            });
        }
    }
    group.finish();
}

/// The whole recording through `m`; the total cost.
fn drive(p: &wmido::pipeline::prepare::Prepared, m: &mut wmido_core::Marcher<'_, '_>) -> f64 {
    let mut sink = |r: &wmido_core::FrameResult<'_>| {
        debug_assert_eq!(r.status, SolveStatus::Solved);
    };
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).unwrap();
    }
    m.finish(&mut sink);
    assert_eq!(m.stats().failed_frames, 0);
    m.stats().cost
}

/// One run of `method` over the recording, in `ws`.
fn march(
    p: &wmido::pipeline::prepare::Prepared,
    criterion: Crit,
    method: Method,
    ws: &mut wmido::pipeline::prepare::Workspace,
) -> f64 {
    drive(p, &mut p.marcher(criterion, method, ws).unwrap())
}

/// [`march`] with EID's factors and window data in a temporary file
/// (`wmido solve --method eid`, `--store disk`), in `st`.
fn march_stored(
    p: &wmido::pipeline::prepare::Prepared,
    criterion: Crit,
    method: Method,
    st: &mut wmido::pipeline::prepare::MarchStorage,
) -> f64 {
    let cost = drive(p, &mut p.storage_marcher(criterion, method, st).unwrap());
    st.check().unwrap();
    cost
}

fn recordings(c: &mut Criterion) {
    let p = default_recording();
    let n = p.frames.len();
    let ad = Some(ActivationDynamics::default());
    let mut group = c.benchmark_group("recording");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(5));
    let fig4 = [
        ("SO", Method::so()),
        ("EID_c", Method::eid(n, None)),
        ("WMIDO_c", Method::wmido(10, 5, None)),
        ("WMIDO_ac", Method::wmido(10, 5, ad)),
        ("EID_ac", Method::eid(n, ad)),
    ];
    for (crit_name, criterion) in [("J1", p.criterion), ("J2", Crit::J2)] {
        for (name, method) in fig4 {
            let mut ws = p.workspace(&method);
            group.bench_function(BenchmarkId::new(name, crit_name), |b| {
                b.iter(|| black_box(march(&p, criterion, method, &mut ws)))
            });
        }
    }
    // EID_ac as `wmido solve` runs it: its store in a temporary file
    let eid = Method::eid(n, ad);
    let mut st = p.march_storage(&eid, true).unwrap();
    group.bench_function(BenchmarkId::new("EID_ac_store", "J1"), |b| {
        b.iter(|| black_box(march_stored(&p, p.criterion, eid, &mut st)))
    });
    for (k, l) in [(4, 2), (20, 10), (10, 1), (10, 10)] {
        let method = Method::wmido(k, l, ad);
        let mut ws = p.workspace(&method);
        group.bench_function(BenchmarkId::new("WMIDO_ac", format!("J1_k{k}_l{l}")), |b| {
            b.iter(|| black_box(march(&p, p.criterion, method, &mut ws)))
        });
    }
    group.finish();
}

// criterion's HTML plots off: the host enables plotters' ab_glyph text,
// which needs a registered font that criterion's plot code does not register
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = windows, recordings
}
criterion_main!(benches);
