//! How the solver's storage is cut from the caller's two slices: one `f64`
//! slice and one `u32` slice (counts, row indices, slots).
//!
//! Every storage group of the solver is declared once with [`storage!`]: the
//! declaration gives the struct, a `const fn lens` that counts what it takes
//! and a `carve` that cuts exactly that, in the same order, from the slices.
//! [`crate::Dims::workspace_len`] and [`crate::Dims::index_len`] add up the
//! counts, so a firmware can size `static` arrays with them and the sizes
//! cannot drift from what [`crate::Solver::new`] carves.

use super::dims::Dims;

/// Per-frame storage: `max_frames` blocks of `stride` values, frame `t` at
/// `t·stride .. (t + 1)·stride`.
pub(crate) struct PerFrame<'w, T = f64> {
    pub(crate) data: &'w mut [T],
    pub(crate) stride: usize,
}

impl<T> PerFrame<'_, T> {
    /// Frame `t`'s block.
    #[inline]
    pub(crate) fn at(&self, t: usize) -> &[T] {
        &self.data[t * self.stride..(t + 1) * self.stride]
    }
    /// Frame `t`'s block, mutable.
    #[inline]
    pub(crate) fn at_mut(&mut self, t: usize) -> &mut [T] {
        &mut self.data[t * self.stride..(t + 1) * self.stride]
    }
    /// Frames `t − 1` and `t` (`t >= 1`), both mutable.
    #[inline]
    pub(crate) fn pair_mut(&mut self, t: usize) -> (&mut [T], &mut [T]) {
        let (before, from) = self.data.split_at_mut(t * self.stride);
        (
            &mut before[(t - 1) * self.stride..],
            &mut from[..self.stride],
        )
    }
    /// Frames `start .. start + count` as one slice.
    #[inline]
    pub(crate) fn frames(&self, start: usize, count: usize) -> &[T] {
        &self.data[start * self.stride..(start + count) * self.stride]
    }
    /// The first `frames` frames as one slice.
    #[inline]
    pub(crate) fn window(&self, frames: usize) -> &[T] {
        &self.data[..frames * self.stride]
    }
    /// The first `frames` frames as one mutable slice.
    #[inline]
    pub(crate) fn window_mut(&mut self, frames: usize) -> &mut [T] {
        &mut self.data[..frames * self.stride]
    }
}

/// The sizes every storage group is expressed in (all counts).
#[derive(Clone, Copy)]
pub(crate) struct Sizes {
    /// Window capacity, frames.
    pub(crate) k: usize,
    /// Variables, equality rows, general rows, coupling rows per frame.
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) p: usize,
    pub(crate) q: usize,
    /// Coupled and uncoupled variables, reduced equalities.
    pub(crate) nc: usize,
    pub(crate) nu: usize,
    pub(crate) mr: usize,
    /// Most rows of an active-set block: the reduced equalities, the general
    /// rows, one bound per uncoupled variable (no more than
    /// [`Dims::uncoupled_bounds`] exist) and, with coupling rows, one per
    /// coupled variable; at most `na`.
    pub(crate) block: usize,
    /// Most complicating rows of a frame ([`Dims::complicating_rows`]).
    pub(crate) na: usize,
    /// Inequality rows of the reduced problem ([`Dims::rows`]).
    pub(crate) r: usize,
    /// Multiplier slots of a frame ([`Dims::slots`]).
    pub(crate) slots: usize,
    /// Whether there is a window store ([`Dims::with_window_store`]).
    pub(crate) store: bool,
    /// A frame's record of window-QP data in the store
    /// ([`Dims::qp_record_len`]); 0 without a store, where no buffer for
    /// one is needed.
    pub(crate) qp_record: usize,
}

