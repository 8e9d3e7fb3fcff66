//! The event loop.

use crate::event::{Event, EventKind};
use crate::model::{Model, Outcome};
use crate::observe::Observer;
use crate::scheduler::Scheduler;
use std::fmt;

/// When a run ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// At this absolute time; the final state is the state at exactly that time.
    Time(f64),
    /// After this many collisions (pair + wall) in this run; the final state is at the last one.
    /// A run that has no event left before ends [`Status::Quiescent`].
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
    /// Stop after this many events in a row without a collision (cell crossings and periodic
    /// wraps only, [`Status::Stalled`]): the collisions have all but stopped, and a run would
    /// cross cells for ever on its way to a collision count or a far time. Three discs cooling
    /// at e = 0.9 keep the round-off of their zero momentum (10⁻¹⁶) while their relative
    /// speeds fall by a factor ~e a collision: at 1 200 collisions 4.5·10⁷ crossings came
    /// between two, 6 % more at each. Default 2²⁴, a few seconds of crossings alone: between
    /// two collisions anywhere in a gas its discs cross ~2λ / (cell side) faces, exponentially
    /// distributed (~5·10³ at φ = 10⁻⁴ with cells of one diameter).
    pub max_quiet_events: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_collisions: 1_000_000_000,
            detect_collapse: true,
            max_quiet_events: 1 << 24,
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
    /// The event rate ran away: inelastic collapse, or particles with no room to move.
    Collapse(CollapseInfo),
    /// No event was left before a [`Stop::Collisions`] count: every pair is separating and
    /// nothing is heading for a wall or a cell face, so no collision will ever happen again
    /// (discs at rest; beads flying apart past open ends). A time stop idles to its time
    /// instead, and a [`Stop::Quiescent`] run completes when this happens.
    Quiescent,
    /// [`Limits::max_quiet_events`] events in a row were cell crossings and wraps: the
    /// collisions have all but stopped while the particles still move ([`stalled_message`]).
    Stalled,
}

/// Why a [`Status::CollisionCap`] run stopped: the summary's message and the 2D engine's
/// error when it cannot reach a time.
pub fn cap_message(max_collisions: u64) -> String {
    format!(
        "stopped at the safety cap of {max_collisions} collisions (scene key \
         `stop.max_collisions`)"
    )
}

/// What a [`Status::Stalled`] run saw, after `events` crossings in a row: the summary's
/// message and the 2D engine's error when it cannot reach a time.
pub fn stalled_message(events: u64) -> String {
    format!(
        "stalled: {events} events in a row were cell crossings, without a collision (the \
         safety limit): the collisions have all but stopped while the particles still move \
         (discs closing at 10⁻⁹; a cooled gas drifting with the round-off of its momentum, its \
         relative speeds ever smaller), and the next collision, if any, is further away than \
         the run can cross cells to"
    )
}

impl Status {
    /// The word used in summaries: `completed`, `collision_cap`, `collapse`, `quiescent` or
    /// `stalled`.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::CollisionCap => "collision_cap",
            Status::Collapse(_) => "collapse",
            Status::Quiescent => "quiescent",
            Status::Stalled => "stalled",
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
    /// Particles most often involved in the last 32 events, most active first (at most 8).
    pub particles: Vec<usize>,
}

/// The event rate ran away: infinitely many collisions in finite time. Inelastic collapse,
/// particles packed with no room to move (an elastic gas can do that too: rods filling their
/// line, a disc as wide as its box; the scene loaders refuse those inputs, a model built
/// directly is stopped here), or one collision that changes nothing repeated (a contact below
/// round-off), so the message names none alone.
impl fmt::Display for CollapseInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "collapse at t = {}: {} events advanced time by only {:e} (infinitely many \
             collisions in finite time: an inelastic collapse, particles with no room to move, \
             or a contact below round-off); most active particles {:?}",
            self.time, self.window, self.span, self.particles
        )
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

