//! Success rates over many holes on a simulated green, with the green, putter and stroke
//! knobs taken from the environment: for tuning a green or the strategy before fixing it in
//! `SimConfig::new` or `SessionConfig::default`.
//!
//! ```sh
//! cargo run --release -p host --example green_rates                    # 100 holes, rough green
//! GREEN=default HOLES=30 cargo run --release -p host --example green_rates
//! GREEN=ideal HOLES=10 cargo run --release -p host --example green_rates
//! GREEN_TILT=0.003 GREEN_AMP_MM=6 FACE_DEG=0.25 HOLES=300 \
//!     cargo run --release -p host --example green_rates
//! ```
//!
//! `APPROACH_PAST_IN` and `HIT_HARD_BELOW_IN` set the stroke; `FACE_DEG` the putter's face
//! error (1 σ, degrees). Holes are seeded as `arnie sim --seed 1` seeds them, so `GREEN=default`
//! without knobs prints what `arnie sim --holes N --seed 1` does. The README's headline rates
//! are checked by `session::tests::seed_rates_on_the_default_green`, which CI runs.

use std::sync::atomic::AtomicBool;

use host::putt_log::PuttRecord;
use host::session::report::summary_table;
use host::session::{HoleReport, Quiet, SessionConfig};
use host::sim::{hole_seed, GreenPreset, SimConfig, SimHole};

fn env(k: &str, d: f64) -> f64 {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

fn main() -> anyhow::Result<()> {
    let green = match std::env::var("GREEN") {
        Ok(name) => GreenPreset::ALL
            .into_iter()
            .find(|g| g.name() == name)
            .ok_or_else(|| anyhow::anyhow!("GREEN={name}: known: default, rough, flat, ideal"))?,
        Err(_) => GreenPreset::Rough,
    };
    let mut sim = SimConfig::new(green);
    sim.world.green.tilt = env("GREEN_TILT", sim.world.green.tilt);
    sim.world.green.amplitude_mm = env("GREEN_AMP_MM", sim.world.green.amplitude_mm);
    if let Ok(deg) = std::env::var("FACE_DEG") {
        let deg: f64 = deg
            .parse()
            .map_err(|e| anyhow::anyhow!("FACE_DEG={deg}: {e}"))?;
        sim.world.putter.face_sigma_rad = deg.to_radians();
    }
    let mut cfg = SessionConfig::default();
    cfg.stroke.approach_past_in = env("APPROACH_PAST_IN", cfg.stroke.approach_past_in);
    cfg.stroke.hit_hard_below_in = env("HIT_HARD_BELOW_IN", cfg.stroke.hit_hard_below_in);
    let stop = AtomicBool::new(false);
    let mut log: Vec<PuttRecord> = Vec::new();
    let holes = env("HOLES", 100.0) as u32;
    let mut reports: Vec<HoleReport> = Vec::new();
    for h in 1..=holes {
        let mut hole = SimHole::new(&sim, hole_seed(1, h as usize - 1))?;
        reports.push(hole.play(&cfg, h, &mut log, &mut Quiet, &stop)?);
    }
    println!(
        "{} green, tilt {} amplitude {} mm\n{}",
        green.name(),
        sim.world.green.tilt,
        sim.world.green.amplitude_mm,
        summary_table(&reports)
    );
    Ok(())
}
