//! Speed of the simulated world: camera frames per second per core at 640×480, and
//! physics-only putts per second.
//!
//! `cargo bench -p firmware-sim --bench world`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use firmware_sim::world::camera::Side;
use firmware_sim::world::render::Renderer;
use firmware_sim::world::{World, WorldConfig};

fn scene() -> World {
    let mut w = World::new(WorldConfig::default()).expect("default world");
    w.set_cup_from_robot(4_300.0, 0.1).expect("cup");
    w.place_ball(80.0, 1_600.0).expect("ball");
    w
}

fn render(c: &mut Criterion) {
    let mut g = c.benchmark_group("render_640x480");
    g.throughput(Throughput::Elements(1));
    let w = scene();
    let mut r = Renderer::new(&w);
    // A frame while the robot stands still: cached green, the ball drawn, noise.
    r.render(&w, Side::Left);
    g.bench_function("frame_cached_background", |b| {
        b.iter(|| r.render(&w, Side::Left))
    });
    // The first frame after the robot moved: the whole green re-rendered.
    let mut moving = scene();
    let mut r2 = Renderer::new(&moving);
    let mut heading = 0.0;
    g.bench_function("frame_after_base_moved", |b| {
        b.iter(|| {
            heading += 1e-4;
            moving.set_robot_pose([0.0, 0.0], heading);
            r2.render(&moving, Side::Left)
        })
    });
    g.finish();
}

fn physics(c: &mut Criterion) {
    let mut g = c.benchmark_group("physics");
    g.throughput(Throughput::Elements(1));
    let mut w = World::new(WorldConfig::default()).expect("default world");
    w.set_cup_from_robot(4_300.0, 0.0).expect("cup");
    let mut k = 0u64;
    // A 4.3 m putt on the default green from launch to rest (≈ 6 s of ball time at 0.5 ms).
    g.bench_function("putt_launch_to_rest", |b| {
        b.iter(|| {
            k += 1;
            w.place_ball(63.5, 300.0).expect("ball");
            w.launch_ball(
                3_300.0 + (k % 7) as f64 * 20.0,
                1.571 + (k % 5) as f64 * 0.002,
            );
            w.run_until_ball_settles(30.0).map(|t| t.dropped)
        })
    });
    g.finish();
}

criterion_group!(benches, render, physics);
criterion_main!(benches);
