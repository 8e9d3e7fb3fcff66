//! Two-dimensional validation cases: equation of state, collision rate, the exact pressure–rate
//! relation, the speed distribution, Haff's law, the virial bookkeeping identity, scheduler
//! identity and the Fig. 1 scene.

use super::{differing, identity_row, timed, Report, Row};
use crate::plot::{Plot, Series, Style};
use edmd_2d::{Discs, Prepared, Scene, Vec2};
use edmd_core::stats::mean_and_error;
use edmd_core::{
    AllPairs, CollisionRule, Constant, EarliestEventQueue, Elastic, EventHeap, EventRecord, Model,
    Restitution, Simulation, Stop, Tally,
};
use std::f64::consts::PI;

type Sim<R> = Simulation<Discs<R>, EarliestEventQueue, Tally>;

fn prepare(text: &str) -> Result<Prepared, String> {
    Scene::parse(text)
        .and_then(|s| s.prepare())
        .map_err(|e| e.to_string())
}

/// N discs of diameter 1 in a periodic box at area fraction φ, from a hexagonal lattice
/// (random placement below φ = 0.3), Maxwell–Boltzmann velocities at T = 1.
fn fluid(n: usize, phi: f64, seed: u64) -> Result<Prepared, String> {
    let placement = if phi < 0.3 { "random" } else { "hexagonal" };
    prepare(&format!(
        r#"{{"dimension": 2, "box": {{"x": "periodic", "y": "periodic"}}, "radius": 0.5,
            "generate": {{"count": {n}, "area_fraction": {phi}, "positions": "{placement}",
                          "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
            "seed": {seed}, "stop": {{"collisions": 1}}}}"#
    ))
}

fn simulation<R: CollisionRule>(p: &Prepared, rule: R) -> Result<Sim<R>, String> {
    let discs = p.discs(rule).map_err(|e| e.to_string())?;
    let tally = Tally::new(discs.kinetic_energy(), 4);
    Ok(Simulation::new(
        discs,
        EarliestEventQueue::new(),
        tally,
        0.0,
    ))
}

/// Kolafa & Rottner (2006) hard-disc equation of state.
pub fn kolafa_rottner(phi: f64) -> f64 {
    const C: [(i32, f64); 15] = [
        (0, 1.0),
        (1, 2.0),
        (2, 1.128_017_75),
        (3, 0.001_818_952_91),
        (4, -0.052_613_473_7),
        (5, 0.050_496_016_8),
        (6, -0.032_553_779_2),
        (7, 0.013_457_863_2),
        (8, 0.001_408_881_82),
        (9, -0.008_342_736_01),
        (10, 0.006_941_273_67),
        (11, -0.002_622_547_23),
        (12, 0.000_355_746_352),
        (22, -5.246_729_38e-9),
        (57, 5.880_546_39e-23),
    ];
    let x = phi / (1.0 - phi);
    C.iter().map(|&(k, c)| c * x.powi(k)).sum()
}

/// Henderson (1975): Z = (1 + φ²/8)/(1 − φ)².
pub fn henderson(phi: f64) -> f64 {
    (1.0 + phi * phi / 8.0) / (1.0 - phi).powi(2)
}

/// Henderson's contact value g(σ) = (1 − 7φ/16)/(1 − φ)².
pub fn henderson_contact(phi: f64) -> f64 {
    (1.0 - 7.0 * phi / 16.0) / (1.0 - phi).powi(2)
}

/// Per-block measurements of an elastic fluid.
struct Blocks {
    z: Vec<f64>,
    omega: Vec<f64>,
    /// (σω/4)√(πm/T) − (Z − 1), per block.
    relation: Vec<f64>,
    temperature: f64,
    collisions: u64,
    seconds: f64,
}

