//! Stroke planning: from the distance to the cup and the strategy, the swing speed and the
//! backswing pitch (seed §7, §9).
//!
//! "Approach" aims to stop the ball just past the cup (within a foot); "hit it hard" aims about
//! 24 in past it, which takes the small breaks out of the green at the price of a longer next
//! putt. Long putts start with approach, short ones with hit-hard; the threshold is configurable.
//! The backswing pitch P must stay in [20, 280] motor steps: further drives the club into the
//! base, so a plan outside is refused rather than clamped.

use thiserror::Error;

use super::putter_table::PutterTable;

/// How hard to putt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Strategy {
    /// Stop the ball just past the cup.
    Approach,
    /// Roll it about 24 in past the cup.
    HitHard,
}

impl Strategy {
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Approach => "approach",
            Strategy::HitHard => "hit-hard",
        }
    }
}

/// Stroke-planning parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StrokeConfig {
    /// Putts shorter than this start with hit-hard, the others with approach.
    pub hit_hard_below_in: f64,
    /// How far past the cup hit-hard aims (seed: about 24 in).
    pub hit_hard_past_in: f64,
    /// How far past the cup approach aims: a foot, so that the ball reaches the hole slowly
    /// and a miss leaves it within a tap-in.
    pub approach_past_in: f64,
    /// The backswing pitch the arm may take, in wrist steps (seed: 20–280).
    pub min_pitch_steps: i32,
    pub max_pitch_steps: i32,
    /// The speed tried first; `None` = the fastest speed in the table.
    pub preferred_speed: Option<u8>,
}

impl Default for StrokeConfig {
    fn default() -> Self {
        StrokeConfig {
            hit_hard_below_in: 160.0,
            hit_hard_past_in: 24.0,
            approach_past_in: 12.0,
            min_pitch_steps: 20,
            max_pitch_steps: 280,
            preferred_speed: None,
        }
    }
}

impl StrokeConfig {
    /// The strategy a hole starts with (seed §9: from the distance).
    pub fn initial_strategy(&self, distance_in: f64) -> Strategy {
        if distance_in < self.hit_hard_below_in {
            Strategy::HitHard
        } else {
            Strategy::Approach
        }
    }

    pub fn past_in(&self, s: Strategy) -> f64 {
        match s {
            Strategy::Approach => self.approach_past_in,
            Strategy::HitHard => self.hit_hard_past_in,
        }
    }
}

/// A planned stroke.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StrokePlan {
    pub strategy: Strategy,
    /// Distance to the cup (the seed's D: from the base centre, as the table is calibrated).
    pub distance_in: f64,
    /// The roll the table was asked for: distance, plus the strategy's overshoot, plus the
    /// correction learnt from earlier tries.
    pub target_in: f64,
    /// Swing speed code.
    pub speed: u8,
    /// Backswing pitch in wrist steps (LW = RW = P on the backswing, −2P on the swing).
    pub pitch_steps: i32,
}

/// Why no stroke could be planned. Nothing is swung.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum StrokeError {
    #[error("distance {0} in is not a usable putt distance")]
    BadDistance(f64),
    #[error("no speed in the putter table covers a {target_in:.1} in roll")]
    OutOfTable { target_in: f64 },
    #[error(
        "a {target_in:.1} in roll needs pitch {pitch_steps} steps at speed {speed}, outside the \
         arm's safe backswing {min}..={max}"
    )]
    PitchOutOfRange {
        target_in: f64,
        speed: u8,
        pitch_steps: i32,
        min: i32,
        max: i32,
    },
}

