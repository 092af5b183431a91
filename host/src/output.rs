//! Result files: OpenSim `.sto` and CSV tables, and `summary.json`, each
//! written completely or not at all (a temporary name in the same folder,
//! then a rename).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A table of columns over time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Name written in the `.sto` header.
    pub name: String,
    /// Column labels (without `time`).
    pub labels: Vec<String>,
    /// Time stamps, s.
    pub time: Vec<f64>,
    /// Rows: `rows[i][c]` at `time[i]`.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// The OpenSim storage text (`inDegrees=no`).
    pub fn to_sto(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "{}\nversion=1\nnRows={}\nnColumns={}\ninDegrees=no\nendheader\n",
            self.name,
            self.rows.len(),
            self.labels.len() + 1
        ));
        s.push_str("time");
        for l in &self.labels {
            s.push('\t');
            s.push_str(l);
        }
        s.push('\n');
        for (t, row) in self.time.iter().zip(&self.rows) {
            s.push_str(&format!("{t:.8}"));
            for v in row {
                s.push_str(&format!("\t{v:.10e}"));
            }
            s.push('\n');
        }
        s
    }

    /// The CSV text (`time` first).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("time");
        for l in &self.labels {
            s.push(',');
            s.push_str(l);
        }
        s.push('\n');
        for (t, row) in self.time.iter().zip(&self.rows) {
            s.push_str(&format!("{t:.8}"));
            for v in row {
                s.push_str(&format!(",{v:.10e}"));
            }
            s.push('\n');
        }
        s
    }
}

/// Writes `text` to `path` completely or not at all: a temporary file next
/// to it, flushed and synced, then renamed over it.
///
/// # Errors
/// The I/O error, with the path.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    write_atomic_bytes(path, text.as_bytes())
}

/// [`write_atomic`] for bytes.
///
/// # Errors
/// The I/O error, with the path.
pub fn write_atomic_bytes(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp: PathBuf = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        format!("{}: {e}", path.display())
    })
}
