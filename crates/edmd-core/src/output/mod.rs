//! Outputs a physicist reads with the tools they already use: trajectory frames taken at fixed
//! intervals of simulated time ([`xyz`]: extended XYZ for OVITO and ASE; GSD lives in the CLI,
//! which carries that dependency), the thermo log ([`thermo`]: CSV for pandas) and restart
//! files (a scene with the exact unsynchronised state, see [`RestartSpec`]).
//!
//! Frames are taken by stopping the simulation at the frame times ([`crate::Simulation::run`]
//! with [`crate::Stop::Time`]), never by checks inside the event loop, so a run with outputs
//! carries out exactly the events of a run without.
//!
//! The scene key `"output"` ([`OutputSpec`]) and the restart block `"restart"`
//! ([`RestartSpec`]) are defined here so that every engine's scene accepts the same keys.

pub mod background;
pub mod thermo;
pub mod xyz;

use crate::error::{EdmdError, Result};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};

/// One snapshot of the system at an exact time, in three dimensions whatever the engine's
/// (unused coordinates are 0).
#[derive(Debug, Default, PartialEq)]
pub struct Frame {
    /// Absolute simulation time.
    pub time: f64,
    /// The engine's dimension (1, 2 or 3).
    pub dimension: usize,
    /// Centres at `time`.
    pub positions: Vec<[f64; 3]>,
    /// Velocities at `time`.
    pub velocities: Vec<[f64; 3]>,
    /// Radii.
    pub radii: Vec<f64>,
    /// Box edge lengths; the box is `[0, L_x] × [0, L_y] × [0, L_z]`. Dimensions the engine
    /// does not have get a nominal length of 1.
    pub box_lengths: [f64; 3],
    /// Which box directions are periodic.
    pub periodic: [bool; 3],
    /// Hard walls at the low and high end of each direction (for pictures; an open end of a
    /// 1D line is `false`).
    pub walls: [[bool; 2]; 3],
}

/// `clone_from` reuses the vectors' allocations (a derived `Clone` would allocate new ones),
/// so that frames copied into recycled buffers ([`background::Threaded`]) cost no allocation.
impl Clone for Frame {
    fn clone(&self) -> Self {
        Self {
            time: self.time,
            dimension: self.dimension,
            positions: self.positions.clone(),
            velocities: self.velocities.clone(),
            radii: self.radii.clone(),
            box_lengths: self.box_lengths,
            periodic: self.periodic,
            walls: self.walls,
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.time = source.time;
        self.dimension = source.dimension;
        self.positions.clone_from(&source.positions);
        self.velocities.clone_from(&source.velocities);
        self.radii.clone_from(&source.radii);
        self.box_lengths = source.box_lengths;
        self.periodic = source.periodic;
        self.walls = source.walls;
    }
}

impl Frame {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Builds a frame from an engine's JSON positions and velocities (numbers in 1D, arrays of
    /// numbers otherwise): the fallback for engines that do not implement
    /// [`crate::runner::Engine::frame`] themselves. Radii are 0 and the box is nominal.
    pub fn from_json(
        dimension: usize,
        positions: &serde_json::Value,
        velocities: &serde_json::Value,
    ) -> Self {
        fn vectors(v: &serde_json::Value) -> Vec<[f64; 3]> {
            let Some(a) = v.as_array() else {
                return Vec::new();
            };
            a.iter()
                .map(|p| {
                    let mut out = [0.0; 3];
                    match p {
                        serde_json::Value::Array(xs) => {
                            for (o, x) in out.iter_mut().zip(xs) {
                                *o = x.as_f64().unwrap_or(f64::NAN);
                            }
                        }
                        x => out[0] = x.as_f64().unwrap_or(f64::NAN),
                    }
                    out
                })
                .collect()
        }
        let positions = vectors(positions);
        let n = positions.len();
        Self {
            time: 0.0,
            dimension,
            positions,
            velocities: vectors(velocities),
            radii: vec![0.0; n],
            box_lengths: [1.0; 3],
            periodic: [false; 3],
            walls: [[false; 2]; 3],
        }
    }

