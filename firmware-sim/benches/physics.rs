//! Putts per second of the fast ball physics (`world::roll`) against the reference integrator
//! (`BallState::step` at 0.5 ms), measured in the same run on the default and the rough
//! (outdoor) greens, and of the batch API on one and two of the caller's threads.
//!
//! `cargo bench -p firmware-sim --bench physics`
//!
//! The putt: 4.3 m from (0, 300) to a cup at (0, 4600), launch speeds from 0.9 to 1.2 times what
//! rolls 4.3 m on the flat and directions ±1° about the line that comes closest to the cup, so
//! the set holds holed putts, lip-outs, short and long misses. Rates are given per second of CPU time of the process
//! (Linux `/proc/self/stat`; on a machine shared with other work that is the per-core figure)
//! and per second of wall time.

use std::hint::black_box;
use std::time::{Duration, Instant};

use firmware_sim::world::ball::{BallConfig, Hole};
use firmware_sim::world::batch::Candidate;
use firmware_sim::world::cup::CupConfig;
use firmware_sim::world::green::{Green, GreenConfig, G_MM_S2};
use firmware_sim::world::roll::{PuttResult, PuttRoller};

const FROM: [f64; 2] = [0.0, 300.0];
const CUP: [f64; 2] = [0.0, 4_600.0];
/// Least wall time per measurement.
const MIN: Duration = Duration::from_secs(2);

/// `n` candidates about the line that comes closest to the cup at the speed that rolls 4.3 m
/// on the flat (on the rough green the straight line misses by far).
fn candidates(roller: &PuttRoller<'_>, cfg: &BallConfig, n: usize) -> Vec<Candidate> {
    // Skid at μ·g until 5/7 of the launch speed, then roll at a_r: distance ∝ v².
    let mu_g = cfg.skid_friction * G_MM_S2;
    let a_r = roller.green().rolling_resistance_mm_s2();
    let per_v2 = (24.0 / 49.0) / (2.0 * mu_g) + (25.0 / 49.0) / (2.0 * a_r);
    let v = (4_300.0 / per_v2).sqrt();
    let aim = (-100..=100)
        .map(|k| std::f64::consts::FRAC_PI_2 + f64::from(k) * 0.05_f64.to_radians())
        .min_by(|a, b| {
            let miss = |d: f64| roller.roll(FROM, 1.05 * v, d).closest_mm;
            miss(*a).total_cmp(&miss(*b))
        })
        .unwrap_or(std::f64::consts::FRAC_PI_2);
    (0..n)
        .map(|i| {
            let f = i as f64 / n as f64;
            // A second coordinate stepping through [0, 1) in another order (7919 is prime).
            let g = (i * 7919 % n) as f64 / n as f64;
            Candidate {
                speed_mm_s: v * (0.9 + 0.3 * f),
                direction_rad: aim + (g - 0.5) * 2.0_f64.to_radians(),
            }
        })
        .collect()
}

/// CPU time of this process so far, s: user + system clock ticks from `/proc/self/stat`
/// (10 ms resolution), `None` where that cannot be read.
fn cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name, which may hold spaces and ends at the last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut f = rest.split_whitespace().skip(11);
    let utime: f64 = f.next()?.parse().ok()?;
    let stime: f64 = f.next()?.parse().ok()?;
    // USER_HZ, 100 on every Linux ABI.
    Some((utime + stime) / 100.0)
}

/// Putts per CPU second (if known) and per wall second of `run`, which rolls `per_run` putts,
/// repeated for at least [`MIN`].
fn rates(per_run: usize, mut run: impl FnMut()) -> (Option<f64>, f64) {
    let (c0, t0) = (cpu_s(), Instant::now());
    let mut n = 0usize;
    while t0.elapsed() < MIN {
        run();
        n += per_run;
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = match (c0, cpu_s()) {
        (Some(a), Some(b)) if b > a => Some(n as f64 / (b - a)),
        _ => None,
    };
    (cpu, n as f64 / wall)
}

fn batch(roller: &PuttRoller<'_>, cands: &[Candidate], out: &mut [PuttResult], threads: usize) {
    let chunk = cands.len().div_ceil(threads);
    std::thread::scope(|s| {
        for (c, o) in cands.chunks(chunk).zip(out.chunks_mut(chunk)) {
            s.spawn(move || roller.roll_batch(FROM, c, o).expect("valid batch"));
        }
    });
}

fn show(r: Option<f64>) -> String {
    r.map_or_else(|| "-".to_owned(), |r| format!("{r:.0}"))
}

fn main() {
    let cfg = BallConfig::default();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average at start: {}", load.trim());
    println!(
        "{:<8} {:>12} {:>12} {:>7} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "green",
        "fast/cpu-s",
        "ref/cpu-s",
        "ratio",
        "fast/wall-s",
        "ref/wall-s",
        "batch1/wall",
        "batch2/wall",
        "batch2/cpu-s"
    );
    for (name, preset) in [
        ("default", GreenConfig::default()),
        ("rough", GreenConfig::outdoor()),
    ] {
        let green = Green::generate(&preset, 1).expect("preset green");
        let hole = Hole {
            centre_mm: CUP,
            config: CupConfig::default(),
        };
        let roller = PuttRoller::new(&green, Some(hole), cfg).expect("default ball and cup");
        let cands = candidates(&roller, &cfg, 2_000);
        // The reference is ~20× slower: every tenth candidate, the same spread.
        let sparse: Vec<Candidate> = cands.iter().step_by(10).copied().collect();
        let mut out = vec![PuttResult::EMPTY; cands.len()];
        batch(&roller, &cands, &mut out, 1);
        let holed = out.iter().filter(|r| r.holed).count();
        let lipped = out.iter().filter(|r| r.lipped_out).count();
        let fast = rates(cands.len(), || {
            for c in &cands {
                black_box(roller.roll(FROM, black_box(c.speed_mm_s), c.direction_rad));
            }
        });
        let reference = rates(sparse.len(), || {
            for c in &sparse {
                black_box(roller.roll_reference(FROM, black_box(c.speed_mm_s), c.direction_rad));
            }
        });
        let b1 = rates(cands.len(), || batch(&roller, &cands, &mut out, 1));
        let b2 = rates(cands.len(), || batch(&roller, &cands, &mut out, 2));
        let ratio = match (fast.0, reference.0) {
            (Some(f), Some(r)) => f / r,
            _ => fast.1 / reference.1,
        };
        println!(
            "{name:<8} {:>12} {:>12} {ratio:>7.1} {:>12.0} {:>12.0} {:>12.0} {:>12.0} {:>12}   \
             ({holed} holed, {lipped} lipped out of {})",
            show(fast.0),
            show(reference.0),
            fast.1,
            reference.1,
            b1.1,
            b2.1,
            show(b2.0),
            cands.len()
        );
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average at end: {}", load.trim());
}
