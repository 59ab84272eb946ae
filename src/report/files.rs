//! The results folder. Every file is written to a temporary name in the
//! same folder and renamed into place, so a reader never sees half a file
//! and an interrupted run leaves the previous file intact (SPEC §5).

use std::io;
use std::path::{Path, PathBuf};

/// A folder that results are written into.
#[derive(Debug, Clone)]
pub struct OutputDir {
    path: PathBuf,
}

impl OutputDir {
    /// Creates the folder (and its parents) if needed.
    pub fn create(path: &Path) -> io::Result<Self> {
        std::fs::create_dir_all(path)?;
        Ok(Self {
            path: path.to_path_buf(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A subfolder, created.
    pub fn subdir(&self, name: &str) -> io::Result<Self> {
        Self::create(&self.path.join(name))
    }

    /// Writes `name` atomically: temporary file, then rename.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> io::Result<()> {
        let tmp = self.path.join(format!(".{name}.tmp-{}", std::process::id()));
        std::fs::write(&tmp, contents)?;
        std::fs::rename(&tmp, self.path.join(name)).inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })
    }
}
