//! Property tests: every message round-trips through payload and frame encoding, and the frame
//! decoder survives arbitrary bytes (never panics, never yields a frame with a bad CRC).

#![allow(clippy::unwrap_used)]

use proptest::prelude::*;
use protocol::frame::encode_data;
use protocol::*;

fn step() -> impl Strategy<Value = Step> {
    (any::<u8>(), any::<[i32; 6]>()).prop_map(|(speed, steps)| Step { speed, steps })
}

fn hello() -> impl Strategy<Value = Hello> {
    (any::<u16>(), any::<u32>(), any::<u32>()).prop_map(|(version, schema, nonce)| Hello {
        version,
        schema,
        nonce,
    })
}

fn arm_command() -> impl Strategy<Value = ArmCommand> {
    prop_oneof![
        hello().prop_map(ArmCommand::Hello),
        Just(ArmCommand::Home),
        step().prop_map(ArmCommand::Step),
        Just(ArmCommand::Stop),
        Just(ArmCommand::Reset),
        Just(ArmCommand::Status),
    ]
}

fn base_command() -> impl Strategy<Value = BaseCommand> {
    prop_oneof![
        hello().prop_map(BaseCommand::Hello),
        (any::<i32>(), any::<u16>()).prop_map(|(angle_urad, speed_mrad_s)| BaseCommand::Rotate(
            Rotate {
                angle_urad,
                speed_mrad_s
            }
        )),
        (any::<i32>(), any::<u16>()).prop_map(|(distance_um, speed_mm_s)| {
            BaseCommand::Translate(Translate {
                distance_um,
                speed_mm_s,
            })
        }),
        Just(BaseCommand::Stop),
        Just(BaseCommand::Reset),
        Just(BaseCommand::Status),
    ]
}

fn fault() -> impl Strategy<Value = Option<Fault>> {
    prop_oneof![
        Just(None),
        Just(Some(Fault::Watchdog)),
        Just(Some(Fault::HomeFailed)),
        Just(Some(Fault::LimitReached)),
    ]
}

fn arm_reply() -> impl Strategy<Value = ArmReply> {
    prop_oneof![
        (any::<u16>(), any::<u32>(), any::<u32>(), any::<bool>()).prop_map(|(v, s, n, b)| {
            ArmReply::HelloAck(HelloAck {
                version: v,
                schema: s,
                nonce: n,
                device: if b { DeviceKind::Arm } else { DeviceKind::Base },
            })
        }),
        any::<u8>().prop_map(|cmd| ArmReply::Ack { cmd }),
        (any::<u8>(), any::<[i32; 6]>())
            .prop_map(|(cmd, positions)| ArmReply::Done { cmd, positions }),
        (
            any::<[i32; 6]>(),
            any::<u32>(),
            any::<u32>(),
            fault(),
            any::<bool>(),
            any::<bool>(),
            any::<u8>()
        )
            .prop_map(|(positions, executed, crc, fault, homed, moving, queued)| {
                ArmReply::Status(ArmStatus {
                    positions,
                    executed,
                    crc,
                    fault,
                    homed,
                    moving,
                    queued,
                })
            }),
        (any::<u8>(), 0..8u8).prop_map(|(cmd, c)| ArmReply::Error {
            cmd,
            code: [
                ErrorCode::HandshakeRequired,
                ErrorCode::Malformed,
                ErrorCode::LimitExceeded,
                ErrorCode::BadSpeed,
                ErrorCode::Faulted,
                ErrorCode::QueueFull,
                ErrorCode::NotHomed,
                ErrorCode::TooLarge,
            ][c as usize],
        }),
    ]
}

fn base_reply() -> impl Strategy<Value = BaseReply> {
    prop_oneof![
        any::<u8>().prop_map(|cmd| BaseReply::Ack { cmd }),
        (any::<u8>(), any::<i64>(), any::<i64>()).prop_map(|(cmd, h, o)| BaseReply::Done {
            cmd,
            heading_urad: h,
            odometer_um: o
        }),
        (
            any::<i64>(),
            any::<i64>(),
            any::<u32>(),
            any::<u32>(),
            fault(),
            any::<bool>(),
            any::<u8>()
        )
            .prop_map(|(h, o, executed, crc, fault, moving, queued)| {
                BaseReply::Status(BaseStatus {
                    heading_urad: h,
                    odometer_um: o,
                    executed,
                    crc,
                    fault,
                    moving,
                    queued,
                })
            }),
    ]
}

