//! `edmd run`: outputs from the scene's `"output"` key and the command line, a progress bar,
//! and a clean stop with a checkpoint on SIGINT/SIGTERM.

use crate::{read_scene, Failure};
use edmd_core::output::background::{Threaded, DEFAULT_DEPTH};
use edmd_core::output::{xyz::XyzWriter, FrameSink, OutputSpec, Schedule, TrajectoryFormat};
use edmd_core::runner::{Monitor, Outputs, Progress, Request, RunOutput, Sampler};
use edmd_core::EdmdError;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::Value;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::Arc;

/// Options of `edmd run`.
#[derive(Default)]
struct RunArgs {
    scene: PathBuf,
    summary: Option<PathBuf>,
    events: Option<PathBuf>,
    quiet: bool,
    xyz: Option<PathBuf>,
    gsd: Option<PathBuf>,
    every: Option<f64>,
    thermo: Option<PathBuf>,
    thermo_every: Option<f64>,
    restart: Option<PathBuf>,
    restart_every: Option<f64>,
    checkpoint: Option<PathBuf>,
    progress: bool,
    until: Option<f64>,
}

fn number(flag: &str, v: Option<&String>) -> Result<f64, Failure> {
    let v = v.ok_or_else(|| Failure::Usage(format!("{flag} needs a number")))?;
    let x: f64 = v
        .parse()
        .map_err(|_| Failure::Usage(format!("{flag}: `{v}` is not a number")))?;
    if !(x.is_finite() && x > 0.0) {
        return Err(Failure::Usage(format!(
            "{flag} must be a number > 0, got {v}"
        )));
    }
    Ok(x)
}

fn parse(args: &[String]) -> Result<RunArgs, Failure> {
    let mut a = RunArgs {
        progress: true,
        ..RunArgs::default()
    };
    let mut scene = None;
    let mut it = args.iter();
    // An option given twice is a mistake, not a choice of the last one.
    fn once<T>(slot: &mut Option<T>, flag: &str, value: T) -> Result<(), Failure> {
        match slot.replace(value) {
            Some(_) => Err(Failure::Usage(format!("{flag} is given twice"))),
            None => Ok(()),
        }
    }
    while let Some(flag) = it.next() {
        let mut file = |flag: &str| {
            it.next()
                .map(PathBuf::from)
                .ok_or_else(|| Failure::Usage(format!("{flag} needs a file name")))
        };
        let f = flag.as_str();
        match f {
            "--summary" => once(&mut a.summary, f, file(f)?)?,
            "--events" => once(&mut a.events, f, file(f)?)?,
            "--xyz" => once(&mut a.xyz, f, file(f)?)?,
            "--gsd" => once(&mut a.gsd, f, file(f)?)?,
            "--thermo" => once(&mut a.thermo, f, file(f)?)?,
            "--restart" => once(&mut a.restart, f, file(f)?)?,
            "--checkpoint" => once(&mut a.checkpoint, f, file(f)?)?,
            "--every" => once(&mut a.every, f, number(f, it.next())?)?,
            "--thermo-every" => once(&mut a.thermo_every, f, number(f, it.next())?)?,
            "--restart-every" => once(&mut a.restart_every, f, number(f, it.next())?)?,
            "--no-progress" => a.progress = false,
            "--until" => once(&mut a.until, f, crate::render::time_arg(f, it.next())?)?,
            "--quiet" | "-q" => {
                a.quiet = true;
                a.progress = false;
            }
            f if f.starts_with('-') => return Err(Failure::Usage(format!("unknown option `{f}`"))),
            s => {
                if scene.replace(PathBuf::from(s)).is_some() {
                    return Err(Failure::Usage("give one scene file".into()));
                }
            }
        }
    }
    a.scene = scene.ok_or_else(|| Failure::Usage("run needs a scene file".into()))?;
    Ok(a)
}

