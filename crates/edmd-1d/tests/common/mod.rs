//! Shared pieces of the 1D integration tests: the line's ends and a checked constant rule.
#![allow(dead_code)]
#![allow(clippy::unwrap_used)] // tests fail loudly by design

use edmd_1d::{End, Ends};
use edmd_core::{Constant, Restitution};

/// Both ends open.
pub const OPEN: Ends = Ends::Line {
    left: End::Open,
    right: End::Open,
};
/// A wall on the left, open on the right.
pub const WALL_OPEN: Ends = Ends::Line {
    left: End::Wall,
    right: End::Open,
};
/// Walls at both ends.
pub const WALLS: Ends = Ends::Line {
    left: End::Wall,
    right: End::Wall,
};

/// Constant restitution `e` for pairs and `ew` for walls.
pub fn constant(e: f64, ew: f64) -> Constant {
    Constant {
        pair: Restitution::new("e", e).unwrap(),
        wall: Restitution::new("e_w", ew).unwrap(),
    }
}
