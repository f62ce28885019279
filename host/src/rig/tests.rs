//! The driver-error mapping, the operator feeder, and opening a rig file that cannot work.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::time::Duration;

use protocol::{ErrorCode, Fault};

use super::hardware::{FeederMode, HardwareRig, OpenError, OpenOptions, OperatorFeeder};
use super::links::hardware_error;
use super::rig_file::{CameraBackend, Cameras, Feeder, LoadRigFile, RigFile, SerialLink};
use crate::capture::Side;
use crate::robot::RobotError;
use crate::session::{BallFeeder, HardwareError};
use crate::sim::calibrate_cameras;
use crate::sim::engine::{SimRig, WorldConfig};

#[test]
fn driver_errors_map_onto_the_sessions_kinds() {
    let kind = |e| match hardware_error("arm", e) {
        HardwareError::Fault(m) => ("fault", m.to_string()),
        HardwareError::LinkLost(m) => ("link", m.to_string()),
        HardwareError::Refused(m) => ("refused", m.to_string()),
        HardwareError::Stopped => ("stopped", String::new()),
        other => panic!("unexpected {other:?}"),
    };
    assert_eq!(kind(RobotError::Faulted(Fault::Watchdog)).0, "fault");
    let (k, m) = kind(RobotError::Timeout {
        what: "Done",
        after: Duration::from_secs(2),
    });
    assert_eq!(k, "link");
    assert!(m.starts_with("arm: "), "{m}");
    assert_eq!(kind(RobotError::LinkLost("silence".into())).0, "link");
    assert_eq!(
        kind(RobotError::Refused {
            command: "Step",
            code: ErrorCode::LimitExceeded
        })
        .0,
        "refused"
    );
    assert_eq!(kind(RobotError::NotHomed).0, "refused");
    assert_eq!(kind(RobotError::Interrupted).0, "stopped");
}

#[test]
fn the_operator_is_prompted_and_end_of_input_stops() {
    let mut f = OperatorFeeder::with_io(
        FeederMode::Prompt,
        Box::new(Cursor::new(b"\n".to_vec())),
        Box::new(Vec::new()),
    );
    assert!(matches!(f.place_ball(), Ok(())));
    assert!(matches!(f.place_ball(), Err(HardwareError::Stopped)));
    let mut a = OperatorFeeder::with_io(
        FeederMode::Announce,
        Box::new(Cursor::new(Vec::new())),
        Box::new(Vec::new()),
    );
    assert!(matches!(a.place_ball(), Ok(())));
}

fn rig_file(dir: &Path, left: CameraBackend) -> RigFile {
    RigFile {
        calibration: dir.join("rig-calibration.toml"),
        putter_table: None,
        heartbeat_ms: None,
        time_scale: None,
        arm: SerialLink {
            port: dir.join("no-such-tty").display().to_string(),
            baud: 115_200,
        },
        base: SerialLink {
            port: dir.join("no-such-tty-either").display().to_string(),
            baud: 115_200,
        },
        cameras: Cameras {
            left,
            right: CameraBackend::Replay {
                dir: dir.join("replay"),
            },
        },
        feeder: Feeder::Operator,
    }
}

fn write_calibration(path: &Path) {
    let sim = SimRig::new(WorldConfig::default()).unwrap();
    let cams = [sim.true_camera(Side::Left), sim.true_camera(Side::Right)];
    calibrate_cameras(&cams, 0.0, 1)
        .unwrap()
        .save(path)
        .unwrap();
}

fn open(rig: &RigFile) -> OpenError {
    let feeder = OperatorFeeder::with_io(
        FeederMode::Announce,
        Box::new(Cursor::new(Vec::new())),
        Box::new(Vec::new()),
    );
    HardwareRig::open_parts(rig, &OpenOptions::default(), feeder).expect_err("cannot open")
}

