//! Two-dimensional scene files (see `docs/scenes-2d.md` for every key). Mirrors the 1D loader:
//! [`Scene::parse`] reads the JSON (unknown keys are errors), [`Scene::prepare`] checks it and
//! produces the numbers, and a [`RuleVisitor`] builds the model with the concrete rule.

use crate::discs::Discs;
use crate::generate::{box_for_area_fraction, lattice_positions, random_positions, Placement};
use crate::geometry::{Boundary, Domain, Vec2};
use crate::system::System;
use edmd_core::error::finite;
use edmd_core::runner::{self, RunOptions, RunOutput};
use edmd_core::scene::{
    check_count, check_generated_count, explicit_or_generated, from_json, CollapseSpec, RuleChoice,
    RuleVisitor, SchedulerKind, StopSpec,
};
use edmd_core::{CollisionRule, EdmdError, Limits, Result, Stop};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

/// `"box"`: the rectangle [0, Lx] × [0, Ly] and what bounds each axis.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// `[Lx, Ly]`; leave it out to let `generate.area_fraction` choose it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 2]>,
    /// The x axis (default walls).
    #[serde(default)]
    pub x: Boundary,
    /// The y axis (default walls).
    #[serde(default)]
    pub y: Boundary,
}

/// How to give generated discs velocities.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum VelocityGen {
    /// Every disc the same velocity `[vx, vy]`.
    Uniform([f64; 2]),
    /// Maxwell–Boltzmann at a temperature; the kinetic energy is rescaled to exactly N T.
    Maxwell {
        /// Temperature (k_B = 1).
        temperature: f64,
        /// Subtract the mean velocity first (default true).
        #[serde(default = "yes")]
        zero_momentum: bool,
    },
}

/// `"generate"`: initial conditions made from the scene's seed.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Generate {
    /// Number of discs.
    pub count: usize,
    /// Placement, unless `"positions"` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub positions: Option<Placement>,
    /// Velocities, unless `"velocities"` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocities: Option<VelocityGen>,
    /// Area fraction φ = N π R² / (Lx Ly): sets the box size (then `box.size` must be absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area_fraction: Option<f64>,
}

/// A two-dimensional scene.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Must be 2.
    pub dimension: u32,
    /// Free text, ignored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The box.
    #[serde(rename = "box")]
    pub domain: BoxSpec,
    /// Disc radius R.
    pub radius: f64,
    /// Disc mass m.
    #[serde(default = "one")]
    pub mass: f64,
    /// Pair restitution e.
    #[serde(default = "one")]
    pub restitution: f64,
    /// Wall restitution e_w.
    #[serde(default = "one")]
    pub wall_restitution: f64,
    /// Disc centres `[[x, y], …]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub positions: Option<Vec<[f64; 2]>>,
    /// Disc velocities `[[vx, vy], …]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocities: Option<Vec<[f64; 2]>>,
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
    /// What the run writes (trajectories, thermo log, restart files; `docs/outputs.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<edmd_core::output::OutputSpec>,
    /// The restart block `edmd run` writes: with it, `positions` are the discs' positions at
    /// their own `clocks`, and the run continues bit for bit where the one that wrote it
    /// stopped (`docs/outputs.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart: Option<edmd_core::output::RestartSpec>,
}

/// A scene checked and turned into numbers, ready to build [`Discs`].
#[derive(Debug, Clone)]
pub struct Prepared {
    /// Box, discs, positions and velocities (already checked).
    pub system: System,
    /// The collision rule.
    pub rule: RuleChoice,
    /// How to run.
    pub options: RunOptions,
    /// The restart block, if the scene continues a run.
    pub restart: Option<edmd_core::output::RestartSpec>,
}

fn to_vec2(xs: &[[f64; 2]]) -> Vec<Vec2> {
    xs.iter().map(|p| Vec2::new(p[0], p[1])).collect()
}

/// What a disc takes at least (peak RSS over N, 156–175 B at 10⁶ discs in
/// `docs/performance.md`): a generated count beyond the machine's memory at this rate is an
/// error before anything is placed.
const BYTES_PER_DISC: usize = 150;

impl Scene {
    /// Parses scene JSON (unknown keys are errors).
    pub fn parse(text: &str) -> Result<Self> {
        from_json(text)
    }

