//! Physics of the 1D engine against exact results.
#![allow(clippy::unwrap_used)] // tests fail loudly by design

mod common;

use common::{constant, OPEN, WALLS, WALL_OPEN};
use edmd_1d::{Chain, Scene};
use edmd_core::{
    AllPairs, CalendarQueue, Constant, EarliestEventQueue, Elastic, Event, EventHeap, EventRecord,
    LadderQueue, Model, Scheduler, Simulation, Stop,
};

#[test]
fn two_beads_meet_at_the_hand_derived_time_with_restitution_half() {
    // Centres 0 and 3, radius 0.5: surface gap 2 closing at 2, contact at t = 1.
    let chain = Chain::new(
        &[0.0, 3.0],
        &[1.0, -1.0],
        0.5,
        1.0,
        10.0,
        OPEN,
        constant(0.5, 1.0),
    );
    let mut sim = Simulation::new(chain, EventHeap::new(), EventRecord::default(), 0.0);
    assert_eq!(sim.run(Stop::Quiescent), edmd_core::Status::Completed);
    assert_eq!(sim.observer.events, vec![(1.0, true, 0, 1)]);
    // v_i' = ((1-e) v_i + (1+e) v_j)/2 = -0.5, v_j' = +0.5: energy 1 -> 1/4.
    assert_eq!(sim.model.velocities(), vec![-0.5, 0.5]);
    assert_eq!(sim.model.positions_at(1.0), vec![1.0, 2.0]);
    assert_eq!(sim.model.kinetic_energy(), 0.25);
}

#[test]
fn bead_reflects_from_a_wall_with_wall_restitution() {
    // Contact when the centre reaches the radius: (2 - 0.5)/3 = 0.5; then v = +1.5.
    let chain = Chain::new(&[2.0], &[-3.0], 0.5, 1.0, 10.0, WALLS, constant(1.0, 0.5));
    let mut sim = Simulation::new(chain, EventHeap::new(), EventRecord::default(), 0.0);
    sim.run(Stop::Time(1.0));
    assert_eq!(sim.observer.events, vec![(0.5, false, 0, 0)]);
    assert_eq!(sim.model.velocities(), vec![1.5]);
    assert_eq!(sim.model.positions_at(sim.now()), vec![1.25]);
    assert_eq!(sim.time(), 1.0);
}

#[test]
fn an_overtaken_prediction_is_recognised_as_stale() {
    // Bead 1 (v = 1) is predicted to hit bead 2 (at rest, 9 away) at t = 9, but bead 0 (v = 10)
    // catches it first at t = 1/9 and the exchange makes bead 1 hit bead 2 at t = 1. The t = 9
    // event is still in the heap; only the counters can tell it is stale.
    let chain = Chain::new(
        &[0.0, 1.0, 10.0],
        &[10.0, 1.0, 0.0],
        0.0,
        1.0,
        20.0,
        OPEN,
        Elastic,
    );
    let mut sim = Simulation::new(chain, EventHeap::new(), EventRecord::default(), 0.0);
    assert!(Scheduler::<Chain<Elastic>>::pending(&sim.scheduler) >= 2);
    sim.run(Stop::Time(20.0));
    let t1 = 1.0 / 9.0;
    let x1 = 1.0 + t1; // bead 1 at the first contact, then moving at 10
    let t2 = t1 + (10.0 - x1) / 10.0;
    // Bead 0 (now at 1) then reaches bead 1, at rest at x = 10 since t2, at t = 9: the pair
    // (1, 2) predicted for t = 9 must not happen, (0, 1) does.
    let t3 = t1 + (10.0 - 10.0 * t1) / 1.0;
    assert_eq!(
        sim.observer.events,
        vec![(t1, true, 0, 1), (t2, true, 1, 2), (t3, true, 0, 1)]
    );
    assert_eq!(sim.model.velocities(), vec![0.0, 1.0, 10.0]);
}

