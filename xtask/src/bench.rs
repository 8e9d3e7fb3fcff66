//! `cargo xtask bench [--quick]`: the end-to-end performance figures.
//!
//! Each measurement runs in a child process (this binary again, `bench --one …`), so that its
//! peak resident memory (`VmHWM` from `/proc/self/status`) belongs to that run alone: bytes per
//! particle are peak RSS / N, everything included (particles, cells, queue, the generator's
//! scratch, the binary itself). The child builds a fluid through the library, equilibrates
//! it under the scheduler it times, in the same simulation (so that one queue is resident, as
//! in a run), times a fixed number of collisions and prints one JSON line.
//!
//! The full run writes `docs/performance.md` and `docs/figures/performance.svg`; `--quick`
//! (smaller N, shorter runs, under a minute) writes them under `target/bench/` instead, so a
//! smoke test never overwrites the committed figures.

use crate::plot::{Plot, Series, Style};
use edmd_1d::Scene as ChainScene;
use edmd_2d::generate::{hexagonal_fluid, shuffled};
use edmd_2d::Discs;
use edmd_core::{
    AllPairs, CalendarQueue, EarliestEventQueue, Elastic, EventHeap, LadderQueue, Model, Scheduler,
    Simulation, Stop,
};
use rand::Rng as _;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::process::Command;
use std::time::Instant;

/// One measurement, as the child prints it.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Figure {
    /// `2d` or `1d`.
    system: String,
    /// Scheduler name as the CLI spells it.
    scheduler: String,
    n: usize,
    /// Area (2D) or line (1D) fraction.
    phi: f64,
    collisions: u64,
    seconds: f64,
    collisions_per_second: f64,
    ns_per_collision: f64,
    /// Peak RSS of the child, bytes.
    peak_rss: u64,
    bytes_per_particle: f64,
}

/// What to measure: `(system, scheduler, N, φ, equilibration collisions per particle, timed
/// collisions)`.
type Job = (&'static str, &'static str, usize, f64, u64, u64);

fn jobs(quick: bool) -> Vec<Job> {
    let mut v: Vec<Job> = Vec::new();
    let sizes: &[usize] = if quick {
        &[1_000, 10_000, 100_000]
    } else {
        &[1_000, 10_000, 100_000, 1_000_000]
    };
    for &n in sizes {
        let eq = if n >= 1_000_000 {
            3
        } else if quick {
            5
        } else {
            20
        };
        let k = if quick { 300_000 } else { 2_000_000 };
        for phi in [0.3, 0.6] {
            for s in ONE_EVENT {
                v.push(("2d", s, n, phi, eq, k));
            }
        }
    }
    // The lazy-deletion heap at the issue's headline size only.
    v.push((
        "2d",
        "heap",
        10_000,
        0.6,
        if quick { 5 } else { 20 },
        300_000,
    ));
    // The O(N²) reference scan where it finishes quickly.
    let scan: &[usize] = if quick {
        &[250, 500, 1_000]
    } else {
        &[250, 500, 1_000, 2_000]
    };
    for &n in scan {
        v.push(("2d", "all-pairs", n, 0.6, 5, if quick { 100 } else { 300 }));
    }
    // A store shuffled as a long run leaves it, with the default renumbering (cell order) and
    // without it: what storing the discs by cell is worth where memory binds.
    let (n_shuffled, eq_shuffled) = if quick { (100_000, 5) } else { (1_000_000, 3) };
    for system in ["2d-shuffled", "2d-shuffled-kept"] {
        v.push((
            system,
            "calendar",
            n_shuffled,
            0.6,
            eq_shuffled,
            if quick { 300_000 } else { 2_000_000 },
        ));
    }
    let k1 = if quick { 2_000_000 } else { 20_000_000 };
    for s in ONE_EVENT {
        v.push(("1d", s, 100_000, 0.25, 10, k1));
    }
    v
}

/// The one-event-per-particle schedulers, which the table, the plot and the targets compare.
const ONE_EVENT: [&str; 3] = ["queue", "calendar", "ladder"];

/// Runs per figure (the fastest is kept) for N ≤ 10⁵ in the full run: on a shared machine the
/// fastest of several is the best estimate of the uncontended cost.
const REPEATS: usize = 5;

/// Runs per figure at N = 10⁶ (~25 s each).
const LARGE_REPEATS: usize = 2;

