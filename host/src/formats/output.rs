//! Result files: OpenSim `.sto` and CSV tables, and `summary.json`, each
//! written completely or not at all (a temporary name in the same folder,
//! then a rename).

use std::fs;
use std::io::{BufWriter, Seek, SeekFrom, Write};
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
        let mut s = sto_header(&self.name, self.rows.len(), &self.labels);
        for (t, row) in self.time.iter().zip(&self.rows) {
            push_row(&mut s, *t, row, '\t');
        }
        s
    }

    /// [`Table::to_sto`] with the line `note` (no line break) in the
    /// header, after `inDegrees`.
    pub fn to_sto_with_note(&self, note: &str) -> String {
        let s = self.to_sto();
        s.replacen("inDegrees=no\n", &format!("inDegrees=no\n{note}\n"), 1)
    }

    /// [`Table::to_csv`] after the comment line `# note`.
    pub fn to_csv_with_note(&self, note: &str) -> String {
        format!("# {note}\n{}", self.to_csv())
    }

    /// The CSV text (`time` first).
    pub fn to_csv(&self) -> String {
        let mut s = csv_header(&self.labels);
        for (t, row) in self.time.iter().zip(&self.rows) {
            push_row(&mut s, *t, row, ',');
        }
        s
    }
}

/// The `.sto` header of a table of `rows` rows, the labels line included.
fn sto_header(name: &str, rows: usize, labels: &[String]) -> String {
    let mut s = format!(
        "{name}\nversion=1\nnRows={rows}\nnColumns={}\ninDegrees=no\nendheader\n",
        labels.len() + 1
    );
    s.push_str("time");
    for l in labels {
        s.push('\t');
        s.push_str(l);
    }
    s.push('\n');
    s
}

/// The CSV header line.
fn csv_header(labels: &[String]) -> String {
    let mut s = String::from("time");
    for l in labels {
        s.push(',');
        s.push_str(l);
    }
    s.push('\n');
    s
}

/// One row: the time (s, 8 decimals), then each value (11 significant
/// digits), separated by `sep`.
fn push_row(s: &mut String, t: f64, row: &[f64], sep: char) {
    use std::fmt::Write as _;
    let _ = write!(s, "{t:.8}");
    for v in row {
        let _ = write!(s, "{sep}{v:.10e}");
    }
    s.push('\n');
}

/// A file written under a temporary name next to its final one, renamed
/// over it by [`Pending::commit`]; dropped uncommitted, it is removed.
struct Pending {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<BufWriter<fs::File>>,
}

impl Pending {
    fn create(path: &Path) -> Result<Pending, String> {
        Pending::create_at(path, temporary(path))
    }

