//! Running a built model to its stop with the standard outputs: the summary, the collision log.
//! Engines implement [`Engine`] (what only they know: shapes of the state, geometry-dependent
//! observables); [`run`] does the rest, generically, so every engine gets the same summary keys.

use crate::calendar::CalendarQueue;
use crate::error::Result;
use crate::io::AtomicFile;
use crate::model::Model;
use crate::observe::{Observer, PairCollision, Tally, WallCollision};
use crate::scene::SchedulerKind;
use crate::scheduler::{AllPairs, EarliestEventQueue, EventHeap, Scheduler};
use crate::sim::{Counts, Limits, Simulation, Status, Stop};
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// What an engine adds to [`Model`] so that [`run`] can report on it.
pub trait Engine: Model + Sized {
    /// Spatial dimension.
    const DIM: usize;
    /// Names of the walls by wall number, as written in the collision log.
    fn wall_names(&self) -> &'static [&'static str];
    /// Positions at time `t` (current origin), in the scene file's JSON shape.
    fn positions_json(&self, t: f64) -> Value;
    /// Velocities, in the scene file's JSON shape.
    fn velocities_json(&self) -> Value;
    /// Adds geometry-dependent observables (pressure, packing fraction, …) computed from the
    /// tallies of the run.
    fn observables(&self, tally: &Tally, out: &mut Map<String, Value>);
}

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Which scheduler.
    pub scheduler: SchedulerKind,
    /// When to stop.
    pub stop: Stop,
    /// Safety limits.
    pub limits: Limits,
    /// Absolute start time.
    pub start_time: f64,
    /// Write one CSV row per collision here.
    pub events_csv: Option<PathBuf>,
    /// The collision rule's description, copied into the summary.
    pub rule: String,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// How it ended.
    pub status: Status,
    /// Its event counts.
    pub counts: Counts,
    /// The summary (the `--summary` JSON).
    pub summary: Map<String, Value>,
}

/// Streams collisions to CSV `time,kind,i,j`, times on the absolute origin.
struct CsvLog {
    file: AtomicFile,
    origin: f64,
    walls: &'static [&'static str],
    error: Option<std::io::Error>,
}

impl CsvLog {
    fn row(&mut self, t: f64, kind: &str, i: usize, j: &dyn std::fmt::Display) {
        if self.error.is_none() {
            let t = self.origin + t;
            if let Err(e) = writeln!(self.file.writer(), "{t},{kind},{i},{j}") {
                self.error = Some(e);
            }
        }
    }
}

impl Observer for CsvLog {
    fn pair(&mut self, c: &PairCollision) {
        self.row(c.time, "pair", c.i, &c.j);
    }
    fn wall(&mut self, c: &WallCollision) {
        let name = self.walls.get(c.wall as usize).copied().unwrap_or("wall");
        self.row(c.time, "wall", c.i, &name);
    }
    fn rebase(&mut self, shift: f64) {
        self.origin += shift;
    }
}

/// Runs `model` as `opts` says and assembles the summary.
pub fn run<M: Engine>(model: M, opts: &RunOptions) -> Result<RunOutput> {
    match opts.scheduler {
        SchedulerKind::Queue => with_scheduler(model, EarliestEventQueue::new(), opts),
        SchedulerKind::Heap => with_scheduler(model, EventHeap::new(), opts),
        SchedulerKind::Calendar => with_scheduler(model, CalendarQueue::new(), opts),
        SchedulerKind::AllPairs => with_scheduler(model, AllPairs, opts),
    }
}

