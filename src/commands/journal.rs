//! A study's folder (docs/studies.md): the problem file it ran
//! (`problem.toml`), the journal its rows are appended to as they complete
//! (`study.journal`), and at the end `study.csv` in variant order, which
//! replaces the journal atomically. A study's rows outlive the process
//! that computes them, so unlike the other commands' results the folder
//! is written in place, not staged.
//!
//! The variants run in chunks of [`CHUNK`] (by position in the shard), each
//! chunk's rows all appended before any of the next: the journal is in
//! chunk order, so sorting it and resuming it take a chunk's memory,
//! whatever the number of variants.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::CommandError;
use super::shard::Shard;
use crate::report::{OutputError, RowSpan, complete_rows, replaceable};

pub const JOURNAL: &str = "study.journal";
pub const TABLE: &str = "study.csv";
pub const RECORD: &str = "problem.toml";
const SUMMARY: &str = "summary.json";
/// Variants per chunk: a barrier every 4096 runs costs the cores at most
/// one run each, and the sort at the end holds 4096 rows.
pub const CHUNK: u64 = 4096;

/// A study's journal, open for appending rows.
pub struct Journal {
    dir: PathBuf,
    file: Mutex<File>,
    /// The table's header line.
    header: Vec<u8>,
    shard: Shard,
    /// Held until the journal is dropped, after the summary is written.
    _lock: Lock,
}

/// The positions (in the shard's order) that a resumed study has rows
/// for: every one below `below`, a whole number of chunks, and `rest`,
/// sorted. Since the journal is in chunk order, `rest` holds one chunk's
/// at most.
#[derive(Debug, Default)]
pub struct Done {
    below: u64,
    rest: Vec<u64>,
}

impl Done {
    pub fn contains(&self, p: u64) -> bool {
        p < self.below || self.rest.binary_search(&p).is_ok()
    }

    pub fn count(&self) -> u64 {
        self.below + self.rest.len() as u64
    }

    /// The first chunk with a position that is not done.
    pub fn first_chunk(&self) -> u64 {
        self.below / CHUNK
    }
}

/// The position and chunk of a journal row of `shard`; an error for a row
/// that is not the shard's or comes before the chunk `last` read before it.
fn place(shard: Shard, row: &RowSpan, last: Option<u64>) -> io::Result<(u64, u64)> {
    let disorder = |why: String| io::Error::new(io::ErrorKind::InvalidData, why);
    let p = shard
        .position(row.variant)
        .ok_or_else(|| disorder(format!("variant {} is not this shard's", row.variant)))?;
    let c = p / CHUNK;
    match last {
        Some(l) if c < l => Err(disorder(format!(
            "variant {} comes after a later chunk's rows",
            row.variant
        ))),
        _ => Ok((p, c)),
    }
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
    ) -> Result<(Self, Done), CommandError> {
        let identity = identity(variants, shard);
        let preamble =
            format!("# flexarm study journal, rows in chunks of {CHUNK}: {identity}\n").into_bytes();
        let journal = dir.join(JOURNAL);
        let resumable = resume && dir.join(RECORD).is_file();
        if !resumable {
            let lock = fresh_folder(dir)?;
            atomic_write(dir, RECORD, problem)?;
            let mut f = File::create(&journal).map_err(io_at(&journal))?;
            f.write_all(&[preamble.as_slice(), &header].concat())
                .map_err(io_at(&journal))?;
            let j = Self::new(dir, f, header, shard, lock);
            return Ok((j, Done::default()));
        }
        let lock = lock(dir)?;
        remove_parts(dir)?;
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
            // summary records the same layout. A run killed between the
            // table and the summary left none: the table's rows are then
            // checked as a journal's are (this shard's, in order).
            if finished_identity(dir).is_some_and(|id| id != identity) {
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
                "its journal was written for another shard layout or columns, or by another flexarm version",
            ));
        }
        let done = done_in(&journal, shard, shard.len(variants)).map_err(|e| {
            if e.kind() == io::ErrorKind::InvalidData {
                mismatch(
                    dir,
                    &format!("its journal is not in the order flexarm writes ({e})"),
                )
            } else {
                io_at(&journal)(e)
            }
        });
        let (done, end) = done?;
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
        Ok((Self::new(dir, f, header, shard, lock), done))
    }

    fn new(dir: &Path, file: File, header: Vec<u8>, shard: Shard, lock: Lock) -> Self {
        Self {
            dir: dir.to_path_buf(),
            file: Mutex::new(file),
            header,
            shard,
            _lock: lock,
        }
    }

    /// Appends one complete row in one write.
    pub fn append(&self, line: &[u8]) -> Result<(), CommandError> {
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        f.write_all(line).map_err(io_at(&self.dir.join(JOURNAL)))
    }

    /// Writes `study.csv` from the journal in variant order, one chunk at
    /// a time, and removes the journal; returns the table's path.
    pub fn finish(&self) -> Result<PathBuf, CommandError> {
        let path = self.dir.join(JOURNAL);
        let mut source = File::open(&path).map_err(io_at(&path))?;
        let shard = self.shard;
        let table = self.dir.join(TABLE);
        atomic_write_with(&self.dir, TABLE, |w| {
            let mut w = Noting {
                inner: w,
                failed: false,
            };
            let copied = (|| -> io::Result<()> {
                let w = &mut w;
                w.write_all(&self.header)?;
                let (mut chunk, mut rows, mut bytes) = (None, Vec::new(), Vec::new());
                complete_rows(&path, 2, &mut |r| {
                    let (_, c) = place(shard, &r, chunk)?;
                    if chunk != Some(c) {
                        write_sorted(&mut rows, &mut source, &mut bytes, w)?;
                        chunk = Some(c);
                    }
                    rows.push(r);
                    Ok(())
                })?;
                write_sorted(&mut rows, &mut source, &mut bytes, w)
            })();
            copied.map_err(io_at(if w.failed { &table } else { &path }))
        })?;
        std::fs::remove_file(&path).map_err(io_at(&path))?;
        Ok(table)
    }
}

