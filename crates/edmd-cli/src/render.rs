//! `edmd render`: pictures of a scene at a time (PNG or SVG), the space–time diagram of a 1D
//! run, and animated GIFs. Drawing is generic over [`Frame`], so it serves every engine that
//! implements `Engine::frame`; 2D stills will go through `edmd_2d::render` once it is wired.

use crate::run::run_any;
use crate::{read_scene, Failure};
use edmd_core::output::{Frame, FrameCollector, Schedule};
use edmd_core::runner::{Outputs, Request, Sampler};
use edmd_core::{EdmdError, Status};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// An RGB raster.
pub struct Canvas {
    w: usize,
    h: usize,
    px: Vec<[u8; 3]>,
}

const WHITE: [u8; 3] = [255, 255, 255];
const INK: [u8; 3] = [40, 40, 40];
const GREY: [u8; 3] = [200, 200, 200];

impl Canvas {
    fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            px: vec![WHITE; w * h],
        }
    }

    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            self.px[y as usize * self.w + x as usize] = c;
        }
    }

    fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: [u8; 3]) {
        for y in y0.round() as i64..=y1.round() as i64 {
            for x in x0.round() as i64..=x1.round() as i64 {
                self.set(x, y, c);
            }
        }
    }

    fn disc(&mut self, cx: f64, cy: f64, r: f64, fill: [u8; 3]) {
        let r = r.max(1.5);
        for y in (cy - r).floor() as i64..=(cy + r).ceil() as i64 {
            for x in (cx - r).floor() as i64..=(cx + r).ceil() as i64 {
                let d = ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt();
                if d <= r - 1.0 {
                    self.set(x, y, fill);
                } else if d <= r {
                    self.set(x, y, INK);
                }
            }
        }
    }

    fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: [u8; 3]) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for k in 0..=n {
            let s = k as f64 / n as f64;
            self.set(
                (x0 + s * (x1 - x0)).round() as i64,
                (y0 + s * (y1 - y0)).round() as i64,
                c,
            );
        }
    }

    fn rgb(&self) -> Vec<u8> {
        self.px.iter().flatten().copied().collect()
    }
}

/// Speed colour map (viridis-like), `s` in [0, 1].
pub fn colour(s: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    } * 4.0;
    let k = (s.floor() as usize).min(3);
    let f = s - k as f64;
    std::array::from_fn(|i| (STOPS[k][i] + f * (STOPS[k + 1][i] - STOPS[k][i])).round() as u8)
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// Where the picture of a frame maps world coordinates: scale and offsets, and the height of
/// the world region in pixels (a 1D line gets a strip).
struct View {
    scale: f64,
    x0: f64,
    y0: f64,
    w: usize,
    h: usize,
}

const MARGIN: f64 = 20.0;

fn view_of(f: &Frame, width: usize) -> View {
    let [lx, ly, _] = f.box_lengths;
    let scale = (width as f64 - 2.0 * MARGIN) / lx.max(1e-300);
    let world_h = if f.dimension >= 2 { ly * scale } else { 60.0 };
    View {
        scale,
        x0: MARGIN,
        y0: MARGIN,
        w: width,
        h: (world_h + 2.0 * MARGIN).round() as usize,
    }
}

impl View {
    fn px(&self, f: &Frame, p: &[f64; 3]) -> (f64, f64) {
        let x = self.x0 + p[0] * self.scale;
        let y = if f.dimension >= 2 {
            self.y0 + (f.box_lengths[1] - p[1]) * self.scale
        } else {
            self.h as f64 / 2.0
        };
        (x, y)
    }
}

fn bead_px(f: &Frame, k: usize, v: &View) -> f64 {
    let r = f.radii.get(k).copied().unwrap_or(0.0) * v.scale;
    if f.dimension >= 2 {
        r.max(1.5)
    } else {
        r.max(5.0)
    }
}

