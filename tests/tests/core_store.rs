//! The window store (issue #18: EID in bounded memory): a solver that keeps
//! its Riccati factors, and reads its window QP's data, from a
//! `WindowStore` gives the same bits as one that keeps everything in
//! memory (with the active-set method and the Schur backend off, which do
//! not run with a store); its workspace is smaller by what the store holds;
//! a failing store ends a solve with a status, never a panic.

use wmido_core::{
    ActivationDynamics, Criterion, Error, Factorization, FrameResult, Marcher, Method, Model,
    Settings, SliceStore, SolveStatus, Solver, StoreError, WindowQp, WindowStore,
};
use wmido_tests::arm::{recording, ArmFrame, ArmModel, DIMS, GH_THRESHOLD};
use wmido_tests::{random_window, Shape};

/// What a run without a store must use to give the same bits.
fn plain() -> Settings {
    Settings {
        active_set: false,
        factorization: Factorization::Riccati,
        ..Settings::default()
    }
}

/// Every output of the last solve, as bits.
fn outputs(s: &Solver<'_>, frames: usize) -> Vec<u64> {
    let mut v = Vec::new();
    for t in 0..frames {
        for part in [
            s.x(t),
            s.y(t),
            s.z_ineq(t),
            s.z_lower(t),
            s.z_upper(t),
            s.z_coupling(t),
        ] {
            v.extend(part.iter().map(|x| x.to_bits()));
        }
    }
    v
}

/// The same window without its slices: its records in the store.
fn stored_view(qp: WindowQp<'_>, at: usize) -> WindowQp<'_> {
    WindowQp::in_store(qp.frames, qp.x_prev, at)
}

/// Random windows of the paper's shape with rate rows (k = 3, 12, 40; with
/// and without reaction costs, with and without `x_prev`), each solved by
/// one solver in memory and by one with a store, the data in the slices
/// and in the store: the same status, iterations and bits.
#[test]
fn a_store_gives_the_same_bits() {
    let k_max = 40;
    for (seed, frames, costly, with_prev) in [
        (1, 3, false, true),
        (2, 12, false, false),
        (3, 12, true, true),
        (4, 40, false, true),
        (5, 40, true, false),
    ] {
        let shape = Shape {
            reaction_cost: costly,
            ..Shape::PAPER
        };
        let dims = shape.dims(k_max);
        let w = random_window(seed, shape, frames, true, with_prev);
        let mut ws = vec![0.0; dims.workspace_len()];
        let mut idx = vec![0; dims.index_len()];
        let mut mem = Solver::new(dims, plain(), &mut ws, &mut idx).unwrap();
        let want = mem.solve(&w.qp()).unwrap();
        assert_eq!(want.status, SolveStatus::Solved, "seed {seed}");
        let want_bits = outputs(&mem, frames);

        let sd = dims.with_window_store();
        let base = sd.factor_store_len();
        let mut backing = vec![0.0; base + k_max * sd.qp_record_len()];
        let mut store = SliceStore(&mut backing);
        w.qp().write_records(&sd, &mut store, base).unwrap();
        let mut ws2 = vec![0.0; sd.workspace_len()];
        let mut idx2 = vec![0; sd.index_len()];
        let mut stored =
            Solver::with_window_store(sd, Settings::default(), &mut ws2, &mut idx2, &mut store)
                .unwrap();
        for qp in [w.qp(), stored_view(w.qp(), base)] {
            let got = stored.solve(&qp).unwrap();
            assert_eq!(got.status, want.status, "seed {seed}");
            assert_eq!(got.iterations, want.iterations, "seed {seed}");
            assert_eq!(got.objective.to_bits(), want.objective.to_bits());
            assert_eq!(got.backend, want.backend);
            assert!(!got.active_set);
            assert!(outputs(&stored, frames) == want_bits, "seed {seed}");
        }
    }
}

/// The workspace with a store holds two frames of factors instead of
/// `k`, and none of the Schur backend's or the active-set method's blocks;
/// the store holds the factors of every frame. Nothing is kept twice.
#[test]
fn the_store_takes_the_factors_out_of_the_workspace() {
    for k in [3, 10, 701] {
        let dims = Shape::PAPER.dims(k);
        let sd = dims.with_window_store();
        let record = sd.factor_store_len() / k;
        assert!(record > 0);
        // out: the factors of all frames but two (and the Schur backend's
        // and the active set's blocks); in: a buffer for one frame's
        // window data
        let moved = dims.workspace_len() as i64 - sd.workspace_len() as i64;
        let buffer = sd.qp_record_len() as i64;
        assert!(moved + buffer >= ((k - 2) * record) as i64, "k = {k}");
        assert!(
            sd.workspace_len() + sd.factor_store_len()
                <= dims.workspace_len() + 2 * record + sd.qp_record_len(),
            "k = {k}: kept twice"
        );
        assert_eq!(dims.factor_store_len(), 0);
        assert!(sd.index_len() < dims.index_len());
    }
    // the default model's EID_ac: per frame in the store its factors (`L`
    // and `X`, packed 74 × 74, and `L_M` over 90 complicating rows: 9
    // reduced equalities, 5 GH rows, 2 contact-force bounds, 74 rate rows)
    // and, per queue slot (702), its window data (A and b of 30 equations
    // over 95 variables, 5 GH rows, 4 per-variable vectors, 3 of the 148
    // rate rows); and a workspace under 56 MiB
    let ad = Some(ActivationDynamics::default());
    let upper_limb = wmido_core::MuscleDims {
        reactions: 21,
        bundles: 74,
        equations: 30,
        nonnegative: 2,
    };
    let eid = Method::eid(701, ad);
    let sizes = Marcher::stored_sizes(&upper_limb, true, &eid, 701);
    let full = Marcher::workspace_len(&upper_limb, true, &eid, 701);
    let (nc, na, n, m, p, q) = (74, 9 + 5 + 2 + 74, 95, 30, 5, 148);
    let factors = nc * (nc + 1) + na * (na + 1) / 2;
    let window = m * n + m + p * n + p + 4 * n + 3 * q;
    assert_eq!(sizes.store, 701 * factors + 702 * window);
    assert!(8 * sizes.workspace + 4 * sizes.indices < 56 << 20);
    assert!(sizes.workspace < full / 2);
}

/// A store that fails: its first `ok` calls succeed.
struct Failing<'s> {
    inner: SliceStore<'s>,
    ok: usize,
}