/// Runs `blocks` blocks of `per_block` collisions on an equilibrated fluid.
fn measure(
    p: &Prepared,
    equilibrate: u64,
    blocks: usize,
    per_block: u64,
) -> Result<Blocks, String> {
    let mut sim = simulation(p, Elastic)?;
    let n = sim.model.len() as f64;
    let sigma = 2.0 * sim.model.radius();
    let m = sim.model.mass();
    let ((), seconds) = timed(|| {
        sim.run(Stop::Collisions(equilibrate));
    });
    let mut out = Blocks {
        z: Vec::new(),
        omega: Vec::new(),
        relation: Vec::new(),
        temperature: 0.0,
        collisions: 0,
        seconds,
    };
    // Momentum is conserved at zero: 2(N − 1) degrees of freedom.
    let kinetic = sim.model.kinetic_energy();
    let temperature = kinetic / (n - 1.0);
    out.temperature = temperature;
    let ((), secs) = timed(|| {
        for _ in 0..blocks {
            let t0 = sim.observer.elapsed.value();
            let v0 = sim.observer.pair_virial.value();
            let c0 = sim.counts().pair;
            sim.run(Stop::Collisions(per_block));
            let dt = sim.observer.elapsed.value() - t0;
            let vir = sim.observer.pair_virial.value() - v0;
            let pairs = (sim.counts().pair - c0) as f64;
            // P A = N T + Σ r·Δp / (2t): Z = 1 + Σ r·Δp / (2 t N T).
            let z = 1.0 + vir / (2.0 * dt * n * temperature);
            let omega = 2.0 * pairs / (n * dt);
            out.z.push(z);
            out.omega.push(omega);
            out.relation
                .push(sigma * omega / 4.0 * (PI * m / temperature).sqrt() - (z - 1.0));
        }
    });
    out.seconds += secs;
    out.collisions = sim.counts().collisions();
    Ok(out)
}

