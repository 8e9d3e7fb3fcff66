//! A two-rung ladder queue of one pending event per particle (after Tang, Goh and Thng, ACM
//! Trans. Model. Comput. Simul. 15, 175 (2005)): the calendar queue's buckets
//! ([`crate::CalendarQueue`]) without its writes at random places.
//!
//! Time is cut into buckets of width `w` as in the calendar, and the buckets into epochs of
//! [`EPOCH`] buckets. Only the current epoch is bucketed: each of its buckets is a small
//! vector of tickets. A later epoch is a log that tickets are appended to, unsorted, and that
//! is dealt out to its buckets when the epoch comes; epochs past the ring of logs (about 2N
//! buckets, as the calendar's ring) wait in one far log. A ticket names a particle and the
//! bucket its entry was due in: moving an entry files a new ticket and leaves the old one
//! behind, recognised as stale when its bucket comes up because the entry is no longer due
//! there. So a move writes the end of one log (a few hundred of them are in use, their ends
//! all in the cache) instead of a random bucket head and the list neighbours of two nodes, and
//! an epoch's tickets are read in one pass. The current bucket is a heap in the full event
//! order, the calendar's (the crate's `bucket_heap`), so events leave in exactly the order of
//! [`crate::Event`]: bit-identical to the other schedulers'.
//!
//! Faster than the calendar once the particles outgrow the cache (from ~10⁵), 1–16 % slower
//! while they fit (for about the same instructions): [`LADDER_FROM`] says where the default
//! switches.

use crate::bucket_heap::BucketHeap;
use crate::calendar::{bucket_index, bucketing, Entry, Lap};
use crate::event::{Event, EventKind};
use crate::model::{Model, Outcome};
use crate::scheduler::{
    earlier, earliest, next_entry, replace_entries, EntryPerParticle, Scheduler,
};

/// Particles from which [`crate::scene::SchedulerKind::Auto`] takes the ladder queue instead of
/// the calendar. Alternating runs (`xtask bench --one SYS SCHED N …`, docs/performance.md,
/// nineteenth round, the calendar's nodes at 32 bytes), the ladder's fastest run over the
/// calendar's: discs at φ = 0.6 1.01 at 10⁴, 1.16 at 5·10⁴, 0.92 at 10⁵, 1.00 at 2·10⁵, 0.91 at
/// 10⁶; rod chains 1.13 at 10⁴, 1.00 at 5·10⁴, 0.89 at 10⁵, 0.84 at 2·10⁵, 0.68 at 10⁶ (at
/// 10⁴, 2·10⁵ and 10⁶ with the logs' vectors that the pool replaced, which ran 5–8 % slower
/// than the pool at 10⁵–10⁶). The eighteenth round had put it at 5·10⁴, against a calendar
/// whose nodes had grown to 64 bytes.
pub const LADDER_FROM: usize = 100_000;

/// Buckets an epoch is cut into, as a power of two.
const EPOCH_BITS: u32 = 10;
/// Buckets an epoch.
pub const EPOCH: usize = 1 << EPOCH_BITS;
const IN_EPOCH: u64 = EPOCH as u64 - 1;
/// Tickets a bucket has room for from the start (see [`LadderQueue`]'s rebuild).
const BUCKET_ROOM: usize = 32;
/// Tickets a chunk of the logs' pool holds (2 KiB).
const CHUNK: usize = 256;
/// Entries the current bucket's heap has room for from the start.
const NOW_ROOM: usize = 1024;

/// Room for the far log of `n` particles: its limit before it is thinned is at most 2N (one
/// ticket a particle after thinning, twice that until the next), and one ticket past the limit
/// is written before the check.
fn far_room(n: usize) -> usize {
    2 * n.max(1024) + 1
}

/// Chunks the logs' pool of `n` particles has room for from the start: tickets for 8N, over
/// three times what the logs held at their fullest (`bench --one`: 1.83 N at 10⁶ discs, φ =
/// 0.6, after 3·10⁶ collisions; 2.20 N at 10⁵ discs after 2·10⁶; 1.13–1.16 N in chains of 10⁵
/// and 10⁶ rods), and a chunk for each log being filled. Room that is not written is not
/// resident.
fn pool_room(n: usize, logs: usize) -> usize {
    (8 * n).div_ceil(CHUNK) + logs
}

/// A particle's entry. Its `place` is its position in the current bucket's heap
/// (`LadderQueue::now`), or [`OUT`].
#[derive(Debug, Clone, Copy)]
#[repr(align(32))]
struct Record {
    entry: Entry,
    kind: EventKind,
}

