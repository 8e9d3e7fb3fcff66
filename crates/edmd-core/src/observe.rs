//! Observers see every collision as it happens. They are a type parameter of the event loop, so
//! a run that measures nothing (`()`) pays nothing, and a run that measures pressure pays only
//! for its sums.

/// A pair collision as the observers see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCollision {
    /// Time on the simulation's current origin.
    pub time: f64,
    /// First particle (`i < j`).
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// `r_ij · Δp_i`, with `r_ij = r_i − r_j` the contact vector (minimum image): the collisional
    /// virial, positive for a repulsive collision.
    pub virial: f64,
    /// Magnitude of the normal momentum exchanged.
    pub impulse: f64,
    /// Change of kinetic energy (≤ 0).
    pub energy_change: f64,
}

/// A wall collision as the observers see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallCollision {
    /// Time on the simulation's current origin.
    pub time: f64,
    /// The particle.
    pub i: usize,
    /// The wall's number (engine specific; `0` left, `1` right on a line).
    pub wall: u32,
    /// `r_i · Δp_i` at the contact point (for the virial bookkeeping identity).
    pub virial: f64,
    /// Magnitude of the normal momentum given to the wall.
    pub impulse: f64,
    /// Change of kinetic energy (≤ 0).
    pub energy_change: f64,
}

/// Receives collisions and the passage of time.
pub trait Observer {
    /// Simulation time moved from `from` to `to` with no event in between.
    #[inline]
    fn advance(&mut self, _from: f64, _to: f64) {}
    /// A pair collided.
    #[inline]
    fn pair(&mut self, _c: &PairCollision) {}
    /// A particle hit a wall.
    #[inline]
    fn wall(&mut self, _c: &WallCollision) {}
    /// The time origin moved forward by `shift`.
    #[inline]
    fn rebase(&mut self, _shift: f64) {}
    /// Does the observer need the exact kinetic energy now? An observer that follows the
    /// energy by adding up collisions' changes loses all its digits once the energy has fallen
    /// far below where it started (a cooling gas); it asks here, and the loop then calls
    /// [`Observer::set_kinetic`] with the energy computed from the velocities.
    #[inline]
    fn wants_kinetic(&self) -> bool {
        false
    }
    /// The exact kinetic energy, on request.
    #[inline]
    fn set_kinetic(&mut self, _kinetic: f64) {}
}

impl Observer for () {}

impl<A: Observer, B: Observer> Observer for (A, B) {
    #[inline]
    fn advance(&mut self, from: f64, to: f64) {
        self.0.advance(from, to);
        self.1.advance(from, to);
    }
    #[inline]
    fn pair(&mut self, c: &PairCollision) {
        self.0.pair(c);
        self.1.pair(c);
    }
    #[inline]
    fn wall(&mut self, c: &WallCollision) {
        self.0.wall(c);
        self.1.wall(c);
    }
    #[inline]
    fn rebase(&mut self, shift: f64) {
        self.0.rebase(shift);
        self.1.rebase(shift);
    }
    #[inline]
    fn wants_kinetic(&self) -> bool {
        self.0.wants_kinetic() || self.1.wants_kinetic()
    }
    #[inline]
    fn set_kinetic(&mut self, kinetic: f64) {
        self.0.set_kinetic(kinetic);
        self.1.set_kinetic(kinetic);
    }
}

/// A compensated (Neumaier) sum: long runs add 10⁸ terms without losing digits.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sum {
    hi: f64,
    lo: f64,
}

impl Sum {
    /// Adds `x`.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.hi + x;
        if self.hi.abs() >= x.abs() {
            self.lo += (self.hi - t) + x;
        } else {
            self.lo += (x - t) + self.hi;
        }
        self.hi = t;
    }
    /// The sum.
    #[inline]
    pub fn value(&self) -> f64 {
        self.hi + self.lo
    }
}

/// The standard tallies behind the summary's observables: the collisional virial, the impulse
/// given to each wall, and the exact time integral of the kinetic energy (it is constant between
/// events, so the integral is a sum, not a sample).
#[derive(Debug, Clone, Default)]
pub struct Tally {
    /// Σ r_ij · Δp_i over pair collisions.
    pub pair_virial: Sum,
    /// Σ r_i · Δp_i over wall collisions.
    pub wall_virial: Sum,
    /// Impulse received by each wall, indexed by wall number.
    pub wall_impulse: Vec<Sum>,
    /// Current kinetic energy, updated by each collision's energy change.
    pub kinetic: f64,
    /// ∫ K dt since the start of the tally.
    pub kinetic_integral: Sum,
    /// Elapsed time since the start.
    pub elapsed: Sum,
    /// Energy dissipated in collisions (≥ 0).
    pub dissipated: Sum,
    /// The exact kinetic energy at the last resynchronisation.
    reference: f64,
}

