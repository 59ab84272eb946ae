//! The results folder. A run writes into a private staging folder next to
//! its target and, when every file is written, swaps it into place: a
//! reader never sees half a file or a mix of two runs' files, and a run
//! that fails leaves the previous results untouched (docs/results.md).
//!
//! The staging folder is created exclusively (`mkdir`, never through an
//! existing name or link) with a unique name; it is removed when the run
//! fails, and staging folders of runs that were killed are removed by the
//! next process that writes results beside them.
//!
//! The swap is atomic, not durable: files are not synced to disk (as a
//! compiler's outputs are not), so a power cut right after a run may lose
//! that run's results, never mix them. Syncing a long run's response.csv
//! costs about as much as computing it.

use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

/// The file that marks a folder as flexarm's results.
const MARKER: &str = "summary.json";
/// Longest file or folder name most file systems accept, in bytes.
pub const NAME_MAX_BYTES: usize = 255;

/// Why a results folder cannot be used (found before any computation).
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{} exists and is not a flexarm results folder (it holds other files and no {MARKER}); give a new or empty folder", path.display())]
    Foreign { path: PathBuf },
    #[error("{} exists and is not a folder", path.display())]
    NotAFolder { path: PathBuf },
    #[error("cannot prepare the results folder {}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

/// A folder that results are written into.
#[derive(Debug, Clone)]
pub struct OutputDir {
    path: PathBuf,
    /// Where its files will be once the run's results are in place.
    target: PathBuf,
}

impl OutputDir {
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path the user will find `name` at (in the results folder, not
    /// the staging folder): the path an error names.
    pub fn shown(&self, name: &str) -> PathBuf {
        self.target.join(name)
    }

    /// A subfolder, created.
    pub fn subdir(&self, name: &str) -> io::Result<Self> {
        let path = self.path.join(name);
        std::fs::create_dir(&path)?;
        Ok(Self {
            path,
            target: self.shown(name),
        })
    }

    /// Writes the new file `name` (the folder is private to this run).
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> io::Result<()> {
        use std::io::Write;
        self.create(name)?.write_all(contents.as_ref())
    }

    /// The new file `name`, for files written piece by piece (buffer it).
    pub fn create(&self, name: &str) -> io::Result<File> {
        OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(self.path.join(name))
    }
}

/// Whether `target` may be replaced by a run's results: `false` when it
/// does not exist, `true` when it is an empty folder or an earlier flexarm
/// results folder (one holding `summary.json` or one of `also`); a file,
/// a link or a folder of other files is an error.
pub fn replaceable(target: &Path, also: &[&str]) -> Result<bool, OutputError> {
    let io_error = |source| OutputError::Io {
        path: target.to_path_buf(),
        source,
    };
    match std::fs::symlink_metadata(target) {
        Ok(meta) if !meta.is_dir() => Err(OutputError::NotAFolder {
            path: target.to_path_buf(),
        }),
        Ok(_) => {
            let mut entries = std::fs::read_dir(target).map_err(io_error)?;
            let empty = entries.next().is_none();
            let ours = std::iter::once(&MARKER)
                .chain(also)
                .any(|f| target.join(f).is_file());
            if empty || ours {
                Ok(true)
            } else {
                Err(OutputError::Foreign {
                    path: target.to_path_buf(),
                })
            }
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(io_error(e)),
    }
}

/// A run's results before they replace the target folder.
#[derive(Debug)]
pub struct Staging {
    target: PathBuf,
    dir: tempfile::TempDir,
    /// This process's prefix for temporary folders beside the target.
    prefix: String,
}

impl Staging {
    /// Checks that `target` may be replaced (absent, empty, or an earlier
    /// results folder) and creates the staging folder beside it, so that an
    /// unwritable target is found before any computation.
    pub fn new(target: &Path) -> Result<Self, OutputError> {
        let io_error = |source| OutputError::Io {
            path: target.to_path_buf(),
            source,
        };
        replaceable(target, &[])?;
        let name = target
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty() && *n != "..")
            .ok_or_else(|| {
                io_error(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "the results folder needs a name of its own",
                ))
            })?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io_error)?;
        remove_abandoned(&parent);
        let prefix = format!("{}{}-", staging_prefix(name), std::process::id());
        // A folder's permissions (0777 less the umask), not a temporary
        // folder's owner-only ones: it becomes the results folder.
        let mut builder = tempfile::Builder::new();
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o777));
        let dir = builder
            .prefix(&prefix)
            .tempdir_in(&parent)
            .map_err(|e| io_error(without_temporary_name(e)))?;
        Ok(Self {
            target: target.to_path_buf(),
            dir,
            prefix,
        })
    }

    /// The staging folder to write into.
    pub fn dir(&self) -> OutputDir {
        OutputDir {
            path: self.dir.path().to_path_buf(),
            target: self.target.clone(),
        }
    }

    /// The folder the results will have.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Replaces the target folder by the staged results.
    pub fn commit(self) -> io::Result<PathBuf> {
        let staged = self.dir.path().to_path_buf();
        let old = if self.target.exists() {
            Some(self.move_aside()?)
        } else {
            None
        };
        let _ = self.dir.keep();
        std::fs::rename(&staged, &self.target)?;
        if let Some(old) = old {
            std::fs::remove_dir_all(old)?;
        }
        Ok(self.target)
    }

    /// Moves the target (previous results) to `previous` in a new folder
    /// under this process's prefix, which it returns: a run killed before
    /// deleting it leaves it to the next run's [`remove_abandoned`].
    fn move_aside(&self) -> io::Result<PathBuf> {
        let parent = self.dir.path().parent().unwrap_or(Path::new("."));
        let old = tempfile::Builder::new()
            .prefix(&format!("{}old-", self.prefix))
            .tempdir_in(parent)?
            .keep();
        std::fs::rename(&self.target, old.join("previous"))?;
        Ok(old)
    }
}

