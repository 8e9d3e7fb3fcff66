//! Schedulers: which event comes next.
//!
//! - [`EventHeap`]: every predicted event in a binary heap, stale ones recognised by collision
//!   counters when they surface; O(log N) per event.
//! - [`AllPairs`]: the reference method, a scan of every pair every step; O(N²) per event, kept
//!   because it is simple enough to trust and so checks the others.
//!
//! Both order events by [`Event`]'s total order, so on the same model they carry out the same
//! events in the same order, bit for bit.

use crate::event::{Event, EventKind};
use crate::model::{Model, Outcome};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Decides which event comes next.
pub trait Scheduler<M: Model> {
    /// Forgets everything and predicts from the model's current state.
    fn rebuild(&mut self, model: &M);
    /// Removes and returns the earliest valid event if it happens no later than `horizon`:
    /// the caller carries it out and reports with [`Scheduler::update`], or hands it back with
    /// [`Scheduler::put_back`].
    fn next(&mut self, model: &M, horizon: f64) -> Option<Event>;
    /// Takes back `e`, which [`Scheduler::next`] has just returned and which was not carried
    /// out (the run only asked whether any event is left): the next call of `next` returns it
    /// again. By default the schedule is predicted anew from the model, which is always right
    /// but costs O(N); the queues here override it with what their `next` took.
    fn put_back(&mut self, model: &M, e: Event) {
        let _ = e;
        self.rebuild(model);
    }
    /// Learns what an executed event changed.
    fn update(&mut self, model: &M, outcome: Outcome);
    /// Events held (valid or stale), for memory accounting.
    fn pending(&self) -> usize;
    /// A short name for reports.
    fn name(&self) -> &'static str;
}

/// A binary heap of all predicted events with lazy deletion.
#[derive(Debug, Clone, Default)]
pub struct EventHeap {
    heap: BinaryHeap<Reverse<Event>>,
    limit: usize,
}

impl EventHeap {
    /// An empty heap.
    pub fn new() -> Self {
        Self::default()
    }

    #[inline]
    fn push(&mut self, e: Event) {
        self.heap.push(Reverse(e));
    }

    /// Drops stale events when they make up most of the heap, so memory stays O(N).
    fn compact<M: Model>(&mut self, model: &M) {
        if self.heap.len() > self.limit {
            self.heap.retain(|Reverse(e)| model.is_current(e));
            self.limit = (2 * self.heap.len()).max(self.limit);
        }
    }
}

impl<M: Model> Scheduler<M> for EventHeap {
    fn rebuild(&mut self, model: &M) {
        self.heap.clear();
        for i in 0..model.len() {
            // Each pair is reported by both partners; keep it once, from the smaller index.
            model.predict(i, &mut |e: Event| {
                if e.kind != EventKind::Pair || e.i as usize == i {
                    self.heap.push(Reverse(e));
                }
            });
        }
        self.limit = (4 * self.heap.len()).max(16 * model.len()).max(1024);
    }

    #[inline]
    fn next(&mut self, model: &M, horizon: f64) -> Option<Event> {
        while let Some(&Reverse(top)) = self.heap.peek() {
            if !model.is_current(&top) {
                self.heap.pop();
                continue;
            }
            if top.time > horizon {
                return None;
            }
            self.heap.pop();
            return Some(top);
        }
        None
    }

    #[inline]
    fn update(&mut self, model: &M, outcome: Outcome) {
        match outcome {
            Outcome::One(i) => model.predict(i, &mut |e| self.push(e)),
            Outcome::Two(i, j) => {
                model.predict(i, &mut |e| self.push(e));
                // The pair (i, j) itself was just reported by i.
                model.predict(j, &mut |e: Event| {
                    if !(e.kind == EventKind::Pair && (e.i as usize == i || e.j as usize == i)) {
                        self.push(e);
                    }
                });
            }
            Outcome::Regrouped(i) => model.predict_regrouped(i, &mut |e| self.push(e)),
        }
        self.compact(model);
    }

    /// The heap's `next` popped `e`: it goes back in (the heap orders by the event alone, so
    /// it comes out again where it would have).
    fn put_back(&mut self, _model: &M, e: Event) {
        self.push(e);
    }

    fn pending(&self) -> usize {
        self.heap.len()
    }

    fn name(&self) -> &'static str {
        "heap"
    }
}

/// The reference scheduler: every step, predict every pair and every boundary event from
/// scratch and take the earliest. O(N²) per event.
#[derive(Debug, Clone, Copy, Default)]
pub struct AllPairs;

