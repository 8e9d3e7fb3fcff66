//! One-dimensional scene files (see `docs/scenes.md` for every key).

use crate::chain::{Chain, End, Ends};
use edmd_core::error::finite;
use edmd_core::output::{OutputSpec, RestartSpec};
use edmd_core::runner::{self, Outputs, Request, RunOptions, RunOutput};
use edmd_core::scene::{
    all_finite, check_count, check_generated_count, explicit_or_generated, from_json, CollapseSpec,
    RuleChoice, RuleVisitor, SchedulerKind, StopSpec,
};
use edmd_core::{CollisionRule, EdmdError, Limits, Result, Stop};
use rand::Rng as _;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

fn one() -> f64 {
    1.0
}

/// What is at one end of the line, as written in a scene.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum EndSpec {
    /// A hard wall.
    Wall,
    /// Nothing.
    Open,
}

/// `"box"`: the line from 0 to `length`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LineSpec {
    /// Length L.
    pub length: f64,
    /// Left end (default wall).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left: Option<EndSpec>,
    /// Right end (default wall).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right: Option<EndSpec>,
    /// A ring instead of ends.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub periodic: Option<bool>,
}

/// How to place generated beads.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum PositionGen {
    /// Equally spaced: first centre at `first`, surface gap `gap` between neighbours.
    Chain {
        /// Centre of bead 0.
        first: f64,
        /// Surface-to-surface gap.
        gap: f64,
    },
    /// Uniformly random non-overlapping (exact hard-rod equilibrium sampling) over the line.
    Random,
}

/// How to give generated beads velocities.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum VelocityGen {
    /// Every bead the same velocity.
    Uniform(f64),
    /// Gaussian (Maxwell–Boltzmann) at a temperature, kinetic energy rescaled to exactly N T/2.
    Maxwell {
        /// Temperature (k_B = 1).
        temperature: f64,
        /// Subtract the mean velocity first (default true).
        #[serde(default = "yes")]
        zero_momentum: bool,
    },
}

fn yes() -> bool {
    true
}

/// `"generate"`: initial conditions made from the scene's seed.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Generate {
    /// Number of beads.
    pub count: usize,
    /// Positions, unless `"positions"` is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub positions: Option<PositionGen>,
    /// Velocities, unless `"velocities"` is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocities: Option<VelocityGen>,
}

/// A one-dimensional scene.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Must be 1.
    pub dimension: u32,
    /// Free text, ignored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The line.
    #[serde(rename = "box")]
    pub line: LineSpec,
    /// Bead radius (0: point beads).
    #[serde(default)]
    pub radius: f64,
    /// Bead mass.
    #[serde(default = "one")]
    pub mass: f64,
    /// Pair restitution e.
    #[serde(default = "one")]
    pub restitution: f64,
    /// Wall restitution e_w.
    #[serde(default = "one")]
    pub wall_restitution: f64,
    /// Bead centres, increasing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub positions: Option<Vec<f64>>,
    /// Bead velocities.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocities: Option<Vec<f64>>,
    /// Generated initial conditions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generate: Option<Generate>,
    /// When to stop.
    pub stop: StopSpec,
    /// Seed for everything random.
    #[serde(default)]
    pub seed: u64,
    /// Which scheduler.
    #[serde(default)]
    pub scheduler: SchedulerKind,
    /// Collapse regularisation and detection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collapse: Option<CollapseSpec>,
    /// Absolute time of the initial state (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// What the run writes (trajectories, thermo log, restart files; see `docs/outputs.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<OutputSpec>,
    /// The unsynchronised state of a restart file (written by `edmd run`): `positions` are
    /// then each bead's position at its own clock.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart: Option<RestartSpec>,
}

