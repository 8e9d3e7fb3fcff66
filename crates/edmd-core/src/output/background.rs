//! Trajectory sinks on their own thread, so that formatting and writing a frame cost the event
//! loop only the hand-over.
//!
//! A frame of 10⁴ particles takes ~1 ms to format and write as XYZ text, while a 1D chain of
//! that size simulates one unit of time in under 1 ms: written on the loop's thread, one frame
//! per unit time would cost more than the simulation. [`Threaded`] runs any [`FrameSink`] on a
//! thread of its own behind a bounded queue:
//!
//! - the loop hands a frame over as a compact copy (a parcel: the coordinates the engine
//!   has, one radius when all are equal), which the writer thread expands again. The loop keeps
//!   filling its one frame buffer, which stays in its cache, and writes ~0.16 MB per 10⁴ beads
//!   into memory the other core last read, instead of ~0.56 MB. Handing the frame's own
//!   buffers over instead (swapping, no copy) was tried and measured with `perf`: the engine's
//!   frame fill, writing into buffers that came back from the other core, got 2.5 times slower
//!   and the loop paid more per frame than it does now;
//! - parcels come back from the writer through a second channel, so a run allocates a handful
//!   of them, not one per frame;
//! - the queue holds [`DEFAULT_DEPTH`] frames: a writer slower than the simulation makes the
//!   loop wait (memory stays bounded) instead of falling ever further behind;
//! - an error of the inner sink (or a panic of its thread) stops the writer and is returned,
//!   as an [`EdmdError`], by the next `write` or by `commit`;
//! - [`FrameSink::commit`] closes the queue, waits until every frame handed over is written,
//!   then commits the inner sink: an interrupted run (Ctrl-C), which commits its outputs too,
//!   keeps every frame it took.
//!
//! The inner sink sees frames equal to those handed over, bit for bit (a frame that does not
//! pack exactly travels whole), so it writes the bytes it would write on the loop's thread.

use super::{Frame, FrameSink};
use crate::error::{EdmdError, Result};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

/// Frames queued between the loop and the writer thread. Two would do to overlap writing and
/// simulating; a few more absorb a slow write (a disk flush) without stalling the loop, at
/// ~0.16–0.56 MB per 10⁴ particles each.
pub const DEFAULT_DEPTH: usize = 3;

/// A frame on its way to the writer thread: the frame's scalars, and its particles packed as
/// the coordinates the engine has (the others are +0) and one radius when all are equal. A
/// frame that does not fit that form (stray unused coordinates, −0, unequal lengths, unequal
/// radii) travels whole in `frame`.
#[derive(Debug, Default)]
struct Parcel {
    /// The scalars; the particles too unless `packed`.
    frame: Frame,
    /// Whether the particles are in `coords` and `radius`.
    packed: bool,
    /// Per particle, the first `d` coordinates of its position, then of its velocity
    /// (`d = dimension` clamped to 1..=3).
    coords: Vec<f64>,
    /// Every particle's radius, when packed.
    radius: f64,
}

impl Parcel {
    /// Fills the parcel with `f`.
    fn pack(&mut self, f: &Frame) {
        let t = &mut self.frame;
        t.time = f.time;
        t.dimension = f.dimension;
        t.box_lengths = f.box_lengths;
        t.periodic = f.periodic;
        t.walls = f.walls;
        let n = f.len();
        let d = f.dimension.clamp(1, 3);
        let radius = f.radii.first().copied().unwrap_or_default();
        self.packed = f.velocities.len() == n
            && f.radii.len() == n
            && f.radii.iter().all(|r| r.to_bits() == radius.to_bits())
            && self.pack_coordinates(f, d);
        if self.packed {
            self.radius = radius;
            self.frame.positions.clear();
            self.frame.velocities.clear();
            self.frame.radii.clear();
        } else {
            self.frame.clone_from(f);
        }
    }

