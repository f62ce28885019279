//! Every message either controller sends or receives, and the schema fingerprint computed from
//! their definitions.
//!
//! Payloads are postcard-encoded (see `SPEC.md` §4). The definitions are written once, inside
//! the crate-private `wire_schema!`; the macro emits the types and also the exact text of the
//! definitions, from which [`SCHEMA_FINGERPRINT`] is hashed. Change any message (a field, its
//! type, a variant, their order) and the fingerprint changes, so a host and a firmware built
//! from different definitions refuse each other at the handshake instead of misreading bytes.
//!
//! Field documentation lives in `//` comments inside the macro (they are not tokens, so they do
//! not feed the fingerprint) and in `SPEC.md`.

use serde::{Deserialize, Serialize};

/// Protocol version carried in [`Hello`] and [`HelloAck`]. Bumped on any change to framing or
/// link rules (message changes are caught by the fingerprint).
pub const PROTOCOL_VERSION: u16 = 1;

macro_rules! wire_schema {
    ($($item:item)*) => {
        $(
            #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
            $item
        )*
        /// The message definitions exactly as written, whitespace aside; hashed into
        /// [`SCHEMA_FINGERPRINT`].
        pub const SCHEMA_TEXT: &str = concat!($(stringify!($item), "\n"),*);
    };
}

wire_schema! {
    // Opens a session. Variant 0 of both command enums; its layout never changes so that any
    // two versions can at least tell each other apart.
    pub struct Hello {
        pub version: u16,
        pub schema: u32,
        // Chosen afresh by each host connection; a Hello with a new nonce starts a new session.
        pub nonce: u32,
    }

    pub enum DeviceKind {
        Arm,
        Base,
    }

    // Variant 0 of both reply enums; layout frozen like Hello's.
    pub struct HelloAck {
        pub version: u16,
        pub schema: u32,
        // Echo of the Hello's nonce.
        pub nonce: u32,
        pub device: DeviceKind,
    }

    // Relative joint steps in Step order: base, shoulder, elbow, left wrist, right wrist,
    // gripper. speed: 1..=255, see motion::step_rate_steps_s.
    pub struct Step {
        pub speed: u8,
        pub steps: [i32; 6],
    }

    pub enum ArmCommand {
        Hello(Hello),
        Home,
        Step(Step),
        Stop,
        Reset,
        Status,
    }

    // angle_urad: relative turn in microradians, positive counter-clockwise from above.
    pub struct Rotate {
        pub angle_urad: i32,
        pub speed_mrad_s: u16,
    }

    // distance_um: along the current heading, positive forward (+Y of the base frame).
    pub struct Translate {
        pub distance_um: i32,
        pub speed_mm_s: u16,
    }

    pub enum BaseCommand {
        Hello(Hello),
        Rotate(Rotate),
        Translate(Translate),
        Stop,
        Reset,
        Status,
    }

    // Latched conditions that stop every motor until Reset.
    pub enum Fault {
        // No valid frame from the host within the watchdog period while moving.
        Watchdog,
        // An axis never reached its home switch within its travel.
        HomeFailed,
        // The motion planner found a target outside the soft limits (should be unreachable:
        // commands are checked before they run).
        LimitReached,
    }

    pub enum ErrorCode {
        // A command other than Hello before a session was opened.
        HandshakeRequired,
        // The payload is not a command this device knows (unknown id, bad field, trailing bytes).
        Malformed,
        // The command would take an axis (or the wrist pitch) past its soft limit. Nothing moved.
        LimitExceeded,
        // Speed code 0, or a base speed above its limit.
        BadSpeed,
        // A latched fault refuses motion until Reset.
        Faulted,
        // The motion queue is full.
        QueueFull,
        // Step before Home: positions are unknown.
        NotHomed,
        // A move larger than the per-command bound.
        TooLarge,
    }

    pub struct ArmStatus {
        pub positions: [i32; 6],
        pub executed: u32,
        pub crc: u32,
        pub fault: Option<Fault>,
        pub homed: bool,
        pub moving: bool,
        pub queued: u8,
    }

    pub enum ArmReply {
        HelloAck(HelloAck),
        // cmd: the link sequence number of the command frame this answers.
        Ack { cmd: u8 },
        // The command's motion finished (or was cut short by Stop/fault: see SPEC.md §6).
        Done { cmd: u8, positions: [i32; 6] },
        Status(ArmStatus),
        Error { cmd: u8, code: ErrorCode },
    }

    pub struct BaseStatus {
        pub heading_urad: i64,
        pub odometer_um: i64,
        pub executed: u32,
        pub crc: u32,
        pub fault: Option<Fault>,
        pub moving: bool,
        pub queued: u8,
    }

    pub enum BaseReply {
        HelloAck(HelloAck),
        Ack { cmd: u8 },
        Done { cmd: u8, heading_urad: i64, odometer_um: i64 },
        Status(BaseStatus),
        Error { cmd: u8, code: ErrorCode },
    }
}

