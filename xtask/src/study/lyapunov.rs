//! `cargo xtask study lyapunov [--quick]`: how hard-disc trajectories amplify round-off, and
//! a long elastic run.
//!
//! 1. Two copies of an equilibrated elastic fluid (N discs of radius 1, periodic, area fraction
//!    0.3 and 0.6), the second with one velocity component changed by 10⁻¹⁵ (relative), are run
//!    side by side and compared at equal times: the phase-space separation
//!    δ = sqrt(Σ |Δr|² + |Δv|²) (nearest image, T = 1) against collisions per disc
//!    c = 2 · pair collisions / N. The largest Lyapunov exponent is the slope of ln δ in the
//!    exponential regime (10⁻¹² < δ < 10⁻³), per unit time and per collision per disc; the trust
//!    horizon is the c at which δ reaches a tolerance. The compressibility factor of both copies
//!    shows that averages do not care.
//! 2. 10⁷ collisions (quick: 10⁶) of 1000 discs at φ = 0.6: relative energy drift and rate.
//!
//! Writes `docs/lyapunov-runs.md` and `docs/figures/lyapunov.svg` (full) or the same under
//! `target/study/` (quick).

use crate::plot::{Plot, Series, Style};
use edmd_2d::generate::{box_for_area_fraction, lattice_positions, random_positions, Placement};
use edmd_2d::{Boundary, Discs, Domain, System, Vec2};
use edmd_core::{Elastic, EventHeap, Model, Simulation, Status, Stop, Tally};
use std::fmt::Write as _;
use std::time::Instant;

fn system(n: usize, phi: f64, seed: u64) -> Result<System, String> {
    let boundary = [Boundary::Periodic; 2];
    let kind = if phi <= 0.4 {
        Placement::Random
    } else {
        Placement::Hexagonal
    };
    let size = box_for_area_fraction(boundary, 1.0, n, phi, kind).map_err(|e| e.to_string())?;
    let domain = Domain::new(size, boundary);
    let mut rng = edmd_core::init::rng(seed);
    let positions = match kind {
        Placement::Random => random_positions(&domain, 1.0, n, &mut rng),
        _ => lattice_positions(&domain, 1.0, n, kind),
    }
    .map_err(|e| e.to_string())?;
    let velocities = edmd_core::init::maxwell_boltzmann(&mut rng, n, 1.0, 1.0, true);
    Ok(System {
        domain,
        radius: 1.0,
        mass: 1.0,
        positions,
        velocities,
    })
}

/// sqrt(Σ |Δr|² + |Δv|²) at time `t` (nearest image).
fn distance(a: &Discs<Elastic>, b: &Discs<Elastic>, t: f64) -> f64 {
    let dom = a.domain();
    // By id: the two copies may store their discs in different orders.
    let state = |m: &Discs<Elastic>| m.in_id_order(|d| (d.position_at(t), d.v));
    state(a)
        .iter()
        .zip(&state(b))
        .map(|(&(ra, va), &(rb, vb))| {
            let dr = dom.minimum_image(rb - ra);
            let dv: Vec2 = vb - va;
            dr.norm_squared() + dv.norm_squared()
        })
        .sum::<f64>()
        .sqrt()
}

/// Least-squares slope of y against x.
fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (sx, sy) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for &(x, y) in pts {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
    }
    sxy / sxx
}

struct Chaos {
    /// (collisions per disc, time, δ) at the sample times.
    samples: Vec<(f64, f64, f64)>,
    d0: f64,
    /// Collisions per disc at the first sample where the copies were identical again.
    erased: Option<f64>,
    /// v_x of disc 0 before the perturbation.
    vx0: f64,
    /// Collision frequency per disc.
    nu: f64,
    per_time: f64,
    per_collision: f64,
    z: [f64; 2],
}

