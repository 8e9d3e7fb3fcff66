//! The cell-list queue and the all-pairs reference scan carry out the same collisions, bit for
//! bit: predictions are pure functions of the stored state.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

mod common;

use edmd_2d::{Boundary, Discs, Domain, System};
use edmd_core::{
    AllPairs, CalendarQueue, Constant, EarliestEventQueue, Elastic, EventHeap, EventRecord,
    LadderQueue, Model, Restitution, Scheduler, Simulation, Stop,
};

type Record = Vec<(u64, bool, usize, usize)>;

fn bits(r: EventRecord) -> Record {
    r.events
        .into_iter()
        .map(|(t, p, i, j)| (t.to_bits(), p, i, j))
        .collect()
}

/// The discs of `s` under scheduler `S`, recording their collisions, the time origin never
/// moved.
fn simulation<S: Scheduler<Discs<Elastic>>>(
    s: &System,
    scheduler: S,
) -> Simulation<Discs<Elastic>, S, EventRecord> {
    Simulation::new(
        Discs::new(s, Elastic).unwrap(),
        scheduler,
        EventRecord::default(),
        0.0,
    )
    .with_rebase_every(u64::MAX)
}

/// The collision sequence under scheduler `S`.
fn run_with<S: Scheduler<Discs<Elastic>>>(s: &System, scheduler: S, collisions: u64) -> Record {
    run_asked_at_pauses(s, scheduler, &[], collisions)
}

/// Asserts that `got` carries out `expected`'s collisions, naming the first that differs.
fn assert_same_prefix(expected: &Record, got: &Record, what: &str) {
    let first = expected.iter().zip(got).position(|(x, y)| x != y);
    assert!(first.is_none(), "{what} differs at collision {first:?}");
}

fn sequences(s: &System, collisions: u64) -> (Record, Record) {
    let mut q = simulation(s, EventHeap::new());
    q.run(Stop::Collisions(collisions));
    let mut a = simulation(s, AllPairs);
    a.run(Stop::Collisions(collisions));
    assert!(
        q.counts().crossings > a.counts().crossings,
        "the cell list crossed faces"
    );
    (bits(q.observer), bits(a.observer))
}

fn assert_identical(s: &System, what: &str) {
    let (q, a) = sequences(s, 10_000);
    assert_eq!(q.len(), 10_000);
    assert_same_prefix(&a, &q, &format!("{what}: the cell list"));
    assert_eq!(q, a);
    // The one-event-per-disc queues of edmd-core see the same collisions.
    let e = run_with(s, EarliestEventQueue::new(), 10_000);
    assert!(e == a, "{what}: earliest-event queue differs");
    let c = run_with(s, CalendarQueue::new(), 10_000);
    assert!(c == a, "{what}: calendar queue differs");
    let l = run_with(s, LadderQueue::new(), 10_000);
    assert!(l == a, "{what}: ladder queue differs");
}

#[test]
fn cell_list_and_all_pairs_give_identical_sequences_between_walls() {
    assert_identical(
        &common::system([Boundary::Walls; 2], 60, 0.3, 11),
        "walls φ = 0.3",
    );
    assert_identical(
        &common::system([Boundary::Walls; 2], 80, 0.6, 12),
        "walls φ = 0.6",
    );
}

#[test]
fn cell_list_and_all_pairs_give_identical_sequences_in_a_periodic_box() {
    assert_identical(
        &common::system([Boundary::Periodic; 2], 60, 0.3, 21),
        "periodic φ = 0.3",
    );
    assert_identical(
        &common::system([Boundary::Periodic; 2], 80, 0.6, 22),
        "periodic φ = 0.6",
    );
    // Dense enough that a prediction finds more meeting pairs than the walk's buffer holds,
    // so the buffer is emptied in the middle of a walk (checked: a panic there fails this).
    assert_identical(
        &common::system([Boundary::Periodic; 2], 80, 0.8, 23),
        "periodic φ = 0.8",
    );
}

#[test]
fn cell_list_and_all_pairs_give_identical_sequences_with_mixed_boundaries() {
    let b = [Boundary::Periodic, Boundary::Walls];
    assert_identical(&common::system(b, 60, 0.4, 31), "x periodic, y walls");
    let b = [Boundary::Walls, Boundary::Periodic];
    assert_identical(&common::system(b, 60, 0.4, 32), "x walls, y periodic");
}

