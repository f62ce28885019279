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
