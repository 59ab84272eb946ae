//! CSV tables: a header row and one row per record, written by the `csv`
//! crate (fields with commas, quotes or newlines are quoted), in memory
//! ([`Table`]) or streamed row by row to a file ([`CsvStream`]). Numbers
//! are written in shortest round-trip form (Żmij, Zverovich 2025), so a
//! script reads back the exact f64 the tool computed; text cells are quoted
//! by the `csv` crate where they need it.

use std::io::{self, BufWriter, Write};

/// Bytes buffered before a write to the file: rows of a long run reach the
/// kernel in few large writes.
const BUFFER_BYTES: usize = 1 << 18;

/// A CSV table streamed to `W`.
pub struct CsvStream<W: Write> {
    columns: usize,
    out: BufWriter<W>,
    number: zmij::Buffer,
    /// The row being formatted, written to `out` in one piece.
    line: Vec<u8>,
}

impl<W: Write> CsvStream<W> {
    /// A table streamed to `w`, header first.
    pub fn new<S: AsRef<str>>(w: W, header: &[S]) -> io::Result<Self> {
        let mut s = Self {
            columns: header.len(),
            out: BufWriter::with_capacity(BUFFER_BYTES, w),
            number: zmij::Buffer::new(),
            line: Vec::new(),
        };
        s.text(header)?;
        Ok(s)
    }

    /// Appends a row of cells, already formatted.
    pub fn row<S: std::fmt::Display>(&mut self, cells: &[S]) -> io::Result<()> {
        debug_assert_eq!(cells.len(), self.columns, "row width must match the header");
        let cells: Vec<String> = cells.iter().map(ToString::to_string).collect();
        self.text(&cells)
    }

    /// A record of text cells, quoted where needed.
    fn text<S: AsRef<str>>(&mut self, cells: &[S]) -> io::Result<()> {
        let mut record = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        record
            .write_record(cells.iter().map(AsRef::as_ref))
            .map_err(io::Error::other)?;
        let bytes = record.into_inner().map_err(|e| io::Error::other(e.to_string()))?;
        self.out.write_all(&bytes)
    }

    /// Appends a row of numbers, each in shortest round-trip form (digits,
    /// sign, point and exponent only: no cell needs quoting).
    pub fn numbers(&mut self, cells: &[f64]) -> io::Result<()> {
        debug_assert_eq!(cells.len(), self.columns, "row width must match the header");
        self.line.clear();
        for &c in cells {
            self.line.extend_from_slice(self.number.format(c).as_bytes());
            self.line.push(b',');
        }
        if let Some(last) = self.line.last_mut() {
            *last = b'\n';
        }
        self.out.write_all(&self.line)
    }

    /// Flushes and returns the writer.
    pub fn finish(self) -> io::Result<W> {
        self.out.into_inner().map_err(io::IntoInnerError::into_error)
    }
}

/// A CSV table in memory (writing to memory cannot fail).
pub struct Table(CsvStream<Vec<u8>>);

impl Table {
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        let mut s = CsvStream {
            columns: header.len(),
            out: BufWriter::new(Vec::new()),
            number: zmij::Buffer::new(),
            line: Vec::new(),
        };
        let _ = s.text(header);
        Self(s)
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