/// Equation of state, collision rate and the exact relation between them.
pub fn equation_of_state(quick: bool, report: &mut Report) -> Result<(), String> {
    let (n, phis, per_disc): (usize, &[f64], u64) = if quick {
        (400, &[0.3, 0.6], 400)
    } else {
        (4096, &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.65, 0.68], 2000)
    };
    for &phi in phis {
        let p = fluid(n, phi, 11)?;
        let eq = if phi >= 0.6 { 400 } else { 100 } * n as u64;
        let b = measure(&p, eq, 20, per_disc * n as u64 / 20)?;
        let (z, ze) = mean_and_error(&b.z);
        let kr = kolafa_rottner(phi);
        let case = format!("2D fluid, N = {n}, φ = {phi}");
        report.rows.push(Row {
            case: case.clone(),
            observable: "Z = PA/(NT)".into(),
            reference: kr,
            source: format!("Kolafa–Rottner 2006; Henderson 1975: {:.5}", henderson(phi)),
            measured: z,
            stat_error: ze,
            tolerance: 4.0 * ze,
            tolerance_basis: "4 standard errors, 20 blocks".into(),
            collisions: b.collisions,
            seconds: b.seconds,
        });
        let (w, we) = mean_and_error(&b.omega);
        let density = n as f64 / (n as f64 * PI * 0.25 / phi);
        let enskog = 2.0 * density * 1.0 * henderson_contact(phi) * (PI * b.temperature).sqrt();
        // Henderson's Z is good to 0.5 % up to φ = 0.5, 1.2 % at 0.6, 5 % at 0.68
        // (literature.md); g(σ) = (Z − 1)/(2φ) then carries that error times Z/(Z − 1).
        let z_accuracy = if phi <= 0.5 {
            0.005
        } else if phi <= 0.6 {
            0.012
        } else {
            0.05
        };
        let hz = henderson(phi);
        let accuracy = z_accuracy * hz / (hz - 1.0);
        report.rows.push(Row {
            case: case.clone(),
            observable: "collision rate ω".into(),
            reference: enskog,
            source: "Enskog with Henderson g(σ)".into(),
            measured: w,
            stat_error: we,
            tolerance: 4.0 * we + accuracy * enskog,
            tolerance_basis: format!(
                "4 s.e. + Henderson's {:.1} % in Z, i.e. {:.1} % in g(σ)",
                100.0 * z_accuracy,
                100.0 * accuracy
            ),
            collisions: 0,
            seconds: 0.0,
        });
        let (r, re) = mean_and_error(&b.relation);
        report.rows.push(Row {
            case,
            observable: "(σω/4)√(πm/T) − (Z − 1)".into(),
            reference: 0.0,
            source: "exact at equilibrium".into(),
            measured: r,
            stat_error: re,
            tolerance: 4.0 * re,
            tolerance_basis: "4 standard errors of the blockwise difference".into(),
            collisions: 0,
            seconds: 0.0,
        });
    }
    // Error against run time at φ = 0.5 (quick: 0.3).
    let phi = if quick { 0.3 } else { 0.5 };
    let n = if quick { 400 } else { 1024 };
    let p = fluid(n, phi, 5)?;
    let kr = kolafa_rottner(phi);
    let lengths: &[u64] = if quick {
        &[20, 80, 320]
    } else {
        &[20, 80, 320, 1280, 5120]
    };
    let mut pts = Vec::new();
    let mut errs = Vec::new();
    let mut rate_pts = Vec::new();
    let mut rate_errs = Vec::new();
    for &per_disc in lengths {
        let b = measure(&p, 100 * n as u64, 20, per_disc * n as u64 / 20)?;
        let (z, ze) = mean_and_error(&b.z);
        pts.push((b.seconds, (z - kr).abs() / kr));
        errs.push((b.seconds, ze / kr));
        let (w, we) = mean_and_error(&b.omega);
        let wref =
            2.0 * (phi / (PI * 0.25)) * ((kr - 1.0) / (2.0 * phi)) * (PI * b.temperature).sqrt();
        rate_pts.push((b.seconds, (w - wref).abs() / wref));
        rate_errs.push((b.seconds, we / wref));
    }
    let guide = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
        let (s0, e0) = v[0];
        v.iter().map(|&(s, _)| (s, e0 * (s0 / s).sqrt())).collect()
    };
    report.figures.push((
        "validate-eos".into(),
        format!("2D equation of state (N = {n}, φ = {phi}): error of Z against run time"),
        Plot {
            title: format!("Z at φ = {phi} against Kolafa–Rottner"),
            xlabel: "wall-clock seconds".into(),
            ylabel: "relative error".into(),
            logx: true,
            logy: true,
            series: vec![
                Series::new("|Z − Z_KR| / Z_KR", pts, Style::LinePoints),
                Series::new("standard error / Z_KR", errs.clone(), Style::LinePoints),
                Series::new("1/√t", guide(&errs), Style::Dashed),
            ],
        },
    ));
    report.figures.push((
        "validate-collision-rate".into(),
        format!("2D collision rate (N = {n}, φ = {phi}): error against run time"),
        Plot {
            title: format!("ω at φ = {phi} against Enskog with g(σ) = (Z_KR − 1)/(2φ)"),
            xlabel: "wall-clock seconds".into(),
            ylabel: "relative error".into(),
            logx: true,
            logy: true,
            series: vec![
                Series::new("|ω − ω_E| / ω_E", rate_pts, Style::LinePoints),
                Series::new("standard error / ω_E", rate_errs.clone(), Style::LinePoints),
                Series::new("1/√t", guide(&rate_errs), Style::Dashed),
            ],
        },
    ));
    Ok(())
}