/// Watches the event rate, in two ways.
///
/// - Over consecutive windows of `window` = max(8N, 1024) events (collisions and periodic wraps;
///   cell crossings are not shown to it) it compares the time each window
///   spanned: a window 10¹² times shorter than the one before means collision intervals are
///   shrinking geometrically — inelastic collapse — and the run would otherwise never get past
///   that instant. Windows that span no resolvable time (≤ 64 ulp of the clock) are counted,
///   and `zero_limit` = N(N + 1)/2 + N such events in a row (at least one window, at most
///   2²⁴) mean time has stopped: that many is more than any legitimate cascade of simultaneous
///   events (an elastic column of N beads in contact hitting a wall carries out N(N + 1)/2
///   collisions at one instant), so only a collapse or a box packed solid gets there. A
///   window at one instant whose last [`RECENT`] events are one event repeated is a stall at
///   once: a collision that changed nothing (a contact below round-off) and will repeat for
///   ever.
/// - Per particle (only for a model that can lose energy, [`Model::dissipative`]: an
///   elastic one cannot collapse and pays nothing for it) it follows the intervals between
///   its collisions. A run of at least [`STREAK`]
///   strictly shrinking intervals whose last resolvable interval is 10⁶ times shorter than the
///   first, followed by an interval the clock cannot resolve (≤ 64 ulp), is a geometric collapse
///   that has run out of digits: without this check round-off would merge such a cluster (three
///   free particles collapse in ~20 events, far fewer than a window) and the run would go on
///   as if nothing had happened. Events that merely happen at the same instant (beads starting
///   in contact) do not build a streak: an interval of zero after an interval of zero is not
///   shrinking.
#[derive(Debug, Clone)]
struct CollapseDetector {
    window: u64,
    count: u64,
    start: f64,
    last_span: f64,
    /// Events in consecutive windows that spanned no resolvable time.
    frozen: u64,
    zero_limit: u64,
    /// The count below which an event is only counted: `window` − [`RECENT`] when the model
    /// cannot dissipate (a window's end is then the only place a stall is found, and the
    /// culprits need only its last [`RECENT`] events), 0 when it can (a streak may end at any
    /// event, so every event is recorded).
    quiet: u64,
    /// The particles of the last [`RECENT`] events recorded (two slots an event).
    recent: [u32; 2 * RECENT as usize],
    pos: usize,
    /// Per particle, in one record so that a collision touches one cache line per participant;
    /// empty when the model cannot dissipate.
    streaks: Vec<Streak>,
}

/// One particle's collision history as the detector sees it.
#[derive(Debug, Clone, Copy)]
struct Streak {
    /// Time of its last collision.
    last: f64,
    /// The interval before it.
    interval: f64,
    /// When the current streak of shrinking intervals began.
    start: f64,
    /// The streak's first interval.
    first: f64,
    /// How many intervals in a row have shrunk.
    count: u32,
}

impl Streak {
    /// No collision seen yet, at time `now`.
    fn fresh(now: f64) -> Self {
        Self {
            last: f64::NEG_INFINITY,
            interval: f64::INFINITY,
            start: now,
            first: f64::INFINITY,
            count: 0,
        }
    }
}

/// Consecutive shrinking collision intervals of one particle, ending in an unresolvable one,
/// that count as a collapse.
const STREAK: u32 = 6;

/// Events whose particles a collapse report names the most frequent of (a power of two).
const RECENT: u64 = 32;
/// The even slot numbers of the recent ring.
const EVEN_SLOTS: usize = 2 * RECENT as usize - 2;

impl CollapseDetector {
    /// A detector for `n` particles at time `now`; `per_particle` keeps the streak records.
    fn new(n: usize, now: f64, per_particle: bool) -> Self {
        let window = (8 * n as u64).max(1024);
        let n64 = n as u64;
        Self {
            window,
            count: 0,
            start: now,
            last_span: f64::INFINITY,
            frozen: 0,
            zero_limit: (n64.saturating_mul(n64 + 1) / 2 + n64).clamp(window, 1 << 24),
            quiet: if per_particle { 0 } else { window - RECENT },
            recent: [u32::MAX; 2 * RECENT as usize],
            pos: 0,
            streaks: vec![Streak::fresh(now); if per_particle { n } else { 0 }],
        }
    }

    /// Updates particle `p`'s streak; returns the streak and the time it spanned if it ended
    /// in an unresolvable interval (see the type's docs).
    #[inline]
    fn particle(&mut self, now: f64, p: usize) -> Option<(u64, f64)> {
        let s = &mut self.streaks[p];
        let d = now - s.last;
        let before = s.interval;
        if d < before {
            if s.count == 0 {
                s.start = s.last;
                s.first = d;
            }
            s.count += 1;
        } else {
            s.count = 0;
        }
        s.interval = d;
        s.last = now;
        let unresolved = d <= 64.0 * f64::EPSILON * now.abs();
        (unresolved && s.count >= STREAK && before > 0.0 && before <= 1e-6 * s.first)
            .then(|| (u64::from(s.count), now - s.start))
    }