/// tempfile's error without the temporary name it appends (` at path
/// "…"`): errors name the file or folder the user asked for, not a hidden
/// one (the callers give that name).
pub fn without_temporary_name(e: io::Error) -> io::Error {
    let text = e.to_string();
    match text.rfind(" at path \"") {
        Some(i) if e.get_ref().is_some() => io::Error::new(e.kind(), &text[..i]),
        _ => e,
    }
}

/// What marks a temporary folder beside a target: `.<name>` + this + the
/// PID, then `-` and tempfile's random letters (or `old-` and them).
const STAGING_MARK: &str = ".flexarm-tmp-";

/// `.<name>.flexarm-tmp-`: the temporary folders of one target (staged
/// results, and previous results on their way out), then the PID.
fn staging_prefix(name: &str) -> String {
    format!(".{name}{STAGING_MARK}")
}

/// The PID in the name of a temporary folder of any target, `None` for any
/// other name. The mark is the last in the name: the random letters after
/// it hold no `.`, whatever the target's name holds.
fn staging_pid(name: &str) -> Option<u32> {
    let rest = &name[name.strip_prefix('.')?.rfind(STAGING_MARK)? + 1 + STAGING_MARK.len()..];
    let (pid, _) = rest.split_once('-')?;
    pid.parse().ok()
}

