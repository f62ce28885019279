//! Soft limits and bounds both the host and the firmware enforce, defined once here.
//!
//! Arm positions are motor steps relative to the home position found by `Home`, in Step order
//! (base, shoulder, elbow, left wrist, right wrist, gripper). The wrist is differential: its
//! pitch is `(lw + rw) / 2` and its roll `(lw - rw) / 2`, so a Step with `lw = rw = P` pitches
//! the putter by P steps without rolling it.
//!
//! The wrist's home is the putter-set pitch (putter shaft square to the green, face square to
//! the line), so "relative to the putter-set position" means relative to home. A backswing
//! `Step(96, 0,0,0, P, P)` takes pitch to +P and the swing `Step(S, 0,0,0, -2P, -2P)` to −P;
//! beyond ±[`WRIST_PITCH_LIMIT_STEPS`] the club strikes the base, so the firmware refuses any
//! Step whose end point leaves that range. The host additionally refuses a planned stroke whose
//! backswing P is outside [`BACKSWING_MIN_STEPS`]..=[`BACKSWING_MAX_STEPS`], or whose swing is
//! no faster than the backswing (speed code below [`MIN_SWING_SPEED`]), and checks a whole stroke
//! ([`check_stroke`]) before its first Step is sent: a stroke refused half way leaves the putter
//! raised.

/// Shortest backswing that still makes a stroke, in wrist-pitch steps.
pub const BACKSWING_MIN_STEPS: i32 = 20;
/// Longest backswing before the club would hit the robot's base, in wrist-pitch steps.
pub const BACKSWING_MAX_STEPS: i32 = 280;
/// The seed's backswing speed code (≈ 280 steps/s).
pub const BACKSWING_SPEED: u8 = 96;
/// Slowest swing speed code: a swing no faster than the backswing is not a stroke (the ball
/// barely leaves the putter), so tables and strokes with slower swings are refused.
pub const MIN_SWING_SPEED: u8 = BACKSWING_SPEED + 1;
/// The wrist pitch may never leave `-LIMIT..=LIMIT` steps from the putter-set pitch.
pub const WRIST_PITCH_LIMIT_STEPS: i32 = BACKSWING_MAX_STEPS;
/// The wrist roll may never leave `-LIMIT..=LIMIT` steps.
pub const WRIST_ROLL_LIMIT_STEPS: i32 = 400;

/// Per-joint soft limits for base, shoulder, elbow and gripper, `(min, max)` steps from home.
/// The wrist motors are limited through pitch and roll instead (entries 3 and 4 are unused).
pub const JOINT_LIMITS_STEPS: [(i32, i32); 6] = [
    (-4000, 4000),
    (-3000, 3000),
    (-3000, 3000),
    (0, 0),
    (0, 0),
    (-500, 500),
];

/// Largest |steps| on one axis in a single Step command.
pub const MAX_STEPS_PER_COMMAND: i32 = 8000;

/// Fastest the base may translate, mm/s (2 m/s).
pub const MAX_TRANSLATE_MM_S: u16 = 2000;
/// Fastest the base may turn in place, mrad/s.
pub const MAX_ROTATE_MRAD_S: u16 = 3000;
/// Depth of each controller's motion queue; the host keeps at most this many motions
/// outstanding (acknowledged but not Done).
pub const MOTION_QUEUE_DEPTH: usize = 8;

/// Why a target position or stroke is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LimitError {
    #[error("axis {axis} would reach {target} steps, outside {min}..={max}")]
    Joint {
        axis: usize,
        target: i64,
        min: i32,
        max: i32,
    },
    #[error("wrist pitch would reach {pitch} steps, outside ±{limit} of the putter-set pitch")]
    WristPitch { pitch: i64, limit: i32 },
    #[error("wrist roll would reach {roll} steps, outside ±{limit}")]
    WristRoll { roll: i64, limit: i32 },
    #[error("axis {axis} moves {steps} steps in one command, more than {max}")]
    TooLarge { axis: usize, steps: i32, max: i32 },
    #[error("backswing of {p} steps is outside {min}..={max}")]
    Backswing { p: i32, min: i32, max: i32 },
    #[error("speed code 0 is not a speed")]
    ZeroSpeed,
    #[error("swing speed code {speed} is no faster than the backswing: a swing needs {min}..=255")]
    SwingSpeed { speed: u8, min: u8 },
}