#[test]
fn a_periodic_axis_too_short_for_three_cells_falls_back_to_images_and_still_agrees() {
    // Ly = 5 (2.5 diameters): one cell along y, every pair tries the images −Ly, 0, +Ly.
    let domain = Domain::periodic(40.0, 5.0);
    let mut rng = edmd_core::init::rng(41);
    let positions = edmd_2d::generate::random_positions(&domain, 1.0, 16, &mut rng).unwrap();
    let velocities = edmd_core::init::maxwell_boltzmann(&mut rng, 16, 1.0, 1.0, true);
    let s = System {
        domain,
        radius: 1.0,
        mass: 1.0,
        positions,
        velocities,
    };
    assert_eq!(Discs::new(&s, Elastic).unwrap().cells()[1], 1);
    assert_identical(&s, "short periodic axis");
}

/// The one-event-per-disc queues predict a cell crossing from the pair they kept at the last
/// full prediction plus the line of cells the crossing adds (`Model::earliest_regrouped`); the
/// heap predicts everything anew (`predict_regrouped` into a heap that keeps every event). Over
/// long runs of many discs — every way a partner can move, collide or cross meanwhile — the
/// collisions must stay the same bits.
/// A dilute elastic gas gets cells sized to its density (wider than a diameter, fewer
/// crossings); the collisions are those of the all-pairs scan all the same.
#[test]
fn cells_sized_to_a_dilute_gas_give_the_all_pairs_sequence() {
    for (boundary, phi, seed) in [
        ([Boundary::Periodic; 2], 0.02, 41),
        ([Boundary::Walls; 2], 0.1, 42),
        ([Boundary::Periodic, Boundary::Walls], 0.05, 43),
    ] {
        let s = common::system(boundary, 100, phi, seed);
        let smallest = (0..2)
            .map(|a| (s.domain.size[a] / 2.0).floor())
            .product::<f64>();
        let cells = Discs::new(&s, Elastic).unwrap().cells();
        let used = f64::from(cells[0]) * f64::from(cells[1]);
        assert!(
            used < 0.5 * smallest,
            "φ = {phi}: {cells:?} cells, the smallest would be {smallest}"
        );
        assert_identical(&s, &format!("{boundary:?} φ = {phi}"));
    }
}

/// The same gas with a dissipative rule keeps the smallest cells up to 4 a disc: it would
/// cluster, and cells sized to its mean density would crowd the clusters.
#[test]
fn a_dissipative_dilute_gas_keeps_small_cells() {
    let s = common::system([Boundary::Periodic; 2], 1_000, 0.01, 44);
    let e = edmd_core::Restitution::new("e", 0.9).unwrap();
    let per_disc = |c: [u32; 2]| f64::from(c[0]) * f64::from(c[1]) / 1_000.0;
    let elastic = per_disc(Discs::new(&s, Elastic).unwrap().cells());
    let inelastic = per_disc(
        Discs::new(&s, edmd_core::Constant { pair: e, wall: e })
            .unwrap()
            .cells(),
    );
    // 0.3 (nσ² g)^(−1/3) ≈ 1.28 discs a cell at φ = 0.01: ~0.78 cells a disc; the cap is 4.
    assert!(
        (0.6..1.0).contains(&elastic),
        "elastic: {elastic} cells a disc"
    );
    assert!(
        (3.5..=4.1).contains(&inelastic),
        "inelastic: {inelastic} cells a disc"
    );
}

#[test]
fn crossings_predicted_from_the_kept_pair_give_the_heap_sequence_over_long_runs() {
    for (boundary, phi, seed) in [
        ([Boundary::Periodic; 2], 0.2, 51),
        ([Boundary::Periodic; 2], 0.3, 52),
        ([Boundary::Periodic; 2], 0.6, 53),
        ([Boundary::Walls; 2], 0.3, 54),
        ([Boundary::Periodic, Boundary::Walls], 0.45, 55),
    ] {
        let s = common::system(boundary, 400, phi, seed);
        let k = 60_000;
        let heap = run_with(&s, EventHeap::new(), k);
        assert_eq!(heap.len() as u64, k);
        let calendar = run_with(&s, CalendarQueue::new(), k);
        assert_same_prefix(
            &heap,
            &calendar,
            &format!("{boundary:?} φ = {phi}: calendar"),
        );
        let ladder = run_with(&s, LadderQueue::new(), k);
        assert_same_prefix(&heap, &ladder, &format!("{boundary:?} φ = {phi}: ladder"));
        assert!(
            run_with(&s, EarliestEventQueue::new(), k) == heap,
            "{boundary:?} φ = {phi}: earliest-event queue differs"
        );
    }
}

