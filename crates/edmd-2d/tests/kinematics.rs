//! Single collisions against hand-derived times and velocities.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

mod common;

use approx::assert_abs_diff_eq;
use common::discs_at;
use edmd_2d::{Discs, Domain, System, Vec2};
use edmd_core::{
    AllPairs, Constant, Elastic, Event, EventHeap, EventKind, EventRecord, Model, Restitution,
    Simulation, Stop,
};

fn first_event(s: &System) -> (Event, Discs<Elastic>) {
    let mut sim = Simulation::new(Discs::new(s, Elastic).unwrap(), EventHeap::new(), (), 0.0);
    loop {
        let e = sim.step(f64::INFINITY).expect("an event");
        if e.is_collision() {
            return (e, sim.model);
        }
    }
}

#[test]
fn head_on_pair_meets_when_the_gap_closes_and_exchanges_velocities() {
    let s = discs_at(
        Domain::walls(20.0, 10.0),
        &[[5.0, 5.0], [9.0, 5.0]],
        &[[1.0, 0.0], [-1.0, 0.0]],
    );
    let (e, m) = first_event(&s);
    assert_eq!((e.kind, e.i, e.j, e.time), (EventKind::Pair, 0, 1, 1.0));
    assert_eq!(m.discs()[0].v, Vec2::new(-1.0, 0.0));
    assert_eq!(m.discs()[1].v, Vec2::new(1.0, 0.0));
}

#[test]
fn glancing_pair_with_impact_parameter_one_radius_kicks_along_the_line_of_centres() {
    // j moves left with impact parameter 1 (σ = 2): contact at dx = √3, t = 4 − √3, normal
    // n = (√3/2, 1/2); i gets −(u·n) n ... = (−3/4, −√3/4), j keeps the rest.
    let s = discs_at(
        Domain::walls(30.0, 30.0),
        &[[10.0, 10.0], [14.0, 11.0]],
        &[[0.0, 0.0], [-1.0, 0.0]],
    );
    let (e, m) = first_event(&s);
    assert_eq!(e.kind, EventKind::Pair);
    assert_abs_diff_eq!(e.time, 4.0 - 3f64.sqrt(), epsilon = 1e-14);
    let r3 = 3f64.sqrt();
    assert_abs_diff_eq!(m.discs()[0].v.x, -0.75, epsilon = 1e-14);
    assert_abs_diff_eq!(m.discs()[0].v.y, -r3 / 4.0, epsilon = 1e-14);
    assert_abs_diff_eq!(m.discs()[1].v.x, -0.25, epsilon = 1e-14);
    assert_abs_diff_eq!(m.discs()[1].v.y, r3 / 4.0, epsilon = 1e-14);
}

#[test]
fn grazing_miss_just_outside_a_diameter_gives_no_pair_event() {
    let s = discs_at(
        Domain::walls(30.0, 30.0),
        &[[10.0, 10.0], [14.0, 12.000_000_1]],
        &[[0.0, 0.0], [-1.0, 0.0]],
    );
    let m = Discs::new(&s, Elastic).unwrap();
    let mut pairs = 0;
    m.predict_all(&mut |e: Event| pairs += usize::from(e.kind == EventKind::Pair));
    assert_eq!(pairs, 0);
}

#[test]
fn just_touching_pair_meets_tangentially_and_exchanges_no_momentum() {
    // Impact parameter exactly σ: b² = a c, the double root t = c / (−b) = 16 / 4.
    let s = discs_at(
        Domain::walls(30.0, 30.0),
        &[[10.0, 10.0], [14.0, 12.0]],
        &[[0.0, 0.0], [-1.0, 0.0]],
    );
    let (e, m) = first_event(&s);
    assert_eq!((e.kind, e.time), (EventKind::Pair, 4.0));
    assert_eq!(m.discs()[0].v, Vec2::new(0.0, 0.0));
    assert_eq!(m.discs()[1].v, Vec2::new(-1.0, 0.0));
}

#[test]
fn pair_at_exact_contact_that_recedes_produces_no_event() {
    let s = discs_at(
        Domain::walls(30.0, 30.0),
        &[[5.0, 5.0], [7.0, 5.0]],
        &[[-1.0, 0.0], [1.0, 0.0]],
    );
    let m = Discs::new(&s, Elastic).unwrap();
    let mut pairs = 0;
    m.predict(0, &mut |e: Event| {
        pairs += usize::from(e.kind == EventKind::Pair)
    });
    m.predict_all(&mut |e: Event| pairs += usize::from(e.kind == EventKind::Pair));
    assert_eq!(pairs, 0);
}

