//! Driver tests against the real firmware on ideal hardware, in virtual time.
#![allow(clippy::unwrap_used)]

use std::time::Duration;

use firmware::arm::ArmController;
use firmware::base::BaseController;
use firmware::controller::Firmware;
use firmware::ideal::{IdealArm, IdealBase};
use firmware::link::DeviceLink;
use protocol::{
    decode_payload, ArmCommand, ArmReply, DeviceKind, ErrorCode, Fault, HelloAck, PROTOCOL_VERSION,
    SCHEMA_FINGERPRINT,
};

use super::*;

type SimArm = InProcess<ArmController, IdealArm>;

fn arm() -> Arm<SimArm> {
    Arm::connect(InProcess::new(
        ArmController::new(),
        IdealArm::new([40, -30, 5, 12, 0, 3]),
    ))
    .unwrap()
}

#[test]
fn putting_motion_through_the_driver() {
    let mut a = arm();
    assert_eq!(a.home().unwrap(), [0; 6]);
    // Align, backswing speed 96 P=60, hold 1 s, swing −120.
    a.step(200, [100, -50, 80, 0, 0, 0]).unwrap();
    assert_eq!(
        a.step(96, [0, 0, 0, 60, 60, 0]).unwrap(),
        [100, -50, 80, 60, 60, 0]
    );
    a.idle(Duration::from_secs(1)).unwrap();
    assert_eq!(
        a.step(252, [0, 0, 0, -120, -120, 0]).unwrap(),
        [100, -50, 80, -60, -60, 0]
    );
    let s = a.status().unwrap();
    assert_eq!(s.fault, None);
    assert_eq!((s.executed, s.crc), a.link().tally());
    assert_eq!(s.executed, 4);
}

#[test]
fn host_refuses_an_overswing_before_sending() {
    let mut a = arm();
    a.home().unwrap();
    let before = a.link().tally();
    let e = a.step(96, [0, 0, 0, 281, 281, 0]).unwrap_err();
    assert!(matches!(e, RobotError::Limit(_)), "{e}");
    assert_eq!(a.link().tally(), before);
    // The link and the arm are still fine; the largest legal backswing runs.
    assert_eq!(
        a.step(96, [0, 0, 0, 280, 280, 0]).unwrap(),
        [0, 0, 0, 280, 280, 0]
    );
}

#[test]
fn step_before_home_is_refused_by_the_host_and_by_the_firmware() {
    let mut a = arm();
    assert!(matches!(
        a.step(96, [1, 0, 0, 0, 0, 0]),
        Err(RobotError::NotHomed)
    ));
    // Bypass the host check: the firmware refuses as well.
    let r = a.send_raw(&[2, 96, 2, 0, 0, 0, 0, 0]).unwrap();
    assert!(matches!(
        r,
        ArmReply::Error {
            code: ErrorCode::NotHomed,
            ..
        }
    ));
    let r = a.send_raw(&[0x33]).unwrap();
    assert!(matches!(
        r,
        ArmReply::Error {
            code: ErrorCode::Malformed,
            ..
        }
    ));
}

#[test]
fn silence_trips_the_watchdog_and_service_prevents_it() {
    let mut a = arm();
    a.home().unwrap();
    // Waiting with idle() keeps the link alive through a 4 s ball-at-rest wait.
    a.idle(Duration::from_secs(4)).unwrap();
    assert_eq!(a.fault().unwrap(), None);
    // Going silent mid-move (time passes in the firmware only) trips it.
    a.submit_step(1, [500, 0, 0, 0, 0, 0]).unwrap();
    a.idle(Duration::from_millis(100)).unwrap();
    let mut t = a.into_transport();
    for _ in 0..20_000 {
        firmware::ideal::Advance::advance_us(&mut t.hardware, 50);
        t.firmware.tick(&mut t.hardware);
    }
    assert_eq!(t.firmware.status().fault, Some(Fault::Watchdog));
    // The next connection sees it, and motion is refused with the fault named.
    let mut b = Arm::connect(t).unwrap();
    assert_eq!(b.connect_status().fault, Some(Fault::Watchdog));
    let e = b.step(96, [0, 0, 0, 20, 20, 0]).unwrap_err();
    assert!(matches!(e, RobotError::Faulted(Fault::Watchdog)), "{e}");
    b.reset().unwrap();
    let p = b.step(96, [0, 0, 0, 20, 20, 0]).unwrap();
    assert!(p[0] > 0 && p[0] < 500, "stopped part-way: {p:?}");
}

#[test]
fn an_idle_host_going_quiet_leaves_no_fault() {
    let mut a = arm();
    a.home().unwrap();
    let mut t = a.into_transport();
    for _ in 0..20_000 {
        firmware::ideal::Advance::advance_us(&mut t.hardware, 50);
        t.firmware.tick(&mut t.hardware);
    }
    let b = Arm::connect(t).unwrap();
    assert_eq!(b.connect_status().fault, None);
    assert!(b.connect_status().homed);
}

#[test]
fn stop_handle_interrupts_a_long_move() {
    let mut a = arm();
    a.home().unwrap();
    let h = a.link().stop_handle();
    a.submit_step(1, [3000, 0, 0, 0, 0, 0]).unwrap();
    a.idle(Duration::from_millis(300)).unwrap();
    h.trigger();
    let e = a.wait_idle().unwrap_err();
    assert!(matches!(e, RobotError::Interrupted));
    let s = a.status().unwrap();
    assert!(!s.moving);
    assert!(s.positions[0] > 0 && s.positions[0] < 3000);
}

