//! The CLI's errors: bad input (exit 2), or an output that could not be written once the command
//! was under way (exit 1). Each names what was wrong.

use std::process::ExitCode;

use softstep::SceneError;

/// A command failed before or without simulating.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A scene file or preset is invalid.
    #[error("{0}")]
    Scene(#[from] SceneError),
    /// An argument is invalid: which one, and why.
    #[error("{0}")]
    Input(String),
    /// A file could not be read or written.
    #[error("{path}: {problem}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        problem: String,
    },
    /// An output (a file, or standard output) failed while it was being written: a full disk, a
    /// file-size limit, a closed pipe. Nothing half-written is left behind.
    #[error("{path}: cannot write: {problem}")]
    Output {
        /// The output as the user named it, or `standard output`.
        path: String,
        /// What went wrong.
        problem: String,
    },
}

impl CliError {
    /// The process exit code for this error: 1 for a failed output, 2 for bad input.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            CliError::Output { .. } => ExitCode::from(1),
            _ => ExitCode::from(2),
        }
    }

    /// A file error.
    pub fn file(path: impl AsRef<std::path::Path>, problem: impl std::fmt::Display) -> Self {
        CliError::File { path: path.as_ref().display().to_string(), problem: problem.to_string() }
    }
}

/// The result of a command: an exit code, or an error.
pub type CliResult = Result<ExitCode, CliError>;

/// Parses a finite positive number of seconds (clap value parser), checked by the engine's own
/// step check ([`softstep::ode::check_positive_seconds`]), with its message.
pub fn positive_seconds(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    softstep::ode::check_positive_seconds(x)?;
    Ok(x)
}

/// Parses a finite positive number (clap value parser), checked by the engine's own check
/// ([`softstep::ode::check_positive`]).
pub fn positive(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    softstep::ode::check_positive(x)?;
    Ok(x)
}

/// Parses a count (clap value parser): a whole number ≥ 1, also written `1e8`.
pub fn count(s: &str) -> Result<u64, String> {
    let x: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if x.is_finite() && x >= 1.0 && x.fract() == 0.0 && x <= u64::MAX as f64 {
        Ok(x as u64)
    } else {
        Err(format!("must be a whole number ≥ 1, got {s}"))
    }
}

/// Parses a size in bytes (clap value parser): a number with an optional suffix k, M, G or T
/// (powers of 1000), e.g. `500M`, `2G`, `1e9`.
pub fn bytes(s: &str) -> Result<u64, String> {
    let (number, scale) = match s.char_indices().last() {
        Some((i, 'k' | 'K')) => (&s[..i], 1e3),
        Some((i, 'M')) => (&s[..i], 1e6),
        Some((i, 'G')) => (&s[..i], 1e9),
        Some((i, 'T')) => (&s[..i], 1e12),
        _ => (s, 1.0),
    };
    let x: f64 =
        number.parse().map_err(|_| format!("`{s}` is not a size (a number of bytes, or with k, M, G, T)"))?;
    let b = (x * scale).round();
    if b.is_finite() && b >= 1.0 && b <= u64::MAX as f64 {
        Ok(b as u64)
    } else {
        Err(format!("must be at least 1 byte, got {s}"))
    }
}

/// A number for a message: as written when it is of everyday size, in exponent form when it is
/// huge or tiny (`1e300`, not three hundred digits).
pub fn short(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}
