//! The core's [`WindowStore`] in an anonymous temporary file
//! (`tempfile::tempfile`: the operating system removes it however the
//! process ends): EID over a long recording keeps its Riccati factors and
//! its window QP's per-frame data there instead of in memory. Values go to
//! the file as raw little-endian bits and come back bit for bit, so a
//! solve gives the same bits as with them in memory. The factors are
//! written once per factorization and read back in the sweeps' order, the
//! window data once per window and read back twice; the operating
//! system's page cache keeps what fits in free memory, outside the
//! process's resident set.

use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom, Write};

use wmido_core::{StoreError, WindowStore};

/// A [`WindowStore`] on a temporary file; it keeps the first I/O error.
pub struct StoreFile {
    file: File,
    /// The bytes of one transfer, reused.
    bytes: Vec<u8>,
    error: Option<io::Error>,
}

impl StoreFile {
    /// A new, empty store.
    ///
    /// # Errors
    /// The temporary file could not be created.
    pub fn new() -> io::Result<StoreFile> {
        Ok(StoreFile {
            file: tempfile::tempfile()?,
            bytes: Vec::new(),
            error: None,
        })
    }

    /// The first read or write that failed, if any.
    pub fn error(&self) -> Option<&io::Error> {
        self.error.as_ref()
    }

    /// Seeks to `f64` address `at`.
    fn seek(&mut self, at: usize) -> io::Result<()> {
        self.file.seek(SeekFrom::Start(8 * at as u64)).map(|_| ())
    }

    /// Keeps the first error; [`StoreError`] for any.
    fn check(&mut self, r: io::Result<()>) -> Result<(), StoreError> {
        r.map_err(|e| {
            self.error.get_or_insert(e);
            StoreError
        })
    }
}

impl WindowStore for StoreFile {
    fn write(&mut self, at: usize, data: &[f64]) -> Result<(), StoreError> {
        self.bytes.clear();
        for v in data {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        let r = self
            .seek(at)
            .and_then(|()| self.file.write_all(&self.bytes));
        self.check(r)
    }

    fn read(&mut self, at: usize, out: &mut [f64]) -> Result<(), StoreError> {
        self.bytes.resize(8 * out.len(), 0);
        let r = self
            .seek(at)
            .and_then(|()| self.file.read_exact(&mut self.bytes));
        self.check(r)?;
        for (v, b) in out.iter_mut().zip(self.bytes.chunks_exact(8)) {
            let mut le = [0u8; 8];
            le.copy_from_slice(b);
            *v = f64::from_le_bytes(le);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_back_bit_for_bit() {
        let mut f = StoreFile::new().unwrap();
        let a = [1.5, -0.0, f64::MIN_POSITIVE, 1e300, std::f64::consts::PI];
        f.write(3, &a).unwrap();
        f.write(0, &[7.0, 8.0]).unwrap();
        let mut back = [0.0; 5];
        f.read(3, &mut back).unwrap();
        assert_eq!(a.map(f64::to_bits), back.map(f64::to_bits));
        let mut head = [0.0; 3];
        f.read(0, &mut head).unwrap();
        assert_eq!(head, [7.0, 8.0, 0.0]);
        assert!(f.error().is_none());
    }

    #[test]
    fn a_read_past_the_end_fails_and_is_kept() {
        let mut f = StoreFile::new().unwrap();
        f.write(0, &[1.0]).unwrap();
        let mut out = [0.0; 2];
        assert_eq!(f.read(0, &mut out), Err(StoreError));
        let e = f.error().expect("the error is kept");
        assert_eq!(e.kind(), io::ErrorKind::UnexpectedEof);
    }
}
