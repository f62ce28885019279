//! Holes per second of both simulated rigs: `cargo bench -p host --bench rigs`.
//!
//! Plays seeded holes of the standard session (the `arnie` strategy, three tries) with the
//! library's own runner, `host::sim::run_ordered` — what `arnie sim --jobs N` runs, less the
//! log file — on the default and the rough green, with one and two worker threads: the fast
//! (projected) rig with the seed's eight snaps and with continuous capture (every frame and
//! the ball filter), and the rendered rig. Both rigs play as `arnie sim` does, one robot whose
//! cameras are calibrated once for the run ([`host::sim::SimCameras`]).
//!
//! Two references are measured in the same run, on the same holes (hole `i` is the same hole
//! on every line):
//! - `ref phys`: the same rig on a world whose ball is stepped by the reference integrator
//!   (`WorldConfig::reference_physics`), the simulator's physics before the fast roller;
//! - `ref calib`: every hole on a robot of its own, its cameras mounted and calibrated before
//!   the hole (`host::sim::play_sim_hole`, `host::sim::rendered::play_rendered_hole`), as both
//!   rigs played before they calibrated once per run.
//!
//! Each rate is holes over wall time for a fixed hole count; `cpu ms` is the process's CPU
//! time per hole over the same holes (user + system, from `/proc/self/stat`; `-` where that
//! cannot be read), which a machine shared with other work disturbs less than wall time, and
//! each ratio is given both ways: wall (holes/s over the reference's) and CPU (the reference's
//! CPU per hole over the rig's). Set `RIG_BENCH_SCALE` (default 1) to play more or fewer holes,
//! `RIG_BENCH_RIGS=fast` or `=rendered` to time one rig only.

#![allow(clippy::unwrap_used)]

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use host::capture::CaptureMode;
use host::putt_log::PuttRecord;
use host::session::{Quiet, SessionConfig};
use host::sim::{
    play_rig_hole, play_sim_hole, rig_seed, run_ordered, GreenPreset, SimCameras, SimConfig,
    SimRigKind,
};

/// How the fast rig's holes get their cameras.
#[derive(Clone, Copy, PartialEq)]
enum Cameras {
    /// One robot for the run, calibrated once.
    OncePerRun,
    /// Each hole its own robot, calibrated before it.
    PerHole,
}

/// The process's CPU time so far (user + system), seconds, from `/proc/self/stat`.
fn cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces): state is
    // field 3, utime 14 and stime 15, in clock ticks (100 per second on Linux).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

struct Rate {
    holes_per_s: f64,
    cpu_ms_per_hole: Option<f64>,
}

/// Holes per second of `rig` on `sim` with `jobs` threads over `holes` holes.
fn measure(
    sim: &SimConfig,
    rig: SimRigKind,
    capture: CaptureMode,
    cameras: Cameras,
    holes: usize,
    jobs: usize,
) -> Rate {
    let mut cfg = SessionConfig {
        capture,
        ..SessionConfig::default()
    };
    host::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
    let never = AtomicBool::new(false);
    let robot = SimCameras::new(sim, rig_seed(1)).unwrap();
    let play = |i: usize, seed: u64| -> anyhow::Result<Vec<PuttRecord>> {
        let mut records = Vec::new();
        let hole = u32::try_from(i + 1)?;
        match (rig, cameras) {
            (SimRigKind::Fast, Cameras::OncePerRun) => {
                play_rig_hole(
                    &cfg,
                    sim,
                    &robot,
                    hole,
                    seed,
                    &mut records,
                    &mut Quiet,
                    &never,
                )?;
            }
            (SimRigKind::Fast, Cameras::PerHole) => {
                play_sim_hole(&cfg, sim, hole, seed, &mut records, &mut Quiet, &never)?;
            }
            (SimRigKind::Rendered, Cameras::OncePerRun) => {
                host::sim::rendered::play_rendered_rig_hole(
                    &cfg,
                    sim,
                    &robot,
                    hole,
                    seed,
                    &mut records,
                    &mut Quiet,
                    &never,
                )?;
            }
            (SimRigKind::Rendered, Cameras::PerHole) => {
                host::sim::rendered::play_rendered_hole(
                    &cfg,
                    sim,
                    hole,
                    seed,
                    &mut records,
                    &mut Quiet,
                    &never,
                )?;
            }
        }
        Ok(records)
    };
    let cpu0 = cpu_s();
    let t = Instant::now();
    let n = run_ordered(holes, jobs, 1, &never, play, |_, _| Ok(()), || {}).unwrap();
    let wall = t.elapsed().as_secs_f64();
    assert_eq!(n, holes);
    Rate {
        holes_per_s: holes as f64 / wall,
        cpu_ms_per_hole: cpu0.zip(cpu_s()).map(|(a, b)| (b - a) * 1e3 / holes as f64),
    }
}

