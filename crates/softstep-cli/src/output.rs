//! Everything the CLI writes: output files, standard output, and what happens to half-written
//! files when a command fails or is stopped by a signal.
//!
//! An output path is resolved once, before the work starts ([`OutputFile::create`]):
//!
//! - `-` is standard output;
//! - a symlink is followed (to at most [`MAX_SYMLINKS`] links; a loop is named as such) and its
//!   target is what gets written, so the link stays a link;
//! - an existing regular file, or a new name, is written to a temporary sibling
//!   (`.NAME.PID-N.partial`, with the replaced file's permissions) and renamed over the target
//!   only when complete: a reader sees the old file or the new one, never half of one;
//! - anything else that exists (a FIFO, a character device such as `/dev/null`) is written into
//!   directly, as the shell's `> path` would: renaming over it would replace the device or pipe.
//!
//! Every temporary file is registered here while it exists. A write, flush or rename error
//! (a full disk, a file-size limit: SIGXFSZ is ignored so the write fails with `EFBIG` instead
//! of killing the process) removes it on the way out ([`Drop`]); SIGINT, SIGTERM and SIGHUP are
//! caught on a thread of their own ([`handle_signals`]), which removes every registered temporary
//! file and exits with the conventional status 128 + the signal number.
//!
//! Standard output is written through [`stdout_line`] (the [`outln!`] macro): a closed pipe or
//! a full disk is an error with a message (exit 1), never a panic.

use std::fs::{File, OpenOptions, Permissions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::error::CliError;

/// Most symlinks followed when resolving an output path (Linux's own limit, `MAXSYMLINKS`).
pub const MAX_SYMLINKS: usize = 40;

/// The temporary files that exist now: removed by the signal thread before it exits.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Tells temporary files of one process apart (two outputs in one folder).
static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// `println!` for standard output that returns a [`CliError`] (a closed pipe, a full disk)
/// instead of panicking: `outln!("{x}")?`.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => { $crate::output::stdout_line(format_args!($($arg)*)) };
}

/// Writes one line to standard output.
pub fn stdout_line(line: std::fmt::Arguments) -> Result<(), CliError> {
    let mut out = io::stdout().lock();
    out.write_fmt(line).and_then(|()| out.write_all(b"\n")).map_err(stdout_error)
}

/// Writes `text` to standard output and flushes it.
pub fn stdout_text(text: &str) -> Result<(), CliError> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes()).and_then(|()| out.flush()).map_err(stdout_error)
}

/// Flushes standard output (the end of every command).
pub fn flush_stdout() -> Result<(), CliError> {
    io::stdout().flush().map_err(stdout_error)
}

fn stdout_error(e: io::Error) -> CliError {
    CliError::Output { path: "standard output".into(), problem: e.to_string() }
}

/// Installs the signal behaviour described in the module doc: SIGINT, SIGTERM and SIGHUP remove
/// the temporary files and exit with 128 + the signal number; SIGXFSZ is ignored, so a write
/// past the file-size limit fails (`File too large`) and takes the error path. (SIGPIPE is
/// already ignored by Rust's runtime: a closed pipe is a write error.) Call first in `main`.
#[cfg(unix)]
pub fn handle_signals() -> Result<(), CliError> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    // SAFETY: SIG_IGN is a valid disposition and no handler of ours is replaced.
    unsafe {
        libc::signal(SIGXFSZ, libc::SIG_IGN);
    }
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
        .map_err(|e| CliError::Input(format!("cannot install the signal handlers: {e}")))?;
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            // Held until the process exits: no temporary file can be created after this point.
            let temporaries = TEMPORARIES.lock().unwrap_or_else(|p| p.into_inner());
            for t in temporaries.iter() {
                let _ = std::fs::remove_file(t);
            }
            let name = signal_hook::low_level::signal_name(signal).unwrap_or("a signal");
            let _ =
                writeln!(io::stderr(), "softstep: stopped by {name}; no output file was left half-written");
            std::process::exit(128 + signal);
        }
    });
    Ok(())
}