/// Wrist pitch of a position, in steps (doubled, to stay exact: `lw + rw`).
pub const fn wrist_pitch_x2(pos: &[i32; 6]) -> i64 {
    pos[3] as i64 + pos[4] as i64
}

/// Wrist roll of a position, doubled (`lw - rw`).
pub const fn wrist_roll_x2(pos: &[i32; 6]) -> i64 {
    pos[3] as i64 - pos[4] as i64
}

/// Check a Step's relative move from `current` and return the target position, or why it is
/// refused. Both the firmware (before anything moves) and the host (before sending) call this.
pub fn check_step(current: &[i32; 6], delta: &[i32; 6]) -> Result<[i32; 6], LimitError> {
    let mut target = [0i32; 6];
    for axis in 0..6 {
        if delta[axis].unsigned_abs() > MAX_STEPS_PER_COMMAND as u32 {
            return Err(LimitError::TooLarge {
                axis,
                steps: delta[axis],
                max: MAX_STEPS_PER_COMMAND,
            });
        }
        let t = current[axis] as i64 + delta[axis] as i64;
        let (min, max) = JOINT_LIMITS_STEPS[axis];
        let wrist = axis == 3 || axis == 4;
        if !wrist && (t < min as i64 || t > max as i64) {
            return Err(LimitError::Joint {
                axis,
                target: t,
                min,
                max,
            });
        }
        // Wrist motors alone are bounded by pitch and roll below; |t| ≤ pitch + roll limits.
        target[axis] = t.clamp(i32::MIN as i64, i32::MAX as i64) as i32;
    }
    let pitch2 = wrist_pitch_x2(&target);
    if pitch2.abs() > 2 * WRIST_PITCH_LIMIT_STEPS as i64 {
        return Err(LimitError::WristPitch {
            pitch: pitch2 / 2,
            limit: WRIST_PITCH_LIMIT_STEPS,
        });
    }
    let roll2 = wrist_roll_x2(&target);
    if roll2.abs() > 2 * WRIST_ROLL_LIMIT_STEPS as i64 {
        return Err(LimitError::WristRoll {
            roll: roll2 / 2,
            limit: WRIST_ROLL_LIMIT_STEPS,
        });
    }
    Ok(target)
}

/// Check a planned stroke's backswing P (host side).
pub fn check_backswing(p: i32) -> Result<(), LimitError> {
    if (BACKSWING_MIN_STEPS..=BACKSWING_MAX_STEPS).contains(&p) {
        Ok(())
    } else {
        Err(LimitError::Backswing {
            p,
            min: BACKSWING_MIN_STEPS,
            max: BACKSWING_MAX_STEPS,
        })
    }
}

/// Check a swing speed code (host side): at least [`MIN_SWING_SPEED`].
pub fn check_swing_speed(speed: u8) -> Result<(), LimitError> {
    if speed >= MIN_SWING_SPEED {
        Ok(())
    } else {
        Err(LimitError::SwingSpeed {
            speed,
            min: MIN_SWING_SPEED,
        })
    }
}

/// The two Steps of a putting stroke from `from` (seed §7): the backswing
/// `Step(backswing_speed, 0,0,0, P, P)` and the swing `Step(swing_speed, 0,0,0, −2P, −2P)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StrokeSteps {
    pub backswing: [i32; 6],
    /// Position at the top of the backswing.
    pub top: [i32; 6],
    pub swing: [i32; 6],
    /// Position after the follow-through.
    pub end: [i32; 6],
}