/// Plan a stroke for a putt of `distance_in` with `strategy`, adding `correction_in` to the roll
/// (what feedback learnt about this green). Tries the preferred speed first, then the others
/// from fastest down, and refuses when none gives a pitch in the safe range.
pub fn plan_stroke(
    distance_in: f64,
    strategy: Strategy,
    correction_in: f64,
    table: &PutterTable,
    config: &StrokeConfig,
) -> Result<StrokePlan, StrokeError> {
    if !distance_in.is_finite() || distance_in <= 0.0 || !correction_in.is_finite() {
        return Err(StrokeError::BadDistance(distance_in));
    }
    let target_in = (distance_in + config.past_in(strategy) + correction_in).max(0.0);
    let mut order: Vec<_> = table.speeds.iter().collect();
    order.sort_by_key(|c| std::cmp::Reverse(c.speed));
    if let Some(p) = config.preferred_speed {
        order.sort_by_key(|c| c.speed != p);
    }
    let mut first_refusal = None;
    for curve in order {
        if !curve.covers(target_in) {
            continue;
        }
        let pitch = curve.pitch_steps(target_in).round();
        let pitch_steps = pitch as i32;
        if pitch_steps < config.min_pitch_steps || pitch_steps > config.max_pitch_steps {
            first_refusal.get_or_insert(StrokeError::PitchOutOfRange {
                target_in,
                speed: curve.speed,
                pitch_steps,
                min: config.min_pitch_steps,
                max: config.max_pitch_steps,
            });
            continue;
        }
        return Ok(StrokePlan {
            strategy,
            distance_in,
            target_in,
            speed: curve.speed,
            pitch_steps,
        });
    }
    Err(first_refusal.unwrap_or(StrokeError::OutOfTable { target_in }))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::strategy::putter_table::SpeedCurve;

    #[test]
    fn long_putts_approach_short_ones_hit_hard() {
        let c = StrokeConfig::default();
        assert_eq!(c.initial_strategy(200.0), Strategy::Approach);
        assert_eq!(c.initial_strategy(130.0), Strategy::HitHard);
        let c = StrokeConfig {
            hit_hard_below_in: 250.0,
            ..c
        };
        assert_eq!(c.initial_strategy(200.0), Strategy::HitHard);
    }

    #[test]
    fn pitch_follows_the_seed_equation() {
        let t = PutterTable::shipped();
        let c = StrokeConfig::default();
        let p = plan_stroke(150.0, Strategy::HitHard, 0.0, &t, &c).unwrap();
        let d: f64 = 174.0;
        assert_eq!(p.target_in, d);
        assert_eq!(p.speed, 252);
        assert_eq!(
            p.pitch_steps,
            (21.865 + 0.116 * d + 0.001 * d * d).round() as i32
        );
        let a = plan_stroke(150.0, Strategy::Approach, -10.0, &t, &c).unwrap();
        assert_eq!(a.target_in, 152.0);
        assert!(a.pitch_steps < p.pitch_steps);
    }

    #[test]
    fn out_of_range_pitch_is_refused_not_clamped() {
        let t = PutterTable::shipped();
        let c = StrokeConfig {
            max_pitch_steps: 100,
            ..StrokeConfig::default()
        };
        let e = plan_stroke(300.0, Strategy::Approach, 0.0, &t, &c).unwrap_err();
        assert!(matches!(
            e,
            StrokeError::PitchOutOfRange {
                speed: 252,
                max: 100,
                ..
            }
        ));
        // Past the table's range (339 in).
        let e = plan_stroke(330.0, Strategy::HitHard, 0.0, &t, &StrokeConfig::default());
        assert!(matches!(e, Err(StrokeError::OutOfTable { .. })));
        assert!(matches!(
            plan_stroke(
                f64::NAN,
                Strategy::HitHard,
                0.0,
                &t,
                &StrokeConfig::default()
            ),
            Err(StrokeError::BadDistance(_))
        ));
    }

    #[test]
    fn falls_back_to_another_speed_when_the_preferred_one_cannot() {
        let slow = SpeedCurve {
            speed: 247,
            c0_steps: 40.0,
            c1_steps_per_in: 0.5,
            c2_steps_per_in2: 0.0,
            min_distance_in: 0.0,
            max_distance_in: 600.0,
        };
        let mut t = PutterTable::shipped();
        t.speeds.push(slow);
        let c = StrokeConfig {
            preferred_speed: Some(247),
            ..StrokeConfig::default()
        };
        let p = plan_stroke(100.0, Strategy::Approach, 0.0, &t, &c).unwrap();
        assert_eq!((p.speed, p.pitch_steps), (247, 96));
        // 500 in at 247 needs 290 steps: too far back, so speed 252 is tried and its range
        // (339 in) does not cover it either.
        let e = plan_stroke(488.0, Strategy::Approach, 0.0, &t, &c).unwrap_err();
        assert!(matches!(e, StrokeError::PitchOutOfRange { speed: 247, .. }));
    }
}
