//! The thermo log: one CSV row per sampling interval,
//!
//! `time,kinetic_energy,temperature,pressure,pair_collisions,wall_collisions,events_per_second`
//!
//! - `time`: absolute time at the end of the interval;
//! - `kinetic_energy`: at that time;
//! - `temperature`: 2⟨K⟩/(d N), ⟨K⟩ the exact time average of the kinetic energy over the
//!   interval;
//! - `pressure`: over the interval, from the engine's formula (wall impulses or the
//!   collisional virial; empty where the geometry defines none);
//! - `pair_collisions`, `wall_collisions`: in the interval;
//! - `events_per_second`: events of the interval per second of wall-clock time.

use crate::error::{EdmdError, Result};
use crate::io::AtomicFile;
use crate::observe::Tally;
use std::io::Write;
use std::path::Path;

/// The CSV header.
pub const HEADER: &str =
    "time,kinetic_energy,temperature,pressure,pair_collisions,wall_collisions,events_per_second";

/// One row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Absolute time at the end of the interval.
    pub time: f64,
    /// Kinetic energy at `time`.
    pub kinetic_energy: f64,
    /// Temperature over the interval.
    pub temperature: f64,
    /// Pressure over the interval, if the geometry defines one.
    pub pressure: Option<f64>,
    /// Pair collisions in the interval.
    pub pair_collisions: u64,
    /// Wall collisions in the interval.
    pub wall_collisions: u64,
    /// Events per wall-clock second in the interval.
    pub events_per_second: f64,
}

/// Streams rows to a CSV file that appears under its name at [`ThermoLog::commit`].
#[derive(Debug)]
pub struct ThermoLog {
    file: AtomicFile,
    rows: u64,
}

impl ThermoLog {
    /// Starts writing `path` (with the header).
    pub fn create(path: &Path) -> Result<Self> {
        let mut file = AtomicFile::create(path)?;
        writeln!(file.writer(), "{HEADER}").map_err(|e| EdmdError::io(path, &e))?;
        Ok(Self { file, rows: 0 })
    }

    /// Appends a row.
    pub fn row(&mut self, r: &Row) -> Result<()> {
        let p = r.pressure.map(|p| format!("{p:?}")).unwrap_or_default();
        let path = self.file.path().to_path_buf();
        writeln!(
            self.file.writer(),
            "{:?},{:?},{:?},{p},{},{},{:.6e}",
            r.time,
            r.kinetic_energy,
            r.temperature,
            r.pair_collisions,
            r.wall_collisions,
            r.events_per_second
        )
        .map_err(|e| EdmdError::io(&path, &e))?;
        self.rows += 1;
        Ok(())
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Renames the file into place.
    pub fn commit(self) -> Result<()> {
        self.file.commit()
    }
}

/// The tally of the interval between two snapshots `before` and `now` of a running tally, so
/// that an engine's observables (pressure …) can be evaluated over one interval.
pub fn interval(now: &Tally, before: &Tally) -> Tally {
    now.since(before)
}
