//! Collisions per second of an elastic chain between walls (`cargo bench -p edmd-1d`).
//! Throughput is reported in elements per second = collisions per second.
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use edmd_1d::Scene;
use edmd_core::{AllPairs, EarliestEventQueue, Elastic, EventHeap, Simulation, Stop};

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

fn elastic_chain(c: &mut Criterion) {
    let mut g = c.benchmark_group("elastic_chain_heap");
    g.sample_size(20);
    for n in [1_000usize, 100_000] {
        let p = chain_scene(n);
        let mut sim = Simulation::new(p.chain(Elastic), EventHeap::new(), (), 0.0);
        sim.run(Stop::Collisions(10 * n as u64)); // equilibrate
        let k = 200_000u64;
        g.throughput(Throughput::Elements(k));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| sim.run(Stop::Collisions(k)))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("elastic_chain_earliest_event_queue");
    g.sample_size(20);
    for n in [1_000usize, 100_000] {
        let p = chain_scene(n);
        let mut sim = Simulation::new(p.chain(Elastic), EarliestEventQueue::new(), (), 0.0);
        sim.run(Stop::Collisions(10 * n as u64)); // equilibrate
        let k = 1_000_000u64;
        g.throughput(Throughput::Elements(k));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| sim.run(Stop::Collisions(k)))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("elastic_chain_all_pairs");
    g.sample_size(10);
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