/// A scene checked and turned into numbers, ready to build a [`Chain`].
#[derive(Debug, Clone)]
pub struct Prepared {
    /// Centres.
    pub positions: Vec<f64>,
    /// Velocities.
    pub velocities: Vec<f64>,
    /// The ends.
    pub ends: Ends,
    /// Radius.
    pub radius: f64,
    /// Mass.
    pub mass: f64,
    /// Length.
    pub length: f64,
    /// The collision rule.
    pub rule: RuleChoice,
    /// How to run.
    pub options: RunOptions,
    /// The restart state, if the scene is a restart file.
    pub restart: Option<RestartSpec>,
}

/// What a bead takes at least (its record and its queue entry, 64 B; peak RSS over N is
/// 107–128 B at 10⁵ beads in `docs/performance.md`): a generated count beyond the machine's
/// memory at this rate is an error before anything is placed.
const BYTES_PER_BEAD: usize = 64;

impl Scene {
    /// Parses scene JSON (unknown keys are errors).
    pub fn parse(text: &str) -> Result<Self> {
        from_json(text)
    }

    fn ends(&self) -> Result<Ends> {
        let l = &self.line;
        match l.periodic {
            Some(true) => {
                if l.left.is_some() || l.right.is_some() {
                    return Err(EdmdError::scene(
                        "box",
                        "a periodic line has no ends: drop `left`/`right` or `periodic`",
                    ));
                }
                Ok(Ends::Periodic)
            }
            _ => {
                let e = |s: Option<EndSpec>| match s.unwrap_or(EndSpec::Wall) {
                    EndSpec::Wall => End::Wall,
                    EndSpec::Open => End::Open,
                };
                Ok(Ends::Line {
                    left: e(l.left),
                    right: e(l.right),
                })
            }
        }
    }

    /// Checks everything and produces the numbers the engine needs.
    pub fn prepare(&self) -> Result<Prepared> {
        if self.dimension != 1 {
            return Err(EdmdError::scene(
                "dimension",
                format!("this is the 1D loader, got {}", self.dimension),
            ));
        }
        if let Some(g) = &self.generate {
            check_count(g.count, BYTES_PER_BEAD)?;
        }
        let length = finite(|| "box.length".into(), self.line.length)?;
        if length <= 0.0 {
            return Err(EdmdError::scene(
                "box.length",
                format!("must be > 0, got {length}"),
            ));
        }
        let radius = finite(|| "radius".into(), self.radius)?;
        if radius < 0.0 {
            return Err(EdmdError::scene(
                "radius",
                format!("must be >= 0, got {radius}"),
            ));
        }
        let mass = finite(|| "mass".into(), self.mass)?;
        if mass <= 0.0 {
            return Err(EdmdError::scene("mass", format!("must be > 0, got {mass}")));
        }
        finite(|| "restitution".into(), self.restitution)?;
        finite(|| "wall_restitution".into(), self.wall_restitution)?;
        let ends = self.ends()?;
        let start = finite(|| "time".into(), self.time.unwrap_or(0.0))?;
        let mut rng = edmd_core::init::rng(self.seed);
        let (positions, velocities) = self.initial_state(&mut rng, ends, radius, mass, length)?;
        if let Some(o) = &self.output {
            o.validate()?;
        }
        match &self.restart {
            // Positions at different clocks need not be ordered: order, overlaps and the box are
            // judged where the beads are at the restart time, to the contact tolerance of a state
            // written at a collision (beads in contact to a few ulps).
            Some(r) => {
                r.validate(positions.len(), start)?;
                let mut at_now: Vec<f64> = positions
                    .iter()
                    .zip(&velocities)
                    .zip(&r.clocks)
                    .map(|((x, v), t)| x + v * (r.now - t))
                    .collect();
                // A ring's beads are stored unwrapped from the first, which may have gone round
                // since its clock: all are shifted by the whole laps that bring it into [0, L).
                if let (Ends::Periodic, Some(&x0)) = (ends, at_now.first()) {
                    let laps = (x0 / length).floor() * length;
                    at_now.iter_mut().for_each(|x| *x -= laps);
                }
                let reach = radius * (1.0 - RESTART_TOLERANCE);
                check_state(&at_now, &velocities, ends, reach, length).map_err(|e| match e {
                    // The positions judged are where the clocks put the beads at the restart
                    // time, not the ones written: say so, and that the clocks may be at fault.
                    EdmdError::InvalidScene { key, message } if key == "positions" => {
                        EdmdError::scene(
                            "positions",
                            format!(
                                "at the restart time {} (each bead moved from its clock in \
                                 restart.clocks): {message}",
                                r.now
                            ),
                        )
                    }
                    e => e,
                })?;
            }
            None => check_state(&positions, &velocities, ends, radius, length)?,
        }
        let n = positions.len();
        let rule = RuleChoice::new(
            self.restitution,
            self.wall_restitution,
            self.collapse.as_ref(),
            n,
        )?;
        let can_end_quiet =
            matches!(ends, Ends::Line { left, right } if left == End::Open || right == End::Open);
        let (stop, cap) = self.stop.resolve(can_end_quiet, start)?;
        let detect = self
            .collapse
            .as_ref()
            .and_then(|c| c.detect)
            .unwrap_or(true);
        let options = RunOptions {
            scheduler: self.scheduler,
            stop,
            limits: Limits {
                max_collisions: cap,
                detect_collapse: detect,
                ..Limits::default()
            },
            start_time: start,
            events_csv: None,
            rule: String::new(),
            resume: self.restart.as_ref().map(RestartSpec::resume),
        };
        Ok(Prepared {
            positions,
            velocities,
            ends,
            radius,
            mass,
            length,
            rule,
            options,
            restart: self.restart.clone(),
        })
    }