/// The scene's `"output"` with the command line's flags on top.
fn output_spec(a: &RunArgs, scene: &Value) -> Result<OutputSpec, Failure> {
    let mut o = OutputSpec::from_scene(scene)?;
    for (file, what) in [(&a.xyz, "--xyz"), (&a.gsd, "--gsd")] {
        if let Some(f) = file {
            let every = a.every.ok_or_else(|| {
                Failure::Usage(format!(
                    "{what} needs --every DT (simulated time between frames)"
                ))
            })?;
            o.trajectory.push(edmd_core::output::TrajectorySpec {
                file: f.clone(),
                every,
                format: Some(if what == "--xyz" {
                    TrajectoryFormat::Xyz
                } else {
                    TrajectoryFormat::Gsd
                }),
            });
        }
    }
    if let Some(f) = &a.thermo {
        let every = a.thermo_every.or(a.every).ok_or_else(|| {
            Failure::Usage("--thermo needs --thermo-every DT (or --every DT)".into())
        })?;
        o.thermo = Some(edmd_core::output::ThermoSpec {
            file: f.clone(),
            every,
        });
    }
    if let Some(f) = &a.restart {
        o.restart = Some(edmd_core::output::RestartOutSpec {
            file: f.clone(),
            every: a.restart_every,
        });
    } else if a.restart_every.is_some() {
        return Err(Failure::Usage(
            "--restart-every needs --restart FILE".into(),
        ));
    }
    if let Some(e) = &a.events {
        o.events = Some(e.clone());
    }
    o.validate()?;
    Ok(o)
}

/// No two outputs may name one file (the second to finish replaced the first, or both wrote
/// one temporary file and the run ended in a confusing error), and none may name the scene
/// being run but the restart file, a scene that continues it (`--restart` over the scene runs
/// a scene in steps). Devices and pipes (`/dev/null`) may take any number.
fn check_distinct(a: &RunArgs, spec: &OutputSpec) -> Result<(), Failure> {
    let mut files: Vec<(&str, &Path)> = Vec::new();
    if let Some(p) = &a.summary {
        files.push(("the summary", p));
    }
    files.extend(streamed(spec));
    let scene = identity(&a.scene);
    for (what, p) in &files {
        if identity(p) == scene {
            return Err(Failure::Usage(format!(
                "{what} would overwrite the scene {}: name another file",
                p.display()
            )));
        }
    }
    // The checkpoint is written (on SIGINT or SIGTERM) only where no restart file is.
    let checkpoint = a
        .checkpoint
        .clone()
        .unwrap_or_else(|| default_checkpoint(&a.scene));
    match &spec.restart {
        Some(r) => files.push(("the restart file", &r.file)),
        None => files.push(("the checkpoint", &checkpoint)),
    }
    let regular = |p: &Path| std::fs::metadata(p).map_or(true, |m| m.is_file());
    for (k, (what, p)) in files.iter().enumerate() {
        if let Some((other, _)) = files[..k]
            .iter()
            .find(|(_, q)| regular(p) && identity(q) == identity(p))
        {
            return Err(Failure::Usage(format!(
                "{other} and {what} are both {}: each output needs a file of its own",
                p.display()
            )));
        }
    }
    Ok(())
}

/// The outputs written as the run goes, opened before it starts: the collision log, the
/// trajectories and the thermo log, each with what it is.
fn streamed(spec: &OutputSpec) -> impl Iterator<Item = (&'static str, &Path)> {
    let events = spec
        .events
        .iter()
        .map(|p| ("the collision log", p.as_path()));
    let trajectories = spec
        .trajectory
        .iter()
        .map(|t| ("a trajectory", t.file.as_path()));
    let thermo = spec
        .thermo
        .iter()
        .map(|t| ("the thermo log", t.file.as_path()));
    events.chain(trajectories).chain(thermo)
}

/// A path as the file it names: its folder resolved (links, `..`), so that two spellings of
/// one file compare equal; as given when the folder does not exist.
fn identity(p: &Path) -> PathBuf {
    let name = p.file_name().map(PathBuf::from).unwrap_or_default();
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::canonicalize(&dir).map_or_else(|_| p.to_path_buf(), |d| d.join(name))
}

