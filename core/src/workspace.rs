//! The solver and its storage, carved from one caller-provided `f64` slice.

use crate::dims::Dims;
use crate::error::{Error, SolveStatus};
use crate::settings::Settings;

/// Per-frame storage: a slice of `max_frames · stride` values.
pub(crate) struct PerFrame<'w> {
    pub(crate) data: &'w mut [f64],
    pub(crate) stride: usize,
}

impl PerFrame<'_> {
    #[inline]
    pub(crate) fn at(&self, t: usize) -> &[f64] {
        &self.data[t * self.stride..(t + 1) * self.stride]
    }
    #[inline]
    pub(crate) fn at_mut(&mut self, t: usize) -> &mut [f64] {
        &mut self.data[t * self.stride..(t + 1) * self.stride]
    }
    /// The first `frames` frames as one slice.
    #[inline]
    pub(crate) fn window(&self, frames: usize) -> &[f64] {
        &self.data[..frames * self.stride]
    }
    /// The first `frames` frames as one mutable slice.
    #[inline]
    pub(crate) fn window_mut(&mut self, frames: usize) -> &mut [f64] {
        &mut self.data[..frames * self.stride]
    }
}

/// Splits the first `len` values off `rest`.
pub(crate) fn take<'w>(rest: &mut &'w mut [f64], len: usize) -> &'w mut [f64] {
    let (head, tail) = core::mem::take(rest).split_at_mut(len);
    *rest = tail;
    head
}

fn frames<'w>(rest: &mut &'w mut [f64], k: usize, stride: usize) -> PerFrame<'w> {
    PerFrame {
        data: take(rest, k * stride),
        stride,
    }
}

/// Result summary of a solve. Residuals are ∞-norms relative as in clarabel:
/// `r_prim = ‖primal residual‖ / max(1, ‖rhs‖ + ‖x‖ + ‖s‖)`,
/// `r_dual = ‖Hx + c + Aᵀy + Cᵀz‖ / max(1, ‖c‖ + ‖x‖ + ‖(y, z)‖)`, measured on
/// the reduced problem (the uncoupled variables eliminated).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Info {
    /// How the solve ended.
    pub status: SolveStatus,
    /// Interior-point iterations done.
    pub iterations: usize,
    /// Relative primal residual.
    pub r_prim: f64,
    /// Relative dual residual.
    pub r_dual: f64,
    /// Duality gap `sᵀz` (equal to primal − dual objective at a feasible point).
    pub gap: f64,
    /// Primal objective of the original window QP at the returned `x`.
    pub objective: f64,
    /// Relative residual of the last Newton-system solve after iterative
    /// refinement (`‖rhs − K d‖ / ‖rhs‖`), a diagnostic of linear-algebra
    /// accuracy.
    pub kkt_error: f64,
    /// The factorization used.
    pub path: crate::kkt::Path,
}

impl Info {
    /// An `Info` with `status`, no iterations, infinite residuals and a NaN
    /// objective (for a solve that did not run, or a [`crate::WindowSolver`]
    /// that fills in what it knows).
    pub const fn empty(status: SolveStatus) -> Info {
        Info {
            status,
            iterations: 0,
            r_prim: f64::INFINITY,
            r_dual: f64::INFINITY,
            gap: f64::INFINITY,
            objective: f64::NAN,
            kkt_error: 0.0,
            path: crate::kkt::Path::Riccati,
        }
    }
}