/// `cargo xtask bench [--quick]`.
pub fn run(quick: bool) -> Result<bool, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let load_before = load_average();
    let check_before = MachineCheck::now();
    eprintln!("machine check: {check_before}");
    let started = Instant::now();
    // The fastest of a few runs: load from elsewhere only ever slows a run down, so the
    // minimum is the best estimate of the code's own cost (the slow N = 10⁶ figures run
    // twice, the all-pairs scan once). The repeats are rounds over all figures, not
    // back-to-back runs of one, so that a stretch of outside load does not fall on every run
    // of the same figure.
    let jobs = jobs(quick);
    let rounds = if quick { 1 } else { REPEATS };
    let mut best: Vec<Option<Figure>> = vec![None; jobs.len()];
    for round in 0..rounds {
        for (job, kept) in jobs.iter().zip(&mut best) {
            let &(system, scheduler, n, phi, _, _) = job;
            let wanted = if scheduler == "all-pairs" {
                1
            } else if n > 100_000 {
                LARGE_REPEATS
            } else {
                REPEATS
            };
            if round >= wanted {
                continue;
            }
            let f = child(&exe, job)?;
            eprintln!(
                "round {}/{rounds}: {system} {scheduler:>10} N = {n:>8} φ = {phi}: {:.3e} collisions/s, {:.0} ns, {:.0} B/particle",
                round + 1,
                f.collisions_per_second,
                f.ns_per_collision,
                f.bytes_per_particle
            );
            if kept.as_ref().is_none_or(|b| f.seconds < b.seconds) {
                *kept = Some(f);
            }
        }
    }
    let figures: Vec<Figure> = best.into_iter().flatten().collect();
    for f in &figures {
        eprintln!(
            "{} {:>10} N = {:>8} φ = {}: {:.3e} collisions/s, {:.0} ns, {:.0} B/particle",
            f.system,
            f.scheduler,
            f.n,
            f.phi,
            f.collisions_per_second,
            f.ns_per_collision,
            f.bytes_per_particle
        );
    }
    let load_after = load_average();
    let elapsed = started.elapsed().as_secs_f64();
    let check_after = MachineCheck::now();
    eprintln!("machine check: {check_after}");
    let dir = if quick {
        crate::root().join("target/bench")
    } else {
        crate::root().join("docs")
    };
    let svg_path = if quick {
        dir.join("performance.svg")
    } else {
        dir.join("figures/performance.svg")
    };
    crate::write(&svg_path, &plot(&figures).svg())?;
    let conditions = Conditions {
        load: [load_before, load_after],
        check: [check_before, check_after],
        elapsed,
    };
    let md = report(&figures, quick, &conditions);
    crate::write(&dir.join("performance.md"), &md)?;
    crate::write(
        &crate::root().join("target/bench/figures.json"),
        &serde_json::to_string_pretty(&figures).map_err(|e| e.to_string())?,
    )?;
    eprintln!("wrote {}", dir.join("performance.md").display());
    Ok(true)
}

