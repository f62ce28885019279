//! The putter table: for each swing speed, the backswing pitch that rolls the ball a distance
//! (seed §9: one quadratic per speed 247–252 from a calibration run).
//!
//! Stored as TOML with units in the field names; see `host/putter_table.toml`, which is embedded
//! as the default and holds the seed's speed-252 equation
//! Pitch = 21.865 + 0.116·D + 0.001·D² (D in inches, valid 0–339).

use std::path::Path;

use protocol::limits::{BACKSWING_MAX_STEPS, BACKSWING_MIN_STEPS, MIN_SWING_SPEED};
use thiserror::Error;

/// The shipped table (the seed's speed-252 equation).
pub const DEFAULT_TABLE_TOML: &str = include_str!("../../putter_table.toml");

/// Why a putter table was refused.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PutterTableError {
    #[error("cannot read putter table {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("malformed putter table: {0}")]
    Toml(#[from] toml::de::Error),
    #[error("the putter table has no speeds")]
    Empty,
    #[error("speed {0} appears twice in the putter table")]
    DuplicateSpeed(u8),
    #[error("speed {speed}: a coefficient or range bound is not finite")]
    NonFinite { speed: u8 },
    #[error("speed {speed}: the valid range {min_in}..{max_in} in is empty or negative")]
    BadRange { speed: u8, min_in: f64, max_in: f64 },
    #[error("speed {speed}: pitch does not increase with distance over {min_in}..{max_in} in")]
    NotIncreasing { speed: u8, min_in: f64, max_in: f64 },
    #[error(
        "speed {speed} is no swing: the stroke planner and the arm need a swing faster than the \
         backswing, speed code {min}..=255"
    )]
    SwingSpeed { speed: u8, min: u8 },
    #[error(
        "speed {speed}: at {distance_in} in the table asks for a backswing of {pitch_steps:.1} \
         steps, outside the arm's safe {min}..={max}; narrow min_distance_in..max_distance_in \
         to where the pitch is inside it"
    )]
    PitchOutOfRange {
        speed: u8,
        distance_in: f64,
        pitch_steps: f64,
        min: i32,
        max: i32,
    },
}

/// One speed's quadratic: pitch_steps = c0 + c1·D + c2·D².
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpeedCurve {
    /// The swing speed code sent in the Step command.
    pub speed: u8,
    pub c0_steps: f64,
    pub c1_steps_per_in: f64,
    pub c2_steps_per_in2: f64,
    pub min_distance_in: f64,
    pub max_distance_in: f64,
}

impl SpeedCurve {
    /// The backswing pitch (steps, unrounded) that rolls the ball `distance_in`.
    pub fn pitch_steps(&self, distance_in: f64) -> f64 {
        self.c0_steps
            + self.c1_steps_per_in * distance_in
            + self.c2_steps_per_in2 * distance_in * distance_in
    }

    pub fn covers(&self, distance_in: f64) -> bool {
        (self.min_distance_in..=self.max_distance_in).contains(&distance_in)
    }

    /// The distance this curve predicts for a pitch: the inverse of [`Self::pitch_steps`]
    /// within its valid range, `None` when the pitch is outside what the range spans.
    pub fn distance_in(&self, pitch_steps: f64) -> Option<f64> {
        let (a, b, c) = (
            self.c2_steps_per_in2,
            self.c1_steps_per_in,
            self.c0_steps - pitch_steps,
        );
        let d = if a.abs() < 1e-15 {
            if b == 0.0 {
                return None;
            }
            -c / b
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 {
                return None;
            }
            // The root on the increasing branch (the curve is increasing over its range).
            let s = disc.sqrt();
            let r1 = (-b + s) / (2.0 * a);
            let r2 = (-b - s) / (2.0 * a);
            if self.covers(r1) {
                r1
            } else {
                r2
            }
        };
        let tol = 1e-9 * (1.0 + self.max_distance_in.abs());
        (d >= self.min_distance_in - tol && d <= self.max_distance_in + tol).then_some(d)
    }

