//! Initial conditions: random non-overlapping placement, square and hexagonal lattices, and the
//! box that holds N discs at a requested area fraction. Everything random draws from the one
//! generator it is given ([`edmd_core::init::rng`] of the scene's seed), so a scene is
//! bit-reproducible.

use crate::geometry::{Boundary, Domain, Vec2};
use crate::system::Buckets;
use edmd_core::{EdmdError, Result};
use rand::Rng as _;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How generated discs are placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Placement {
    /// Uniform random positions, each new disc tried until it overlaps none placed before
    /// (random sequential insertion: dilute systems only; it jams near φ ≈ 0.547).
    Random,
    /// A square lattice (up to φ = π/4 ≈ 0.785).
    Square,
    /// A hexagonal lattice (up to φ = π/(2√3) ≈ 0.907 when the box fits it).
    Hexagonal,
}

/// Close packing of discs in the plane, π/(2√3).
pub const CLOSE_PACKING: f64 = 0.906_899_682_117_108_9;

const SQRT3_2: f64 = 0.866_025_403_784_438_6;

/// `n` centres placed uniformly at random in the region the centres can reach, none closer
/// than a diameter to another (nearest image). Tries at most `1000 n + 10⁴` positions.
pub fn random_positions(
    domain: &Domain,
    radius: f64,
    n: usize,
    rng: &mut edmd_core::init::Rng,
) -> Result<Vec<Vec2>> {
    let sigma = 2.0 * radius;
    let ranges = [0, 1].map(|a| domain.centre_range(a, radius));
    let mut buckets = Buckets::new(domain, sigma, n);
    let mut out: Vec<Vec2> = Vec::with_capacity(n);
    let budget = 1000 * n as u64 + 10_000;
    let mut attempts = 0u64;
    while out.len() < n {
        if attempts >= budget {
            let phi = n as f64 * PI * radius * radius / domain.area();
            return Err(EdmdError::scene(
                "generate.positions",
                format!(
                    "random placement could not place {n} discs: only {} fitted after {attempts} attempts \
                     (area fraction {phi:.3}; random insertion slows down long before it jams near 0.547): \
                     use \"hexagonal\" or \"square\" for dense systems",
                    out.len()
                ),
            ));
        }
        attempts += 1;
        let p = Vec2::new(
            ranges[0].0 + rng.random::<f64>() * (ranges[0].1 - ranges[0].0),
            ranges[1].0 + rng.random::<f64>() * (ranges[1].1 - ranges[1].0),
        );
        let p = domain.wrap(p);
        if buckets.closest_below(p, &out, sigma).is_none() {
            buckets.insert(out.len(), p);
            out.push(p);
        }
    }
    Ok(out)
}

/// One lattice axis with `k` equally spaced coordinates: cell centres `(idx + ½) L/k` on a
/// periodic axis, `R … L − R` end to end between walls.
#[derive(Debug, Clone, Copy)]
struct Line {
    start: f64,
    step: f64,
}

impl Line {
    fn new(boundary: Boundary, len: f64, radius: f64, k: usize) -> Self {
        match boundary {
            Boundary::Periodic => {
                let step = len / k as f64;
                Self {
                    start: 0.5 * step,
                    step,
                }
            }
            Boundary::Walls if k == 1 => Self {
                start: 0.5 * len,
                step: f64::INFINITY,
            },
            Boundary::Walls => Self {
                start: radius,
                step: (len - 2.0 * radius) / (k - 1) as f64,
            },
        }
    }

    fn at(&self, idx: usize) -> f64 {
        if idx == 0 {
            self.start
        } else {
            self.start + idx as f64 * self.step
        }
    }
}

/// The closest distance between sites of an `nx` × `ny` lattice in `domain` (for the
/// hexagonal lattice `nx` sites per row, odd rows shifted by half a spacing).
fn lattice_spacing(domain: &Domain, radius: f64, kind: Placement, nx: usize, ny: usize) -> f64 {
    let [bx, by] = domain.boundary;
    let [lx, ly] = domain.size;
    let gy = Line::new(by, ly, radius, ny).step;
    match kind {
        Placement::Hexagonal => {
            let h = Line::new(bx, lx, radius, 2 * nx).step;
            let same_row = if nx >= 2 || bx == Boundary::Periodic {
                2.0 * h
            } else {
                f64::INFINITY
            };
            let mut d = same_row.min((h * h + gy * gy).sqrt());
            if ny >= 3 || by == Boundary::Periodic {
                d = d.min(2.0 * gy);
            }
            if by == Boundary::Periodic && ny % 2 == 1 {
                // The last row and the first (across the wrap) have the same shift.
                d = d.min(gy);
            }
            d
        }
        _ => Line::new(bx, lx, radius, nx).step.min(gy),
    }
}

