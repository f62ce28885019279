//! The device end of a controller's serial link: UART-style byte buffers, the frame decoder,
//! the protocol link state machine, session opening (SPEC.md §5.5) and a reply outbox.
//!
//! Shared by the arm and base controllers, which only see delivered command payloads and queue
//! reply payloads. Fixed-size buffers throughout: bytes that arrive while the receive buffer is
//! full are lost (and counted), like a UART overrun; the link layer recovers them.

use protocol::frame::{FrameDecoder, Kind, MAX_PAYLOAD};
use protocol::link::{Link, LinkConfig, Role, Rx, LINK_LOST_US};
use protocol::{decode_payload, encode_payload, Hello};

/// Receive buffer, bytes (a few full windows of frames).
pub const RX_BUFFER: usize = 1024;
/// Transmit buffer, bytes.
pub const TX_BUFFER: usize = 2048;
/// Replies waiting for room in the send window.
pub const OUTBOX: usize = 24;
/// A new command is taken only while this many outbox slots are free: its immediate reply plus
/// a Done for every motion the queue can hold.
const OUTBOX_RESERVE: usize = protocol::limits::MOTION_QUEUE_DEPTH + 2;

/// Diagnostics of one device link.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DeviceLinkStats {
    pub rx_overruns: u32,
    pub tx_overruns: u32,
    pub sessions: u32,
    pub peer_gone: u32,
}

#[derive(Debug, Clone, Copy)]
struct OutMsg {
    len: u8,
    buf: [u8; MAX_PAYLOAD],
}

/// One delivered command: its frame sequence number and payload.
#[derive(Debug)]
pub struct Delivered<'a> {
    pub seq: u8,
    pub payload: &'a [u8],
    /// Set when this frame opened a new session (a Hello with a new nonce).
    pub new_session: bool,
}

/// The device end of the link.
#[derive(Debug)]
pub struct DeviceLink {
    rx: heapless::Deque<u8, RX_BUFFER>,
    tx: heapless::Deque<u8, TX_BUFFER>,
    decoder: FrameDecoder,
    link: Link,
    outbox: heapless::Deque<OutMsg, OUTBOX>,
    nonce: Option<u32>,
    pub stats: DeviceLinkStats,
}

impl Default for DeviceLink {
    fn default() -> Self {
        Self::new()
    }
}

impl DeviceLink {
    pub fn new() -> Self {
        DeviceLink {
            rx: heapless::Deque::new(),
            tx: heapless::Deque::new(),
            decoder: FrameDecoder::new(),
            link: Link::new(Role::Device, LinkConfig::default(), 0),
            outbox: heapless::Deque::new(),
            nonce: None,
            stats: DeviceLinkStats::default(),
        }
    }

    /// Bytes from the line (the UART receive interrupt). Returns how many were buffered.
    pub fn feed(&mut self, bytes: &[u8]) -> usize {
        let mut n = 0;
        for &b in bytes {
            if self.rx.push_back(b).is_err() {
                self.stats.rx_overruns += 1;
            } else {
                n += 1;
            }
        }
        n
    }

    /// Bytes for the line (the UART transmit interrupt). Returns how many were written.
    pub fn drain_tx(&mut self, out: &mut [u8]) -> usize {
        let mut n = 0;
        while n < out.len() {
            match self.tx.pop_front() {
                Some(b) => {
                    out[n] = b;
                    n += 1;
                }
                None => break,
            }
        }
        n
    }

    /// Whether bytes are waiting to go out.
    pub fn tx_pending(&self) -> usize {
        self.tx.len()
    }

    /// The link's last valid frame time, µs (for the watchdog).
    pub fn last_rx_us(&self) -> u64 {
        self.link.last_rx_us()
    }

    /// Link counters.
    pub fn link_stats(&self) -> protocol::link::LinkStats {
        self.link.stats
    }

    /// Frame decoder counters (dropped garbage, bad CRCs, oversize frames).
    pub fn decode_stats(&self) -> protocol::frame::DecodeStats {
        self.decoder.stats
    }

    /// Decode everything received and call `handle` for each command delivered in order
    /// (exactly once). `handle` queues its replies through the [`Outbox`].
    pub fn service(
        &mut self,
        now_us: u64,
        handle: &mut impl FnMut(Delivered<'_>, &mut Outbox<'_>),
    ) {
        let DeviceLink {
            rx,
            decoder,
            link,
            outbox,
            nonce,
            stats,
            ..
        } = self;
        while let Some(b) = rx.pop_front() {
            let Some(Ok(f)) = decoder.push(b) else {
                continue;
            };
            let mut new_session = false;
            if let Kind::Data { seq } = f.kind {
                if let Some(h) = peek_hello(f.payload) {
                    if *nonce != Some(h.nonce) {
                        link.restart(now_us);
                        link.rebase_rx(seq);
                        outbox.clear();
                        *nonce = Some(h.nonce);
                        stats.sessions += 1;
                        new_session = true;
                    }
                }
            }
            let room = OUTBOX - outbox.len() >= OUTBOX_RESERVE;
            if let Rx::Deliver { seq } = link.on_frame_if(&f, now_us, room) {
                let mut ob = Outbox { q: outbox };
                handle(
                    Delivered {
                        seq,
                        payload: f.payload,
                        new_session,
                    },
                    &mut ob,
                );
            }
        }
    }

    /// Queue a reply outside of [`DeviceLink::service`] (e.g. a Done from the motion loop).
    pub fn reply<T: protocol::serde::Serialize>(&mut self, msg: &T) {
        Outbox {
            q: &mut self.outbox,
        }
        .push(msg);
    }

    /// Move queued replies into the send window and run the link timers.
    pub fn flush(&mut self, now_us: u64) {
        let DeviceLink {
            tx,
            link,
            outbox,
            stats,
            ..
        } = self;
        let mut sink = |bytes: &[u8]| {
            for &b in bytes {
                if tx.push_back(b).is_err() {
                    stats.tx_overruns += 1;
                }
            }
        };
        if link.stalled_for_us(now_us) > LINK_LOST_US {
            // Nobody has acknowledged anything for a long time: the host is gone. Stop
            // retransmitting into the void; the next host opens a new session anyway.
            link.drop_in_flight();
            outbox.clear();
            stats.peer_gone += 1;
        }
        while link.window_free() > 0 {
            let Some(m) = outbox.pop_front() else { break };
            let _ = link.send(&m.buf[..m.len as usize], now_us, &mut sink);
        }
        link.poll(now_us, &mut sink);
    }
}

/// Where a command handler queues its replies.
#[derive(Debug)]
pub struct Outbox<'a> {
    q: &'a mut heapless::Deque<OutMsg, OUTBOX>,
}

impl Outbox<'_> {
    /// Queue one reply. Replies that do not encode or find no room are dropped; the reserve
    /// kept by flow control makes the latter impossible for well-formed traffic.
    pub fn push<T: protocol::serde::Serialize>(&mut self, msg: &T) {
        let mut m = OutMsg {
            len: 0,
            buf: [0; MAX_PAYLOAD],
        };
        if let Ok(n) = encode_payload(msg, &mut m.buf) {
            m.len = n as u8;
            let _ = self.q.push_back(m);
        }
    }
}

/// The Hello in a command payload, if it is one: variant 0 of both command enums (SPEC §4.1).
pub fn peek_hello(payload: &[u8]) -> Option<Hello> {
    match payload.split_first() {
        Some((0, rest)) => decode_payload::<Hello>(rest).ok(),
        _ => None,
    }
}