    fn check(&self) -> Result<(), PutterTableError> {
        let speed = self.speed;
        let all = [
            self.c0_steps,
            self.c1_steps_per_in,
            self.c2_steps_per_in2,
            self.min_distance_in,
            self.max_distance_in,
        ];
        if all.iter().any(|v| !v.is_finite()) {
            return Err(PutterTableError::NonFinite { speed });
        }
        let (min_in, max_in) = (self.min_distance_in, self.max_distance_in);
        if min_in < 0.0 || max_in <= min_in {
            return Err(PutterTableError::BadRange {
                speed,
                min_in,
                max_in,
            });
        }
        // A quadratic's slope is linear, so it is positive over the range iff at both ends.
        let slope = |d: f64| self.c1_steps_per_in + 2.0 * self.c2_steps_per_in2 * d;
        if slope(min_in) <= 0.0 || slope(max_in) <= 0.0 {
            return Err(PutterTableError::NotIncreasing {
                speed,
                min_in,
                max_in,
            });
        }
        if speed < MIN_SWING_SPEED {
            return Err(PutterTableError::SwingSpeed {
                speed,
                min: MIN_SWING_SPEED,
            });
        }
        // Increasing, so the pitch is inside the backswing range over the whole range iff at
        // both ends; rounded as the stroke planner rounds it.
        for distance_in in [min_in, max_in] {
            let pitch_steps = self.pitch_steps(distance_in);
            let p = pitch_steps.round();
            if p < f64::from(BACKSWING_MIN_STEPS) || p > f64::from(BACKSWING_MAX_STEPS) {
                return Err(PutterTableError::PitchOutOfRange {
                    speed,
                    distance_in,
                    pitch_steps,
                    min: BACKSWING_MIN_STEPS,
                    max: BACKSWING_MAX_STEPS,
                });
            }
        }
        Ok(())
    }

    /// This curve with its range narrowed to the distances whose pitch is a safe backswing
    /// (the planner's rounding included), or `None` when no distance in the range is.
    pub fn within_backswing_range(&self) -> Option<SpeedCurve> {
        let lo = f64::from(BACKSWING_MIN_STEPS) - 0.5;
        let hi = f64::from(BACKSWING_MAX_STEPS) + 0.5;
        let mut c = *self;
        if self.pitch_steps(self.min_distance_in) < lo {
            // Just inside, so the rounded pitch is the minimum.
            c.min_distance_in = self.distance_in(lo + 1e-6)?;
        }
        if self.pitch_steps(self.max_distance_in) > hi {
            c.max_distance_in = self.distance_in(hi - 1e-6)?;
        }
        (c.max_distance_in > c.min_distance_in).then_some(c)
    }
}

/// One quadratic per speed, checked on load.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PutterTable {
    /// Where the table came from (free text: "seed paper", a calibration date...).
    #[serde(default)]
    pub source: String,
    #[serde(rename = "speed")]
    pub speeds: Vec<SpeedCurve>,
}

impl PutterTable {
    /// The shipped default (seed speed-252 equation).
    pub fn shipped() -> Self {
        // The embedded file is part of the program and covered by a test; should it ever be
        // broken the seed's equation is rebuilt here rather than panicking.
        Self::from_toml(DEFAULT_TABLE_TOML).unwrap_or_else(|_| PutterTable {
            source: "seed paper, speed 252".into(),
            speeds: vec![SpeedCurve {
                speed: 252,
                c0_steps: 21.865,
                c1_steps_per_in: 0.116,
                c2_steps_per_in2: 0.001,
                min_distance_in: 0.0,
                max_distance_in: 339.0,
            }],
        })
    }

    pub fn from_toml(text: &str) -> Result<Self, PutterTableError> {
        let t: PutterTable = toml::from_str(text)?;
        t.validate()?;
        Ok(t)
    }