/// Runs the two copies; copy B has `kick` added to v_x of disc 0, or, if `relative`, v_x of
/// disc 0 multiplied by 1 + `kick`.
fn chaos(
    n: usize,
    phi: f64,
    seed: u64,
    equilibrate: f64,
    kick: f64,
    relative: bool,
) -> Result<Chaos, String> {
    let s = system(n, phi, seed)?;
    let mut eq = Simulation::new(
        Discs::new(&s, Elastic).map_err(|e| e.to_string())?,
        EventHeap::new(),
        (),
        0.0,
    );
    eq.run(Stop::Collisions((equilibrate * n as f64 / 2.0) as u64));
    let nu = 2.0 * eq.counts().pair as f64 / (n as f64 * eq.now());
    eq.rebase();
    let mut s2 = s.clone();
    s2.positions = eq.model.in_id_order(|d| d.position_at(0.0));
    s2.velocities = eq.model.in_id_order(|d| d.v);
    let a = Discs::new(&s2, Elastic).map_err(|e| e.to_string())?;
    let vx0 = s2.velocities[0].x;
    if relative {
        s2.velocities[0].x *= 1.0 + kick;
    } else {
        s2.velocities[0].x += kick;
    }
    let b = Discs::new(&s2, Elastic).map_err(|e| e.to_string())?;
    let d0 = distance(&a, &b, 0.0);
    let (ka, kb) = (a.kinetic_energy(), b.kinetic_energy());
    let mut sa =
        Simulation::new(a, EventHeap::new(), Tally::new(ka, 4), 0.0).with_rebase_every(u64::MAX);
    let mut sb =
        Simulation::new(b, EventHeap::new(), Tally::new(kb, 4), 0.0).with_rebase_every(u64::MAX);
    // About 20 samples per collision time.
    let dt = 0.05 / nu;
    let mut samples = vec![(0.0, 0.0, d0)];
    let mut k = 0u64;
    // Run on until δ has saturated for 20 collisions per disc.
    let mut saturated_at = None;
    loop {
        k += 1;
        let t = k as f64 * dt;
        sa.run(Stop::Time(t));
        sb.run(Stop::Time(t));
        let d = distance(&sa.model, &sb.model, t);
        let c = 2.0 * sa.counts().pair as f64 / n as f64;
        samples.push((c, t, d));
        if d > 2.0 && saturated_at.is_none() {
            saturated_at = Some(c);
        }
        let stop = if d == 0.0 { 2.0 } else { 2000.0 };
        if saturated_at.is_some_and(|c0| c > c0 + 20.0) || c > stop {
            break;
        }
    }
    let fit_t: Vec<(f64, f64)> = samples
        .iter()
        .filter(|s| s.2 > 1e-12 && s.2 < 1e-3)
        .map(|s| (s.1, s.2.ln()))
        .collect();
    let fit_c: Vec<(f64, f64)> = samples
        .iter()
        .filter(|s| s.2 > 1e-12 && s.2 < 1e-3)
        .map(|s| (s.0, s.2.ln()))
        .collect();
    let z = [&sa, &sb].map(|sim| {
        let t = &sim.observer;
        1.0 + t.pair_virial.value() / (2.0 * t.elapsed.value() * t.mean_kinetic())
    });
    let erased = samples.iter().skip(1).find(|s| s.2 == 0.0).map(|s| s.0);
    Ok(Chaos {
        samples,
        d0,
        vx0,
        erased,
        nu,
        per_time: slope(&fit_t),
        per_collision: slope(&fit_c),
        z,
    })
}

/// First collisions per disc at which δ reaches `tol`.
fn horizon(samples: &[(f64, f64, f64)], tol: f64) -> Option<f64> {
    samples.iter().find(|s| s.2 >= tol).map(|s| s.0)
}

/// The perturbation of v_x: 10⁻¹⁵ of the rms speed √2 (T = 1, two dimensions).
const KICK: f64 = 1e-15 * std::f64::consts::SQRT_2;

