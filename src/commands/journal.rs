//! A study's folder (docs/studies.md): the problem file it ran
//! (`problem.toml`), the journal its rows are appended to as they complete
//! (`study.journal`), and at the end `study.csv` in variant order, which
//! replaces the journal atomically. A study's rows outlive the process
//! that computes them, so unlike the other commands' results the folder
//! is written in place, not staged.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::CommandError;
use super::shard::Shard;
use crate::report::{complete_rows, replaceable};

pub const JOURNAL: &str = "study.journal";
pub const TABLE: &str = "study.csv";
pub const RECORD: &str = "problem.toml";
const SUMMARY: &str = "summary.json";

/// A study's journal, open for appending rows.
pub struct Journal {
    dir: PathBuf,
    file: Mutex<File>,
    /// The table's header line.
    header: Vec<u8>,
}

fn io_at(path: &Path) -> impl Fn(io::Error) -> CommandError + '_ {
    move |source| CommandError::Output {
        path: path.to_path_buf(),
        source,
    }
}

impl Journal {
    /// Opens the study folder `dir`. A fresh run replaces a previous
    /// flexarm folder there; with `resume`, the complete rows of the run
    /// that `dir` holds are kept (returned as their variants, sorted), after
    /// checking it ran the same problem file and shard layout.
    pub fn open(
        dir: &Path,
        problem: &[u8],
        variants: u64,
        shard: Shard,
        header: Vec<u8>,
        resume: bool,
    ) -> Result<(Self, Vec<u64>), CommandError> {
        let identity = identity(variants, shard);
        let preamble = format!("# flexarm study journal: {identity}\n").into_bytes();
        let journal = dir.join(JOURNAL);
        let resumable = resume && dir.join(RECORD).is_file();
        if !resumable {
            fresh_folder(dir)?;
            atomic_write(dir, RECORD, problem)?;
            let mut f = File::create(&journal).map_err(io_at(&journal))?;
            f.write_all(&[preamble.as_slice(), &header].concat())
                .map_err(io_at(&journal))?;
            let j = Self::new(dir, f, header);
            return Ok((j, Vec::new()));
        }
        let recorded = std::fs::read(dir.join(RECORD)).map_err(io_at(dir))?;
        if recorded != problem {
            return Err(CommandError::Usage(format!(
                "{}: the problem file differs from the one this study ran ({}); run without --resume to start over",
                dir.display(),
                dir.join(RECORD).display()
            )));
        }
        let table = dir.join(TABLE);
        if !journal.is_file() && table.is_file() {
            // A finished study: its table becomes the journal again, if its
            // summary records the same layout.
            if finished_identity(dir).as_deref() != Some(identity.as_str()) {
                return Err(mismatch(dir, "it ran another shard layout"));
            }
            let text = std::fs::read(&table).map_err(io_at(&table))?;
            if !text.starts_with(&header) {
                return Err(mismatch(dir, "its study.csv has other columns"));
            }
            let mut f = File::create(&journal).map_err(io_at(&journal))?;
            f.write_all(&[preamble.as_slice(), &text].concat())
                .map_err(io_at(&journal))?;
        } else if !journal.is_file() {
            let mut f = File::create(&journal).map_err(io_at(&journal))?;
            f.write_all(&[preamble.as_slice(), &header].concat())
                .map_err(io_at(&journal))?;
        }
        let mut first = vec![0u8; preamble.len() + header.len()];
        let read = File::open(&journal).and_then(|mut f| f.read_exact(&mut first));
        if read.is_err() || first != [preamble.as_slice(), &header].concat() {
            return Err(mismatch(
                dir,
                "its journal was written for another shard layout or columns",
            ));
        }
        let (rows, end) = complete_rows(&journal, 2).map_err(io_at(&journal))?;
        let f = OpenOptions::new()
            .write(true)
            .open(&journal)
            .map_err(io_at(&journal))?;
        // Drops a half-written last row.
        f.set_len(end).map_err(io_at(&journal))?;
        let mut f = OpenOptions::new()
            .append(true)
            .open(&journal)
            .map_err(io_at(&journal))?;
        f.seek(SeekFrom::End(0)).map_err(io_at(&journal))?;
        let mut done: Vec<u64> = rows.into_iter().map(|r| r.variant).collect();
        done.sort_unstable();
        done.dedup();
        Ok((Self::new(dir, f, header), done))
    }

    fn new(dir: &Path, file: File, header: Vec<u8>) -> Self {
        Self {
            dir: dir.to_path_buf(),
            file: Mutex::new(file),
            header,
        }
    }

    /// Appends one complete row in one write.
    pub fn append(&self, line: &[u8]) -> Result<(), CommandError> {
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        f.write_all(line).map_err(io_at(&self.dir.join(JOURNAL)))
    }

