//! `cargo xtask`: the project's long-running jobs.
//!
//! - `cargo xtask validate [--quick]`: every physics validation case against exact results and
//!   the literature, with errors next to run times; writes `target/validate/report.json` and
//!   `docs/validation.md` with figures under `docs/figures/`.
//! - `cargo xtask study restitution [--quick]`: the effective-restitution study of a chain
//!   hitting a wall (`docs/restitution.md`).
//! - `cargo xtask study numerics [--quick]`: 10⁸ elastic collisions and absolute times near
//!   10¹² (`docs/numerics-runs.md`).
//! - `cargo xtask study lyapunov [--quick]`: how fast round-off grows in a disc fluid
//!   (`docs/lyapunov-runs.md`).
//! - `cargo xtask bench [--quick]`: collisions per second and bytes per particle
//!   (`docs/performance.md`); `cargo xtask bench --check`: how fast the machine is at the
//!   moment (a core-bound and a memory-bound probe, also in the page's header).

mod bench;
// Shared by the validation cases and the studies; not every style is used by every job.
#[allow(dead_code)]
mod plot;
mod study;
mod validate;

use std::process::ExitCode;

const USAGE: &str = "usage: cargo xtask validate [--quick] [--only=CASE-SUBSTRING]
       cargo xtask study restitution [--quick]
       cargo xtask study numerics [--quick]
       cargo xtask study lyapunov [--quick]
       cargo xtask bench [--quick]
       cargo xtask bench --check";

/// Huge pages for the large per-particle arrays (see `edmd_core::alloc`).
#[global_allocator]
static ALLOCATOR: edmd_core::alloc::HugePages = edmd_core::alloc::HugePages;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let only = args.iter().find_map(|a| a.strip_prefix("--only="));
    let words: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let result = match words.as_slice() {
        ["validate"] => validate::run(quick, only),
        ["study", "restitution"] => study::restitution(quick),
        ["study", "numerics"] => study::numerics(quick),
        ["study", "lyapunov"] => study::lyapunov::lyapunov(quick),
        ["bench", rest @ ..] if args.iter().any(|a| a == "--one") => bench::one(rest),
        ["bench"] if args.iter().any(|a| a == "--check") => bench::check(),
        ["bench"] => bench::run(quick),
        _ => {
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The repository root (xtask lives one level below it).
pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_else(|| std::path::PathBuf::from("."))
}

/// Writes a text file atomically, creating its folder.
pub fn write(path: &std::path::Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    edmd_core::io::write_atomic(path, text.as_bytes()).map_err(|e| e.to_string())
}