// One record a particle, in one half of a cache line.
const _: () = assert!(std::mem::size_of::<Record>() == 32);

/// The place of an entry that is not in the current bucket ([`Entry::EMPTY`]'s).
const OUT: u32 = u32::MAX;
const _: () = assert!(Entry::EMPTY.place == OUT);

impl Record {
    /// Whether the entry sits in the current bucket.
    #[inline]
    fn in_now(&self) -> bool {
        self.entry.place != OUT
    }
}

/// A note that particle `p`'s entry was due in bucket `slot` of its epoch when it was filed
/// (8 bytes; see [`LadderQueue::live`] for how an old ticket is told from a live one).
#[derive(Debug, Clone, Copy)]
struct Ticket {
    p: u32,
    slot: u32,
}

const NONE: u32 = u32::MAX;

/// One epoch's log: a list of chunks of the [`Pool`], filled in order.
#[derive(Debug, Clone, Copy)]
struct Log {
    first: u32,
    last: u32,
    /// Tickets in the log (the last chunk holds the rest of `len / CHUNK` full ones).
    len: u32,
}

const EMPTY_LOG: Log = Log {
    first: NONE,
    last: NONE,
    len: 0,
};

/// The tickets of all logs, in chunks of [`CHUNK`] that a log takes as it fills and gives
/// back when its epoch is dealt out. A log of its own vector each kept every log's vector at
/// the most it ever held, and every log holds the most when its epoch is next: in a long run
/// of 10⁶ discs the logs' vectors grew to 101 B a disc of room (peak RSS 225 B a disc in
/// all, against the calendar's 166), where the pool's chunks at their most hold 15 B a disc
/// (peak RSS 183–187 B; `xtask bench --one 2d ladder 1000000 0.6 3 K`, K = 2·10⁵, 2·10⁶).
/// Its push costs ~9 instructions a collision more than a vector's and ran no slower.
#[derive(Debug, Clone, Default)]
struct Pool {
    chunks: Vec<[Ticket; CHUNK]>,
    /// Each chunk's successor in its log, or in the list of free chunks.
    links: Vec<u32>,
    free: u32,
}

impl Pool {
    /// Every chunk free, with room for `room` chunks (not written until used).
    fn reset(&mut self, room: usize) {
        let n = self.chunks.len();
        for (c, link) in self.links.iter_mut().enumerate() {
            *link = if c + 1 < n { c as u32 + 1 } else { NONE };
        }
        self.free = if n > 0 { 0 } else { NONE };
        self.chunks.reserve(room.saturating_sub(n));
        self.links.reserve(room.saturating_sub(n));
    }

    /// A free chunk, the pool grown by one if none is left.
    #[inline]
    fn take(&mut self) -> u32 {
        let c = self.free;
        if c == NONE {
            return self.grow();
        }
        self.free = self.links[c as usize];
        self.links[c as usize] = NONE;
        c
    }

    #[cold]
    #[inline(never)]
    fn grow(&mut self) -> u32 {
        self.chunks.push([Ticket { p: 0, slot: 0 }; CHUNK]);
        self.links.push(NONE);
        (self.chunks.len() - 1) as u32
    }

    /// Appends `t` to `log`.
    #[inline(always)]
    fn push(&mut self, log: &mut Log, t: Ticket) {
        let at = log.len as usize % CHUNK;
        if at == 0 {
            let c = self.take();
            if log.len == 0 {
                log.first = c;
            } else {
                self.links[log.last as usize] = c;
            }
            log.last = c;
        }
        self.chunks[log.last as usize][at] = t;
        log.len += 1;
    }

    /// Hands `f` the tickets of `log` in order, frees its chunks and empties it.
    #[inline]
    fn drain(&mut self, log: &mut Log, mut f: impl FnMut(Ticket)) {
        let (mut c, mut left) = (log.first, log.len as usize);
        while left > 0 {
            let take = left.min(CHUNK);
            for &t in &self.chunks[c as usize][..take] {
                f(t);
            }
            left -= take;
            let next = self.links[c as usize];
            self.links[c as usize] = self.free;
            self.free = c;
            c = next;
        }
        *log = EMPTY_LOG;
    }
}

