//! Reading a tracked path against the cup: closest approach, rest point, which side and how
//! long the ball missed, and whether it was holed (seed §9, Figures 7–8).
//!
//! Misses are measured against the putt line, from the ball's start to the cup, on the green
//! (the XY plane of the base frame): `lateral_mm` is positive when the ball passed to the right
//! of the cup as the robot sees it, `along_mm` is positive when it stopped beyond the cup.

use super::{BallTrack, PathPoint};

/// How a putt ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PuttResult {
    /// The ball vanished in the cup: seen rolling towards it, gone in the after-wait snaps.
    Holed,
    /// The ball came to rest in view, outside the cup.
    Missed,
    /// The ball left the cameras' view away from the cup; its rest point is unknown.
    Lost,
}

/// What the path says about one putt.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PuttOutcome {
    pub result: PuttResult,
    /// The point of the path closest to the cup on the green.
    pub closest_mm: [f64; 3],
    /// Its horizontal distance from the cup centre.
    pub closest_distance_mm: f64,
    /// Where the ball stopped, when seen.
    pub rest_mm: Option<[f64; 3]>,
    /// Horizontal distance of the rest point from the cup centre.
    pub rest_distance_mm: Option<f64>,
    /// Signed distance of the closest point from the putt line through the cup: + = right.
    pub lateral_mm: f64,
    /// Signed distance of the rest point past the cup along the putt line: + = long.
    pub along_mm: Option<f64>,
}

impl PuttOutcome {
    /// A ball that dropped into the cup at `cup`: it came to the cup and rests there.
    pub fn holed_at(cup: [f64; 3]) -> Self {
        PuttOutcome {
            result: PuttResult::Holed,
            closest_mm: cup,
            closest_distance_mm: 0.0,
            rest_mm: Some(cup),
            rest_distance_mm: Some(0.0),
            lateral_mm: 0.0,
            along_mm: Some(0.0),
        }
    }

    pub fn holed(&self) -> bool {
        self.result == PuttResult::Holed
    }

    /// "left"/"right" of the cup, from the closest approach.
    pub fn side(&self) -> &'static str {
        if self.lateral_mm >= 0.0 {
            "right"
        } else {
            "left"
        }
    }

    /// "long"/"short", from the rest point, when one was seen.
    pub fn length(&self) -> Option<&'static str> {
        self.along_mm
            .map(|a| if a >= 0.0 { "long" } else { "short" })
    }
}

/// The geometry of the hole the outcome is read against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoleGeometry {
    /// Where the ball was putted from (base frame, mm).
    pub start_mm: [f64; 3],
    /// The cup centre (base frame, mm).
    pub cup_mm: [f64; 3],
    /// A vanished ball whose heading passes within this distance of the cup centre is holed:
    /// the cup radius, since the ball drops when its centre is over the hole.
    pub capture_radius_mm: f64,
    /// Covariance of the measured cup centre on the green, mm² (zero: taken as exact). A ball
    /// last seen where it vanished (continuous capture sees it up to the hole) may lie a few of
    /// its standard deviations from the measured centre and still have dropped.
    pub cup_cov_mm2: [[f64; 2]; 2],
}

/// A vanished ball whose line passes within the capture radius plus this many standard
/// deviations of the measured cup's position (along the offset) of the measured centre has
/// dropped: one-sided, 3 σ leaves a 0.1 % chance that a cup measured that far off is the
/// explanation, when the only other way for a rolling ball to vanish mid-view is to be hidden.
pub const VANISH_CUP_SIGMAS: f64 = 3.0;

/// A ball that vanishes from the after-wait snaps while its last seen heading points within
/// this angle of the cup has dropped: the break of the green bends its line after the last
/// rolling snap, so the heading alone need not run over the hole, but a ball cannot leave the
/// cameras' view (metres beyond the cup) that close to the line to the cup.
pub const VANISH_CONE_RAD: f64 = 0.2;

/// How densely the path spline is sampled when looking for the closest approach.
const POLYLINE_SAMPLES: usize = 400;