/// Runs one figure in a child process (`bench --one`), so that each starts from a fresh heap.
fn child(exe: &std::path::Path, job: &Job) -> Result<Figure, String> {
    let &(system, scheduler, n, phi, eq, k) = job;
    let out = Command::new(exe)
        .args(["bench", "--one", system, scheduler])
        .args([
            n.to_string(),
            phi.to_string(),
            eq.to_string(),
            k.to_string(),
        ])
        .output()
        .map_err(|e| format!("{}: {e}", exe.display()))?;
    if !out.status.success() {
        return Err(format!(
            "bench {system} {scheduler} N={n}: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).map_err(|e| format!("{e}: {text}"))
}

/// The child: `bench --one SYSTEM SCHEDULER N PHI EQ K`; prints one [`Figure`] as JSON.
pub fn one(args: &[&str]) -> Result<bool, String> {
    let [system, scheduler, n, phi, eq, k] = args else {
        return Err("bench --one SYSTEM SCHEDULER N PHI EQ K".into());
    };
    let num = |s: &str| s.parse::<f64>().map_err(|e| format!("{s}: {e}"));
    let (n, phi, eq, k) = (num(n)? as usize, num(phi)?, num(eq)? as u64, num(k)? as u64);
    // Each figure equilibrates under the scheduler it times, in one simulation, as a run
    // would: the state timed is the same under every scheduler (their sequences agree bit for
    // bit), and the queue timed has a run's history, its vectors at a run's high-water marks
    // in the peak RSS (a queue built for the timed part alone hid the ladder's logs growing in
    // long runs). The all-pairs scan, too slow to melt a lattice, starts from the
    // earliest-event queue's.
    let seconds = match *system {
        "2d" | "2d-shuffled" | "2d-shuffled-kept" => {
            let model = fluid(n, phi, system)?;
            let eq = eq * n as u64;
            match *scheduler {
                "queue" => time(model, EarliestEventQueue::new(), eq, k)?,
                "calendar" => time(model, CalendarQueue::new(), eq, k)?,
                "ladder" => time(model, LadderQueue::new(), eq, k)?,
                "heap" => time(model, EventHeap::new(), eq, k)?,
                "all-pairs" => time(equilibrated(model, eq), AllPairs, 0, k)?,
                s => return Err(format!("unknown scheduler {s}")),
            }
        }
        "1d" => {
            let chain = chain(n)?;
            let eq = eq * n as u64;
            match *scheduler {
                "queue" => time(chain, EarliestEventQueue::new(), eq, k)?,
                "calendar" => time(chain, CalendarQueue::new(), eq, k)?,
                "ladder" => time(chain, LadderQueue::new(), eq, k)?,
                "heap" => time(chain, EventHeap::new(), eq, k)?,
                s => return Err(format!("unknown scheduler {s}")),
            }
        }
        s => return Err(format!("unknown system {s}")),
    };
    let peak_rss = peak_rss();
    let f = Figure {
        system: (*system).into(),
        scheduler: (*scheduler).into(),
        n,
        phi,
        collisions: k,
        seconds,
        collisions_per_second: k as f64 / seconds,
        ns_per_collision: 1e9 * seconds / k as f64,
        peak_rss,
        bytes_per_particle: peak_rss as f64 / n as f64,
    };
    println!("{}", serde_json::to_string(&f).map_err(|e| e.to_string())?);
    Ok(true)
}

/// A periodic hard-disc fluid (radius 1) to melt: hexagonal lattice, Maxwell–Boltzmann
/// velocities. `2d-shuffled` lists the discs in a random order first ([`shuffled`], seed 2), as
/// a long run leaves them, and keeps the default renumbering; `2d-shuffled-kept` also turns it
/// off.
fn fluid(n: usize, phi: f64, store: &str) -> Result<Discs<Elastic>, String> {
    let mut system = hexagonal_fluid(n, phi, 1.0, 1.0, 1).map_err(|e| e.to_string())?;
    if store != "2d" {
        system = shuffled(system, 2);
    }
    // (The simulation renumbers when it takes the model, as any simulation does.)
    Discs::new(&system, Elastic)
        .map_err(|e| e.to_string())
        .map(|m| m.with_renumbering(store != "2d-shuffled-kept" && n >= edmd_2d::RENUMBER_FROM))
}

/// An elastic chain of `n` rods of radius 0.25 at line fraction 0.25 between walls (the
/// `edmd-1d` bench's system), random positions and Maxwell–Boltzmann velocities.
fn chain(n: usize) -> Result<edmd_1d::Chain<Elastic>, String> {
    let text = format!(
        r#"{{"dimension": 1, "box": {{"length": {l}}}, "radius": 0.25,
            "generate": {{"count": {n}, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
            "seed": 1, "stop": {{"collisions": 1}}}}"#,
        l = 2.0 * n as f64
    );
    ChainScene::parse(&text)
        .and_then(|s| s.prepare())
        .map(|p| p.chain(Elastic))
        .map_err(|e| e.to_string())
}

/// `model` after `eq` collisions under the earliest-event queue, clocks rebased.
fn equilibrated<M: Model>(model: M, eq: u64) -> M {
    let mut sim = Simulation::new(model, EarliestEventQueue::new(), (), 0.0);
    sim.run(Stop::Collisions(eq));
    sim.rebase();
    sim.model
}

/// Seconds for `k` collisions after `eq` untimed ones, in one simulation under `scheduler`
/// (its rebuilds at the start and at the origin move after the `eq` are not timed).
fn time<M: Model, S: Scheduler<M>>(model: M, scheduler: S, eq: u64, k: u64) -> Result<f64, String> {
    let mut sim = Simulation::new(model, scheduler, (), 0.0);
    collisions(&mut sim, eq)?;
    sim.rebase();
    collisions(&mut sim, k)
}

/// Runs `sim` for `k` collisions; the seconds they took. One function for the untimed and the
/// timed collisions, not inlined: the event loop is compiled once, as it was when only the
/// timed collisions ran here.
#[inline(never)]
fn collisions<M: Model, S: Scheduler<M>>(
    sim: &mut Simulation<M, S, ()>,
    k: u64,
) -> Result<f64, String> {
    let before = sim.counts().collisions();
    let t = Instant::now();
    let status = sim.run(Stop::Collisions(k));
    let seconds = t.elapsed().as_secs_f64();
    let done = sim.counts().collisions() - before;
    // A run that stopped early would report a rate for collisions it never did.
    if status != edmd_core::Status::Completed || done != k {
        return Err(format!(
            "benchmark run stopped early ({}) after {done} of {k} collisions",
            status.word(),
        ));
    }
    Ok(seconds)
}

/// Peak resident set size of this process, bytes (0 where `/proc` is missing).
fn peak_rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

/// How fast this machine is at the moment, in two numbers that do not depend on the engine:
/// a shared machine's speed changes by the hour and by the day (2.5–5× slower on some days of
/// this project), and a figure is only comparable with another taken at the same check.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct MachineCheck {
    /// Nanoseconds a step of a chain of dependent shift–xor–multiplies: the core's speed.
    pub chain_ns: f64,
    /// Nanoseconds a load of a walk through a random cycle over 64 MiB, each load waiting for
    /// the one before: the memory latency.
    pub memory_ns: f64,
}

impl MachineCheck {
    /// Takes the check (~1.5 s on a quiet machine).
    pub fn now() -> Self {
        const STEPS: u32 = 100_000_000;
        const LEN: usize = 1 << 24;
        const LOADS: u32 = 10_000_000;
        let t = Instant::now();
        let mut x = std::hint::black_box(1u64);
        for _ in 0..STEPS {
            // A shift, an xor and a multiply, each waiting for the one before (5 cycles a
            // step on current x86-64 cores); unlike a multiply-add chain, no compiler can
            // fold several steps into one.
            x = (x ^ (x >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        }
        std::hint::black_box(x);
        let chain_ns = t.elapsed().as_secs_f64() * 1e9 / f64::from(STEPS);
        // Sattolo's shuffle of the identity: one cycle through every entry, so the walk
        // never settles into a short loop that the cache would hold. (64 MiB is past the
        // last-level cache, and in huge pages where the kernel gives them, so the load is
        // the memory's latency, not the TLB's.)
        let mut next: Vec<u32> = (0..LEN as u32).collect();
        let mut rng = edmd_core::init::rng(1);
        for i in (1..LEN).rev() {
            next.swap(i, rng.random_range(0..i));
        }
        let t = Instant::now();
        let mut p = 0u32;
        for _ in 0..LOADS {
            p = next[p as usize];
        }
        std::hint::black_box(p);
        let memory_ns = t.elapsed().as_secs_f64() * 1e9 / f64::from(LOADS);
        Self {
            chain_ns,
            memory_ns,
        }
    }
}

impl std::fmt::Display for MachineCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:.2} ns a step of a dependent shift–xor–multiply chain, {:.0} ns a random load over 64 MiB",
            self.chain_ns, self.memory_ns
        )
    }
}