impl<M: Model> Scheduler<M> for AllPairs {
    fn rebuild(&mut self, _model: &M) {}

    fn next(&mut self, model: &M, horizon: f64) -> Option<Event> {
        let mut best: Option<Event> = None;
        model.predict_all(&mut |e: Event| {
            if best.is_none_or(|b| e < b) {
                best = Some(e);
            }
        });
        best.filter(|e| e.time <= horizon)
    }

    fn update(&mut self, _model: &M, _outcome: Outcome) {}

    /// Nothing to take back: every `next` scans the model afresh.
    fn put_back(&mut self, _model: &M, _e: Event) {}

    fn pending(&self) -> usize {
        0
    }

    fn name(&self) -> &'static str {
        "all-pairs"
    }
}

/// One pending event per particle — its earliest — in an indexed 4-ary heap of N entries
/// (after Smallenburg's "single event" EDMD).
///
/// A particle's entry is never later than its earliest valid event: when it executes, both
/// participants are predicted again; a pair event is kept only by the particle that predicted
/// it, and the partner's own (now possibly later) entry surfaces as stale and is predicted again
/// then. Every popped stale entry is replaced by its owner's fresh prediction, so the earliest
/// valid event overall always reaches the front, and ties resolve by [`Event`]'s order: the
/// sequence is the same as [`EventHeap`]'s. Memory is one event per particle.
///
/// The heap stores `(time, particle)` slots inline, four children to a node, so a sift touches
/// one or two cache lines per level; the full event is consulted only to break exact time ties.
#[derive(Debug, Clone, Default)]
pub struct EarliestEventQueue {
    entry: Vec<Event>,
    heap: Vec<Slot>,
    pos: Vec<u32>,
}

#[derive(Debug, Clone, Copy)]
struct Slot {
    time: f64,
    p: u32,
}

/// The earliest event of particle `p` (or [`Event::NEVER`]): the one entry per particle that the
/// earliest-event schedulers keep ([`Model::earliest`]).
#[inline]
pub(crate) fn earliest<M: Model>(model: &M, p: usize) -> Event {
    model.earliest(p)
}

/// A scheduler that keeps one entry per particle, its earliest event, and replaces it whole:
/// the earliest-event queue, the calendar and the ladder.
pub(crate) trait EntryPerParticle {
    /// Replaces particle `p`'s entry with `e`.
    fn replace(&mut self, p: usize, e: Event);
    /// The particle whose entry comes first, and the entry; `None` when no entry is left.
    fn first(&mut self) -> Option<(usize, Event)>;
    /// Tells the model which entries probably come after the first (none by default).
    fn look_ahead<M: Model>(&self, _model: &M) {}
}

/// [`Scheduler::next`] of the [`EntryPerParticle`] queues: the first entry, unless it went
/// stale (a participant's counter moved since), in which case its owner's earliest event
/// replaces it and the queue is asked again. The entry stays until `update` predicts its
/// participants (the owner is one).
#[inline(always)]
pub(crate) fn next_entry<M: Model, Q: EntryPerParticle>(
    queue: &mut Q,
    model: &M,
    horizon: f64,
) -> Option<Event> {
    loop {
        let (p, e) = queue.first()?;
        if !model.is_current(&e) {
            queue.replace(p, earliest(model, p));
            continue;
        }
        queue.look_ahead(model);
        return (e.time <= horizon).then_some(e);
    }
}

/// Whether an entry of time `ta` comes before one of time `tb` in the event order
/// ([`Event`]'s `Ord`, from the parts the queues keep): the times decide but for an exact tie
/// (or a NaN, which orders after every time and equal to itself), which the entries' tie keys
/// ([`Event::tie`], from `tie_a` and `tie_b`) settle. Only the keys are built, not the whole
/// events, whose compare would test the times again: in a wave of simultaneous events every
/// compare of a bucket's heap is a tie (the calendar took 2 700 instructions a collision on
/// 2 000 beads at equal gaps and speeds hitting a wall, the event heap 1 000). The rule is
/// `Event::cmp`'s, written again for a bool: one three-way function serving both cost the
/// wave 2 213 instructions a collision against 1 746, and the event heap 1 060 against 1 012.
#[inline(always)]
pub(crate) fn earlier(
    ta: f64,
    tb: f64,
    tie_a: impl FnOnce() -> (u64, u32),
    tie_b: impl FnOnce() -> (u64, u32),
) -> bool {
    if ta < tb {
        true
    } else if ta > tb {
        false
    } else {
        match (ta.is_nan(), tb.is_nan()) {
            (false, true) => true,
            (true, false) => false,
            _ => tie_a() < tie_b(),
        }
    }
}