/// A structured interior-point solver for window QPs (see the crate docs)
/// living entirely in a borrowed workspace.
///
/// ```
/// # use wmido_core::{Dims, Settings, Solver, WindowQp, SolveStatus};
/// // one frame: min ½(x0² + x1²) s.t. x0 + x1 = 1, 0 <= x <= 1
/// let dims = Dims::new(2, 1, 0, 0, 1, 1, 1).unwrap();
/// let mut ws = vec![0.0; dims.workspace_len()];
/// let mut solver = Solver::new(dims, Settings::default(), &mut ws).unwrap();
/// let qp = WindowQp {
///     frames: 1, hess: &[1.0, 1.0], lin: &[0.0, 0.0],
///     eq_mat: &[1.0, 1.0], eq_rhs: &[1.0], ineq_mat: &[], ineq_rhs: &[],
///     lower: &[0.0, 0.0], upper: &[1.0, 1.0],
///     cpl_prev: &[], cpl_cur: &[], cpl_rhs: &[], x_prev: None,
/// };
/// let info = solver.solve(&qp).unwrap();
/// assert_eq!(info.status, SolveStatus::Solved);
/// assert!((solver.x(0)[0] - 0.5).abs() < 1e-8);
/// ```
pub struct Solver<'w> {
    pub(crate) dims: Dims,
    pub(crate) settings: Settings,
    pub(crate) frames: usize,
    // reduced data
    pub(crate) tmat: PerFrame<'w>,
    pub(crate) ubar: PerFrame<'w>,
    pub(crate) hu: PerFrame<'w>,
    pub(crate) gu: PerFrame<'w>,
    pub(crate) emat: PerFrame<'w>,
    pub(crate) erhs: PerFrame<'w>,
    pub(crate) gmat: PerFrame<'w>,
    pub(crate) hc: PerFrame<'w>,
    pub(crate) gc: PerFrame<'w>,
    pub(crate) omega: PerFrame<'w>,
    pub(crate) rhs: PerFrame<'w>,
    pub(crate) mask: PerFrame<'w>,
    pub(crate) cpe: PerFrame<'w>,
    pub(crate) cpd: PerFrame<'w>,
    pub(crate) konst: PerFrame<'w>,
    // frame vectors (x part then y part in each pair)
    pub(crate) x: PerFrame<'w>,
    pub(crate) y: PerFrame<'w>,
    pub(crate) dx: PerFrame<'w>,
    pub(crate) dy: PerFrame<'w>,
    pub(crate) rd: PerFrame<'w>,
    pub(crate) rp: PerFrame<'w>,
    pub(crate) kx: PerFrame<'w>,
    pub(crate) ky: PerFrame<'w>,
    pub(crate) ex: PerFrame<'w>,
    pub(crate) ey: PerFrame<'w>,
    pub(crate) atz: PerFrame<'w>,
    // row vectors
    pub(crate) s: PerFrame<'w>,
    pub(crate) z: PerFrame<'w>,
    pub(crate) ds: PerFrame<'w>,
    pub(crate) dz: PerFrame<'w>,
    pub(crate) dsa: PerFrame<'w>,
    pub(crate) dza: PerFrame<'w>,
    pub(crate) ri: PerFrame<'w>,
    pub(crate) w: PerFrame<'w>,
    pub(crate) qv: PerFrame<'w>,
    pub(crate) cv: PerFrame<'w>,
    /// Row scales (equilibration): `nu` uncoupled-bound pairs.
    pub(crate) tscale: PerFrame<'w>,
    /// Row scales: `p` general rows, then `mr` reduced equalities.
    pub(crate) gscale: PerFrame<'w>,
    /// 1 on the rows kept in range-space form this iteration.
    pub(crate) aug: PerFrame<'w>,
    /// Per frame: complicating rows and `J` rows this iteration (small integers).
    pub(crate) counts: PerFrame<'w>,
    /// Per `(t, j)`: the diagonal row whose `dz` comes from stationarity, or −1.
    pub(crate) pick: PerFrame<'w>,
    /// Schur path: pivots of the per-variable tridiagonals.
    pub(crate) tri_d: PerFrame<'w>,
    /// Schur path: the final pivots `π̄` of the per-variable eliminations.
    pub(crate) tri_p: PerFrame<'w>,
    /// Schur path: the transformed right-hand sides of the banded solve.
    pub(crate) beta: PerFrame<'w>,
    /// Schur path: multiplier slots of a correction.
    pub(crate) gbuf: PerFrame<'w>,
    /// Schur path: slot of each coupling row of one frame (small integers).
    pub(crate) cslot: &'w mut [f64],
    /// Schur path: frame 0's right-hand sides and `Σ_{R_1} e ν` per variable.
    pub(crate) b0: &'w mut [f64],
    /// Schur path: the window's `ν` packed contiguously.
    pub(crate) packed: PerFrame<'w>,
    /// Schur path: a window vector of coupled variables.
    pub(crate) xtmp: PerFrame<'w>,
    /// Whether the current window has any coupling row.
    pub(crate) couples_any: bool,
    /// Which factorization the current solve uses.
    pub(crate) path: crate::kkt::Path,
    // factor
    pub(crate) lfac: PerFrame<'w>,
    pub(crate) yfac: PerFrame<'w>,
    pub(crate) mfac: PerFrame<'w>,
    // outputs
    pub(crate) xo: PerFrame<'w>,
    pub(crate) yo: PerFrame<'w>,
    pub(crate) zgo: PerFrame<'w>,
    pub(crate) zlo: PerFrame<'w>,
    pub(crate) zhi: PerFrame<'w>,
    pub(crate) zco: PerFrame<'w>,
    // scratch
    pub(crate) pmat: &'w mut [f64],
    pub(crate) jmat: &'w mut [f64],
    pub(crate) vmat: &'w mut [f64],
    pub(crate) umat: &'w mut [f64],
    pub(crate) qr: &'w mut [f64],
    pub(crate) qr_v0: &'w mut [f64],
    pub(crate) qac: &'w mut [f64],
    pub(crate) qb: &'w mut [f64],
    pub(crate) tvec: &'w mut [f64],
    pub(crate) info: Info,
}

