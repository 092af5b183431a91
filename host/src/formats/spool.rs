//! Spools: sequences of fixed-width `f64` records written once, in order,
//! and read back in blocks, forwards or backwards: the storage that lets
//! [`crate::pipeline::prepare::FrameStream`] smooth a whole recording (a zero-phase
//! filter reads its series in both directions) without holding it in
//! memory.
//!
//! A spool lives either in memory (a `Vec`) or in an anonymous temporary
//! file (`tempfile::tempfile`: the operating system removes it when the
//! process exits, however it exits, so a failed or killed run leaves
//! nothing behind). Records go to the file as raw little-endian bits and
//! come back bit for bit. Both kinds are read through the same block
//! cursor, so a test on memory spools with small blocks exercises the
//! block boundaries of the file-backed ones.

use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::ops::Range;

/// Records per block read or written at a time by default: 4,096 records
/// of the default model (10 values) are 320 KiB.
pub const DEFAULT_BLOCK: usize = 4096;

/// Where a spool keeps its records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Storage {
    /// In memory (for recordings already in memory).
    Memory {
        /// Records per block of a cursor (>= 1).
        block: usize,
    },
    /// In an anonymous temporary file: memory does not grow with the
    /// number of records.
    TempFile {
        /// Records per block read or written (>= 1).
        block: usize,
    },
}

impl Storage {
    /// In memory, [`DEFAULT_BLOCK`] records per block.
    pub const MEMORY: Storage = Storage::Memory {
        block: DEFAULT_BLOCK,
    };
    /// In a temporary file, [`DEFAULT_BLOCK`] records per block.
    pub const TEMP_FILE: Storage = Storage::TempFile {
        block: DEFAULT_BLOCK,
    };

    fn block(self) -> usize {
        match self {
            Storage::Memory { block } | Storage::TempFile { block } => block.max(1),
        }
    }
}

enum Store {
    Memory(Vec<f64>),
    File {
        file: File,
        /// Records pushed but not yet written (at most one block).
        pending: Vec<u8>,
        /// Bytes read from the file, reused.
        bytes: Vec<u8>,
    },
}

/// Fixed-width `f64` records, appended with [`Spool::push`] and read back
/// with a [`Cursor`].
pub struct Spool {
    width: usize,
    len: usize,
    block: usize,
    store: Store,
}

/// The direction a [`Cursor`] walks its range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From the first record of the range to the last.
    Forward,
    /// From the last record of the range to the first.
    Backward,
}

impl Spool {
    /// An empty spool of records of `width` values.
    ///
    /// # Errors
    /// The temporary file could not be created.
    pub fn new(width: usize, storage: Storage) -> io::Result<Spool> {
        let store = match storage {
            Storage::Memory { .. } => Store::Memory(Vec::new()),
            Storage::TempFile { .. } => Store::File {
                file: tempfile::tempfile()?,
                pending: Vec::new(),
                bytes: Vec::new(),
            },
        };
        Ok(Spool {
            width,
            len: 0,
            block: storage.block(),
            store,
        })
    }

    /// Values per record.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Records pushed.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No record pushed yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends one record.
    ///
    /// # Panics
    /// If `record.len()` is not the spool's width.
    ///
    /// # Errors
    /// Writing the temporary file failed.
    pub fn push(&mut self, record: &[f64]) -> io::Result<()> {
        assert_eq!(record.len(), self.width, "record of the wrong width");
        self.len += 1;
        match &mut self.store {
            Store::Memory(v) => v.extend_from_slice(record),
            Store::File { file, pending, .. } => {
                for v in record {
                    pending.extend_from_slice(&v.to_le_bytes());
                }
                if pending.len() >= self.block * self.width * 8 {
                    file.write_all(pending)?;
                    pending.clear();
                }
            }
        }
        Ok(())
    }

    /// Reads records `first..first + out.len() / width` into `out`.
    fn read(&mut self, first: usize, out: &mut [f64]) -> io::Result<()> {
        let w = self.width;
        debug_assert!(w > 0 && out.len() % w == 0 && first + out.len() / w <= self.len);
        match &mut self.store {
            Store::Memory(v) => out.copy_from_slice(&v[first * w..first * w + out.len()]),
            Store::File {
                file,
                pending,
                bytes,
            } => {
                if !pending.is_empty() {
                    file.write_all(pending)?;
                    pending.clear();
                }
                file.seek(SeekFrom::Start((first * w * 8) as u64))?;
                bytes.resize(out.len() * 8, 0);
                file.read_exact(bytes)?;
                for (o, b) in out.iter_mut().zip(bytes.chunks_exact(8)) {
                    let mut a = [0u8; 8];
                    a.copy_from_slice(b);
                    *o = f64::from_le_bytes(a);
                }
                // the next push appends at the end again
                file.seek(SeekFrom::End(0))?;
            }
        }
        Ok(())
    }

