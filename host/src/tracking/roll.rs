//! The whole roll, from continuous capture: alternate left and right frames paired into
//! synchronous stereo points, the ball filter over them ([`super::filter`]), a rest-point and
//! holed prediction at every frame, the call a caddie would make once it is confident, and at
//! the end the smoothed path as a [`BallTrack`] for the outcome.
//!
//! Pairing: the cameras alternate, so no two frames are simultaneous. When a camera's frame
//! arrives, the other camera's latest frame lies between it and this camera's previous frame;
//! this camera's centroid is interpolated linearly to that time and the pair triangulated
//! there, one frame behind the newest. Over one frame period (17 ms at 60 frames a second from
//! the pair) a ball slowing at 2.5 m/s² leaves a linear interpolation less than 0.1 mm out.

use super::filter::{
    predict_on, BallFilter, CupModel, Estimate, FilterConfig, Launch, Measurement, PredictConfig,
    PullMap, RestPrediction, Update,
};
use super::{BallTrack, PathPoint, Pixel, Sighting, SnapSeries, TrackingError};
use crate::capture::{RollEnd, Side};
use std::sync::Arc;

/// One frame of continuous capture, as the tracker takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollFrame {
    pub side: Side,
    pub t_s: f64,
    pub ball: Option<Pixel>,
}

/// Every frame of one putt's continuous capture and why it stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct RollSeries {
    pub frames: Vec<RollFrame>,
    pub end: RollEnd,
}

impl RollSeries {
    /// The frames split by camera, as the snap series is (for annotations and recordings).
    pub fn as_snaps(&self) -> SnapSeries {
        let mut s = SnapSeries::default();
        for f in &self.frames {
            let sighting = Sighting {
                t_s: f.t_s,
                ball: f.ball,
            };
            match f.side {
                Side::Left => s.left.push(sighting),
                Side::Right => s.right.push(sighting),
            }
        }
        s
    }
}

/// A synchronous pair: both cameras' centroids at `t_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoPair {
    pub t_s: f64,
    pub left: Pixel,
    pub right: Pixel,
}

/// Turns alternating frames into synchronous pairs, online.
#[derive(Debug, Clone, Default)]
pub struct StereoPairer {
    /// Each camera's latest frame with the ball (left, right); a frame without the ball
    /// clears it, as a gap cannot be bridged.
    last: [Option<(f64, Pixel)>; 2],
    /// Longest span a camera's centroid is interpolated across, s.
    pub max_gap_s: f64,
}

impl StereoPairer {
    pub fn new(max_gap_s: f64) -> Self {
        StereoPairer {
            last: [None, None],
            max_gap_s,
        }
    }

    /// Take one frame; the pair it completes, if any.
    pub fn push(&mut self, f: &RollFrame) -> Option<StereoPair> {
        let me = f.side.index();
        let Some(b) = f.ball else {
            self.last[me] = None;
            return None;
        };
        let prev = self.last[me].replace((f.t_s, b));
        let (ti, bi) = prev?;
        let (tj, bj) = self.last[1 - me]?;
        if !(ti < tj && tj < f.t_s) || f.t_s - ti > self.max_gap_s {
            return None;
        }
        let w = (tj - ti) / (f.t_s - ti);
        let here = Pixel {
            i_px: bi.i_px + w * (b.i_px - bi.i_px),
            j_px: bi.j_px + w * (b.j_px - bi.j_px),
        };
        let (left, right) = match f.side {
            Side::Left => (here, bj),
            Side::Right => (bj, here),
        };
        Some(StereoPair {
            t_s: tj,
            left,
            right,
        })
    }
}