fn scene(text: &str) -> edmd_1d::scene::Prepared {
    Scene::parse(text).unwrap().prepare().unwrap()
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

#[test]
fn elastic_chain_in_a_box_keeps_its_speed_multiset_and_energy_over_a_million_collisions() {
    let p = scene(
        r#"{"dimension": 1, "box": {"length": 20.0}, "radius": 0.1,
            "generate": {"count": 50, "positions": "random", "velocities": {"maxwell": {"temperature": 1.0}}},
            "seed": 11, "stop": {"collisions": 1000000}}"#,
    );
    let chain = p.chain(Elastic);
    let speeds0 = sorted(chain.velocities().iter().map(|v| v.abs()).collect());
    let e0 = chain.kinetic_energy();
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    sim.run(p.stop());
    assert_eq!(sim.counts().collisions(), 1_000_000);
    let speeds1 = sorted(sim.model.velocities().iter().map(|v| v.abs()).collect());
    assert_eq!(
        speeds0, speeds1,
        "speed multiset must be invariant to the last bit"
    );
    let e1 = sim.model.kinetic_energy();
    assert!(((e1 - e0) / e0).abs() < 1e-12, "energy {e0} -> {e1}");
}

#[test]
fn elastic_ring_conserves_momentum_and_the_velocity_multiset() {
    let p = scene(
        r#"{"dimension": 1, "box": {"length": 30.0, "periodic": true}, "radius": 0.2,
            "generate": {"count": 40, "positions": "random", "velocities": {"maxwell": {"temperature": 2.0, "zero_momentum": false}}},
            "seed": 5, "stop": {"collisions": 200000}}"#,
    );
    let chain = p.chain(Elastic);
    let v0 = chain.velocities();
    let p0: f64 = v0.iter().sum();
    let scale: f64 = v0.iter().map(|v| v.abs()).sum();
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    sim.run(p.stop());
    let v1 = sim.model.velocities();
    assert_eq!(sorted(v0), sorted(v1.clone()));
    let p1: f64 = v1.iter().sum();
    assert!((p1 - p0).abs() <= 1e-12 * scale, "momentum {p0} -> {p1}");
    // The ring never lets beads pass: order is preserved in unwrapped coordinates.
    let x = sim.model.positions_at(sim.now());
    assert!(x.windows(2).all(|w| w[1] - w[0] >= 0.4 - 1e-9));
    assert!(x[x.len() - 1] - x[0] <= 30.0 - 0.4 + 1e-9);
}

/// A scene of `count` beads at random positions with Maxwell velocities (T = 1) on a line of
/// `length` with the given `ends` (scene-file JSON).
fn random_chain(
    ends: &str,
    length: f64,
    radius: f64,
    count: usize,
    seed: u64,
) -> edmd_1d::scene::Prepared {
    scene(&format!(
        r#"{{"dimension": 1, "box": {{"length": {length:?}, {ends}}}, "radius": {radius:?},
            "generate": {{"count": {count}, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
            "seed": {seed}, "stop": {{"collisions": 3000}}}}"#
    ))
}

/// Collisions as [`EventRecord`] keeps them: time, whether a pair, the two particles.
type Log = Vec<(f64, bool, usize, usize)>;

fn sequence<S: Scheduler<Chain<Constant>>>(p: &edmd_1d::scene::Prepared, s: S, e: f64) -> Log {
    let mut sim = Simulation::new(p.chain(constant(e, e)), s, EventRecord::default(), 0.0);
    sim.run(Stop::Collisions(3000));
    sim.observer.events
}