    /// Checks everything and produces the numbers the engine needs.
    pub fn prepare(&self) -> Result<Prepared> {
        if self.dimension != 2 {
            return Err(EdmdError::scene(
                "dimension",
                format!("this is the 2D loader, got {}", self.dimension),
            ));
        }
        let radius = finite(|| "radius".into(), self.radius)?;
        if radius <= 0.0 {
            return Err(EdmdError::scene(
                "radius",
                format!("must be > 0, got {radius}"),
            ));
        }
        let mass = finite(|| "mass".into(), self.mass)?;
        if mass <= 0.0 {
            return Err(EdmdError::scene("mass", format!("must be > 0, got {mass}")));
        }
        finite(|| "restitution".into(), self.restitution)?;
        finite(|| "wall_restitution".into(), self.wall_restitution)?;
        let start = finite(|| "time".into(), self.time.unwrap_or(0.0))?;
        let boundary = [self.domain.x, self.domain.y];
        let gen = self.generate.as_ref();
        if let Some(g) = gen {
            check_count(g.count, BYTES_PER_DISC)?;
        }
        let size = match (self.domain.size, gen.and_then(|g| g.area_fraction)) {
            (Some(_), Some(_)) => {
                return Err(EdmdError::scene(
                    "generate.area_fraction",
                    "give either `box.size` or `generate.area_fraction`, not both",
                ))
            }
            (Some(s), None) => s,
            (None, Some(phi)) => {
                let phi = finite(|| "generate.area_fraction".into(), phi)?;
                let g = gen.expect("area_fraction comes from the generate block");
                if self.positions.is_some() {
                    return Err(EdmdError::scene(
                        "generate.area_fraction",
                        "sets the box for generated positions; with explicit `positions` give `box.size`",
                    ));
                }
                let kind = g.positions.unwrap_or(Placement::Random);
                box_for_area_fraction(boundary, radius, g.count, phi, kind)?
            }
            (None, None) => {
                return Err(EdmdError::scene(
                    "box.size",
                    "missing: give `box.size` or `generate.area_fraction`",
                ))
            }
        };
        let domain = Domain::new(size, boundary);
        domain.check(radius)?;
        let mut rng = edmd_core::init::rng(self.seed);
        let (positions, velocities) = self.initial_state(&mut rng, &domain, radius, mass)?;
        let system = System {
            domain,
            radius,
            mass,
            positions,
            velocities,
        };
        let n = system.positions.len();
        match &self.restart {
            // Positions at different clocks: overlaps are judged at the restart time when the
            // model is rebuilt (`Discs::restored`).
            Some(r) => r.validate(n, start)?,
            None => system.check()?,
        }
        let rule = RuleChoice::new(
            self.restitution,
            self.wall_restitution,
            self.collapse.as_ref(),
            n,
        )?;
        // A box closed on both axes never runs out of events.
        let (stop, cap) = self.stop.resolve(false, start)?;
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
            resume: self
                .restart
                .as_ref()
                .map(edmd_core::output::RestartSpec::resume),
        };
        Ok(Prepared {
            system,
            rule,
            options,
            restart: self.restart.clone(),
        })
    }

    fn initial_state(
        &self,
        rng: &mut edmd_core::init::Rng,
        domain: &Domain,
        radius: f64,
        mass: f64,
    ) -> Result<(Vec<Vec2>, Vec<Vec2>)> {
        let gen = self.generate.as_ref();
        let positions = explicit_or_generated(
            "positions",
            self.positions.as_ref(),
            gen.and_then(|g| g.positions.as_ref()),
            |p| Ok(to_vec2(p)),
            |kind| {
                let n = gen.map_or(0, |g| g.count);
                match kind {
                    Placement::Random => random_positions(domain, radius, n, rng),
                    _ => lattice_positions(domain, radius, n, *kind),
                }
            },
        )?;
        let n = positions.len();
        check_generated_count(gen.map(|g| g.count), n)?;
        let velocities = explicit_or_generated(
            "velocities",
            self.velocities.as_ref(),
            gen.and_then(|g| g.velocities.as_ref()),
            |v| Ok(to_vec2(v)),
            |vg| match vg {
                VelocityGen::Uniform(v) => {
                    for (a, x) in v.iter().enumerate() {
                        finite(|| format!("generate.velocities.uniform[{a}]"), *x)?;
                    }
                    Ok(vec![Vec2::new(v[0], v[1]); n])
                }
                VelocityGen::Maxwell {
                    temperature,
                    zero_momentum,
                } => edmd_core::init::maxwell_from_scene::<Vec2>(
                    rng,
                    n,
                    *temperature,
                    mass,
                    *zero_momentum,
                ),
            },
        )?;
        Ok((positions, velocities))
    }
}

/// Runs the prepared scene once the rule is known.
struct Build<'a> {
    prepared: Prepared,
    outputs: runner::Outputs<'a>,
}

impl RuleVisitor for Build<'_> {
    type Output = Result<RunOutput>;
    fn visit<R: CollisionRule + Clone + Send + 'static>(self, rule: R) -> Result<RunOutput> {
        let p = self.prepared;
        let mut options = p.options;
        options.rule = rule.describe();
        let discs = match &p.restart {
            Some(r) => {
                let d = Discs::restored(&p.system, rule, &r.clocks, r.now)?;
                match r.history_values() {
                    Some(h) => d.with_history(&h),
                    None => d,
                }
            }
            None => Discs::new(&p.system, rule)?,
        };
        runner::run_with(discs, &options, self.outputs)
    }
}

/// Parses, checks, builds and runs a 2D scene; `events_csv` receives one row per collision.
pub fn run_scene(text: &str, events_csv: Option<PathBuf>) -> Result<RunOutput> {
    run_scene_with(
        text,
        runner::Request {
            events_csv,
            ..runner::Request::default()
        },
    )
}

/// Parses, checks, builds and runs a 2D scene with the outputs and overrides of `request`.
pub fn run_scene_with(text: &str, request: runner::Request<'_>) -> Result<RunOutput> {
    let scene = Scene::parse(text)?;
    if let Some(o) = &scene.output {
        o.validate()?;
    }
    let mut prepared = scene.prepare()?;
    let outputs = request.configure(&mut prepared.options)?;
    let rule = prepared.rule.clone();
    rule.visit(Build { prepared, outputs })
}

impl Prepared {
    /// Builds the model with a concrete rule (for tests, benchmarks and figures that want the
    /// model itself rather than a run).
    pub fn discs<R: CollisionRule>(&self, rule: R) -> Result<Discs<R>> {
        Discs::new(&self.system, rule)
    }

    /// The primary stop.
    pub fn stop(&self) -> Stop {
        self.options.stop
    }
}
