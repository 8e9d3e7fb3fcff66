//! Running a built model to its stop with the standard outputs: the summary, the collision log,
//! trajectory frames, the thermo log and restart files. Engines implement [`Engine`] (what
//! only they know: shapes of the state, geometry-dependent observables); [`run`] and
//! [`run_with`] do the rest, generically, so every engine gets the same outputs and keys.
//!
//! ## How outputs stay out of the event loop
//! The run is cut into segments that end at the next output time (a frame, a thermo row, a
//! checkpoint), where the simulation is stopped with [`Stop::Time`] without synchronising the
//! particles, or after at most [`CHUNK`] collisions (so that progress and interrupts are seen
//! a few hundred times a second). Stopping and continuing carries out exactly the events of an
//! uninterrupted run, so outputs never change results.

use crate::calendar::CalendarQueue;
use crate::error::{EdmdError, Result};
use crate::io::AtomicFile;
use crate::ladder::LadderQueue;
use crate::model::Model;
use crate::observe::{Observer, PairCollision, Tally, WallCollision};
use crate::output::thermo::{self, ThermoLog};
use crate::output::{Frame, FrameSink, RestartSpec, Schedule};
use crate::scene::SchedulerKind;
use crate::scheduler::{AllPairs, EarliestEventQueue, EventHeap, Scheduler};
use crate::sim::{Counts, Limits, Simulation, Status, Stop};
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Most collisions between two looks at progress and interrupts.
pub const CHUNK: u64 = 1 << 16;

/// Most crossings in a row between two looks: a system whose collisions have all but stopped
/// crosses cells without end, and would otherwise not be looked at until
/// [`Limits::max_quiet_events`] (2²⁰ crossings: a tenth of a second at 10⁷ a second).
const QUIET_CHUNK: u64 = 1 << 20;

/// The unsynchronised state an engine writes into a restart file.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineState {
    /// Each particle's position at its own clock, in the scene file's JSON shape.
    pub positions: Value,
    /// Velocities, in the scene file's JSON shape.
    pub velocities: Value,
    /// Each particle's clock (current origin).
    pub clocks: Vec<f64>,
    /// The collision rule's history ([`crate::CollisionRule::history`]).
    pub history: Option<Vec<f64>>,
}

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

    /// Fills `frame` with the state at time `t` (current origin; `frame.time` is set by the
    /// caller): positions as `[x, y, z]` with unused coordinates 0, velocities, radii, the box
    /// and its periodic directions. The buffers are reused from frame to frame.
    ///
    /// The default goes through [`Engine::positions_json`] (radii 0, nominal box); engines
    /// override it.
    fn frame(&self, t: f64, frame: &mut Frame) {
        *frame = Frame::from_json(Self::DIM, &self.positions_json(t), &self.velocities_json());
    }

    /// The exact state for a restart file. The default synchronises to `now` on paper
    /// (positions at `now`, all clocks `now`): a valid restart, but not a bit-identical one;
    /// engines override it with their particles' own clocks.
    fn state(&self, now: f64) -> EngineState {
        EngineState {
            positions: self.positions_json(now),
            velocities: self.velocities_json(),
            clocks: vec![now; self.len()],
            history: None,
        }
    }
}

/// Where a restarted run resumes (from [`RestartSpec::resume`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resume {
    /// The origin as its compensated pair.
    pub origin: (f64, f64),
    /// Time on that origin.
    pub now: f64,
    /// Events since the origin last moved.
    pub events_since_rebase: u64,
    /// Cell crossings since the last collision (the stall guard's count).
    pub quiet_events: u64,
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
    /// Continue an interrupted run (the model carries the particles' clocks).
    pub resume: Option<Resume>,
}

/// How far a run has got, for a progress display.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Absolute simulation time.
    pub time: f64,
    /// Collisions so far in this run.
    pub collisions: u64,
    /// Fraction done, when the stop says (a time or a number of collisions).
    pub fraction: Option<f64>,
}

/// Sees the run between segments: progress, and whether to stop early. Only the CLI prints.
pub trait Monitor {
    /// The event loop starts: the set-up is done, and from here on an interruption must let
    /// the run write what it computed (a signal before this has nothing to save).
    fn started(&mut self) {}
    /// The run got this far.
    fn progress(&mut self, _p: &Progress) {}
    /// Should the run stop now (writing its checkpoint and outputs)?
    fn interrupted(&mut self) -> bool {
        false
    }
}

