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
#[derive(Debug)]
pub struct XyzWriter {
    file: AtomicFile,
    frames: u64,
}

impl XyzWriter {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<Self> {
        Ok(Self {
            file: AtomicFile::create(path)?,
            frames: 0,
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }
}

/// Writes `x` with the shortest digits that read back to the same `f64` (serde_json's fast
/// formatter; non-finite values as Rust writes them).
#[inline]
fn num(w: &mut impl Write, x: f64) -> std::io::Result<()> {
    if x.is_finite() {
        serde_json::to_writer(&mut *w, &x).map_err(std::io::Error::other)
    } else {
        write!(w, "{x:?}")
    }
}

/// Writes one frame to `w`.
pub fn write_frame(w: &mut impl Write, f: &Frame) -> std::io::Result<()> {
    let [lx, ly, lz] = f.box_lengths;
    let flag = |p: bool| if p { 'T' } else { 'F' };
    writeln!(w, "{}", f.len())?;
    writeln!(
        w,
        "Lattice=\"{lx:?} 0.0 0.0 0.0 {ly:?} 0.0 0.0 0.0 {lz:?}\" \
         Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1 Time={:?} pbc=\"{} {} {}\"",
        f.time,
        flag(f.periodic[0]),
        flag(f.periodic[1]),
        flag(f.periodic[2])
    )?;
    // Coordinates the engine does not have are 0: written as text once, not formatted.
    let d = f.dimension.clamp(1, 3);
    let vector =
        |w: &mut dyn FnMut(f64) -> std::io::Result<()>, v: &[f64; 3]| -> std::io::Result<()> {
            for &x in &v[..d] {
                w(x)?;
            }
            Ok(())
        };
    let zeros = &" 0.0 0.0"[..4 * (3 - d)];
    let mut line: Vec<u8> = Vec::with_capacity(160);
    // Radii are mostly all equal: format each distinct run of them once.
    let mut radius_text: (u64, Vec<u8>) = (f64::NAN.to_bits(), Vec::new());
    for k in 0..f.len() {
        line.clear();
        line.extend_from_slice(b"X");
        let p = f.positions[k];
        let v = f.velocities.get(k).copied().unwrap_or_default();
        let r = f.radii.get(k).copied().unwrap_or_default();
        {
            let mut put = |x: f64| -> std::io::Result<()> {
                line.push(b' ');
                num(&mut line, x)
            };
            vector(&mut put, &p)?;
        }
        line.extend_from_slice(zeros.as_bytes());
        {
            let mut put = |x: f64| -> std::io::Result<()> {
                line.push(b' ');
                num(&mut line, x)
            };
            vector(&mut put, &v)?;
        }
        line.extend_from_slice(zeros.as_bytes());
        if r.to_bits() != radius_text.0 {
            radius_text.1.clear();
            num(&mut radius_text.1, r)?;
            radius_text.0 = r.to_bits();
        }
        line.push(b' ');
        line.extend_from_slice(&radius_text.1);
        line.push(b'\n');
        w.write_all(&line)?;
    }
    Ok(())
}

impl FrameSink for XyzWriter {
    fn write(&mut self, frame: &Frame) -> Result<()> {
        let path = self.file.path().to_path_buf();
        write_frame(self.file.writer(), frame).map_err(|e| EdmdError::io(&path, &e))?;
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
}
