//! The primal–dual interior-point method (Mehrotra predictor–corrector) on the
//! reduced window QP
//!
//! ```text
//! min ½ xᵀH̃x + g̃ᵀx   s.t.  E x = e,  C x + s = h,  s >= 0
//! ```
//!
//! Each iteration: residuals → termination and certificates → factor the
//! Newton system → affine (predictor) step → centering `σ = (μ_aff/μ)³` →
//! combined (corrector) step with the same factorization → step to the
//! boundary, damped by `max_step_fraction`.

use super::error::{Error, SolveStatus};
use super::kkt::{Kkt, KktData, KktError, NO_PICK};
use super::layout::PerFrame;
use super::problem::WindowQp;
use super::rows::{diagonal_coef, Rows};
use super::settings::Settings;
use super::solver::{Info, Solver};
use crate::linalg::{axpy, dot, norm_inf, sqrt};

/// `(mask, s, z)` of a solver's current window, as one slice each
/// (disjoint field borrows).
macro_rules! slacks {
    ($s:expr) => {
        (
            $s.reduced.mask.window($s.frames),
            $s.iterate.s.window($s.frames),
            $s.iterate.z.window($s.frames),
        )
    };
}

/// The [`Rows`] of a solver's current window (disjoint field borrows).
macro_rules! rows {
    ($s:expr) => {
        Rows::new($s.dims, &$s.reduced, &$s.kkt.weights.aug)
    };
}

/// Scalars measured at one iterate.
#[derive(Clone, Copy, Debug)]
pub(super) struct Measure {
    r_prim: f64,
    r_dual: f64,
    gap_abs: f64,
    gap_rel: f64,
    pobj: f64,
    mu: f64,
    /// `eᵀy + hᵀz`: negative with a small `‖Eᵀy + Cᵀz‖` certifies infeasibility.
    farkas_obj: f64,
    farkas_res: f64,
}

impl Measure {
    /// The termination test: relative primal and dual residuals within
    /// `tol_feas`, the gap within `tol_gap_abs` or `tol_gap_rel`.
    pub(super) fn meets(&self, set: &Settings) -> bool {
        self.r_prim <= set.tol_feas
            && self.r_dual <= set.tol_feas
            && (self.gap_abs <= set.tol_gap_abs || self.gap_rel <= set.tol_gap_rel)
    }
}

impl Info {
    /// Takes the residuals, gap and objective of `m`.
    pub(super) fn record(&mut self, m: &Measure) {
        self.r_prim = m.r_prim;
        self.r_dual = m.r_dual;
        self.gap = m.gap_abs;
        self.objective = m.pobj;
    }
}

/// Sums over the rows that exist at one iterate: `hᵀz`, `sᵀz`, their
/// number, and the ∞-norms of `r_i`, `h`, `s`, `z`.
struct RowSums {
    hz: f64,
    sz: f64,
    count: usize,
    ri_n: f64,
    rhs_n: f64,
    s_n: f64,
    z_n: f64,
}

/// Which vector [`Solver::is_unbounded_ray`] examines.
#[derive(Clone, Copy)]
enum Ray {
    Iterate,
    Step,
}

/// Which complementarity right-hand side a Newton step uses.
#[derive(Clone, Copy)]
enum Step {
    /// Predictor: `r_c = s∘z`.
    Affine,
    /// Corrector: `r_c = s∘z + Δs_a∘Δz_a − σμ`.
    Combined { sigma_mu: f64 },
    /// Centring without the second-order term: `r_c = s∘z − σμ`.
    Centred { sigma_mu: f64 },
}

