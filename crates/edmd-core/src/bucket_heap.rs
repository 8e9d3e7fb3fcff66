//! The current bucket of the bucket queues of one entry per particle ([`crate::CalendarQueue`],
//! [`crate::LadderQueue`]): an indexed binary heap of particles, ordered by the full event
//! order, so that events leave in exactly the order of [`crate::Event`].
//!
//! A bucket at the front of a queue whose width fits the event rate holds about one entry, and
//! then a push or a removal is a compare or none. But a bucket can hold thousands: every event
//! at one exact time falls into one bucket whatever its width, as in a chain of beads at equal
//! gaps and equal speeds hitting a wall, where the collisions come in waves of up to N/2 at the
//! same instant. The heap keeps every operation O(log k) in the bucket's `k` entries there. (The
//! ladder's current bucket was a vector kept sorted, one compare a move when it holds one entry,
//! but O(k) a move when it holds many: 5 000 such beads took 46 s under the ladder against 2.4 s
//! under the event heap, and take 2.3 s with this heap; docs/performance.md, twenty-fourth
//! round; 1.2–1.4 s since its compares settle ties by the tie keys alone and its removal
//! sends the hole to the bottom, twenty-fifth round.)

/// The current bucket's heap, kept by the queue that implements the first four methods: the
/// event order of two particles' entries, a word of each particle's record for its place in
/// the heap (which makes removing any entry O(log k), with no search), and the heap's vector of
/// particles. The heap's operations are the trait's own, so that they reach the records through
/// the queue itself, one pointer (a view of the records built for each call was copied to the
/// stack for the out-of-line sift).
pub(crate) trait BucketHeap {
    /// Whether `a`'s entry comes before `b`'s in the event order.
    fn less(&self, a: u32, b: u32) -> bool;
    /// Notes that `p` sits at `k` in the heap.
    fn set_place(&mut self, p: u32, k: u32);
    /// The particles in the heap's order: the first entry first, the rest only roughly in the
    /// event order (a hint of what is next).
    fn heap(&self) -> &[u32];
    /// The heap's vector, to change.
    fn heap_mut(&mut self) -> &mut Vec<u32>;

    /// The particle whose entry comes first.
    #[inline(always)]
    fn heap_first(&self) -> Option<u32> {
        self.heap().first().copied()
    }

    #[inline(always)]
    fn heap_put(&mut self, k: usize, p: u32) {
        self.heap_mut()[k] = p;
        self.set_place(p, k as u32);
    }

    /// Adds particle `p`. Always inlined: a queue decides where its call goes out of line.
    #[inline(always)]
    fn heap_push(&mut self, p: u32) {
        let items = self.heap_mut();
        items.push(p);
        let k = items.len() - 1;
        // The bucket's heap is small (about one entry at the front of the queue): the first
        // entry, or one that does not beat its parent, is placed without the sift's call.
        if k == 0 || !self.less(p, self.heap()[(k - 1) / 2]) {
            self.set_place(p, k as u32);
        } else {
            self.sift_up(k);
        }
    }

    /// Takes particle `p` out, which sits at `k` (its place as last noted; the queue reads it,
    /// with the record at hand). The heap reads nothing of `p`'s record, which may hold its
    /// next entry already. Inlined, with the sift out of line: the usual removal, the root of
    /// a heap of one or two (the event just carried out), needs no sift, and with the sift's
    /// calls inlined the calendar's `detach` saved and restored six registers on every call,
    /// for a ring entry's unlink too.
    #[inline(always)]
    fn heap_remove(&mut self, p: u32, k: u32) {
        let k = k as usize;
        debug_assert_eq!(self.heap().get(k), Some(&p));
        let Some(last) = self.heap_mut().pop() else {
            return;
        };
        let len = self.heap().len();
        if k < len {
            // The last entry fills the hole.
            self.heap_put(k, last);
            if k > 0 || len > 1 {
                self.heap_settle(k, last);
            }
        }
    }

    /// Moves `last`, just put in the hole at `k`, to its place: up if it beats the hole's
    /// parent, else down by [`BucketHeap::sift_down_to_bottom`].
    #[inline(never)]
    fn heap_settle(&mut self, k: usize, last: u32) {
        if k > 0 && self.less(last, self.heap()[(k - 1) / 2]) {
            self.sift_up(k);
        } else if 2 * k + 1 < self.heap().len() {
            self.sift_down_to_bottom(k);
        }
    }

