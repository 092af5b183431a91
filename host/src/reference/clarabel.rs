//! The reference: the same window QP as `wmido-core` solves, assembled as a
//! clarabel 0.11 problem (CSC, `ZeroConeT` for the equalities,
//! `NonnegativeConeT` for every finite inequality, bound and coupling row).
//!
//! Every entry of the dense per-frame matrices is kept in the sparsity
//! pattern (zeros included), so windows of one shape share one pattern and
//! [`ReferenceSolver::update`] can reuse clarabel's factorization structure
//! through its data-update calls.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use wmido_core::{Dims, WindowQp};

/// What the reference returns.
#[derive(Clone, Debug)]
pub struct ReferenceSolution {
    /// clarabel's status.
    pub status: SolverStatus,
    /// Primal solution, `frames · n`, frame-major.
    pub x: Vec<f64>,
    /// Equality multipliers, `frames · m` (same sign convention as the core).
    pub y: Vec<f64>,
    /// `½ xᵀHx + cᵀx`.
    pub objective: f64,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// The clarabel problem data of one window.
struct Assembled {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// Which inequality rows exist (row activity pattern), to tell whether
    /// an update keeps the structure.
    pattern: Vec<bool>,
}

fn assemble(dims: &Dims, qp: &WindowQp<'_>) -> Assembled {
    let (n, m, p, q) = (dims.n(), dims.m(), dims.p(), dims.q());
    let (c0, nc) = (dims.coupled_start(), dims.coupled_len());
    let k = qp.frames;
    let nv = k * n;
    let pm = CscMatrix::new_from_triplets(
        nv,
        nv,
        (0..nv).collect(),
        (0..nv).collect(),
        qp.hess.to_vec(),
    );
    let (mut ri, mut cj, mut vv, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0usize;
    for t in 0..k {
        for r in 0..m {
            for j in 0..n {
                ri.push(row);
                cj.push(t * n + j);
                vv.push(qp.eq_mat[(t * m + r) * n + j]);
            }
            b.push(qp.eq_rhs[t * m + r]);
            row += 1;
        }
    }
    let n_eq = row;
    let mut pattern = Vec::new();
    for t in 0..k {
        for r in 0..p {
            let h = qp.ineq_rhs[t * p + r];
            pattern.push(h.is_finite());
            if h.is_finite() {
                for j in 0..n {
                    ri.push(row);
                    cj.push(t * n + j);
                    vv.push(qp.ineq_mat[(t * p + r) * n + j]);
                }
                b.push(h);
                row += 1;
            }
        }
        for j in 0..n {
            let lo = qp.lower[t * n + j];
            pattern.push(lo.is_finite());
            if lo.is_finite() {
                ri.push(row);
                cj.push(t * n + j);
                vv.push(-1.0);
                b.push(-lo);
                row += 1;
            }
            let hi = qp.upper[t * n + j];
            pattern.push(hi.is_finite());
            if hi.is_finite() {
                ri.push(row);
                cj.push(t * n + j);
                vv.push(1.0);
                b.push(hi);
                row += 1;
            }
        }
        for l in 0..q {
            let f = qp.cpl_rhs[t * q + l];
            let j = c0 + l % nc;
            let exists = f.is_finite() && (t > 0 || qp.x_prev.is_some());
            pattern.push(exists);
            if !exists {
                continue;
            }
            let e = qp.cpl_prev[t * q + l];
            let d = qp.cpl_cur[t * q + l];
            ri.push(row);
            cj.push(t * n + j);
            vv.push(d);
            if t > 0 {
                ri.push(row);
                cj.push((t - 1) * n + j);
                vv.push(e);
                b.push(f);
            } else {
                let xp = qp.x_prev.map_or(0.0, |x| x[l % nc]);
                b.push(f - e * xp);
            }
            row += 1;
        }
    }
    let a = CscMatrix::new_from_triplets(row, nv, ri, cj, vv);
    let mut cones = Vec::new();
    if n_eq > 0 {
        cones.push(SupportedConeT::ZeroConeT(n_eq));
    }
    if row > n_eq {
        cones.push(SupportedConeT::NonnegativeConeT(row - n_eq));
    }
    Assembled {
        p: pm,
        q: qp.lin.to_vec(),
        a,
        b,
        cones,
        pattern,
    }
}

/// clarabel settings: gap and feasibility tolerances `tol` (the core's
/// default is 1e-8), quiet. `presolve` must be off for
/// [`ReferenceSolver::update`] to be allowed.
pub fn reference_settings(presolve: bool, tol: f64) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        .presolve_enable(presolve)
        .build()
        .expect("constant clarabel settings are valid")
}

/// [`reference_settings`] (presolve on) for the windows of a real model's
/// run, with clarabel's static regularization raised to 1e-7 (default
/// 1e-8): with the default it ends `NumericalError` at its second iteration
/// on the coupled windows of the upper-limb model (k = 10, activation
/// dynamics), where 1e-7 solves them to the core's objective (8 digits).
/// Not for the 1e-12 equivalence tests: there the larger regularization
/// costs clarabel digits of `x`.
pub fn model_run_settings(tol: f64) -> DefaultSettings<f64> {
    let mut s = reference_settings(true, tol);
    s.static_regularization_constant = 1e-7;
    s
}

fn solution(dims: &Dims, frames: usize, solver: &DefaultSolver<f64>) -> ReferenceSolution {
    let n_eq = frames * dims.m();
    let sol = &solver.solution;
    ReferenceSolution {
        status: sol.status,
        x: sol.x.clone(),
        y: sol.z[..n_eq.min(sol.z.len())].to_vec(),
        objective: sol.obj_val,
        iterations: sol.iterations,
    }
}

/// Solves one window QP with clarabel built fresh, at tolerance `tol`.
///
/// # Errors
/// clarabel's setup error, as text.
pub fn solve_reference(
    dims: &Dims,
    qp: &WindowQp<'_>,
    tol: f64,
) -> Result<ReferenceSolution, String> {
    let mut s = ReferenceSolver::new(dims, qp, reference_settings(true, tol))?;
    Ok(s.solve(dims, qp.frames))
}

/// A clarabel solver kept across windows of one shape.
pub struct ReferenceSolver {
    solver: DefaultSolver<f64>,
    pattern: Vec<bool>,
    frames: usize,
}

impl ReferenceSolver {
    /// Builds clarabel for the shape of `qp`.
    ///
    /// # Errors
    /// clarabel's setup error, as text.
    pub fn new(
        dims: &Dims,
        qp: &WindowQp<'_>,
        settings: DefaultSettings<f64>,
    ) -> Result<Self, String> {
        let asm = assemble(dims, qp);
        let solver = DefaultSolver::new(&asm.p, &asm.q, &asm.a, &asm.b, &asm.cones, settings)
            .map_err(|e| format!("clarabel setup: {e:?}"))?;
        Ok(ReferenceSolver {
            solver,
            pattern: asm.pattern,
            frames: qp.frames,
        })
    }

