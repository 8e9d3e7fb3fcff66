//! Particles with their own clocks.

use crate::vector::Vector;

/// A particle in free flight. Its position `r` is where it was at its own clock `t`; it is only
/// advanced when an event touches it, so an event costs O(1) however many particles there are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle<V> {
    /// Position at time `t`.
    pub r: V,
    /// Velocity (constant between events).
    pub v: V,
    /// The particle's clock: the time at which `r` is its position.
    pub t: f64,
    /// Changes every time the trajectory changes; events remember it to recognise staleness.
    pub count: u32,
}

impl<V: Vector> Particle<V> {
    /// A particle at rest in time at clock 0.
    pub fn new(r: V, v: V) -> Self {
        Self {
            r,
            v,
            t: 0.0,
            count: 0,
        }
    }

    /// Where the particle is at time `t` (free flight). At `t == self.t` this returns `r` exactly.
    #[inline]
    pub fn position_at(&self, t: f64) -> V {
        self.r + self.v * (t - self.t)
    }

    /// Moves the particle's clock to `t` along its straight line.
    #[inline]
    pub fn advance(&mut self, t: f64) {
        self.r = self.position_at(t);
        self.t = t;
    }
}
