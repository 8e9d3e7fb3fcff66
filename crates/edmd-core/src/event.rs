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
    /// A pair event; puts the smaller index first.
    #[inline]
    pub fn pair(time: f64, a: usize, count_a: u32, b: usize, count_b: u32) -> Self {
        let (i, ci, j, cj) = if a < b {
            (a, count_a, b, count_b)
        } else {
            (b, count_b, a, count_a)
        };
        Self {
            time,
            i: i as u32,
            j: j as u32,
            kind: EventKind::Pair,
            count_i: ci,
            count_j: cj,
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

    /// The ordering key `(time, i, kind, j)`.
    #[inline]
    fn key(&self) -> (ordered_float::OrderedFloat<f64>, u32, EventKind, u32) {
        (
            ordered_float::OrderedFloat(self.time),
            self.i,
            self.kind,
            self.j,
        )
    }
}

impl Eq for Event {}

impl PartialOrd for Event {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Event {
    /// Earlier first; ties by particle, kind and partner. Counters do not take part: two events
    /// with the same key describe the same physical event.
    fn cmp(&self, other: &Self) -> Ordering {
        self.key().cmp(&other.key())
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
}
