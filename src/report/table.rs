//! CSV tables of numbers: a header row and one row per record. Numbers are
//! written in shortest round-trip form, so a script reads back the exact
//! f64 the tool computed.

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

    /// Appends a row of numbers, each in shortest round-trip form (Ryū,
    /// Adams 2018: the same digits as `Display`, written faster).
    pub fn numbers(&mut self, cells: &[f64]) {
        debug_assert_eq!(cells.len(), self.columns, "row width must match the header");
        let mut buffer = ryu::Buffer::new();
        for (i, &c) in cells.iter().enumerate() {
            self.text.push_str(buffer.format(c));
            self.text.push(if i + 1 == cells.len() { '\n' } else { ',' });
        }
    }

    pub fn into_string(self) -> String {
        self.text
    }
}