impl Tally {
    /// Starts a tally with kinetic energy `kinetic` and `walls` walls.
    pub fn new(kinetic: f64, walls: usize) -> Self {
        Self {
            kinetic,
            reference: kinetic,
            wall_impulse: vec![Sum::default(); walls],
            ..Self::default()
        }
    }

    /// The tally of the interval since the snapshot `before` of this same tally (sums are
    /// differences, the current energy is this one's).
    pub fn since(&self, before: &Tally) -> Tally {
        let diff = |a: &Sum, b: &Sum| {
            let mut s = Sum::default();
            s.add(a.value() - b.value());
            s
        };
        Tally {
            pair_virial: diff(&self.pair_virial, &before.pair_virial),
            wall_virial: diff(&self.wall_virial, &before.wall_virial),
            wall_impulse: self
                .wall_impulse
                .iter()
                .zip(&before.wall_impulse)
                .map(|(a, b)| diff(a, b))
                .collect(),
            kinetic: self.kinetic,
            kinetic_integral: diff(&self.kinetic_integral, &before.kinetic_integral),
            elapsed: diff(&self.elapsed, &before.elapsed),
            dissipated: diff(&self.dissipated, &before.dissipated),
            reference: self.reference,
        }
    }

    /// Time-averaged kinetic energy.
    pub fn mean_kinetic(&self) -> f64 {
        let t = self.elapsed.value();
        if t > 0.0 {
            self.kinetic_integral.value() / t
        } else {
            self.kinetic
        }
    }
}

impl Observer for Tally {
    #[inline]
    fn advance(&mut self, from: f64, to: f64) {
        let dt = to - from;
        self.kinetic_integral.add(self.kinetic * dt);
        self.elapsed.add(dt);
    }
    #[inline]
    fn pair(&mut self, c: &PairCollision) {
        self.pair_virial.add(c.virial);
        self.kinetic += c.energy_change;
        self.dissipated.add(-c.energy_change);
    }
    #[inline]
    fn wall(&mut self, c: &WallCollision) {
        self.wall_virial.add(c.virial);
        if let Some(s) = self.wall_impulse.get_mut(c.wall as usize) {
            s.add(c.impulse);
        }
        self.kinetic += c.energy_change;
        self.dissipated.add(-c.energy_change);
    }
    /// Once the running energy has fallen below 10⁻³ of the last exact value, its absolute
    /// round-off (ε times the energy it started from) would soon dominate: ask for the exact
    /// value. At most a few hundred times however far a gas cools (10⁻³⁰⁰ is 100 requests).
    #[inline]
    fn wants_kinetic(&self) -> bool {
        self.reference > 0.0 && self.kinetic < 1e-3 * self.reference
    }
    fn set_kinetic(&mut self, kinetic: f64) {
        self.kinetic = kinetic;
        self.reference = kinetic;
    }
}

/// Records every collision as `(time, kind, i, j)` in memory, with times on the absolute
/// origin. Meant for tests and small runs; the CLI streams to a file instead.
#[derive(Debug, Clone, Default)]
pub struct EventRecord {
    /// The collisions: time, `true` for a pair, `i`, `j` (partner or wall number).
    pub events: Vec<(f64, bool, usize, usize)>,
    origin: f64,
}

impl Observer for EventRecord {
    fn pair(&mut self, c: &PairCollision) {
        self.events.push((self.origin + c.time, true, c.i, c.j));
    }
    fn wall(&mut self, c: &WallCollision) {
        self.events
            .push((self.origin + c.time, false, c.i, c.wall as usize));
    }
    fn rebase(&mut self, shift: f64) {
        self.origin += shift;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensated_sum_keeps_small_terms_next_to_a_large_one() {
        let mut s = Sum::default();
        s.add(1e16);
        for _ in 0..1000 {
            s.add(1.0);
        }
        s.add(-1e16);
        assert_eq!(s.value(), 1000.0);
    }
}