fn cpu(r: &Rate) -> String {
    r.cpu_ms_per_hole
        .map_or_else(|| "-".to_string(), |c| format!("{c:.2}"))
}

/// The rig's speed over the reference's: by wall time and by CPU time per hole.
fn ratios(new: &Rate, reference: &Rate) -> String {
    let cpu = new
        .cpu_ms_per_hole
        .zip(reference.cpu_ms_per_hole)
        .filter(|(n, _)| *n > 0.0)
        .map_or_else(|| "-".to_string(), |(n, r)| format!("{:.1}×", r / n));
    format!(
        "{:>6} {:>6}",
        format!("{:.1}×", new.holes_per_s / reference.holes_per_s),
        cpu
    )
}

fn main() {
    // `cargo bench` passes `--bench`; a `cargo test` of the benches passes nothing: run small.
    let benching = std::env::args().any(|a| a == "--bench");
    let scale: f64 = std::env::var("RIG_BENCH_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if benching { 1.0 } else { 0.02 });
    let count = |n: f64| ((n * scale).round() as usize).max(2);
    let only = std::env::var("RIG_BENCH_RIGS").ok();
    println!(
        "{:<8} {:<9} {:<10} {:>4} {:>6} {:>9} {:>7} {:>6} {:>9} {:>6} {:>6} {:>6} {:>9} {:>6} {:>6}",
        "green",
        "rig",
        "capture",
        "jobs",
        "holes",
        "holes/s",
        "cpu ms",
        "holes",
        "ref phys",
        "wall",
        "cpu",
        "holes",
        "ref calib",
        "wall",
        "cpu"
    );
    for preset in [GreenPreset::Default, GreenPreset::Rough] {
        let sim = SimConfig::new(preset);
        let mut reference = sim.clone();
        reference.world.reference_physics = true;
        // Holes per line: the rig, the reference physics, the per-hole calibration.
        for (rig, capture, holes) in [
            (
                SimRigKind::Fast,
                CaptureMode::Snaps8,
                [8000.0, 200.0, 800.0],
            ),
            (
                SimRigKind::Fast,
                CaptureMode::Continuous,
                [400.0, 100.0, 200.0],
            ),
            (
                SimRigKind::Rendered,
                CaptureMode::Snaps8,
                [200.0, 40.0, 40.0],
            ),
            (
                SimRigKind::Rendered,
                CaptureMode::Continuous,
                [100.0, 20.0, 20.0],
            ),
        ] {
            if only.as_deref().is_some_and(|o| o != rig.name()) {
                continue;
            }
            for jobs in [1, 2] {
                let (n, m) = (count(holes[0]), count(holes[1]));
                let new = measure(&sim, rig, capture, Cameras::OncePerRun, n, jobs);
                let phys = measure(&reference, rig, capture, Cameras::OncePerRun, m, jobs);
                let calib = (holes[2] > 0.0).then(|| {
                    let k = count(holes[2]);
                    (k, measure(&sim, rig, capture, Cameras::PerHole, k, jobs))
                });
                let (k, calib_rate, calib_ratio) = match &calib {
                    Some((k, c)) => (
                        k.to_string(),
                        format!("{:.1}", c.holes_per_s),
                        ratios(&new, c),
                    ),
                    None => ("-".into(), "-".into(), format!("{:>6} {:>6}", "-", "-")),
                };
                println!(
                    "{:<8} {:<9} {:<10} {:>4} {:>6} {:>9.1} {:>7} {:>6} {:>9.1} {} {:>6} {:>9} {}",
                    preset.name(),
                    rig.name(),
                    capture.name(),
                    jobs,
                    n,
                    new.holes_per_s,
                    cpu(&new),
                    m,
                    phys.holes_per_s,
                    ratios(&new, &phys),
                    k,
                    calib_rate,
                    calib_ratio
                );
            }
        }
    }
}