    /// Replaces the data with those of `qp` through clarabel's update calls
    /// (no new factorization structure).
    ///
    /// # Errors
    /// When the shape or row pattern differs, or clarabel refuses (presolve on).
    pub fn update(&mut self, dims: &Dims, qp: &WindowQp<'_>) -> Result<(), String> {
        let asm = assemble(dims, qp);
        if asm.pattern != self.pattern || qp.frames != self.frames {
            return Err("window shape differs from the one the solver was built for".into());
        }
        self.solver
            .update_data(&asm.p.nzval, &asm.q, &asm.a.nzval, &asm.b)
            .map_err(|e| format!("clarabel update: {e:?}"))
    }

    /// Solves the current data.
    pub fn solve(&mut self, dims: &Dims, frames: usize) -> ReferenceSolution {
        self.solver.solve();
        solution(dims, frames, &self.solver)
    }
}

/// clarabel as the marcher's window solver (`wmido solve --solver
/// clarabel`): each window built fresh with [`model_run_settings`].
///
/// Status mapping: `Solved` → `Solved`; `PrimalInfeasible`,
/// `DualInfeasible`, `MaxIterations` → the same; anything else (including
/// `AlmostSolved`, reduced accuracy) → `NumericalError`, so that the run's
/// summary counts it. A setup error is `InvalidInput`.
pub struct ClarabelWindows {
    tol: f64,
    n: usize,
    x: Vec<f64>,
}

impl ClarabelWindows {
    /// A window solver at tolerance `tol` (the core's default is 1e-8).
    pub fn new(tol: f64) -> Self {
        ClarabelWindows {
            tol,
            n: 0,
            x: Vec::new(),
        }
    }
}

impl wmido_core::WindowSolver for ClarabelWindows {
    fn solve(&mut self, dims: &Dims, qp: &WindowQp<'_>) -> wmido_core::Info {
        use wmido_core::{Info, SolveStatus};
        self.n = dims.n();
        let r = match ReferenceSolver::new(dims, qp, model_run_settings(self.tol))
            .map(|mut s| s.solve(dims, qp.frames))
        {
            Ok(r) => r,
            Err(_) => {
                self.x = vec![f64::NAN; qp.frames * self.n];
                return Info::empty(SolveStatus::InvalidInput);
            }
        };
        let status = match r.status {
            SolverStatus::Solved => SolveStatus::Solved,
            SolverStatus::PrimalInfeasible => SolveStatus::PrimalInfeasible,
            SolverStatus::DualInfeasible => SolveStatus::DualInfeasible,
            SolverStatus::MaxIterations => SolveStatus::MaxIterations,
            _ => SolveStatus::NumericalError,
        };
        self.x = r.x;
        Info {
            status,
            iterations: r.iterations as usize,
            objective: r.objective,
            ..Info::empty(status)
        }
    }

    fn x(&self, t: usize) -> &[f64] {
        &self.x[t * self.n..(t + 1) * self.n]
    }
}
