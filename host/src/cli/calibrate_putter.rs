//! `arnie calibrate putter`: the seed's putter calibration on the simulated flat green — 10
//! putts at each of 14 pitches from 20 to 280 steps per speed 247–252, each stop measured by
//! stereo, slope reversals dropped, one quadratic per speed — written as a putter table.

use std::path::PathBuf;

use anyhow::anyhow;

use super::JobResult;
#[cfg(feature = "sim")]
use {
    super::{output, Failure},
    crate::session::putter_calibration::{calibrate_putter, PutterCalibrationConfig},
    crate::sim::{GreenPreset, SimConfig, SimHole},
    anyhow::Context,
    std::sync::atomic::{AtomicBool, Ordering},
    std::sync::Arc,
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
    let mut out: Vec<u8> = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        let (a, b): (u8, u8) = if let Some((a, b)) = part.split_once('-') {
            let (a, b) = (a.trim().parse()?, b.trim().parse()?);
            if a > b || a == 0 {
                return Err(anyhow!("speed range {part} is empty"));
            }
            (a, b)
        } else {
            let v: u8 = part.parse()?;
            if v == 0 {
                return Err(anyhow!("speed 0 is not a speed"));
            }
            (v, v)
        };
        for v in a..=b {
            if out.contains(&v) {
                return Err(anyhow!("speed {v} is given twice"));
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
    super::guard::check_output("--out", &a.out, &[])?;
    let cfg = PutterCalibrationConfig {
        speeds,
        putts_per_pitch: a.putts,
        ..PutterCalibrationConfig::default()
    };
    let sim = SimConfig::new(GreenPreset::Flat);
    let mut hole = SimHole::without_cup(&sim, a.seed).map_err(|e| Failure::Job(e.into()))?;
    // Ctrl-C, SIGTERM, SIGHUP or a reader that has gone stop the run before the next putt.
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    output::on_interrupt(move || s.store(true, Ordering::SeqCst));
    let mut write_error: Option<std::io::Error> = None;
    let mut say = |text: String| {
        if write_error.is_none() {
            if let Err(e) = output::line(text) {
                write_error = Some(e);
                stop.store(true, Ordering::SeqCst);
            }
        }
    };
    say("speed  pitch  seen  mean stop   kept".into());
    let cal = calibrate_putter(&mut hole.rig(), &cfg, &stop.clone(), |s| {
        say(format!(
            "{:5}  {:5}  {:4}  {:>9}  {}",
            s.speed,
            s.pitch_steps,
            s.stops_in.len(),
            s.mean_in().map_or("-".into(), |m| format!("{m:.1} in")),
            if s.kept { "yes" } else { "dropped" }
        ));
    });
    if let Some(e) = write_error {
        return Err(Failure::Job(output::write_failed(e)));
    }
    if output::interrupted() {
        return Err(Failure::Interrupted);
    }
    let cal = cal.map_err(|e| Failure::Job(e.into()))?;
    // Save first, then report: a closed stdout must not cost the table.
    std::fs::write(&a.out, cal.table.to_toml())
        .with_context(|| format!("cannot write {}", a.out.display()))
        .map_err(Failure::Job)?;
    let mut report = String::from("\nspeed  pitch  measured  predicted  error\n");
    let mut worst: f64 = 0.0;
    for s in cal.stops.iter().filter(|s| s.kept) {
        let (Some(m), Some(curve)) = (s.mean_in(), cal.table.curve(s.speed)) else {
            continue;
        };
        if let Some(p) = curve.distance_in(f64::from(s.pitch_steps)) {
            let e = (p - m) / m;
            worst = worst.max(e.abs());
            report.push_str(&format!(
                "{:5}  {:5}  {:6.1} in  {:7.1} in  {:+5.1}%\n",
                s.speed,
                s.pitch_steps,
                m,
                p,
                100.0 * e
            ));
        }
    }
    for c in &cal.table.speeds {
        report.push_str(&format!(
            "speed {}: pitch = {:.3} + {:.4}·D + {:.6}·D²  (D {:.0}–{:.0} in)\n",
            c.speed,
            c.c0_steps,
            c.c1_steps_per_in,
            c.c2_steps_per_in2,
            c.min_distance_in,
            c.max_distance_in
        ));
    }
    report.push_str(&format!(
        "worst prediction error {:.1}%\nputter table written to {}\n",
        100.0 * worst,
        a.out.display()
    ));
    output::text(&report).map_err(|e| Failure::Job(output::write_failed(e)))?;
    Ok(())
}

#[cfg(not(feature = "sim"))]
pub fn run(_: Args) -> JobResult {
    Err(super::without_sim("arnie calibrate putter"))
}
