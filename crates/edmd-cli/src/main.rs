//! `edmd`: run and draw event-driven hard-particle scenes.
//!
//! Exit codes: 0 the run reached its stop condition; 3 it stopped early (inelastic collapse or
//! the collision cap: the outputs are written and say why); 2 bad input or usage; 1 an output
//! could not be written.

use edmd_core::runner::RunOutput;
use edmd_core::EdmdError;
use serde_json::Value;
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage:
  edmd run SCENE.json [--summary FILE] [--events FILE] [--quiet]
  edmd help

  run      runs the scene to its stop condition and prints a short summary
           --summary FILE   the summary as JSON (final state, counts, observables)
           --events FILE    one CSV row per collision: time,kind,i,j
           --quiet          print nothing but errors";

/// A failure with the exit code it maps to.
enum Failure {
    Usage(String),
    Input(EdmdError),
    Output(EdmdError),
}

impl From<EdmdError> for Failure {
    fn from(e: EdmdError) -> Self {
        match e {
            EdmdError::Io { .. } => Failure::Output(e),
            other => Failure::Input(other),
        }
    }
}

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
    }
}

fn dispatch(args: &[String]) -> Result<ExitCode, Failure> {
    match args.first().map(String::as_str) {
        Some("run") => run(&args[1..]),
        Some("help" | "--help" | "-h") => {
            println!("{USAGE}");
            Ok(ExitCode::SUCCESS)
        }
        Some(other) => Err(Failure::Usage(format!("unknown command `{other}`"))),
        None => Err(Failure::Usage("no command given".into())),
    }
}

/// Options of `edmd run`.
struct RunArgs {
    scene: PathBuf,
    summary: Option<PathBuf>,
    events: Option<PathBuf>,
    quiet: bool,
}

fn parse_run(args: &[String]) -> Result<RunArgs, Failure> {
    let mut scene = None;
    let mut summary = None;
    let mut events = None;
    let mut quiet = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .map(PathBuf::from)
                .ok_or_else(|| Failure::Usage(format!("{flag} needs a file name")))
        };
        match a.as_str() {
            "--summary" => summary = Some(value("--summary")?),
            "--events" => events = Some(value("--events")?),
            "--quiet" | "-q" => quiet = true,
            f if f.starts_with('-') => return Err(Failure::Usage(format!("unknown option `{f}`"))),
            s => {
                if scene.replace(PathBuf::from(s)).is_some() {
                    return Err(Failure::Usage("give one scene file".into()));
                }
            }
        }
    }
    let scene = scene.ok_or_else(|| Failure::Usage("run needs a scene file".into()))?;
    Ok(RunArgs {
        scene,
        summary,
        events,
        quiet,
    })
}

/// Reads a scene file and tells which engine it is for.
fn read_scene(path: &PathBuf) -> Result<(String, u64), Failure> {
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
    Ok((text, dim))
}

fn run(args: &[String]) -> Result<ExitCode, Failure> {
    let a = parse_run(args)?;
    let (text, dim) = read_scene(&a.scene)?;
    let out = match dim {
        1 => edmd_1d::run_scene(&text, a.events.clone())?,
        2 => edmd_2d::run_scene(&text, a.events.clone())?,
        d => {
            return Err(Failure::Input(EdmdError::scene(
                "dimension",
                format!("must be 1 or 2, got {d}"),
            )))
        }
    };
    if let Some(path) = &a.summary {
        let mut bytes = serde_json::to_vec_pretty(&Value::Object(out.summary.clone()))
            .map_err(|e| Failure::Output(EdmdError::Parse(e.to_string())))?;
        bytes.push(b'\n');
        edmd_core::io::write_atomic(path, &bytes)?;
    }
    if !a.quiet {
        print_summary(&a.scene, &out);
    }
    if out.status != edmd_core::Status::Completed {
        if let Some(m) = out.summary.get("message").and_then(Value::as_str) {
            eprintln!("edmd: stopped early: {m}");
        }
        return Ok(ExitCode::from(3));
    }
    Ok(ExitCode::SUCCESS)
}

fn print_summary(scene: &std::path::Path, out: &RunOutput) {
    let s = &out.summary;
    let num = |k: &str| s.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
    let ke0 = num("kinetic_energy_initial");
    let ke1 = num("kinetic_energy_final");
    println!("{}: {}", scene.display(), out.status.word());
    println!(
        "  time {:.6}   collisions {} (pair {}, wall {})   events {}",
        num("time"),
        out.counts.collisions(),
        out.counts.pair,
        out.counts.wall,
        out.counts.events
    );
    println!(
        "  kinetic energy {ke0:.6e} -> {ke1:.6e} (ratio {:.6e})",
        if ke0 > 0.0 { ke1 / ke0 } else { f64::NAN }
    );
    let mut line = format!("  temperature {:.6}", num("temperature"));
    if let Some(p) = s.get("pressure").and_then(Value::as_f64) {
        line += &format!("   pressure {p:.6}");
    }
    line += &format!("   collision rate {:.6}", num("collision_rate"));
    println!("{line}");
    println!(
        "  {:.3} s wall clock, {:.3e} collisions/s ({} scheduler)",
        num("wall_seconds"),
        num("collisions_per_second"),
        s.get("scheduler").and_then(Value::as_str).unwrap_or("?")
    );
}