/// `n` centres on a square or hexagonal lattice filling `domain`: of all row counts, the one
/// whose closest sites are farthest apart; the sites are filled row by row. Fails, saying
/// so, if no lattice keeps the discs apart.
pub fn lattice_positions(
    domain: &Domain,
    radius: f64,
    n: usize,
    kind: Placement,
) -> Result<Vec<Vec2>> {
    if n == 0 {
        return Ok(Vec::new());
    }
    let sigma = 2.0 * radius;
    let mut best = (0usize, 0usize, f64::NEG_INFINITY);
    for ny in 1..=n {
        let nx = n.div_ceil(ny);
        let d = lattice_spacing(domain, radius, kind, nx, ny);
        if d > best.2 {
            best = (nx, ny, d);
        }
    }
    let (nx, ny, d) = best;
    if d < sigma * (1.0 - 1e-12) {
        let phi = n as f64 * PI * radius * radius / domain.area();
        let limit = if kind == Placement::Square {
            "a square lattice packs at most π/4 ≈ 0.785"
        } else {
            "a hexagonal lattice packs at most π/(2√3) ≈ 0.907, less when the box does not fit it"
        };
        return Err(EdmdError::scene(
            "generate.positions",
            format!(
                "cannot fit {n} discs of radius {radius} on a {} lattice in a {} × {} box \
                 (area fraction {phi:.4}): the best lattice ({nx} × {ny}) puts sites {d:.6} apart, \
                 less than the diameter {sigma}; {limit}",
                if kind == Placement::Square {
                    "square"
                } else {
                    "hexagonal"
                },
                domain.size[0],
                domain.size[1]
            ),
        ));
    }
    let [bx, by] = domain.boundary;
    let ys = Line::new(by, domain.size[1], radius, ny);
    let mut out = Vec::with_capacity(n);
    'rows: for row in 0..ny {
        for col in 0..nx {
            if out.len() == n {
                break 'rows;
            }
            let x = match kind {
                Placement::Hexagonal => {
                    Line::new(bx, domain.size[0], radius, 2 * nx).at(2 * col + row % 2)
                }
                _ => Line::new(bx, domain.size[0], radius, nx).at(col),
            };
            out.push(Vec2::new(x, ys.at(row)));
        }
    }
    Ok(out)
}

/// The benchmark and validation start: `n` discs of radius `radius` (mass 1) on a hexagonal
/// lattice in a periodic box at area fraction `phi`, with Maxwell–Boltzmann velocities at
/// temperature `temperature` (zero total momentum, seeded by `seed`). Melt it by running it.
///
/// ```
/// let s = edmd_2d::generate::hexagonal_fluid(100, 0.5, 1.0, 1.0, 7).unwrap();
/// assert_eq!(s.positions.len(), 100);
/// s.check().unwrap();
/// ```
pub fn hexagonal_fluid(
    n: usize,
    phi: f64,
    radius: f64,
    temperature: f64,
    seed: u64,
) -> Result<crate::System> {
    let boundary = [Boundary::Periodic; 2];
    let size = box_for_area_fraction(boundary, radius, n, phi, Placement::Hexagonal)?;
    let domain = Domain::new(size, boundary);
    let positions = lattice_positions(&domain, radius, n, Placement::Hexagonal)?;
    let mut rng = edmd_core::init::rng(seed);
    let velocities = edmd_core::init::maxwell_boltzmann(&mut rng, n, temperature, 1.0, true);
    Ok(crate::System {
        domain,
        radius,
        mass: 1.0,
        positions,
        velocities,
    })
}

/// The same discs listed in a random order (seeded): the storage order a long run leaves
/// behind, when the discs have wandered far from their starting neighbours. The benchmarks
/// use it to measure what storing the discs in cell order ([`crate::Discs::with_renumbering`])
/// is worth.
///
/// ```
/// let s = edmd_2d::generate::hexagonal_fluid(100, 0.5, 1.0, 1.0, 7).unwrap();
/// let t = edmd_2d::generate::shuffled(s.clone(), 3);
/// assert_ne!(s.positions, t.positions);
/// let mut a: Vec<_> = s.positions.iter().map(|r| (r.x.to_bits(), r.y.to_bits())).collect();
/// let mut b: Vec<_> = t.positions.iter().map(|r| (r.x.to_bits(), r.y.to_bits())).collect();
/// a.sort();
/// b.sort();
/// assert_eq!(a, b);
/// ```
pub fn shuffled(mut system: crate::System, seed: u64) -> crate::System {
    let mut rng = edmd_core::init::rng(seed);
    for i in (1..system.positions.len()).rev() {
        let j = rng.random_range(0..=i);
        system.positions.swap(i, j);
        system.velocities.swap(i, j);
    }
    system
}

