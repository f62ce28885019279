//! Holes on the rendered simulated rig through `host::session`: the real controller firmware
//! behind the real drivers, rendered frames through the capture path and vision.
//!
//! The longer runs are ignored (each says why); run them with
//! `cargo test --release -p host --test rig_rendered -- --ignored --nocapture`.
#![cfg(feature = "sim")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use host::putt_log::{AbortReason, PuttEvent, PuttRecord};
use host::session::{Quiet, SessionConfig};
use host::sim::rendered::RenderedSimRig;
use host::sim::{GreenPreset, SimConfig};

fn one_try() -> SessionConfig {
    SessionConfig {
        tries: 1,
        ..SessionConfig::default()
    }
}

/// On a flat, noise-free green a hole through the whole real stack gives a putt record, and
/// the ball drops on the first try: the aim is exact up to the vision's sub-pixel centroids
/// (well under a pixel, a few millimetres at 5 m, against a 54 mm cup radius), the strike is
/// perfect and the "hit it hard" stroke carries the ball past the cup on its line.
#[test]
fn rendered_holes_on_a_flat_noise_free_green_drop_on_the_first_try() {
    let sim = SimConfig::new(GreenPreset::Ideal);
    let stop = AtomicBool::new(false);
    for (seed, d_in, bearing_deg) in [(3, 150.0, 3.5), (8, 125.0, -6.0), (9, 210.0, 5.0)] {
        let mut rig =
            RenderedSimRig::with_cup(&sim, seed, d_in, f64::to_radians(bearing_deg)).unwrap();
        let mut log: Vec<PuttRecord> = Vec::new();
        let t0 = Instant::now();
        let report = rig
            .play(&one_try(), 1, &mut log, &mut Quiet, &stop)
            .unwrap();
        eprintln!(
            "{d_in} in {bearing_deg}°: {:.1} s wall, {:.1} s virtual, outcome {:?}",
            t0.elapsed().as_secs_f64(),
            rig.sim().now().as_secs_f64(),
            report.putts.first().map(|p| &p.outcome)
        );
        assert_eq!(report.aborted, None);
        assert_eq!(report.putts.len(), 1);
        assert_eq!(log.len(), 1);
        assert!(
            matches!(&log[0].event, PuttEvent::Putt(p) if p.try_number == 1 && p.holed),
            "{d_in} in {bearing_deg}°: {:?}",
            log[0].event
        );
        let truth = rig.sim().putt_truth().expect("the ball was struck");
        let cup = rig.sim().cup_world_mm().unwrap();
        let closest = truth
            .closest_to([cup[0], cup[1]])
            .map_or(f64::INFINITY, |(d, _)| d);
        assert!(
            truth.dropped,
            "{d_in} in {bearing_deg}°: passed {closest:.0} mm from the cup centre"
        );
        assert_eq!(report.holed_on, Some(1));
    }
}

/// The hole ended early: one aborted record with `reason`, the ball never struck.
fn assert_aborted_without_swing(
    rig: &RenderedSimRig,
    report: &host::session::HoleReport,
    log: &[PuttRecord],
    reason: AbortReason,
) {
    let (got, message) = report.aborted.clone().expect("the hole was aborted");
    assert_eq!(got, reason, "{message}");
    assert!(report.putts.is_empty());
    assert_eq!(log.len(), 1);
    match &log[0].event {
        PuttEvent::HoleAborted(a) => assert_eq!(a.reason, reason),
        other => panic!("expected an aborted hole, got {other:?}"),
    }
    assert_eq!(
        rig.sim().with_world(|w| w.strikes()),
        0,
        "the club hit the ball"
    );
    assert!(rig.sim().putt_truth().is_none());
}

/// An arm whose gripper switch is out of reach: homing runs out of travel, the real firmware
/// latches HomeFailed, and the hole ends as a controller fault without a swing.
#[test]
fn a_controller_fault_ends_the_hole_as_a_fault_without_a_swing() {
    let mut sim = SimConfig::new(GreenPreset::Ideal);
    sim.world.robot.arm_power_on_steps = [0, 0, 0, 0, 0, 25_000];
    let mut rig = RenderedSimRig::with_cup(&sim, 4, 150.0, 0.0).unwrap();
    let mut log: Vec<PuttRecord> = Vec::new();
    let report = rig
        .play(&one_try(), 1, &mut log, &mut Quiet, &AtomicBool::new(false))
        .unwrap();
    assert_aborted_without_swing(&rig, &report, &log, AbortReason::Fault);
    let message = report.aborted.unwrap().1;
    assert!(message.contains("arm"), "{message}");
    // The base link stayed up through the long homing: it still answers.
    assert!(rig.links().with_base(|b| b.status()).unwrap().is_ok());
}

/// No cup on the green: the rendered frames hold no cup, the cup finder says so for the left
/// camera, and the hole ends as "cup not found" without a swing.
#[test]
fn a_missing_cup_ends_the_hole_as_cup_not_found_without_a_swing() {
    let sim = SimConfig::new(GreenPreset::Ideal);
    let mut rig = RenderedSimRig::with_cup(&sim, 5, 150.0, 0.0).unwrap();
    rig.sim().with_world(|w| w.remove_cup());
    let mut log: Vec<PuttRecord> = Vec::new();
    let report = rig
        .play(&one_try(), 1, &mut log, &mut Quiet, &AtomicBool::new(false))
        .unwrap();
    assert_aborted_without_swing(&rig, &report, &log, AbortReason::CupNotFound);
    let message = report.aborted.unwrap().1;
    assert!(message.contains("left camera"), "{message}");
}

/// Three-try holes on the standard green (hills, strike and base errors, sensor noise):
/// every hole ends with its putts logged and no hardware error. Release only:
/// `cargo test --release -p host --test rig_rendered -- --ignored --nocapture`.
#[test]
#[ignore = "several rendered holes; run in release: \
            cargo test --release -p host --test rig_rendered -- --ignored"]
fn rendered_holes_on_the_standard_green_complete() {
    let sim = SimConfig::new(GreenPreset::Default);
    let cfg = SessionConfig::default();
    let stop = AtomicBool::new(false);
    let mut holed = 0;
    for seed in 1..=6u64 {
        let mut rig = RenderedSimRig::for_hole(&sim, seed).unwrap();
        let mut log: Vec<PuttRecord> = Vec::new();
        let t0 = Instant::now();
        let report = rig.play(&cfg, 1, &mut log, &mut Quiet, &stop).unwrap();
        eprintln!(
            "seed {seed}: {:.0} in, {} putts, holed on {:?}, aborted {:?}, {:.2} s wall",
            report.distance_in.unwrap_or(f64::NAN),
            report.putts.len(),
            report.holed_on,
            report.aborted,
            t0.elapsed().as_secs_f64()
        );
        assert_eq!(report.aborted, None, "seed {seed}");
        assert_eq!(log.len(), report.putts.len());
        assert_eq!(
            report.holed_on.is_some(),
            rig.sim().ball_in_cup(),
            "seed {seed}"
        );
        holed += usize::from(report.holed_on.is_some());
    }
    eprintln!("{holed} of 6 holed within three tries");
}
