//! One 8-bit frame buffer shared by two cameras, and the capture path that drives it (seed §8).
//!
//! `set_camera` selects a camera, `vmask(mask)` protects the bits set in the mask from writing,
//! `snap` grabs the selected camera's next frame, binarises it (ball = 255, all else 0) and writes
//! `buf = (buf & mask) | (bin & !mask)`. After the trigger, eight snaps L, R, L, R, L, R,
//! (wait 4 s) L, R with masks 2^k − 1 leave snap k alone in bit k, whatever overlaps: snap k
//! writes bits k…7, and every later snap protects bit k: the left camera's snaps end up in bits
//! 0, 2, 4, 6 (grey shades 1, 4, 16, 64), the right camera's in bits 1, 3, 5, 7. Switching
//! camera and mask costs a lag, spent on the caller's clock, so a left and a right snap are
//! never simultaneous.

use std::time::Duration;

use super::continuous::{ContinuousCapture, RollSighting, RollTiming, RollWatch};
use super::{Camera, CaptureError, GreyFrame, Side, TimedFrame};
use crate::clock::Clock;
use crate::frame::fold_bytes;
use crate::vision::ball::{find_ball_in_rows, trigger_crossing_band, BallDetection, BALL_LEVEL};

/// The single 8-bit frame buffer with its write mask.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameBuffer {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
    mask: u8,
}

impl FrameBuffer {
    /// A cleared buffer with mask 0 (every bit writable).
    pub fn new(width: u32, height: u32) -> Self {
        FrameBuffer {
            width,
            height,
            pixels: vec![0; width as usize * height as usize],
            mask: 0,
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    /// Bits set in `mask` are protected from writing.
    pub fn vmask(&mut self, mask: u8) {
        self.mask = mask;
    }

    pub fn mask(&self) -> u8 {
        self.mask
    }

    pub fn clear(&mut self) {
        self.pixels.fill(0);
    }

    /// `buf = (buf & mask) | (src & !mask)`, pixel by pixel. `src` must be of the buffer's size.
    pub fn write(&mut self, src: &GreyFrame, side: Side) -> Result<(), CaptureError> {
        if src.width() != self.width || src.height() != self.height {
            return Err(CaptureError::FrameMismatch {
                side,
                width: self.width,
                height: self.height,
                got_width: src.width(),
                got_height: src.height(),
            });
        }
        let m = self.mask;
        for (b, &s) in self.pixels.iter_mut().zip(src.pixels()) {
            *b = (*b & m) | (s & !m);
        }
        Ok(())
    }

    /// The buffer's contents as a frame (e.g. to save the 8-snap picture of a putt).
    pub fn to_frame(&self) -> GreyFrame {
        GreyFrame::from_pixels(self.width, self.height, self.pixels.clone())
            .unwrap_or_else(|_| unreachable!("buffer sizes are consistent by construction"))
    }

    /// Whether bit `bit` (0–7) is set at column i, row j.
    pub fn bit(&self, bit: u8, i: usize, j: usize) -> bool {
        self.pixels[j * self.width as usize + i] & (1 << (bit & 7)) != 0
    }

    /// Whether any pixel of row j has bit `bit` set (the row's bytes or-ed together, 32 at a
    /// time); false for a row beyond the buffer.
    pub fn row_has_bit(&self, bit: u8, j: usize) -> bool {
        let w = self.width as usize;
        let Some(row) = self.pixels.get(j * w..(j + 1) * w) else {
            return false;
        };
        fold_bytes(row, 0, |a, b| a | b) & (1 << (bit & 7)) != 0
    }
}

/// Lags and waits of the capture path.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureTiming {
    /// Cost of switching to the other camera (a register write and the digitiser settling).
    pub camera_switch_lag: Duration,
    /// Cost of changing the video mask.
    pub vmask_lag: Duration,
    /// The wait after the sixth snap for the ball to come to rest (seed: sleep(4)).
    pub rest_wait: Duration,
    /// How long to watch the trigger line before giving up.
    pub trigger_timeout: Duration,
    /// Rows above the trigger line (the bottom row) in which a ball that crossed it between
    /// two frames is still caught (`vision::ball::trigger_crossing_band`).
    pub trigger_band_rows: u32,
    /// Bright blobs smaller than this are glints, not the ball.
    pub ball_min_area_px: u32,
    /// When continuous capture stops.
    pub roll: RollTiming,
}

impl Default for CaptureTiming {
    fn default() -> Self {
        CaptureTiming {
            camera_switch_lag: Duration::from_millis(8),
            vmask_lag: Duration::from_millis(2),
            rest_wait: Duration::from_secs(4),
            trigger_timeout: Duration::from_secs(10),
            trigger_band_rows: 96,
            ball_min_area_px: 3,
            roll: RollTiming::default(),
        }
    }
}

/// One snap of the tracking sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct SnapRecord {
    /// 0–7: the bit this snap ends up alone in.
    pub index: u8,
    pub side: Side,
    /// The mask in force when it was written (2^index − 1).
    pub mask: u8,
    /// Capture time of the frame.
    pub t: Duration,
}

