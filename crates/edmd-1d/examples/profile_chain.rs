//! A fixed workload for profilers: an elastic chain of N rods between walls, K collisions.
//! `cargo run --release -p edmd-1d --example profile_chain -- N K`

use edmd_1d::Scene;
use edmd_core::{CalendarQueue, EarliestEventQueue, Elastic, Scheduler, Simulation, Stop};

fn main() -> Result<(), edmd_core::EdmdError> {
    let mut args = std::env::args()
        .skip(1)
        .map(|a| a.parse::<u64>().unwrap_or(0));
    let n = args.next().filter(|&n| n > 0).unwrap_or(1000);
    let k = args.next().filter(|&k| k > 0).unwrap_or(1_000_000);
    let text = format!(
        r#"{{"dimension": 1, "box": {{"length": {l}}}, "radius": 0.25,
            "generate": {{"count": {n}, "positions": "random", "velocities": {{"maxwell": {{"temperature": 1.0}}}}}},
            "seed": 1, "stop": {{"collisions": 1}}}}"#,
        l = 2.0 * n as f64
    );
    let p = Scene::parse(&text)?.prepare()?;
    let calendar = std::env::var("EDMD_SCHEDULER").is_ok_and(|s| s == "calendar");
    if calendar {
        go(p.chain(Elastic), CalendarQueue::new(), n, k);
    } else {
        go(p.chain(Elastic), EarliestEventQueue::new(), n, k);
    }
    Ok(())
}

fn go<S: Scheduler<edmd_1d::Chain<Elastic>>>(chain: edmd_1d::Chain<Elastic>, s: S, n: u64, k: u64) {
    let mut sim = Simulation::new(chain, s, (), 0.0);
    sim.run(Stop::Collisions(n));
    let t = std::time::Instant::now();
    sim.run(Stop::Collisions(k));
    let secs = t.elapsed().as_secs_f64();
    println!(
        "N = {n} ({}): {k} collisions in {secs:.3} s = {:.3e} collisions/s",
        sim.scheduler.name(),
        k as f64 / secs
    );
}