fn horizontal(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Closest point to `c` on segment `a`–`b`, in XY (Z interpolated along).
fn closest_on_segment(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let s = if len2 > 0.0 {
        (((c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [
        a[0] + s * (b[0] - a[0]),
        a[1] + s * (b[1] - a[1]),
        a[2] + s * (b[2] - a[2]),
    ]
}

/// Closest point of a polyline to `c` (horizontally).
pub fn closest_point(poly: &[PathPoint], c: [f64; 3]) -> Option<[f64; 3]> {
    match poly {
        [] => None,
        [p] => Some(p.p_mm),
        _ => poly
            .windows(2)
            .map(|w| closest_on_segment(w[0].p_mm, w[1].p_mm, c))
            .min_by(|a, b| horizontal(*a, c).total_cmp(&horizontal(*b, c))),
    }
}

/// Read the outcome of a putt from its track.
pub fn analyse(track: &BallTrack, hole: &HoleGeometry) -> PuttOutcome {
    let cup = hole.cup_mm;
    let start = hole.start_mm;
    // Unit putt direction and its right-hand normal on the green (+X right, +Y forward).
    let (ux, uy) = {
        let dx = cup[0] - start[0];
        let dy = cup[1] - start[1];
        let l = dx.hypot(dy);
        if l > 0.0 {
            (dx / l, dy / l)
        } else {
            (0.0, 1.0)
        }
    };
    let lateral = |p: [f64; 3]| (p[0] - cup[0]) * uy - (p[1] - cup[1]) * ux;
    let along = |p: [f64; 3]| (p[0] - cup[0]) * ux + (p[1] - cup[1]) * uy;

    let poly = track.polyline(POLYLINE_SAMPLES);
    let mut closest = closest_point(&poly, cup).unwrap_or(start);

    if track.vanished {
        // The ball left the after-wait snaps. Follow its last heading on: if that line runs
        // over the hole the ball dropped (the cup is black, the ball white), else it rolled out
        // of view.
        let len = track.length_mm();
        let end = track.at(len);
        let before = track.at(len - 1e-3 * len.max(1e-3));
        let dir = [end[0] - before[0], end[1] - before[1]];
        let dl = dir[0].hypot(dir[1]);
        let ahead = if dl > 0.0 {
            let reach = 2.0 * horizontal(end, cup) + 1.0;
            [
                end[0] + dir[0] / dl * reach,
                end[1] + dir[1] / dl * reach,
                end[2],
            ]
        } else {
            end
        };
        let on_ray = closest_on_segment(end, ahead, cup);
        let to_cup = [cup[0] - end[0], cup[1] - end[1]];
        let off_line = if dl > 0.0 && to_cup[0].hypot(to_cup[1]) > 0.0 {
            let cross = dir[0] * to_cup[1] - dir[1] * to_cup[0];
            let dot = dir[0] * to_cup[0] + dir[1] * to_cup[1];
            cross.atan2(dot).abs()
        } else {
            0.0
        };
        // The cup's own uncertainty along the offset from its measured centre.
        let off = [on_ray[0] - cup[0], on_ray[1] - cup[1]];
        let lo = off[0].hypot(off[1]);
        let c = hole.cup_cov_mm2;
        let var = if lo > 0.0 {
            let n = [off[0] / lo, off[1] / lo];
            n[0] * (c[0][0] * n[0] + c[0][1] * n[1]) + n[1] * (c[1][0] * n[0] + c[1][1] * n[1])
        } else {
            0.0
        };
        let margin = VANISH_CUP_SIGMAS * var.max(0.0).sqrt();
        if lo <= hole.capture_radius_mm + margin || off_line <= VANISH_CONE_RAD {
            return PuttOutcome::holed_at(cup);
        }
        if horizontal(on_ray, cup) < horizontal(closest, cup) {
            closest = on_ray;
        }
        return PuttOutcome {
            result: PuttResult::Lost,
            closest_distance_mm: horizontal(closest, cup),
            lateral_mm: lateral(closest),
            closest_mm: closest,
            rest_mm: None,
            rest_distance_mm: None,
            along_mm: None,
        };
    }

    let rest = track
        .rest
        .map(|r| r.p_mm)
        .or_else(|| poly.last().map(|p| p.p_mm));
    PuttOutcome {
        result: PuttResult::Missed,
        closest_distance_mm: horizontal(closest, cup),
        lateral_mm: lateral(closest),
        closest_mm: closest,
        rest_distance_mm: rest.map(|r| horizontal(r, cup)),
        along_mm: rest.map(along),
        rest_mm: rest,
    }
}