    /// Records event `e` at `now`. An elastic model's events before the last [`RECENT`] of a
    /// window are only counted, a compare and an add, as nothing can be found before the
    /// window ends and the report's culprits come from the events at its end (656 → 637
    /// instructions a collision in a chain of 10⁵ beads, 2 637 → 2 619 for 10⁴ discs at
    /// φ = 0.6: the ring's stores and the streak test of every event).
    #[inline(always)]
    fn record(&mut self, now: f64, e: &Event) -> Option<(u64, f64)> {
        if self.count < self.quiet {
            self.count += 1;
            return None;
        }
        // `pos` is even and below the ring's length: masked so, both stores need no bounds
        // check.
        let pos = self.pos & EVEN_SLOTS;
        self.recent[pos] = e.i;
        self.recent[pos | 1] = if e.kind == EventKind::Pair {
            e.j
        } else {
            u32::MAX
        };
        self.pos = (pos + 2) & EVEN_SLOTS;
        if e.kind != EventKind::Crossing && !self.streaks.is_empty() {
            let a = self.particle(now, e.i as usize);
            let b = if e.kind == EventKind::Pair {
                self.particle(now, e.j as usize)
            } else {
                None
            };
            if let Some(hit) = a.or(b) {
                return Some(hit);
            }
        }
        self.count += 1;
        if self.count < self.window {
            return None;
        }
        self.window_end(now)
    }

    /// The end of a window of events (every `window` of them): whether the time it spanned
    /// says the run has stalled. Out of line: the event loop keeps only the count.
    #[inline(never)]
    fn window_end(&mut self, now: f64) -> Option<(u64, f64)> {
        let span = now - self.start;
        let frozen = span <= 64.0 * f64::EPSILON * now.abs();
        self.frozen = if frozen { self.frozen + self.window } else { 0 };
        let shrunk = !frozen && self.last_span.is_finite() && span < 1e-12 * self.last_span;
        // One event repeated through a whole window at one instant is a collision that changes
        // nothing (a contact below round-off: restitution 0 leaves a pair touching with a
        // normal velocity of a few ulps, and its kick is below the velocities' last bits), which
        // would repeat for ever: no cascade of simultaneous events is one pair over and over.
        let stuck = frozen && self.recent_is_one_event();
        let stalled = shrunk || stuck || self.frozen >= self.zero_limit;
        self.count = 0;
        self.start = now;
        self.last_span = span;
        let events = if shrunk { self.window } else { self.frozen };
        stalled.then_some((events, span))
    }

    /// Whether the last [`RECENT`] events recorded are one and the same (their particles).
    fn recent_is_one_event(&self) -> bool {
        let first = [self.recent[0], self.recent[1]];
        first[0] != u32::MAX && self.recent.chunks_exact(2).all(|e| e == first)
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

    /// The model exchanged the places of particles `a` and `b` ([`Model::renumber`]): their
    /// streaks and their entries in the recent ring follow, so a renumbering changes nothing
    /// the detector decides.
    fn swap(&mut self, a: usize, b: usize) {
        if !self.streaks.is_empty() {
            self.streaks.swap(a, b);
        }
        let (a, b) = (a as u32, b as u32);
        for p in &mut self.recent {
            *p = if *p == a {
                b
            } else if *p == b {
                a
            } else {
                *p
            };
        }
    }

    fn rebase(&mut self, shift: f64) {
        self.start -= shift;
        for s in &mut self.streaks {
            s.last -= shift;
            s.start -= shift;
        }
    }
}

/// A simulation: a model, a scheduler and an observer, advanced event by event.
///
/// Time is kept as `origin + now`: `now` is the time on the current origin, which is what the
/// particles' clocks and the events use. Every `rebase_every` events (collisions and periodic
/// wraps; cell crossings do not count, so every scheduler moves the origin at the same
/// collision) all particles are brought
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
    /// The collision count when the last crossing was carried out, and the event count before
    /// the first crossing since that collision: kept on the crossings' path only, so that a
    /// collision pays nothing for [`Limits::max_quiet_events`].
    quiet_since: (u64, u64),
}

impl<M: Model, S: Scheduler<M>, O: Observer> Simulation<M, S, O> {
    /// Builds the simulation at absolute time `start` and predicts the first events. The model's
    /// clocks are on the origin `start` (a fresh model has all clocks at 0). To hand a model on
    /// from an earlier simulation, call [`Simulation::rebase`] on that one first, so that its
    /// clocks are at 0 on the new origin (otherwise the new tallies count the old run's time).
    /// The model may first store its particles anew ([`Model::renumber`]; it does again at
    /// every move of the origin).
    pub fn new(mut model: M, mut scheduler: S, observer: O, start: f64) -> Self {
        model.renumber(|_, _| {});
        scheduler.rebuild(&model);
        let n = model.len();
        Self {
            detector: CollapseDetector::new(n, 0.0, model.dissipative()),
            model,
            scheduler,
            observer,
            now: 0.0,
            origin: (start, 0.0),
            counts: Counts::default(),
            rebase_every: (256 * n as u64).max(1 << 20),
            since_rebase: 0,
            limits: Limits::default(),
            quiet_since: (0, 0),
        }
    }

