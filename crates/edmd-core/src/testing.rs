//! Models and helpers that the queues' unit tests share.

use crate::event::Event;
use crate::model::{Model, Outcome};
use crate::observe::Observer;
use crate::scheduler::Scheduler;

/// Particles that each fire at a fixed, increasing list of times (a wall event each, then
/// nothing): a model whose event times can be spread as wide as a test likes.
#[derive(Clone)]
pub(crate) struct Timers {
    pub(crate) times: Vec<Vec<f64>>,
    pub(crate) count: Vec<u32>,
}

impl Timers {
    /// Timers firing at `times[i]`, none fired yet.
    pub(crate) fn new(times: Vec<Vec<f64>>) -> Self {
        Timers {
            count: vec![0; times.len()],
            times,
        }
    }
}

impl Model for Timers {
    fn len(&self) -> usize {
        self.times.len()
    }
    fn counter(&self, i: usize) -> u32 {
        self.count[i]
    }
    fn predict<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
        if let Some(&t) = self.times[i].get(self.count[i] as usize) {
            sink(Event::wall(t, i, self.count[i], 0));
        }
    }
    fn predict_all<F: FnMut(Event)>(&self, sink: &mut F) {
        for i in 0..self.len() {
            self.predict(i, sink);
        }
    }
    fn execute<O: Observer>(&mut self, e: &Event, _: &mut O) -> Outcome {
        self.count[e.i as usize] += 1;
        Outcome::One(e.i as usize)
    }
    fn synchronise(&mut self, _: f64) {}
    fn rebase(&mut self, _: f64) {}
    fn kinetic_energy(&self) -> f64 {
        0.0
    }
}

/// Every event `s` hands out for `m`, to the end, as (time bits, particle, counter); checks
/// that the times never go back.
pub(crate) fn order<M: Model, S: Scheduler<M>>(mut s: S, mut m: M) -> Vec<(u64, u32, u32)> {
    s.rebuild(&m);
    let mut out = Vec::new();
    while let Some(e) = s.next(&m, f64::INFINITY) {
        assert!(out
            .last()
            .is_none_or(|l: &(u64, u32, u32)| f64::from_bits(l.0) <= e.time));
        out.push((e.time.to_bits(), e.i, e.count_i));
        let o = m.execute(&e, &mut ());
        s.update(&m, o);
    }
    out
}
