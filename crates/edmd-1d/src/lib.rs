//! # edmd-1d
//!
//! Hard beads on a line for edmd: point beads (radius 0) or rods, equal masses, each end a hard
//! wall, open, or the line closed into a ring.
//!
//! Order on a line never changes, so bead `i` can only ever meet `i − 1`, `i + 1` and the
//! walls: [`Chain`] predicts at most three events per bead, each a division (no quadratic).
//! With equal masses an elastic collision exchanges the two velocities exactly, so the multiset
//! of velocities (with walls: of speeds) is invariant to the last bit — the strongest exactness
//! test an event-driven code can have.
//!
//! ```
//! use edmd_1d::{Chain, End, Ends};
//! use edmd_core::{Elastic, EventHeap, Simulation, Stop};
//!
//! // Three beads between two walls, e = 1.
//! let chain = Chain::new(&[1.0, 2.0, 3.0], &[1.0, 0.0, -2.0], 0.0, 1.0, 4.0,
//!     Ends::Line { left: End::Wall, right: End::Wall }, Elastic);
//! let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
//! sim.run(Stop::Collisions(10_000));
//! let mut speeds: Vec<f64> = sim.model.velocities().iter().map(|v| v.abs()).collect();
//! speeds.sort_by(f64::total_cmp);
//! assert_eq!(speeds, [0.0, 1.0, 2.0]);
//! ```

pub mod chain;
pub mod scene;

pub use chain::{Chain, End, Ends, LEFT, RIGHT};
pub use scene::{run_scene, run_scene_with, Scene};
