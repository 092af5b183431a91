//! How frames are grouped into windows: SO, MSO, EID and WMIDO, and
//! whether activation dynamics couple the frames.

use super::activation::ActivationDynamics;
use crate::qp::Error;

/// How frames are grouped into windows, and whether activation dynamics
/// couple them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Method {
    /// Window length `k >= 1`, frames.
    pub window: usize,
    /// Frames kept per window `l`, `1 <= l <= k`.
    pub step: usize,
    /// Activation dynamics (rate rows between consecutive frames), or none.
    pub activation_dynamics: Option<ActivationDynamics>,
}

impl Method {
    /// Static optimization: frame by frame, no coupling.
    pub const fn so() -> Method {
        Method {
            window: 1,
            step: 1,
            activation_dynamics: None,
        }
    }
    /// Modified SO: frame by frame with activation dynamics.
    pub const fn mso(ad: ActivationDynamics) -> Method {
        Method {
            window: 1,
            step: 1,
            activation_dynamics: Some(ad),
        }
    }
    /// WMIDO with window `k` and step `l`.
    pub const fn wmido(k: usize, l: usize, ad: Option<ActivationDynamics>) -> Method {
        Method {
            window: k,
            step: l,
            activation_dynamics: ad,
        }
    }
    /// EID over a recording of `n` frames: one window.
    pub const fn eid(n: usize, ad: Option<ActivationDynamics>) -> Method {
        Method {
            window: n,
            step: n,
            activation_dynamics: ad,
        }
    }

    /// Checks `1 <= step <= window <= capacity` and the time constants.
    ///
    /// # Errors
    /// [`Error::InvalidMethod`] naming the problem.
    pub fn check(&self, capacity: usize) -> Result<(), Error> {
        if self.window == 0 {
            return Err(Error::InvalidMethod {
                field: "window must be >= 1",
            });
        }
        if self.step == 0 {
            return Err(Error::InvalidMethod {
                field: "step must be >= 1",
            });
        }
        if self.step > self.window {
            return Err(Error::InvalidMethod {
                field: "step must not exceed the window",
            });
        }
        if self.window > capacity {
            return Err(Error::InvalidMethod {
                field: "window exceeds the marcher's capacity",
            });
        }
        if self.activation_dynamics.is_some_and(|ad| !ad.is_valid()) {
            return Err(Error::InvalidMethod {
                field: "time constants must satisfy 0 < tau_act <= tau_deact",
            });
        }
        Ok(())
    }
}