/// A writer that notes whether a write failed: an error of
/// [`Journal::finish`] names the table when writing it failed (the disk is
/// full), the journal when reading it did.
struct Noting<'a> {
    inner: &'a mut dyn Write,
    failed: bool,
}

impl Write for Noting<'_> {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.inner.write(bytes).inspect_err(|_| self.failed = true)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush().inspect_err(|_| self.failed = true)
    }
}

/// The finished positions of the journal at `path` (of a shard of
/// `in_shard` variants) and where its complete rows end.
fn done_in(path: &Path, shard: Shard, in_shard: u64) -> io::Result<(Done, u64)> {
    let mut done = Done::default();
    let (mut chunk, mut positions) = (None, Vec::new());
    // A chunk's positions join `below` when they are all of it and every
    // earlier chunk is done, else `rest`.
    let close = |c: Option<u64>, positions: &mut Vec<u64>, done: &mut Done| {
        positions.sort_unstable();
        positions.dedup();
        let Some(c) = c else { return };
        let size = ((c + 1) * CHUNK).min(in_shard).saturating_sub(c * CHUNK);
        if done.rest.is_empty() && done.below == c * CHUNK && positions.len() as u64 == size {
            done.below += size;
            positions.clear();
        } else {
            done.rest.append(positions);
        }
    };
    let end = complete_rows(path, 2, &mut |r| {
        let (p, c) = place(shard, &r, chunk)?;
        if chunk != Some(c) {
            close(chunk, &mut positions, &mut done);
            chunk = Some(c);
        }
        positions.push(p);
        Ok(())
    })?;
    close(chunk, &mut positions, &mut done);
    Ok((done, end))
}

