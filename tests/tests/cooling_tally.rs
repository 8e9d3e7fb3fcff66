//! A gas cooled by many orders of magnitude keeps an exact kinetic-energy tally.
#![allow(clippy::unwrap_used)] // tests fail loudly by design

use edmd_core::{
    Constant, EarliestEventQueue, Limits, Model, Restitution, Simulation, Stop, Tally,
};

#[test]
fn tally_energy_follows_a_gas_cooled_by_twenty_decades() {
    // A small, dilute inelastic disc gas (e = 0.8): T falls like exp(−0.18 τ); adding up the
    // collisions' energy changes alone would leave only round-off of the initial energy. (It
    // cannot cool below the kinetic energy of the centre of mass, P²/2M ~ 10⁻³² for a momentum
    // that is zero up to rounding: 8000 collisions stay well above that.)
    let p = edmd_2d::Scene::parse(
        r#"{"dimension": 2, "box": {"size": [20, 20], "x": "periodic", "y": "periodic"},
            "radius": 0.5, "restitution": 0.8,
            "generate": {"count": 50, "positions": "random", "velocities": {"maxwell": {"temperature": 1}}},
            "seed": 4, "stop": {"collisions": 1}}"#,
    )
    .unwrap()
    .prepare()
    .unwrap();
    let e = Restitution::new("e", 0.8).unwrap();
    let discs = p.discs(Constant { pair: e, wall: e }).unwrap();
    let k0 = discs.kinetic_energy();
    let tally = Tally::new(k0, 4);
    let mut sim =
        Simulation::new(discs, EarliestEventQueue::new(), tally, 0.0).with_limits(Limits {
            max_collisions: 8_000,
            detect_collapse: false,
            ..Default::default()
        });
    sim.run(Stop::Collisions(8_000));
    let k = sim.model.kinetic_energy();
    assert!(k < 1e-20 * k0, "cooled only to {k}");
    let t = sim.observer.kinetic;
    assert!(((t - k) / k).abs() < 1e-6, "tally {t} vs exact {k}");
}
