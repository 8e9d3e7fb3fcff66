//! An O(1) calendar queue of one pending event per particle (after Paul, J. Comput. Phys. 221,
//! 615 (2007), as used in Smallenburg's EDMD codes).
//!
//! Time is cut into buckets of width `w`. A particle's entry (its earliest predicted event) sits
//! in the bucket of its time: a ring of `B` buckets covers the near future, an overflow list
//! holds the rest. Only the current bucket is kept ordered — as a small indexed binary heap by
//! the full event order — so inserting or moving an entry costs O(1) and finding the next one
//! costs O(log of the bucket's size), independent of N when `w` matches the event rate.
//! Every bucket holds a single time range, so events leave in exactly the order of
//! [`crate::Event`]: the sequence is bit-identical to the other schedulers', whatever the
//! width. So the width is chosen again, without predicting anything, when the walk finds the
//! buckets sparse for the event rate ([`SPARSE`]), as when a granular gas cools.

use crate::bucket_heap::BucketHeap;
use crate::event::{Event, EventKind};
use crate::model::{Model, Outcome};
use crate::scheduler::{
    earlier, earliest, next_entry, replace_entries, EntryPerParticle, Scheduler,
};

const NONE: u32 = u32::MAX;

/// The walk re-buckets the queue ([`CalendarQueue::rebucket`]) when a lap of the ring (2N
/// buckets or a few more, jumps over empty ones included) passed `SPARSE` buckets or more an
/// entry it took: the width, chosen for the event rate at the last rebuild, has become too
/// narrow for it. At the width's choice the walk passes about one bucket an entry (about one
/// entry a bucket at the front); a gas cooling from T = 1 to 5·10⁻⁴ passed ~45, its collision
/// rate having fallen as √T, and most entries waited beyond the ring, in the overflow list that
/// every jump walks. The laps are checked when the walk passes the ring's first slot or jumps,
/// so that the other steps pay nothing for it; and a re-bucketing waits for N / `SPARSE`
/// entries taken since the last choice, so that its O(N) costs at most `SPARSE` moves an
/// entry, however few entries are left.
pub(crate) const SPARSE: u64 = 8;

/// The walk's lap ([`SPARSE`]): the bucket it began at and the entries taken since, and the
/// entries taken in the laps before since the width was chosen.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Lap {
    from: u64,
    /// Entries taken into the current bucket since the lap began.
    pub(crate) taken: u64,
    before: u64,
}

impl Lap {
    /// The first lap of a width chosen at `bucket`.
    pub(crate) fn at(bucket: u64) -> Self {
        Lap {
            from: bucket,
            taken: 0,
            before: 0,
        }
    }

    /// Whether the lap, now at `bucket`, has covered `span` buckets with fewer than one entry
    /// taken in [`SPARSE`] of them, N / [`SPARSE`] entries or more having been taken since the
    /// width was chosen for `n` particles; a lap that has covered `span` begins again at
    /// `bucket`.
    #[inline]
    pub(crate) fn ends_sparse(&mut self, bucket: u64, span: u64, n: usize) -> bool {
        let walked = bucket - self.from;
        if walked < span {
            return false;
        }
        self.before += self.taken;
        let sparse = walked >= SPARSE * self.taken && self.before >= n as u64 / SPARSE;
        self.from = bucket;
        self.taken = 0;
        sparse
    }
}

/// Entries the current bucket's heap has room for without growing (4 KiB).
const CURRENT_ROOM: usize = 1024;

/// Where a particle's entry is: a ring slot number, or one of these markers (slots are below
/// 2³¹, so the markers never collide with one).
type Place = u32;
/// No event (time = ∞).
const NOWHERE: Place = u32::MAX;
/// In the current bucket's heap.
const CURRENT: Place = u32::MAX - 1;
/// Beyond the ring.
const OVERFLOW: Place = u32::MAX - 2;

/// Everything the queue keeps of one particle but its entry's kind, in one record of half a
/// cache line: placing or moving an entry touches one line instead of one per array
/// (measured: ×1.4 at N = 10⁵), and the records of a large system take a third less of the
/// cache than whole [`Event`]s with their links did (48 bytes; padded to 64 instead, a
/// 10⁵-bead chain took 11 % longer a collision).
///
/// The entry is stored without its particle: `other` is the pair's partner (pairs) or the
/// wall or face number (other kinds, whose particle is `i`), and a pair's order (`i < j`)
/// says which of the two the particle is — see [`Node::event`].
#[derive(Debug, Clone, Copy)]
#[repr(align(32))]
struct Node {
    entry: Entry,
    /// Intrusive list link (ring bucket or overflow).
    next: u32,
    /// The previous entry of its list, or its position in the current bucket's heap (an entry
    /// is in one or the other).
    prev: u32,
}

