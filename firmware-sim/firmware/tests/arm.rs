//! The arm controller on ideal hardware, in virtual time.
#![allow(clippy::unwrap_used)]

mod common;

use common::Rig;
use firmware::arm::ArmController;
use firmware::ideal::IdealArm;
use protocol::motion::Profile;
use protocol::*;

type ArmRig = Rig<ArmController, IdealArm>;

fn rig(offsets: [i64; 6]) -> ArmRig {
    Rig::new(ArmController::new(), IdealArm::new(offsets))
}

fn hello(r: &mut ArmRig, nonce: u32) {
    r.send(&ArmCommand::Hello(Hello::current(nonce)));
    let (_, got) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::HelloAck(_)));
    assert!(got.is_some());
}

fn home(r: &mut ArmRig) {
    let seq = r.send(&ArmCommand::Home);
    let (_, done) = r.until::<ArmReply>(
        30_000_000,
        |m| matches!(m, ArmReply::Done { cmd, .. } if *cmd == seq),
    );
    assert_eq!(
        done,
        Some(ArmReply::Done {
            cmd: seq,
            positions: [0; 6]
        })
    );
}

fn status(r: &mut ArmRig) -> ArmStatus {
    r.send(&ArmCommand::Status);
    match r
        .until::<ArmReply>(50_000, |m| matches!(m, ArmReply::Status(_)))
        .1
    {
        Some(ArmReply::Status(s)) => s,
        other => panic!("no status: {other:?}"),
    }
}

#[test]
fn commands_before_handshake_are_refused() {
    let mut r = rig([0; 6]);
    let seq = r.send(&ArmCommand::Home);
    let (_, e) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::Error { .. }));
    assert_eq!(
        e,
        Some(ArmReply::Error {
            cmd: seq,
            code: ErrorCode::HandshakeRequired
        })
    );
}

#[test]
fn schema_mismatch_keeps_the_session_closed() {
    let mut r = rig([0; 6]);
    let bad = Hello {
        version: PROTOCOL_VERSION,
        schema: SCHEMA_FINGERPRINT ^ 1,
        nonce: 5,
    };
    r.send(&ArmCommand::Hello(bad));
    let (_, a) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::HelloAck(_)));
    match a {
        Some(ArmReply::HelloAck(h)) => {
            assert_eq!(h.schema, SCHEMA_FINGERPRINT);
            assert_eq!(h.nonce, 5);
        }
        other => panic!("{other:?}"),
    }
    r.send(&ArmCommand::Home);
    let (_, e) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::Error { .. }));
    assert!(matches!(
        e,
        Some(ArmReply::Error {
            code: ErrorCode::HandshakeRequired,
            ..
        })
    ));
}

#[test]
fn homing_finds_the_switch_edge_from_either_side() {
    let mut r = rig([120, -40, 0, 7, -300, 1]);
    hello(&mut r, 1);
    home(&mut r);
    assert_eq!(r.hw.positions, [0; 6]);
    let s = status(&mut r);
    assert!(s.homed);
    assert_eq!(s.positions, [0; 6]);
}

#[test]
fn step_before_home_is_refused() {
    let mut r = rig([0; 6]);
    hello(&mut r, 1);
    r.send(&ArmCommand::Step(Step {
        speed: 96,
        steps: [1, 0, 0, 0, 0, 0],
    }));
    let (_, e) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::Error { .. }));
    assert!(matches!(
        e,
        Some(ArmReply::Error {
            code: ErrorCode::NotHomed,
            ..
        })
    ));
}

