//! Replayed cameras: a recorded directory holding `index.csv` (header `t_s,camera,file`; one row
//! per frame; `camera` is `left` or `right`; `file` relative to the directory) and the image
//! files (PNG or PGM). The same format the recorder writes.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use super::{Camera, CaptureError, GreyFrame, Side, TimedFrame, VirtualClock};
use crate::clock::Clock;

/// The name of the index file in a recorded directory.
pub const INDEX_FILE: &str = "index.csv";
/// Its header.
pub const INDEX_HEADER: [&str; 3] = ["t_s", "camera", "file"];

/// One row of the index.
#[derive(Debug, Clone, PartialEq)]
pub struct IndexEntry {
    pub t: Duration,
    pub side: Side,
    pub file: PathBuf,
    /// Line in index.csv, for error messages.
    pub line: u64,
}

/// Read and check a directory's index. Rows come back per camera in time order.
pub fn read_index(dir: &Path) -> Result<Vec<IndexEntry>, CaptureError> {
    let path = dir.join(INDEX_FILE);
    let bad = |line: u64, why: String| CaptureError::ReplayIndex {
        path: path.clone(),
        line,
        why,
    };
    let file = std::fs::File::open(&path).map_err(|e| CaptureError::io(&path, e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(file);
    let header = rdr
        .headers()
        .map_err(|e| bad(1, format!("unreadable header: {e}")))?
        .clone();
    if header.iter().collect::<Vec<_>>() != INDEX_HEADER {
        return Err(bad(
            1,
            format!(
                "header is {:?}, expected {}",
                header.iter().collect::<Vec<_>>(),
                INDEX_HEADER.join(",")
            ),
        ));
    }
    let mut out = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            bad(line, e.to_string())
        })?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        if rec.len() != 3 {
            return Err(bad(line, format!("{} fields, expected 3", rec.len())));
        }
        let t_s: f64 = rec[0]
            .parse()
            .map_err(|_| bad(line, format!("t_s {:?} is not a number", &rec[0])))?;
        if !(0.0..=1e9).contains(&t_s) {
            return Err(bad(line, format!("t_s {t_s} is not a time in seconds ≥ 0")));
        }
        let side = super::parse_side(&rec[1])
            .map_err(|_| bad(line, format!("camera {:?} is not left or right", &rec[1])))?;
        if rec[2].is_empty() {
            return Err(bad(line, "empty file name".into()));
        }
        let file = PathBuf::from(&rec[2]);
        if file.is_absolute()
            || file
                .components()
                .any(|c| c == std::path::Component::ParentDir)
        {
            return Err(bad(
                line,
                format!("file {:?} must be inside the directory", &rec[2]),
            ));
        }
        out.push(IndexEntry {
            t: Duration::from_secs_f64(t_s),
            side,
            file,
            line,
        });
    }
    out.sort_by_key(|e| (e.side, e.t));
    Ok(out)
}

/// Where a replay camera stands in its camera's recorded frames, for every replay backend (a
/// directory, an MCAP file). Without a clock, frames come in order, one per call; with a virtual
/// clock, the next one is the first recorded after the clock's now, and delivering it advances
/// the clock to its time (as a live camera would), skipping the ones missed while the session
/// waited.
#[derive(Debug)]
pub struct Playback<E> {
    entries: Arc<Vec<E>>,
    time: fn(&E) -> Duration,
    next: usize,
    clock: Option<VirtualClock>,
}

impl<E> Playback<E> {
    /// Play `entries` (in time order) whose times `time` reads.
    pub fn new(entries: Arc<Vec<E>>, time: fn(&E) -> Duration) -> Self {
        Playback {
            entries,
            time,
            next: 0,
            clock: None,
        }
    }

    /// Deliver frames on a virtual clock.
    pub fn set_clock(&mut self, clock: VirtualClock) {
        self.clock = Some(clock);
    }

    /// Number of recorded frames.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The next frame: `load` turns its entry into a frame; the clock advances only once it has.
    /// `None` when the recording is exhausted.
    pub fn next_frame(
        &mut self,
        load: impl FnOnce(&E) -> Result<GreyFrame, CaptureError>,
    ) -> Option<Result<TimedFrame, CaptureError>> {
        if let Some(clock) = &self.clock {
            let now = clock.now();
            while self.next < self.entries.len() && (self.time)(&self.entries[self.next]) <= now {
                self.next += 1;
            }
        }
        let e = self.entries.get(self.next)?;
        self.next += 1;
        let t = (self.time)(e);
        Some(load(e).map(|frame| {
            if let Some(clock) = &self.clock {
                clock.advance_to(t);
            }
            TimedFrame { t, frame }
        }))
    }
}

/// One camera of a recorded directory. Without a clock, frames come back in order, one per call;
/// with a virtual clock, `next_frame` returns the first recorded frame after the clock's now
/// and advances the clock to it (as a live camera would deliver it), skipping the ones missed
/// while the session waited.
#[derive(Debug)]
pub struct ReplayCamera {
    dir: PathBuf,
    side: Side,
    playback: Playback<IndexEntry>,
}

impl ReplayCamera {
    /// One camera of the recording in `dir`.
    pub fn open(dir: impl AsRef<Path>, side: Side) -> Result<Self, CaptureError> {
        let dir = dir.as_ref().to_path_buf();
        let all = read_index(&dir)?;
        Ok(Self::from_entries(dir, side, &all))
    }

    /// Both cameras, reading the index once.
    pub fn open_pair(dir: impl AsRef<Path>) -> Result<(Self, Self), CaptureError> {
        let dir = dir.as_ref().to_path_buf();
        let all = read_index(&dir)?;
        Ok((
            Self::from_entries(dir.clone(), Side::Left, &all),
            Self::from_entries(dir, Side::Right, &all),
        ))
    }

    fn from_entries(dir: PathBuf, side: Side, all: &[IndexEntry]) -> Self {
        let entries: Vec<IndexEntry> = all.iter().filter(|e| e.side == side).cloned().collect();
        ReplayCamera {
            dir,
            side,
            playback: Playback::new(Arc::new(entries), |e| e.t),
        }
    }

    /// Deliver frames on a virtual clock (see the type's docs).
    pub fn with_clock(mut self, clock: VirtualClock) -> Self {
        self.playback.set_clock(clock);
        self
    }

    /// Number of frames of this camera in the recording.
    pub fn len(&self) -> usize {
        self.playback.len()
    }

    pub fn is_empty(&self) -> bool {
        self.playback.is_empty()
    }
}

impl Camera for ReplayCamera {
    fn next_frame(&mut self) -> Result<TimedFrame, CaptureError> {
        let dir = &self.dir;
        self.playback
            .next_frame(|e| Ok(GreyFrame::load(dir.join(&e.file))?))
            .unwrap_or_else(|| {
                Err(CaptureError::ReplayExhausted {
                    path: self.dir.clone(),
                    side: self.side,
                })
            })
    }

    fn describe(&self) -> String {
        format!(
            "replay of {} ({} camera, {} frames)",
            self.dir.display(),
            self.side,
            self.playback.len()
        )
    }
}
