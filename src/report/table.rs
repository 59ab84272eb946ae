//! CSV tables: a header row and one row per record, written by the `csv`
//! crate (fields with commas, quotes or newlines are quoted), in memory
//! ([`Table`]) or streamed row by row to a file ([`CsvStream`]). Numbers
//! are written in shortest round-trip form (Ryū, Adams 2018), so a script
//! reads back the exact f64 the tool computed.

use std::io::{self, Write};

/// A CSV table streamed to `W`.
pub struct CsvStream<W: Write> {
    columns: usize,
    writer: csv::Writer<W>,
    buffer: ryu::Buffer,
}

impl<W: Write> CsvStream<W> {
    /// A table streamed to `w`, header first.
    pub fn new<S: AsRef<str>>(w: W, header: &[S]) -> io::Result<Self> {
        let mut writer = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(w);
        writer
            .write_record(header.iter().map(AsRef::as_ref))
            .map_err(io::Error::other)?;
        Ok(Self {
            columns: header.len(),
            writer,
            buffer: ryu::Buffer::new(),
        })
    }

    /// Appends a row of cells, already formatted.
    pub fn row<S: std::fmt::Display>(&mut self, cells: &[S]) -> io::Result<()> {
        debug_assert_eq!(cells.len(), self.columns, "row width must match the header");
        self.writer
            .write_record(cells.iter().map(|c| c.to_string()))
            .map_err(io::Error::other)
    }

    /// Appends a row of numbers, each in shortest round-trip form.
    pub fn numbers(&mut self, cells: &[f64]) -> io::Result<()> {
        debug_assert_eq!(cells.len(), self.columns, "row width must match the header");
        for &c in cells {
            self.writer
                .write_field(self.buffer.format(c))
                .map_err(io::Error::other)?;
        }
        self.writer.write_record(None::<&[u8]>).map_err(io::Error::other)
    }

    /// Flushes and returns the writer.
    pub fn finish(self) -> io::Result<W> {
        self.writer
            .into_inner()
            .map_err(|e| io::Error::other(e.to_string()))
    }
}

/// A CSV table in memory (writing to memory cannot fail).
pub struct Table(CsvStream<Vec<u8>>);

impl Table {
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        let mut writer = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        let _ = writer.write_record(header.iter().map(AsRef::as_ref));
        Self(CsvStream {
            columns: header.len(),
            writer,
            buffer: ryu::Buffer::new(),
        })
    }

    /// Appends a row of cells, already formatted.
    pub fn row<S: std::fmt::Display>(&mut self, cells: &[S]) {
        let _ = self.0.row(cells);
    }

    /// Appends a row of numbers, each in shortest round-trip form.
    pub fn numbers(&mut self, cells: &[f64]) {
        let _ = self.0.numbers(cells);
    }

    pub fn into_string(self) -> String {
        let bytes = self.0.finish().unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A text cell with a comma, a quote and a newline stays one field.
    #[test]
    fn text_cells_are_quoted() {
        let mut t = Table::new(&["value", "x"]);
        t.row(&["a, \"b\"\nc", "1"]);
        let s = t.into_string();
        assert_eq!(s, "value,x\n\"a, \"\"b\"\"\nc\",1\n");
        let mut r = csv::Reader::from_reader(s.as_bytes());
        let rec = r.records().next().unwrap().unwrap();
        assert_eq!(rec.len(), 2);
        assert_eq!(&rec[0], "a, \"b\"\nc");
    }

    #[test]
    fn numbers_round_trip() {
        let mut t = Table::new(&["a", "b"]);
        let x = [0.1 + 0.2, -1.234_567_890_123_456_7e-300];
        t.numbers(&x);
        let s = t.into_string();
        let row = s.lines().nth(1).unwrap();
        let back: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(
            back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            x.map(f64::to_bits)
        );
    }
}
