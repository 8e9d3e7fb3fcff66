//! `edmd`: run, draw and watch event-driven hard-particle scenes.
//!
//! Exit codes: 0 the run reached its stop condition; 3 it stopped early (inelastic collapse, the
//! collision cap, no event left before a collision count, or collisions stalled: the outputs
//! are written and say why; `render` and `view`: the run stopped before the times asked for, and
//! what it reached is drawn); 130 it was interrupted (SIGINT or SIGTERM: a checkpoint and the
//! outputs so far are written; during the set-up, before any event, nothing); 2 bad input or
//! usage; 1 an output could not be written.

mod gsd;
mod render;
mod run;
mod view;

use edmd_core::EdmdError;
use serde_json::Value;
use std::path::Path;
use std::process::ExitCode;

const USAGE: &str = "usage:
  edmd run SCENE.json [--summary FILE] [--events FILE] [--quiet] [--no-progress]
                      [--xyz FILE] [--gsd FILE] [--every DT]
                      [--thermo FILE] [--thermo-every DT]
                      [--restart FILE] [--restart-every DT] [--checkpoint FILE] [--until T]
  edmd render SCENE.json [--at T] -o OUT.png|OUT.svg [--arrows] [--spacetime [--from T0] [--to T1]]
  edmd render SCENE.json --animate OUT.gif [--from T0] [--to T1] [--frames K]
  edmd view SCENE.json|TRAJECTORY.xyz|TRAJECTORY.gsd -o VIEW.html [--from T0] [--to T1] [--frames K]
  edmd help

  run      runs the scene to its stop condition and prints a short summary
           --summary FILE   the summary as JSON (final state, counts, observables)
           --events FILE    one CSV row per collision: time,kind,i,j
           --xyz/--gsd FILE trajectory frames every DT of simulated time (--every DT)
           --thermo FILE    CSV: time,kinetic_energy,temperature,pressure,... per interval
           --restart FILE   the final state as a scene that continues the run bit for bit
                            (also every DT with --restart-every DT)
           --checkpoint FILE where SIGINT/SIGTERM write the state (default
                            SCENE.checkpoint.json, unless --restart is given)
           --until T        stop at time T instead of the scene's stop (the restart file
                            keeps the scene's stop, so running it continues the run)
           --quiet          print nothing but errors (and no progress bar)
  render   draws the state at time T (default: the start; 2D: --arrows adds velocities),
           a space-time diagram (1D),
           or an animated GIF over [T0, T1] with K frames
  view     writes one self-contained HTML page that plays the run (no network needed)";

/// A failure with the exit code it maps to.
pub enum Failure {
    /// Bad command line.
    Usage(String),
    /// Bad scene or input file.
    Input(EdmdError),
    /// An output could not be written.
    Output(EdmdError),
    /// The run behind a picture stopped before the time asked for (collapse, cap, stall):
    /// exit 3, as a run that stops early.
    Stopped(EdmdError),
}

impl From<EdmdError> for Failure {
    fn from(e: EdmdError) -> Self {
        match e {
            EdmdError::Io { .. } => Failure::Output(e),
            EdmdError::NotReached { .. } => Failure::Stopped(e),
            other => Failure::Input(other),
        }
    }
}

/// Huge pages for the large per-particle arrays (see `edmd_core::alloc`).
#[global_allocator]
static ALLOCATOR: edmd_core::alloc::HugePages = edmd_core::alloc::HugePages;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match dispatch(&args) {
        Ok(code) => code,
        Err(Failure::Usage(m)) => {
            eprintln!("edmd: {m}\n{USAGE}");
            ExitCode::from(2)
        }
        Err(Failure::Input(e)) => {
            eprintln!("edmd: error: {e}");
            ExitCode::from(2)
        }
        Err(Failure::Output(e)) => {
            eprintln!("edmd: error: {e}");
            ExitCode::from(1)
        }
        Err(Failure::Stopped(e)) => {
            eprintln!("edmd: stopped early: {e}");
            ExitCode::from(3)
        }
    }
}

fn dispatch(args: &[String]) -> Result<ExitCode, Failure> {
    match args.first().map(String::as_str) {
        Some("run") => run::command(&args[1..]),
        Some("render") => render::command(&args[1..]),
        Some("view") => view::command(&args[1..]),
        Some("help" | "--help" | "-h") => {
            println!("{USAGE}");
            Ok(ExitCode::SUCCESS)
        }
        Some(other) => Err(Failure::Usage(format!("unknown command `{other}`"))),
        None => Err(Failure::Usage("no command given".into())),
    }
}

/// Reads a scene file: its text, its dimension and its JSON.
pub fn read_scene(path: &Path) -> Result<(String, u64, Value), Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Failure::Input(EdmdError::Io {
            path: path.display().to_string(),
            message: format!("cannot read the scene: {e}"),
        })
    })?;
    let value: Value =
        serde_json::from_str(&text).map_err(|e| Failure::Input(EdmdError::Parse(e.to_string())))?;
    let dim = value
        .get("dimension")
        .ok_or_else(|| Failure::Input(EdmdError::scene("dimension", "missing (1 or 2)")))?;
    let dim = dim.as_u64().ok_or_else(|| {
        Failure::Input(EdmdError::scene(
            "dimension",
            format!("must be 1 or 2, got {dim}"),
        ))
    })?;
    Ok((text, dim, value))
}
