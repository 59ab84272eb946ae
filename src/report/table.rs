//! CSV tables: a header row and one row per record, written by the `csv`
//! crate (fields with commas, quotes or newlines are quoted), in memory
//! ([`Table`]) or streamed row by row to a file ([`CsvStream`]). Numbers
//! are written in shortest round-trip form (Żmij, Zverovich 2025), so a
//! script reads back the exact f64 the tool computed; text cells are quoted
//! by the `csv` crate where they need it.

use std::io::{self, Write};

/// Bytes gathered before a write to `W`: rows of a long run reach the
/// kernel in few large writes.
const BUFFER_BYTES: usize = 1 << 18;
/// Room for one number and its separator: Żmij writes at most 24 bytes.
const CELL_BYTES: usize = 32;
/// Numbers formatted before they are copied into the row: a copy right
/// after its number's formatting waits for the formatter's stores (3 %
/// of the seed run's 320,000 numbers).
const ROW_CHUNK: usize = 8;

/// +0.0 in shortest round-trip form, written without the formatter: an
/// eighth of the seed run's numbers (its torques after the excitation).
const ZERO: &[u8] = b"0.0";

/// A CSV table streamed to `W`.
pub struct CsvStream<W: Write> {
    columns: usize,
    out: W,
    numbers: [zmij::Buffer; ROW_CHUNK],
    /// Rows not yet written to `out`: its first `used` bytes. The rest is
    /// room for the next row, zeroed once as the buffer first grows, not
    /// for every row.
    pending: Vec<u8>,
    used: usize,
}