/// Rayleigh speed distribution after relaxing from equal speeds in random directions.
pub fn speed_distribution(quick: bool, report: &mut Report) -> Result<(), String> {
    let n = if quick { 1024 } else { 4096 };
    let mut p = fluid(n, 0.3, 3)?;
    // Non-Maxwellian start: every disc at speed 1 in a direction spread evenly round the circle
    // (zero momentum by symmetry).
    for (k, v) in p.system.velocities.iter_mut().enumerate() {
        let a = 2.0 * PI * ((k as f64 * 0.618_033_988_749_894_9) % 1.0);
        *v = Vec2::new(a.cos(), a.sin());
    }
    let mut sim = simulation(&p, Elastic)?;
    let ((), secs) = timed(|| {
        sim.run(Stop::Collisions(20 * n as u64));
    });
    let m = sim.model.mass();
    let t = sim.model.kinetic_energy() / (n as f64 - 1.0);
    let mut speeds: Vec<f64> = sim.model.discs().iter().map(|d| d.v.norm()).collect();
    speeds.sort_by(f64::total_cmp);
    let cdf = |v: f64| 1.0 - (-m * v * v / (2.0 * t)).exp();
    let ks = speeds
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            let f = cdf(v);
            (f - k as f64 / n as f64)
                .abs()
                .max((f - (k + 1) as f64 / n as f64).abs())
        })
        .fold(0.0, f64::max);
    report.rows.push(Row {
        case: format!("2D relaxation from equal speeds, N = {n}, φ = 0.3, 10 coll./disc"),
        observable: "Kolmogorov–Smirnov distance to Rayleigh".into(),
        reference: 0.0,
        source: "p(v) = (mv/T) exp(−mv²/2T)".into(),
        measured: ks,
        stat_error: 0.0,
        tolerance: 1.95 / (n as f64).sqrt(),
        tolerance_basis: "KS critical value at 0.1 % significance".into(),
        collisions: sim.counts().collisions(),
        seconds: secs,
    });
    let mean: f64 = speeds.iter().sum::<f64>() / n as f64;
    let sd = (speeds.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
    report.rows.push(Row {
        case: format!("2D relaxation from equal speeds, N = {n}, φ = 0.3, 10 coll./disc"),
        observable: "mean speed ⟨|v|⟩".into(),
        reference: (PI * t / (2.0 * m)).sqrt(),
        source: "Rayleigh: √(πT/2m)".into(),
        measured: mean,
        stat_error: sd / (n as f64).sqrt(),
        tolerance: 4.0 * sd / (n as f64).sqrt(),
        tolerance_basis: "4 standard errors".into(),
        collisions: 0,
        seconds: 0.0,
    });
    Ok(())
}