/// Writes `rows` (one chunk's, which lie together in the journal) in
/// variant order, each once, and empties it; `bytes` is scratch.
fn write_sorted(
    rows: &mut Vec<RowSpan>,
    source: &mut File,
    bytes: &mut Vec<u8>,
    w: &mut dyn Write,
) -> io::Result<()> {
    let (Some(start), Some(end)) = (
        rows.iter().map(|r| r.offset).min(),
        rows.iter().map(|r| r.offset + r.len as u64).max(),
    ) else {
        return Ok(());
    };
    rows.sort_by_key(|r| r.variant);
    rows.dedup_by_key(|r| r.variant);
    source.seek(SeekFrom::Start(start))?;
    bytes.resize((end - start) as usize, 0);
    source.read_exact(bytes)?;
    for r in rows.drain(..) {
        let at = (r.offset - start) as usize;
        w.write_all(&bytes[at..at + r.len])?;
    }
    Ok(())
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

/// Makes `dir` an empty folder but for its [`LOCK`], which this process
/// then holds (until the returned file is dropped): new, or replacing an
/// earlier flexarm results folder (a study's, or any command's); a folder
/// of other files is refused, and so is one that another study or merge
/// is writing.
pub fn fresh_folder(dir: &Path) -> Result<Lock, CommandError> {
    let (lock, claimed) = claim_folder(dir)?;
    if claimed == Claimed::Results {
        clear_folder(dir, &[])?;
    }
    Ok(lock)
}

/// Takes the folder `dir` for a study or merge without changing what it
/// holds: it must be new (it is created), empty or an earlier flexarm
/// results folder, and not being written by another. Returns the lock and
/// what the folder was.
pub fn claim_folder(dir: &Path) -> Result<(Lock, Claimed), CommandError> {
    let claimed = if !replaceable(dir, &[JOURNAL, RECORD, LOCK])? {
        Claimed::New
    } else if std::fs::read_dir(dir).map_err(unusable(dir))?.next().is_none() {
        Claimed::Empty
    } else {
        Claimed::Results
    };
    std::fs::create_dir_all(dir).map_err(unusable(dir))?;
    Ok((lock(dir)?, claimed))
}

/// `dir` cannot hold results: found before any computation, like a single
/// command's unusable `--out` (exit 2).
fn unusable(dir: &Path) -> impl Fn(io::Error) -> CommandError + '_ {
    move |source| {
        OutputError::Io {
            path: dir.to_path_buf(),
            source,
        }
        .into()
    }
}

/// What a folder [`claim_folder`] took was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Claimed {
    New,
    Empty,
    Results,
}

impl Claimed {
    /// Leaves `dir` as it was before it was claimed, for a run that failed
    /// before writing it: no folder it created, no lock in a folder that
    /// was empty (which a single command would then refuse as not its own).
    pub fn abandon(self, dir: &Path) {
        let _ = match self {
            Self::New => std::fs::remove_dir_all(dir),
            Self::Empty => std::fs::remove_file(dir.join(LOCK)),
            Self::Results => Ok(()),
        };
    }
}

/// Removes everything in `dir` but its lock and the entries `keep`.
pub fn clear_folder(dir: &Path, keep: &[&std::ffi::OsStr]) -> Result<(), CommandError> {
    remove_entries(dir, |name| name != LOCK && !keep.contains(&name))
}