/// FNV-1a (32-bit) of `text`, skipping ASCII whitespace so that the fingerprint does not depend
/// on how a compiler version spaces stringified tokens.
pub const fn fingerprint(text: &str) -> u32 {
    let b = text.as_bytes();
    let mut h: u32 = 0x811C_9DC5;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if !(c == b' ' || c == b'\n' || c == b'\t' || c == b'\r') {
            h ^= c as u32;
            h = h.wrapping_mul(0x0100_0193);
        }
        i += 1;
    }
    h
}

/// The schema fingerprint both peers put in their handshake.
pub const SCHEMA_FINGERPRINT: u32 = fingerprint(SCHEMA_TEXT);

impl Hello {
    /// This build's Hello with the given session nonce.
    pub const fn current(nonce: u32) -> Self {
        Hello {
            version: PROTOCOL_VERSION,
            schema: SCHEMA_FINGERPRINT,
            nonce,
        }
    }

    /// Whether a peer built from these definitions can talk to this one.
    pub const fn compatible(&self) -> bool {
        self.version == PROTOCOL_VERSION && self.schema == SCHEMA_FINGERPRINT
    }
}

impl core::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ErrorCode::HandshakeRequired => "command before handshake",
            ErrorCode::Malformed => "malformed or unknown command",
            ErrorCode::LimitExceeded => "soft limit exceeded",
            ErrorCode::BadSpeed => "bad speed",
            ErrorCode::Faulted => "controller faulted (reset required)",
            ErrorCode::QueueFull => "motion queue full",
            ErrorCode::NotHomed => "arm not homed",
            ErrorCode::TooLarge => "move too large",
        })
    }
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Fault::Watchdog => "watchdog: host heartbeat lost",
            Fault::HomeFailed => "homing failed",
            Fault::LimitReached => "soft limit reached",
        })
    }
}

/// Errors encoding or decoding a payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PayloadError {
    #[error("payload does not decode as this message type")]
    Malformed,
    #[error("payload has {0} unexpected trailing bytes")]
    Trailing(usize),
    #[error("payload does not fit the buffer")]
    Overflow,
}

/// postcard-encode `msg` into `buf`, returning the encoded length.
pub fn encode_payload<T: Serialize>(msg: &T, buf: &mut [u8]) -> Result<usize, PayloadError> {
    postcard::to_slice(msg, buf)
        .map(|s| s.len())
        .map_err(|_| PayloadError::Overflow)
}

/// Decode a whole payload: trailing bytes are an error, so a frame is never half-used.
pub fn decode_payload<'a, T: Deserialize<'a>>(buf: &'a [u8]) -> Result<T, PayloadError> {
    match postcard::take_from_bytes::<T>(buf) {
        Ok((v, [])) => Ok(v),
        Ok((_, rest)) => Err(PayloadError::Trailing(rest.len())),
        Err(_) => Err(PayloadError::Malformed),
    }
}