    /// Speed of particle `k`.
    pub fn speed(&self, k: usize) -> f64 {
        let v = self.velocities.get(k).copied().unwrap_or_default();
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }
}

/// Somewhere frames go: a trajectory file, an in-memory collector, a picture.
pub trait FrameSink {
    /// Takes one frame.
    fn write(&mut self, frame: &Frame) -> Result<()>;
    /// Makes everything written so far durable under the final name (called at the end of the
    /// run, also an interrupted one). The default does nothing.
    fn commit(self: Box<Self>) -> Result<()> {
        Ok(())
    }
}

/// Collects frames in memory (for pictures and the HTML viewer).
#[derive(Debug, Clone, Default)]
pub struct FrameCollector {
    /// The frames taken.
    pub frames: std::sync::Arc<std::sync::Mutex<Vec<Frame>>>,
}

impl FrameSink for FrameCollector {
    fn write(&mut self, frame: &Frame) -> Result<()> {
        if let Ok(mut f) = self.frames.lock() {
            f.push(frame.clone());
        }
        Ok(())
    }
}

/// When samples are taken: every `every` of simulated time, at absolute times `k · every`
/// (so restarted runs stay on the same grid), or at listed absolute times.
#[derive(Debug, Clone, PartialEq)]
pub enum Schedule {
    /// At `k · every` for every whole `k` with `k · every` at or after the start.
    Every(f64),
    /// At these absolute times (increasing; those before the start are skipped).
    Times(Vec<f64>),
}

impl Schedule {
    /// The first sample time at or after `t`, if any.
    pub fn first_at_or_after(&self, t: f64) -> Option<f64> {
        match self {
            Schedule::Every(dt) => {
                let k = (t / dt).ceil();
                let mut x = k * dt;
                if x < t {
                    x = (k + 1.0) * dt;
                }
                Some(x)
            }
            Schedule::Times(ts) => ts.iter().copied().find(|&x| x >= t),
        }
    }

    /// The first sample time strictly after `t`, if any.
    pub fn first_after(&self, t: f64) -> Option<f64> {
        match self {
            Schedule::Every(dt) => {
                let k = (t / dt).floor() + 1.0;
                let mut x = k * dt;
                if x <= t {
                    x = (k + 1.0) * dt;
                }
                Some(x)
            }
            Schedule::Times(ts) => ts.iter().copied().find(|&x| x > t),
        }
    }
}

/// Trajectory file formats.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum TrajectoryFormat {
    /// Extended XYZ (OVITO, ASE): text, full `f64` precision.
    Xyz,
    /// GSD, HOOMD schema (OVITO, the `gsd` Python package, freud): binary, `f32`.
    Gsd,
}

impl TrajectoryFormat {
    /// The format a file name's extension asks for.
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("xyz") || e.eq_ignore_ascii_case("extxyz") => {
                Ok(Self::Xyz)
            }
            Some(e) if e.eq_ignore_ascii_case("gsd") => Ok(Self::Gsd),
            _ => Err(EdmdError::scene(
                "output.trajectory.file",
                format!(
                    "cannot tell the format of {}: name it .xyz or .gsd, or give `format`",
                    path.display()
                ),
            )),
        }
    }
}

/// `"output.trajectory"`: frames every `every` of simulated time.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// The file (`.xyz` or `.gsd`).
    pub file: PathBuf,
    /// Interval of simulated time between frames.
    pub every: f64,
    /// The format, if the extension does not tell.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<TrajectoryFormat>,
}

impl TrajectorySpec {
    /// The format: the explicit one, or the extension's.
    pub fn format(&self) -> Result<TrajectoryFormat> {
        match self.format {
            Some(f) => Ok(f),
            None => TrajectoryFormat::from_path(&self.file),
        }
    }
}

/// `"output.thermo"`: one CSV row per interval.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ThermoSpec {
    /// The CSV file.
    pub file: PathBuf,
    /// Interval of simulated time per row.
    pub every: f64,
}

/// `"output.restart"`: the state as a scene file that continues the run bit for bit.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RestartOutSpec {
    /// The scene file to write (overwritten at every checkpoint; atomic).
    pub file: PathBuf,
    /// Also write it every this much simulated time (default: only at the end).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every: Option<f64>,
}

fn one_or_many<'de, D: Deserializer<'de>>(
    d: D,
) -> std::result::Result<Vec<TrajectorySpec>, D::Error> {
    // Parse through a Value so that the error of a misspelt key is kept.
    let v = serde_json::Value::deserialize(d)?;
    if v.is_array() {
        serde_json::from_value::<Vec<TrajectorySpec>>(v).map_err(serde::de::Error::custom)
    } else {
        serde_json::from_value::<TrajectorySpec>(v)
            .map(|t| vec![t])
            .map_err(serde::de::Error::custom)
    }
}

/// `"output"`: what a run writes besides its summary. Nothing by default.
///
/// ```json
/// "output": {
///   "trajectory": [{"file": "run.xyz", "every": 0.5}, {"file": "run.gsd", "every": 0.5}],
///   "thermo": {"file": "thermo.csv", "every": 1.0},
///   "restart": {"file": "restart.json", "every": 100.0},
///   "events": "collisions.csv"
/// }
/// ```
/// File names are relative to the working directory.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Trajectory files (one object or a list).
    #[serde(
        default,
        deserialize_with = "one_or_many",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub trajectory: Vec<TrajectorySpec>,
    /// The thermo log.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermo: Option<ThermoSpec>,
    /// Restart files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart: Option<RestartOutSpec>,
    /// One CSV row per collision (`time,kind,i,j`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub events: Option<PathBuf>,
}

fn positive_interval(key: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(EdmdError::scene(
            key,
            format!("the interval must be a finite number > 0, got {x}"),
        ))
    }
}

