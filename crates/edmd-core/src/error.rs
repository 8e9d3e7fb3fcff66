//! Typed errors. Every message names the offending particle, key or value so that a user
//! can fix the input without reading the source.

use thiserror::Error;

/// Everything that can go wrong while building or running a simulation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EdmdError {
    /// A scene key has a value outside its allowed range, or keys contradict each other.
    #[error("scene key `{key}`: {message}")]
    InvalidScene {
        /// The key (dotted path) that is wrong.
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// Two particles overlap in the initial configuration.
    #[error("particles {i} and {j} overlap: centre distance {distance} is less than the contact distance {contact}")]
    Overlap {
        /// First particle index.
        i: usize,
        /// Second particle index.
        j: usize,
        /// Their centre distance.
        distance: f64,
        /// The contact distance (sum of radii).
        contact: f64,
    },
    /// A particle lies (partly) outside the box.
    #[error("particle {i} lies outside the box: {detail}")]
    OutsideBox {
        /// The particle index.
        i: usize,
        /// Where it is and where the box is.
        detail: String,
    },
    /// A number is NaN or infinite.
    #[error("`{key}` must be a finite number, got {value}")]
    NotFinite {
        /// Which key or array element.
        key: String,
        /// The value as text.
        value: String,
    },
    /// The scene file is not valid JSON or has an unknown or misspelt key.
    #[error("scene file: {0}")]
    Parse(String),
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A run asked to reach a time (to draw it, or to sample it) stopped before it: an
    /// inelastic collapse, the collision cap, or collisions that stalled. Not bad input: the
    /// scene is valid, its dynamics ended the run; the CLI exits 3 as for a run that stops early.
    #[error("t = {time} was not reached: {reason}")]
    NotReached {
        /// The time asked for.
        time: f64,
        /// Why the run stopped (the summary's message).
        reason: String,
    },
}

impl EdmdError {
    /// Shorthand for [`EdmdError::InvalidScene`].
    pub fn scene(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self::InvalidScene {
            key: key.into(),
            message: message.into(),
        }
    }

    /// Shorthand for [`EdmdError::Io`].
    pub fn io(path: &std::path::Path, err: &std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            message: err.to_string(),
        }
    }
}

/// The result type of edmd.
pub type Result<T, E = EdmdError> = std::result::Result<T, E>;

/// Checks that `value` is finite, naming `key` in the error otherwise.
pub fn finite(key: impl FnOnce() -> String, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(EdmdError::NotFinite {
            key: key(),
            value: value.to_string(),
        })
    }
}