// Half a cache line: the entry's place sits in the entry's own last word
// ([`Entry::place`]), which would be padding otherwise; as a field of the node's it made the
// node 36 bytes, padded to 64: twice the memory and twice the cache (the eighteenth round's
// shared entry did that unnoticed: 199 B a disc at 10⁶ discs instead of 166).
const _: () = assert!(std::mem::size_of::<Node>() == 32);

/// A particle's entry without its particle and kind: the part of an [`Event`] that the
/// one-entry-per-particle queues keep in their records (24 bytes, one word of them the
/// queue's own).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Entry {
    /// The entry's time (∞: no entry).
    pub(crate) time: f64,
    /// The partner, or the wall or face number.
    other: u32,
    /// The event's counters, as it has them.
    count_i: u32,
    count_j: u32,
    /// Where the queue that holds the entry keeps it, in that queue's own terms (the
    /// calendar's [`Place`]; unused by the others): the word the time's alignment would
    /// leave as padding. [`Entry::store`] leaves it as it is.
    pub(crate) place: u32,
}

const EMPTY_NODE: Node = Node {
    entry: Entry::EMPTY,
    next: NONE,
    prev: NONE,
};

impl Entry {
    /// No entry.
    pub(crate) const EMPTY: Entry = Entry {
        time: f64::INFINITY,
        other: NONE,
        count_i: 0,
        count_j: 0,
        place: NOWHERE,
    };

    /// Particle `p`'s entry `e` (one of `p`'s events, or [`Event::NEVER`]).
    #[inline]
    pub(crate) fn store(&mut self, p: u32, e: &Event) {
        debug_assert!(e.time == f64::INFINITY || e.i == p || e.j == p);
        self.time = e.time;
        // The one of `i`, `j` that is not `p` (`j` when both are: a wall or face numbered as
        // the particle; a pair never has i = j).
        self.other = e.i ^ e.j ^ p;
        self.count_i = e.count_i;
        self.count_j = e.count_j;
    }

    /// [`Event::tie`] of particle `p`'s entry of kind `kind`, without the rest of the event.
    #[inline(always)]
    pub(crate) fn tie(&self, p: u32, kind: EventKind) -> (u64, u32) {
        self.event(p, kind).tie()
    }

    /// Particle `p`'s entry, of kind `kind`, as the event it was.
    #[inline]
    pub(crate) fn event(&self, p: u32, kind: EventKind) -> Event {
        let pair = kind == EventKind::Pair;
        Event {
            time: self.time,
            i: if pair { p.min(self.other) } else { p },
            j: if pair { p.max(self.other) } else { self.other },
            kind,
            count_i: self.count_i,
            count_j: self.count_j,
        }
    }
}

/// The calendar queue; see the module docs.
#[derive(Debug, Clone, Default)]
pub struct CalendarQueue {
    nodes: Vec<Node>,
    /// Each entry's kind, beside the records (one byte a particle; read when an entry is
    /// handed out and when two times tie).
    kinds: Vec<EventKind>,
    heads: Vec<u32>,
    overflow: u32,
    overflow_min: u64,
    in_ring: usize,
    /// The current bucket's heap ([`BucketHeap`]).
    current: Vec<u32>,
    base: f64,
    inv_width: f64,
    bucket: u64,
    mask: u64,
    /// The walk's lap ([`SPARSE`]).
    lap: Lap,
    /// Entries filed, for the tests of the walk's work.
    #[cfg(test)]
    filed: u64,
    /// [`Model::look_ahead`], asked at the rebuild.
    ahead: usize,
}

impl CalendarQueue {
    /// An empty queue; the bucket width is chosen from the event times at every rebuild.
    pub fn new() -> Self {
        Self::default()
    }

    #[inline]
    fn index_of(&self, t: f64) -> u64 {
        bucket_index(t, self.base, self.inv_width)
    }

