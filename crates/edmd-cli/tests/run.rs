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
    let s = self::summary(&summary);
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

/// Discs at rest under a collision stop with a thermo interval: no event will ever happen, and
/// the run once wrote thermo rows for ever (11 million in 20 s). It must end at once with status
/// `quiescent`, exit code 3 and its message. Waited for with a deadline, so that a regression
/// fails instead of hanging the suite.
#[test]
fn a_collision_stop_with_outputs_on_discs_at_rest_ends_quiescent_instead_of_running_for_ever() {
    let dir = folder_with(
        "rest",
        "rest.json",
        r#"{"dimension": 2, "box": {"x": "periodic", "y": "periodic"}, "radius": 1.0,
            "generate": {"count": 100, "area_fraction": 0.3, "positions": "hexagonal",
                         "velocities": {"maxwell": {"temperature": 0}}},
            "stop": {"collisions": 1000},
            "output": {"thermo": {"file": "thermo.csv", "every": 1.0}}}"#,
    );
    let s = stopped_early(&dir, "rest.json", "quiescent", "no event is left", 60);
    assert_eq!(s["pair_collisions"], 0);
    // The header and the one interval it took to find out.
    let rows = std::fs::read_to_string(dir.join("thermo.csv")).unwrap();
    assert_eq!(rows.lines().count(), 2, "{rows}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn discs_whose_collisions_have_all_but_stopped_end_stalled_instead_of_crossing_cells_for_ever() {
    // Two discs closing at 10⁻⁹ meet at t = 3·10⁹, some 10⁹ cell crossings away. Three discs
    // cooling at e = 0.9 came to this (their round-off momentum drifting them across cells
    // while their relative speeds fell): a collision stop of 20 000 never ended, and after
    // 1 000 collisions the loop stopped looking at interrupts (it looked every 2¹⁶
    // collisions, not events).
    let dir = folder_with("stall", "stall.json", STALLING);
    let s = stopped_early(&dir, "stall.json", "stalled", "cell crossings", 120);
    assert_eq!(s["pair_collisions"], 0);
    let limit = edmd_core::Limits::default().max_quiet_events;
    assert_eq!(s["crossings"], limit);
    // The discs crossed cells all the way: the run stopped where the limit says, not earlier.
    assert!(s["time"].as_f64().unwrap() > 1e6);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two discs closing at 10⁻⁹: they meet some 10⁹ cell crossings away, so a run stalls.
const STALLING: &str = r#"{"dimension": 2,
    "box": {"size": [20, 20], "x": "periodic", "y": "periodic"},
    "radius": 1.0, "positions": [[5, 5], [5, 10]], "velocities": [[1, 0], [1, -1e-9]],
    "stop": {"collisions": 1}}"#;

/// The stall guard's count is part of a restart's state: continued from half-way, a stalling
/// run stalls at the same event as the run itself (before, the continuation crossed a whole
/// limit's worth of cells again).
#[test]
fn a_restart_of_a_stalling_run_stalls_where_the_run_itself_does() {
    let dir = folder_with("stall-restart", "stall.json", STALLING);
    let whole = stopped_early(&dir, "stall.json", "stalled", "cell crossings", 120);
    let half_way = (whole["time"].as_f64().unwrap() / 2.0).to_string();
    let args = [
        "run",
        "stall.json",
        "--until",
        &half_way,
        "--restart",
        "half.json",
    ];
    let (code, stderr) = run_within(&dir, &args, 120);
    assert_eq!(code, Some(0), "{stderr}");
    let quiet = summary(&dir.join("half.json"))["restart"]["quiet_events"]
        .as_u64()
        .unwrap();
    let limit = edmd_core::Limits::default().max_quiet_events;
    assert!(quiet > limit / 4 && quiet < limit, "{quiet}");
    let rest = stopped_early(&dir, "half.json", "stalled", "cell crossings", 120);
    assert_eq!(rest["time"], whole["time"]);
    assert_eq!(rest["crossings"].as_u64().unwrap() + quiet, limit);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A fresh folder `edmd-NAME-PID` in the temporary directory holding `scene` as `file`.
fn folder_with(name: &str, file: &str, scene: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("edmd-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(file), scene).unwrap();
    dir
}

fn summary(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Runs `scene` in `dir` (within `secs` seconds), which must stop early (exit code 3) with
/// status `status`, saying `words` on stderr; its summary.
fn stopped_early(
    dir: &std::path::Path,
    scene: &str,
    status: &str,
    words: &str,
    secs: u64,
) -> serde_json::Value {
    let (code, stderr) = run_within(dir, &["run", scene, "--summary", "s.json"], secs);
    assert_eq!(code, Some(3), "{stderr}");
    assert!(stderr.contains(words), "{stderr}");
    let s = summary(&dir.join("s.json"));
    assert_eq!(s["status"], status);
    s
}

/// Runs `edmd ARGS` in `dir`, killing it and failing if it is not done within `secs` seconds
/// (for runs that must end at once and would otherwise hang the suite); its exit code and
/// stderr.
fn run_within(dir: &std::path::Path, args: &[&str], secs: u64) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_edmd"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if std::time::Instant::now() > deadline {
            child.kill().unwrap();
            panic!("`edmd {}` still running after {secs} s", args.join(" "));
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    (status.code(), stderr)
}

/// A summary or restart file in a folder that is not there is an error before the run (exit
/// code 1, naming the path), not after it: the run below would take hours.
#[test]
fn an_output_written_at_the_end_into_a_missing_folder_fails_before_the_run() {
    let dir = folder_with(
        "nofolder",
        "long.json",
        r#"{"dimension": 1, "box": {"length": 2000.0}, "radius": 0.25,
            "generate": {"count": 1000, "positions": "random",
                         "velocities": {"maxwell": {"temperature": 1}}},
            "stop": {"collisions": 1e12}, "seed": 1}"#,
    );
    for flag in ["--summary", "--restart"] {
        let (code, stderr) = run_within(&dir, &["run", "long.json", flag, "missing/out.json"], 60);
        assert_eq!(code, Some(1), "{flag}: {stderr}");
        assert!(stderr.contains("missing/out.json"), "{flag}: {stderr}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An option given twice is refused (exit code 2, naming it): the last of two `--summary`
/// files used to win without a word.
#[test]
fn an_option_given_twice_is_a_usage_error() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/chain-box.json");
    for (args, flag) in [
        (["--summary", "a.json", "--summary", "b.json"], "--summary"),
        (["--until", "5", "--until", "6"], "--until"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_edmd"))
            .args(["run", scene, "-q"])
            .args(args)
            .current_dir(std::env::temp_dir())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(&format!("{flag} is given twice")), "{err}");
    }
}