/// The ball crossing the trigger line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Trigger {
    pub t: Duration,
    /// First and last bright column on the bottom row.
    pub columns: (u32, u32),
    /// Frames watched before it fired.
    pub frames_watched: u32,
}

/// One decoded bit plane: which snap, which camera, when, and the ball if it was in view.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BallSighting {
    pub snap: u8,
    pub side: Side,
    pub t: Duration,
    pub ball: Option<BallDetection>,
}

/// The outcome of the 8-snap sequence: the buffer as it stands and when each snap was taken.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingSnaps {
    pub snaps: [SnapRecord; 8],
    pub buffer: FrameBuffer,
}

impl TrackingSnaps {
    /// Decode every bit plane to a ball centroid with its timestamp, in snap order.
    pub fn decode(&self, min_area_px: u32) -> [BallSighting; 8] {
        decode_planes(&self.buffer, &self.snaps, min_area_px)
    }

    /// The four sightings of one camera (snaps 0, 2, 4, 6 for the left; 1, 3, 5, 7 right),
    /// in time order.
    pub fn decode_side(&self, side: Side, min_area_px: u32) -> Vec<BallSighting> {
        self.decode(min_area_px)
            .into_iter()
            .filter(|s| s.side == side)
            .collect()
    }
}

/// Decode bit plane k of `buffer` into the ball of snap k.
pub fn decode_planes(
    buffer: &FrameBuffer,
    snaps: &[SnapRecord; 8],
    min_area_px: u32,
) -> [BallSighting; 8] {
    std::array::from_fn(|k| {
        let s = snaps[k];
        let ball = find_ball_in_rows(
            buffer.width,
            buffer.height,
            min_area_px,
            |i, j| buffer.bit(s.index, i, j),
            |j| buffer.row_has_bit(s.index, j),
        );
        BallSighting {
            snap: s.index,
            side: s.side,
            t: s.t,
            ball,
        }
    })
}

/// Two cameras, one frame buffer.
pub struct CapturePath {
    left: Box<dyn Camera>,
    right: Box<dyn Camera>,
    selected: Side,
    buffer: FrameBuffer,
    timing: CaptureTiming,
}

impl std::fmt::Debug for CapturePath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CapturePath")
            .field("left", &self.left.describe())
            .field("right", &self.right.describe())
            .field("selected", &self.selected)
            .field("mask", &self.buffer.mask)
            .field("timing", &self.timing)
            .finish_non_exhaustive()
    }
}

impl CapturePath {
    /// A path with a `width × height` buffer (640×480 on the hardware); the left camera is
    /// selected and the mask is 0.
    pub fn new(
        left: Box<dyn Camera>,
        right: Box<dyn Camera>,
        width: u32,
        height: u32,
        timing: CaptureTiming,
    ) -> Self {
        CapturePath {
            left,
            right,
            selected: Side::Left,
            buffer: FrameBuffer::new(width, height),
            timing,
        }
    }

    pub fn timing(&self) -> &CaptureTiming {
        &self.timing
    }

    pub fn buffer(&self) -> &FrameBuffer {
        &self.buffer
    }

    pub fn selected(&self) -> Side {
        self.selected
    }

    /// One camera, for streaming both cameras' frames directly (beyond the paper's path).
    pub fn camera_mut(&mut self, side: Side) -> &mut dyn Camera {
        match side {
            Side::Left => self.left.as_mut(),
            Side::Right => self.right.as_mut(),
        }
    }

    /// Describe both cameras.
    pub fn describe(&self) -> String {
        format!(
            "left: {}; right: {}",
            self.left.describe(),
            self.right.describe()
        )
    }

    /// Select a camera; switching costs `camera_switch_lag` on `clock`.
    pub fn set_camera(&mut self, side: Side, clock: &mut dyn Clock) {
        if side != self.selected {
            clock.sleep(self.timing.camera_switch_lag);
            self.selected = side;
        }
    }

    /// Protect the bits set in `mask`; changing it costs `vmask_lag` on `clock`.
    pub fn vmask(&mut self, mask: u8, clock: &mut dyn Clock) {
        if mask != self.buffer.mask {
            clock.sleep(self.timing.vmask_lag);
            self.buffer.vmask(mask);
        }
    }

    /// Grab the selected camera's next frame, binarise it (ball = 255) and write it through the
    /// mask. Returns the frame's capture time.
    pub fn snap(&mut self) -> Result<Duration, CaptureError> {
        let side = self.selected;
        let mut tf = self.camera_mut(side).next_frame()?;
        for p in tf.frame.pixels_mut() {
            *p = if *p > BALL_LEVEL { 255 } else { 0 };
        }
        self.buffer.write(&tf.frame, side)?;
        Ok(tf.t)
    }