/// What the caddie says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Call {
    In,
    /// Short or long, and left or right when it will miss wide of the cup.
    Miss {
        long: bool,
        side: Option<CallSide>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CallSide {
    Left,
    Right,
}

impl Call {
    /// "in", "short", "long left", …
    pub fn words(&self) -> String {
        match self {
            Call::In => "in".into(),
            Call::Miss { long, side } => {
                let l = if *long { "long" } else { "short" };
                match side {
                    Some(CallSide::Left) => format!("{l} left"),
                    Some(CallSide::Right) => format!("{l} right"),
                    None => l.into(),
                }
            }
        }
    }
}

/// The times after launch at which the prediction is logged with its error, seconds: each
/// is the prediction from the filter as it stood at the last point it had taken by then.
pub const PREDICTION_TIMES_S: [f64; 4] = [0.25, 0.5, 1.0, 2.0];

/// No prediction from fewer points than this.
const MIN_POINTS_TO_PREDICT: usize = 4;

/// [`RollTrack::launch_time_s`] of a roll's launch and smoothed path.
fn launch_time_s(launch: Option<&Launch>, smoothed: &[Estimate]) -> f64 {
    launch.map_or_else(|| smoothed.first().map_or(0.0, |e| e.t_s), |l| l.t_s)
}

fn cup_model(hole: &RollHole) -> CupModel {
    CupModel {
        centre_mm: [hole.cup_mm[0], hole.cup_mm[1]],
        radius_mm: hole.cup_radius_mm,
        cov_mm2: hole.cup_cov_mm2,
    }
}

/// The tracker's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RollConfig {
    pub filter: FilterConfig,
    pub predict: PredictConfig,
    /// Centroid noise assumed on every pixel coordinate (1 σ), pixels.
    pub sigma_px: f64,
    /// Longest span a camera's centroid is interpolated across, s.
    pub max_pair_gap_s: f64,
    /// Until the call, predict at every k-th accepted point (1: every point).
    pub predict_every: usize,
    /// The call is made once the chance of holing is this close to 1 (in) or 0 (a miss whose
    /// length is more than two standard deviations clear of the cup).
    pub call_confidence: f64,
    /// No call before this many points are filtered.
    pub min_points_for_call: usize,
    /// Smoothed path points closer than this along the path are merged in the track (mm).
    pub path_spacing_mm: f64,
}

impl Default for RollConfig {
    fn default() -> Self {
        RollConfig {
            filter: FilterConfig::default(),
            predict: PredictConfig::default(),
            sigma_px: 0.3,
            max_pair_gap_s: 0.1,
            // Every third point (20 a second at 60 points a second): the call comes at most
            // 33 ms later than it would predicting every point.
            predict_every: 3,
            call_confidence: 0.95,
            min_points_for_call: 10,
            path_spacing_mm: 5.0,
        }
    }
}

/// The putt's frame of reference for calls: where it started and the cup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollHole {
    pub start_mm: [f64; 3],
    pub cup_mm: [f64; 3],
    pub cup_radius_mm: f64,
    /// Covariance of the measured cup centre on the green, mm² (zero: taken as exact).
    pub cup_cov_mm2: [[f64; 2]; 2],
}

/// The filter and predictions of one putt, fed frame by frame.
#[derive(Debug, Clone)]
pub struct RollTracker {
    cfg: RollConfig,
    hole: RollHole,
    pairer: StereoPairer,
    filter: BallFilter,
    frames: Vec<RollFrame>,
    /// Every triangulated point and what the filter did with it.
    points: Vec<(Measurement, Update)>,
    predictions: Vec<RestPrediction>,
    call: Option<(f64, Call)>,
    /// The green ahead's pull, where known ([`RollTracker::with_green_ahead`]).
    green_ahead: Option<Arc<PullMap>>,
}

/// The tracked roll.
#[derive(Debug, Clone)]
pub struct RollTrack {
    /// The RTS-smoothed estimate at every accepted point.
    pub smoothed: Vec<Estimate>,
    pub launch: Option<Launch>,
    /// The predictions made as the ball rolled (every `predict_every`-th point until the
    /// call) and those the log keeps ([`PREDICTION_TIMES_S`] after the launch), in time order
    /// (capture clock).
    pub predictions: Vec<RestPrediction>,
    /// The call and when it was made (capture clock, s).
    pub call: Option<(f64, Call)>,
    pub end: RollEnd,
    /// Points triangulated, and rejected by the gate.
    pub points: usize,
    pub rejected: usize,
    /// Every point the filter accepted, as triangulated (capture clock).
    pub accepted: Vec<Measurement>,
    /// The smoothed path as a track for the outcome.
    pub track: BallTrack,
}

impl RollTrack {
    /// The last prediction made at or before `t_s` (capture clock).
    pub fn prediction_at(&self, t_s: f64) -> Option<&RestPrediction> {
        self.predictions.iter().rev().find(|p| p.t_s <= t_s)
    }

    /// When the ball was launched (capture clock): the launch taken back from the first
    /// smoothed point, or that point itself.
    pub fn launch_time_s(&self) -> f64 {
        launch_time_s(self.launch.as_ref(), &self.smoothed)
    }
}