    fn initial_state(
        &self,
        rng: &mut edmd_core::init::Rng,
        ends: Ends,
        radius: f64,
        mass: f64,
        length: f64,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let gen = self.generate.as_ref();
        let positions = explicit_or_generated(
            "positions",
            self.positions.as_ref(),
            gen.and_then(|g| g.positions.as_ref()),
            |p| {
                all_finite("positions", p.iter().copied())?;
                Ok(p.clone())
            },
            |pg| generate_positions(pg, gen.map_or(0, |g| g.count), rng, ends, radius, length),
        )?;
        let n = positions.len();
        check_generated_count(gen.map(|g| g.count), n)?;
        let velocities = explicit_or_generated(
            "velocities",
            self.velocities.as_ref(),
            gen.and_then(|g| g.velocities.as_ref()),
            |v| {
                all_finite("velocities", v.iter().copied())?;
                Ok(v.clone())
            },
            |vg| match vg {
                VelocityGen::Uniform(v) => {
                    finite(|| "generate.velocities.uniform".into(), *v)?;
                    Ok(vec![*v; n])
                }
                VelocityGen::Maxwell {
                    temperature,
                    zero_momentum,
                } => edmd_core::init::maxwell_from_scene::<f64>(
                    rng,
                    n,
                    *temperature,
                    mass,
                    *zero_momentum,
                ),
            },
        )?;
        if velocities.len() != n {
            return Err(EdmdError::scene(
                "velocities",
                format!(
                    "has {} entries but there are {n} positions",
                    velocities.len()
                ),
            ));
        }
        Ok((positions, velocities))
    }
}

/// Accessible interval for bead centres: `[lo, hi]`.
fn accessible(ends: Ends, radius: f64, length: f64) -> (f64, f64) {
    match ends {
        Ends::Periodic => (0.0, length),
        Ends::Line { .. } => (radius, length - radius),
    }
}

