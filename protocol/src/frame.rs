//! Frames on the serial line: a two-byte header, the payload, a CRC-32, all COBS-encoded and
//! terminated by 0x00 (`SPEC.md` §3).
//!
//! ```text
//! raw data frame:  seq  ack  payload(1..=MAX_PAYLOAD)  crc32-le(4)
//! raw pure frame:  flags ack                            crc32-le(4)
//! on the wire:     COBS(raw) 0x00
//! ```
//!
//! A *data frame* carries one message and consumes a sequence number; a *pure frame* (no
//! payload) only acknowledges, pings, or asks for retransmission. The decoder is a byte-at-a-time
//! state machine with a fixed buffer: anything that is too long, not valid COBS, too short or
//! fails its CRC is dropped whole and counted, and decoding resumes at the next 0x00.

use crate::cobs;
use crate::crc::{crc32, Crc32};

/// Largest payload a frame may carry, bytes.
pub const MAX_PAYLOAD: usize = 48;
/// Header bytes before the payload.
pub const HEADER_LEN: usize = 2;
/// CRC bytes after the payload.
pub const CRC_LEN: usize = 4;
/// Largest raw (pre-COBS) frame.
pub const MAX_RAW: usize = HEADER_LEN + MAX_PAYLOAD + CRC_LEN;
/// Largest COBS-encoded frame, without its delimiter.
pub const MAX_ENCODED: usize = cobs::max_encoded_len(MAX_RAW);
/// Largest frame on the wire, delimiter included.
pub const MAX_WIRE: usize = MAX_ENCODED + 1;
/// The frame delimiter.
pub const DELIMITER: u8 = 0x00;

/// Pure-frame flag: the sender wants a pure frame back (heartbeat ping).
pub const FLAG_PING: u8 = 0x01;
/// Pure-frame flag: the sender saw a gap; retransmit everything after `ack` now.
pub const FLAG_NAK: u8 = 0x02;

/// What a decoded frame is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Carries a payload with this sequence number.
    Data { seq: u8 },
    /// Carries only flags.
    Pure { flags: u8 },
}

/// A valid decoded frame, borrowing the decoder's buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame<'a> {
    pub kind: Kind,
    /// The sequence number of the last data frame the sender received in order.
    pub ack: u8,
    pub payload: &'a [u8],
}

/// Why bytes between two delimiters were dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("frame longer than {MAX_ENCODED} encoded bytes")]
    Oversize,
    #[error("invalid COBS encoding")]
    Cobs,
    #[error("frame shorter than a header and CRC")]
    TooShort,
    #[error("CRC mismatch")]
    Crc,
    #[error("payload longer than {MAX_PAYLOAD} bytes")]
    PayloadTooLong,
    #[error("output buffer too small")]
    BufferTooSmall,
}

/// Encode a data frame into `out` (COBS + delimiter). Returns the number of wire bytes.
pub fn encode_data(seq: u8, ack: u8, payload: &[u8], out: &mut [u8]) -> Result<usize, FrameError> {
    if payload.is_empty() || payload.len() > MAX_PAYLOAD {
        return Err(FrameError::PayloadTooLong);
    }
    encode_raw(seq, ack, payload, out)
}

/// Encode a pure frame into `out` (COBS + delimiter). Returns the number of wire bytes.
pub fn encode_pure(flags: u8, ack: u8, out: &mut [u8]) -> Result<usize, FrameError> {
    encode_raw(flags, ack, &[], out)
}

fn encode_raw(b0: u8, ack: u8, payload: &[u8], out: &mut [u8]) -> Result<usize, FrameError> {
    let mut raw = [0u8; MAX_RAW];
    raw[0] = b0;
    raw[1] = ack;
    let end = HEADER_LEN + payload.len();
    raw[HEADER_LEN..end].copy_from_slice(payload);
    let crc = crc32(&raw[..end]);
    raw[end..end + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
    let raw_len = end + CRC_LEN;
    let n = cobs::encode(&raw[..raw_len], out).map_err(|_| FrameError::BufferTooSmall)?;
    if n >= out.len() {
        return Err(FrameError::BufferTooSmall);
    }
    out[n] = DELIMITER;
    Ok(n + 1)
}

/// Counts of what the decoder dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecodeStats {
    pub frames: u32,
    pub oversize: u32,
    pub cobs: u32,
    pub too_short: u32,
    pub crc: u32,
}

impl DecodeStats {
    /// Frames dropped for any reason.
    pub fn dropped(&self) -> u32 {
        self.oversize + self.cobs + self.too_short + self.crc
    }
}