    /// Under the temporary name `tmp` (readable too, for a rewrite).
    fn create_at(path: &Path, tmp: PathBuf) -> Result<Pending, String> {
        let file = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&tmp)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Pending {
            path: path.to_path_buf(),
            tmp,
            file: Some(BufWriter::new(file)),
        })
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
        let w = self.file.as_mut().ok_or("written after commit")?;
        w.write_all(bytes)
            .map_err(|e| format!("{}: {e}", self.path.display()))
    }

    /// Flushes, syncs and renames the file over its final name.
    fn commit(mut self) -> Result<(), String> {
        let err = |e: std::io::Error| format!("{}: {e}", self.path.display());
        if let Some(w) = self.file.take() {
            let f = w.into_inner().map_err(|e| err(e.into_error()))?;
            f.sync_all().map_err(err)?;
        }
        fs::rename(&self.tmp, &self.path).map_err(err)
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        // committed files have been renamed: nothing to remove
        if self.file.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// The temporary name of `path` while it is written: `.name.tmp-pid` in
/// the same folder (so the rename cannot cross file systems).
fn temporary(path: &Path) -> PathBuf {
    temporary_as(path, "tmp")
}

fn temporary_as(path: &Path, tag: &str) -> PathBuf {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    dir.join(format!(".{name}.{tag}-{}", std::process::id()))
}

/// A [`Table`] written row by row as `dir/name.sto` and `dir/name.csv`,
/// byte for byte what [`Table::to_sto`] and [`Table::to_csv`] give for the
/// same rows, in memory that does not grow with the rows: each file is
/// written under a temporary name and renamed over its final name by
/// [`TableWriter::commit`]; dropped uncommitted (an error, an
/// interruption before any frame), the temporary files are removed, so a
/// final name holds either a complete table or nothing new.
pub struct TableWriter {
    name: String,
    labels: Vec<String>,
    /// The `nRows` of the `.sto` header as written.
    declared: usize,
    /// The `.sto` header's length, bytes.
    header_len: u64,
    rows: usize,
    sto: Pending,
    csv: Pending,
    line: String,
}

impl TableWriter {
    /// Starts `dir/name.sto` and `dir/name.csv` for `rows` rows (the
    /// `.sto` header's `nRows`; [`TableWriter::commit`] rewrites the header
    /// if fewer come).
    ///
    /// # Errors
    /// A file could not be created, with its path.
    pub fn create(
        dir: &Path,
        name: &str,
        labels: Vec<String>,
        rows: usize,
    ) -> Result<Self, String> {
        let mut sto = Pending::create(&dir.join(format!("{name}.sto")))?;
        let mut csv = Pending::create(&dir.join(format!("{name}.csv")))?;
        let header = sto_header(name, rows, &labels);
        sto.write(header.as_bytes())?;
        csv.write(csv_header(&labels).as_bytes())?;
        Ok(TableWriter {
            name: name.to_string(),
            labels,
            declared: rows,
            header_len: header.len() as u64,
            rows: 0,
            sto,
            csv,
            line: String::new(),
        })
    }

    /// Appends one row at time `t` (s).
    ///
    /// # Errors
    /// Writing failed, with the path.
    pub fn push(&mut self, t: f64, row: &[f64]) -> Result<(), String> {
        for (sep, file) in [('\t', &mut self.sto), (',', &mut self.csv)] {
            self.line.clear();
            push_row(&mut self.line, t, row, sep);
            file.write(self.line.as_bytes())?;
        }
        self.rows += 1;
        Ok(())
    }

    /// Rows pushed.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Renames both files over their final names; if fewer rows came than
    /// announced, the `.sto` is first rewritten with the right `nRows` (a
    /// copy of its rows under a new header).
    ///
    /// # Errors
    /// Writing, syncing or renaming failed, with the path.
    pub fn commit(mut self) -> Result<(), String> {
        if self.rows != self.declared {
            let path = self.sto.path.clone();
            let err = |e: std::io::Error| format!("{}: {e}", path.display());
            let mut fixed = Pending::create_at(&path, temporary_as(&path, "tmp-fix"))?;
            fixed.write(sto_header(&self.name, self.rows, &self.labels).as_bytes())?;
            let w = self.sto.file.take().ok_or("written after commit")?;
            let copied = (|| {
                let mut old = w.into_inner().map_err(|e| e.into_error())?;
                old.seek(SeekFrom::Start(self.header_len))?;
                let out = fixed.file.as_mut().ok_or(std::io::ErrorKind::Other)?;
                std::io::copy(&mut old, out).map(|_| ())
            })();
            // the old file is closed; remove it whatever happened
            let _ = fs::remove_file(&self.sto.tmp);
            copied.map_err(err)?;
            self.sto = fixed;
        }
        self.sto.commit()?;
        self.csv.commit()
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
    let tmp = temporary(path);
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

#[cfg(test)]
mod tests {
    use super::*;

    fn table(rows: usize) -> Table {
        Table {
            name: "activations".into(),
            labels: vec!["a".into(), "b".into()],
            time: (0..rows).map(|i| 0.01 * i as f64).collect(),
            rows: (0..rows)
                .map(|i| vec![1.0 / (i as f64 + 3.0), -2.5e-7 * i as f64])
                .collect(),
        }
    }

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("wmido-out-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// Row by row gives the bytes of the in-memory table, for all the rows
    /// announced and for fewer (an interrupted run: `nRows` rewritten);
    /// an uncommitted writer leaves nothing, not even a temporary file.
    #[test]
    fn table_writer_writes_the_tables_bytes() {
        let d = dir("writer");
        for (announced, written) in [(9, 9), (9, 4), (20_000, 3)] {
            for ext in ["sto", "csv"] {
                let _ = fs::remove_file(d.join(format!("activations.{ext}")));
            }
            let t = table(written);
            let mut w = TableWriter::create(&d, &t.name, t.labels.clone(), announced).unwrap();
            for (time, row) in t.time.iter().zip(&t.rows) {
                w.push(*time, row).unwrap();
            }
            assert_eq!(w.rows(), written);
            // nothing under the final names before the commit
            assert!(!d.join("activations.sto").exists());
            w.commit().unwrap();
            assert_eq!(
                fs::read_to_string(d.join("activations.sto")).unwrap(),
                t.to_sto()
            );
            assert_eq!(
                fs::read_to_string(d.join("activations.csv")).unwrap(),
                t.to_csv()
            );
            assert_eq!(names(&d), ["activations.csv", "activations.sto"]);
            let m = crate::formats::motion::read_motion(&d.join("activations.sto")).unwrap();
            assert_eq!(m.frames(), written);
        }
        let d2 = dir("dropped");
        let mut w = TableWriter::create(&d2, "reactions", vec!["x".into()], 5).unwrap();
        w.push(0.0, &[1.0]).unwrap();
        drop(w);
        assert!(names(&d2).is_empty(), "{:?}", names(&d2));
        let _ = fs::remove_dir_all(&d);
        let _ = fs::remove_dir_all(&d2);
    }
}