fn with_scheduler<M: Engine, S: Scheduler<M>>(
    model: M,
    scheduler: S,
    opts: &RunOptions,
) -> Result<RunOutput> {
    let tally = Tally::new(model.kinetic_energy(), model.wall_names().len());
    match &opts.events_csv {
        None => finish(
            Simulation::new(model, scheduler, tally, opts.start_time),
            opts,
            |t| t,
            None::<fn(Tally) -> Result<()>>,
        ),
        Some(path) => {
            let mut file = AtomicFile::create(path)?;
            writeln!(file.writer(), "time,kind,i,j").map_err(|e| crate::EdmdError::io(path, &e))?;
            let log = CsvLog {
                file,
                origin: opts.start_time,
                walls: model.wall_names(),
                error: None,
            };
            finish(
                Simulation::new(model, scheduler, (tally, log), opts.start_time),
                opts,
                |o| &o.0,
                Some(|o: (Tally, CsvLog)| -> Result<()> {
                    let log = o.1;
                    if let Some(e) = log.error {
                        return Err(crate::EdmdError::io(log.file.path(), &e));
                    }
                    log.file.commit()
                }),
            )
        }
    }
}

fn finish<M, S, O, G, C>(
    sim: Simulation<M, S, O>,
    opts: &RunOptions,
    tally_of: G,
    close: Option<C>,
) -> Result<RunOutput>
where
    M: Engine,
    S: Scheduler<M>,
    O: Observer,
    G: Fn(&O) -> &Tally,
    C: FnOnce(O) -> Result<()>,
{
    let mut sim = sim.with_limits(opts.limits);
    let ke0 = sim.model.kinetic_energy();
    let clock = Instant::now();
    let status = sim.run(opts.stop);
    let seconds = clock.elapsed().as_secs_f64();
    let counts = sim.counts();
    let summary = summarise(&sim, tally_of(&sim.observer), &status, ke0, seconds, opts);
    if let Some(close) = close {
        close(sim.observer)?;
    }
    Ok(RunOutput {
        status,
        counts,
        summary,
    })
}

/// The summary keys common to every engine.
fn summarise<M: Engine, S: Scheduler<M>, O: Observer>(
    sim: &Simulation<M, S, O>,
    tally: &Tally,
    status: &Status,
    ke0: f64,
    seconds: f64,
    opts: &RunOptions,
) -> Map<String, Value> {
    let m = &sim.model;
    let n = m.len();
    let c = sim.counts();
    let elapsed = tally.elapsed.value();
    let mut s = Map::new();
    s.insert("status".into(), json!(status.word()));
    if let Status::Collapse(info) = status {
        s.insert("message".into(), json!(info.to_string()));
        s.insert("collapse_particles".into(), json!(info.particles));
    }
    if *status == Status::CollisionCap {
        s.insert(
            "message".into(),
            json!(format!(
                "stopped at the safety cap of {} collisions",
                opts.limits.max_collisions
            )),
        );
    }
    s.insert("dimension".into(), json!(M::DIM));
    s.insert("particles".into(), json!(n));
    s.insert("time".into(), json!(sim.time()));
    s.insert("events".into(), json!(c.events));
    s.insert("pair_collisions".into(), json!(c.pair));
    s.insert("wall_collisions".into(), json!(c.wall));
    s.insert("crossings".into(), json!(c.crossings));
    s.insert("kinetic_energy_initial".into(), json!(ke0));
    s.insert("kinetic_energy_final".into(), json!(m.kinetic_energy()));
    s.insert("energy_dissipated".into(), json!(tally.dissipated.value()));
    let temperature = 2.0 * tally.mean_kinetic() / (M::DIM * n.max(1)) as f64;
    s.insert("temperature".into(), json!(temperature));
    let rate = if elapsed > 0.0 && n > 0 {
        2.0 * c.pair as f64 / (n as f64 * elapsed)
    } else {
        0.0
    };
    s.insert("collision_rate".into(), json!(rate));
    m.observables(tally, &mut s);
    s.insert("scheduler".into(), json!(sim.scheduler.name()));
    s.insert("rule".into(), json!(opts.rule));
    s.insert("wall_seconds".into(), json!(seconds));
    let per_s = if seconds > 0.0 {
        c.collisions() as f64 / seconds
    } else {
        0.0
    };
    s.insert("collisions_per_second".into(), json!(per_s));
    s.insert("positions".into(), m.positions_json(sim.now()));
    s.insert("velocities".into(), m.velocities_json());
    s
}