    // ---- intrusive lists (ring buckets and the overflow) ----

    /// The spare node after the particles' (its links absorb the writes of list ends).
    #[inline]
    fn spare(&self) -> u32 {
        (self.nodes.len() - 1) as u32
    }

    #[inline]
    fn push_list(&mut self, head: ListHead, p: u32) {
        let h = match head {
            ListHead::Ring(slot) => self.heads[slot],
            ListHead::Overflow => self.overflow,
        };
        let node = &mut self.nodes[p as usize];
        node.next = h;
        node.prev = NONE;
        // Whether the bucket was empty is a coin toss (about one entry a bucket): the link is
        // written either way, to the spare node at the end when there is no old head.
        let spare = self.spare();
        let back = if h != NONE { h } else { spare };
        self.nodes[back as usize].prev = p;
        match head {
            ListHead::Ring(slot) => self.heads[slot] = p,
            ListHead::Overflow => self.overflow = p,
        }
    }

    #[inline]
    fn unlink(&mut self, head: ListHead, p: u32) {
        let (n, pr) = (self.nodes[p as usize].next, self.nodes[p as usize].prev);
        if pr != NONE {
            self.nodes[pr as usize].next = n;
        } else {
            match head {
                ListHead::Ring(slot) => self.heads[slot] = n,
                ListHead::Overflow => self.overflow = n,
            }
        }
        // As in `push_list`: the spare node takes the write when `p` was the last.
        let spare = self.spare();
        let back = if n != NONE { n } else { spare };
        self.nodes[back as usize].prev = pr;
    }

    // ---- the current bucket: an indexed binary heap ----

    /// Particle `p`'s entry.
    #[inline]
    fn entry(&self, p: u32) -> Event {
        self.nodes[p as usize]
            .entry
            .event(p, self.kinds[p as usize])
    }

    /// Particle `p`'s entry's tie key ([`Event::tie`]).
    #[inline(always)]
    fn tie(&self, p: u32) -> (u64, u32) {
        self.nodes[p as usize].entry.tie(p, self.kinds[p as usize])
    }

    /// [`BucketHeap::heap_push`] out of line, for [`CalendarQueue::attach_at`]: inlined, the
    /// heap's register saves cost every call, for a ring entry too (+26 instructions a
    /// collision in the 10⁵-rod chain, +5 %). The walk to the next bucket, which fills the
    /// heap, has it inlined.
    #[inline(never)]
    fn heap_push_out_of_line(&mut self, p: u32) {
        self.heap_push(p);
    }

    // ---- placing entries ----

    fn detach(&mut self, p: u32) {
        // The place is cleared first, while the node is at hand: cleared after the heap's
        // removal, it cost another bounds check and two more saved registers a call.
        let place = std::mem::replace(&mut self.nodes[p as usize].entry.place, NOWHERE);
        match place {
            NOWHERE => {}
            CURRENT => self.heap_remove(p, self.nodes[p as usize].prev),
            OVERFLOW => self.unlink(ListHead::Overflow, p),
            slot => {
                self.unlink(ListHead::Ring(slot as usize), p);
                self.in_ring -= 1;
            }
        }
    }

    fn attach(&mut self, p: u32) {
        let k = self.index_of(self.nodes[p as usize].entry.time);
        self.attach_at(p, k);
    }

    /// [`CalendarQueue::attach`] with the bucket index of the entry's time already computed.
    fn attach_at(&mut self, p: u32, k: u64) {
        #[cfg(test)]
        {
            self.filed += 1;
        }
        if self.nodes[p as usize].entry.time == f64::INFINITY {
            self.nodes[p as usize].entry.place = NOWHERE;
            return;
        }
        let k = k.max(self.bucket);
        if k == self.bucket {
            self.nodes[p as usize].entry.place = CURRENT;
            self.heap_push_out_of_line(p);
        } else if k - self.bucket < self.heads.len() as u64 {
            let slot = (k & self.mask) as usize;
            self.nodes[p as usize].entry.place = slot as Place;
            self.push_list(ListHead::Ring(slot), p);
            self.in_ring += 1;
        } else {
            self.nodes[p as usize].entry.place = OVERFLOW;
            self.push_list(ListHead::Overflow, p);
            self.overflow_min = self.overflow_min.min(k);
        }
    }

