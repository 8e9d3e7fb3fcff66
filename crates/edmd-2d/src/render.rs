//! Pictures of a state, drawn like a textbook figure: white background, the box (walls solid,
//! periodic sides dashed), discs filled with a light colour and outlined, optional velocity
//! arrows. SVG is written as text; PNG is rasterised here with anti-aliased coverage (each
//! pixel takes the fraction of it a shape covers, from the signed distance to the shape's edge)
//! and encoded with the `png` crate.

use crate::geometry::{Domain, Vec2};
use edmd_core::{EdmdError, Result};
use std::fmt::Write as _;

/// Output format of [`crate::render`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics (text).
    Svg,
    /// A PNG image, 720 pixels along the longer side of the box.
    Png,
}

/// What a picture shows: the box and the discs at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The box.
    pub domain: Domain,
    /// Disc radius.
    pub radius: f64,
    /// Centres at the instant drawn.
    pub positions: Vec<Vec2>,
    /// Velocities.
    pub velocities: Vec<Vec2>,
}

const FILL: [u8; 3] = [0xa6, 0xce, 0xe3];
const STROKE: [u8; 3] = [0x1f, 0x4e, 0x79];
const BOX: [u8; 3] = [0x00, 0x00, 0x00];
const ARROW: [u8; 3] = [0xc0, 0x39, 0x2b];
const LONG_SIDE_PX: f64 = 720.0;
const MARGIN_PX: f64 = 16.0;

/// Pixel geometry shared by both formats, so the SVG and the PNG show the same picture.
struct Layout {
    scale: f64,
    width: usize,
    height: usize,
    ly: f64,
    disc_stroke: f64,
    box_stroke: f64,
    arrow_stroke: f64,
    /// Arrow length per unit velocity: the rms speed draws one diameter.
    arrow_time: f64,
}

impl Layout {
    fn new(s: &Snapshot) -> Self {
        let [lx, ly] = s.domain.size;
        let scale = LONG_SIDE_PX / lx.max(ly);
        let n = s.velocities.len().max(1) as f64;
        let v_rms = (s.velocities.iter().map(|v| v.norm_squared()).sum::<f64>() / n).sqrt();
        Self {
            scale,
            width: (lx * scale + 2.0 * MARGIN_PX).ceil() as usize,
            height: (ly * scale + 2.0 * MARGIN_PX).ceil() as usize,
            ly,
            disc_stroke: (0.08 * s.radius * scale).clamp(1.0, 3.0),
            box_stroke: 2.0,
            arrow_stroke: (0.06 * s.radius * scale).clamp(1.0, 2.5),
            arrow_time: if v_rms > 0.0 {
                2.0 * s.radius / v_rms
            } else {
                0.0
            },
        }
    }

    /// Pixel coordinates of a point of the box (y up in the box, down in the picture).
    fn px(&self, p: Vec2) -> (f64, f64) {
        (
            MARGIN_PX + p.x * self.scale,
            MARGIN_PX + (self.ly - p.y) * self.scale,
        )
    }

    /// Every copy of each disc that shows inside the box: on a periodic axis, a disc cut by
    /// an edge also shows on the opposite side.
    fn copies(&self, s: &Snapshot) -> Vec<Vec2> {
        let mut out = Vec::with_capacity(s.positions.len());
        for &p in &s.positions {
            let shifts = |a: usize| -> Vec<f64> {
                let mut v = vec![0.0];
                if s.domain.is_periodic(a) {
                    let l = s.domain.size[a];
                    if p[a] < s.radius {
                        v.push(l);
                    }
                    if p[a] > l - s.radius {
                        v.push(-l);
                    }
                }
                v
            };
            for sy in shifts(1) {
                for &sx in &shifts(0) {
                    out.push(p + Vec2::new(sx, sy));
                }
            }
        }
        out
    }

