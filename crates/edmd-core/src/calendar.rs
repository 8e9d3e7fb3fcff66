//! An O(1) calendar queue of one pending event per particle (after Paul, J. Comput. Phys. 221,
//! 615 (2007), as used in Smallenburg's EDMD codes).
//!
//! Time is cut into buckets of width `w`. A particle's entry (its earliest predicted event) sits
//! in the bucket of its time: a ring of `B` buckets covers the near future, an overflow list
//! holds the rest. Only the current bucket is kept ordered — as a small indexed binary heap by
//! the full event order — so inserting or moving an entry costs O(1) and finding the next one
//! costs O(log of the bucket's size), independent of N when `w` matches the event rate.
//! Every bucket holds a single time range, so events leave in exactly the order of
//! [`crate::Event`]: the sequence is bit-identical to the other schedulers'.

use crate::event::Event;
use crate::model::{Model, Outcome};
use crate::scheduler::{earliest, Scheduler};

const NONE: u32 = u32::MAX;

/// Where a particle's entry is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    /// No event (time = ∞).
    Nowhere,
    /// In the current bucket's heap.
    Current,
    /// In ring bucket number `k` (absolute index).
    Bucket(u64),
    /// Beyond the ring.
    Overflow,
}

/// The calendar queue; see the module docs.
#[derive(Debug, Clone, Default)]
pub struct CalendarQueue {
    entry: Vec<Event>,
    place: Vec<Place>,
    next: Vec<u32>,
    prev: Vec<u32>,
    heads: Vec<u32>,
    overflow: u32,
    overflow_min: u64,
    in_ring: usize,
    current: Vec<u32>,
    heap_pos: Vec<u32>,
    base: f64,
    inv_width: f64,
    bucket: u64,
    mask: u64,
}

impl CalendarQueue {
    /// An empty queue; the bucket width is chosen from the event times at every rebuild.
    pub fn new() -> Self {
        Self::default()
    }

    #[inline]
    fn index_of(&self, t: f64) -> u64 {
        let x = (t - self.base) * self.inv_width;
        if x <= 0.0 {
            0
        } else if x >= 1.8e19 {
            u64::MAX / 2
        } else {
            x as u64
        }
    }

    // ---- intrusive lists (ring buckets and the overflow) ----

    #[inline]
    fn push_list(&mut self, head: ListHead, p: u32) {
        let h = match head {
            ListHead::Ring(slot) => self.heads[slot],
            ListHead::Overflow => self.overflow,
        };
        self.next[p as usize] = h;
        self.prev[p as usize] = NONE;
        if h != NONE {
            self.prev[h as usize] = p;
        }
        match head {
            ListHead::Ring(slot) => self.heads[slot] = p,
            ListHead::Overflow => self.overflow = p,
        }
    }

    #[inline]
    fn unlink(&mut self, head: ListHead, p: u32) {
        let (n, pr) = (self.next[p as usize], self.prev[p as usize]);
        if pr != NONE {
            self.next[pr as usize] = n;
        } else {
            match head {
                ListHead::Ring(slot) => self.heads[slot] = n,
                ListHead::Overflow => self.overflow = n,
            }
        }
        if n != NONE {
            self.prev[n as usize] = pr;
        }
    }

    // ---- the current bucket: an indexed binary heap ----

    #[inline]
    fn less(&self, a: u32, b: u32) -> bool {
        self.entry[a as usize] < self.entry[b as usize]
    }

    #[inline]
    fn heap_place(&mut self, k: usize, p: u32) {
        self.current[k] = p;
        self.heap_pos[p as usize] = k as u32;
    }

    fn sift_up(&mut self, mut k: usize) {
        let p = self.current[k];
        while k > 0 {
            let parent = (k - 1) / 2;
            let q = self.current[parent];
            if !self.less(p, q) {
                break;
            }
            self.heap_place(k, q);
            k = parent;
        }
        self.heap_place(k, p);
    }

    fn sift_down(&mut self, mut k: usize) {
        let n = self.current.len();
        let p = self.current[k];
        loop {
            let l = 2 * k + 1;
            if l >= n {
                break;
            }
            let c = if l + 1 < n && self.less(self.current[l + 1], self.current[l]) {
                l + 1
            } else {
                l
            };
            let q = self.current[c];
            if !self.less(q, p) {
                break;
            }
            self.heap_place(k, q);
            k = c;
        }
        self.heap_place(k, p);
    }

    fn heap_push(&mut self, p: u32) {
        self.current.push(p);
        let k = self.current.len() - 1;
        self.heap_place(k, p);
        self.sift_up(k);
    }

    fn heap_remove(&mut self, p: u32) {
        let k = self.heap_pos[p as usize] as usize;
        let last = self.current.pop().unwrap_or(NONE);
        if k < self.current.len() {
            self.heap_place(k, last);
            self.sift_up(k);
            let k = self.heap_pos[last as usize] as usize;
            self.sift_down(k);
        }
    }

    // ---- placing entries ----

    fn detach(&mut self, p: u32) {
        match self.place[p as usize] {
            Place::Nowhere => {}
            Place::Current => self.heap_remove(p),
            Place::Bucket(k) => {
                self.unlink(ListHead::Ring((k & self.mask) as usize), p);
                self.in_ring -= 1;
            }
            Place::Overflow => self.unlink(ListHead::Overflow, p),
        }
        self.place[p as usize] = Place::Nowhere;
    }

