//! The contract between an engine (beads, discs, your own shapes) and the event loop.

use crate::event::Event;
use crate::observe::Observer;

/// Which particles an executed event changed, so the scheduler knows what to predict again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The trajectory of one particle changed (a wall collision, a periodic wrap): all its
    /// events are stale and are predicted anew.
    One(usize),
    /// The trajectories of two particles changed (a pair collision).
    Two(usize, usize),
    /// A particle crossed a cell face: its trajectory is unchanged, so its pending events stay
    /// valid, but it has new neighbours. The model predicts only what is new
    /// ([`Model::predict_regrouped`]).
    Regrouped(usize),
}

/// An event-driven model: particles, their boundaries and their collision rule.
///
/// The event loop ([`crate::Simulation`]) and every scheduler are generic over this trait, so
/// each engine is compiled into its own loop with no dynamic dispatch.
///
/// Contract, which the schedulers rely on for identical event sequences:
/// - predictions are pure functions of the particles' stored states (positions at their own
///   clocks, velocities): never of the time the prediction is made. Predict a pair from the later
///   of the two clocks, and compute pair `(i, j)` identically whichever of the two asks;
/// - no event is predicted before the later clock of its participants;
/// - candidate partners are symmetric: if `predict(i)` reports a pair with `j`, `predict(j)`
///   reports it with `i`.
pub trait Model {
    /// Number of particles.
    fn len(&self) -> usize;

    /// True if there are no particles.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The collision counter of particle `i`: it changes whenever `i`'s trajectory changes.
    fn counter(&self, i: usize) -> u32;

    /// Is a popped event still valid? By default: the counters it was predicted with are current.
    #[inline]
    fn is_current(&self, event: &Event) -> bool {
        match event.kind {
            crate::EventKind::Pair => {
                self.counter(event.i as usize) == event.count_i
                    && self.counter(event.j as usize) == event.count_j
            }
            _ => self.counter(event.i as usize) == event.count_i,
        }
    }

    /// Reports every event of particle `i` that follows from the current state: pairs with its
    /// candidate partners (neighbours, cell mates), its boundary events, its next cell crossing.
    fn predict<F: FnMut(Event)>(&self, i: usize, sink: &mut F);

    /// The earliest of the events [`Model::predict`] reports for `i` under the event order
    /// (time, then `i`, kind, `j`), or [`Event::NEVER`]: the one entry per particle that the
    /// calendar and earliest-event queues keep. The default asks `predict` and keeps the
    /// minimum.
    #[inline]
    fn earliest(&self, i: usize) -> Event {
        earliest_predicted(self, i)
    }

    /// The entry of particle `p` just after its pair collision with `partner` (each of an
    /// [`Outcome::Two`]), for the queues that keep one event per particle. The default is
    /// [`Model::earliest`]. A model may leave out what it knows cannot be earliest, as long
    /// as the entry is the same event: an elastic chain's two beads separate after their
    /// exchange, so each has one neighbour left to ask instead of two.
    #[inline]
    fn earliest_after(&self, p: usize, partner: usize) -> Event {
        let _ = partner;
        self.earliest(p)
    }

    /// The entry of particle `i` after a [`Outcome::Regrouped`] crossing, for the queues that
    /// keep one event per particle. The default is [`Model::earliest`]. A model may answer
    /// from less work if it returns an entry that keeps the event sequence (the discs: the best
    /// pair with the cells that stay adjacent, remembered from the last full prediction, plus
    /// the new cells). What such an entry may leave out is a pair whose partner has itself
    /// predicted it since (a disc that moved in, or collided, predicted its pairs with `i`
    /// then): every pair event is still in at least one partner's entry when it is the next.
    #[inline]
    fn earliest_regrouped(&self, i: usize) -> Event {
        self.earliest(i)
    }

