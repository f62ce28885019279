//! How hard the default green is: a simple closed loop on ground truth (the seed's aim, stroke
//! equation and half-difference feedback, with perception and base errors added by hand) over
//! many holes at 120–220 in. Prints first-try / within-two / within-three rates to compare with
//! the seed's 54 % / 76 % / 92 %.
//!
//! ```sh
//! cargo run --release -p firmware-sim --example green_closed_loop
//! ```
//!
//! Set `ARNIE_GREEN_AMPLITUDE_MM`, `ARNIE_GREEN_TILT` or `ARNIE_GREEN_SIZE_MM` to try another
//! green. What the real session makes of the same green is checked by the host's
//! `session::tests::seed_rates_on_the_default_green`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use firmware::hal::ArmHardware;
use firmware_sim::world::putter::PutterConfig;
use firmware_sim::world::scripted::{play_step, putt_stroke};
use firmware_sim::world::{World, WorldConfig};
use protocol::golf::MM_PER_IN;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn seed_pitch(d_in: f64) -> i32 {
    (21.865 + 0.116 * d_in + 0.001 * d_in * d_in)
        .round()
        .clamp(20.0, 280.0) as i32
}

/// Aim angle (seed §7): rotate so the putter line, 2.5 in right of the forearm, meets the cup.
fn aim(cup: [f64; 3], offset_mm: f64) -> f64 {
    let h = cup[0].hypot(cup[1]);
    let theta1 = (cup[0] / h).asin();
    let theta2 = (offset_mm / h).asin();
    // Counter-clockwise positive: a cup to the right (+X) needs a negative (clockwise) turn.
    -(theta1 - theta2)
}

fn main() {
    let holes = 300;
    let mut made = [0u32; 3];
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let n = Normal::new(0.0, 1.0).unwrap();
    // Stereo and base errors of the real loop, applied by hand here.
    let angle_sigma = 0.25f64.to_radians();
    let range_sigma = 0.01;
    let turn_scale_sigma = 0.01;
    let turn_settle_sigma = 0.15f64.to_radians();
    for hole in 0..holes {
        let mut cfg = WorldConfig {
            seed: 1_000 + hole,
            ..WorldConfig::default()
        };
        let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
        if let Some(a) = env("ARNIE_GREEN_AMPLITUDE_MM") {
            cfg.green.amplitude_mm = a;
        }
        if let Some(t) = env("ARNIE_GREEN_TILT") {
            cfg.green.tilt = t;
        }
        if let Some(s) = env("ARNIE_GREEN_SIZE_MM") {
            cfg.green.hill_size_mm = s;
        }
        let mut world = World::new(cfg).unwrap();
        world.set_drivers_enabled(true);
        let putter: PutterConfig = world.config().putter;
        let d_in = rng.gen_range(120.0..220.0);
        let bearing = rng.gen_range(-0.3..0.3);
        world.set_cup_from_robot(d_in * MM_PER_IN, bearing).unwrap();
        let cup_w = world.cup_world_mm().unwrap();
        let mut correction = 0.0;
        let mut extra_in = 12.0;
        for attempt in 0..3 {
            world.set_robot_pose([0.0, 0.0], 0.0);
            let cup = world.cup_robot_mm().unwrap();
            let seen = [
                cup[0] * (1.0 + range_sigma * n.sample(&mut rng)),
                cup[1] * (1.0 + range_sigma * n.sample(&mut rng)),
                0.0,
            ];
            let want = aim(seen, putter.offset_mm) + angle_sigma * n.sample(&mut rng) + correction;
            // The robot turns from its start heading each try (the ball is replaced there).
            let heading = want * (1.0 + turn_scale_sigma * n.sample(&mut rng))
                + turn_settle_sigma * n.sample(&mut rng);
            world.set_robot_pose([0.0, 0.0], heading);
            world.place_ball_at_address();
            let dist_in = seen[0].hypot(seen[1]) / MM_PER_IN + extra_in;
            putt_stroke(&mut world, 252, seed_pitch(dist_in)).unwrap();
            let truth = world.run_until_ball_settles(40.0).unwrap().clone();
            let p = seed_pitch(dist_in);
            play_step(&mut world, 96, [0, 0, 0, p, p, 0]).unwrap();
            if truth.dropped {
                for m in made.iter_mut().skip(attempt) {
                    *m += 1;
                }
                break;
            }
            // Feedback: half the angle between the closest approach and the cup (seed §9),
            // and half the length error.
            let (_, closest) = truth.closest_to([cup_w[0], cup_w[1]]).unwrap();
            // Angles from the start heading, as the session measures them.
            world.set_robot_pose([0.0, 0.0], 0.0);
            let c0 = world.world_to_robot(closest.pos_mm);
            let th_actual = (c0[0] / c0[0].hypot(c0[1])).asin();
            let th_cup = (cup[0] / cup[0].hypot(cup[1])).asin();
            correction += 0.5 * (th_actual - th_cup);
            if let Some(rest) = truth.rest_mm {
                let r = world.world_to_robot(rest);
                let past_in = (r[0].hypot(r[1]) - cup[0].hypot(cup[1])) / MM_PER_IN;
                extra_in -= 0.5 * (past_in - 12.0);
            }
        }
    }
    let pct = |k: u32| 100.0 * k as f64 / holes as f64;
    println!(
        "default green, {holes} holes 120–220 in: first {:.0} %, within two {:.0} %, within three {:.0} %",
        pct(made[0]),
        pct(made[1]),
        pct(made[2])
    );
}
