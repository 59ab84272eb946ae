//! Reading a study's journal or table record by record: a record is a
//! line, or more when a quoted text value holds line breaks; the last one
//! is incomplete when a run was killed while writing it.

use std::io::{self, BufRead};
use std::path::Path;

/// Appends one record of a study's CSV from `r` to `buf`: a line, or more
/// when a quoted field holds line breaks (a text parameter's value). It is
/// complete when it ends with `\n` outside quotes, i.e. after an even
/// number of `"` (a quote inside a field is written twice). Returns
/// whether it is complete; `false` with nothing read at the end.
pub fn read_record(r: &mut impl BufRead, buf: &mut Vec<u8>) -> io::Result<bool> {
    let start = buf.len();
    let mut quotes = 0;
    loop {
        let from = buf.len();
        if r.read_until(b'\n', buf)? == 0 {
            return Ok(false);
        }
        quotes += buf[from..].iter().filter(|&&b| b == b'"').count();
        if quotes % 2 == 0 {
            return Ok(buf.last() == Some(&b'\n') && buf.len() > start);
        }
    }
}

/// The variant number a `study.csv` line starts with.
pub fn row_variant(line: &[u8]) -> Option<u64> {
    let end = line.iter().position(|&b| b == b',')?;
    std::str::from_utf8(&line[..end]).ok()?.parse().ok()
}

/// Where one row lies in a journal or table.
#[derive(Debug, Clone, Copy)]
pub struct RowSpan {
    pub variant: u64,
    pub offset: u64,
    pub len: usize,
}

/// Calls `each` with the complete records of a journal or table after its
/// `skip` first lines, in file order ([`read_record`]); a last record
/// without its `\n` (a run killed mid-write) is not complete. Returns
/// where the complete part ends.
pub fn complete_rows(
    path: &Path,
    skip: usize,
    each: &mut dyn FnMut(RowSpan) -> io::Result<()>,
) -> io::Result<u64> {
    let mut r = io::BufReader::new(std::fs::File::open(path)?);
    let (mut offset, mut line) = (0u64, Vec::new());
    let mut index = 0;
    loop {
        line.clear();
        if !read_record(&mut r, &mut line)? {
            break;
        }
        let n = line.len();
        if index >= skip {
            let variant = row_variant(&line).ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!("line {} has no variant number", index + 1),
                )
            })?;
            each(RowSpan {
                variant,
                offset,
                len: n,
            })?;
        }
        offset += n as u64;
        index += 1;
    }
    Ok(offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records of one line, of several (a quoted line break), with
    /// doubled quotes; one cut off inside its quotes or before its line
    /// break is incomplete.
    #[test]
    fn records_span_the_line_breaks_inside_quotes() {
        let text = b"1,plain,\n2,\"a\nb\",x\n3,\"say \"\"hi\"\"\n\nthere\",\n4,\"cut\nof";
        let mut r = io::BufReader::new(&text[..]);
        let mut records = Vec::new();
        loop {
            let mut buf = Vec::new();
            let complete = read_record(&mut r, &mut buf).unwrap();
            if buf.is_empty() {
                break;
            }
            records.push((complete, String::from_utf8(buf).unwrap()));
        }
        let expected = [
            (true, "1,plain,\n"),
            (true, "2,\"a\nb\",x\n"),
            (true, "3,\"say \"\"hi\"\"\n\nthere\",\n"),
            (false, "4,\"cut\nof"),
        ];
        assert_eq!(records.len(), expected.len());
        for ((c, r), (ec, er)) in records.iter().zip(expected) {
            assert_eq!((*c, r.as_str()), (ec, er));
        }
        let mut buf = Vec::new();
        assert!(!read_record(&mut io::BufReader::new(&b"5,no break"[..]), &mut buf).unwrap());
    }
}
