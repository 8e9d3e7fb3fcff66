//! Outputs end to end: restarts that continue bit for bit, SIGINT checkpoints, trajectories
//! read back by ASE and the `gsd` package, pictures and the HTML viewer.

#![allow(clippy::unwrap_used, missing_docs)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("edmd-out-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn edmd(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_edmd"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

/// `edmd ARGS` started in `cwd`, its output piped.
fn spawn(args: &[&str], cwd: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_edmd"))
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// Sends SIGINT to `child`.
fn interrupt(child: &std::process::Child) {
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn repo(rel: &str) -> String {
    format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// An inelastic chain in a box with the TC model: the restart must carry the rule's history.
const TC_SCENE: &str = r#"{
  "dimension": 1,
  "box": {"length": 12.0},
  "radius": 0.25,
  "restitution": 0.98,
  "wall_restitution": 1.0,
  "collapse": {"model": "tc", "tc": 0.3},
  "generate": {"count": 20, "positions": "random",
               "velocities": {"maxwell": {"temperature": 1.0}}},
  "seed": 7,
  "stop": {"time": 40.0}
}"#;

/// Inelastic discs with the TC model in a box periodic along x and walled along y: the
/// restart must carry clocks, cells, wraps and the rule's history.
const TC_SCENE_2D: &str = r#"{
  "dimension": 2,
  "box": {"size": [14.0, 12.0], "x": "periodic", "y": "walls"},
  "radius": 0.5,
  "restitution": 0.95,
  "wall_restitution": 0.9,
  "collapse": {"model": "tc", "tc": 0.05},
  "generate": {"count": 60, "positions": "random",
               "velocities": {"maxwell": {"temperature": 1.0}}},
  "seed": 11,
  "stop": {"time": 40.0}
}"#;

/// The state part of a restart file (everything but the stop and outputs).
fn state(v: &Value) -> Value {
    serde_json::json!({
        "positions": v["positions"], "velocities": v["velocities"],
        "time": v["time"], "restart": {
            "origin": v["restart"]["origin"], "now": v["restart"]["now"],
            "events_since_rebase": v["restart"]["events_since_rebase"],
            "clocks": v["restart"]["clocks"], "history": v["restart"]["history"]}
    })
}

#[test]
fn a_restart_continues_the_run_bit_for_bit() {
    for scheduler in ["queue", "heap", "calendar", "ladder", "auto", "all-pairs"] {
        restart_with("1d", TC_SCENE, scheduler, true);
    }
}

/// An elastic ring drifting at ~8 a unit time: at the restart the beads are stored unwrapped
/// from the first, which has gone round the ring sixteen times (x ≈ 135 on a ring of 8); the
/// restart's check must take that as the same ring (it once did not).
#[test]
fn a_ring_restart_continues_the_run_bit_for_bit() {
    let ring = r#"{
      "dimension": 1,
      "box": {"length": 8.0, "periodic": true},
      "radius": 0.25,
      "positions": [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5],
      "velocities": [11.25, 1.5, 8.25, 5.25, 14.25, 3.0, 12.0, 6.75],
      "stop": {"time": 40.0}
    }"#;
    for scheduler in ["queue", "calendar", "all-pairs"] {
        restart_with("ring", ring, scheduler, false);
    }
}

#[test]
fn a_two_dimensional_restart_continues_the_run_bit_for_bit() {
    for scheduler in ["queue", "heap", "calendar", "ladder", "auto", "all-pairs"] {
        restart_with("2d", TC_SCENE_2D, scheduler, true);
    }
}

/// From 2·10⁴ discs up an elastic model stores its discs in cell order whenever a simulation
/// takes it, so the continued run stores them differently from the uninterrupted one (whose
/// order dates from its start): the events (by id) and the state must still match to the bit.
#[test]
fn a_restart_of_a_gas_stored_in_cell_order_continues_bit_for_bit() {
    let mut scene: Value = serde_json::from_str(TC_SCENE_2D).unwrap();
    let s = scene.as_object_mut().unwrap();
    for inelastic in ["restitution", "wall_restitution", "collapse"] {
        s.remove(inelastic);
    }
    scene["box"]["size"] = serde_json::json!([280.0, 280.0]);
    scene["generate"]["count"] = 20_000.into();
    scene["generate"]["velocities"]["maxwell"]["temperature"] = 0.0004.into();
    restart_with("2d-cell-order", &scene.to_string(), "calendar", false);
}

