//! # edmd-core
//!
//! The dimension-free core of edmd, an event-driven molecular dynamics engine for hard
//! particles: the [`Model`] trait an engine implements, the [`Simulation`] event loop, the
//! [`Scheduler`]s that find the next event, [`CollisionRule`]s, [`Observer`]s and the
//! shared scene pieces. It knows nothing of any dimension: `edmd-1d` and `edmd-2d` are two
//! implementations, and yours can be a third.
//!
//! ## Architecture in brief
//! - Particles keep their own clocks ([`Particle`]): an event advances only its participants.
//! - Every event remembers its participants' collision counters; when a particle's trajectory
//!   changes its counter changes, and events predicted before that are recognised as stale when
//!   they reach the front of the queue (lazy deletion).
//! - Events are totally ordered by `(time, i, kind, j)`, so simultaneous events are carried out
//!   in a documented, deterministic order, and every scheduler gives the same sequence.
//! - The loop is generic over model, scheduler and observer: each combination is compiled into
//!   its own loop, with no dynamic dispatch and no runtime feature flags on the hot path.
//!
//! ## Reusing the loop: beads on a ring in 60 lines
//! This is everything another project writes to get an event-driven engine: a state, the
//! predictions, the collision. Here: `n` point beads of equal mass on a ring of length `l`.
//!
//! ```
//! use edmd_core::{
//!     kinematics::{closing_time, line_collision},
//!     Event, EventHeap, Model, Observer, Outcome, PairCollision, Particle, Simulation, Stop,
//! };
//!
//! struct Ring { beads: Vec<Particle<f64>>, l: f64 }
//!
//! impl Ring {
//!     /// Bead `i`'s forward neighbour and the shift that unwraps the ring between them.
//!     fn ahead(&self, i: usize) -> (usize, f64) {
//!         if i + 1 < self.beads.len() { (i + 1, 0.0) } else { (0, self.l) }
//!     }
//!     fn pair_event(&self, i: usize) -> Option<Event> {
//!         let (j, shift) = self.ahead(i);
//!         let (a, b) = (&self.beads[i], &self.beads[j]);
//!         let t0 = a.t.max(b.t); // predict from the later clock: a pure function of the state
//!         let gap = (b.position_at(t0) + shift) - a.position_at(t0);
//!         closing_time(gap, a.v - b.v).map(|dt| Event::pair(t0 + dt, i, a.count, j, b.count))
//!     }
//! }
//!
//! impl Model for Ring {
//!     fn len(&self) -> usize { self.beads.len() }
//!     fn counter(&self, i: usize) -> u32 { self.beads[i].count }
//!     fn predict<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
//!         let n = self.beads.len();
//!         self.pair_event(i).map(&mut *sink);
//!         self.pair_event((i + n - 1) % n).map(&mut *sink);
//!     }
//!     fn predict_all<F: FnMut(Event)>(&self, sink: &mut F) {
//!         (0..self.beads.len()).filter_map(|i| self.pair_event(i)).for_each(sink);
//!     }
//!     fn execute<O: Observer>(&mut self, e: &Event, obs: &mut O) -> Outcome {
//!         let (i, j) = (e.i as usize, e.j as usize);
//!         for k in [i, j] { self.beads[k].advance(e.time); self.beads[k].count += 1; }
//!         let (vi, vj) = line_collision(self.beads[i].v, self.beads[j].v, 1.0);
//!         let impulse = (vi - self.beads[i].v).abs();
//!         self.beads[i].v = vi;
//!         self.beads[j].v = vj;
//!         obs.pair(&PairCollision { time: e.time, i, j, virial: 0.0, impulse, energy_change: 0.0 });
//!         Outcome::Two(i, j)
//!     }
//!     fn synchronise(&mut self, t: f64) { self.beads.iter_mut().for_each(|b| b.advance(t)); }
//!     fn rebase(&mut self, shift: f64) { self.beads.iter_mut().for_each(|b| b.t -= shift); }
//!     fn kinetic_energy(&self) -> f64 { self.beads.iter().map(|b| 0.5 * b.v * b.v).sum() }
//! }
//!
//! let v = [1.0, -0.5, 0.25, 0.0];
//! let beads = v.iter().enumerate().map(|(k, &v)| Particle::new(k as f64, v)).collect();
//! let mut sim = Simulation::new(Ring { beads, l: 4.0 }, EventHeap::new(), (), 0.0);
//! sim.run(Stop::Collisions(1000));
//! // Elastic exchanges: the multiset of velocities is exactly the initial one.
//! let mut after: Vec<f64> = sim.model.beads.iter().map(|b| b.v).collect();
//! after.sort_by(f64::total_cmp);
//! assert_eq!(after, [-0.5, 0.0, 0.25, 1.0]);
//! assert_eq!(sim.counts().pair, 1000);
//! ```

pub mod alloc;
mod bucket_heap;
pub mod calendar;
pub mod error;
pub mod event;
pub mod hint;
pub mod init;
pub mod io;
pub mod kinematics;
pub mod ladder;
pub mod model;
pub mod observe;
pub mod output;
pub mod particle;
pub mod rule;
pub mod runner;
pub mod scene;
pub mod scheduler;
pub mod sim;
pub mod stats;
#[cfg(test)]
mod testing;
pub mod vector;

pub use calendar::CalendarQueue;
pub use error::{EdmdError, Result};
pub use event::{Event, EventKind};
pub use ladder::LadderQueue;
pub use model::{Model, Outcome};
pub use observe::{EventRecord, Observer, PairCollision, Sum, Tally, WallCollision};
pub use particle::Particle;
pub use rule::{CollisionRule, Constant, Elastic, Restitution, SpeedThreshold, TcModel};
pub use scheduler::{AllPairs, EarliestEventQueue, EventHeap, Scheduler};
pub use sim::{CollapseInfo, Counts, Limits, Simulation, Status, Stop};
pub use vector::Vector;
