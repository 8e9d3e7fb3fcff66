//! The model: beads on a line.

use edmd_core::kinematics::{closing_time, later, line_collision};
use edmd_core::runner::Engine;
use edmd_core::{
    CollisionRule, Event, Model, Observer, Outcome, PairCollision, Particle, Tally, WallCollision,
};
use serde_json::{json, Map, Value};

/// What lies beyond one end of the line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// A hard wall at the end of the line.
    Wall,
    /// Nothing: a bead leaving the line flies on forever.
    Open,
}

/// The ends of the line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ends {
    /// Left end at x = 0 and right end at x = L, each a wall or open.
    Line {
        /// At x = 0.
        left: End,
        /// At x = L.
        right: End,
    },
    /// A ring of circumference L: the last bead's forward neighbour is the first.
    Periodic,
}

/// Wall numbers in events and observers.
pub const LEFT: u32 = 0;
/// Wall numbers in events and observers.
pub const RIGHT: u32 = 1;

/// N beads of equal mass and radius on a line of length L.
///
/// Beads never pass each other, so bead `i` can only meet `i − 1` and `i + 1` (and the ends):
/// a bead has at most three pending predictions and every collision time is a division, never a
/// quadratic. Generic over the collision rule, so an elastic chain carries no restitution code.
#[derive(Debug, Clone)]
pub struct Chain<R> {
    beads: Vec<Particle<f64>>,
    radius: f64,
    length: f64,
    mass: f64,
    ends: Ends,
    rule: R,
}

impl<R: CollisionRule> Chain<R> {
    /// A chain from positions (increasing) and velocities, all clocks at 0. The caller (the
    /// scene loader) has validated the input.
    pub fn new(
        positions: &[f64],
        velocities: &[f64],
        radius: f64,
        mass: f64,
        length: f64,
        ends: Ends,
        rule: R,
    ) -> Self {
        let beads = positions
            .iter()
            .zip(velocities)
            .map(|(&x, &v)| Particle::new(x, v))
            .collect();
        Self {
            beads,
            radius,
            length,
            mass,
            ends,
            rule,
        }
    }

    /// Sets per-bead clocks (a restart: `positions[k]` is bead k's position at `clocks[k]`).
    pub fn with_clocks(mut self, clocks: &[f64]) -> Self {
        for (b, &t) in self.beads.iter_mut().zip(clocks) {
            b.t = t;
        }
        self
    }

    /// The beads with their clocks.
    pub fn beads(&self) -> &[Particle<f64>] {
        &self.beads
    }

    /// Restores the collision rule's history (a restart).
    pub fn with_history(mut self, history: &[f64]) -> Self {
        self.rule.set_history(history);
        self
    }

    /// The collision rule.
    pub fn rule(&self) -> &R {
        &self.rule
    }

    /// Bead radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Line length.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The ends.
    pub fn ends(&self) -> Ends {
        self.ends
    }

    /// Positions of all beads at time `t`.
    pub fn positions_at(&self, t: f64) -> Vec<f64> {
        self.beads.iter().map(|b| b.position_at(t)).collect()
    }

    /// Velocities.
    pub fn velocities(&self) -> Vec<f64> {
        self.beads.iter().map(|b| b.v).collect()
    }

    /// The bead ahead of `i` and the shift that unwraps the ring between them, if any.
    #[inline]
    fn ahead(&self, i: usize) -> Option<(usize, f64)> {
        let n = self.beads.len();
        if i + 1 < n {
            Some((i + 1, 0.0))
        } else if self.ends == Ends::Periodic && n > 1 {
            Some((0, self.length))
        } else {
            None
        }
    }

    /// The contact of bead `behind` with the bead ahead of it, predicted from the later clock.
    #[inline]
    fn contact_ahead(&self, behind: usize) -> Option<Event> {
        let (ahead, shift) = self.ahead(behind)?;
        let a = &self.beads[behind];
        let b = &self.beads[ahead];
        let t = self.contact_time(a, b, shift)?;
        Some(Event::pair(t, behind, a.count, ahead, b.count))
    }

