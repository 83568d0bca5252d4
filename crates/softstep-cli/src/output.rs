//! Files the CLI writes: always to a temporary sibling first, renamed into place only when
//! complete, so a failed command leaves no partial file behind.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::CliError;

/// A file being written; becomes visible under its name only on [`AtomicFile::commit`].
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `target` (checks that its folder exists and is writable).
    pub fn create(target: &Path) -> Result<Self, CliError> {
        if target.is_dir() {
            return Err(CliError::file(target, "is a directory"));
        }
        let name = target.file_name().ok_or_else(|| CliError::file(target, "is not a file name"))?;
        let temp =
            target.with_file_name(format!(".{}.partial-{}", name.to_string_lossy(), std::process::id()));
        let file = File::create(&temp).map_err(|e| CliError::file(target, format!("cannot write: {e}")))?;
        Ok(AtomicFile { target: target.to_path_buf(), temp, writer: Some(BufWriter::new(file)) })
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("not yet committed")
    }

    /// Flushes and renames into place.
    pub fn commit(mut self) -> Result<(), CliError> {
        let mut w = self.writer.take().expect("committed once");
        w.flush().map_err(|e| CliError::file(&self.target, format!("cannot write: {e}")))?;
        drop(w);
        std::fs::rename(&self.temp, &self.target)
            .map_err(|e| CliError::file(&self.target, format!("cannot write: {e}")))
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Writes `text` to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> Result<(), CliError> {
    let mut f = AtomicFile::create(path)?;
    f.writer().write_all(text.as_bytes()).map_err(|e| CliError::file(path, format!("cannot write: {e}")))?;
    f.commit()
}