/// Box sides `[Lx, Ly]` that hold `n` discs at area fraction `phi`. Random placement gets a
/// square box. A lattice gets the box shape its best-fitting `nx` × `ny` lattice wants (fewest
/// vacancies, aspect ratio within 1:2 and 2:1), so a hexagonal start reaches φ ≈ 0.89 for a
/// few hundred discs or more in a periodic box.
pub fn box_for_area_fraction(
    boundary: [Boundary; 2],
    radius: f64,
    n: usize,
    phi: f64,
    kind: Placement,
) -> Result<[f64; 2]> {
    if !(phi > 0.0 && phi < 1.0) {
        return Err(EdmdError::scene(
            "generate.area_fraction",
            format!("must lie in (0, 1), got {phi}"),
        ));
    }
    if n == 0 {
        return Err(EdmdError::scene(
            "generate.count",
            "an area fraction needs at least one disc",
        ));
    }
    let area = n as f64 * PI * radius * radius / phi;
    let square = [area.sqrt(); 2];
    if kind == Placement::Random {
        return Ok(square);
    }
    let c = |b: Boundary| {
        if b == Boundary::Walls {
            2.0 * radius
        } else {
            0.0
        }
    };
    let (cx, cy) = (c(boundary[0]), c(boundary[1]));
    // (feasible, vacancies, |ln aspect|, sides)
    let mut best: Option<(bool, usize, f64, [f64; 2])> = None;
    for ny in 1..=n {
        let nx = n.div_ceil(ny);
        let (alpha, beta) = match kind {
            Placement::Hexagonal => {
                if boundary[1] == Boundary::Periodic && ny % 2 == 1 && n > 1 {
                    continue;
                }
                let alpha = if boundary[0] == Boundary::Walls {
                    nx as f64 - 0.5
                } else {
                    nx as f64
                };
                let beta = if boundary[1] == Boundary::Walls {
                    (ny as f64 - 1.0) * SQRT3_2
                } else {
                    ny as f64 * SQRT3_2
                };
                (alpha, beta)
            }
            _ => {
                let f = |b: Boundary, k: usize| {
                    if b == Boundary::Walls {
                        k as f64 - 1.0
                    } else {
                        k as f64
                    }
                };
                (f(boundary[0], nx), f(boundary[1], ny))
            }
        };
        if alpha <= 0.0 || beta <= 0.0 {
            continue;
        }
        // (α a + cx)(β a + cy) = area, solved for the lattice spacing a (stable root).
        let qa = alpha * beta;
        let qb = alpha * cy + beta * cx;
        let qc = cx * cy - area;
        if qc >= 0.0 {
            continue;
        }
        let a = -2.0 * qc / (qb + (qb * qb - 4.0 * qa * qc).sqrt());
        let sides = [alpha * a + cx, beta * a + cy];
        let aspect = (sides[1] / sides[0]).ln().abs();
        if aspect > std::f64::consts::LN_2 {
            continue;
        }
        let key = (a >= 2.0 * radius, nx * ny - n, aspect, sides);
        let better = match &best {
            None => true,
            Some(b) => {
                (key.0 && !b.0) || (key.0 == b.0 && (key.1 < b.1 || (key.1 == b.1 && key.2 < b.2)))
            }
        };
        if better {
            best = Some(key);
        }
    }
    Ok(best.map_or(square, |b| b.3))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::system::first_overlap;

    #[test]
    fn hexagonal_start_reaches_0_89_in_a_periodic_box_and_0_85_between_walls() {
        for (b, phi) in [(Boundary::Periodic, 0.89), (Boundary::Walls, 0.85)] {
            let n = 1000;
            let size = box_for_area_fraction([b; 2], 1.0, n, phi, Placement::Hexagonal).unwrap();
            let d = Domain::new(size, [b; 2]);
            let p = lattice_positions(&d, 1.0, n, Placement::Hexagonal).unwrap();
            assert_eq!(p.len(), n);
            assert!(first_overlap(&d, 1.0, &p).is_none());
            let got = n as f64 * PI / d.area();
            assert!((got - phi).abs() < 1e-12, "{got}");
        }
    }

    #[test]
    fn square_lattice_fits_up_to_pi_over_4_and_refuses_more() {
        let size =
            box_for_area_fraction([Boundary::Periodic; 2], 1.0, 400, 0.78, Placement::Square)
                .unwrap();
        let d = Domain::new(size, [Boundary::Periodic; 2]);
        assert!(lattice_positions(&d, 1.0, 400, Placement::Square).is_ok());
        let size = box_for_area_fraction([Boundary::Periodic; 2], 1.0, 400, 0.8, Placement::Square)
            .unwrap();
        let d = Domain::new(size, [Boundary::Periodic; 2]);
        let e = lattice_positions(&d, 1.0, 400, Placement::Square).unwrap_err();
        assert!(e.to_string().contains("cannot fit 400 discs"), "{e}");
    }

    #[test]
    fn random_placement_is_reproducible_and_overlap_free() {
        let d = Domain::walls(30.0, 30.0);
        let a = random_positions(&d, 1.0, 50, &mut edmd_core::init::rng(3)).unwrap();
        let b = random_positions(&d, 1.0, 50, &mut edmd_core::init::rng(3)).unwrap();
        assert_eq!(a, b);
        assert!(first_overlap(&d, 1.0, &a).is_none());
        assert!(a
            .iter()
            .all(|p| p.x >= 1.0 && p.x <= 29.0 && p.y >= 1.0 && p.y <= 29.0));
    }
}
