//! Frames per second per core of the renderer against the reference renderer, in one run:
//! a still robot (the ball moving between frames) and the first frame after the base moved.
//!
//! `cargo bench -p firmware-sim --bench render` (release; single thread: figures are per core).

use std::hint::black_box;
use std::time::{Duration, Instant};

use firmware_sim::world::camera::Side;
use firmware_sim::world::green::GreenConfig;
use firmware_sim::world::render::reference::ReferenceRenderer;
use firmware_sim::world::render::Renderer;
use firmware_sim::world::{World, WorldConfig};

fn scene(green: GreenConfig) -> World {
    let mut w = World::new(WorldConfig {
        green,
        ..WorldConfig::default()
    })
    .expect("world");
    if std::env::var_os("NOCUP").is_none() {
        w.set_cup_from_robot(4_300.0, 0.1).expect("cup");
    }
    w.place_ball(80.0, 1_600.0).expect("ball");
    w
}

/// Mean time of `f` over repeated calls for at least `budget` (after one warm-up call).
fn time(budget: Duration, mut f: impl FnMut(u64)) -> Duration {
    f(0);
    let start = Instant::now();
    let mut n = 0u64;
    while start.elapsed() < budget {
        n += 1;
        f(n);
    }
    start.elapsed() / n.max(1) as u32
}

/// Frames of a still robot, the ball a little further along each frame, and frames each
/// after a small heading change: the mean time of each, both renderers.
struct Figures {
    still: Duration,
    moved: Duration,
}

fn measure<R>(
    green: GreenConfig,
    mut new: impl FnMut(&World) -> R,
    mut render: impl FnMut(&mut R, &World) -> usize,
) -> Figures {
    let mut w = scene(green.clone());
    let mut r = new(&w);
    let still = time(Duration::from_millis(1_500), |n| {
        w.place_ball(
            80.0 + (n % 32) as f64 * 3.0,
            1_600.0 + (n % 32) as f64 * 20.0,
        )
        .expect("ball");
        black_box(render(&mut r, &w));
    });
    let mut w = scene(green);
    let mut r = new(&w);
    let moved = time(Duration::from_millis(3_000), |n| {
        w.set_robot_pose([0.0, 0.0], n as f64 * 1e-4);
        black_box(render(&mut r, &w));
    });
    Figures { still, moved }
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not used.
    println!("render 640x480, one thread, left camera");
    println!(
        "{:<8} {:<10} {:>16} {:>18}",
        "green", "renderer", "still frames/s", "moved frame ms"
    );
    for (name, green) in [
        ("default", GreenConfig::default()),
        ("outdoor", GreenConfig::outdoor()),
    ] {
        let new = measure(green.clone(), Renderer::new, |r, w| {
            r.render(w, Side::Left).pixels.len()
        });
        let old = measure(green, ReferenceRenderer::new, |r, w| {
            r.render(w, Side::Left).pixels.len()
        });
        for (label, f) in [("new", &new), ("reference", &old)] {
            println!(
                "{:<8} {:<10} {:>16.0} {:>18.3}",
                name,
                label,
                1.0 / f.still.as_secs_f64(),
                f.moved.as_secs_f64() * 1e3
            );
        }
        println!(
            "{:<8} {:<10} {:>15.1}x {:>17.1}x",
            name,
            "ratio",
            old.still.as_secs_f64() / new.still.as_secs_f64(),
            old.moved.as_secs_f64() / new.moved.as_secs_f64()
        );
    }
}
