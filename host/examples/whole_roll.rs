//! Continuous capture and the ball filter against the seed's eight snaps, on the rendered rig,
//! measured against the simulator's true path: the tables of "see the whole roll".
//!
//! ```sh
//! cargo run --release -p host --example whole_roll               # 150 putts on each green
//! PUTTS=20 JOBS=2 cargo run --release -p host --example whole_roll
//! ```
//!
//! Every hole is cut 2–6 m from the ball (`MIN_M`, `MAX_M`) and putted once, first with
//! continuous capture and then, on a fresh rig built from the same seed (so the same strike,
//! green and noise), with the eight snaps. Printed:
//!
//! 1. RMS distance (mm) of the true path's samples from each tracked path (the putt log's
//!    path polyline), over the whole roll in view (from the ball's first true position in the
//!    left camera's frame to rest), and over the part the eight snaps see (first to last
//!    rolling snap).
//! 2. The rest-point prediction's error (median and p90, mm, against the true rest point; the
//!    cup centre when it dropped) 0.25 / 0.5 / 1 / 2 s after the launch the filter found, and
//!    how often the holed / not-holed call (chance ≥ 0.5) was right at 1 s, and how often
//!    the prediction was sure at 1 s (the caddie's call made) and right then.
//! 3. Launch speed (mm/s and %) and direction (degrees) error against the strike (median, p90).

use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

use host::capture::CaptureMode;
use host::putt_log::{Putt, PuttRecord};
use host::session::{Quiet, SessionConfig};
use host::sim::rendered::RenderedSimRig;
use host::sim::{hole_seed, GreenPreset, SimConfig};
use host::strategy::MM_PER_IN;
use host::tracking::path_error_mm;