#[test]
fn a_rig_that_cannot_be_opened_says_which_part() {
    let dir = tempfile::tempdir().unwrap();
    let replay: PathBuf = dir.path().join("replay");
    let rig = rig_file(
        dir.path(),
        CameraBackend::Replay {
            dir: replay.clone(),
        },
    );
    // No calibration file.
    let e = open(&rig);
    assert!(matches!(e, OpenError::Calibration(_)), "{e}");
    assert!(e.to_string().contains("rig-calibration.toml"), "{e}");
    // A calibration for other frames: none of its rows looks at the green, and nothing else
    // is opened.
    write_calibration(&rig.calibration);
    let feeder = OperatorFeeder::with_io(
        FeederMode::Announce,
        Box::new(Cursor::new(Vec::new())),
        Box::new(Vec::new()),
    );
    let strip = OpenOptions {
        frame_size: (640, 8),
        ..OpenOptions::default()
    };
    let e = HardwareRig::open_parts(&rig, &strip, feeder).expect_err("cannot open");
    assert!(matches!(e, OpenError::CalibrationView(_)), "{e}");
    assert!(e.to_string().contains("left camera"), "{e}");
    // Calibration, but no recording.
    let e = open(&rig);
    assert!(
        matches!(
            e,
            OpenError::Camera {
                side: Side::Left,
                ..
            }
        ),
        "{e}"
    );
    // Cameras, but no serial port.
    std::fs::create_dir_all(&replay).unwrap();
    std::fs::write(replay.join("index.csv"), "t_s,camera,file\n").unwrap();
    let e = open(&rig);
    assert!(
        matches!(
            e,
            OpenError::Serial {
                controller: "arm",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("no-such-tty"), "{e}");
    #[cfg(not(feature = "v4l2"))]
    {
        let rig = RigFile {
            calibration: rig.calibration.clone(),
            ..rig_file(
                dir.path(),
                CameraBackend::V4l2 {
                    device: "/dev/video0".into(),
                },
            )
        };
        let e = open(&rig);
        assert!(matches!(e, OpenError::V4l2Unavailable { .. }), "{e}");
        assert!(e.to_string().contains("--features v4l2"), "{e}");
    }
}

#[test]
fn the_simulators_ball_return_puts_the_ball_at_address() {
    use firmware_sim::world::socket::{CameraServer, SharedWorldCameras};
    use firmware_sim::world::World;
    use std::sync::{Arc, Mutex};

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cameras.sock");
    let mut world = World::new(WorldConfig::default()).unwrap();
    world.place_ball_at_address();
    let address = world.ball_world_mm().unwrap();
    world.place_ball(1500.0, 300.0).unwrap();
    let world = Arc::new(Mutex::new(world));
    let _server =
        CameraServer::bind(&path, Arc::new(SharedWorldCameras::new(world.clone()))).unwrap();
    let mut f = OperatorFeeder::with_io(
        FeederMode::Socket(path.clone()),
        Box::new(Cursor::new(Vec::new())),
        Box::new(Vec::new()),
    );
    assert!(matches!(f.place_ball(), Ok(())));
    let ball = world.lock().unwrap().ball_world_mm().unwrap();
    for k in 0..3 {
        assert!(
            (ball[k] - address[k]).abs() < 1e-9,
            "{ball:?} vs {address:?}"
        );
    }

    // No simulator there: the error names the socket.
    let gone = dir.path().join("no-such.sock");
    let mut f = OperatorFeeder::with_io(
        FeederMode::Socket(gone.clone()),
        Box::new(Cursor::new(Vec::new())),
        Box::new(Vec::new()),
    );
    match f.place_ball() {
        Err(HardwareError::Camera(c)) => {
            let m = c.to_string();
            assert!(m.contains("no-such.sock"), "{m}");
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn a_heartbeat_or_time_scale_outside_their_range_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rig.toml");
    let body = "calibration = \"c.toml\"\n\n[arm]\nport = \"/dev/ttyUSB0\"\n\n\
                [base]\nport = \"/dev/ttyUSB1\"\n\n[cameras.left]\nbackend = \"replay\"\n\
                dir = \"rec\"\n\n[cameras.right]\nbackend = \"replay\"\ndir = \"rec\"\n";
    for (h, ok) in [
        (None, true),
        (Some(25), true),
        (Some(2), false),
        (Some(400), false),
    ] {
        let text = match h {
            Some(ms) => format!("heartbeat_ms = {ms}\n{body}"),
            None => body.to_string(),
        };
        std::fs::write(&path, text).unwrap();
        match RigFile::load(&path) {
            Ok(rig) => {
                assert!(ok, "{h:?} accepted");
                assert_eq!(rig.heartbeat_ms, h);
                assert_eq!(rig.feeder, Feeder::Operator);
            }
            Err(e) => {
                assert!(!ok, "{h:?}: {e:#}");
                assert!(format!("{e:#}").contains("heartbeat_ms"), "{e:#}");
            }
        }
    }
    for (k, ok) in [
        ("2.5", true),
        ("0", false),
        ("-1", false),
        ("nan", false),
        ("1e9", false),
    ] {
        std::fs::write(&path, format!("time_scale = {k}\n{body}")).unwrap();
        match RigFile::load(&path) {
            Ok(rig) => assert!(ok && rig.time_scale == Some(2.5), "{k} accepted"),
            Err(e) => {
                assert!(!ok, "{k}: {e:#}");
                assert!(format!("{e:#}").contains("time_scale"), "{e:#}");
            }
        }
    }
}