    /// Moves overflow entries that the ring now covers into their buckets.
    fn drain_overflow(&mut self) {
        let mut p = self.overflow;
        self.overflow = NONE;
        self.overflow_min = u64::MAX;
        while p != NONE {
            let n = self.nodes[p as usize].next;
            self.nodes[p as usize].entry.place = NOWHERE;
            self.attach(p);
            p = n;
        }
    }

    /// Makes the current bucket non-empty if any entry exists; false if the queue is empty.
    /// The check is inlined and the walk is not: about half the time the current bucket
    /// still holds an entry, and a call then cost 30 instructions for nothing.
    #[inline]
    fn advance(&mut self) -> bool {
        !self.current.is_empty() || self.walk_to_entry()
    }

    /// [`CalendarQueue::advance`] from an empty current bucket.
    #[inline(never)]
    fn walk_to_entry(&mut self) -> bool {
        while self.current.is_empty() {
            if self.in_ring == 0 {
                if self.overflow == NONE {
                    return false;
                }
                // Nothing near: jump to the earliest far entry, unless that ends a sparse lap.
                if self.lap.ends_sparse(
                    self.overflow_min,
                    self.heads.len() as u64,
                    self.kinds.len(),
                ) {
                    self.rebucket();
                    continue;
                }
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
            if slot == 0
                && self
                    .lap
                    .ends_sparse(self.bucket, self.heads.len() as u64, self.kinds.len())
            {
                self.rebucket();
                continue;
            }
            let mut p = self.heads[slot];
            self.heads[slot] = NONE;
            while p != NONE {
                let n = self.nodes[p as usize].next;
                self.in_ring -= 1;
                self.nodes[p as usize].entry.place = CURRENT;
                self.heap_push(p);
                self.lap.taken += 1;
                p = n;
            }
        }
        true
    }

    /// Chooses the bucket width from the entries' times ([`front_width`]) and files every
    /// entry again, from an empty ring, overflow and current bucket at the earliest entry's
    /// time; no event is predicted again. The end of every rebuild, and the walk's answer to a
    /// sparse lap ([`SPARSE`]): the event order does not depend on the width, so the sequence
    /// stays the other schedulers'. The walk calls it with the current bucket empty, at most
    /// once a lap of the ring.
    #[cold]
    #[inline(never)]
    fn rebucket(&mut self) {
        let n = self.kinds.len();
        (self.base, self.inv_width) = bucketing(self.nodes[..n].iter().map(|node| node.entry.time));
        self.bucket = 0;
        self.lap = Lap::at(0);
        self.heads.fill(NONE);
        self.current.clear();
        self.overflow = NONE;
        self.overflow_min = u64::MAX;
        self.in_ring = 0;
        for p in 0..n as u32 {
            self.attach(p);
        }
    }

    /// The children of the current bucket's heap root (none, one or two): after the root,
    /// the first of them is the next entry, unless a new one comes before it.
    #[inline]
    fn root_children(&self) -> &[u32] {
        let n = self.current.len();
        &self.current[1.min(n)..3.min(n)]
    }

    /// Tells the model which events are probably next ([`Model::prefetch`]): the rest of the
    /// current bucket (the heap root's children), then the entries of the following buckets
    /// in bucket order, up to [`Model::look_ahead`] of them; and starts loading the first
    /// entry of the bucket after those, so that reading it next time finds it in the cache.
    #[inline]
    fn look_ahead<M: Model>(&self, model: &M) {
        let depth = self.ahead;
        if depth == 0 {
            return;
        }
        if depth == 1 {
            return self.look_one_ahead(model);
        }
        let mut got = 0;
        let kids = self.root_children();
        for &q in kids {
            got += 1;
            model.prefetch(&self.entry(q), got);
        }
        let mut b = self.bucket + 1;
        while got < depth && b <= self.bucket + depth as u64 {
            let mut q = self.heads[(b & self.mask) as usize];
            while q != NONE && got < depth {
                got += 1;
                model.prefetch(&self.entry(q), got);
                q = self.nodes[q as usize].next;
            }
            b += 1;
        }
        crate::hint::prefetch(&self.nodes, self.heads[(b & self.mask) as usize] as usize);
    }

    /// [`CalendarQueue::look_ahead`] one event deep (the 1D chain's depth), without the
    /// general walk's counters and bounds: the same events and the same node as the walk
    /// names. 637 → 622 instructions a collision at 10⁵ beads; for the general walk's users
    /// the code around it grew, 3 277 → 3 290 at 10⁵ discs (3 347 until `Discs::prefetch` was
    /// made always inline: the compiler had turned it into a call).
    #[inline]
    fn look_one_ahead<M: Model>(&self, model: &M) {
        let b = self.bucket + 1;
        let kids = self.root_children();
        let after = if kids.is_empty() {
            let q = self.heads[(b & self.mask) as usize];
            if q != NONE {
                model.prefetch(&self.entry(q), 1);
            }
            b + 1
        } else {
            for (k, &q) in kids.iter().enumerate() {
                model.prefetch(&self.entry(q), k + 1);
            }
            b
        };
        crate::hint::prefetch(
            &self.nodes,
            self.heads[(after & self.mask) as usize] as usize,
        );
    }
}

/// The bucket of time `t` for buckets of width `1 / inv_width` from `base`. Rust's
/// float-to-integer conversion saturates (and takes NaN to 0): converted through i64 (one
/// instruction and its saturation checks on x86-64; a u64 conversion is a branchy sequence),
/// times before the base go to bucket 0 and indices from 2⁶³ up are all "very far", which keeps
/// the order, as every such entry waits beyond the ring anyway.
#[inline(always)]
pub(crate) fn bucket_index(t: f64, base: f64, inv_width: f64) -> u64 {
    let x = (t - base) * inv_width;
    (x as i64).max(0) as u64
}

/// The earliest finite time among `times` and the bucket width that puts about one entry a
/// bucket at the front of the queue, where the entries are taken: the front quarter of the
/// mean look-ahead from the earliest time over the entries due within it (at least the
/// earliest one); width 1 when no two finite times differ. Iterates `times` three times
/// instead of collecting them: a rebuild happens at every time-origin move, inside the event
/// loop, which allocates nothing.
///
/// The mean alone (width = mean look-ahead / N) put 2.0 entries a bucket at the front of a
/// chain of 10⁵ beads (1.7 at 10³), whose slow pairs' far entries stretch the mean, and
/// 1.1–1.4 at the front of 10⁴ discs. Instructions a collision with the calendar
/// (cachegrind, `xtask bench --one`), against the mean alone: 1D chain N = 10⁵ 580 → 567
/// (half the mean: 567; a tenth of the mean for the front: 570, a half: 573), N = 10³ 525 →
/// 527, N = 10⁶ 650 → 580; discs N = 10⁴ φ = 0.6 2 620 → 2 617 (half the mean: 2 626), φ =
/// 0.3 3 238 → 3 241, N = 10⁵ φ = 0.6 3 290 → 3 271, N = 10⁶ 3 287 → 3 266 with the same 16.6
/// lines a collision missing a 32 MB cache. A ring of 2N buckets spans about the mean
/// look-ahead or more.
pub(crate) fn front_width<I: Iterator<Item = f64> + Clone>(times: I) -> (f64, f64) {
    let times = || times.clone().filter(|t| t.is_finite());
    let now = times().fold(f64::INFINITY, f64::min);
    let (sum, count) = times().fold((0.0, 0usize), |(s, k), t| (s + (t - now), k + 1));
    let mean = if count == 0 { 0.0 } else { sum / count as f64 };
    let span = 0.25 * mean;
    let near = times().filter(|&t| t - now < span).count();
    let width = if mean > 0.0 { span / near as f64 } else { 1.0 };
    (now, width)
}

/// The base (the earliest finite time, or 0) and the inverse bucket width of a bucketing of
/// `times` ([`front_width`]), as both bucket queues choose them.
pub(crate) fn bucketing<I: Iterator<Item = f64> + Clone>(times: I) -> (f64, f64) {
    let (now, width) = front_width(times);
    (if now.is_finite() { now } else { 0.0 }, 1.0 / width)
}

#[derive(Debug, Clone, Copy)]
enum ListHead {
    Ring(usize),
    Overflow,
}

impl BucketHeap for CalendarQueue {
    /// The times decide but for an exact tie (or a NaN), which the whole events settle.
    #[inline(always)]
    fn less(&self, a: u32, b: u32) -> bool {
        let (ta, tb) = (
            self.nodes[a as usize].entry.time,
            self.nodes[b as usize].entry.time,
        );
        earlier(ta, tb, || self.tie(a), || self.tie(b))
    }

