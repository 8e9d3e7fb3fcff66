//! Collisions per second of equilibrated hard-disc fluids in a periodic box, N = 10⁴ and 10⁵,
//! area fractions 0.3 and 0.6, with the event queue and the cell list. Each system starts on a
//! hexagonal lattice and runs 20 collisions per disc to melt it before anything is timed; a
//! timed iteration is 20 000 collisions of the same, continuing run. Two schedulers: the
//! earliest-event queue (the CLI's default `"queue"`) and the lazy-deletion event heap. Also prints the memory
//! per disc (disc state, cell link, cell heads and pending events).
//!
//! `cargo bench -p edmd-2d` (under two minutes on an idle machine).

use criterion::{criterion_main, Criterion, SamplingMode, Throughput};
use edmd_2d::generate::{box_for_area_fraction, lattice_positions, Placement};
use edmd_2d::{Boundary, Discs, Domain, System};
use edmd_core::{EarliestEventQueue, Elastic, EventHeap, Model, Scheduler, Simulation, Stop};
use std::time::{Duration, Instant};

const BATCH: u64 = 20_000;

/// An equilibrated fluid (as a model with clocks on a fresh origin).
fn fluid(n: usize, phi: f64) -> Discs<Elastic> {
    let boundary = [Boundary::Periodic; 2];
    let size = box_for_area_fraction(boundary, 1.0, n, phi, Placement::Hexagonal)
        .expect("a hexagonal box at φ ≤ 0.6");
    let domain = Domain::new(size, boundary);
    let positions = lattice_positions(&domain, 1.0, n, Placement::Hexagonal)
        .expect("the lattice fits its own box");
    let mut rng = edmd_core::init::rng(1);
    let velocities = edmd_core::init::maxwell_boltzmann(&mut rng, n, 1.0, 1.0, true);
    let system = System {
        domain,
        radius: 1.0,
        mass: 1.0,
        positions,
        velocities,
    };
    let model = Discs::new(&system, Elastic).expect("a valid system");
    let mut sim = Simulation::new(model, EarliestEventQueue::new(), (), 0.0);
    sim.run(Stop::Collisions(20 * n as u64));
    sim.rebase();
    sim.model
}

/// Times batches of collisions under scheduler `S`, prints the memory per disc, and hands the
/// model back for the next scheduler.
fn measure<S: Scheduler<Discs<Elastic>>>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    model: Discs<Elastic>,
    scheduler: S,
    phi: f64,
) -> Discs<Elastic> {
    let n = model.len();
    let mut sim = Simulation::new(model, scheduler, (), 0.0);
    let name = sim.scheduler.name();
    let mut pending = Vec::new();
    group.bench_function(format!("{name}/N={n}/phi={phi}"), |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for _ in 0..iters {
                sim.run(Stop::Collisions(BATCH));
                pending.push(sim.scheduler.pending());
            }
            start.elapsed()
        })
    });
    let mean = pending.iter().sum::<usize>() as f64 / pending.len().max(1) as f64 / n as f64;
    let max = pending.iter().copied().max().unwrap_or(0) as f64 / n as f64;
    let event = std::mem::size_of::<edmd_core::Event>() as f64;
    let model = sim.model.memory_bytes() as f64 / n as f64;
    eprintln!(
        "{name}, N = {n}, φ = {phi}: cells {:?}; model {model:.1} B/disc (disc + link {} B); \
         pending events {mean:.2}/disc mean, {max:.2} max ({event} B each) → {:.0} B/disc mean, {:.0} max",
        sim.model.cells(),
        Discs::<Elastic>::BYTES_PER_DISC,
        model + mean * event,
        model + max * event,
    );
    sim.rebase();
    sim.model
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("discs");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements(BATCH));
    for n in [10_000usize, 100_000] {
        for phi in [0.3, 0.6] {
            let model = fluid(n, phi);
            let model = measure(&mut group, model, EarliestEventQueue::new(), phi);
            measure(&mut group, model, EventHeap::new(), phi);
        }
    }
    group.finish();
}

// The macro's generated function has no doc comment of its own.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::bench);
}
use group::benches;
criterion_main!(benches);
