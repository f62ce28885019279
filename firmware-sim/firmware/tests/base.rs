//! The base controller on ideal hardware, in virtual time.
#![allow(clippy::unwrap_used)]

mod common;

use common::Rig;
use firmware::base::{BaseController, ROTATE_TOLERANCE_URAD, TRANSLATE_TOLERANCE_UM};
use firmware::hal::BaseHardware;
use firmware::ideal::IdealBase;
use protocol::*;

type BaseRig = Rig<BaseController, IdealBase>;

fn open() -> BaseRig {
    let mut r = Rig::new(BaseController::new(), IdealBase::new());
    r.send(&BaseCommand::Hello(Hello::current(3)));
    let (_, a) = r.until::<BaseReply>(50_000, |m| matches!(m, BaseReply::HelloAck(_)));
    assert!(matches!(a, Some(BaseReply::HelloAck(h)) if h.device == DeviceKind::Base));
    r
}

#[test]
fn rotates_in_place_to_within_tolerance() {
    let mut r = open();
    for angle in [-523_599i32, 1_570_796, 250] {
        let start = r.hw.heading_urad();
        let seq = r.send(&BaseCommand::Rotate(Rotate {
            angle_urad: angle,
            speed_mrad_s: 800,
        }));
        let (_, d) = r.until::<BaseReply>(
            10_000_000,
            |m| matches!(m, BaseReply::Done { cmd, .. } if *cmd == seq),
        );
        let Some(BaseReply::Done {
            heading_urad,
            odometer_um,
            ..
        }) = d
        else {
            panic!("no done")
        };
        assert!(
            (heading_urad - start - angle as i64).abs() <= ROTATE_TOLERANCE_URAD + 5,
            "{heading_urad}"
        );
        assert_eq!(odometer_um, 0);
        assert_eq!(r.hw.velocity(), (0, 0));
    }
}

#[test]
fn translates_and_reports_odometry_and_refuses_overspeed() {
    let mut r = open();
    let seq = r.send(&BaseCommand::Translate(Translate {
        distance_um: 300_000,
        speed_mm_s: 2000,
    }));
    let (_, d) = r.until::<BaseReply>(
        10_000_000,
        |m| matches!(m, BaseReply::Done { cmd, .. } if *cmd == seq),
    );
    let Some(BaseReply::Done { odometer_um, .. }) = d else {
        panic!()
    };
    assert!((odometer_um - 300_000).abs() <= TRANSLATE_TOLERANCE_UM + 5);
    let seq = r.send(&BaseCommand::Translate(Translate {
        distance_um: 1000,
        speed_mm_s: 2001,
    }));
    let (_, e) = r.until::<BaseReply>(50_000, |m| matches!(m, BaseReply::Error { .. }));
    assert_eq!(
        e,
        Some(BaseReply::Error {
            cmd: seq,
            code: ErrorCode::BadSpeed
        })
    );
    r.send(&BaseCommand::Status);
    let (_, s) = r.until::<BaseReply>(50_000, |m| matches!(m, BaseReply::Status(_)));
    let Some(BaseReply::Status(s)) = s else {
        panic!()
    };
    assert_eq!(s.executed, 1);
    assert_eq!(s.odometer_um, r.hw.odometer_um());
    assert_eq!(s.fault, None);
}

#[test]
fn watchdog_stops_the_base() {
    let mut r = open();
    r.send(&BaseCommand::Rotate(Rotate {
        angle_urad: 3_000_000,
        speed_mrad_s: 100,
    }));
    r.run::<BaseReply>(100_000);
    assert_ne!(r.hw.velocity(), (0, 0));
    let mut buf = [0u8; 4096];
    let t = r.now();
    while r.now() < t + 600_000 {
        r.fw.tick(&mut r.hw);
        r.fw.drain_tx(&mut buf);
        firmware::ideal::Advance::advance_us(&mut r.hw, 100);
    }
    assert_eq!(r.hw.velocity(), (0, 0));
    assert_eq!(r.fw.status().fault, Some(Fault::Watchdog));
}
