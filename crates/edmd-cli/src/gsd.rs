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
pub struct GsdWriter {
    file: Option<GsdFile>,
    path: PathBuf,
    tmp: PathBuf,
    step: u64,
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
        let tmp = edmd_core::io::temporary_path(path);
        let app = format!("edmd {}", env!("CARGO_PKG_VERSION"));
        let file = GsdFile::create(&tmp, &app, "hoomd", (1, 4)).map_err(|e| gsd_error(path, e))?;
        Ok(Self {
            file: Some(file),
            path: path.to_path_buf(),
            tmp,
            step: 0,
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
        let d = f.dimension;
        let centre = |p: &[f64; 3]| -> [f32; 3] {
            std::array::from_fn(|k| {
                if k < d {
                    (p[k] - 0.5 * f.box_lengths[k]) as f32
                } else {
                    0.0
                }
            })
        };
        file.write_arrays("particles/position", f.positions.iter().map(centre))
            .map_err(e)?;
        file.write_arrays(
            "particles/velocity",
            f.velocities
                .iter()
                .map(|v| -> [f32; 3] { std::array::from_fn(|k| v[k] as f32) }),
        )
        .map_err(e)?;
        file.write_scalars(
            "particles/diameter",
            f.radii.iter().map(|r| (2.0 * r) as f32),
        )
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
        if let Some(mut f) = self.file.take() {
            f.sync_all().map_err(|e| gsd_error(&self.path, e))?;
            drop(f);
            std::fs::rename(&self.tmp, &self.path).map_err(|e| EdmdError::io(&self.path, &e))?;
        }
        Ok(())
    }
}

impl Drop for GsdWriter {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Reads a GSD file written by [`GsdWriter`] back into frames (positions moved back to the
/// box `[0, L]`, `f32` precision): what `edmd view` plays.
pub fn read(path: &Path) -> Result<Vec<Frame>> {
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
