//! Golden tests of the rig file: a fixed [`RigFile`] is exactly this TOML text and back, and the
//! example rig file in `rigs/` parses. The world writes rig files with `to_toml` and the host
//! reads them with `from_toml`, so a change here is a change to both sides' contract.
#![cfg(feature = "std")]
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use protocol::rig_file::{CameraBackend, Cameras, Feeder, RigFile, SerialLink};

/// What `firmware-sim --world --time-scale 2 --rig-dir` writes, less its comments.
fn served() -> RigFile {
    let socket = PathBuf::from("/tmp/firmware-sim/cameras \"a\".sock");
    RigFile {
        calibration: PathBuf::from("calibration.toml"),
        putter_table: None,
        heartbeat_ms: Some(50),
        time_scale: Some(2.0),
        arm: SerialLink {
            port: "/dev/pts/5".into(),
            baud: 115_200,
        },
        base: SerialLink {
            port: "/dev/pts/6".into(),
            baud: 115_200,
        },
        cameras: Cameras {
            left: CameraBackend::Socket {
                path: socket.clone(),
            },
            right: CameraBackend::Socket {
                path: socket.clone(),
            },
        },
        feeder: Feeder::Socket { path: socket },
    }
}

const SERVED: &str = r#"calibration = "calibration.toml"
heartbeat_ms = 50
time_scale = 2.0

[arm]
port = "/dev/pts/5"
baud = 115200

[base]
port = "/dev/pts/6"
baud = 115200

[cameras.left]
backend = "socket"
path = '/tmp/firmware-sim/cameras "a".sock'

[cameras.right]
backend = "socket"
path = '/tmp/firmware-sim/cameras "a".sock'

[feeder]
backend = "socket"
path = '/tmp/firmware-sim/cameras "a".sock'
"#;

#[test]
fn a_served_rig_file_is_exactly_this_text_and_back() {
    let text = served().to_toml().unwrap();
    assert_eq!(text, SERVED, "{text}");
    assert_eq!(RigFile::from_toml(SERVED).unwrap(), served());
}

#[test]
fn a_v4l2_rig_with_a_putter_table_and_the_operator_is_exactly_this_text_and_back() {
    let rig = RigFile {
        calibration: PathBuf::from("rig-calibration.toml"),
        putter_table: Some(PathBuf::from("putter_table.toml")),
        heartbeat_ms: None,
        time_scale: None,
        arm: SerialLink {
            port: "/dev/ttyUSB0".into(),
            baud: 57_600,
        },
        base: SerialLink {
            port: "/dev/ttyUSB1".into(),
            baud: 115_200,
        },
        cameras: Cameras {
            left: CameraBackend::V4l2 {
                device: "/dev/video0".into(),
            },
            right: CameraBackend::Replay {
                dir: PathBuf::from("recording"),
            },
        },
        feeder: Feeder::Operator,
    };
    let text = rig.to_toml().unwrap();
    assert_eq!(text, V4L2, "{text}");
    assert_eq!(RigFile::from_toml(V4L2).unwrap(), rig);
}

const V4L2: &str = r#"calibration = "rig-calibration.toml"
putter_table = "putter_table.toml"

[arm]
port = "/dev/ttyUSB0"
baud = 57600

[base]
port = "/dev/ttyUSB1"
baud = 115200

[cameras.left]
backend = "v4l2"
device = "/dev/video0"

[cameras.right]
backend = "replay"
dir = "recording"

[feeder]
backend = "operator"
"#;

#[test]
fn defaults_fill_what_a_hand_written_file_leaves_out() {
    let text = "calibration = \"c.toml\"\n\n[arm]\nport = \"/dev/ttyUSB0\"\n\n\
                [base]\nport = \"/dev/ttyUSB1\"\n\n[cameras.left]\nbackend = \"v4l2\"\n\
                device = \"/dev/video0\"\n\n[cameras.right]\nbackend = \"v4l2\"\n\
                device = \"/dev/video1\"\n";
    let rig = RigFile::from_toml(text).unwrap();
    assert_eq!(rig.arm.baud, protocol::rig_file::DEFAULT_BAUD);
    assert_eq!(rig.feeder, Feeder::Operator);
    assert_eq!(rig.heartbeat_ms, None);
}

#[test]
fn an_unknown_key_is_refused_by_name() {
    let text = "calibration = \"c.toml\"\nspeed = 3\n";
    let e = RigFile::from_toml(text).unwrap_err().to_string();
    assert!(e.contains("speed"), "{e}");
}

#[test]
fn the_example_rig_file_parses() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../rigs/firmware-sim.toml");
    let rig = RigFile::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(rig.arm.port, "/dev/pts/5");
    assert_eq!(rig.arm.baud, 115_200);
    assert_eq!(
        rig.feeder,
        Feeder::Socket {
            path: PathBuf::from("/tmp/firmware-sim/cameras.sock")
        }
    );
}