    /// In the node's `prev`: an entry in the heap is in no list.
    #[inline(always)]
    fn set_place(&mut self, p: u32, k: u32) {
        self.nodes[p as usize].prev = k;
    }

    #[inline(always)]
    fn heap(&self) -> &[u32] {
        &self.current
    }

    #[inline(always)]
    fn heap_mut(&mut self) -> &mut Vec<u32> {
        &mut self.current
    }
}

impl EntryPerParticle for CalendarQueue {
    /// Always inlined: once the node's packing made the move longer the compiler called it,
    /// +40 instructions a collision in 1D.
    #[inline(always)]
    fn replace(&mut self, p: usize, e: Event) {
        // In a large system the new bucket's head is a miss: asked for first, it overlaps the
        // misses of the removal instead of following them.
        let k = self.index_of(e.time);
        if self.ahead != 0 {
            crate::hint::prefetch(&self.heads, (k & self.mask) as usize);
        }
        self.detach(p as u32);
        self.nodes[p].entry.store(p as u32, &e);
        self.kinds[p] = e.kind;
        self.attach_at(p as u32, k);
    }

    #[inline(always)]
    fn first(&mut self) -> Option<(usize, Event)> {
        if !self.advance() {
            return None;
        }
        let p = self.heap_first()?;
        Some((p as usize, self.entry(p)))
    }