/// Draws one frame (discs coloured by speed, `vmax` the top of the scale).
pub fn raster(f: &Frame, vmax: f64, width: usize) -> Canvas {
    let v = view_of(f, width);
    let mut c = Canvas::new(v.w, v.h);
    let right = v.x0 + f.box_lengths[0] * v.scale;
    if f.dimension >= 2 {
        let bottom = v.y0 + f.box_lengths[1] * v.scale;
        c.line(v.x0, v.y0, right, v.y0, INK);
        c.line(v.x0, bottom, right, bottom, INK);
        c.line(v.x0, v.y0, v.x0, bottom, INK);
        c.line(right, v.y0, right, bottom, INK);
    } else {
        let mid = v.h as f64 / 2.0;
        c.line(v.x0, mid, right, mid, GREY);
        if f.walls[0][0] {
            c.rect(v.x0 - 3.0, mid - 20.0, v.x0, mid + 20.0, INK);
        }
        if f.walls[0][1] {
            c.rect(right, mid - 20.0, right + 3.0, mid + 20.0, INK);
        }
    }
    for k in 0..f.len() {
        let (x, y) = v.px(f, &f.positions[k]);
        c.disc(x, y, bead_px(f, k, &v), colour(f.speed(k) / vmax));
    }
    c
}

/// The same picture as SVG.
pub fn svg(f: &Frame, vmax: f64, width: usize) -> String {
    let v = view_of(f, width);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
        v.w, v.h, v.w, v.h
    );
    let right = v.x0 + f.box_lengths[0] * v.scale;
    if f.dimension >= 2 {
        let _ = writeln!(
            s,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#282828\"/>",
            v.x0,
            v.y0,
            right - v.x0,
            f.box_lengths[1] * v.scale
        );
    } else {
        let mid = v.h as f64 / 2.0;
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{mid}\" x2=\"{right}\" y2=\"{mid}\" stroke=\"#c8c8c8\"/>",
            v.x0
        );
        for (x, wall) in [(v.x0 - 1.5, f.walls[0][0]), (right + 1.5, f.walls[0][1])] {
            if wall {
                let _ = writeln!(s, "<line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"#282828\" stroke-width=\"3\"/>", mid - 20.0, mid + 20.0);
            }
        }
    }
    for k in 0..f.len() {
        let (x, y) = v.px(f, &f.positions[k]);
        let _ = writeln!(
            s,
            "<circle cx=\"{x:.2}\" cy=\"{y:.2}\" r=\"{:.2}\" fill=\"{}\" stroke=\"#282828\"/>",
            bead_px(f, k, &v),
            hex(colour(f.speed(k) / vmax))
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"14\" font-family=\"sans-serif\" font-size=\"12\">t = {:.4}</text>\n</svg>",
        v.x0, f.time
    );
    s
}

/// The space–time diagram of a 1D run: position across, time upwards, one line per bead.
pub fn spacetime_svg(frames: &[Frame]) -> String {
    let (w, h) = (800.0, 600.0);
    let (l, b) = (60.0, 40.0);
    let Some(first) = frames.first() else {
        return String::new();
    };
    let lx = first.box_lengths[0];
    let t0 = first.time;
    let t1 = frames.last().map_or(t0, |f| f.time).max(t0 + 1e-300);
    let (xmin, xmax) = frames
        .iter()
        .flat_map(|f| f.positions.iter())
        .fold((0.0f64, lx), |(a, z), p| (a.min(p[0]), z.max(p[0])));
    let sx = |x: f64| l + (x - xmin) / (xmax - xmin).max(1e-300) * (w - l - 20.0);
    let sy = |t: f64| h - b - (t - t0) / (t1 - t0) * (h - b - 20.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for (x, wall) in [(0.0, first.walls[0][0]), (lx, first.walls[0][1])] {
        if wall {
            let _ = writeln!(s, "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#282828\" stroke-width=\"3\"/>", sx(x), sy(t0), sy(t1));
        }
    }
    let n = first.len();
    for k in 0..n {
        let mut d = String::new();
        for (j, f) in frames.iter().enumerate() {
            if let Some(p) = f.positions.get(k) {
                let _ = write!(
                    d,
                    "{}{:.2},{:.2} ",
                    if j == 0 { 'M' } else { 'L' },
                    sx(p[0]),
                    sy(f.time)
                );
            }
        }
        let c = colour(k as f64 / (n.max(2) - 1) as f64);
        let _ = writeln!(
            s,
            "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.2\"/>",
            hex(c)
        );
    }
    let _ = writeln!(
        s,
        "<line x1=\"{l}\" y1=\"{0}\" x2=\"{1}\" y2=\"{0}\" stroke=\"black\"/>\n<line x1=\"{l}\" y1=\"{0}\" x2=\"{l}\" y2=\"20\" stroke=\"black\"/>",
        h - b,
        w - 20.0
    );
    let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"13\" text-anchor=\"middle\">position x</text>", (l + w) / 2.0, h - 8.0);
    let _ = writeln!(s, "<text x=\"16\" y=\"{}\" font-family=\"sans-serif\" font-size=\"13\" transform=\"rotate(-90 16 {})\" text-anchor=\"middle\">time t</text>", h / 2.0, h / 2.0);
    for (t, anchor) in [(t0, "start"), (t1, "end")] {
        let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"11\" text-anchor=\"end\">{t:.3}</text><!-- {anchor} -->", l - 4.0, sy(t) + 4.0);
    }
    for x in [xmin, xmax] {
        let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"11\" text-anchor=\"middle\">{x:.3}</text>", sx(x), h - b + 14.0);
    }
    s.push_str("</svg>\n");
    s
}

