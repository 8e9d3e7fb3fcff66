//! Extended XYZ trajectories, as OVITO and ASE read them: one block per frame,
//!
//! ```text
//! 3
//! Lattice="10.0 0.0 0.0 0.0 1.0 0.0 0.0 0.0 1.0" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1 Time=0.5 pbc="F F F"
//! X 1.5 0.0 0.0 -0.25 0.0 0.0 0.0
//! …
//! ```
//!
//! Numbers are written with every digit (`f64` round trip). Unused coordinates are 0 and
//! unused box edges 1 (see [`super::Frame::box_lengths`]).

use super::{Frame, FrameSink};
use crate::error::{EdmdError, Result};
use crate::io::AtomicFile;
use std::io::Write;
use std::path::Path;

/// Streams frames into an extended XYZ file that appears under its name at
/// [`FrameSink::commit`].
///
/// Each frame is formatted into one buffer owned by the writer and handed to the file in one
/// `write_all`: text for 10⁴ particles is ~0.6 MB, so building it line by line and copying each
/// line into the file's buffer cost as much as the formatting itself.
#[derive(Debug)]
pub struct XyzWriter {
    file: AtomicFile,
    frames: u64,
    text: Vec<u8>,
}

impl XyzWriter {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<Self> {
        Ok(Self {
            file: AtomicFile::create(path)?,
            frames: 0,
            text: Vec::new(),
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }
}

/// Appends `x` with the shortest digits that read back to the same `f64` (zmij, the formatter
/// serde_json uses, called directly; non-finite values as Rust's `{:?}` writes them).
#[inline]
fn push_num(out: &mut Vec<u8>, digits: &mut zmij::Buffer, x: f64) {
    if x.is_finite() {
        out.extend_from_slice(digits.format_finite(x).as_bytes());
    } else if x.is_nan() {
        out.extend_from_slice(b"NaN");
    } else if x > 0.0 {
        out.extend_from_slice(b"inf");
    } else {
        out.extend_from_slice(b"-inf");
    }
}

/// Appends one frame's text to `out`.
pub fn format_frame(out: &mut Vec<u8>, f: &Frame) {
    use std::fmt::Write as _;
    let [lx, ly, lz] = f.box_lengths;
    let flag = |p: bool| if p { 'T' } else { 'F' };
    let mut header = String::with_capacity(200);
    // Writing into a String cannot fail.
    let _ = write!(
        header,
        "{}\nLattice=\"{lx:?} 0.0 0.0 0.0 {ly:?} 0.0 0.0 0.0 {lz:?}\" \
         Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1 Time={:?} pbc=\"{} {} {}\"\n",
        f.len(),
        f.time,
        flag(f.periodic[0]),
        flag(f.periodic[1]),
        flag(f.periodic[2])
    );
    out.extend_from_slice(header.as_bytes());
    // Columns that do not change are bytes made once: the species, the coordinates the
    // engine does not have (0) and the radius while it stays the same.
    let d = f.dimension.clamp(1, 3);
    let zeros = &b" 0.0 0.0"[..4 * (3 - d)];
    let mut digits = zmij::Buffer::new();
    out.reserve(f.len() * (2 + 2 * (d * 20 + zeros.len()) + 8));
    let mut radius_bits = None;
    let mut radius_text: Vec<u8> = Vec::new();
    for k in 0..f.len() {
        let p = &f.positions[k];
        let v = f.velocities.get(k).copied().unwrap_or_default();
        let r = f.radii.get(k).copied().unwrap_or_default();
        if Some(r.to_bits()) != radius_bits {
            radius_text.clear();
            radius_text.push(b' ');
            push_num(&mut radius_text, &mut digits, r);
            radius_text.push(b'\n');
            radius_bits = Some(r.to_bits());
        }
        out.push(b'X');
        for &x in &p[..d] {
            out.push(b' ');
            push_num(out, &mut digits, x);
        }
        out.extend_from_slice(zeros);
        for &x in &v[..d] {
            out.push(b' ');
            push_num(out, &mut digits, x);
        }
        out.extend_from_slice(zeros);
        out.extend_from_slice(&radius_text);
    }
}

/// Writes one frame to `w`.
pub fn write_frame(w: &mut impl Write, f: &Frame) -> std::io::Result<()> {
    let mut text = Vec::new();
    format_frame(&mut text, f);
    w.write_all(&text)
}

impl FrameSink for XyzWriter {
    fn write(&mut self, frame: &Frame) -> Result<()> {
        self.text.clear();
        format_frame(&mut self.text, frame);
        if let Err(e) = self.file.writer().write_all(&self.text) {
            return Err(EdmdError::io(self.file.path(), &e));
        }
        self.frames += 1;
        Ok(())
    }