    #[inline(always)]
    fn sift_up(&mut self, mut k: usize) {
        let p = self.heap()[k];
        while k > 0 {
            let parent = (k - 1) / 2;
            let q = self.heap()[parent];
            if !self.less(p, q) {
                break;
            }
            self.heap_put(k, q);
            k = parent;
        }
        self.heap_put(k, p);
    }

    /// Moves the entry at `k`, which does not beat its parent (if any), down to its place
    /// the way `std`'s `BinaryHeap::pop` does (Floyd): the hole goes all the way down the
    /// path of the lesser children, one compare a level, and the entry climbs back from the
    /// bottom, which it seldom leaves: it was the heap's last, among its latest. A sift
    /// that stops where the entry fits takes two compares a level; in a wave of
    /// simultaneous events, where the current bucket holds thousands, that was most of the
    /// calendar's time (2 000 beads at equal gaps and speeds hitting a wall: 1 951 → 1 746
    /// instructions a collision; docs/performance.md, twenty-fifth round).
    #[inline]
    fn sift_down_to_bottom(&mut self, mut k: usize) {
        let n = self.heap().len();
        let p = self.heap()[k];
        loop {
            let l = 2 * k + 1;
            if l >= n {
                break;
            }
            let items = self.heap();
            let c = if l + 1 < n && self.less(items[l + 1], items[l]) {
                l + 1
            } else {
                l
            };
            let q = self.heap()[c];
            self.heap_put(k, q);
            k = c;
        }
        self.heap_mut()[k] = p;
        self.sift_up(k);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keys of plain numbers, ties by particle.
    struct Numbers {
        key: Vec<u64>,
        place: Vec<u32>,
        heap: Vec<u32>,
    }

    impl BucketHeap for Numbers {
        fn less(&self, a: u32, b: u32) -> bool {
            (self.key[a as usize], a) < (self.key[b as usize], b)
        }
        fn set_place(&mut self, p: u32, k: u32) {
            self.place[p as usize] = k;
        }
        fn heap(&self) -> &[u32] {
            &self.heap
        }
        fn heap_mut(&mut self) -> &mut Vec<u32> {
            &mut self.heap
        }
    }

    /// Pushes and removals from anywhere in any order leave the least entry first at every
    /// step, with every place noted right: checked against a sorted copy after each operation,
    /// with a third of the keys tied (a wave of simultaneous events).
    #[test]
    fn the_first_entry_is_the_least_after_any_pushes_and_removals() {
        let n = 2000u32;
        let mut keys = Numbers {
            key: (0..u64::from(n))
                .map(|p| {
                    if p % 3 == 0 {
                        7
                    } else {
                        p * 2_654_435_761 % 1013
                    }
                })
                .collect(),
            place: vec![u32::MAX; n as usize],
            heap: Vec::new(),
        };
        let (mut inside, mut outside): (Vec<u32>, Vec<u32>) = (Vec::new(), (0..n).collect());
        let mut state = 12345u64;
        let mut most = 0;
        for step in 0..12_000u32 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let r = (state >> 33) as usize;
            // Pushes win three times in five for the first 8 000 steps, then removals only.
            let push = step < 8_000 && (r % 5 < 3 || inside.is_empty());
            if push {
                let p = outside.swap_remove(r % outside.len());
                keys.heap_push(p);
                inside.push(p);
            } else if !inside.is_empty() {
                let p = inside.swap_remove(r % inside.len());
                keys.heap_remove(p, keys.place[p as usize]);
                outside.push(p);
            }
            most = most.max(inside.len());
            let least = inside.iter().min_by_key(|&&p| (keys.key[p as usize], p));
            assert_eq!(keys.heap_first(), least.copied(), "step {step}");
            assert_eq!(keys.heap().len(), inside.len());
            for (k, &p) in keys.heap().iter().enumerate() {
                assert_eq!(keys.place[p as usize] as usize, k, "step {step}");
            }
        }
        assert!(keys.heap().is_empty() && most > 1000, "{most} at the most");
    }
}
