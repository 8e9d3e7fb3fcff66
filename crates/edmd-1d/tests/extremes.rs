//! Extreme inputs for the 1D engine: beads in contact, perfectly plastic collisions, speeds
//! across many orders of magnitude, long runs, huge absolute times and inelastic collapse. Each
//! test is documented in `docs/numerics.md`: what happens and why.

mod common;

use common::{constant, OPEN, WALLS, WALL_OPEN};
use edmd_1d::{Chain, Scene};
use edmd_core::{
    AllPairs, CollisionRule, Elastic, EventHeap, EventRecord, Limits, Model, Restitution,
    Scheduler, Simulation, Status, Stop, Tally, TcModel,
};

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

fn speeds(v: &[f64]) -> Vec<f64> {
    sorted(v.iter().map(|x| x.abs()).collect())
}

type Log = Vec<(f64, bool, usize, usize)>;

/// Runs `chain` to `stop` with scheduler `s`, recording every collision.
fn record<R: CollisionRule, S: Scheduler<Chain<R>>>(
    chain: Chain<R>,
    s: S,
    stop: Stop,
) -> (Status, Log, Vec<f64>) {
    let mut sim = Simulation::new(chain, s, EventRecord::default(), 0.0);
    let status = sim.run(stop);
    (status, sim.observer.events, sim.model.velocities())
}

/// A column of `n` rods of radius 0.5 in contact, the first touching the wall, all at −1.
fn column_in_contact<R: CollisionRule>(n: usize, rule: R) -> Chain<R> {
    let x: Vec<f64> = (0..n).map(|k| 0.5 + k as f64).collect();
    Chain::new(
        &x,
        &vec![-1.0; n],
        0.5,
        1.0,
        n as f64 + 10.0,
        WALL_OPEN,
        rule,
    )
}

// --- Beads starting in contact -------------------------------------------------------------

#[test]
fn beads_in_contact_resolve_simultaneous_events_sharing_a_bead_in_tie_order() {
    // Rods at 1, 2, 3 (radius 1/2: all touching), velocities 1, 0, -1. Both contacts are due at
    // t = 0 and share bead 1; (time, i, kind, j) orders (0,1) first, which makes (1,2) approach
    // faster, then (0,1) once more. Exchanges of equal masses: the result is exact.
    let chain = Chain::new(
        &[1.0, 2.0, 3.0],
        &[1.0, 0.0, -1.0],
        0.5,
        1.0,
        10.0,
        OPEN,
        Elastic,
    );
    let (status, log, v) = record(chain, EventHeap::new(), Stop::Quiescent);
    assert_eq!(status, Status::Completed);
    assert_eq!(
        log,
        vec![(0.0, true, 0, 1), (0.0, true, 1, 2), (0.0, true, 0, 1)]
    );
    assert_eq!(v, vec![-1.0, 0.0, 1.0]);
}

#[test]
fn inelastic_column_in_contact_gives_the_same_events_for_every_scheduler_and_every_run() {
    // Ten rods in contact, the first touching the wall, e = 0.8: 184 collisions all at t = 0.
    let run = || {
        record(
            column_in_contact(10, constant(0.8, 1.0)),
            EventHeap::new(),
            Stop::Quiescent,
        )
    };
    let (status, log, v) = run();
    assert_eq!(status, Status::Completed);
    assert_eq!(log.len(), 184);
    assert!(log.iter().all(|ev| ev.0 == 0.0));
    assert_eq!(run(), (status.clone(), log.clone(), v.clone()));
    let all = record(
        column_in_contact(10, constant(0.8, 1.0)),
        AllPairs,
        Stop::Quiescent,
    );
    assert_eq!(all, (status, log, v));
}

#[test]
fn elastic_column_of_100_beads_in_contact_is_not_mistaken_for_a_collapse() {
    // N(N+1)/2 = 5050 collisions at one instant, more than a detector window of 1024: the
    // detector must not call this a collapse (it did before the zero-span limit became
    // N(N+1)/2 + N). Every velocity passes through: all beads leave at +1 exactly.
    let (status, log, v) = record(
        column_in_contact(100, Elastic),
        EventHeap::new(),
        Stop::Quiescent,
    );
    assert_eq!(status, Status::Completed);
    assert_eq!(log.len(), 5050);
    assert!(v.iter().all(|&x| x == 1.0), "{v:?}");
}

