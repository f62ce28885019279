//! The camera socket's wire contract (SPEC.md §"Camera socket"): how a host asks the simulated
//! world for camera frames and ball placement over a local stream socket, and how the world
//! answers. The server (`firmware-sim`) and the client (`arnie`'s socket camera) both encode and
//! decode through this module, so every byte is written once.
//!
//! All integers are little-endian. A request is two bytes; a reply opens with a three-byte head
//! (`'A'`, kind, [`VERSION`]) and, by kind, a body:
//!
//! ```text
//!   request   'F' side         a frame from camera side ('L' | 'R')
//!             'B' 'A'          place a ball at address (the rig's ball return)
//!   ok        'A' 'K' 1        reply to 'B' 'A'
//!   frame     'A' 'F' 1  side(1)  width(u32)  height(u32)  t_us(u64)  width×height grey bytes
//!   error     'A' 'E' 1  n(u16)  n bytes of UTF-8
//! ```

use crate::golf::Side;

/// The camera socket's version, the third byte of every reply.
pub const VERSION: u8 = 1;
/// Length of a request.
pub const REQUEST_LEN: usize = 2;
/// Length of every reply's head: `'A'`, kind, version.
pub const REPLY_HEAD_LEN: usize = 3;
/// Length of a frame reply's fields after the head: side, width, height, capture time.
pub const FRAME_FIELDS_LEN: usize = 17;
/// Length of a frame reply's header (head and fields), before the pixels.
pub const FRAME_HEADER_LEN: usize = REPLY_HEAD_LEN + FRAME_FIELDS_LEN;
/// Length of an error reply's message-length field after the head.
pub const ERROR_LEN_LEN: usize = 2;
/// The longest error message a reply carries, bytes (its length is a u16).
pub const MAX_ERROR_MESSAGE: usize = u16::MAX as usize;

/// A client's request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request {
    /// That camera's next frame.
    Frame(Side),
    /// Put a ball at rest at address.
    PlaceBall,
}

/// What a reply's head says follows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplyKind {
    /// `'K'`: the request was done; nothing follows.
    Ok,
    /// `'F'`: [`FrameFields`], then the pixels.
    Frame,
    /// `'E'`: a u16 length, then that many bytes of UTF-8.
    Error,
}

/// A frame reply's fields after the head.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameFields {
    pub side: Side,
    pub width: u32,
    pub height: u32,
    /// Capture time on the world's clock, µs.
    pub t_us: u64,
}

/// Bytes that are not what the camera socket contract allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CameraSocketError {
    #[error("bad request {0:02x?}: expected 'F' then 'L' or 'R', or 'B' 'A'")]
    BadRequest([u8; REQUEST_LEN]),
    #[error("not a camera socket reply (header {0:02x?})")]
    NotAReply([u8; REPLY_HEAD_LEN]),
    #[error("camera socket version {got}, this side speaks version {}", VERSION)]
    Version { got: u8 },
    #[error("side byte {0:#04x} is neither 'L' nor 'R'")]
    BadSide(u8),
}

/// The byte that names a camera side.
pub const fn side_byte(side: Side) -> u8 {
    match side {
        Side::Left => b'L',
        Side::Right => b'R',
    }
}

/// The camera side a byte names.
pub const fn side_from_byte(b: u8) -> Result<Side, CameraSocketError> {
    match b {
        b'L' => Ok(Side::Left),
        b'R' => Ok(Side::Right),
        other => Err(CameraSocketError::BadSide(other)),
    }
}

impl Request {
    pub const fn encode(self) -> [u8; REQUEST_LEN] {
        match self {
            Request::Frame(side) => [b'F', side_byte(side)],
            Request::PlaceBall => [b'B', b'A'],
        }
    }

    pub const fn decode(b: [u8; REQUEST_LEN]) -> Result<Request, CameraSocketError> {
        match b {
            [b'F', b'L'] => Ok(Request::Frame(Side::Left)),
            [b'F', b'R'] => Ok(Request::Frame(Side::Right)),
            [b'B', b'A'] => Ok(Request::PlaceBall),
            other => Err(CameraSocketError::BadRequest(other)),
        }
    }
}

impl ReplyKind {
    const fn byte(self) -> u8 {
        match self {
            ReplyKind::Ok => b'K',
            ReplyKind::Frame => b'F',
            ReplyKind::Error => b'E',
        }
    }

    /// The head of a reply of this kind.
    pub const fn head(self) -> [u8; REPLY_HEAD_LEN] {
        [b'A', self.byte(), VERSION]
    }

    /// Read a reply's head. A known kind with another version is a [`CameraSocketError::Version`]
    /// error: the rest of the reply cannot be trusted to have this layout.
    pub const fn decode_head(h: [u8; REPLY_HEAD_LEN]) -> Result<ReplyKind, CameraSocketError> {
        let kind = match h {
            [b'A', b'K', _] => ReplyKind::Ok,
            [b'A', b'F', _] => ReplyKind::Frame,
            [b'A', b'E', _] => ReplyKind::Error,
            other => return Err(CameraSocketError::NotAReply(other)),
        };
        if h[2] != VERSION {
            return Err(CameraSocketError::Version { got: h[2] });
        }
        Ok(kind)
    }
}

impl FrameFields {
    /// The frame reply's header: head and fields. The pixels follow it.
    pub fn encode_header(&self) -> [u8; FRAME_HEADER_LEN] {
        let mut out = [0u8; FRAME_HEADER_LEN];
        out[..REPLY_HEAD_LEN].copy_from_slice(&ReplyKind::Frame.head());
        out[3] = side_byte(self.side);
        out[4..8].copy_from_slice(&self.width.to_le_bytes());
        out[8..12].copy_from_slice(&self.height.to_le_bytes());
        out[12..20].copy_from_slice(&self.t_us.to_le_bytes());
        out
    }

    /// Read the fields that follow a frame reply's head.
    pub fn decode(b: &[u8; FRAME_FIELDS_LEN]) -> Result<FrameFields, CameraSocketError> {
        let u32_at = |k: usize| u32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
        let mut t = [0u8; 8];
        t.copy_from_slice(&b[9..17]);
        Ok(FrameFields {
            side: side_from_byte(b[0])?,
            width: u32_at(1),
            height: u32_at(5),
            t_us: u64::from_le_bytes(t),
        })
    }

    /// Pixel bytes that follow the header.
    pub fn pixel_len(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

/// The head and length of an error reply carrying `message`, and the part of the message that
/// fits (messages longer than [`MAX_ERROR_MESSAGE`] bytes are cut there, perhaps mid-character).
pub fn error_header(message: &str) -> ([u8; REPLY_HEAD_LEN + ERROR_LEN_LEN], &[u8]) {
    let bytes = &message.as_bytes()[..message.len().min(MAX_ERROR_MESSAGE)];
    let mut out = [0u8; REPLY_HEAD_LEN + ERROR_LEN_LEN];
    out[..REPLY_HEAD_LEN].copy_from_slice(&ReplyKind::Error.head());
    out[REPLY_HEAD_LEN..].copy_from_slice(&(bytes.len() as u16).to_le_bytes());
    (out, bytes)
}

/// The message length that follows an error reply's head.
pub const fn decode_error_len(b: [u8; ERROR_LEN_LEN]) -> usize {
    u16::from_le_bytes(b) as usize
}
