//! Feedback after a miss (seed §9): turn the base by half the angular miss, correct the roll
//! when the ball stopped long or short, and change strategy when it keeps failing one way.
//!
//! The seed's angle rule uses angles seen from the base centre: θ_actual = asin(Closest_X / h)
//! of the closest point on the tracked path, θ_cup = asin(CUP_X / h) of the cup, and
//! θ_rotate = ½ (θ_actual − θ_cup). Half, not all of it, so successive tries converge on the
//! cup instead of bouncing from one side to the other. A ball that passed right of the cup has
//! θ_actual > θ_cup, and the fix is a counter-clockwise (leftward) turn by θ_rotate: the sign of
//! the seed's formula is already the sign of a counter-clockwise base turn.

use crate::tracking::{PuttOutcome, PuttResult};

use super::stroke::Strategy;
use super::MM_PER_IN;

/// Feedback parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FeedbackConfig {
    /// Share of the angular miss turned back (seed: ½).
    pub angle_gain: f64,
    /// Share of the roll error (target − measured roll) added to the next roll.
    pub distance_gain: f64,
    /// Lateral misses smaller than this are left alone: the line was good.
    pub lateral_tolerance_mm: f64,
    /// An approach that stops shorter than this before the cup switches to hit-hard.
    pub approach_short_switch_in: f64,
    /// A hit-hard putt that runs this far past its own target switches to approach.
    pub hit_hard_long_switch_in: f64,
}

impl Default for FeedbackConfig {
    fn default() -> Self {
        FeedbackConfig {
            angle_gain: 0.5,
            distance_gain: 0.5,
            lateral_tolerance_mm: 10.0,
            approach_short_switch_in: 12.0,
            hit_hard_long_switch_in: 24.0,
        }
    }
}

/// What to change before the next try.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Adjustment {
    /// Counter-clockwise base turn (seed θ_rotate).
    pub rotate_rad: f64,
    /// Added to the roll the next stroke asks the putter table for.
    pub roll_correction_in: f64,
    /// The strategy of the next try.
    pub strategy: Strategy,
    /// One line for the operator (and `--speak`).
    pub reason: String,
}

fn angle_from_base(p: [f64; 3]) -> f64 {
    let h = p[0].hypot(p[1]);
    if h > 0.0 {
        (p[0] / h).asin()
    } else {
        0.0
    }
}