#[test]
fn putting_motion_runs_with_profile_timing_and_all_axes_finish_together() {
    let mut r = rig([0; 6]);
    hello(&mut r, 1);
    home(&mut r);
    // Backswing: LW = RW = 60 at speed 96, plus a slaved 20-step base move.
    let seq = r.send(&ArmCommand::Step(Step {
        speed: 96,
        steps: [20, 0, 0, 60, 60, 0],
    }));
    let t0 = r.now();
    let (_, done) = r.until::<ArmReply>(
        5_000_000,
        |m| matches!(m, ArmReply::Done { cmd, .. } if *cmd == seq),
    );
    assert_eq!(
        done,
        Some(ArmReply::Done {
            cmd: seq,
            positions: [20, 0, 0, 60, 60, 0]
        })
    );
    let expected = Profile::for_step(96, 60).unwrap().duration_s();
    // The last step of each axis falls at the profile's end (within a tick or two).
    for axis in [0, 3, 4] {
        let t_last = (r.hw.last_step_us[axis] - t0) as f64 * 1e-6;
        assert!(
            (t_last - expected).abs() < 3e-4,
            "axis {axis}: {t_last} vs {expected}"
        );
    }
    assert_eq!(r.hw.positions, [20, 0, 0, 60, 60, 0]);
    // Swing through: −2P.
    let seq = r.send(&ArmCommand::Step(Step {
        speed: 252,
        steps: [0, 0, 0, -120, -120, 0],
    }));
    let (_, done) = r.until::<ArmReply>(
        5_000_000,
        |m| matches!(m, ArmReply::Done { cmd, .. } if *cmd == seq),
    );
    assert_eq!(
        done,
        Some(ArmReply::Done {
            cmd: seq,
            positions: [20, 0, 0, -60, -60, 0]
        })
    );
}

#[test]
fn overswing_is_refused_and_nothing_moves() {
    let mut r = rig([0; 6]);
    hello(&mut r, 1);
    home(&mut r);
    let before = r.hw.steps;
    let seq = r.send(&ArmCommand::Step(Step {
        speed: 96,
        steps: [0, 0, 0, 281, 281, 0],
    }));
    let (_, e) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::Error { .. }));
    assert_eq!(
        e,
        Some(ArmReply::Error {
            cmd: seq,
            code: ErrorCode::LimitExceeded
        })
    );
    // Queued moves count toward the limit: 200 then 100 more is refused before either ends.
    r.send(&ArmCommand::Step(Step {
        speed: 96,
        steps: [0, 0, 0, 200, 200, 0],
    }));
    let seq = r.send(&ArmCommand::Step(Step {
        speed: 96,
        steps: [0, 0, 0, 100, 100, 0],
    }));
    let (_, e) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::Error { .. }));
    assert_eq!(
        e,
        Some(ArmReply::Error {
            cmd: seq,
            code: ErrorCode::LimitExceeded
        })
    );
    r.run::<ArmReply>(2_000_000);
    assert_eq!(r.hw.steps - before, 400);
    assert_eq!(r.hw.positions, [0, 0, 0, 200, 200, 0]);
    let seq = r.send(&ArmCommand::Step(Step {
        speed: 0,
        steps: [0; 6],
    }));
    let (_, e) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::Error { .. }));
    assert_eq!(
        e,
        Some(ArmReply::Error {
            cmd: seq,
            code: ErrorCode::BadSpeed
        })
    );
}

#[test]
fn garbage_and_unknown_ids_never_move_or_break_the_controller() {
    let mut r = rig([0; 6]);
    hello(&mut r, 1);
    home(&mut r);
    let before = r.hw.clone();
    // Garbage bytes, a truncated frame, an oversize run, a frame with a bad CRC.
    r.inject
        .extend_from_slice(&[0x13, 0x37, 0x00, 0xff, 0xfe, 0x00]);
    r.inject.extend_from_slice(&[0x05, 0x05, 0x03, 0x02, 0x00]);
    r.inject.extend(std::iter::repeat_n(0x42, 300));
    r.inject.push(0);
    let mut w = [0u8; MAX_WIRE];
    let n = frame::encode_data(0, 0, &[2, 96, 0, 0, 0, 20, 20, 0], &mut w).unwrap();
    w[4] ^= 0x10;
    r.inject.extend_from_slice(&w[..n]);
    r.run::<ArmReply>(20_000);
    // An unknown message id and a Step with trailing bytes, through the real link.
    let s1 = r.send_raw_payload(&[0x2a]);
    let s2 = r.send_raw_payload(&[2, 96, 0, 0, 0, 20, 20, 0, 9]);
    let got = r.run::<ArmReply>(50_000);
    assert!(got.contains(&ArmReply::Error {
        cmd: s1,
        code: ErrorCode::Malformed
    }));
    assert!(got.contains(&ArmReply::Error {
        cmd: s2,
        code: ErrorCode::Malformed
    }));
    assert_eq!(r.hw.positions, before.positions);
    assert_eq!(r.hw.steps, before.steps);
    let d = r.fw.device_link().decode_stats();
    assert!(d.dropped() >= 3, "{d:?}");
    // Still works.
    let seq = r.send(&ArmCommand::Step(Step {
        speed: 200,
        steps: [0, 0, 0, 10, 10, 0],
    }));
    let (_, done) = r.until::<ArmReply>(
        1_000_000,
        |m| matches!(m, ArmReply::Done { cmd, .. } if *cmd == seq),
    );
    assert!(done.is_some());
}