    /// Writes `study.csv` from the journal in variant order and removes
    /// the journal; returns the table's path.
    pub fn finish(self) -> Result<PathBuf, CommandError> {
        let path = self.dir.join(JOURNAL);
        drop(self.file);
        let (mut rows, _) = complete_rows(&path, 2).map_err(io_at(&path))?;
        rows.sort_by_key(|r| r.variant);
        rows.dedup_by_key(|r| r.variant);
        let mut source = Window::new(File::open(&path).map_err(io_at(&path))?);
        atomic_write_with(&self.dir, TABLE, |w| {
            let copied = (|| -> io::Result<()> {
                w.write_all(&self.header)?;
                for r in rows {
                    w.write_all(source.bytes(r.offset, r.len)?)?;
                }
                Ok(())
            })();
            copied.map_err(io_at(&path))
        })?;
        std::fs::remove_file(&path).map_err(io_at(&path))?;
        Ok(self.dir.join(TABLE))
    }
}

/// Bytes read from the journal at a time when its rows are gathered.
const WINDOW_BYTES: usize = 1 << 16;

/// Ranges of a file read through a window of it: the journal's rows are
/// nearly in variant order (each worker's rows are in order), so most come
/// from the window already read, one read per window where a seek and a
/// read per row took 40,000 system calls for 20,000 variants.
struct Window {
    file: File,
    /// The file offset of `buffer[0]`.
    start: u64,
    buffer: Vec<u8>,
}

impl Window {
    fn new(file: File) -> Self {
        Self {
            file,
            start: 0,
            buffer: Vec::new(),
        }
    }

    /// The `len` bytes at `offset`.
    fn bytes(&mut self, offset: u64, len: usize) -> io::Result<&[u8]> {
        let end = offset + len as u64;
        if offset < self.start || end > self.start + self.buffer.len() as u64 {
            self.file.seek(SeekFrom::Start(offset))?;
            self.buffer.clear();
            (&mut self.file)
                .take(WINDOW_BYTES.max(len) as u64)
                .read_to_end(&mut self.buffer)?;
            self.start = offset;
            if self.buffer.len() < len {
                return Err(io::ErrorKind::UnexpectedEof.into());
            }
        }
        let at = (offset - self.start) as usize;
        Ok(&self.buffer[at..at + len])
    }
}

/// What a finished study's `summary.json` says it ran, in the words of
/// the journal's first line.
fn finished_identity(dir: &Path) -> Option<String> {
    let text = std::fs::read(dir.join(SUMMARY)).ok()?;
    let v: serde_json::Value = serde_json::from_slice(&text).ok()?;
    let (k, count) = match &v["shard"] {
        serde_json::Value::Null => (1, 1),
        shard => (shard["index"].as_u64()?, shard["count"].as_u64()?),
    };
    Some(identity(v["variants"].as_u64()?, Shard { k, count }))
}

/// What a study's journal records of its run: the study's size and the
/// shard, so a resume cannot mix two layouts.
pub fn identity(variants: u64, shard: Shard) -> String {
    format!("{variants} variants, shard {}/{}", shard.k, shard.count)
}

fn mismatch(dir: &Path, why: &str) -> CommandError {
    CommandError::Usage(format!(
        "{}: cannot resume: {why}; run without --resume to start over",
        dir.display()
    ))
}

/// Makes `dir` an empty folder: new, or replacing an earlier flexarm
/// results folder (a study's, or any command's); a folder of other files
/// is refused.
pub fn fresh_folder(dir: &Path) -> Result<(), CommandError> {
    if replaceable(dir, &[JOURNAL, RECORD])? {
        std::fs::remove_dir_all(dir).map_err(io_at(dir))?;
    }
    std::fs::create_dir_all(dir).map_err(io_at(dir))
}

/// Writes `name` in `dir` through a temporary file and a rename: `write`
/// streams the contents, and `name` is replaced only when it succeeds.
pub fn atomic_write_with<T>(
    dir: &Path,
    name: &str,
    write: impl FnOnce(&mut dyn Write) -> Result<T, CommandError>,
) -> Result<T, CommandError> {
    let path = dir.join(name);
    let tmp = tempfile::NamedTempFile::new_in(dir).map_err(io_at(&path))?;
    let mut w = BufWriter::new(tmp);
    let value = write(&mut w)?;
    w.into_inner()
        .map_err(|e| io_at(&path)(e.into_error()))?
        .persist(&path)
        .map_err(|e| io_at(&path)(e.error))?;
    Ok(value)
}

/// [`atomic_write_with`] of bytes.
pub fn atomic_write(dir: &Path, name: &str, contents: &[u8]) -> Result<(), CommandError> {
    atomic_write_with(dir, name, |w| {
        w.write_all(contents).map_err(io_at(&dir.join(name)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ranges in any order, within one window, across windows and longer
    /// than one, read as the file holds them; a range past the end fails.
    #[test]
    fn window_reads_any_range() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        let data: Vec<u8> = (0..3 * WINDOW_BYTES + 123).map(|i| (i * 7 % 251) as u8).collect();
        std::fs::write(&path, &data).unwrap();
        let mut w = Window::new(File::open(&path).unwrap());
        let ranges = [
            (10, 5),
            (12, 40),
            (WINDOW_BYTES - 3, 9),
            (5, 1),
            (2 * WINDOW_BYTES, WINDOW_BYTES + 100),
            (0, data.len()),
            (data.len() - 1, 1),
        ];
        for (offset, len) in ranges {
            assert_eq!(w.bytes(offset as u64, len).unwrap(), &data[offset..offset + len]);
        }
        assert!(w.bytes(data.len() as u64 - 2, 3).is_err());
    }
}
