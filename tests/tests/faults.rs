//! Hostile input and a dying host, over the pseudo-terminals of a `firmware-sim` process:
//! garbage, truncated, oversized and wrong-CRC frames and unknown message ids never crash or
//! move the firmware; commands before the handshake and foreign schemas are refused; killing
//! the host mid-move makes the firmware stop within its watchdog period and report the fault
//! to the next host.
#![allow(clippy::unwrap_used)]

use std::io::{Read, Write};
use std::time::{Duration, Instant};

use hil_tests::{arnie, arnie_spawn, json, Sim};
use host::robot::{Arm, SerialTransport};
use protocol::frame::{encode_data, FrameDecoder, Kind};
use protocol::link::WATCHDOG_US;
use protocol::motion::Profile;
use protocol::{decode_payload, encode_payload, ArmCommand, ArmReply, ErrorCode, Hello};

const T: Duration = Duration::from_secs(30);

fn raw_port(path: &str) -> Box<dyn serialport::SerialPort> {
    let p = serialport::new(path, 115_200)
        .timeout(Duration::from_millis(50))
        .open()
        .unwrap();
    let _ = p.clear(serialport::ClearBuffer::All);
    p
}

/// Send one command as data frame `seq` and return the first reply payload.
fn raw_exchange(p: &mut Box<dyn serialport::SerialPort>, seq: u8, cmd: &ArmCommand) -> ArmReply {
    let mut pl = [0u8; 48];
    let n = encode_payload(cmd, &mut pl).unwrap();
    let mut w = [0u8; 64];
    let m = encode_data(seq, 0xff, &pl[..n], &mut w).unwrap();
    p.write_all(&w[..m]).unwrap();
    let mut dec = FrameDecoder::new();
    let mut buf = [0u8; 256];
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(2) {
        let k = p.read(&mut buf).unwrap_or(0);
        for &b in &buf[..k] {
            if let Some(Ok(f)) = dec.push(b) {
                if let Kind::Data { .. } = f.kind {
                    return decode_payload::<ArmReply>(f.payload).unwrap();
                }
            }
        }
    }
    panic!("no reply to {cmd:?}");
}

#[test]
fn commands_before_the_handshake_and_foreign_schemas_are_refused() {
    let sim = Sim::start(&[]).unwrap();
    let mut p = raw_port(&sim.arm);
    assert!(matches!(
        raw_exchange(&mut p, 0, &ArmCommand::Home),
        ArmReply::Error {
            code: ErrorCode::HandshakeRequired,
            ..
        }
    ));
    let foreign = Hello {
        schema: protocol::SCHEMA_FINGERPRINT.wrapping_add(1),
        ..Hello::current(77)
    };
    match raw_exchange(&mut p, 1, &ArmCommand::Hello(foreign)) {
        ArmReply::HelloAck(h) => assert_eq!(h.schema, protocol::SCHEMA_FINGERPRINT),
        other => panic!("{other:?}"),
    }
    // Still closed: the device rebased on that Hello, so the next frame is seq 2.
    assert!(matches!(
        raw_exchange(&mut p, 2, &ArmCommand::Status),
        ArmReply::Error {
            code: ErrorCode::HandshakeRequired,
            ..
        }
    ));
}

