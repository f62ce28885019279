//! Calibrating the putter (seed §9): on a flat green, putt 10 balls at each of 14 backswing
//! pitches from 20 to 280 steps for each swing speed, measure where each stops by stereo,
//! drop the pitches past a slope reversal (more pitch rolling no further), and fit one
//! quadratic pitch(D) per speed. D is measured from the base centre, as the table is read.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use nalgebra::{DMatrix, DVector};
use protocol::limits::{check_stroke, LimitError};
use thiserror::Error;

use super::hardware::{HardwareError, Rig};
use crate::strategy::{PutterTable, SpeedCurve, MM_PER_IN};

/// The procedure's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct PutterCalibrationConfig {
    pub speeds: Vec<u8>,
    pub pitches: Vec<i32>,
    pub putts_per_pitch: u32,
    pub backswing_speed: u8,
    pub hold: Duration,
    /// How long to let each ball roll before it is measured.
    pub settle: Duration,
}

impl Default for PutterCalibrationConfig {
    fn default() -> Self {
        PutterCalibrationConfig {
            speeds: (247..=252).collect(),
            // 14 pitches, 20 to 280 steps.
            pitches: (0..14).map(|k| 20 + 20 * k).collect(),
            putts_per_pitch: 10,
            backswing_speed: 96,
            hold: Duration::from_secs(1),
            settle: Duration::from_secs(10),
        }
    }
}

/// What was measured at one pitch.
#[derive(Debug, Clone, PartialEq)]
pub struct PitchStops {
    pub speed: u8,
    pub pitch_steps: i32,
    /// Stop distances from the base centre, inches, of the putts that were seen.
    pub stops_in: Vec<f64>,
    /// Kept for the fit (not past a slope reversal, seen at least once).
    pub kept: bool,
}

impl PitchStops {
    pub fn mean_in(&self) -> Option<f64> {
        (!self.stops_in.is_empty())
            .then(|| self.stops_in.iter().sum::<f64>() / self.stops_in.len() as f64)
    }
}

/// The result: the table and the measurements behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct PutterCalibration {
    pub table: PutterTable,
    pub stops: Vec<PitchStops>,
}

#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PutterCalibrationError {
    #[error(transparent)]
    Hardware(#[from] HardwareError),
    #[error("speed {speed}: only {kept} usable pitches, at least 3 are needed for a quadratic")]
    TooFewPitches { speed: u8, kept: usize },
    #[error("speed {speed}: the fitted table is unusable: {why}")]
    BadFit { speed: u8, why: String },
    #[error("speed {speed}, pitch {pitch_steps}: no safe stroke: {source}")]
    BadStroke {
        speed: u8,
        pitch_steps: i32,
        #[source]
        source: LimitError,
    },
}

/// Mark the pitches to keep: seen, and rolling further than every smaller kept pitch. Once
/// the mean stop falls back (a slope reversal) that pitch is dropped.
pub fn drop_slope_reversals(stops: &mut [PitchStops]) {
    let mut best = f64::NEG_INFINITY;
    for s in stops.iter_mut() {
        match s.mean_in() {
            Some(m) if m > best => {
                s.kept = true;
                best = m;
            }
            _ => s.kept = false,
        }
    }
}

/// Weighted least-squares quadratic pitch = c0 + c1·D + c2·D² through (D, pitch) samples.
fn fit_weighted(samples: &[(f64, f64)], weights: &[f64]) -> Option<[f64; 3]> {
    if samples.len() < 3 {
        return None;
    }
    // Scale D to ~1 so the equations stay well conditioned.
    let scale = samples.iter().map(|s| s.0.abs()).fold(1.0, f64::max);
    let a = DMatrix::from_fn(samples.len(), 3, |r, c| {
        weights[r] * (samples[r].0 / scale).powi(c as i32)
    });
    let b = DVector::from_iterator(
        samples.len(),
        samples.iter().zip(weights).map(|(s, w)| w * s.1),
    );
    let x = a.svd(true, true).solve(&b, 1e-12).ok()?;
    let c = [x[0], x[1] / scale, x[2] / (scale * scale)];
    c.iter().all(|v| v.is_finite()).then_some(c)
}

/// Fit pitch = c0 + c1·D + c2·D² so that the distances the table predicts are right in
/// proportion: a pitch residual r at D is a distance error r / pitch'(D), so each sample is
/// weighted by 1 / (pitch'(D)·D) (iteratively reweighted from an ordinary fit).
pub fn fit_quadratic(samples: &[(f64, f64)]) -> Option<[f64; 3]> {
    let mut c = fit_weighted(samples, &vec![1.0; samples.len()])?;
    for _ in 0..4 {
        let w: Vec<f64> = samples
            .iter()
            .map(|&(d, _)| {
                let slope = c[1] + 2.0 * c[2] * d;
                if slope > 0.0 && d > 0.0 {
                    1.0 / (slope * d)
                } else {
                    0.0
                }
            })
            .collect();
        if w.iter().filter(|&&x| x > 0.0).count() < 3 {
            break;
        }
        c = fit_weighted(samples, &w)?;
    }
    Some(c)
}