/// The ladder queue; see the module docs.
#[derive(Debug, Clone, Default)]
pub struct LadderQueue {
    records: Vec<Record>,
    /// The current epoch's buckets.
    buckets: Vec<Vec<Ticket>>,
    in_buckets: usize,
    /// The next epochs' logs, a ring (epoch `e` in slot `e mod logs.len()`).
    logs: Vec<Log>,
    /// The logs' tickets.
    pool: Pool,
    log_mask: u64,
    in_logs: usize,
    /// Tickets past the ring's epochs, and the earliest epoch among them.
    far: Vec<Ticket>,
    far_min: u64,
    far_limit: usize,
    /// An empty log that a drain of the far log refills (no allocation in the event loop).
    far_spare: Vec<Ticket>,
    /// The current bucket's live entries ([`BucketHeap`]).
    now: Vec<u32>,
    base: f64,
    inv_width: f64,
    bucket: u64,
    /// The walk's lap, as the calendar's (its `SPARSE`), checked as each epoch begins.
    lap: Lap,
    /// Entries filed, for the tests of the walk's work.
    #[cfg(test)]
    filed: u64,
    ahead: usize,
}

impl LadderQueue {
    /// An empty queue; the bucket width is chosen from the event times at every rebuild.
    pub fn new() -> Self {
        Self::default()
    }

    #[inline]
    fn index_of(&self, t: f64) -> u64 {
        bucket_index(t, self.base, self.inv_width)
    }

    #[inline]
    fn entry(&self, p: u32) -> Event {
        let r = &self.records[p as usize];
        r.entry.event(p, r.kind)
    }

    /// Files particle `p`'s live ticket for bucket `k`.
    #[inline(always)]
    fn file(&mut self, p: u32, k: u64) {
        #[cfg(test)]
        {
            self.filed += 1;
        }
        let k = k.max(self.bucket);
        if k == self.bucket {
            return self.heap_push(p);
        }
        let t = Ticket {
            p,
            slot: (k & IN_EPOCH) as u32,
        };
        let (epoch, current) = (k >> EPOCH_BITS, self.bucket >> EPOCH_BITS);
        if epoch == current {
            self.buckets[(k & IN_EPOCH) as usize].push(t);
            self.in_buckets += 1;
        } else if epoch - current <= self.logs.len() as u64 {
            let slot = (epoch & self.log_mask) as usize;
            self.pool.push(&mut self.logs[slot], t);
            self.in_logs += 1;
        } else {
            self.far.push(t);
            self.far_min = self.far_min.min(epoch);
            if self.far.len() > self.far_limit {
                self.compact_far();
            }
        }
    }

    /// Drops the far log's stale tickets and duplicates, so that entries moved again and
    /// again far ahead do not pile up: the far log stays within twice its particles or N.
    #[cold]
    #[inline(never)]
    fn compact_far(&mut self) {
        let mut far = std::mem::take(&mut self.far);
        far.retain(|t| self.far_bucket(t).is_some());
        // Tickets of an entry moved within one far bucket all pass: one a particle is kept.
        far.sort_unstable_by_key(|t| t.p);
        far.dedup_by_key(|t| t.p);
        self.far_min = far
            .iter()
            .filter_map(|t| self.far_bucket(t))
            .map(|k| k >> EPOCH_BITS)
            .min()
            .unwrap_or(u64::MAX);
        self.far = far;
        self.far_limit = (2 * self.far.len()).max(self.records.len()).max(1024);
    }

    /// Whether ticket `t` of the current bucket names its particle's entry: the entry is
    /// due in this bucket and not in the current bucket's heap already. A moved entry's old
    /// ticket fails the first test; a second ticket of the same bucket (an entry moved
    /// within it) the second.
    #[inline]
    fn live(&self, t: &Ticket) -> bool {
        let r = &self.records[t.p as usize];
        !r.in_now() && self.index_of(r.entry.time) == self.bucket
    }

    /// The bucket of far ticket `t`'s entry if the ticket may still name it (the entry is
    /// not in the current bucket, and its bucket has the ticket's slot); duplicates that pass
    /// are harmless, as [`LadderQueue::live`] takes the first and drops the rest.
    #[inline]
    fn far_bucket(&self, t: &Ticket) -> Option<u64> {
        let r = &self.records[t.p as usize];
        let k = self.index_of(r.entry.time);
        (r.entry.time != f64::INFINITY && !r.in_now() && k & IN_EPOCH == u64::from(t.slot))
            .then_some(k)
    }

    /// Makes the current bucket non-empty if any entry exists; false if the queue is empty.
    #[inline]
    fn advance(&mut self) -> bool {
        !self.now.is_empty() || self.walk_to_entry()
    }

