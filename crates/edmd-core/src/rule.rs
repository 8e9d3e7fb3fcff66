//! Collision rules: how much of the normal relative velocity survives a collision.
//!
//! A rule is a type chosen when the scene is built, so the event loop of an elastic scene
//! carries no branch, no state and no memory for inelasticity or collapse regularisation.

use crate::error::{EdmdError, Result};

/// A restitution coefficient, checked to lie in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Restitution(f64);

impl Restitution {
    /// Perfectly elastic.
    pub const ELASTIC: Self = Self(1.0);

    /// Checks `e` (naming `key` in the error).
    pub fn new(key: &str, e: f64) -> Result<Self> {
        if e.is_nan() || !(0.0..=1.0).contains(&e) {
            return Err(EdmdError::scene(
                key,
                format!("restitution must lie in [0, 1], got {e}"),
            ));
        }
        Ok(Self(e))
    }

    /// The value.
    #[inline]
    pub fn get(self) -> f64 {
        self.0
    }
}

/// Decides the restitution of each collision. Implementations may keep per-particle history
/// (the TC model does); `rebase` is called when the simulation moves its time origin.
pub trait CollisionRule {
    /// Restitution for a collision of `i` and `j` at time `t`, approaching with normal speed
    /// `approach` (> 0).
    fn pair(&mut self, t: f64, i: usize, j: usize, approach: f64) -> f64;
    /// Restitution for particle `i` hitting a wall at time `t` with normal speed `approach`.
    fn wall(&mut self, t: f64, i: usize, approach: f64) -> f64;
    /// The time origin moved back by `shift`.
    fn rebase(&mut self, _shift: f64) {}
    /// Does every collision conserve energy, every restitution being exactly 1? (Lets
    /// observers and checks skip work, and an elastic chain's next predictions skip the pair
    /// that just collided, which the exchange of velocities leaves separating.)
    fn is_elastic(&self) -> bool {
        false
    }
    /// A short description for reports, with every parameter that changes results.
    fn describe(&self) -> String;
    /// The rule's per-particle history, if it keeps one (the TC model: each particle's last
    /// collision time on the current origin, −∞ if none). Written into restart files.
    fn history(&self) -> Option<&[f64]> {
        None
    }
    /// Restores the history written by [`CollisionRule::history`] (a restart). Rules without
    /// history ignore it.
    fn set_history(&mut self, _history: &[f64]) {}
    /// Particles `a` and `b` trade places in the model's storage (a model renumbering its
    /// particles for memory locality, [`crate::Model::renumber`]): a rule with per-particle
    /// history swaps their entries. Rules without history ignore it.
    fn swap_particles(&mut self, _a: usize, _b: usize) {}
}

/// Every collision elastic. Zero-sized: costs nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Elastic;

impl CollisionRule for Elastic {
    #[inline]
    fn pair(&mut self, _: f64, _: usize, _: usize, _: f64) -> f64 {
        1.0
    }
    #[inline]
    fn wall(&mut self, _: f64, _: usize, _: f64) -> f64 {
        1.0
    }
    fn is_elastic(&self) -> bool {
        true
    }
    fn describe(&self) -> String {
        "elastic".into()
    }
}

/// Constant restitution for pairs and for walls.
#[derive(Debug, Clone, Copy)]
pub struct Constant {
    /// Pair restitution.
    pub pair: Restitution,
    /// Wall restitution.
    pub wall: Restitution,
}

impl CollisionRule for Constant {
    #[inline]
    fn pair(&mut self, _: f64, _: usize, _: usize, _: f64) -> f64 {
        self.pair.get()
    }
    #[inline]
    fn wall(&mut self, _: f64, _: usize, _: f64) -> f64 {
        self.wall.get()
    }
    fn is_elastic(&self) -> bool {
        self.pair.get() == 1.0 && self.wall.get() == 1.0
    }
    fn describe(&self) -> String {
        format!("e = {}, e_w = {}", self.pair.get(), self.wall.get())
    }
}

/// The TC model (Luding & McNamara, Granular Matter 1, 113 (1998)): a collision dissipates only
/// if both partners' previous collisions (with anything, walls included) lie at least `t_c` in
/// the past; otherwise it is elastic. This bounds the collision rate and removes inelastic
/// collapse; results then depend on `t_c`, which [`CollisionRule::describe`] reports.
#[derive(Debug, Clone)]
pub struct TcModel {
    /// Pair restitution when dissipative.
    pub pair: Restitution,
    /// Wall restitution when dissipative.
    pub wall: Restitution,
    /// The contact duration `t_c`.
    pub tc: f64,
    last: Vec<f64>,
}

