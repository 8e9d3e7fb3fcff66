//! A system before it becomes a model: box, discs, positions and velocities, and the checks
//! that turn bad input into a typed error naming the problem and the discs.

use crate::geometry::{Domain, Vec2};
use edmd_core::{EdmdError, Result};

/// Relative tolerance of the overlap and wall checks: discs closer than σ (1 − 10⁻⁹) overlap.
/// Final states written at a collision have pairs in contact to within a few ulps, so a
/// restart from them must not be refused.
pub const CONTACT_TOLERANCE: f64 = 1e-9;

/// Discs of one radius and mass in a box, with their initial positions and velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// The box.
    pub domain: Domain,
    /// Disc radius R.
    pub radius: f64,
    /// Disc mass m.
    pub mass: f64,
    /// Centres.
    pub positions: Vec<Vec2>,
    /// Velocities.
    pub velocities: Vec<Vec2>,
}

impl System {
    /// Checks that there are as many velocities as positions.
    pub fn check_lengths(&self) -> Result<()> {
        let n = self.positions.len();
        if self.velocities.len() != n {
            return Err(EdmdError::scene(
                "velocities",
                format!(
                    "has {} entries but there are {n} positions: the arrays must have the same length",
                    self.velocities.len()
                ),
            ));
        }
        Ok(())
    }

    /// Checks every number, the box, the lengths of the arrays, that every disc lies inside the
    /// walls and that no two discs overlap (with a grid: O(N)).
    pub fn check(&self) -> Result<()> {
        let radius = edmd_core::error::finite(|| "radius".into(), self.radius)?;
        if radius <= 0.0 {
            return Err(EdmdError::scene(
                "radius",
                format!("must be > 0, got {radius}"),
            ));
        }
        let mass = edmd_core::error::finite(|| "mass".into(), self.mass)?;
        if mass <= 0.0 {
            return Err(EdmdError::scene("mass", format!("must be > 0, got {mass}")));
        }
        self.domain.check(radius)?;
        self.check_lengths()?;
        for (key, xs) in [
            ("positions", &self.positions),
            ("velocities", &self.velocities),
        ] {
            for (k, p) in xs.iter().enumerate() {
                for a in 0..2 {
                    edmd_core::error::finite(|| format!("{key}[{k}][{a}]"), p[a])?;
                }
            }
        }
        self.check_scale()?;
        let tol = CONTACT_TOLERANCE * 2.0 * radius;
        for (i, p) in self.positions.iter().enumerate() {
            for a in 0..2 {
                if self.domain.is_periodic(a) {
                    continue;
                }
                let (lo, hi) = self.domain.centre_range(a, radius);
                if p[a] < lo - tol || p[a] > hi + tol {
                    let l = self.domain.size[a];
                    let axis = ["x", "y"][a];
                    return Err(EdmdError::OutsideBox {
                        i,
                        detail: format!(
                            "disc {i} at ({}, {}) with radius {radius} crosses a wall: its centre must have {axis} in [{lo}, {hi}] in a box of side {l}",
                            p[0], p[1]
                        ),
                    });
                }
            }
        }
        self.check_room(radius)?;
        let wrapped: Vec<Vec2> = self
            .positions
            .iter()
            .map(|p| self.domain.wrap(*p))
            .collect();
        if let Some((i, j, distance)) = first_overlap(&self.domain, radius, &wrapped) {
            return Err(EdmdError::Overlap {
                i,
                j,
                distance,
                contact: 2.0 * radius,
            });
        }
        Ok(())
    }

