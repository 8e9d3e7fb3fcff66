//! `edmd view`: one self-contained HTML page (no network, no CDN) that plays a run on a
//! canvas: play/pause, a time slider, a speed control, particles coloured by speed.
//!
//! The page keeps its state in `window.edmd` (`frame`, `playing`, `advanced`: frames shown
//! since play was pressed) and mirrors it on `<body data-frame=… data-advanced=…
//! data-playing=…>`, so a headless browser can check that it plays. Opening the page with
//! `#play` presses play on load (what the Chromium test does).

use crate::render::{frame_range, frames_arg, frames_at, spread, time_arg, time_range};
use crate::{read_scene, Failure};
use edmd_core::output::Frame;
use edmd_core::EdmdError;
use serde_json::{json, Value};
use std::path::PathBuf;
use std::process::ExitCode;

/// Rounds to 6 significant digits to keep the page small.
fn short(x: f64) -> Value {
    if x == 0.0 || !x.is_finite() {
        return json!(0.0);
    }
    let digits = 5 - x.abs().log10().floor() as i32;
    let p = 10f64.powi(digits.clamp(-300, 300));
    json!((x * p).round() / p)
}

/// The trajectory as the page's JSON.
pub fn data(frames: &[Frame]) -> Value {
    let first = frames.first();
    let vmax = frames
        .iter()
        .flat_map(|f| (0..f.len()).map(move |k| f.speed(k)))
        .fold(0.0, f64::max);
    json!({
        "dimension": first.map_or(1, |f| f.dimension),
        "box": first.map_or(vec![1.0, 1.0], |f| vec![f.box_lengths[0], f.box_lengths[1]]),
        "periodic": first.map_or(vec![false, false], |f| vec![f.periodic[0], f.periodic[1]]),
        "walls": first.map_or(vec![false, false], |f| vec![f.walls[0][0], f.walls[0][1]]),
        "radii": first.map_or(Vec::new(), |f| f.radii.iter().map(|&r| short(r)).collect()),
        "vmax": if vmax > 0.0 { vmax } else { 1.0 },
        "frames": frames.iter().map(|f| json!({
            "t": f.time,
            "x": f.positions.iter().map(|p| short(p[0])).collect::<Vec<_>>(),
            "y": f.positions.iter().map(|p| short(p[1])).collect::<Vec<_>>(),
            "s": (0..f.len()).map(|k| short(f.speed(k))).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

/// The page.
pub fn page(title: &str, frames: &[Frame]) -> String {
    let data = data(frames).to_string().replace("</", "<\\/");
    let title = title
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    TEMPLATE
        .replace("{{TITLE}}", &title)
        .replace("{{DATA}}", &data)
}

pub fn command(args: &[String]) -> Result<ExitCode, Failure> {
    let mut input = None;
    let (mut from, mut to, mut count, mut out) = (None, None, None, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--from" => from = Some(time_arg("--from", it.next())?),
            "--to" => to = Some(time_arg("--to", it.next())?),
            "--frames" => count = Some(frames_arg(it.next())?),
            "-o" | "--output" => {
                out =
                    Some(PathBuf::from(it.next().ok_or_else(|| {
                        Failure::Usage("-o needs a file name".into())
                    })?))
            }
            f if f.starts_with('-') => return Err(Failure::Usage(format!("unknown option `{f}`"))),
            s => {
                if input.replace(PathBuf::from(s)).is_some() {
                    return Err(Failure::Usage("give one scene or trajectory".into()));
                }
            }
        }
    }
    if let (Some(t0), Some(t1)) = (from, to) {
        time_range(t0, t1)?;
    }
    let input =
        input.ok_or_else(|| Failure::Usage("view needs a scene or an .xyz trajectory".into()))?;
    let out = out.ok_or_else(|| Failure::Usage("view needs -o VIEW.html".into()))?;
    let is_xyz = input
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("xyz") || e.eq_ignore_ascii_case("extxyz"));
    let is_gsd = input
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gsd"));
    // A scene whose run stops early is shown up to there; the exit code says so.
    let mut stopped = None;
    let frames = if is_gsd {
        let mut fs = crate::gsd::read(&input).map_err(Failure::Input)?;
        fs.retain(|f| from.is_none_or(|t| f.time >= t) && to.is_none_or(|t| f.time <= t));
        fs
    } else if is_xyz {
        let text = std::fs::read_to_string(&input).map_err(|e| {
            Failure::Input(EdmdError::Io {
                path: input.display().to_string(),
                message: format!("cannot read the trajectory: {e}"),
            })
        })?;
        let mut fs = edmd_core::output::xyz::read(&text)?;
        fs.retain(|f| from.is_none_or(|t| f.time >= t) && to.is_none_or(|t| f.time <= t));
        fs
    } else {
        let (text, dim, value) = read_scene(&input)?;
        let (t0, t1) = frame_range(from, to, &text, dim, &value)?;
        let taken = frames_at(&text, dim, &spread(t0, t1, count.unwrap_or(300)))?.nonempty()?;
        stopped = taken.stopped;
        taken.frames
    };
    if frames.is_empty() {
        return Err(Failure::Input(EdmdError::Parse(format!(
            "{}: no frames to show",
            input.display()
        ))));
    }
    let title = input
        .file_name()
        .map_or("edmd".into(), |n| n.to_string_lossy().into_owned());
    edmd_core::io::write_atomic(&out, page(&title, &frames).as_bytes())?;
    match stopped {
        Some(e) => Err(Failure::Stopped(e)),
        None => Ok(ExitCode::SUCCESS),
    }
}

const TEMPLATE: &str = r##"<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>edmd view: {{TITLE}}</title>
<style>
 body { font-family: sans-serif; margin: 12px; background: #fafafa; }
 #bar { display: flex; gap: 10px; align-items: center; margin: 8px 0; }
 #slider { flex: 1; }
 canvas { background: white; border: 1px solid #ccc; }
 #legend { font-size: 12px; color: #444; }
</style></head>
<body data-frame="0" data-advanced="0" data-playing="false">
<h3>edmd view: {{TITLE}}</h3>
<canvas id="c" width="900" height="500"></canvas>
<div id="bar">
 <button id="play">Play</button>
 <input id="slider" type="range" min="0" value="0" step="1">
 <label>speed <select id="speed">
  <option value="0.25">0.25×</option><option value="0.5">0.5×</option>
  <option value="1" selected>1×</option><option value="2">2×</option><option value="4">4×</option>
 </select></label>
 <span id="time">t = 0</span>
</div>
<div id="legend">colour: speed from 0 (dark) to <span id="vmax"></span> (yellow) · frame <span id="frame">0</span> / <span id="count"></span></div>
<script id="data" type="application/json">{{DATA}}</script>
<script>
"use strict";
const D = JSON.parse(document.getElementById("data").textContent);
const S = window.edmd = { frame: 0, playing: false, advanced: 0, frames: D.frames.length, acc: 0 };
const cv = document.getElementById("c"), g = cv.getContext("2d");
const slider = document.getElementById("slider"), play = document.getElementById("play");
const speed = document.getElementById("speed");
slider.max = D.frames.length - 1;
document.getElementById("count").textContent = D.frames.length;
document.getElementById("vmax").textContent = D.vmax.toPrecision(3);
const STOPS = [[68,1,84],[59,82,139],[33,145,140],[94,201,98],[253,231,37]];
function colour(s) {
  s = Math.max(0, Math.min(1, s || 0)) * 4;
  const k = Math.min(3, Math.floor(s)), f = s - k;
  const c = STOPS[k].map((a, i) => Math.round(a + f * (STOPS[k + 1][i] - a)));
  return "rgb(" + c.join(",") + ")";
}
const M = 20, LX = D.box[0], LY = D.dimension >= 2 ? D.box[1] : 0;
let scale = (cv.width - 2 * M) / LX;
if (D.dimension >= 2) { scale = Math.min(scale, (cv.height - 2 * M) / LY); cv.height = Math.round(LY * scale + 2 * M); }
else { cv.height = 120; }
function draw() {
  const f = D.frames[S.frame];
  g.fillStyle = "white"; g.fillRect(0, 0, cv.width, cv.height);
  g.strokeStyle = "#282828"; g.lineWidth = 1;
  if (D.dimension >= 2) { g.strokeRect(M, M, LX * scale, LY * scale); }
  else {
    const y = cv.height / 2;
    g.strokeStyle = "#c8c8c8"; g.beginPath(); g.moveTo(M, y); g.lineTo(M + LX * scale, y); g.stroke();
    g.fillStyle = "#282828";
    if (D.walls[0]) g.fillRect(M - 3, y - 20, 3, 40);
    if (D.walls[1]) g.fillRect(M + LX * scale, y - 20, 3, 40);
  }
  for (let k = 0; k < f.x.length; k++) {
    const x = M + f.x[k] * scale;
    const y = D.dimension >= 2 ? M + (LY - f.y[k]) * scale : cv.height / 2;
    const r = Math.max(D.dimension >= 2 ? 1.5 : 5, (D.radii[k] || 0) * scale);
    g.beginPath(); g.arc(x, y, r, 0, 2 * Math.PI);
    g.fillStyle = colour(f.s[k] / D.vmax); g.fill(); g.strokeStyle = "#282828"; g.stroke();
  }
  slider.value = S.frame;
  document.getElementById("time").textContent = "t = " + f.t.toPrecision(6);
  document.getElementById("frame").textContent = S.frame;
  document.body.dataset.frame = S.frame;
  document.body.dataset.advanced = S.advanced;
  document.body.dataset.playing = S.playing;
}
function tick() {
  if (!S.playing) return;
  S.acc += parseFloat(speed.value);
  while (S.acc >= 1) { S.acc -= 1; S.frame = (S.frame + 1) % D.frames.length; S.advanced++; }
  draw();
  setTimeout(tick, 33);
}
play.onclick = () => {
  S.playing = !S.playing;
  play.textContent = S.playing ? "Pause" : "Play";
  if (S.playing) setTimeout(tick, 33);
  draw();
};
slider.oninput = () => { S.frame = parseInt(slider.value, 10); draw(); };
draw();
if (location.hash === "#play") play.click();
</script>
</body></html>
"##;