impl RollTracker {
    pub fn new(cfg: RollConfig, hole: RollHole) -> Self {
        RollTracker {
            pairer: StereoPairer::new(cfg.max_pair_gap_s),
            filter: BallFilter::new(
                cfg.filter.clone(),
                Some([hole.start_mm[0], hole.start_mm[1]]),
            ),
            cfg,
            hole,
            frames: Vec::new(),
            points: Vec::new(),
            predictions: Vec::new(),
            call: None,
            green_ahead: None,
        }
    }

    /// Predict on a green whose slopes ahead are known (a green model learned from earlier
    /// putts), as a map of their pull in this putt's frame ([`predict_on`]).
    pub fn with_green_ahead(mut self, map: Option<Arc<PullMap>>) -> Self {
        self.green_ahead = map;
        self
    }

    /// The filter so far.
    pub fn filter(&self) -> &BallFilter {
        &self.filter
    }

    /// Take one frame; the call, the first time the prediction is confident.
    pub fn push<E>(
        &mut self,
        f: &RollFrame,
        mut triangulate: impl FnMut(Pixel, Pixel) -> Result<[f64; 3], E>,
    ) -> Option<Call> {
        self.frames.push(*f);
        let pair = self.pairer.push(f)?;
        let m = Measurement::from_stereo(
            pair.t_s,
            [pair.left.i_px, pair.left.j_px],
            [pair.right.i_px, pair.right.j_px],
            self.cfg.sigma_px,
            |l, r| {
                triangulate(
                    Pixel {
                        i_px: l[0],
                        j_px: l[1],
                    },
                    Pixel {
                        i_px: r[0],
                        j_px: r[1],
                    },
                )
            },
        )?;
        let u = self.filter.update(&m);
        self.points.push((m, u));
        if !matches!(u, Update::Accepted { .. }) {
            return None;
        }
        let n = self.filter.accepted();
        // The predictions made as the ball rolls are the call's: none before it may be made,
        // none once it is (those the log keeps are made at the end, from the filter as it
        // stood at their times).
        if self.call.is_some()
            || n < MIN_POINTS_TO_PREDICT.max(self.cfg.min_points_for_call)
            || !n.is_multiple_of(self.cfg.predict_every.max(1))
        {
            return None;
        }
        let est = *self.filter.current()?;
        let pred = predict_on(
            &est,
            &self.filter.ahead(),
            self.green_ahead.as_deref(),
            &cup_model(&self.hole),
            &self.cfg.predict,
        );
        self.predictions.push(pred);
        let call = self.confident_call(&pred)?;
        self.call = Some((pred.t_s, call));
        Some(call)
    }

    /// The call `p` supports with the configured confidence, if any.
    fn confident_call(&self, p: &RestPrediction) -> Option<Call> {
        let c = self.cfg.call_confidence;
        if p.p_holed >= c {
            return Some(Call::In);
        }
        if p.p_holed > 1.0 - c {
            return None;
        }
        let rest = p.miss_rest_mm?;
        let (ux, uy) = putt_line(&self.hole);
        let cup = self.hole.cup_mm;
        let along = (rest[0] - cup[0]) * ux + (rest[1] - cup[1]) * uy;
        let lateral = (rest[0] - cup[0]) * uy - (rest[1] - cup[1]) * ux;
        let [[a, b], [_, d]] = p.rest_cov;
        let var = |e: (f64, f64)| a * e.0 * e.0 + 2.0 * b * e.0 * e.1 + d * e.1 * e.1;
        let s_along = var((ux, uy)).max(0.0).sqrt();
        let s_lat = var((uy, -ux)).max(0.0).sqrt();
        if along.abs() <= 2.0 * s_along {
            return None;
        }
        let side = (lateral.abs() > self.hole.cup_radius_mm && lateral.abs() > 2.0 * s_lat)
            .then_some(if lateral > 0.0 {
                CallSide::Right
            } else {
                CallSide::Left
            });
        Some(Call::Miss {
            long: along > 0.0,
            side,
        })
    }