/// The space–time diagram as a raster.
pub fn spacetime_raster(frames: &[Frame]) -> Canvas {
    let (w, h) = (800usize, 600usize);
    let mut c = Canvas::new(w, h);
    let Some(first) = frames.first() else {
        return c;
    };
    let lx = first.box_lengths[0];
    let t0 = first.time;
    let t1 = frames.last().map_or(t0, |f| f.time).max(t0 + 1e-300);
    let (xmin, xmax) = frames
        .iter()
        .flat_map(|f| f.positions.iter())
        .fold((0.0f64, lx), |(a, z), p| (a.min(p[0]), z.max(p[0])));
    let sx = |x: f64| 60.0 + (x - xmin) / (xmax - xmin).max(1e-300) * (w as f64 - 80.0);
    let sy = |t: f64| h as f64 - 40.0 - (t - t0) / (t1 - t0) * (h as f64 - 60.0);
    c.line(60.0, h as f64 - 40.0, w as f64 - 20.0, h as f64 - 40.0, INK);
    c.line(60.0, h as f64 - 40.0, 60.0, 20.0, INK);
    let n = first.len();
    for k in 0..n {
        let col = colour(k as f64 / (n.max(2) - 1) as f64);
        for pair in frames.windows(2) {
            if let (Some(a), Some(b)) = (pair[0].positions.get(k), pair[1].positions.get(k)) {
                c.line(sx(a[0]), sy(pair[0].time), sx(b[0]), sy(pair[1].time), col);
            }
        }
    }
    c
}

fn png_bytes(c: &Canvas) -> Result<Vec<u8>, Failure> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, c.w as u32, c.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let err = |e: png::EncodingError| Failure::Output(EdmdError::Parse(format!("png: {e}")));
        let mut wr = enc.write_header().map_err(err)?;
        wr.write_image_data(&c.rgb()).map_err(err)?;
    }
    Ok(out)
}