/// Where an output path leads.
enum Resolved {
    /// `-`.
    Stdout,
    /// A regular file or a new name: written to a temporary sibling and renamed over it, keeping
    /// the permissions of the file it replaces.
    Replace(PathBuf, Option<Permissions>),
    /// A FIFO, a device, …: written into directly.
    Direct(PathBuf),
}

/// Follows `path`'s symlinks (at most [`MAX_SYMLINKS`]) to the name they end at, with what is
/// there (`None`: nothing yet). A loop, or a longer chain, is an error saying so.
pub fn follow(path: &Path) -> Result<(PathBuf, Option<std::fs::Metadata>), CliError> {
    let mut p = path.to_path_buf();
    for _ in 0..=MAX_SYMLINKS {
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok((p, None)),
            Err(e) => return Err(CliError::file(path, format!("cannot open: {e}"))),
        };
        if !meta.file_type().is_symlink() {
            return Ok((p, Some(meta)));
        }
        let link = std::fs::read_link(&p).map_err(|e| CliError::file(path, format!("cannot open: {e}")))?;
        p = match p.parent() {
            Some(dir) if link.is_relative() => dir.join(link),
            _ => link,
        };
    }
    Err(CliError::file(path, format!("is a symlink loop (more than {MAX_SYMLINKS} links followed)")))
}

/// Where an output at `path` writes.
fn resolve(path: &Path) -> Result<Resolved, CliError> {
    if path.as_os_str() == "-" {
        return Ok(Resolved::Stdout);
    }
    Ok(match follow(path)? {
        (target, None) => Resolved::Replace(target, None),
        (_, Some(meta)) if meta.is_dir() => return Err(CliError::file(path, "is a directory")),
        (target, Some(meta)) if meta.is_file() => Resolved::Replace(target, Some(meta.permissions())),
        (target, Some(_)) => Resolved::Direct(target),
    })
}

/// `text` with its control characters escaped (`\u{1b}`, `\n`), for names read from files
/// that are printed as text: a scene's name must not move the cursor or recolour the terminal.
pub fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return text.into();
    }
    text.chars()
        .map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() })
        .collect::<String>()
        .into()
}

/// The file behind an output: a file, or standard output.
enum Sink {
    File(File),
    Stdout(io::Stdout),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Sink::File(f) => f.write(buf),
            Sink::Stdout(s) => s.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::File(f) => f.flush(),
            Sink::Stdout(s) => s.flush(),
        }
    }
}

/// A temporary file, registered for the signal thread while it exists and removed on drop
/// unless it was renamed into place.
struct Temporary {
    path: PathBuf,
    renamed: bool,
}

impl Temporary {
    /// Creates a new, empty temporary sibling of `target`.
    fn create(target: &Path, shown: &Path) -> Result<(Temporary, File), CliError> {
        let name = target.file_name().ok_or_else(|| CliError::file(shown, "is not a file name"))?;
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let path =
            target.with_file_name(format!(".{}.{}-{n}.partial", name.to_string_lossy(), std::process::id()));
        // Registered before it exists, under the lock the signal thread holds to the end.
        let mut temporaries = TEMPORARIES.lock().unwrap_or_else(|p| p.into_inner());
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(|e| CliError::file(shown, format!("cannot write: {e}")))?;
        temporaries.push(path.clone());
        Ok((Temporary { path, renamed: false }, file))
    }

    /// Renames the temporary file over `target`.
    fn rename_to(&mut self, target: &Path) -> io::Result<()> {
        std::fs::rename(&self.path, target)?;
        self.renamed = true;
        Ok(())
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        let mut temporaries = TEMPORARIES.lock().unwrap_or_else(|p| p.into_inner());
        if !self.renamed {
            let _ = std::fs::remove_file(&self.path);
        }
        temporaries.retain(|t| t != &self.path);
    }
}

