//! Recording what the cameras saw into a directory the replay backend reads back: `index.csv`
//! (`t_s,camera,file`) and one PNG per frame. A session's `--record DIR` wraps both cameras in a
//! `RecordingCamera` sharing one `Recorder`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};

use super::replay::{INDEX_FILE, INDEX_HEADER};
use super::{Camera, CaptureError, Side, TimedFrame};

/// Writes frames and their index. Every row is flushed as it is written, so a session that dies
/// leaves a readable recording of everything up to the last frame.
#[derive(Debug)]
pub struct Recorder {
    dir: PathBuf,
    index: std::io::BufWriter<std::fs::File>,
    count: u64,
}

impl Recorder {
    /// Start a recording in `dir` (created if needed). A directory that already holds an index
    /// is refused rather than overwritten.
    pub fn create(dir: impl AsRef<Path>) -> Result<Self, CaptureError> {
        let dir = dir.as_ref().to_path_buf();
        std::fs::create_dir_all(&dir).map_err(|e| CaptureError::io(&dir, e))?;
        let path = dir.join(INDEX_FILE);
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(|e| CaptureError::io(&path, e))?;
        let mut index = std::io::BufWriter::new(file);
        writeln!(index, "{}", INDEX_HEADER.join(","))
            .and_then(|_| index.flush())
            .map_err(|e| CaptureError::io(&path, e))?;
        Ok(Recorder {
            dir,
            index,
            count: 0,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Frames written so far.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Write one frame and its index row; returns the image file's path.
    pub fn record(&mut self, side: Side, tf: &TimedFrame) -> Result<PathBuf, CaptureError> {
        let name = format!("{}_{:06}.png", side, self.count);
        let path = self.dir.join(&name);
        tf.frame.save_png(&path)?;
        let ipath = self.dir.join(INDEX_FILE);
        writeln!(self.index, "{:.9},{},{}", tf.t.as_secs_f64(), side, name)
            .and_then(|_| self.index.flush())
            .map_err(|e| CaptureError::io(&ipath, e))?;
        self.count += 1;
        Ok(path)
    }
}

/// Where a [`RecordingCamera`] puts the frames it passes on: a replayable directory
/// ([`Recorder`]) or a session recording in another format (an MCAP file, a live view).
pub trait FrameSink: Send + std::fmt::Debug {
    /// Take one frame of camera `side`, as it came through the capture path.
    fn record_frame(&mut self, side: Side, tf: &TimedFrame) -> Result<(), CaptureError>;
    /// Where the frames go, for logs.
    fn describe(&self) -> String;
}

impl FrameSink for Recorder {
    fn record_frame(&mut self, side: Side, tf: &TimedFrame) -> Result<(), CaptureError> {
        self.record(side, tf).map(|_| ())
    }

    fn describe(&self) -> String {
        self.dir.display().to_string()
    }
}

/// A camera whose every frame is also recorded.
pub struct RecordingCamera {
    inner: Box<dyn Camera>,
    side: Side,
    recorder: Arc<Mutex<dyn FrameSink>>,
}

impl std::fmt::Debug for RecordingCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingCamera")
            .field("inner", &self.inner.describe())
            .field("side", &self.side)
            .finish_non_exhaustive()
    }
}

impl RecordingCamera {
    pub fn new(inner: Box<dyn Camera>, side: Side, recorder: Arc<Mutex<dyn FrameSink>>) -> Self {
        RecordingCamera {
            inner,
            side,
            recorder,
        }
    }
}

impl Camera for RecordingCamera {
    fn next_frame(&mut self) -> Result<TimedFrame, CaptureError> {
        let tf = self.inner.next_frame()?;
        self.recorder
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .record_frame(self.side, &tf)?;
        Ok(tf)
    }

    fn describe(&self) -> String {
        let dir = self
            .recorder
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .describe();
        format!("{} (recorded to {dir})", self.inner.describe())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::capture::{GreyFrame, ReplayCamera, VirtualClock};
    use crate::clock::Clock;
    use std::time::Duration;

    fn frame(v: u8) -> GreyFrame {
        GreyFrame::filled(8, 6, v).unwrap()
    }

    #[test]
    fn recording_replays_frame_for_frame() {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("rec");
        {
            let mut r = Recorder::create(&rec).unwrap();
            for k in 0..5u8 {
                let t = Duration::from_millis(100 * k as u64 + 7);
                let side = if k % 2 == 0 { Side::Left } else { Side::Right };
                r.record(side, &TimedFrame { t, frame: frame(k) }).unwrap();
            }
        }
        assert!(
            Recorder::create(&rec).is_err(),
            "an existing recording is kept"
        );
        let (mut l, mut r) = ReplayCamera::open_pair(&rec).unwrap();
        assert_eq!((l.len(), r.len()), (3, 2));
        let a = l.next_frame().unwrap();
        assert_eq!(a.t, Duration::from_millis(7));
        assert_eq!(a.frame, frame(0));
        assert_eq!(r.next_frame().unwrap().frame, frame(1));
        assert_eq!(l.next_frame().unwrap().t, Duration::from_millis(207));
        assert_eq!(l.next_frame().unwrap().frame, frame(4));
        assert!(matches!(
            l.next_frame(),
            Err(CaptureError::ReplayExhausted { .. })
        ));
    }

    #[test]
    fn replay_on_a_clock_skips_frames_missed_while_waiting() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = Recorder::create(dir.path()).unwrap();
        for k in 0..10u8 {
            let t = Duration::from_millis(40 * k as u64);
            r.record(Side::Left, &TimedFrame { t, frame: frame(k) })
                .unwrap();
        }
        let mut clock = VirtualClock::new();
        let mut cam = ReplayCamera::open(dir.path(), Side::Left)
            .unwrap()
            .with_clock(clock.clone());
        // Frame 0 is at t = 0, not after now = 0: the first delivered is frame 1.
        assert_eq!(cam.next_frame().unwrap().frame, frame(1));
        clock.sleep(Duration::from_millis(100)); // now 140 ms
        let f = cam.next_frame().unwrap();
        assert_eq!(f.t, Duration::from_millis(160));
        assert_eq!(clock.now(), Duration::from_millis(160));
    }

    #[test]
    fn malformed_indexes_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            ("time,camera,file\n", 1),
            ("t_s,camera,file\n0.1,left,a.png\nx,left,b.png\n", 3),
            ("t_s,camera,file\n0.1,middle,a.png\n", 2),
            ("t_s,camera,file\n0.1,left\n", 2),
            ("t_s,camera,file\n-1,left,a.png\n", 2),
            ("t_s,camera,file\n1,left,../a.png\n", 2),
        ];
        for (text, line) in cases {
            std::fs::write(dir.path().join(INDEX_FILE), text).unwrap();
            match ReplayCamera::open(dir.path(), Side::Left) {
                Err(CaptureError::ReplayIndex { line: l, .. }) => assert_eq!(l, line, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
        let missing = tempfile::tempdir().unwrap();
        assert!(matches!(
            ReplayCamera::open(missing.path(), Side::Left),
            Err(CaptureError::Io { .. })
        ));
    }
}
