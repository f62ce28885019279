//! Golden bytes: these pin `SPEC.md`. If one fails, the wire format changed: update SPEC.md
//! (and PROTOCOL_VERSION if framing or link rules changed) before touching the bytes here.

#![allow(clippy::unwrap_used)]

use protocol::frame::{encode_data, encode_pure, FLAG_NAK, FLAG_PING};
use protocol::*;

fn payload<T: serde::Serialize>(m: &T) -> Vec<u8> {
    let mut b = [0u8; MAX_PAYLOAD];
    let n = encode_payload(m, &mut b).unwrap();
    b[..n].to_vec()
}

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|h| u8::from_str_radix(h, 16).unwrap())
        .collect()
}

/// Encode, compare with the SPEC bytes, and decode the bytes back to the same message.
fn pin<T>(msg: T, bytes: &str)
where
    T: serde::Serialize + for<'a> serde::Deserialize<'a> + PartialEq + core::fmt::Debug,
{
    let want = hex(bytes);
    assert_eq!(payload(&msg), want, "encoding of {msg:?}");
    assert_eq!(decode_payload::<T>(&want).unwrap(), msg);
}

#[test]
fn schema_fingerprint_is_pinned() {
    // Changing any message definition changes this; that is the point. Update SPEC.md §4.1.
    assert_eq!(SCHEMA_FINGERPRINT, 0xEFD3_0ADC);
    assert_eq!(PROTOCOL_VERSION, 1);
}

#[test]
fn arm_commands() {
    pin(
        ArmCommand::Hello(Hello::current(0x1234_5678)),
        "00 01 dc 95 cc fe 0e f8 ac d1 91 01",
    );
    pin(ArmCommand::Home, "01");
    pin(
        ArmCommand::Step(Step {
            speed: 96,
            steps: [0, 0, 0, 60, 60, 0],
        }),
        "02 60 00 00 00 78 78 00",
    );
    pin(
        ArmCommand::Step(Step {
            speed: 252,
            steps: [0, 0, 0, -120, -120, 0],
        }),
        "02 fc 00 00 00 ef 01 ef 01 00",
    );
    pin(ArmCommand::Stop, "03");
    pin(ArmCommand::Reset, "04");
    pin(ArmCommand::Status, "05");
}

#[test]
fn base_commands() {
    pin(
        BaseCommand::Rotate(Rotate {
            angle_urad: -523_599,
            speed_mrad_s: 500,
        }),
        "01 9d f5 3f f4 03",
    );
    pin(
        BaseCommand::Translate(Translate {
            distance_um: 250_000,
            speed_mm_s: 300,
        }),
        "02 a0 c2 1e ac 02",
    );
    pin(BaseCommand::Stop, "03");
    pin(BaseCommand::Reset, "04");
    pin(BaseCommand::Status, "05");
}

#[test]
fn replies() {
    pin(
        ArmReply::HelloAck(HelloAck {
            version: 1,
            schema: SCHEMA_FINGERPRINT,
            nonce: 0x1234_5678,
            device: DeviceKind::Base,
        }),
        "00 01 dc 95 cc fe 0e f8 ac d1 91 01 01",
    );
    pin(ArmReply::Ack { cmd: 5 }, "01 05");
    pin(
        ArmReply::Done {
            cmd: 5,
            positions: [0, 0, 0, 60, 60, 0],
        },
        "02 05 00 00 00 78 78 00",
    );
    pin(
        ArmReply::Error {
            cmd: 6,
            code: ErrorCode::LimitExceeded,
        },
        "04 06 02",
    );
    pin(
        ArmReply::Status(ArmStatus {
            positions: [1, -1, 0, 60, 60, 0],
            executed: 300,
            crc: 0xCBF4_3926,
            fault: Some(Fault::Watchdog),
            homed: true,
            moving: false,
            queued: 0,
        }),
        "03 02 01 00 78 78 00 ac 02 a6 f2 d0 df 0c 01 00 01 00 00",
    );
    pin(
        BaseReply::Status(BaseStatus {
            heading_urad: -523_599,
            odometer_um: 250_000,
            executed: 2,
            crc: 1,
            fault: None,
            moving: true,
            queued: 1,
        }),
        "03 9d f5 3f a0 c2 1e 02 01 00 01 01",
    );
    pin(
        BaseReply::Done {
            cmd: 2,
            heading_urad: 1000,
            odometer_um: -5,
        },
        "02 02 d0 0f 09",
    );
}

#[test]
fn frames_on_the_wire() {
    let mut b = [0u8; MAX_WIRE];
    // The backswing Step(96, 0,0,0, 60,60, 0) as data frame seq 5, ack 3: 16 bytes.
    let n = encode_data(5, 3, &hex("02 60 00 00 00 78 78 00"), &mut b).unwrap();
    assert_eq!(
        &b[..n],
        &hex("05 05 03 02 60 01 01 03 78 78 05 79 1e b9 48 00")[..]
    );
    let n = encode_pure(FLAG_PING, 0xff, &mut b).unwrap();
    assert_eq!(&b[..n], &hex("07 01 ff 33 cc c0 75 00")[..]);
    let n = encode_pure(FLAG_NAK, 0x07, &mut b).unwrap();
    assert_eq!(&b[..n], &hex("07 02 07 de e5 8b ed 00")[..]);
    let n = encode_pure(0, 0x00, &mut b).unwrap();
    assert_eq!(&b[..n], &hex("01 01 05 ff 12 d9 41 00")[..]);
}

#[test]
fn trailing_bytes_and_unknown_ids_are_refused() {
    assert!(decode_payload::<ArmCommand>(&hex("05 00")).is_err());
    assert!(decode_payload::<ArmCommand>(&hex("06")).is_err());
    assert!(decode_payload::<ArmCommand>(&hex("7f")).is_err());
    assert!(decode_payload::<ArmCommand>(&hex("02 60 00")).is_err());
}