#[test]
fn garbage_never_moves_or_breaks_the_firmware() {
    let sim = Sim::start(&[]).unwrap();
    {
        let mut arm = Arm::connect(SerialTransport::open(&sim.arm, 115_200).unwrap()).unwrap();
        arm.home().unwrap();
        arm.step(200, [10, 0, 0, 20, 20, 0]).unwrap();
    }
    let mut p = raw_port(&sim.arm);
    // Random bytes (a fixed LCG), truncated frames, an oversized run, wrong-CRC frames.
    let mut x: u32 = 12345;
    let mut junk = Vec::new();
    for _ in 0..5000 {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        junk.push((x >> 16) as u8);
    }
    p.write_all(&junk).unwrap();
    p.write_all(&[0x05, 0x05, 0x03, 0x02, 0x60, 0x00]).unwrap();
    p.write_all(&[0x42; 400]).unwrap();
    p.write_all(&[0]).unwrap();
    let mut w = [0u8; 64];
    for seq in 0..20u8 {
        let n = encode_data(seq, 0, &[2, 252, 200, 1, 0, 0, 0, 0, 0], &mut w).unwrap();
        w[3] ^= 0x40;
        p.write_all(&w[..n]).unwrap();
    }
    std::thread::sleep(Duration::from_millis(200));
    drop(p);
    let mut arm = Arm::connect(SerialTransport::open(&sim.arm, 115_200).unwrap()).unwrap();
    let s = arm.connect_status();
    assert_eq!(s.positions, [10, 0, 0, 20, 20, 0]);
    assert_eq!(s.fault, None);
    // Unknown message ids and trailing bytes through the real link: refused, nothing moves.
    for bad in [&[0x2a][..], &[0x06], &[0x02, 0x60, 0, 0, 0, 0, 0, 0, 7]] {
        assert!(matches!(
            arm.send_raw(bad).unwrap(),
            ArmReply::Error {
                code: ErrorCode::Malformed,
                ..
            }
        ));
    }
    // A Step that would take the wrist past its limit, sent bypassing the host's check.
    let over = [0x02, 0x60, 0, 0, 0, 0xb0, 0x04, 0xb0, 0x04, 0]; // LW = RW = 300
    assert!(matches!(
        arm.send_raw(&over).unwrap(),
        ArmReply::Error {
            code: ErrorCode::LimitExceeded,
            ..
        }
    ));
    let s = arm.status().unwrap();
    assert_eq!(s.positions, [10, 0, 0, 20, 20, 0]);
    assert!(!s.moving);
    // And it still works.
    assert_eq!(arm.step(200, [-10, 0, 0, -20, -20, 0]).unwrap(), [0; 6]);
}

#[test]
fn killing_the_host_mid_move_trips_the_watchdog_and_the_next_host_sees_it() {
    let sim = Sim::start(&[]).unwrap();
    json(&arnie(&["arm", "home", "--port", &sim.arm], T).unwrap()).unwrap();
    // A long slow move: speed 40 ≈ 96 steps/s for 3000 steps.
    let mut host = arnie_spawn(&[
        "arm", "step", "--port", &sim.arm, "--speed", "40", "--", "3000", "0", "0", "0", "0", "0",
    ])
    .unwrap();
    let started = Instant::now();
    std::thread::sleep(Duration::from_millis(800));
    host.kill().unwrap();
    let killed = started.elapsed();
    let _ = host.wait();
    std::thread::sleep(Duration::from_micros(WATCHDOG_US) + Duration::from_millis(300));
    let s1 = json(&arnie(&["arm", "status", "--port", &sim.arm], T).unwrap()).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let s2 = json(&arnie(&["arm", "status", "--port", &sim.arm], T).unwrap()).unwrap();
    assert_eq!(s1["fault"], "Watchdog", "{s1}");
    assert_eq!(s1["moving"], false);
    assert_eq!(s1["positions"], s2["positions"], "motors stopped");
    // Stopped within the watchdog period of the kill: no further than the profile reaches by
    // then (with slack for process start-up before the move began, none after).
    let reached = s1["positions"][0].as_f64().unwrap();
    let p = Profile::for_step(40, 3000).unwrap();
    let bound = p.position_at((killed + Duration::from_micros(WATCHDOG_US)).as_secs_f64() + 0.05);
    assert!(
        reached > 0.0 && reached <= bound,
        "stopped at {reached}, bound {bound}"
    );
    // Motion is refused until Reset; then it works again.
    let out = arnie(
        &[
            "arm", "step", "--port", &sim.arm, "--speed", "200", "--", "-1", "0", "0", "0", "0",
            "0",
        ],
        T,
    )
    .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("watchdog"),
        "{out:?}"
    );
    let r = json(&arnie(&["arm", "reset", "--port", &sim.arm], T).unwrap()).unwrap();
    assert_eq!(r["fault"], serde_json::Value::Null);
}