#[test]
fn pair_overlapped_by_round_off_and_approaching_collides_at_once() {
    let s = discs_at(
        Domain::walls(30.0, 30.0),
        &[[5.0, 5.0], [7.0 - 1e-12, 5.0]],
        &[[1.0, 0.0], [-1.0, 0.0]],
    );
    let (e, m) = first_event(&s);
    assert_eq!((e.kind, e.time), (EventKind::Pair, 0.0));
    assert_eq!(m.discs()[0].v, Vec2::new(-1.0, 0.0));
}

#[test]
fn wall_collision_reverses_the_normal_velocity_times_the_wall_restitution() {
    let s = discs_at(Domain::walls(10.0, 10.0), &[[5.0, 5.0]], &[[-2.0, 1.0]]);
    let (e, m) = first_event(&s);
    assert_eq!((e.kind, e.j, e.time), (EventKind::Wall, 0, 2.0));
    assert_eq!(m.discs()[0].v, Vec2::new(2.0, 1.0));
    let rule = Constant {
        pair: Restitution::ELASTIC,
        wall: Restitution::new("wall_restitution", 0.5).unwrap(),
    };
    let mut sim = Simulation::new(Discs::new(&s, rule).unwrap(), EventHeap::new(), (), 0.0);
    sim.run(Stop::Collisions(2));
    // Left wall at t = 2, then top wall (y from 7 to 9 at speed 1) at t = 4.
    assert_eq!(sim.now(), 4.0);
    assert_eq!(sim.model.discs()[0].v, Vec2::new(1.0, -0.5));
}

#[test]
fn disc_heading_into_a_corner_hits_both_walls_at_the_same_time_lower_wall_number_first() {
    let s = discs_at(Domain::walls(10.0, 10.0), &[[5.0, 5.0]], &[[1.0, 1.0]]);
    let mut rec = Simulation::new(
        Discs::new(&s, Elastic).unwrap(),
        EventHeap::new(),
        EventRecord::default(),
        0.0,
    );
    rec.run(Stop::Collisions(2));
    assert_eq!(
        rec.observer.events,
        vec![(4.0, false, 0, 1), (4.0, false, 0, 3)]
    );
    assert_eq!(rec.model.discs()[0].v, Vec2::new(-1.0, -1.0));
}

#[test]
fn periodic_wrap_moves_the_centre_to_the_opposite_edge_at_the_exact_time() {
    let s = discs_at(Domain::periodic(10.0, 10.0), &[[9.0, 5.0]], &[[0.5, 0.25]]);
    let mut sim = Simulation::new(Discs::new(&s, Elastic).unwrap(), EventHeap::new(), (), 0.0);
    let mut wraps = Vec::new();
    while let Some(e) = sim.step(4.5) {
        if e.kind == EventKind::Crossing && e.j >= 4 {
            wraps.push((e.time, sim.model.discs()[0].r));
        }
    }
    assert_eq!(wraps[0], (2.0, Vec2::new(0.0, 5.5)));
    assert_eq!(
        sim.model.discs()[0].count,
        1,
        "a wrap changes the stored state"
    );
}

#[test]
fn pair_across_the_periodic_edge_collides_through_the_image() {
    // Image distance 3, gap 1, closing at 2: contact at t = 0.5 before either wraps.
    let s = discs_at(
        Domain::periodic(10.0, 10.0),
        &[[1.5, 5.0], [8.5, 5.0]],
        &[[-1.0, 0.0], [1.0, 0.0]],
    );
    for heap in [true, false] {
        let m = Discs::new(&s, Elastic).unwrap();
        let mut rec = EventRecord::default();
        if heap {
            let mut sim = Simulation::new(m, EventHeap::new(), rec, 0.0);
            sim.run(Stop::Collisions(1));
            rec = sim.observer;
            assert_eq!(sim.model.discs()[0].v, Vec2::new(1.0, 0.0));
        } else {
            let mut sim = Simulation::new(m, AllPairs, rec, 0.0);
            sim.run(Stop::Collisions(1));
            rec = sim.observer;
        }
        assert_eq!(rec.events, vec![(0.5, true, 0, 1)]);
    }
}

#[test]
fn cell_crossing_keeps_the_counter_and_a_second_crossing_event_of_the_same_face_is_stale() {
    let s = discs_at(Domain::walls(40.0, 40.0), &[[3.0, 3.0]], &[[1.0, 0.0]]);
    let mut sim = Simulation::new(Discs::new(&s, Elastic).unwrap(), EventHeap::new(), (), 0.0);
    let e = sim.step(f64::INFINITY).unwrap();
    assert_eq!(e.kind, EventKind::Crossing);
    assert!(e.j < 4);
    assert_eq!(sim.model.discs()[0].count, 0);
    assert_eq!(
        sim.model.discs()[0].t,
        0.0,
        "a crossing does not advance the disc"
    );
    assert!(!sim.model.is_current(&e), "its serial moved on");
}