impl Monitor for () {}

/// A trajectory or other frame consumer with its schedule.
pub struct Sampler<'a> {
    /// When.
    pub schedule: Schedule,
    /// Where to.
    pub sink: Box<dyn FrameSink + 'a>,
}

/// The outputs of a run beyond the summary (all optional).
#[derive(Default)]
pub struct Outputs<'a> {
    /// Frame consumers.
    pub samplers: Vec<Sampler<'a>>,
    /// The thermo log and its interval.
    pub thermo: Option<(PathBuf, f64)>,
    /// The restart file and its optional checkpoint interval; written at the end in any case.
    pub restart: Option<(PathBuf, Option<f64>)>,
    /// Where an interrupted run writes its checkpoint when `restart` is not given.
    pub checkpoint: Option<PathBuf>,
    /// The scene as read (a JSON object): the restart file is this scene with the state
    /// replaced. Without it no restart file can be written.
    pub scene: Option<Value>,
    /// Progress and interrupts.
    pub monitor: Option<&'a mut dyn Monitor>,
}

/// What a caller asks of an engine's `run_scene_with` beyond the scene itself.
#[derive(Default)]
pub struct Request<'a> {
    /// One CSV row per collision.
    pub events_csv: Option<PathBuf>,
    /// Stop at this absolute time instead of the scene's stop (pictures, the viewer).
    pub stop_at: Option<f64>,
    /// The outputs.
    pub outputs: Outputs<'a>,
}

impl<'a> Request<'a> {
    /// Applies the request to an engine's options and hands back the outputs for
    /// [`run_with`].
    pub fn configure(self, opts: &mut RunOptions) -> Result<Outputs<'a>> {
        if self.events_csv.is_some() {
            opts.events_csv = self.events_csv;
        }
        if let Some(t) = self.stop_at {
            let start = opts
                .resume
                .map_or(opts.start_time, |r| r.origin.0 + (r.origin.1 + r.now));
            if !(t.is_finite() && t >= start) {
                return Err(EdmdError::scene(
                    "stop.time",
                    format!("cannot stop at t = {t}: the scene starts at {start}"),
                ));
            }
            opts.stop = Stop::Time(t);
        }
        Ok(self.outputs)
    }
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
    /// The run was stopped by its monitor (a signal) before its stop condition.
    pub interrupted: bool,
    /// The restart file written, if any.
    pub restart_file: Option<PathBuf>,
}

/// Adds `b` to the compensated pair `(hi, lo)`, as the simulation moves its origin.
fn add_compensated(o: (f64, f64), b: f64) -> (f64, f64) {
    let s = o.0 + b;
    let bb = s - o.0;
    let err = (o.0 - (s - bb)) + (b - bb);
    (s, o.1 + err)
}

/// Streams collisions to CSV `time,kind,i,j`, times on the absolute origin (computed exactly
/// as [`Simulation::time`] does).
struct CsvLog {
    file: AtomicFile,
    origin: (f64, f64),
    walls: &'static [&'static str],
    error: Option<std::io::Error>,
}

