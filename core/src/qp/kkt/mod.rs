//! The Newton (KKT) system of the reduced window QP, its right-hand sides,
//! iterative refinement, and the choice between its two backends.
//!
//! Per frame the unknowns are the step `dx_t` of the coupled variables and
//! the multipliers `ν_t` of the frame's *complicating rows* `J_t`: the
//! reduced equalities `E_t`, the dense inequality rows (general rows,
//! uncoupled-variable bounds) and the coupling rows whose barrier weight
//! dominates (at most one per variable). The other rows (bounds of `x_t`,
//! weak coupling rows) are diagonal and enter `Φ` through their weights
//! `w = z/s`:
//!
//! ```text
//! [ Φ  Jᵀ ] [dx]   [r_x]      Φ: block-tridiagonal over frames, diagonal
//! [ J  −D ] [ν ] = [r_ν]      off-diagonal blocks Ω_t; D = 0 on equalities,
//!                             s/z on inequality rows.
//! ```
//!
//! Keeping the dense and the strong rows in range-space form (with `−s/z`,
//! which tends to 0 for active rows) instead of adding `w c cᵀ` (which grows
//! without bound) keeps the factorization accurate to the end: eliminating
//! a strong coupling row between frames would cancel `d²w − (edw)²/(e²w+a)`
//! catastrophically. It also gives their `dz = ν` without cancellation.
//!
//! Two backends factor the system: `riccati.rs`, a forward sweep over the
//! frames for any window, and `schur.rs`, a dual Schur complement for short
//! windows with a diagonal reduced Hessian; `system.rs` holds what both read
//! and the barrier weights. Only one runs per solve, so they share their
//! large factor blocks: the Riccati backend owns them and lends them to the
//! Schur backend for the solves that use it; the active-set method
//! (`active_set.rs`), which runs before them, borrows `L_M`'s block and
//! the Riccati backend's one-frame scratch.

mod riccati;
mod schur;
mod system;

use self::riccati::Riccati;
use self::schur::Schur;
pub use self::system::KktBackend;
pub(crate) use self::system::{KktData, KktError, Weights, NO_PICK};
use super::active_set::ActiveSet;
use super::layout::{storage, Lens, PerFrame, Rest, Sizes};
use super::rows::Coef;
use super::settings::Factorization;
use super::store::WindowStore;
use crate::linalg::{axpy, dot, norm_inf};

storage! {
    /// Right-hand side, solution and refinement correction of the Newton
    /// system: `x` parts over the coupled variables (`nc`), `y` parts over a
    /// frame's multiplier slots ([`Dims::slots`]).
    pub(crate) struct Vectors<'w> |s| {
        kx: frames(s.nc),
        ky: frames(s.slots),
        dx: frames(s.nc),
        dy: frames(s.slots),
        ex: frames(s.nc),
        ey: frames(s.slots),
    }
}

/// The Newton system: weights, vectors and the two backends.
pub(crate) struct Kkt<'w> {
    pub(crate) weights: Weights<'w>,
    pub(crate) vec: Vectors<'w>,
    riccati: Riccati<'w>,
    schur: Schur<'w>,
    /// The backend of the current solve.
    pub(crate) backend: KktBackend,
    /// Whether the current window has any coupling row.
    couples_any: bool,
    /// Whether the Schur backend's `J` blocks hold the current window's
    /// (reset by [`Kkt::choose`], once per solve).
    j_ready: bool,
    /// The caller's store of the Riccati factors
    /// ([`crate::Dims::with_window_store`]).
    pub(crate) store: Option<&'w mut dyn WindowStore>,
}

impl<'w> Kkt<'w> {
    /// Cuts the Newton system's storage from `rest`.
    pub(crate) fn carve(rest: &mut Rest<'w>, s: &Sizes) -> Self {
        Kkt {
            weights: Weights::carve(rest, s),
            vec: Vectors::carve(rest, s),
            riccati: Riccati::carve(rest, s),
            schur: Schur::carve(rest, &s.all_factors()),
            backend: KktBackend::Riccati,
            couples_any: false,
            j_ready: false,
            store: None,
        }
    }

