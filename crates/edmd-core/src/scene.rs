//! Scene-file pieces every engine shares: the stop condition, the scheduler, the collision rule
//! and its collapse regularisation. The engines add their geometry and particles. Every struct
//! rejects unknown keys.

use crate::error::{EdmdError, Result};
use crate::rule::{CollisionRule, Constant, Elastic, Restitution, SpeedThreshold, TcModel};
use crate::sim::{Limits, Stop};
use serde::{Deserialize, Deserializer, Serialize};

/// Accepts a count written as an integer or as an integer-valued float (`1e6`).
pub fn count<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<u64>, D::Error> {
    let x: Option<f64> = Option::deserialize(d)?;
    match x {
        None => Ok(None),
        Some(x) if x >= 0.0 && x.fract() == 0.0 && x < 1.8e19 => Ok(Some(x as u64)),
        Some(x) => Err(serde::de::Error::custom(format!(
            "expected a non-negative whole number, got {x}"
        ))),
    }
}

/// `"stop"`: exactly one of `time`, `collisions`, `quiescent`, and an optional safety cap.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StopSpec {
    /// Stop at this absolute time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// Stop after this many collisions.
    #[serde(
        default,
        deserialize_with = "count",
        skip_serializing_if = "Option::is_none"
    )]
    pub collisions: Option<u64>,
    /// Stop when no further collision can happen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quiescent: Option<bool>,
    /// Safety cap on collisions (default 10⁹); a run that reaches it reports `collision_cap`.
    #[serde(
        default,
        deserialize_with = "count",
        skip_serializing_if = "Option::is_none"
    )]
    pub max_collisions: Option<u64>,
}

impl StopSpec {
    /// The stop condition and the limits. `can_end_quiet` says whether the geometry lets a
    /// system become quiescent (it needs an open end); `start` is the scene's start time.
    pub fn resolve(&self, can_end_quiet: bool, start: f64) -> Result<(Stop, u64)> {
        let given = [
            self.time.is_some(),
            self.collisions.is_some(),
            self.quiescent.is_some(),
        ];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(EdmdError::scene(
                "stop",
                "give exactly one of `time`, `collisions`, `quiescent`",
            ));
        }
        let stop = if let Some(t) = self.time {
            crate::error::finite(|| "stop.time".into(), t)?;
            if t < start {
                return Err(EdmdError::scene(
                    "stop.time",
                    format!("stop time {t} lies before the start time {start}"),
                ));
            }
            Stop::Time(t)
        } else if let Some(k) = self.collisions {
            Stop::Collisions(k)
        } else {
            if self.quiescent != Some(true) {
                return Err(EdmdError::scene("stop.quiescent", "must be true if given"));
            }
            if !can_end_quiet {
                return Err(EdmdError::scene(
                    "stop.quiescent",
                    "a closed box (walls or periodic at both ends) never becomes quiescent; open one end or stop at a time or a number of collisions",
                ));
            }
            Stop::Quiescent
        };
        let cap = self
            .max_collisions
            .unwrap_or(Limits::default().max_collisions);
        Ok((stop, cap))
    }
}

/// `"scheduler"`: how the next event is found.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SchedulerKind {
    /// The default: [`SchedulerKind::Calendar`] below [`crate::ladder::LADDER_FROM`]
    /// particles, [`SchedulerKind::Ladder`] from there, the faster of the two on each side in
    /// the measurements of `docs/performance.md` (nineteenth round).
    #[default]
    Auto,
    /// One pending event per particle in an O(1) calendar queue (Paul 2007): fewest
    /// instructions per collision while the system fits in the cache.
    Calendar,
    /// One pending event per particle in an O(1) two-rung ladder queue (Tang et al. 2005),
    /// whose moves append to logs instead of writing list nodes at random places: faster than
    /// the calendar once the system outgrows the cache.
    Ladder,
    /// One pending event per particle in an indexed 4-ary heap (O(log N) per event, N
    /// entries).
    Queue,
    /// Every predicted event in a binary heap with lazy deletion (O(log N) per event).
    Heap,
    /// Reference scan of all pairs every step (O(N²) per event).
    AllPairs,
}

