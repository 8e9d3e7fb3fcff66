//! One-dimensional validation cases.

use super::{differing, identity_row, timed, Report, Row};
use crate::plot::{Plot, Series, Style};
use edmd_1d::Scene;
use edmd_core::stats::mean_and_error;
use edmd_core::{
    AllPairs, Constant, Elastic, EventHeap, EventRecord, Model, Restitution, Simulation, Stop,
    Tally,
};

fn prepare(text: &str) -> Result<edmd_1d::scene::Prepared, String> {
    Scene::parse(text)
        .and_then(|s| s.prepare())
        .map_err(|e| e.to_string())
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// Energy and the multiset of speeds of an elastic chain between walls.
pub fn chain_invariants(quick: bool, report: &mut Report) -> Result<(), String> {
    let k: u64 = if quick { 1_000_000 } else { 10_000_000 };
    let p = prepare(
        r#"{"dimension": 1, "box": {"length": 20.0}, "radius": 0.1,
            "generate": {"count": 50, "positions": "random", "velocities": {"maxwell": {"temperature": 1.0}}},
            "seed": 2024, "stop": {"collisions": 1}}"#,
    )?;
    let chain = p.chain(Elastic);
    let s0 = sorted(chain.velocities().iter().map(|v| v.abs()).collect());
    let e0 = chain.kinetic_energy();
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    let (_, secs) = timed(|| sim.run(Stop::Collisions(k)));
    let s1 = sorted(sim.model.velocities().iter().map(|v| v.abs()).collect());
    let changed = s0.iter().zip(&s1).filter(|(a, b)| a != b).count();
    let drift = (sim.model.kinetic_energy() - e0).abs() / e0;
    let case = "1D elastic chain, N = 50, walls";
    report.rows.push(Row {
        case: case.into(),
        observable: "relative energy drift".into(),
        reference: 0.0,
        source: "exact: e = 1".into(),
        measured: drift,
        stat_error: 0.0,
        tolerance: 1e-12,
        tolerance_basis: "issue requirement 1e-12".into(),
        collisions: k,
        seconds: secs,
    });
    report.rows.push(Row {
        case: case.into(),
        observable: "speeds changed in the multiset".into(),
        reference: 0.0,
        source: "exact: equal masses exchange velocities".into(),
        measured: changed as f64,
        stat_error: 0.0,
        tolerance: 0.0,
        tolerance_basis: "bit-exact exchange".into(),
        collisions: 0,
        seconds: 0.0,
    });
    Ok(())
}

/// Mean wall force (the 1D pressure) of rods between walls over `blocks` blocks of `per_block`
/// collisions each: mean, standard error, collisions, seconds.
fn wall_force(p: &edmd_1d::scene::Prepared, blocks: usize, per_block: u64) -> (f64, f64, u64, f64) {
    let chain = p.chain(Elastic);
    let tally = Tally::new(chain.kinetic_energy(), 2);
    let mut sim = Simulation::new(chain, EventHeap::new(), tally, 0.0);
    let ((), secs) = timed(|| {
        sim.run(Stop::Collisions(10 * p.positions.len() as u64));
    });
    let mut forces = Vec::with_capacity(blocks);
    let ((), secs2) = timed(|| {
        for _ in 0..blocks {
            let t0 = sim.observer.elapsed.value();
            let i0 = sim.observer.wall_impulse[0].value() + sim.observer.wall_impulse[1].value();
            sim.run(Stop::Collisions(per_block));
            let dt = sim.observer.elapsed.value() - t0;
            let di =
                sim.observer.wall_impulse[0].value() + sim.observer.wall_impulse[1].value() - i0;
            forces.push(0.5 * di / dt);
        }
    });
    let (m, e) = mean_and_error(&forces);
    (m, e, sim.counts().collisions(), secs + secs2)
}

/// Tonks gas: the mean force on a wall is exactly 2K/(L − Nσ) for total kinetic energy K.
pub fn tonks(quick: bool, report: &mut Report) -> Result<(), String> {
    let n = 100usize;
    let sigma = 1.0;
    let per_block: u64 = if quick { 10_000 } else { 200_000 };
    let mut convergence = Vec::new();
    for phi in [0.2, 0.5, 0.8] {
        let l = n as f64 * sigma / phi;
        let p = prepare(&format!(
            r#"{{"dimension": 1, "box": {{"length": {l}}}, "radius": {r},
                "generate": {{"count": {n}, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
                "seed": 7, "stop": {{"collisions": 1}}}}"#,
            r = sigma / 2.0
        ))?;
        let k: f64 = 0.5 * p.velocities.iter().map(|v| v * v).sum::<f64>();
        let reference = 2.0 * k / (l - n as f64 * sigma);
        let (m, e, c, secs) = wall_force(&p, 20, per_block);
        report.rows.push(Row {
            case: format!("1D Tonks gas, N = {n}, Nσ/L = {phi}"),
            observable: "mean wall force".into(),
            reference,
            source: "Tonks: 2K/(L − Nσ), exact".into(),
            measured: m,
            stat_error: e,
            tolerance: 4.0 * e,
            tolerance_basis: "4 standard errors, 20 blocks".into(),
            collisions: c,
            seconds: secs,
        });
        if phi == 0.5 {
            let lengths: &[u64] = if quick {
                &[500, 2_000, 8_000]
            } else {
                &[500, 2_000, 8_000, 32_000, 128_000, 512_000]
            };
            for &b in lengths {
                let (m, e, _, s) = wall_force(&p, 20, b);
                convergence.push((s, (m - reference).abs() / reference, e / reference));
            }
        }
    }
    let pts: Vec<(f64, f64)> = convergence.iter().map(|&(s, r, _)| (s, r)).collect();
    let errs: Vec<(f64, f64)> = convergence.iter().map(|&(s, _, e)| (s, e)).collect();
    let (s0, _, e0) = convergence[0];
    let guide: Vec<(f64, f64)> = convergence
        .iter()
        .map(|&(s, _, _)| (s, e0 * (s0 / s).sqrt()))
        .collect();
    report.figures.push((
        "validate-tonks".into(),
        "1D Tonks gas (Nσ/L = 0.5): wall-force error against run time".into(),
        Plot {
            title: "Tonks gas, N = 100, Nσ/L = 0.5".into(),
            xlabel: "wall-clock seconds".into(),
            ylabel: "relative error of the wall force".into(),
            logx: true,
            logy: true,
            series: vec![
                Series::new("|measured − exact| / exact", pts, Style::LinePoints),
                Series::new("standard error / exact", errs, Style::LinePoints),
                Series::new("1/√t", guide, Style::Dashed),
            ],
        },
    ));
    Ok(())
}

