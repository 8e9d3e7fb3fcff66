//! # edmd-2d
//!
//! Hard discs in two dimensions for edmd: equal discs in a box whose axes are each bounded by
//! hard walls or periodic, run by the event loop of [`edmd_core`].
//!
//! ## Architecture
//! - [`Discs`] implements [`edmd_core::Model`] and [`edmd_core::runner::Engine`]. It is generic
//!   over the collision rule, so an elastic scene is compiled without any trace of inelasticity.
//! - Candidate partners come from a cell list (cells at least one diameter wide, each a
//!   two-disc record with an overflow list for fuller cells). Crossing a cell face is an event that changes only the membership:
//!   it keeps the disc's collision counter, is validated by its own crossing serial, and adds
//!   only the pairs with the row or column of cells that has just become adjacent.
//! - Periodic axes keep every centre in [0, L] with *wrap events* at the exact box edge, so the
//!   image of a partner is the one of its neighbouring cell and the all-pairs reference only
//!   needs the images −L, 0, +L: the two schedulers produce bit-identical collision sequences.
//!   A periodic axis shorter than three diameters has a single cell whose pairs try all three
//!   images.
//! - [`scene`] reads scene files (documented in `docs/scenes-2d.md`), [`generate`] makes
//!   random and lattice starts from the scene's seed, [`render`](fn@render) draws SVG and PNG
//!   pictures.
//!
//! ```
//! use edmd_2d::{Discs, Domain, System, Vec2};
//! use edmd_core::{Elastic, EventHeap, Simulation, Stop};
//! // Two discs of radius 1 flying at each other along x: they meet when the gap of 2 closes.
//! let system = System {
//!     domain: Domain::walls(20.0, 10.0),
//!     radius: 1.0,
//!     mass: 1.0,
//!     positions: vec![Vec2::new(5.0, 5.0), Vec2::new(9.0, 5.0)],
//!     velocities: vec![Vec2::new(1.0, 0.0), Vec2::new(-1.0, 0.0)],
//! };
//! let mut sim = Simulation::new(Discs::new(&system, Elastic)?, EventHeap::new(), (), 0.0);
//! sim.run(Stop::Collisions(1));
//! assert_eq!(sim.now(), 1.0);
//! assert_eq!(sim.model.discs()[0].v, Vec2::new(-1.0, 0.0));
//! # Ok::<(), edmd_core::EdmdError>(())
//! ```

mod discs;
pub mod generate;
mod geometry;
mod grid;
mod render;
pub mod scene;
mod system;

pub use discs::{Disc, Discs, RENUMBER_FROM};
pub use geometry::{Boundary, Domain, Vec2, WALL_NAMES};
pub use render::{png, svg, Format, Snapshot};
pub use scene::{run_scene, run_scene_with, Prepared, Scene};
pub use system::{System, CONTACT_TOLERANCE};

use edmd_core::scene::RuleVisitor;
use edmd_core::{CollisionRule, EdmdError, EventHeap, Result, Simulation, Status, Stop};

impl<R: CollisionRule> Discs<R> {
    /// The state at time `t` (current origin) as a picture's content.
    pub fn snapshot(&self, t: f64) -> Snapshot {
        Snapshot {
            domain: *self.domain(),
            radius: self.radius(),
            positions: self.in_id_order(|d| self.domain().wrap(d.position_at(t))),
            velocities: self.in_id_order(|d| d.v),
        }
    }
}

/// Runs a prepared scene with the event queue up to absolute time `at`.
struct Advance {
    prepared: Prepared,
    at: f64,
}

impl RuleVisitor for Advance {
    type Output = Result<Snapshot>;
    fn visit<R: CollisionRule + Clone + Send + 'static>(self, rule: R) -> Result<Snapshot> {
        let p = self.prepared;
        let start = p.options.start_time;
        let model = p.discs(rule)?;
        let mut sim =
            Simulation::new(model, EventHeap::new(), (), start).with_limits(p.options.limits);
        match sim.run(Stop::Time(self.at)) {
            // A time stop idles to its time when no event is left: never quiescent.
            Status::Completed | Status::Quiescent => Ok(sim.model.snapshot(sim.now())),
            Status::CollisionCap => Err(EdmdError::NotReached {
                time: self.at,
                reason: edmd_core::sim::cap_message(p.options.limits.max_collisions),
            }),
            Status::Stalled => Err(EdmdError::NotReached {
                time: self.at,
                reason: edmd_core::sim::stalled_message(sim.quiet_events()),
            }),
            Status::Collapse(c) => Err(EdmdError::NotReached {
                time: self.at,
                reason: c.to_string(),
            }),
        }
    }
}

/// Draws the scene's box and discs at absolute time `at` (the scene is run there with the
/// event queue; `None`: the initial state), as SVG or PNG, with velocity arrows if `arrows`
/// (an arrow shows how far its disc travels in the time the rms speed needs for one diameter).
pub fn render(text: &str, at: Option<f64>, format: Format, arrows: bool) -> Result<Vec<u8>> {
    let prepared = Scene::parse(text)?.prepare()?;
    let snap = match at {
        None => Snapshot {
            domain: prepared.system.domain,
            radius: prepared.system.radius,
            positions: prepared
                .system
                .positions
                .iter()
                .map(|p| prepared.system.domain.wrap(*p))
                .collect(),
            velocities: prepared.system.velocities.clone(),
        },
        Some(t) => {
            let t = edmd_core::error::finite(|| "render time".into(), t)?;
            let start = prepared.options.start_time;
            if t < start {
                return Err(EdmdError::scene(
                    "time",
                    format!("cannot draw t = {t}: the scene starts at {start}"),
                ));
            }
            let rule = prepared.rule.clone();
            rule.visit(Advance { prepared, at: t })?
        }
    };
    match format {
        Format::Svg => Ok(svg(&snap, arrows).into_bytes()),
        Format::Png => png(&snap, arrows),
    }
}
