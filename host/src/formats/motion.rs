//! Motions: generalized coordinates (or any per-frame quantities) over time,
//! read from OpenSim `.mot`/`.sto` files or from CSV.
//!
//! # Formats
//!
//! **OpenSim storage** (`.mot`, `.sto`): a header of lines ending with a line
//! `endheader`, then one line of column labels (tab separated, or whitespace
//! separated when the line has no tab) whose first label is `time`, then one
//! line of numbers per frame (separated by tabs or spaces). Header lines of
//! the form `key=value` are read; the keys understood (case-insensitively)
//! are `nRows` (number of data rows), `nColumns` (number of columns
//! *including* `time`) and `inDegrees` (`yes` or `no`); the older SIMM
//! spellings `datarows N` and `datacolumns N` mean `nRows` and `nColumns`.
//! Other keys (`version=1`, `DataType=double`, …) and free-text lines (the
//! name on the first line, `Units are S.I. units …`) are ignored. When
//! `inDegrees` is absent the angles are read as OpenSim's `Storage` reads
//! them: a `.mot` of no `version` line (SIMM's) in **degrees**, a file of
//! no version with a line `Angles are in degrees.` (or `radians.`) as it
//! says, any other in radians; the reader says which
//! ([`MotionReader::note`], printed on stderr by [`read_motion`] and
//! [`open_motion`]).
//!
//! **CSV**: comma separated; the first line that is neither empty nor a `#`
//! comment holds the column labels, the first of which must be `time`; every
//! later non-empty, non-comment line is a frame. A comment line
//! `# inDegrees=yes` (or `no`) *before* the labels sets the units; without
//! it a CSV motion is in **radians** (and metres). Labels may be wrapped in
//! double quotes, which are removed.
//!
//! In both formats times must increase strictly, every value must be a
//! finite number, every row must have one value per label, and labels must
//! be unique. Every problem is reported as a [`MotionError`] naming the file,
//! the 1-based line, the field and what is wrong; no input makes the reader
//! panic.
//!
//! Files are read line by line ([`MotionReader`], from [`open_motion`]): a
//! recording of any length is checked and passed on row by row without
//! being held whole in memory; [`read_motion`] collects the rows into a
//! [`Motion`].

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

pub use crate::formats::file_error::FileError;

/// A motion: `frames()` samples of `names.len()` columns over time.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// The column labels, without `time` (`names[c]` labels `values[c]`).
    pub names: Vec<String>,
    /// The sample times in seconds, strictly increasing.
    pub time: Vec<f64>,
    /// One vector per column: `values[c][i]` is column `c` at `time[i]`.
    pub values: Vec<Vec<f64>>,
    /// Whether the angles are in degrees (as the file said, or an OpenSim
    /// file without `inDegrees`); see [`Motion::to_radians`].
    pub in_degrees: bool,
    /// The file it was read from and the line of its column labels, for
    /// messages; `None` if it was not read from a file.
    pub labels_at: Option<(String, usize)>,
}

impl Motion {
    /// The values of the column labelled `name` (`"time"` gives the
    /// times), or `None` if there is no such column.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        if name == "time" {
            return Some(&self.time);
        }
        let c = self.names.iter().position(|n| n == name)?;
        self.values.get(c).map(|v| v.as_slice())
    }

    /// The number of frames (rows).
    pub fn frames(&self) -> usize {
        self.time.len()
    }

    /// Converts every non-time column from degrees to radians if the motion
    /// is in degrees, and clears `in_degrees`; does nothing otherwise.
    ///
    /// **Limitation:** every coordinate column is treated as an angle, as
    /// the files carry no per-column units. A motion with translational
    /// coordinates (metres) must therefore not be given in degrees: write it
    /// as a CSV without `# inDegrees=yes` (or an OpenSim file with
    /// `inDegrees=no`) with the angles in radians.
    pub fn to_radians(&mut self) {
        if !self.in_degrees {
            return;
        }
        let k = std::f64::consts::PI / 180.0;
        for col in &mut self.values {
            for v in col.iter_mut() {
                *v *= k;
            }
        }
        self.in_degrees = false;
    }
}

/// The rows of a motion one at a time, `[time, one value per name]`: a
/// [`MotionReader`] reading a file, or [`Motion::rows`] of a motion in
/// memory.
pub trait MotionRows {
    /// The column labels without `time`.
    fn names(&self) -> &[String];
    /// Whether the angles are in degrees.
    fn in_degrees(&self) -> bool;
    /// The next row (s, then the values as given), `None` after the last.
    ///
    /// # Errors
    /// The file's problem, naming its line and field.
    fn next_row(&mut self) -> Result<Option<&[f64]>, MotionError>;
    /// The file the rows come from, for messages (`""`: none, a motion in
    /// memory).
    fn file(&self) -> &str {
        ""
    }
    /// The 1-based line of the column labels, 0 if unknown.
    fn labels_line(&self) -> usize {
        0
    }
}

/// The rows of a [`Motion`] in memory (see [`Motion::rows`]).
pub struct Rows<'a> {
    motion: &'a Motion,
    next: usize,
    row: Vec<f64>,
}

impl Motion {
    /// Its rows one at a time, as a file's [`MotionReader`] gives them.
    pub fn rows(&self) -> Rows<'_> {
        Rows {
            motion: self,
            next: 0,
            row: Vec::with_capacity(1 + self.names.len()),
        }
    }
}

impl MotionRows for Rows<'_> {
    fn names(&self) -> &[String] {
        &self.motion.names
    }

    fn in_degrees(&self) -> bool {
        self.motion.in_degrees
    }

    fn file(&self) -> &str {
        self.motion
            .labels_at
            .as_ref()
            .map_or("", |(f, _)| f.as_str())
    }

    fn labels_line(&self) -> usize {
        self.motion.labels_at.as_ref().map_or(0, |(_, l)| *l)
    }

    fn next_row(&mut self) -> Result<Option<&[f64]>, MotionError> {
        let (m, i) = (self.motion, self.next);
        if i >= m.frames() {
            return Ok(None);
        }
        self.row.clear();
        self.row.push(m.time[i]);
        self.row.extend(m.values.iter().map(|c| c[i]));
        self.next += 1;
        Ok(Some(&self.row))
    }
}