impl<'w> Solver<'w> {
    /// Solves a window QP. Structural problems are errors; everything that
    /// can go wrong with the numbers is the returned [`Info::status`].
    /// Nothing allocates; the time is bounded by `max_iter` iterations of
    /// fixed work each.
    ///
    /// On `InvalidInput`, and on a `PrimalInfeasible` found before the
    /// iterations (an equation with no coefficients and a non-zero right-hand
    /// side), the solution accessors return NaN.
    ///
    /// # Errors
    /// [`Error::WindowTooLarge`] or [`Error::DataLength`] from
    /// [`WindowQp::check`].
    pub fn solve(&mut self, qp: &WindowQp<'_>) -> Result<Info, Error> {
        qp.check(&self.dims)?;
        let warm = self.settings.warm_start
            && self.info.status == SolveStatus::Solved
            && self.frames == qp.frames;
        self.frames = qp.frames;
        let early = if !qp.values_ok(&self.dims) {
            Some(SolveStatus::InvalidInput)
        } else {
            let store = self.kkt.store.as_deref_mut();
            self.reduced
                .reduce(self.dims, &mut self.qr, &mut self.record, qp, store)
                .err()
        };
        if let Some(status) = early {
            self.info = Info::empty(status);
            self.sol.fill_nan(qp.frames);
            return Ok(self.info);
        }
        let applies = self.active_set_applies();
        let by_active_set = applies && self.active_set();
        let status = if by_active_set {
            SolveStatus::Solved
        } else {
            let status = self.iterate(warm);
            if applies && status == SolveStatus::Solved {
                self.keep_working_set();
            }
            status
        };
        self.info.status = status;
        self.info.active_set = by_active_set;
        let store = self.kkt.store.as_deref_mut();
        match self.reduced.recover(
            self.dims,
            qp,
            &self.iterate,
            &mut self.qr,
            &mut self.record,
            store,
            &mut self.sol,
        ) {
            Ok(objective) => self.info.objective = objective,
            Err(status) => {
                self.info = Info::empty(status);
                self.sol.fill_nan(qp.frames);
            }
        }
        Ok(self.info)
    }

    /// The Newton system's storage with what it reads (disjoint borrows):
    /// the reduced problem, `s`, `z`, and the row scratch `cv`.
    fn kkt_parts(&mut self) -> (KktData<'_>, &mut Kkt<'w>, &mut PerFrame<'w>) {
        let kd = KktData {
            dims: self.dims,
            frames: self.frames,
            static_reg: self.settings.static_reg,
            red: &self.reduced,
            s: &self.iterate.s,
            z: &self.iterate.z,
        };
        (kd, &mut self.kkt, &mut self.res.cv)
    }

    /// Sets the barrier weights and the row choice for the current iterate.
    fn update_weights(&mut self) {
        let (kd, kkt, _) = self.kkt_parts();
        kkt.update_weights(&kd);
    }

    /// Factors the Newton system for the current iterate.
    fn factor(&mut self) -> Result<(), KktError> {
        let (kd, kkt, _) = self.kkt_parts();
        kkt.factor(&kd)
    }

    /// Solves the Newton system for the right-hand side in `kkt.vec`.
    fn kkt_solve(&mut self) -> Result<(), KktError> {
        let refine_steps = self.settings.refine_steps;
        let (kd, kkt, cv) = self.kkt_parts();
        self.info.kkt_error = kkt.solve(&kd, cv, refine_steps)?;
        Ok(())
    }

    /// The Mehrotra loop from the least-squares point, or (`warm`) from the
    /// previous solve's point ([`Self::warm_point`]).
    fn iterate(&mut self, warm: bool) -> SolveStatus {
        let factorization = self.settings.factorization;
        let (kd, kkt, _) = self.kkt_parts();
        self.info.backend = kkt.choose(&kd, factorization);
        // the row loops below visit only `live_spans`; the entries of the
        // others stay 0 in these vectors (a previous window may have had
        // rows there)
        let k = self.frames;
        self.res.ri.window_mut(k).fill(0.0);
        self.res.qv.window_mut(k).fill(0.0);
        self.dir.ds.window_mut(k).fill(0.0);
        self.dir.dz.window_mut(k).fill(0.0);
        if !(warm && self.warm_point()) && self.initial_point().is_err() {
            return SolveStatus::NumericalError;
        }
        let set = self.settings;
        let mut have_step = false;
        for iter in 0..=set.max_iter {
            self.info.iterations = iter;
            let m = self.measure();
            self.info.record(&m);
            if !(m.r_prim.is_finite() && m.r_dual.is_finite() && m.gap_abs.is_finite()) {
                return SolveStatus::NumericalError;
            }
            if self.is_unbounded_ray(Ray::Iterate) {
                return SolveStatus::DualInfeasible;
            }
            if m.meets(&set) {
                return SolveStatus::Solved;
            }
            if m.r_prim > set.tol_feas
                && m.farkas_obj < 0.0
                && m.farkas_res <= set.tol_infeas * -m.farkas_obj
            {
                return SolveStatus::PrimalInfeasible;
            }
            if have_step && m.r_dual > set.tol_feas && self.is_unbounded_ray(Ray::Step) {
                return SolveStatus::DualInfeasible;
            }
            if iter == set.max_iter {
                // out of iterations while primal infeasible with a certificate
                // that holds to √tol_infeas: infeasible, not merely slow
                if m.r_prim > set.tol_feas
                    && m.farkas_obj < 0.0
                    && m.farkas_res <= sqrt(set.tol_infeas) * -m.farkas_obj
                {
                    return SolveStatus::PrimalInfeasible;
                }
                return SolveStatus::MaxIterations;
            }

            if let Err(status) = self.step(&m) {
                return status;
            }
            have_step = true;
        }
        SolveStatus::MaxIterations
    }

