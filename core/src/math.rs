//! The few libm functions the core uses, in one place.

/// Correctly rounded square root (IEEE 754), the same bits on every target.
#[inline]
pub(crate) fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}