    /// A cursor over the records `range` (clamped to the records pushed),
    /// walking it in `direction`, one block at a time.
    pub fn cursor(&self, range: Range<usize>, direction: Direction) -> Cursor {
        let end = range.end.min(self.len);
        let start = range.start.min(end);
        Cursor {
            start,
            end,
            direction,
            block: Vec::new(),
            block_first: 0,
            next: match direction {
                Direction::Forward => start,
                Direction::Backward => end,
            },
        }
    }
}

/// Walks a range of a spool's records, reading a block at a time (one
/// block of values in memory); see [`Spool::cursor`].
pub struct Cursor {
    start: usize,
    end: usize,
    direction: Direction,
    block: Vec<f64>,
    /// Index of `block`'s first record.
    block_first: usize,
    /// Forward: the next record to give; backward: one past it.
    next: usize,
}

impl Cursor {
    /// The next record of the range (in the cursor's direction), or `None`
    /// when the range is done. `spool` must be the spool the cursor was
    /// made from.
    ///
    /// # Errors
    /// Reading the temporary file failed.
    pub fn next<'c>(&'c mut self, spool: &mut Spool) -> io::Result<Option<&'c [f64]>> {
        let w = spool.width;
        let bw = spool.block;
        let blocks = self.block.len() / w.max(1);
        let index = match self.direction {
            Direction::Forward => {
                if self.next >= self.end {
                    return Ok(None);
                }
                let i = self.next;
                if !(self.block_first <= i && i < self.block_first + blocks) {
                    let count = bw.min(self.end - i);
                    self.block.resize(count * w, 0.0);
                    spool.read(i, &mut self.block)?;
                    self.block_first = i;
                }
                self.next += 1;
                i
            }
            Direction::Backward => {
                if self.next <= self.start {
                    return Ok(None);
                }
                let i = self.next - 1;
                if !(self.block_first <= i && i < self.block_first + blocks) {
                    let first = (i + 1).saturating_sub(bw).max(self.start);
                    self.block.resize((i + 1 - first) * w, 0.0);
                    spool.read(first, &mut self.block)?;
                    self.block_first = first;
                }
                self.next -= 1;
                i
            }
        };
        let o = (index - self.block_first) * w;
        Ok(Some(&self.block[o..o + w]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(i: usize) -> [f64; 3] {
        let x = i as f64;
        [
            x,
            -x * 0.1,
            f64::from_bits(0x7ff0_0000_0000_0001 ^ i as u64),
        ]
    }

    fn collect(s: &mut Spool, range: Range<usize>, d: Direction) -> Vec<usize> {
        let mut c = s.cursor(range, d);
        let mut out = Vec::new();
        while let Some(r) = c.next(s).unwrap() {
            let i = r[0] as usize;
            // every bit comes back, NaN payloads included
            let want = record(i);
            assert!(r.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()));
            out.push(i);
        }
        out
    }

    #[test]
    fn both_directions_across_block_boundaries() {
        for storage in [
            Storage::Memory { block: 4 },
            Storage::TempFile { block: 4 },
            Storage::TempFile { block: 1 },
            Storage::TEMP_FILE,
        ] {
            let mut s = Spool::new(3, storage).unwrap();
            assert!(s.is_empty());
            for i in 0..23 {
                s.push(&record(i)).unwrap();
            }
            assert_eq!((s.len(), s.width()), (23, 3));
            let f = collect(&mut s, 0..23, Direction::Forward);
            assert_eq!(f, (0..23).collect::<Vec<_>>(), "{storage:?}");
            let b = collect(&mut s, 0..23, Direction::Backward);
            assert_eq!(b, (0..23).rev().collect::<Vec<_>>(), "{storage:?}");
            let b = collect(&mut s, 5..18, Direction::Backward);
            assert_eq!(b, (5..18).rev().collect::<Vec<_>>(), "{storage:?}");
            // ranges are clamped; empty ranges give nothing
            assert_eq!(collect(&mut s, 20..99, Direction::Forward), [20, 21, 22]);
            assert!(collect(&mut s, 7..7, Direction::Backward).is_empty());
            // pushing after reading appends
            s.push(&record(23)).unwrap();
            assert_eq!(collect(&mut s, 21..30, Direction::Backward), [23, 22, 21]);
        }
    }
}
