//! Every kind of bad input, through the binary: one clear line naming the problem, exit code 2,
//! never a panic.
#![allow(clippy::unwrap_used)] // tests fail loudly by design

use std::process::Command;

fn run_scene(text: &str) -> (i32, String) {
    let dir = std::env::temp_dir().join(format!("edmd-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let name = format!("{:016x}.json", fxhash(text));
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_edmd"))
        .arg("run")
        .arg(&path)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf29ce484222325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

/// A valid two-bead scene with one key replaced or added.
fn with(key: &str, value: &str) -> String {
    let mut v: serde_json::Value = serde_json::from_str(
        r#"{"dimension": 1, "box": {"length": 10.0, "left": "wall", "right": "open"},
            "radius": 0.5, "restitution": 0.9, "positions": [1.0, 3.0], "velocities": [-1.0, -1.0],
            "stop": {"quiescent": true}}"#,
    )
    .unwrap();
    let parsed: serde_json::Value = serde_json::from_str(value).unwrap();
    v[key] = parsed;
    v.to_string()
}

fn assert_rejected(text: &str, words: &[&str]) {
    let (code, err) = run_scene(text);
    assert_eq!(code, 2, "exit code for {text}: stderr {err}");
    assert_eq!(err.lines().count(), 1, "one line expected, got: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "`{w}` missing from: {err}");
    }
}

#[test]
fn the_valid_base_scene_runs() {
    let (code, err) = run_scene(&with("seed", "1"));
    assert_eq!(code, 0, "{err}");
}

#[test]
fn overlapping_beads_are_named() {
    assert_rejected(
        &with("positions", "[1.0, 1.5]"),
        &["particles 0 and 1 overlap"],
    );
}

#[test]
fn out_of_order_beads_are_named() {
    assert_rejected(
        &with("positions", "[3.0, 1.0]"),
        &["bead 1", "must increase"],
    );
}

#[test]
fn a_bead_outside_the_box_is_named() {
    assert_rejected(
        &with("positions", "[1.0, 9.8]"),
        &["particle 1", "outside the box"],
    );
    assert_rejected(
        &with("positions", "[-2.0, 3.0]"),
        &["particle 0", "outside the box"],
    );
}

#[test]
fn negative_radius_is_rejected() {
    assert_rejected(&with("radius", "-0.1"), &["radius", ">= 0"]);
}

#[test]
fn restitution_outside_the_unit_interval_is_rejected() {
    assert_rejected(&with("restitution", "1.2"), &["`restitution`", "[0, 1]"]);
    assert_rejected(
        &with("wall_restitution", "-0.5"),
        &["`wall_restitution`", "[0, 1]"],
    );
}

#[test]
fn non_finite_numbers_are_rejected() {
    let text = with("velocities", "[-1.0, -1.0]").replace("-1.0,", "-1e999,");
    assert_rejected(&text, &["number out of range"]);
    let text = with("velocities", "[-1.0, -1.0]").replace("-1.0,", "NaN,");
    assert_rejected(&text, &["scene file"]);
}

#[test]
fn array_lengths_that_disagree_are_rejected() {
    assert_rejected(
        &with("velocities", "[1.0]"),
        &["velocities", "1 entries", "2 positions"],
    );
}

#[test]
fn an_empty_system_is_rejected() {
    let text = with("positions", "[]").replace(r#""velocities":[-1.0,-1.0]"#, r#""velocities":[]"#);
    assert_rejected(&text, &["empty"]);
}

#[test]
fn a_count_no_system_can_hold_is_rejected_before_anything_is_placed() {
    // 2³¹ particles: more than 32-bit particle numbers leave room for. The 2D loader once
    // searched 10¹² lattice row counts (a hang), and 10⁹ discs were killed by the kernel for
    // their memory; both now stop at the count.
    let beads = r#"{"dimension": 1, "box": {"length": 1e13},
        "generate": {"count": 2147483648, "positions": "random", "velocities": {"uniform": 1.0}},
        "stop": {"collisions": 10}}"#;
    assert_rejected(
        beads,
        &["generate.count", "2147483648", "a system can hold"],
    );
    let discs = r#"{"dimension": 2, "box": {"x": "periodic", "y": "periodic"}, "radius": 1.0,
        "generate": {"count": 1000000000000, "area_fraction": 0.5, "positions": "hexagonal",
                     "velocities": {"maxwell": {"temperature": 1}}},
        "stop": {"collisions": 10}}"#;
    assert_rejected(
        discs,
        &["generate.count", "1000000000000", "a system can hold"],
    );
}

#[test]
fn discs_too_fast_for_the_pair_arithmetic_are_rejected_not_reported_as_a_collapse() {
    // Velocities of 10³⁰⁸ overflowed the squares of the pair times: an elastic gas was
    // reported as an inelastic collapse at t = 10⁻³⁰⁸.
    let scene = |v: &str| {
        format!(
            r#"{{"dimension": 2, "box": {{"size": [30, 30]}}, "radius": 1.0,
                "generate": {{"count": 20, "positions": "random", "velocities": {v}}},
                "stop": {{"collisions": 1000}}, "seed": 1}}"#
        )
    };
    assert_rejected(
        &scene(r#"{"uniform": [1e308, 1e308]}"#),
        &["velocities", "too fast for the box", "1e150"],
    );
    assert_rejected(
        &scene(r#"{"maxwell": {"temperature": 1e300}}"#),
        &["velocities", "too fast for the box"],
    );
    let (code, err) = run_scene(&scene(r#"{"maxwell": {"temperature": 1e200}}"#));
    assert_eq!(code, 0, "{err}");
}

#[test]
fn beads_too_fast_for_the_energies_are_rejected_not_run_to_a_nan() {
    // Velocities of 10³⁰⁸ ran to "completed" with a kinetic energy of NaN, as did 10²⁰⁰ on a
    // line 10³⁰⁸ long.
    assert_rejected(
        &with("velocities", "[1e308, -1e308]"),
        &["velocities", "too fast for the box", "length", "1e150"],
    );
    let long = with(
        "box",
        r#"{"length": 1e308, "left": "wall", "right": "open"}"#,
    );
    assert_rejected(&long, &["velocities", "too fast for the box"]);
    let (code, err) = run_scene(&with("velocities", "[-1e100, -1e100]"));
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_lone_bead_longer_than_its_ring_is_rejected() {
    // One bead of diameter 1.5 on a ring of length 1 ran, with a packing fraction of 1.5.
    let ring = |radius: &str| {
        format!(
            r#"{{"dimension": 1, "box": {{"length": 1.0, "periodic": true}}, "radius": {radius},
                "positions": [0.5], "velocities": [1.0], "stop": {{"time": 10}}}}"#
        )
    };
    assert_rejected(
        &ring("0.75"),
        &["radius", "diameter 1.5", "ring of length 1"],
    );
    let (code, err) = run_scene(&ring("0.5"));
    assert_eq!(code, 0, "{err}");
}

/// Rods that fill their line exactly and move were run into the collapse detector at t = 0
/// ("collapse … particles with no room to move"): the input is what is wrong, and says so.
#[test]
fn beads_packed_solid_that_move_are_rejected_not_reported_as_a_collapse() {
    let line = |ends: &str, v: &str| {
        format!(
            r#"{{"dimension": 1, "box": {{"length": 3.0{ends}}}, "radius": 0.5,
                "positions": [0.5, 1.5, 2.5], "velocities": {v}, "stop": {{"time": 10}}}}"#
        )
    };
    assert_rejected(
        &line("", "[0.0, 1.0, 0.0]"),
        &[
            "velocities",
            "fill their walled line of length 3 exactly",
            "bead 1 moves at v = 1",
            "every bead v = 0",
        ],
    );
    let ring = r#", "periodic": true"#;
    assert_rejected(
        &line(ring, "[1.0, 1.0, 0.5]"),
        &[
            "fill their ring",
            "bead 2 moves at v = 0.5",
            "one common velocity",
        ],
    );
    // At rest, turning as a whole, or with an open end to leave by: they run.
    for ok in [
        line("", "[0.0, 0.0, 0.0]"),
        line(ring, "[1.0, 1.0, 1.0]"),
        line(r#", "right": "open""#, "[1.0, 0.0, 0.0]"),
    ] {
        let (code, err) = run_scene(&ok);
        assert_eq!(code, 0, "{ok}: {err}");
    }
}

/// A disc moving across a walled channel exactly as wide as itself hit the walls infinitely
/// often at one instant (reported as a collapse); along the channel, single file, it runs.
#[test]
fn discs_moving_across_a_channel_as_wide_as_they_are_are_rejected() {
    let channel = |v: &str| {
        format!(
            r#"{{"dimension": 2, "box": {{"size": [2, 20], "x": "walls", "y": "periodic"}},
                "radius": 1.0, "positions": [[1, 5], [1, 10]], "velocities": {v},
                "stop": {{"time": 10}}}}"#
        )
    };
    assert_rejected(
        &channel("[[0, 1], [0.5, -1]]"),
        &[
            "velocities",
            "disc 1 moves along x (v_x = 0.5)",
            "as wide as a disc along x",
            "v_x = 0",
        ],
    );
    let (code, err) = run_scene(&channel("[[0, 1], [0, -1]]"));
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_zero_or_negative_box_is_rejected() {
    assert_rejected(&with("box", r#"{"length": 0.0}"#), &["box.length", "> 0"]);
    assert_rejected(&with("box", r#"{"length": -3.0}"#), &["box.length"]);
}

#[test]
fn unknown_keys_are_rejected_by_name() {
    assert_rejected(
        &with("restitutoin", "0.5"),
        &["unknown field `restitutoin`"],
    );
    assert_rejected(
        &with("box", r#"{"length": 10.0, "lefft": "wall"}"#),
        &["unknown field `lefft`"],
    );
}

#[test]
fn malformed_json_is_rejected() {
    assert_rejected(r#"{"dimension": 1, "box": "#, &["scene file"]);
}

#[test]
fn quiescent_stop_in_a_closed_box_is_rejected() {
    assert_rejected(
        &with(
            "box",
            r#"{"length": 10.0, "left": "wall", "right": "wall"}"#,
        ),
        &["stop.quiescent", "never becomes quiescent"],
    );
    assert_rejected(
        &with("box", r#"{"length": 10.0, "periodic": true}"#),
        &["never becomes quiescent"],
    );
}

#[test]
fn stop_must_name_exactly_one_condition() {
    assert_rejected(
        &with("stop", r#"{"time": 1.0, "collisions": 5}"#),
        &["exactly one"],
    );
    assert_rejected(&with("stop", r#"{"collisions": 2.5}"#), &["whole number"]);
}

#[test]
fn a_missing_scene_file_is_reported() {
    let out = Command::new(env!("CARGO_BIN_EXE_edmd"))
        .args(["run", "/nonexistent/scene.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read the scene"));
}

#[test]
fn unknown_dimension_is_rejected() {
    assert_rejected(&with("dimension", "4"), &["dimension", "1 or 2"]);
}
