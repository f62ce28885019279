//! Statements of `SPEC.md` that golden bytes alone do not pin: the exact frame size bounds, how
//! over-long varints are read, the wrist limits, and the retransmission timer after a NAK. Each
//! test names the section it checks.

#![allow(clippy::unwrap_used)]

use protocol::frame::{
    encode_data, encode_pure, FrameDecoder, FrameError, Kind, FLAG_NAK, MAX_ENCODED, MAX_RAW,
};
use protocol::limits::{check_step, LimitError};
use protocol::link::{Link, LinkConfig, Role, RTO_INITIAL_US};
use protocol::*;

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|h| u8::from_str_radix(h, 16).unwrap())
        .collect()
}

/// §3, §5.4: a decoded frame is at most 54 bytes, its COBS form at most 55, and with the
/// delimiter at most 56 bytes on the wire, whatever the payload holds.
#[test]
fn the_largest_frame_is_55_encoded_and_56_wire_bytes() {
    assert_eq!(MAX_RAW, 54);
    assert_eq!(MAX_ENCODED, 55);
    assert_eq!(MAX_WIRE, 56);
    let mut wire = [0u8; 64];
    for fill in [0x00, 0x01, 0xff] {
        let n = encode_data(0x01, 0x02, &[fill; MAX_PAYLOAD], &mut wire).unwrap();
        assert_eq!(n, 56, "payload of 0x{fill:02x}");
    }
    // The smallest: a pure frame, 6 decoded bytes, 7 encoded, 8 on the wire.
    assert_eq!(encode_pure(0, 0, &mut wire).unwrap(), 8);
    // A buffer of MAX_WIRE bytes is enough, one byte less is not.
    assert!(encode_data(1, 2, &[7; MAX_PAYLOAD], &mut [0u8; MAX_WIRE]).is_ok());
    assert_eq!(
        encode_data(1, 2, &[7; MAX_PAYLOAD], &mut [0u8; MAX_WIRE - 1]),
        Err(FrameError::BufferTooSmall)
    );
}

/// §2: up to 55 bytes without a 0x00 are one frame; the 56th makes it oversize, and everything
/// up to the next 0x00 is discarded.
#[test]
fn the_decoder_takes_55_encoded_bytes_and_refuses_56() {
    let mut wire = [0u8; MAX_WIRE];
    let n = encode_data(9, 8, &[0x55; MAX_PAYLOAD], &mut wire).unwrap();
    let mut d = FrameDecoder::new();
    let mut got = None;
    for &b in &wire[..n] {
        if let Some(r) = d.push(b) {
            got = Some(r.map(|f| (f.kind, f.ack, f.payload.len())));
        }
    }
    assert_eq!(got, Some(Ok((Kind::Data { seq: 9 }, 8, MAX_PAYLOAD))));

    // 56 non-zero bytes and a delimiter: oversize, whatever they are.
    let mut d = FrameDecoder::new();
    let mut results = Vec::new();
    for b in std::iter::repeat_n(0x01u8, MAX_ENCODED + 1).chain([0x00]) {
        if let Some(r) = d.push(b) {
            results.push(r.map(|_| ()));
        }
    }
    assert_eq!(results, vec![Err(FrameError::Oversize)]);
    assert_eq!(d.stats.oversize, 1);
}

/// §4: an over-long varint padded with zero groups (`0x80` continuation bytes, then `0x00`) is
/// accepted as the value it spells, up to the type's maximum length (3 bytes for u16, 5 for
/// u32 and i32), as postcard 1.x reads it. Encoders always write the shortest form.
#[test]
fn zero_padded_varints_are_accepted_up_to_the_maximum_length() {
    let rotate = BaseCommand::Rotate(Rotate {
        angle_urad: -523_599,
        speed_mrad_s: 500,
    });
    // The golden form (§4.6), then the speed (u16 500 = f4 03) padded to its 3 bytes.
    assert_eq!(
        decode_payload::<BaseCommand>(&hex("01 9d f5 3f f4 03")).unwrap(),
        rotate
    );
    assert_eq!(
        decode_payload::<BaseCommand>(&hex("01 9d f5 3f f4 83 00")).unwrap(),
        rotate
    );
    // The angle (zigzag 1047197 = 9d f5 3f) padded to its 5 bytes.
    assert_eq!(
        decode_payload::<BaseCommand>(&hex("01 9d f5 bf 80 00 f4 03")).unwrap(),
        rotate
    );
    // The enum's variant index too: 0x81 0x00 is variant 1.
    assert_eq!(
        decode_payload::<BaseCommand>(&hex("81 00 9d f5 3f f4 03")).unwrap(),
        rotate
    );
    // Longer than the maximum is malformed, zeros or not.
    assert!(decode_payload::<BaseCommand>(&hex("01 9d f5 3f f4 83 80 00")).is_err());
    assert!(decode_payload::<BaseCommand>(&hex("01 9d f5 bf 80 80 00 f4 03")).is_err());
}

