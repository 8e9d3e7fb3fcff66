//! Discs on a line in 2D are rods in 1D: two engines, two root finders (a quadratic and a
//! division), one physics.
#![allow(clippy::unwrap_used)] // tests fail loudly by design

use edmd_1d::{Chain, End, Ends};
use edmd_2d::{Discs, Domain, System, Vec2};
use edmd_core::{EarliestEventQueue, Elastic, EventRecord, Simulation, Stop};
use rand::Rng as _;

#[test]
fn discs_moving_along_one_line_reproduce_the_rod_chain_event_by_event() {
    // Generic (seeded random) data: no two independent collisions coincide in time, so the
    // order of events is fixed by the physics, not by rounding.
    let mut rng = edmd_core::init::rng(42);
    let x: Vec<f64> = (0..9)
        .map(|k| 1.0 + 2.1 * k as f64 + 0.5 * rng.random::<f64>())
        .collect();
    let v: Vec<f64> = (0..9).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect();
    let chain = Chain::new(
        &x,
        &v,
        0.5,
        1.0,
        20.0,
        Ends::Line {
            left: End::Wall,
            right: End::Wall,
        },
        Elastic,
    );
    let system = System {
        domain: Domain::walls(20.0, 10.0),
        radius: 0.5,
        mass: 1.0,
        positions: x.iter().map(|&x| Vec2::new(x, 5.0)).collect(),
        velocities: v.iter().map(|&v| Vec2::new(v, 0.0)).collect(),
    };
    let mut a = Simulation::new(
        chain,
        EarliestEventQueue::new(),
        EventRecord::default(),
        0.0,
    );
    let mut b = Simulation::new(
        Discs::new(&system, Elastic).unwrap(),
        EarliestEventQueue::new(),
        EventRecord::default(),
        0.0,
    );
    a.run(Stop::Collisions(5000));
    b.run(Stop::Collisions(5000));
    let (ea, eb) = (&a.observer.events, &b.observer.events);
    assert_eq!(ea.len(), eb.len());
    for (k, (p, q)) in ea.iter().zip(eb).enumerate() {
        assert_eq!((p.1, p.2, p.3), (q.1, q.2, q.3), "event {k}");
        assert!(
            (p.0 - q.0).abs() <= 1e-9 * p.0.abs().max(1.0),
            "event {k}: {} vs {}",
            p.0,
            q.0
        );
    }
    let va = a.model.velocities();
    for (i, d) in b.model.discs().iter().enumerate() {
        assert_eq!(d.v.y, 0.0);
        assert!((d.v.x - va[i]).abs() < 1e-12);
    }
}