    #[inline(never)]
    fn walk_to_entry(&mut self) -> bool {
        while self.now.is_empty() {
            if self.in_buckets == 0 {
                // Nothing left in this epoch: to the next epoch with tickets.
                let next = (self.bucket >> EPOCH_BITS) + 1;
                let epoch = if self.in_logs > 0 {
                    next
                } else if !self.far.is_empty() {
                    next.max(self.far_min)
                } else {
                    return false;
                };
                self.enter(epoch);
            } else {
                self.bucket += 1;
                if self.bucket & IN_EPOCH == 0 {
                    self.enter(self.bucket >> EPOCH_BITS);
                }
            }
            if self.bucket & IN_EPOCH == 0
                && self.lap.ends_sparse(
                    self.bucket,
                    (self.logs.len() * EPOCH) as u64,
                    self.records.len(),
                )
            {
                self.rebucket();
                continue;
            }
            let slot = (self.bucket & IN_EPOCH) as usize;
            let count = self.buckets[slot].len();
            self.in_buckets -= count;
            for k in 0..count {
                let t = self.buckets[slot][k];
                if self.live(&t) {
                    self.heap_push(t.p);
                    self.lap.taken += 1;
                }
            }
            self.buckets[slot].clear();
        }
        true
    }

    /// Starts epoch `epoch` (later than the current one, whose buckets are empty): deals its
    /// log out to the buckets, and the far log too when its earliest epoch is due.
    fn enter(&mut self, epoch: u64) {
        self.bucket = epoch << EPOCH_BITS;
        let slot = (epoch & self.log_mask) as usize;
        // Every ticket in the slot is of this epoch: the ring's slots hold one epoch each,
        // and a jump over epochs happens only when all logs are empty.
        let log = &mut self.logs[slot];
        self.in_logs -= log.len as usize;
        self.in_buckets += log.len as usize;
        let buckets = &mut self.buckets;
        self.pool.drain(log, |t| buckets[t.slot as usize].push(t));
        if self.far_min <= epoch {
            self.far_min = u64::MAX;
            // The tickets that stay far go to the spare log, whose allocation is kept.
            let mut far = std::mem::take(&mut self.far);
            std::mem::swap(&mut self.far, &mut self.far_spare);
            for t in far.drain(..) {
                if let Some(k) = self.far_bucket(&t) {
                    self.file(t.p, k);
                }
            }
            self.far_spare = far;
        }
    }

    /// Chooses the bucket width from the entries' times (the calendar's) and files every
    /// entry again, from empty buckets, logs and far log at the earliest entry's time; no
    /// event is predicted again. The end of every rebuild, and the walk's answer to a sparse
    /// lap, as in the calendar (its `SPARSE`): the event order does not depend on the width, so
    /// the sequence stays the other schedulers'.
    #[cold]
    #[inline(never)]
    fn rebucket(&mut self) {
        let n = self.records.len();
        (self.base, self.inv_width) = bucketing(self.records.iter().map(|r| r.entry.time));
        self.bucket = 0;
        self.lap = Lap::at(0);
        for b in &mut self.buckets {
            b.clear();
        }
        self.logs.fill(EMPTY_LOG);
        self.pool.reset(pool_room(n, self.logs.len()));
        self.in_buckets = 0;
        self.in_logs = 0;
        self.far.clear();
        self.far_min = u64::MAX;
        self.far_limit = n.max(1024);
        self.now.clear();
        for p in 0..n {
            // Every place is cleared: the epoch just begun may have filed far entries into the
            // current bucket before the walk found its lap sparse.
            let r = &mut self.records[p];
            r.entry.place = OUT;
            let t = r.entry.time;
            if t != f64::INFINITY {
                let k = self.index_of(t);
                self.file(p as u32, k);
            }
        }
    }

    /// The current bucket and the entries filed (for the calendar's tests of the walk).
    #[cfg(test)]
    pub(crate) fn probe(&self) -> [u64; 2] {
        [self.bucket, self.filed]
    }