impl CsvLog {
    fn row(&mut self, t: f64, kind: &str, i: usize, j: &dyn std::fmt::Display) {
        if self.error.is_none() {
            let t = self.origin.0 + (self.origin.1 + t);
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
        self.origin = add_compensated(self.origin, shift);
    }
}

/// Runs `model` as `opts` says and assembles the summary.
pub fn run<M: Engine>(model: M, opts: &RunOptions) -> Result<RunOutput> {
    run_with(model, opts, Outputs::default())
}

/// Runs `model` as `opts` says, writing `outputs` on the way.
pub fn run_with<M: Engine>(model: M, opts: &RunOptions, outputs: Outputs<'_>) -> Result<RunOutput> {
    match opts.scheduler.for_particles(model.len()) {
        SchedulerKind::Queue => with_scheduler(model, EarliestEventQueue::new(), opts, outputs),
        SchedulerKind::Heap => with_scheduler(model, EventHeap::new(), opts, outputs),
        SchedulerKind::Calendar | SchedulerKind::Auto => {
            with_scheduler(model, CalendarQueue::new(), opts, outputs)
        }
        SchedulerKind::Ladder => with_scheduler(model, LadderQueue::new(), opts, outputs),
        SchedulerKind::AllPairs => with_scheduler(model, AllPairs, opts, outputs),
    }
}

fn start_of(opts: &RunOptions) -> (f64, f64) {
    opts.resume.map_or((opts.start_time, 0.0), |r| r.origin)
}

fn build<M: Engine, S: Scheduler<M>, O: Observer>(
    model: M,
    scheduler: S,
    observer: O,
    opts: &RunOptions,
) -> Simulation<M, S, O> {
    let mut sim = Simulation::new(model, scheduler, observer, opts.start_time);
    if let Some(r) = opts.resume {
        sim.resume(r.origin, r.now, r.events_since_rebase, r.quiet_events);
    }
    sim
}

fn with_scheduler<M: Engine, S: Scheduler<M>>(
    model: M,
    scheduler: S,
    opts: &RunOptions,
    outputs: Outputs<'_>,
) -> Result<RunOutput> {
    let tally = Tally::new(model.kinetic_energy(), model.wall_names().len());
    match &opts.events_csv {
        None => finish(
            build(model, scheduler, tally, opts),
            opts,
            outputs,
            |t| t,
            None::<fn(Tally) -> Result<()>>,
        ),
        Some(path) => {
            let mut file = AtomicFile::create(path)?;
            writeln!(file.writer(), "time,kind,i,j").map_err(|e| EdmdError::io(path, &e))?;
            let log = CsvLog {
                file,
                origin: start_of(opts),
                walls: model.wall_names(),
                error: None,
            };
            finish(
                build(model, scheduler, (tally, log), opts),
                opts,
                outputs,
                |o| &o.0,
                Some(|o: (Tally, CsvLog)| -> Result<()> {
                    let log = o.1;
                    if let Some(e) = log.error {
                        return Err(EdmdError::io(log.file.path(), &e));
                    }
                    log.file.commit()
                }),
            )
        }
    }
}

/// The output side of a run: schedules, open files, buffers.
struct Writers<'a> {
    samplers: Vec<(Sampler<'a>, Option<f64>)>,
    thermo: Option<(ThermoLog, f64, Option<f64>)>,
    thermo_last: Mark,
    restart: Option<(PathBuf, Option<f64>, Option<f64>)>,
    frame: Frame,
}

impl Writers<'_> {
    fn next_time(&self) -> f64 {
        let mut t = f64::INFINITY;
        for (_, next) in &self.samplers {
            t = t.min(next.unwrap_or(f64::INFINITY));
        }
        if let Some((_, _, Some(next))) = &self.thermo {
            t = t.min(*next);
        }
        if let Some((_, _, Some(next))) = &self.restart {
            t = t.min(*next);
        }
        t
    }
}