    /// When bead `a` meets bead `b` ahead of it (`b` unwrapped by `shift`), from the later
    /// clock; `None` if they never close.
    #[inline]
    fn contact_time(&self, a: &Particle<f64>, b: &Particle<f64>, shift: f64) -> Option<f64> {
        let t0 = later(a.t, b.t);
        let gap = (b.position_at(t0) + shift) - a.position_at(t0) - 2.0 * self.radius;
        Some(t0 + closing_time(gap, a.v - b.v)?)
    }

    /// The wall events of bead `i`, if it is an end bead facing a wall.
    #[inline]
    fn walls<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
        let Ends::Line { left, right } = self.ends else {
            return;
        };
        let b = &self.beads[i];
        if i == 0 && left == End::Wall {
            if let Some(dt) = closing_time(b.r - self.radius, -b.v) {
                sink(Event::wall(b.t + dt, i, b.count, LEFT));
            }
        }
        if i + 1 == self.beads.len() && right == End::Wall {
            if let Some(dt) = closing_time(self.length - self.radius - b.r, b.v) {
                sink(Event::wall(b.t + dt, i, b.count, RIGHT));
            }
        }
    }

    /// [`Model::earliest`] of an end bead (walls, the ring's seam): the general path, out of
    /// line so that the interior beads' path keeps its few registers.
    #[cold]
    #[inline(never)]
    fn earliest_at_end(&self, i: usize) -> Event {
        edmd_core::model::earliest_predicted(self, i)
    }

    /// [`Model::execute`] of a wall event.
    #[cold]
    #[inline(never)]
    fn execute_wall<O: Observer>(&mut self, e: &Event, obs: &mut O) -> Outcome {
        let t = e.time;
        let i = e.i as usize;
        let b = &mut self.beads[i];
        b.advance(t);
        b.count = b.count.wrapping_add(1);
        let approach = b.v.abs();
        let ew = self.rule.wall(t, i, approach);
        let v_new = -ew * b.v;
        let dp = self.mass * (v_new - b.v);
        b.v = v_new;
        let contact = if e.j == LEFT {
            self.radius
        } else {
            self.length - self.radius
        };
        obs.wall(&WallCollision {
            time: t,
            i,
            wall: e.j,
            virial: contact * dp,
            impulse: dp.abs(),
            energy_change: -0.5 * (1.0 - ew * ew) * self.mass * approach * approach,
        });
        Outcome::One(i)
    }

    /// Shift that puts the first bead in [0, L) on a ring (the others follow it unwrapped).
    fn ring_shift(&self, t: f64) -> f64 {
        match (self.ends, self.beads.first()) {
            (Ends::Periodic, Some(b)) => (b.position_at(t) / self.length).floor() * self.length,
            _ => 0.0,
        }
    }
}

impl<R: CollisionRule> Model for Chain<R> {
    #[inline]
    fn len(&self) -> usize {
        self.beads.len()
    }

    #[inline]
    fn counter(&self, i: usize) -> u32 {
        self.beads[i].count
    }

    /// One event ahead once the chain outgrows the cache
    /// ([`edmd_core::model::LOOK_AHEAD_FROM`] beads); none below. A bead's events read only its
    /// neighbours, which one prefetch an event brings in; two ahead cost 26 instructions and
    /// one simulated misprediction a collision more at 10⁵ beads and were no faster (alternating
    /// runs at 10⁵ and 10⁶ beads, `docs/performance.md`, thirteenth round).
    fn look_ahead(&self) -> usize {
        edmd_core::model::look_ahead_depth(self.beads.len(), 1)
    }

    /// The beads an event of bead `i` reads lie together: `i − 1` to `i + 2` (two cache lines).
    #[inline]
    fn prefetch(&self, e: &Event, _ahead: usize) {
        let i = e.i as usize;
        edmd_core::hint::prefetch(&self.beads, i.wrapping_sub(1));
        edmd_core::hint::prefetch(&self.beads, i + 2);
    }