/// From 2·10⁴ discs up the calendar queue tells the model its next events and the model
/// prefetches what they will read (`Model::look_ahead`): a hint that reads the cell list of
/// discs near walls and across periodic faces, and must change no collision.
#[test]
fn the_calendar_and_ladder_look_ahead_of_a_large_box_keeps_the_sequence() {
    for (boundary, phi, seed) in [
        ([Boundary::Periodic; 2], 0.6, 61),
        ([Boundary::Walls; 2], 0.3, 62),
    ] {
        let s = common::system(boundary, 20_000, phi, seed);
        assert!(Discs::new(&s, Elastic).unwrap().look_ahead() > 0);
        let k = 40_000;
        let queue = run_with(&s, EarliestEventQueue::new(), k);
        assert_eq!(queue.len() as u64, k);
        let calendar = run_with(&s, CalendarQueue::new(), k);
        assert_same_prefix(
            &queue,
            &calendar,
            &format!("{boundary:?} φ = {phi}: calendar"),
        );
        let ladder = run_with(&s, LadderQueue::new(), k);
        assert_same_prefix(&queue, &ladder, &format!("{boundary:?} φ = {phi}: ladder"));
    }
}

/// The collision sequence under scheduler `S`, stopped at `pauses` on the way and asked each
/// time for the next event with no horizon, which is then put back, as a run checks for
/// quiescence between its outputs (`Scheduler::put_back`); then `collisions` more.
fn run_asked_at_pauses<S: Scheduler<Discs<Elastic>>>(
    s: &System,
    scheduler: S,
    pauses: &[f64],
    collisions: u64,
) -> Record {
    let mut sim = simulation(s, scheduler);
    for &t in pauses {
        sim.run(Stop::Time(t));
        let e = sim.scheduler.next(&sim.model, f64::INFINITY);
        let e = e.expect("a fluid always has a next event");
        assert!(e.time >= t, "the next event comes after the pause");
        sim.scheduler.put_back(&sim.model, e);
    }
    sim.run(Stop::Collisions(collisions));
    bits(sim.observer)
}

#[test]
fn an_event_taken_and_put_back_comes_next_again_under_every_scheduler() {
    let s = common::system([Boundary::Periodic, Boundary::Walls], 100, 0.4, 71);
    let k = 5_000;
    let pauses: Vec<f64> = (1..=40).map(|p| 0.05 * f64::from(p)).collect();
    let heap = run_with(&s, EventHeap::new(), k);
    assert_eq!(heap.len() as u64, k);
    let asked = [
        (
            "heap",
            run_asked_at_pauses(&s, EventHeap::new(), &pauses, k),
        ),
        ("all-pairs", run_asked_at_pauses(&s, AllPairs, &pauses, k)),
        (
            "earliest-event queue",
            run_asked_at_pauses(&s, EarliestEventQueue::new(), &pauses, k),
        ),
        (
            "calendar",
            run_asked_at_pauses(&s, CalendarQueue::new(), &pauses, k),
        ),
        (
            "ladder",
            run_asked_at_pauses(&s, LadderQueue::new(), &pauses, k),
        ),
    ];
    for (name, got) in &asked {
        assert_same_prefix(&heap, got, &format!("{name}, asked at the pauses"));
        // The pauses' collisions come on top of the `k` the last stop asks for.
        assert!(got.len() > heap.len(), "{name}: {} collisions", got.len());
    }
}

/// A granular gas cooling at e = 0.8 (500 discs, φ = 0.05, 40 000 collisions): its kinetic
/// energy falls more than a thousandfold and its collision rate with √T, so the calendar and
/// the ladder, whose widths fit the rate at the start, turn sparse and choose their widths
/// again on the way (`edmd_core::calendar`'s `SPARSE`): the sequence stays the heap's.
#[test]
fn a_cooling_gas_whose_queues_choose_their_width_again_keeps_the_heap_sequence() {
    fn run<S: Scheduler<Discs<Constant>>>(s: &System, scheduler: S) -> (Record, f64) {
        let e = Restitution::new("e", 0.8).unwrap();
        let discs = Discs::new(s, Constant { pair: e, wall: e }).unwrap();
        let start = discs.kinetic_energy();
        let mut sim = Simulation::new(discs, scheduler, EventRecord::default(), 0.0)
            .with_rebase_every(u64::MAX);
        sim.run(Stop::Collisions(40_000));
        let cooled = sim.model.kinetic_energy() / start;
        (bits(sim.observer), cooled)
    }
    let s = common::system([Boundary::Periodic; 2], 500, 0.05, 81);
    let (heap, cooled) = run(&s, EventHeap::new());
    assert_eq!(heap.len(), 40_000);
    assert!(
        cooled < 1e-3,
        "the kinetic energy fell to {cooled} of its start"
    );
    assert_same_prefix(&heap, &run(&s, CalendarQueue::new()).0, "calendar");
    assert_same_prefix(&heap, &run(&s, LadderQueue::new()).0, "ladder");
    assert!(
        run(&s, EarliestEventQueue::new()).0 == heap,
        "earliest-event queue differs"
    );
}