#[allow(clippy::too_many_arguments)]
fn finish<M, S, O, G, C>(
    sim: Simulation<M, S, O>,
    opts: &RunOptions,
    outputs: Outputs<'_>,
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
    if let (Some((path, _)), Some(_)) = (&outputs.restart, &outputs.scene) {
        crate::io::check_writable(path)?;
    }
    let mut sim = sim;
    let ke0 = sim.model.kinetic_energy();
    let start = sim.time();
    check_intervals(&outputs, start, opts.stop)?;
    let clock = Instant::now();
    // Wall time the event loop spends on outputs (frames taken and handed over, thermo rows,
    // restart files): what outputs cost the run when trajectory writers have a core of their
    // own. Reported as `output_seconds`.
    let mut output_seconds = 0.0;
    let Outputs {
        samplers,
        thermo,
        restart,
        checkpoint,
        scene,
        mut monitor,
    } = outputs;
    let mut w = Writers {
        samplers: samplers
            .into_iter()
            .map(|s| {
                let next = s.schedule.first_at_or_after(start);
                (s, next)
            })
            .collect(),
        thermo: match thermo {
            Some((path, every)) => {
                let s = Schedule::Every(every);
                Some((ThermoLog::create(&path)?, every, s.first_after(start)))
            }
            None => None,
        },
        thermo_last: Mark {
            tally: tally_of(&sim.observer).clone(),
            time: start,
            counts: sim.counts(),
            wall: clock,
        },
        restart: restart.map(|(p, every)| {
            let next = every.and_then(|e| Schedule::Every(e).first_after(start));
            (p, every, next)
        }),
        frame: Frame::default(),
    };
    let stop_time = match opts.stop {
        Stop::Time(t) => t,
        _ => f64::INFINITY,
    };
    let cap = opts.limits.max_collisions;
    let c0 = sim.counts().collisions();
    let mut interrupted = false;
    if let Some(m) = monitor.as_deref_mut() {
        m.started();
    }
    let status = loop {
        let done = sim.counts().collisions() - c0;
        let events_before = sim.counts().events;
        let want = match opts.stop {
            Stop::Collisions(k) => k.saturating_sub(done),
            _ => u64::MAX,
        };
        let chunk = CHUNK.min(cap.saturating_sub(done)).min(want);
        let pause = w.next_time().min(stop_time);
        let quiet = opts
            .limits
            .max_quiet_events
            .min(sim.quiet_events().saturating_add(QUIET_CHUNK));
        sim = sim.with_limits(Limits {
            max_collisions: chunk,
            detect_collapse: opts.limits.detect_collapse,
            max_quiet_events: quiet,
        });
        let segment = if pause.is_finite() {
            Stop::Time(pause)
        } else {
            Stop::Quiescent
        };
        let st = sim.run(segment);
        let done = sim.counts().collisions() - c0;
        let mut end = None;
        match st {
            Status::Collapse(_) => end = Some(st),
            Status::CollisionCap => {
                if matches!(opts.stop, Stop::Collisions(k) if done >= k) {
                    end = Some(Status::Completed);
                } else if done >= cap {
                    end = Some(Status::CollisionCap);
                }
            }
            // The segment ran until no event was left.
            Status::Completed if !pause.is_finite() => end = Some(ran_out(opts.stop)),
            Status::Completed => {
                let t = Instant::now();
                emit(&mut sim, &mut w, pause, &tally_of, scene.as_ref(), c0)?;
                output_seconds += t.elapsed().as_secs_f64();
                // A collision stop's outputs would otherwise go on for ever once nothing moves
                // towards anything: asked after a segment without a single event (a moving
                // system has its cell crossings at least), so that a running system is not
                // asked at every output time.
                let idle = sim.counts().events == events_before;
                if pause >= stop_time || (opts.stop == Stop::Quiescent && quiescent(&mut sim)) {
                    end = Some(Status::Completed);
                } else if matches!(opts.stop, Stop::Collisions(_)) && idle && quiescent(&mut sim) {
                    end = Some(Status::Quiescent);
                }
            }
            // Segments stop on a time or on quiescence, never on a collision count.
            Status::Quiescent => end = Some(st),
            // A segment's crossings ran out; the run's only at the limit.
            Status::Stalled => {
                if sim.quiet_events() >= opts.limits.max_quiet_events {
                    end = Some(st);
                }
            }
        }
        if let Some(m) = monitor.as_deref_mut() {
            let fraction = match opts.stop {
                Stop::Time(t) if t > start => Some((sim.time() - start) / (t - start)),
                Stop::Time(_) => Some(1.0),
                Stop::Collisions(k) if k > 0 => Some(done as f64 / k as f64),
                Stop::Collisions(_) => Some(1.0),
                Stop::Quiescent => None,
            };
            m.progress(&Progress {
                time: sim.time(),
                collisions: done,
                fraction: fraction.map(|f| f.clamp(0.0, 1.0)),
            });
            if end.is_none() && m.interrupted() {
                interrupted = true;
                end = Some(Status::Completed);
            }
        }
        if let Some(s) = end {
            break s;
        }
    };
    let seconds = clock.elapsed().as_secs_f64();
    // The last thermo row covers the rest of the run.
    if let Some((log, _, _)) = &mut w.thermo {
        let t = sim.time();
        if t > w.thermo_last.time || log.rows() == 0 {
            thermo_row(&sim, log, &mut w.thermo_last, &tally_of)?;
        }
    }
    let restart_path =
        w.restart
            .as_ref()
            .map(|r| r.0.clone())
            .or(if interrupted { checkpoint } else { None });
    if let (Some(path), Some(scene)) = (&restart_path, scene.as_ref()) {
        write_restart(&sim, scene, path, c0)?;
    }
    let counts = sim.counts();
    let mut summary = summarise(&sim, tally_of(&sim.observer), &status, ke0, seconds, opts);
    summary.insert("output_seconds".into(), json!(output_seconds));
    if interrupted {
        summary.insert("status".into(), json!("interrupted"));
        summary.insert(
            "message".into(),
            json!(format!("interrupted at t = {}", sim.time())),
        );
    }
    if let Some(p) = &restart_path {
        summary.insert("restart_file".into(), json!(p.display().to_string()));
    }
    for (s, _) in w.samplers {
        s.sink.commit()?;
    }
    if let Some((log, _, _)) = w.thermo {
        log.commit()?;
    }
    if let Some(close) = close {
        close(sim.observer)?;
    }
    Ok(RunOutput {
        status,
        counts,
        summary,
        interrupted,
        restart_file: restart_path.filter(|_| scene.is_some()),
    })
}

