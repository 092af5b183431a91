//! The frames waiting for a window: a ring of `capacity + 1` slots in the
//! marcher's workspace (one frame of look-ahead gives the trapezoid weight
//! of J2 at a window's end), each slot a [`Frame`] packed as [`SlotLayout`]
//! says.

use core::ops::Range;

use super::model::{Frame, Glenoid};
use crate::qp::layout::{take, Sizes};

/// Where the fields of a frame lie in its ring slot (all `f64`): the time,
/// `A` (`m × n`), `b` (`m`), `F_a` and `F_passive` (`na` each), and the
/// glenoid axes (15: the normal, then the four directions).
#[derive(Clone, Copy)]
pub(crate) struct SlotLayout {
    m: usize,
    n: usize,
    na: usize,
}

impl SlotLayout {
    /// The slot of a frame of the window QP of sizes `s` (`na` = the
    /// coupled variables).
    pub(crate) const fn of(s: &Sizes) -> SlotLayout {
        SlotLayout {
            m: s.m,
            n: s.n,
            na: s.nc,
        }
    }
    /// The time stamp.
    const TIME: usize = 0;
    /// The equations of motion `A`, row-major.
    const fn eom_mat(&self) -> Range<usize> {
        Self::TIME + 1..Self::TIME + 1 + self.m * self.n
    }
    /// Their right-hand side `b`.
    const fn eom_rhs(&self) -> Range<usize> {
        let o = self.eom_mat().end;
        o..o + self.m
    }
    /// The active force per unit activation.
    const fn active_force(&self) -> Range<usize> {
        let o = self.eom_rhs().end;
        o..o + self.na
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

/// A frame as stored in the ring.
pub(crate) struct Stored<'a> {
    /// Time stamp, s.
    pub(crate) time: f64,
    /// Equations of motion, `m × n` row-major, and their right-hand side.
    pub(crate) eom_mat: &'a [f64],
    pub(crate) eom_rhs: &'a [f64],
    /// Active force per unit activation and passive force, N, `na` each.
    pub(crate) active_force: &'a [f64],
    pub(crate) passive_force: &'a [f64],
    /// The glenoid axes.
    pub(crate) glenoid: Glenoid,
}

/// The ring of waiting frames, oldest first.
pub(crate) struct FrameRing<'w> {
    data: &'w mut [f64],
    layout: SlotLayout,
    /// Slots, the marcher's capacity + 1.
    slots: usize,
    head: usize,
    len: usize,
}

impl FrameRing<'_> {
    /// `f64` a ring for windows of sizes `s` takes.
    pub(crate) const fn storage_len(s: &Sizes) -> usize {
        (s.k + 1) * SlotLayout::of(s).len()
    }
}

impl<'w> FrameRing<'w> {
    /// Cuts an empty ring for windows of sizes `s` from `rest`.
    pub(crate) fn carve(rest: &mut &'w mut [f64], s: &Sizes) -> Self {
        FrameRing {
            data: take(rest, Self::storage_len(s)),
            layout: SlotLayout::of(s),
            slots: s.k + 1,
            head: 0,
            len: 0,
        }
    }

    /// Frames waiting.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Appends `frame` (the caller keeps `len() < capacity + 1`).
    pub(crate) fn push(&mut self, frame: &Frame<'_>) {
        let l = self.layout;
        let at = (self.head + self.len) % self.slots;
        let slot = &mut self.data[at * l.len()..(at + 1) * l.len()];
        slot[SlotLayout::TIME] = frame.time;
        slot[l.eom_mat()].copy_from_slice(frame.eom_mat);
        slot[l.eom_rhs()].copy_from_slice(frame.eom_rhs);
        slot[l.active_force()].copy_from_slice(frame.active_force);
        slot[l.passive_force()].copy_from_slice(frame.passive_force);
        let g = &mut slot[l.glenoid()];
        g[..3].copy_from_slice(&frame.glenoid.normal);
        for d in 0..4 {
            g[3 + 3 * d..6 + 3 * d].copy_from_slice(&frame.glenoid.directions[d]);
        }
        self.len += 1;
    }

    /// Drops the `count` oldest frames.
    pub(crate) fn pop(&mut self, count: usize) {
        self.head = (self.head + count) % self.slots;
        self.len -= count;
    }

    fn slot(&self, i: usize) -> &[f64] {
        let len = self.layout.len();
        let at = (self.head + i) % self.slots;
        &self.data[at * len..(at + 1) * len]
    }

    /// Time stamp of waiting frame `i` (0 the oldest).
    pub(crate) fn time(&self, i: usize) -> f64 {
        self.slot(i)[SlotLayout::TIME]
    }

    /// Waiting frame `i` (0 the oldest).
    pub(crate) fn get(&self, i: usize) -> Stored<'_> {
        let l = self.layout;
        let slot = self.slot(i);
        let g = &slot[l.glenoid()];
        let v = |i: usize| [g[i], g[i + 1], g[i + 2]];
        Stored {
            time: slot[SlotLayout::TIME],
            eom_mat: &slot[l.eom_mat()],
            eom_rhs: &slot[l.eom_rhs()],
            active_force: &slot[l.active_force()],
            passive_force: &slot[l.passive_force()],
            glenoid: Glenoid {
                normal: v(0),
                directions: [v(3), v(6), v(9), v(12)],
            },
        }
    }
}