    /// Chooses the backend for the window (`kd` after the reduction) and
    /// hands it the factor storage.
    pub(crate) fn choose(&mut self, kd: &KktData<'_>, factorization: Factorization) -> KktBackend {
        let oc = kd.dims.coupling_rows().start;
        self.couples_any =
            (0..kd.frames).any(|t| kd.red.mask.at(t)[oc..].iter().any(|m| *m != 0.0));
        let (applies, cheaper) = Schur::fits(kd, self.couples_any);
        let backend = factorization.choose(applies, cheaper);
        self.j_ready = false;
        // `Weights::update` leaves the coupling block of a frame without
        // coupling rows alone: it must be 0 from here
        self.weights.w.window_mut(kd.frames).fill(0.0);
        self.weights.aug.window_mut(kd.frames).fill(0.0);
        if backend != self.backend {
            match backend {
                KktBackend::Schur => self.schur.borrow_from(&mut self.riccati),
                KktBackend::Riccati => self.schur.give_back(&mut self.riccati),
            }
            self.backend = backend;
        }
        backend
    }
}

impl<'w> Kkt<'w> {
    /// Lends the factor block `L_M` (the Schur backend's `M` while it
    /// holds it) and the Riccati backend's one-frame scratch `V` to the
    /// active-set method, as its `mats` and `cmat`: their contents are dead
    /// between solves.
    pub(crate) fn lend(&mut self, to: &mut ActiveSet<'w>) {
        let lm = self.lm_block();
        // a lent block is cut into frames with the borrower's stride
        debug_assert_eq!(to.mats.stride, lm.stride);
        to.mats.data = core::mem::take(&mut lm.data);
        to.cmat.data = core::mem::take(&mut self.riccati.v);
    }

    /// Takes the blocks of [`Kkt::lend`] back.
    pub(crate) fn take_back(&mut self, from: &mut ActiveSet<'w>) {
        self.lm_block().data = core::mem::take(&mut from.mats.data);
        self.riccati.v = core::mem::take(&mut from.cmat.data);
    }

    /// The block `L_M`, from the backend holding it.
    fn lm_block(&mut self) -> &mut PerFrame<'w> {
        match self.backend {
            KktBackend::Riccati => &mut self.riccati.lm,
            KktBackend::Schur => &mut self.schur.m,
        }
    }
}

