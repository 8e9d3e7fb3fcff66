//! The event loop allocates nothing: predictions go through sinks into fixed arrays and the
//! queues keep their storage, so a run's memory is what it holds after its first events. A
//! counting allocator (per thread, so that tests running side by side do not count each other)
//! watches `Simulation::run` after a warm-up, including time-origin moves (rebases), which
//! rebuild the queue in place.
#![allow(clippy::unwrap_used)] // tests fail loudly by design
#![allow(unsafe_code)] // a global allocator is an unsafe trait

use edmd_1d::{Chain, End, Ends};
use edmd_core::{
    CalendarQueue, Constant, EarliestEventQueue, Elastic, LadderQueue, Limits, Model, Restitution,
    Scheduler, Simulation, Stop, Tally,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting this thread's allocations and reallocations.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: a thread being torn down has no counter left, and still frees.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is passed to `System` unchanged; the counter is a thread-local `Cell`
// with a constant initialiser, which never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is `System`'s.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// Warms `sim` up for `warm` collisions, then returns how many allocations the next `timed`
/// collisions made, and the collisions carried out in both.
fn allocations_in_run<M: Model, S: Scheduler<M>>(
    sim: &mut Simulation<M, S, Tally>,
    warm: u64,
    timed: u64,
) -> (u64, u64) {
    sim.run(Stop::Collisions(warm));
    let before = allocations();
    sim.run(Stop::Collisions(timed));
    (allocations() - before, sim.counts().collisions())
}

/// Runs `model` (with `walls` walls to tally) under `scheduler`, moving the time origin every
/// `rebase` events, and asserts that the `timed` collisions after `warm` ones allocate nothing.
fn assert_no_allocations<M: Model, S: Scheduler<M>>(
    model: M,
    scheduler: S,
    walls: usize,
    rebase: u64,
    warm: u64,
    timed: u64,
) {
    let k0 = model.kinetic_energy();
    let name = scheduler.name();
    let mut sim =
        Simulation::new(model, scheduler, Tally::new(k0, walls), 0.0).with_rebase_every(rebase);
    let (n, done) = allocations_in_run(&mut sim, warm, timed);
    assert_eq!(done, warm + timed);
    assert_eq!(n, 0, "{name}: {n} allocations in {timed} collisions");
}

fn discs_scene(json: &str) -> edmd_2d::Prepared {
    edmd_2d::Scene::parse(json).unwrap().prepare().unwrap()
}

#[test]
fn a_dense_periodic_disc_fluid_runs_without_allocating_under_every_queue() {
    let p = discs_scene(
        r#"{"dimension": 2, "box": {"size": [80, 80], "x": "periodic", "y": "periodic"},
            "radius": 1,
            "generate": {"count": 1000, "positions": "hexagonal", "velocities": {"maxwell": {"temperature": 1}}},
            "seed": 3, "stop": {"collisions": 1}}"#,
    );
    // Stored in cell order at every rebase (the default from 2·10⁴ discs up): the renumbering
    // works in place too.
    let discs = p.discs(Elastic).unwrap().with_renumbering(true);
    // Rebases every 5 000 events, so that the timed stretch moves the time origin several
    // times (the default is every 2²⁰ events at this size).
    assert_no_allocations(discs.clone(), CalendarQueue::new(), 4, 5_000, 5_000, 30_000);
    assert_no_allocations(discs.clone(), LadderQueue::new(), 4, 5_000, 5_000, 30_000);
    assert_no_allocations(discs, EarliestEventQueue::new(), 4, 5_000, 5_000, 30_000);
}

#[test]
fn an_inelastic_walled_disc_gas_with_collapse_detection_runs_without_allocating() {
    // Walls, restitution and the collapse detector's per-disc record: the features a scene
    // pays for, all on.
    let p = discs_scene(
        r#"{"dimension": 2, "box": {"size": [60, 60], "x": "walls", "y": "walls"},
            "radius": 1, "restitution": 0.9,
            "generate": {"count": 400, "positions": "random", "velocities": {"maxwell": {"temperature": 1}}},
            "seed": 5, "stop": {"collisions": 1}}"#,
    );
    let e = Restitution::new("e", 0.9).unwrap();
    let discs = p
        .discs(Constant { pair: e, wall: e })
        .unwrap()
        .with_renumbering(true);
    assert!(discs.dissipative());
    let k0 = discs.kinetic_energy();
    let mut sim = Simulation::new(discs, CalendarQueue::new(), Tally::new(k0, 4), 0.0)
        .with_limits(Limits {
            max_collisions: u64::MAX,
            detect_collapse: true,
            ..Default::default()
        })
        .with_rebase_every(3_000);
    let (n, done) = allocations_in_run(&mut sim, 2_000, 10_000);
    assert_eq!(done, 12_000, "the gas stopped early (collapse reported?)");
    assert_eq!(n, 0, "{n} allocations in 10 000 collisions");
}

#[test]
fn an_elastic_rod_chain_in_a_box_runs_without_allocating() {
    let n = 2_000;
    let x: Vec<f64> = (0..n).map(|k| 1.0 + 4.0 * k as f64).collect();
    let mut rng = edmd_core::init::rng(9);
    let v: Vec<f64> = edmd_core::init::maxwell_boltzmann(&mut rng, n, 1.0, 1.0, true);
    let walls = Ends::Line {
        left: End::Wall,
        right: End::Wall,
    };
    let chain = Chain::new(&x, &v, 0.25, 1.0, 4.0 * n as f64, walls, Elastic);
    assert_no_allocations(
        chain.clone(),
        CalendarQueue::new(),
        2,
        20_000,
        20_000,
        100_000,
    );
    assert_no_allocations(chain, LadderQueue::new(), 2, 20_000, 20_000, 100_000);
}

#[test]
fn a_cooling_gas_whose_queues_re_bucket_runs_without_allocating() {
    // The rate falls as the gas cools (e = 0.8, its energy down a thousandfold in 30 000
    // collisions) and the origin never moves: the calendar and the ladder choose their bucket
    // widths again from the walk, in place.
    let p = discs_scene(
        r#"{"dimension": 2, "box": {"size": [177, 177], "x": "periodic", "y": "periodic"},
            "radius": 1, "restitution": 0.8,
            "generate": {"count": 500, "positions": "random", "velocities": {"maxwell": {"temperature": 1}}},
            "seed": 81, "stop": {"collisions": 1}}"#,
    );
    let e = Restitution::new("e", 0.8).unwrap();
    let discs = p.discs(Constant { pair: e, wall: e }).unwrap();
    assert_no_allocations(
        discs.clone(),
        CalendarQueue::new(),
        0,
        u64::MAX,
        2_000,
        30_000,
    );
    assert_no_allocations(discs, LadderQueue::new(), 0, u64::MAX, 2_000, 30_000);
}