/// Haff's law for a dilute inelastic gas, e = 0.9, φ = 0.05.
pub fn haff(quick: bool, report: &mut Report) -> Result<(), String> {
    let (n, seeds) = if quick { (1000, 4) } else { (4000, 8) };
    let e = 0.9;
    let tau_end = 10.0;
    let rest = Restitution::new("e", e).map_err(|x| x.to_string())?;
    let rule = Constant {
        pair: rest,
        wall: rest,
    };
    let mut slopes = Vec::new();
    // Wall-clock seconds spent on the cooling runs up to and including each seed.
    let mut spent = Vec::new();
    let mut ratios = Vec::new();
    let mut curve: Vec<(f64, f64)> = Vec::new();
    let mut total = 0u64;
    let mut seconds = 0.0;
    let phi = 0.05;
    let mut t0_haff = 0.0;
    for seed in 0..seeds {
        let p = fluid(n, phi, 100 + seed)?;
        let mut sim = simulation(&p, rule)?;
        let k0 = sim.model.kinetic_energy();
        let temp0 = k0 / (n as f64 - 1.0);
        let density = phi / (PI * 0.25);
        let omega0 = 2.0 * density * henderson_contact(phi) * (PI * temp0).sqrt();
        let t0 = 4.0 / ((1.0 - e * e) * omega0);
        t0_haff = t0;
        let pairs = (tau_end * n as f64 / 2.0) as u64;
        let ((), s) = timed(|| {
            let steps = 10;
            for _ in 0..steps {
                sim.run(Stop::Collisions(pairs / steps));
                if seed == 0 {
                    let tau = 2.0 * sim.counts().pair as f64 / n as f64;
                    curve.push((tau, sim.model.kinetic_energy() / k0));
                }
            }
        });
        seconds += s;
        spent.push(seconds);
        let tau = 2.0 * sim.counts().pair as f64 / n as f64;
        slopes.push((sim.model.kinetic_energy() / k0).ln() / tau);
        // Time form: T(t0)/T0 = 1/4.
        let mut sim2 = simulation(&p, rule)?;
        let ((), s2) = timed(|| {
            sim2.run(Stop::Time(t0));
        });
        seconds += s2;
        ratios.push(sim2.model.kinetic_energy() / k0);
        total += sim.counts().collisions() + sim2.counts().collisions();
    }
    let (s, se) = mean_and_error(&slopes);
    let exact = -(1.0 - e * e) / 2.0;
    report.rows.push(Row {
        case: format!("2D cooling gas, e = {e}, φ = {phi}, N = {n}, {seeds} seeds"),
        observable: "d ln T / dτ (τ = collisions per disc)".into(),
        reference: exact,
        source: "Haff per collision: −(1 − e²)/2".into(),
        measured: s,
        stat_error: se,
        tolerance: 4.0 * se + 0.01 * exact.abs(),
        tolerance_basis: "4 s.e. over seeds + 1 % (non-Gaussian HCS, a₂)".into(),
        collisions: total,
        seconds,
    });
    let (r, re) = mean_and_error(&ratios);
    report.rows.push(Row {
        case: format!("2D cooling gas, e = {e}, φ = {phi}, N = {n}, {seeds} seeds"),
        observable: format!("T(t₀)/T₀, t₀ = {t0_haff:.3}"),
        reference: 0.25,
        source: "Haff: T₀/(1 + t/t₀)², 1/t₀ = (1 − e²)ω_E/4".into(),
        measured: r,
        stat_error: re,
        tolerance: 4.0 * re + 0.25 * 0.01,
        tolerance_basis: "4 s.e. + 1 % (Henderson g(σ) at φ = 0.05, HCS)".into(),
        collisions: 0,
        seconds: 0.0,
    });
    // Error against run time: the slope estimated from the first k seeds, against the seconds
    // those k runs cost (more seeds = a longer run of the same estimator).
    let mut conv = Vec::new();
    let mut conv_err = Vec::new();
    for k in 2..=slopes.len() {
        let (m, e) = mean_and_error(&slopes[..k]);
        conv.push((spent[k - 1], (m - exact).abs() / exact.abs()));
        conv_err.push((spent[k - 1], e / exact.abs()));
    }
    let guide: Vec<(f64, f64)> = conv_err
        .iter()
        .map(|&(t, _)| (t, conv_err[0].1 * (conv_err[0].0 / t).sqrt()))
        .collect();
    report.figures.push((
        "validate-haff-convergence".into(),
        format!("Haff's law (e = {e}, φ = {phi}): error of d ln T/dτ against run time"),
        Plot {
            title: format!("Haff per-collision cooling rate, N = {n}, 2…{seeds} seeds"),
            xlabel: "wall-clock seconds".into(),
            ylabel: "relative error".into(),
            logx: true,
            logy: true,
            series: vec![
                Series::new(
                    "|slope + (1 − e²)/2| / ((1 − e²)/2)",
                    conv,
                    Style::LinePoints,
                ),
                Series::new("standard error / exact", conv_err, Style::LinePoints),
                Series::new("1/√t", guide, Style::Dashed),
            ],
        },
    ));
    let exact_curve: Vec<(f64, f64)> = curve
        .iter()
        .map(|&(tau, _)| (tau, (exact * tau).exp()))
        .collect();
    report.figures.push((
        "validate-haff".into(),
        "Haff's law: temperature against collisions per disc (one seed)".into(),
        Plot {
            title: format!("Homogeneous cooling, e = {e}, φ = {phi}, N = {n}"),
            xlabel: "collisions per disc τ".into(),
            ylabel: "T / T₀".into(),
            logx: false,
            logy: true,
            series: vec![
                Series::new("edmd", curve, Style::Points),
                Series::new("exp(−(1 − e²) τ / 2)", exact_curve, Style::Dashed),
            ],
        },
    ));
    Ok(())
}