fn generate_positions(
    g: &PositionGen,
    n: usize,
    rng: &mut edmd_core::init::Rng,
    ends: Ends,
    radius: f64,
    length: f64,
) -> Result<Vec<f64>> {
    let sigma = 2.0 * radius;
    match g {
        PositionGen::Chain { first, gap } => {
            let first = finite(|| "generate.positions.chain.first".into(), *first)?;
            let gap = finite(|| "generate.positions.chain.gap".into(), *gap)?;
            if gap < 0.0 {
                return Err(EdmdError::scene(
                    "generate.positions.chain.gap",
                    format!("must be >= 0, got {gap}"),
                ));
            }
            Ok((0..n).map(|k| first + k as f64 * (sigma + gap)).collect())
        }
        PositionGen::Random => {
            // Exact equilibrium sampling of hard rods: N uniform points on the free length,
            // sorted, then each pushed right by the rods before it.
            let (lo, hi) = accessible(ends, radius, length);
            let free = match ends {
                Ends::Periodic => length - n as f64 * sigma,
                Ends::Line { .. } => (hi - lo) - (n.saturating_sub(1)) as f64 * sigma,
            };
            if free < 0.0 {
                return Err(EdmdError::scene(
                    "generate.count",
                    format!(
                        "{n} beads of diameter {sigma} do not fit on a line of length {length}"
                    ),
                ));
            }
            let mut u: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * free).collect();
            u.sort_by(f64::total_cmp);
            Ok(u.iter()
                .enumerate()
                .map(|(k, x)| lo + x + k as f64 * sigma)
                .collect())
        }
    }
}

/// Relative tolerance of a restart's contacts and walls, as in 2D
/// (`edmd_2d::CONTACT_TOLERANCE`): beads closer than σ (1 − 10⁻⁹) overlap.
const RESTART_TOLERANCE: f64 = 1e-9;

/// Checks order, overlaps and the box.
fn check_state(
    positions: &[f64],
    velocities: &[f64],
    ends: Ends,
    radius: f64,
    length: f64,
) -> Result<()> {
    let n = positions.len();
    if n == 0 {
        return Err(EdmdError::scene(
            "positions",
            "the system is empty: give at least one bead",
        ));
    }
    if velocities.len() != n {
        return Err(EdmdError::scene(
            "velocities",
            format!(
                "has {} entries but there are {n} positions",
                velocities.len()
            ),
        ));
    }
    edmd_core::scene::check_scale(velocities.iter().map(|v| v * v), length, "length")?;
    let sigma = 2.0 * radius;
    for k in 1..n {
        let (a, b) = (positions[k - 1], positions[k]);
        if b < a {
            return Err(EdmdError::scene(
                "positions",
                format!(
                    "bead {k} at x = {b} comes before bead {} at x = {a}: positions must increase",
                    k - 1
                ),
            ));
        }
        if b - a < sigma {
            return Err(EdmdError::Overlap {
                i: k - 1,
                j: k,
                distance: b - a,
                contact: sigma,
            });
        }
    }
    match ends {
        Ends::Periodic => {
            let x0 = positions[0];
            if !(0.0..length).contains(&x0) {
                return Err(EdmdError::OutsideBox {
                    i: 0,
                    detail: format!("x = {x0}, the first bead of a ring must lie in [0, {length})"),
                });
            }
            // One bead meets only its own image, a ring's length away: it must fit.
            if n == 1 && length < sigma {
                return Err(EdmdError::scene(
                    "radius",
                    format!(
                        "a bead of diameter {sigma} does not fit on a ring of length {length}: \
                         it would overlap itself"
                    ),
                ));
            }
            let last = positions[n - 1];
            if n > 1 && (x0 + length) - last < sigma {
                return Err(EdmdError::Overlap {
                    i: 0,
                    j: n - 1,
                    distance: (x0 + length) - last,
                    contact: sigma,
                });
            }
        }
        Ends::Line { .. } => {
            for (k, &x) in positions.iter().enumerate() {
                if x - radius < 0.0 || x + radius > length {
                    return Err(EdmdError::OutsideBox {
                        i: k,
                        detail: format!(
                            "bead at x = {x} with radius {radius} does not fit in [0, {length}]"
                        ),
                    });
                }
            }
        }
    }
    check_room(positions, velocities, ends, radius, length)
}

