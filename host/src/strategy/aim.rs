//! Turning the base so the putter line passes through the cup (seed §7, Figure 6).
//!
//! The putter sits 2.5 in to the right of the forearm and swings parallel to it, so the ball
//! rolls along a line offset 2.5 in right of the arm's line through the base centre. With the cup
//! at (X, Y) in the base frame the seed computes h = √(X² + Y²), θ1 = asin(X/h) and
//! θ2 = asin(2.5 in / h), and turns by θ3 = θ1 + θ2. Here every angle is a counter-clockwise
//! base turn: θ1 = −asin(X/h) swings the arm onto the cup, θ2 = +asin(2.5 in / h) swings a little
//! further so the putter (right of the arm) comes onto it, θ3 = θ1 + θ2.
//!
//! Proof that it is exact: turning the base counter-clockwise by α moves a fixed point to
//! X' = X cos α + Y sin α in the new base frame. With X = h sin φ, Y = h cos φ (φ = asin(X/h),
//! valid for a cup ahead, Y > 0): X' = h sin(φ + α). With α = θ3 = asin(2.5 in / h) − φ this is
//! X' = 2.5 in exactly: the cup lies on the putter line.

use thiserror::Error;

/// The putter's offset to the right of the forearm: 2.5 in.
pub const PUTTER_OFFSET_MM: f64 = 2.5 * super::MM_PER_IN;

/// Why the base cannot be aimed at a cup.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum AimError {
    #[error("the cup position is not finite")]
    NonFinite,
    #[error("the cup is behind the robot (Y = {y_mm:.0} mm); turn the robot to face it first")]
    Behind { y_mm: f64 },
    #[error(
        "the cup is {h_mm:.0} mm from the base centre, within the putter offset {offset_mm:.1} mm"
    )]
    TooClose { h_mm: f64, offset_mm: f64 },
}

/// The seed's aiming angles for one cup position (radians, counter-clockwise base turns).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Aim {
    /// Horizontal distance of the cup from the base centre (seed: h).
    pub h_mm: f64,
    /// Turn that points the arm at the cup (seed θ1, sign for a counter-clockwise turn).
    pub theta1_rad: f64,
    /// Further turn that brings the putter line onto the cup (seed θ2).
    pub theta2_rad: f64,
    /// The whole turn (seed θ3 = θ1 + θ2).
    pub theta3_rad: f64,
}

/// Aim at the cup (seed §7): the counter-clockwise base turn that puts a putter line offset
/// `offset_mm` to the right of the arm through the cup at `cup_mm` (base frame).
pub fn aim(cup_mm: [f64; 3], offset_mm: f64) -> Result<Aim, AimError> {
    let [x, y, _] = cup_mm;
    if !x.is_finite() || !y.is_finite() || !offset_mm.is_finite() {
        return Err(AimError::NonFinite);
    }
    if y <= 0.0 {
        return Err(AimError::Behind { y_mm: y });
    }
    let h = x.hypot(y); // seed: h = SQRT(X² + Y²)
    if h <= offset_mm.abs() {
        return Err(AimError::TooClose { h_mm: h, offset_mm });
    }
    let theta1 = -(x / h).asin(); // seed: θ1 = asin(X/h), as a counter-clockwise turn
    let theta2 = (offset_mm / h).asin(); // seed: θ2 = asin(2.5/h)
    Ok(Aim {
        h_mm: h,
        theta1_rad: theta1,
        theta2_rad: theta2,
        theta3_rad: theta1 + theta2, // seed: θ3 = θ1 + θ2
    })
}

/// Where a point fixed on the green appears in the base frame after the base turns
/// counter-clockwise by `turn_rad` about its centre.
pub fn rotate_frame(p_mm: [f64; 3], turn_rad: f64) -> [f64; 3] {
    let (s, c) = turn_rad.sin_cos();
    [
        p_mm[0] * c + p_mm[1] * s,
        -p_mm[0] * s + p_mm[1] * c,
        p_mm[2],
    ]
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_cup_straight_ahead_needs_only_the_offset_turn() {
        let a = aim([0.0, 4000.0, 0.0], PUTTER_OFFSET_MM).unwrap();
        assert_eq!(a.theta1_rad, 0.0);
        assert!((a.theta2_rad - (63.5f64 / 4000.0).asin()).abs() < 1e-15);
        // A positive (counter-clockwise) turn: the putter, right of the arm, swings left.
        assert!(a.theta3_rad > 0.0);
    }

    #[test]
    fn a_cup_on_the_putter_line_needs_no_turn() {
        let a = aim([PUTTER_OFFSET_MM, 3000.0, 0.0], PUTTER_OFFSET_MM).unwrap();
        assert!(a.theta3_rad.abs() < 1e-15, "{}", a.theta3_rad);
        let after = rotate_frame([PUTTER_OFFSET_MM, 3000.0, 0.0], a.theta3_rad);
        assert!((after[0] - PUTTER_OFFSET_MM).abs() < 1e-9);
    }

    #[test]
    fn bad_cups_are_refused() {
        assert_eq!(
            aim([f64::NAN, 1.0, 0.0], PUTTER_OFFSET_MM),
            Err(AimError::NonFinite)
        );
        assert!(matches!(
            aim([10.0, -100.0, 0.0], PUTTER_OFFSET_MM),
            Err(AimError::Behind { .. })
        ));
        assert!(matches!(
            aim([10.0, 50.0, 0.0], PUTTER_OFFSET_MM),
            Err(AimError::TooClose { .. })
        ));
    }

    proptest! {
        /// After turning by θ3 the cup lies exactly on the putter line, ahead of the robot.
        #[test]
        fn the_cup_ends_on_the_putter_line(x in -3000.0f64..3000.0, y in 200.0f64..8000.0) {
            let cup = [x, y, -5.0];
            let a = aim(cup, PUTTER_OFFSET_MM).unwrap();
            let after = rotate_frame(cup, a.theta3_rad);
            prop_assert!((after[0] - PUTTER_OFFSET_MM).abs() < 1e-9);
            prop_assert!(after[1] > 0.0);
            // The turn preserves distance from the base centre.
            prop_assert!((after[0].hypot(after[1]) - a.h_mm).abs() < 1e-9);
            // And a second aim from there asks for no further turn.
            let again = aim(after, PUTTER_OFFSET_MM).unwrap();
            prop_assert!(again.theta3_rad.abs() < 1e-12);
        }
    }
}
