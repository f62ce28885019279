//! Ball tracking: per-camera splines over time, synchronized stereo pairs, the 3D path.
//!
//! After the trigger the one frame buffer holds eight snaps, alternately from the left and the
//! right camera, so no left snap has a simultaneous right snap (the camera-switch lag Δ). As in
//! seed §8 each camera's ball centroids i(t), j(t) are fitted by a natural cubic spline over
//! time, both are sampled at N common times, the N synchronized pixel pairs are triangulated, and
//! the N 3D points are splined again into the ball's path. [`outcome`] then reads the path:
//! closest point to the cup, rest point, left/right and long/short, holed.
//!
//! Continuous capture goes further: [`roll`] pairs its alternating frames, [`filter`] runs a
//! physical ball filter over the whole roll and predicts the rest point while the ball rolls.

pub mod filter;
pub mod outcome;
pub mod roll;
pub mod spline;
pub mod uncertainty;

use std::fmt::Display;

use thiserror::Error;

pub use outcome::{PuttOutcome, PuttResult};
pub use spline::{CubicSpline, SplineError};

/// A pixel position (i = column, j = row), sub-pixel.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pixel {
    pub i_px: f64,
    pub j_px: f64,
}

/// What one snap saw: its timestamp, and the ball's centroid if the ball was in the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting {
    pub t_s: f64,
    pub ball: Option<Pixel>,
}

/// The eight snaps of one putt, split by camera, each in time order. The last snap of each
/// camera is the one taken after the wait, when the ball should be at rest.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SnapSeries {
    pub left: Vec<Sighting>,
    pub right: Vec<Sighting>,
}

/// One point of the tracked path, in the robot-base frame (mm) at time `t_s`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathPoint {
    pub t_s: f64,
    pub p_mm: [f64; 3],
}

/// Tracking parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingConfig {
    /// Number of synchronized stereo pairs sampled from the per-camera splines.
    pub pairs: usize,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        TrackingConfig { pairs: 24 }
    }
}

/// Why the snaps could not be turned into a path.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TrackingError {
    #[error("the {camera} camera saw the ball in {seen} snaps; at least 2 are needed")]
    TooFewSightings { camera: &'static str, seen: usize },
    #[error(
        "the cameras saw the ball in {left} left and {right} right frames, but the ball \
         filter kept {kept} stereo points of a rolling ball from them; at least 2 are needed"
    )]
    TooFewFiltered {
        left: usize,
        right: usize,
        kept: usize,
    },
    #[error("the two cameras' sightings do not overlap in time")]
    NoCommonTime,
    #[error("the {camera} camera's track could not be splined: {source}")]
    Spline {
        camera: &'static str,
        source: SplineError,
    },
    #[error("a stereo pair could not be triangulated: {0}")]
    Triangulation(String),
    #[error("at least 2 stereo pairs are needed, asked for {0}")]
    TooFewPairs(usize),
}

/// The tracked ball: the 3D path spline and what the snaps said about its end.
#[derive(Debug, Clone, PartialEq)]
pub struct BallTrack {
    /// The points the path spline passes through: the N synchronized pairs triangulated while
    /// the ball was seen rolling, then the rest point when one was seen.
    pub points: Vec<PathPoint>,
    /// The ball at rest, triangulated from the two after-wait snaps, when both saw it.
    pub rest: Option<PathPoint>,
    /// The ball was seen while moving but not in the after-wait snaps of either camera.
    pub vanished: bool,
    /// Cumulative chord length (mm) at each point: the path spline's parameter.
    chord_mm: Vec<f64>,
    x: CubicSpline,
    y: CubicSpline,
    z: CubicSpline,
}

/// Per-camera natural splines i(t), j(t) through the snaps that saw the ball.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraSpline {
    i: CubicSpline,
    j: CubicSpline,
}

