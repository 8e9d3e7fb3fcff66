//! GSD trajectories (HOOMD schema 1.4) through `hoomd-gsd`: what OVITO, the `gsd` Python
//! package and freud read. Positions are stored box-centred, as HOOMD does (`x − L/2`), in
//! `f32`; 1D and 2D systems are written as 2D frames (`configuration/dimensions = 2`, `L_z =
//! 0`). Each frame also logs the exact simulation time as `log/edmd/time` (`f64`).
//!
//! The file is written under a temporary name and renamed into place at commit.

use edmd_core::output::{Frame, FrameSink};
use edmd_core::{EdmdError, Result};
use hoomd_gsd::file_layer::GsdFile;
use std::path::{Path, PathBuf};

/// Streams frames into a GSD file.
///
/// The `f32` arrays are converted into buffers kept from frame to frame and handed to
/// `hoomd-gsd` as plain slices, so that its value-by-value encoder runs a plain copy loop
/// (converting lazily inside it cost ~10 % more per frame, measured with `perf` on a 10⁴-bead
/// run). What remains of a frame's cost (~0.3 ms for 10⁴ particles) is that encoder (~¾) and
/// the write itself; `edmd run` does both on a background thread
/// ([`edmd_core::output::background`]).
pub struct GsdWriter {
    file: Option<GsdFile>,
    path: PathBuf,
    staging: edmd_core::io::Staging,
    step: u64,
    positions: Vec<[f32; 3]>,
    velocities: Vec<[f32; 3]>,
    diameters: Vec<f32>,
}

fn gsd_error(path: &Path, e: impl std::fmt::Display) -> EdmdError {
    EdmdError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

impl GsdWriter {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let staging = edmd_core::io::Staging::for_path(path)?;
        let tmp = staging.write.clone();
        let app = format!("edmd {}", env!("CARGO_PKG_VERSION"));
        let file = GsdFile::create(&tmp, &app, "hoomd", (1, 4)).map_err(|e| gsd_error(path, e))?;
        Ok(Self {
            file: Some(file),
            path: path.to_path_buf(),
            staging,
            step: 0,
            positions: Vec::new(),
            velocities: Vec::new(),
            diameters: Vec::new(),
        })
    }

    fn write_frame(&mut self, f: &Frame) -> std::result::Result<(), String> {
        let file = self.file.as_mut().ok_or("file already closed")?;
        let e = |e: hoomd_gsd::file_layer::WriteError| e.to_string();
        let n = f.len();
        let dims = f.dimension.clamp(2, 3);
        let mut l = f.box_lengths;
        if dims == 2 {
            l[2] = 0.0;
        }
        file.write_scalars("configuration/step", [self.step])
            .map_err(e)?;
        file.write_scalars("configuration/dimensions", [dims as u8])
            .map_err(e)?;
        file.write_scalars(
            "configuration/box",
            [l[0] as f32, l[1] as f32, l[2] as f32, 0.0, 0.0, 0.0],
        )
        .map_err(e)?;
        file.write_scalars("particles/N", [n as u32]).map_err(e)?;
        let mut types = [0u8; 64];
        types[0] = b'A';
        file.write_arrays("particles/types", [types]).map_err(e)?;
        file.write_scalars("particles/typeid", std::iter::repeat_n(0u32, n))
            .map_err(e)?;
        // Box-centred positions; coordinates the engine does not have stay 0.
        let h = f.box_lengths.map(|l| 0.5 * l);
        let centre = |x: f64, k: usize| (x - h[k]) as f32;
        self.positions.clear();
        match f.dimension {
            0 => self.positions.resize(n, [0.0; 3]),
            1 => self
                .positions
                .extend(f.positions.iter().map(|p| [centre(p[0], 0), 0.0, 0.0])),
            2 => self.positions.extend(
                f.positions
                    .iter()
                    .map(|p| [centre(p[0], 0), centre(p[1], 1), 0.0]),
            ),
            _ => self.positions.extend(
                f.positions
                    .iter()
                    .map(|p| [centre(p[0], 0), centre(p[1], 1), centre(p[2], 2)]),
            ),
        }
        self.velocities.clear();
        self.velocities
            .extend(f.velocities.iter().map(|v| v.map(|x| x as f32)));
        self.diameters.clear();
        self.diameters
            .extend(f.radii.iter().map(|r| (2.0 * r) as f32));
        file.write_arrays("particles/position", self.positions.iter().copied())
            .map_err(e)?;
        file.write_arrays("particles/velocity", self.velocities.iter().copied())
            .map_err(e)?;
        file.write_scalars("particles/diameter", self.diameters.iter().copied())
            .map_err(e)?;
        file.write_scalars("log/edmd/time", [f.time]).map_err(e)?;
        file.end_frame().map_err(|e| e.to_string())?;
        self.step += 1;
        Ok(())
    }
}