/// G(t) − G(0) = ∫Σmv²dt + Σ_pair r_ij·Δp_i + Σ_wall r_i·Δp_i with walls, for e < 1 too.
pub fn virial_identity(quick: bool, report: &mut Report) -> Result<(), String> {
    let k: u64 = if quick { 100_000 } else { 1_000_000 };
    for e in [1.0, 0.8] {
        let p = prepare(&format!(
            r#"{{"dimension": 2, "box": {{"size": [20.0, 20.0]}}, "radius": 0.5,
                "restitution": {e}, "wall_restitution": {e},
                "generate": {{"count": 120, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
                "seed": 9, "stop": {{"collisions": 1}}}}"#
        ))?;
        let r = Restitution::new("e", e).map_err(|x| x.to_string())?;
        let mut sim = simulation(&p, Constant { pair: r, wall: r })?;
        let g = |s: &Sim<Constant>| -> f64 {
            let m = s.model.mass();
            (0..s.model.len())
                .map(|i| s.model.position(i, s.now()).dot(&s.model.discs()[i].v) * m)
                .sum()
        };
        let g0 = g(&sim);
        let (_, secs) = timed(|| sim.run(Stop::Collisions(if e < 1.0 { k / 10 } else { k })));
        let g1 = g(&sim);
        let kin = 2.0 * sim.observer.kinetic_integral.value();
        let pv = sim.observer.pair_virial.value();
        let wv = sim.observer.wall_virial.value();
        let scale = kin.abs() + pv.abs() + wv.abs();
        report.rows.push(Row {
            case: format!("2D walled box, N = 120, e = e_w = {e}"),
            observable: "identity residual / Σ|terms|".into(),
            reference: 0.0,
            source: "G(t) − G(0) = ∫Σmv² + Σ r_ij·Δp_i + Σ r_i·Δp_i".into(),
            measured: ((g1 - g0) - (kin + pv + wv)).abs() / scale,
            stat_error: 0.0,
            tolerance: 1e-8,
            tolerance_basis: "issue requirement 1e-8".into(),
            collisions: sim.counts().collisions(),
            seconds: secs,
        });
    }
    Ok(())
}

fn sequence<S: edmd_core::Scheduler<Discs<Elastic>>>(
    p: &Prepared,
    s: S,
    k: u64,
) -> Result<Vec<(f64, bool, usize, usize)>, String> {
    let discs = p.discs(Elastic).map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(discs, s, EventRecord::default(), 0.0);
    sim.run(Stop::Collisions(k));
    Ok(sim.observer.events)
}

/// Cell list + earliest-event queue and cell list + heap against the all-pairs scan.
pub fn schedulers(quick: bool, report: &mut Report) -> Result<(), String> {
    let k: u64 = if quick { 2_000 } else { 10_000 };
    let mut mismatches = 0usize;
    let mut total = 0u64;
    let ((), secs) = timed(|| {
        for (seed, boundary) in [(1, "walls"), (2, "periodic")] {
            let Ok(p) = prepare(&format!(
                r#"{{"dimension": 2, "box": {{"size": [24.0, 24.0], "x": "{boundary}", "y": "{boundary}"}}, "radius": 0.5,
                    "generate": {{"count": 200, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
                    "seed": {seed}, "stop": {{"collisions": 1}}}}"#
            )) else {
                mismatches += 1;
                continue;
            };
            let (Ok(a), Ok(b), Ok(c)) = (
                sequence(&p, AllPairs, k),
                sequence(&p, EarliestEventQueue::new(), k),
                sequence(&p, EventHeap::new(), k),
            ) else {
                mismatches += 1;
                continue;
            };
            for other in [&b, &c] {
                mismatches += differing(&a, other);
            }
            total += 3 * a.len() as u64;
        }
    });
    report.rows.push(identity_row(
        "2D cell list (queue, heap) vs all-pairs, walls + periodic",
        mismatches,
        total,
        secs,
    ));
    Ok(())
}

