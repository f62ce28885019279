//! The simulated cameras: determinism, what the frames show, where things project.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use firmware_sim::world::camera::Side;
use firmware_sim::world::green::GreenConfig;
use firmware_sim::world::render::{BackgroundMethod, LightingPreset, Renderer};
use firmware_sim::world::{World, WorldConfig};

fn world(seed: u64) -> World {
    let mut w = World::new(WorldConfig {
        seed,
        ..WorldConfig::default()
    })
    .unwrap();
    w.set_cup_from_robot(4_300.0, 0.1).unwrap();
    w
}

/// Write a frame as binary PGM when ARNIE_DUMP_FRAMES names a directory (for looking at them).
fn dump(name: &str, f: &firmware_sim::world::render::Frame) {
    if let Ok(dir) = std::env::var("ARNIE_DUMP_FRAMES") {
        let mut bytes = format!("P5\n{} {}\n255\n", f.width, f.height).into_bytes();
        bytes.extend_from_slice(&f.pixels);
        std::fs::write(format!("{dir}/{name}.pgm"), bytes).unwrap();
    }
}

#[test]
fn same_seed_gives_bit_identical_frames_and_outcomes() {
    let run = |seed: u64| {
        let mut w = world(seed);
        let mut r = Renderer::new(&w);
        w.place_ball(100.0, 1_500.0).unwrap();
        w.launch_ball(2_600.0, 1.55);
        let mut frames = Vec::new();
        for _ in 0..5 {
            w.advance_by(100_000);
            frames.push(r.render(&w, Side::Left));
            frames.push(r.render(&w, Side::Right));
        }
        let truth = w.run_until_ball_settles(30.0).unwrap().clone();
        (frames, truth)
    };
    let (fa, ta) = run(21);
    let (fb, tb) = run(21);
    assert!(fa == fb, "frames differ between runs of one seed");
    assert_eq!(ta, tb);
    let (fc, tc) = run(22);
    assert!(fa != fc);
    assert_ne!(ta.rest_mm, tc.rest_mm);
    dump("left_ball", &fa[0]);
}

#[test]
fn frames_are_the_same_on_the_calling_thread_and_on_several() {
    let w = world(9);
    let mut one = Renderer::new(&w);
    let mut three = Renderer::new(&w).with_threads(3);
    for side in Side::BOTH {
        let a = one.render(&w, side);
        let b = three.render(&w, side);
        assert!(a == b, "{side:?} frame differs with the thread count");
    }
}

#[test]
fn frames_show_a_black_cup_and_a_white_ball_where_they_project() {
    for preset in LightingPreset::ALL {
        let mut w = world(5);
        let mut r = Renderer::new(&w);
        r.set_lighting(preset.lighting());
        w.place_ball(-150.0, 1_800.0).unwrap();
        for side in Side::BOTH {
            let f = r.render(&w, side);
            dump(&format!("{}_{side:?}", preset.name()), &f);
            let at = |p: [f64; 3]| {
                let (i, j) = r.project_world(&w, side, p).unwrap();
                f.pixels[(j.round() as usize) * f.width as usize + i.round() as usize]
            };
            let cup = w.cup_world_mm().unwrap();
            let ball = w.ball_world_mm().unwrap();
            assert!(
                at(cup) < 40,
                "{preset:?} {side:?}: cup centre grey {}",
                at(cup)
            );
            assert!(
                at(ball) > 250,
                "{preset:?} {side:?}: ball centre grey {}",
                at(ball)
            );
            // The green around is neither.
            let green = at([cup[0] + 400.0, cup[1] - 300.0, cup[2]]);
            assert!((50..=220).contains(&green), "{preset:?}: green {green}");
        }
    }
}

#[test]
fn a_ball_at_the_bottom_of_the_cup_is_hidden_by_the_rim() {
    let mut w = world(8);
    let cup = w.cup_world_mm().unwrap();
    let mut r = Renderer::new(&w);
    w.place_ball(cup[0], cup[1] - 300.0).unwrap();
    w.roll_ball(900.0, std::f64::consts::FRAC_PI_2 + 0.0);
    let truth = w.run_until_ball_settles(20.0).unwrap().clone();
    assert!(truth.dropped);
    for side in Side::BOTH {
        let f = r.render(&w, side);
        assert!(
            f.pixels.iter().all(|&p| p <= 250),
            "no white pixel once the ball is in the hole"
        );
    }
}