    /// One Mehrotra step from the iterate measured as `m`: the predictor,
    /// the corrector (or the centred step when the corrector spoils it),
    /// the step `max_step_fraction` of the way to the boundary. `Err` with the status that ends
    /// the solve: no progress (`PrimalInfeasible` with a loose
    /// certificate, else `NumericalError`), a factorization that fails or
    /// a window store that does (`NumericalError`).
    fn step(&mut self, m: &Measure) -> Result<(), SolveStatus> {
        let set = self.settings;
        let numerical = |_: KktError| SolveStatus::NumericalError;
        self.update_weights();
        self.factor().map_err(numerical)?;
        // predictor
        self.newton(Step::Affine).map_err(numerical)?;
        let alpha_aff = self.step_to_boundary().min(1.0);
        let k = self.frames;
        let dir = &mut self.dir;
        for ((a, ds), dz) in dir
            .aff
            .window_mut(k)
            .iter_mut()
            .zip(dir.ds.window(k))
            .zip(dir.dz.window(k))
        {
            *a = ds * dz;
        }
        let (sigma, mu, mu_aff) = match self.active_rows() {
            0 => (0.0, 0.0, 0.0),
            count => {
                let mu_aff = self.complementarity_after(alpha_aff) / count as f64;
                let ratio = (mu_aff / m.mu).clamp(0.0, 1.0);
                (ratio * ratio * ratio, m.mu, mu_aff)
            }
        };
        // corrector
        let sigma_mu = sigma * mu;
        self.newton(Step::Combined { sigma_mu })
            .map_err(numerical)?;
        let mut alpha = (set.max_step_fraction * self.step_to_boundary()).min(1.0);
        // conditional correction (as HPIPM): when the second-order term
        // spoils the step (short, or worse than the predictor promised),
        // take the centred step without it
        let count = self.active_rows();
        if count > 0 {
            let mu_new = self.complementarity_after(alpha) / count as f64;
            if alpha < 0.1 || mu_new > 2.0 * mu_aff.max(sigma * mu) {
                let sigma_mu = sigma.max(0.1) * mu;
                self.newton(Step::Centred { sigma_mu }).map_err(numerical)?;
                alpha = (set.max_step_fraction * self.step_to_boundary()).min(1.0);
            }
        }
        if !(alpha > 1e-12) {
            // no progress: an infeasible problem often ends here, with a
            // certificate that is not yet at full accuracy
            let m = self.measure();
            let loose = sqrt(set.tol_infeas);
            if m.farkas_obj < 0.0 && m.farkas_res <= loose * -m.farkas_obj {
                return Err(SolveStatus::PrimalInfeasible);
            }
            return Err(SolveStatus::NumericalError);
        }
        axpy(
            alpha,
            self.kkt.vec.dx.window(k),
            self.iterate.x.window_mut(k),
        );
        let mr = self.dims.reduced_m();
        for t in 0..k {
            axpy(
                alpha,
                &self.kkt.vec.dy.at(t)[..mr],
                self.iterate.y.at_mut(t),
            );
        }
        axpy(alpha, self.dir.ds.window(k), self.iterate.s.window_mut(k));
        axpy(alpha, self.dir.dz.window(k), self.iterate.z.window_mut(k));
        Ok(())
    }

    /// Number of active inequality rows in the window.
    fn active_rows(&self) -> usize {
        let mask = self.reduced.mask.window(self.frames);
        self.reduced
            .live_spans(&self.dims, self.frames)
            .map(|span| mask[span].iter().filter(|m| **m != 0.0).count())
            .sum()
    }