    /// After a [`Outcome::Regrouped`] crossing: reports the events that the crossing made
    /// possible (pairs with new neighbours, the next crossing). The default predicts everything
    /// again, which is correct when the model's crossing events are validated by their own
    /// counter (see [`Model::is_current`]).
    fn predict_regrouped<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
        self.predict(i, sink);
    }

    /// Reports, with no acceleration structure, every pair event of every pair and every
    /// boundary event: the O(N²) reference that the all-pairs scan uses every step.
    fn predict_all<F: FnMut(Event)>(&self, sink: &mut F);

    /// Carries out a valid event at `event.time`, telling `observer` about collisions.
    fn execute<O: Observer>(&mut self, event: &Event, observer: &mut O) -> Outcome;

    /// Moves every particle's clock to `t`.
    fn synchronise(&mut self, t: f64);

    /// Moves the time origin forward by `shift` (every stored time decreases by `shift`).
    /// Called after [`Model::synchronise`]`(shift)`.
    fn rebase(&mut self, shift: f64);

    /// Total kinetic energy, computed from the velocities.
    fn kinetic_energy(&self) -> f64;

    /// How many events ahead the calendar queue should tell the model what is coming
    /// ([`Model::prefetch`]); asked once per rebuild. 0, the default, turns the look-ahead
    /// off: a state that fits in the cache gains nothing from it and pays its instructions.
    fn look_ahead(&self) -> usize {
        0
    }

    /// A hint: `event` is probably the `ahead`-th next event (1 ..= [`Model::look_ahead`]). A
    /// large model, whose state does not fit in the cache, may start loading what that event
    /// will read, a step at a time: the further ahead, the less of it is in the cache yet. It
    /// must change nothing.
    #[inline]
    fn prefetch(&self, _event: &Event, _ahead: usize) {}

    /// Stores the particles again in an order that keeps neighbours together in memory, if the
    /// model does that (a fluid's particles drift away from their storage neighbours over a
    /// long run, and every prediction then reads scattered memory). The simulation calls it
    /// when it builds its queue ([`crate::Simulation::new`]) and when it moves the time
    /// origin, right before it rebuilds the queue. The model calls `swap(a, b)` for each
    /// exchange of two particles' places it makes, in order, so that whatever the caller keeps
    /// per particle can follow (the simulation's collapse detector does). Returns whether
    /// anything moved. Events, observers and outputs are unaffected: predictions are pure
    /// functions of the particles' states, and observers and outputs name particles by
    /// [`Model::id`]. Default: never.
    fn renumber<F: FnMut(usize, usize)>(&mut self, _swap: F) -> bool {
        false
    }

    /// The stable id of the particle stored at `i`: its index in the input the model was built
    /// from, by which observers, outputs and restarts name it. Default: `i`.
    #[inline]
    fn id(&self, i: usize) -> usize {
        i
    }

    /// Can a collision lose energy? Only then can collision intervals shrink geometrically
    /// (inelastic collapse), so only then does the event loop keep the collapse detector's
    /// per-particle record (40 bytes a particle and two cache lines an event). An elastic
    /// model still gets the cheap windowed check against time standing still. The default is
    /// the safe answer.
    fn dissipative(&self) -> bool {
        true
    }
}

/// The minimum of the events [`Model::predict`] reports for `i`, or [`Event::NEVER`]: what
/// [`Model::earliest`] returns unless a model answers faster, and the reference such an
/// answer must equal.
#[inline]
pub fn earliest_predicted<M: Model + ?Sized>(model: &M, i: usize) -> Event {
    let mut best = Event::NEVER;
    model.predict(i, &mut |e: Event| {
        if e < best {
            best = e;
        }
    });
    best
}

/// From this many particles up a model's state (with the queue's records, ~100–200 B a
/// particle) outgrows a core's 2 MB cache and the calendar's look-ahead pays for itself
/// (measured: slower at 10⁴ discs, 17 % faster at 10⁵).
pub const LOOK_AHEAD_FROM: usize = 20_000;

/// What a model of `n` particles answers to [`Model::look_ahead`]: `depth` from
/// [`LOOK_AHEAD_FROM`] particles up, 0 below.
///
/// ```
/// use edmd_core::model::look_ahead_depth;
/// assert_eq!(look_ahead_depth(1_000, 3), 0);
/// assert_eq!(look_ahead_depth(1_000_000, 3), 3);
/// ```
#[inline]
pub fn look_ahead_depth(n: usize, depth: usize) -> usize {
    if n >= LOOK_AHEAD_FROM {
        depth
    } else {
        0
    }
}

/// Applies the permutation `order` (the particle to store at `k` is the one now at
/// `order[k]`) by swaps, calling `swap(a, b)` for each, so that every per-particle array of a
/// model (and of its collision rule) follows in place, with no copy: O(N) swaps and no
/// allocation. The top bit of each entry marks it done while the cycles are followed, and is
/// cleared again before returning, so `order` must hold indices below 2³¹.
///
/// ```
/// let mut order = vec![2, 0, 3, 1];
/// let mut data = vec!['a', 'b', 'c', 'd'];
/// edmd_core::model::permute_by_swaps(&mut order, |a, b| data.swap(a, b));
/// assert_eq!(data, ['c', 'a', 'd', 'b']);
/// assert_eq!(order, [2, 0, 3, 1]);
/// ```
pub fn permute_by_swaps<F: FnMut(usize, usize)>(order: &mut [u32], mut swap: F) {
    const DONE: u32 = 1 << 31;
    for start in 0..order.len() {
        if order[start] & DONE != 0 {
            continue;
        }
        // The cycle start → order[start] → …: each step fills slot `k` from the slot its
        // particle now sits in, which then holds the cycle's first particle until the end.
        let mut k = start;
        loop {
            let from = (order[k] & !DONE) as usize;
            order[k] |= DONE;
            if from == start {
                break;
            }
            swap(k, from);
            k = from;
        }
    }
    for o in order.iter_mut() {
        *o &= !DONE;
    }
}