impl<R: BufRead> MotionRows for MotionReader<R> {
    fn names(&self) -> &[String] {
        MotionReader::names(self)
    }

    fn in_degrees(&self) -> bool {
        MotionReader::in_degrees(self)
    }

    fn next_row(&mut self) -> Result<Option<&[f64]>, MotionError> {
        MotionReader::next_row(self)
    }

    fn file(&self) -> &str {
        MotionReader::file(self)
    }

    fn labels_line(&self) -> usize {
        self.labels_line
    }
}

/// Writes `frames` frames of `motion` repeated end to end, as OpenSim
/// storage (the same columns and units): frame `i` holds the values of
/// `motion`'s frame `i mod n` at the time `t₀ + i·Δt`, with `Δt` the
/// motion's mean step, so the time runs on continuously (the last frame of
/// a cycle and the first of the next are one step apart), written to 9
/// decimals (1 ns). Values are written in the shortest form that reads
/// back to the same `f64`, so every cycle holds `motion`'s values exactly. For long test recordings (issue #8:
/// the default abduction repeated to one hour), written row by row.
///
/// # Errors
/// Writing failed.
pub fn write_repeated(
    motion: &Motion,
    frames: usize,
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let n = motion.frames();
    let t0 = motion.time.first().copied().unwrap_or(0.0);
    let dt = if n > 1 {
        (motion.time[n - 1] - t0) / (n - 1) as f64
    } else {
        1.0
    };
    writeln!(
        out,
        "repeated\nversion=1\nnRows={frames}\nnColumns={}",
        motion.names.len() + 1
    )?;
    writeln!(
        out,
        "inDegrees={}\n# {frames} frames: a motion of {n} frames repeated, time continuous\nendheader",
        if motion.in_degrees { "yes" } else { "no" }
    )?;
    write!(out, "time")?;
    for name in &motion.names {
        write!(out, "\t{name}")?;
    }
    writeln!(out)?;
    for i in 0..frames {
        write!(out, "{:.9}", t0 + i as f64 * dt)?;
        for col in &motion.values {
            write!(out, "\t{}", col[i % n])?;
        }
        writeln!(out)?;
    }
    Ok(())
}

/// A motion file that could not be read: where and why (see [`FileError`]).
pub type MotionError = FileError;

fn err(file: &str, line: usize, field: &str, message: impl Into<String>) -> MotionError {
    MotionError {
        file: file.to_string(),
        line,
        field: field.to_string(),
        message: message.into(),
    }
}

/// The two formats (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionFormat {
    /// OpenSim storage (`.mot`, `.sto`).
    OpenSim,
    /// Comma-separated values.
    Csv,
}

/// Reads a motion file, choosing the format by the extension (`.csv`:
/// CSV; `.mot`, `.sto`: OpenSim storage; case-insensitive) and otherwise by
/// the content as [`parse_motion`] does. The whole motion is held in
/// memory; [`open_motion`] reads it row by row instead.
pub fn read_motion(path: &Path) -> Result<Motion, MotionError> {
    open_motion(path)?.into_motion()
}

