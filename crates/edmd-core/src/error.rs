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
    /// The event rate ran away: infinitely many collisions in finite time. Inelastic collapse,
    /// particles packed with no room to move (an elastic gas can do that too: rods filling
    /// their line, a disc as wide as its box; the scene loaders refuse those inputs, a model
    /// built directly is stopped here), or one collision that changes nothing repeated
    /// (a contact below round-off), so the message names none alone.
    #[error("collapse at t = {time}: {window} events advanced time by only {span:e} (infinitely many collisions in finite time: an inelastic collapse, particles with no room to move, or a contact below round-off); most active particles {particles:?}")]
    Collapse {
        /// Simulation time at detection.
        time: f64,
        /// The number of events in the detection window.
        window: u64,
        /// How much time those events spanned.
        span: f64,
        /// The particles that took part most often in the last events.
        particles: Vec<usize>,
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
