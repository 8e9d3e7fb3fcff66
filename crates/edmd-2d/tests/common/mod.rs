//! Shared builders for the integration tests.
#![allow(dead_code)]
#![allow(clippy::unwrap_used)] // tests fail loudly by design

use edmd_2d::generate::{box_for_area_fraction, lattice_positions, random_positions, Placement};
use edmd_2d::{Boundary, Domain, System, Vec2};

/// `n` discs of radius 1 at random (dilute) or on a hexagonal lattice (dense) at area fraction
/// `phi`, Maxwell–Boltzmann velocities at T = 1, all from `seed`.
pub fn system(boundary: [Boundary; 2], n: usize, phi: f64, seed: u64) -> System {
    let kind = if phi <= 0.4 {
        Placement::Random
    } else {
        Placement::Hexagonal
    };
    let size = box_for_area_fraction(boundary, 1.0, n, phi, kind).unwrap();
    let domain = Domain::new(size, boundary);
    let mut rng = edmd_core::init::rng(seed);
    let positions = match kind {
        Placement::Random => random_positions(&domain, 1.0, n, &mut rng).unwrap(),
        _ => lattice_positions(&domain, 1.0, n, kind).unwrap(),
    };
    let velocities = edmd_core::init::maxwell_boltzmann(&mut rng, n, 1.0, 1.0, true);
    System {
        domain,
        radius: 1.0,
        mass: 1.0,
        positions,
        velocities,
    }
}

/// Discs of radius 1 and mass 1 at the positions `r` with velocities `v`.
pub fn discs_at(domain: Domain, r: &[[f64; 2]], v: &[[f64; 2]]) -> System {
    System {
        domain,
        radius: 1.0,
        mass: 1.0,
        positions: r.iter().map(|p| Vec2::new(p[0], p[1])).collect(),
        velocities: v.iter().map(|p| Vec2::new(p[0], p[1])).collect(),
    }
}