impl TcModel {
    /// A TC rule for `n` particles that have never collided.
    pub fn new(n: usize, pair: Restitution, wall: Restitution, tc: f64) -> Result<Self> {
        if !(tc.is_finite() && tc >= 0.0) {
            return Err(EdmdError::scene(
                "collapse.tc",
                format!("contact time must be finite and >= 0, got {tc}"),
            ));
        }
        Ok(Self {
            pair,
            wall,
            tc,
            last: vec![f64::NEG_INFINITY; n],
        })
    }

    /// Time of the last collision of each particle (−∞ if none).
    pub fn last_collisions(&self) -> &[f64] {
        &self.last
    }
}

impl CollisionRule for TcModel {
    fn pair(&mut self, t: f64, i: usize, j: usize, _: f64) -> f64 {
        let recent = t - self.last[i] < self.tc || t - self.last[j] < self.tc;
        self.last[i] = t;
        self.last[j] = t;
        if recent {
            1.0
        } else {
            self.pair.get()
        }
    }
    fn wall(&mut self, t: f64, i: usize, _: f64) -> f64 {
        let recent = t - self.last[i] < self.tc;
        self.last[i] = t;
        if recent {
            1.0
        } else {
            self.wall.get()
        }
    }
    fn history(&self) -> Option<&[f64]> {
        Some(&self.last)
    }
    fn set_history(&mut self, history: &[f64]) {
        for (l, &h) in self.last.iter_mut().zip(history) {
            *l = h;
        }
    }
    fn swap_particles(&mut self, a: usize, b: usize) {
        self.last.swap(a, b);
    }
    fn rebase(&mut self, shift: f64) {
        for t in &mut self.last {
            *t -= shift;
        }
    }
    fn describe(&self) -> String {
        format!(
            "TC model: e = {}, e_w = {}, t_c = {}",
            self.pair.get(),
            self.wall.get(),
            self.tc
        )
    }
}

/// Restitution that becomes 1 below a normal approach speed `v_min`: slow collisions are
/// elastic. A common regularisation of inelastic collapse (the relative speeds in a collapsing
/// cluster shrink geometrically, so they fall below any threshold).
#[derive(Debug, Clone, Copy)]
pub struct SpeedThreshold {
    /// Pair restitution above the threshold.
    pub pair: Restitution,
    /// Wall restitution above the threshold.
    pub wall: Restitution,
    /// The threshold speed.
    pub v_min: f64,
}

impl CollisionRule for SpeedThreshold {
    #[inline]
    fn pair(&mut self, _: f64, _: usize, _: usize, approach: f64) -> f64 {
        if approach < self.v_min {
            1.0
        } else {
            self.pair.get()
        }
    }
    #[inline]
    fn wall(&mut self, _: f64, _: usize, approach: f64) -> f64 {
        if approach < self.v_min {
            1.0
        } else {
            self.wall.get()
        }
    }
    fn describe(&self) -> String {
        format!(
            "speed threshold: e = {}, e_w = {}, elastic below v_min = {}",
            self.pair.get(),
            self.wall.get(),
            self.v_min
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_outside_unit_interval_is_rejected_with_the_key() {
        for e in [-0.1, 1.5, f64::NAN] {
            let err = Restitution::new("restitution", e).unwrap_err();
            assert!(err.to_string().contains("restitution"), "{err}");
        }
        assert!(Restitution::new("x", 0.0).is_ok());
        assert!(Restitution::new("x", 1.0).is_ok());
    }

    #[test]
    fn tc_model_makes_a_quick_second_collision_elastic() {
        let e = Restitution::new("e", 0.5).unwrap();
        let mut tc = TcModel::new(3, e, e, 0.1).unwrap();
        assert_eq!(tc.pair(1.0, 0, 1, 1.0), 0.5);
        assert_eq!(tc.pair(1.05, 1, 2, 1.0), 1.0); // 1 collided 0.05 ago
        assert_eq!(tc.pair(1.2, 0, 2, 1.0), 0.5); // both > 0.1 ago
        assert_eq!(tc.wall(1.25, 0, 1.0), 1.0);
    }

    #[test]
    fn speed_threshold_is_elastic_only_below_v_min() {
        let e = Restitution::new("e", 0.3).unwrap();
        let mut r = SpeedThreshold {
            pair: e,
            wall: e,
            v_min: 0.01,
        };
        assert_eq!(r.pair(0.0, 0, 1, 0.001), 1.0);
        assert_eq!(r.pair(0.0, 0, 1, 0.1), 0.3);
    }
}
