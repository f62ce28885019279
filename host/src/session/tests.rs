//! Sessions on the simulated rig.

use std::sync::atomic::AtomicBool;

use super::report::{self, putt_line, summary_table};
use super::*;
use crate::sim::{GreenPreset, SimConfig, SimHole};

struct Print;
impl SessionObserver for Print {
    fn putt(&mut self, r: &PuttReport) {
        eprintln!("{}", putt_line(r));
    }
    fn aborted(&mut self, hole: u32, reason: AbortReason, message: &str) {
        eprintln!("hole {hole} aborted ({reason}): {message}");
    }
}

fn run(preset: GreenPreset, holes: u32, seed: u64) -> Vec<HoleReport> {
    let sim = SimConfig::new(preset);
    let cfg = SessionConfig::default();
    let stop = AtomicBool::new(false);
    let mut log: Vec<PuttRecord> = Vec::new();
    (1..=holes)
        .map(|h| {
            let mut hole = SimHole::new(&sim, seed * 1000 + u64::from(h)).unwrap();
            hole.play(&cfg, h, &mut log, &mut Print, &stop).unwrap()
        })
        .collect()
}

#[test]
#[ignore]
fn explore_default_green() {
    let r = run(GreenPreset::Default, 30, 1);
    eprintln!("{}", summary_table(&r));
}

#[test]
#[ignore]
fn explore_ideal_green() {
    let r = run(GreenPreset::Ideal, 10, 1);
    eprintln!("{}", summary_table(&r));
}

/// Must show 2: 300 holes at 120–220 in with `--strategy arnie` on the default simulated green
/// land within 6 points of the seed's 54 % / 76 % / 92 %. About a minute in the test profile:
/// `cargo test -p host --lib -- session::tests::seed_rates_on_the_default_green --ignored --nocapture`
#[test]
#[ignore]
fn seed_rates_on_the_default_green() {
    let sim = SimConfig::new(GreenPreset::Default);
    let cfg = SessionConfig::default();
    let stop = AtomicBool::new(false);
    let mut log: Vec<PuttRecord> = Vec::new();
    let reports: Vec<HoleReport> = (1..=300u32)
        .map(|h| {
            let seed = crate::sim::hole_seed(1, h as usize - 1);
            let mut hole = SimHole::new(&sim, seed).unwrap();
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

/// Rates over many holes on a green with the given tilt and hill amplitude (exploration):
/// `GREEN_TILT=0.003 GREEN_AMP_MM=6 HOLES=300 cargo test -p host --lib -- session::tests::explore_green_rates --ignored --nocapture`
#[test]
#[ignore]
fn explore_green_rates() {
    let env = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let mut sim = SimConfig::new(GreenPreset::Rough);
    sim.world.green.tilt = env("GREEN_TILT", sim.world.green.tilt);
    sim.world.green.amplitude_mm = env("GREEN_AMP_MM", sim.world.green.amplitude_mm);
    sim.world.putter.face_sigma_rad = env("FACE_DEG", 0.25).to_radians();
    let mut cfg = SessionConfig::default();
    cfg.stroke.approach_past_in = env("APPROACH_PAST_IN", cfg.stroke.approach_past_in);
    cfg.stroke.hit_hard_below_in = env("HIT_HARD_BELOW_IN", cfg.stroke.hit_hard_below_in);
    let stop = AtomicBool::new(false);
    let mut log: Vec<PuttRecord> = Vec::new();
    let holes = env("HOLES", 100.0) as u32;
    let reports: Vec<HoleReport> = (1..=holes)
        .map(|h| {
            let mut hole = SimHole::new(&sim, crate::sim::hole_seed(1, h as usize - 1)).unwrap();
            hole.play(&cfg, h, &mut log, &mut Quiet, &stop).unwrap()
        })
        .collect();
    eprintln!(
        "tilt {} amplitude {} mm\n{}",
        sim.world.green.tilt,
        sim.world.green.amplitude_mm,
        summary_table(&reports)
    );
}