impl SchedulerKind {
    /// The scheduler this choice means for a system of `n` particles: [`SchedulerKind::Auto`]
    /// resolved, every other kind itself.
    ///
    /// ```
    /// use edmd_core::scene::SchedulerKind;
    /// assert_eq!(SchedulerKind::Auto.for_particles(1000), SchedulerKind::Calendar);
    /// assert_eq!(SchedulerKind::Auto.for_particles(1_000_000), SchedulerKind::Ladder);
    /// assert_eq!(SchedulerKind::Heap.for_particles(1_000_000), SchedulerKind::Heap);
    /// ```
    pub fn for_particles(self, n: usize) -> SchedulerKind {
        match self {
            SchedulerKind::Auto if n >= crate::ladder::LADDER_FROM => SchedulerKind::Ladder,
            SchedulerKind::Auto => SchedulerKind::Calendar,
            kind => kind,
        }
    }
}

/// `"collapse.model"`: the regularisation of inelastic collapse.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum CollapseModel {
    /// None: a collapse is detected and reported.
    #[default]
    None,
    /// The TC model with contact time `tc`.
    Tc,
    /// Elastic below the normal approach speed `v_min`.
    SpeedThreshold,
}

/// `"collapse"`: regularisation and detection of inelastic collapse.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CollapseSpec {
    /// Which regularisation.
    #[serde(default)]
    pub model: CollapseModel,
    /// Contact time of the TC model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tc: Option<f64>,
    /// Speed threshold.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v_min: Option<f64>,
    /// Detect runaway event rates and stop with status `collapse` (default true).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detect: Option<bool>,
}

/// The collision rule a scene asks for, before it is handed to a generic engine.
#[derive(Debug, Clone)]
pub enum RuleChoice {
    /// e = e_w = 1 and no regularisation.
    Elastic(Elastic),
    /// Constant restitution.
    Constant(Constant),
    /// The TC model.
    Tc(TcModel),
    /// The speed threshold.
    SpeedThreshold(SpeedThreshold),
}

/// Something generic over the collision rule: lets a caller turn a [`RuleChoice`] into a
/// monomorphised engine without naming every combination.
pub trait RuleVisitor {
    /// What the visit returns.
    type Output;
    /// Called with the concrete rule.
    fn visit<R: CollisionRule + Clone + Send + 'static>(self, rule: R) -> Self::Output;
}

impl RuleChoice {
    /// Picks the rule for restitutions `e`, `e_w`, an optional collapse spec and `n` particles.
    /// An elastic scene without regularisation gets the zero-cost [`Elastic`] rule.
    pub fn new(e: f64, e_w: f64, collapse: Option<&CollapseSpec>, n: usize) -> Result<Self> {
        let pair = Restitution::new("restitution", e)?;
        let wall = Restitution::new("wall_restitution", e_w)?;
        let spec = collapse.cloned().unwrap_or_default();
        Ok(match spec.model {
            CollapseModel::None => {
                if spec.tc.is_some() || spec.v_min.is_some() {
                    return Err(EdmdError::scene(
                        "collapse",
                        "`tc` and `v_min` need `model` set to \"tc\" or \"speed-threshold\"",
                    ));
                }
                if e == 1.0 && e_w == 1.0 {
                    Self::Elastic(Elastic)
                } else {
                    Self::Constant(Constant { pair, wall })
                }
            }
            CollapseModel::Tc => {
                let tc = spec
                    .tc
                    .ok_or_else(|| EdmdError::scene("collapse.tc", "the TC model needs `tc`"))?;
                Self::Tc(TcModel::new(n, pair, wall, tc)?)
            }
            CollapseModel::SpeedThreshold => {
                let v_min = spec.v_min.ok_or_else(|| {
                    EdmdError::scene("collapse.v_min", "the speed threshold needs `v_min`")
                })?;
                if !(v_min.is_finite() && v_min >= 0.0) {
                    return Err(EdmdError::scene(
                        "collapse.v_min",
                        format!("must be finite and >= 0, got {v_min}"),
                    ));
                }
                Self::SpeedThreshold(SpeedThreshold { pair, wall, v_min })
            }
        })
    }