impl WindowStore for Failing<'_> {
    fn write(&mut self, at: usize, data: &[f64]) -> Result<(), StoreError> {
        self.ok = self.ok.checked_sub(1).ok_or(StoreError)?;
        self.inner.write(at, data)
    }
    fn read(&mut self, at: usize, out: &mut [f64]) -> Result<(), StoreError> {
        self.ok = self.ok.checked_sub(1).ok_or(StoreError)?;
        self.inner.read(at, out)
    }
}

/// A store failing at any point of a solve (factorization, sweeps, the
/// window's records) ends it `NumericalError` (with NaN outputs when the
/// records are in the store); a store too short the same; `stored`
/// without a store is a structural error; a NaN in a stored record is
/// `InvalidInput`.
#[test]
fn a_failing_store_ends_the_solve_with_a_status() {
    let dims = Shape::PAPER.dims(12);
    let w = random_window(7, Shape::PAPER, 12, true, true);
    let sd = dims.with_window_store();
    let base = sd.factor_store_len();
    let mut backing = vec![0.0; base + 12 * sd.qp_record_len()];
    w.qp()
        .write_records(&sd, &mut SliceStore(&mut backing), base)
        .unwrap();
    let mut ws = vec![0.0; sd.workspace_len()];
    let mut idx = vec![0; sd.index_len()];
    for ok in [0, 5, 40, 200, 2000] {
        for in_store in [false, true] {
            let mut copy = backing.clone();
            let mut store = Failing {
                inner: SliceStore(&mut copy),
                ok,
            };
            let mut s =
                Solver::with_window_store(sd, Settings::default(), &mut ws, &mut idx, &mut store)
                    .unwrap();
            let qp = if in_store {
                stored_view(w.qp(), base)
            } else {
                w.qp()
            };
            let info = s.solve(&qp).unwrap();
            assert_eq!(info.status, SolveStatus::NumericalError, "ok {ok}");
            if in_store {
                // the records are read again to recover the solution
                assert!(s.x(0).iter().all(|v| v.is_nan()));
            }
        }
    }
    let mut short = vec![0.0; 10];
    let mut store = SliceStore(&mut short);
    let mut s =
        Solver::with_window_store(sd, Settings::default(), &mut ws, &mut idx, &mut store).unwrap();
    assert_eq!(
        s.solve(&w.qp()).unwrap().status,
        SolveStatus::NumericalError
    );
    let mut ws3 = vec![0.0; dims.workspace_len()];
    let mut idx3 = vec![0; dims.index_len()];
    let mut plain_solver = Solver::new(dims, plain(), &mut ws3, &mut idx3).unwrap();
    assert_eq!(
        plain_solver.solve(&stored_view(w.qp(), 0)).unwrap_err(),
        Error::DataLength { field: "stored" }
    );
    assert!(matches!(
        Solver::new(sd, plain(), &mut ws3, &mut idx3),
        Err(Error::InvalidSettings { .. })
    ));
    // a NaN in a frame's record in the store: InvalidInput, NaN outputs
    let mut bad = w.clone();
    bad.lin[7 * sd.n() + 3] = f64::NAN;
    let mut backing = vec![0.0; base + 12 * sd.qp_record_len()];
    let mut store = SliceStore(&mut backing);
    bad.qp().write_records(&sd, &mut store, base).unwrap();
    let mut s =
        Solver::with_window_store(sd, Settings::default(), &mut ws, &mut idx, &mut store).unwrap();
    let info = s.solve(&stored_view(bad.qp(), base)).unwrap();
    assert_eq!(info.status, SolveStatus::InvalidInput);
    assert!(s.x(11).iter().all(|v| v.is_nan()));
}

