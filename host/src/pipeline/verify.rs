//! `wmido verify`: the core against clarabel on seeded synthetic windows of
//! paper size, side by side in one run.

use std::time::Instant;

use wmido_core::{Settings, SolveStatus, Solver};

use crate::reference::clarabel::{reference_settings, ReferenceSolver};
use crate::reference::synthetic::{random_window, Shape};

/// The synthetic windows `wmido verify` solves: (frames k,
/// activation-dynamics coupling).
pub const SYNTHETIC_CASES: [(usize, bool); 6] = [
    (1, false),
    (4, false),
    (4, true),
    (10, false),
    (10, true),
    (20, true),
];

/// One line of the comparison.
#[derive(Clone, Debug)]
pub struct VerifyRow {
    /// Frames in the window.
    pub frames: usize,
    /// Activation-dynamics coupling rows on.
    pub coupled: bool,
    /// Core status.
    pub status: SolveStatus,
    /// Core iterations.
    pub iterations: usize,
    /// Core factorization.
    pub path: wmido_core::KktBackend,
    /// clarabel iterations.
    pub reference_iterations: u32,
    /// `|f_core − f_ref| / max(1, |f_ref|)`.
    pub objective_rel: f64,
    /// `max |x_core − x_ref| / (1 + |x_ref|)`.
    pub x_diff: f64,
    /// Core solve time, best of the repeats, s.
    pub core_s: f64,
    /// clarabel setup + solve time, best of the repeats, s.
    pub reference_s: f64,
}

impl VerifyRow {
    /// True when the core solved and agrees with clarabel's objective to 1e-7.
    pub fn agrees(&self) -> bool {
        self.status == SolveStatus::Solved && self.objective_rel <= 1e-7
    }
}

/// Solves paper-size synthetic windows (`k` frames, coupling on or off)
/// with the core and with clarabel built fresh, both at tolerance 1e-8,
/// timing the best of `repeats` runs.
pub fn verify_windows(seed: u64, cases: &[(usize, bool)], repeats: usize) -> Vec<VerifyRow> {
    let shape = Shape::PAPER;
    let mut out = Vec::new();
    for (i, &(k, coupled)) in cases.iter().enumerate() {
        let dims = shape.dims(k);
        let w = random_window(seed + i as u64, shape, k, coupled, true);
        let qp = w.qp();
        let mut ws = vec![0.0; dims.workspace_len()];
        let mut ws_idx = vec![0; dims.index_len()];
        let mut solver =
            Solver::new(dims, Settings::default(), &mut ws, &mut ws_idx).expect("valid settings");
        let mut core_s = f64::INFINITY;
        let mut info = None;
        for _ in 0..repeats.max(1) {
            let t0 = Instant::now();
            let r = solver.solve(&qp).expect("window fits");
            core_s = core_s.min(t0.elapsed().as_secs_f64());
            info = Some(r);
        }
        let info = info.expect("at least one run");
        let mut reference_s = f64::INFINITY;
        let mut reference = None;
        for _ in 0..repeats.max(1) {
            let t0 = Instant::now();
            let mut rs = ReferenceSolver::new(&dims, &qp, reference_settings(true, 1e-8))
                .expect("clarabel setup");
            let r = rs.solve(&dims, k);
            reference_s = reference_s.min(t0.elapsed().as_secs_f64());
            reference = Some(r);
        }
        let reference = reference.expect("at least one run");
        let n = dims.n();
        let mut x_diff = 0.0f64;
        for t in 0..k {
            for (j, v) in solver.x(t).iter().enumerate() {
                let r = reference.x[t * n + j];
                x_diff = x_diff.max((v - r).abs() / (1.0 + r.abs()));
            }
        }
        out.push(VerifyRow {
            frames: k,
            coupled,
            status: info.status,
            iterations: info.iterations,
            path: info.backend,
            reference_iterations: reference.iterations,
            objective_rel: (info.objective - reference.objective).abs()
                / reference.objective.abs().max(1.0),
            x_diff,
            core_s,
            reference_s,
        });
    }
    out
}

