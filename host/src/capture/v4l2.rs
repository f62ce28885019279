//! Video4Linux2 cameras (feature `v4l2`): memory-mapped streaming, GREY taken as is or YUYV
//! reduced to its luma, driver timestamps.
//!
//! Driver timestamps are on the kernel's monotonic clock; they are re-based onto the session's
//! `SystemClock` at the first frame (its dequeue latency, about a millisecond, is the only
//! offset error; intervals between frames are the driver's own).

use std::path::Path;
use std::time::Duration;

use v4l::buffer::Type;
use v4l::io::mmap::Stream;
use v4l::io::traits::CaptureStream;
use v4l::video::Capture;
use v4l::{Device, FourCC};

use super::{Camera, CaptureError, GreyFrame, TimedFrame};
use crate::clock::{Clock, SystemClock};

/// Pixel layout delivered by the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layout {
    Grey,
    Yuyv,
}

/// A V4L2 capture device streaming grey frames.
pub struct V4l2Camera {
    device: String,
    stream: Stream<'static>,
    _dev: Device,
    width: u32,
    height: u32,
    stride: u32,
    layout: Layout,
    clock: SystemClock,
    /// Session time minus driver time, fixed at the first frame.
    offset: Option<(Duration, Duration)>,
}

impl std::fmt::Debug for V4l2Camera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("V4l2Camera")
            .field("device", &self.device)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("layout", &self.layout)
            .finish_non_exhaustive()
    }
}

impl V4l2Camera {
    /// Open `path` (e.g. /dev/video0) at `width × height`, asking for GREY, else YUYV.
    /// `clock` is the session's clock the frame times are reported on.
    pub fn open(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        clock: SystemClock,
    ) -> Result<Self, CaptureError> {
        let path = path.as_ref();
        let device = path.display().to_string();
        if !path.exists() {
            return Err(CaptureError::MissingDevice { device });
        }
        let dev_err = |what: &str, e: std::io::Error| CaptureError::Device {
            device: device.clone(),
            detail: format!("{what}: {e}"),
        };
        let dev = Device::with_path(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                CaptureError::MissingDevice {
                    device: device.clone(),
                }
            } else {
                dev_err("open", e)
            }
        })?;
        let mut fmt = dev.format().map_err(|e| dev_err("query format", e))?;
        let mut chosen = None;
        let mut offered = Vec::new();
        for (code, layout) in [(b"GREY", Layout::Grey), (b"YUYV", Layout::Yuyv)] {
            fmt.width = width;
            fmt.height = height;
            fmt.fourcc = FourCC::new(code);
            let got = dev.set_format(&fmt).map_err(|e| dev_err("set format", e))?;
            offered.push(format!("{}x{} {}", got.width, got.height, got.fourcc));
            if got.fourcc == FourCC::new(code) && got.width == width && got.height == height {
                chosen = Some((got, layout));
                break;
            }
        }
        let Some((got, layout)) = chosen else {
            return Err(CaptureError::FormatRefused {
                device,
                detail: format!(
                    "asked for {width}x{height} GREY or YUYV, driver offered {}",
                    offered.join(", then ")
                ),
            });
        };
        let stream = Stream::with_buffers(&dev, Type::VideoCapture, 4)
            .map_err(|e| dev_err("start mmap streaming", e))?;
        Ok(V4l2Camera {
            device,
            stream,
            _dev: dev,
            width,
            height,
            stride: got.stride,
            layout,
            clock,
            offset: None,
        })
    }
}

impl Camera for V4l2Camera {
    fn next_frame(&mut self) -> Result<TimedFrame, CaptureError> {
        let (buf, meta) = self.stream.next().map_err(|e| CaptureError::Device {
            device: self.device.clone(),
            detail: format!("dequeue frame: {e}"),
        })?;
        let now = self.clock.now();
        let (w, h) = (self.width as usize, self.height as usize);
        let bpp = match self.layout {
            Layout::Grey => 1,
            Layout::Yuyv => 2,
        };
        let stride = (self.stride as usize).max(w * bpp);
        let used = (meta.bytesused as usize).min(buf.len());
        let need = stride * (h - 1) + w * bpp;
        if used < need {
            return Err(CaptureError::Device {
                device: self.device.clone(),
                detail: format!("short frame: {used} bytes, need {need}"),
            });
        }
        let mut px = Vec::with_capacity(w * h);
        for j in 0..h {
            let row = &buf[j * stride..j * stride + w * bpp];
            match self.layout {
                Layout::Grey => px.extend_from_slice(row),
                Layout::Yuyv => px.extend(row.iter().step_by(2)),
            }
        }
        let driver = Duration::from(meta.timestamp);
        let t = if driver.is_zero() {
            now
        } else {
            let (session0, driver0) = *self.offset.get_or_insert((now, driver));
            session0 + driver.saturating_sub(driver0)
        };
        Ok(TimedFrame {
            t,
            frame: GreyFrame::from_pixels(self.width, self.height, px)?,
        })
    }

    fn describe(&self) -> String {
        format!(
            "V4L2 {} {}x{} {}",
            self.device,
            self.width,
            self.height,
            match self.layout {
                Layout::Grey => "GREY",
                Layout::Yuyv => "YUYV→grey",
            }
        )
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_device_is_a_clear_error() {
        let e = V4l2Camera::open("/dev/no-such-video9", 640, 480, SystemClock::new()).unwrap_err();
        assert!(matches!(e, CaptureError::MissingDevice { .. }), "{e}");
        assert!(e.to_string().contains("/dev/no-such-video9"));
    }
}
