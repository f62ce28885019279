//! Golden bytes of the camera socket: these pin SPEC.md's "Camera socket" section. If one
//! fails, the socket's wire format changed: update the SPEC (and `camera_socket::VERSION`)
//! before touching the bytes here.

#![allow(clippy::unwrap_used)]

use protocol::camera_socket::*;
use protocol::Side;

#[test]
fn version_is_pinned() {
    assert_eq!(VERSION, 1);
    assert_eq!(FRAME_HEADER_LEN, 20);
}

#[test]
fn requests() {
    for (req, bytes) in [
        (Request::Frame(Side::Left), *b"FL"),
        (Request::Frame(Side::Right), *b"FR"),
        (Request::PlaceBall, *b"BA"),
    ] {
        assert_eq!(req.encode(), bytes, "encoding of {req:?}");
        assert_eq!(Request::decode(bytes).unwrap(), req);
    }
}

#[test]
fn unknown_requests_are_refused_with_the_message_the_server_sends() {
    for bytes in [*b"FX", *b"AB", [0, 0], *b"fl"] {
        assert_eq!(
            Request::decode(bytes),
            Err(CameraSocketError::BadRequest(bytes))
        );
    }
    assert_eq!(
        CameraSocketError::BadRequest(*b"FX").to_string(),
        "bad request [46, 58]: expected 'F' then 'L' or 'R', or 'B' 'A'"
    );
}

#[test]
fn reply_heads() {
    for (kind, bytes) in [
        (ReplyKind::Ok, [0x41, 0x4B, 0x01]),
        (ReplyKind::Frame, [0x41, 0x46, 0x01]),
        (ReplyKind::Error, [0x41, 0x45, 0x01]),
    ] {
        assert_eq!(kind.head(), bytes);
        assert_eq!(ReplyKind::decode_head(bytes).unwrap(), kind);
    }
}

#[test]
fn a_reply_of_another_version_is_refused() {
    assert_eq!(
        ReplyKind::decode_head([b'A', b'F', 2]),
        Err(CameraSocketError::Version { got: 2 })
    );
    assert_eq!(
        ReplyKind::decode_head([b'A', b'X', 1]),
        Err(CameraSocketError::NotAReply([b'A', b'X', 1]))
    );
}

#[test]
fn frame_header() {
    let fields = FrameFields {
        side: Side::Right,
        width: 640,
        height: 0x0102_0304,
        t_us: 0x1122_3344_5566_7788,
    };
    let want: [u8; 20] = [
        0x41, 0x46, 0x01, // 'A' 'F' version
        0x52, // 'R'
        0x80, 0x02, 0x00, 0x00, // width 640
        0x04, 0x03, 0x02, 0x01, // height
        0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11, // t_us
    ];
    assert_eq!(fields.encode_header(), want);
    let rest: [u8; FRAME_FIELDS_LEN] = want[REPLY_HEAD_LEN..].try_into().unwrap();
    assert_eq!(FrameFields::decode(&rest).unwrap(), fields);
    assert_eq!(
        FrameFields {
            width: 3,
            height: 2,
            ..fields
        }
        .pixel_len(),
        6
    );
}

#[test]
fn a_frame_with_an_unknown_side_is_refused() {
    let mut rest = [0u8; FRAME_FIELDS_LEN];
    rest[0] = b'X';
    assert_eq!(
        FrameFields::decode(&rest),
        Err(CameraSocketError::BadSide(b'X'))
    );
}

#[test]
fn error_reply() {
    let (head, msg) = error_header("no ball");
    assert_eq!(head, [0x41, 0x45, 0x01, 0x07, 0x00]);
    assert_eq!(msg, b"no ball");
    assert_eq!(decode_error_len([0x07, 0x00]), 7);
    let long = "x".repeat(70_000);
    let (head, msg) = error_header(&long);
    assert_eq!(head[3..], [0xFF, 0xFF]);
    assert_eq!(msg.len(), MAX_ERROR_MESSAGE);
}

#[test]
fn the_spec_example_frame_header() {
    let fields = FrameFields {
        side: Side::Right,
        width: 640,
        height: 480,
        t_us: 1_000_000,
    };
    assert_eq!(
        fields.encode_header(),
        [
            0x41, 0x46, 0x01, 0x52, 0x80, 0x02, 0x00, 0x00, 0xE0, 0x01, 0x00, 0x00, 0x40, 0x42,
            0x0F, 0x00, 0x00, 0x00, 0x00, 0x00
        ]
    );
}
