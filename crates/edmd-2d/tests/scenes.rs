//! Scene files: the shipped scenes run, runs are reproducible, bad input is a typed error.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use edmd_2d::{render, run_scene, Domain, Format, System, Vec2};
use serde_json::Value;

fn scene_file(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    std::fs::read_to_string(&path).unwrap()
}

#[test]
fn shipped_scenes_run_and_report_the_2d_observables() {
    for name in ["fig1.json", "disc-cooling.json"] {
        let out = run_scene(&scene_file(name), None).unwrap();
        let s = &out.summary;
        assert_eq!(s["status"], "completed", "{name}");
        assert_eq!(s["dimension"], 2);
        for key in ["area_fraction", "pressure", "compressibility"] {
            assert!(s[key].as_f64().unwrap() > 0.0, "{name}: {key}");
        }
    }
    let fig = run_scene(&scene_file("fig1.json"), None).unwrap().summary;
    assert!(fig["pressure_walls"].as_f64().unwrap() > 0.0);
    assert_eq!(fig["positions"].as_array().unwrap().len(), 20);
    assert_eq!(fig["time"], 100.0);
}

#[test]
fn equilibrium_fluid_scene_gives_the_kolafa_rottner_compressibility() {
    let text = scene_file("disc-fluid.json").replace("2e6", "3e5");
    let s = run_scene(&text, None).unwrap().summary;
    let z = s["compressibility"].as_f64().unwrap();
    assert!((s["area_fraction"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    // Includes the lattice melting at the start, so a loose 4 %.
    assert!((z - 4.10636).abs() < 0.04 * 4.10636, "Z = {z}");
}

#[test]
fn same_scene_same_seed_gives_the_same_final_state_with_either_scheduler() {
    let text = r#"{"dimension": 2, "box": {"size": [20, 20], "x": "periodic", "y": "walls"},
        "radius": 1, "generate": {"count": 30, "positions": "random",
        "velocities": {"maxwell": {"temperature": 2}}}, "stop": {"collisions": 3000}, "seed": 5}"#;
    let a = run_scene(text, None).unwrap().summary;
    let b = run_scene(text, None).unwrap().summary;
    assert_eq!(a["positions"], b["positions"]);
    let c = run_scene(
        &text.replace("\"seed\": 5", "\"seed\": 5, \"scheduler\": \"all-pairs\""),
        None,
    )
    .unwrap()
    .summary;
    assert_eq!(a["positions"], c["positions"]);
    assert_eq!(a["velocities"], c["velocities"]);
}

#[test]
fn collision_log_names_the_walls() {
    let dir = std::env::temp_dir().join(format!("edmd-2d-log-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("events.csv");
    let out = run_scene(&scene_file("fig1.json"), Some(path.clone())).unwrap();
    let log = std::fs::read_to_string(&path).unwrap();
    let rows = log.lines().count() as u64 - 1;
    assert_eq!(rows, out.counts.collisions());
    assert!(log
        .lines()
        .any(|l| l.ends_with(",wall,") || l.contains(",wall,")));
    assert!(log.contains("left") || log.contains("right") || log.contains("top"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_draws_svg_and_png_of_the_initial_and_a_later_state() {
    let text = scene_file("fig1.json");
    let svg = String::from_utf8(render(&text, None, Format::Svg, true).unwrap()).unwrap();
    assert!(svg.starts_with("<svg"));
    assert_eq!(svg.matches("<circle").count(), 20);
    assert_eq!(
        svg.matches("<polygon").count(),
        20,
        "one arrow per moving disc"
    );
    let png = render(&text, Some(50.0), Format::Png, false).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let later = render(&text, Some(50.0), Format::Svg, false).unwrap();
    assert_ne!(later, render(&text, None, Format::Svg, false).unwrap());
    let e = render(&text, Some(-1.0), Format::Svg, false).unwrap_err();
    assert!(e.to_string().contains("starts at 0"), "{e}");
}

#[test]
fn periodic_images_of_discs_cut_by_the_edge_are_drawn_on_the_other_side() {
    let text = r#"{"dimension": 2, "box": {"size": [10, 10], "x": "periodic", "y": "periodic"},
        "radius": 1, "positions": [[0.5, 5], [5, 9.5], [0.5, 0.5]],
        "velocities": [[0, 0], [0, 0], [0, 0]], "stop": {"time": 1}}"#;
    let svg = String::from_utf8(render(text, None, Format::Svg, false).unwrap()).unwrap();
    // 2 copies, 2 copies, 4 copies (a corner).
    assert_eq!(svg.matches("<circle").count(), 8);
    assert!(svg.contains("stroke-dasharray"));
}

fn error_of(text: &str) -> String {
    match run_scene(text, None) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

fn scene(body: &str) -> String {
    format!(r#"{{"dimension": 2, "stop": {{"time": 1}}, {body}}}"#)
}

const BOX: &str = r#""box": {"size": [10, 10]}, "radius": 1"#;

#[test]
fn bad_input_is_an_error_that_names_the_problem() {
    let cases: Vec<(String, &[&str])> = vec![
        (
            scene(&format!(r#"{BOX}, "positions": [[3, 3], [4, 3.5]], "velocities": [[0, 0], [0, 0]]"#)),
            &["particles 0 and 1 overlap", "1.118"],
        ),
        (
            scene(&format!(r#"{BOX}, "positions": [[3, 3], [9.5, 3]], "velocities": [[0, 0], [0, 0]]"#)),
            &["particle 1", "crosses a wall"],
        ),
        (
            scene(r#""box": {"size": [1.5, 10]}, "radius": 1, "positions": [[0.75, 3]], "velocities": [[0, 0]]"#),
            &["box.size[0]", "smaller than one disc"],
        ),
        (
            scene(r#""box": {"size": [3, 10], "x": "periodic"}, "radius": 1, "positions": [[1, 3]], "velocities": [[0, 0]]"#),
            &["box.size[0]", "two disc diameters"],
        ),
        (
            scene(r#""box": {"size": [0, 10]}, "radius": 1, "positions": [], "velocities": []"#),
            &["box.size[0]", "must be > 0"],
        ),
        (
            scene(r#""box": {"size": [10, -2]}, "radius": 1, "positions": [], "velocities": []"#),
            &["box.size[1]", "must be > 0"],
        ),
        (
            scene(&format!(r#"{BOX}, "positions": [[3, 3]], "velocities": [[0, 0], [1, 1]]"#)),
            &["velocities", "2 entries", "1 positions"],
        ),
        (
            scene(r#""box": {"size": [10, 10]}, "radius": 0, "positions": [[3, 3]], "velocities": [[0, 0]]"#),
            &["radius", "must be > 0"],
        ),
        (
            scene(r#""box": {"size": [10, 10]}, "radius": -1, "positions": [[3, 3]], "velocities": [[0, 0]]"#),
            &["radius", "must be > 0"],
        ),
        (
            scene(&format!(r#"{BOX}, "restitution": 1.5, "positions": [[3, 3]], "velocities": [[0, 0]]"#)),
            &["restitution", "[0, 1]"],
        ),
        (
            scene(&format!(r#"{BOX}, "wall_restitution": -0.1, "positions": [[3, 3]], "velocities": [[0, 0]]"#)),
            &["wall_restitution", "[0, 1]"],
        ),
        (
            scene(r#""box": {"size": [20, 20]}, "radius": 1, "generate": {"count": 200, "positions": "hexagonal", "velocities": {"maxwell": {"temperature": 1}}}"#),
            &["cannot fit 200 discs", "hexagonal"],
        ),
        (
            scene(r#""box": {"x": "periodic", "y": "periodic"}, "radius": 1, "generate": {"count": 100, "area_fraction": 0.8, "positions": "square", "velocities": {"maxwell": {"temperature": 1}}}"#),
            &["cannot fit 100 discs", "square", "π/4"],
        ),
        (
            scene(r#""box": {"size": [20, 20]}, "radius": 1, "generate": {"count": 100, "positions": "random", "velocities": {"maxwell": {"temperature": 1}}}"#),
            &["random placement could not place 100 discs", "hexagonal"],
        ),
        (
            scene(&format!(r#"{BOX}, "positions": [[3, 3]], "velocities": [[0, 0]], "colour": "red""#)),
            &["unknown field `colour`"],
        ),
        (
            scene(r#""box": {"size": [10, 10], "z": "walls"}, "radius": 1, "positions": [[3, 3]], "velocities": [[0, 0]]"#),
            &["unknown field `z`"],
        ),
        (
            scene(r#""box": {"size": [10, 10], "x": "wall"}, "radius": 1, "positions": [[3, 3]], "velocities": [[0, 0]]"#),
            &["unknown variant `wall`", "walls"],
        ),
        (
            scene(r#""box": {"size": [10, 10]}, "generate": {"count": 3, "area_fraction": 0.1, "positions": "random"}, "radius": 1"#),
            &["box.size", "generate.area_fraction"],
        ),
        (
            scene(r#""box": {"size": [10, 10]}, "radius": 1, "positions": [[3, 3]]"#),
            &["velocities", "missing"],
        ),
        (
            r#"{"dimension": 3, "box": {"size": [10, 10]}, "radius": 1, "positions": [], "velocities": [], "stop": {"time": 1}}"#.into(),
            &["dimension", "2D"],
        ),
    ];
    for (text, words) in &cases {
        let e = error_of(text);
        for w in *words {
            assert!(
                e.contains(w),
                "expected `{w}` in the error for {text}\ngot: {e}"
            );
        }
    }
}

#[test]
fn non_finite_numbers_are_refused_with_their_place() {
    // JSON has no NaN or infinity: an overflowing number is refused by the parser, with its
    // line and column.
    let e = error_of(&scene(&format!(
        r#"{BOX}, "positions": [[3, 1e999]], "velocities": [[0, 0]]"#
    )));
    assert!(e.contains("number out of range at line 1"), "{e}");
    // Built in code, a NaN or infinity is named by its place.
    let base = System {
        domain: Domain::walls(10.0, 10.0),
        radius: 1.0,
        mass: 1.0,
        positions: vec![Vec2::new(3.0, 3.0)],
        velocities: vec![Vec2::new(0.0, 0.0)],
    };
    let mut s = base.clone();
    s.positions[0].y = f64::NAN;
    let e = s.check().unwrap_err().to_string();
    assert!(e.contains("positions[0][1]") && e.contains("finite"), "{e}");
    let mut s = base.clone();
    s.velocities[0].x = f64::INFINITY;
    let e = s.check().unwrap_err().to_string();
    assert!(
        e.contains("velocities[0][0]") && e.contains("finite"),
        "{e}"
    );
    let mut s = base.clone();
    s.domain.size[0] = f64::NAN;
    let e = s.check().unwrap_err().to_string();
    assert!(e.contains("box.size[0]") && e.contains("finite"), "{e}");
    let mut s = base;
    s.radius = f64::INFINITY;
    let e = s.check().unwrap_err().to_string();
    assert!(e.contains("radius") && e.contains("finite"), "{e}");
}

#[test]
fn overlap_check_of_many_discs_finds_the_one_bad_pair() {
    // 40 000 discs on a square lattice plus one disc dropped on top of disc 12345: the grid
    // check finds it without an O(N²) scan.
    let mut pos: Vec<[f64; 2]> = (0..40_000)
        .map(|k| [1.5 + 3.0 * (k % 200) as f64, 1.5 + 3.0 * (k / 200) as f64])
        .collect();
    let p = pos[12345];
    pos.push([p[0] + 0.5, p[1]]);
    let vel = vec![[0.0, 0.0]; pos.len()];
    let text = serde_json::json!({
        "dimension": 2, "box": {"size": [600, 600]}, "radius": 1,
        "positions": pos, "velocities": vel, "stop": {"time": 1}
    })
    .to_string();
    let e = error_of(&text);
    assert!(e.contains("particles 12345 and 40000 overlap"), "{e}");
    let _: Value = serde_json::from_str(&text).unwrap();
}