/// The seed's Fig. 1: 20 discs of diameter 2 in a walled box of side 30.
pub fn fig1(quick: bool, report: &mut Report) -> Result<(), String> {
    let path = crate::root().join("scenes/fig1.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (out, secs) = timed(|| edmd_2d::run_scene(&text, None));
    let out = out.map_err(|e| e.to_string())?;
    let e0 = out.summary["kinetic_energy_initial"]
        .as_f64()
        .unwrap_or(f64::NAN);
    let e1 = out.summary["kinetic_energy_final"]
        .as_f64()
        .unwrap_or(f64::NAN);
    report.rows.push(Row {
        case: "Fig. 1: N = 20, d = 2, walled box L = 30".into(),
        observable: "relative energy drift".into(),
        reference: 0.0,
        source: "exact: e = 1".into(),
        measured: ((e1 - e0) / e0).abs(),
        stat_error: 0.0,
        tolerance: 1e-12,
        tolerance_basis: "rounding over the run".into(),
        collisions: out.counts.collisions(),
        seconds: secs,
    });
    let png =
        edmd_2d::render(&text, None, edmd_2d::Format::Png, true).map_err(|e| e.to_string())?;
    let dir = if quick {
        crate::root().join("target/validate/figures")
    } else {
        crate::root().join("docs/figures")
    };
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    edmd_core::io::write_atomic(&dir.join("fig1.png"), &png).map_err(|e| e.to_string())?;
    Ok(())
}

/// The accuracy–speed trade of the scheduler: the same estimator (Z at φ = 0.3, N = 256) run
/// to increasing lengths with the queue and with the O(N²) all-pairs scan. Both produce the
/// same collisions, so the errors agree; only the seconds differ.
pub fn scheduler_cost(quick: bool, report: &mut Report) -> Result<(), String> {
    let n = 256;
    let phi = 0.3;
    let p = fluid(n, phi, 21)?;
    let kr = kolafa_rottner(phi);
    let lengths: &[u64] = if quick {
        &[10, 40]
    } else {
        &[10, 40, 160, 640]
    };
    let mut series = Vec::new();
    for all_pairs in [false, true] {
        let mut pts = Vec::new();
        for &per_disc in lengths {
            if all_pairs && per_disc > if quick { 10 } else { 160 } {
                break;
            }
            let discs = p.discs(Elastic).map_err(|e| e.to_string())?;
            let tally = Tally::new(discs.kinetic_energy(), 4);
            let k = per_disc * n as u64;
            let (z, secs) = if all_pairs {
                let mut sim = Simulation::new(discs, AllPairs, tally, 0.0);
                timed(|| {
                    sim.run(Stop::Collisions(k));
                    compressibility(&sim.observer, n)
                })
            } else {
                let mut sim = Simulation::new(discs, EarliestEventQueue::new(), tally, 0.0);
                timed(|| {
                    sim.run(Stop::Collisions(k));
                    compressibility(&sim.observer, n)
                })
            };
            pts.push((secs, (z - kr).abs() / kr));
        }
        let name = if all_pairs {
            "all-pairs scan (O(N²) per event)"
        } else {
            "earliest-event queue with cell list"
        };
        series.push(Series::new(name, pts, Style::LinePoints));
    }
    report.figures.push((
        "validate-scheduler-cost".into(),
        format!("Same estimator, two schedulers (Z at φ = {phi}, N = {n}): error against run time"),
        Plot {
            title: format!("Z at φ = {phi}, N = {n}: identical collisions, different cost"),
            xlabel: "wall-clock seconds".into(),
            ylabel: "relative error against Kolafa–Rottner".into(),
            logx: true,
            logy: true,
            series,
        },
    ));
    Ok(())
}

fn compressibility(t: &Tally, n: usize) -> f64 {
    let k = t.mean_kinetic();
    let temperature = k / (n as f64 - 1.0);
    1.0 + t.pair_virial.value() / (2.0 * t.elapsed.value() * n as f64 * temperature)
}