impl CameraSpline {
    pub fn fit(camera: &'static str, sightings: &[Sighting]) -> Result<Self, TrackingError> {
        let seen: Vec<(f64, Pixel)> = sightings
            .iter()
            .filter_map(|s| s.ball.map(|b| (s.t_s, b)))
            .collect();
        if seen.len() < 2 {
            return Err(TrackingError::TooFewSightings {
                camera,
                seen: seen.len(),
            });
        }
        let ts: Vec<f64> = seen.iter().map(|s| s.0).collect();
        let is: Vec<f64> = seen.iter().map(|s| s.1.i_px).collect();
        let js: Vec<f64> = seen.iter().map(|s| s.1.j_px).collect();
        let e = |source| TrackingError::Spline { camera, source };
        Ok(CameraSpline {
            i: CubicSpline::natural(&ts, &is).map_err(e)?,
            j: CubicSpline::natural(&ts, &js).map_err(e)?,
        })
    }

    pub fn domain(&self) -> (f64, f64) {
        self.i.domain()
    }

    pub fn at(&self, t_s: f64) -> Pixel {
        Pixel {
            i_px: self.i.eval(t_s),
            j_px: self.j.eval(t_s),
        }
    }
}

fn last_saw_ball(s: &[Sighting]) -> bool {
    s.last().is_some_and(|s| s.ball.is_some())
}

/// The snaps taken while the ball rolled: all but each camera's after-wait snap.
fn moving(s: &[Sighting]) -> &[Sighting] {
    &s[..s.len().saturating_sub(1)]
}

/// Track the ball from the eight snaps (seed §8).
///
/// Each camera's rolling snaps are splined over time and sampled at `pairs` common times
/// spanning the rolling snaps of both cameras (at most one camera-switch lag beyond either
/// camera's own snaps, where the spline continues along its end tangent). Those synchronized
/// pairs are triangulated with `triangulate` ((left, right) pixel → base-frame point). The
/// after-wait snaps see a ball at rest, so they are paired directly. The 3D points are then
/// splined as a curve over the green, parametrised by chord length, as the seed's second
/// spline draws the path: sampling i(t) across the wait itself would invent motion the cameras
/// never saw, so the stretch from the last rolling pair to the rest point is the spatial spline
/// carrying the ball's measured heading smoothly into where it stopped.
pub fn track<E: Display>(
    snaps: &SnapSeries,
    mut triangulate: impl FnMut(Pixel, Pixel) -> Result<[f64; 3], E>,
    config: &TrackingConfig,
) -> Result<BallTrack, TrackingError> {
    let n = config.pairs;
    if n < 2 {
        return Err(TrackingError::TooFewPairs(n));
    }
    let left = CameraSpline::fit("left", moving(&snaps.left))?;
    let right = CameraSpline::fit("right", moving(&snaps.right))?;
    let (l0, l1) = left.domain();
    let (r0, r1) = right.domain();
    let (t0, t1) = (l0.min(r0), l1.max(r1));
    if l1 < r0 || r1 < l0 {
        return Err(TrackingError::NoCommonTime);
    }
    let mut tri = |l: Pixel, r: Pixel| {
        triangulate(l, r).map_err(|e| TrackingError::Triangulation(e.to_string()))
    };
    let mut points = Vec::with_capacity(n + 1);
    for k in 0..n {
        let t = t0 + (t1 - t0) * k as f64 / (n - 1) as f64;
        points.push(PathPoint {
            t_s: t,
            p_mm: tri(left.at(t), right.at(t))?,
        });
    }
    let rest = match (snaps.left.last(), snaps.right.last()) {
        (
            Some(Sighting {
                t_s: tl,
                ball: Some(l),
            }),
            Some(Sighting {
                t_s: tr,
                ball: Some(r),
            }),
        ) if tl.max(*tr) > t1 => Some(PathPoint {
            t_s: tl.max(*tr),
            p_mm: tri(*l, *r)?,
        }),
        _ => None,
    };
    let vanished = !last_saw_ball(&snaps.left) && !last_saw_ball(&snaps.right);
    if let Some(r) = rest {
        points.push(r);
    }
    BallTrack::from_path(points, rest, vanished)
}