#[test]
fn a_box_packed_solid_stops_with_status_collapse_instead_of_hanging() {
    // Three rods exactly filling the box: every event is at t = 0 and time can never advance.
    let chain = Chain::new(
        &[0.5, 1.5, 2.5],
        &[1.0, 0.0, 0.0],
        0.5,
        1.0,
        3.0,
        WALLS,
        Elastic,
    );
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    let status = sim.run(Stop::Time(1.0));
    let Status::Collapse(info) = status else {
        panic!("expected a collapse, got {status:?}");
    };
    assert_eq!(info.time, 0.0);
    assert_eq!(info.span, 0.0);
    assert!(sim.counts().collisions() <= 2048);
    // An elastic model's detector records only the last events of each window: the report
    // still names the rods that were colliding there, all three.
    let mut named = info.particles.clone();
    named.sort_unstable();
    assert_eq!(named, [0, 1, 2], "{info:?}");
}

#[test]
fn only_a_rule_that_can_lose_energy_makes_the_chain_dissipative() {
    // The event loop keeps the collapse detector's per-particle record only for dissipative
    // models: an elastic chain (by type or with e = e_w = 1) must say it cannot collapse, any
    // e < 1 or e_w < 1 must say it can.
    assert!(!column_in_contact(3, Elastic).dissipative());
    assert!(!column_in_contact(3, constant(1.0, 1.0)).dissipative());
    assert!(column_in_contact(3, constant(0.99, 1.0)).dissipative());
    assert!(column_in_contact(3, constant(1.0, 0.5)).dissipative());
}

// --- Perfectly plastic and nearly plastic collisions --------------------------------------

#[test]
fn perfectly_plastic_pair_sticks_and_a_plastic_triple_ends_with_one_common_velocity() {
    let (status, log, v) = record(
        Chain::new(
            &[0.0, 2.0],
            &[1.0, -1.0],
            0.0,
            1.0,
            5.0,
            OPEN,
            constant(0.0, 1.0),
        ),
        EventHeap::new(),
        Stop::Quiescent,
    );
    assert_eq!((status, log.len()), (Status::Completed, 1));
    assert_eq!(v, vec![0.0, 0.0]);
    // 0 sticks to 1, the pair hits 2; then a cascade at one instant (the stuck pair has zero
    // gap) ends when all three have one velocity: 1/3 to rounding, momentum 1 to rounding.
    let (status, log, v) = record(
        Chain::new(
            &[0.0, 1.0, 2.0],
            &[1.0, 0.0, 0.0],
            0.0,
            1.0,
            5.0,
            OPEN,
            constant(0.0, 1.0),
        ),
        EventHeap::new(),
        Stop::Quiescent,
    );
    assert_eq!(status, Status::Completed);
    assert!(log.len() < 100, "{} events", log.len());
    assert!(v.iter().all(|&x| x == v[0]), "{v:?}");
    assert!((v[0] - 1.0 / 3.0).abs() <= 4.0 * f64::EPSILON, "{v:?}");
    assert!((v.iter().sum::<f64>() - 1.0).abs() <= 4.0 * f64::EPSILON);
}

#[test]
fn plastic_chain_of_five_is_reported_as_a_collapse_at_one_instant() {
    // With three or more stuck beads the plastic cascade at one instant no longer ends in a few
    // dozen events: halving differences among several beads runs on until the zero-span limit.
    // That is an inelastic collapse (infinitely many collisions at one instant), reported.
    let mut v = vec![0.0; 5];
    v[0] = 1.0;
    let chain = Chain::new(
        &[0.0, 1.0, 2.0, 3.0, 4.0],
        &v,
        0.0,
        1.0,
        9.0,
        OPEN,
        constant(0.0, 1.0),
    );
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    let status = sim.run(Stop::Quiescent);
    let Status::Collapse(info) = status else {
        panic!("expected a collapse, got {status:?}");
    };
    assert!(info.particles.contains(&1), "{info:?}");
    let p: f64 = sim.model.velocities().iter().sum();
    assert!((p - 1.0).abs() < 1e-14, "momentum {p}");
}

#[test]
fn restitution_one_in_a_million_leaves_relative_speed_one_in_a_million() {
    let e = 1e-6;
    let (status, log, v) = record(
        Chain::new(
            &[0.0, 2.0],
            &[1.0, -1.0],
            0.0,
            1.0,
            5.0,
            OPEN,
            constant(e, 1.0),
        ),
        EventHeap::new(),
        Stop::Quiescent,
    );
    assert_eq!((status, log.len()), (Status::Completed, 1));
    // v0' = ((1 − e) − (1 + e))/2 = −e, computed as a difference of numbers near 1.
    assert!((v[0] + e).abs() <= 2.0 * f64::EPSILON, "{v:?}");
    assert!((v[1] - e).abs() <= 2.0 * f64::EPSILON, "{v:?}");
    assert_eq!(v[0], -v[1]);
}

