//! Building the window QP of a run of waiting frames: the criterion's costs,
//! the equations of motion, the GH rows, the bounds and the activation rate
//! rows, per frame, into buffers sized for the marcher's capacity.

use super::activation::ActivationDynamics;
use super::criterion::{trapezoid_weight, Criterion};
use super::glenoid::{gh_rows, GH_ROWS};
use super::model::{Model, MuscleDims};
use super::queue::Stored;
use crate::qp::layout::storage;
use crate::qp::{Dims, Error, FrameQp, WindowQp};

/// The window-QP dimensions of a muscle problem: variables `[λ; a]` (the
/// reactions `λ` free but for `d.nonnegative` lower bounds,
/// [`Dims::with_uncoupled_bounds`]), the equations of motion, the GH rows
/// (when `gh`), two rate rows per bundle when `rate_rows` (a method with
/// activation dynamics; none without, so that SO, EID and WMIDO without
/// them need no storage for rows they never use), the activations coupled;
/// windows of up to `capacity` frames.
pub const fn window_dims(
    d: &MuscleDims,
    gh: bool,
    rate_rows: bool,
    capacity: usize,
) -> Result<Dims, Error> {
    match Dims::new(
        d.n(),
        d.equations,
        if gh { GH_ROWS } else { 0 },
        if rate_rows { 2 * d.bundles } else { 0 },
        d.reactions,
        d.bundles,
        capacity,
    ) {
        Ok(dims) => dims.with_uncoupled_bounds(d.nonnegative),
        Err(e) => Err(e),
    }
}

storage! {
    /// The window QP's data, frame-major as [`WindowQp`] lays it out, for
    /// the marcher's capacity; all but the equations of motion, which the
    /// QP reads where the frame queue holds them (`queue.rs`). With a
    /// window store the data go there, and these hold the frame being
    /// built (`staged`).
    pub(crate) struct WindowBuffers<'w> |s| {
        hess: staged(s.n),
        lin: staged(s.n),
        ineq_mat: staged(s.p * s.n),
        ineq_rhs: staged(s.p),
        lower: staged(s.n),
        upper: staged(s.n),
        cpl_prev: staged(s.q),
        cpl_cur: staged(s.q),
        cpl_rhs: staged(s.q),
        /// Trapezoid weight of each frame, s.
        dt_weight: frames(1),
        /// Activations of the frame before the window, `na`.
        x_prev: reals(s.nc),
    }
}

/// What the frames of a window are built with.
pub(crate) struct Recipe<'a, 'm> {
    pub(crate) model: &'a Model<'m>,
    pub(crate) criterion: Criterion,
    /// The method's activation dynamics.
    pub(crate) ad: Option<ActivationDynamics>,
    /// Whether frame 0's rate rows use the frame before the window.
    pub(crate) use_prev: bool,
    /// Per-bundle activation bounds `(lower, upper)`; `[0, 1]` when absent.
    pub(crate) bounds: Option<(&'m [f64], &'m [f64])>,
    /// Bundle columns without rate rows (actuators' controls).
    pub(crate) rate_free: core::ops::Range<usize>,
}

