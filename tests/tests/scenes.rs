//! Every scene shipped in `scenes/` loads, runs and reaches its stop condition.
#![allow(clippy::unwrap_used)] // tests fail loudly by design

use std::path::Path;

fn scenes() -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenes folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_scene_runs_to_completion() {
    let mut ran = 0;
    for path in scenes() {
        let text = std::fs::read_to_string(&path).expect("readable");
        let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
        let out = match v["dimension"].as_u64() {
            Some(1) => edmd_1d::run_scene(&text, None),
            Some(2) => edmd_2d::run_scene(&text, None),
            d => panic!("{}: dimension {d:?}", path.display()),
        }
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            out.status,
            edmd_core::Status::Completed,
            "{}",
            path.display()
        );
        ran += 1;
    }
    assert!(ran >= 3, "chain-box, chain-wall and fig1 at least");
}

#[test]
fn chain_on_a_wall_loses_energy_and_ends_quiescent_with_all_beads_leaving() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/chain-wall.json"),
    )
    .expect("scene");
    let out = edmd_1d::run_scene(&text, None).expect("runs");
    let s = &out.summary;
    let e0 = s["kinetic_energy_initial"].as_f64().expect("number");
    let e1 = s["kinetic_energy_final"].as_f64().expect("number");
    assert!(e1 < e0 && e1 > 0.0);
    // Quiescent: velocities non-decreasing from the wall outward and none moving toward it.
    let v: Vec<f64> = serde_json::from_value(s["velocities"].clone()).expect("array");
    assert!(v.iter().all(|&x| x >= 0.0), "{v:?}");
    assert!(v.windows(2).all(|w| w[0] <= w[1]), "{v:?}");
}
