//! Holes on the rendered simulated rig through `host::session`: the real controller firmware
//! behind the real drivers, rendered frames through the capture path and vision.
//!
//! The longer runs are `#[ignore]`d; run them with
//! `cargo test --release -p host --test rig_rendered -- --ignored --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use host::putt_log::{AbortReason, PuttEvent, PuttRecord};
use host::rig::RenderedSimRig;
use host::session::sim::{GreenPreset, SimConfig};
use host::session::{Quiet, SessionConfig};
use host::strategy::MM_PER_IN;

fn one_try() -> SessionConfig {
    SessionConfig {
        tries: 1,
        ..SessionConfig::default()
    }
}

/// On a flat, noise-free green a hole through the whole real stack gives a putt record, and
/// the ball drops or stops within the seed's "approach" window of a foot.
#[test]
fn a_rendered_hole_on_a_flat_noise_free_green_holes_or_ends_close() {
    let sim = SimConfig::new(GreenPreset::Ideal);
    let mut rig = RenderedSimRig::with_cup(&sim, 3, 150.0, 0.06).unwrap();
    let stop = AtomicBool::new(false);
    let mut log: Vec<PuttRecord> = Vec::new();
    let t0 = Instant::now();
    let report = rig.play(&one_try(), 1, &mut log, &mut Quiet, &stop).unwrap();
    eprintln!(
        "one try in {:.1} s wall, {:.1} s virtual: {report:?}",
        t0.elapsed().as_secs_f64(),
        rig.sim().now().as_secs_f64()
    );
    assert_eq!(report.aborted, None);
    assert_eq!(report.putts.len(), 1);
    assert_eq!(log.len(), 1);
    assert!(matches!(&log[0].event, PuttEvent::Putt(p) if p.try_number == 1));
    let truth = rig.sim().putt_truth().expect("the ball was struck");
    let cup = rig.sim().cup_world_mm().unwrap();
    let rest = rig.sim().ball_world_mm();
    eprintln!("truth: dropped {} rest {rest:?} cup {cup:?}", truth.dropped);
    if !truth.dropped {
        let rest = rest.unwrap();
        let miss = (rest[0] - cup[0]).hypot(rest[1] - cup[1]);
        assert!(miss < 12.0 * MM_PER_IN, "stopped {miss:.0} mm from the cup");
    }
    assert_eq!(report.holed_on.is_some(), truth.dropped);
}