/// Opens the trajectory files of `spec` as samplers.
pub fn samplers(spec: &OutputSpec) -> Result<Vec<Sampler<'static>>, Failure> {
    let mut out = Vec::new();
    for t in &spec.trajectory {
        // Each trajectory is written on its own thread: the event loop only hands frames over.
        let what = t.file.display().to_string();
        let sink: Box<dyn FrameSink> = match t.format()? {
            TrajectoryFormat::Xyz => Box::new(Threaded::spawn(
                what,
                XyzWriter::create(&t.file)?,
                DEFAULT_DEPTH,
            )?),
            TrajectoryFormat::Gsd => Box::new(Threaded::spawn(
                what,
                crate::gsd::GsdWriter::create(&t.file)?,
                DEFAULT_DEPTH,
            )?),
        };
        out.push(Sampler {
            schedule: Schedule::Every(t.every),
            sink,
        });
    }
    Ok(out)
}

/// Progress bar on stderr (hidden unless stderr is a terminal) and the interrupt flag.
struct Watch {
    bar: Option<ProgressBar>,
    signals: Arc<Signals>,
}

impl Monitor for Watch {
    fn started(&mut self) {
        // A signal that came first is exiting the process (`install_signals`): it must not
        // find a run under way that it would lose, so the loop does not start.
        if self
            .signals
            .phase
            .compare_exchange(SETUP, RUNNING, Ordering::SeqCst, Ordering::SeqCst)
            .is_err()
        {
            loop {
                std::thread::park();
            }
        }
    }
    fn progress(&mut self, p: &Progress) {
        if let Some(bar) = &self.bar {
            if let Some(f) = p.fraction {
                bar.set_position((f * 1000.0) as u64);
            }
            bar.set_message(format!("t = {:.4}  collisions {}", p.time, p.collisions));
        }
    }
    fn interrupted(&mut self) -> bool {
        self.signals.stop.load(Ordering::Relaxed)
    }
}