    #[inline(always)]
    fn look_ahead<M: Model>(&self, model: &M) {
        CalendarQueue::look_ahead(self, model);
    }
}

impl<M: Model> Scheduler<M> for CalendarQueue {
    fn rebuild(&mut self, model: &M) {
        let n = model.len();
        self.nodes.clear();
        // The particles' nodes and the spare in one allocation: pushing the spare onto an
        // exactly sized vector would reallocate, and the peak RSS would hold both copies.
        self.nodes.reserve_exact(n + 1);
        self.kinds.clear();
        self.kinds.reserve_exact(n);
        for p in 0..n {
            let e = earliest(model, p);
            let mut node = EMPTY_NODE;
            node.entry.store(p as u32, &e);
            self.nodes.push(node);
            self.kinds.push(e.kind);
        }
        self.nodes.push(EMPTY_NODE);
        let buckets = (2 * n).next_power_of_two().max(16);
        self.mask = buckets as u64 - 1;
        // (Every head is emptied by the re-bucketing below.)
        self.heads.resize(buckets, NONE);
        // The current bucket holds about one entry; room for many more up front keeps the
        // event loop from growing it when one bucket happens to gather a crowd.
        self.current.clear();
        self.current.reserve(CURRENT_ROOM.min(n));
        self.ahead = model.look_ahead();
        self.rebucket();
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
        self.nodes.len().saturating_sub(1)
    }

    fn name(&self) -> &'static str {
        "calendar queue"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scheduler::{EarliestEventQueue, EventHeap};
    use crate::testing::{order, Timers};
    use rand::Rng;

    /// The calendar, ladder and earliest-event queues hand out every event of the timers
    /// `times` in the heap's order.
    fn assert_heap_order(times: Vec<Vec<f64>>) {
        let m = Timers::new(times);
        let events: usize = m.times.iter().map(Vec::len).sum();
        let heap = order(EventHeap::new(), m.clone());
        assert_eq!(heap.len(), events);
        assert_eq!(order(CalendarQueue::new(), m.clone()), heap);
        assert_eq!(order(crate::LadderQueue::new(), m.clone()), heap);
        assert_eq!(order(EarliestEventQueue::new(), m), heap);
    }

    #[test]
    fn times_from_1e_minus_300_to_1e300_leave_in_the_heaps_order() {
        // 200 particles with 1 to 30 log-uniform steps each, some repeated exactly (ties
        // within and between particles): the width follows the largest times, so most
        // entries crowd the current bucket's heap and the largest wait beyond the ring.
        let mut rng = crate::init::rng(7);
        assert_heap_order(
            (0..200)
                .map(|_| {
                    let k = rng.random_range(1..=30);
                    let mut t = 0.0;
                    (0..k)
                        .map(|_| {
                            if !rng.random_bool(0.2) {
                                t += 10f64.powf(rng.random_range(-300.0..300.0));
                            }
                            t
                        })
                        .collect()
                })
                .collect(),
        );
        // The bucket width comes from the times at the rebuild, here ~1e-300 apart: the
        // entries added later lie 1e600 widths ahead, past the saturation of the bucket index
        // at 2⁶³, two of them an exact tie.
        assert_heap_order(
            [1e300, 1e300, 3e299, f64::MAX]
                .iter()
                .enumerate()
                .map(|(k, &far)| vec![(k + 1) as f64 * 1e-300, 6e-300, far])
                .collect(),
        );
    }