    pub fn load(path: &Path) -> Result<Self, PutterTableError> {
        let text = std::fs::read_to_string(path).map_err(|source| PutterTableError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml(&text)
    }

    pub fn validate(&self) -> Result<(), PutterTableError> {
        if self.speeds.is_empty() {
            return Err(PutterTableError::Empty);
        }
        for (k, c) in self.speeds.iter().enumerate() {
            c.check()?;
            if self.speeds[..k].iter().any(|o| o.speed == c.speed) {
                return Err(PutterTableError::DuplicateSpeed(c.speed));
            }
        }
        Ok(())
    }

    pub fn to_toml(&self) -> String {
        // Serializing plain numbers and strings cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    pub fn curve(&self, speed: u8) -> Option<&SpeedCurve> {
        self.speeds.iter().find(|c| c.speed == speed)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_table_is_the_seed_equation() {
        let t = PutterTable::from_toml(DEFAULT_TABLE_TOML).unwrap();
        let c = t.curve(252).unwrap();
        // seed §9: Pitch = 21.865 + 0.116·D + 0.001·D²
        assert!((c.pitch_steps(200.0) - (21.865 + 23.2 + 40.0)).abs() < 1e-12);
        assert_eq!((c.min_distance_in, c.max_distance_in), (0.0, 339.0));
        assert_eq!(PutterTable::shipped(), t);
    }

    #[test]
    fn distance_inverts_pitch() {
        let t = PutterTable::shipped();
        let c = t.curve(252).unwrap();
        for d in [0.0, 50.0, 144.0, 339.0] {
            let back = c.distance_in(c.pitch_steps(d)).unwrap();
            assert!((back - d).abs() < 1e-9, "{d} -> {back}");
        }
        assert_eq!(c.distance_in(c.pitch_steps(400.0)), None);
    }

    #[test]
    fn round_trips_through_toml() {
        let t = PutterTable {
            source: "test".into(),
            speeds: vec![
                SpeedCurve {
                    speed: 250,
                    c0_steps: 20.0,
                    c1_steps_per_in: 0.2,
                    c2_steps_per_in2: 0.0005,
                    min_distance_in: 10.0,
                    max_distance_in: 300.0,
                },
                PutterTable::shipped().speeds[0],
            ],
        };
        assert_eq!(PutterTable::from_toml(&t.to_toml()).unwrap(), t);
    }

    #[test]
    fn malformed_tables_are_refused() {
        let base = "[[speed]]\nspeed = 252\nc0_steps = 21.865\nc1_steps_per_in = 0.116\n\
                    c2_steps_per_in2 = 0.001\nmin_distance_in = 0.0\nmax_distance_in = 339.0\n";
        assert!(PutterTable::from_toml(base).is_ok());
        assert!(matches!(
            PutterTable::from_toml("speed = []"),
            Err(PutterTableError::Empty)
        ));
        assert!(matches!(
            PutterTable::from_toml(&format!("{base}{base}")),
            Err(PutterTableError::DuplicateSpeed(252))
        ));
        assert!(matches!(
            PutterTable::from_toml(&base.replace("0.116", "-0.5")),
            Err(PutterTableError::NotIncreasing { .. })
        ));
        assert!(matches!(
            PutterTable::from_toml(&base.replace("339.0", "-1.0")),
            Err(PutterTableError::BadRange { .. })
        ));
        assert!(matches!(
            PutterTable::from_toml(&base.replace("0.116", "nan")),
            Err(PutterTableError::NonFinite { .. })
        ));
        assert!(matches!(
            PutterTable::from_toml("[[speed]]\nspeed = 300\n"),
            Err(PutterTableError::Toml(_))
        ));
    }

    /// Issue 18: tables with speed 0, 1 or 96, or pitches outside 20..280, loaded and then
    /// failed every hole with "no safe stroke". They are refused on load, with the reason.
    #[test]
    fn tables_the_arm_cannot_swing_are_refused_on_load() {
        let base = "[[speed]]\nspeed = 252\nc0_steps = 21.865\nc1_steps_per_in = 0.116\n\
                    c2_steps_per_in2 = 0.001\nmin_distance_in = 0.0\nmax_distance_in = 339.0\n";
        for speed in [0, 1, 96] {
            let e = PutterTable::from_toml(&base.replace("252", &speed.to_string())).unwrap_err();
            assert!(
                matches!(e, PutterTableError::SwingSpeed { speed: s, min: 97 } if s == speed),
                "{e}"
            );
            assert!(e.to_string().contains("97..=255"), "{e}");
        }
        assert!(PutterTable::from_toml(&base.replace("252", "97")).is_ok());
        // 339 in → 176 steps; 500 in → 330 steps, past the base.
        let e = PutterTable::from_toml(&base.replace("339.0", "500.0")).unwrap_err();
        assert!(
            matches!(e, PutterTableError::PitchOutOfRange { distance_in, max: 280, .. }
                if distance_in == 500.0),
            "{e}"
        );
        assert!(e.to_string().contains("20..=280"), "{e}");
        // Pitch 10 at the short end.
        let e = PutterTable::from_toml(&base.replace("21.865", "10.0")).unwrap_err();
        assert!(
            matches!(e, PutterTableError::PitchOutOfRange { distance_in, min: 20, .. }
                if distance_in == 0.0),
            "{e}"
        );
    }

    #[test]
    fn a_curve_is_narrowed_to_its_safe_backswings() {
        let wide = SpeedCurve {
            min_distance_in: 0.0,
            max_distance_in: 500.0,
            c0_steps: 10.0,
            ..PutterTable::shipped().speeds[0]
        };
        assert!(wide.check().is_err());
        let c = wide.within_backswing_range().unwrap();
        assert!(c.check().is_ok(), "{c:?}");
        assert_eq!(c.pitch_steps(c.min_distance_in).round(), 20.0);
        assert_eq!(c.pitch_steps(c.max_distance_in).round(), 280.0);
        let shipped = PutterTable::shipped().speeds[0];
        assert_eq!(shipped.within_backswing_range(), Some(shipped));
        let hopeless = SpeedCurve {
            c0_steps: 400.0,
            ..shipped
        };
        assert_eq!(hopeless.within_backswing_range(), None);
    }
}
