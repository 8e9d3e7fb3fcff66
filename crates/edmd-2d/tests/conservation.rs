//! Conservation laws and exact bookkeeping identities over long runs.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

mod common;

use edmd_2d::{Boundary, Discs, Vec2};
use edmd_core::{
    CollisionRule, Constant, Elastic, EventHeap, EventKind, Model, Restitution, Simulation, Stop,
    Tally,
};

fn momentum<R: CollisionRule>(m: &Discs<R>) -> Vec2 {
    m.discs()
        .iter()
        .fold(Vec2::zeros(), |p, d| p + d.v * m.mass())
}

#[test]
fn elastic_discs_conserve_energy_to_1e_10_over_a_million_collisions_and_momentum_in_a_periodic_box()
{
    let s = common::system([Boundary::Periodic; 2], 400, 0.5, 1);
    let model = Discs::new(&s, Elastic).unwrap();
    let e0 = model.kinetic_energy();
    let p0 = momentum(&model);
    let mut sim = Simulation::new(model, EventHeap::new(), (), 0.0);
    sim.run(Stop::Collisions(1_000_000));
    assert!(sim.counts().collisions() >= 1_000_000);
    assert!(sim.counts().crossings > 0);
    let e1 = sim.model.kinetic_energy();
    assert!(((e1 - e0) / e0).abs() < 1e-10, "energy drifted {e0} → {e1}");
    let p1 = momentum(&sim.model);
    // p0 is zero to rounding; compare with the momentum scale N m v_rms.
    let scale = 400.0 * (2.0 * e0 / 400.0).sqrt();
    assert!((p1 - p0).norm() < 1e-10 * scale, "momentum {p0:?} → {p1:?}");
}

/// G(t) = Σ r_i · m v_i with walls (no periodic jumps).
fn virial_g<R: CollisionRule>(m: &Discs<R>) -> f64 {
    m.discs().iter().map(|d| d.r.dot(&d.v) * m.mass()).sum()
}

#[test]
fn virial_bookkeeping_identity_holds_to_1e_8_between_walls_for_inelastic_discs() {
    let s = common::system([Boundary::Walls; 2], 200, 0.4, 2);
    let rule = Constant {
        pair: Restitution::new("restitution", 0.95).unwrap(),
        wall: Restitution::new("wall_restitution", 0.9).unwrap(),
    };
    let model = Discs::new(&s, rule).unwrap();
    let g0 = virial_g(&model);
    let k0 = model.kinetic_energy();
    let mut sim = Simulation::new(model, EventHeap::new(), Tally::new(k0, 4), 0.0)
        .with_rebase_every(u64::MAX);
    sim.run(Stop::Collisions(50_000));
    sim.synchronise();
    let g1 = virial_g(&sim.model);
    let t = &sim.observer;
    let flight = 2.0 * t.kinetic_integral.value();
    let rhs = flight + t.pair_virial.value() + t.wall_virial.value();
    let scale = flight.abs() + t.pair_virial.value().abs() + t.wall_virial.value().abs();
    assert!(
        ((g1 - g0) - rhs).abs() < 1e-8 * scale,
        "G(t) − G(0) = {} but the sum is {rhs} (scale {scale})",
        g1 - g0
    );
    assert!(t.dissipated.value() > 0.0);
}

#[test]
fn no_two_discs_overlap_by_more_than_1e_9_diameters_at_area_fraction_0_8() {
    let s = common::system([Boundary::Periodic; 2], 256, 0.8, 3);
    let model = Discs::new(&s, Elastic).unwrap();
    let mut sim = Simulation::new(model, EventHeap::new(), (), 0.0);
    let sigma = 2.0;
    let limit = sigma * (1.0 - 1e-9);
    let mut pairs = 0u64;
    let mut worst = f64::INFINITY;
    while pairs < 300_000 {
        let e = sim
            .step(f64::INFINITY)
            .expect("a closed box always has events");
        if e.kind != EventKind::Pair {
            continue;
        }
        pairs += 1;
        let d = sim
            .model
            .separation(e.i as usize, e.j as usize, e.time)
            .norm();
        worst = worst.min(d);
        assert!(
            d >= limit,
            "pair ({}, {}) at {} overlaps: distance {d}",
            e.i,
            e.j,
            e.time
        );
        if pairs % 50_000 == 0 {
            let now = sim.now();
            let n = sim.model.len();
            for i in 0..n {
                for j in i + 1..n {
                    let d = sim.model.separation(i, j, now).norm();
                    assert!(d >= limit, "at t = {now} discs {i}, {j} overlap: {d}");
                }
            }
        }
    }
    assert!(worst < sigma * (1.0 + 1e-9), "contacts are at σ: {worst}");
}

#[test]
fn pressure_of_the_hard_disc_fluid_matches_kolafa_rottner_at_area_fraction_0_3() {
    // Kolafa & Rottner (2006): Z(0.3) = 2.06326. 400 discs, 4 × 10⁵ collisions after
    // 10⁵ of equilibration; the finite-size and statistical error is well under 2 %.
    let s = common::system([Boundary::Periodic; 2], 400, 0.3, 4);
    let model = Discs::new(&s, Elastic).unwrap();
    let mut sim = Simulation::new(model, EventHeap::new(), (), 0.0);
    sim.run(Stop::Collisions(100_000));
    // Bring the clocks to 0 on a new origin, or the new run would count the old time.
    sim.rebase();
    let k = sim.model.kinetic_energy();
    let mut sim = Simulation::new(sim.model, EventHeap::new(), Tally::new(k, 4), 0.0);
    sim.run(Stop::Collisions(400_000));
    let t = &sim.observer;
    let z = 1.0 + t.pair_virial.value() / (2.0 * t.elapsed.value() * t.mean_kinetic());
    assert!((z - 2.06326).abs() < 0.02 * 2.06326, "Z = {z}");
}