impl FrameSink for GsdWriter {
    fn write(&mut self, frame: &Frame) -> Result<()> {
        let path = self.path.clone();
        self.write_frame(frame).map_err(|m| gsd_error(&path, m))
    }

    fn commit(mut self: Box<Self>) -> Result<()> {
        let Some(mut f) = self.file.take() else {
            return Ok(());
        };
        // Synced and closed before the rename; a failure removes the temporary file.
        self.staging
            .commit_with(|| {
                let synced = f.sync_all().map_err(std::io::Error::other);
                drop(f);
                synced
            })
            .map_err(|e| EdmdError::io(&self.path, &e))
    }
}

impl Drop for GsdWriter {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            self.staging.discard();
        }
    }
}

/// Reads a GSD file written by [`GsdWriter`] back into frames (positions moved back to the
/// box `[0, L]`, `f32` precision): what `edmd view` plays.
pub fn read(path: &Path) -> Result<Vec<Frame>> {
    check_index(path).map_err(|e| gsd_error(path, format!("not a readable GSD file: {e}")))?;
    let f =
        GsdFile::open(path, hoomd_gsd::file_layer::Mode::Read).map_err(|e| gsd_error(path, e))?;
    let err = |e: hoomd_gsd::file_layer::ReadError| gsd_error(path, e);
    let mut out = Vec::new();
    for k in 0..f.n_frames() {
        let time = match f.iter_scalars::<f64>(k, "log/edmd/time") {
            Ok(mut t) => t.next().unwrap_or(k as f64),
            Err(_) => k as f64,
        };
        let b: Vec<f32> = f
            .iter_scalars::<f32>(k, "configuration/box")
            .map_err(err)?
            .collect();
        let dims = f
            .iter_scalars::<u8>(k, "configuration/dimensions")
            .ok()
            .and_then(|mut d| d.next())
            .unwrap_or(3) as usize;
        let mut l = [1.0f64; 3];
        for (o, x) in l.iter_mut().zip(&b) {
            *o = f64::from(*x);
        }
        let positions: Vec<[f64; 3]> = f
            .iter_arrays::<f32, 3>(k, "particles/position")
            .map_err(err)?
            .map(|p| {
                std::array::from_fn(|i| {
                    if i < dims {
                        f64::from(p[i]) + 0.5 * l[i]
                    } else {
                        f64::from(p[i])
                    }
                })
            })
            .collect();
        let n = positions.len();
        let velocities = match f.iter_arrays::<f32, 3>(k, "particles/velocity") {
            Ok(v) => v
                .map(|p| std::array::from_fn(|i| f64::from(p[i])))
                .collect(),
            Err(_) => vec![[0.0; 3]; n],
        };
        let radii = match f.iter_scalars::<f32>(k, "particles/diameter") {
            Ok(d) => d.map(|x| 0.5 * f64::from(x)).collect(),
            Err(_) => vec![0.5; n],
        };
        if dims == 2 && l[2] == 0.0 {
            l[2] = 1.0;
        }
        let flat_y = positions.iter().all(|p| p[1] == 0.5 * l[1]);
        let mut positions = positions;
        if dims == 2 && flat_y {
            // A 1D run written as 2D: put the beads back on y = 0.
            for p in &mut positions {
                p[1] = 0.0;
            }
        }
        out.push(Frame {
            time,
            dimension: if dims == 2 && flat_y { 1 } else { dims },
            positions,
            velocities,
            radii,
            box_lengths: l,
            periodic: [false; 3],
            walls: [[false; 2]; 3],
        });
    }
    Ok(out)
}

