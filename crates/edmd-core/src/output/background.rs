//! Trajectory sinks on their own thread, so that formatting and writing a frame cost the event
//! loop only the hand-over.
//!
//! A frame of 10⁴ particles takes ~0.5 ms to format as XYZ text, while a 1D chain of that size
//! simulates one unit of time in under 1 ms: written on the loop's thread, one frame per unit
//! time would cost more than half the run. [`Threaded`] runs any [`FrameSink`] on a thread of
//! its own behind a bounded queue:
//!
//! - the loop hands over a frame by swapping buffers ([`FrameSink::write_take`]) or by copying
//!   it into a recycled one ([`FrameSink::write`]); buffers come back from the writer through
//!   a second channel, so a run allocates a handful of frames, not one per frame;
//! - the queue holds [`DEFAULT_DEPTH`] frames: a writer slower than the simulation makes the
//!   loop wait (memory stays bounded) instead of falling ever further behind;
//! - an error of the inner sink (or a panic of its thread) stops the writer and is returned,
//!   as an [`EdmdError`], by the next `write` or by `commit`;
//! - [`FrameSink::commit`] closes the queue, waits until every frame handed over is written,
//!   then commits the inner sink: an interrupted run (Ctrl-C), which commits its outputs too,
//!   keeps every frame it took.
//!
//! The bytes written are those of the inner sink alone: the thread changes when, not what.

use super::{Frame, FrameSink};
use crate::error::{EdmdError, Result};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

/// Frames queued between the loop and the writer thread. Two would do to overlap writing and
/// simulating; a few more absorb a slow write (a disk flush) without stalling the loop, at
/// ~0.5 MB per 10⁴ particles each.
pub const DEFAULT_DEPTH: usize = 3;

/// A [`FrameSink`] whose inner sink `S` runs on its own thread (see the [module
/// documentation](self)).
#[derive(Debug)]
pub struct Threaded<S: FrameSink + Send + 'static> {
    /// What the sink writes (its file), for error messages.
    what: String,
    /// The queue to the writer; `None` once closed.
    queue: Option<SyncSender<Frame>>,
    /// Frames the writer is done with, for reuse.
    spare: Receiver<Frame>,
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
        let (queue, frames) = mpsc::sync_channel::<Frame>(depth.max(1));
        let (back, spare) = mpsc::channel::<Frame>();
        let mut sink = sink;
        let worker = std::thread::Builder::new()
            .name("edmd-writer".into())
            .spawn(move || -> Result<S> {
                for frame in frames {
                    sink.write(&frame)?;
                    // The loop may be gone already (it dropped the writer): nothing to recycle.
                    let _ = back.send(frame);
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

    /// A buffer to fill: one the writer is done with, else a new one (only until enough are
    /// in circulation: the queue's depth bounds them).
    fn buffer(&mut self) -> Frame {
        self.spare.try_recv().unwrap_or_default()
    }

    /// Queues `frame`, waiting while the queue is full.
    fn send(&mut self, frame: Frame) -> Result<()> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        if let Some(queue) = &self.queue {
            if queue.send(frame).is_ok() {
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
    /// Copies `frame` into a recycled buffer and queues it.
    fn write(&mut self, frame: &Frame) -> Result<()> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        let mut mine = self.buffer();
        mine.clone_from(frame);
        self.send(mine)
    }

    /// Queues `frame`'s buffers and leaves a recycled frame in their place: no copy.
    fn write_take(&mut self, frame: &mut Frame) -> Result<()> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        let mine = std::mem::replace(frame, self.buffer());
        self.send(mine)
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

    #[test]
    fn every_frame_handed_over_is_written_in_order_by_commit() {
        let inner = FrameCollector::default();
        let got = inner.frames.clone();
        let mut t = Box::new(Threaded::spawn("memory", inner, 2).unwrap());
        let mut scratch = Frame::default();
        for k in 0..50 {
            if k % 3 == 0 {
                t.write(&frame(k)).unwrap();
            } else {
                // As the runner does: fill the buffer it holds, hand it over.
                scratch.clone_from(&frame(k));
                t.write_take(&mut scratch).unwrap();
            }
        }
        t.commit().unwrap();
        let got = got.lock().unwrap();
        assert_eq!(got.len(), 50);
        for (k, f) in got.iter().enumerate() {
            assert_eq!(*f, frame(k), "frame {k}");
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
        let mut buf = frame(1);
        for k in 0..frames {
            let r = if k % 2 == 0 {
                t.write(&frame(1))
            } else {
                t.write_take(&mut buf)
            };
            if let Err(e) = r {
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