    /// Each arrow as (tail, tip, head corner, head corner) in pixels.
    fn arrows(&self, s: &Snapshot) -> Vec<[(f64, f64); 4]> {
        let mut out = Vec::new();
        for (p, v) in s.positions.iter().zip(&s.velocities) {
            let (x0, y0) = self.px(*p);
            let (x1, y1) = self.px(*p + *v * self.arrow_time);
            let (dx, dy) = (x1 - x0, y1 - y0);
            let len = (dx * dx + dy * dy).sqrt();
            if len < 2.0 {
                continue;
            }
            let (ux, uy) = (dx / len, dy / len);
            let head = (0.35 * len).min(0.6 * s.radius * self.scale).max(4.0);
            let half = 0.45 * head;
            let (bx, by) = (x1 - ux * head, y1 - uy * head);
            out.push([
                (x0, y0),
                (x1, y1),
                (bx - uy * half, by + ux * half),
                (bx + uy * half, by - ux * half),
            ]);
        }
        out
    }
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The picture as SVG text.
pub fn svg(s: &Snapshot, arrows: bool) -> String {
    let l = Layout::new(s);
    let mut o = String::new();
    let (w, h) = (l.width, l.height);
    let (x0, y0) = l.px(Vec2::new(0.0, s.domain.size[1]));
    let (x1, y1) = l.px(Vec2::new(s.domain.size[0], 0.0));
    // Writing to a String cannot fail.
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    );
    let _ = writeln!(o, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        o,
        r#"<clipPath id="box"><rect x="{x0:.2}" y="{y0:.2}" width="{:.2}" height="{:.2}"/></clipPath>"#,
        x1 - x0,
        y1 - y0
    );
    let _ = writeln!(
        o,
        r#"<g clip-path="url(#box)" fill="{}" stroke="{}" stroke-width="{:.2}">"#,
        hex(FILL),
        hex(STROKE),
        l.disc_stroke
    );
    let r = s.radius * l.scale - 0.5 * l.disc_stroke;
    for p in l.copies(s) {
        let (cx, cy) = l.px(p);
        let _ = writeln!(o, r#"<circle cx="{cx:.2}" cy="{cy:.2}" r="{r:.2}"/>"#);
    }
    let _ = writeln!(o, "</g>");
    let dash = |a: usize| {
        if s.domain.is_periodic(a) {
            r#" stroke-dasharray="8 6""#
        } else {
            ""
        }
    };
    let stroke = format!(
        r#"stroke="{}" stroke-width="{:.1}" stroke-linecap="square""#,
        hex(BOX),
        l.box_stroke
    );
    // Left and right sides bound x; bottom and top bound y.
    for (xa, ya, xb, yb, axis) in [
        (x0, y0, x0, y1, 0),
        (x1, y0, x1, y1, 0),
        (x0, y1, x1, y1, 1),
        (x0, y0, x1, y0, 1),
    ] {
        let _ = writeln!(
            o,
            r#"<line x1="{xa:.2}" y1="{ya:.2}" x2="{xb:.2}" y2="{yb:.2}" {stroke}{}/>"#,
            dash(axis)
        );
    }
    if arrows {
        let c = hex(ARROW);
        for [t, tip, a, b] in l.arrows(s) {
            let _ = writeln!(
                o,
                r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{c}" stroke-width="{:.2}"/>"#,
                t.0,
                t.1,
                0.5 * (a.0 + b.0),
                0.5 * (a.1 + b.1),
                l.arrow_stroke
            );
            let _ = writeln!(
                o,
                r#"<polygon points="{:.2},{:.2} {:.2},{:.2} {:.2},{:.2}" fill="{c}"/>"#,
                tip.0, tip.1, a.0, a.1, b.0, b.1
            );
        }
    }
    o.push_str("</svg>\n");
    o
}

/// An RGB canvas of floating-point colours, painted with coverage-weighted blending.
struct Canvas {
    w: usize,
    h: usize,
    rgb: Vec<[f32; 3]>,
    /// Pixels outside `[x0, x1) × [y0, y1)` are not painted while a clip is set.
    clip: Option<(f64, f64, f64, f64)>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            rgb: vec![[1.0; 3]; w * h],
            clip: None,
        }
    }

    #[inline]
    fn blend(&mut self, x: usize, y: usize, c: [u8; 3], cov: f64) {
        if cov <= 0.0 {
            return;
        }
        if let Some((x0, y0, x1, y1)) = self.clip {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            if px < x0 || px >= x1 || py < y0 || py >= y1 {
                return;
            }
        }
        let a = cov.min(1.0) as f32;
        let p = &mut self.rgb[y * self.w + x];
        for k in 0..3 {
            p[k] = p[k] * (1.0 - a) + a * f32::from(c[k]) / 255.0;
        }
    }

    /// Paints `cov(px, py)` (pixel centre) over the pixels of a bounding box.
    fn paint(&mut self, bbox: (f64, f64, f64, f64), c: [u8; 3], cov: impl Fn(f64, f64) -> f64) {
        let x0 = bbox.0.floor().max(0.0) as usize;
        let y0 = bbox.1.floor().max(0.0) as usize;
        let x1 = (bbox.2.ceil().max(0.0) as usize).min(self.w);
        let y1 = (bbox.3.ceil().max(0.0) as usize).min(self.h);
        for y in y0..y1 {
            for x in x0..x1 {
                let v = cov(x as f64 + 0.5, y as f64 + 0.5);
                self.blend(x, y, c, v);
            }
        }
    }

    fn disc(&mut self, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
        let b = (cx - r - 1.0, cy - r - 1.0, cx + r + 1.0, cy + r + 1.0);
        self.paint(b, c, |x, y| {
            (r - ((x - cx).powi(2) + (y - cy).powi(2)).sqrt() + 0.5).clamp(0.0, 1.0)
        });
    }

    fn ring(&mut self, cx: f64, cy: f64, r: f64, width: f64, c: [u8; 3]) {
        let o = r + width;
        let b = (cx - o - 1.0, cy - o - 1.0, cx + o + 1.0, cy + o + 1.0);
        self.paint(b, c, |x, y| {
            let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt();
            (0.5 * width - (d - r).abs() + 0.5).clamp(0.0, 1.0)
        });
    }

    fn segment(&mut self, a: (f64, f64), b: (f64, f64), width: f64, c: [u8; 3], dash: Option<f64>) {
        let pad = width + 1.0;
        let bb = (
            a.0.min(b.0) - pad,
            a.1.min(b.1) - pad,
            a.0.max(b.0) + pad,
            a.1.max(b.1) + pad,
        );
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = (dx * dx + dy * dy).max(1e-12);
        let len = len2.sqrt();
        self.paint(bb, c, |x, y| {
            let t = (((x - a.0) * dx + (y - a.1) * dy) / len2).clamp(0.0, 1.0);
            if let Some(period) = dash {
                // Dashes of 8 px every `period` px along the line.
                if (t * len) % period > 8.0 {
                    return 0.0;
                }
            }
            let (qx, qy) = (a.0 + t * dx, a.1 + t * dy);
            let d = ((x - qx).powi(2) + (y - qy).powi(2)).sqrt();
            (0.5 * width - d + 0.5).clamp(0.0, 1.0)
        });
    }

    fn triangle(&mut self, p: [(f64, f64); 3], c: [u8; 3]) {
        let bb = (
            p.iter().map(|q| q.0).fold(f64::INFINITY, f64::min) - 1.0,
            p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min) - 1.0,
            p.iter().map(|q| q.0).fold(f64::NEG_INFINITY, f64::max) + 1.0,
            p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max) + 1.0,
        );
        // Orientation, so every edge normal points outwards.
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        let sign = if area >= 0.0 { 1.0 } else { -1.0 };
        self.paint(bb, c, |x, y| {
            let mut sd = f64::NEG_INFINITY;
            for k in 0..3 {
                let (a, b) = (p[k], p[(k + 1) % 3]);
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let el = (ex * ex + ey * ey).sqrt().max(1e-12);
                // Signed distance to the edge's line, negative on the triangle's side.
                let d = sign * ((x - a.0) * ey - (y - a.1) * ex) / el;
                sd = sd.max(d);
            }
            (0.5 - sd).clamp(0.0, 1.0)
        });
    }

    fn into_rgb8(self) -> Vec<u8> {
        self.rgb
            .iter()
            .flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
            .collect()
    }
}

