//! The putter's response on the flat, noise-free green, for tuning the putter model: pitch →
//! wrist rate at impact at speed 252 (`PITCH p rate_steps_s`), and launch speed → rest distance
//! from the base (`LAUNCH v_mm_s rest_mm`). The seed's speed-252 equation is held to 5 % by
//! `tests/world_putting.rs`.
//!
//! ```sh
//! cargo run --release -p firmware-sim --example putter_tuning
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)]

use firmware::hal::ArmHardware;
use firmware_sim::world::scripted::putt_stroke;
use firmware_sim::world::{World, WorldConfig};

fn main() {
    let mut world = World::new(WorldConfig::flat_ideal(3)).unwrap();
    world.set_drivers_enabled(true);
    for pitch in (22..=280).step_by(6) {
        world.remove_cup();
        world.place_ball_at_address();
        putt_stroke(&mut world, 252, pitch).unwrap();
        let s = world.putt().map(|p| p.strike);
        world.run_until_ball_settles(60.0);
        firmware_sim::world::scripted::play_step(&mut world, 96, [0, 0, 0, pitch, pitch, 0])
            .unwrap();
        if let Some(s) = s {
            println!("PITCH {pitch} {:.3}", s.wrist_rate_steps_s);
        }
    }
    for v in (200..=6000).step_by(100) {
        world.place_ball(63.5, 300.0).unwrap();
        world.launch_ball(v as f64, std::f64::consts::FRAC_PI_2);
        let t = world.run_until_ball_settles(60.0).unwrap();
        let r = t.rest_mm.unwrap();
        println!("LAUNCH {v} {:.3}", r[0].hypot(r[1]));
    }
}