    /// Grab the selected camera's next frame as grey, write it through the mask, and return it
    /// (cup finding uses raw grey snaps).
    pub fn snap_grey(&mut self) -> Result<TimedFrame, CaptureError> {
        let side = self.selected;
        let tf = self.camera_mut(side).next_frame()?;
        self.buffer.write(&tf.frame, side)?;
        Ok(tf)
    }

    /// A raw grey frame from one camera through the buffer: select it, clear the mask, snap.
    pub fn grab(&mut self, side: Side, clock: &mut dyn Clock) -> Result<TimedFrame, CaptureError> {
        self.set_camera(side, clock);
        self.vmask(0, clock);
        self.snap_grey()
    }

    /// Watch the bottom row of the left camera until the ball (grey > 250) crosses it
    /// (seed §8 step 2; a ball already within `trigger_band_rows` above it has crossed it
    /// between frames), or fail after `trigger_timeout` on `clock`.
    pub fn wait_for_trigger(&mut self, clock: &mut dyn Clock) -> Result<Trigger, CaptureError> {
        self.set_camera(Side::Left, clock);
        let start = clock.now();
        let mut frames_watched = 0u32;
        loop {
            let tf = self.left.next_frame()?;
            frames_watched += 1;
            if let Some(columns) = trigger_crossing_band(
                &tf.frame,
                self.timing.trigger_band_rows,
                self.timing.ball_min_area_px,
            ) {
                return Ok(Trigger {
                    t: tf.t,
                    columns,
                    frames_watched,
                });
            }
            let waited = clock.now().saturating_sub(start);
            if waited >= self.timing.trigger_timeout {
                return Err(CaptureError::TriggerTimeout { waited });
            }
        }
    }

    /// The eight bit-masked snaps after the trigger (seed §8 step 4): L, R, L, R, L, R, wait
    /// `rest_wait`, L, R, snap k with mask 2^k − 1.
    pub fn track_sequence(&mut self, clock: &mut dyn Clock) -> Result<TrackingSnaps, CaptureError> {
        let mut snaps = [SnapRecord {
            index: 0,
            side: Side::Left,
            mask: 0,
            t: Duration::ZERO,
        }; 8];
        for k in 0u8..8 {
            let side = if k % 2 == 0 { Side::Left } else { Side::Right };
            let mask = ((1u16 << k) - 1) as u8;
            self.set_camera(side, clock);
            self.vmask(mask, clock);
            let t = self.snap()?;
            snaps[k as usize] = SnapRecord {
                index: k,
                side,
                mask,
                t,
            };
            if k == 5 {
                clock.sleep(self.timing.rest_wait);
            }
        }
        // Leave the buffer writable for whoever grabs next.
        self.vmask(0, clock);
        Ok(TrackingSnaps {
            snaps,
            buffer: self.buffer.clone(),
        })
    }

    /// Continuous capture after the trigger: the cameras alternate every frame, L R L R …
    /// (each switch spends `camera_switch_lag` on `clock`), each frame binarised through the
    /// buffer with no mask and its ball found, until [`RollWatch`] says the ball is at rest,
    /// gone, or `roll.max_roll` has passed. `on_frame` sees each sighting as it is taken.
    pub fn track_continuous(
        &mut self,
        clock: &mut dyn Clock,
        on_frame: &mut dyn FnMut(&RollSighting),
    ) -> Result<ContinuousCapture, CaptureError> {
        self.vmask(0, clock);
        let mut watch = RollWatch::new(
            self.timing.roll.clone(),
            self.buffer.width,
            self.buffer.height,
        );
        let mut sightings = Vec::new();
        let mut side = Side::Left;
        loop {
            self.set_camera(side, clock);
            let t = self.snap()?;
            let ball = find_ball_in_rows(
                self.buffer.width,
                self.buffer.height,
                self.timing.ball_min_area_px,
                |i, j| self.buffer.bit(7, i, j),
                |j| self.buffer.row_has_bit(7, j),
            );
            let s = RollSighting {
                side,
                t,
                centroid: ball.map(|b| (b.centroid_i, b.centroid_j)),
            };
            on_frame(&s);
            sightings.push(s);
            if let Some(end) = watch.push(&s) {
                return Ok(ContinuousCapture { sightings, end });
            }
            side = side.other();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row has a bit exactly when one of its pixels has it, wherever the pixel lies (the
    /// chunks of 32 and the partial one after them), and a row beyond the buffer has none.
    #[test]
    fn a_row_has_a_bit_when_one_of_its_pixels_has_it() {
        for w in [1u32, 31, 32, 33, 70] {
            let mut b = FrameBuffer::new(w, 3);
            for i in 0..w as usize {
                for bit in 0..8u8 {
                    b.pixels.fill(0);
                    b.pixels[w as usize + i] = 1 << bit;
                    for k in 0..8u8 {
                        assert_eq!(b.row_has_bit(k, 1), k == bit, "w {w} i {i} bit {bit} k {k}");
                        assert!(!b.row_has_bit(k, 0) && !b.row_has_bit(k, 2));
                    }
                }
            }
            assert!(!b.row_has_bit(0, 3));
        }
    }
}