/// [`Scheduler::update`] of the [`EntryPerParticle`] queues: the earliest events of the
/// particles an event changed replace their entries. For a pair both predictions come first
/// (they do not read the queue), so that the two moves that follow have their buckets' heads
/// on the way.
#[inline(always)]
pub(crate) fn replace_entries<M: Model, Q: EntryPerParticle>(
    queue: &mut Q,
    model: &M,
    outcome: Outcome,
) {
    match outcome {
        Outcome::One(i) => queue.replace(i, earliest(model, i)),
        Outcome::Regrouped(i) => queue.replace(i, model.earliest_regrouped(i)),
        Outcome::Two(i, j) => {
            let ei = model.earliest_after(i, j);
            let ej = model.earliest_after(j, i);
            queue.replace(i, ei);
            queue.replace(j, ej);
        }
    }
}

impl EntryPerParticle for EarliestEventQueue {
    #[inline]
    fn replace(&mut self, p: usize, e: Event) {
        let old = self.entry[p];
        self.entry[p] = e;
        let k = self.pos[p] as usize;
        self.heap[k].time = e.time;
        if e < old {
            self.sift_up(k);
        } else {
            self.sift_down(k);
        }
    }

    #[inline(always)]
    fn first(&mut self) -> Option<(usize, Event)> {
        let p = self.heap.first()?.p as usize;
        let e = self.entry[p];
        (e.time != f64::INFINITY).then_some((p, e))
    }
}

const ARITY: usize = 4;

impl EarliestEventQueue {
    /// An empty queue.
    pub fn new() -> Self {
        Self::default()
    }

    #[inline]
    fn less(&self, a: Slot, b: Slot) -> bool {
        a.time < b.time || (a.time == b.time && self.entry[a.p as usize] < self.entry[b.p as usize])
    }

    #[inline]
    fn place(&mut self, k: usize, s: Slot) {
        self.heap[k] = s;
        self.pos[s.p as usize] = k as u32;
    }

    #[inline]
    fn sift_up(&mut self, mut k: usize) {
        let s = self.heap[k];
        while k > 0 {
            let parent = (k - 1) / ARITY;
            let q = self.heap[parent];
            if !self.less(s, q) {
                break;
            }
            self.place(k, q);
            k = parent;
        }
        self.place(k, s);
    }

    #[inline]
    fn sift_down(&mut self, mut k: usize) {
        let n = self.heap.len();
        let s = self.heap[k];
        loop {
            let first = ARITY * k + 1;
            if first >= n {
                break;
            }
            // The children as one slice: one bounds check, not one per compare.
            let kids = &self.heap[first..(first + ARITY).min(n)];
            let mut best = 0;
            let mut q = kids[0];
            for (m, &cand) in kids.iter().enumerate().skip(1) {
                if self.less(cand, q) {
                    best = m;
                    q = cand;
                }
            }
            let c = first + best;
            if !self.less(q, s) {
                break;
            }
            self.place(k, q);
            k = c;
        }
        self.place(k, s);
    }
}

impl<M: Model> Scheduler<M> for EarliestEventQueue {
    fn rebuild(&mut self, model: &M) {
        let n = model.len();
        // Refilled in place: a rebuild happens at every time-origin move, inside the event
        // loop, which allocates nothing.
        self.entry.clear();
        self.entry.extend((0..n).map(|p| earliest(model, p)));
        self.heap.clear();
        self.heap
            .extend(self.entry.iter().enumerate().map(|(p, e)| Slot {
                time: e.time,
                p: p as u32,
            }));
        self.pos.clear();
        self.pos.extend(0..n as u32);
        for k in (0..n.div_ceil(ARITY)).rev() {
            self.sift_down(k);
        }
    }

    #[inline]
    fn next(&mut self, model: &M, horizon: f64) -> Option<Event> {
        next_entry(self, model, horizon)
    }

    /// Nothing to take back: `next` leaves the entry in place until `update` replaces it.
    fn put_back(&mut self, _model: &M, _e: Event) {}

    #[inline]
    fn update(&mut self, model: &M, outcome: Outcome) {
        replace_entries(self, model, outcome);
    }

    fn pending(&self) -> usize {
        self.entry.len()
    }

    fn name(&self) -> &'static str {
        "earliest-event queue"
    }
}