    /// Events since the last collision (crossings and wraps), for [`Limits::max_quiet_events`].
    /// When a collision came after the last crossing, the last event was that collision (a
    /// crossing since would have noted it): none.
    pub fn quiet_events(&self) -> u64 {
        let (collisions, from) = self.quiet_since;
        if collisions == self.counts.collisions() {
            // Wrapping: a resumed run starts its count below its events (`resume`).
            self.counts.events.wrapping_sub(from)
        } else {
            0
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
    /// are on it too), the rebase phase and the crossings since the last collision
    /// ([`Simulation::quiet_events`]: a stalling run stalls where it would have). The queue
    /// built by [`Simulation::new`] stays valid: predictions are pure functions of the model's
    /// state. The collapse detector restarts its window at `now`.
    pub fn resume(
        &mut self,
        origin: (f64, f64),
        now: f64,
        events_since_rebase: u64,
        quiet_events: u64,
    ) {
        self.origin = origin;
        self.now = now;
        self.since_rebase = events_since_rebase;
        // As if the run so far had been these crossings: the count goes on with the next one.
        self.quiet_since = (
            self.counts.collisions(),
            self.counts.events.wrapping_sub(quiet_events),
        );
        self.detector = CollapseDetector::new(self.model.len(), now, self.model.dissipative());
    }

    /// Carries out the next event if it happens no later than `horizon` (on the current origin).
    /// Returns it, or `None` if there is none that early.
    #[inline]
    pub fn step(&mut self, horizon: f64) -> Option<Event> {
        self.execute_next(horizon).map(|(ev, _)| ev)
    }

    /// [`Simulation::step`], also telling what the event changed.
    #[inline]
    fn execute_next(&mut self, horizon: f64) -> Option<(Event, Outcome)> {
        let ev = self.scheduler.next(&self.model, horizon)?;
        debug_assert!(
            ev.time >= self.now,
            "event in the past: {ev:?} at {}",
            self.now
        );
        self.observer.advance(self.now, ev.time);
        self.now = ev.time;
        let outcome = self.model.execute(&ev, &mut self.observer);
        if self.observer.wants_kinetic() {
            let k = self.model.kinetic_energy();
            self.observer.set_kinetic(k);
        }
        // Cell crossings exist only where there is a cell list: counting them would move the
        // origin at different collisions under different schedulers.
        if !matches!(outcome, Outcome::Regrouped(_)) {
            self.since_rebase += 1;
        }
        self.scheduler.update(&self.model, outcome);
        self.counts.events += 1;
        match ev.kind {
            EventKind::Pair => self.counts.pair += 1,
            EventKind::Wall => self.counts.wall += 1,
            EventKind::Crossing => self.counts.crossings += 1,
        }
        if self.since_rebase >= self.rebase_every {
            self.rebase();
        }
        Some((ev, outcome))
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
        let detector = &mut self.detector;
        self.model.renumber(|a, b| detector.swap(a, b));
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
        let start = self.counts.collisions();
        let cap = self.limits.max_collisions;
        // The collision count at which the run ends, and whether that is its stop condition
        // (a collision stop within the cap) or the cap: one compare an event.
        let (end, completes) = match stop {
            Stop::Collisions(k) if k <= cap => (start.saturating_add(k), true),
            _ => (start.saturating_add(cap), false),
        };
        loop {
            if self.counts.collisions() >= end {
                return if completes {
                    Status::Completed
                } else {
                    Status::CollisionCap
                };
            }
            let horizon = match stop {
                Stop::Time(t) => (t - self.origin.0) - self.origin.1,
                _ => f64::INFINITY,
            };
            let Some((ev, outcome)) = self.execute_next(horizon) else {
                match stop {
                    Stop::Time(_) => {
                        let t = (self.time_target(stop) - self.origin.0) - self.origin.1;
                        self.idle_until(t);
                    }
                    // The horizon is infinite: no event is left at all.
                    Stop::Collisions(_) => return Status::Quiescent,
                    Stop::Quiescent => {}
                }
                return Status::Completed;
            };
            // A long run of crossings (and wraps) alone is a stall.
            if ev.kind == EventKind::Crossing {
                let collisions = self.counts.collisions();
                if self.quiet_since.0 != collisions {
                    // The first crossing since a collision: the run starts with it.
                    self.quiet_since = (collisions, self.counts.events - 1);
                }
                if self.quiet_events() >= self.limits.max_quiet_events {
                    return Status::Stalled;
                }
            }
            // Cell crossings change no trajectory and cannot pile up at one instant (the next
            // face is a cell away), so the detector watches collisions and wraps only.
            if self.limits.detect_collapse && !matches!(outcome, Outcome::Regrouped(_)) {
                if let Some((window, span)) = self.detector.record(self.now, &ev) {
                    return Status::Collapse(CollapseInfo {
                        time: self.time(),
                        window,
                        span,
                        particles: self
                            .detector
                            .culprits()
                            .into_iter()
                            .map(|p| self.model.id(p))
                            .collect(),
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
