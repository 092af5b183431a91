//! The frames waiting for a window: a queue of `capacity + 1` slots in the
//! marcher's workspace (one frame of look-ahead gives the trapezoid weight
//! of J2 at a window's end), kept in window order, so that the equations of
//! motion of a window's frames lie contiguous, frame-major, as
//! [`crate::WindowQp`] takes them: the window QP reads them in place
//! instead of a copy.
//!
//! Frames are appended after the last waiting one and dropped from the
//! front; when an append finds the end of the slots taken, the waiting
//! frames move to the front first (one copy of at most `capacity` frames
//! per window solved, where a copy into the window would take `capacity`).

use core::ops::Range;

use super::model::{Frame, Glenoid};
use crate::qp::layout::{take, PerFrame, Sizes};

/// Where the fields of a frame other than its equations of motion lie in
/// its slot of the queue's `rest` (all `f64`): the time, `F_a` and
/// `F_passive` (`na` each), and the glenoid axes (15: the normal, then the
/// four directions).
#[derive(Clone, Copy)]
struct SlotLayout {
    na: usize,
}

impl SlotLayout {
    /// The time stamp.
    const TIME: usize = 0;
    /// The active force per unit activation.
    const fn active_force(&self) -> Range<usize> {
        Self::TIME + 1..Self::TIME + 1 + self.na
    }
    /// The passive force.
    const fn passive_force(&self) -> Range<usize> {
        let o = self.active_force().end;
        o..o + self.na
    }
    /// The glenoid axes.
    const fn glenoid(&self) -> Range<usize> {
        let o = self.passive_force().end;
        o..o + 15
    }
    /// Values per slot.
    const fn len(&self) -> usize {
        self.glenoid().end
    }
}

/// A frame as stored in the queue.
pub(crate) struct Stored<'a> {
    /// Time stamp, s.
    pub(crate) time: f64,
    /// Active force per unit activation and passive force, N, `na` each.
    pub(crate) active_force: &'a [f64],
    pub(crate) passive_force: &'a [f64],
    /// The glenoid axes.
    pub(crate) glenoid: Glenoid,
}

/// The queue of waiting frames, oldest first, at slots `head .. head + len`.
pub(crate) struct FrameQueue<'w> {
    /// Equations of motion `A` (`m × n` row-major) and `b` (`m`) per slot.
    eom_mat: PerFrame<'w>,
    eom_rhs: PerFrame<'w>,
    /// The other fields per slot, as [`SlotLayout`] says.
    rest: PerFrame<'w>,
    layout: SlotLayout,
    /// Slots, the marcher's capacity + 1.
    slots: usize,
    head: usize,
    len: usize,
}

impl FrameQueue<'_> {
    /// `f64` a queue for windows of sizes `s` takes.
    pub(crate) const fn storage_len(s: &Sizes) -> usize {
        let (mat, rhs) = Self::eom_strides(s);
        (s.k + 1) * (mat + rhs + SlotLayout { na: s.nc }.len())
    }

    /// The slot strides of `A` and `b`: none with a window store, where
    /// the marcher writes them instead.
    const fn eom_strides(s: &Sizes) -> (usize, usize) {
        if s.store {
            (0, 0)
        } else {
            (s.m * s.n, s.m)
        }
    }
}

impl<'w> FrameQueue<'w> {
    /// Cuts an empty queue for windows of sizes `s` (`na` = the coupled
    /// variables) from `rest`.
    pub(crate) fn carve(rest: &mut &'w mut [f64], s: &Sizes) -> Self {
        let slots = s.k + 1;
        let layout = SlotLayout { na: s.nc };
        let mut cut = |stride: usize| PerFrame {
            data: take(rest, slots * stride),
            stride,
        };
        let (mat, rhs) = Self::eom_strides(s);
        FrameQueue {
            eom_mat: cut(mat),
            eom_rhs: cut(rhs),
            rest: cut(layout.len()),
            layout,
            slots,
            head: 0,
            len: 0,
        }
    }

    /// Frames waiting.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// The slots [`FrameQueue::push`] will move to the front before it
    /// appends (`head .. head + len` to `0 .. len`), if it will.
    pub(crate) fn moves_on_push(&self) -> Option<core::ops::Range<usize>> {
        (self.head + self.len == self.slots).then_some(self.head..self.head + self.len)
    }

    /// Appends `frame` (the caller keeps `len() < capacity + 1`), first
    /// moving the waiting frames to the front when the last slot is taken
    /// ([`FrameQueue::moves_on_push`]); its equations of motion only where
    /// the queue holds them (not with a window store). Returns its slot.
    pub(crate) fn push(&mut self, frame: &Frame<'_>) -> usize {
        if self.moves_on_push().is_some() {
            let (from, count) = (self.head, self.len);
            for field in [&mut self.eom_mat, &mut self.eom_rhs, &mut self.rest] {
                let s = field.stride;
                field.data.copy_within(from * s..(from + count) * s, 0);
            }
            self.head = 0;
        }
        let at = self.head + self.len;
        if self.eom_mat.stride > 0 {
            self.eom_mat.at_mut(at).copy_from_slice(frame.eom_mat);
            self.eom_rhs.at_mut(at).copy_from_slice(frame.eom_rhs);
        }
        let l = self.layout;
        let slot = self.rest.at_mut(at);
        slot[SlotLayout::TIME] = frame.time;
        slot[l.active_force()].copy_from_slice(frame.active_force);
        slot[l.passive_force()].copy_from_slice(frame.passive_force);
        let g = &mut slot[l.glenoid()];
        g[..3].copy_from_slice(&frame.glenoid.normal);
        for d in 0..4 {
            g[3 + 3 * d..6 + 3 * d].copy_from_slice(&frame.glenoid.directions[d]);
        }
        self.len += 1;
        at
    }

    /// Drops the `count` oldest frames. What is left stays where it is
    /// until the next [`FrameQueue::push`], so the equations of the window
    /// just solved can still be read ([`FrameQueue::slot_of`]).
    pub(crate) fn pop(&mut self, count: usize) {
        self.head += count;
        self.len -= count;
    }

    /// The slot of waiting frame `i` (0 the oldest), valid until the next
    /// [`FrameQueue::push`].
    pub(crate) fn slot_of(&self, i: usize) -> usize {
        self.head + i
    }

    /// Equations of motion of the `frames` frames from slot `slot`: `A`
    /// (`frames · m × n`) and `b` (`frames · m`), frame-major.
    pub(crate) fn equations(&self, slot: usize, frames: usize) -> (&[f64], &[f64]) {
        (
            self.eom_mat.frames(slot, frames),
            self.eom_rhs.frames(slot, frames),
        )
    }

    /// Time stamp of waiting frame `i` (0 the oldest).
    pub(crate) fn time(&self, i: usize) -> f64 {
        self.rest.at(self.head + i)[SlotLayout::TIME]
    }

    /// Waiting frame `i` (0 the oldest), without its equations of motion
    /// ([`FrameQueue::equations`]).
    pub(crate) fn get(&self, i: usize) -> Stored<'_> {
        let l = self.layout;
        let slot = self.rest.at(self.head + i);
        let g = &slot[l.glenoid()];
        let v = |i: usize| [g[i], g[i + 1], g[i + 2]];
        Stored {
            time: slot[SlotLayout::TIME],
            active_force: &slot[l.active_force()],
            passive_force: &slot[l.passive_force()],
            glenoid: Glenoid {
                normal: v(0),
                directions: [v(3), v(6), v(9), v(12)],
            },
        }
    }
}