/// The heap and the all-pairs scan carry out identical collision sequences.
pub fn schedulers(quick: bool, report: &mut Report) -> Result<(), String> {
    let k: u64 = if quick { 5_000 } else { 50_000 };
    let mut mismatches = 0usize;
    let mut total = 0u64;
    let ((), secs) = timed(|| {
        for (seed, ends, e) in [
            (1, r#""left": "wall", "right": "wall""#, 1.0),
            (2, r#""periodic": true"#, 0.95),
            (3, r#""left": "wall", "right": "open""#, 0.9),
        ] {
            let Ok(p) = prepare(&format!(
                r#"{{"dimension": 1, "box": {{"length": 40.0, {ends}}}, "radius": 0.2,
                    "generate": {{"count": 40, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
                    "seed": {seed}, "stop": {{"collisions": 1}}}}"#
            )) else {
                mismatches += 1;
                continue;
            };
            let Ok(r) = Restitution::new("e", e) else {
                mismatches += 1;
                continue;
            };
            let rule = Constant { pair: r, wall: r };
            let mut a =
                Simulation::new(p.chain(rule), EventHeap::new(), EventRecord::default(), 0.0);
            let mut b = Simulation::new(p.chain(rule), AllPairs, EventRecord::default(), 0.0);
            a.run(Stop::Collisions(k));
            b.run(Stop::Collisions(k));
            mismatches += differing(&a.observer.events, &b.observer.events);
            total += 2 * a.observer.events.len() as u64;
        }
    });
    report.rows.push(identity_row(
        "1D heap vs all-pairs scan, 3 scenes",
        mismatches,
        total,
        secs,
    ));
    Ok(())
}

fn e_eff(n: usize, e: f64, ew: f64) -> Result<(f64, u64), String> {
    let p = prepare(&format!(
        r#"{{"dimension": 1, "box": {{"length": {l}, "left": "wall", "right": "open"}},
            "restitution": {e}, "wall_restitution": {ew},
            "generate": {{"count": {n}, "positions": {{"chain": {{"first": 1.0, "gap": 1.0}}}}, "velocities": {{"uniform": -1.0}}}},
            "stop": {{"quiescent": true}}}}"#,
        l = n as f64 + 2.0
    ))?;
    let r = |x: f64| Restitution::new("e", x).map_err(|e| e.to_string());
    let chain = p.chain(Constant {
        pair: r(e)?,
        wall: r(ew)?,
    });
    let e0 = chain.kinetic_energy();
    let mut sim = Simulation::new(chain, EventHeap::new(), (), 0.0);
    let status = sim.run(Stop::Quiescent);
    if status != edmd_core::Status::Completed {
        return Err(format!("N = {n}, e = {e}: {}", status.word()));
    }
    Ok((
        (sim.model.kinetic_energy() / e0).sqrt(),
        sim.counts().collisions(),
    ))
}

/// Effective restitution against results derived by hand: one bead gives e_w; two beads with
/// e_w = 1 give e (the wall turns the first bead round, the pair collision leaves them at
/// −e and +e, the wall turns the first round again and they separate at equal speed e).
pub fn restitution_exact(_quick: bool, report: &mut Report) -> Result<(), String> {
    for (n, e, ew, exact, why) in [
        (1usize, 0.5, 0.7, 0.7, "one bead: e_eff = e_w"),
        (2, 0.8, 1.0, 0.8, "two beads, e_w = 1: e_eff = e"),
        (2, 0.3, 1.0, 0.3, "two beads, e_w = 1: e_eff = e"),
    ] {
        let (result, secs) = timed(|| e_eff(n, e, ew));
        let (v, c) = result?;
        report.rows.push(Row {
            case: format!("1D chain on a wall, N = {n}, e = {e}, e_w = {ew}"),
            observable: "e_eff = √(E_f/E_i)".into(),
            reference: exact,
            source: format!("exact ({why})"),
            measured: v,
            stat_error: 0.0,
            tolerance: 4.0 * f64::EPSILON * exact,
            tolerance_basis: "rounding of a few operations".into(),
            collisions: c,
            seconds: secs,
        });
    }
    Ok(())
}
