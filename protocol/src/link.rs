//! The link state machine: exactly-once, in-order delivery over a lossy byte line
//! (`SPEC.md` §5). Both peers run the same machine; only the heartbeat differs by role.
//!
//! - Sender: data frames get consecutive 8-bit sequence numbers; at most `W` are in flight
//!   (unacknowledged). The retransmission timeout adapts to the measured round trip
//!   (Jacobson/Karels, RFC 6298: SRTT, RTTVAR, RTO = SRTT + 4·RTTVAR, Karn's rule: no samples
//!   from retransmitted frames, exponential back-off on timeout). On timeout, or on a NAK, every
//!   unacknowledged frame is sent again in order (go-back-N).
//! - Receiver: delivers a data frame only if it carries the next expected sequence number. An
//!   older number is a duplicate: acknowledged again, not delivered. A newer one means a frame
//!   was lost: dropped, and answered once per gap with a NAK so the sender need not wait for its
//!   timeout.
//! - Every frame carries a cumulative `ack`. Acks piggyback on data; when none is going out,
//!   [`Link::poll`] sends a pure frame.
//! - The host pings (pure frame with `FLAG_PING`) when it has sent nothing for the heartbeat
//!   interval; the device answers every ping with a pure frame. So the device hears the host
//!   at least every heartbeat (its watchdog) and the host hears the device (link-lost detection).
//!
//! Time is whatever microsecond count the caller passes in, so the same code runs on a
//! microcontroller timer, the system clock, or a simulation's virtual clock.

use crate::frame::{self, Frame, Kind, FLAG_NAK, FLAG_PING, MAX_PAYLOAD, MAX_WIRE};

/// Default in-flight window, frames.
pub const WINDOW: usize = 8;
/// Retransmission timeout before any round trip was measured, µs.
pub const RTO_INITIAL_US: u64 = 200_000;
/// Floor of the adaptive retransmission timeout, µs.
pub const RTO_MIN_US: u64 = 10_000;
/// Ceiling of the retransmission timeout (also after back-off), µs.
pub const RTO_MAX_US: u64 = 1_000_000;
/// The host pings when it has sent nothing for this long, µs.
pub const HEARTBEAT_US: u64 = 100_000;
/// A device with an open session that has heard no valid frame for longer than this ends the
/// session and, if a motion was running or queued, stops every motor and latches
/// `Fault::Watchdog`, µs.
pub const WATCHDOG_US: u64 = 500_000;
/// The host declares the link lost when it has heard nothing for this long, or when frames in
/// flight have made no progress for this long, µs.
pub const LINK_LOST_US: u64 = 1_500_000;

/// Which end of the line this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Sends heartbeats.
    Host,
    /// Answers heartbeats.
    Device,
}

/// Timer settings. `Default` is the documented protocol values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkConfig {
    pub rto_initial_us: u64,
    pub rto_min_us: u64,
    pub rto_max_us: u64,
    /// Host only: ping when idle this long.
    pub heartbeat_us: u64,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            rto_initial_us: RTO_INITIAL_US,
            rto_min_us: RTO_MIN_US,
            rto_max_us: RTO_MAX_US,
            heartbeat_us: HEARTBEAT_US,
        }
    }
}

/// What [`Link::on_frame`] made of a valid frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rx {
    /// A new data frame, in order: hand its payload to the application, exactly once.
    Deliver { seq: u8 },
    /// A data frame already delivered (a retransmission or a duplicate): re-acknowledged.
    Duplicate,
    /// A data frame beyond a gap: dropped, a NAK is due.
    OutOfOrder,
    /// A pure frame (ack, ping or NAK): nothing to deliver.
    Control,
    /// The next expected data frame, refused because the application had no room for it: not
    /// acknowledged, so the sender will retransmit it.
    Busy,
}

/// Why a send was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LinkError {
    #[error("the send window is full")]
    WindowFull,
    #[error("payload is empty or longer than {MAX_PAYLOAD} bytes")]
    BadPayload,
}