fn progress_bar(enabled: bool, scene: &Value) -> Option<ProgressBar> {
    if !enabled || !std::io::stderr().is_terminal() {
        return None;
    }
    let quiescent = scene.get("stop").and_then(|s| s.get("quiescent")).is_some();
    let bar = if quiescent {
        let b = ProgressBar::new_spinner();
        b.set_style(
            ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        b
    } else {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {percent:>3}%  {msg}  ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    bar.set_draw_target(ProgressDrawTarget::stderr());
    Some(bar)
}

/// What a signal does: before the event loop starts (`SETUP`) there is nothing to save, and
/// a set-up can take minutes (random insertion of 10⁵ discs at φ = 0.55 takes two to end in an
/// error) that the flag, looked at only by the loop, would make a signal wait for; once it runs
/// (`RUNNING`) a signal sets the flag and the run stops at its next look (a few ms), writing
/// what it has. Repeated signals change nothing then: `timeout` and some batch systems send
/// one to the process and one to its group.
struct Signals {
    phase: AtomicU8,
    stop: AtomicBool,
}

const SETUP: u8 = 0;
const RUNNING: u8 = 1;
const EXITING: u8 = 2;

/// Installs the SIGINT/SIGTERM handler ([`Signals`]). A signal during the set-up removes the
/// temporary files of the outputs opened so far (`temporaries`) and exits with code 130.
fn install_signals(temporaries: Vec<PathBuf>) -> Arc<Signals> {
    let signals = Arc::new(Signals {
        phase: AtomicU8::new(SETUP),
        stop: AtomicBool::new(false),
    });
    let s = signals.clone();
    // A second installation in the same process (tests) is not an error worth reporting.
    let _ = ctrlc::set_handler(move || {
        match s
            .phase
            .compare_exchange(SETUP, EXITING, Ordering::SeqCst, Ordering::SeqCst)
        {
            Ok(_) => {
                for t in &temporaries {
                    let _ = std::fs::remove_file(t);
                }
                eprintln!(
                    "edmd: interrupted during the set-up, before any event: nothing to write"
                );
                std::process::exit(130);
            }
            Err(_) => s.stop.store(true, Ordering::Relaxed),
        }
    });
    signals
}

fn default_checkpoint(scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into());
    PathBuf::from(format!("{stem}.checkpoint.json"))
}

/// Runs a scene of any dimension with `request`.
pub fn run_any(dim: u64, text: &str, request: Request<'_>) -> Result<RunOutput, Failure> {
    match dim {
        1 => Ok(edmd_1d::run_scene_with(text, request)?),
        2 => Ok(edmd_2d::run_scene_with(text, request)?),
        d => Err(Failure::Input(EdmdError::scene(
            "dimension",
            format!("must be 1 or 2, got {d}"),
        ))),
    }
}

pub fn command(args: &[String]) -> Result<ExitCode, Failure> {
    let a = parse(args)?;
    let (text, dim, value) = read_scene(&a.scene)?;
    let spec = output_spec(&a, &value)?;
    check_distinct(&a, &spec)?;
    // Written at the end: a folder that is not there fails now, not after the run.
    if let Some(path) = &a.summary {
        edmd_core::io::check_writable(path)?;
    }
    let temporaries = streamed(&spec)
        .map(|(_, p)| edmd_core::io::temporary_path(p))
        .collect();
    let mut watch = Watch {
        bar: progress_bar(a.progress, &value),
        signals: install_signals(temporaries),
    };
    let request = Request {
        events_csv: spec.events.clone(),
        stop_at: a.until,
        outputs: Outputs {
            samplers: samplers(&spec)?,
            thermo: spec.thermo.as_ref().map(|t| (t.file.clone(), t.every)),
            restart: spec.restart.as_ref().map(|r| (r.file.clone(), r.every)),
            checkpoint: Some(
                a.checkpoint
                    .clone()
                    .unwrap_or_else(|| default_checkpoint(&a.scene)),
            ),
            scene: Some(value.clone()),
            monitor: Some(&mut watch),
        },
    };
    let out = run_any(dim, &text, request)?;
    if let Some(bar) = &watch.bar {
        bar.finish_and_clear();
    }
    if let Some(path) = &a.summary {
        let mut bytes = serde_json::to_vec_pretty(&Value::Object(out.summary.clone()))
            .map_err(|e| Failure::Output(EdmdError::Parse(e.to_string())))?;
        bytes.push(b'\n');
        edmd_core::io::write_atomic(path, &bytes)?;
    }
    if !a.quiet {
        print_summary(&a.scene, &out);
    }
    if out.interrupted {
        eprintln!(
            "edmd: interrupted at t = {}; checkpoint written to {} (continue with `edmd run` on it)",
            out.summary.get("time").and_then(Value::as_f64).unwrap_or(f64::NAN),
            out.restart_file
                .as_ref()
                .map_or("nowhere".into(), |p| p.display().to_string())
        );
        return Ok(ExitCode::from(130));
    }
    if out.status != edmd_core::Status::Completed {
        if let Some(m) = out.summary.get("message").and_then(Value::as_str) {
            eprintln!("edmd: stopped early: {m}");
        }
        return Ok(ExitCode::from(3));
    }
    Ok(ExitCode::SUCCESS)
}

fn print_summary(scene: &Path, out: &RunOutput) {
    let s = &out.summary;
    let num = |k: &str| s.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
    let ke0 = num("kinetic_energy_initial");
    let ke1 = num("kinetic_energy_final");
    let status = s.get("status").and_then(Value::as_str).unwrap_or("?");
    println!("{}: {status}", scene.display());
    println!(
        "  time {:.6}   collisions {} (pair {}, wall {})   events {}",
        num("time"),
        out.counts.collisions(),
        out.counts.pair,
        out.counts.wall,
        out.counts.events
    );
    // No ratio to a start without kinetic energy (0/0).
    if ke0 > 0.0 {
        println!(
            "  kinetic energy {ke0:.6e} -> {ke1:.6e} (ratio {:.6e})",
            ke1 / ke0
        );
    } else {
        println!("  kinetic energy {ke0:.6e} -> {ke1:.6e}");
    }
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