    /// Tells the model which events are probably next ([`Model::prefetch`]), up to
    /// [`Model::look_ahead`] of them: the rest of the current bucket, then the tickets of the
    /// following buckets of the epoch in order (stale ones among them cost a wasted hint);
    /// and starts loading the records of the bucket after those, so that naming them next
    /// time finds them in the cache.
    #[inline]
    fn look_ahead<M: Model>(&self, model: &M) {
        let depth = self.ahead;
        if depth == 0 {
            return;
        }
        let mut got = 0;
        for &q in self.now.iter().skip(1).take(depth) {
            got += 1;
            model.prefetch(&self.entry(q), got);
        }
        let mut b = self.bucket + 1;
        while got < depth && b & IN_EPOCH != 0 && b <= self.bucket + depth as u64 {
            for t in self.buckets[(b & IN_EPOCH) as usize]
                .iter()
                .take(depth - got)
            {
                got += 1;
                model.prefetch(&self.entry(t.p), got);
            }
            b += 1;
        }
        if b & IN_EPOCH != 0 {
            for t in self.buckets[(b & IN_EPOCH) as usize].iter().take(2) {
                crate::hint::prefetch(&self.records, t.p as usize);
            }
        }
    }
}

impl BucketHeap for LadderQueue {
    #[inline(always)]
    fn less(&self, a: u32, b: u32) -> bool {
        let (ra, rb) = (&self.records[a as usize], &self.records[b as usize]);
        earlier(
            ra.entry.time,
            rb.entry.time,
            || ra.entry.tie(a, ra.kind),
            || rb.entry.tie(b, rb.kind),
        )
    }

    #[inline(always)]
    fn set_place(&mut self, p: u32, k: u32) {
        self.records[p as usize].entry.place = k;
    }

    #[inline(always)]
    fn heap(&self) -> &[u32] {
        &self.now
    }

    #[inline(always)]
    fn heap_mut(&mut self) -> &mut Vec<u32> {
        &mut self.now
    }
}

impl EntryPerParticle for LadderQueue {
    #[inline(always)]
    fn replace(&mut self, p: usize, e: Event) {
        let k = self.index_of(e.time);
        // The new entry is stored first, and the old one leaves the current bucket after, as
        // the heap reads nothing of the record it takes out: the record is written while it
        // is at hand (after the heap's call it cost another bounds check).
        let r = &mut self.records[p];
        let place = std::mem::replace(&mut r.entry.place, OUT);
        r.entry.store(p as u32, &e);
        r.kind = e.kind;
        if place != OUT {
            self.heap_remove(p as u32, place);
        }
        if e.time != f64::INFINITY {
            self.file(p as u32, k);
        }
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
        LadderQueue::look_ahead(self, model);
    }
}

impl<M: Model> Scheduler<M> for LadderQueue {
    fn rebuild(&mut self, model: &M) {
        let n = model.len();
        self.records.clear();
        self.records.reserve_exact(n);
        for p in 0..n {
            let e = earliest(model, p);
            let mut entry = Entry::EMPTY;
            entry.store(p as u32, &e);
            self.records.push(Record {
                entry,
                kind: e.kind,
            });
        }
        // The ring of logs spans about 2N buckets, as the calendar's ring.
        let logs = (2 * n).div_ceil(EPOCH).next_power_of_two().max(2);
        // Room up front for what the vectors hold at their fullest, so that the event loop does
        // not grow them (which a rebuild, at every time-origin move, does not undo): a bucket
        // held at most 16 tickets, the far log 65 % of N (`bench --one`, 10⁵ rods and 10⁵
        // discs at φ = 0.6), the logs' pool [`pool_room`]. Room that is not written is not
        // resident.
        // (Emptied before the room is asked for: `reserve` counts from the length.)
        self.buckets.resize_with(EPOCH, Vec::new);
        for b in &mut self.buckets {
            b.clear();
            b.reserve(BUCKET_ROOM);
        }
        self.logs.clear();
        self.logs.resize(logs, EMPTY_LOG);
        self.far_spare.clear();
        self.far_spare.reserve(far_room(n));
        self.log_mask = logs as u64 - 1;
        self.far.clear();
        self.far.reserve(far_room(n));
        self.now.clear();
        self.now.reserve(NOW_ROOM.min(n));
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
        self.records.len()
    }

    fn name(&self) -> &'static str {
        "ladder queue"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::Observer;
    use crate::scheduler::EventHeap;
    use crate::testing::{order, Timers};

    /// Particle 0 fires a wall event every unit of time, and each of them moves its pair
    /// event with particle 1 to a new time ~10¹² ahead (a partner far away whose prediction
    /// changed), which the bucket width fitted to the first times leaves far past the ring:
    /// every move files a far ticket and leaves the last one stale. Particles 2.. fire once
    /// each, early.
    #[derive(Clone)]
    struct FarMover {
        count: Vec<u32>,
        fires: u32,
    }

    impl FarMover {
        fn pair(&self) -> Event {
            let (c0, c1) = (self.count[0], self.count[1]);
            Event::pair(1e12 + f64::from(c0), 0, c0, 1, c1)
        }
    }