    /// The starting point of CVXOPT's `coneqp`: the least-squares point of
    /// `min ½xᵀH̃x + g̃ᵀx + ½‖s‖²` s.t. `Ex = e`, `Cx + s = h`, with `s` and
    /// `z = −s` shifted into the positive orthant.
    fn initial_point(&mut self) -> Result<(), KktError> {
        let k = self.frames;
        let mask = self.reduced.mask.window(k);
        for (i, (s, z)) in self
            .iterate
            .s
            .window_mut(k)
            .iter_mut()
            .zip(self.iterate.z.window_mut(k).iter_mut())
            .enumerate()
        {
            *s = 1.0;
            *z = mask[i];
        }
        self.update_weights();
        self.factor()?;
        self.least_squares_rhs();
        self.kkt_solve()?;
        let mr = self.dims.reduced_m();
        let (it, v) = (&mut self.iterate, &self.kkt.vec);
        it.x.window_mut(k).copy_from_slice(v.dx.window(k));
        for t in 0..k {
            it.y.at_mut(t).copy_from_slice(&v.dy.at(t)[..mr]);
        }
        self.shift_into_orthant();
        Ok(())
    }

    /// The warm starting point: `x` and `y` of the previous solve (still in
    /// the iterate), `s = h − C x` for the new rows, `z` of the previous
    /// solve, both raised to at least [`Settings::warm_floor`] on the rows
    /// that exist (1 and 0 on the others). Returns whether it is taken:
    /// its relative primal and dual residuals are both at most
    /// [`Settings::warm_radius`] (else the caller starts cold, and nothing
    /// of this point is used).
    ///
    /// [`Settings::warm_floor`]: crate::Settings::warm_floor
    /// [`Settings::warm_radius`]: crate::Settings::warm_radius
    fn warm_point(&mut self) -> bool {
        let k = self.frames;
        {
            let rows = rows!(self);
            for t in 0..k {
                rows.apply(t, self.iterate.x.window(k), self.res.cv.at_mut(t));
            }
        }
        let floor = self.settings.warm_floor;
        let mask = self.reduced.mask.window(k);
        let (rhs, cv) = (self.reduced.rhs.window(k), self.res.cv.window(k));
        let s = self.iterate.s.window_mut(k);
        let z = self.iterate.z.window_mut(k);
        for i in 0..mask.len() {
            if mask[i] != 0.0 {
                s[i] = (rhs[i] - cv[i]).max(floor);
                z[i] = z[i].max(floor);
            } else {
                s[i] = 1.0;
                z[i] = 0.0;
            }
        }
        let m = self.measure();
        let radius = self.settings.warm_radius;
        m.r_prim <= radius && m.r_dual <= radius
    }

    /// The right-hand side of the least-squares point: `kx = −g̃ + Σ c h`
    /// over the diagonal rows, `ky = [e; h of the complicating rows]`.
    fn least_squares_rhs(&mut self) {
        let k = self.frames;
        let kx = self.kkt.vec.kx.window_mut(k);
        for (v, g) in kx.iter_mut().zip(self.reduced.gc.window(k)) {
            *v = -*g;
        }
        let aug = self.kkt.weights.aug.window(k);
        for (i, v) in self.res.qv.window_mut(k).iter_mut().enumerate() {
            *v = if aug[i] == 0.0 {
                self.reduced.rhs.data[i]
            } else {
                0.0
            };
        }
        {
            let rows = rows!(self);
            rows.apply_t(k, self.res.qv.window(k), self.kkt.vec.kx.window_mut(k));
        }
        let mr = self.dims.reduced_m();
        for t in 0..k {
            let rows = rows!(self);
            let ky = self.kkt.vec.ky.at_mut(t);
            ky.fill(0.0);
            ky[..mr].copy_from_slice(self.reduced.erhs.at(t));
            let rhs = self.reduced.rhs.at(t);
            for (a, row) in rows.complicating(t).enumerate() {
                ky[mr + a] = rhs[row];
            }
        }
    }