    #[inline]
    fn predict<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
        let n = self.beads.len();
        if let Some(e) = self.contact_ahead(i) {
            sink(e);
        }
        let behind = if i > 0 {
            Some(i - 1)
        } else if self.ends == Ends::Periodic && n >= 2 {
            Some(n - 1)
        } else {
            None
        };
        if let Some(e) = behind.and_then(|k| self.contact_ahead(k)) {
            sink(e);
        }
        self.walls(i, sink);
    }

    /// A bead inside the line has two events, its contacts behind and ahead, and no wall or
    /// seam: the earlier of two times, ties to the pair behind (its lower index comes first in
    /// the event order), with no events built and compared. The end beads take the general
    /// path ([`edmd_core::model::earliest_predicted`], which this equals; tested).
    #[inline]
    fn earliest(&self, i: usize) -> Event {
        let Some([a, b, c]) = i
            .checked_sub(1)
            .and_then(|h| self.beads.get(h..)?.first_chunk::<3>())
        else {
            return self.earliest_at_end(i);
        };
        let behind = self.contact_time(a, b, 0.0);
        let ahead = self.contact_time(b, c, 0.0);
        // An interior bead's index and its neighbours' fit in u32 (every bead's does) and
        // come in order: the pairs need no compare of their own.
        let (h, i) = ((i - 1) as u32, i as u32);
        match (behind, ahead) {
            (Some(tb), Some(ta)) if ta < tb => Event::ordered_pair(ta, i, b.count, i + 1, c.count),
            (Some(tb), _) => Event::ordered_pair(tb, h, a.count, i, b.count),
            (None, Some(ta)) => Event::ordered_pair(ta, i, b.count, i + 1, c.count),
            (None, None) => Event::NEVER,
        }
    }

    /// After an elastic exchange the two beads separate exactly (the pair was closing, so the
    /// exchanged velocities open it by the same difference with its sign turned): the bead
    /// behind has only its neighbour behind left to meet, the bead ahead only its neighbour
    /// ahead, one contact time each instead of two, the same entry as [`Model::earliest`]
    /// (tested). A rule that can dissipate keeps the general path: its rounded velocities may
    /// leave the pair closing by an ulp, which is a contact at once.
    #[inline(always)]
    fn earliest_after(&self, p: usize, partner: usize) -> Event {
        if !self.rule.is_elastic() {
            return self.earliest(p);
        }
        // A partner is a neighbour, `p ± 1`, or lies across the ring's seam. The pair left to
        // ask starts at bead `h`, an index past the end (or a pair cut short) when `p` is an
        // end bead or its partner lies across the seam: those take the general path.
        debug_assert!(p.abs_diff(partner) == 1 || p.abs_diff(partner) + 1 == self.beads.len());
        let h = if partner > p { p.wrapping_sub(1) } else { p };
        let Some([a, b]) = self.beads.get(h..).and_then(|s| s.first_chunk::<2>()) else {
            return self.earliest_at_end(p);
        };
        // Every bead's index fits in u32, and the pair's come in order.
        self.contact_time(a, b, 0.0).map_or(Event::NEVER, |t| {
            Event::ordered_pair(t, h as u32, a.count, h as u32 + 1, b.count)
        })
    }

    /// In one dimension order never changes, so the only pairs that can ever touch are
    /// neighbours: the full scan recomputes every neighbour contact and every wall event from
    /// scratch each step (O(N) per event). Non-neighbours are not scanned; their contact
    /// times are never earlier than a neighbour's and would only add fictitious ties when
    /// several beads meet at one point.
    fn predict_all<F: FnMut(Event)>(&self, sink: &mut F) {
        for i in 0..self.beads.len() {
            if let Some(e) = self.contact_ahead(i) {
                sink(e);
            }
            self.walls(i, sink);
        }
    }

    /// Inlined into the event loop, with a wall collision (two beads of N at most) out of
    /// line.
    #[inline]
    fn execute<O: Observer>(&mut self, e: &Event, obs: &mut O) -> Outcome {
        let t = e.time;
        let i = e.i as usize;
        if e.kind == edmd_core::EventKind::Wall {
            return self.execute_wall(e, obs);
        }
        let j = e.j as usize;
        for k in [i, j] {
            let b = &mut self.beads[k];
            b.advance(t);
            b.count = b.count.wrapping_add(1);
        }
        let (vi, vj) = (self.beads[i].v, self.beads[j].v);
        let approach = (vi - vj).abs();
        let en = self.rule.pair(t, i, j, approach);
        let (vi_new, vj_new) = line_collision(vi, vj, en);
        self.beads[i].v = vi_new;
        self.beads[j].v = vj_new;
        let impulse = self.mass * (vi_new - vi).abs();
        obs.pair(&PairCollision {
            time: t,
            i,
            j,
            virial: 2.0 * self.radius * impulse,
            impulse,
            energy_change: -0.25 * (1.0 - en * en) * self.mass * approach * approach,
        });
        Outcome::Two(i, j)
    }

    fn synchronise(&mut self, t: f64) {
        for b in &mut self.beads {
            b.advance(t);
        }
    }

    fn rebase(&mut self, shift: f64) {
        let wrap = self.ring_shift(shift);
        for b in &mut self.beads {
            b.t -= shift;
            b.r -= wrap;
        }
        self.rule.rebase(shift);
    }

    fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass * self.beads.iter().map(|b| b.v * b.v).sum::<f64>()
    }
    fn dissipative(&self) -> bool {
        !self.rule.is_elastic()
    }
}