/// Checks a GSD file's header and every entry of its index against the file's length before
/// `hoomd-gsd` reads it: that crate (1.4) asserts instead of erring on a corrupt entry, checks
/// only the entries its binary search visits, and slices its memory map unchecked, so a damaged
/// or truncated file panicked (found by mutating a trajectory: 14 of 196 damaged files). Every
/// sum and product here is checked. A wrong magic number or version is left to the crate, which
/// reports those itself.
fn check_index(path: &Path) -> std::result::Result<(), String> {
    use std::io::{Read, Seek, SeekFrom};
    const MAGIC: u64 = 0x65df_65df_65df_65df;
    let mut file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let len = file.metadata().map_err(|e| e.to_string())?.len();
    let mut header = [0u8; 256];
    if len < 256 {
        return Err(format!("{len} bytes, shorter than a GSD header (256)"));
    }
    file.read_exact(&mut header).map_err(|e| e.to_string())?;
    let word = |k: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&header[8 * k..8 * k + 8]);
        u64::from_ne_bytes(b)
    };
    if word(0) != MAGIC {
        return Ok(());
    }
    let region = |at: u64, count: u64, size: u64, what: &str| {
        count
            .checked_mul(size)
            .and_then(|bytes| at.checked_add(bytes).map(|end| (bytes, end)))
            .filter(|&(_, end)| count > 0 && end <= len)
            .map(|(bytes, _)| bytes)
            .ok_or_else(|| {
                format!(
                    "its {what} ({count} entries at byte {at}) lies outside the file ({len} bytes)"
                )
            })
    };
    let (index_at, index_bytes) = (word(1), region(word(1), word(2), 32, "index")?);
    let (names_at, names_bytes) = (word(3), region(word(3), word(4), 64, "name list")?);
    let read = |file: &mut std::fs::File, at: u64, bytes: u64| {
        let mut buf = vec![0u8; usize::try_from(bytes).map_err(|e| e.to_string())?];
        file.seek(SeekFrom::Start(at)).map_err(|e| e.to_string())?;
        file.read_exact(&mut buf).map_err(|e| e.to_string())?;
        Ok::<_, String>(buf)
    };
    let names = read(&mut file, names_at, names_bytes)?;
    let n_names = names
        .split(|&b| b == 0)
        .take_while(|name| !name.is_empty())
        .count() as u64;
    let index = read(&mut file, index_at, index_bytes)?;
    let (mut last_frame, mut ended) = (0u64, false);
    for (k, e) in index.chunks_exact(32).enumerate() {
        let u64_at = |o: usize| u64::from_ne_bytes(e[o..o + 8].try_into().unwrap_or([0; 8]));
        let (frame, n, location) = (u64_at(0), u64_at(8), u64_at(16));
        let m = u64::from(u32::from_ne_bytes(e[24..28].try_into().unwrap_or([0; 4])));
        let id = u64::from(u16::from_ne_bytes([e[28], e[29]]));
        let (kind, flags) = (e[30], e[31]);
        if location == 0 {
            ended = true;
            continue;
        }
        let size = match kind {
            1 | 5 | 11 => 1,
            2 | 6 => 2,
            3 | 7 | 9 => 4,
            4 | 8 | 10 => 8,
            _ => return Err(format!("index entry {k} has an unknown data type {kind}")),
        };
        let fits = n
            .checked_mul(m)
            .and_then(|x| x.checked_mul(size))
            .and_then(|bytes| location.checked_add(bytes))
            .is_some_and(|end| location >= 256 && end <= len);
        let bad = if ended {
            Some("follows the end of the index".to_string())
        } else if !fits {
            Some(format!(
                "holds {n} × {m} values at byte {location}, outside the file ({len} bytes)"
            ))
        } else if frame < last_frame || frame >= word(2) {
            Some(format!("is of frame {frame}, out of order"))
        } else if id >= n_names || flags != 0 {
            Some(format!("names chunk {id} of {n_names} (flags {flags})"))
        } else {
            None
        };
        if let Some(why) = bad {
            return Err(format!("index entry {k} {why}"));
        }
        last_frame = frame;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::GsdWriter;
    use edmd_core::output::background::Threaded;
    use edmd_core::output::xyz::XyzWriter;
    use edmd_core::output::{FrameSink, Schedule};
    use edmd_core::runner::{Outputs, Request, Sampler};
    use std::path::Path;

    /// 40 discs in a box periodic along x with walls along y, 21 frames.
    const SCENE_2D: &str = r#"{"dimension": 2, "box": {"size": [12.0, 10.0], "x": "periodic",
      "y": "walls"}, "radius": 0.5, "generate": {"count": 40, "positions": "random",
      "velocities": {"maxwell": {"temperature": 1.0}}}, "seed": 5, "stop": {"time": 10.0}}"#;
    /// 30 beads on a line between walls.
    const SCENE_1D: &str = r#"{"dimension": 1, "box": {"length": 40.0}, "radius": 0.5,
      "generate": {"count": 30, "positions": "random",
      "velocities": {"maxwell": {"temperature": 1.0}}}, "seed": 5, "stop": {"time": 10.0}}"#;

    fn xyz(p: &Path) -> Box<dyn FrameSink> {
        Box::new(XyzWriter::create(p).unwrap())
    }
    fn gsd(p: &Path) -> Box<dyn FrameSink> {
        Box::new(GsdWriter::create(p).unwrap())
    }
    fn threaded_xyz(p: &Path) -> Box<dyn FrameSink> {
        Box::new(Threaded::spawn("t", XyzWriter::create(p).unwrap(), 2).unwrap())
    }
    fn threaded_gsd(p: &Path) -> Box<dyn FrameSink> {
        Box::new(Threaded::spawn("t", GsdWriter::create(p).unwrap(), 2).unwrap())
    }

    fn run(dim: u64, scene: &str, sinks: Vec<Box<dyn FrameSink>>) {
        let samplers = sinks
            .into_iter()
            .map(|sink| Sampler {
                schedule: Schedule::Every(0.5),
                sink,
            })
            .collect();
        let request = Request {
            outputs: Outputs {
                samplers,
                ..Outputs::default()
            },
            ..Request::default()
        };
        crate::run::run_any(dim, scene, request).ok().unwrap();
    }

    #[test]
    fn the_background_writer_writes_the_bytes_of_the_direct_one() {
        let d = std::env::temp_dir().join(format!("edmd-threaded-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        for (dim, scene) in [(2, SCENE_2D), (1, SCENE_1D)] {
            let f = |name: &str| d.join(format!("{dim}d-{name}"));
            // One run writing each file directly and through the background writer...
            run(
                dim,
                scene,
                vec![
                    xyz(&f("direct.xyz")),
                    threaded_gsd(&f("same-run.gsd")),
                    gsd(&f("direct.gsd")),
                    threaded_xyz(&f("same-run.xyz")),
                ],
            );
            // ...and a run with the background writers alone.
            run(
                dim,
                scene,
                vec![
                    threaded_gsd(&f("own-run.gsd")),
                    threaded_xyz(&f("own-run.xyz")),
                ],
            );
            let direct_xyz = std::fs::read(f("direct.xyz")).unwrap();
            let direct_gsd = std::fs::read(f("direct.gsd")).unwrap();
            let frames = String::from_utf8_lossy(&direct_xyz)
                .matches("Time=")
                .count();
            assert_eq!(frames, 21, "{dim}D");
            for name in ["same-run.xyz", "own-run.xyz"] {
                assert!(
                    std::fs::read(f(name)).unwrap() == direct_xyz,
                    "{dim}D {name}"
                );
            }
            for name in ["same-run.gsd", "own-run.gsd"] {
                assert!(
                    std::fs::read(f(name)).unwrap() == direct_gsd,
                    "{dim}D {name}"
                );
            }
            assert_eq!(super::read(&f("own-run.gsd")).unwrap().len(), 21);
        }
        std::fs::remove_dir_all(&d).unwrap();
    }
}