#[test]
fn plastic_wall_stops_a_bead_exactly_at_the_wall() {
    let (status, log, v) = record(
        Chain::new(
            &[2.0],
            &[-1.0],
            0.5,
            1.0,
            5.0,
            WALL_OPEN,
            constant(1.0, 0.0),
        ),
        EventHeap::new(),
        Stop::Quiescent,
    );
    assert_eq!(status, Status::Completed);
    assert_eq!(log, vec![(1.5, false, 0, 0)]);
    assert_eq!(v[0], 0.0);
}

#[test]
fn two_beads_on_a_plastic_wall_come_to_rest_and_three_are_a_collapse() {
    let column = |n: usize| {
        let x: Vec<f64> = (1..=n).map(|k| k as f64).collect();
        Chain::new(
            &x,
            &vec![-1.0; n],
            0.0,
            1.0,
            50.0,
            WALL_OPEN,
            constant(0.5, 0.0),
        )
    };
    // Two beads: a cascade at the wall at one instant, bead 1's speed shrinking by 4 per round
    // until it underflows to zero (~540 rounds): both end at rest on the wall.
    let mut sim = Simulation::new(column(2), EventHeap::new(), (), 0.0);
    assert_eq!(sim.run(Stop::Quiescent), Status::Completed);
    assert_eq!(sim.model.velocities(), vec![0.0, 0.0]);
    assert_eq!(sim.model.positions_at(sim.now()), vec![0.0, 0.0]);
    // Three beads: the cascade outlasts the zero-span limit and is reported as a collapse.
    let mut sim = Simulation::new(column(3), EventHeap::new(), (), 0.0);
    let status = sim.run(Stop::Quiescent);
    assert!(
        matches!(status, Status::Collapse(ref i) if i.time == 3.0),
        "{status:?}"
    );
}

// --- Speeds across orders of magnitude -----------------------------------------------------

#[test]
fn speeds_spanning_sixteen_orders_of_magnitude_keep_the_speed_multiset_exact() {
    let v0 = vec![1e8, -1.0, 1e-8, -1e-4, 3e3];
    let chain = Chain::new(
        &[1.0, 3.0, 5.0, 7.0, 9.0],
        &v0,
        0.05,
        1.0,
        10.0,
        WALLS,
        Elastic,
    );
    let mut sim = Simulation::new(chain, EventHeap::new(), EventRecord::default(), 0.0);
    assert_eq!(sim.run(Stop::Collisions(200_000)), Status::Completed);
    assert_eq!(speeds(&sim.model.velocities()), speeds(&v0));
    let log = &sim.observer.events;
    assert!(
        log.windows(2).all(|w| w[1].0 >= w[0].0),
        "time ran backwards"
    );
    // Order is kept: no bead passed another or left the box.
    let x = sim.model.positions_at(sim.now());
    assert!(x.windows(2).all(|w| w[1] - w[0] >= 0.1 - 1e-9), "{x:?}");
    assert!(x[0] >= 0.05 - 1e-9 && x[4] <= 9.95 + 1e-9, "{x:?}");
}

#[test]
fn a_bead_at_1e_minus_300_reaches_the_wall_at_1e300() {
    let chain = Chain::new(&[1.0], &[-1e-300], 0.0, 1.0, 5.0, WALL_OPEN, Elastic);
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    assert_eq!(sim.run(Stop::Quiescent), Status::Completed);
    assert_eq!(sim.counts().wall, 1);
    assert_eq!(sim.time(), 1.0 / 1e-300);
    assert_eq!(sim.model.velocities(), vec![1e-300]);
}

#[test]
fn a_bead_too_slow_to_arrive_in_representable_time_never_collides() {
    // 1/1e-310 overflows: the contact lies beyond every representable time, so there is no
    // event (regression: the engine once carried out a wall collision at t = inf and left the
    // bead at x = NaN).
    let chain = Chain::new(&[1.0], &[-1e-310], 0.0, 1.0, 5.0, WALL_OPEN, Elastic);
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    assert_eq!(sim.run(Stop::Quiescent), Status::Completed);
    assert_eq!(sim.counts().wall, 0);
    assert!(sim.time().is_finite());
    assert_eq!(sim.model.positions_at(sim.now()), vec![1.0]);
}

