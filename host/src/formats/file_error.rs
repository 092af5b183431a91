//! The one error type of every input-file reader: where (file, line, field)
//! and what was expected.

use std::fmt;
use std::path::Path;

/// A file that could not be read, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileError {
    /// The file, as given.
    pub file: String,
    /// The 1-based line of the problem, 0 if it concerns no single line.
    pub line: usize,
    /// The field, key, column label or part of the file concerned.
    pub field: String,
    /// What is wrong and what was expected, in words.
    pub message: String,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}: {}: {}",
            self.file, self.line, self.field, self.message
        )
    }
}

impl std::error::Error for FileError {}

/// Reads `path` as text: its name as given (for messages) and its
/// contents.
///
/// # Errors
/// The file cannot be read: a [`FileError`] on line 0, field `file`, with
/// `message` made of the I/O error.
pub fn read_text(
    path: &Path,
    message: impl FnOnce(std::io::Error) -> String,
) -> Result<(String, String), FileError> {
    let file = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((file, text)),
        Err(e) => Err(FileError {
            file,
            line: 0,
            field: "file".into(),
            message: message(e),
        }),
    }
}

/// Parses `text` (the contents of `file`) as XML.
///
/// # Errors
/// Malformed XML: a [`FileError`] naming `file`, the line and field `XML`.
pub fn parse_xml<'t>(text: &'t str, file: &str) -> Result<roxmltree::Document<'t>, FileError> {
    roxmltree::Document::parse(text).map_err(|e| FileError {
        file: file.to_string(),
        line: e.pos().row as usize,
        field: "XML".into(),
        message: e.to_string(),
    })
}