/// Refuses an output interval the run cannot keep: below the resolution of the run's times
/// (2⁻⁴⁰ of the largest of its start and its stop time, 2¹² ulps: at 5·10⁻³²⁴ the grid
/// `k · every` stops advancing, or overflows and stops sampling without a word; a restart at
/// t = 10¹⁰ with frames every 10⁻⁹ stood still), or, under a time stop, asking for more than
/// 10⁹ samples (thermo rows every 10⁻⁹ over 30 time units are 3·10¹⁰ of them, some 3 TB and a
/// run that would not end; 10⁹ rows are already ~100 GB). A collision stop's end is not known before the run: only its start is compared.
fn check_intervals(outputs: &Outputs<'_>, start: f64, stop: Stop) -> Result<()> {
    let end = match stop {
        Stop::Time(t) => t,
        _ => f64::NAN,
    };
    let every = outputs
        .samplers
        .iter()
        .filter_map(|s| match s.schedule {
            Schedule::Every(dt) => Some(("trajectory frames", dt)),
            Schedule::Times(_) => None,
        })
        .chain(outputs.thermo.as_ref().map(|(_, dt)| ("thermo rows", *dt)))
        .chain(
            outputs
                .restart
                .as_ref()
                .and_then(|(_, dt)| dt.map(|dt| ("restart files", dt))),
        );
    let scale = if end.is_finite() {
        start.abs().max(end.abs())
    } else {
        start.abs()
    };
    let floor = scale * (-40f64).exp2();
    for (what, dt) in every {
        if dt < floor {
            return Err(EdmdError::scene(
                "output",
                format!(
                    "{what} every {dt:?}: below the resolution of the run's times (t up to \
                     {scale:?} takes intervals from {floor:.3e}); give a longer interval"
                ),
            ));
        }
        let count = (end - start) / dt;
        if count > 1e9 {
            return Err(EdmdError::scene(
                "output",
                format!(
                    "{what} every {dt:?} are {count:.3e} of them from t = {start:?} to the stop \
                     at {end:?}, more than 10⁹ (a run that would not end, or fill the disk); give \
                     a longer interval"
                ),
            ));
        }
    }
    Ok(())
}

/// How a run under `stop` ends when no event is left: a collision stop short of its count, a
/// quiescent stop at its goal (a time stop idles to its time instead).
fn ran_out(stop: Stop) -> Status {
    match stop {
        Stop::Collisions(_) => Status::Quiescent,
        _ => Status::Completed,
    }
}

/// Is there no further event at all? Asks the scheduler for one with no horizon; if there is,
/// it is put back ([`Scheduler::put_back`]: O(1) for the queues here, where a rebuild of the
/// whole queue after each output time of a quiescent stop was O(N)).
fn quiescent<M: Engine, S: Scheduler<M>, O: Observer>(sim: &mut Simulation<M, S, O>) -> bool {
    match sim.scheduler.next(&sim.model, f64::INFINITY) {
        Some(e) => {
            sim.scheduler.put_back(&sim.model, e);
            false
        }
        None => true,
    }
}

fn thermo_row<M: Engine, S: Scheduler<M>, O: Observer, G: Fn(&O) -> &Tally>(
    sim: &Simulation<M, S, O>,
    log: &mut ThermoLog,
    last: &mut Mark,
    tally_of: &G,
) -> Result<()> {
    let tally = tally_of(&sim.observer);
    let d = thermo::interval(tally, &last.tally);
    let n = sim.model.len().max(1);
    let mut obs = Map::new();
    sim.model.observables(&d, &mut obs);
    let c = sim.counts();
    let wall = last.wall.elapsed().as_secs_f64();
    let events = c.events - last.counts.events;
    log.row(&thermo::Row {
        time: sim.time(),
        kinetic_energy: sim.model.kinetic_energy(),
        temperature: 2.0 * d.mean_kinetic() / (M::DIM * n) as f64,
        pressure: obs.get("pressure").and_then(Value::as_f64),
        pair_collisions: c.pair - last.counts.pair,
        wall_collisions: c.wall - last.counts.wall,
        events_per_second: if wall > 0.0 {
            events as f64 / wall
        } else {
            0.0
        },
    })?;
    *last = Mark {
        tally: tally.clone(),
        time: sim.time(),
        counts: c,
        wall: Instant::now(),
    };
    Ok(())
}