/// `cargo xtask study lyapunov`.
pub fn lyapunov(quick: bool) -> Result<bool, String> {
    let mut ok = true;
    let n = if quick { 100 } else { 400 };
    let seeds: &[u64] = if quick { &[1] } else { &[1, 2, 3] };
    let mut md = format!(
        "# Chaos and a long run (generated by `cargo xtask study lyapunov{}`)\n\n\
         ## Lyapunov exponent\n\n\
         {n} elastic discs of radius 1 (σ = 2), periodic box, T = 1, equilibrated for 50 \
         collisions per disc; copy B has v_x of disc 0 increased by 10⁻¹⁵ v_rms = 1.41·10⁻¹⁵. \
         δ = sqrt(Σ|Δr|² + |Δv|²) at equal times; c = collisions per disc = 2 · pair \
         collisions / N; ν = collisions per disc per unit time. λ fitted to ln δ for \
         10⁻¹² < δ < 10⁻³. Horizons: c at which δ first reaches 10⁻⁶, 10⁻³ and σ.\n\n\
         | φ | seed | δ₀ | ν | λ per unit time | λ per collision per disc | c(10⁻⁶) | c(10⁻³) | c(σ) | Z of copy A | Z of copy B |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        if quick { " --quick" } else { "" }
    );
    let mut series = Vec::new();
    for (k, &phi) in [0.3, 0.6].iter().enumerate() {
        let mut lam = Vec::new();
        for &seed in seeds {
            let clock = Instant::now();
            let r = chaos(n, phi, seed + 10 * k as u64, 50.0, KICK, false)?;
            let h = |tol| horizon(&r.samples, tol).map_or("—".to_string(), |c| format!("{c:.1}"));
            println!(
                "φ = {phi}, seed {seed}: λ = {:.4} per time, {:.4} per collision per disc, \
                 c(σ) = {}, Z = {:.4} / {:.4} ({:.1} s)",
                r.per_time,
                r.per_collision,
                h(2.0),
                r.z[0],
                r.z[1],
                clock.elapsed().as_secs_f64()
            );
            let _ = writeln!(
                md,
                "| {phi} | {seed} | {:.2e} | {:.4} | {:.4} | {:.4} | {} | {} | {} | {:.4} | {:.4} |",
                r.d0,
                r.nu,
                r.per_time,
                r.per_collision,
                h(1e-6),
                h(1e-3),
                h(2.0),
                r.z[0],
                r.z[1]
            );
            ok &= r.per_collision > 0.0 && horizon(&r.samples, 2.0).is_some();
            lam.push(r.per_collision);
            if seed == seeds[0] {
                series.push(Series::new(
                    format!("φ = {phi}"),
                    r.samples.iter().map(|s| (s.0, s.2)).collect(),
                    Style::Line,
                ));
            }
        }
        let mean = lam.iter().sum::<f64>() / lam.len() as f64;
        println!("φ = {phi}: mean λ per collision per disc {mean:.4}");
    }
    // A perturbation relative to a small velocity component can be below the rounding of the
    // velocities after a collision: it is erased and the copies become bit-identical.
    let _ = write!(
        md,
        "\n### Perturbations below round-off\n\nv_x of disc 0 multiplied by 1 + 10⁻¹⁵ instead \
         (a relative change of that component only):\n\n\
         | φ | seed | v_x of disc 0 | δ₀ | copies identical again at c | λ per collision per disc |\n|---|---|---|---|---|---|\n"
    );
    for (phi, seed) in [(0.3, 1u64), (0.6, 12)] {
        let r = chaos(n, phi, seed, 50.0, 1e-15, true)?;
        let erased = r.erased.map_or("never".to_string(), |c| format!("{c:.2}"));
        println!(
            "φ = {phi}, seed {seed}, relative kick: δ₀ = {:.2e}, identical again at c = {erased}",
            r.d0
        );
        let _ = writeln!(
            md,
            "| {phi} | {seed} | {:.3e} | {:.2e} | {erased} | {:.4} |",
            r.vx0, r.d0, r.per_collision
        );
    }
    let cmax = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(0.0, f64::max);
    series.push(Series::new(
        "δ = σ",
        vec![(0.0, 2.0), (cmax, 2.0)],
        Style::Dashed,
    ));
    let plot = Plot {
        title: format!("Separation of two copies after a 1e-15 kick, N = {n}"),
        xlabel: "collisions per disc".into(),
        ylabel: "phase-space separation δ".into(),
        logx: false,
        logy: true,
        series,
    };

    // The long run.
    let total: u64 = if quick { 1_000_000 } else { 10_000_000 };
    let s = system(1000, 0.6, 7)?;
    let m = Discs::new(&s, Elastic).map_err(|e| e.to_string())?;
    let e0 = m.kinetic_energy();
    let mut sim = Simulation::new(m, EventHeap::new(), (), 0.0);
    let clock = Instant::now();
    let status = sim.run(Stop::Collisions(total));
    let secs = clock.elapsed().as_secs_f64();
    let drift = (sim.model.kinetic_energy() - e0) / e0;
    let c = sim.counts().collisions();
    ok &= status == Status::Completed && drift.abs() < 1e-9;
    println!(
        "1000 discs at φ = 0.6: {c} collisions, {}, drift {drift:e}, {secs:.1} s",
        status.word()
    );
    let _ = write!(
        md,
        "\n## Long run\n\n1000 elastic discs, φ = 0.6, periodic, hexagonal start, seed 7.\n\n\
         | collisions | status | relative energy drift | seconds | collisions/s |\n|---|---|---|---|---|\n\
         | {c} | {} | {drift:.2e} | {secs:.1} | {:.3e} |\n",
        status.word(),
        c as f64 / secs
    );

    let root = crate::root();
    let (doc, fig) = if quick {
        let d = root.join("target").join("study");
        (d.join("lyapunov-runs.md"), d.join("lyapunov.svg"))
    } else {
        (
            root.join("docs").join("lyapunov-runs.md"),
            root.join("docs").join("figures").join("lyapunov.svg"),
        )
    };
    crate::write(&fig, &plot.svg())?;
    println!("wrote {}", fig.display());
    crate::write(&doc, &md)?;
    println!("wrote {}", doc.display());
    Ok(ok)
}