    fn attach(&mut self, p: u32) {
        let t = self.entry[p as usize].time;
        if t == f64::INFINITY {
            self.place[p as usize] = Place::Nowhere;
            return;
        }
        let k = self.index_of(t).max(self.bucket);
        if k == self.bucket {
            self.place[p as usize] = Place::Current;
            self.heap_push(p);
        } else if k - self.bucket < self.heads.len() as u64 {
            self.place[p as usize] = Place::Bucket(k);
            self.push_list(ListHead::Ring((k & self.mask) as usize), p);
            self.in_ring += 1;
        } else {
            self.place[p as usize] = Place::Overflow;
            self.push_list(ListHead::Overflow, p);
            self.overflow_min = self.overflow_min.min(k);
        }
    }

    #[inline]
    fn set(&mut self, p: usize, e: Event) {
        self.detach(p as u32);
        self.entry[p] = e;
        self.attach(p as u32);
    }

    /// Moves overflow entries that the ring now covers into their buckets.
    fn drain_overflow(&mut self) {
        let mut p = self.overflow;
        self.overflow = NONE;
        self.overflow_min = u64::MAX;
        while p != NONE {
            let n = self.next[p as usize];
            self.place[p as usize] = Place::Nowhere;
            self.attach(p);
            p = n;
        }
    }

    /// Makes the current bucket non-empty if any entry exists; false if the queue is empty.
    fn advance(&mut self) -> bool {
        while self.current.is_empty() {
            if self.in_ring == 0 {
                if self.overflow == NONE {
                    return false;
                }
                // Nothing near: jump to the earliest far entry.
                self.bucket = self.overflow_min;
                self.drain_overflow();
                continue;
            }
            self.bucket += 1;
            // Drain only when the earliest far entry is due, not as soon as the ring could
            // hold it: a drain walks the whole overflow list, and draining at the first
            // coverable entry did so almost every bucket (6 re-attaches per collision in a
            // 10⁵-rod chain). Draining at the due bucket moves a full ring's worth at once, so
            // the next drain is at least a lap away.
            if self.overflow_min <= self.bucket {
                self.drain_overflow();
            }
            let slot = (self.bucket & self.mask) as usize;
            let mut p = self.heads[slot];
            self.heads[slot] = NONE;
            while p != NONE {
                let n = self.next[p as usize];
                self.in_ring -= 1;
                self.place[p as usize] = Place::Current;
                self.heap_push(p);
                p = n;
            }
        }
        true
    }
}

#[derive(Debug, Clone, Copy)]
enum ListHead {
    Ring(usize),
    Overflow,
}

impl<M: Model> Scheduler<M> for CalendarQueue {
    fn rebuild(&mut self, model: &M) {
        let n = model.len();
        self.entry = (0..n).map(|p| earliest(model, p)).collect();
        let finite: Vec<f64> = self
            .entry
            .iter()
            .map(|e| e.time)
            .filter(|t| t.is_finite())
            .collect();
        let now = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let mean = if finite.is_empty() {
            0.0
        } else {
            finite.iter().map(|t| t - now).sum::<f64>() / finite.len() as f64
        };
        // About one entry per bucket where events are dense; the ring spans ~2× the mean
        // look-ahead of the entries. Measured with callgrind (instructions per collision,
        // width in units of mean look-ahead / N): 1D chain N = 10⁵: 0.25 → 830, 0.5 → 814,
        // 1 → 829, 2 → 862, 4 → 903; discs N = 10⁴ φ = 0.6: 3 847, 3 799, 3 812, 3 858, 3 919.
        // The optimum is flat between 0.5 and 1; 1 keeps fewer empty buckets to step over and
        // less in the overflow list.
        let width = if mean > 0.0 && n > 0 {
            mean / n as f64
        } else {
            1.0
        };
        let buckets = (2 * n).next_power_of_two().max(16);
        self.base = if now.is_finite() { now } else { 0.0 };
        self.inv_width = 1.0 / width;
        self.bucket = 0;
        self.mask = buckets as u64 - 1;
        self.heads = vec![NONE; buckets];
        self.next = vec![NONE; n];
        self.prev = vec![NONE; n];
        self.place = vec![Place::Nowhere; n];
        self.heap_pos = vec![0; n];
        self.current.clear();
        self.overflow = NONE;
        self.overflow_min = u64::MAX;
        self.in_ring = 0;
        for p in 0..n as u32 {
            self.attach(p);
        }
    }

    #[inline]
    fn next(&mut self, model: &M, horizon: f64) -> Option<Event> {
        loop {
            if !self.advance() {
                return None;
            }
            let p = self.current[0] as usize;
            let e = self.entry[p];
            if !model.is_current(&e) {
                let fresh = earliest(model, p);
                self.set(p, fresh);
                continue;
            }
            return (e.time <= horizon).then_some(e);
        }
    }

    #[inline]
    fn update(&mut self, model: &M, outcome: Outcome) {
        match outcome {
            Outcome::One(i) | Outcome::Regrouped(i) => {
                let e = earliest(model, i);
                self.set(i, e);
            }
            Outcome::Two(i, j) => {
                let e = earliest(model, i);
                self.set(i, e);
                let e = earliest(model, j);
                self.set(j, e);
            }
        }
    }

    fn pending(&self) -> usize {
        self.entry.len()
    }

    fn name(&self) -> &'static str {
        "calendar queue"
    }
}