/// §4: a varint of the maximum length whose value does not fit its type is malformed.
#[test]
fn overflowing_varints_are_refused() {
    // u16 speed: 3 bytes spelling 65536.
    assert!(decode_payload::<BaseCommand>(&hex("01 9d f5 3f 80 80 04")).is_err());
    // u16 speed: 65535 in 3 bytes is fine.
    assert_eq!(
        decode_payload::<BaseCommand>(&hex("01 00 ff ff 03")).unwrap(),
        BaseCommand::Rotate(Rotate {
            angle_urad: 0,
            speed_mrad_s: u16::MAX,
        })
    );
}

/// §6.4: the pitch is exactly (left + right)/2, half steps included, and the limits are
/// inclusive: ±280 is allowed, ±280.5 is not; the same for roll (±400) and for the joints.
#[test]
fn wrist_pitch_is_exact_and_the_limits_are_inclusive() {
    let home = [0; 6];
    assert!(check_step(&home, &[0, 0, 0, 281, 279, 0]).is_ok()); // pitch 280, roll 1
    assert!(matches!(
        check_step(&home, &[0, 0, 0, 281, 280, 0]), // pitch 280.5
        Err(LimitError::WristPitch { .. })
    ));
    assert!(matches!(
        check_step(&home, &[0, 0, 0, -281, -280, 0]), // pitch −280.5
        Err(LimitError::WristPitch { .. })
    ));
    assert!(check_step(&home, &[0, 0, 0, 400, -400, 0]).is_ok()); // roll 400
    assert!(matches!(
        check_step(&home, &[0, 0, 0, 401, -400, 0]), // roll 400.5
        Err(LimitError::WristRoll { .. })
    ));
    assert!(check_step(&home, &[4000, -3000, 3000, 0, 0, -500]).is_ok());
    assert!(check_step(&home, &[4001, 0, 0, 0, 0, 0]).is_err());
    // 8000 steps in one command is allowed (the joint limits are checked from the planned
    // position), 8001 is TooLarge.
    assert!(check_step(&[-4000, 0, 0, 0, 0, 0], &[8000, 0, 0, 0, 0, 0]).is_ok());
    assert!(matches!(
        check_step(&home, &[8001, 0, 0, 0, 0, 0]),
        Err(LimitError::TooLarge { axis: 0, .. })
    ));
}

/// §5.2: a NAK retransmits everything in flight at once, without doubling the RTO, and
/// restarts the timer from the retransmission.
#[test]
fn a_nak_retransmits_at_once_and_restarts_the_timer() {
    let mut host: Link = Link::new(Role::Host, LinkConfig::default(), 0);
    let mut sent = Vec::new();
    host.send(&[1], 0, &mut |b: &[u8]| sent.push(b.to_vec()))
        .unwrap();
    host.send(&[2], 0, &mut |b: &[u8]| sent.push(b.to_vec()))
        .unwrap();
    assert_eq!(sent.len(), 2);

    let t = 150_000;
    let nak = Frame {
        kind: Kind::Pure { flags: FLAG_NAK },
        ack: 0xff,
        payload: &[],
    };
    host.on_frame(&nak, t);
    sent.clear();
    host.poll(t, &mut |b: &[u8]| sent.push(b.to_vec()));
    assert_eq!(sent.len(), 2, "both frames in flight go again, in order");
    assert_eq!(
        host.rto_us(),
        RTO_INITIAL_US,
        "a NAK does not double the RTO"
    );
    assert_eq!(host.stats.timeouts, 0);

    // The retransmission timer now runs from t: nothing is resent before t + RTO...
    sent.clear();
    host.poll(t + RTO_INITIAL_US - 1, &mut |b: &[u8]| {
        sent.push(b.to_vec())
    });
    let data: Vec<_> = sent.iter().filter(|f| f.len() > 8).collect();
    assert!(
        data.is_empty(),
        "retransmitted before the restarted timer ran out"
    );
    // ...and both frames go again at t + RTO, which doubles the RTO.
    sent.clear();
    host.poll(t + RTO_INITIAL_US, &mut |b: &[u8]| sent.push(b.to_vec()));
    assert_eq!(sent.iter().filter(|f| f.len() > 8).count(), 2);
    assert_eq!(host.stats.timeouts, 1);
    assert_eq!(host.rto_us(), 2 * RTO_INITIAL_US);
}

/// §5.3: a device answers a PING with a pure frame, or with the data frame it sends at that
/// moment, which carries the acknowledgement in its place.
#[test]
fn a_ping_is_answered_by_one_frame() {
    let ping = Frame {
        kind: Kind::Pure {
            flags: protocol::frame::FLAG_PING,
        },
        ack: 0xff,
        payload: &[],
    };
    let mut dev: Link = Link::new(Role::Device, LinkConfig::default(), 0);
    let mut sent = Vec::new();
    dev.on_frame(&ping, 1_000);
    dev.poll(1_000, &mut |b: &[u8]| sent.push(b.to_vec()));
    assert_eq!(sent.len(), 1);
    assert_eq!(sent[0].len(), 8, "a pure frame");

    sent.clear();
    dev.on_frame(&ping, 2_000);
    dev.send(&[5], 2_000, &mut |b: &[u8]| sent.push(b.to_vec()))
        .unwrap();
    dev.poll(2_000, &mut |b: &[u8]| sent.push(b.to_vec()));
    assert_eq!(sent.len(), 1, "the data frame answers the ping: {sent:?}");
    assert!(sent[0].len() > 8, "a data frame");
}