    /// Hands the concrete rule to `v`.
    pub fn visit<V: RuleVisitor>(self, v: V) -> V::Output {
        match self {
            Self::Elastic(r) => v.visit(r),
            Self::Constant(r) => v.visit(r),
            Self::Tc(r) => v.visit(r),
            Self::SpeedThreshold(r) => v.visit(r),
        }
    }
}

/// Reads a scene value of type `T` from JSON text, turning serde's message (which names the
/// unknown or mistyped key, and the line) into an [`EdmdError::Parse`].
pub fn from_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T> {
    serde_json::from_str(text).map_err(|e| EdmdError::Parse(e.to_string()))
}

/// Checks that every number in `xs` is finite, naming `key[k]`.
pub fn all_finite(key: &str, xs: impl IntoIterator<Item = f64>) -> Result<()> {
    for (k, x) in xs.into_iter().enumerate() {
        crate::error::finite(|| format!("{key}[{k}]"), x)?;
    }
    Ok(())
}

/// A per-particle list that a scene gives either explicitly (key `key`) or under
/// `generate.key`: not both and not neither, the rule every engine's scene follows for
/// positions and velocities. `explicit` and `generate` turn whichever was given into the list.
///
/// ```
/// use edmd_core::scene::explicit_or_generated;
/// let given: Option<&Vec<f64>> = Some(&vec![1.0, 2.0]);
/// let none: Option<&usize> = None;
/// let x = explicit_or_generated("positions", given, none, |p| Ok(p.clone()), |_| Ok(vec![]));
/// assert_eq!(x.unwrap(), vec![1.0, 2.0]);
/// let both = explicit_or_generated("positions", given, Some(&3), |p| Ok(p.clone()), |_| Ok(vec![]));
/// assert!(both.unwrap_err().to_string().contains("given both"));
/// ```
pub fn explicit_or_generated<E: ?Sized, G: ?Sized, X>(
    key: &str,
    given: Option<&E>,
    generated: Option<&G>,
    explicit: impl FnOnce(&E) -> Result<Vec<X>>,
    generate: impl FnOnce(&G) -> Result<Vec<X>>,
) -> Result<Vec<X>> {
    match (given, generated) {
        (Some(_), Some(_)) => Err(EdmdError::scene(
            key,
            "given both explicitly and under `generate`",
        )),
        (Some(e), None) => explicit(e),
        (None, Some(g)) => generate(g),
        (None, None) => Err(EdmdError::scene(
            key,
            format!("missing: give `{key}` or `generate.{key}`"),
        )),
    }
}

/// The most particles a system can hold: particles are numbered in 32 bits, and the top
/// values of those serve the engines as markers.
pub const MAX_PARTICLES: usize = (1 << 31) - 2;

/// Checks a `generate.count` of `n` particles against [`MAX_PARTICLES`] and, where the
/// machine's memory is known (Linux), against it at `bytes` a particle (a lower bound of what
/// the engine takes): a count that cannot run is an error naming it, not an abort when memory
/// runs out or an hour spent placing particles that can never be held.
///
/// ```
/// use edmd_core::scene::check_count;
/// assert!(check_count(1_000, 150).is_ok());
/// let e = check_count(1 << 40, 150).unwrap_err().to_string();
/// assert!(e.contains("generate.count"), "{e}");
/// ```
pub fn check_count(n: usize, bytes: usize) -> Result<()> {
    if n > MAX_PARTICLES {
        return Err(EdmdError::scene(
            "generate.count",
            format!("{n} is more than the {MAX_PARTICLES} particles a system can hold"),
        ));
    }
    let need = n as f64 * bytes as f64;
    match physical_memory() {
        Some(have) if need > have as f64 => Err(EdmdError::scene(
            "generate.count",
            format!(
                "{n} particles need at least {:.1} GiB ({bytes} B each), more than the {:.1} GiB \
                 this machine has",
                need / GIB,
                have as f64 / GIB
            ),
        )),
        _ => Ok(()),
    }
}

const GIB: f64 = (1u64 << 30) as f64;