/// Counters, for diagnostics and benchmarks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    pub data_sent: u32,
    pub retransmitted: u32,
    pub timeouts: u32,
    pub naks_sent: u32,
    pub naks_received: u32,
    pub delivered: u32,
    pub duplicates: u32,
    pub out_of_order: u32,
    pub pure_sent: u32,
}

#[derive(Debug, Clone, Copy)]
struct Pending {
    seq: u8,
    len: u8,
    payload: [u8; MAX_PAYLOAD],
    sent_us: u64,
    retransmitted: bool,
}

/// Signed distance from `b` to `a` in sequence space.
pub const fn seq_diff(a: u8, b: u8) -> i8 {
    a.wrapping_sub(b) as i8
}

/// One end of a link with an in-flight window of `W` frames (`W` < 128).
#[derive(Debug, Clone)]
pub struct Link<const W: usize = WINDOW> {
    role: Role,
    cfg: LinkConfig,
    next_seq: u8,
    unacked: heapless::Deque<Pending, W>,
    srtt_us: Option<u64>,
    rttvar_us: u64,
    rto_us: u64,
    /// When the oldest frame in flight is due for retransmission.
    deadline_us: Option<u64>,
    retransmit_now: bool,
    last_progress_us: u64,
    last_tx_us: u64,
    expected: u8,
    ack_owed: bool,
    nak_owed: bool,
    nak_sent_for: Option<u8>,
    last_rx_us: u64,
    heard: bool,
    pub stats: LinkStats,
}

impl<const W: usize> Link<W> {
    /// A fresh link; `now_us` starts its timers.
    pub fn new(role: Role, cfg: LinkConfig, now_us: u64) -> Self {
        Link {
            role,
            cfg,
            next_seq: 0,
            unacked: heapless::Deque::new(),
            srtt_us: None,
            rttvar_us: 0,
            rto_us: cfg.rto_initial_us,
            deadline_us: None,
            retransmit_now: false,
            last_progress_us: now_us,
            last_tx_us: now_us,
            expected: 0,
            ack_owed: false,
            nak_owed: false,
            nak_sent_for: None,
            last_rx_us: now_us,
            heard: false,
            stats: LinkStats::default(),
        }
    }

    /// Forget everything (new session): sequence numbers restart at 0, nothing in flight.
    pub fn restart(&mut self, now_us: u64) {
        *self = Link::new(self.role, self.cfg, now_us);
    }

    /// Make `seq` the next expected receive sequence number. Used when a session-opening frame
    /// (Hello with a new nonce, or the HelloAck answering ours) arrives: it defines the peer's
    /// numbering (SPEC.md §5.5).
    pub fn rebase_rx(&mut self, seq: u8) {
        self.expected = seq;
        self.nak_sent_for = None;
        self.nak_owed = false;
    }

    /// Free slots in the send window.
    pub fn window_free(&self) -> usize {
        W - self.unacked.len()
    }

    /// Frames sent but not yet acknowledged.
    pub fn in_flight(&self) -> usize {
        self.unacked.len()
    }

    /// The current retransmission timeout, µs.
    pub fn rto_us(&self) -> u64 {
        self.rto_us
    }

    /// The smoothed round-trip time, µs, once measured.
    pub fn srtt_us(&self) -> Option<u64> {
        self.srtt_us
    }

    /// When the last valid frame arrived (or the link started), µs.
    pub fn last_rx_us(&self) -> u64 {
        self.last_rx_us
    }

    /// Whether any valid frame has arrived since the link (re)started.
    pub fn heard_anything(&self) -> bool {
        self.heard
    }

    /// How long frames in flight have gone without any being acknowledged, µs (0 when idle).
    pub fn stalled_for_us(&self, now_us: u64) -> u64 {
        if self.unacked.is_empty() {
            0
        } else {
            now_us.saturating_sub(self.last_progress_us)
        }
    }

