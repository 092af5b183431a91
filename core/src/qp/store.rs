//! Out-of-core storage of a long window: for a window too long for its
//! bulk to stay in memory (EID over a whole recording), the caller provides
//! a [`WindowStore`], an array of `f64` outside the workspace. It holds:
//!
//! * the Riccati factors, from address 0 ([`crate::Dims::factor_store_len`]
//!   values): the workspace keeps those of [`RESIDENT`] frames only. The
//!   sweep writes frame `t`'s record (`L_t`, `X_{t−1}`, `L_M,t`) once per
//!   factorization, in frame order, and reads it back before frame `t`'s
//!   step of each sweep of each solve (forward, then backward);
//! * after them, where the caller puts them, the window QP's per-frame
//!   records ([`crate::WindowQp::stored`]), read once by the reduction and
//!   once by the recovery.
//!
//! Sequential access, which a file serves well. The values go out and come
//! back bit for bit, so a solve with a store gives the same bits as one
//! without (with the active-set method and the Schur backend off: neither
//! runs with a store, [`crate::Dims::with_window_store`]).

/// Frames of factors the workspace holds with a store: the frame being
/// factored or solved, and the next frame's `X_t` while it is formed.
pub(crate) const RESIDENT: usize = 2;

/// A caller's array of `f64` outside the workspace, addressed from 0, of
/// at least [`crate::Dims::factor_store_len`] values (and the window
/// records the caller puts after them). What was written at an address
/// must read back unchanged.
pub trait WindowStore {
    /// Copies `data` to addresses `at .. at + data.len()`.
    ///
    /// # Errors
    /// [`StoreError`] when the values cannot be kept (the solve then ends
    /// [`crate::SolveStatus::NumericalError`]; the store says why).
    fn write(&mut self, at: usize, data: &[f64]) -> Result<(), StoreError>;
    /// Copies addresses `at .. at + out.len()` into `out`.
    ///
    /// # Errors
    /// [`StoreError`] when they cannot be read back.
    fn read(&mut self, at: usize, out: &mut [f64]) -> Result<(), StoreError>;
}

/// A [`WindowStore`] failed; the store keeps the reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StoreError;

/// A store in memory: a caller's slice (for tests, and for a target whose
/// long windows fit a second memory, such as external RAM).
pub struct SliceStore<'s>(pub &'s mut [f64]);

impl WindowStore for SliceStore<'_> {
    fn write(&mut self, at: usize, data: &[f64]) -> Result<(), StoreError> {
        let to = self.0.get_mut(at..at + data.len()).ok_or(StoreError)?;
        to.copy_from_slice(data);
        Ok(())
    }
    fn read(&mut self, at: usize, out: &mut [f64]) -> Result<(), StoreError> {
        let from = self.0.get(at..at + out.len()).ok_or(StoreError)?;
        out.copy_from_slice(from);
        Ok(())
    }
}

/// A store (or none: everything stays in the workspace and the window's
/// slices).
pub(crate) type Store<'a, 's> = Option<&'a mut (dyn WindowStore + 's)>;
