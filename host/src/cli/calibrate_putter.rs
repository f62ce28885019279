//! `arnie calibrate putter`: the seed's putter calibration on the simulated flat green — 10
//! putts at each of 14 pitches from 20 to 280 steps per speed 247–252, each stop measured by
//! stereo, slope reversals dropped, one quadratic per speed — written as a putter table.

use std::path::PathBuf;

use anyhow::anyhow;

use super::JobResult;
#[cfg(feature = "sim")]
use {
    super::Failure,
    crate::session::putter_calibration::{calibrate_putter, PutterCalibrationConfig},
    crate::sim::{GreenPreset, SimConfig, SimHole},
    anyhow::Context,
    std::sync::atomic::AtomicBool,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where to write the putter table (TOML).
    #[arg(long, value_name = "FILE", default_value = "putter_table.toml")]
    pub out: PathBuf,
    /// Putts per pitch.
    #[arg(long, default_value_t = 10)]
    pub putts: u32,
    /// Speeds to calibrate, e.g. 247-252 or 250,252.
    #[arg(long, default_value = "247-252")]
    pub speeds: String,
    /// Seed of the simulated flat green (strike errors, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[cfg_attr(not(feature = "sim"), allow(dead_code))]
fn parse_speeds(s: &str) -> anyhow::Result<Vec<u8>> {
    let mut out = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        if let Some((a, b)) = part.split_once('-') {
            let (a, b): (u8, u8) = (a.trim().parse()?, b.trim().parse()?);
            if a > b || a == 0 {
                return Err(anyhow!("speed range {part} is empty"));
            }
            out.extend(a..=b);
        } else {
            let v: u8 = part.parse()?;
            if v == 0 {
                return Err(anyhow!("speed 0 is not a speed"));
            }
            out.push(v);
        }
    }
    Ok(out)
}

#[cfg(feature = "sim")]
pub fn run(a: Args) -> JobResult {
    let speeds = parse_speeds(&a.speeds)
        .with_context(|| format!("--speeds {}", a.speeds))
        .map_err(Failure::Config)?;
    if a.putts == 0 {
        return Err(Failure::Config(anyhow!("--putts must be at least 1")));
    }
    let cfg = PutterCalibrationConfig {
        speeds,
        putts_per_pitch: a.putts,
        ..PutterCalibrationConfig::default()
    };
    let sim = SimConfig::new(GreenPreset::Flat);
    let mut hole = SimHole::without_cup(&sim, a.seed).map_err(|e| Failure::Job(e.into()))?;
    let stop = AtomicBool::new(false);
    println!("speed  pitch  seen  mean stop   kept");
    let cal = calibrate_putter(&mut hole.rig(), &cfg, &stop, |s| {
        println!(
            "{:5}  {:5}  {:4}  {:>9}  {}",
            s.speed,
            s.pitch_steps,
            s.stops_in.len(),
            s.mean_in().map_or("-".into(), |m| format!("{m:.1} in")),
            if s.kept { "yes" } else { "dropped" }
        );
    })
    .map_err(|e| Failure::Job(e.into()))?;
    println!();
    println!("speed  pitch  measured  predicted  error");
    let mut worst: f64 = 0.0;
    for s in cal.stops.iter().filter(|s| s.kept) {
        let (Some(m), Some(curve)) = (s.mean_in(), cal.table.curve(s.speed)) else {
            continue;
        };
        if let Some(p) = curve.distance_in(f64::from(s.pitch_steps)) {
            let e = (p - m) / m;
            worst = worst.max(e.abs());
            println!(
                "{:5}  {:5}  {:6.1} in  {:7.1} in  {:+5.1}%",
                s.speed,
                s.pitch_steps,
                m,
                p,
                100.0 * e
            );
        }
    }
    for c in &cal.table.speeds {
        println!(
            "speed {}: pitch = {:.3} + {:.4}·D + {:.6}·D²  (D {:.0}–{:.0} in)",
            c.speed,
            c.c0_steps,
            c.c1_steps_per_in,
            c.c2_steps_per_in2,
            c.min_distance_in,
            c.max_distance_in
        );
    }
    println!("worst prediction error {:.1}%", 100.0 * worst);
    std::fs::write(&a.out, cal.table.to_toml())
        .with_context(|| format!("cannot write {}", a.out.display()))
        .map_err(Failure::Job)?;
    println!("putter table written to {}", a.out.display());
    Ok(())
}

#[cfg(not(feature = "sim"))]
pub fn run(_: Args) -> JobResult {
    Err(super::without_sim("arnie calibrate putter"))
}
