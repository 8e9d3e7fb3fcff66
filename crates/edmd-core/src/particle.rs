//! Particles with their own clocks.

use crate::vector::Vector;

/// A particle in free flight. Its position `r` is where it was at its own clock `t`; it is only
/// advanced when an event touches it, so an event costs O(1) however many particles there are.
///
/// Equality compares the state (`r`, `v`, `t`, `count`), not the model's [`Particle::link`].
#[derive(Debug, Clone, Copy)]
pub struct Particle<V> {
    /// Position at time `t`.
    pub r: V,
    /// Velocity (constant between events).
    pub v: V,
    /// The particle's clock: the time at which `r` is its position.
    pub t: f64,
    /// Changes every time the trajectory changes; events remember it to recognise staleness.
    pub count: u32,
    /// A word the model may use for an intrusive list of particles, `u32::MAX` when unused: the
    /// 2D cell list keeps the next disc of the same cell here. It sits where `count` would
    /// otherwise leave padding, so a model walking its list reads one record per particle
    /// (one cache line, one bounds check) instead of a record and a separate link.
    pub link: u32,
}

impl<V: PartialEq> PartialEq for Particle<V> {
    fn eq(&self, other: &Self) -> bool {
        self.r == other.r && self.v == other.v && self.t == other.t && self.count == other.count
    }
}

impl<V: Vector> Particle<V> {
    /// A particle at rest in time at clock 0.
    pub fn new(r: V, v: V) -> Self {
        Self {
            r,
            v,
            t: 0.0,
            count: 0,
            link: u32::MAX,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equality_compares_the_state_not_the_models_link() {
        let mut a = Particle::new(1.5, -2.0);
        let mut b = a;
        b.link = 7;
        assert_eq!(a, b);
        a.count = 1;
        assert_ne!(a, b);
        b.count = 1;
        b.t = 0.5;
        assert_ne!(a, b);
    }

    #[test]
    fn the_link_word_costs_no_memory() {
        // It sits where `count` would leave padding: a 2D disc is still 48 bytes.
        assert_eq!(std::mem::size_of::<Particle<nalgebra::Vector2<f64>>>(), 48);
        assert_eq!(std::mem::size_of::<Particle<f64>>(), 32);
    }
}
