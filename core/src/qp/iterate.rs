//! The interior-point iterate of the reduced window QP, its residuals and
//! its step, per frame: `x` and `dx` over the `nc` coupled variables, `y`
//! over the `mr` reduced equalities, `s`, `z` and their steps over the `R`
//! inequality rows (`rows.rs`).

use super::layout::storage;

storage! {
    /// The primal–dual point `(x, y, s, z)`, `s, z > 0` on the rows that exist.
    pub(crate) struct Iterate<'w> |s| {
        x: frames(s.nc),
        y: frames(s.mr),
        s: frames(s.r),
        z: frames(s.r),
    }
}

storage! {
    /// Residuals of the current iterate and row scratch.
    pub(crate) struct Residuals<'w> |s| {
        /// Dual residual `H̃x + g̃ + Eᵀy + Cᵀz`, `nc`.
        rd: frames(s.nc),
        /// Equality residual `E x − e`, `mr`.
        rp: frames(s.mr),
        /// Inequality residual `C x + s − h`, `R`.
        ri: frames(s.r),
        /// `Eᵀy + Cᵀz`, `nc`.
        atz: frames(s.nc),
        /// Row vectors: `q = (z∘r_i − r_c)/s` of the Newton step, and `C v`.
        qv: frames(s.r),
        cv: frames(s.r),
    }
}

storage! {
    /// The step of `s` and `z`, and what the corrector keeps of the
    /// predictor's: `Δs_aff ∘ Δz_aff`, its second-order term.
    pub(crate) struct Direction<'w> |s| {
        ds: frames(s.r),
        dz: frames(s.r),
        aff: frames(s.r),
    }
}