    /// Smooth the whole roll and turn it into a track.
    pub fn finish(self, end: RollEnd) -> Result<RollTrack, TrackingError> {
        let smoothed = self.filter.smoothed();
        if smoothed.len() < 2 {
            let seen = |s: Side| {
                self.frames
                    .iter()
                    .filter(|f| f.side == s && f.ball.is_some())
                    .count()
            };
            let (l, r) = (seen(Side::Left), seen(Side::Right));
            if l.min(r) >= 2 {
                return Err(TrackingError::TooFewFiltered {
                    left: l,
                    right: r,
                    kept: smoothed.len(),
                });
            }
            let (camera, seen) = if l <= r { ("left", l) } else { ("right", r) };
            return Err(TrackingError::TooFewSightings { camera, seen });
        }
        let launch = smoothed.first().map(Estimate::launch);
        let t0 = launch_time_s(launch.as_ref(), &smoothed);
        let mut predictions = self.predictions;
        let cup = cup_model(&self.hole);
        for after in PREDICTION_TIMES_S {
            let Some(k) = self.filter.last_point_by(t0 + after) else {
                continue;
            };
            if k + 1 < MIN_POINTS_TO_PREDICT {
                continue;
            }
            let Some((est, ahead)) = self.filter.at_point(k) else {
                continue;
            };
            // Made as the ball rolled already (every third point until the call).
            if predictions.iter().any(|p| p.t_s == est.t_s) {
                continue;
            }
            predictions.push(predict_on(
                est,
                &ahead,
                self.green_ahead.as_deref(),
                &cup,
                &self.cfg.predict,
            ));
        }
        predictions.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        let mut kept: Vec<PathPoint> = Vec::new();
        for (k, e) in smoothed.iter().enumerate() {
            let p = PathPoint {
                t_s: e.t_s,
                p_mm: e.position_mm(),
            };
            let far = kept.last().is_none_or(|q| {
                (p.p_mm[0] - q.p_mm[0]).hypot(p.p_mm[1] - q.p_mm[1]) >= self.cfg.path_spacing_mm
            });
            if far || k == smoothed.len() - 1 {
                kept.push(p);
            }
        }
        let last = kept[kept.len() - 1];
        let rest = (end == RollEnd::Still).then_some(last);
        let vanished = matches!(end, RollEnd::LeftView | RollEnd::Vanished);
        let track = BallTrack::from_path(kept, rest, vanished)?;
        Ok(RollTrack {
            smoothed,
            launch,
            predictions,
            call: self.call,
            end,
            points: self.points.len(),
            rejected: self.filter.rejected(),
            accepted: self
                .points
                .iter()
                .filter(|(_, u)| matches!(u, Update::Accepted { .. }))
                .map(|(m, _)| *m)
                .collect(),
            track,
        })
    }
}

/// The covariance on the green (x, y) of a 3D point's covariance.
pub fn ground_cov(c: &[[f64; 3]; 3]) -> [[f64; 2]; 2] {
    [[c[0][0], c[0][1]], [c[1][0], c[1][1]]]
}

/// A covariance on the green in the frame turned by `turn_rad`, as
/// [`crate::strategy::rotate_frame`] turns a point: R Σ Rᵀ.
pub fn rotate_cov(c: [[f64; 2]; 2], turn_rad: f64) -> [[f64; 2]; 2] {
    let (s, co) = turn_rad.sin_cos();
    let r = [[co, s], [-s, co]];
    let mut out = [[0.0; 2]; 2];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..2)
                .flat_map(|a| (0..2).map(move |b| (a, b)))
                .map(|(a, b)| r[i][a] * c[a][b] * r[j][b])
                .sum();
        }
    }
    out
}