#[test]
fn base_rotates_and_translates_in_radians_and_millimetres() {
    let mut b = Base::connect(InProcess::new(BaseController::new(), IdealBase::new())).unwrap();
    let p = b.rotate(-0.6, 1.0).unwrap();
    assert!((p.heading_rad + 0.6).abs() < 2e-4, "{p:?}");
    let p = b.translate(250.0, 500.0).unwrap();
    assert!((p.odometer_mm - 250.0).abs() < 0.2, "{p:?}");
    assert!(matches!(
        b.translate(10.0, 2500.0),
        Err(RobotError::InvalidArgument(_))
    ));
    assert!(matches!(
        b.rotate(f64::NAN, 1.0),
        Err(RobotError::InvalidArgument(_))
    ));
    let s = b.status().unwrap();
    assert_eq!((s.executed, s.crc), b.link().tally());
}

#[test]
fn connecting_the_wrong_controller_is_a_clear_error() {
    let e = Arm::connect(InProcess::new(BaseController::new(), IdealBase::new())).unwrap_err();
    assert!(matches!(
        e,
        RobotError::WrongDevice {
            expected: DeviceKind::Arm,
            found: DeviceKind::Base
        }
    ));
}

/// A controller built from different message definitions: it answers Hello with its own
/// fingerprint.
#[derive(Debug, Default)]
struct ForeignFirmware {
    link: DeviceLink,
}

impl Firmware<IdealArm> for ForeignFirmware {
    fn feed(&mut self, bytes: &[u8]) -> usize {
        self.link.feed(bytes)
    }
    fn tick(&mut self, hw: &mut IdealArm) {
        let now = firmware::hal::Timer::now_us(hw);
        self.link.service(now, &mut |d, out| {
            if let Ok(ArmCommand::Hello(h)) = decode_payload::<ArmCommand>(d.payload) {
                out.push(&ArmReply::HelloAck(HelloAck {
                    version: PROTOCOL_VERSION,
                    schema: SCHEMA_FINGERPRINT ^ 0x0100_0000,
                    nonce: h.nonce,
                    device: DeviceKind::Arm,
                }));
            }
        });
        self.link.flush(now);
    }
    fn drain_tx(&mut self, out: &mut [u8]) -> usize {
        self.link.drain_tx(out)
    }
}

#[test]
fn schema_mismatch_names_both_fingerprints() {
    let e = Arm::connect(InProcess::new(
        ForeignFirmware::default(),
        IdealArm::default(),
    ))
    .unwrap_err();
    assert!(matches!(e, RobotError::SchemaMismatch { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("{SCHEMA_FINGERPRINT:#010x}")),
        "{msg}"
    );
    assert!(
        msg.contains(&format!("{:#010x}", SCHEMA_FINGERPRINT ^ 0x0100_0000)),
        "{msg}"
    );
}

#[test]
fn memory_transport_pipes_bytes_both_ways() {
    let (mut a, mut b) = MemoryTransport::pair();
    a.send(b"abc").unwrap();
    let mut buf = [0u8; 8];
    assert_eq!(b.recv(&mut buf, Duration::from_millis(100)).unwrap(), 3);
    assert_eq!(&buf[..3], b"abc");
    assert_eq!(a.recv(&mut buf, Duration::ZERO).unwrap(), 0);
}

/// Issue 18: `arm stroke --speed 0` ran the backswing, then had its swing refused, leaving the
/// putter raised. The whole stroke is checked first: nothing is sent and nothing moves.
#[test]
fn a_stroke_that_cannot_finish_never_starts() {
    let mut a = arm();
    a.home().unwrap();
    let before = a.link().tally();
    for (back, p, swing) in [
        (96, 60, 0),
        (96, 60, 1),
        (96, 60, 96),
        (96, 10, 252),
        (0, 60, 252),
    ] {
        let e = a
            .stroke(back, p, swing, Duration::from_millis(10))
            .unwrap_err();
        assert!(matches!(e, RobotError::Limit(_)), "{back} {p} {swing}: {e}");
        assert_eq!(a.link().tally(), before, "{back} {p} {swing}: {e}");
        let s = a.status().unwrap();
        assert_eq!(s.positions, [0; 6], "{back} {p} {swing}: the arm moved");
        assert_eq!(s.executed, before.0);
    }
    // From a raised putter a legal P would overswing on the backswing: refused whole too.
    a.step(96, [0, 0, 0, 100, 100, 0]).unwrap();
    let before = a.link().tally();
    assert!(matches!(
        a.stroke(96, 200, 252, Duration::ZERO),
        Err(RobotError::Limit(_))
    ));
    assert_eq!(a.link().tally(), before);
    assert_eq!(a.status().unwrap().positions, [0, 0, 0, 100, 100, 0]);
    // A good stroke runs both Steps.
    a.step(96, [0, 0, 0, -100, -100, 0]).unwrap();
    let s = a.stroke(96, 60, 252, Duration::from_millis(100)).unwrap();
    assert_eq!(s.top, [0, 0, 0, 60, 60, 0]);
    assert_eq!(s.end, [0, 0, 0, -60, -60, 0]);
}
