#![allow(clippy::unwrap_used)]

use std::time::Duration;

use super::convert::{directory_to_mcap, putt_log_to_mcap};
use super::mcap_replay::{is_mcap, McapFrames};
use super::*;
use crate::capture::{Camera, GreyFrame, Recorder, ReplayCamera};
use crate::putt_log::{HoleAborted, LogTime};

fn topics_and_times(bytes: &[u8]) -> Vec<(String, u64)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (m.channel.topic.clone(), m.log_time)
        })
        .collect()
}

#[test]
fn a_converted_directory_replays_frame_for_frame_from_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let rec_dir = dir.path().join("rec");
    {
        let mut r = Recorder::create(&rec_dir).unwrap();
        for k in 0..6u8 {
            let side = if k % 2 == 0 { Side::Left } else { Side::Right };
            let mut px = vec![k; 8 * 6];
            px[usize::from(k)] = 255;
            let frame = GreyFrame::from_pixels(8, 6, px).unwrap();
            let t = Duration::from_millis(40 * u64::from(k) + 5);
            r.record(side, &TimedFrame { t, frame }).unwrap();
        }
    }
    let out = dir.path().join("rec.mcap");
    assert!(is_mcap(&out) && !is_mcap(&rec_dir));
    assert_eq!(directory_to_mcap(&rec_dir, &out).unwrap(), 6);
    assert!(
        directory_to_mcap(&rec_dir, &out).is_err(),
        "an existing file is kept"
    );
    let frames = McapFrames::read(&out).unwrap();
    assert!(!frames.truncated);
    for side in [Side::Left, Side::Right] {
        let mut want = ReplayCamera::open(&rec_dir, side).unwrap();
        let mut got = frames.camera(side);
        assert_eq!(got.len(), 3);
        let (w0, g0) = (want.next_frame().unwrap(), got.next_frame().unwrap());
        assert_eq!(g0.frame, w0.frame);
        for _ in 1..3 {
            let (w, g) = (want.next_frame().unwrap(), got.next_frame().unwrap());
            assert_eq!(g.frame, w.frame);
            // Times are kept up to the recording's origin (its first frame).
            let d = (g.t.as_secs_f64()
                - (w.t.as_secs_f64() - Duration::from_millis(5).as_secs_f64()))
            .abs();
            assert!(d < 1e-6, "{side}: {:?} vs {:?}", g.t, w.t);
        }
        assert!(got.next_frame().is_err());
    }
}

#[test]
fn a_putt_log_exports_its_records_at_their_own_times() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("log.mcap");
    let records: Vec<PuttRecord> = (0..3)
        .map(|k| {
            let mut r = PuttRecord::hole_aborted(
                "s",
                k + 1,
                "cal",
                HoleAborted {
                    try_number: 1,
                    reason: AbortReason::CupNotFound,
                    message: format!("hole {k}"),
                    cup_mm: None,
                    distance_in: None,
                },
            );
            r.time_utc = LogTime::from_unix_seconds(1_800_000_000 + 60 * i64::from(k)).unwrap();
            r
        })
        .collect();
    assert_eq!(putt_log_to_mcap(&records, &out).unwrap(), 3);
    let got = topics_and_times(&std::fs::read(&out).unwrap());
    let want: Vec<(String, u64)> = (0..3u64)
        .map(|k| {
            (
                topics::PUTT_LOG.to_string(),
                (1_800_000_000 + 60 * k) * 1_000_000_000,
            )
        })
        .collect();
    assert_eq!(got, want);
}

#[test]
fn log_times_only_go_forward_across_holes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.mcap");
    let rec = SessionRecording::starting_at(1_000)
        .unwrap()
        .record_to(&out)
        .unwrap();
    let frame = GreyFrame::filled(4, 4, 9).unwrap();
    for _hole in 0..2 {
        rec.begin_hole();
        // Each hole's rig clock starts again at zero.
        for ms in [10, 50] {
            let t = Duration::from_millis(ms);
            rec.frame(
                Side::Left,
                &TimedFrame {
                    t,
                    frame: frame.clone(),
                },
            );
        }
    }
    rec.finish().unwrap();
    let times: Vec<u64> = topics_and_times(&std::fs::read(&out).unwrap())
        .into_iter()
        .map(|(_, t)| t)
        .collect();
    assert_eq!(times.len(), 4);
    assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    assert_eq!(times[0], 1_000 + 11_000_000);
}

#[test]
fn a_live_address_must_name_host_and_port() {
    for bad in ["8765", ":8765", "localhost", "127.0.0.1:port"] {
        assert!(
            matches!(
                SessionRecording::new().unwrap().serve(bad),
                Err(RecordingError::BadAddress(_))
            ),
            "{bad}"
        );
    }
}

#[test]
fn the_camera_axis_rotation_takes_z_to_the_axis() {
    for a in [
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [0.6, 0.8, 0.0],
        [0.0, 0.0, -1.0],
    ] {
        let q = z_to(a);
        // Rotate +Z by q: the third column of q's rotation matrix.
        let z = [
            2.0 * (q.x * q.z + q.w * q.y),
            2.0 * (q.y * q.z - q.w * q.x),
            1.0 - 2.0 * (q.x * q.x + q.y * q.y),
        ];
        for k in 0..3 {
            assert!((z[k] - a[k]).abs() < 1e-9, "{a:?} -> {z:?}");
        }
    }
}