/// Beads that fill their line exactly, between two walls or round a ring, are packed solid:
/// any motion among them (on a ring: any but one common velocity, which turns the ring as a
/// whole) is infinitely many collisions at one instant. The collapse detector would stop such a
/// run, but the input is what is wrong. The test is exact — every gap and end space is 0 —
/// which the overlap checks before make well defined (each is ≥ 0 there).
fn check_room(
    positions: &[f64],
    velocities: &[f64],
    ends: Ends,
    radius: f64,
    length: f64,
) -> Result<()> {
    let sigma = 2.0 * radius;
    let (n, first, last) = (
        positions.len(),
        positions[0],
        positions[positions.len() - 1],
    );
    let gaps_closed = positions.windows(2).all(|w| (w[1] - w[0]) - sigma == 0.0);
    let (filled, still, (what, noun)) = match ends {
        Ends::Line {
            left: End::Wall,
            right: End::Wall,
        } => (
            gaps_closed && first - radius == 0.0 && (length - radius) - last == 0.0,
            0.0,
            ("walled line", "line"),
        ),
        Ends::Periodic => (
            gaps_closed && n > 1 && ((first + length) - last) - sigma == 0.0,
            velocities[0],
            ("ring", "ring"),
        ),
        Ends::Line { .. } => (false, 0.0, ("", "")),
    };
    if !filled {
        return Ok(());
    }
    if let Some((k, &v)) = velocities.iter().enumerate().find(|(_, &v)| v != still) {
        let fix = if matches!(ends, Ends::Periodic) {
            "one common velocity for every bead"
        } else {
            "every bead v = 0"
        };
        return Err(EdmdError::scene(
            "velocities",
            format!(
                "the {n} beads of diameter {sigma} fill their {what} of length {length} exactly \
                 (packed solid: no bead has room to move), but bead {k} moves at v = {v} against \
                 the others: that is infinitely many collisions at one instant; give {fix}, or \
                 a longer {noun}"
            ),
        ));
    }
    Ok(())
}

struct Build<'a> {
    prepared: Prepared,
    outputs: Outputs<'a>,
}

impl RuleVisitor for Build<'_> {
    type Output = Result<RunOutput>;
    fn visit<R: CollisionRule + Clone + Send + 'static>(self, rule: R) -> Result<RunOutput> {
        let p = self.prepared;
        let mut options = p.options.clone();
        options.rule = rule.describe();
        let mut chain = p.chain(rule);
        if let Some(r) = &p.restart {
            chain = chain.with_clocks(&r.clocks);
            if let Some(h) = r.history_values() {
                chain = chain.with_history(&h);
            }
        }
        runner::run_with(chain, &options, self.outputs)
    }
}

/// Parses, checks, builds and runs a 1D scene; `events_csv` receives one row per collision.
pub fn run_scene(text: &str, events_csv: Option<PathBuf>) -> Result<RunOutput> {
    run_scene_with(
        text,
        Request {
            events_csv,
            ..Request::default()
        },
    )
}

/// Parses, checks, builds and runs a 1D scene with the outputs and overrides of `request`
/// (the scene's own `"output"` key is read by the caller, which opens the files: see
/// [`edmd_core::output::OutputSpec::from_scene`]).
pub fn run_scene_with(text: &str, request: Request<'_>) -> Result<RunOutput> {
    let scene = Scene::parse(text)?;
    let mut prepared = scene.prepare()?;
    let outputs = request.configure(&mut prepared.options)?;
    let rule = prepared.rule.clone();
    rule.visit(Build { prepared, outputs })
}

impl Prepared {
    /// Builds the chain with a concrete rule (for tests, benchmarks and studies that want the
    /// model itself rather than a run).
    pub fn chain<R: CollisionRule>(&self, rule: R) -> Chain<R> {
        Chain::new(
            &self.positions,
            &self.velocities,
            self.radius,
            self.mass,
            self.length,
            self.ends,
            rule,
        )
    }

    /// The primary stop.
    pub fn stop(&self) -> Stop {
        self.options.stop
    }
}
