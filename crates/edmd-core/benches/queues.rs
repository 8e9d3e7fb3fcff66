//! Queue micro-benchmarks: the "hold" model of priority-queue studies, with no geometry.
//!
//! Every particle has one pending event at its own next time; carrying it out moves that
//! particle's next time forward by an exponential waiting time (mean 1) and predicts it again,
//! so each step is one pop and one re-insert — the queue's share of an event-driven run.
//! Compares the earliest-event 4-ary heap, the calendar queue and the lazy-deletion binary heap
//! at N = 10³ … 10⁶; throughput is events per second.
//!
//! `cargo bench -p edmd-core --bench queues` (about a minute).
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use edmd_core::{
    CalendarQueue, EarliestEventQueue, Event, EventHeap, LadderQueue, Model, Observer, Outcome,
    Scheduler, Simulation, Stop,
};
use std::time::Duration;

/// As in the `edmd` binary: huge pages for the large arrays (edmd_core::alloc).
#[global_allocator]
static ALLOCATOR: edmd_core::alloc::HugePages = edmd_core::alloc::HugePages;

/// N independent Poisson clocks.
struct Hold {
    next: Vec<f64>,
    count: Vec<u32>,
    state: Vec<u64>,
}

/// SplitMix64: a deterministic, dependency-free stream per particle.
fn splitmix(s: &mut u64) -> f64 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    // Uniform in (0, 1], then exponential with mean 1.
    let u = ((z >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64);
    -u.ln()
}

impl Hold {
    fn new(n: usize) -> Self {
        let mut state: Vec<u64> = (0..n as u64).map(|i| i * 7919 + 1).collect();
        let next = state.iter_mut().map(splitmix).collect();
        Self {
            next,
            count: vec![0; n],
            state,
        }
    }
}

impl Model for Hold {
    fn len(&self) -> usize {
        self.next.len()
    }
    fn counter(&self, i: usize) -> u32 {
        self.count[i]
    }
    fn predict<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
        sink(Event::wall(self.next[i], i, self.count[i], 0));
    }
    fn predict_all<F: FnMut(Event)>(&self, sink: &mut F) {
        for i in 0..self.len() {
            self.predict(i, sink);
        }
    }
    fn execute<O: Observer>(&mut self, e: &Event, _observer: &mut O) -> Outcome {
        let i = e.i as usize;
        self.next[i] = e.time + splitmix(&mut self.state[i]);
        self.count[i] = self.count[i].wrapping_add(1);
        Outcome::One(i)
    }
    fn synchronise(&mut self, _t: f64) {}
    fn rebase(&mut self, shift: f64) {
        for t in &mut self.next {
            *t -= shift;
        }
    }
    fn kinetic_energy(&self) -> f64 {
        0.0
    }
    /// Clocks lose no energy: without this the collapse detector's per-particle record (the
    /// safe default for a model that does not say) would be measured with the queue — at
    /// N = 10⁵ it halved the calendar's rate.
    fn dissipative(&self) -> bool {
        false
    }
}

fn group<S: Scheduler<Hold>>(c: &mut Criterion, name: &str, make: fn() -> S) {
    let mut g = c.benchmark_group(format!("hold/{name}"));
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(1));
    let k = 200_000u64;
    g.throughput(Throughput::Elements(k));
    for n in [1_000usize, 10_000, 100_000, 1_000_000] {
        let mut sim = Simulation::new(Hold::new(n), make(), (), 0.0);
        sim.run(Stop::Collisions(2 * n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| sim.run(Stop::Collisions(k)))
        });
    }
    g.finish();
}

fn queues(c: &mut Criterion) {
    group(c, "earliest_event_queue", EarliestEventQueue::new);
    group(c, "calendar", CalendarQueue::new);
    group(c, "ladder", LadderQueue::new);
    group(c, "event_heap", EventHeap::new);
}

criterion_group!(benches, queues);
criterion_main!(benches);
