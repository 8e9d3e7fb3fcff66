//! The event loop.

use crate::error::EdmdError;
use crate::event::{Event, EventKind};
use crate::model::Model;
use crate::observe::Observer;
use crate::scheduler::Scheduler;
use std::fmt;

/// When a run ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// At this absolute time; the final state is the state at exactly that time.
    Time(f64),
    /// After this many collisions (pair + wall) in this run; the final state is at the last one.
    Collisions(u64),
    /// When no further event can happen (every pair separating, every particle leaving every
    /// wall).
    Quiescent,
}

/// Safety limits that turn a run that would not end into a reported early stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Stop after this many collisions whatever the primary stop says.
    pub max_collisions: u64,
    /// Detect a runaway event rate (inelastic collapse) and stop.
    pub detect_collapse: bool,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_collisions: 1_000_000_000,
            detect_collapse: true,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// The stop condition was reached.
    Completed,
    /// The safety cap on collisions was reached first.
    CollisionCap,
    /// The event rate ran away: inelastic collapse.
    Collapse(CollapseInfo),
}

impl Status {
    /// The word used in summaries: `completed`, `collision_cap` or `collapse`.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::CollisionCap => "collision_cap",
            Status::Collapse(_) => "collapse",
        }
    }
}

/// What the collapse detector saw.
#[derive(Debug, Clone, PartialEq)]
pub struct CollapseInfo {
    /// Absolute time of detection.
    pub time: f64,
    /// Events in the window that triggered it.
    pub window: u64,
    /// Time those events spanned.
    pub span: f64,
    /// Particles most often involved in the last events, most active first.
    pub particles: Vec<usize>,
}

impl fmt::Display for CollapseInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = EdmdError::Collapse {
            time: self.time,
            window: self.window,
            span: self.span,
            particles: self.particles.clone(),
        };
        write!(f, "{e}")
    }
}

/// Event counts of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// All events carried out, crossings included.
    pub events: u64,
    /// Pair collisions.
    pub pair: u64,
    /// Wall collisions.
    pub wall: u64,
    /// Cell crossings and periodic wraps.
    pub crossings: u64,
}

impl Counts {
    /// Pair plus wall collisions.
    pub fn collisions(&self) -> u64 {
        self.pair + self.wall
    }
}

/// Watches the event rate. Over consecutive windows of `window` events it compares the time each
/// window spanned: a window that spans no resolvable time (≤ 64 ulp of the clock), or a window
/// 10¹² times shorter than the one before, means collision intervals are shrinking geometrically —
/// inelastic collapse — and the run would otherwise never get past that instant.
#[derive(Debug, Clone)]
struct CollapseDetector {
    window: u64,
    count: u64,
    start: f64,
    last_span: f64,
    recent: [u32; 64],
    pos: usize,
}

impl CollapseDetector {
    fn new(n: usize, now: f64) -> Self {
        Self {
            window: (8 * n as u64).max(1024),
            count: 0,
            start: now,
            last_span: f64::INFINITY,
            recent: [u32::MAX; 64],
            pos: 0,
        }
    }

    #[inline]
    fn record(&mut self, now: f64, e: &Event) -> Option<(u64, f64)> {
        self.recent[self.pos] = e.i;
        self.recent[(self.pos + 1) & 63] = if e.kind == EventKind::Pair {
            e.j
        } else {
            u32::MAX
        };
        self.pos = (self.pos + 2) & 63;
        self.count += 1;
        if self.count < self.window {
            return None;
        }
        let span = now - self.start;
        let stalled = span <= 64.0 * f64::EPSILON * now.abs()
            || (self.last_span.is_finite() && span < 1e-12 * self.last_span);
        self.count = 0;
        self.start = now;
        self.last_span = span;
        stalled.then_some((self.window, span))
    }

    fn culprits(&self) -> Vec<usize> {
        let mut tally: Vec<(u32, usize)> = Vec::new();
        for &p in self.recent.iter().filter(|&&p| p != u32::MAX) {
            match tally.iter_mut().find(|(q, _)| *q == p) {
                Some(t) => t.1 += 1,
                None => tally.push((p, 1)),
            }
        }
        tally.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        tally.into_iter().take(8).map(|(p, _)| p as usize).collect()
    }

    fn rebase(&mut self, shift: f64) {
        self.start -= shift;
    }
}

/// A simulation: a model, a scheduler and an observer, advanced event by event.
///
/// Time is kept as `origin + now`: `now` is the time on the current origin, which is what the
/// particles' clocks and the events use. Every `rebase_every` events all particles are brought
/// to `now` and the origin moves there, so event times stay small and keep their digits however
/// long the run (absolute times of 10¹² lose nothing); the origin itself is a compensated sum.
pub struct Simulation<M, S, O> {
    /// The model.
    pub model: M,
    /// The scheduler.
    pub scheduler: S,
    /// The observer.
    pub observer: O,
    now: f64,
    origin: (f64, f64),
    counts: Counts,
    rebase_every: u64,
    since_rebase: u64,
    limits: Limits,
    detector: CollapseDetector,
}

impl<M: Model, S: Scheduler<M>, O: Observer> Simulation<M, S, O> {
    /// Builds the simulation at absolute time `start` and predicts the first events. The model's
    /// clocks are on the origin `start` (a fresh model has all clocks at 0).
    pub fn new(model: M, mut scheduler: S, observer: O, start: f64) -> Self {
        scheduler.rebuild(&model);
        let n = model.len();
        Self {
            detector: CollapseDetector::new(n, 0.0),
            model,
            scheduler,
            observer,
            now: 0.0,
            origin: (start, 0.0),
            counts: Counts::default(),
            rebase_every: (256 * n as u64).max(1 << 20),
            since_rebase: 0,
            limits: Limits::default(),
        }
    }

