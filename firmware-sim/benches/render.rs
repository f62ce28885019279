//! Frames per second per core of the renderer against the previous renderer and the reference
//! renderer, in one run: a still robot (the ball moving between frames) and the first frame
//! after the base moved.
//!
//! `cargo bench -p firmware-sim --bench render` (release; one thread, so the figures are per
//! core). "new" is the default green-tile background, "row spans" the renderer with the
//! background method before it (bit-identical to the reference), "reference" the renderer
//! without caches. The renderers draw the same frames in turn, one frame each, so load from
//! other processes falls on all alike. The first frame of a green (its tiles still empty) is
//! timed on its own. Each frame is timed twice: on the wall clock (the table gives
//! the median) and in the thread's CPU time (the mean), which leaves out the time the thread
//! waited for a core on a busy machine.

use std::hint::black_box;
use std::time::{Duration, Instant};

use firmware_sim::world::camera::Side;
use firmware_sim::world::green::GreenConfig;
use firmware_sim::world::render::reference::ReferenceRenderer;
use firmware_sim::world::render::{BackgroundMethod, Renderer};
use firmware_sim::world::{World, WorldConfig};

fn scene(green: GreenConfig) -> World {
    let mut w = World::new(WorldConfig {
        green,
        ..WorldConfig::default()
    })
    .expect("world");
    w.set_cup_from_robot(4_300.0, 0.1).expect("cup");
    w.place_ball(80.0, 1_600.0).expect("ball");
    w
}

/// CPU time this thread has run (Linux: the first field of /proc/thread-self/schedstat, ns).
fn thread_cpu() -> Duration {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat")
        .expect("/proc/thread-self/schedstat (the bench needs Linux)");
    let ns = stat
        .split_whitespace()
        .next()
        .and_then(|f| f.parse().ok())
        .expect("schedstat starts with the CPU time in ns");
    Duration::from_nanos(ns)
}

/// Frame times of one renderer: wall clock per frame, and CPU time in all.
#[derive(Default)]
struct Times(Vec<Duration>, Duration);

impl Times {
    fn median(&self) -> f64 {
        let mut v: Vec<f64> = self.0.iter().map(Duration::as_secs_f64).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    }

    /// Mean CPU time per frame.
    fn cpu(&self) -> f64 {
        self.1.as_secs_f64() / self.0.len().max(1) as f64
    }
}

fn timed(times: &mut Times, f: impl FnOnce() -> usize) {
    let cpu = thread_cpu();
    let t = Instant::now();
    black_box(f());
    times.0.push(t.elapsed());
    times.1 += thread_cpu().saturating_sub(cpu);
}

/// `frames` frames from each renderer in turn, `step(n)` changing the world before frame n:
/// the new, the row-span and the reference renderer's times.
fn race(green: &GreenConfig, frames: u64, mut step: impl FnMut(&mut World, u64)) -> [Times; 3] {
    let mut w = scene(green.clone());
    let mut new = Renderer::new(&w);
    let mut spans = Renderer::new(&w).with_method(BackgroundMethod::RowSpans);
    let mut old = ReferenceRenderer::new(&w);
    // All caches warm for the first pose.
    new.render(&w, Side::Left);
    spans.render(&w, Side::Left);
    old.render(&w, Side::Left);
    let mut t: [Times; 3] = Default::default();
    for n in 1..=frames {
        step(&mut w, n);
        timed(&mut t[0], || new.render(&w, Side::Left).pixels.len());
        timed(&mut t[1], || spans.render(&w, Side::Left).pixels.len());
        timed(&mut t[2], || old.render(&w, Side::Left).pixels.len());
    }
    t
}

/// The first frame of a fresh renderer on a new world of `green` (each seed a new green): the
/// new renderer's (its tiles empty) and the row-span renderer's times.
fn first_frames(green: &GreenConfig, worlds: u64) -> [Times; 2] {
    let mut t: [Times; 2] = Default::default();
    for seed in 0..worlds {
        let mut w = World::new(WorldConfig {
            green: green.clone(),
            seed: 1_000 + seed,
            ..WorldConfig::default()
        })
        .expect("world");
        w.set_cup_from_robot(4_300.0, 0.1).expect("cup");
        let mut new = Renderer::new(&w);
        let mut spans = Renderer::new(&w).with_method(BackgroundMethod::RowSpans);
        timed(&mut t[0], || new.render(&w, Side::Left).pixels.len());
        timed(&mut t[1], || spans.render(&w, Side::Left).pixels.len());
    }
    t
}

fn main() {
    // `cargo bench` passes `--bench`; no argument is used.
    println!(
        "render 640x480, one thread, left camera; wall median (CPU mean) of interleaved frames"
    );
    println!(
        "{:<8} {:<10} {:>22} {:>24}",
        "green", "renderer", "still-robot frames/s", "moved-pose frame ms"
    );
    for (name, green) in [
        ("default", GreenConfig::default()),
        ("rough", GreenConfig::outdoor()),
    ] {
        // A still robot, the ball somewhere else each frame (as while it rolls).
        let still = race(&green, 2_000, |w, n| {
            let k = (n % 32) as f64;
            w.place_ball(80.0 + k * 3.0, 1_600.0 + k * 20.0)
                .expect("ball");
        });
        // The base turned a little before every frame: each is the first after a move.
        let moved = race(&green, 40, |w, n| {
            w.set_robot_pose([0.0, 0.0], n as f64 * 1e-4);
        });
        for (n, label) in ["new", "row spans", "reference"].into_iter().enumerate() {
            println!(
                "{:<8} {:<10} {:>11.0} ({:>8.0}) {:>12.3} ({:>8.3})",
                name,
                label,
                1.0 / still[n].median(),
                1.0 / still[n].cpu(),
                moved[n].median() * 1e3,
                moved[n].cpu() * 1e3
            );
        }
        for (n, label) in [(1, "new/spans"), (2, "new/ref")] {
            println!(
                "{:<8} {:<10} {:>10.2}x ({:>7.2}x) {:>11.2}x ({:>7.2}x)",
                name,
                label,
                still[n].median() / still[0].median(),
                still[n].cpu() / still[0].cpu(),
                moved[n].median() / moved[0].median(),
                moved[n].cpu() / moved[0].cpu()
            );
        }
        let [fresh_new, fresh_spans] = first_frames(&green, 8);
        println!(
            "{:<8} first frame of a new green, ms: new {:.3} ({:.3}), row spans {:.3} ({:.3})",
            name,
            fresh_new.median() * 1e3,
            fresh_new.cpu() * 1e3,
            fresh_spans.median() * 1e3,
            fresh_spans.cpu() * 1e3
        );
    }
}