    /// `s = h − C x` and `z = −s`, each shifted into the positive orthant
    /// (1 and 0 on absent rows).
    fn shift_into_orthant(&mut self) {
        let k = self.frames;
        {
            let rows = rows!(self);
            for t in 0..k {
                rows.apply(t, self.iterate.x.window(k), self.res.cv.at_mut(t));
            }
        }
        let mask = self.reduced.mask.window(k);
        let (rhs, cv) = (self.reduced.rhs.window(k), self.res.cv.window(k));
        let (mut smin, mut smax) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..mask.len() {
            if mask[i] != 0.0 {
                smin = smin.min(rhs[i] - cv[i]);
                smax = smax.max(rhs[i] - cv[i]);
            }
        }
        // s = s̃ + shift_s > 0 and z = −s̃ + shift_z > 0
        let shift_s = if smin <= 0.0 { 1.0 - smin } else { 0.0 };
        let shift_z = if smax >= 0.0 { 1.0 + smax } else { 0.0 };
        let s = self.iterate.s.window_mut(k);
        let z = self.iterate.z.window_mut(k);
        for i in 0..mask.len() {
            if mask[i] != 0.0 {
                let st = rhs[i] - cv[i];
                s[i] = st + shift_s;
                z[i] = -st + shift_z;
            } else {
                s[i] = 1.0;
                z[i] = 0.0;
            }
        }
    }

    /// Residuals `rd`, `rp`, `ri`, and the scalars of [`Measure`].
    pub(super) fn measure(&mut self) -> Measure {
        let k = self.frames;
        let (x_hx, gx, ey, konst) = self.equality_and_dual_residuals();
        let r = self.inequality_residuals();
        let x_n = norm_inf(self.iterate.x.window(k));
        let y_n = norm_inf(self.iterate.y.window(k));
        let prim = norm_inf(self.res.rp.window(k)).max(r.ri_n);
        let prim_scale =
            (norm_inf(self.reduced.erhs.window(k)).max(r.rhs_n) + x_n + r.s_n).max(1.0);
        let dual = norm_inf(self.res.rd.window(k));
        let dual_scale = (norm_inf(self.reduced.gc.window(k)) + x_n + y_n.max(r.z_n)).max(1.0);
        let pobj = 0.5 * x_hx + gx + konst;
        // The duality gap `pobj − dobj` equals `sᵀz` up to the residuals; `sᵀz`
        // is free of the cancellation that `eᵀy + hᵀz` suffers near the end.
        let gap_abs = r.sz;
        Measure {
            r_prim: prim / prim_scale,
            r_dual: dual / dual_scale,
            gap_abs,
            gap_rel: gap_abs / pobj.abs().max(1.0),
            pobj,
            mu: if r.count > 0 {
                r.sz / r.count as f64
            } else {
                0.0
            },
            farkas_obj: ey + r.hz,
            farkas_res: norm_inf(self.res.atz.window(k)),
        }
    }

    /// `atz = Eᵀy + Cᵀz`, `cv = C x`, `rp` and `rd`; returns `xᵀH̃x`, `g̃ᵀx`,
    /// `eᵀy` and the objective's constant.
    fn equality_and_dual_residuals(&mut self) -> (f64, f64, f64, f64) {
        let d = self.dims;
        let k = self.frames;
        let (nc, nu, mr) = (d.coupled_len(), d.uncoupled_len(), d.reduced_m());
        // atz = Eᵀy + Cᵀz
        self.res.atz.window_mut(k).fill(0.0);
        {
            let rows = rows!(self);
            rows.apply_t(k, self.iterate.z.window(k), self.res.atz.window_mut(k));
            for t in 0..k {
                rows.apply(t, self.iterate.x.window(k), self.res.cv.at_mut(t));
            }
        }
        let mut x_hx = 0.0;
        let mut gx = 0.0;
        let mut ey = 0.0;
        let mut konst = 0.0;
        for t in 0..k {
            let (x, y) = (self.iterate.x.at(t), self.iterate.y.at(t));
            let atz = self.res.atz.at_mut(t);
            let em = self.reduced.emat.at(t);
            let rp = self.res.rp.at_mut(t);
            let er = self.reduced.erhs.at(t);
            for r in 0..mr {
                let row = &em[r * nc..(r + 1) * nc];
                if y[r] != 0.0 {
                    axpy(y[r], row, atz);
                }
                rp[r] = dot(row, x) - er[r];
                ey += er[r] * y[r];
            }
            let rd = self.res.rd.at_mut(t);
            let (hc, gc) = (self.reduced.hc.at(t), self.reduced.gc.at(t));
            for j in 0..nc {
                let hx = hc[j] * x[j];
                rd[j] = atz[j] + gc[j] + hx;
                x_hx += x[j] * hx;
                gx += gc[j] * x[j];
            }
            let (hu, tm) = (self.reduced.hu.at(t), self.reduced.tmat.at(t));
            for i in 0..nu {
                if hu[i] != 0.0 {
                    let ti = &tm[i * nc..(i + 1) * nc];
                    let tx = dot(ti, x);
                    axpy(hu[i] * tx, ti, rd);
                    x_hx += hu[i] * tx * tx;
                }
            }
            konst += self.reduced.konst.at(t)[0];
        }
        (x_hx, gx, ey, konst)
    }

