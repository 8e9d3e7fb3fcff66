//! Collisions per second of equilibrated hard-disc fluids in a periodic box — the issue's
//! figures: N = 10⁴ and 10⁵ at area fractions 0.3 and 0.6, and N = 10⁶ at 0.6 — with the cell
//! list under the earliest-event queue (`"queue"`), the calendar queue, the ladder queue (the
//! default `"auto"` takes the calendar below 10⁵ discs, the ladder from there) and (at
//! N = 10⁴ only) the lazy-deletion event heap; plus the all-pairs reference scan at
//! N = 500. Each system starts on a hexagonal lattice and runs 20 collisions per disc (2 at
//! N = 10⁶) to melt it before anything is timed; a timed iteration is 20 000 collisions of the
//! same, continuing run. Also prints the memory per disc (disc state, cell link, cell heads and
//! pending events), and times storing a scattered store of 10⁵ discs in cell order
//! (`Model::renumber`).
//!
//! `cargo bench -p edmd-2d` (about three minutes on a loaded machine, most of it building the
//! N = 10⁶ fluid).

use criterion::{criterion_main, BatchSize, Criterion, SamplingMode, Throughput};
use edmd_2d::generate::{hexagonal_fluid, shuffled};
use edmd_2d::Discs;
use edmd_core::{
    AllPairs, CalendarQueue, EarliestEventQueue, Elastic, EventHeap, LadderQueue, Model, Scheduler,
    Simulation, Stop,
};
use std::time::{Duration, Instant};

const BATCH: u64 = 20_000;

/// An equilibrated fluid (as a model with clocks on a fresh origin), `eq` collisions per disc.
fn fluid(n: usize, phi: f64, eq: u64) -> Discs<Elastic> {
    let system = hexagonal_fluid(n, phi, 1.0, 1.0, 1).expect("a hexagonal fluid at φ ≤ 0.6");
    let model = Discs::new(&system, Elastic).expect("a valid system");
    let mut sim = Simulation::new(model, EarliestEventQueue::new(), (), 0.0);
    sim.run(Stop::Collisions(eq * n as u64));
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

/// A group of ten flat samples over two seconds: every iteration is long.
fn flat_group<'a>(
    c: &'a mut Criterion,
    name: &str,
    warm_up: Duration,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(warm_up)
        .measurement_time(Duration::from_secs(2));
    group
}

fn bench(c: &mut Criterion) {
    let mut group = flat_group(c, "discs", Duration::from_millis(300));
    group.throughput(Throughput::Elements(BATCH));

    for (n, phi, eq) in [
        (10_000usize, 0.3, 20),
        (10_000, 0.6, 20),
        (100_000, 0.3, 20),
        (100_000, 0.6, 20),
        (1_000_000, 0.6, 2),
    ] {
        let model = fluid(n, phi, eq);
        let model = measure(&mut group, model, EarliestEventQueue::new(), phi);
        let model = measure(&mut group, model, CalendarQueue::new(), phi);
        let model = measure(&mut group, model, LadderQueue::new(), phi);
        if n == 10_000 {
            measure(&mut group, model, EventHeap::new(), phi);
        }
    }
    group.finish();
    // The O(N²) reference: each step predicts all N (N − 1) / 2 pairs.
    let mut group = flat_group(c, "discs_all_pairs", Duration::from_millis(200));
    let n = 500;
    let mut sim = Simulation::new(fluid(n, 0.6, 5), AllPairs, (), 0.0);
    let k = 200;
    group.throughput(Throughput::Elements(k));
    group.bench_function(format!("all-pairs/N={n}/phi=0.6"), |b| {
        b.iter(|| sim.run(Stop::Collisions(k)))
    });
    group.finish();
    // Storing a scattered store (a shuffled lattice, as a long run leaves it) in cell order:
    // what each move of the time origin adds from 2·10⁴ discs up.
    let mut group = flat_group(c, "discs_renumber", Duration::from_millis(200));
    let n = 100_000;
    let system = shuffled(
        hexagonal_fluid(n, 0.6, 1.0, 1.0, 1).expect("a hexagonal fluid"),
        2,
    );
    let scattered = Discs::new(&system, Elastic)
        .expect("a valid system")
        .with_renumbering(true);
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function(format!("renumber/N={n}/phi=0.6/shuffled"), |b| {
        b.iter_batched_ref(
            || scattered.clone(),
            |m| m.renumber(|_, _| {}),
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

// The macro's generated function has no doc comment of its own.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::bench);
}
use group::benches;

/// As in the `edmd` binary: huge pages for the large arrays (edmd_core::alloc).
#[global_allocator]
static ALLOCATOR: edmd_core::alloc::HugePages = edmd_core::alloc::HugePages;

criterion_main!(benches);