/// Opens a motion file to read it row by row (see [`MotionReader`]),
/// choosing the format as [`read_motion`] does: by the extension, else by
/// the content (a first pass over the file, holding one line at a time).
/// The header and the column labels are read and checked here; what the
/// reader assumed ([`MotionReader::note`]) is printed on stderr.
///
/// # Errors
/// The file cannot be opened or read, or its header or labels are wrong.
pub fn open_motion(path: &Path) -> Result<MotionReader<BufReader<File>>, MotionError> {
    let name = path.display().to_string();
    let open = || {
        File::open(path)
            .map(BufReader::new)
            .map_err(|e| err(&name, 0, "file", format!("cannot read: {e}")))
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let format = match ext.as_deref() {
        Some("csv") => MotionFormat::Csv,
        Some("mot") | Some("sto") => MotionFormat::OpenSim,
        _ => {
            let mut lines = Lines::new(open()?);
            let (mut endheader, mut first) = (false, None);
            while let Some((_, l)) = lines.next(&name)? {
                if is_endheader(l) {
                    endheader = true;
                    break;
                }
                let l = l.trim();
                if first.is_none() && !l.is_empty() && !l.starts_with('#') {
                    first = Some(l.contains(','));
                }
            }
            match (endheader, first) {
                (false, Some(true)) => MotionFormat::Csv,
                _ => MotionFormat::OpenSim,
            }
        }
    };
    let reader = MotionReader::new(open()?, &name, format)?;
    if let Some(note) = reader.note() {
        crate::note!("{note}");
    }
    Ok(reader)
}

/// Parses a motion from text, choosing the format by the content: OpenSim
/// storage if a line `endheader` is present, CSV if the first line that is
/// neither empty nor a `#` comment contains a comma, OpenSim storage
/// otherwise (which then reports the missing `endheader`). `file` is only
/// used in error messages.
pub fn parse_motion(text: &str, file: &str) -> Result<Motion, MotionError> {
    MotionReader::from_text(text, file)?.into_motion()
}

fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

fn is_endheader(line: &str) -> bool {
    line.trim().eq_ignore_ascii_case("endheader")
}

/// The lines of a text source one at a time, numbered from 1, without
/// their line ending (as `str::lines` splits them), the first without a
/// byte-order mark.
struct Lines<R> {
    src: R,
    buf: String,
    /// The number of the last line read.
    no: usize,
    /// Some line had more than white space.
    content: bool,
}

impl<R: BufRead> Lines<R> {
    /// A header part that is missing: the file is empty, or (when it has
    /// content) `field` and `message`.
    fn missing(&self, file: &str, field: &str, message: &str) -> MotionError {
        if self.content {
            err(file, 0, field, message)
        } else {
            err(file, 0, "file", "the file is empty")
        }
    }

    fn new(src: R) -> Self {
        Lines {
            src,
            buf: String::new(),
            no: 0,
            content: false,
        }
    }

    /// The next line; `file` names the source in errors.
    fn next(&mut self, file: &str) -> Result<Option<(usize, &str)>, MotionError> {
        self.buf.clear();
        let read = self
            .src
            .read_line(&mut self.buf)
            .map_err(|e| err(file, self.no + 1, "file", format!("cannot read: {e}")))?;
        if read == 0 {
            return Ok(None);
        }
        self.no += 1;
        let mut line = self.buf.as_str();
        if self.no == 1 {
            line = strip_bom(line);
        }
        if let Some(l) = line.strip_suffix('\n') {
            line = l.strip_suffix('\r').unwrap_or(l);
        }
        self.content |= !line.trim().is_empty();
        Ok(Some((self.no, line)))
    }
}

/// A motion file's header: the column labels (`time` first), the declared
/// row count and whether angles are in degrees.
struct Header {
    labels: Vec<String>,
    n_rows: Option<Declared>,
    in_degrees: bool,
    /// What was assumed without an `inDegrees` line, for stderr.
    assumed: Option<String>,
    /// The line of the labels.
    labels_line: usize,
}

/// An OpenSim storage header: `key=value` lines (and the SIMM spellings)
/// up to `endheader`, then the line of labels.
fn opensim_header<R: BufRead>(lines: &mut Lines<R>, file: &str) -> Result<Header, MotionError> {
    let (mut n_rows, mut in_degrees) = (None, None);
    let (mut version, mut angles_line) = (None, None);
    let mut n_cols: Option<Declared> = None;
    let mut ended = false;
    while let Some((no, raw)) = lines.next(file)? {
        let line = raw.trim();
        if line.eq_ignore_ascii_case("endheader") {
            ended = true;
            break;
        }
        if let Some((k, v)) = key_value(line) {
            if k.eq_ignore_ascii_case("nRows") {
                n_rows = Some(parse_count(file, no, "nRows", v)?);
            } else if k.eq_ignore_ascii_case("nColumns") {
                n_cols = Some(parse_count(file, no, "nColumns", v)?);
            } else if k.eq_ignore_ascii_case("inDegrees") {
                in_degrees = Some(parse_in_degrees(file, no, v)?);
            } else if k == "version" {
                version = v.trim().parse::<i64>().ok();
            }
            continue;
        }
        match line {
            "Angles are in degrees." => angles_line = Some(true),
            "Angles are in radians." => angles_line = Some(false),
            _ => {}
        }
        // the SIMM spellings `datarows N` / `datacolumns N`
        let mut words = line.split_whitespace();
        if let (Some(k), Some(v), None) = (words.next(), words.next(), words.next()) {
            if k.eq_ignore_ascii_case("datarows") {
                n_rows = Some(parse_count(file, no, "nRows", v)?);
            } else if k.eq_ignore_ascii_case("datacolumns") {
                n_cols = Some(parse_count(file, no, "nColumns", v)?);
            }
        }
    }
    if !ended {
        return Err(lines.missing(
            file,
            "endheader",
            "no `endheader` line: the header is not terminated (truncated file, or not an OpenSim storage file?)",
        ));
    }
    let mut found = None;
    while let Some((no, l)) = lines.next(file)? {
        let l = l.trim();
        if !l.is_empty() {
            let labels: Vec<String> = if l.contains('\t') {
                l.split('\t').map(|s| s.trim().to_string()).collect()
            } else {
                l.split_whitespace().map(str::to_string).collect()
            };
            found = Some((no, labels));
            break;
        }
    }
    let Some((label_line, labels)) = found else {
        return Err(err(
            file,
            0,
            "labels",
            "no line of column labels after `endheader` (truncated file?)",
        ));
    };
    check_labels(file, label_line, &labels)?;
    if let Some(d) = n_cols {
        if d.value != labels.len() {
            return Err(err(
                file,
                d.line,
                "nColumns",
                format!(
                    "the header says {} columns (including time), the labels on line {} give {}",
                    d.value,
                    label_line,
                    labels.len()
                ),
            ));
        }
    }
    let (in_degrees, assumed) = match in_degrees {
        Some(d) => (d, None),
        None => assumed_units(file, version, angles_line),
    };
    Ok(Header {
        labels,
        n_rows,
        in_degrees,
        assumed,
        labels_line: label_line,
    })
}

/// The units OpenSim's `Storage` gives a file without an `inDegrees`
/// line (OpenSim/Common/Storage.cpp, `Storage(fileName)` and
/// `parseHeaders`): a file of no `version` (SIMM's and OpenSim's before
/// version 1) named `.mot` is in degrees ("Motion files from SIMM are in
/// degrees"); one of no version with a line `Angles are in degrees.` (or
/// `radians.`) is as it says; any other is in radians, `Storage`'s
/// default. With the note saying which.
fn assumed_units(
    file: &str,
    version: Option<i64>,
    angles_line: Option<bool>,
) -> (bool, Option<String>) {
    let old = version.is_none_or(|v| v < 1);
    let mot = file.to_ascii_lowercase().ends_with(".mot");
    let degrees = old && (mot || angles_line == Some(true));
    let unit = if degrees { "degrees" } else { "radians" };
    let why = match (old, mot, angles_line) {
        (true, true, _) => "",
        (true, false, Some(_)) => " (its `Angles are in …` line)",
        (true, false, None) => " (a file of no version not named .mot)",
        (false, _, _) => " (a file of version 1 or later)",
    };
    (
        degrees,
        Some(format!(
            "{file}: no inDegrees line; angles read as {unit}, as OpenSim does{why}"
        )),
    )
}

#[cfg(test)]
#[test]
fn units_without_in_degrees_as_opensim() {
    assert!(assumed_units("a.mot", None, None).0);
    assert!(assumed_units("a.MOT", Some(0), Some(false)).0);
    assert!(!assumed_units("a.sto", None, None).0);
    assert!(assumed_units("a.sto", None, Some(true)).0);
    assert!(!assumed_units("a.mot", Some(1), None).0);
    assert!(!assumed_units("a.mot", Some(1), Some(true)).0);
    assert_eq!(
        assumed_units("a.mot", None, None).1.unwrap(),
        "a.mot: no inDegrees line; angles read as degrees, as OpenSim does"
    );
}

/// A CSV header: `# inDegrees=...` comments, then the line of labels.
fn csv_header<R: BufRead>(lines: &mut Lines<R>, file: &str) -> Result<Header, MotionError> {
    let mut in_degrees = false;
    let mut header = None;
    while let Some((no, raw)) = lines.next(file)? {
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(comment) = line.strip_prefix('#') {
            if let Some((k, v)) = key_value(comment) {
                if k.eq_ignore_ascii_case("inDegrees") {
                    in_degrees = parse_in_degrees(file, no, v)?;
                }
            }
            continue;
        }
        header = Some((
            no,
            line.split(',')
                .map(|s| unquote(s).to_string())
                .collect::<Vec<String>>(),
        ));
        break;
    }
    let Some((label_line, labels)) = header else {
        return Err(lines.missing(
            file,
            "labels",
            "no header line of column labels (only comments)",
        ));
    };
    check_labels(file, label_line, &labels)?;
    Ok(Header {
        labels,
        n_rows: None,
        in_degrees,
        assumed: None,
        labels_line: label_line,
    })
}

/// A header count (`nRows`/`nColumns`) and the line it was given on.
#[derive(Clone, Copy)]
struct Declared {
    value: usize,
    line: usize,
}

fn parse_count(file: &str, line: usize, key: &str, value: &str) -> Result<Declared, MotionError> {
    value
        .trim()
        .parse::<usize>()
        .map(|value| Declared { value, line })
        .map_err(|_| {
            err(
                file,
                line,
                key,
                format!("`{}` is not a non-negative whole number", value.trim()),
            )
        })
}

fn parse_in_degrees(file: &str, line: usize, value: &str) -> Result<bool, MotionError> {
    let v = value.trim();
    if v.eq_ignore_ascii_case("yes") {
        Ok(true)
    } else if v.eq_ignore_ascii_case("no") {
        Ok(false)
    } else {
        Err(err(
            file,
            line,
            "inDegrees",
            format!("`{v}` is neither `yes` nor `no`"),
        ))
    }
}

/// Splits `key=value` if the key is a single word; `None` for free text.
fn key_value(line: &str) -> Option<(&str, &str)> {
    let (k, v) = line.split_once('=')?;
    let k = k.trim();
    if k.is_empty() || k.chars().any(char::is_whitespace) {
        return None;
    }
    Some((k, v.trim()))
}

/// Parses an OpenSim storage file (`.mot`/`.sto`, see the [module
/// docs](self)). `file` is only used in error messages.
pub fn parse_opensim(text: &str, file: &str) -> Result<Motion, MotionError> {
    MotionReader::new(text.as_bytes(), file, MotionFormat::OpenSim)?.into_motion()
}

/// Parses a CSV motion (see the [module docs](self); radians unless a
/// `# inDegrees=yes` comment precedes the labels). `file` is only used in
/// error messages.
pub fn parse_csv(text: &str, file: &str) -> Result<Motion, MotionError> {
    MotionReader::new(text.as_bytes(), file, MotionFormat::Csv)?.into_motion()
}

/// The fields of a data line: white-space separated (OpenSim) or comma
/// separated and trimmed (CSV).
fn fields(format: MotionFormat, line: &str) -> impl Iterator<Item = &str> {
    let (ws, csv) = match format {
        MotionFormat::OpenSim => (Some(line.split_whitespace()), None),
        MotionFormat::Csv => (None, Some(line.split(',').map(str::trim))),
    };
    ws.into_iter().flatten().chain(csv.into_iter().flatten())
}

fn unquote(s: &str) -> &str {
    let s = s.trim();
    s.strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .unwrap_or(s)
        .trim()
}

/// A motion read row by row, holding one line and one row at a time: the
/// reader of every motion file (what [`read_motion`] and the `parse_*`
/// functions collect into a [`Motion`]). The header and labels are read
/// and checked when it is made; each [`MotionReader::next_row`] reads and
/// checks one row (one value per label, every value a finite number, times
/// strictly increasing); the end of the file checks that there was a row
/// and, for OpenSim storage, that `nRows` agrees. Every problem is a
/// [`MotionError`] naming the file, the line and the field, as soon as the
/// line is read.
pub struct MotionReader<R> {
    lines: Lines<R>,
    file: String,
    format: MotionFormat,
    /// The labels, `time` first.
    labels: Vec<String>,
    in_degrees: bool,
    /// What the reader assumed (no `inDegrees` line), for stderr.
    note: Option<String>,
    labels_line: usize,
    n_rows: Option<Declared>,
    /// The last time and its line.
    prev: Option<(f64, usize)>,
    rows: usize,
    row: Vec<f64>,
    done: bool,
}

impl<'a> MotionReader<&'a [u8]> {
    /// A reader of `text`, its format chosen by the content as
    /// [`parse_motion`] does.
    ///
    /// # Errors
    /// As [`MotionReader::new`].
    pub fn from_text(text: &'a str, file: &str) -> Result<Self, MotionError> {
        let body = strip_bom(text);
        let format = if body.lines().any(is_endheader) {
            MotionFormat::OpenSim
        } else {
            match body
                .lines()
                .map(str::trim)
                .find(|l| !l.is_empty() && !l.starts_with('#'))
            {
                Some(l) if l.contains(',') => MotionFormat::Csv,
                _ => MotionFormat::OpenSim,
            }
        };
        MotionReader::new(body.as_bytes(), file, format)
    }
}

impl<R: BufRead> MotionReader<R> {
    /// Reads the header and labels of `src` in `format`; `file` names it in
    /// errors.
    ///
    /// # Errors
    /// An empty file, a bad header (OpenSim: no `endheader`, a bad
    /// `nRows`/`nColumns`/`inDegrees`; CSV: a bad `# inDegrees`), missing,
    /// empty or duplicate labels, no `time` first, or `nColumns` against the
    /// labels.
    pub fn new(src: R, file: &str, format: MotionFormat) -> Result<Self, MotionError> {
        let mut lines = Lines::new(src);
        let Header {
            labels,
            n_rows,
            in_degrees,
            assumed: note,
            labels_line,
        } = match format {
            MotionFormat::OpenSim => opensim_header(&mut lines, file)?,
            MotionFormat::Csv => csv_header(&mut lines, file)?,
        };
        Ok(MotionReader {
            note,
            labels_line,
            lines,
            file: file.to_string(),
            format,
            row: Vec::with_capacity(labels.len()),
            labels,
            in_degrees,
            n_rows,
            prev: None,
            rows: 0,
            done: false,
        })
    }

    /// The column labels without `time`, in file order.
    pub fn names(&self) -> &[String] {
        &self.labels[1..]
    }

    /// Whether the angles are in degrees: as the file says, or (OpenSim
    /// storage without an `inDegrees` line) as OpenSim reads it.
    pub fn in_degrees(&self) -> bool {
        self.in_degrees
    }

    /// What the reader assumed that the file did not say, one line for
    /// stderr: `<file>: no inDegrees line; angles read as degrees, as
    /// OpenSim does` (or radians, and why); `None` when the file said it.
    pub fn note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// The file's name, as given.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The next row, `[time, one value per name]` (s, then the values as
    /// written), or `None` after the last.
    ///
    /// # Errors
    /// The row's line names the problem: a wrong number of values, a value
    /// that is not a finite number, a time not after the previous one; at
    /// the end: no rows at all, or a row count against `nRows`; or the file
    /// could not be read.
    pub fn next_row(&mut self) -> Result<Option<&[f64]>, MotionError> {
        if self.done {
            return Ok(None);
        }
        let MotionReader {
            lines,
            file,
            format,
            labels,
            n_rows,
            prev,
            rows,
            row,
            done,
            ..
        } = self;
        let file = file.as_str();
        loop {
            let Some((no, line)) = lines.next(file)? else {
                *done = true;
                if *rows == 0 {
                    return Err(err(
                        file,
                        0,
                        "data",
                        "no data rows after the column labels (truncated file?)",
                    ));
                }
                if let Some(d) = n_rows {
                    if d.value != *rows {
                        return Err(err(
                            file,
                            d.line,
                            "nRows",
                            format!("the header says {} rows, the data has {}", d.value, rows),
                        ));
                    }
                }
                return Ok(None);
            };
            let l = line.trim();
            if l.is_empty() || (*format == MotionFormat::Csv && l.starts_with('#')) {
                continue;
            }
            let count = fields(*format, l).count();
            if count != labels.len() {
                *done = true;
                return Err(err(
                    file,
                    no,
                    "row",
                    format!(
                        "expected {} values (one per column label), got {}",
                        labels.len(),
                        count
                    ),
                ));
            }
            row.clear();
            for (c, (text, label)) in fields(*format, l).zip(labels.iter()).enumerate() {
                let v: f64 = text
                    .parse()
                    .map_err(|_| err(file, no, label, format!("`{text}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(
                        file,
                        no,
                        label,
                        format!("`{text}` is not a finite number (NaN or infinity)"),
                    ));
                }
                if c == 0 {
                    if let Some((t0, l0)) = *prev {
                        if !(v > t0) {
                            return Err(err(
                                file,
                                no,
                                "time",
                                format!(
                                    "time {v} is not after the previous time {t0} (line {l0}); times must increase strictly"
                                ),
                            ));
                        }
                    }
                    *prev = Some((v, no));
                }
                row.push(v);
            }
            *rows += 1;
            return Ok(Some(&row[..]));
        }
    }

    /// Reads the remaining rows into a [`Motion`].
    ///
    /// # Errors
    /// As [`MotionReader::next_row`].
    pub fn into_motion(mut self) -> Result<Motion, MotionError> {
        let mut time = Vec::new();
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); self.labels.len() - 1];
        while let Some(row) = self.next_row()? {
            time.push(row[0]);
            for (col, v) in values.iter_mut().zip(&row[1..]) {
                col.push(*v);
            }
        }
        Ok(Motion {
            names: self.labels[1..].to_vec(),
            time,
            values,
            in_degrees: self.in_degrees,
            labels_at: Some((self.file.clone(), self.labels_line)),
        })
    }
}