    /// `ri = C x + s − h` on the rows that exist, with the sums and norms
    /// [`Self::measure`] needs.
    fn inequality_residuals(&mut self) -> RowSums {
        let k = self.frames;
        let (mask, s, z) = slacks!(self);
        let (rhs, cv) = (self.reduced.rhs.window(k), self.res.cv.window(k));
        let ri = self.res.ri.window_mut(k);
        let mut hz = 0.0;
        let mut sz = 0.0;
        let mut count = 0usize;
        let (mut ri_n, mut rhs_n, mut s_n, mut z_n) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for span in self.reduced.live_spans(&self.dims, k) {
            for i in span {
                if mask[i] != 0.0 {
                    ri[i] = cv[i] + s[i] - rhs[i];
                    hz += rhs[i] * z[i];
                    sz += s[i] * z[i];
                    count += 1;
                    ri_n = ri_n.max(ri[i].abs());
                    rhs_n = rhs_n.max(rhs[i].abs());
                    s_n = s_n.max(s[i].abs());
                    z_n = z_n.max(z[i].abs());
                } else {
                    ri[i] = 0.0;
                }
            }
        }
        RowSums {
            hz,
            sz,
            count,
            ri_n,
            rhs_n,
            s_n,
            z_n,
        }
    }

    /// Computes the Newton step `(dx, dy, ds, dz)` for the current residuals.
    ///
    /// Diagonal rows are eliminated (`dz = w·C dx + q`,
    /// `q = (z∘r_i − r_c)/s`); complicating rows keep `dz` as an unknown,
    /// with the row equation `c·dx − (s/z) dz = −r_i + r_c/z`. Fails
    /// only when the window store does.
    fn newton(&mut self, step: Step) -> Result<(), KktError> {
        self.newton_rhs(step);
        self.kkt_solve()?;
        self.slack_steps();
        self.duals_from_stationarity();
        Ok(())
    }

    /// The Newton right-hand side for `step`: `q` of the diagonal rows,
    /// `kx = −rd − Cᵀq` and `ky = [−rp; −r_i + r_c/z of the complicating rows]`.
    fn newton_rhs(&mut self, step: Step) {
        let k = self.frames;
        let d = self.dims;
        let mr = d.reduced_m();
        let rc_of = |i: usize, s: &[f64], z: &[f64], aff: &[f64]| match step {
            Step::Affine => s[i] * z[i],
            Step::Combined { sigma_mu } => s[i] * z[i] + aff[i] - sigma_mu,
            Step::Centred { sigma_mu } => s[i] * z[i] - sigma_mu,
        };
        {
            let (mask, s, z) = slacks!(self);
            let (aug, ri) = (self.kkt.weights.aug.window(k), self.res.ri.window(k));
            let aff = self.dir.aff.window(k);
            let qv = self.res.qv.window_mut(k);
            for span in self.reduced.live_spans(&d, k) {
                for i in span {
                    qv[i] = if mask[i] != 0.0 && aug[i] == 0.0 {
                        (z[i] * ri[i] - rc_of(i, s, z, aff)) / s[i]
                    } else {
                        0.0
                    };
                }
            }
        }
        for (v, r) in self
            .kkt
            .vec
            .kx
            .window_mut(k)
            .iter_mut()
            .zip(self.res.rd.window(k))
        {
            *v = -*r;
        }
        for v in self.res.qv.window_mut(k).iter_mut() {
            *v = -*v;
        }
        {
            let rows = rows!(self);
            rows.apply_t(k, self.res.qv.window(k), self.kkt.vec.kx.window_mut(k));
        }
        for v in self.res.qv.window_mut(k).iter_mut() {
            *v = -*v;
        }
        for t in 0..k {
            let rows = rows!(self);
            let ky = self.kkt.vec.ky.at_mut(t);
            ky.fill(0.0);
            for (v, rp) in ky[..mr].iter_mut().zip(self.res.rp.at(t)) {
                *v = -*rp;
            }
            let (s, z, ri) = (
                self.iterate.s.at(t),
                self.iterate.z.at(t),
                self.res.ri.at(t),
            );
            let aff = self.dir.aff.at(t);
            for (a, row) in rows.complicating(t).enumerate() {
                ky[mr + a] = -ri[row] + rc_of(row, s, z, aff) / z[row];
            }
        }
    }

