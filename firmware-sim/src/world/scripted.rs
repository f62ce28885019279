//! A scripted arm: plays Step moves into the world on exactly the step schedule the firmware's
//! motion contract (`protocol::motion`) prescribes, without the link or the controller.
//!
//! Physics-only studies — tuning the putter, calibration sweeps, Monte Carlo of the green — use
//! it where running the full firmware would only add time; the schedule is the same one the arm
//! controller emits, so the putter sees the same wrist timing.

use protocol::motion::Profile;

use super::World;
use firmware::hal::{ArmHardware, Axis, Direction};

/// A Step that cannot be played.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("speed code 0 is not a speed")]
pub struct BadSpeed;

/// Play one Step move (`speed` code, relative steps per axis in [`Axis`] order) starting now;
/// returns when the move has finished, with the world's clock at the move's end.
pub fn play_step(world: &mut World, speed: u8, steps: [i32; 6]) -> Result<(), BadSpeed> {
    let n = steps.iter().map(|s| s.unsigned_abs()).max().unwrap_or(0);
    let profile = Profile::for_step(speed, n).ok_or(BadSpeed)?;
    let t0 = world.now_us();
    let mut emitted = [0u32; 6];
    for k in 1..=n {
        let t = t0 + (profile.time_of_step(k) * 1e6).round() as u64;
        world.advance_to(t);
        for axis in Axis::ALL {
            let i = axis.index();
            let total = steps[i].unsigned_abs();
            // Slaved axes: floor(|n_i| · k / N) steps by the dominant axis's k-th step.
            let due = (total as u64 * k as u64 / n as u64) as u32;
            let dir = if steps[i] >= 0 {
                Direction::Forward
            } else {
                Direction::Reverse
            };
            while emitted[i] < due {
                world.step(axis, dir);
                emitted[i] += 1;
            }
        }
    }
    world.advance_to(t0 + (profile.duration_s() * 1e6).round() as u64);
    Ok(())
}

/// The seed's stroke (§7): backswing `Step(96, 0,0,0, P, P)`, hold one second, swing
/// `Step(speed, 0,0,0, −2P, −2P)`.
pub fn putt_stroke(world: &mut World, speed: u8, pitch_steps: i32) -> Result<(), BadSpeed> {
    play_step(world, 96, [0, 0, 0, pitch_steps, pitch_steps, 0])?;
    let t = world.now_us();
    world.advance_to(t + 1_000_000);
    play_step(
        world,
        speed,
        [0, 0, 0, -2 * pitch_steps, -2 * pitch_steps, 0],
    )
}