fn putt_line(h: &RollHole) -> (f64, f64) {
    let dx = h.cup_mm[0] - h.start_mm[0];
    let dy = h.cup_mm[1] - h.start_mm[1];
    let l = dx.hypot(dy);
    if l > 0.0 {
        (dx / l, dy / l)
    } else {
        (0.0, 1.0)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn frame(side: Side, t_s: f64, i: f64) -> RollFrame {
        RollFrame {
            side,
            t_s,
            ball: Some(Pixel {
                i_px: i,
                j_px: 2.0 * i,
            }),
        }
    }

    #[test]
    fn alternate_frames_pair_at_the_other_cameras_time() {
        // Left sees i = 100 t, right i = 100 t − 40; frames every 1/60 s alternating.
        let mut p = StereoPairer::new(0.1);
        let mut pairs = Vec::new();
        for k in 0..10 {
            let t = k as f64 / 60.0;
            let f = if k % 2 == 0 {
                frame(Side::Left, t, 100.0 * t)
            } else {
                frame(Side::Right, t, 100.0 * t - 40.0)
            };
            pairs.extend(p.push(&f));
        }
        assert_eq!(pairs.len(), 8);
        for q in &pairs {
            assert!((q.left.i_px - 100.0 * q.t_s).abs() < 1e-9, "{q:?}");
            assert!(
                (q.right.i_px - (100.0 * q.t_s - 40.0)).abs() < 1e-9,
                "{q:?}"
            );
            assert!((q.left.j_px - 2.0 * q.left.i_px).abs() < 1e-9);
        }
    }

    #[test]
    fn a_frame_without_the_ball_breaks_the_pairing_and_a_long_gap_is_not_bridged() {
        let mut p = StereoPairer::new(0.05);
        assert!(p.push(&frame(Side::Left, 0.0, 0.0)).is_none());
        assert!(p.push(&frame(Side::Right, 0.017, 1.0)).is_none());
        let hidden = RollFrame {
            side: Side::Left,
            t_s: 0.033,
            ball: None,
        };
        assert!(p.push(&hidden).is_none());
        assert!(p.push(&frame(Side::Right, 0.05, 2.0)).is_none());
        // Left again, but its previous sighting was cleared: nothing to interpolate from.
        assert!(p.push(&frame(Side::Left, 0.067, 3.0)).is_none());
        // Right at 0.083: left's 0.067 lies between right's 0.05 and 0.083.
        assert!(p.push(&frame(Side::Right, 0.083, 4.0)).is_some());
        // A 0.2 s gap is too long to interpolate across.
        assert!(p.push(&frame(Side::Left, 0.3, 5.0)).is_none());
    }

    /// Frames of a ball rolling straight up +Y from (0, 300) at 2.5 m/s, slowing at
    /// 0.6 m/s², cameras alternating every 1/60 s until 0.6 s after it stops; the left camera's
    /// pixel is the ball's (x, y) in mm, the right's shifted by 40.
    fn straight_roll() -> Vec<RollFrame> {
        let (v0, a) = (2_500.0, 600.0);
        let stop = v0 / a;
        (0..)
            .map(|k| k as f64 / 60.0)
            .take_while(|t| *t < stop + 0.6)
            .enumerate()
            .map(|(k, t)| {
                let tt = t.min(stop);
                let y = 300.0 + v0 * tt - 0.5 * a * tt * tt;
                let side = if k % 2 == 0 { Side::Left } else { Side::Right };
                let shift = if side == Side::Left { 0.0 } else { 40.0 };
                RollFrame {
                    side,
                    t_s: t,
                    ball: Some(Pixel {
                        i_px: shift,
                        j_px: y,
                    }),
                }
            })
            .collect()
    }

    fn tracked(cfg: RollConfig, frames: &[RollFrame]) -> RollTrack {
        let hole = RollHole {
            start_mm: [0.0, 300.0, 21.0],
            cup_mm: [60.0, 5_500.0, 0.0],
            cup_radius_mm: 54.0,
            cup_cov_mm2: [[0.0; 2]; 2],
        };
        let mut t = RollTracker::new(cfg, hole);
        for f in frames {
            t.push(f, |l, _| Ok::<_, ()>([l.i_px, l.j_px, 21.0]));
        }
        t.finish(RollEnd::Still).unwrap()
    }

    #[test]
    fn the_logged_predictions_are_the_filters_as_it_stood_at_their_times() {
        let frames = straight_roll();
        let track = tracked(RollConfig::default(), &frames);
        // Predicting at every point and never calling: every state of the filter predicted.
        let every = tracked(
            RollConfig {
                predict_every: 1,
                call_confidence: 2.0,
                ..RollConfig::default()
            },
            &frames,
        );
        assert!(track.call.is_some(), "the call is made: {:?}", track.call);
        let t0 = track.launch_time_s();
        assert_eq!(t0, every.launch_time_s());
        for after in PREDICTION_TIMES_S {
            let (a, b) = (
                track.prediction_at(t0 + after),
                every.prediction_at(t0 + after),
            );
            assert_eq!(a, b, "{after} s after launch");
            assert!(a.is_some(), "{after} s");
        }
        // Only the call's predictions and the logged ones are made.
        let called = track.call.unwrap().0;
        let after_call = track.predictions.iter().filter(|p| p.t_s > called).count();
        assert!(after_call <= PREDICTION_TIMES_S.len(), "{after_call}");
        assert!(every.predictions.len() > 3 * track.predictions.len() / 2);
    }

    #[test]
    fn calls_read_as_a_caddie_says_them() {
        assert_eq!(Call::In.words(), "in");
        let c = Call::Miss {
            long: false,
            side: Some(CallSide::Left),
        };
        assert_eq!(c.words(), "short left");
        let c = Call::Miss {
            long: true,
            side: None,
        };
        assert_eq!(c.words(), "long");
    }
}