fn env(k: &str, d: f64) -> f64 {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

/// What one hole gave.
#[derive(Debug, Default, Clone)]
struct Row {
    rms_whole: [Option<f64>; 2],
    rms_seen: [Option<f64>; 2],
    /// (after_s, error mm) of the continuous run's logged predictions.
    predictions: Vec<(f64, f64)>,
    holed_call_1s: Option<bool>,
    /// At 1 s: was the call sure (chance within 5 % of 0 or 1), and if so was it right.
    sure_call_1s: Option<(bool, bool)>,
    launch_speed_err: Option<(f64, f64)>,
    launch_dir_err_deg: Option<f64>,
    call: Option<(String, f64, bool)>,
    /// The continuous run's error at each true sample, (t, mm), until the snaps' window is known.
    rms_seen_cont_window: Option<Vec<(f64, f64)>>,
}

fn rms(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    v[k]
}

/// The putt of the only record, if the hole got that far.
fn the_putt(records: &[PuttRecord]) -> Option<Putt> {
    records.iter().find_map(|r| r.as_putt().cloned())
}

fn play(
    sim: &SimConfig,
    seed: u64,
    mode: CaptureMode,
) -> anyhow::Result<(Option<Putt>, RenderedSimRig)> {
    let mut cfg = SessionConfig {
        tries: 1,
        capture: mode,
        ..SessionConfig::default()
    };
    host::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
    let mut rig = RenderedSimRig::for_hole(sim, seed)?;
    let mut records: Vec<PuttRecord> = Vec::new();
    rig.play(&cfg, 1, &mut records, &mut Quiet, &AtomicBool::new(false))?;
    Ok((the_putt(&records), rig))
}

fn hole(sim: &SimConfig, seed: u64) -> anyhow::Result<Row> {
    let mut row = Row::default();
    for (k, mode) in [CaptureMode::Continuous, CaptureMode::Snaps8]
        .into_iter()
        .enumerate()
    {
        let (putt, rig) = play(sim, seed, mode)?;
        let (Some(putt), Some(truth)) = (putt, rig.sim().putt_truth()) else {
            continue;
        };
        let s = rig.sim();
        let true_path: Vec<(f64, [f64; 3])> = truth
            .path
            .iter()
            .map(|p| (p.t_us as f64 * 1e-6, s.world_to_robot(p.pos_mm)))
            .collect();
        let tracked: Vec<[f64; 3]> = putt.path.iter().map(|p| [p.x_mm, p.y_mm, p.z_mm]).collect();
        // Horizontal distance of each true sample from the tracked polyline (heights are on
        // the green; what matters is where the ball went).
        let flat = |p: [f64; 3]| [p[0], p[1], 0.0];
        let tracked_flat: Vec<[f64; 3]> = tracked.iter().map(|p| flat(*p)).collect();
        // The cameras cannot see the first stretch (the trigger is the left camera's bottom
        // row): the whole roll is from the ball's first true position in the left camera's view.
        let cam = s.true_camera(host::capture::Side::Left);
        let (w, h) = (
            f64::from(cam.intrinsics.width),
            f64::from(cam.intrinsics.height),
        );
        let in_view = |p: [f64; 3]| {
            cam.project(p)
                .is_some_and(|(i, j)| (0.0..w).contains(&i) && (0.0..h).contains(&j))
        };
        let first_seen = true_path
            .iter()
            .find(|(_, p)| in_view(*p))
            .map_or(f64::INFINITY, |(t, _)| *t);
        let err = |t0: f64, t1: f64| -> Vec<f64> {
            true_path
                .iter()
                .filter(|(t, _)| *t >= t0.max(first_seen) && *t <= t1)
                .map(|(_, p)| path_error_mm(flat(*p), &tracked_flat))
                .collect()
        };
        let launch_t = truth.strike.t_us as f64 * 1e-6;
        let end_t = truth.finished_us.map_or(f64::INFINITY, |t| t as f64 * 1e-6);
        row.rms_whole[k] = rms(&err(launch_t, end_t));
        if mode == CaptureMode::Snaps8 {
            if let Some(series) = rig.eyes().last_series() {
                let rolling = |v: &Vec<host::tracking::Sighting>| -> Vec<f64> {
                    v[..v.len().saturating_sub(1)]
                        .iter()
                        .map(|s| s.t_s)
                        .collect()
                };
                let ts: Vec<f64> = rolling(&series.left)
                    .into_iter()
                    .chain(rolling(&series.right))
                    .collect();
                let t0 = ts.iter().copied().fold(f64::INFINITY, f64::min);
                let t1 = ts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                row.rms_seen[1] = rms(&err(t0, t1));
                // The continuous run saw the same stretch of the same roll.
                row.rms_seen[0] = row.rms_seen_cont_window.take().and_then(|w| {
                    let e: Vec<f64> = w
                        .iter()
                        .filter(|(t, _)| *t >= t0 && *t <= t1)
                        .map(|(_, e)| *e)
                        .collect();
                    rms(&e)
                });
            }
        } else {
            row.rms_seen_cont_window = Some(
                true_path
                    .iter()
                    .map(|(t, p)| (*t, path_error_mm(flat(*p), &tracked_flat)))
                    .collect(),
            );
            let true_rest = if truth.dropped {
                s.cup_robot_mm()
            } else {
                truth.rest_mm.map(|p| s.world_to_robot(p))
            };
            if let Some(roll) = &putt.roll {
                if let Some(rest) = true_rest {
                    for p in &roll.predictions {
                        let e = (p.rest_x_mm - rest[0]).hypot(p.rest_y_mm - rest[1]);
                        row.predictions.push((p.after_s, e));
                        if p.after_s == 1.0 {
                            let right = (p.p_holed >= 0.5) == truth.dropped;
                            row.holed_call_1s = Some(right);
                            let sure = p.p_holed >= 0.95 || p.p_holed <= 0.05;
                            row.sure_call_1s = Some((sure, right));
                        }
                    }
                }
                if let Some(l) = roll.launch {
                    let v = truth.strike.ball_speed_mm_s;
                    row.launch_speed_err = Some((l.speed_mm_s - v, 100.0 * (l.speed_mm_s - v) / v));
                    let p0 = truth.path[0].pos_mm;
                    let a = s.world_to_robot(p0);
                    let b = s.world_to_robot([
                        p0[0] + truth.launch_mm_s[0] * 1e-3,
                        p0[1] + truth.launch_mm_s[1] * 1e-3,
                        p0[2],
                    ]);
                    let dir = (b[1] - a[1]).atan2(b[0] - a[0]);
                    let d = (l.direction_rad - dir + std::f64::consts::PI)
                        .rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI;
                    row.launch_dir_err_deg = Some(d.to_degrees());
                }
                if let Some(c) = &roll.call {
                    let right = (c.words == "in") == truth.dropped;
                    row.call = Some((c.words.clone(), c.after_s, right));
                }
            }
        }
    }
    Ok(row)
}

pub fn main() -> anyhow::Result<()> {
    let putts = env("PUTTS", 150.0) as usize;
    let jobs = env("JOBS", 2.0).max(1.0) as usize;
    let (min_m, max_m) = (env("MIN_M", 2.0), env("MAX_M", 6.0));
    let master = env("SEED", 1.0) as u64;
    for green in [GreenPreset::Default, GreenPreset::Rough] {
        let mut sim = SimConfig::new(green);
        // The ball sits 300 mm ahead of the base centre; D is measured from the centre.
        let address = SessionConfig::default().ball_address_mm[1];
        sim.min_distance_in = (min_m * 1000.0 + address) / MM_PER_IN;
        sim.max_distance_in = (max_m * 1000.0 + address) / MM_PER_IN;
        let rows: Mutex<Vec<Row>> = Mutex::new(Vec::new());
        let next = Mutex::new(0usize);
        std::thread::scope(|sc| {
            for _ in 0..jobs {
                sc.spawn(|| loop {
                    let i = {
                        let mut n = next.lock().unwrap_or_else(|p| p.into_inner());
                        let i = *n;
                        *n += 1;
                        i
                    };
                    if i >= putts {
                        break;
                    }
                    match hole(&sim, hole_seed(master, i)) {
                        Ok(r) => rows.lock().unwrap_or_else(|p| p.into_inner()).push(r),
                        Err(e) => eprintln!("hole {i}: {e:#}"),
                    }
                });
            }
        });
        let rows = rows.into_inner().unwrap_or_else(|p| p.into_inner());
        report(green, &rows, min_m, max_m);
    }
    Ok(())
}

fn report(green: GreenPreset, rows: &[Row], min_m: f64, max_m: f64) {
    println!(
        "\n== {} green: {} holes cut {min_m}-{max_m} m from the ball, one putt each, rendered rig ==",
        green.name(),
        rows.len()
    );
    println!("\n1. tracked path vs true path, RMS of the true samples' distance from it (mm)");
    println!(
        "{:<14} {:>8} {:>14} {:>14} {:>14}",
        "capture", "putts", "whole: median", "whole: p90", "snaps8 part: median"
    );
    for (k, name) in ["continuous", "snaps8"].iter().enumerate() {
        let mut w: Vec<f64> = rows.iter().filter_map(|r| r.rms_whole[k]).collect();
        let mut s: Vec<f64> = rows.iter().filter_map(|r| r.rms_seen[k]).collect();
        println!(
            "{:<14} {:>8} {:>14.1} {:>14.1} {:>14.1}   (p90 {:.1})",
            name,
            w.len(),
            quantile(&mut w, 0.5),
            quantile(&mut w, 0.9),
            quantile(&mut s, 0.5),
            quantile(&mut s, 0.9)
        );
    }
    println!("\n2. rest-point prediction error vs the true rest point (mm), continuous capture");
    println!(
        "{:<10} {:>8} {:>10} {:>10}",
        "after", "putts", "median", "p90"
    );
    for after in [0.25, 0.5, 1.0, 2.0] {
        let mut e: Vec<f64> = rows
            .iter()
            .flat_map(|r| r.predictions.iter())
            .filter(|(a, _)| *a == after)
            .map(|(_, e)| *e)
            .collect();
        println!(
            "{:<10} {:>8} {:>10.0} {:>10.0}",
            format!("{after} s"),
            e.len(),
            quantile(&mut e, 0.5),
            quantile(&mut e, 0.9)
        );
    }
    let calls: Vec<bool> = rows.iter().filter_map(|r| r.holed_call_1s).collect();
    let right = calls.iter().filter(|&&c| c).count();
    println!(
        "holed / not-holed call at 1 s: {right} of {} right ({:.1} %)",
        calls.len(),
        100.0 * right as f64 / calls.len().max(1) as f64
    );
    let sure: Vec<bool> = rows
        .iter()
        .filter_map(|r| r.sure_call_1s)
        .filter(|s| s.0)
        .map(|s| s.1)
        .collect();
    let sure_right = sure.iter().filter(|&&c| c).count();
    println!(
        "sure at 1 s (chance within 5 % of 0 or 1, the caddie's call made): {} of {} putts, \
         {sure_right} right ({:.1} %); the rest undecided",
        sure.len(),
        calls.len(),
        100.0 * sure_right as f64 / sure.len().max(1) as f64
    );
    let made: Vec<&(String, f64, bool)> = rows.iter().filter_map(|r| r.call.as_ref()).collect();
    let mut when: Vec<f64> = made.iter().map(|c| c.1).collect();
    println!(
        "calls made while rolling: {} of {} putts, {} right (in vs not), median {:.2} s after launch",
        made.len(),
        rows.len(),
        made.iter().filter(|c| c.2).count(),
        quantile(&mut when, 0.5)
    );
    println!("\n3. launch vs the strike (continuous capture)");
    let mut sp: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.launch_speed_err.map(|e| e.0.abs()))
        .collect();
    let mut spp: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.launch_speed_err.map(|e| e.1.abs()))
        .collect();
    let mut bias: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.launch_speed_err.map(|e| e.1))
        .collect();
    let mut dir: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.launch_dir_err_deg.map(f64::abs))
        .collect();
    println!(
        "speed |error|: median {:.0} mm/s ({:.1} %), p90 {:.0} mm/s ({:.1} %); median signed {:+.1} %",
        quantile(&mut sp, 0.5),
        quantile(&mut spp, 0.5),
        quantile(&mut sp, 0.9),
        quantile(&mut spp, 0.9),
        quantile(&mut bias, 0.5)
    );
    println!(
        "direction |error|: median {:.3}°, p90 {:.3}° ({} putts)",
        quantile(&mut dir, 0.5),
        quantile(&mut dir, 0.9),
        dir.len()
    );
}