    /// Packs the coordinates; false if an unused one is not +0 (then it must travel whole).
    fn pack_coordinates(&mut self, f: &Frame, d: usize) -> bool {
        // Same length every frame in a run: the resize is a no-op after the first.
        self.coords.resize(2 * d * f.len(), 0.0);
        let pv = f.positions.iter().zip(&f.velocities);
        let mut stray = 0u64;
        match d {
            1 => {
                for (c, (p, v)) in self.coords.chunks_exact_mut(2).zip(pv) {
                    c.copy_from_slice(&[p[0], v[0]]);
                    stray |= p[1].to_bits() | p[2].to_bits() | v[1].to_bits() | v[2].to_bits();
                }
            }
            2 => {
                for (c, (p, v)) in self.coords.chunks_exact_mut(4).zip(pv) {
                    c.copy_from_slice(&[p[0], p[1], v[0], v[1]]);
                    stray |= p[2].to_bits() | v[2].to_bits();
                }
            }
            _ => {
                for (c, (p, v)) in self.coords.chunks_exact_mut(6).zip(pv) {
                    c.copy_from_slice(&[p[0], p[1], p[2], v[0], v[1], v[2]]);
                }
            }
        }
        stray == 0
    }

    /// The frame: the parcel's own, or expanded into `into` (the writer's buffer).
    fn unpack<'a>(&'a self, into: &'a mut Frame) -> &'a Frame {
        if !self.packed {
            return &self.frame;
        }
        let f = &self.frame;
        into.time = f.time;
        into.dimension = f.dimension;
        into.box_lengths = f.box_lengths;
        into.periodic = f.periodic;
        into.walls = f.walls;
        into.positions.clear();
        into.velocities.clear();
        let d = f.dimension.clamp(1, 3);
        for c in self.coords.chunks_exact(2 * d) {
            let (p, v) = c.split_at(d);
            into.positions
                .push(std::array::from_fn(|k| p.get(k).copied().unwrap_or(0.0)));
            into.velocities
                .push(std::array::from_fn(|k| v.get(k).copied().unwrap_or(0.0)));
        }
        into.radii.clear();
        into.radii.resize(into.positions.len(), self.radius);
        into
    }
}

/// A [`FrameSink`] whose inner sink `S` runs on its own thread (see the [module
/// documentation](self)).
#[derive(Debug)]
pub struct Threaded<S: FrameSink + Send + 'static> {
    /// What the sink writes (its file), for error messages.
    what: String,
    /// The queue to the writer; `None` once closed.
    queue: Option<SyncSender<Parcel>>,
    /// Parcels the writer is done with, for reuse.
    spare: Receiver<Parcel>,
    /// The writer; it gives the inner sink back when the queue closes.
    worker: Option<JoinHandle<Result<S>>>,
    /// The writer's error, once known (returned again by every later call).
    error: Option<EdmdError>,
}

impl<S: FrameSink + Send + 'static> Threaded<S> {
    /// Starts a thread that writes frames to `sink`, with `depth` (at least 1) frames queued
    /// at most. `what` names the output in error messages (its file name).
    pub fn spawn(what: impl Into<String>, sink: S, depth: usize) -> Result<Self> {
        let what = what.into();
        let (queue, parcels) = mpsc::sync_channel::<Parcel>(depth.max(1));
        let (back, spare) = mpsc::channel::<Parcel>();
        let mut sink = sink;
        let worker = std::thread::Builder::new()
            .name("edmd-writer".into())
            .spawn(move || -> Result<S> {
                let mut frame = Frame::default();
                for parcel in parcels {
                    sink.write(parcel.unpack(&mut frame))?;
                    // The loop may be gone already (it dropped the writer): nothing to recycle.
                    let _ = back.send(parcel);
                }
                Ok(sink)
            })
            .map_err(|e| EdmdError::Io {
                path: what.clone(),
                message: format!("cannot start the writer thread: {e}"),
            })?;
        Ok(Self {
            what,
            queue: Some(queue),
            spare,
            worker: Some(worker),
            error: None,
        })
    }

    /// A parcel to fill: one the writer is done with, else a new one (only until enough are
    /// in circulation: the queue's depth bounds them).
    fn parcel(&mut self) -> Parcel {
        self.spare.try_recv().unwrap_or_default()
    }

    /// Queues `parcel`, waiting while the queue is full.
    fn send(&mut self, parcel: Parcel) -> Result<()> {
        if let Some(queue) = &self.queue {
            if queue.send(parcel).is_ok() {
                return Ok(());
            }
        }
        // The writer stopped: it failed or panicked. Say why, and keep saying it.
        let e = match self.stop() {
            Err(e) => e,
            Ok(_) => self.failure("the writer thread stopped early"),
        };
        self.error = Some(e.clone());
        Err(e)
    }

    /// Closes the queue and waits for the writer to finish what was queued; gives back the
    /// inner sink.
    fn stop(&mut self) -> Result<S> {
        self.queue = None;
        match self.worker.take() {
            Some(worker) => match worker.join() {
                Ok(done) => done,
                Err(panic) => {
                    let why = panic
                        .downcast_ref::<&str>()
                        .map(|s| (*s).to_owned())
                        .or_else(|| panic.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "no message".into());
                    Err(self.failure(&format!("the writer thread panicked: {why}")))
                }
            },
            None => Err(self
                .error
                .clone()
                .unwrap_or_else(|| self.failure("the writer is already closed"))),
        }
    }

    fn failure(&self, message: &str) -> EdmdError {
        EdmdError::Io {
            path: self.what.clone(),
            message: message.into(),
        }
    }
}

