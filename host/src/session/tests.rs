//! Sessions on the simulated rig.

use std::sync::atomic::AtomicBool;

use super::report::{putt_line, summary_table};
use super::sim::{GreenPreset, SimConfig, SimHole};
use super::*;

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