impl Sizes {
    /// The sizes of `d`.
    pub(crate) const fn of(d: &Dims) -> Sizes {
        Sizes {
            k: d.max_frames(),
            n: d.n(),
            m: d.m(),
            p: d.p(),
            q: d.q(),
            nc: d.coupled_len(),
            nu: d.uncoupled_len(),
            mr: d.reduced_m(),
            block: d.reduced_m()
                + d.p()
                + if d.uncoupled_bounds() < d.uncoupled_len() {
                    d.uncoupled_bounds()
                } else {
                    d.uncoupled_len()
                }
                + if d.q() > 0 { d.coupled_len() } else { 0 },
            na: d.complicating_rows(),
            r: d.rows(),
            slots: d.slots(),
            store: d.window_store(),
            qp_record: if d.window_store() {
                d.qp_record_len()
            } else {
                0
            },
        }
    }

    /// Frames of Riccati factors the workspace holds: `k`, or
    /// [`crate::qp::store::RESIDENT`] with a window store.
    pub(crate) const fn resident(&self) -> usize {
        if self.store {
            super::store::RESIDENT
        } else {
            self.k
        }
    }

    /// Frames of window-QP data a marcher holds: `k`, or one (the frame
    /// being built) when they go to a store.
    pub(crate) const fn staged(&self) -> usize {
        if self.store {
            1
        } else {
            self.k
        }
    }

    /// The sizes of the groups that need every frame's factors at once
    /// (the Schur backend, the active-set method): these, or none at all
    /// (`k = 0`) with a window store, where they do not run.
    pub(crate) const fn all_factors(&self) -> Sizes {
        if self.store {
            Sizes { k: 0, ..*self }
        } else {
            *self
        }
    }
}

/// Lengths of a storage group in the two slices.
#[derive(Clone, Copy)]
pub(crate) struct Lens {
    /// `f64` values.
    pub(crate) reals: usize,
    /// `u32` values.
    pub(crate) indices: usize,
}

impl Lens {
    /// Nothing.
    pub(crate) const ZERO: Lens = Lens {
        reals: 0,
        indices: 0,
    };
    /// Both lengths added.
    pub(crate) const fn add(self, o: Lens) -> Lens {
        Lens {
            reals: self.reals + o.reals,
            indices: self.indices + o.indices,
        }
    }
    /// `len` reals.
    pub(crate) const fn reals(len: usize) -> Lens {
        Lens {
            reals: len,
            indices: 0,
        }
    }
    /// `len` indices.
    pub(crate) const fn indices(len: usize) -> Lens {
        Lens {
            reals: 0,
            indices: len,
        }
    }
}

/// What is left of the caller's slices while carving.
pub(crate) struct Rest<'w> {
    pub(crate) reals: &'w mut [f64],
    pub(crate) indices: &'w mut [u32],
}

/// Splits the first `len` values off `rest`.
pub(crate) fn take<'w, T>(rest: &mut &'w mut [T], len: usize) -> &'w mut [T] {
    let (head, tail) = core::mem::take(rest).split_at_mut(len);
    *rest = tail;
    head
}

impl<'w> Rest<'w> {
    /// `len` reals.
    pub(crate) fn reals(&mut self, len: usize) -> &'w mut [f64] {
        take(&mut self.reals, len)
    }
    /// `len` indices.
    pub(crate) fn indices(&mut self, len: usize) -> &'w mut [u32] {
        take(&mut self.indices, len)
    }
    /// `k` frames of `stride` reals.
    pub(crate) fn frames(&mut self, k: usize, stride: usize) -> PerFrame<'w> {
        PerFrame {
            data: self.reals(k * stride),
            stride,
        }
    }
    /// `k` frames of `stride` indices.
    pub(crate) fn index_frames(&mut self, k: usize, stride: usize) -> PerFrame<'w, u32> {
        PerFrame {
            data: self.indices(k * stride),
            stride,
        }
    }
}

