//! Studies: `cargo xtask study restitution [--quick]` (the effective restitution of a column of
//! beads hitting a wall, `docs/restitution.md`) and `cargo xtask study numerics [--quick]` (long
//! runs and extreme inputs, `docs/numerics.md`).

mod column;
pub mod lyapunov;
mod numerics;
mod restitution;

pub use numerics::numerics;
pub use restitution::restitution;