/// The adjustment after a putt that was not holed. `cup_mm` is the cup in the base frame the
/// putt was made in; `target_in` the roll that putt asked for and `distance_in` ball-to-cup.
pub fn feedback(
    outcome: &PuttOutcome,
    cup_mm: [f64; 3],
    distance_in: f64,
    target_in: f64,
    strategy: Strategy,
    config: &FeedbackConfig,
) -> Adjustment {
    if outcome.result == PuttResult::Holed {
        return Adjustment {
            rotate_rad: 0.0,
            roll_correction_in: 0.0,
            strategy,
            reason: "holed".into(),
        };
    }
    let mut reasons = Vec::new();
    // seed §9: θ_rotate = 0.5 (θ_actual − θ_cup)
    let rotate_rad = if outcome.lateral_mm.abs() > config.lateral_tolerance_mm {
        let theta_actual = angle_from_base(outcome.closest_mm);
        let theta_cup = angle_from_base(cup_mm);
        let r = config.angle_gain * (theta_actual - theta_cup);
        reasons.push(format!(
            "missed {:.1} in {}, turn {:.2}° {}",
            outcome.lateral_mm.abs() / MM_PER_IN,
            outcome.side(),
            r.abs().to_degrees(),
            if r >= 0.0 { "left" } else { "right" }
        ));
        r
    } else {
        0.0
    };
    let mut next = strategy;
    let mut roll_correction_in = 0.0;
    if let Some(along_mm) = outcome.along_mm {
        let along_in = along_mm / MM_PER_IN;
        let rolled_in = distance_in + along_in;
        let error_in = target_in - rolled_in;
        roll_correction_in = config.distance_gain * error_in;
        if roll_correction_in.abs() >= 0.5 {
            reasons.push(format!(
                "{:.1} in {}, {} {:.1} in",
                along_in.abs(),
                if along_in >= 0.0 { "long" } else { "short" },
                if roll_correction_in > 0.0 {
                    "add"
                } else {
                    "take off"
                },
                roll_correction_in.abs()
            ));
        }
        match strategy {
            Strategy::Approach if along_in < -config.approach_short_switch_in => {
                next = Strategy::HitHard;
                reasons.push("short: hit it hard".into());
            }
            Strategy::HitHard if -error_in > config.hit_hard_long_switch_in => {
                next = Strategy::Approach;
                reasons.push("ran far past: approach".into());
            }
            _ => {}
        }
    } else {
        reasons.push("ball lost from view, keep the roll".into());
    }
    if reasons.is_empty() {
        reasons.push("good line and length, putt again".into());
    }
    Adjustment {
        rotate_rad,
        roll_correction_in,
        strategy: next,
        reason: reasons.join("; "),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn miss(closest: [f64; 3], lateral_mm: f64, along_mm: Option<f64>) -> PuttOutcome {
        PuttOutcome {
            result: PuttResult::Missed,
            closest_mm: closest,
            closest_distance_mm: lateral_mm.abs(),
            rest_mm: None,
            rest_distance_mm: None,
            lateral_mm,
            along_mm,
        }
    }

    #[test]
    fn half_the_angular_miss_is_turned_back() {
        let cup = [63.5, 4000.0, 0.0];
        let closest = [163.5, 4000.0, 0.0];
        let a = feedback(
            &miss(closest, 100.0, Some(0.0)),
            cup,
            150.0,
            150.0,
            Strategy::Approach,
            &FeedbackConfig::default(),
        );
        let theta_actual = (163.5 / 163.5f64.hypot(4000.0)).asin();
        let theta_cup = (63.5 / 63.5f64.hypot(4000.0)).asin();
        assert!((a.rotate_rad - 0.5 * (theta_actual - theta_cup)).abs() < 1e-15);
        // Right miss: turn left (counter-clockwise, positive).
        assert!(a.rotate_rad > 0.0);
        assert_eq!(a.roll_correction_in, 0.0);
        assert!(a.reason.contains("right"), "{}", a.reason);
    }

    #[test]
    fn a_turn_by_the_correction_moves_the_line_toward_the_cup() {
        use crate::strategy::aim::rotate_frame;
        let cup = [63.5, 4000.0, 0.0];
        let closest = [-36.5, 4000.0, 0.0];
        let a = feedback(
            &miss(closest, -100.0, Some(0.0)),
            cup,
            150.0,
            150.0,
            Strategy::Approach,
            &FeedbackConfig::default(),
        );
        // Turning the base turns the ball's line with it: the old miss point, carried with the
        // base, lands half-way back towards the cup.
        let fixed = rotate_frame(closest, -a.rotate_rad);
        assert!((fixed[0] - 13.5).abs() < 1.0, "{fixed:?}");
    }

    #[test]
    fn short_and_long_correct_the_roll() {
        let cup = [63.5, 4000.0, 0.0];
        let cfg = FeedbackConfig::default();
        // Asked for 156 in (approach 150 + 6); stopped 20 in short: rolled 130, 26 too few.
        let a = feedback(
            &miss(cup, 0.0, Some(-20.0 * MM_PER_IN)),
            cup,
            150.0,
            156.0,
            Strategy::Approach,
            &cfg,
        );
        assert!((a.roll_correction_in - 13.0).abs() < 1e-9);
        assert_eq!(a.strategy, Strategy::HitHard);
        assert_eq!(a.rotate_rad, 0.0);
        // Hit hard, asked 174, rolled 150 + 60 = 210: 36 too far, switch to approach.
        let b = feedback(
            &miss(cup, 0.0, Some(60.0 * MM_PER_IN)),
            cup,
            150.0,
            174.0,
            Strategy::HitHard,
            &cfg,
        );
        assert!((b.roll_correction_in + 18.0).abs() < 1e-9);
        assert_eq!(b.strategy, Strategy::Approach);
    }

    #[test]
    fn a_holed_putt_changes_nothing() {
        let out = PuttOutcome {
            result: PuttResult::Holed,
            ..miss([0.0, 1.0, 0.0], 50.0, Some(3.0))
        };
        let a = feedback(
            &out,
            [0.0, 1.0, 0.0],
            1.0,
            1.0,
            Strategy::HitHard,
            &FeedbackConfig::default(),
        );
        assert_eq!((a.rotate_rad, a.roll_correction_in), (0.0, 0.0));
    }
}