    fn commit(self: Box<Self>) -> Result<()> {
        self.file.commit()
    }
}

/// Reads an extended XYZ file written by [`XyzWriter`] (or any with `pos`, and optionally
/// `velo` and `radius`, columns) back into frames: what `edmd view` plays.
pub fn read(text: &str) -> Result<Vec<Frame>> {
    let bad = |line: usize, m: &str| EdmdError::Parse(format!("xyz line {}: {m}", line + 1));
    let lines: Vec<&str> = text.lines().collect();
    let mut frames = Vec::new();
    let mut at = 0;
    while at < lines.len() {
        if lines[at].trim().is_empty() {
            at += 1;
            continue;
        }
        let n: usize = lines[at]
            .trim()
            .parse()
            .map_err(|_| bad(at, "expected the number of particles"))?;
        let header = lines
            .get(at + 1)
            .ok_or_else(|| bad(at + 1, "missing header"))?;
        let mut f = Frame {
            dimension: 3,
            box_lengths: [1.0; 3],
            ..Frame::default()
        };
        let value = |key: &str| -> Option<String> {
            let i = header.find(&format!("{key}="))? + key.len() + 1;
            let rest = &header[i..];
            if let Some(r) = rest.strip_prefix('"') {
                r.split('"').next().map(str::to_owned)
            } else {
                rest.split_whitespace().next().map(str::to_owned)
            }
        };
        if let Some(l) = value("Lattice") {
            let v: Vec<f64> = l
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            if v.len() == 9 {
                f.box_lengths = [v[0], v[4], v[8]];
            }
        }
        if let Some(t) = value("Time") {
            f.time = t.parse().unwrap_or(f64::NAN);
        }
        if let Some(p) = value("pbc") {
            for (k, w) in p.split_whitespace().take(3).enumerate() {
                f.periodic[k] = w.starts_with('T');
            }
        }
        // Column layout from Properties.
        let props = value("Properties").unwrap_or_else(|| "species:S:1:pos:R:3".into());
        let parts: Vec<&str> = props.split(':').collect();
        let (mut col, mut pos, mut velo, mut radius) = (0, None, None, None);
        for c in parts.chunks(3) {
            if c.len() < 3 {
                break;
            }
            let width: usize = c[2].parse().map_err(|_| bad(at + 1, "bad Properties"))?;
            match c[0] {
                "pos" => pos = Some(col),
                "velo" => velo = Some(col),
                "radius" => radius = Some(col),
                _ => {}
            }
            col += width;
        }
        let pos = pos.ok_or_else(|| bad(at + 1, "no pos column"))?;
        for k in 0..n {
            let li = at + 2 + k;
            let line = lines.get(li).ok_or_else(|| bad(li, "frame ends early"))?;
            let w: Vec<&str> = line.split_whitespace().collect();
            let num = |i: usize| -> Result<f64> {
                w.get(i)
                    .and_then(|x| x.parse().ok())
                    .ok_or_else(|| bad(li, "bad number"))
            };
            f.positions.push([num(pos)?, num(pos + 1)?, num(pos + 2)?]);
            f.velocities.push(match velo {
                Some(v) => [num(v)?, num(v + 1)?, num(v + 2)?],
                None => [0.0; 3],
            });
            f.radii.push(match radius {
                Some(r) => num(r)?,
                None => 0.0,
            });
        }
        let flat_z = f.positions.iter().all(|p| p[2] == 0.0);
        let flat_y = f.positions.iter().all(|p| p[1] == 0.0);
        f.dimension = if !flat_z {
            3
        } else if !flat_y {
            2
        } else {
            1
        };
        frames.push(f);
        at += 2 + n;
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_reads_back_bit_for_bit() {
        let f = Frame {
            time: 0.1 + 0.2,
            dimension: 2,
            positions: vec![[1.0 / 3.0, 2.5e-12, 0.0], [7.0, -0.0, 0.0]],
            velocities: vec![[1e300, -2.0, 0.0], [0.0, 1.0 / 7.0, 0.0]],
            radii: vec![0.5, 0.5],
            box_lengths: [10.0, 8.0, 1.0],
            periodic: [true, false, false],
            walls: [[false; 2]; 3],
        };
        let mut out = Vec::new();
        write_frame(&mut out, &f).unwrap();
        write_frame(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        let back = read(&text).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[1], f);
    }

    #[test]
    fn non_finite_numbers_are_written_as_rust_writes_them() {
        let f = Frame {
            time: 1.0,
            dimension: 1,
            positions: vec![[f64::NAN, 0.0, 0.0], [f64::INFINITY, 0.0, 0.0]],
            velocities: vec![[f64::NEG_INFINITY, 0.0, 0.0], [1.0, 0.0, 0.0]],
            radii: vec![f64::NAN, 0.5],
            box_lengths: [10.0, 1.0, 1.0],
            periodic: [false; 3],
            walls: [[false; 2]; 3],
        };
        let mut out = Vec::new();
        write_frame(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[2], "X NaN 0.0 0.0 -inf 0.0 0.0 NaN");
        assert_eq!(lines[3], "X inf 0.0 0.0 1.0 0.0 0.0 0.5");
        let back = read(&text).unwrap();
        assert!(back[0].positions[0][0].is_nan());
        assert_eq!(back[0].velocities[0][0], f64::NEG_INFINITY);
    }
}
