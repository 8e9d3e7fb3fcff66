//! The study's system: N point beads with unit gaps, all moving at −1 toward a resting wall at
//! x = 0, far end open, run until no further collision can happen.

use edmd_1d::{Chain, End, Ends};
use edmd_core::{
    CollisionRule, Constant, EventHeap, Limits, Model, Restitution, Simulation, SpeedThreshold,
    Status, Stop, TcModel,
};
use std::time::Instant;

/// Which collision rule a run uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reg {
    /// Constant restitution, collapse detected and reported.
    None,
    /// The TC model with this contact time.
    Tc(f64),
    /// Elastic below this normal approach speed.
    Speed(f64),
}

/// What one run of the column gave.
#[derive(Debug, Clone)]
pub struct Run {
    /// Beads.
    pub n: usize,
    /// `completed`, `collapse` or `collision_cap`.
    pub status: &'static str,
    /// sqrt(E_f / E_i) in the final state (at detection for a collapse, at the cap for a capped
    /// run).
    pub e_eff: f64,
    /// Final kinetic energy over the initial one.
    pub energy_ratio: f64,
    /// Pair collisions.
    pub pair: u64,
    /// Wall collisions.
    pub wall: u64,
    /// Simulated time at the end.
    pub time: f64,
    /// Wall-clock seconds of the run.
    pub seconds: f64,
    /// Collapse: the particles most involved.
    pub culprits: Vec<usize>,
    /// Did the last bead (the one farthest from the wall) take part in any collision? If not,
    /// every longer column carries out exactly the same events up to the end of this run.
    pub last_touched: bool,
}

impl Run {
    /// Pair plus wall collisions.
    pub fn collisions(&self) -> u64 {
        self.pair + self.wall
    }
}

fn restitution(e: f64) -> Restitution {
    Restitution::new("e", e).expect("the study only uses restitutions in [0, 1]")
}

/// The initial state: bead k at x = k + 1, velocity −1.
pub fn initial(n: usize) -> (Vec<f64>, Vec<f64>) {
    ((1..=n).map(|k| k as f64).collect(), vec![-1.0; n])
}

/// Runs the column of `n` beads with pair restitution `e`, wall restitution `ew`, the given
/// regularisation, at most `cap` collisions.
pub fn run(n: usize, e: f64, ew: f64, reg: Reg, cap: u64) -> Run {
    let (pair, wall) = (restitution(e), restitution(ew));
    match reg {
        Reg::None => go(n, Constant { pair, wall }, cap),
        Reg::Tc(tc) => go(
            n,
            TcModel::new(n, pair, wall, tc).expect("the study's t_c values are finite and >= 0"),
            cap,
        ),
        Reg::Speed(v_min) => go(n, SpeedThreshold { pair, wall, v_min }, cap),
    }
}

fn go<R: CollisionRule>(n: usize, rule: R, cap: u64) -> Run {
    let (x, v) = initial(n);
    let chain = Chain::new(
        &x,
        &v,
        0.0,
        1.0,
        (n + 1) as f64,
        Ends::Line {
            left: End::Wall,
            right: End::Open,
        },
        rule,
    );
    let e0 = chain.kinetic_energy();
    let clock = Instant::now();
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0).with_limits(Limits {
        max_collisions: cap,
        detect_collapse: true,
        ..Default::default()
    });
    let status = sim.run(Stop::Quiescent);
    let seconds = clock.elapsed().as_secs_f64();
    let ratio = sim.model.kinetic_energy() / e0;
    let c = sim.counts();
    let culprits = match &status {
        Status::Collapse(info) => info.particles.clone(),
        _ => Vec::new(),
    };
    Run {
        n,
        status: status.word(),
        e_eff: ratio.sqrt(),
        energy_ratio: ratio,
        pair: c.pair,
        wall: c.wall,
        time: sim.time(),
        seconds,
        culprits,
        last_touched: sim.model.beads().last().is_some_and(|b| b.count > 0),
    }
}