impl<R: CollisionRule> Engine for Chain<R> {
    const DIM: usize = 1;

    fn wall_names(&self) -> &'static [&'static str] {
        &["left", "right"]
    }

    fn positions_json(&self, t: f64) -> Value {
        let shift = self.ring_shift(t);
        json!(self
            .beads
            .iter()
            .map(|b| b.position_at(t) - shift)
            .collect::<Vec<_>>())
    }

    fn velocities_json(&self) -> Value {
        json!(self.velocities())
    }

    fn frame(&self, t: f64, f: &mut edmd_core::output::Frame) {
        let n = self.beads.len();
        let ring = self.ends == Ends::Periodic;
        f.dimension = 1;
        f.positions.clear();
        f.velocities.clear();
        f.positions.extend(self.beads.iter().map(|b| {
            let x = b.position_at(t);
            let x = if ring { x.rem_euclid(self.length) } else { x };
            [x, 0.0, 0.0]
        }));
        f.velocities
            .extend(self.beads.iter().map(|b| [b.v, 0.0, 0.0]));
        f.radii.clear();
        f.radii.resize(n, self.radius);
        f.box_lengths = [self.length, 1.0, 1.0];
        f.periodic = [ring, false, false];
        f.walls = match self.ends {
            Ends::Line { left, right } => [
                [left == End::Wall, right == End::Wall],
                [false; 2],
                [false; 2],
            ],
            Ends::Periodic => [[false; 2]; 3],
        };
    }

    /// Each bead's position at its own clock, the clocks and the rule's history: everything a
    /// bit-identical continuation needs.
    fn state(&self, _now: f64) -> edmd_core::runner::EngineState {
        edmd_core::runner::EngineState {
            positions: json!(self.beads.iter().map(|b| b.r).collect::<Vec<_>>()),
            velocities: json!(self.velocities()),
            clocks: self.beads.iter().map(|b| b.t).collect(),
            history: self.rule.history().map(<[f64]>::to_vec),
        }
    }

    /// Packing fraction Nσ/L; the pressure (a force, in one dimension) from the wall impulses
    /// when both ends are walls, from the collisional virial on a ring.
    fn observables(&self, tally: &Tally, out: &mut Map<String, Value>) {
        let n = self.beads.len() as f64;
        let sigma = 2.0 * self.radius;
        out.insert("packing_fraction".into(), json!(n * sigma / self.length));
        let t = tally.elapsed.value();
        if t <= 0.0 {
            return;
        }
        match self.ends {
            Ends::Periodic => {
                let p = (2.0 * tally.mean_kinetic() + tally.pair_virial.value() / t) / self.length;
                out.insert("pressure".into(), json!(p));
            }
            Ends::Line { left, right } => {
                let force = |w: usize| tally.wall_impulse[w].value() / t;
                if left == End::Wall {
                    out.insert("pressure_left".into(), json!(force(0)));
                }
                if right == End::Wall {
                    out.insert("pressure_right".into(), json!(force(1)));
                }
                if left == End::Wall && right == End::Wall {
                    out.insert("pressure".into(), json!(0.5 * (force(0) + force(1))));
                }
            }
        }
    }
}