    /// `ds` and `dz` from the solved `dx` (diagonal rows) and `ν`
    /// (complicating rows).
    fn slack_steps(&mut self) {
        let k = self.frames;
        let mr = self.dims.reduced_m();
        {
            let rows = rows!(self);
            for t in 0..k {
                rows.apply(t, self.kkt.vec.dx.window(k), self.res.cv.at_mut(t));
            }
        }
        let mask = self.reduced.mask.window(k);
        let (ri, cv, w, qv) = (
            self.res.ri.window(k),
            self.res.cv.window(k),
            self.kkt.weights.w.window(k),
            self.res.qv.window(k),
        );
        let (ds, dz) = (self.dir.ds.window_mut(k), self.dir.dz.window_mut(k));
        for span in self.reduced.live_spans(&self.dims, k) {
            for i in span {
                if mask[i] != 0.0 {
                    ds[i] = -ri[i] - cv[i];
                    dz[i] = w[i] * cv[i] + qv[i];
                } else {
                    ds[i] = 0.0;
                    dz[i] = 0.0;
                }
            }
        }
        for t in 0..k {
            let rows = rows!(self);
            let dy = self.kkt.vec.dy.at(t);
            let dz = self.dir.dz.at_mut(t);
            for (a, row) in rows.complicating(t).enumerate() {
                dz[row] = dy[mr + a];
            }
        }
    }

    /// Recomputes `dz` of the dominant diagonal row of each coupled
    /// variable and frame from its stationarity row,
    /// `(H̃dx + Eᵀdy + Cᵀdz)_{t,j} = −rd_{t,j}`.
    ///
    /// `dz = w·C dx + q` loses `1/s` times the error of `C dx` when
    /// `w = z/s` is huge (an active bound or rate row near the end). The
    /// stationarity row gives the same `dz` in exact arithmetic without that
    /// amplification, and makes the next dual residual as small as rounding
    /// allows. Frames go backward, so that frame `t + 1`'s rate rows (which
    /// appear in frame `t`'s equations) are final when frame `t` is done.
    fn duals_from_stationarity(&mut self) {
        let d = self.dims;
        let k = self.frames;
        let (nc, mr, r) = (d.coupled_len(), d.reduced_m(), d.rows());
        // zero the dz of the chosen rows (`pick`, set with the weights)
        for t in 0..k {
            let (pick, dz) = (
                self.kkt.weights.pick.at(t),
                &mut self.dir.dz.data[t * r..(t + 1) * r],
            );
            for j in 0..nc {
                if pick[j] != NO_PICK {
                    dz[pick[j] as usize] = 0.0;
                }
            }
        }
        for t in (0..k).rev() {
            let ex = self.kkt.vec.ex.at_mut(t);
            ex.copy_from_slice(self.res.rd.at(t));
            {
                let rows = rows!(self);
                rows.apply_t_frame(t, k, self.dir.dz.window(k), self.kkt.vec.ex.at_mut(t));
            }
            let (dx, dy) = (self.kkt.vec.dx.at(t), self.kkt.vec.dy.at(t));
            let ex = self.kkt.vec.ex.at_mut(t);
            self.reduced.add_hessian(t, dx, ex);
            let em = self.reduced.emat.at(t);
            for rr in 0..mr {
                if dy[rr] != 0.0 {
                    axpy(dy[rr], &em[rr * nc..(rr + 1) * nc], ex);
                }
            }
            let pick = self.kkt.weights.pick.at(t);
            for j in 0..nc {
                if pick[j] != NO_PICK {
                    let row = pick[j] as usize;
                    let coef = diagonal_coef(&d, &self.reduced, t, row);
                    self.dir.dz.data[t * r + row] = -self.kkt.vec.ex.at(t)[j] / coef;
                }
            }
        }
    }