    impl Model for FarMover {
        fn len(&self) -> usize {
            self.count.len()
        }
        fn counter(&self, i: usize) -> u32 {
            self.count[i]
        }
        fn predict<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
            let c = self.count[i];
            match i {
                0 | 1 => {
                    if i == 0 && c < self.fires {
                        sink(Event::wall(1.0 + f64::from(c), 0, c, 0));
                    }
                    if self.count[1] == 0 {
                        sink(self.pair());
                    }
                }
                _ if c == 0 => sink(Event::wall(0.5 + i as f64 * 1e-3, i, c, 0)),
                _ => {}
            }
        }
        fn predict_all<F: FnMut(Event)>(&self, sink: &mut F) {
            for i in 0..self.len() {
                self.predict(i, sink);
            }
        }
        fn execute<O: Observer>(&mut self, e: &Event, _: &mut O) -> Outcome {
            let i = e.i as usize;
            self.count[i] += 1;
            match (i, e.kind) {
                (0, EventKind::Pair) => {
                    self.count[1] += 1;
                    Outcome::Two(0, 1)
                }
                (0, _) => Outcome::Two(0, 1),
                _ => Outcome::One(i),
            }
        }
        fn synchronise(&mut self, _: f64) {}
        fn rebase(&mut self, _: f64) {}
        fn kinetic_energy(&self) -> f64 {
            0.0
        }
    }

    /// The logs' pool gives a log's chunks back when its epoch is dealt out: it never holds
    /// more chunks than the tickets in all logs at their most fill, plus one a log; and the
    /// events leave in the heap's order across the chunks' seams.
    #[test]
    fn the_logs_pool_holds_no_more_than_the_logs_at_their_fullest() {
        // 5 000 timers, each due again 1 to 11 time units after it fires (hashed steps), so
        // that later epochs' logs fill and empty again and again: 40 firings each.
        let times = (0..5000u64)
            .map(|i| {
                let mut t = 0.0;
                (0..40u64)
                    .map(|c| {
                        t += 1.0 + ((i * 2_654_435_761 + c * 40_503) % 1000) as f64 * 0.01;
                        t
                    })
                    .collect()
            })
            .collect();
        let mut m = Timers::new(times);
        let heap = order(EventHeap::new(), m.clone());
        let mut q = LadderQueue::new();
        q.rebuild(&m);
        let (mut most, mut seen) = (q.in_logs, Vec::new());
        while let Some(e) = q.next(&m, f64::INFINITY) {
            seen.push((e.time.to_bits(), e.i, e.count_i));
            let o = m.execute(&e, &mut ());
            q.update(&m, o);
            most = most.max(q.in_logs);
        }
        assert_eq!(seen, heap);
        // 2·10⁵ tickets went through the logs (one an event) over several laps of the ring,
        // which a pool that kept its chunks held in 827 (tried) against the bound's 36.
        assert_eq!(seen.len(), 200_000);
        assert!(
            q.logs.len() >= 8 && most >= 2500,
            "{} logs, {most} tickets",
            q.logs.len()
        );
        let bound = most.div_ceil(CHUNK) + q.logs.len();
        assert!(
            q.pool.chunks.len() <= bound,
            "{} chunks for at most {most} tickets in {} logs",
            q.pool.chunks.len(),
            q.logs.len()
        );
    }

    #[test]
    fn entries_moved_far_ahead_again_and_again_leave_in_the_heaps_order() {
        let m = FarMover {
            count: vec![0; 50],
            fires: 5000,
        };
        let heap = order(EventHeap::new(), m.clone());
        // Particle 0's wall events, the other 48 particles' one each, and the pair.
        assert_eq!(heap.len(), 5000 + 48 + 1);
        assert_eq!(heap.last().map(|e| e.0), Some((1e12f64 + 5000.0).to_bits()));
        let mut q = LadderQueue::new();
        assert_eq!(order(q.clone(), m.clone()), heap);
        // Halfway, the far log holds no more than twice its live tickets or N (here one live
        // ticket, and 1024 as the floor): 2500 moves were filed there.
        let mut m = m;
        q.rebuild(&m);
        for _ in 0..2500 {
            let e = q.next(&m, f64::INFINITY).unwrap();
            let o = m.execute(&e, &mut ());
            q.update(&m, o);
        }
        assert!(q.far.len() <= 1024 + 1, "far log {}", q.far.len());
        assert_eq!(m.count[0], 2500 - 48);
    }
}