#[test]
fn a_collision_stop_on_beads_flying_apart_ends_quiescent_not_completed() {
    // Three elastic point beads between open ends meet at x = 4 at t = 2, a triple contact
    // carried out as three binary collisions in tie order; then they separate for ever, long
    // before the 1 000 collisions asked for. Every scheduler says so instead of reporting the
    // stop as reached.
    let chain = || {
        Chain::new(
            &[2.0, 4.0, 6.0],
            &[1.0, 0.0, -1.0],
            0.0,
            1.0,
            10.0,
            OPEN,
            Elastic,
        )
    };
    fn run<S: Scheduler<Chain<Elastic>>>(chain: Chain<Elastic>, s: S) -> (Status, u64) {
        let mut sim = Simulation::new(chain, s, (), 0.0);
        (sim.run(Stop::Collisions(1000)), sim.counts().collisions())
    }
    let expected = (Status::Quiescent, 3);
    assert_eq!(run(chain(), EventHeap::new()), expected);
    assert_eq!(run(chain(), AllPairs), expected);
    assert_eq!(run(chain(), edmd_core::CalendarQueue::new()), expected);
    assert_eq!(run(chain(), edmd_core::LadderQueue::new()), expected);
    // A time stop idles to its time, and a quiescent stop is reached.
    let mut sim = Simulation::new(chain(), EventHeap::new(), (), 0.0);
    assert_eq!(sim.run(Stop::Time(50.0)), Status::Completed);
    assert_eq!(sim.time(), 50.0);
    let mut sim = Simulation::new(chain(), EventHeap::new(), (), 0.0);
    assert_eq!(sim.run(Stop::Quiescent), Status::Completed);
}

// --- Long runs and large absolute times -----------------------------------------------------

fn prepared(text: &str) -> edmd_1d::scene::Prepared {
    Scene::parse(text)
        .expect("test scene parses")
        .prepare()
        .expect("test scene is valid")
}

#[test]
fn elastic_chain_keeps_energy_within_1e_minus_9_over_five_million_collisions_with_rebasing() {
    let p = prepared(
        r#"{"dimension": 1, "box": {"length": 40.0}, "radius": 0.1,
            "generate": {"count": 64, "positions": "random", "velocities": {"maxwell": {"temperature": 1.0}}},
            "seed": 1998, "stop": {"collisions": 5000000}}"#,
    );
    let chain = p.chain(Elastic);
    let (e0, s0) = (chain.kinetic_energy(), speeds(&chain.velocities()));
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0).with_rebase_every(4096);
    assert_eq!(sim.run(p.stop()), Status::Completed);
    assert_eq!(sim.counts().collisions(), 5_000_000);
    let e1 = sim.model.kinetic_energy();
    assert!(((e1 - e0) / e0).abs() < 1e-9, "energy {e0} -> {e1}");
    assert_eq!(speeds(&sim.model.velocities()), s0);
    let x = sim.model.positions_at(sim.now());
    assert!(x.windows(2).all(|w| w[1] - w[0] >= 0.2 - 1e-9));
}

#[test]
fn dissipated_energy_adds_up_to_the_energy_lost_over_a_million_tc_collisions() {
    // An inelastic ring under the TC model (no collapse): the running sum of every collision's
    // energy change must match the kinetic energy computed from the velocities.
    let p = prepared(
        r#"{"dimension": 1, "box": {"length": 200.0, "periodic": true}, "radius": 0.1,
            "generate": {"count": 100, "positions": "random", "velocities": {"maxwell": {"temperature": 1.0}}},
            "seed": 7, "stop": {"collisions": 1000000}}"#,
    );
    let e = Restitution::new("e", 0.9).expect("0.9 is a restitution");
    let chain = p.chain(TcModel::new(100, e, e, 1e-3).expect("valid t_c"));
    let e0 = chain.kinetic_energy();
    let mut sim =
        Simulation::new(chain, EventHeap::new(), Tally::new(e0, 0), 0.0).with_rebase_every(4096);
    assert_eq!(sim.run(p.stop()), Status::Completed);
    let e1 = sim.model.kinetic_energy();
    assert!(e1 < 0.5 * e0, "the ring cooled: {e0} -> {e1}");
    let bookkept = sim.observer.kinetic;
    assert!(
        ((bookkept - e1) / e0).abs() < 1e-9,
        "{bookkept} vs {e1} (E0 {e0})"
    );
    let dissipated = sim.observer.dissipated.value();
    assert!(((e0 - dissipated - e1) / e0).abs() < 1e-9);
}