impl<'w> Solver<'w> {
    /// Makes a solver for `dims` in `workspace` (at least
    /// [`Dims::workspace_len`] values; the rest is unused). Zeroes the
    /// workspace. No allocation, here or later.
    ///
    /// # Errors
    /// [`Error::WorkspaceTooSmall`], or [`Error::InvalidSettings`] from
    /// [`Settings::validate`].
    pub fn new(dims: Dims, settings: Settings, workspace: &'w mut [f64]) -> Result<Self, Error> {
        settings.validate()?;
        let needed = dims.workspace_len();
        if workspace.len() < needed {
            return Err(Error::WorkspaceTooSmall {
                needed,
                given: workspace.len(),
            });
        }
        let ws = &mut workspace[..needed];
        for v in ws.iter_mut() {
            *v = 0.0;
        }
        let mut rest: &'w mut [f64] = ws;
        let k = dims.max_frames();
        let (n, m, p, q) = (dims.n(), dims.m(), dims.p(), dims.q());
        let nc = dims.coupled_len();
        let nu = dims.uncoupled_len();
        let mr = dims.reduced_m();
        let na = dims.complicating_rows();
        let r = dims.rows();
        let rest = &mut rest;
        let solver = Solver {
            dims,
            settings,
            frames: 0,
            tmat: frames(rest, k, nu * nc),
            ubar: frames(rest, k, nu),
            hu: frames(rest, k, nu),
            gu: frames(rest, k, nu),
            emat: frames(rest, k, mr * nc),
            erhs: frames(rest, k, mr),
            gmat: frames(rest, k, p * nc),
            hc: frames(rest, k, nc),
            gc: frames(rest, k, nc),
            omega: frames(rest, k, nc),
            rhs: frames(rest, k, r),
            mask: frames(rest, k, r),
            cpe: frames(rest, k, q),
            cpd: frames(rest, k, q),
            konst: frames(rest, k, 1),
            x: frames(rest, k, nc),
            y: frames(rest, k, mr),
            dx: frames(rest, k, nc),
            dy: frames(rest, k, dims.slots()),
            rd: frames(rest, k, nc),
            rp: frames(rest, k, mr),
            kx: frames(rest, k, nc),
            ky: frames(rest, k, dims.slots()),
            ex: frames(rest, k, nc),
            ey: frames(rest, k, dims.slots()),
            atz: frames(rest, k, nc),
            s: frames(rest, k, r),
            z: frames(rest, k, r),
            ds: frames(rest, k, r),
            dz: frames(rest, k, r),
            dsa: frames(rest, k, r),
            dza: frames(rest, k, r),
            ri: frames(rest, k, r),
            w: frames(rest, k, r),
            qv: frames(rest, k, r),
            cv: frames(rest, k, r),
            aug: frames(rest, k, r),
            tscale: frames(rest, k, nu),
            gscale: frames(rest, k, p + mr),
            counts: frames(rest, k, 2),
            pick: frames(rest, k, nc),
            tri_d: frames(rest, k, nc),
            tri_p: frames(rest, k, nc),
            beta: frames(rest, k, nc),
            gbuf: frames(rest, k, dims.slots()),
            packed: frames(rest, k, na),
            xtmp: frames(rest, k, nc),
            couples_any: false,
            path: crate::kkt::Path::Riccati,
            lfac: frames(rest, k, nc * nc),
            yfac: frames(rest, k, nc * na),
            mfac: frames(rest, k, na * na),
            xo: frames(rest, k, n),
            yo: frames(rest, k, m),
            zgo: frames(rest, k, p),
            zlo: frames(rest, k, n),
            zhi: frames(rest, k, n),
            zco: frames(rest, k, q),
            pmat: take(rest, nc * nc),
            jmat: take(rest, nc * nc),
            vmat: take(rest, na * nc),
            umat: take(rest, na * nc),
            qr: take(rest, m * nu),
            qr_v0: take(rest, nu),
            qac: take(rest, m * nc),
            qb: take(rest, m),
            tvec: take(rest, nc + na),
            cslot: take(rest, q),
            b0: take(rest, 2 * nc),
            info: Info::empty(SolveStatus::InvalidInput),
        };
        debug_assert!(rest.is_empty());
        Ok(solver)
    }

