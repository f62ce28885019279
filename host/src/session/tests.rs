//! Sessions on the simulated rig. Exploring other greens and knobs is
//! `cargo run --release -p host --example green_rates`.

use std::sync::atomic::AtomicBool;

use super::report::{self, summary_table};
use super::*;
use crate::sim::{GreenPreset, SimConfig, SimHole};

/// The README's headline result: 300 holes at 120–220 in with `--strategy arnie` on the default
/// simulated green land within 6 points of the seed's 54 % / 76 % / 92 %. `.ci/run` runs it in
/// release; by hand:
/// `cargo test --release -p host --lib seed_rates_on_the_default_green -- --ignored --nocapture`
#[test]
#[ignore = "300 simulated holes, a minute in the test profile; CI runs it in release: \
            cargo test --release -p host --lib seed_rates_on_the_default_green -- --ignored"]
fn seed_rates_on_the_default_green() {
    let sim = SimConfig::new(GreenPreset::Default);
    // The seed's method: its eight snaps.
    let cfg = SessionConfig {
        capture: crate::capture::CaptureMode::Snaps8,
        ..SessionConfig::default()
    };
    let stop = AtomicBool::new(false);
    let mut log: Vec<PuttRecord> = Vec::new();
    // As `arnie sim --seed 1` plays them: one robot, calibrated once, a new green every hole.
    let cameras = crate::sim::SimCameras::new(&sim, crate::sim::rig_seed(1)).unwrap();
    let reports: Vec<HoleReport> = (1..=300u32)
        .map(|h| {
            let seed = crate::sim::hole_seed(1, h as usize - 1);
            let mut hole = SimHole::on_rig(&sim, &cameras, seed).unwrap();
            hole.play(&cfg, h, &mut log, &mut Quiet, &stop).unwrap()
        })
        .collect();
    eprintln!("{}", summary_table(&reports));
    let mut t = report::Tally::default();
    for r in &reports {
        t.add(r);
    }
    assert_eq!(t.aborted, 0);
    for (k, paper) in [(1, 54.0), (2, 76.0), (3, 92.0)] {
        assert!(
            (t.rate(k) - paper).abs() <= 6.0,
            "within {k}: {:.1} % vs the seed's {paper} %",
            t.rate(k)
        );
    }
}

/// Issue 18: "no safe stroke" read as the controller's refusal, but it is the host's own
/// check; only a driver refusal names the controller.
#[test]
fn a_host_refusal_is_not_blamed_on_the_controller() {
    let e = HardwareError::Refused(Refusal::NoSafeStroke(
        crate::strategy::StrokeError::OutOfTable { target_in: 500.0 },
    ));
    let m = e.to_string();
    assert!(!m.contains("controller"), "{m}");
    assert!(m.contains("host's stroke planner"), "{m}");
    let e = HardwareError::Refused(Refusal::Limit(protocol::limits::LimitError::ZeroSpeed));
    assert!(!e.to_string().contains("controller"), "{e}");
}

/// Continuous capture on the fast rig: a missed putt logs its filtered roll (path with σ,
/// launch, predictions with their errors), the call is made while the ball still rolls, and
/// the log's top view draws it. `ARNIE_PLOT_DIR=dir` keeps the figure.
#[test]
fn a_continuous_miss_logs_its_roll_and_plots_it() {
    let sim = SimConfig::new(GreenPreset::Default);
    let mut cfg = SessionConfig {
        tries: 1,
        ..SessionConfig::default()
    };
    crate::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
    assert_eq!(cfg.capture, crate::capture::CaptureMode::Continuous);
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("putts.jsonl");
    let mut log = crate::putt_log::PuttLog::open_append(&log_path).unwrap();
    let stop = AtomicBool::new(false);
    // The first seed (of a handful) whose first putt misses.
    let (seed, report) = (1..40u64)
        .map(|seed| {
            let mut hole = SimHole::new(&sim, crate::sim::hole_seed(3, seed as usize)).unwrap();
            (
                seed,
                hole.play(&cfg, seed as u32, &mut log, &mut Quiet, &stop)
                    .unwrap(),
            )
        })
        .find(|(_, r)| r.holed_on.is_none() && r.aborted.is_none())
        .unwrap();
    let putt = &report.putts[0];
    let roll = putt.roll.as_ref().unwrap();
    assert!(roll.points > 60, "{} points", roll.points);
    assert_eq!(roll.end, "still");
    assert!(roll.path.len() > 20 && roll.path.iter().all(|s| s.sigma_mm > 0.0));
    let times: Vec<f64> = roll.predictions.iter().map(|p| p.after_s).collect();
    assert!(times.contains(&1.0) && times.contains(&2.0), "{times:?}");
    for p in &roll.predictions {
        assert!(p.error_mm.is_some_and(f64::is_finite), "{p:?}");
    }
    let last_t = roll.path.last().unwrap().t_s;
    if let Some(c) = &roll.call {
        assert!(
            c.after_s < last_t,
            "called {c:?} after the roll ended at {last_t:.2} s"
        );
        assert_ne!(c.words, "in", "a miss called in");
    }
    let loaded = crate::putt_log::read_log(&log_path).unwrap();
    let holes = crate::putt_log::group_holes([&loaded]);
    let hole = holes.iter().find(|h| h.hole == seed as u32).unwrap();
    let out = std::env::var_os("ARNIE_PLOT_DIR")
        .map_or_else(|| dir.path().to_path_buf(), std::path::PathBuf::from);
    let png = out.join("continuous-miss.png");
    crate::putt_log::plot::plot_hole(hole, &png, crate::putt_log::plot::ImageFormat::Png).unwrap();
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    eprintln!(
        "hole {seed}: {} | call {:?} | predictions {:?}",
        report::putt_line(putt),
        roll.call,
        roll.predictions
    );
}

