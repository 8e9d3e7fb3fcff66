//! The box: its size, what bounds each axis, and the distances that follow from that.

use edmd_core::{EdmdError, Result};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A position or velocity in the plane.
pub type Vec2 = Vector2<f64>;

/// Names of the walls by wall number, as written in the collision log: 0 is x = 0, 1 is x = Lx,
/// 2 is y = 0, 3 is y = Ly. Wall `2a` bounds axis `a` from below, wall `2a + 1` from above.
pub const WALL_NAMES: [&str; 4] = ["left", "right", "bottom", "top"];

/// What bounds one axis of the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// Hard walls at 0 and L: a disc centre stays in [R, L − R].
    #[default]
    Walls,
    /// The axis is a circle of circumference L: a disc leaving at L comes back at 0.
    Periodic,
}

/// The box [0, Lx] × [0, Ly] and what bounds each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Side lengths `[Lx, Ly]`.
    pub size: [f64; 2],
    /// Boundary of the x and y axes.
    pub boundary: [Boundary; 2],
}

impl Domain {
    /// A box with the given sides and boundaries.
    pub fn new(size: [f64; 2], boundary: [Boundary; 2]) -> Self {
        Self { size, boundary }
    }

    /// A periodic box (a torus).
    pub fn periodic(lx: f64, ly: f64) -> Self {
        Self::new([lx, ly], [Boundary::Periodic; 2])
    }

    /// A box with four hard walls.
    pub fn walls(lx: f64, ly: f64) -> Self {
        Self::new([lx, ly], [Boundary::Walls; 2])
    }

    /// Is axis `a` periodic?
    #[inline]
    pub fn is_periodic(&self, a: usize) -> bool {
        self.boundary[a] == Boundary::Periodic
    }

    /// Are both axes periodic?
    pub fn fully_periodic(&self) -> bool {
        self.is_periodic(0) && self.is_periodic(1)
    }

    /// Area Lx Ly.
    pub fn area(&self) -> f64 {
        self.size[0] * self.size[1]
    }

    /// Extent of axis `a` that disc centres can reach: L − 2R between walls, L if periodic.
    pub fn accessible_length(&self, a: usize, radius: f64) -> f64 {
        if self.is_periodic(a) {
            self.size[a]
        } else {
            self.size[a] - 2.0 * radius
        }
    }

    /// Area the centres can reach (the product of the accessible lengths). With walls this is
    /// the area for which the collisional virial gives the pressure on the walls exactly.
    pub fn accessible_area(&self, radius: f64) -> f64 {
        self.accessible_length(0, radius) * self.accessible_length(1, radius)
    }

    /// Interval of centre coordinates on axis `a`: `[R, L − R]` between walls, `[0, L)` if
    /// periodic.
    pub fn centre_range(&self, a: usize, radius: f64) -> (f64, f64) {
        if self.is_periodic(a) {
            (0.0, self.size[a])
        } else {
            (radius, self.size[a] - radius)
        }
    }

    /// `r` with its periodic coordinates brought into [0, L).
    pub fn wrap(&self, mut r: Vec2) -> Vec2 {
        for a in 0..2 {
            if self.is_periodic(a) {
                let l = self.size[a];
                let x = r[a].rem_euclid(l);
                r[a] = if x >= l { 0.0 } else { x };
            }
        }
        r
    }

    /// The displacement `d` brought to its nearest periodic image.
    #[inline]
    pub fn minimum_image(&self, mut d: Vec2) -> Vec2 {
        for a in 0..2 {
            if self.is_periodic(a) {
                let l = self.size[a];
                if d[a] > 0.5 * l {
                    d[a] -= l;
                } else if d[a] < -0.5 * l {
                    d[a] += l;
                }
            }
        }
        d
    }

    /// Checks that the box is finite, positive and holds discs of radius `radius`: between walls
    /// one disc must fit (L ≥ 2R); a periodic side must be at least two diameters (L ≥ 4R), so
    /// that a disc never meets two images of the same partner and the contact vector is unique.
    pub fn check(&self, radius: f64) -> Result<()> {
        for (a, name) in ["box.size[0]", "box.size[1]"].iter().enumerate() {
            let l = edmd_core::error::finite(|| (*name).into(), self.size[a])?;
            if l <= 0.0 {
                return Err(EdmdError::scene(
                    *name,
                    format!("box side must be > 0, got {l}"),
                ));
            }
            let axis = ["x", "y"][a];
            match self.boundary[a] {
                Boundary::Walls if l < 2.0 * radius => {
                    return Err(EdmdError::scene(
                        *name,
                        format!(
                            "the box is smaller than one disc: side L{axis} = {l} is less than the disc diameter {}",
                            2.0 * radius
                        ),
                    ))
                }
                Boundary::Periodic if l < 4.0 * radius => {
                    return Err(EdmdError::scene(
                        *name,
                        format!(
                            "the box is too small for a periodic axis: side L{axis} = {l} must be at least two disc diameters ({})",
                            4.0 * radius
                        ),
                    ))
                }
                _ => {}
            }
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_takes_the_nearest_copy_on_periodic_axes_only() {
        let d = Domain::new([10.0, 10.0], [Boundary::Periodic, Boundary::Walls]);
        let m = d.minimum_image(Vec2::new(9.0, 9.0));
        assert_eq!(m, Vec2::new(-1.0, 9.0));
    }
}
