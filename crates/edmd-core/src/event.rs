//! Events and their deterministic order.

use std::cmp::Ordering;

/// What kind of event: a collision of two particles, a collision with a boundary wall, or a
/// crossing of an internal bookkeeping surface (cell face, periodic image) that changes no
/// velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum EventKind {
    /// Two particles touch (`PairEvent`).
    Pair = 0,
    /// A particle touches a wall (`WallEvent`); `j` is the wall's number.
    Wall = 1,
    /// A particle crosses a cell face or a periodic boundary (`CellCrossing`); `j` is the face.
    Crossing = 2,
}

/// A predicted event.
///
/// Events are totally ordered by `(time, i, kind, j)`: simultaneous events (beads starting in
/// contact, a disc hitting a corner) are carried out in that order whatever scheduler found
/// them, which makes runs deterministic and lets the reference all-pairs scan and the queues
/// produce the same sequence. Pair events always have `i < j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Absolute time of the event (on the simulation's current time origin).
    pub time: f64,
    /// First particle.
    pub i: u32,
    /// Partner particle (pairs), wall number (walls) or face number (crossings).
    pub j: u32,
    /// The kind of event.
    pub kind: EventKind,
    /// Collision counter of `i` when the event was predicted.
    pub count_i: u32,
    /// Collision counter of `j` when predicted (pairs only).
    pub count_j: u32,
}

impl Event {
    /// "No event": later than every event, so it loses every comparison. What
    /// [`crate::Model::earliest`] returns for a particle with nothing ahead.
    pub const NEVER: Event = Event {
        time: f64::INFINITY,
        i: u32::MAX,
        j: u32::MAX,
        kind: EventKind::Crossing,
        count_i: 0,
        count_j: 0,
    };

    /// A pair event; puts the smaller index first.
    #[inline]
    pub fn pair(time: f64, a: usize, count_a: u32, b: usize, count_b: u32) -> Self {
        if a < b {
            Self::ordered_pair(time, a as u32, count_a, b as u32, count_b)
        } else {
            Self::ordered_pair(time, b as u32, count_b, a as u32, count_a)
        }
    }

    /// A pair event of particles `lo < hi`, already in order ([`Event::pair`] without the
    /// compare, for a caller that knows the order).
    #[inline]
    pub fn ordered_pair(time: f64, lo: u32, count_lo: u32, hi: u32, count_hi: u32) -> Self {
        debug_assert!(lo < hi);
        Self {
            time,
            i: lo,
            j: hi,
            kind: EventKind::Pair,
            count_i: count_lo,
            count_j: count_hi,
        }
    }

    /// A wall event of particle `i` with wall `wall`.
    #[inline]
    pub fn wall(time: f64, i: usize, count_i: u32, wall: u32) -> Self {
        Self {
            time,
            i: i as u32,
            j: wall,
            kind: EventKind::Wall,
            count_i,
            count_j: 0,
        }
    }

    /// A crossing of face `face` by particle `i`.
    #[inline]
    pub fn crossing(time: f64, i: usize, count_i: u32, face: u32) -> Self {
        Self {
            time,
            i: i as u32,
            j: face,
            kind: EventKind::Crossing,
            count_i,
            count_j: 0,
        }
    }

    /// True for pair and wall events (those that change velocities).
    #[inline]
    pub fn is_collision(&self) -> bool {
        self.kind != EventKind::Crossing
    }

    /// The tie-break after the time: `(i, kind)` packed in one integer, then `j`. Pair
    /// indices and wall or face numbers are `u32`, the kind two bits.
    #[inline(always)]
    pub(crate) fn tie(&self) -> (u64, u32) {
        ((u64::from(self.i) << 2) | self.kind as u64, self.j)
    }
}

impl Eq for Event {}

impl PartialOrd for Event {
    #[inline]
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Event {
    /// Earlier first; ties by particle, kind and partner. Counters do not take part: two events
    /// with the same key describe the same physical event.
    ///
    /// This compare runs inside every heap sift and every prediction, so it is written out: two
    /// float compares decide almost every call, and only exact ties look at the indices. NaN
    /// (never a valid event time) orders after everything, equal to itself, as with
    /// `ordered_float::OrderedFloat`; 0.0 and −0.0 are equal. The one-entry queues order their
    /// entries by the same rule from the parts they keep (`scheduler::earlier`).
    #[inline]
    fn cmp(&self, other: &Self) -> Ordering {
        if self.time < other.time {
            Ordering::Less
        } else if self.time > other.time {
            Ordering::Greater
        } else {
            let by_time = match (self.time.is_nan(), other.time.is_nan()) {
                (false, true) => Ordering::Less,
                (true, false) => Ordering::Greater,
                _ => Ordering::Equal,
            };
            by_time.then_with(|| self.tie().cmp(&other.tie()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simultaneous_events_order_by_particle_then_kind_then_partner() {
        let a = Event::pair(1.0, 3, 0, 2, 0);
        let b = Event::wall(1.0, 2, 0, 0);
        let c = Event::pair(1.0, 1, 0, 4, 0);
        let d = Event::pair(0.5, 9, 0, 8, 0);
        let mut v = vec![a, b, c, d];
        v.sort();
        assert_eq!(v, vec![d, c, a, b]);
        assert_eq!((a.i, a.j), (2, 3));
    }

    /// The written-out compare agrees with the documented key `(time, i, kind, j)` under
    /// `OrderedFloat`, signed zeros and NaN included.
    #[test]
    fn the_fast_compare_is_the_documented_tuple_order() {
        let key = |e: &Event| (ordered_float::OrderedFloat(e.time), e.i, e.kind, e.j);
        let times = [-1.0, -0.0, 0.0, 0.5, 1.0, f64::INFINITY, f64::NAN];
        let mut events = Vec::new();
        for &t in &times {
            for i in [0, 1, u32::MAX] {
                for j in [0, 7, u32::MAX] {
                    events.push(Event::wall(t, i as usize, 0, j));
                    events.push(Event::crossing(t, i as usize, 0, j));
                    let mut p = Event::pair(t, 0, 0, 1, 0);
                    (p.i, p.j) = (i, j);
                    events.push(p);
                }
            }
        }
        for a in &events {
            for b in &events {
                assert_eq!(a.cmp(b), key(a).cmp(&key(b)), "{a:?} vs {b:?}");
            }
        }
    }
}
