//! The putter on the flat green: the seed's speed-252 calibration holds in the simulated world.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use firmware::hal::ArmHardware;
use firmware_sim::world::scripted::putt_stroke;
use firmware_sim::world::{World, WorldConfig};
use protocol::golf::MM_PER_IN;

/// Seed §2: Pitch = 21.865 + 0.116·D + 0.001·D², D in inches, at speed 252.
fn seed_pitch(distance_in: f64) -> f64 {
    21.865 + 0.116 * distance_in + 0.001 * distance_in * distance_in
}

/// Putt with the seed's stroke at `speed` and `pitch`; the rest distance from the base centre,
/// inches.
fn putt_distance_in(world: &mut World, speed: u8, pitch: i32) -> f64 {
    world.remove_cup();
    world.place_ball_at_address();
    putt_stroke(world, speed, pitch).unwrap();
    // Bring the club back to address for the next putt.
    let truth = world.run_until_ball_settles(30.0).unwrap().clone();
    firmware_sim::world::scripted::play_step(world, 96, [0, 0, 0, pitch, pitch, 0]).unwrap();
    let rest = truth.rest_mm.expect("the ball stops on a flat green");
    rest[0].hypot(rest[1]) / MM_PER_IN
}

#[test]
fn speed_252_equation_lands_within_5pct() {
    let mut world = World::new(WorldConfig::flat_ideal(3)).unwrap();
    world.set_drivers_enabled(true);
    let mut worst: f64 = 0.0;
    let mut d = 50.0;
    while d <= 339.0 {
        let pitch = seed_pitch(d).round() as i32;
        let got = putt_distance_in(&mut world, 252, pitch);
        let err = (got - d) / d;
        eprintln!(
            "D {d:6.1} in  pitch {pitch:3}  landed {got:6.1} in  ({:+.2} %)",
            err * 100.0
        );
        worst = worst.max(err.abs());
        d += 17.0;
    }
    let got = putt_distance_in(&mut world, 252, seed_pitch(339.0).round() as i32);
    worst = worst.max(((got - 339.0) / 339.0).abs());
    assert!(worst < 0.05, "worst error {:.2} %", worst * 100.0);
}