#[test]
fn watchdog_stops_motion_latches_fault_and_reports_it_to_the_next_session() {
    let mut r = rig([0; 6]);
    hello(&mut r, 1);
    home(&mut r);
    // A long slow move; then the host goes silent mid-move.
    r.send(&ArmCommand::Step(Step {
        speed: 1,
        steps: [2000, 0, 0, 0, 0, 0],
    }));
    r.run::<ArmReply>(100_000);
    let moving_at = r.hw.positions[0];
    assert!(moving_at > 0);
    let silent_from = r.now();
    // Tick the firmware alone (no host link polls: no heartbeats).
    let mut buf = [0u8; 4096];
    while r.now() < silent_from + 700_000 {
        r.fw.tick(&mut r.hw);
        r.fw.drain_tx(&mut buf);
        firmware::ideal::Advance::advance_us(&mut r.hw, 100);
    }
    let stopped_at = r.hw.positions[0];
    let last_step = r.hw.last_step_us[0];
    assert!(
        last_step <= silent_from + protocol::link::WATCHDOG_US + 1_000,
        "stepped at {last_step}"
    );
    assert_eq!(r.fw.status().fault, Some(Fault::Watchdog));
    assert!(stopped_at < 2000);
    // A new host connects and sees the fault; motion is refused until Reset.
    r.link = protocol::Link::new(protocol::Role::Host, Default::default(), r.now());
    hello(&mut r, 2);
    let s = status(&mut r);
    assert_eq!(s.fault, Some(Fault::Watchdog));
    r.send(&ArmCommand::Step(Step {
        speed: 96,
        steps: [1, 0, 0, 0, 0, 0],
    }));
    let (_, e) = r.until::<ArmReply>(50_000, |m| matches!(m, ArmReply::Error { .. }));
    assert!(matches!(
        e,
        Some(ArmReply::Error {
            code: ErrorCode::Faulted,
            ..
        })
    ));
    r.send(&ArmCommand::Reset);
    r.run::<ArmReply>(20_000);
    assert_eq!(status(&mut r).fault, None);
    let seq = r.send(&ArmCommand::Step(Step {
        speed: 200,
        steps: [-10, 0, 0, 0, 0, 0],
    }));
    let (_, d) = r.until::<ArmReply>(
        1_000_000,
        |m| matches!(m, ArmReply::Done { cmd, .. } if *cmd == seq),
    );
    assert!(
        matches!(d, Some(ArmReply::Done { positions, .. }) if positions[0] == stopped_at as i32 - 10)
    );
}

#[test]
fn stop_aborts_motion_and_the_queue() {
    let mut r = rig([0; 6]);
    hello(&mut r, 1);
    home(&mut r);
    r.send(&ArmCommand::Step(Step {
        speed: 50,
        steps: [1000, 0, 0, 0, 0, 0],
    }));
    r.send(&ArmCommand::Step(Step {
        speed: 50,
        steps: [1000, 0, 0, 0, 0, 0],
    }));
    r.run::<ArmReply>(200_000);
    let seq = r.send(&ArmCommand::Stop);
    let (_, d) = r.until::<ArmReply>(
        50_000,
        |m| matches!(m, ArmReply::Done { cmd, .. } if *cmd == seq),
    );
    let Some(ArmReply::Done { positions, .. }) = d else {
        panic!()
    };
    let got = r.run::<ArmReply>(1_000_000);
    assert!(got.iter().all(|m| !matches!(m, ArmReply::Done { .. })));
    assert_eq!(r.hw.positions[0] as i32, positions[0]);
    let s = status(&mut r);
    assert!(!s.moving);
    assert_eq!(s.executed, 4); // home, two steps, stop
}