/// `cargo xtask bench --check`: prints the [`MachineCheck`] as JSON.
pub fn check() -> Result<bool, String> {
    let c = MachineCheck::now();
    println!("{}", serde_json::to_string(&c).map_err(|e| e.to_string())?);
    Ok(true)
}

/// What the machine was like around a run.
struct Conditions {
    /// Load averages before and after.
    load: [String; 2],
    /// Machine checks before and after.
    check: [MachineCheck; 2],
    /// Seconds the run took.
    elapsed: f64,
}

/// The 1, 5 and 15 minute load averages, as `/proc/loadavg` gives them.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn series(figures: &[Figure], system: &str, scheduler: &str, phi: f64) -> Vec<(f64, f64)> {
    figures
        .iter()
        .filter(|f| f.system == system && f.scheduler == scheduler && f.phi == phi)
        .map(|f| (f.n as f64, f.ns_per_collision))
        .collect()
}

/// Nanoseconds per collision against N, log–log: the queues at both densities, the all-pairs
/// scan, and reference slopes through the first points (N² for the scan, log N for the queue).
fn plot(figures: &[Figure]) -> Plot {
    let mut s = Vec::new();
    for sched in ONE_EVENT {
        for phi in [0.3, 0.6] {
            let pts = series(figures, "2d", sched, phi);
            if !pts.is_empty() {
                s.push(Series::new(
                    format!("{sched}, φ = {phi}"),
                    pts,
                    Style::LinePoints,
                ));
            }
        }
    }
    let scan = series(figures, "2d", "all-pairs", 0.6);
    if let Some(&(n0, y0)) = scan.first() {
        let hi = scan.last().map_or(n0, |p| p.0) * 2.0;
        let line = [n0, hi]
            .iter()
            .map(|&n| (n, y0 * (n / n0).powi(2)))
            .collect();
        s.push(Series::new("all-pairs, φ = 0.6", scan, Style::LinePoints));
        s.push(Series::new("∝ N²", line, Style::Dashed));
    }
    let q = series(figures, "2d", "queue", 0.6);
    if let (Some(&(n0, y0)), Some(&(n1, _))) = (q.first(), q.last()) {
        let line = [n0, n1]
            .iter()
            .map(|&n| (n, y0 * n.ln() / n0.ln()))
            .collect();
        s.push(Series::new("∝ log N", line, Style::Dashed));
    }
    Plot {
        title: "Hard discs, periodic box: cost per collision".into(),
        xlabel: "N".into(),
        ylabel: "ns per collision".into(),
        logx: true,
        logy: true,
        series: s,
    }
}

