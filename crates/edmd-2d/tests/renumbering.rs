//! Storing the discs in cell order (`Discs::with_renumbering`, the default from 2·10⁴ discs
//! up) is a memory layout: it must change no collision, no observer's record and no output,
//! and it must keep the discs that are neighbours in space together in memory.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

mod common;

use edmd_2d::{Boundary, Discs, System};
use edmd_core::{
    CalendarQueue, CollisionRule, Constant, EarliestEventQueue, EventRecord, Model, Restitution,
    Scheduler, Simulation, Stop, TcModel,
};

/// Every disc's state by id, as bits: position, velocity, clock, collision count.
fn state_by_id<R: CollisionRule>(m: &Discs<R>) -> Vec<[u64; 6]> {
    m.in_id_order(|d| {
        [
            d.r.x.to_bits(),
            d.r.y.to_bits(),
            d.v.x.to_bits(),
            d.v.y.to_bits(),
            d.t.to_bits(),
            u64::from(d.count),
        ]
    })
}

/// Runs `k` collisions, moving the time origin (and renumbering, if on) every 4 000 events.
fn run<R: CollisionRule, S: Scheduler<Discs<R>>>(
    model: Discs<R>,
    scheduler: S,
    k: u64,
) -> Simulation<Discs<R>, S, EventRecord> {
    let mut sim =
        Simulation::new(model, scheduler, EventRecord::default(), 0.0).with_rebase_every(4_000);
    assert_eq!(sim.run(Stop::Collisions(k)), edmd_core::Status::Completed);
    sim
}