impl<W: Write> CsvStream<W> {
    /// A table streamed to `w`, header first.
    pub fn new<S: AsRef<str>>(w: W, header: &[S]) -> io::Result<Self> {
        let mut s = Self {
            columns: header.len(),
            out: w,
            numbers: std::array::from_fn(|_| zmij::Buffer::new()),
            // A full buffer and one more row of up to 64 numbers.
            pending: Vec::with_capacity(BUFFER_BYTES + 64 * CELL_BYTES),
            used: 0,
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
        self.pending.truncate(self.used);
        self.pending.extend_from_slice(&bytes);
        self.used = self.pending.len();
        self.written()
    }

    /// Appends a row of numbers, each in shortest round-trip form (digits,
    /// sign, point and exponent only: no cell needs quoting).
    pub fn numbers(&mut self, cells: &[f64]) -> io::Result<()> {
        debug_assert_eq!(cells.len(), self.columns, "row width must match the header");
        if cells.is_empty() {
            return Ok(());
        }
        let room = self.used + cells.len() * CELL_BYTES;
        if self.pending.len() < room {
            self.pending.resize(room, 0);
        }
        let mut end = self.used;
        for chunk in cells.chunks(ROW_CHUNK) {
            let mut digits: [&[u8]; ROW_CHUNK] = [&[]; ROW_CHUNK];
            for ((d, b), &c) in digits.iter_mut().zip(self.numbers.iter_mut()).zip(chunk) {
                // +0 (a torque off, a clamped output) as Żmij writes it.
                *d = if c.to_bits() == 0 {
                    ZERO
                } else {
                    b.format(c).as_bytes()
                };
            }
            for d in &digits[..chunk.len()] {
                copy_short(&mut self.pending[end..end + CELL_BYTES], d);
                end += d.len();
                self.pending[end] = b',';
                end += 1;
            }
        }
        self.pending[end - 1] = b'\n';
        self.used = end;
        self.written()
    }

    /// Writes the pending rows once they fill the buffer.
    fn written(&mut self) -> io::Result<()> {
        if self.used >= BUFFER_BYTES {
            self.out.write_all(&self.pending[..self.used])?;
            self.used = 0;
        }
        Ok(())
    }

    /// Writes what is pending, flushes and returns the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.write_all(&self.pending[..self.used])?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Copies `s` (a number, at most 24 bytes) to the front of `dst` (at
/// least 24 bytes) by two overlapping fixed-size copies, which compile to
/// a few moves: a call to `memcpy` per cell cost as much as formatting the
/// number.
fn copy_short(dst: &mut [u8], s: &[u8]) {
    let n = s.len();
    debug_assert!(n <= 24 && dst.len() >= 24, "a formatted number fits its cell");
    if n >= 16 {
        dst[..16].copy_from_slice(&s[..16]);
        dst[n - 16..n].copy_from_slice(&s[n - 16..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&s[..8]);
        dst[n - 8..n].copy_from_slice(&s[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&s[..4]);
        dst[n - 4..n].copy_from_slice(&s[n - 4..]);
    } else if n > 0 {
        // 1 to 3 bytes: the first, the middle and the last.
        dst[0] = s[0];
        dst[n / 2] = s[n / 2];
        dst[n - 1] = s[n - 1];
    }
}

/// A CSV table in memory (writing to memory cannot fail).
pub struct Table(CsvStream<Vec<u8>>);

impl Table {
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        let mut s = CsvStream {
            columns: header.len(),
            out: Vec::new(),
            numbers: std::array::from_fn(|_| zmij::Buffer::new()),
            pending: Vec::new(),
            used: 0,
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

    /// Every length a number can have is copied whole, and nothing past it.
    #[test]
    fn short_copies_are_exact() {
        let source: Vec<u8> = (b'a'..=b'x').collect();
        for n in 0..=24 {
            let mut dst = [b'#'; CELL_BYTES];
            copy_short(&mut dst, &source[..n]);
            assert_eq!(&dst[..n], &source[..n], "length {n}");
            assert!(
                dst[n..].iter().all(|&b| b == b'#'),
                "length {n} wrote past its end"
            );
        }
    }

    /// Rows of numbers of every printed length, streamed through a small
    /// writer, are the numbers' own digits joined by commas.
    #[test]
    fn streamed_rows_are_the_digits() {
        let cells = [
            0.0,
            -0.0,
            1.0,
            5.0e-324,
            -1.7976931348623157e308,
            0.1 + 0.2,
            123.456,
            -2.5e-7,
            1e22,
            3.0,
        ];
        let mut stream = CsvStream::new(Vec::new(), &["a"; 10]).unwrap();
        let rows = 2 * BUFFER_BYTES / 100;
        for _ in 0..rows {
            stream.numbers(&cells).unwrap();
        }
        let text = String::from_utf8(stream.finish().unwrap()).unwrap();
        let mut buffer = zmij::Buffer::new();
        let expected: Vec<String> = cells.iter().map(|&c| buffer.format(c).to_string()).collect();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("a,a,a,a,a,a,a,a,a,a"));
        let mut count = 0;
        for line in lines {
            assert_eq!(line, expected.join(","));
            count += 1;
        }
        assert_eq!(count, rows);
    }

    /// Text rows between rows of numbers, across many writes of the
    /// buffer: each row as it was given, nothing of a longer row before it
    /// left behind.
    #[test]
    fn text_and_number_rows_interleave() {
        let mut stream = CsvStream::new(Vec::new(), &["a", "b", "c"]).unwrap();
        let long = [-1.7976931348623157e308, 2.5e-7, 123456.789];
        let mut expected = String::from("a,b,c\n");
        for i in 0..3 * BUFFER_BYTES / 40 {
            if i % 7 == 3 {
                stream.row(&["x, y", "1", "2"]).unwrap();
                expected.push_str("\"x, y\",1,2\n");
            } else if i % 2 == 0 {
                stream.numbers(&long).unwrap();
                expected.push_str("-1.7976931348623157e+308,2.5e-7,123456.789\n");
            } else {
                stream.numbers(&[0.0, 1.0, i as f64]).unwrap();
                expected.push_str(&format!("0.0,1.0,{}.0\n", i));
            }
        }
        assert_eq!(String::from_utf8(stream.finish().unwrap()).unwrap(), expected);
    }

    /// The zero written without the formatter is the formatter's, and −0
    /// keeps its sign.
    #[test]
    fn zeros_are_written_as_the_formatter_writes_them() {
        assert_eq!(zmij::Buffer::new().format(0.0).as_bytes(), ZERO);
        let mut t = Table::new(&["a", "b", "c"]);
        t.numbers(&[0.0, -0.0, 1.5]);
        assert_eq!(t.into_string(), "a,b,c\n0.0,-0.0,1.5\n");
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