impl BallTrack {
    /// A track through `points` (in time order), splined as a curve over the green by chord
    /// length; `rest` the ball seen at rest (its last point), `vanished` the ball gone from view
    /// at the end.
    pub fn from_path(
        points: Vec<PathPoint>,
        rest: Option<PathPoint>,
        vanished: bool,
    ) -> Result<BallTrack, TrackingError> {
        if points.is_empty() {
            return Err(TrackingError::TooFewPairs(0));
        }
        // Chord-length parameter; coincident points (a ball barely moving) are merged so the
        // parameter increases strictly.
        let mut kept: Vec<PathPoint> = Vec::with_capacity(points.len());
        let mut chord_mm: Vec<f64> = Vec::with_capacity(points.len());
        for p in points {
            match kept.last() {
                None => {
                    kept.push(p);
                    chord_mm.push(0.0);
                }
                Some(q) => {
                    let d = dist3(p.p_mm, q.p_mm);
                    if d > 1e-6 {
                        chord_mm.push(chord_mm[chord_mm.len() - 1] + d);
                        kept.push(p);
                    }
                }
            }
        }
        if kept.len() < 2 {
            // The ball never moved: a path of one point, splined as a constant.
            let p = kept[0];
            kept.push(PathPoint {
                t_s: p.t_s + 1.0,
                p_mm: p.p_mm,
            });
            chord_mm.push(1.0);
        }
        let coord = |c: usize| -> Vec<f64> { kept.iter().map(|p| p.p_mm[c]).collect() };
        let e = |source| TrackingError::Spline {
            camera: "3D path",
            source,
        };
        Ok(BallTrack {
            x: CubicSpline::natural(&chord_mm, &coord(0)).map_err(e)?,
            y: CubicSpline::natural(&chord_mm, &coord(1)).map_err(e)?,
            z: CubicSpline::natural(&chord_mm, &coord(2)).map_err(e)?,
            chord_mm,
            points: kept,
            rest,
            vanished,
        })
    }
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Pair the k-th left snap with the k-th right snap as if they were simultaneous, ignoring the
/// lag: the naive pairing the splines exist to avoid. Kept to measure what the splines buy.
pub fn naive_pairs<E: Display>(
    snaps: &SnapSeries,
    mut triangulate: impl FnMut(Pixel, Pixel) -> Result<[f64; 3], E>,
) -> Result<Vec<PathPoint>, TrackingError> {
    let mut out = Vec::new();
    for (l, r) in snaps.left.iter().zip(&snaps.right) {
        if let (Some(lb), Some(rb)) = (l.ball, r.ball) {
            let p = triangulate(lb, rb).map_err(|e| TrackingError::Triangulation(e.to_string()))?;
            out.push(PathPoint {
                t_s: 0.5 * (l.t_s + r.t_s),
                p_mm: p,
            });
        }
    }
    Ok(out)
}

impl BallTrack {
    /// Length of the path spline's parameter (chord length through its points), mm.
    pub fn length_mm(&self) -> f64 {
        self.chord_mm[self.chord_mm.len() - 1]
    }

    /// The point at chord-length parameter `s_mm` along the path spline (beyond the ends, the
    /// end tangent).
    pub fn at(&self, s_mm: f64) -> [f64; 3] {
        [self.x.eval(s_mm), self.y.eval(s_mm), self.z.eval(s_mm)]
    }

    /// The time at parameter `s_mm`, interpolated between the points' times.
    fn time_at(&self, s_mm: f64) -> f64 {
        let k = self
            .chord_mm
            .partition_point(|&c| c <= s_mm)
            .clamp(1, self.chord_mm.len() - 1);
        let (c0, c1) = (self.chord_mm[k - 1], self.chord_mm[k]);
        let (t0, t1) = (self.points[k - 1].t_s, self.points[k].t_s);
        t0 + (t1 - t0) * ((s_mm - c0) / (c1 - c0)).clamp(0.0, 1.0)
    }

    /// The path spline sampled at `n` evenly spaced parameters: the polyline the outcome is read
    /// from and the log records.
    pub fn polyline(&self, n: usize) -> Vec<PathPoint> {
        let n = n.max(2);
        let len = self.length_mm();
        (0..n)
            .map(|k| {
                let s = len * k as f64 / (n - 1) as f64;
                PathPoint {
                    t_s: self.time_at(s),
                    p_mm: self.at(s),
                }
            })
            .collect()
    }
}

/// Distance from `p` to the nearest point of a densely sampled true path (for accuracy checks
/// against a simulator's ground truth).
pub fn path_error_mm(p: [f64; 3], truth: &[[f64; 3]]) -> f64 {
    truth
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let s = if len2 > 0.0 {
                (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1] + (p[2] - a[2]) * d[2]) / len2)
                    .clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = [a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2]];
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
