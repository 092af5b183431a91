//! 100,000 frames streamed through WMIDO (k = 10, l = 5, activation
//! dynamics on) make no heap allocation in the loop (issue #3). Its own
//! test binary, so the counting allocator sees only this thread.

use wmido_core::{
    ActivationDynamics, Criterion, Frame, FrameResult, Marcher, Method, Settings, SolveStatus,
};
use wmido_tests::arm::{recording, ArmModel, DIMS, GH_THRESHOLD, GLENOID};
use wmido_tests::{allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn streaming_100k_frames_allocates_nothing() {
    let arm = ArmModel::new(Some(GH_THRESHOLD));
    // one 3 s cycle, repeated with shifted time stamps
    let cycle = recording(300, 0.01, 0.0);
    let method = Method::wmido(10, 5, Some(ActivationDynamics::default()));
    let criterion = Criterion::J1 {
        c1: 1e-3,
        c2: 100.0,
        c3: 1000.0,
    };
    let mut ws = vec![0.0; Marcher::workspace_len(&DIMS, true, &method, 10)];
    let mut ws_idx = vec![0; Marcher::index_len(&DIMS, true, &method, 10)];
    let mut m = Marcher::new(
        arm.model(),
        criterion,
        method,
        Settings::default(),
        10,
        &mut ws,
        &mut ws_idx,
    )
    .unwrap();
    let mut saved = 0usize;
    let mut bad = 0usize;
    let mut last_index = usize::MAX;
    let mut sink = |r: &FrameResult<'_>| {
        saved += 1;
        bad += usize::from(r.status != SolveStatus::Solved);
        last_index = r.index;
    };
    let before = allocations();
    for i in 0..100_000usize {
        let f = &cycle[i % 300];
        let frame = Frame {
            time: i as f64 * 0.01,
            eom_mat: &f.eom_mat,
            eom_rhs: &f.eom_rhs,
            active_force: &f.active_force,
            passive_force: &f.passive_force,
            glenoid: GLENOID,
        };
        m.push(&frame, &mut sink).unwrap();
    }
    m.finish(&mut sink);
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "the loop allocated {} times",
        after - before
    );
    assert_eq!(saved, 100_000);
    assert_eq!(last_index, 99_999);
    assert_eq!(bad, 0);
    // 19,998 windows of 10 saving 5 while frames arrive, then the last 10 at once
    assert_eq!(m.stats().windows, 19_999);
}