/// Runs the system with and without renumbering and demands the same collisions (time bits,
/// ids), the same final state by id and the same rule history by id.
fn assert_renumbering_changes_nothing<R, S>(s: &System, rule: R, queue: S, what: &str)
where
    R: CollisionRule + Clone,
    S: Scheduler<Discs<R>> + Clone,
{
    let k = 30_000;
    let plain = run(
        Discs::new(s, rule.clone()).unwrap().with_renumbering(false),
        queue.clone(),
        k,
    );
    let sorted = run(
        Discs::new(s, rule).unwrap().with_renumbering(true),
        queue,
        k,
    );
    assert!(
        plain
            .model
            .ids()
            .iter()
            .enumerate()
            .all(|(k, &id)| id as usize == k),
        "{what}: without renumbering the storage order is the input's"
    );
    let moved = sorted
        .model
        .ids()
        .iter()
        .enumerate()
        .filter(|&(k, &id)| id as usize != k)
        .count();
    assert!(
        moved > s.positions.len() / 2,
        "{what}: only {moved} discs moved"
    );
    let bits = |r: &EventRecord| -> Vec<(u64, bool, usize, usize)> {
        r.events
            .iter()
            .map(|&(t, pair, i, j)| (t.to_bits(), pair, i, j))
            .collect()
    };
    assert_eq!(plain.observer.events.len() as u64, k);
    assert!(
        bits(&plain.observer) == bits(&sorted.observer),
        "{what}: the collisions differ"
    );
    assert!(
        state_by_id(&plain.model) == state_by_id(&sorted.model),
        "{what}: the final states differ"
    );
    assert_eq!(
        plain.model.kinetic_energy().to_bits(),
        sorted.model.kinetic_energy().to_bits(),
        "{what}: the kinetic energy is summed in id order"
    );
    use edmd_core::runner::Engine;
    let (a, b) = (plain.model.state(0.0), sorted.model.state(0.0));
    assert_eq!(a.positions, b.positions, "{what}: restart positions");
    assert_eq!(a.clocks, b.clocks, "{what}: restart clocks");
    let history =
        |h: Option<Vec<f64>>| h.map(|h| h.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
    assert!(
        history(a.history) == history(b.history),
        "{what}: the rule histories differ"
    );
    // Trajectory frames and the summary's state list the discs by id too.
    let t = plain.now();
    assert_eq!(
        plain.model.positions_json(t),
        sorted.model.positions_json(t)
    );
    assert_eq!(
        plain.model.velocities_json(),
        sorted.model.velocities_json()
    );
    let frame = |m: &Discs<R>| {
        let mut f = edmd_core::output::Frame::default();
        m.frame(t, &mut f);
        f.positions
            .iter()
            .chain(&f.velocities)
            .flat_map(|p| p.map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert!(
        frame(&plain.model) == frame(&sorted.model),
        "{what}: the frames differ"
    );
}

#[test]
fn storing_discs_by_cell_changes_no_collision_of_a_dense_periodic_fluid() {
    let s = common::system([Boundary::Periodic; 2], 3_000, 0.6, 71);
    assert_renumbering_changes_nothing(&s, edmd_core::Elastic, CalendarQueue::new(), "calendar");
    assert_renumbering_changes_nothing(
        &s,
        edmd_core::Elastic,
        EarliestEventQueue::new(),
        "earliest-event queue",
    );
}

#[test]
fn storing_discs_by_cell_changes_no_collision_of_an_inelastic_gas_between_walls() {
    let s = common::system([Boundary::Walls; 2], 2_000, 0.3, 72);
    let e = Restitution::new("e", 0.8).unwrap();
    assert_renumbering_changes_nothing(
        &s,
        Constant { pair: e, wall: e },
        CalendarQueue::new(),
        "constant restitution",
    );
    // The TC model's per-disc history follows the discs.
    let tc = TcModel::new(2_000, e, e, 1e-3).unwrap();
    assert_renumbering_changes_nothing(&s, tc, CalendarQueue::new(), "TC model");
}

/// A gas at e = 0.5 collapses: time stands still and exactly simultaneous events sharing a
/// disc are common, whose order follows the storage index. So an inelastic model keeps the
/// input's order by default (the same collapse as ever), and renumbered on request it still
/// stops with a collapse report naming discs by id.
#[test]
fn an_inelastic_gas_keeps_its_order_by_default_and_collapses_either_way() {
    let s = common::system([Boundary::Periodic; 2], 1_000, 0.3, 2005);
    let e = Restitution::new("e", 0.5).unwrap();
    let rule = Constant { pair: e, wall: e };
    let big = common::system([Boundary::Periodic; 2], edmd_2d::RENUMBER_FROM, 0.3, 75);
    let sim = Simulation::new(
        Discs::new(&big, rule).unwrap(),
        CalendarQueue::new(),
        (),
        0.0,
    );
    assert!(
        sim.model
            .ids()
            .iter()
            .enumerate()
            .all(|(k, &id)| id as usize == k),
        "an inelastic model is not renumbered by default"
    );
    let report = |on: bool| {
        let m = Discs::new(&s, rule).unwrap().with_renumbering(on);
        let mut sim = Simulation::new(m, CalendarQueue::new(), (), 0.0)
            .with_rebase_every(2_000)
            .with_limits(edmd_core::Limits {
                max_collisions: 2_000_000,
                detect_collapse: true,
                ..Default::default()
            });
        let status = sim.run(Stop::Collisions(1_000_000));
        (status, sim.counts().collisions())
    };
    for on in [false, true] {
        let (status, collisions) = report(on);
        let edmd_core::Status::Collapse(info) = &status else {
            panic!("renumbering {on}: expected a collapse, got {status:?}");
        };
        assert!(collisions > 20_000, "{collisions}: too few rebases");
        assert!(!info.particles.is_empty());
        assert!(info.particles.iter().all(|&p| p < 1_000));
    }
}

/// A fluid whose storage order has nothing to do with space (a shuffled lattice, as a long
/// run leaves it): with renumbering, the disc stored next to a disc is a cell or two away;
/// without, it is anywhere in the box.
#[test]
fn renumbering_puts_discs_that_are_near_in_space_next_to_each_other_in_memory() {
    let s =
        edmd_2d::generate::shuffled(common::system([Boundary::Periodic; 2], 10_000, 0.5, 73), 5);
    let n = s.positions.len();
    let mean_step = |m: &Discs<edmd_core::Elastic>| {
        let d = m.discs();
        d.windows(2)
            .map(|w| m.domain().minimum_image(w[1].r - w[0].r).norm())
            .sum::<f64>()
            / (n - 1) as f64
    };
    let plain = Discs::new(&s, edmd_core::Elastic).unwrap();
    let mut sorted = plain.clone().with_renumbering(true);
    assert!(sorted.renumber(|_, _| {}));
    let side = sorted.domain().size[0] / f64::from(sorted.cells()[0]);
    // Along a row of cells, consecutive discs are in the same or the next cell (< 2 sides
    // apart) except at the ends of rows.
    assert!(
        mean_step(&sorted) < 2.0 * side,
        "sorted: {} against a cell side {side}",
        mean_step(&sorted)
    );
    assert!(
        mean_step(&plain) > 10.0 * side,
        "shuffled: {}",
        mean_step(&plain)
    );
    // The default from 2·10⁴ discs up, not below; a simulation renumbers when it takes the
    // model (random placement: the input's order is not the cells').
    let identity =
        |m: &Discs<edmd_core::Elastic>| m.ids().iter().enumerate().all(|(k, &id)| id as usize == k);
    assert!(!plain.clone().renumber(|_, _| {}));
    let sim = Simulation::new(plain, CalendarQueue::new(), (), 0.0);
    assert!(identity(&sim.model));
    let big = common::system([Boundary::Periodic; 2], edmd_2d::RENUMBER_FROM, 0.3, 74);
    let big = Discs::new(&big, edmd_core::Elastic).unwrap();
    assert!(identity(&big), "building the model keeps the input's order");
    let sim = Simulation::new(big, CalendarQueue::new(), (), 0.0);
    assert!(!identity(&sim.model));
    assert_eq!(sim.model.len(), edmd_2d::RENUMBER_FROM);
}
