//! Collapse through the scene files and the runner: detection without regularisation, and the
//! regularisations stating their parameter in the summary.

use std::path::Path;

fn scene(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenes")
            .join(name),
    )
    .expect("shipped scene is readable")
}

#[test]
fn unregularised_column_stops_with_status_collapse_naming_time_and_particles() {
    let text =
        scene("collapse-column-tc.json").replace(r#""collapse": {"model": "tc", "tc": 1e-4},"#, "");
    assert!(!text.contains("\"tc\""));
    let out = edmd_1d::run_scene(&text, None).expect("scene runs");
    assert!(matches!(out.status, edmd_core::Status::Collapse(_)));
    let s = &out.summary;
    assert_eq!(s["status"], "collapse");
    let msg = s["message"].as_str().expect("a message");
    assert!(msg.starts_with("collapse at t = "), "{msg}");
    assert!(msg.contains("an inelastic collapse"), "{msg}");
    let particles = s["collapse_particles"].as_array().expect("particles");
    assert!(!particles.is_empty());
    // The collapse happens next to the wall: the most active beads are among the first ten.
    assert!(particles[0].as_u64().expect("index") < 10, "{particles:?}");
}

#[test]
fn tc_column_runs_to_quiescence_and_its_summary_states_t_c() {
    let out = edmd_1d::run_scene(&scene("collapse-column-tc.json"), None).expect("scene runs");
    assert_eq!(out.status, edmd_core::Status::Completed);
    let s = &out.summary;
    let rule = s["rule"].as_str().expect("rule");
    assert!(rule.contains("t_c = 0.0001"), "{rule}");
    let (e0, e1) = (
        s["kinetic_energy_initial"].as_f64().expect("number"),
        s["kinetic_energy_final"].as_f64().expect("number"),
    );
    assert!(e1 > 0.0 && e1 < 0.01 * e0, "{e0} -> {e1}");
}

#[test]
fn speed_threshold_column_runs_to_quiescence_and_its_summary_states_v_min() {
    let out = edmd_1d::run_scene(&scene("collapse-column-speed.json"), None).expect("scene runs");
    assert_eq!(out.status, edmd_core::Status::Completed);
    let rule = out.summary["rule"].as_str().expect("rule");
    assert!(rule.contains("v_min = 0.0001"), "{rule}");
}