/// Removes the files and folders in `dir` whose names `remove` picks.
fn remove_entries(dir: &Path, remove: impl Fn(&std::ffi::OsStr) -> bool) -> Result<(), CommandError> {
    for entry in std::fs::read_dir(dir).map_err(io_at(dir))? {
        let entry = entry.map_err(io_at(dir))?;
        if !remove(&entry.file_name()) {
            continue;
        }
        let path = entry.path();
        let removed = if entry.file_type().is_ok_and(|t| t.is_dir()) {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed.map_err(io_at(&path))?;
    }
    Ok(())
}

/// The prefix of the files a study or merge writes before moving them
/// into place: one left by a killed run is removed by the next run that
/// takes the folder (no other can be writing it then).
const PART_PREFIX: &str = ".flexarm-part-";

/// A new temporary file in `dir`, named with [`PART_PREFIX`], with the
/// permissions of any file the user creates (0666 less the umask, as the
/// single commands' files have), not a temporary file's private 0600:
/// a study's results are read by the user's group on a cluster.
pub fn part_file(dir: &Path) -> io::Result<tempfile::NamedTempFile> {
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    builder
        .prefix(PART_PREFIX)
        .tempfile_in(dir)
        .map_err(crate::report::without_temporary_name)
}

/// Removes the part files that killed runs left in `dir`.
fn remove_parts(dir: &Path) -> Result<(), CommandError> {
    remove_entries(dir, |name| name.to_string_lossy().starts_with(PART_PREFIX))
}

/// An empty file in a study's folder, locked while a study or a merge
/// writes the folder: a second one into the same folder (a task started
/// twice, two terminals) is refused instead of mixing its rows into the
/// first's journal. It stays, unlocked, when the run ends: deleting it
/// would let a run that opened it just before lock a file no one else sees.
pub const LOCK: &str = ".flexarm-lock";

/// The lock held on a folder, released when dropped; `None` where the
/// file system cannot lock files (the folder is then written unguarded).
pub type Lock = Option<File>;

/// Takes the lock of the existing folder `dir`.
fn lock(dir: &Path) -> Result<Lock, CommandError> {
    let path = dir.join(LOCK);
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(unusable(dir))?;
    match file.try_lock() {
        Ok(()) => Ok(Some(file)),
        Err(std::fs::TryLockError::WouldBlock) => Err(CommandError::Usage(format!(
            "{}: another flexarm study or merge is writing this folder; wait for it to end, or give another --out",
            dir.display()
        ))),
        Err(std::fs::TryLockError::Error(_)) => Ok(None),
    }
}

/// Writes `name` in `dir` through a temporary file and a rename: `write`
/// streams the contents, and `name` is replaced only when it succeeds.
pub fn atomic_write_with<T>(
    dir: &Path,
    name: &str,
    write: impl FnOnce(&mut dyn Write) -> Result<T, CommandError>,
) -> Result<T, CommandError> {
    let path = dir.join(name);
    let tmp = part_file(dir).map_err(io_at(&path))?;
    // Through the File: NamedTempFile's own writes add the part file's
    // name to their errors, which the user has no use for.
    let mut w = BufWriter::new(tmp.as_file());
    let value = write(&mut w)?;
    w.into_inner().map_err(|e| io_at(&path)(e.into_error()))?;
    tmp.persist(&path).map_err(|e| io_at(&path)(e.error))?;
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

    /// A journal of shard 2/3 of 3·CHUNK + 5 variants as two runs leave
    /// it: chunk 0 whole, chunk 1 begun by the first run and finished by
    /// the second, chunk 2 begun; rows shuffled within each chunk, one
    /// twice. The finished positions are chunks 0 and 1 plus the begun
    /// part of 2, and the table is every row once, in variant order.
    #[test]
    fn a_journal_in_chunk_order_resumes_and_sorts_a_chunk_at_a_time() {
        let shard = Shard { k: 2, count: 3 };
        let in_shard = shard.len(3 * CHUNK * 3 + 15);
        assert_eq!(in_shard, 3 * CHUNK + 5);
        // Each chunk's positions in completion order; chunk 2 stopped
        // after 7.
        let shuffled = |c: u64, n: u64| -> Vec<u64> {
            let mut p: Vec<u64> = (c * CHUNK..c * CHUNK + n).collect();
            p.sort_by_key(|&x| (x * 2654435761) % 4099);
            p
        };
        let mut order = shuffled(0, CHUNK);
        order.extend(shuffled(1, CHUNK));
        order.extend(shuffled(2, 7));
        order.insert(10, order[3]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(JOURNAL);
        let mut text = b"# preamble\nvariant,x,error\n".to_vec();
        for &p in &order {
            text.extend(format!("{},{},\n", shard.variant(p), p % 17).as_bytes());
        }
        text.extend(b"5,half a ro");
        std::fs::write(&path, &text).unwrap();
        let (done, end) = done_in(&path, shard, in_shard).unwrap();
        assert_eq!(end, text.len() as u64 - 11);
        assert_eq!((done.below, done.count()), (2 * CHUNK, 2 * CHUNK + 7));
        assert_eq!(done.first_chunk(), 2);
        for p in 0..in_shard {
            assert_eq!(done.contains(p), p < 2 * CHUNK + 7, "{p}");
        }
        assert!(done.rest.len() == 7, "memory: the begun chunk only");
        // The table: every row once, by variant.
        std::fs::write(&path, &text[..end as usize]).unwrap();
        let journal = Journal::new(
            dir.path(),
            File::open(&path).unwrap(),
            b"variant,x,error\n".to_vec(),
            shard,
            None,
        );
        let table = std::fs::read_to_string(journal.finish().unwrap()).unwrap();
        let mut expected = String::from("variant,x,error\n");
        for p in 0..2 * CHUNK + 7 {
            expected += &format!("{},{},\n", shard.variant(p), p % 17);
        }
        assert!(table == expected);
        assert!(!path.exists());
    }

    /// Rows out of chunk order, or of another shard, are refused: the
    /// journal was not written by this study.
    #[test]
    fn rows_out_of_chunk_order_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(JOURNAL);
        for (rows, why) in [
            (format!("{},x,\n0,x,\n", 2 * CHUNK), "after a later chunk"),
            ("0,x,\n7,x,\n".to_string(), "not this shard's"),
        ] {
            std::fs::write(&path, format!("# p\nvariant,x,error\n{rows}")).unwrap();
            let e = done_in(&path, Shard { k: 1, count: 2 }, 2 * CHUNK).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidData);
            assert!(e.to_string().contains(why), "{e}");
        }
    }
}