#[test]
fn frame_times_follow_the_frame_rate_and_phase() {
    let cfg = WorldConfig::default().cameras;
    assert_eq!(cfg.frame_time_after(Side::Left, 0), 33_333);
    assert_eq!(cfg.frame_time_after(Side::Right, 0), 16_667);
    assert_eq!(cfg.frame_time_after(Side::Left, 33_333), 66_667);
    assert_eq!(cfg.frame_time_after(Side::Right, 16_666), 16_667);
}

/// The renderer's caches (the background for a pose, the ball drawn over it) must not change a
/// single pixel: with the row-span background its frames equal the reference renderer's, which
/// ray-casts everything, for a run of poses, ball positions (on the green, at the cup's edge, in the hole), lighting
/// presets and seeds, frame after frame as the cached state changes under it.
#[test]
fn frames_are_bit_identical_to_the_reference_renderer() {
    use firmware_sim::world::render::reference::ReferenceRenderer;
    let mut compared = 0;
    for (seed, preset) in [
        (3, LightingPreset::Afternoon),
        (17, LightingPreset::Morning),
        (40, LightingPreset::Overcast),
    ] {
        let mut w = world(seed);
        let cup = w.cup_world_mm().unwrap();
        let mut fast = Renderer::new(&w).with_method(BackgroundMethod::RowSpans);
        let mut slow = ReferenceRenderer::new(&w);
        fast.set_lighting(preset.lighting());
        slow.set_lighting(preset.lighting());
        let poses = [
            ([0.0, 0.0], 0.0),
            ([0.0, 0.0], 0.0),
            ([35.0, -20.0], 0.07),
            ([35.0, -20.0], 0.07),
        ];
        let balls = [
            (80.0, 1_600.0),
            (-150.0, 1_800.0),
            (cup[0] + 40.0, cup[1] - 30.0),
            (10.0, 700.0),
        ];
        for (n, ((pos, heading), ball)) in poses.iter().zip(balls).enumerate() {
            w.set_robot_pose(*pos, *heading);
            w.place_ball(ball.0, ball.1).unwrap();
            w.advance_by(33_333);
            for side in Side::BOTH {
                let a = fast.render(&w, side);
                let b = slow.render(&w, side);
                assert!(a == b, "seed {seed} {preset:?} frame {n} {side:?} differs");
                compared += 1;
            }
        }
        // A ball dropping into the hole, and resting in it.
        w.set_robot_pose([0.0, 0.0], 0.0);
        w.place_ball(cup[0], cup[1] - 300.0).unwrap();
        w.roll_ball(900.0, std::f64::consts::FRAC_PI_2);
        for _ in 0..12 {
            w.advance_by(40_000);
            for side in Side::BOTH {
                let a = fast.render(&w, side);
                let b = slow.render(&w, side);
                assert!(
                    a == b,
                    "seed {seed} {preset:?} ball at the cup {side:?} differs"
                );
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 3 * (4 + 12) * 2);
}

/// The ball from 1.3 m to six metres out, on the default and the rough green: the
/// renderer leaves the sub-samples of the ball's white middle untraced, and draws it exactly
/// as the reference renderer's full trace does.
#[test]
fn the_ball_is_drawn_as_the_full_trace_draws_it_near_and_far() {
    use firmware_sim::world::render::reference::ReferenceRenderer;
    for (n, green) in [GreenConfig::default(), GreenConfig::outdoor()]
        .into_iter()
        .enumerate()
    {
        let mut w = World::new(WorldConfig {
            green,
            seed: 5 + n as u64,
            ..WorldConfig::default()
        })
        .unwrap();
        w.set_cup_from_robot(4_000.0, 0.1).unwrap();
        let mut fast = Renderer::new(&w).with_method(BackgroundMethod::RowSpans);
        let mut slow = ReferenceRenderer::new(&w);
        let mut seen = 0;
        for (x, y) in [
            (0.0, 1_300.0),
            (120.0, 1_800.0),
            (-200.0, 2_500.0),
            (300.0, 4_200.0),
            (-100.0, 6_000.0),
        ] {
            w.place_ball(x, y).unwrap();
            w.advance_by(33_333);
            for side in Side::BOTH {
                let a = fast.render(&w, side);
                let b = slow.render(&w, side);
                assert!(a == b, "green {n}, ball at ({x}, {y}) {side:?} differs");
                let ball = w.ball_world_mm().unwrap();
                let (i, j) = fast.project_world(&w, side, ball).unwrap();
                let (i, j) = (i.round() as usize, j.round() as usize);
                assert!(
                    i < a.width as usize && j < a.height as usize,
                    "({x}, {y}) out of view"
                );
                let centre = a.pixels[j * a.width as usize + i];
                assert!(
                    centre > 240,
                    "green {n}, ({x}, {y}) {side:?}: ball centre {centre}"
                );
                seen += 1;
            }
        }
        assert_eq!(seen, 10);
    }
}

/// The green-tile background (the default) against the reference renderer on the same frames:
/// the noise, cup and ball are drawn alike, so the difference is the background's, where the
/// hills' lift and the base grey are interpolated. All but a few pixels in ten thousand agree
/// to a grey level (the few: where a ray grazes the green's edge or the horizon and the two
/// renderers' hits fall on either side of it). The frames are the same whatever the number of
/// threads, and after the tiles are warm from other poses.
#[test]
fn green_tile_frames_match_the_reference_renderer_closely() {
    use firmware_sim::world::render::reference::ReferenceRenderer;
    for (seed, preset) in [
        (3, LightingPreset::Afternoon),
        (17, LightingPreset::Morning),
        (40, LightingPreset::Overcast),
    ] {
        let mut w = world(seed);
        let mut tiled = Renderer::new(&w);
        let mut threaded = Renderer::new(&w).with_threads(3);
        let mut slow = ReferenceRenderer::new(&w);
        assert_eq!(tiled.method(), BackgroundMethod::GreenTiles);
        tiled.set_lighting(preset.lighting());
        threaded.set_lighting(preset.lighting());
        slow.set_lighting(preset.lighting());
        for (n, (pos, heading)) in [
            ([0.0, 0.0], 0.0),
            ([35.0, -20.0], 0.07),
            ([-60.0, 10.0], -0.2),
        ]
        .into_iter()
        .enumerate()
        {
            w.set_robot_pose(pos, heading);
            w.place_ball(80.0 - 40.0 * n as f64, 1_600.0).unwrap();
            w.advance_by(33_333);
            for side in Side::BOTH {
                let a = tiled.render(&w, side);
                assert_eq!(a, threaded.render(&w, side), "threads change the frame");
                let fresh = Renderer::new(&w);
                let mut fresh = fresh;
                fresh.set_lighting(preset.lighting());
                assert_eq!(a, fresh.render(&w, side), "warm tiles change the frame");
                let b = slow.render(&w, side);
                let len = a.pixels.len();
                let (mut within1, mut within8, mut sum, mut worst) = (0usize, 0usize, 0u64, 0u8);
                for (p, q) in a.pixels.iter().zip(&b.pixels) {
                    let d = p.abs_diff(*q);
                    within1 += (d <= 1) as usize;
                    within8 += (d <= 8) as usize;
                    sum += d as u64;
                    worst = worst.max(d);
                }
                let mean = sum as f64 / len as f64;
                let (f1, f8) = (within1 as f64 / len as f64, within8 as f64 / len as f64);
                println!(
                    "seed {seed} {preset:?} pose {n} {side:?}: {:.1} % within 1, {:.2} % within 8, mean {mean:.3}, worst {worst}",
                    100.0 * f1,
                    100.0 * f8
                );
                assert!(f1 > 0.999, "seed {seed} pose {n} {side:?}: {f1}");
                assert!(f8 > 0.9999, "seed {seed} pose {n} {side:?}: {f8}");
                assert!(mean < 0.05, "seed {seed} pose {n} {side:?}: {mean}");
            }
        }
    }
}