impl Kkt<'_> {
    /// Storage the Newton system takes.
    pub(crate) const fn lens(s: &Sizes) -> Lens {
        Weights::lens(s)
            .add(Vectors::lens(s))
            .add(Riccati::lens(s))
            .add(Schur::lens(&s.all_factors()))
    }

    /// Sets the weights for the current iterate ([`Weights::update`]).
    pub(crate) fn update_weights(&mut self, kd: &KktData<'_>) {
        self.weights.update(kd, self.backend);
    }

    /// Factors the Newton system for the current iterate.
    pub(crate) fn factor(&mut self, kd: &KktData<'_>) -> Result<(), KktError> {
        match self.backend {
            KktBackend::Riccati => {
                self.riccati
                    .factor(kd, &self.weights, self.store.as_deref_mut())
            }
            KktBackend::Schur => {
                self.schur
                    .factor(kd, &self.weights, self.couples_any, &mut self.j_ready)
            }
        }
    }

    /// Solves the factored system (the backend's factorization) in place on
    /// one pair of buffers.
    fn tri_solve(&mut self, kd: &KktData<'_>, which: Buffers) -> Result<(), KktError> {
        let v = &mut self.vec;
        let (bx, by) = match which {
            Buffers::Step => (&mut v.dx, &mut v.dy),
            Buffers::Correction => (&mut v.ex, &mut v.ey),
        };
        let (sx, sy) = (bx.stride, by.stride);
        match self.backend {
            KktBackend::Schur => {
                self.schur
                    .solve(kd, &self.weights, self.couples_any, bx.data, by.data, sy);
                Ok(())
            }
            KktBackend::Riccati => self.riccati.solve(
                kd,
                &self.weights,
                bx.data,
                by.data,
                sx,
                sy,
                self.store.as_deref_mut(),
            ),
        }
    }

    /// `(ex, ey) = (kx, ky) − K (dx, dy)` with the unregularized operator.
    fn residual(&mut self, kd: &KktData<'_>, cv: &mut PerFrame<'_>) {
        let d = kd.dims;
        let k = kd.frames;
        let (nc, mr) = (d.coupled_len(), d.reduced_m());
        {
            let rows = kd.rows(&self.weights.aug);
            for t in 0..k {
                rows.apply(t, self.vec.dx.window(k), cv.at_mut(t));
            }
        }
        let w = self.weights.w.window(k);
        for (c, wi) in cv.window_mut(k).iter_mut().zip(w) {
            *c *= *wi;
        }
        self.vec.ex.window_mut(k).fill(0.0);
        {
            let rows = kd.rows(&self.weights.aug);
            rows.apply_t(k, cv.window(k), self.vec.ex.window_mut(k));
        }
        let ex_all = core::mem::take(&mut self.vec.ex.data);
        for t in 0..k {
            let rows = kd.rows(&self.weights.aug);
            let (v, nu_t) = (self.vec.dx.at(t), self.vec.dy.at(t));
            let (before, cur) = ex_all.split_at_mut(t * nc);
            let ex = &mut cur[..nc];
            kd.red.add_hessian(t, v, ex);
            let em = kd.red.emat.at(t);
            let ey = self.vec.ey.at_mut(t);
            for rr in 0..mr {
                let er = &em[rr * nc..(rr + 1) * nc];
                if nu_t[rr] != 0.0 {
                    axpy(nu_t[rr], er, ex);
                }
                ey[rr] = dot(er, v);
            }
            let (s, z) = (kd.s.at(t), kd.z.at(t));
            let mut na = mr;
            for row in rows.complicating(t) {
                let nv = nu_t[na];
                let cx = match rows.coef(t, row) {
                    Coef::Dense(vec, sign) => {
                        if nv != 0.0 {
                            axpy(sign * nv, vec, ex);
                        }
                        sign * dot(vec, v)
                    }
                    Coef::Coupling { j, e, d } => {
                        ex[j] += d * nv;
                        let mut cx = d * v[j];
                        if t > 0 {
                            before[(t - 1) * nc + j] += e * nv;
                            cx += e * self.vec.dx.at(t - 1)[j];
                        }
                        cx
                    }
                };
                ey[na] = cx - s[row] / z[row] * nv;
                na += 1;
            }
            let ky = self.vec.ky.at(t);
            for c in 0..na {
                ey[c] = ky[c] - ey[c];
            }
            ey[na..].fill(0.0);
        }
        for (e, kx) in ex_all[..k * nc].iter_mut().zip(self.vec.kx.window(k)) {
            *e = *kx - *e;
        }
        self.vec.ex.data = ex_all;
    }

    /// Solves `K (dx, ν) = (kx, ky)` (`vec`) with the current factorization and
    /// iterative refinement: at most `refine_steps` steps, taken while the
    /// residual exceeds `1e-13·‖(kx, ky)‖` and each step reduces it. Returns
    /// the relative residual of the result (`Info::kkt_error`), or the
    /// window store's failure.
    ///
    /// Near a degenerate vertex (more active rows on a frame than it has
    /// variables) the regularized factorization is a poor inverse and one
    /// or two steps leave the equality rows visibly off; the step count is
    /// a ceiling, not a fixed cost (well-conditioned solves stop at zero).
    pub(crate) fn solve(
        &mut self,
        kd: &KktData<'_>,
        cv: &mut PerFrame<'_>,
        refine_steps: usize,
    ) -> Result<f64, KktError> {
        let k = kd.frames;
        let v = &mut self.vec;
        v.dx.window_mut(k).copy_from_slice(v.kx.window(k));
        v.dy.window_mut(k).copy_from_slice(v.ky.window(k));
        self.tri_solve(kd, Buffers::Step)?;
        let scale = norm_inf(self.vec.kx.window(k))
            .max(norm_inf(self.vec.ky.window(k)))
            .max(f64::MIN_POSITIVE);
        let mut res = f64::INFINITY;
        for step in 0..=refine_steps {
            self.residual(kd, cv);
            let new = norm_inf(self.vec.ex.window(k)).max(norm_inf(self.vec.ey.window(k)));
            let stalled = !(new < res);
            res = new;
            if step == refine_steps || !(res > 1e-13 * scale) || stalled {
                break;
            }
            self.tri_solve(kd, Buffers::Correction)?;
            axpy(1.0, self.vec.ex.window(k), self.vec.dx.window_mut(k));
            axpy(1.0, self.vec.ey.window(k), self.vec.dy.window_mut(k));
        }
        Ok(res / scale)
    }
}

/// Which buffer pair [`Kkt::tri_solve`] works on.
#[derive(Clone, Copy)]
enum Buffers {
    Step,
    Correction,
}
