//! Bench helpers: window QPs of the default recording.

use wmido::prepare::Prepared;
use wmido::synthetic::OwnedWindow;
use wmido_core::{ActivationDynamics, Dims, Method};

/// The default model prepared on its 701-frame abduction.
pub fn default_recording() -> Prepared {
    wmido::solve::prepare_default(None).expect("the embedded default prepares")
}

/// The WMIDO window of `k` frames (activation dynamics on, `l = k / 2`)
/// that the marcher solves first at or after frame `from` of the default
/// recording, as the marcher built it, with its dimensions.
pub fn recording_window(p: &Prepared, k: usize, from: usize) -> (Dims, OwnedWindow) {
    let method = Method::wmido(k, (k / 2).max(1), Some(ActivationDynamics::default()));
    let mut ws = p.workspace(&method);
    let mut m = p
        .marcher(p.criterion, method, &mut ws)
        .expect("the default model marches");
    let mut sink = |_: &wmido_core::FrameResult<'_>| {};
    let mut windows = 0;
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).expect("frame pushes");
        if m.stats().windows > windows {
            windows = m.stats().windows;
            // the window just solved started at the first unsaved frame
            let start = m.stats().frames - method.step;
            if start >= from {
                let (d, qp) = m.last_window();
                return (d, OwnedWindow::from_qp(&qp));
            }
        }
    }
    panic!("no window of {k} frames starts at or after frame {from}");
}