    /// A walled side exactly one diameter long pins every centre along it: a disc moving along
    /// that axis would hit the two walls infinitely often at one instant (the collapse detector
    /// would stop the run, but the input is what is wrong). Motion across a channel as wide as
    /// its discs is refused; motion along it, single file, is fine.
    fn check_room(&self, radius: f64) -> Result<()> {
        for a in 0..2 {
            let (lo, hi) = self.domain.centre_range(a, radius);
            if self.domain.is_periodic(a) || lo < hi {
                continue;
            }
            let axis = ["x", "y"][a];
            if let Some((i, v)) = self
                .velocities
                .iter()
                .enumerate()
                .find(|(_, v)| v[a] != 0.0)
            {
                return Err(EdmdError::scene(
                    "velocities",
                    format!(
                        "disc {i} moves along {axis} (v_{axis} = {}), but the box is as wide as a \
                         disc along {axis} (L{axis} = {} = its diameter): its centre has no room \
                         to move along {axis}, and it would hit the walls infinitely often at one \
                         instant; give every disc v_{axis} = 0, or a wider box",
                        v[a], self.domain.size[a]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks that the pair arithmetic stays finite for the whole run
    /// ([`edmd_core::scene::check_scale`], the box's diagonal the longest separation).
    fn check_scale(&self) -> Result<()> {
        let [lx, ly] = self.domain.size;
        edmd_core::scene::check_scale(
            self.velocities.iter().map(|v| v.norm_squared()),
            lx.hypot(ly),
            "diagonal",
        )
    }

    /// Area fraction N π R² / (Lx Ly).
    pub fn area_fraction(&self) -> f64 {
        self.positions.len() as f64 * std::f64::consts::PI * self.radius * self.radius
            / self.domain.area()
    }
}

/// A bucket grid for overlap tests: cells at least one diameter wide, so a disc can only
/// overlap discs in the 3 × 3 cells around it. Cheap to build, used for checks and for random
/// placement (not on the hot path).
#[derive(Debug, Clone)]
pub(crate) struct Buckets {
    domain: Domain,
    n: [usize; 2],
    side: [f64; 2],
    cells: Vec<Vec<u32>>,
}

impl Buckets {
    /// Buckets for discs of diameter `sigma`, about `expected` of them.
    pub fn new(domain: &Domain, sigma: f64, expected: usize) -> Self {
        let cap = (4 * expected + 16) as f64;
        let mut n = [0usize; 2];
        for (a, na) in n.iter_mut().enumerate() {
            *na = ((domain.size[a] / sigma).floor().max(1.0)).min(cap) as usize;
        }
        while (n[0] * n[1]) as f64 > cap {
            let a = usize::from(n[1] > n[0]);
            n[a] = (n[a] / 2).max(1);
        }
        Self {
            domain: *domain,
            n,
            side: [domain.size[0] / n[0] as f64, domain.size[1] / n[1] as f64],
            cells: vec![Vec::new(); n[0] * n[1]],
        }
    }

    fn cell(&self, p: Vec2) -> [usize; 2] {
        [0, 1].map(|a| {
            let c = (p[a] / self.side[a]).floor();
            if c <= 0.0 {
                0
            } else {
                (c as usize).min(self.n[a] - 1)
            }
        })
    }

    /// Adds disc `i` at `p`.
    pub fn insert(&mut self, i: usize, p: Vec2) {
        let c = self.cell(p);
        self.cells[c[1] * self.n[0] + c[0]].push(i as u32);
    }

    /// The lowest-numbered disc within distance `min` of `p` (nearest image), and its distance.
    pub fn closest_below(&self, p: Vec2, positions: &[Vec2], min: f64) -> Option<(usize, f64)> {
        let c = self.cell(p);
        let range = |a: usize| -> Vec<usize> {
            let n = self.n[a];
            if n <= 3 {
                (0..n).collect()
            } else if self.domain.is_periodic(a) {
                vec![(c[a] + n - 1) % n, c[a], (c[a] + 1) % n]
            } else {
                (c[a].saturating_sub(1)..=(c[a] + 1).min(n - 1)).collect()
            }
        };
        let mut best: Option<(usize, f64)> = None;
        for cy in range(1) {
            for cx in range(0) {
                for &j in &self.cells[cy * self.n[0] + cx] {
                    let j = j as usize;
                    let d = self.domain.minimum_image(positions[j] - p).norm();
                    if d < min && best.is_none_or(|(b, _)| j < b) {
                        best = Some((j, d));
                    }
                }
            }
        }
        best
    }
}

/// The first overlapping pair `(i, j)`, `i < j`, smallest `j` first, with their distance.
pub(crate) fn first_overlap(
    domain: &Domain,
    radius: f64,
    positions: &[Vec2],
) -> Option<(usize, usize, f64)> {
    let sigma = 2.0 * radius;
    let min = sigma * (1.0 - CONTACT_TOLERANCE);
    let mut b = Buckets::new(domain, sigma, positions.len());
    for (j, &p) in positions.iter().enumerate() {
        if let Some((i, d)) = b.closest_below(p, positions, min) {
            return Some((i, j, d));
        }
        b.insert(j, p);
    }
    None
}
