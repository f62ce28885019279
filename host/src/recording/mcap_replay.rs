//! An MCAP recording as a camera backend: the frames of its `/camera/{left,right}/image`
//! channels (`foxglove.RawImage`, mono8), in their recorded order, with their capture times.
//!
//! A file cut short (a session killed mid-recording) is read up to its last whole chunk.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use foxglove::messages::RawImage;
use foxglove::Decode;

use super::topics;
use crate::capture::replay::Playback;
use crate::capture::{Camera, CaptureError, GreyFrame, Side, TimedFrame, VirtualClock};

/// One recorded frame: its capture time (from the recording's first frame) and pixels.
#[derive(Debug, Clone)]
struct Entry {
    t: Duration,
    frame: Arc<GreyFrame>,
}

/// Whether `path` names an MCAP file (by its extension), so a replay source is read as one.
pub fn is_mcap(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

/// Everything recorded of both cameras, decoded once.
#[derive(Debug, Clone)]
pub struct McapFrames {
    path: PathBuf,
    frames: [Arc<Vec<Entry>>; 2],
    /// Whether the file ended before its footer (a cut-short recording).
    pub truncated: bool,
}

fn bad(path: &Path, why: String) -> CaptureError {
    CaptureError::Device {
        device: path.display().to_string(),
        detail: why,
    }
}

impl McapFrames {
    /// Read the camera frames of the MCAP file at `path`.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, CaptureError> {
        let path = path.as_ref().to_path_buf();
        let bytes = std::fs::read(&path).map_err(|e| CaptureError::io(&path, e))?;
        let stream = mcap::MessageStream::new_with_options(
            &bytes,
            mcap::read::Options::IgnoreEndMagic.into(),
        )
        .map_err(|e| bad(&path, format!("not an MCAP file: {e}")))?;
        let mut frames: [Vec<Entry>; 2] = [Vec::new(), Vec::new()];
        let mut first: Option<u64> = None;
        let mut truncated = false;
        for msg in stream {
            let msg = match msg {
                Ok(m) => m,
                // A file cut short: keep what was read, which is every whole chunk.
                Err(_) => {
                    truncated = true;
                    break;
                }
            };
            let side = match msg.channel.topic.as_str() {
                t if t == topics::LEFT_IMAGE => Side::Left,
                t if t == topics::RIGHT_IMAGE => Side::Right,
                _ => continue,
            };
            let img = RawImage::decode(&msg.data[..]).map_err(|e| {
                bad(
                    &path,
                    format!("{} message at {} ns: {e}", msg.channel.topic, msg.log_time),
                )
            })?;
            if img.encoding != "mono8" || img.step != img.width {
                return Err(bad(
                    &path,
                    format!(
                        "{} frame at {} ns is {} with step {}, expected mono8 with step = width {}",
                        msg.channel.topic, msg.log_time, img.encoding, img.step, img.width
                    ),
                ));
            }
            let frame = GreyFrame::from_pixels(img.width, img.height, img.data.to_vec())?;
            let t0 = *first.get_or_insert(msg.log_time);
            let t = Duration::from_nanos(msg.log_time.saturating_sub(t0));
            frames[super::side_index(side)].push(Entry {
                t,
                frame: Arc::new(frame),
            });
        }
        Ok(McapFrames {
            path,
            frames: frames.map(Arc::new),
            truncated,
        })
    }

    /// Number of frames of camera `side`.
    pub fn len(&self, side: Side) -> usize {
        self.frames[super::side_index(side)].len()
    }

    /// Both cameras as replayed cameras.
    pub fn cameras(&self) -> (McapCamera, McapCamera) {
        (self.camera(Side::Left), self.camera(Side::Right))
    }

    /// One camera.
    pub fn camera(&self, side: Side) -> McapCamera {
        McapCamera {
            path: self.path.clone(),
            side,
            playback: Playback::new(self.frames[super::side_index(side)].clone(), |e| e.t),
        }
    }
}

/// One camera of an MCAP recording; like [`ReplayCamera`](crate::capture::ReplayCamera), one
/// frame per call, or on a virtual clock the first frame after its now.
#[derive(Debug)]
pub struct McapCamera {
    path: PathBuf,
    side: Side,
    playback: Playback<Entry>,
}

impl McapCamera {
    /// Deliver frames on a virtual clock.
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

impl Camera for McapCamera {
    fn next_frame(&mut self) -> Result<TimedFrame, CaptureError> {
        self.playback
            .next_frame(|e| Ok((*e.frame).clone()))
            .unwrap_or_else(|| {
                Err(CaptureError::ReplayExhausted {
                    path: self.path.clone(),
                    side: self.side,
                })
            })
    }

    fn describe(&self) -> String {
        format!(
            "replay of {} ({} camera, {} frames, MCAP)",
            self.path.display(),
            self.side,
            self.playback.len()
        )
    }
}