impl WindowBuffers<'_> {
    /// The window QP of frames `start .. start + frames`, with `x_prev`
    /// when `with_prev`, and the equations of motion `(eq_mat, eq_rhs)` of
    /// the same frames; or, `stored`, the window whose records are in the
    /// solver's store from that address on (every slice empty).
    pub(crate) fn qp<'a>(
        &'a self,
        start: usize,
        frames: usize,
        with_prev: bool,
        (eq_mat, eq_rhs): (&'a [f64], &'a [f64]),
        stored: Option<usize>,
    ) -> WindowQp<'a> {
        let x_prev = if with_prev {
            Some(&self.x_prev[..])
        } else {
            None
        };
        if let Some(at) = stored {
            return WindowQp::in_store(frames, x_prev, at);
        }
        WindowQp {
            frames,
            hess: self.hess.frames(start, frames),
            lin: self.lin.frames(start, frames),
            eq_mat,
            eq_rhs,
            ineq_mat: self.ineq_mat.frames(start, frames),
            ineq_rhs: self.ineq_rhs.frames(start, frames),
            lower: self.lower.frames(start, frames),
            upper: self.upper.frames(start, frames),
            cpl_prev: self.cpl_prev.frames(start, frames),
            cpl_cur: self.cpl_cur.frames(start, frames),
            cpl_rhs: self.cpl_rhs.frames(start, frames),
            x_prev,
            stored: None,
        }
    }

    /// The staged frame ([`WindowBuffers::build_frame`] with `staged`),
    /// without its equations of motion (empty), for a window store.
    pub(crate) fn staged(&self) -> FrameQp<'_> {
        FrameQp {
            eq_mat: &[],
            eq_rhs: &[],
            ineq_mat: self.ineq_mat.at(0),
            ineq_rhs: self.ineq_rhs.at(0),
            hess: self.hess.at(0),
            lin: self.lin.at(0),
            lower: self.lower.at(0),
            upper: self.upper.at(0),
            cpl_prev: self.cpl_prev.at(0),
            cpl_cur: self.cpl_cur.at(0),
            cpl_rhs: self.cpl_rhs.at(0),
        }
    }

    /// Builds window frame `i` from the stored frame `f` with its
    /// neighbours' time stamps `prev` and `next` (None at a recording's
    /// ends). `obj_scale` is the recording's objective scale, set by its
    /// first frame. `staged`: into the one staged frame, for a window
    /// store ([`WindowBuffers::staged`]).
    pub(crate) fn build_frame(
        &mut self,
        i: usize,
        f: &Stored<'_>,
        (prev, next): (Option<f64>, Option<f64>),
        recipe: &Recipe<'_, '_>,
        obj_scale: &mut Option<f64>,
        staged: bool,
    ) {
        let w = trapezoid_weight(prev, f.time, next);
        self.dt_weight.at_mut(i)[0] = w;
        let b = if staged { 0 } else { i };
        self.costs(b, f, w, recipe, obj_scale);
        if let Some(gh) = recipe.model.gh {
            let rows = self.ineq_mat.at_mut(b);
            rows.fill(0.0);
            let n = recipe.model.dims.n();
            gh_rows(&gh, &f.glenoid, n, rows, self.ineq_rhs.at_mut(b));
        }
        self.bounds(b, recipe.model, recipe.bounds);
        self.rate_rows(i, b, f.time, prev, recipe);
    }

    /// The criterion's terms of the frame in buffer `i` (none on the reactions), scaled so
    /// that the recording's first frame has terms of size ~1: the solver's
    /// gap tolerance is absolute below 1, and J2 (m³·s) is ~1e-7 per frame
    /// in SI units. The same scale for the whole recording; costs are
    /// reported unscaled.
    fn costs(
        &mut self,
        i: usize,
        f: &Stored<'_>,
        dt_weight: f64,
        recipe: &Recipe<'_, '_>,
        obj_scale: &mut Option<f64>,
    ) {
        let nr = recipe.model.dims.reactions;
        let (h, l) = (self.hess.at_mut(i), self.lin.at_mut(i));
        h[..nr].fill(0.0);
        l[..nr].fill(0.0);
        recipe.criterion.frame_terms(
            recipe.model,
            f.active_force,
            dt_weight,
            &mut h[nr..],
            &mut l[nr..],
        );
        let scale = *obj_scale.get_or_insert_with(|| {
            let size: f64 = h[nr..]
                .iter()
                .zip(&l[nr..])
                .map(|(a, b)| 0.5 * a.abs() + b.abs())
                .sum();
            if size > 0.0 && size.is_finite() {
                1.0 / size
            } else {
                1.0
            }
        });
        for v in h[nr..].iter_mut().chain(l[nr..].iter_mut()) {
            *v *= scale;
        }
    }

    /// Bounds of the frame in buffer `i`: free reactions except the non-negative contact
    /// forces, activations in `bounds` (`[0, 1]` when absent).
    fn bounds(&mut self, i: usize, model: &Model<'_>, bounds: Option<(&[f64], &[f64])>) {
        let nr = model.dims.reactions;
        let (lo, hi) = (self.lower.at_mut(i), self.upper.at_mut(i));
        lo[..nr].fill(f64::NEG_INFINITY);
        hi[..nr].fill(f64::INFINITY);
        for &j in model.nonnegative {
            lo[j] = 0.0;
        }
        match bounds {
            Some((l, u)) => {
                lo[nr..].copy_from_slice(l);
                hi[nr..].copy_from_slice(u);
            }
            None => {
                lo[nr..].fill(0.0);
                hi[nr..].fill(1.0);
            }
        }
    }

    /// The activation rate rows of window frame `i` at `time` (Eq. 4–6)
    /// into buffer `buf`, absent without activation dynamics, without a
    /// previous frame, or for the window's first frame when the frame
    /// before it is not used.
    fn rate_rows(
        &mut self,
        i: usize,
        buf: usize,
        time: f64,
        prev: Option<f64>,
        recipe: &Recipe<'_, '_>,
    ) {
        let na = recipe.model.dims.bundles;
        let (ce, cd, cf) = (
            self.cpl_prev.at_mut(buf),
            self.cpl_cur.at_mut(buf),
            self.cpl_rhs.at_mut(buf),
        );
        match (recipe.ad, prev) {
            (Some(ad), Some(pt)) if i > 0 || recipe.use_prev => {
                let [up, down] = ad.rate_rows(time - pt);
                for b in 0..na {
                    if recipe.rate_free.contains(&b) {
                        // an inactive row, as without a previous frame
                        (ce[b], cd[b], cf[b]) = (0.0, 0.0, f64::INFINITY);
                        (ce[na + b], cd[na + b], cf[na + b]) = (0.0, 0.0, f64::INFINITY);
                    } else {
                        (ce[b], cd[b], cf[b]) = up;
                        (ce[na + b], cd[na + b], cf[na + b]) = down;
                    }
                }
            }
            _ => {
                ce.fill(0.0);
                cd.fill(0.0);
                cf.fill(f64::INFINITY);
            }
        }
    }
}