/// Run the procedure on `rig` (a flat green with no cup). `observe` sees each pitch's stops.
pub fn calibrate_putter(
    rig: &mut Rig<'_>,
    cfg: &PutterCalibrationConfig,
    stop: &AtomicBool,
    mut observe: impl FnMut(&PitchStops),
) -> Result<PutterCalibration, PutterCalibrationError> {
    // Every stroke of the run is checked before the arm first moves: a run refused at its
    // last speed would have cost the whole calibration.
    for &speed in &cfg.speeds {
        for &p in &cfg.pitches {
            check_stroke(&[0; 6], cfg.backswing_speed, p, speed).map_err(|source| {
                PutterCalibrationError::BadStroke {
                    speed,
                    pitch_steps: p,
                    source,
                }
            })?;
        }
    }
    rig.arm.home()?;
    let mut all = Vec::new();
    let mut curves = Vec::new();
    for &speed in &cfg.speeds {
        let mut stops = Vec::new();
        for &p in &cfg.pitches {
            let mut seen = Vec::new();
            for _ in 0..cfg.putts_per_pitch {
                if stop.load(std::sync::atomic::Ordering::SeqCst) {
                    return Err(HardwareError::Stopped.into());
                }
                rig.feeder.place_ball()?;
                rig.arm.step(cfg.backswing_speed, [0, 0, 0, p, p, 0])?;
                rig.clock.sleep(cfg.hold);
                rig.arm.step(speed, [0, 0, 0, -2 * p, -2 * p, 0])?;
                rig.arm.step(cfg.backswing_speed, [0, 0, 0, p, p, 0])?;
                rig.clock.sleep(cfg.settle);
                if let Some((l, r)) = rig.eyes.find_ball()? {
                    let q = rig.stereo.triangulate(l, r)?;
                    seen.push(q[0].hypot(q[1]) / MM_PER_IN);
                }
            }
            stops.push(PitchStops {
                speed,
                pitch_steps: p,
                stops_in: seen,
                kept: false,
            });
        }
        drop_slope_reversals(&mut stops);
        let samples: Vec<(f64, f64)> = stops
            .iter()
            .filter(|s| s.kept)
            .flat_map(|s| {
                s.stops_in
                    .iter()
                    .map(move |&d| (d, f64::from(s.pitch_steps)))
            })
            .collect();
        let kept: Vec<&PitchStops> = stops.iter().filter(|s| s.kept).collect();
        if kept.len() < 3 {
            return Err(PutterCalibrationError::TooFewPitches {
                speed,
                kept: kept.len(),
            });
        }
        let [c0, c1, c2] = fit_quadratic(&samples).ok_or(PutterCalibrationError::BadFit {
            speed,
            why: "singular fit".into(),
        })?;
        let means: Vec<f64> = kept.iter().filter_map(|s| s.mean_in()).collect();
        let curve = SpeedCurve {
            speed,
            c0_steps: c0,
            c1_steps_per_in: c1,
            c2_steps_per_in2: c2,
            // The measured span, widened by the 5 % the fit is trusted to, so that the stops at
            // its ends are inside it.
            min_distance_in: 0.95 * means.iter().copied().fold(f64::INFINITY, f64::min),
            max_distance_in: 1.05 * means.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        };
        // The widening may reach pitches the arm cannot swing, which the table refuses.
        let curve = curve
            .within_backswing_range()
            .ok_or(PutterCalibrationError::BadFit {
                speed,
                why: "no measured distance needs a backswing inside the arm's safe range".into(),
            })?;
        for s in &stops {
            observe(s);
        }
        curves.push(curve);
        all.extend(stops);
    }
    let table = PutterTable {
        source: format!(
            "arnie calibrate putter: {} putts x {} pitches per speed",
            cfg.putts_per_pitch,
            cfg.pitches.len()
        ),
        speeds: curves,
    };
    table
        .validate()
        .map_err(|e| PutterCalibrationError::BadFit {
            speed: 0,
            why: e.to_string(),
        })?;
    Ok(PutterCalibration { table, stops: all })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_quadratic_is_recovered_exactly() {
        let f = |d: f64| 21.865 + 0.116 * d + 0.001 * d * d;
        let s: Vec<(f64, f64)> = (0..10)
            .map(|k| (30.0 * k as f64, f(30.0 * k as f64)))
            .collect();
        let c = fit_quadratic(&s).unwrap();
        assert!((c[0] - 21.865).abs() < 1e-9 && (c[1] - 0.116).abs() < 1e-11);
        assert!((c[2] - 0.001).abs() < 1e-13);
    }

    #[test]
    fn pitches_after_a_reversal_are_dropped() {
        let mk = |p, d: &[f64]| PitchStops {
            speed: 252,
            pitch_steps: p,
            stops_in: d.to_vec(),
            kept: false,
        };
        let mut s = vec![
            mk(20, &[]),
            mk(40, &[60.0, 62.0]),
            mk(60, &[100.0]),
            mk(80, &[90.0]),
            mk(100, &[150.0]),
        ];
        drop_slope_reversals(&mut s);
        let kept: Vec<bool> = s.iter().map(|s| s.kept).collect();
        assert_eq!(kept, [false, true, true, false, true]);
    }
}