    /// The dimensions the solver was made for.
    pub fn dims(&self) -> &Dims {
        &self.dims
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Replaces the settings.
    ///
    /// # Errors
    /// [`Error::InvalidSettings`] from [`Settings::validate`]; the old
    /// settings stay.
    pub fn set_settings(&mut self, settings: Settings) -> Result<(), Error> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// Summary of the last solve.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// Frames in the last solved window.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Primal solution of frame `t` (length `n`).
    ///
    /// # Panics
    /// If `t >= max_frames`.
    pub fn x(&self, t: usize) -> &[f64] {
        self.xo.at(t)
    }
    /// Equality multipliers of frame `t` (length `m`); the Lagrangian is
    /// `f + yᵀ(Ax − b) + z_Gᵀ(Gx − h) + z_loᵀ(lo − x) + z_hiᵀ(x − hi) + z_cᵀ(coupling − f)`.
    ///
    /// # Panics
    /// If `t >= max_frames`.
    pub fn y(&self, t: usize) -> &[f64] {
        self.yo.at(t)
    }
    /// Inequality multipliers of frame `t` (length `p`, `>= 0`).
    ///
    /// # Panics
    /// If `t >= max_frames`.
    pub fn z_ineq(&self, t: usize) -> &[f64] {
        self.zgo.at(t)
    }
    /// Lower-bound multipliers of frame `t` (length `n`, `>= 0`).
    ///
    /// # Panics
    /// If `t >= max_frames`.
    pub fn z_lower(&self, t: usize) -> &[f64] {
        self.zlo.at(t)
    }
    /// Upper-bound multipliers of frame `t` (length `n`, `>= 0`).
    ///
    /// # Panics
    /// If `t >= max_frames`.
    pub fn z_upper(&self, t: usize) -> &[f64] {
        self.zhi.at(t)
    }
    /// Coupling-row multipliers of frame `t` (length `q`, `>= 0`).
    ///
    /// # Panics
    /// If `t >= max_frames`.
    pub fn z_coupling(&self, t: usize) -> &[f64] {
        self.zco.at(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn carve_uses_exactly_the_declared_length() {
        for (n, m, p, q, c0, nc, k) in [
            (95, 30, 6, 148, 21, 74, 10),
            (4, 3, 1, 2, 2, 2, 5),
            (3, 3, 0, 0, 0, 0, 1),
            (7, 5, 2, 6, 1, 3, 3),
        ] {
            let dims = Dims::new(n, m, p, q, c0, nc, k).unwrap();
            let mut ws = vec![0.0; dims.workspace_len()];
            let s = Solver::new(dims, Settings::default(), &mut ws);
            assert!(s.is_ok());
            let mut small = vec![0.0; dims.workspace_len() - 1];
            assert!(matches!(
                Solver::new(dims, Settings::default(), &mut small),
                Err(Error::WorkspaceTooSmall { .. })
            ));
        }
    }
}
