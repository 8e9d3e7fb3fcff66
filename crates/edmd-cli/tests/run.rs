//! `edmd run` end to end: the summary and collision log files.
#![allow(clippy::unwrap_used)] // tests fail loudly by design

use std::process::Command;

#[test]
fn run_writes_the_summary_and_the_collision_log_atomically() {
    let dir = std::env::temp_dir().join(format!("edmd-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/chain-wall.json");
    let summary = dir.join("s.json");
    let events = dir.join("e.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_edmd"))
        .args(["run", scene, "--summary"])
        .arg(&summary)
        .arg("--events")
        .arg(&events)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    for key in [
        "time",
        "events",
        "pair_collisions",
        "wall_collisions",
        "kinetic_energy_initial",
        "kinetic_energy_final",
        "positions",
        "velocities",
        "status",
        "wall_seconds",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(s["status"], "completed");
    let n_pair = s["pair_collisions"].as_u64().unwrap();
    let n_wall = s["wall_collisions"].as_u64().unwrap();
    let csv = std::fs::read_to_string(&events).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("time,kind,i,j"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as u64, n_pair + n_wall);
    assert_eq!(
        rows.iter().filter(|r| r.contains(",wall,")).count() as u64,
        n_wall
    );
    assert!(rows.iter().any(|r| r.ends_with(",wall,0,left")));
    // Times never decrease.
    let times: Vec<f64> = rows
        .iter()
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]));
    // No temporary files left behind.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
