//! The camera backend that reads the `firmware-sim` binary's camera socket (wire format in
//! `firmware_sim::world::socket`): one request, one frame with its world timestamp.

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::capture::{Camera, CaptureError, GreyFrame, Side, TimedFrame};

/// Largest frame side the client accepts, pixels.
const MAX_SIDE: u32 = 8192;

/// Ask the `firmware-sim` world behind the camera socket at `path` to put a ball at address
/// (between tries of a hole on a HIL rig).
pub fn place_ball_at_address(path: &Path, timeout: Duration) -> Result<(), CaptureError> {
    let mut c = SocketCamera::connect(path, Side::Left, timeout)?;
    c.stream
        .write_all(b"BA")
        .map_err(|e| CaptureError::io(path, e))?;
    let mut head = [0u8; 3];
    c.read(&mut head)?;
    match head {
        [b'A', b'K', 1] => Ok(()),
        [b'A', b'E', 1] => {
            let mut n = [0u8; 2];
            c.read(&mut n)?;
            let mut msg = vec![0u8; u16::from_le_bytes(n) as usize];
            c.read(&mut msg)?;
            Err(c.bad(format!(
                "camera server error: {}",
                String::from_utf8_lossy(&msg)
            )))
        }
        other => Err(c.bad(format!("not a camera socket reply (header {other:02x?})"))),
    }
}

/// One camera served on a Unix socket.
#[derive(Debug)]
pub struct SocketCamera {
    path: PathBuf,
    side: Side,
    stream: UnixStream,
}

impl SocketCamera {
    /// Connect to the socket at `path` for camera `side`. `timeout` bounds each frame wait.
    pub fn connect(path: &Path, side: Side, timeout: Duration) -> Result<Self, CaptureError> {
        let stream = UnixStream::connect(path).map_err(|e| CaptureError::Device {
            device: path.display().to_string(),
            detail: format!("cannot connect to the camera socket: {e}"),
        })?;
        let t = (!timeout.is_zero()).then_some(timeout);
        stream
            .set_read_timeout(t)
            .and_then(|_| stream.set_write_timeout(t))
            .map_err(|e| CaptureError::io(path, e))?;
        Ok(SocketCamera {
            path: path.to_path_buf(),
            side,
            stream,
        })
    }

    fn bad(&self, detail: String) -> CaptureError {
        CaptureError::Device {
            device: self.path.display().to_string(),
            detail,
        }
    }

    fn read(&mut self, buf: &mut [u8]) -> Result<(), CaptureError> {
        self.stream.read_exact(buf).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => CaptureError::StreamEnded,
            _ => CaptureError::io(&self.path, e),
        })
    }
}

impl Camera for SocketCamera {
    fn next_frame(&mut self) -> Result<TimedFrame, CaptureError> {
        let want = match self.side {
            Side::Left => b'L',
            Side::Right => b'R',
        };
        self.stream
            .write_all(&[b'F', want])
            .map_err(|e| CaptureError::io(&self.path, e))?;
        let mut head = [0u8; 3];
        self.read(&mut head)?;
        match head {
            [b'A', b'F', 1] => {}
            [b'A', b'E', 1] => {
                let mut n = [0u8; 2];
                self.read(&mut n)?;
                let mut msg = vec![0u8; u16::from_le_bytes(n) as usize];
                self.read(&mut msg)?;
                return Err(self.bad(format!(
                    "camera server error: {}",
                    String::from_utf8_lossy(&msg)
                )));
            }
            other => {
                return Err(self.bad(format!(
                    "not a camera socket reply (header {other:02x?}; expected version 1)"
                )))
            }
        }
        let mut rest = [0u8; 17];
        self.read(&mut rest)?;
        if rest[0] != want {
            return Err(self.bad(format!(
                "asked for the {} camera, got side byte {:#04x}",
                self.side, rest[0]
            )));
        }
        let u32_at =
            |k: usize| u32::from_le_bytes([rest[k], rest[k + 1], rest[k + 2], rest[k + 3]]);
        let width = u32_at(1);
        let height = u32_at(5);
        let mut t = [0u8; 8];
        t.copy_from_slice(&rest[9..17]);
        let t_us = u64::from_le_bytes(t);
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(CaptureError::BadFrameSize {
                width,
                height,
                len: 0,
                why: "camera socket announced an impossible frame size",
            });
        }
        let mut pixels = vec![0u8; width as usize * height as usize];
        self.read(&mut pixels)?;
        Ok(TimedFrame {
            t: Duration::from_micros(t_us),
            frame: GreyFrame::from_pixels(width, height, pixels)?,
        })
    }

    fn describe(&self) -> String {
        format!(
            "camera socket {} ({} camera)",
            self.path.display(),
            self.side
        )
    }
}