impl OutputSpec {
    /// Checks intervals and formats.
    pub fn validate(&self) -> Result<()> {
        for t in &self.trajectory {
            positive_interval("output.trajectory.every", t.every)?;
            t.format()?;
        }
        if let Some(t) = &self.thermo {
            positive_interval("output.thermo.every", t.every)?;
        }
        if let Some(r) = &self.restart {
            if let Some(e) = r.every {
                positive_interval("output.restart.every", e)?;
            }
        }
        Ok(())
    }

    /// Reads the `"output"` key of scene JSON, if any (unknown keys are errors).
    pub fn from_scene(scene: &serde_json::Value) -> Result<Self> {
        match scene.get("output") {
            None | Some(serde_json::Value::Null) => Ok(Self::default()),
            Some(v) => {
                let spec: Self = serde_json::from_value(v.clone())
                    .map_err(|e| EdmdError::Parse(format!("key `output`: {e}")))?;
                spec.validate()?;
                Ok(spec)
            }
        }
    }
}

/// For `skip_serializing_if`, which passes a reference.
#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// Writes a time-stamped `f64` that JSON cannot hold (−∞ as `null`).
fn opt_finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// `"restart"` in a scene: the unsynchronised state a bit-identical continuation needs,
/// written by `edmd run` (see `docs/outputs.md`). The scene's `positions` are then each
/// particle's position at its own clock, not at a common time.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RestartSpec {
    /// The time origin as its compensated pair (high, low).
    pub origin: [f64; 2],
    /// The time on that origin.
    pub now: f64,
    /// Events since the origin last moved.
    pub events_since_rebase: u64,
    /// Cell crossings since the last collision, for the stall guard
    /// ([`crate::Limits::max_quiet_events`]); written only when not 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub quiet_events: u64,
    /// Each particle's clock, on the origin.
    pub clocks: Vec<f64>,
    /// The collision rule's per-particle history (TC model: last collision times on the
    /// origin; `null` for never).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history: Option<Vec<Option<f64>>>,
    /// Collisions carried out before the restart (information only).
    #[serde(default)]
    pub collisions: u64,
}

impl RestartSpec {
    /// Builds the block.
    pub fn new(
        origin: (f64, f64),
        now: f64,
        events_since_rebase: u64,
        quiet_events: u64,
        clocks: Vec<f64>,
        history: Option<&[f64]>,
        collisions: u64,
    ) -> Self {
        Self {
            origin: [origin.0, origin.1],
            now,
            events_since_rebase,
            quiet_events,
            clocks,
            history: history.map(|h| h.iter().map(|&x| opt_finite(x)).collect()),
            collisions,
        }
    }

    /// Checks it against `n` particles and the scene's `time`, `start`, which must be the
    /// time the block gives (`origin + now`, as the writer sums it: a file `edmd run` wrote
    /// agrees to the bit).
    pub fn validate(&self, n: usize, start: f64) -> Result<()> {
        crate::scene::all_finite("restart.origin", self.origin)?;
        crate::error::finite(|| "restart.now".into(), self.now)?;
        // A contradiction here ran the state from the block's time to the scene's stop: an
        // origin of −10³⁰⁰ in a file whose `time` said 20 ran on for ever.
        if self.time() != start {
            return Err(EdmdError::scene(
                "restart",
                format!(
                    "the block puts the state at t = {:?} (origin {:?} + {:?} + now {:?}), but \
                     the scene's `time` is {start:?}: a restart file's time and block must agree",
                    self.time(),
                    self.origin[0],
                    self.origin[1],
                    self.now
                ),
            ));
        }
        if self.clocks.len() != n {
            return Err(EdmdError::scene(
                "restart.clocks",
                format!(
                    "has {} entries but there are {n} particles",
                    self.clocks.len()
                ),
            ));
        }
        crate::scene::all_finite("restart.clocks", self.clocks.iter().copied())?;
        // A particle's clock is the time of its position: never later than the restart's.
        if let Some((k, &t)) = self.clocks.iter().enumerate().find(|(_, &t)| t > self.now) {
            return Err(EdmdError::scene(
                format!("restart.clocks[{k}]"),
                format!("clock {t} lies after the restart time {}", self.now),
            ));
        }
        if let Some(h) = &self.history {
            if h.len() != n {
                return Err(EdmdError::scene(
                    "restart.history",
                    format!("has {} entries but there are {n} particles", h.len()),
                ));
            }
        }
        Ok(())
    }

    /// The history with `null` read back as −∞.
    pub fn history_values(&self) -> Option<Vec<f64>> {
        self.history
            .as_ref()
            .map(|h| h.iter().map(|x| x.unwrap_or(f64::NEG_INFINITY)).collect())
    }

    /// The resume point for [`crate::runner::RunOptions::resume`].
    pub fn resume(&self) -> crate::runner::Resume {
        crate::runner::Resume {
            origin: (self.origin[0], self.origin[1]),
            now: self.now,
            events_since_rebase: self.events_since_rebase,
            quiet_events: self.quiet_events,
        }
    }

    /// The absolute time of the state.
    pub fn time(&self) -> f64 {
        self.origin[0] + (self.origin[1] + self.now)
    }
}
