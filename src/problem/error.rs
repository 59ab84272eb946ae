//! Errors of reading a problem file: every one names the file, the line and
//! column, the key, and what was wrong (allowed range and value found).

use std::ops::Range;
use std::path::{Path, PathBuf};

/// A problem file could not be turned into a valid [`crate::problem::Problem`].
#[derive(Debug, thiserror::Error)]
pub enum ProblemError {
    /// The file could not be read at all.
    #[error("{}: cannot read the problem file", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is larger than any problem file can be.
    #[error("{}: is larger than {limit_bytes} bytes, the most a problem file may hold", path.display())]
    TooLarge { path: PathBuf, limit_bytes: u64 },
    /// The file was read, but something in it is wrong.
    #[error(transparent)]
    Input(#[from] InputError),
}

/// One located mistake in a problem file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    pub file: PathBuf,
    /// 1-based line of the offending value.
    pub line: usize,
    /// 1-based column (in characters) of the offending value.
    pub column: usize,
    /// Dotted key with 1-based list indices, e.g. `links[2].elements`.
    pub key: String,
    /// What is wrong, e.g. `must be ≥ 1, got 0`.
    pub message: String,
    /// The source line, for the caret display.
    pub source_line: String,
}

impl std::error::Error for InputError {}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}: {}",
            self.file.display(),
            self.line,
            self.column,
            self.key,
            self.message
        )?;
        if !self.source_line.is_empty() {
            let gutter = self.line.to_string().len();
            write!(
                f,
                "\n{:gutter$} |\n{} | {}\n{:gutter$} | {:>col$}",
                "",
                self.line,
                self.source_line,
                "",
                "^",
                col = self.column
            )?;
        }
        Ok(())
    }
}

/// Turns byte spans of one source text into located [`InputError`]s.
#[derive(Debug, Clone)]
pub struct SourceMap<'a> {
    file: &'a Path,
    text: &'a str,
}

impl<'a> SourceMap<'a> {
    pub fn new(file: &'a Path, text: &'a str) -> Self {
        Self { file, text }
    }

    /// An error at `span` (a byte range of the text) about `key`.
    pub fn error(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> InputError {
        let start = span.start.min(self.text.len());
        let line_start = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = self.text[start..]
            .find('\n')
            .map_or(self.text.len(), |i| start + i);
        let (line, column) = self.position(start);
        InputError {
            file: self.file.to_path_buf(),
            line,
            column,
            key: key.to_string(),
            message: message.into(),
            source_line: self.text[line_start..line_end].trim_end().to_string(),
        }
    }

    /// The text of `span`, empty where it is not one of the text.
    pub fn slice(&self, span: Range<usize>) -> &str {
        self.text.get(span).unwrap_or("")
    }

    /// The line and column (1-based, in characters) of byte `offset`.
    pub fn position(&self, offset: usize) -> (usize, usize) {
        let start = offset.min(self.text.len());
        let line_start = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        (
            self.text[..start].matches('\n').count() + 1,
            self.text[line_start..start].chars().count() + 1,
        )
    }
}
