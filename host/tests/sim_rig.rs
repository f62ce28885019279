//! The in-process simulated rig driven through the host's real drivers and the controller
//! firmware: a putt, a base rotation, cameras and clock on one virtual time.
#![cfg(feature = "sim")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use host::capture::{Camera, Side};
use host::clock::Clock;
use host::robot::{Arm, Base};
use host::sim::engine::{SimRig, WorldConfig};
use protocol::golf::MM_PER_IN;

fn seed_pitch(distance_in: f64) -> i32 {
    (21.865 + 0.116 * distance_in + 0.001 * distance_in * distance_in).round() as i32
}

#[test]
fn a_putt_through_the_drivers_lands_where_the_seed_equation_says() {
    let rig = SimRig::new(WorldConfig::flat_ideal(4)).unwrap();
    let mut arm = Arm::connect(rig.arm_transport()).unwrap();
    arm.home().unwrap();
    rig.place_ball_at_address();
    let d_in = 170.0;
    let p = seed_pitch(d_in);
    arm.step(96, [0, 0, 0, p, p, 0]).unwrap();
    arm.idle(Duration::from_secs(1)).unwrap();
    let t0 = rig.now();
    arm.step(252, [0, 0, 0, -2 * p, -2 * p, 0]).unwrap();
    assert!(rig.now() > t0, "the swing took virtual time");
    // Keep the link alive while the ball rolls.
    for _ in 0..120 {
        arm.idle(Duration::from_millis(100)).unwrap();
        if !rig.ball_moving() {
            break;
        }
    }
    let truth = rig.putt_truth().expect("the swing struck the ball");
    let rest = truth.rest_mm.expect("stopped");
    let got_in = rest[0].hypot(rest[1]) / MM_PER_IN;
    assert!(
        (got_in - d_in).abs() < 0.05 * d_in,
        "landed {got_in:.1} in for D = {d_in} in (strike {:?})",
        truth.strike
    );
    // Straight down the putter line, 2.5 in right of the forearm.
    assert!((rest[0] - 63.5).abs() < 5.0, "{rest:?}");
}

#[test]
fn base_rotation_turns_the_robot_and_the_cameras_with_it() {
    let rig = SimRig::new(WorldConfig::default()).unwrap();
    let mut base = Base::connect(rig.base_transport()).unwrap();
    rig.set_cup_from_robot(4_000.0, 0.0).unwrap();
    let before = rig.cup_robot_mm().unwrap();
    let pose = base.rotate(0.2, 1.0).unwrap();
    let heading = rig.heading_rad();
    // Encoder says what it was told; the body turned within the slip error.
    assert!((pose.heading_rad - 0.2).abs() < 0.002, "{pose:?}");
    assert!((heading - 0.2).abs() < 0.02, "true heading {heading}");
    let after = rig.cup_robot_mm().unwrap();
    // Turning left moves the cup to the robot's right.
    assert!(after[0] > before[0] + 500.0, "{before:?} -> {after:?}");
}

#[test]
fn cameras_and_clock_share_virtual_time() {
    let rig = SimRig::new(WorldConfig::default()).unwrap();
    let mut left = rig.camera(Side::Left);
    let mut right = rig.camera(Side::Right);
    let mut clock = rig.clock();
    let a = left.next_frame().unwrap();
    let b = right.next_frame().unwrap();
    assert!(b.t > a.t, "right frames come half a period after left ones");
    assert_eq!(clock.now(), b.t);
    clock.sleep(Duration::from_secs(2));
    let c = left.next_frame().unwrap();
    // The first left frame after b.t + 2 s (frames every 1/30 s).
    let t = b.t + Duration::from_secs(2);
    assert!(
        c.t > t && c.t <= t + Duration::from_micros(33_334),
        "{:?} after {t:?}",
        c.t
    );
    assert_eq!(a.frame.width(), 640);
    assert!(left.describe().contains("left"));
}