#[test]
fn a_scene_starting_at_1e12_gives_bit_identical_collision_intervals() {
    let text = |start: &str| {
        format!(
            r#"{{"dimension": 1, "box": {{"length": 10.0}}, "radius": 0.05,
                "generate": {{"count": 12, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
                "seed": 42, {start} "stop": {{"collisions": 100000}}}}"#
        )
    };
    let run = |p: &edmd_1d::scene::Prepared| {
        let mut sim = Simulation::new(
            p.chain(Elastic),
            EventHeap::new(),
            EventRecord::default(),
            p.options.start_time,
        )
        .with_rebase_every(1000);
        sim.run(Stop::Collisions(100_000));
        let t = sim.time();
        (sim.observer.events, sim.model.velocities(), t)
    };
    let (a, va, ta) = run(&prepared(&text("")));
    let (b, vb, tb) = run(&prepared(&text(r#""time": 1e12,"#)));
    assert_eq!(a.len(), 100_000);
    // Event times are kept on the simulation's own origin: identical to the bit.
    assert_eq!(a, b);
    assert_eq!(va, vb);
    // The absolute time is origin + local time, the origin a compensated sum.
    assert!(ta > 1000.0);
    assert_eq!(tb, 1e12 + ta);
}

#[test]
fn absolute_time_beyond_1e12_keeps_fifteen_digits_when_the_origin_moves() {
    // One bead between walls 10⁶ apart at speed 0.7: after 10⁶ wall collisions t ≈ 1.43e12.
    // With the origin moved every 1000 events the time is right to a few ulp of 1e12; without
    // moving it, each step adds an interval to a clock of 1e12 and the error grows to ~3e-11
    // relative (see docs/numerics.md).
    let (l, v) = (1e6, 0.7);
    let chain = Chain::new(&[l / 2.0], &[v], 0.0, 1.0, l, WALLS, Elastic);
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0).with_rebase_every(1000);
    let k = 1_000_000u64;
    assert_eq!(sim.run(Stop::Collisions(k)), Status::Completed);
    let exact = (l / 2.0 + (k - 1) as f64 * l) / v;
    let rel = ((sim.time() - exact) / exact).abs();
    assert!(rel < 1e-14, "relative error {rel:e}");
}

// --- Inelastic collapse of three free particles ---------------------------------------------

#[test]
fn three_free_particles_collapse_only_below_7_minus_4_sqrt3() {
    let critical = 7.0 - 4.0 * 3f64.sqrt();
    let run = |e: f64| {
        let chain = Chain::new(
            &[0.0, 0.3, 2.0],
            &[1.0, 0.0, -1.0],
            0.0,
            1.0,
            5.0,
            OPEN,
            constant(e, 1.0),
        );
        let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0).with_limits(Limits {
            max_collisions: 1_000_000,
            detect_collapse: true,
            ..Default::default()
        });
        let status = sim.run(Stop::Quiescent);
        (status, sim.counts().collisions())
    };
    for e in [0.01, 0.03, 0.05, 0.06] {
        assert!(e < critical);
        let (status, n) = run(e);
        let Status::Collapse(info) = status else {
            panic!("e = {e}: expected a collapse, got {status:?} after {n} collisions");
        };
        // The middle bead is sandwiched; the message names it and the time.
        assert_eq!(info.particles.first(), Some(&1), "e = {e}: {info:?}");
        let msg = info.to_string();
        assert!(msg.starts_with("collapse at t = "), "{msg}");
        assert!(n < 100, "e = {e}: detected only after {n} collisions");
    }
    for e in [0.075, 0.1, 0.3, 0.9] {
        assert!(e > critical);
        let (status, n) = run(e);
        assert_eq!(status, Status::Completed, "e = {e}");
        assert!(n < 100, "e = {e}: {n} collisions");
    }
}

#[test]
fn three_free_particles_at_e_1e_minus_6_merge_by_round_off_into_one_lump() {
    // A documented limitation: at e = 1e-6 the collision interval shrinks by ~10⁻⁶ per
    // collision and falls below the clock's resolution after four collisions, too few for the
    // detector's streak of six. Round-off then ends the collapse: the three beads leave as one
    // lump, with one velocity — the sticky outcome, reached without a report.
    let chain = Chain::new(
        &[0.0, 0.3, 2.0],
        &[1.0, 0.0, -1.0],
        0.0,
        1.0,
        5.0,
        OPEN,
        constant(1e-6, 1.0),
    );
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    assert_eq!(sim.run(Stop::Quiescent), Status::Completed);
    let v = sim.model.velocities();
    assert!(v.iter().all(|&x| x == v[0]), "{v:?}");
    assert!(v[0].abs() < 1e-15, "{v:?}");
}