/// The machine's physical memory in bytes (`MemTotal` of `/proc/meminfo`), if known.
fn physical_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The largest product of the box's extent and twice the speed scale a system may have: a
/// pair time squares separations and relative velocities (|d|², |u|², (d·u)², each at most
/// this squared, 10³⁰⁰, with room for their sums below `f64::MAX`, 1.8 × 10³⁰⁸), and the
/// kinetic energy squares the speeds.
pub const SCALE_LIMIT: f64 = 1e150;

/// Checks that a system's arithmetic stays finite for the whole run ([`SCALE_LIMIT`]): no
/// particle ever moves faster than the speed of all the kinetic energy, √(Σ|v|²) (equal-mass
/// collisions share it out or lose it), and no separation is longer than the box's `extent`
/// (its diagonal, or a line's length), named `extent_name`. Beyond that the squares overflow:
/// 2D velocities of 10³⁰⁸ were reported as an inelastic collapse of an elastic gas, and a 1D
/// chain as a completed run with a kinetic energy of NaN.
///
/// ```
/// use edmd_core::scene::check_scale;
/// assert!(check_scale([1.0, -2.0].iter().map(|v| v * v), 10.0, "length").is_ok());
/// let e = check_scale([1e308].iter().map(|v| v * v), 10.0, "length").unwrap_err();
/// assert!(e.to_string().contains("too fast for the box"), "{e}");
/// assert!(check_scale([1.0].into_iter(), 1e200, "length").is_err());
/// ```
pub fn check_scale(
    speeds_squared: impl IntoIterator<Item = f64>,
    extent: f64,
    extent_name: &str,
) -> Result<()> {
    let speed = speeds_squared.into_iter().sum::<f64>().sqrt();
    let scale = 2.0 * speed * extent.max(1.0);
    if scale < SCALE_LIMIT && extent < SCALE_LIMIT {
        return Ok(());
    }
    Err(EdmdError::scene(
        "velocities",
        format!(
            "too fast for the box: the speed of all the kinetic energy, √Σ|v|² = {speed:e} \
             (the fastest any particle can become), and the box's {extent_name} {extent:e} make \
             2 × speed × {extent_name} = {scale:e}; it and the {extent_name} must stay below \
             {SCALE_LIMIT:e} for the squares in the energies and collision times to be finite"
        ),
    ))
}

/// `generate.count`, where a `generate` block is given, must be the number of positions.
pub fn check_generated_count(count: Option<usize>, n: usize) -> Result<()> {
    match count {
        Some(c) if c != n => Err(EdmdError::scene(
            "generate.count",
            format!("is {c} but there are {n} positions"),
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_count_beyond_the_machines_memory_is_an_error_naming_both() {
        // At 4 KiB a particle, one particle more than the memory holds (below the index
        // limit on any machine up to 8 TiB).
        let have = physical_memory().expect("Linux reports MemTotal");
        let bytes = 4096;
        let n = (have / bytes as u64 + 1) as usize;
        assert!(check_count(n - 2, bytes).is_ok());
        let e = check_count(n, bytes).unwrap_err().to_string();
        assert!(e.contains("generate.count") && e.contains("GiB"), "{e}");
        let e = check_count(MAX_PARTICLES + 1, 1).unwrap_err().to_string();
        assert!(e.contains("a system can hold"), "{e}");
        assert!(check_count(MAX_PARTICLES, 0).is_ok());
    }

    #[test]
    fn stop_needs_exactly_one_condition_and_quiescent_needs_an_open_end() {
        let s: StopSpec = from_json(r#"{"time": 1, "collisions": 2}"#).unwrap();
        assert!(s.resolve(true, 0.0).is_err());
        let s: StopSpec = from_json(r#"{"quiescent": true}"#).unwrap();
        let e = s.resolve(false, 0.0).unwrap_err().to_string();
        assert!(e.contains("never becomes quiescent"), "{e}");
        let s: StopSpec = from_json(r#"{"collisions": 1e6, "max_collisions": 5}"#).unwrap();
        assert_eq!(
            s.resolve(false, 0.0).unwrap(),
            (Stop::Collisions(1_000_000), 5)
        );
        let e = from_json::<StopSpec>(r#"{"tme": 1}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `tme`"), "{e}");
    }
}
