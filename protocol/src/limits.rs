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
//! backswing P is outside [`BACKSWING_MIN_STEPS`]..=[`BACKSWING_MAX_STEPS`].

/// Shortest backswing that still makes a stroke, in wrist-pitch steps.
pub const BACKSWING_MIN_STEPS: i32 = 20;
/// Longest backswing before the club would hit the robot's base, in wrist-pitch steps.
pub const BACKSWING_MAX_STEPS: i32 = 280;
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
}