/// The picture as PNG bytes.
pub fn png(s: &Snapshot, arrows: bool) -> Result<Vec<u8>> {
    let l = Layout::new(s);
    let mut c = Canvas::new(l.width, l.height);
    let (x0, y0) = l.px(Vec2::new(0.0, s.domain.size[1]));
    let (x1, y1) = l.px(Vec2::new(s.domain.size[0], 0.0));
    c.clip = Some((x0, y0, x1, y1));
    let r = s.radius * l.scale;
    let ring = r - 0.5 * l.disc_stroke;
    for p in l.copies(s) {
        let (cx, cy) = l.px(p);
        c.disc(cx, cy, ring, FILL);
        c.ring(cx, cy, ring, l.disc_stroke, STROKE);
    }
    c.clip = None;
    let dash = |a: usize| s.domain.is_periodic(a).then_some(14.0);
    c.segment((x0, y0), (x0, y1), l.box_stroke, BOX, dash(0));
    c.segment((x1, y0), (x1, y1), l.box_stroke, BOX, dash(0));
    c.segment((x0, y1), (x1, y1), l.box_stroke, BOX, dash(1));
    c.segment((x0, y0), (x1, y0), l.box_stroke, BOX, dash(1));
    if arrows {
        for [t, tip, a, b] in l.arrows(s) {
            let base = (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1));
            c.segment(t, base, l.arrow_stroke, ARROW, None);
            c.triangle([tip, a, b], ARROW);
        }
    }
    let (w, h) = (l.width as u32, l.height as u32);
    let data = c.into_rgb8();
    let mut out = Vec::new();
    let err = |e: png::EncodingError| EdmdError::Io {
        path: "<png image>".into(),
        message: e.to_string(),
    };
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(err)?;
        wr.write_image_data(&data).map_err(err)?;
        wr.finish().map_err(err)?;
    }
    Ok(out)
}