/// Runs `text` in one go and in two parts through a restart file, in a folder of its own named
/// by `tag` and `scheduler` (tests run in parallel: two scenes once shared a folder, as the 2D
/// scene written compactly was taken for a 1D one, and one test read the other's files).
fn restart_with(tag: &str, text: &str, scheduler: &str, frames: bool) {
    let d = dir(&format!("restart-{tag}-{scheduler}"));
    let mut scene: Value = serde_json::from_str(text).unwrap();
    scene["scheduler"] = scheduler.into();
    std::fs::write(d.join("tc.json"), scene.to_string()).unwrap();
    // A: in one go, with a trajectory (frames must not change the events).
    let mut a = vec![
        "run",
        "tc.json",
        "-q",
        "--events",
        "a.csv",
        "--restart",
        "a-end.json",
    ];
    if frames {
        a.extend(["--xyz", "a.xyz", "--every", "0.5"]);
    }
    ok(&edmd(&a, &d));
    // B: to t = 17.3 (not a frame time), restart file, then continue from it.
    ok(&edmd(
        &[
            "run",
            "tc.json",
            "-q",
            "--until",
            "17.3",
            "--events",
            "b1.csv",
            "--restart",
            "b-mid.json",
        ],
        &d,
    ));
    let mid = json(&d.join("b-mid.json"));
    assert_eq!(
        mid["stop"]["time"], 40.0,
        "the restart keeps the scene's stop"
    );
    if text.contains("\"tc\"") {
        assert!(mid["restart"]["history"]
            .as_array()
            .unwrap()
            .iter()
            .any(Value::is_number));
    }
    assert!(mid.get("generate").is_none());
    ok(&edmd(
        &[
            "run",
            "b-mid.json",
            "-q",
            "--events",
            "b2.csv",
            "--restart",
            "b-end.json",
        ],
        &d,
    ));
    let a = std::fs::read_to_string(d.join("a.csv")).unwrap();
    let b1 = std::fs::read_to_string(d.join("b1.csv")).unwrap();
    let b2 = std::fs::read_to_string(d.join("b2.csv")).unwrap();
    let joined: Vec<&str> = b1.lines().chain(b2.lines().skip(1)).collect();
    let whole: Vec<&str> = a.lines().collect();
    assert!(
        whole.len() > 1000,
        "too few collisions to mean anything: {}",
        whole.len()
    );
    assert!(b1.lines().count() > 100 && b2.lines().count() > 100);
    assert_eq!(joined.len(), whole.len());
    for (k, (x, y)) in whole.iter().zip(&joined).enumerate() {
        assert_eq!(x, y, "event {k} differs");
    }
    let ea = json(&d.join("a-end.json"));
    let eb = json(&d.join("b-end.json"));
    assert_eq!(state(&ea), state(&eb));
    assert_eq!(ea["time"], 40.0);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_restart_across_moves_of_the_time_origin_is_bit_identical() {
    // 2^20 events between moves of the origin: run A passes two, and B's restart lies
    // between them, so origin parts and the rebase phase must both be restored.
    let d = dir("rebase");
    let scene = r#"{"dimension": 1, "box": {"length": 11.0}, "generate": {"count": 10,
      "positions": {"chain": {"first": 1.0, "gap": 1.0}},
      "velocities": {"maxwell": {"temperature": 1.0}}}, "seed": 2026,
      "stop": {"time": 440000.0}}"#;
    std::fs::write(d.join("s.json"), scene).unwrap();
    ok(&edmd(
        &[
            "run",
            "s.json",
            "-q",
            "--restart",
            "a.json",
            "--summary",
            "a-sum.json",
        ],
        &d,
    ));
    ok(&edmd(
        &[
            "run",
            "s.json",
            "-q",
            "--until",
            "250000",
            "--restart",
            "mid.json",
        ],
        &d,
    ));
    let mid = json(&d.join("mid.json"));
    assert_ne!(
        mid["restart"]["origin"][0], 0.0,
        "no move of the origin before the restart"
    );
    ok(&edmd(
        &[
            "run",
            "mid.json",
            "-q",
            "--restart",
            "b.json",
            "--summary",
            "b-sum.json",
        ],
        &d,
    ));
    let (a, b) = (json(&d.join("a.json")), json(&d.join("b.json")));
    assert!(
        a["restart"]["origin"][0].as_f64().unwrap() > mid["restart"]["origin"][0].as_f64().unwrap()
    );
    assert_eq!(state(&a), state(&b));
    let (sa, sb) = (json(&d.join("a-sum.json")), json(&d.join("b-sum.json")));
    assert_eq!(sa["positions"], sb["positions"]);
    let total =
        |s: &Value| s["pair_collisions"].as_u64().unwrap() + s["wall_collisions"].as_u64().unwrap();
    assert_eq!(
        total(&sa),
        mid["restart"]["collisions"].as_u64().unwrap() + total(&sb)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_collisions_stop_continues_with_the_collisions_left() {
    let d = dir("collisions");
    let box_scene = repo("scenes/chain-box.json");
    ok(&edmd(&["run", &box_scene, "-q", "--summary", "a.json"], &d));
    ok(&edmd(
        &[
            "run",
            &box_scene,
            "-q",
            "--until",
            "5000",
            "--restart",
            "mid.json",
        ],
        &d,
    ));
    let mid = json(&d.join("mid.json"));
    let left = mid["stop"]["collisions"].as_u64().unwrap();
    assert_eq!(
        left + mid["restart"]["collisions"].as_u64().unwrap(),
        100_000
    );
    ok(&edmd(&["run", "mid.json", "-q", "--summary", "b.json"], &d));
    let (a, b) = (json(&d.join("a.json")), json(&d.join("b.json")));
    assert_eq!(a["time"], b["time"]);
    assert_eq!(a["positions"], b["positions"]);
    assert_eq!(a["velocities"], b["velocities"]);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A restart file edited by hand is judged where its beads are at the restart time: a clock
/// after that time, or clocks that put beads through each other there, are errors naming them
/// (the 1D loader once ran such files as they were).
#[test]
fn a_restart_with_clocks_that_contradict_it_is_rejected() {
    let d = dir("tampered");
    let box_scene = repo("scenes/chain-box.json");
    let args = [
        "run",
        &box_scene,
        "-q",
        "--until",
        "50",
        "--restart",
        "mid.json",
    ];
    ok(&edmd(&args, &d));
    let mid = json(&d.join("mid.json"));
    ok(&edmd(&["run", "mid.json", "-q", "--until", "60"], &d));
    let now = mid["restart"]["now"].as_f64().unwrap();
    let edited = |k: usize, clock: f64, words: &[&str]| {
        let mut m = mid.clone();
        m["restart"]["clocks"][k] = clock.into();
        std::fs::write(d.join("bad.json"), m.to_string()).unwrap();
        let out = edmd(&["run", "bad.json", "-q", "--until", "60"], &d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "clock {clock}: {err}");
        for w in words {
            assert!(err.contains(w), "clock {clock}: `{w}` missing from {err}");
        }
    };
    edited(
        0,
        now + 1.0,
        &["restart.clocks[0]", "lies after the restart time"],
    );
    // Bead 0 wound back by 10⁶: at the restart time it is far beyond its neighbours.
    edited(
        0,
        now - 1e6,
        &[
            "at the restart time",
            "restart.clocks",
            "bead 1",
            "positions must increase",
        ],
    );
    // An origin that contradicts the scene's `time` (found by mutating restart files: an
    // origin of −10³⁰⁰ under `"time": 20` ran from −10³⁰⁰ towards the stop, for ever).
    let mut m = mid.clone();
    m["restart"]["origin"][0] = (-1e300).into();
    std::fs::write(d.join("bad.json"), m.to_string()).unwrap();
    let out = edmd(&["run", "bad.json", "-q"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("restart") && err.contains("the block puts the state at t = -1e300"),
        "{err}"
    );
    assert!(err.contains("must agree"), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn sigint_during_a_long_set_up_exits_at_once() {
    // Random insertion of 10⁵ discs at φ = 0.5 takes seconds (at 0.55 two minutes, to end in
    // an error); the flag a signal sets is looked at only once the loop runs, and there is
    // nothing to save before it.
    let d = dir("sigint-setup");
    let scene = r#"{"dimension": 2, "box": {"x": "periodic", "y": "periodic"}, "radius": 1.0,
      "generate": {"count": 100000, "area_fraction": 0.5, "positions": "random",
      "velocities": {"maxwell": {"temperature": 1}}}, "seed": 1, "stop": {"collisions": 1e6}}"#;
    std::fs::write(d.join("slow.json"), scene).unwrap();
    let args = [
        "run",
        "slow.json",
        "--summary",
        "sum.json",
        "--xyz",
        "t.xyz",
        "--every",
        "1",
    ];
    let child = spawn(&args, &d);
    std::thread::sleep(std::time::Duration::from_millis(500));
    interrupt(&child);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("during the set-up"), "{err}");
    // Nothing written, and the trajectory's temporary file removed.
    let left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left, ["slow.json"], "{left:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn sigint_writes_a_checkpoint_and_the_outputs_so_far() {
    let d = dir("sigint");
    let scene = r#"{"dimension": 1, "box": {"length": 1000.0}, "radius": 0.1,
      "generate": {"count": 2000, "positions": "random",
      "velocities": {"maxwell": {"temperature": 1.0}}}, "seed": 3,
      "stop": {"time": 1e9}}"#;
    std::fs::write(d.join("long.json"), scene).unwrap();
    let child = spawn(
        &[
            "run",
            "long.json",
            "--xyz",
            "t.xyz",
            "--every",
            "1",
            "--thermo",
            "th.csv",
            "--summary",
            "sum.json",
        ],
        &d,
    );
    // Wait until the run is under way (its temporary trajectory has frames), then interrupt.
    let started = std::time::Instant::now();
    loop {
        let busy = std::fs::read_dir(&d).unwrap().flatten().any(|e| {
            e.file_name().to_string_lossy().ends_with(".tmp")
                && e.metadata().map(|m| m.len() > 200_000).unwrap_or(false)
        });
        if busy {
            break;
        }
        assert!(
            started.elapsed().as_secs() < 60,
            "the run never started writing"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // Twice, as `timeout` does (to the process and to its group): the run still stops once,
    // writing everything.
    interrupt(&child);
    interrupt(&child);
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let sum = json(&d.join("sum.json"));
    assert_eq!(sum["status"], "interrupted");
    let t = sum["time"].as_f64().unwrap();
    assert!(t > 0.0 && t < 1e9);
    let ck = json(&d.join("long.checkpoint.json"));
    assert_eq!(ck["time"].as_f64().unwrap(), t);
    let xyz = std::fs::read_to_string(d.join("t.xyz")).unwrap();
    let frames = xyz.lines().filter(|l| l.starts_with("Lattice=")).count();
    assert!(frames >= 2, "{frames} frames");
    // Every frame is complete: 2 header lines + 2000 particles.
    assert_eq!(xyz.lines().count(), frames * 2002);
    let rows = std::fs::read_to_string(d.join("th.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(rows + 1 >= frames, "{rows} thermo rows for {frames} frames");
    // No temporary file is left behind, and the checkpoint continues.
    let tmp: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(tmp.is_empty(), "{tmp:?}");
    let until = format!("{}", t + 0.5);
    ok(&edmd(
        &["run", "long.checkpoint.json", "-q", "--until", &until],
        &d,
    ));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Runs `script` with python3 after making sure `modules` are installed (pip). Returns false,
/// with the reason printed, where python3 or PyPI is not reachable.
fn python(script: &str, modules: &[&str], cwd: &Path) -> bool {
    if Command::new("python3").arg("--version").output().is_err() {
        println!("SKIPPED: no python3 on this machine");
        return false;
    }
    for m in modules {
        let have = Command::new("python3")
            .args(["-c", &format!("import {m}")])
            .output();
        if have.map(|o| o.status.success()).unwrap_or(false) {
            continue;
        }
        let pip = Command::new("python3")
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                m,
            ])
            .output();
        match pip {
            Ok(o) if o.status.success() => {}
            Ok(o) => {
                println!(
                    "SKIPPED: cannot install {m} from PyPI: {}",
                    String::from_utf8_lossy(&o.stderr)
                        .lines()
                        .last()
                        .unwrap_or("")
                );
                return false;
            }
            Err(e) => {
                println!("SKIPPED: cannot run pip: {e}");
                return false;
            }
        }
    }
    let out = Command::new("python3")
        .args(["-c", script])
        .current_dir(cwd)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{}", String::from_utf8_lossy(&out.stdout));
    true
}

#[test]
fn trajectories_read_back_in_ase_and_gsd() {
    let d = dir("ase");
    ok(&edmd(
        &[
            "run",
            &repo("scenes/chain-box.json"),
            "-q",
            "--until",
            "20",
            "--xyz",
            "t.xyz",
            "--gsd",
            "t.gsd",
            "--every",
            "0.25",
            "--summary",
            "s.json",
        ],
        &d,
    ));
    let s = json(&d.join("s.json"));
    let last: Vec<f64> = s["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    std::fs::write(d.join("last.json"), serde_json::to_string(&last).unwrap()).unwrap();
    // Our own reader of the GSD (through edmd view) sees the same number of frames.
    ok(&edmd(&["view", "t.gsd", "-o", "g.html"], &d));
    let html = std::fs::read_to_string(d.join("g.html")).unwrap();
    assert_eq!(html.matches("\"t\":").count(), 81);
    let script = r#"
import json, numpy as np, ase.io
frames = ase.io.read("t.xyz", index=":")
assert len(frames) == 81, len(frames)
a = frames[-1]
assert abs(a.info["Time"] - 20.0) < 1e-12, a.info
assert np.allclose(a.cell.lengths(), [11.0, 1.0, 1.0])
assert list(a.pbc) == [False, False, False]
last = np.array(json.load(open("last.json")))
assert np.array_equal(a.positions[:, 0], last), (a.positions[:, 0], last)
assert np.all(a.positions[:, 1:] == 0.0)
v = a.arrays.get("velo")
if v is None:
    v = a.get_velocities()
assert v.shape == (10, 3) and np.any(v[:, 0] != 0) and np.all(v[:, 1:] == 0)
assert "radius" in a.arrays
ke = [0.5 * (f.arrays["velo"] if "velo" in f.arrays else f.get_velocities())[:, 0].__pow__(2).sum() for f in frames]
assert np.allclose(ke, ke[0]), "elastic: kinetic energy is conserved in every frame"
print("ase ok", len(frames))
try:
    import gsd.hoomd
except ImportError:
    print("SKIPPED gsd part: gsd not installed")
    raise SystemExit(0)
with gsd.hoomd.open("t.gsd") as t:
    assert len(t) == 81, len(t)
    f = t[-1]
    assert f.particles.N == 10
    assert f.configuration.dimensions == 2
    assert np.allclose(f.configuration.box[:2], [11.0, 1.0])
    x = f.particles.position[:, 0] + 11.0 / 2
    assert np.allclose(x, last, atol=1e-5), (x, last)
    assert abs(f.log["edmd/time"][0] - 20.0) < 1e-12
    print("gsd ok", len(t))
"#;
    if python(script, &["numpy", "ase"], &d) {
        // The gsd package is optional (it needs a wheel for this Python).
        python(script, &["gsd"], &d);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn thermo_log_has_one_row_per_interval_and_pressure_on_closed_boxes() {
    let d = dir("thermo");
    ok(&edmd(
        &[
            "run",
            &repo("scenes/chain-box.json"),
            "-q",
            "--until",
            "100",
            "--thermo",
            "th.csv",
            "--thermo-every",
            "10",
            "--summary",
            "s.json",
        ],
        &d,
    ));
    let csv = std::fs::read_to_string(d.join("th.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("time,kinetic_energy,temperature,pressure,pair_collisions,wall_collisions,events_per_second")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 10);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], 10.0 * (k + 1) as f64);
        assert!(
            (r[1] - 5.0).abs() < 1e-9 && (r[2] - 1.0).abs() < 1e-9,
            "{r:?}"
        );
        assert!(r[3] > 0.0);
    }
    let s = json(&d.join("s.json"));
    let pair: f64 = rows.iter().map(|r| r[4]).sum();
    let wall: f64 = rows.iter().map(|r| r[5]).sum();
    assert_eq!(pair as u64, s["pair_collisions"].as_u64().unwrap());
    assert_eq!(wall as u64, s["wall_collisions"].as_u64().unwrap());
    // The mean of the interval pressures is the run's pressure (equal intervals).
    let p = rows.iter().map(|r| r[3]).sum::<f64>() / rows.len() as f64;
    assert!((p - s["pressure"].as_f64().unwrap()).abs() < 1e-9 * p);
    // The event loop's time on outputs is reported, and is part of the run's wall time.
    let (out, wall) = (
        s["output_seconds"].as_f64().unwrap(),
        s["wall_seconds"].as_f64().unwrap(),
    );
    assert!(out > 0.0 && out <= wall, "output {out} s of {wall} s");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn output_key_in_the_scene_and_bad_output_settings() {
    let d = dir("key");
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(repo("scenes/chain-box.json")).unwrap())
            .unwrap();
    v["stop"] = serde_json::json!({"time": 3.0});
    v["output"] = serde_json::json!({"trajectory": {"file": "k.xyz", "every": 1.0},
                                     "thermo": {"file": "k.csv", "every": 1.0}});
    std::fs::write(d.join("k.json"), v.to_string()).unwrap();
    ok(&edmd(&["run", "k.json", "-q"], &d));
    let xyz = std::fs::read_to_string(d.join("k.xyz")).unwrap();
    assert_eq!(xyz.matches("Lattice=").count(), 4); // t = 0, 1, 2, 3
    v["output"] = serde_json::json!({"trajectory": {"file": "k.xyz", "evry": 1.0}});
    std::fs::write(d.join("bad.json"), v.to_string()).unwrap();
    let out = edmd(&["run", "bad.json"], &d);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("evry"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    v["output"] = serde_json::json!({"trajectory": {"file": "k.dat", "every": 1.0}});
    std::fs::write(d.join("bad2.json"), v.to_string()).unwrap();
    let out = edmd(&["run", "bad2.json"], &d);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains(".xyz or .gsd"));
    let out = edmd(&["run", "k.json", "--xyz", "x.xyz"], &d);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--every"));
    let out = edmd(&["run", "k.json", "--xyz", "x.xyz", "--every", "-1"], &d);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Output settings a run cannot keep are refused before it, with nothing left behind (found by
/// mutating the `output` key): an empty file name wrote `..PID.tmp` and left it there when the
/// rename failed; thermo rows every 10⁻⁹ over 30 time units (3·10¹⁰ rows) ran for ever; frames
/// every 5·10⁻³²⁴ are below the resolution of the times.
#[test]
fn output_files_without_a_name_and_intervals_a_run_cannot_keep_are_refused() {
    let d = dir("unkeepable");
    std::fs::copy(repo("scenes/chain-box.json"), d.join("box.json")).unwrap();
    let refused = |args: &[&str], code: i32, words: &[&str]| {
        let out = edmd(args, &d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        for w in words {
            assert!(err.contains(w), "{args:?}: `{w}` missing from {err}");
        }
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|f| f != "box.json")
            .collect();
        assert!(left.is_empty(), "{args:?} left {left:?}");
    };
    refused(
        &["run", "box.json", "-q", "--events", ""],
        1,
        &["``", "names no file"],
    );
    refused(
        &[
            "run",
            "box.json",
            "-q",
            "--thermo",
            "..",
            "--thermo-every",
            "1",
        ],
        1,
        &["names no file"],
    );
    let until = ["run", "box.json", "-q", "--until", "30"];
    refused(
        &[&until[..], &["--thermo", "t.csv", "--thermo-every", "1e-9"]].concat(),
        2,
        &["thermo rows every 1e-9", "3.000e10", "more than 10⁹"],
    );
    refused(
        &[&until[..], &["--xyz", "t.xyz", "--every", "5e-324"]].concat(),
        2,
        &["trajectory frames every 5e-324", "below the resolution"],
    );
    // At 10⁻⁶ over the same 30 time units (3·10⁷ rows) the interval is kept.
    let out = edmd(
        &[
            "run",
            "box.json",
            "-q",
            "--until",
            "0.001",
            "--thermo",
            "t.csv",
            "--thermo-every",
            "1e-6",
        ],
        &d,
    );
    ok(&out);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Two outputs naming one file lost one of them (the collision log under the summary, or both
/// trajectories and the thermo log through one temporary file, with a confusing error after
/// the run), and a summary named as the scene replaced the scene: each is refused before the
/// run (exit code 2), while a restart over the scene (a run in steps) and any number of
/// outputs to /dev/null stay allowed.
#[test]
fn outputs_naming_one_file_or_the_scene_are_refused_before_the_run() {
    let d = dir("distinct");
    std::fs::copy(repo("scenes/chain-box.json"), d.join("box.json")).unwrap();
    for (args, words) in [
        (
            vec!["--summary", "out.x", "--events", "out.x"],
            "the summary and the collision log are both out.x",
        ),
        (
            vec!["--xyz", "t.xyz", "--every", "100", "--thermo", "t.xyz"],
            "a trajectory and the thermo log are both t.xyz",
        ),
        (
            vec!["--summary", "./box.json"],
            "the summary would overwrite the scene",
        ),
        (
            vec!["--summary", "s.json", "--restart", "s.json"],
            "the summary and the restart file are both s.json",
        ),
        (
            vec!["--thermo", "box.checkpoint.json", "--thermo-every", "100"],
            "the thermo log and the checkpoint are both",
        ),
    ] {
        let mut all = vec!["run", "box.json", "-q"];
        all.extend(&args);
        let out = edmd(&all, &d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(words), "{args:?}: {err}");
    }
    // Nothing was written, and the scene is still the scene.
    for f in ["out.x", "t.xyz", "s.json", "box.checkpoint.json"] {
        assert!(!d.join(f).exists(), "{f}");
    }
    assert_eq!(
        json(&d.join("box.json")),
        json(Path::new(&repo("scenes/chain-box.json")))
    );
    let steps = [
        "run",
        "box.json",
        "-q",
        "--until",
        "10",
        "--restart",
        "box.json",
    ];
    ok(&edmd(&steps, &d));
    assert!(json(&d.join("box.json")).get("restart").is_some());
    let null = ["--summary", "/dev/null", "--events", "/dev/null"];
    ok(&edmd(
        &[&["run", "box.json", "-q"][..], &null[..]].concat(),
        &d,
    ));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn render_draws_pngs_svgs_space_time_and_gifs_of_1d_scenes() {
    let d = dir("render");
    let wall = repo("scenes/chain-wall.json");
    ok(&edmd(&["render", &wall, "--at", "2", "-o", "a.png"], &d));
    ok(&edmd(&["render", &wall, "-o", "a.svg"], &d));
    ok(&edmd(&["render", &wall, "--spacetime", "-o", "st.svg"], &d));
    ok(&edmd(
        &["render", &wall, "--spacetime", "--to", "12", "-o", "st.png"],
        &d,
    ));
    ok(&edmd(
        &[
            "render",
            &wall,
            "--animate",
            "a.gif",
            "--to",
            "5",
            "--frames",
            "12",
        ],
        &d,
    ));
    assert!(std::fs::read(d.join("a.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    assert!(std::fs::read(d.join("st.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    let gif = std::fs::read(d.join("a.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
    // Twelve image descriptors (0x2C after a graphic control extension).
    assert_eq!(gif.windows(2).filter(|w| w == &[0x00, 0x2C]).count(), 12);
    let svg = std::fs::read_to_string(d.join("a.svg")).unwrap();
    assert_eq!(svg.matches("<circle").count(), 10);
    let st = std::fs::read_to_string(d.join("st.svg")).unwrap();
    assert_eq!(st.matches("<path").count(), 10);
    let out = edmd(&["render", &wall, "-o", "a.jpg"], &d);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&d).unwrap();
}

/// A picture of a run that stops before the times asked for is drawn up to there and the
/// command exits 3, as `run` does; before, the space-time diagram, the animation and the page
/// came out short with exit code 0, and a picture past the end was reported as bad input (2).
#[test]
fn pictures_of_a_run_that_stops_early_are_drawn_up_to_there_and_exit_3() {
    let d = dir("stopped");
    // The restitution study's column without regularisation collapses at t ≈ 37.
    let column = r#"{"dimension": 1, "box": {"length": 60.0, "left": "wall", "right": "open"},
        "radius": 0.0, "restitution": 0.9, "wall_restitution": 1.0,
        "generate": {"count": 50, "positions": {"chain": {"first": 1.0, "gap": 1.0}},
                     "velocities": {"uniform": -1.0}},
        "stop": {"time": 100}}"#;
    std::fs::write(d.join("column.json"), column).unwrap();
    let stopped = |args: &[&str], file: Option<&str>, frames: &str| {
        let out = edmd(args, &d);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(3), "{args:?}: {stderr}");
        assert!(
            stderr.contains("t = 100 was not reached: collapse at t = 37."),
            "{stderr}"
        );
        assert!(stderr.contains(frames), "{stderr}");
        if let Some(f) = file {
            assert!(std::fs::metadata(d.join(f)).unwrap().len() > 0, "{f}");
        }
    };
    stopped(
        &["render", "column.json", "--spacetime", "-o", "st.svg"],
        Some("st.svg"),
        "of 600 frames taken, the last at t = 36.",
    );
    let st = std::fs::read_to_string(d.join("st.svg")).unwrap();
    assert_eq!(st.matches("<path").count(), 50);
    stopped(
        &[
            "render",
            "column.json",
            "--animate",
            "a.gif",
            "--frames",
            "10",
        ],
        Some("a.gif"),
        "(4 of 10 frames taken, the last at t = 33.",
    );
    stopped(
        &["view", "column.json", "-o", "v.html", "--frames", "10"],
        Some("v.html"),
        "(4 of 10 frames taken",
    );
    let html = std::fs::read_to_string(d.join("v.html")).unwrap();
    assert_eq!(html.matches("\"t\":").count(), 4);
    stopped(
        &["render", "column.json", "--at", "100", "-o", "late.png"],
        None,
        "(0 of 1 frames taken)",
    );
    assert!(!d.join("late.png").exists());
    // 2D: the collision cap of a gas stops it before the time drawn.
    std::fs::write(
        d.join("capped.json"),
        r#"{"dimension": 2, "box": {"size": [10, 10], "x": "walls", "y": "walls"},
            "radius": 1.0, "positions": [[3, 5], [7, 5]], "velocities": [[1, 0], [-1, 0]],
            "stop": {"time": 100, "max_collisions": 10}}"#,
    )
    .unwrap();
    let out = edmd(&["render", "capped.json", "--at", "100", "-o", "c.png"], &d);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("t = 100 was not reached: stopped at the safety cap of 10 collisions"),
        "{stderr}"
    );
    assert!(!d.join("c.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

/// Frames from a later time back to an earlier one are a usage error naming the range, not a
/// single frame at the start time (which `--from 5 --to 1` gave, exit code 0).
#[test]
fn an_empty_time_range_for_frames_is_a_usage_error() {
    let d = dir("range");
    let fig = repo("scenes/fig1.json");
    for args in [
        vec![
            "render",
            &fig,
            "--animate",
            "a.gif",
            "--from",
            "5",
            "--to",
            "1",
        ],
        // The scene stops at t = 100.
        vec!["render", &fig, "--animate", "a.gif", "--from", "200"],
        vec!["view", &fig, "-o", "v.html", "--from", "5", "--to", "1"],
    ] {
        let out = edmd(&args, &d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("--from must not be later than"),
            "{args:?}: {err}"
        );
        assert!(!d.join("a.gif").exists() && !d.join("v.html").exists());
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// A damaged GSD trajectory is an error naming the damage, never a panic: `hoomd-gsd` 1.4
/// asserts on a corrupt index entry and slices its memory map unchecked, and 14 of 196
/// mutated files (an entry's place or name, a truncation) made `edmd view` panic.
#[test]
fn a_damaged_gsd_trajectory_is_an_error_not_a_panic() {
    let d = dir("damaged-gsd");
    ok(&edmd(
        &[
            "run",
            &repo("scenes/fig1.json"),
            "--gsd",
            "t.gsd",
            "--every",
            "5",
            "--quiet",
        ],
        &d,
    ));
    ok(&edmd(&["view", "t.gsd", "-o", "v.html"], &d));
    let good = std::fs::read(d.join("t.gsd")).unwrap();
    let word = |b: &[u8], at: usize| u64::from_ne_bytes(b[at..at + 8].try_into().unwrap());
    // The last entry of the index (entries are 32 bytes; unused ones have location 0).
    let index = word(&good, 8) as usize;
    let last = (0..word(&good, 16) as usize)
        .map(|k| index + 32 * k)
        .take_while(|&e| word(&good, e + 16) != 0)
        .last()
        .unwrap();
    let damaged = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        f(&mut b);
        b
    };
    for (what, bytes, words) in [
        (
            "an entry far past the end",
            damaged(&|b| b[last + 16..last + 24].copy_from_slice(&(1u64 << 40).to_ne_bytes())),
            "outside the file",
        ),
        (
            "an entry naming no chunk",
            damaged(&|b| b[last + 28..last + 30].copy_from_slice(&u16::MAX.to_ne_bytes())),
            "names chunk 65535",
        ),
        (
            "an index beyond a truncation",
            damaged(&|b| b.truncate(index + 64)),
            "lies outside the file",
        ),
    ] {
        std::fs::write(d.join("d.gsd"), bytes).unwrap();
        let out = edmd(&["view", "d.gsd", "-o", "d.html"], &d);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
        assert!(
            stderr.contains("not a readable GSD file"),
            "{what}: {stderr}"
        );
        assert!(stderr.contains(words), "{what}: {stderr}");
        assert!(!d.join("d.html").exists(), "{what}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn view_writes_one_self_contained_page() {
    let d = dir("view");
    ok(&edmd(
        &[
            "view",
            &repo("scenes/chain-wall.json"),
            "-o",
            "v.html",
            "--frames",
            "50",
        ],
        &d,
    ));
    let html = std::fs::read_to_string(d.join("v.html")).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("src="));
    assert_eq!(html.matches("\"t\":").count(), 50);
    for id in ["id=\"play\"", "id=\"slider\"", "id=\"speed\"", "<canvas"] {
        assert!(html.contains(id), "{id}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn two_d_scenes_write_trajectories_restarts_and_pictures() {
    let d = dir("2d");
    let fig1 = repo("scenes/fig1.json");
    ok(&edmd(
        &[
            "run",
            &fig1,
            "-q",
            "--until",
            "10",
            "--xyz",
            "f.xyz",
            "--gsd",
            "f.gsd",
            "--every",
            "1",
            "--thermo",
            "f.csv",
            "--restart",
            "f-r.json",
        ],
        &d,
    ));
    let xyz = std::fs::read_to_string(d.join("f.xyz")).unwrap();
    assert_eq!(
        xyz.matches("Lattice=\"30.0 0.0 0.0 0.0 30.0 0.0").count(),
        11
    );
    let first = xyz.lines().nth(2).unwrap();
    let cols: Vec<f64> = first
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(cols[2], 0.0);
    assert_eq!(cols[6], 1.0, "radius");
    assert!(cols[0] > 1.0 && cols[0] < 29.0 && cols[1] > 1.0 && cols[1] < 29.0);
    // The restart continues (exactly in physics; per-disc clocks are not kept in 2D yet).
    ok(&edmd(
        &[
            "run",
            "f-r.json",
            "-q",
            "--until",
            "12",
            "--summary",
            "s.json",
        ],
        &d,
    ));
    assert_eq!(json(&d.join("s.json"))["time"], 12.0);
    ok(&edmd(&["render", &fig1, "--at", "2", "-o", "f.png"], &d));
    ok(&edmd(
        &[
            "render",
            &fig1,
            "--animate",
            "f.gif",
            "--to",
            "3",
            "--frames",
            "4",
        ],
        &d,
    ));
    ok(&edmd(&["view", "f.gsd", "-o", "f.html"], &d));
    assert!(std::fs::read(d.join("f.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    assert!(std::fs::read_to_string(d.join("f.html"))
        .unwrap()
        .contains("\"dimension\":2"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn view_plays_in_headless_chromium() {
    // Installs Chromium from Debian if missing; skips with a reason where that is impossible.
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/view_chromium.sh");
    let out = Command::new("bash")
        .arg(script)
        .env("EDMD", env!("CARGO_BIN_EXE_edmd"))
        .output()
        .unwrap();
    println!("{}", String::from_utf8_lossy(&out.stdout));
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