/// An output being written: visible under its name only on [`OutputFile::commit`] when it
/// replaces a file; dropped uncommitted, it leaves nothing behind.
pub struct OutputFile {
    /// The path as the user gave it (for messages).
    shown: PathBuf,
    /// The file renamed into place on commit, with its temporary file.
    staged: Option<(PathBuf, Temporary)>,
    writer: BufWriter<Sink>,
}

impl OutputFile {
    /// Starts writing `path` (see the module doc): checks it can be written before any work is
    /// done, so a bad path fails a command at once.
    pub fn create(path: &Path) -> Result<Self, CliError> {
        let (sink, staged) = match resolve(path)? {
            Resolved::Stdout => (Sink::Stdout(io::stdout()), None),
            Resolved::Direct(target) => {
                // `> path`: no temporary file can stand in for a pipe or a device.
                let file = OpenOptions::new()
                    .write(true)
                    .truncate(true)
                    .open(&target)
                    .map_err(|e| CliError::file(path, format!("cannot write: {e}")))?;
                (Sink::File(file), None)
            }
            Resolved::Replace(target, permissions) => {
                let (temp, file) = Temporary::create(&target, path)?;
                if let Some(p) = permissions {
                    file.set_permissions(p)
                        .map_err(|e| CliError::file(path, format!("cannot write: {e}")))?;
                }
                (Sink::File(file), Some((target, temp)))
            }
        };
        Ok(OutputFile { shown: path.to_path_buf(), staged, writer: BufWriter::new(sink) })
    }

    /// True when this output is standard output.
    pub fn is_stdout(&self) -> bool {
        matches!(self.writer.get_ref(), Sink::Stdout(_))
    }

    /// The error for a failed write of this output.
    pub fn error(&self, e: io::Error) -> CliError {
        CliError::Output { path: self.shown.display().to_string(), problem: e.to_string() }
    }

    /// Writes all of `bytes`.
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), CliError> {
        self.writer.write_all(bytes).map_err(|e| self.error(e))
    }

    /// Flushes, and renames the temporary file into place.
    pub fn commit(mut self) -> Result<(), CliError> {
        self.writer.flush().map_err(|e| self.error(e))?;
        if let Sink::File(f) = self.writer.get_ref() {
            // A file that is replaced is complete on disk before its name points at it.
            if self.staged.is_some() {
                f.sync_all().map_err(|e| self.error(e))?;
            }
        }
        if let Some((target, temp)) = &mut self.staged {
            temp.rename_to(target).map_err(|e| CliError::Output {
                path: self.shown.display().to_string(),
                problem: format!("cannot rename the finished file into place: {e}"),
            })?;
        }
        Ok(())
    }
}

/// Writes `text` to `path` (see [`OutputFile`]).
pub fn write_text(path: &Path, text: &str) -> Result<(), CliError> {
    write_bytes(path, text.as_bytes())
}

/// Writes `bytes` to `path` (see [`OutputFile`]).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let mut f = OutputFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

/// Two outputs of one command that lead to the same file (`--out x --save-final x`, or through
/// a symlink) would overwrite each other: an error naming both flags.
pub fn check_distinct(outputs: &[(&str, &Path)]) -> Result<(), CliError> {
    let key = |p: &Path| -> Option<PathBuf> {
        if p.as_os_str() == "-" {
            return Some(PathBuf::from("-"));
        }
        match resolve(p).ok()? {
            Resolved::Stdout => Some(PathBuf::from("-")),
            Resolved::Replace(t, _) | Resolved::Direct(t) => {
                let dir = t.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
                Some(std::fs::canonicalize(dir).ok()?.join(t.file_name()?))
            }
        }
    };
    for (i, (flag_a, a)) in outputs.iter().enumerate() {
        for (flag_b, b) in &outputs[i + 1..] {
            if key(a).is_some() && key(a) == key(b) {
                return Err(CliError::Input(format!(
                    "{flag_a} {} and {flag_b} {} are the same file: give each its own",
                    a.display(),
                    b.display()
                )));
            }
        }
    }
    Ok(())
}