/// A marcher run's outputs, as bits, and its statuses.
fn march(
    model: Model<'_>,
    method: Method,
    frames: &[ArmFrame],
    store: Option<&mut dyn WindowStore>,
) -> (Vec<u64>, Vec<SolveStatus>) {
    let (gh, k) = (model.gh.is_some(), method.window);
    let mut bits = Vec::new();
    let mut status = Vec::new();
    let mut sink = |r: &FrameResult<'_>| {
        status.push(r.status);
        for part in [r.activations, r.excitations, r.muscle_forces, r.reactions] {
            bits.extend(part.iter().map(|v| v.to_bits()));
        }
        bits.push(r.cost.to_bits());
    };
    let criterion = Criterion::J1 {
        c1: 1e-3,
        c2: 100.0,
        c3: 1000.0,
    };
    match store {
        None => {
            let mut ws = vec![0.0; Marcher::workspace_len(&DIMS, gh, &method, k)];
            let mut idx = vec![0; Marcher::index_len(&DIMS, gh, &method, k)];
            let mut m =
                Marcher::new(model, criterion, method, plain(), k, &mut ws, &mut idx).unwrap();
            for f in frames {
                m.push(&f.frame(), &mut sink).unwrap();
            }
            m.finish(&mut sink);
        }
        Some(store) => {
            let sizes = Marcher::stored_sizes(&DIMS, gh, &method, k);
            let mut ws = vec![0.0; sizes.workspace];
            let mut idx = vec![0; sizes.indices];
            let mut m = Marcher::with_window_store(
                model,
                criterion,
                method,
                Settings::default(),
                k,
                &mut ws,
                &mut idx,
                store,
            )
            .unwrap();
            for f in frames {
                m.push(&f.frame(), &mut sink).unwrap();
            }
            m.finish(&mut sink);
        }
    }
    (bits, status)
}

/// On the planar arm with GH rows: EID_ac over 301 frames, and WMIDO_ac
/// (6, 3) whose frame queue moves its frames (and so the store its
/// records) every other window, give the same bits with a store as
/// without; a store too short fails a push with `StoreFailed`, refuses
/// the later ones and leaves the waiting frames `InvalidInput`, NaN.
#[test]
fn a_marcher_with_a_store_gives_the_same_bits() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    let frames = recording(301, 0.01, 0.0);
    let ad = Some(ActivationDynamics::default());
    for method in [Method::eid(301, ad), Method::wmido(6, 3, ad)] {
        let want = march(arm.model(), method, &frames, None);
        assert!(want.1.iter().all(|s| *s == SolveStatus::Solved));
        let sizes = Marcher::stored_sizes(&DIMS, true, &method, method.window);
        let mut backing = vec![0.0; sizes.store];
        let mut store = SliceStore(&mut backing);
        let got = march(arm.model(), method, &frames, Some(&mut store));
        assert_eq!(got.1, want.1, "{method:?}");
        assert!(got.0 == want.0, "{method:?}: other bits");
    }
    let method = Method::eid(301, ad);
    let sizes = Marcher::stored_sizes(&DIMS, true, &method, 301);
    let mut backing = vec![0.0; sizes.store / 2];
    let mut store = SliceStore(&mut backing);
    let mut ws = vec![0.0; sizes.workspace];
    let mut idx = vec![0; sizes.indices];
    let mut m = Marcher::with_window_store(
        arm.model(),
        Criterion::SumSquares,
        method,
        Settings::default(),
        301,
        &mut ws,
        &mut idx,
        &mut store,
    )
    .unwrap();
    let pushed: Vec<_> = frames
        .iter()
        .map(|f| m.push(&f.frame(), &mut |_| {}))
        .collect();
    let first = pushed
        .iter()
        .position(Result::is_err)
        .expect("the store fills up");
    // the frames whose records fit go in; from the first failure on, none
    assert!(first > 0 && pushed[..first].iter().all(Result::is_ok));
    assert!(pushed[first..]
        .iter()
        .all(|r| *r == Err(Error::StoreFailed)));
    // what is waiting is not solved from records the store did not keep
    let mut out = Vec::new();
    m.finish(&mut |r| out.push((r.status, r.activations[0])));
    assert_eq!(
        out.len(),
        first + 1,
        "the frames pushed, the failed one too"
    );
    assert!(out
        .iter()
        .all(|(s, a)| *s == SolveStatus::InvalidInput && a.is_nan()));
    assert_eq!(m.stats().failed_frames, first + 1);
}