/// Declares a storage group: a struct of named slices, its `const fn
/// lens(&Sizes) -> Lens` and its `carve(&mut Rest, &Sizes)`, from one list
/// of fields. Field kinds, with their lengths in terms of the `Sizes`
/// binding named before the braces:
///
/// * `frames(stride)`: a [`PerFrame`] of `k` frames of `stride` reals;
/// * `resident(stride)`: the same for [`Sizes::resident`] frames (the
///   Riccati factors: frame `t` in slot `t % resident`);
/// * `staged(stride)`: the same for [`Sizes::staged`] frames (a marcher's
///   window-QP data);
/// * `reals(len)`: `len` reals;
/// * `index_frames(stride)`, `indices(len)`: the same in the `u32` slice;
/// * `lent(stride)`: a [`PerFrame`] that takes no storage of its own: it is
///   empty until another group lends it its slice (the two KKT backends
///   share their factor storage this way).
macro_rules! storage {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident<$lt:lifetime> |$s:ident| {
            $( $(#[$fmeta:meta])* $field:ident: $kind:ident($len:expr), )*
        }
    ) => {
        $(#[$meta])*
        $vis struct $name<$lt> {
            $( $(#[$fmeta])* pub(crate) $field: $crate::qp::layout::storage!(@ty $kind, $lt), )*
        }
        impl $name<'_> {
            /// Storage this group takes.
            #[allow(unused_variables)]
            pub(crate) const fn lens($s: &$crate::qp::layout::Sizes) -> $crate::qp::layout::Lens {
                let lens = $crate::qp::layout::Lens::ZERO;
                $( let lens = lens.add($crate::qp::layout::storage!(@len $kind, $s, $len)); )*
                lens
            }
        }
        impl<$lt> $name<$lt> {
            /// Cuts the group from `rest`, in declaration order.
            #[allow(unused_variables)]
            pub(crate) fn carve(
                rest: &mut $crate::qp::layout::Rest<$lt>,
                $s: &$crate::qp::layout::Sizes,
            ) -> Self {
                $name {
                    $( $field: $crate::qp::layout::storage!(@carve $kind, rest, $s, $len), )*
                }
            }
        }
    };
    (@ty frames, $lt:lifetime) => { $crate::qp::layout::PerFrame<$lt> };
    (@ty lent, $lt:lifetime) => { $crate::qp::layout::PerFrame<$lt> };
    (@ty resident, $lt:lifetime) => { $crate::qp::layout::PerFrame<$lt> };
    (@ty staged, $lt:lifetime) => { $crate::qp::layout::PerFrame<$lt> };
    (@ty reals, $lt:lifetime) => { &$lt mut [f64] };
    (@ty index_frames, $lt:lifetime) => { $crate::qp::layout::PerFrame<$lt, u32> };
    (@ty indices, $lt:lifetime) => { &$lt mut [u32] };
    (@len frames, $s:ident, $len:expr) => { $crate::qp::layout::Lens::reals($s.k * $len) };
    (@len resident, $s:ident, $len:expr) => { $crate::qp::layout::Lens::reals($s.resident() * $len) };
    (@len staged, $s:ident, $len:expr) => { $crate::qp::layout::Lens::reals($s.staged() * $len) };
    (@len lent, $s:ident, $len:expr) => { $crate::qp::layout::Lens::ZERO };
    (@len reals, $s:ident, $len:expr) => { $crate::qp::layout::Lens::reals($len) };
    (@len index_frames, $s:ident, $len:expr) => { $crate::qp::layout::Lens::indices($s.k * $len) };
    (@len indices, $s:ident, $len:expr) => { $crate::qp::layout::Lens::indices($len) };
    (@carve frames, $rest:ident, $s:ident, $len:expr) => { $rest.frames($s.k, $len) };
    (@carve resident, $rest:ident, $s:ident, $len:expr) => { $rest.frames($s.resident(), $len) };
    (@carve staged, $rest:ident, $s:ident, $len:expr) => { $rest.frames($s.staged(), $len) };
    (@carve lent, $rest:ident, $s:ident, $len:expr) => {
        $crate::qp::layout::PerFrame { data: &mut [], stride: $len }
    };
    (@carve reals, $rest:ident, $s:ident, $len:expr) => { $rest.reals($len) };
    (@carve index_frames, $rest:ident, $s:ident, $len:expr) => { $rest.index_frames($s.k, $len) };
    (@carve indices, $rest:ident, $s:ident, $len:expr) => { $rest.indices($len) };
}
pub(crate) use storage;