    /// Sets the safety limits.
    pub fn with_limits(mut self, limits: Limits) -> Self {
        self.limits = limits;
        self
    }

    /// Sets how many events pass between two moves of the time origin (see the type's docs).
    /// `u64::MAX` never moves it.
    pub fn with_rebase_every(mut self, events: u64) -> Self {
        self.rebase_every = events.max(1);
        self
    }

    /// Time on the current origin (what the particles' clocks use).
    pub fn now(&self) -> f64 {
        self.now
    }

    /// The current origin.
    pub fn origin(&self) -> f64 {
        self.origin.0 + self.origin.1
    }

    /// Absolute simulation time.
    pub fn time(&self) -> f64 {
        self.origin.0 + (self.origin.1 + self.now)
    }

    /// Event counts so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Events since the origin last moved (part of the state a bit-identical restart needs).
    pub fn events_since_rebase(&self) -> u64 {
        self.since_rebase
    }

    /// Restores the rebase phase of a restarted run.
    pub fn set_events_since_rebase(&mut self, n: u64) {
        self.since_rebase = n;
    }

    /// The current origin as its compensated pair `(high, low)`: `origin() == high + low`.
    /// A bit-identical restart stores both parts.
    pub fn origin_parts(&self) -> (f64, f64) {
        self.origin
    }

    /// Puts a freshly built simulation back where an interrupted one stood: origin `(high,
    /// low)` (see [`Simulation::origin_parts`]), time `now` on that origin (the model's clocks
    /// are on it too) and the rebase phase. The queue built by [`Simulation::new`] stays valid:
    /// predictions are pure functions of the model's state. The collapse detector restarts its
    /// window at `now`.
    pub fn resume(&mut self, origin: (f64, f64), now: f64, events_since_rebase: u64) {
        self.origin = origin;
        self.now = now;
        self.since_rebase = events_since_rebase;
        self.detector = CollapseDetector::new(self.model.len(), now);
    }

    /// Carries out the next event if it happens no later than `horizon` (on the current origin).
    /// Returns it, or `None` if there is none that early.
    #[inline]
    pub fn step(&mut self, horizon: f64) -> Option<Event> {
        let ev = self.scheduler.next(&self.model, horizon)?;
        debug_assert!(
            ev.time >= self.now,
            "event in the past: {ev:?} at {}",
            self.now
        );
        self.observer.advance(self.now, ev.time);
        self.now = ev.time;
        let outcome = self.model.execute(&ev, &mut self.observer);
        self.scheduler.update(&self.model, outcome);
        self.counts.events += 1;
        match ev.kind {
            EventKind::Pair => self.counts.pair += 1,
            EventKind::Wall => self.counts.wall += 1,
            EventKind::Crossing => self.counts.crossings += 1,
        }
        self.since_rebase += 1;
        if self.since_rebase >= self.rebase_every {
            self.rebase();
        }
        Some(ev)
    }

    /// Moves the time origin to `now`.
    pub fn rebase(&mut self) {
        let shift = self.now;
        self.model.synchronise(shift);
        self.model.rebase(shift);
        self.observer.rebase(shift);
        self.detector.rebase(shift);
        let (s, err) = two_sum(self.origin.0, shift);
        self.origin = (s, self.origin.1 + err);
        self.now = 0.0;
        self.since_rebase = 0;
        self.scheduler.rebuild(&self.model);
    }

    /// Lets time pass without events up to `t` on the current origin (no event may be due
    /// before `t`).
    fn idle_until(&mut self, t: f64) {
        if t > self.now {
            self.observer.advance(self.now, t);
            self.now = t;
        }
    }

    /// Runs until `stop` or a safety limit. The model's particles keep their own clocks; use
    /// [`Simulation::synchronise`] to bring them all to the final time.
    pub fn run(&mut self, stop: Stop) -> Status {
        let start_collisions = self.counts.collisions();
        let cap = self.limits.max_collisions;
        loop {
            let done = self.counts.collisions() - start_collisions;
            if let Stop::Collisions(k) = stop {
                if done >= k {
                    return Status::Completed;
                }
            }
            if done >= cap {
                return Status::CollisionCap;
            }
            let horizon = match stop {
                Stop::Time(t) => (t - self.origin.0) - self.origin.1,
                _ => f64::INFINITY,
            };
            let Some(ev) = self.step(horizon) else {
                if let Stop::Time(_) = stop {
                    let t = (self.time_target(stop) - self.origin.0) - self.origin.1;
                    self.idle_until(t);
                }
                return Status::Completed;
            };
            if self.limits.detect_collapse {
                if let Some((window, span)) = self.detector.record(self.now, &ev) {
                    return Status::Collapse(CollapseInfo {
                        time: self.time(),
                        window,
                        span,
                        particles: self.detector.culprits(),
                    });
                }
            }
        }
    }

    fn time_target(&self, stop: Stop) -> f64 {
        match stop {
            Stop::Time(t) => t,
            _ => self.time(),
        }
    }

    /// Brings every particle's clock to the current time (positions become "now" positions).
    /// This changes the last bits of later trajectories compared with a run that does not
    /// synchronise; call it at the end of a run, not in the middle of one you want to compare.
    pub fn synchronise(&mut self) {
        self.model.synchronise(self.now);
    }
}

/// Error-free sum: `a + b = s + err` exactly.
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let err = (a - (s - bb)) + (b - bb);
    (s, err)
}