fn check_labels(file: &str, line: usize, labels: &[String]) -> Result<(), MotionError> {
    match labels.first() {
        Some(first) if first.eq_ignore_ascii_case("time") => {}
        other => {
            let found = other.map(String::as_str).unwrap_or("");
            let also = if labels.iter().any(|l| l.eq_ignore_ascii_case("time")) {
                " (`time` must be the first column)"
            } else {
                ""
            };
            return Err(err(
                file,
                line,
                "time",
                format!("no `time` column: the first column label is `{found}`{also}"),
            ));
        }
    }
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (c, label) in labels.iter().enumerate() {
        if label.is_empty() {
            return Err(err(
                file,
                line,
                "labels",
                format!("column {} has an empty label", c + 1),
            ));
        }
        let key = if c == 0 { "time" } else { label.as_str() };
        if let Some(prev) = seen.insert(key, c) {
            return Err(err(
                file,
                line,
                label,
                format!(
                    "duplicate column label (columns {} and {})",
                    prev + 1,
                    c + 1
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// The shared OpenSim example folder, or `None` (with a note) if it is
    /// missing; missing data fails the test when `CI=true`.
    fn opensim_dir() -> Option<PathBuf> {
        let dir = match std::env::var_os("WMIDO_OPENSIM_DATA") {
            Some(d) => PathBuf::from(d),
            None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/opensim"),
        };
        if dir.is_dir() {
            return Some(dir);
        }
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!(
                "OpenSim example data not found at {} (set WMIDO_OPENSIM_DATA)",
                dir.display()
            );
        }
        crate::note!(
            "note: skipping, OpenSim example data not found at {} (set WMIDO_OPENSIM_DATA)",
            dir.display()
        );
        None
    }

    fn parse_err(text: &str) -> MotionError {
        match parse_motion(text, "t.mot") {
            Ok(m) => panic!("expected an error, got {m:?}"),
            Err(e) => e,
        }
    }

    const MOT: &str = "Coordinates\nversion=1\nnRows=3\nnColumns=3\ninDegrees=yes\n\
        Units are S.I. units\nendheader\ntime\ta\tb\n\
        0.0\t1.0\t2.0\n0.5\t3.0\t4.0\n1.0\t5.0\t6.0\n";

    #[test]
    fn reads_arm26_inverse_kinematics() {
        let Some(dir) = opensim_dir() else { return };
        let mut m = read_motion(&dir.join("arm26/arm26_InverseKinematics.mot")).unwrap();
        assert_eq!(m.names, ["r_shoulder_elev", "r_elbow_flex"]);
        assert_eq!(m.frames(), 121);
        assert!(m.in_degrees);
        assert_eq!(m.time[0], 0.0);
        assert_eq!(m.time[120], 1.0);
        assert_eq!(m.time[1], 0.00833333);
        assert_eq!(m.column("r_shoulder_elev").unwrap()[0], -0.03394423);
        assert_eq!(m.column("r_elbow_flex").unwrap()[120], 90.17066638);
        assert!(m.column("nope").is_none());
        m.to_radians();
        assert!(!m.in_degrees);
        let e = m.column("r_elbow_flex").unwrap()[120];
        assert!((e - 90.17066638f64.to_radians()).abs() < 1e-15);
        assert_eq!(m.time[120], 1.0, "time is not converted");
    }

    #[test]
    fn reads_arm26_storage_results() {
        let Some(dir) = opensim_dir() else { return };
        let id = read_motion(&dir.join("arm26/id_filtered/arm26_InverseDynamics.sto")).unwrap();
        assert_eq!(id.names, ["r_shoulder_elev_moment", "r_elbow_flex_moment"]);
        assert_eq!(id.frames(), 121);
        assert!(!id.in_degrees);
        assert_eq!(id.time[0], -0.0000002);
        assert_eq!(id.column("r_shoulder_elev_moment").unwrap()[1], 0.28479618);
        let muscles = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"];
        for f in [
            "arm26_StaticOptimization_activation.sto",
            "arm26_StaticOptimization_force.sto",
        ] {
            let m = read_motion(&dir.join("arm26/so_physiological").join(f)).unwrap();
            assert_eq!(m.names, muscles, "{f}");
            assert_eq!(m.frames(), 121, "{f}");
            assert_eq!(m.values.len(), 6);
            assert!(m.values.iter().all(|c| c.len() == 121));
            assert!(!m.in_degrees);
        }
        let a = read_motion(
            &dir.join("arm26/so_physiological/arm26_StaticOptimization_activation.sto"),
        )
        .unwrap();
        assert_eq!(a.column("BRA").unwrap()[0], 0.00296587);
    }

    #[test]
    fn parses_small_mot_and_simm_header() {
        let m = parse_motion(MOT, "t.mot").unwrap();
        assert_eq!(m.names, ["a", "b"]);
        assert_eq!(m.time, [0.0, 0.5, 1.0]);
        assert_eq!(m.values, vec![vec![1.0, 3.0, 5.0], vec![2.0, 4.0, 6.0]]);
        assert!(m.in_degrees);
        // whitespace-separated labels, CRLF, SIMM counts, no inDegrees
        let simm = "walk\r\ndatacolumns 2\r\ndatarows 2\r\nrange 0 1\r\nendheader\r\n\
                    time  q\r\n0 1\r\n1 2\r\n\r\n";
        let m = parse_motion(simm, "s.mot").unwrap();
        assert_eq!(m.names, ["q"]);
        assert_eq!(m.column("q").unwrap(), [1.0, 2.0]);
        assert!(m.in_degrees, "no inDegrees: degrees, as OpenSim");
        let e = parse_err("datarows 3\nendheader\ntime q\n0 1\n1 2\n");
        assert_eq!((e.line, e.field.as_str()), (1, "nRows"));
    }

    #[test]
    fn parses_csv_radians_by_default() {
        let csv = "# a generated motion\n\ntime, a ,\"b\"\n0,1,2\n# mid comment\n0.01,3,4\n";
        let m = parse_motion(csv, "m.csv").unwrap();
        assert_eq!(m.names, ["a", "b"]);
        assert_eq!(m.time, [0.0, 0.01]);
        assert_eq!(m.column("b").unwrap(), [2.0, 4.0]);
        assert!(!m.in_degrees);
        let m = parse_csv("# inDegrees=yes\ntime,a\n0,180\n", "m.csv").unwrap();
        assert!(m.in_degrees);
        let mut m2 = m.clone();
        m2.to_radians();
        assert!((m2.values[0][0] - std::f64::consts::PI).abs() < 1e-15);
        m2.to_radians(); // idempotent once in radians
        assert!((m2.values[0][0] - std::f64::consts::PI).abs() < 1e-15);
    }

    #[test]
    fn read_motion_by_extension_and_missing_file() {
        let dir = std::env::temp_dir();
        let p = dir.join(format!("wmido-motion-{}.csv", std::process::id()));
        std::fs::write(&p, "time,x\n0,1\n1,2\n").unwrap();
        let m = read_motion(&p).unwrap();
        std::fs::remove_file(&p).ok();
        assert_eq!(m.column("x").unwrap(), [1.0, 2.0]);
        // a .mot without endheader is read as OpenSim and says so
        let p = dir.join(format!("wmido-motion-{}.mot", std::process::id()));
        std::fs::write(&p, "time,x\n0,1\n").unwrap();
        let e = read_motion(&p).unwrap_err();
        std::fs::remove_file(&p).ok();
        assert_eq!(e.field, "endheader");
        let e = read_motion(Path::new("/nonexistent/wmido/x.mot")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (0, "file"));
    }

    #[test]
    fn display_format() {
        let e = err("a.mot", 12, "time", "bad");
        assert_eq!(e.to_string(), "a.mot:12: time: bad");
        let _: &dyn std::error::Error = &e;
    }

    #[test]
    fn error_empty_or_truncated() {
        let e = parse_err("");
        assert_eq!((e.line, e.field.as_str()), (0, "file"));
        let e = parse_err("  \n\n");
        assert_eq!(e.field, "file");
        // header not terminated
        let e = parse_err("Coordinates\nversion=1\nnRows=3\n");
        assert_eq!((e.line, e.field.as_str()), (0, "endheader"));
        assert!(e.message.contains("endheader"));
        // no labels
        let e = parse_err("version=1\nendheader\n\n");
        assert_eq!((e.line, e.field.as_str()), (0, "labels"));
        // no data rows
        let e = parse_err("version=1\nendheader\ntime\ta\n");
        assert_eq!((e.line, e.field.as_str()), (0, "data"));
        let e = parse_err("# only\ntime,a\n\n");
        assert_eq!(e.field, "data");
        let e = parse_csv("# only a comment\n", "x.csv").unwrap_err();
        assert_eq!(e.field, "labels");
    }

    #[test]
    fn error_wrong_column_count() {
        let e = parse_err("endheader\ntime\ta\tb\n0 1 2\n1 2\n");
        assert_eq!((e.line, e.field.as_str()), (4, "row"));
        assert!(e.message.contains("expected 3"), "{e}");
        assert!(e.message.contains("got 2"), "{e}");
        let e = parse_err("time,a\n0,1\n1,2,3\n");
        assert_eq!((e.line, e.field.as_str()), (3, "row"));
        assert!(e.message.contains("expected 2") && e.message.contains("got 3"));
    }

    #[test]
    fn error_non_numeric() {
        let e = parse_err("endheader\ntime\tknee\n0\t1\n1\tabc\n");
        assert_eq!((e.line, e.field.as_str()), (4, "knee"));
        assert!(e.message.contains("`abc` is not a number"), "{e}");
        let e = parse_err("time,knee\n0,\n");
        assert_eq!((e.line, e.field.as_str()), (2, "knee"));
        let e = parse_err("time,knee\nx,1\n");
        assert_eq!((e.line, e.field.as_str()), (2, "time"));
    }

    #[test]
    fn error_nan_or_infinity() {
        for bad in ["NaN", "inf", "-infinity", "1e400"] {
            let e = parse_err(&format!("endheader\ntime\thip\n0\t1\n1\t{bad}\n"));
            assert_eq!((e.line, e.field.as_str()), (4, "hip"), "{bad}");
            assert!(e.message.contains("not a finite number"), "{e}");
        }
    }

    #[test]
    fn error_time_not_increasing() {
        let e = parse_err("endheader\ntime\ta\n0\t1\n0.5\t1\n0.5\t2\n");
        assert_eq!((e.line, e.field.as_str()), (5, "time"));
        assert!(e
            .message
            .contains("0.5 is not after the previous time 0.5 (line 4)"));
        let e = parse_err("time,a\n1,0\n0.25,0\n");
        assert_eq!(e.line, 3);
        assert!(e.message.contains("time 0.25") && e.message.contains("time 1"));
    }

    #[test]
    fn error_missing_time() {
        let e = parse_err("endheader\nt\ta\n0\t1\n");
        assert_eq!((e.line, e.field.as_str()), (2, "time"));
        assert!(e.message.contains("first column label is `t`"));
        let e = parse_err("a,time\n0,1\n");
        assert_eq!((e.line, e.field.as_str()), (1, "time"));
        assert!(e.message.contains("must be the first"));
    }

    #[test]
    fn error_duplicate_names() {
        let e = parse_err("endheader\ntime\tknee\thip\tknee\n0\t1\t2\t3\n");
        assert_eq!((e.line, e.field.as_str()), (2, "knee"));
        assert!(e.message.contains("columns 2 and 4"), "{e}");
        let e = parse_err("time,x,time\n0,1,2\n");
        assert_eq!(e.field, "time");
        let e = parse_err("time,,x\n0,1,2\n");
        assert_eq!(e.field, "labels");
    }

    #[test]
    fn error_header_counts_disagree() {
        let e = parse_err(&MOT.replace("nRows=3", "nRows=4"));
        assert_eq!((e.line, e.field.as_str()), (3, "nRows"));
        assert!(e.message.contains("says 4 rows") && e.message.contains("has 3"));
        let e = parse_err(&MOT.replace("nColumns=3", "nColumns=2"));
        assert_eq!((e.line, e.field.as_str()), (4, "nColumns"));
        assert!(e.message.contains("says 2 columns") && e.message.contains("give 3"));
        let e = parse_err(&MOT.replace("nRows=3", "nRows=three"));
        assert_eq!((e.line, e.field.as_str()), (3, "nRows"));
        let e = parse_err(&MOT.replace("nRows=3", "nRows=99999999999999999999999"));
        assert_eq!(e.field, "nRows");
    }

    #[test]
    fn error_in_degrees_not_yes_no() {
        let e = parse_err(&MOT.replace("inDegrees=yes", "inDegrees=maybe"));
        assert_eq!((e.line, e.field.as_str()), (5, "inDegrees"));
        assert!(e.message.contains("`maybe`"));
        let e = parse_err("# inDegrees=1\ntime,a\n0,1\n");
        assert_eq!((e.line, e.field.as_str()), (1, "inDegrees"));
        let m = parse_motion(&MOT.replace("inDegrees=yes", "inDegrees=No"), "t").unwrap();
        assert!(!m.in_degrees);
    }

    #[test]
    fn never_panics_on_garbage() {
        let garbage = [
            "",
            "\u{feff}",
            "endheader",
            "endheader\n",
            "time",
            "time\n",
            "time\n1\n",
            "=\n=\nendheader\n=\n",
            "nRows=\nendheader\ntime\n0\n",
            "nColumns=-1\nendheader\n",
            "inDegrees=\nendheader\n",
            ",,,\n,,,\n",
            "#\n#\n#inDegrees=yes\n",
            "time,\n",
            "\t\t\n\t\t\nendheader\n\t\t\n",
            "endheader\ntime\ta\n0\t1\t\n",
            "\0\0\0\u{1}\u{7f}ä€𝄞\n",
            "time,a\n1e308,1\n1e309,2\n",
            "time,a\n-0,1\n0,2\n",
            "endheaderendheader\nendheader\nendheader\n",
        ];
        for g in garbage {
            let _ = parse_motion(g, "g");
            let _ = parse_opensim(g, "g");
            let _ = parse_csv(g, "g");
        }
        // every truncation and some seeded corruptions of a valid file
        let mut seed = 12345u64;
        for text in [MOT, "# inDegrees=yes\ntime,a,b\n0,1,2\n1,3,4\n"] {
            for (i, _) in text.char_indices() {
                let _ = parse_motion(&text[..i], "g");
            }
            let chars: Vec<char> = text.chars().collect();
            let alphabet = [
                '\n', '\t', ',', '=', '#', ' ', '-', 'e', '.', '0', 'x', '\r',
            ];
            for _ in 0..500 {
                let mut c = chars.clone();
                for _ in 0..3 {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let pos = (seed >> 33) as usize % c.len();
                    let ch = alphabet[(seed >> 20) as usize % alphabet.len()];
                    c[pos] = ch;
                }
                let s: String = c.into_iter().collect();
                let _ = parse_motion(&s, "g");
            }
        }
    }

    /// A long file read row by row: the rows before a bad line come out,
    /// then the error names the file, the line and the column; a line that
    /// is not UTF-8 is named too.
    #[test]
    fn reads_row_by_row_and_names_the_bad_line() {
        let dir = std::env::temp_dir();
        let p = dir.join(format!("wmido-motion-rows-{}.sto", std::process::id()));
        let mut text = String::from("rows\nendheader\ntime\thip\tknee\n");
        for i in 0..5000 {
            let knee = if i == 2999 {
                "NaN".to_string()
            } else {
                format!("{}", 0.5 * i as f64)
            };
            text.push_str(&format!("{}\t{}\t{knee}\n", 0.01 * i as f64, i));
        }
        std::fs::write(&p, &text).unwrap();
        let mut r = open_motion(&p).unwrap();
        assert_eq!(r.names(), ["hip", "knee"]);
        assert!(!r.in_degrees());
        let mut rows = 0;
        let e = loop {
            match r.next_row() {
                Ok(Some(row)) => {
                    assert_eq!(row, [0.01 * rows as f64, rows as f64, 0.5 * rows as f64]);
                    rows += 1;
                }
                Ok(None) => panic!("the NaN was not reported"),
                Err(e) => break e,
            }
        };
        assert_eq!(rows, 2999);
        // lines 1-3 are the header and labels: row i is line 4 + i
        assert_eq!((e.line, e.field.as_str()), (3003, "knee"), "{e}");
        assert!(e.message.contains("`NaN` is not a finite number"), "{e}");
        assert!(e.file.ends_with(".sto"));
        // invalid UTF-8 on line 5
        let mut bytes = b"endheader\ntime\tx\n0\t1\n1\t2\n2\t\xff\n".to_vec();
        bytes.extend_from_slice(b"3\t4\n");
        std::fs::write(&p, &bytes).unwrap();
        let e = read_motion(&p).unwrap_err();
        std::fs::remove_file(&p).ok();
        assert_eq!((e.line, e.field.as_str()), (5, "file"), "{e}");
        assert!(e.message.starts_with("cannot read"), "{e}");
    }

    /// A repeated motion reads back with the right number of frames, the
    /// values of every cycle bit for bit the original's and the time
    /// continuous and uniform.
    #[test]
    fn repeated_motion_reads_back() {
        let m = parse_motion(MOT, "t.mot").unwrap();
        let mut text = Vec::new();
        write_repeated(&m, 8, &mut text).unwrap();
        let r = parse_motion(std::str::from_utf8(&text).unwrap(), "r.mot").unwrap();
        assert_eq!(
            (r.frames(), r.names.clone(), r.in_degrees),
            (8, m.names.clone(), true)
        );
        for i in 0..8 {
            assert_eq!(r.time[i], 0.5 * i as f64);
            for c in 0..2 {
                assert_eq!(r.values[c][i].to_bits(), m.values[c][i % 3].to_bits());
            }
        }
    }
}