#[test]
fn putter_set_comes_from_the_arms_inverse_kinematics() {
    // Homed at ROBOTSMOVE(0, 5, -1.5, 90°, 0°), the seed's arm needs no shoulder or elbow move.
    assert_eq!(
        PutterSet::default(),
        PutterSet {
            shoulder_steps: 0,
            elbow_steps: 0,
            speed: 96
        }
    );
    // An arm homed elsewhere is moved there: from a home 10° further up at the shoulder, the
    // putter-set pose is 10° (200 steps) back down.
    let mut arm = protocol::kinematics::AlphaII::seed();
    arm.home.shoulder += 10f64.to_radians();
    arm.home.elbow -= 10f64.to_radians();
    let ps = PutterSet::from_kinematics(&arm, 96).unwrap();
    assert_eq!((ps.shoulder_steps, ps.elbow_steps), (-200, 200));
}

/// The still cup's sightings are averaged, less any that another blob gave (pixels away from
/// the median of them all); a lone sighting, or one no other agrees with, is kept as it is.
#[test]
fn still_cup_sightings_are_averaged_without_the_stray_one() {
    let at = |li: f64, lj: f64, ri: f64, rj: f64| CupSighting {
        left: crate::tracking::Pixel { i_px: li, j_px: lj },
        right: crate::tracking::Pixel { i_px: ri, j_px: rj },
        threshold_left: 40,
        threshold_right: 41,
    };
    let seen = [
        at(320.2, 100.1, 300.0, 100.3),
        at(320.4, 99.9, 300.2, 100.1),
        // Another blob in the left eye.
        at(352.0, 101.0, 300.1, 100.2),
        at(320.0, 100.0, 299.8, 100.0),
        at(320.2, 100.2, 300.1, 100.2),
    ];
    let (mean, n) = mean_sighting(&seen).unwrap();
    assert_eq!(n, 4);
    assert!((mean.left.i_px - 320.2).abs() < 1e-9, "{mean:?}");
    assert!((mean.left.j_px - 100.05).abs() < 1e-9, "{mean:?}");
    assert!((mean.right.i_px - 300.025).abs() < 1e-9, "{mean:?}");
    assert!((mean.right.j_px - 100.15).abs() < 1e-9, "{mean:?}");
    assert_eq!((mean.threshold_left, mean.threshold_right), (40, 41));
    let (one, n) = mean_sighting(&seen[2..3]).unwrap();
    assert_eq!((one.left.i_px, n), (352.0, 1));
    assert!(mean_sighting(&[]).is_none());
}

/// Averaging sightings of the still cup measures its range, the least sure of its coordinates,
/// closer: eight sightings a hole against one, the same holes and cameras, judged against the
/// simulator's true cup after the putt (one try, so the base has not turned since).
#[test]
fn eight_cup_sightings_measure_the_range_closer_than_one() {
    let sim = SimConfig::new(GreenPreset::Default);
    let stop = AtomicBool::new(false);
    let rms_range_error = |sightings: u32| {
        let cfg = SessionConfig {
            tries: 1,
            capture: crate::capture::CaptureMode::Snaps8,
            cup_sightings: sightings,
            ..SessionConfig::default()
        };
        let mut sq = Vec::new();
        for seed in 0..24u64 {
            let mut hole = SimHole::new(&sim, crate::sim::hole_seed(7, seed as usize)).unwrap();
            let mut log: Vec<crate::putt_log::PuttRecord> = Vec::new();
            let r = hole
                .play(&cfg, seed as u32 + 1, &mut log, &mut Quiet, &stop)
                .unwrap();
            let Some(putt) = r.putts.first() else {
                continue;
            };
            let truth = hole.world.lock().cup_robot_mm().unwrap();
            let m = putt.cup_mm;
            sq.push((m[0].hypot(m[1]) - truth[0].hypot(truth[1])).powi(2));
        }
        assert!(sq.len() >= 20, "{} holes putted", sq.len());
        (sq.iter().sum::<f64>() / sq.len() as f64).sqrt()
    };
    let (one, eight) = (rms_range_error(1), rms_range_error(8));
    eprintln!("RMS range error over the holes: one sighting {one:.1} mm, eight {eight:.1} mm");
    // √8 ≈ 2.8 from the noise alone; the calibration's own error is the same in both.
    assert!(
        eight < 0.6 * one,
        "RMS range error: one {one:.1} mm, eight {eight:.1} mm"
    );
    assert!(one > 10.0, "one sighting: {one:.1} mm");
}