    /// Events, the buckets walked between them, the entries filed and the re-bucketings, for
    /// `q` on `m` (`probe`: the queue's current bucket, which a re-bucketing sets back to 0,
    /// and its count of entries filed).
    fn walk<S: Scheduler<Timers>>(mut q: S, mut m: Timers, probe: fn(&S) -> [u64; 2]) -> [u64; 4] {
        q.rebuild(&m);
        let [mut events, mut walked, mut rebuckets] = [0, 0, 0];
        let [mut at, filed_at_start] = probe(&q);
        while let Some(e) = q.next(&m, f64::INFINITY) {
            let b = probe(&q)[0];
            if b >= at {
                walked += b - at;
            } else {
                walked += b;
                rebuckets += 1;
            }
            at = b;
            events += 1;
            let o = m.execute(&e, &mut ());
            q.update(&m, o);
        }
        [events, walked, probe(&q)[1] - filed_at_start, rebuckets]
    }

    /// Timers whose steps grow by 3 % a firing, as the collisions of a cooling gas thin out
    /// (the rate falls ~1 200-fold over the run), leave in the heap's order; and the calendar
    /// and the ladder choose their width again as they go. Over the run they walk ~2 buckets an
    /// event and file ~1.5–1.7 entries an event; with the width chosen at the start they walked
    /// 25 and filed 12.4 (calendar) and 8.9 (ladder), most entries beyond the ring.
    #[test]
    fn a_falling_event_rate_re_buckets_the_queue_and_keeps_the_heaps_order() {
        let times: Vec<Vec<f64>> = (0..1000u64)
            .map(|i| {
                let mut t = (i * 2_654_435_761 % 1000) as f64 * 1e-3;
                let mut step = 1.0;
                (0..240u64)
                    .map(|c| {
                        let jitter = ((i * 40_503 + c * 2_654_435_761) % 1000) as f64 * 1e-3;
                        t += step * (0.5 + jitter);
                        step *= 1.03;
                        t
                    })
                    .collect()
            })
            .collect();
        assert_heap_order(times.clone());
        let m = Timers::new(times);
        let calendar = walk(CalendarQueue::new(), m.clone(), |q| [q.bucket, q.filed]);
        let ladder = walk(crate::LadderQueue::new(), m, crate::LadderQueue::probe);
        for [events, walked, filed, rebuckets] in [calendar, ladder] {
            assert_eq!(events, 240_000);
            assert!(rebuckets >= 2, "{rebuckets} re-bucketings");
            assert!(
                walked < 4 * events,
                "{walked} buckets walked for {events} events"
            );
            assert!(
                filed < 3 * events,
                "{filed} entries filed for {events} events"
            );
        }
    }

    #[test]
    fn a_node_gives_back_every_field_of_the_entry_it_stores() {
        // A particle's entries: pairs with it first and second (the extremes of the indices
        // included), walls and crossings with their codes and serials.
        let p = 7u32;
        let mut entries = Vec::new();
        for q in [0u32, 6, 8, u32::MAX - 1] {
            entries.push(Event::pair(1.5, p as usize, 3, q as usize, u32::MAX));
        }
        entries.push(Event::wall(2.0, p as usize, 9, 3));
        let mut crossing = Event::crossing(0.25, p as usize, 4, 6);
        crossing.count_j = 12_345;
        entries.push(crossing);
        for e in entries {
            let mut node = EMPTY_NODE;
            node.entry.store(p, &e);
            let back = node.entry.event(p, e.kind);
            assert_eq!(
                (back.time.to_bits(), back.i, back.j, back.kind),
                (e.time.to_bits(), e.i, e.j, e.kind),
                "{e:?}"
            );
            assert_eq!(
                (back.count_i, back.count_j),
                (e.count_i, e.count_j),
                "{e:?}"
            );
        }
    }
}