/// The state of the tallies at the last thermo row.
struct Mark {
    tally: Tally,
    time: f64,
    counts: Counts,
    wall: Instant,
}

/// Everything due at `pause` (the simulation stands there).
fn emit<M: Engine, S: Scheduler<M>, O: Observer, G: Fn(&O) -> &Tally>(
    sim: &mut Simulation<M, S, O>,
    w: &mut Writers<'_>,
    pause: f64,
    tally_of: &G,
    scene: Option<&Value>,
    c0: u64,
) -> Result<()> {
    let now = sim.now();
    let mut framed = false;
    for (s, next) in &mut w.samplers {
        if *next == Some(pause) {
            if !framed {
                sim.model.frame(now, &mut w.frame);
                w.frame.time = sim.time();
                framed = true;
            }
            s.sink.write(&w.frame)?;
            *next = s.schedule.first_after(pause);
        }
    }
    if let Some((log, every, next)) = &mut w.thermo {
        if *next == Some(pause) {
            thermo_row(sim, log, &mut w.thermo_last, tally_of)?;
            *next = Schedule::Every(*every).first_after(pause);
        }
    }
    if let Some((path, Some(every), next)) = &mut w.restart {
        if *next == Some(pause) {
            if let Some(scene) = scene {
                write_restart(sim, scene, path, c0)?;
            }
            *next = Schedule::Every(*every).first_after(pause);
        }
    }
    Ok(())
}

/// The scene `base` with the simulation's exact state: a file that `edmd run` continues bit
/// for bit.
pub fn restart_scene<M: Engine, S: Scheduler<M>, O: Observer>(
    sim: &Simulation<M, S, O>,
    base: &Value,
    collisions_done: u64,
) -> Value {
    let mut scene = base.as_object().cloned().unwrap_or_default();
    let st = sim.model.state(sim.now());
    scene.remove("generate");
    scene.insert("positions".into(), st.positions);
    scene.insert("velocities".into(), st.velocities);
    scene.insert("time".into(), json!(sim.time()));
    let spec = RestartSpec::new(
        sim.origin_parts(),
        sim.now(),
        sim.events_since_rebase(),
        sim.quiet_events(),
        st.clocks,
        st.history.as_deref(),
        collisions_done,
    );
    scene.insert(
        "restart".into(),
        serde_json::to_value(spec).unwrap_or(Value::Null),
    );
    // A collisions stop counts from the start of a run: the continuation has the rest to do
    // (also when this run was cut short by a time, as `edmd run --until` does).
    let k = scene
        .get("stop")
        .and_then(|s| s.get("collisions"))
        .and_then(Value::as_f64);
    if let (Some(k), Some(Value::Object(s))) = (k, scene.get_mut("stop")) {
        let left = (k as u64).saturating_sub(collisions_done);
        s.insert("collisions".into(), json!(left));
    }
    Value::Object(scene)
}

fn write_restart<M: Engine, S: Scheduler<M>, O: Observer>(
    sim: &Simulation<M, S, O>,
    base: &Value,
    path: &std::path::Path,
    c0: u64,
) -> Result<()> {
    let done = sim.counts().collisions() - c0;
    let scene = restart_scene(sim, base, done);
    let mut bytes =
        serde_json::to_vec_pretty(&scene).map_err(|e| EdmdError::Parse(e.to_string()))?;
    bytes.push(b'\n');
    crate::io::write_atomic(path, &bytes)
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
    if *status == Status::Quiescent {
        s.insert(
            "message".into(),
            json!(format!(
                "no event is left: nothing moves towards anything (every pair separating, \
                 nothing heading for a wall), so the {} collisions asked for will never happen",
                match opts.stop {
                    Stop::Collisions(k) => k,
                    _ => 0,
                }
            )),
        );
    }
    if *status == Status::Stalled {
        s.insert(
            "message".into(),
            json!(crate::sim::stalled_message(sim.quiet_events())),
        );
    }
    if *status == Status::CollisionCap {
        s.insert(
            "message".into(),
            json!(crate::sim::cap_message(opts.limits.max_collisions)),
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