impl<S: FrameSink + Send + 'static> FrameSink for Threaded<S> {
    /// Packs `frame` into a recycled parcel and queues it.
    fn write(&mut self, frame: &Frame) -> Result<()> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        let mut parcel = self.parcel();
        parcel.pack(frame);
        self.send(parcel)
    }

    /// Waits until every queued frame is written, then commits the inner sink.
    fn commit(mut self: Box<Self>) -> Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let sink = self.stop()?;
        Box::new(sink).commit()
    }
}

/// Dropped without a commit (a run that failed), the writer still finishes and drops its sink
/// (which removes its temporary file) before the program goes on.
impl<S: FrameSink + Send + 'static> Drop for Threaded<S> {
    fn drop(&mut self) {
        self.queue = None;
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::FrameCollector;
    use std::sync::{Arc, Mutex};

    fn frame(k: usize) -> Frame {
        Frame {
            time: k as f64,
            dimension: 1,
            positions: vec![[k as f64, 0.0, 0.0]; 3 + k],
            velocities: vec![[-(k as f64), 0.0, 0.0]; 3 + k],
            radii: vec![0.5; 3 + k],
            box_lengths: [100.0, 1.0, 1.0],
            periodic: [k % 2 == 0, false, false],
            walls: [[false; 2]; 3],
        }
    }

    /// Frames of every shape: clean ones of each dimension (packed), and ones that must travel
    /// whole (a stray unused coordinate, −0, unequal radii, too few velocities); NaN included.
    fn shapes(k: usize) -> Frame {
        let mut f = frame(k);
        let n = f.len();
        for (i, (p, v)) in f.positions.iter_mut().zip(&mut f.velocities).enumerate() {
            p[0] = 0.1 * (i + k) as f64;
            v[0] = 1.0 / (1 + i + k) as f64 - 0.3;
        }
        match k % 8 {
            1 => f.positions[n - 1][1] = 0.25,
            2 => f.velocities[0][2] = -0.0,
            3 => f.radii[1] = 0.75,
            4 => {
                f.velocities.pop();
            }
            5..=7 => {
                f.dimension = if k % 8 == 5 { 2 } else { 3 };
                for (i, (p, v)) in f.positions.iter_mut().zip(&mut f.velocities).enumerate() {
                    for a in 1..f.dimension {
                        p[a] = (i * a) as f64 + 0.5;
                        v[a] = -(a as f64) / 3.0;
                    }
                }
                if k % 8 == 7 {
                    f.positions[0][2] = f64::NAN;
                }
            }
            _ => {}
        }
        f
    }

    /// Bit for bit (`==` would take −0 for 0 and fail on NaN).
    fn same(a: &Frame, b: &Frame) -> bool {
        format!("{a:?}") == format!("{b:?}")
    }

    #[test]
    fn a_parcel_gives_back_the_frame_bit_for_bit_and_packs_clean_frames() {
        let mut parcel = Parcel::default();
        let mut out = Frame::default();
        for k in 0..40 {
            let f = shapes(k);
            parcel.pack(&f);
            assert!(same(parcel.unpack(&mut out), &f), "shape {}: {f:?}", k % 8);
            let clean = matches!(k % 8, 0 | 5..=7);
            assert_eq!(parcel.packed, clean, "shape {}", k % 8);
        }
        parcel.pack(&Frame::default());
        assert!(same(parcel.unpack(&mut out), &Frame::default()));
    }

    #[test]
    fn every_frame_handed_over_is_written_in_order_by_commit() {
        let inner = FrameCollector::default();
        let got = inner.frames.clone();
        let mut t = Box::new(Threaded::spawn("memory", inner, 2).unwrap());
        for k in 0..50 {
            t.write(&shapes(k)).unwrap();
        }
        t.commit().unwrap();
        let got = got.lock().unwrap();
        assert_eq!(got.len(), 50);
        for (k, f) in got.iter().enumerate() {
            assert!(same(f, &shapes(k)), "frame {k}");
        }
    }

    /// A sink that fails (or panics) at its frame `at`, and counts commits.
    struct Failing {
        at: usize,
        panic: bool,
        seen: usize,
        committed: Arc<Mutex<bool>>,
    }

    impl FrameSink for Failing {
        fn write(&mut self, _: &Frame) -> Result<()> {
            if self.seen == self.at {
                if self.panic {
                    panic!("disk on fire");
                }
                return Err(EdmdError::Io {
                    path: "t.xyz".into(),
                    message: "no space left on device".into(),
                });
            }
            self.seen += 1;
            Ok(())
        }
        fn commit(self: Box<Self>) -> Result<()> {
            if let Ok(mut c) = self.committed.lock() {
                *c = true;
            }
            Ok(())
        }
    }

    /// Writes `frames` frames to a sink failing at `at`; the first error from `write`, or
    /// that of `commit`.
    fn run_failing(at: usize, panic: bool, frames: usize) -> (EdmdError, bool) {
        let committed = Arc::new(Mutex::new(false));
        let inner = Failing {
            at,
            panic,
            seen: 0,
            committed: committed.clone(),
        };
        let mut t = Box::new(Threaded::spawn("t.xyz", inner, 2).unwrap());
        let mut first = None;
        for k in 0..frames {
            if let Err(e) = t.write(&frame(k % 3)) {
                // Once failed, it stays failed.
                assert_eq!(t.write(&frame(1)), Err(e.clone()));
                first.get_or_insert(e);
            }
        }
        let end = t.commit();
        let e = match first {
            Some(e) => {
                assert!(end.is_err(), "commit after a failure must fail");
                e
            }
            None => end.unwrap_err(),
        };
        let committed = *committed.lock().unwrap();
        (e, committed)
    }

    #[test]
    fn an_error_of_the_inner_sink_comes_back_from_write_or_commit() {
        for frames in [4, 5, 10, 200] {
            let (e, committed) = run_failing(3, false, frames);
            assert_eq!(
                e.to_string(),
                "t.xyz: no space left on device",
                "{frames} frames"
            );
            assert!(!committed, "a failed sink is not committed");
        }
        // Failing at a frame that never comes: no error.
        let inner = Failing {
            at: 99,
            panic: false,
            seen: 0,
            committed: Arc::new(Mutex::new(false)),
        };
        let done = inner.committed.clone();
        let mut t = Box::new(Threaded::spawn("t.xyz", inner, 2).unwrap());
        for _ in 0..10 {
            t.write(&frame(0)).unwrap();
        }
        t.commit().unwrap();
        assert!(*done.lock().unwrap());
    }

    #[test]
    fn a_panicking_writer_is_an_error_not_a_panic() {
        for frames in [1, 2, 50] {
            let (e, committed) = run_failing(0, true, frames);
            assert!(
                matches!(&e, EdmdError::Io { path, message }
                    if path == "t.xyz" && message.contains("panicked: disk on fire")),
                "{e}"
            );
            assert!(!committed);
        }
    }

    #[test]
    fn a_dropped_writer_finishes_its_frames_without_committing() {
        let inner = FrameCollector::default();
        let got = inner.frames.clone();
        let mut t = Threaded::spawn("memory", inner, 1).unwrap();
        for k in 0..10 {
            t.write(&frame(k)).unwrap();
        }
        drop(t);
        assert_eq!(got.lock().unwrap().len(), 10);
    }
}