/// Byte-at-a-time frame decoder with a fixed buffer.
#[derive(Debug, Clone)]
pub struct FrameDecoder {
    enc: [u8; MAX_ENCODED],
    len: usize,
    /// Set when the current frame overflowed: skip to the next delimiter.
    overflow: bool,
    raw: [u8; MAX_RAW],
    pub stats: DecodeStats,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDecoder {
    pub const fn new() -> Self {
        FrameDecoder {
            enc: [0; MAX_ENCODED],
            len: 0,
            overflow: false,
            raw: [0; MAX_RAW],
            stats: DecodeStats {
                frames: 0,
                oversize: 0,
                cobs: 0,
                too_short: 0,
                crc: 0,
            },
        }
    }

    /// Forget any partial frame (e.g. after reopening a port).
    pub fn clear(&mut self) {
        self.len = 0;
        self.overflow = false;
    }

    /// Feed one byte. Returns `Some` when a delimiter ends a non-empty frame: the frame, or why
    /// it was dropped (already counted in `stats`).
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame<'_>, FrameError>> {
        if byte != DELIMITER {
            if self.overflow {
                return None;
            }
            if self.len == MAX_ENCODED {
                self.overflow = true;
                self.len = 0;
                return None;
            }
            self.enc[self.len] = byte;
            self.len += 1;
            return None;
        }
        let len = core::mem::replace(&mut self.len, 0);
        if core::mem::replace(&mut self.overflow, false) {
            self.stats.oversize += 1;
            return Some(Err(FrameError::Oversize));
        }
        if len == 0 {
            return None;
        }
        let n = match cobs::decode(&self.enc[..len], &mut self.raw) {
            Ok(n) => n,
            Err(_) => {
                self.stats.cobs += 1;
                return Some(Err(FrameError::Cobs));
            }
        };
        Some(self.parse(n))
    }

    fn parse(&mut self, n: usize) -> Result<Frame<'_>, FrameError> {
        if n < HEADER_LEN + CRC_LEN {
            self.stats.too_short += 1;
            return Err(FrameError::TooShort);
        }
        let body = n - CRC_LEN;
        let mut c = Crc32::new();
        c.update(&self.raw[..body]);
        let mut want = [0u8; 4];
        want.copy_from_slice(&self.raw[body..n]);
        if c.value() != u32::from_le_bytes(want) {
            self.stats.crc += 1;
            return Err(FrameError::Crc);
        }
        self.stats.frames += 1;
        let payload = &self.raw[HEADER_LEN..body];
        let kind = if payload.is_empty() {
            Kind::Pure { flags: self.raw[0] }
        } else {
            Kind::Data { seq: self.raw[0] }
        };
        Ok(Frame {
            kind,
            ack: self.raw[1],
            payload,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn data_and_pure_frames_roundtrip() {
        let mut wire = [0u8; MAX_WIRE];
        let n = encode_data(7, 3, &[2, 96, 0, 0, 0, 120, 120, 0], &mut wire).unwrap();
        let mut d = FrameDecoder::new();
        let mut got = None;
        for &b in &wire[..n] {
            if let Some(r) = d.push(b) {
                let f = r.unwrap();
                got = Some((f.kind, f.ack, f.payload.len()));
            }
        }
        assert_eq!(got, Some((Kind::Data { seq: 7 }, 3, 8)));
        let n = encode_pure(FLAG_PING, 9, &mut wire).unwrap();
        let mut got = None;
        for &b in &wire[..n] {
            if let Some(r) = d.push(b) {
                let f = r.unwrap();
                got = Some((f.kind, f.ack));
            }
        }
        assert_eq!(got, Some((Kind::Pure { flags: FLAG_PING }, 9)));
    }

    #[test]
    fn oversize_is_dropped_and_decoder_resyncs() {
        let mut d = FrameDecoder::new();
        for _ in 0..500 {
            assert!(d.push(0x55).is_none());
        }
        assert_eq!(d.push(0), Some(Err(FrameError::Oversize)));
        let mut wire = [0u8; MAX_WIRE];
        let n = encode_data(1, 0, &[5], &mut wire).unwrap();
        let ok = wire[..n]
            .iter()
            .filter_map(|&b| d.push(b).map(|r| r.is_ok()))
            .next();
        assert_eq!(ok, Some(true));
        assert_eq!(d.stats.oversize, 1);
        assert_eq!(d.stats.frames, 1);
    }

    #[test]
    fn rejects_oversized_payload() {
        let mut wire = [0u8; 200];
        assert_eq!(
            encode_data(0, 0, &[1; MAX_PAYLOAD + 1], &mut wire),
            Err(FrameError::PayloadTooLong)
        );
        assert!(encode_data(0, 0, &[1; MAX_PAYLOAD], &mut wire).unwrap() <= MAX_WIRE);
    }
}