fn gif_bytes(frames: &[Canvas], delay_cs: u16) -> Result<Vec<u8>, Failure> {
    let mut out = Vec::new();
    let Some(first) = frames.first() else {
        return Ok(out);
    };
    let err = |e: gif::EncodingError| Failure::Output(EdmdError::Parse(format!("gif: {e}")));
    {
        let mut enc =
            gif::Encoder::new(&mut out, first.w as u16, first.h as u16, &[]).map_err(err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        for c in frames {
            let mut f = gif::Frame::from_rgb_speed(c.w as u16, c.h as u16, &c.rgb(), 10);
            f.delay = delay_cs;
            enc.write_frame(&f).map_err(err)?;
        }
    }
    Ok(out)
}

/// Writes bytes atomically, mapping the error.
fn save(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    Ok(edmd_core::io::write_atomic(path, bytes)?)
}

/// The start time of a scene (its `time`, 0 by default).
pub fn scene_start(value: &Value) -> f64 {
    value.get("time").and_then(Value::as_f64).unwrap_or(0.0)
}

/// Frames taken from a run, and why it stopped before the last time asked for, if it did.
pub struct Taken {
    /// The frames, one per time reached.
    pub frames: Vec<Frame>,
    /// [`EdmdError::NotReached`] for the last time when the run stopped early (collapse, cap,
    /// stall): the frames up to there are kept, and the command exits 3 after writing them.
    pub stopped: Option<EdmdError>,
}

impl Taken {
    /// Itself, or its stop as the error when the run stopped before taking a single frame.
    pub fn nonempty(self) -> Result<Self, Failure> {
        match (&self.stopped, self.frames.is_empty()) {
            (Some(e), true) => Err(Failure::Stopped(e.clone())),
            _ => Ok(self),
        }
    }
}

/// Runs a scene and takes frames at the given absolute times (increasing).
pub fn frames_at(text: &str, dim: u64, times: &[f64]) -> Result<Taken, Failure> {
    let collector = FrameCollector::default();
    let Some(&last) = times.last() else {
        return Ok(Taken {
            frames: Vec::new(),
            stopped: None,
        });
    };
    let request = Request {
        events_csv: None,
        stop_at: Some(last),
        outputs: Outputs {
            samplers: vec![Sampler {
                schedule: Schedule::Times(times.to_vec()),
                sink: Box::new(collector.clone()),
            }],
            ..Outputs::default()
        },
    };
    let out = run_any(dim, text, request)?;
    let frames = collector
        .frames
        .lock()
        .map(|f| f.clone())
        .unwrap_or_default();
    let stopped = (out.status != Status::Completed && frames.len() < times.len()).then(|| {
        let reason = out.summary.get("message").and_then(Value::as_str);
        EdmdError::NotReached {
            time: last,
            reason: format!(
                "{} ({} of {} frames taken{})",
                reason.unwrap_or(out.status.word()),
                frames.len(),
                times.len(),
                frames
                    .last()
                    .map_or(String::new(), |f| format!(", the last at t = {}", f.time))
            ),
        }
    });
    Ok(Taken { frames, stopped })
}

/// The end of a scene's run: its stop time, or where it ends if it stops otherwise.
pub fn scene_end(text: &str, dim: u64, value: &Value) -> Result<f64, Failure> {
    if let Some(t) = value
        .get("stop")
        .and_then(|s| s.get("time"))
        .and_then(Value::as_f64)
    {
        return Ok(t);
    }
    let out = run_any(dim, text, Request::default())?;
    Ok(out
        .summary
        .get("time")
        .and_then(Value::as_f64)
        .unwrap_or(0.0))
}

/// `K` times spread evenly over `[t0, t1]`.
pub fn spread(t0: f64, t1: f64, k: usize) -> Vec<f64> {
    if k <= 1 || t1 <= t0 {
        return vec![t0];
    }
    (0..k)
        .map(|j| {
            if j + 1 == k {
                t1
            } else {
                t0 + (t1 - t0) * j as f64 / (k - 1) as f64
            }
        })
        .collect()
}

fn max_speed(frames: &[Frame]) -> f64 {
    let v = frames
        .iter()
        .flat_map(|f| (0..f.len()).map(move |k| f.speed(k)))
        .fold(0.0, f64::max);
    if v > 0.0 {
        v
    } else {
        1.0
    }
}

pub(crate) fn time_arg(flag: &str, v: Option<&String>) -> Result<f64, Failure> {
    let v = v.ok_or_else(|| Failure::Usage(format!("{flag} needs a time")))?;
    let t: f64 = v
        .parse()
        .map_err(|_| Failure::Usage(format!("{flag}: `{v}` is not a number")))?;
    if !t.is_finite() {
        return Err(Failure::Usage(format!("{flag} must be finite, got {v}")));
    }
    Ok(t)
}

/// The frames' time range `t0 … t1` as resolved (`--from` and `--to`, or the scene's start and
/// end): an empty one is a usage error, not a single frame at `t0`.
pub(crate) fn time_range(t0: f64, t1: f64) -> Result<(f64, f64), Failure> {
    if t1 < t0 {
        return Err(Failure::Usage(format!(
            "the frames would run from t = {t0} back to t = {t1}: --from must not be later than \
             --to (or the scene's end)"
        )));
    }
    Ok((t0, t1))
}

/// The frames' time range of a scene: `--from` (or the scene's start) to `--to` (or the
/// scene's end), checked by [`time_range`].
pub(crate) fn frame_range(
    from: Option<f64>,
    to: Option<f64>,
    text: &str,
    dim: u64,
    value: &Value,
) -> Result<(f64, f64), Failure> {
    let t0 = from.unwrap_or(scene_start(value));
    let t1 = match to {
        Some(t) => t,
        None => scene_end(text, dim, value)?,
    };
    time_range(t0, t1)
}

pub(crate) fn frames_arg(v: Option<&String>) -> Result<usize, Failure> {
    let v = v.ok_or_else(|| Failure::Usage("--frames needs a count".into()))?;
    match v.parse::<usize>() {
        Ok(k) if (1..=5000).contains(&k) => Ok(k),
        _ => Err(Failure::Usage(format!(
            "--frames must be a whole number from 1 to 5000, got {v}"
        ))),
    }
}

pub fn command(args: &[String]) -> Result<ExitCode, Failure> {
    let mut scene = None;
    let (mut at, mut from, mut to, mut frames) = (None, None, None, None);
    let (mut out, mut animate): (Option<PathBuf>, Option<PathBuf>) = (None, None);
    let mut spacetime = false;
    let mut arrows = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--at" => at = Some(time_arg("--at", it.next())?),
            "--from" => from = Some(time_arg("--from", it.next())?),
            "--to" => to = Some(time_arg("--to", it.next())?),
            "--frames" => frames = Some(frames_arg(it.next())?),
            "-o" | "--output" => {
                out =
                    Some(PathBuf::from(it.next().ok_or_else(|| {
                        Failure::Usage("-o needs a file name".into())
                    })?))
            }
            "--animate" => {
                animate =
                    Some(PathBuf::from(it.next().ok_or_else(|| {
                        Failure::Usage("--animate needs a file name".into())
                    })?))
            }
            "--spacetime" => spacetime = true,
            "--arrows" => arrows = true,
            f if f.starts_with('-') => return Err(Failure::Usage(format!("unknown option `{f}`"))),
            s => {
                if scene.replace(PathBuf::from(s)).is_some() {
                    return Err(Failure::Usage("give one scene file".into()));
                }
            }
        }
    }
    let scene = scene.ok_or_else(|| Failure::Usage("render needs a scene file".into()))?;
    if out.is_none() && animate.is_none() {
        return Err(Failure::Usage(
            "render needs -o OUT.png|OUT.svg or --animate OUT.gif".into(),
        ));
    }
    let (text, dim, value) = read_scene(&scene)?;
    let start = scene_start(&value);
    // A run that stops early still gets its pictures up to there; the exit code says so.
    let mut stopped = None;
    if let Some(gif) = &animate {
        let (t0, t1) = frame_range(from, to, &text, dim, &value)?;
        let taken = frames_at(&text, dim, &spread(t0, t1, frames.unwrap_or(100)))?.nonempty()?;
        let vmax = max_speed(&taken.frames);
        let canvases: Vec<Canvas> = taken.frames.iter().map(|f| raster(f, vmax, 640)).collect();
        save(gif, &gif_bytes(&canvases, 4)?)?;
        stopped = stopped.or(taken.stopped);
    }
    if let Some(out) = &out {
        let ext = out
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("png" | "svg")) {
            return Err(Failure::Usage(format!(
                "-o {}: name the picture .png or .svg",
                out.display()
            )));
        }
        let svg_out = ext.as_deref() == Some("svg");
        if spacetime {
            if dim != 1 {
                return Err(Failure::Usage("--spacetime is for 1D scenes".into()));
            }
            let (t0, t1) = frame_range(from, to, &text, dim, &value)?;
            let taken =
                frames_at(&text, dim, &spread(t0, t1, frames.unwrap_or(600)))?.nonempty()?;
            if svg_out {
                save(out, spacetime_svg(&taken.frames).as_bytes())?;
            } else {
                save(out, &png_bytes(&spacetime_raster(&taken.frames))?)?;
            }
            stopped = stopped.or(taken.stopped);
        } else if dim == 2 {
            let format = if svg_out {
                edmd_2d::Format::Svg
            } else {
                edmd_2d::Format::Png
            };
            save(out, &edmd_2d::render(&text, at, format, arrows)?)?;
        } else {
            let t = at.unwrap_or(start);
            let taken = frames_at(&text, dim, &[t])?.nonempty()?;
            let f = taken.frames.first().ok_or_else(|| {
                Failure::Input(EdmdError::scene(
                    "stop",
                    format!("the run ends before t = {t}"),
                ))
            })?;
            let vmax = max_speed(&taken.frames);
            if svg_out {
                save(out, svg(f, vmax, 800).as_bytes())?;
            } else {
                save(out, &png_bytes(&raster(f, vmax, 800))?)?;
            }
        }
    }
    if let Some(e) = stopped {
        return Err(Failure::Stopped(e));
    }
    Ok(ExitCode::SUCCESS)
}
