//! CSV tables of numbers: a header row and one row per record. Numbers are
//! written in Rust's shortest round-trip form, so a script reads back the
//! exact f64 the tool computed.

use std::fmt::Write;

/// A CSV table under construction.
#[derive(Debug, Clone)]
pub struct Table {
    columns: usize,
    text: String,
}

impl Table {
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        let text = header.iter().map(AsRef::as_ref).collect::<Vec<_>>().join(",") + "\n";
        Self {
            columns: header.len(),
            text,
        }
    }

    /// Appends a row of cells, already formatted.
    pub fn row<S: std::fmt::Display>(&mut self, cells: &[S]) {
        debug_assert_eq!(cells.len(), self.columns, "row width must match the header");
        for (i, c) in cells.iter().enumerate() {
            let sep = if i + 1 == cells.len() { "\n" } else { "," };
            let _ = write!(self.text, "{c}{sep}");
        }
    }

    pub fn into_string(self) -> String {
        self.text
    }
}
