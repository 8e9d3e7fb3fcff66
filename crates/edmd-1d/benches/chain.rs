//! Collisions per second of an elastic chain between walls (`cargo bench -p edmd-1d`, about a
//! minute): the lazy-deletion heap, the earliest-event queue and the calendar queue at N = 10³
//! and 10⁵ (the issue's 1D figure is N = 10⁵), and the all-pairs reference scan at N = 10³.
//! Throughput is reported in elements per second = collisions per second.
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use edmd_1d::Scene;
use edmd_core::{
    AllPairs, CalendarQueue, EarliestEventQueue, Elastic, EventHeap, LadderQueue, Scheduler,
    Simulation, Stop,
};
use std::time::Duration;

/// As in the `edmd` binary: huge pages for the large arrays (edmd_core::alloc).
#[global_allocator]
static ALLOCATOR: edmd_core::alloc::HugePages = edmd_core::alloc::HugePages;

fn chain_scene(n: usize) -> edmd_1d::scene::Prepared {
    let text = format!(
        r#"{{"dimension": 1, "box": {{"length": {l}}}, "radius": 0.25,
            "generate": {{"count": {n}, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
            "seed": 1, "stop": {{"collisions": 1}}}}"#,
        l = 2.0 * n as f64
    );
    Scene::parse(&text)
        .and_then(|s| s.prepare())
        .expect("benchmark scene is valid")
}

/// Times batches of `k` collisions under the scheduler `make` builds, at N = 10³ and 10⁵.
fn group<S: Scheduler<edmd_1d::Chain<Elastic>>>(
    c: &mut Criterion,
    name: &str,
    make: fn() -> S,
    k: u64,
) {
    let mut g = c.benchmark_group(name);
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for n in [1_000usize, 100_000] {
        let p = chain_scene(n);
        let mut sim = Simulation::new(p.chain(Elastic), make(), (), 0.0);
        sim.run(Stop::Collisions(10 * n as u64)); // equilibrate
        g.throughput(Throughput::Elements(k));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| sim.run(Stop::Collisions(k)))
        });
    }
    g.finish();
}

fn elastic_chain(c: &mut Criterion) {
    group(c, "elastic_chain_heap", EventHeap::new, 200_000);
    group(
        c,
        "elastic_chain_earliest_event_queue",
        EarliestEventQueue::new,
        1_000_000,
    );
    group(c, "elastic_chain_calendar", CalendarQueue::new, 1_000_000);
    group(c, "elastic_chain_ladder", LadderQueue::new, 1_000_000);
    let mut g = c.benchmark_group("elastic_chain_all_pairs");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    let n = 1_000usize;
    let p = chain_scene(n);
    let mut sim = Simulation::new(p.chain(Elastic), AllPairs, (), 0.0);
    let k = 2_000u64;
    g.throughput(Throughput::Elements(k));
    g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
        b.iter(|| sim.run(Stop::Collisions(k)))
    });
    g.finish();
}

criterion_group!(benches, elastic_chain);
criterion_main!(benches);