    /// Discard every frame in flight (the peer is gone).
    pub fn drop_in_flight(&mut self) {
        self.unacked.clear();
        self.deadline_us = None;
        self.retransmit_now = false;
    }

    /// The sequence number the next data frame will carry.
    pub fn next_seq(&self) -> u8 {
        self.next_seq
    }

    fn ack_value(&self) -> u8 {
        self.expected.wrapping_sub(1)
    }

    /// Queue `payload` as the next data frame and write it out through `tx`. Returns its
    /// sequence number.
    pub fn send(
        &mut self,
        payload: &[u8],
        now_us: u64,
        tx: &mut impl FnMut(&[u8]),
    ) -> Result<u8, LinkError> {
        if payload.is_empty() || payload.len() > MAX_PAYLOAD {
            return Err(LinkError::BadPayload);
        }
        if self.unacked.is_full() {
            return Err(LinkError::WindowFull);
        }
        let seq = self.next_seq;
        let mut p = Pending {
            seq,
            len: payload.len() as u8,
            payload: [0; MAX_PAYLOAD],
            sent_us: now_us,
            retransmitted: false,
        };
        p.payload[..payload.len()].copy_from_slice(payload);
        if self.unacked.is_empty() {
            self.deadline_us = Some(now_us + self.rto_us);
            self.last_progress_us = now_us;
        }
        if self.unacked.push_back(p).is_err() {
            return Err(LinkError::WindowFull);
        }
        self.next_seq = seq.wrapping_add(1);
        self.emit_data(seq, payload, now_us, tx);
        self.stats.data_sent += 1;
        Ok(seq)
    }

    fn emit_data(&mut self, seq: u8, payload: &[u8], now_us: u64, tx: &mut impl FnMut(&[u8])) {
        let mut buf = [0u8; MAX_WIRE];
        if let Ok(n) = frame::encode_data(seq, self.ack_value(), payload, &mut buf) {
            tx(&buf[..n]);
        }
        self.ack_owed = false;
        self.last_tx_us = now_us;
    }

    fn emit_pure(&mut self, flags: u8, now_us: u64, tx: &mut impl FnMut(&[u8])) {
        let mut buf = [0u8; MAX_WIRE];
        if let Ok(n) = frame::encode_pure(flags, self.ack_value(), &mut buf) {
            tx(&buf[..n]);
        }
        self.ack_owed = false;
        self.last_tx_us = now_us;
        self.stats.pure_sent += 1;
    }

    /// Process a valid frame from the peer.
    pub fn on_frame(&mut self, f: &Frame<'_>, now_us: u64) -> Rx {
        self.on_frame_if(f, now_us, true)
    }

    /// Like [`Link::on_frame`], but a new in-order data frame is only taken when `room` is true
    /// (flow control: a controller whose reply queue is full leaves the frame unacknowledged).
    pub fn on_frame_if(&mut self, f: &Frame<'_>, now_us: u64, room: bool) -> Rx {
        self.last_rx_us = now_us;
        self.heard = true;
        self.process_ack(f.ack, now_us);
        match f.kind {
            Kind::Pure { flags } => {
                if flags & FLAG_NAK != 0 && !self.unacked.is_empty() {
                    self.stats.naks_received += 1;
                    self.retransmit_now = true;
                }
                if flags & FLAG_PING != 0 && self.role == Role::Device {
                    self.ack_owed = true;
                }
                Rx::Control
            }
            Kind::Data { seq } => {
                let d = seq_diff(seq, self.expected);
                if d == 0 && !room {
                    return Rx::Busy;
                }
                self.ack_owed = true;
                if d == 0 {
                    self.expected = self.expected.wrapping_add(1);
                    self.nak_sent_for = None;
                    self.stats.delivered += 1;
                    Rx::Deliver { seq }
                } else if d < 0 {
                    self.stats.duplicates += 1;
                    Rx::Duplicate
                } else {
                    self.stats.out_of_order += 1;
                    if self.nak_sent_for != Some(self.expected) {
                        self.nak_sent_for = Some(self.expected);
                        self.nak_owed = true;
                    }
                    Rx::OutOfOrder
                }
            }
        }
    }