/// The comparison over every window of a model run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunComparison {
    /// Windows compared.
    pub windows: usize,
    /// Largest `|f_core − f_ref| / max(1, |f_ref|)` over the windows (the
    /// window QP's own, scaled objective).
    pub max_objective_rel: f64,
    /// Largest activation difference.
    pub max_activation_diff: f64,
    /// Total core time, s.
    pub core_s: f64,
    /// Total clarabel time (setup + solve), s.
    pub reference_s: f64,
    /// Windows the core did not solve.
    pub unsolved: usize,
    /// Windows clarabel did not report `Solved` (`AlmostSolved` included).
    pub reference_unsolved: usize,
}

/// Runs `method` on a prepared recording with the core and solves every
/// window again with clarabel (built fresh, [`crate::reference::clarabel::model_run_settings`]
/// at 1e-8).
///
/// # Errors
/// A message from the marcher or clarabel.
pub fn compare_run(
    prepared: &crate::pipeline::prepare::Prepared,
    criterion: wmido_core::Criterion,
    method: wmido_core::Method,
) -> Result<RunComparison, String> {
    use crate::reference::clarabel::{model_run_settings, ReferenceSolver};
    use wmido_core::{FrameResult, Marcher};
    let dims = prepared.dims;
    let mut ws = prepared.workspace(&method);
    let mut m = prepared.marcher(criterion, method, &mut ws)?;
    let mut cmp = RunComparison::default();
    let mut seen = 0;
    let nr = dims.reactions;
    let check = |m: &Marcher<'_, '_>, cmp: &mut RunComparison, core_s: f64| -> Result<(), String> {
        let (wd, qp) = m.last_window();
        let t0 = Instant::now();
        let mut rs = ReferenceSolver::new(&wd, &qp, model_run_settings(1e-8))?;
        let r = rs.solve(&wd, qp.frames);
        cmp.reference_s += t0.elapsed().as_secs_f64();
        cmp.core_s += core_s;
        cmp.windows += 1;
        // the core's window objective, from its solution
        let n = wd.n();
        let mut f_ref = 0.0;
        let mut worst = 0.0f64;
        for t in 0..qp.frames {
            for j in 0..n {
                let (h, g) = (qp.hess[t * n + j], qp.lin[t * n + j]);
                let xr = r.x[t * n + j];
                f_ref += 0.5 * h * xr * xr + g * xr;
            }
        }
        let info = m.last_info();
        let f_core = info.objective;
        if info.status != SolveStatus::Solved {
            cmp.unsolved += 1;
        }
        if !matches!(r.status, clarabel::solver::SolverStatus::Solved) {
            cmp.reference_unsolved += 1;
        }
        for t in 0..qp.frames {
            let xc = m.last_x(t);
            for j in nr..n {
                worst = worst.max((xc[j] - r.x[t * n + j]).abs());
            }
        }
        cmp.max_activation_diff = cmp.max_activation_diff.max(worst);
        cmp.max_objective_rel = cmp
            .max_objective_rel
            .max((f_core - f_ref).abs() / f_ref.abs().max(1.0));
        Ok(())
    };
    let mut sink = |_: &FrameResult<'_>| {};
    for i in 0..prepared.frames.len() {
        let t0 = Instant::now();
        m.push(&prepared.frame(i), &mut sink)
            .map_err(|e| e.to_string())?;
        let dt = t0.elapsed().as_secs_f64();
        if m.stats().windows > seen {
            seen = m.stats().windows;
            check(&m, &mut cmp, dt)?;
        }
    }
    // after the pushes at most `k` frames wait: `finish` solves one window
    let t0 = Instant::now();
    m.finish(&mut sink);
    let dt = t0.elapsed().as_secs_f64();
    if m.stats().windows > seen {
        check(&m, &mut cmp, dt)?;
    }
    Ok(cmp)
}
