//! The one error type of every input-file reader: where (file, line, field)
//! and what was expected.

use std::fmt;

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