    fn process_ack(&mut self, ack: u8, now_us: u64) {
        let Some(oldest) = self.unacked.front() else {
            return;
        };
        let n = seq_diff(ack, oldest.seq) as i16 + 1;
        if n < 1 || n as usize > self.unacked.len() {
            return; // acknowledges nothing new, or something never sent: ignore
        }
        let mut sample = None;
        for _ in 0..n {
            if let Some(p) = self.unacked.pop_front() {
                if !p.retransmitted {
                    sample = Some(now_us.saturating_sub(p.sent_us));
                }
            }
        }
        if let Some(r) = sample {
            self.update_rto(r);
        } else if self.srtt_us.is_some() {
            // Progress without a sample (Karn): undo the back-off from the measured estimate.
            self.rto_us = self.computed_rto();
        }
        self.last_progress_us = now_us;
        self.deadline_us = if self.unacked.is_empty() {
            None
        } else {
            Some(now_us + self.rto_us)
        };
    }

    fn computed_rto(&self) -> u64 {
        let srtt = self.srtt_us.unwrap_or(self.cfg.rto_initial_us);
        (srtt + (4 * self.rttvar_us).max(1_000)).clamp(self.cfg.rto_min_us, self.cfg.rto_max_us)
    }

    fn update_rto(&mut self, r: u64) {
        match self.srtt_us {
            None => {
                self.srtt_us = Some(r);
                self.rttvar_us = r / 2;
            }
            Some(srtt) => {
                let err = srtt.abs_diff(r);
                self.rttvar_us = (3 * self.rttvar_us + err) / 4;
                self.srtt_us = Some((7 * srtt + r) / 8);
            }
        }
        self.rto_us = self.computed_rto();
    }

    /// Run the timers and emit whatever is due: retransmissions (on timeout or NAK), a pure
    /// ack/NAK if one is owed, and (host) a heartbeat ping.
    pub fn poll(&mut self, now_us: u64, tx: &mut impl FnMut(&[u8])) {
        let timed_out = matches!(self.deadline_us, Some(d) if now_us >= d);
        if timed_out {
            self.stats.timeouts += 1;
            self.rto_us = (self.rto_us * 2).min(self.cfg.rto_max_us);
        }
        if (timed_out || self.retransmit_now) && !self.unacked.is_empty() {
            self.retransmit_now = false;
            let mut frames: heapless::Vec<(u8, u8, [u8; MAX_PAYLOAD]), W> = heapless::Vec::new();
            for p in self.unacked.iter_mut() {
                p.retransmitted = true;
                p.sent_us = now_us;
                let _ = frames.push((p.seq, p.len, p.payload));
            }
            for (seq, len, payload) in &frames {
                self.emit_data(*seq, &payload[..*len as usize], now_us, tx);
                self.stats.retransmitted += 1;
            }
            self.deadline_us = Some(now_us + self.rto_us);
        }
        self.retransmit_now = false;
        if self.nak_owed {
            self.nak_owed = false;
            self.stats.naks_sent += 1;
            self.emit_pure(FLAG_NAK, now_us, tx);
        } else if self.ack_owed {
            self.emit_pure(0, now_us, tx);
        } else if self.role == Role::Host
            && now_us.saturating_sub(self.last_tx_us) >= self.cfg.heartbeat_us
        {
            self.emit_pure(FLAG_PING, now_us, tx);
        }
    }

    /// The earliest instant at which [`Link::poll`] has timer work to do, µs.
    pub fn next_deadline_us(&self) -> u64 {
        let hb = if self.role == Role::Host {
            self.last_tx_us + self.cfg.heartbeat_us
        } else {
            u64::MAX
        };
        match self.deadline_us {
            Some(d) => d.min(hb),
            None => hb,
        }
    }
}