fn sci(x: f64) -> String {
    if x <= 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.log10().floor();
    format!("{:.2} × 10^{}", x / 10f64.powf(e), e as i32)
}

fn report(figures: &[Figure], quick: bool, conditions: &Conditions) -> String {
    let Conditions {
        load: [before, after],
        check: [check_before, check_after],
        elapsed,
    } = conditions;
    let mut md = String::new();
    let cmd = if quick {
        "cargo xtask bench --quick"
    } else {
        "cargo xtask bench"
    };
    let _ = writeln!(md, "# Performance\n");
    let _ = writeln!(
        md,
        "Generated by `{cmd}` ({elapsed:.0} s; load average {before} before, {after} after, on a \
         shared 2-core machine: wall-clock rates are lower bounds with ±20–40 % noise). \
         Single thread, release profile. Each figure is the fastest of {REPEATS} child processes, \
         run in rounds over all figures ({LARGE_REPEATS} at N = 10⁶, one for the all-pairs scan): the fluid is \
         built and equilibrated through the library, then a fixed number of collisions is timed; \
         bytes per particle are the child's peak RSS / N (everything: particles, cells, queue, \
         generator scratch, the binary).\n"
    );
    let _ = writeln!(
        md,
        "Machine check (`cargo xtask bench --check`; compare figures only between runs with \
         similar checks): {check_before} before, {check_after} after.\n"
    );
    let _ = writeln!(
        md,
        "2D: periodic box, discs of radius 1 on a hexagonal lattice at area fraction φ, \
         Maxwell–Boltzmann velocities (T = 1, seed 1), equilibrated 20 collisions per disc (3 at \
         N = 10⁶, 5 in `--quick`) in the same simulation as the timed collisions, under the \
         scheduler timed (the all-pairs scan: under the earliest-event queue; the sequences are \
         the same bit for bit, so is the state timed). `2d-shuffled`: the same fluid with its \
         discs listed in a seeded random order, as a long run leaves them, stored in cell order as \
         by default; `2d-shuffled-kept`: the same, renumbering off. 1D: elastic chain of rods \
         (radius 0.25, line fraction 0.25) between walls.\n"
    );
    let _ = writeln!(
        md,
        "| system | scheduler | N | φ | collisions timed | collisions / s | ns / collision | peak RSS / N (B) |"
    );
    let _ = writeln!(
        md,
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for f in figures {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.0} | {:.0} |",
            f.system,
            f.scheduler,
            f.n,
            f.phi,
            f.collisions,
            sci(f.collisions_per_second),
            f.ns_per_collision,
            f.bytes_per_particle
        );
    }
    let svg = if quick {
        "performance.svg"
    } else {
        "figures/performance.svg"
    };
    let _ = writeln!(md, "\n![ns per collision against N]({svg})\n");
    targets(&mut md, figures);
    md.push_str(NOTES);
    md
}