/// Check a whole stroke before anything moves: the backswing P, both speed codes, and both
/// Steps' end points from `from`. Every argument is checked, so either the whole stroke can run
/// or none of it is sent.
pub fn check_stroke(
    from: &[i32; 6],
    backswing_speed: u8,
    p: i32,
    swing_speed: u8,
) -> Result<StrokeSteps, LimitError> {
    check_backswing(p)?;
    if backswing_speed == 0 {
        return Err(LimitError::ZeroSpeed);
    }
    check_swing_speed(swing_speed)?;
    let backswing = [0, 0, 0, p, p, 0];
    let swing = [0, 0, 0, -2 * p, -2 * p, 0];
    let top = check_step(from, &backswing)?;
    let end = check_step(&top, &swing)?;
    Ok(StrokeSteps {
        backswing,
        top,
        swing,
        end,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn putting_motion_is_inside_limits_and_overswing_is_not() {
        let home = [0; 6];
        let back = check_step(&home, &[0, 0, 0, 60, 60, 0]).unwrap();
        let through = check_step(&back, &[0, 0, 0, -120, -120, 0]).unwrap();
        assert_eq!(wrist_pitch_x2(&through), -120);
        assert!(check_step(&home, &[0, 0, 0, 280, 280, 0]).is_ok());
        assert!(matches!(
            check_step(&home, &[0, 0, 0, 281, 281, 0]),
            Err(LimitError::WristPitch { .. })
        ));
        // Pitch at its end, roll keeps it legal only if the sum stays in range.
        assert!(check_step(&home, &[0, 0, 0, 300, 260, 0]).is_ok());
        assert!(check_step(&home, &[0, 0, 0, 300, 270, 0]).is_err());
        assert!(matches!(
            check_step(&home, &[0, 0, 0, 500, -500, 0]),
            Err(LimitError::WristRoll { .. })
        ));
        assert!(matches!(
            check_step(&home, &[5000, 0, 0, 0, 0, 0]),
            Err(LimitError::Joint { axis: 0, .. })
        ));
        assert!(matches!(
            check_step(&home, &[0, 0, 0, 0, 0, i32::MIN]),
            Err(LimitError::TooLarge { axis: 5, .. })
        ));
    }

    #[test]
    fn backswing_range() {
        assert!(check_backswing(20).is_ok());
        assert!(check_backswing(280).is_ok());
        assert!(check_backswing(19).is_err());
        assert!(check_backswing(281).is_err());
    }

    #[test]
    fn a_stroke_is_checked_whole() {
        let home = [0; 6];
        let s = check_stroke(&home, 96, 60, 252).unwrap();
        assert_eq!(s.top, [0, 0, 0, 60, 60, 0]);
        assert_eq!(s.end, [0, 0, 0, -60, -60, 0]);
        assert_eq!(
            check_stroke(&home, 96, 60, 0),
            Err(LimitError::SwingSpeed { speed: 0, min: 97 })
        );
        assert!(check_stroke(&home, 96, 60, 96).is_err());
        assert!(check_stroke(&home, 96, 60, 97).is_ok());
        assert_eq!(check_stroke(&home, 0, 60, 252), Err(LimitError::ZeroSpeed));
        assert!(matches!(
            check_stroke(&home, 96, 19, 252),
            Err(LimitError::Backswing { p: 19, .. })
        ));
        // Legal P, but from a raised putter the backswing passes the limit.
        assert!(matches!(
            check_stroke(&[0, 0, 0, 100, 100, 0], 96, 200, 252),
            Err(LimitError::WristPitch { .. })
        ));
        // The backswing is legal but the follow-through from there is not.
        assert!(matches!(
            check_stroke(&[0, 0, 0, -100, -100, 0], 96, 200, 252),
            Err(LimitError::WristPitch { .. })
        ));
    }
}