    /// Largest `α` with `s + α ds >= 0` and `z + α dz >= 0` (may exceed 1).
    fn step_to_boundary(&self) -> f64 {
        let (mask, s, z) = slacks!(self);
        let (ds, dz) = (
            self.dir.ds.window(self.frames),
            self.dir.dz.window(self.frames),
        );
        let mut alpha = f64::INFINITY;
        for span in self.reduced.live_spans(&self.dims, self.frames) {
            for i in span {
                if mask[i] != 0.0 {
                    if ds[i] < 0.0 {
                        alpha = alpha.min(-s[i] / ds[i]);
                    }
                    if dz[i] < 0.0 {
                        alpha = alpha.min(-z[i] / dz[i]);
                    }
                }
            }
        }
        alpha
    }

    /// `Σ (s + α ds)(z + α dz)` over the active rows, for the current step.
    fn complementarity_after(&self, alpha: f64) -> f64 {
        let (mask, s, z) = slacks!(self);
        let (ds, dz) = (
            self.dir.ds.window(self.frames),
            self.dir.dz.window(self.frames),
        );
        let mut sum = 0.0;
        for span in self.reduced.live_spans(&self.dims, self.frames) {
            for i in span {
                if mask[i] != 0.0 {
                    sum += (s[i] + alpha * ds[i]) * (z[i] + alpha * dz[i]);
                }
            }
        }
        sum
    }

    /// True when the iterate `x` or the last step `dx` is (to
    /// `√tol_infeas`, relative) a ray of unbounded descent: `H̃ d ≈ 0`,
    /// `E d ≈ 0`, `C d <= 0` and `g̃ᵀd < 0`, with `d` normalized. For `x`
    /// this needs `‖x‖` far beyond the data's scale (`E d = e / ‖x‖`).
    fn is_unbounded_ray(&mut self, ray: Ray) -> bool {
        let d = self.dims;
        let k = self.frames;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        let v = match ray {
            Ray::Iterate => core::mem::take(&mut self.iterate.x.data),
            Ray::Step => core::mem::take(&mut self.kkt.vec.dx.data),
        };
        let found = self.is_ray(&v[..k * nc], nc, mr);
        match ray {
            Ray::Iterate => self.iterate.x.data = v,
            Ray::Step => self.kkt.vec.dx.data = v,
        }
        found
    }

    /// `true` when `v` is a ray of unbounded descent (see
    /// [`Self::is_unbounded_ray`]). The descent `−g̃ᵀv/‖v‖` is summed first
    /// and the test ends as soon as its answer is known (no descent, or one
    /// residual already above the bound): the answer is that of the full
    /// test. Overwrites the scratch `ex` and `cv`.
    fn is_ray(&mut self, v: &[f64], nc: usize, mr: usize) -> bool {
        let k = self.frames;
        let nd = norm_inf(v);
        if !(nd > 0.0 && nd.is_finite()) {
            return false;
        }
        let mut descent = 0.0;
        for t in 0..k {
            descent -= dot(self.reduced.gc.at(t), &v[t * nc..(t + 1) * nc]) / nd;
        }
        if !(descent > 0.0) {
            return false;
        }
        // `worst` only grows (a NaN leaves it as it is), so once it exceeds
        // the bound the answer is no
        let bound = sqrt(self.settings.tol_infeas) * descent;
        let mut worst = 0.0f64;
        for t in 0..k {
            let dx = &v[t * nc..(t + 1) * nc];
            let ex = self.kkt.vec.ex.at_mut(t);
            ex.fill(0.0);
            self.reduced.add_hessian(t, dx, ex);
            for e in ex.iter_mut() {
                *e /= nd;
            }
            worst = worst.max(norm_inf(ex));
            let em = self.reduced.emat.at(t);
            for r in 0..mr {
                worst = worst.max((dot(&em[r * nc..(r + 1) * nc], dx) / nd).abs());
            }
            if worst > bound {
                return false;
            }
        }
        {
            let rows = rows!(self);
            for t in 0..k {
                rows.apply(t, v, self.res.cv.at_mut(t));
            }
        }
        let mask = self.reduced.mask.window(k);
        for (c, m) in self.res.cv.window(k).iter().zip(mask) {
            if *m != 0.0 {
                worst = worst.max(*c / nd);
            }
        }
        worst <= bound
    }
}