/// The best rate over the one-event-per-particle queues for one system, N and φ.
fn best(figures: &[Figure], system: &str, n: usize, phi: f64) -> Option<(f64, String)> {
    figures
        .iter()
        .filter(|f| f.system == system && f.n == n && f.phi == phi)
        .filter(|f| ONE_EVENT.contains(&f.scheduler.as_str()))
        .map(|f| (f.collisions_per_second, f.scheduler.clone()))
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// The issue's targets against this run's figures.
fn targets(md: &mut String, figures: &[Figure]) {
    let _ = writeln!(
        md,
        "## Targets
"
    );
    let _ = writeln!(md, "| target | this run | met |");
    let _ = writeln!(md, "| --- | --- | --- |");
    let rate = |label: &str, system: &str, n: usize, phi: f64, goal: f64, md: &mut String| {
        if let Some((r, s)) = best(figures, system, n, phi) {
            let met = if r >= goal { "yes" } else { "no" };
            let _ = writeln!(
                md,
                "| {label} ≥ {} /s | {} /s ({s}) | {met} |",
                sci(goal),
                sci(r)
            );
        }
    };
    rate("2D N = 10⁴, φ = 0.6", "2d", 10_000, 0.6, 3e6, md);
    rate("2D N = 10⁴, φ = 0.3", "2d", 10_000, 0.3, 1.5e6, md);
    rate("2D N = 10⁶, φ = 0.6", "2d", 1_000_000, 0.6, 1.5e6, md);
    rate("1D chain N = 10⁵", "1d", 100_000, 0.25, 2e7, md);
    // Each queue, and the default (`"auto"`: the calendar below `LADDER_FROM` discs, the
    // ladder from there).
    for s in ONE_EVENT.into_iter().chain(["auto"]) {
        let at = |n: usize| {
            let s = match s {
                "auto" if n >= edmd_core::ladder::LADDER_FROM => "ladder",
                "auto" => "calendar",
                s => s,
            };
            figures
                .iter()
                .find(|f| f.system == "2d" && f.scheduler == s && f.n == n && f.phi == 0.6)
                .map(|f| f.collisions_per_second)
        };
        let big = if at(1_000_000).is_some() {
            1_000_000
        } else {
            100_000
        };
        if let (Some(a), Some(b)) = (at(10_000), at(big)) {
            let met = if b >= 0.5 * a { "yes" } else { "no" };
            let _ = writeln!(
                md,
                "| rate at N = {big} ≥ ½ rate at 10⁴ (φ = 0.6, {s}) | ratio {:.2} | {met} |",
                b / a
            );
        }
    }
    let largest = figures
        .iter()
        .filter(|f| f.system == "2d" && ONE_EVENT.contains(&f.scheduler.as_str()))
        .map(|f| f.n)
        .max()
        .unwrap_or(0);
    let worst = figures
        .iter()
        .filter(|f| f.system == "2d" && f.n == largest)
        .filter(|f| ONE_EVENT.contains(&f.scheduler.as_str()))
        .map(|f| f.bytes_per_particle)
        .fold(0.0, f64::max);
    if largest > 0 {
        let met = if worst <= 200.0 { "yes" } else { "no" };
        let _ = writeln!(
            md,
            "| 2D ≤ 200 B per disc (peak RSS / N at N = {largest}) | {worst:.0} B | {met} |\n"
        );
    }
}

/// The prose half of the report: how to reproduce, what the profiles say, what is left.
const NOTES: &str = include_str!("bench_notes.md");

#[cfg(test)]
mod tests {
    use super::*;

    /// A page of figures says how fast the machine was when they were taken, before and after,
    /// so that pages from different days can be told apart.
    #[test]
    fn the_report_names_the_machine_check_before_and_after() {
        let check = |chain_ns, memory_ns| MachineCheck {
            chain_ns,
            memory_ns,
        };
        let conditions = Conditions {
            load: ["0.50 0.40 0.30".into(), "1.00 0.90 0.80".into()],
            check: [check(1.5, 95.0), check(2.25, 130.0)],
            elapsed: 12.0,
        };
        let md = report(&[], true, &conditions);
        let line = md
            .lines()
            .find(|l| l.starts_with("Machine check"))
            .expect("a machine-check line");
        let before = line.find("1.50 ns a step").expect("the check before");
        let after = line.find("2.25 ns a step").expect("the check after");
        assert!(before < after, "{line}");
        assert!(line.contains("95 ns a random load") && line.contains("130 ns a random load"));
        assert!(md.contains("0.50 0.40 0.30 before, 1.00 0.90 0.80 after"));
    }
}