/// Payload → frame → wire → decoder → payload → message.
fn through_the_wire<T>(msg: &T, seq: u8, ack: u8) -> T
where
    T: serde::Serialize + for<'a> serde::Deserialize<'a>,
{
    let mut p = [0u8; MAX_PAYLOAD];
    let n = encode_payload(msg, &mut p).unwrap();
    let mut w = [0u8; MAX_WIRE];
    let m = encode_data(seq, ack, &p[..n], &mut w).unwrap();
    assert!(!w[..m - 1].contains(&0));
    let mut d = FrameDecoder::new();
    let mut out = None;
    for &b in &w[..m] {
        if let Some(r) = d.push(b) {
            let f = r.unwrap();
            assert_eq!(f.kind, Kind::Data { seq });
            assert_eq!(f.ack, ack);
            out = Some(decode_payload::<T>(f.payload).unwrap());
        }
    }
    out.unwrap()
}

proptest! {
    #[test]
    fn arm_commands_roundtrip(m in arm_command(), seq: u8, ack: u8) {
        prop_assert_eq!(through_the_wire(&m, seq, ack), m);
    }

    #[test]
    fn base_commands_roundtrip(m in base_command(), seq: u8, ack: u8) {
        prop_assert_eq!(through_the_wire(&m, seq, ack), m);
    }

    #[test]
    fn arm_replies_roundtrip(m in arm_reply(), seq: u8, ack: u8) {
        prop_assert_eq!(through_the_wire(&m, seq, ack), m);
    }

    #[test]
    fn base_replies_roundtrip(m in base_reply(), seq: u8, ack: u8) {
        prop_assert_eq!(through_the_wire(&m, seq, ack), m);
    }

    #[test]
    fn cobs_roundtrips(data in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut enc = vec![0u8; cobs::max_encoded_len(data.len())];
        let n = cobs::encode(&data, &mut enc).unwrap();
        prop_assert!(!enc[..n].contains(&0));
        let mut dec = vec![0u8; data.len() + 1];
        let m = cobs::decode(&enc[..n], &mut dec).unwrap();
        prop_assert_eq!(&dec[..m], &data[..]);
    }

    /// Arbitrary bytes: the decoder never panics, and whatever frames it yields have a valid
    /// CRC and bounded payload; the payload decoders never panic either.
    #[test]
    fn decoder_survives_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..2000)) {
        let mut d = FrameDecoder::new();
        for &b in &bytes {
            if let Some(Ok(f)) = d.push(b) {
                prop_assert!(f.payload.len() <= MAX_PAYLOAD);
                let _ = decode_payload::<ArmCommand>(f.payload);
                let _ = decode_payload::<BaseCommand>(f.payload);
                let _ = decode_payload::<ArmReply>(f.payload);
                let _ = decode_payload::<BaseReply>(f.payload);
            }
        }
        let s = d.stats;
        prop_assert!(s.frames + s.dropped() <= bytes.iter().filter(|&&b| b == 0).count() as u32);
    }

    /// A valid frame with any single byte changed is never accepted as a different frame.
    #[test]
    fn corrupted_frames_are_dropped(m in arm_command(), pos: usize, x in 1..=255u8) {
        let mut p = [0u8; MAX_PAYLOAD];
        let n = encode_payload(&m, &mut p).unwrap();
        let mut w = [0u8; MAX_WIRE];
        let len = encode_data(9, 4, &p[..n], &mut w).unwrap();
        let i = pos % (len - 1);
        w[i] ^= x;
        let mut d = FrameDecoder::new();
        for &b in &w[..len] {
            if let Some(Ok(f)) = d.push(b) {
                // Only possible if the corruption produced the identical frame, which it can't.
                prop_assert!(false, "accepted a corrupted frame: {:?}", f);
            }
        }
    }
}