/// The parents this process has swept ([`remove_abandoned`]).
static SWEPT: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Removes the temporary folders in `parent`, of any target, whose process
/// is gone (Linux: no `/proc/<pid>`); elsewhere, and for live processes,
/// leaves them. Once per parent and process: a study that keeps its runs
/// puts thousands of results folders in one parent, and reading the
/// parent for each of them made the study quadratic in its variants
/// (4,000 kept runs took 7.5 times as long as 1,000). A folder that a
/// process killed later leaves is the next process's to remove.
fn remove_abandoned(parent: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    // Held while sweeping, so that concurrent runs sweep a parent once.
    let mut swept = SWEPT.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if swept.iter().any(|p| p == parent) {
        return;
    }
    swept.push(parent.to_path_buf());
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(staging_pid) else {
            continue;
        };
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if is_dir && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run that fails (the staging is dropped, not committed) leaves no
    /// trace and the previous results as they were; a commit replaces them.
    #[test]
    fn staged_results_replace_the_folder_or_vanish() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        let first = Staging::new(&target).unwrap();
        first.dir().write("summary.json", "{}").unwrap();
        first.dir().write("old.csv", "1").unwrap();
        first.commit().unwrap();
        let failed = Staging::new(&target).unwrap();
        failed.dir().write("summary.json", "{\"new\": 1}").unwrap();
        drop(failed);
        assert_eq!(
            std::fs::read_to_string(target.join("summary.json")).unwrap(),
            "{}"
        );
        let second = Staging::new(&target).unwrap();
        second.dir().write("summary.json", "{\"new\": 2}").unwrap();
        assert!(
            second.dir().write("summary.json", "again").is_err(),
            "files are created, never overwritten"
        );
        second.commit().unwrap();
        assert!(!target.join("old.csv").exists());
        let names: Vec<_> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["out"]);
    }

    /// The PID of a temporary folder's name, for any target name (one with
    /// the mark in it too), and none for other names.
    #[test]
    fn a_staging_folders_pid_is_read_from_its_name() {
        let pid = |target: &str, rest: &str| staging_pid(&format!("{}{rest}", staging_prefix(target)));
        assert_eq!(pid("out", "12-AbC9xy"), Some(12));
        assert_eq!(pid("out", "12-old-AbC9xy"), Some(12));
        assert_eq!(pid("a.flexarm-tmp-7-b", "12-AbC9xy"), Some(12));
        assert_eq!(pid(".hidden", "4294967294-x"), Some(4294967294));
        for name in [
            "out",
            ".out",
            ".out.flexarm-tmp-",
            ".out.flexarm-tmp-12",
            ".out.flexarm-tmp-x-1",
            "out.flexarm-tmp-12-a",
        ] {
            assert_eq!(staging_pid(name), None, "{name}");
        }
    }

    /// Files are written in the staging folder, and named (for errors) by
    /// where they will be: in the target, subfolders too.
    #[test]
    fn staged_files_are_shown_at_their_target() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        let staging = Staging::new(&target).unwrap();
        let run = staging.dir().subdir("01-run").unwrap();
        run.write("response.csv", "t\n").unwrap();
        assert!(run.path().join("response.csv").is_file());
        assert_ne!(run.path(), target.join("01-run"));
        assert_eq!(run.shown("response.csv"), target.join("01-run/response.csv"));
        assert_eq!(staging.dir().shown("summary.json"), target.join("summary.json"));
    }

    /// A folder that cannot be made beside the target is reported without
    /// the hidden staging name (/proc takes no new folders, even from root).
    #[cfg(target_os = "linux")]
    #[test]
    fn an_unmakeable_folder_is_named_as_asked() {
        let e = Staging::new(Path::new("/proc/flexarm-results")).err().unwrap();
        let text = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert!(
            text.starts_with("cannot prepare the results folder /proc/flexarm-results: "),
            "{text}"
        );
        assert!(
            !text.contains("flexarm-tmp") && !text.contains("at path"),
            "{text}"
        );
    }

    /// The previous results, moved aside, are in a folder of this run's
    /// prefix (PID and all), which a later run removes once this process
    /// is gone.
    #[test]
    fn previous_results_move_aside_under_the_runs_prefix() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        let first = Staging::new(&target).unwrap();
        first.dir().write("summary.json", "{}").unwrap();
        first.commit().unwrap();
        let second = Staging::new(&target).unwrap();
        let old = second.move_aside().unwrap();
        let name = old.file_name().unwrap().to_str().unwrap().to_string();
        let mine = format!(".out.flexarm-tmp-{}-old-", std::process::id());
        assert!(name.starts_with(&mine), "{name}");
        assert!(old.join("previous/summary.json").is_file() && !target.exists());
    }
}