#[test]
fn priority_queues_and_all_pairs_scan_give_identical_event_sequences() {
    for (seed, ends, e) in [
        (1, r#""left": "wall", "right": "wall""#, 1.0),
        (2, r#""left": "wall", "right": "open""#, 0.95),
        (3, r#""periodic": true"#, 1.0),
        (4, r#""periodic": true"#, 0.97),
        (5, r#""left": "open", "right": "wall""#, 1.0),
    ] {
        let p = random_chain(ends, 25.0, 0.15, 30, seed);
        let a = sequence(&p, EventHeap::new(), e);
        let b = sequence(&p, AllPairs, e);
        let c = sequence(&p, EarliestEventQueue::new(), e);
        let d = sequence(&p, CalendarQueue::new(), e);
        assert_eq!(d, b, "seed {seed}: calendar queue vs all-pairs");
        let l = sequence(&p, LadderQueue::new(), e);
        assert_eq!(l, b, "seed {seed}: ladder queue vs all-pairs");
        assert!(a.len() > 100, "seed {seed}: only {} events", a.len());
        assert_eq!(a, b, "seed {seed}: heap vs all-pairs");
        assert_eq!(c, b, "seed {seed}: earliest-event queue vs all-pairs");
    }
}

/// 300 point beads at unit gaps, all at −1 towards a wall at 0, the far end open: the
/// collisions come in waves of exactly simultaneous events (the beads' velocities pass through
/// each other, so bead k's reflected path meets bead j's at t = (j + k)/2: every pair with the
/// same j + k at one instant), N(N+1)/2 in all, and every bead leaves at +1. Each wave lands
/// in one bucket of the calendar and of the ladder whatever their widths, and their current
/// buckets' heaps must hand the wave out in the exact tie order: the heap's sequence, bit for
/// bit.
#[test]
fn waves_of_simultaneous_collisions_leave_in_the_same_order_under_every_queue() {
    fn cascade<S: Scheduler<Chain<Elastic>>>(s: S) -> (Log, Vec<f64>) {
        let x: Vec<f64> = (1..=300).map(f64::from).collect();
        let chain = Chain::new(&x, &[-1.0; 300], 0.0, 1.0, 600.0, WALL_OPEN, Elastic);
        let mut sim = Simulation::new(chain, s, EventRecord::default(), 0.0);
        sim.run(Stop::Quiescent);
        (sim.observer.events, sim.model.velocities())
    }
    let heap = cascade(EventHeap::new());
    assert_eq!(heap.0.len(), 300 * 301 / 2);
    assert!(heap.1.iter().all(|&u| u == 1.0));
    let mut wave = std::collections::HashMap::new();
    for e in &heap.0 {
        *wave.entry(e.0.to_bits()).or_insert(0) += 1;
    }
    // The widest wave, at t = 301/2: the pairs (k, 301 − k), k = 1 … 150.
    assert_eq!(wave.values().max(), Some(&150));
    assert_eq!(cascade(CalendarQueue::new()), heap);
    assert_eq!(cascade(LadderQueue::new()), heap);
    assert_eq!(cascade(EarliestEventQueue::new()), heap);
}

/// `Chain::earliest` answers an inner bead from its two contact times alone; it must be the
/// minimum of everything `predict` reports, ties included, for every bead of walled, open and
/// periodic chains, fresh and after collisions have moved their clocks apart.
#[test]
fn a_beads_earliest_event_is_the_minimum_of_its_predictions() {
    let check = |chain: &Chain<Constant>, what: &str| {
        for i in 0..chain.len() {
            let key = |e: Event| (e.time.to_bits(), e.i, e.j, e.kind, e.count_i, e.count_j);
            assert_eq!(
                key(chain.earliest(i)),
                key(edmd_core::model::earliest_predicted(chain, i)),
                "{what}: bead {i}"
            );
        }
    };
    // Bead 1 meets both neighbours at t = 2 exactly: the tie goes to the pair (0, 1).
    let tie = Chain::new(
        &[0.0, 2.0, 4.0, 6.0],
        &[1.0, 0.0, -1.0, 0.0],
        0.0,
        1.0,
        8.0,
        WALLS,
        constant(1.0, 1.0),
    );
    assert_eq!((tie.earliest(1).i, tie.earliest(1).j), (0, 1));
    check(&tie, "tie");
    for (seed, ends) in [
        (11, r#""left": "wall", "right": "wall""#),
        (12, r#""left": "open", "right": "wall""#),
        (13, r#""periodic": true"#),
    ] {
        let p = random_chain(ends, 30.0, 0.2, 40, seed);
        check(&p.chain(constant(0.9, 1.0)), &format!("seed {seed}, fresh"));
        let mut sim = Simulation::new(
            p.chain(constant(0.9, 1.0)),
            EarliestEventQueue::new(),
            (),
            0.0,
        );
        sim.run(Stop::Collisions(500));
        check(&sim.model, &format!("seed {seed}, after 500 collisions"));
    }
}

/// After an elastic pair collision `Chain::earliest_after` asks each bead only its other
/// neighbour (the exchange leaves the pair separating exactly): both beads' answers must be
/// their `earliest` events, to the bit, at the ends of walled and open lines, across a ring's
/// seam, on rings of two and three beads, and for beads that start in contact (collisions at
/// one instant). The elastic rule and a constant one with e = 1 both take the short path.
#[test]
fn an_elastic_pairs_entries_after_their_collision_are_their_earliest_events() {
    fn follow<R: edmd_core::CollisionRule>(chain: Chain<R>, what: &str) {
        let key = |e: Event| (e.time.to_bits(), e.i, e.j, e.kind, e.count_i, e.count_j);
        let mut sim = Simulation::new(chain, EarliestEventQueue::new(), (), 0.0);
        let mut pairs = 0;
        for _ in 0..600 {
            let Some(ev) = sim.step(f64::INFINITY) else {
                break;
            };
            if ev.kind != edmd_core::EventKind::Pair {
                continue;
            }
            pairs += 1;
            let (i, j) = (ev.i as usize, ev.j as usize);
            for (p, partner) in [(i, j), (j, i)] {
                assert_eq!(
                    key(sim.model.earliest_after(p, partner)),
                    key(sim.model.earliest(p)),
                    "{what}: bead {p} after its collision with {partner} at {}",
                    ev.time
                );
            }
        }
        assert!(pairs > 20, "{what}: only {pairs} pair collisions");
    }
    for (seed, ends, n) in [
        (21, r#""left": "wall", "right": "wall""#, 40),
        (22, r#""left": "open", "right": "wall""#, 40),
        (23, r#""periodic": true"#, 40),
        (24, r#""periodic": true"#, 3),
        (25, r#""periodic": true"#, 2),
        (26, r#""left": "wall", "right": "wall""#, 2),
    ] {
        let p = random_chain(ends, 30.0, 0.2, n, seed);
        follow(p.chain(Elastic), &format!("seed {seed}, elastic"));
        follow(p.chain(constant(1.0, 1.0)), &format!("seed {seed}, e = 1"));
    }
    // A column in contact driven into a wall: every collision of the cascade at one instant.
    let column = Chain::new(
        &[1.0, 2.0, 3.0, 4.0, 5.0],
        &[0.0, 0.0, 0.0, 0.0, -1.0],
        0.5,
        1.0,
        8.0,
        WALLS,
        Elastic,
    );
    follow(column, "column in contact");
}

/// From 2·10⁴ beads up the calendar queue tells the chain its next events and the chain
/// prefetches the beads they will read (`Model::look_ahead`): a hint, which must change no
/// event, at the ends of a walled line and across the seam of a ring alike.
#[test]
fn the_calendar_and_ladder_look_ahead_of_a_long_chain_keeps_the_sequence() {
    for (seed, ends) in [
        (6, r#""left": "wall", "right": "wall""#),
        (7, r#""periodic": true"#),
    ] {
        let p = random_chain(ends, 8000.0, 0.15, 20_000, seed);
        assert!(p.chain(constant(1.0, 1.0)).look_ahead() > 0);
        let c = sequence(&p, EarliestEventQueue::new(), 1.0);
        let d = sequence(&p, CalendarQueue::new(), 1.0);
        assert_eq!(c.len(), 3000, "seed {seed}");
        assert_eq!(d, c, "seed {seed}: calendar queue vs earliest-event queue");
        let l = sequence(&p, LadderQueue::new(), 1.0);
        assert_eq!(l, c, "seed {seed}: ladder queue vs earliest-event queue");
    }
}

#[test]
fn beads_starting_in_contact_resolve_in_the_documented_order() {
    // Newton's cradle: three touching point beads, the first moving. Simultaneous contacts are
    // carried out by (time, i, kind, j): (0,1) then (1,2), and the velocity passes through.
    let chain = Chain::new(
        &[1.0, 1.0, 1.0],
        &[1.0, 0.0, 0.0],
        0.0,
        1.0,
        5.0,
        OPEN,
        Elastic,
    );
    let mut sim = Simulation::new(chain, EventHeap::new(), EventRecord::default(), 0.0);
    sim.run(Stop::Quiescent);
    assert_eq!(
        sim.observer.events,
        vec![(0.0, true, 0, 1), (0.0, true, 1, 2)]
    );
    assert_eq!(sim.model.velocities(), vec![0.0, 0.0, 1.0]);
}

#[test]
fn time_origin_moves_without_changing_physics_invariants() {
    // Rebasing every 1000 events: the speed multiset still holds exactly and time adds up.
    let p = scene(
        r#"{"dimension": 1, "box": {"length": 10.0}, "radius": 0.05,
            "generate": {"count": 10, "positions": "random", "velocities": {"maxwell": {"temperature": 1.0}}},
            "seed": 3, "stop": {"time": 5000.0}}"#,
    );
    let chain = p.chain(Elastic);
    let s0 = sorted(chain.velocities().iter().map(|v| v.abs()).collect());
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0).with_rebase_every(1000);
    sim.run(Stop::Time(5000.0));
    assert_eq!(sim.time(), 5000.0);
    assert!(sim.now() < 5000.0, "origin moved");
    assert_eq!(
        s0,
        sorted(sim.model.velocities().iter().map(|v| v.abs()).collect())
    );
}
