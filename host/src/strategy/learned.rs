//! The learned green: a slope field, the green's speed and the robot's strike scatter, fitted
//! to every tracked putt of a session, and the planner that putts on it.
//!
//! **Slope field.** The height over the putted area is a tilt (a constant gradient) plus
//! Gaussian bumps on a square lattice, spaced at [`LATTICE_PER_LENGTH`] of the green's
//! undulation length and as wide as [`BUMP_PER_LENGTH`] of it, each bump's height drawn a
//! priori from a normal whose spread makes the field's slope as rough as the operator's priors
//! say the green is ([`GreenPrior`]). A constant error of the rolling resistance (the Stimp
//! reading's) is fitted with it.
//!
//! **What a putt tells it.** The whole filtered path, not the filter's own reading of the
//! slope: for a window of the rolling phase centred on a sample at `t` and reaching `Δ` either
//! side, the second difference `P(t − Δ) + P(t + Δ) − 2·P(t)` of the observed positions is
//! exactly the ball's acceleration integrated against the triangle `Δ − |s − t|`. The
//! acceleration of a rolling ball is `−a·v̂ − 5/7·g·∇h` (rolling resistance along its motion,
//! the slope's pull), and along the path the ball really took, that integral is linear in
//! every weight of the model. So each window is one linear observation (two, x and y) with the
//! variance of the three positions it is made of, and one Bayesian linear regression fits the
//! field and the green's speed together, with the posterior covariance for its uncertainty.
//! The three positions are read from the triangulated stereo points near each node, with
//! their covariance (not from the smoothed path, which on hills shows less bending than the
//! ball had at the scale of a window); a putt logged without its points falls back to the
//! smoothed path, with an allowance for what it misses.
//!
//! **Strike scatter.** Each putt's launch as the filter measured it, against the stroke
//! planned: the launch direction's error (face angle and turn) and the launch speed's ratio to
//! what the putter table predicted. Their means correct the putter's launch relation; their
//! spreads (after a few putts' worth of prior) are the scatter the planner plans under.
//!
//! **The model's own scatter.** Before a putt is learned, the model rolls it on from its first
//! rolling sample, over the cup as the real ball went (a ball too fast over the hole rides the
//! lip slower). For a miss it notes how far from the real rest that roll stops, along the roll
//! and across it, as the launch speed share and direction that error amounts to; for a putt
//! that dropped, how far its line passes from the cup's centre, as a direction (the speed is
//! not seen). The RMS of the last twenty is the model's own scatter, and the planner plans
//! under it and the strike's together: where the model is unsure of the green, a line that
//! holds only if the model is right is not chosen.
//!
//! **Another green.** A model brought from a file is on probation for its first putts: their
//! windows are compared with what it predicts, against the windows' variance and the model's
//! own posterior variance. If they disagree far beyond both, the model is of another green
//! and is reset to this session's putts alone.
//!
//! With no putts yet the model is the operator's prior: a plane of no tilt at the operator's
//! Stimp, and the putter table's launch relation.

use std::f64::consts::FRAC_PI_2;

use serde::{Deserialize, Serialize};

use super::green_model::{ModelPhysics, SlopeGrid, SKID_MU};
use super::planner::{
    flat_speed_for, plan_from_pose, rolling_resistance_mm_s2, wrap, GreenPose, Launch,
    PlannerConfig, Scatter, G_MM_S2,
};
use super::{PutterTable, MM_PER_IN};
use crate::putt_log::Roll;

/// Lattice spacing of the bumps as a fraction of the undulation length: fine enough that the
/// sum of bumps is a smooth field with no ripple at the lattice's scale.
pub const LATTICE_PER_LENGTH: f64 = 0.6;
/// Bump σ as a fraction of the undulation length.
pub const BUMP_PER_LENGTH: f64 = 0.8;
/// Area the bumps cover, green frame, mm (beyond it, the tilt alone).
pub const AREA_MM: [f64; 4] = [-5_000.0, 5_000.0, -2_500.0, 11_000.0];
/// Smallest lattice spacing, mm (bounds the model's size on a green of very short undulations).
const MIN_SPACING_MM: f64 = 250.0;
/// Half-width Δ of a path window, s: 0.4 m of roll either side at a metre a second, short
/// enough to see hills of half a metre (windows advance by Δ: half as many again as at 0.6 s).
/// Measured on the rough green's one-green sessions (`--sessions 4 --seed 11`, 80 holes each,
/// first try over holes 21+): 78.3 / 82.1 / 75.0 / 74.6 % at Δ = 0.3 / 0.4 / 0.5 / 0.6 s.
pub const WINDOW_HALF_S: f64 = 0.4;
/// Half-width of the stretch of triangulated points that tells where the ball was at one node
/// of a window, s: a fifth of a second each side (two dozen points at 60 pairs a second), half
/// the window's Δ, so that neighbouring nodes share no points; the acceleration over it is
/// carried in the window's rows, and what is left (its change across the stretch) is a
/// fraction of a millimetre.
const NODE_HALF_S: f64 = 0.2;
/// Fewest triangulated points a node is read from.
const NODE_MIN_POINTS: usize = 4;
/// The skid ends by 2·v₀ / (7·μ·g) (slip falls at 7/2·μg from v₀); windows start after it
/// at this low a sliding friction, so that no skid is in them at any friction a green has
/// (Penner 2002 gives μ = 0.2–0.3).
const SKID_MU_LOW: f64 = 0.15;
/// Windows must keep the ball at least this fast, mm/s (a nearly stopped ball's motion is no
/// longer the rolling model's).
const MIN_SPEED_MM_S: f64 = 120.0;
/// Windows keep this far outside the cup's rim, mm: a ball over the hole is not on the green.
const CUP_CLEARANCE_MM: f64 = 40.0;
/// A putt tells the launch speed only if its roll is watched this long after the first
/// rolling sample, s: the smoothed speed there needs the frames after it. Short putts that
/// drop within a second read low (learned tour green, 100 holes of seed 5, the launch shown
/// against the simulated putter's: median 0.85 for rolls watched under 0.5 s on, 0.91 for
/// 0.5–1 s, 0.99–1.02 beyond).
const SPEED_WATCH_S: f64 = 1.0;
/// A launch shown at more than twice (or less than half) the speed its stroke was planned to
/// give is a tracking fault, not the putter: it is not learned. One such ratio among a
/// hundred putts would otherwise move the learned launch relation, and the scatter planned
/// under, by as much as the fault is large.
const MAX_SPEED_RATIO: f64 = 2.0;

/// Whether a launch's ratio to what its stroke was expected to give is one a putter could
/// give ([`MAX_SPEED_RATIO`]).
fn plausible_speed_ratio(r: f64) -> bool {
    (1.0 / MAX_SPEED_RATIO..=MAX_SPEED_RATIO).contains(&r)
}
/// Rolls shorter than this teach their stroke's launch from where they stopped, mm: a roll of
/// a metre and a half is over in about two seconds on a green of Stimp 10.
pub const SHORT_ROLL_MM: f64 = 1_500.0;
/// Likewise a launch direction more than 5° off the stroke's line: ten times the face's spread
/// of the loosest putter grip (0.55°, 1 σ, the simulated gripper's, a good amateur's).
const MAX_DIRECTION_ERROR_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// 1 σ of what the rolling model leaves out of one window, mm (the green's grain and bumps
/// shorter than the lattice resolves, the smoother's own bending): the measured spread of
/// windows against the simulator's true field, above the positions' own noise.
const WINDOW_MODEL_SIGMA_MM: f64 = 1.5;
/// Share of the undulations' pull over a window that the smoothed path does not show
/// faithfully (see [`GreenModel::window_rows`]): measured on the simulator's rough green.
const UNDULATION_SHARE: f64 = 1.2;
/// Half the span of samples a replayed roll's first velocity is read over, s.
const REPLAY_HALF_SPAN_S: f64 = 0.2;
/// The model's own scatter is taken over this many of its latest putts: enough for a spread
/// to a sixth of itself (1/√(2n)), few enough to follow the model as it learns.
const OWN_ERROR_PUTTS: usize = 20;
/// And is not used until this many putts have shown it.
const MIN_OWN_ERRORS: usize = 3;
/// A rest this far from where the model rolls the putt is a tracking fault, not the model's
/// error, mm: a 2 % side slope breaks a dying 4 m putt at Stimp 10 by about a metre
/// (5/7·g·0.02·T²/2 with T = 3.8 s), and this is half as much again.
const MAX_OWN_ERROR_MM: f64 = 1_500.0;
/// The gate on a window: χ² of two degrees of freedom at p = 0.001.
const GATE_CHI2: f64 = 13.8;
/// No green's slope is steeper than this where a ball is putted (the steepest the tour preset
/// has, at its false front, is 5 %).
const MAX_GRADE: f64 = 0.08;
/// The smoothed path's worst-direction 1 σ overstates the error of a window's combination of
/// three positions: on a plane (the simulator's, where the truth is known) the windows'
/// spread about the true field is half of what those σ give.
const POSITION_SIGMA_SHARE: f64 = 0.5;
/// Prior 1 σ of the friction error as a grade (0.02: about ±25 % of a Stimp 10 green's
/// rolling resistance).
const PRIOR_FRICTION: f64 = 0.02;
/// Prior scatter and its weight in putts.
const PRIOR_DIRECTION_SIGMA_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;
const PRIOR_SPEED_SIGMA: f64 = 0.03;
const PRIOR_PUTTS: f64 = 3.0;
/// Putts of a loaded model's probation. Each of their windows is set against what the model
/// predicts of it: its χ², its two rows' squared residuals over their variance and the
/// model's, counted up to `PROBATION_WINDOW_CAP`. A loaded model is judged to be of another
/// green when the sum passes the χ² quantile at p = 0.001 for as many residuals (at least
/// six, or all its putts gave).
pub const PROBATION_PUTTS: usize = 2;
/// One-sided standard normal quantile of the probation's test: p = 0.001.
const PROBATION_Z: f64 = 3.09;
/// Fewest window residuals the probation decides on before its last putt.
const PROBATION_MIN_ROWS: usize = 6;
/// The most one window adds to the probation's sum: χ² of two degrees of freedom at
/// p = 0.01 (−2·ln 0.01). A window of the model's own green passes it only where the
/// tracking erred or the ball crossed a hill the model had not seen, a few windows of a putt
/// at most; uncapped, two such windows of one putt (χ² 30–90 each) outweighed the four that
/// bore the model out and threw away a model of the same green. Another green's windows are
/// off, most of them, and it takes three capped windows in six, or four in twelve, alongside
/// windows as the model predicts them, to pass the quantile.
const PROBATION_WINDOW_CAP: f64 = 9.21;

/// The `z`-quantile of χ² with `n` degrees of freedom, by the Wilson–Hilferty cube-root
/// normal approximation (Wilson & Hilferty 1931; within about 1 % of the exact quantile from
/// n = 5 at p = 0.001, 2 % above it at n = 2: 14.1 against 13.8).
fn chi2_quantile(n: usize, z: f64) -> f64 {
    let n = n.max(1) as f64;
    let c = 2.0 / (9.0 * n);
    n * (1.0 - c + z * c.sqrt()).powi(3)
}
/// Share of gravity that pulls a rolling sphere down a slope (I = 2/5·m·r²).
const ROLL_SHARE: f64 = 5.0 / 7.0;

/// What the operator believes of the green before any putt: the spread of its overall tilt,
/// of its undulations' slope, and their length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GreenPrior {
    /// 1 σ of each component of the tilt, as a gradient.
    pub tilt: f64,
    /// 1 σ of each component of the undulations' slope, as a gradient.
    pub undulation: f64,
    /// The undulations' correlation length, mm.
    pub length_mm: f64,
}

impl Default for GreenPrior {
    /// The ball filter's default priors: a 1 % fall, half a percent of undulation over half a
    /// metre.
    fn default() -> Self {
        Self::from_filter(&crate::tracking::filter::FilterConfig::default())
    }
}

impl GreenPrior {
    /// The same priors the ball filter rolls under (its pulls are 5/7·g·grade).
    pub fn from_filter(f: &crate::tracking::filter::FilterConfig) -> Self {
        let k = ROLL_SHARE * G_MM_S2;
        GreenPrior {
            tilt: (f.tilt_sigma_mm_s2 / k).max(0.002),
            undulation: (f.undulation_sigma_mm_s2 / k).max(0.001),
            length_mm: f.undulation_length_mm.max(1.0),
        }
    }
}

/// One putt as the model keeps it: the rolling path in the green frame, and what the strike
/// did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PuttSeen {
    /// Samples `[t_s, x_mm, y_mm, sigma_mm, speed_mm_s]`, green frame, from the launch.
    pub path: Vec<[f64; 5]>,
    /// Launch speed the filter measured, mm/s (0 when it found none).
    pub launch_mm_s: f64,
    /// The cup centre, green frame, when it was near the path.
    pub cup_mm: Option<[f64; 2]>,
    /// Launch direction error, radians (left positive), and launch speed ratio to the stroke's
    /// prediction.
    pub direction_error_rad: Option<f64>,
    pub speed_ratio: Option<f64>,
    /// Windows of the path the gate refused when the putt was learned (their indices).
    #[serde(default)]
    pub rejected: Vec<usize>,
    /// The stereo points of the roll as triangulated, `[t_s, x_mm, y_mm, cxx, cxy, cyy]`
    /// (green frame, covariance in mm²), in time order; empty for a putt logged before they
    /// were kept, whose windows are taken from the smoothed path alone.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub raw: Vec<[f64; 6]>,
}

/// A putt's triangulated points in the green frame of `pose`, in time order.
fn raw_in_green(raw: &[crate::putt_log::RawPoint], pose: GreenPose) -> Vec<[f64; 6]> {
    let (s, c) = pose.heading_rad.sin_cos();
    let mut out: Vec<[f64; 6]> = raw
        .iter()
        .map(|r| {
            let p = pose.to_green([r.x_mm, r.y_mm]);
            // R Σ Rᵀ with R the base-to-green rotation.
            let [[a, b], [_, d]] = r.cov_mm2;
            let xx = c * c * a - 2.0 * c * s * b + s * s * d;
            let xy = c * s * (a - d) + (c * c - s * s) * b;
            let yy = s * s * a + 2.0 * c * s * b + c * c * d;
            // Rounded as the putt log keeps them (0.1 ms, 0.01 mm, 0.01 mm²), which keeps a
            // saved model's file compact.
            let q = |v: f64, k: f64| (v * k).round() / k;
            [
                q(r.t_s, 1e4),
                q(p[0], 100.0),
                q(p[1], 100.0),
                q(xx, 100.0),
                q(xy, 100.0),
                q(yy, 100.0),
            ]
        })
        .filter(|r| r.iter().all(|v| v.is_finite()) && r[3] > 0.0 && r[5] > 0.0)
        .collect();
    out.sort_by(|a, b| a[0].total_cmp(&b[0]));
    out
}

/// A node of a window read from the triangulated points: the position, its covariance (mm²),
/// and `q` (s²), the share of the ball's acceleration at the node that the reading holds.
type Node = ([f64; 2], [[f64; 2]; 2], f64);

/// Where the ball was at `t` from the triangulated points within [`NODE_HALF_S`] of it: a
/// straight line in time fitted to each coordinate by least squares and read at `t`, and that
/// reading's covariance (mm²) from the points' own. A line reproduces a path's position and
/// velocity exactly, so with weights `wᵢ` on points `uᵢ` from `t` the reading is
/// `P(t) + ½·A(t)·Σ wᵢ·uᵢ²` to second order: the acceleration enters with the known `q = Σ
/// wᵢ·uᵢ²`, which the window's rows carry (it is linear in the weights like the rest).
/// `None` with too few points, or with points on one side of `t` only.
fn raw_node(raw: &[[f64; 6]], t: f64) -> Option<Node> {
    let lo = raw.partition_point(|r| r[0] < t - NODE_HALF_S);
    let hi = raw.partition_point(|r| r[0] <= t + NODE_HALF_S);
    let pts = raw.get(lo..hi)?;
    let n = pts.len();
    if n < NODE_MIN_POINTS {
        return None;
    }
    let ubar = pts.iter().map(|r| r[0] - t).sum::<f64>() / n as f64;
    let ss: f64 = pts.iter().map(|r| (r[0] - t - ubar).powi(2)).sum();
    if ubar.abs() > 0.5 * NODE_HALF_S || ss <= 0.0 {
        return None;
    }
    let (mut p, mut c, mut q) = ([0.0; 2], [[0.0; 2]; 2], 0.0);
    for r in pts {
        // The point's weight in the line's value at t.
        let u = r[0] - t;
        let w = 1.0 / n as f64 - ubar * (u - ubar) / ss;
        p[0] += w * r[1];
        p[1] += w * r[2];
        c[0][0] += w * w * r[3];
        c[0][1] += w * w * r[4];
        c[1][1] += w * w * r[5];
        q += w * u * u;
    }
    c[1][0] = c[0][1];
    Some((p, c, q))
}

/// Fewest triangulated points a rolling state is read from, and the least share of the span
/// they must cover either side of its time.
const STATE_MIN_POINTS: usize = 8;
const STATE_MIN_REACH: f64 = 0.5;

/// Where the ball was at `t` and how fast it went, from the triangulated points within
/// `half_s` of it: `P + V·u + ½·A·u²` in `u = tᵢ − t` fitted to the points by generalised least
/// squares, each point weighted by the inverse of its own covariance (a point's depth is far
/// less sure than its bearing, and the fit leans on what each point is sure of). Green frame,
/// mm and mm/s. The smoothed path is no substitute: over undulations its filter can follow
/// only with lag, and in the first half second of the roll it reads the speed a few percent
/// high (the simulator's rough green); the points alone are unbiased. `None` with fewer than
/// [`STATE_MIN_POINTS`], with points not reaching [`STATE_MIN_REACH`] of the span either side,
/// or a degenerate fit.
fn raw_state(raw: &[[f64; 6]], t: f64, half_s: f64) -> Option<([f64; 2], [f64; 2])> {
    let lo = raw.partition_point(|r| r[0] < t - half_s);
    let hi = raw.partition_point(|r| r[0] <= t + half_s);
    let pts = raw.get(lo..hi)?;
    let reach = STATE_MIN_REACH * half_s;
    if pts.len() < STATE_MIN_POINTS
        || pts.first().is_none_or(|r| r[0] > t - reach)
        || pts.last().is_none_or(|r| r[0] < t + reach)
    {
        return None;
    }
    // Unknowns [Px, Py, Vx, Vy, Ax, Ay]; point i reads H·x with H = [I, u·I, ½u²·I].
    let mut a = [0.0; 36];
    let mut b = [0.0; 6];
    for r in pts {
        let u = r[0] - t;
        let det = r[3] * r[5] - r[4] * r[4];
        if det.is_nan() || det <= 0.0 {
            continue;
        }
        let w = [[r[5] / det, -r[4] / det], [-r[4] / det, r[3] / det]];
        let basis = [1.0, u, 0.5 * u * u];
        for (bi, fi) in basis.iter().enumerate() {
            for (ci, wc) in w.iter().enumerate() {
                let row = 2 * bi + ci;
                b[row] += fi * (wc[0] * r[1] + wc[1] * r[2]);
                for (bj, fj) in basis.iter().enumerate() {
                    for (cj, wcc) in wc.iter().enumerate() {
                        a[row * 6 + 2 * bj + cj] += fi * fj * wcc;
                    }
                }
            }
        }
    }
    let x = cholesky_solve(&a, &b, 6)?;
    x.iter()
        .all(|v| v.is_finite())
        .then(|| ([x[0], x[1]], [x[2], x[3]]))
}

/// The end of the skid by 2·v₀ / (7·μ·g) at a low sliding friction, s after the launch.
fn roll_starts_s(launch_mm_s: f64) -> f64 {
    if launch_mm_s > 0.0 {
        2.0 * launch_mm_s / (7.0 * SKID_MU_LOW * G_MM_S2)
    } else {
        0.5
    }
}

/// The first sample of a logged path surely rolling and still fast, with a sample either side.
fn early_rolling(path: &[crate::putt_log::FilteredSample], launch_mm_s: f64) -> Option<usize> {
    let t = roll_starts_s(launch_mm_s);
    (1..path.len().saturating_sub(1))
        .find(|&k| path[k].t_s >= t)
        .filter(|&k| path[k].speed_mm_s >= 2.0 * MIN_SPEED_MM_S && path[k].speed_mm_s.is_finite())
}

/// A window's two sparse rows (x and y; index, value), its observation and its variance.
type WindowRows = ([Vec<(usize, f64)>; 2], [f64; 2], f64);

/// One window of a path: the second difference and the samples it integrates over.
#[derive(Debug, Clone, PartialEq)]
struct Window {
    /// `P(t − Δ) + P(t + Δ) − 2·P(t)`, green frame, mm.
    y: [f64; 2],
    /// Its variance per component, mm² (a window of the smoothed path).
    var: f64,
    /// Its covariance, mm², from the triangulated points (a window of the raw points; then
    /// `var` is unused).
    cov: Option<[[f64; 2]; 2]>,
    /// `(position, direction of motion, weight s²)` of each sample in the window.
    samples: Vec<([f64; 2], [f64; 2], f64)>,
}

/// The windows of one putt's rolling phase. The logged path is decimated from the camera's
/// frames, so its samples are not evenly spaced: a window is the samples `a < m < b` nearest
/// `t − Δ`, `t`, `t + Δ`, and with `h₁ = t_m − t_a`, `h₂ = t_b − t_m` the combination
/// `(h₂·P_a + h₁·P_b − (h₁ + h₂)·P_m) / ((h₁ + h₂)/2)` is exactly the acceleration integrated
/// against a tent that rises from `t_a` to `t_m` and falls to `t_b` (for even spacing, the
/// second difference against the triangle `Δ − |s − t|`).
fn windows(seen: &PuttSeen, cup_radius_mm: f64) -> Vec<Window> {
    let path = &seen.path;
    if path.len() < 3 {
        return Vec::new();
    }
    let t_roll = roll_starts_s(seen.launch_mm_s);
    let near_cup = |p: &[f64; 5]| {
        seen.cup_mm
            .is_some_and(|c| (p[1] - c[0]).hypot(p[2] - c[1]) < cup_radius_mm + CUP_CLEARANCE_MM)
    };
    let usable =
        |p: &[f64; 5]| p[4] >= MIN_SPEED_MM_S && p.iter().all(|v| v.is_finite()) && !near_cup(p);
    // The sample nearest time `t` at or after index `from`.
    let nearest = |t: f64, from: usize| -> usize {
        let mut k = from;
        while k + 1 < path.len() && (path[k + 1][0] - t).abs() <= (path[k][0] - t).abs() {
            k += 1;
        }
        k
    };
    let mut out = Vec::new();
    // Windows read from the points reach NODE_HALF_S beyond their first and last nodes: those
    // stretches must be rolling, fast and clear of the cup too.
    let reach = if seen.raw.is_empty() {
        0.0
    } else {
        NODE_HALF_S
    };
    let Some(mut a) = path.iter().position(|p| p[0] >= t_roll + reach) else {
        return out;
    };
    loop {
        // A window needs two samples after its first: none past the path's end.
        if a + 2 >= path.len() {
            break;
        }
        let m = nearest(path[a][0] + WINDOW_HALF_S, a + 1);
        let b = nearest(path[m][0] + WINDOW_HALF_S, m + 1);
        if !(a < m && m < b && b < path.len()) {
            break;
        }
        let (ta, tm, tb) = (path[a][0], path[m][0], path[b][0]);
        let (h1, h2) = (tm - ta, tb - tm);
        let ok = h1 > 0.0
            && h2 > 0.0
            && h1.max(h2) < 2.0 * h1.min(h2)
            && path[a..=b].iter().all(usable)
            && path
                .iter()
                .filter(|p| p[0] >= ta - reach && p[0] <= tb + reach)
                .all(usable)
            && path.last().is_some_and(|p| p[0] >= tb + reach);
        let norm = 2.0 / (h1 + h2);
        // With the triangulated points: the three positions read from them (none of the
        // smoother's bending); without: the smoothed path's samples.
        let nodes = if seen.raw.is_empty() {
            None
        } else {
            match (
                raw_node(&seen.raw, ta),
                raw_node(&seen.raw, tm),
                raw_node(&seen.raw, tb),
            ) {
                (Some(na), Some(nm), Some(nb)) => Some((na, nm, nb)),
                _ => None,
            }
        };
        let ok = ok && (seen.raw.is_empty() || nodes.is_some());
        if ok {
            let (pa, pb, pm) = (path[a], path[b], path[m]);
            let (y, cov) = match nodes {
                Some(((qa, ca, _), (qm, cm, _), (qb, cb, _))) => {
                    let y = [
                        norm * (h2 * qa[0] + h1 * qb[0] - (h1 + h2) * qm[0]),
                        norm * (h2 * qa[1] + h1 * qb[1] - (h1 + h2) * qm[1]),
                    ];
                    let (wa, wb, wm) = (
                        (norm * h2).powi(2),
                        (norm * h1).powi(2),
                        (norm * (h1 + h2)).powi(2),
                    );
                    let e = |i: usize, j: usize| wa * ca[i][j] + wb * cb[i][j] + wm * cm[i][j];
                    (y, Some([[e(0, 0), e(0, 1)], [e(1, 0), e(1, 1)]]))
                }
                None => (
                    [
                        norm * (h2 * pa[1] + h1 * pb[1] - (h1 + h2) * pm[1]),
                        norm * (h2 * pa[2] + h1 * pb[2] - (h1 + h2) * pm[2]),
                    ],
                    None,
                ),
            };
            let var = POSITION_SIGMA_SHARE
                * POSITION_SIGMA_SHARE
                * norm
                * norm
                * (h2 * h2 * pa[3] * pa[3]
                    + h1 * h1 * pb[3] * pb[3]
                    + (h1 + h2) * (h1 + h2) * pm[3] * pm[3])
                + WINDOW_MODEL_SIGMA_MM * WINDOW_MODEL_SIGMA_MM;
            let mut samples: Vec<([f64; 2], [f64; 2], f64)> = (a..=b)
                .map(|k| {
                    let (lo, hi) = (k.saturating_sub(1).max(a), (k + 1).min(b));
                    let d = [path[hi][1] - path[lo][1], path[hi][2] - path[lo][2]];
                    let l = d[0].hypot(d[1]).max(1e-9);
                    let t = path[k][0];
                    let tent = if t <= tm {
                        h2 * (t - ta)
                    } else {
                        h1 * (tb - t)
                    };
                    // Trapezoid weights over uneven samples.
                    let span = 0.5 * (path[hi][0] - path[lo][0]);
                    (
                        [path[k][1], path[k][2]],
                        [d[0] / l, d[1] / l],
                        norm * tent * span,
                    )
                })
                .collect();
            if let Some(((_, _, sa), (_, _, sm), (_, _, sb))) = nodes {
                // What each node's reading holds of the acceleration there (see
                // [`raw_node`]), in the window's combination: three more terms of the same
                // form as the tent's.
                let (first, mid, last) = (samples[0], samples[m - a], samples[b - a]);
                samples.push((first.0, first.1, 0.5 * norm * h2 * sa));
                samples.push((last.0, last.1, 0.5 * norm * h1 * sb));
                samples.push((mid.0, mid.1, -0.5 * norm * (h1 + h2) * sm));
            }
            out.push(Window {
                y,
                var,
                cov,
                samples,
            });
        }
        a = m;
    }
    out
}

/// The learned green and strike.
#[derive(Debug, Clone, PartialEq)]
pub struct GreenModel {
    pub prior: GreenPrior,
    /// The operator's Stimp reading, ft.
    pub stimp_ft: f64,
    /// Lattice: lower-left centre, spacing, counts, bump σ (mm).
    origin: [f64; 2],
    spacing: f64,
    nx: usize,
    ny: usize,
    sigma: f64,
    /// Normal equations over every weight (row-major n × n, the prior's precision on the
    /// diagonal) and right-hand side; weights: tilt x, tilt y, friction, then the bumps.
    ata: Vec<f64>,
    atb: Vec<f64>,
    weights: Vec<f64>,
    /// The factor of the last fit (for the gate and the probation).
    factor: Option<Factor>,
    /// Windows the gate refused.
    pub rejected: usize,
    /// Weights some window has touched (the others keep their prior and play no part).
    touched: Vec<bool>,
    /// Every putt learned, in order (what a saved model holds).
    pub seen: Vec<PuttSeen>,
    /// Windows fitted.
    pub samples: usize,
    /// Putts still on probation, and their windows' normalised squared residuals (each window
    /// capped at [`PROBATION_WINDOW_CAP`]) and count.
    probation: usize,
    probation_chi2: f64,
    probation_n: usize,
    /// The same sum with no window capped, for the operator's message.
    probation_raw: f64,
    /// The putts of this session (since the model was made or loaded).
    session_from: usize,
    /// Messages for the operator not yet shown (a reset).
    pub notices: Vec<String>,
    /// What the robot's strokes have shown at the short end of each swing speed.
    short_strokes: Vec<ShortStrokes>,
    /// Launches of short strokes, read from how far they rolled.
    stroke_launches: Vec<StrokeLaunches>,
    /// The model's own errors on the session's latest `OWN_ERROR_PUTTS` putts, each noted
    /// before the putt was learned ([`GreenModel::note_prediction`],
    /// [`GreenModel::note_holed`]): the launch speed's share (not known for a holed putt) and
    /// the launch direction (radians) that would have moved the model's roll to the real one.
    own_errors: Vec<(Option<f64>, f64)>,
    /// What the model's errors on the session's latest `OWN_ERROR_PUTTS` missed strokes as
    /// planned add to its errors on the rest of their rolls, each taken after the miss was
    /// learned ([`GreenModel::note_line_error`]): launch speed share and direction (radians).
    line_errors: Vec<[f64; 2]>,
}

/// The launches one stroke (swing speed and backswing) has given on short putts, each as its
/// ratio to the putter table's launch for the stroke. A short roll is over before the filter
/// reads its launch well (rolls watched under a second read 10–15 % slow), but
/// where it stopped tells the launch through the model: the speed whose roll on the model
/// stops as far from the start. The table's quadratic need not hold at its short end (the
/// simulated arm's 26-step backswing launches 17 % below it); each stroke learns its own.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StrokeLaunches {
    pub speed: u8,
    pub pitch_steps: i32,
    pub n: u32,
    /// Sum of the launches' ratios to the table's.
    pub sum_ratio: f64,
}

/// What the strokes of one swing speed have shown at the short end of the putter table. A
/// backswing too short for the swing to reach the putter's striking speed leaves the ball where
/// it lay, whatever the table's quadratic says of it (fitted over the whole range, it need not
/// hold at its end); a stroke seen to do that is not planned again, nor any shorter one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShortStrokes {
    pub speed: u8,
    /// The longest backswing, steps, seen to leave the ball where it lay.
    pub dead_up_to: Option<i32>,
    /// The shortest backswing seen to launch the ball.
    pub lowest_live: Option<i32>,
}

/// What learning a putt found.
#[derive(Debug, Clone, PartialEq)]
pub enum Learned {
    /// The putt was added.
    Added,
    /// The model disagreed with this session's putts beyond its uncertainty and was reset to
    /// them alone: the message for the operator.
    Reset(String),
}

impl GreenModel {
    /// A flat green at the operator's Stimp reading under the default priors.
    pub fn new(stimp_ft: f64) -> Self {
        Self::with_prior(stimp_ft, GreenPrior::default())
    }

    /// Nothing learned: the operator's Stimp reading and priors.
    pub fn with_prior(stimp_ft: f64, prior: GreenPrior) -> Self {
        let spacing = (prior.length_mm * LATTICE_PER_LENGTH).max(MIN_SPACING_MM);
        let [x0, x1, y0, y1] = AREA_MM;
        let nx = ((x1 - x0) / spacing).ceil() as usize + 1;
        let ny = ((y1 - y0) / spacing).ceil() as usize + 1;
        let n = 3 + nx * ny;
        let sigma = prior.length_mm * BUMP_PER_LENGTH;
        // A lattice of bumps of σ_b spaced s with weights of spread σ_w has a slope spread
        // per component of σ_w·√(π/2)/s (∫(∂φ/∂x)² dA = π/2 for a unit Gaussian bump).
        let bump_sd = prior.undulation * spacing * (2.0 / std::f64::consts::PI).sqrt();
        let mut ata = vec![0.0; n * n];
        for k in 0..n {
            let s = match k {
                0 | 1 => prior.tilt,
                2 => PRIOR_FRICTION,
                _ => bump_sd,
            };
            ata[k * n + k] = 1.0 / (s * s);
        }
        GreenModel {
            prior,
            stimp_ft,
            origin: [x0, y0],
            spacing,
            nx,
            ny,
            sigma,
            ata,
            atb: vec![0.0; n],
            weights: vec![0.0; n],
            touched: (0..n).map(|k| k < 3).collect(),
            factor: None,
            rejected: 0,
            seen: Vec::new(),
            samples: 0,
            probation: 0,
            probation_chi2: 0.0,
            probation_n: 0,
            probation_raw: 0.0,
            session_from: 0,
            notices: Vec::new(),
            short_strokes: Vec::new(),
            stroke_launches: Vec::new(),
            own_errors: Vec::new(),
            line_errors: Vec::new(),
        }
    }

    /// The same robot on a new green: nothing of the green is kept, but what the robot's own
    /// putts showed of the robot is. That is its strokes (which backswings launch the ball,
    /// and what the short ones give), and what its missed strokes as planned added to the
    /// model's error on the rest of their rolls ([`GreenModel::note_line_error`]), the
    /// errors [`GreenModel::line_gain`] weighs between the strike and a model that has seen
    /// the line once or twice. The strike's scatter is not carried: its launch direction, as
    /// the ball filter reads it from the first metre of the roll, holds that metre's break,
    /// which on another green was that green's. Nor are the model's own errors
    /// ([`GreenModel::own_scatter`]): they were of a model of another green.
    pub fn for_new_green(&self) -> GreenModel {
        let mut m = Self::with_prior(self.stimp_ft, self.prior);
        m.short_strokes = self.short_strokes.clone();
        m.stroke_launches = self.stroke_launches.clone();
        m.line_errors = self.line_errors.clone();
        m
    }

    /// Putts learned.
    pub fn putts(&self) -> usize {
        self.seen.len()
    }

    fn n(&self) -> usize {
        3 + self.nx * self.ny
    }

    /// The gradient's basis at `p`: (index, d/dw of ∇h) of every weight that moves it.
    fn basis(&self, p: [f64; 2], out: &mut Vec<(usize, [f64; 2])>) {
        out.clear();
        out.push((0, [1.0, 0.0]));
        out.push((1, [0.0, 1.0]));
        let s2 = self.sigma * self.sigma;
        let reach = 4.0 * self.sigma;
        let fx = (p[0] - self.origin[0]) / self.spacing;
        let fy = (p[1] - self.origin[1]) / self.spacing;
        let r = (reach / self.spacing).ceil() as i64;
        let (ci, cj) = (fx.round() as i64, fy.round() as i64);
        for j in (cj - r).max(0)..=(cj + r).min(self.ny as i64 - 1) {
            for i in (ci - r).max(0)..=(ci + r).min(self.nx as i64 - 1) {
                let c = [
                    self.origin[0] + i as f64 * self.spacing,
                    self.origin[1] + j as f64 * self.spacing,
                ];
                let d = [p[0] - c[0], p[1] - c[1]];
                let r2 = d[0] * d[0] + d[1] * d[1];
                if r2 > reach * reach {
                    continue;
                }
                // ∇φ = −φ·d/σ².
                let phi = (-0.5 * r2 / s2).exp();
                out.push((
                    3 + j as usize * self.nx + i as usize,
                    [-phi * d[0] / s2, -phi * d[1] / s2],
                ));
            }
        }
    }

    /// The modelled gradient (dz/dx, dz/dy) at `p`, green frame.
    pub fn gradient(&self, p: [f64; 2]) -> [f64; 2] {
        let mut b = Vec::new();
        self.basis(p, &mut b);
        b.iter().fold([0.0; 2], |g, (k, d)| {
            [
                g[0] + d[0] * self.weights[*k],
                g[1] + d[1] * self.weights[*k],
            ]
        })
    }

    /// The posterior 1 σ of the modelled grade per axis (RMS of the two) at `p`, green frame;
    /// `None` before the model is fitted.
    pub fn gradient_sigma(&self, p: [f64; 2]) -> Option<f64> {
        let f = self.factor.as_ref()?;
        let mut b = Vec::new();
        self.basis(p, &mut b);
        let row = |axis: usize| -> Vec<(usize, f64)> {
            b.iter()
                .map(|(i, d)| (*i, d[axis]))
                .filter(|(_, v)| *v != 0.0)
                .collect()
        };
        let (_, vx) = self.predict_row(f, &row(0));
        let (_, vy) = self.predict_row(f, &row(1));
        let v = 0.5 * (vx + vy);
        (v.is_finite() && v >= 0.0).then(|| v.sqrt())
    }

    /// The rolling resistance the model believes, mm/s².
    pub fn rolling_mm_s2(&self) -> f64 {
        let a = rolling_resistance_mm_s2(self.stimp_ft) + self.weights[2] * ROLL_SHARE * G_MM_S2;
        a.max(100.0)
    }

    /// The green's speed the model believes, as a Stimp reading, ft.
    pub fn stimp_learned_ft(&self) -> f64 {
        let v = super::planner::STIMP_RELEASE_MM_S;
        v * v / (2.0 * self.rolling_mm_s2() * super::planner::MM_PER_FT)
    }

    /// The two sparse rows of a window (x and y; index, value) and its observation, both
    /// divided by 5/7·g so that the weights are in grade units: the window's second difference
    /// with the operator's rolling resistance added back, against
    /// `−Σ w_k·(tilt + ε·v̂_k + ∇bumps(p_k))`.
    fn window_rows(&self, w: &Window) -> WindowRows {
        let k = ROLL_SHARE * G_MM_S2;
        let a0 = rolling_resistance_mm_s2(self.stimp_ft);
        let mut acc: std::collections::BTreeMap<usize, [f64; 2]> = Default::default();
        let mut z = [w.y[0] / k, w.y[1] / k];
        let mut b = Vec::new();
        for &(p, v, c) in &w.samples {
            z[0] += a0 * c * v[0] / k;
            z[1] += a0 * c * v[1] / k;
            let e = acc.entry(2).or_insert([0.0; 2]);
            e[0] -= c * v[0];
            e[1] -= c * v[1];
            self.basis(p, &mut b);
            for (i, d) in &b {
                let e = acc.entry(*i).or_insert([0.0; 2]);
                e[0] -= c * d[0];
                e[1] -= c * d[1];
            }
        }
        if let Some(c) = w.cov {
            // A window of the triangulated points: its full covariance (the points are far
            // surer across the cameras' line of sight than along it) with what the model
            // leaves out, in grade units; rows and observation whitened by its Cholesky
            // factor, so each is one observation of unit variance.
            let m2 = WINDOW_MODEL_SIGMA_MM * WINDOW_MODEL_SIGMA_MM;
            let (a, b, d) = (
                (c[0][0] + m2) / (k * k),
                c[0][1] / (k * k),
                (c[1][1] + m2) / (k * k),
            );
            let l11 = a.sqrt();
            let l21 = b / l11;
            let l22 = (d - l21 * l21).max(1e-30).sqrt();
            let white = |x: f64, y: f64| [x / l11, (y - l21 * x / l11) / l22];
            let zw = white(z[0], z[1]);
            let mut rx = Vec::with_capacity(acc.len());
            let mut ry = Vec::with_capacity(acc.len());
            for (i, v) in &acc {
                let r = white(v[0], v[1]);
                rx.push((*i, r[0]));
                ry.push((*i, r[1]));
            }
            return ([rx, ry], zw, 1.0);
        }
        let rx = acc.iter().map(|(i, v)| (*i, v[0])).collect();
        let ry = acc.iter().map(|(i, v)| (*i, v[1])).collect();
        // What the smoothed path cannot follow of the undulations: on the simulator's hilly
        // green the windows stray from the true field's by about the undulations' whole pull
        // over a window (25–35 mm at Δ = 0.6 s on the rough green, 5 mm on a plane; it scales as
        // Δ²).
        let floor = UNDULATION_SHARE * self.prior.undulation * WINDOW_HALF_S * WINDOW_HALF_S;
        ([rx, ry], z, w.var / (k * k) + floor * floor)
    }

    /// The magnitude of a window's observation in grade units before any whitening: its
    /// second difference with the operator's rolling resistance added back, over 5/7·g.
    fn window_pull(&self, w: &Window) -> f64 {
        let k = ROLL_SHARE * G_MM_S2;
        let a0 = rolling_resistance_mm_s2(self.stimp_ft);
        let mut z = [w.y[0] / k, w.y[1] / k];
        for &(_, v, c) in &w.samples {
            z[0] += a0 * c * v[0] / k;
            z[1] += a0 * c * v[1] / k;
        }
        z[0].hypot(z[1])
    }

    /// Learn one tracked putt: its filtered path (base frame of the putt, `pose` on the green),
    /// the cup (base frame) and the stroke's predicted launch speed.
    pub fn learn(
        &mut self,
        roll: &Roll,
        pose: GreenPose,
        cup_mm: Option<[f64; 2]>,
        predicted_launch_mm_s: f64,
    ) -> Learned {
        let path = roll
            .path
            .iter()
            .map(|s| {
                let p = pose.to_green([s.x_mm, s.y_mm]);
                [s.t_s, p[0], p[1], s.sigma_mm, s.speed_mm_s]
            })
            .collect();
        let launch = roll.launch.as_ref();
        let launch_mm_s = launch.map_or(0.0, |l| l.speed_mm_s);
        let raw = raw_in_green(&roll.raw, pose);
        // The launch speed the roll shows: the first rolling sample's speed taken back through
        // the rolling resistance to the end of the skid, and through the skid (a rolling ball
        // keeps 5/7 of its launch speed). The rolling speed is measured over many frames, far
        // better than the launch itself, which the filter extrapolates back from the first
        // few.
        let watched = |k: usize| {
            roll.path
                .last()
                .is_some_and(|l| l.t_s - roll.path[k].t_s >= SPEED_WATCH_S)
        };
        let shown = early_rolling(&roll.path, launch_mm_s)
            .filter(|&k| watched(k))
            .map(|k| {
                let t = roll.path[k].t_s;
                // Read from the triangulated points where there are enough (see
                // [`raw_state`]), else from the smoothed path.
                let v = raw_state(&raw, t, REPLAY_HALF_SPAN_S)
                    .map_or(roll.path[k].speed_mm_s, |(_, v)| v[0].hypot(v[1]));
                let a = self.rolling_mm_s2();
                let mut v0 = 1.4 * v;
                for _ in 0..4 {
                    let t_skid = 2.0 * v0 / (7.0 * SKID_MU * G_MM_S2);
                    v0 = 1.4 * (v + a * (t - t_skid).max(0.0));
                }
                v0
            });
        let seen = PuttSeen {
            path,
            launch_mm_s,
            cup_mm: cup_mm.map(|c| pose.to_green(c)),
            direction_error_rad: launch
                .map(|l| wrap(l.direction_rad - FRAC_PI_2))
                .filter(|e| e.abs() <= MAX_DIRECTION_ERROR_RAD),
            speed_ratio: shown
                .filter(|v| predicted_launch_mm_s > 0.0 && *v > 0.0)
                .map(|v| v / predicted_launch_mm_s)
                .filter(|&r| plausible_speed_ratio(r)),
            rejected: Vec::new(),
            raw,
        };
        self.learn_seen(seen)
    }

    /// The windows of a logged putt against a known field (the simulator's true green, say):
    /// for each, `[x, y]` of the observed window less what `truth` (gradient) and `a_true`
    /// (rolling resistance, mm/s²) give along the observed path, the window's assumed 1 σ
    /// (positions only, mm; RMS of its two components), `[x, y]` of the observed less this
    /// model's, and the window's first sample's y (green frame, mm). Where the first strays
    /// beyond the σ, the window does not show the roll faithfully. `smoothed_only` takes the
    /// windows from the smoothed path even when the triangulated points are there.
    pub fn window_residuals(
        &self,
        roll: &Roll,
        pose: GreenPose,
        cup_mm: Option<[f64; 2]>,
        truth: &dyn Fn([f64; 2]) -> [f64; 2],
        a_true: f64,
        smoothed_only: bool,
    ) -> Vec<[f64; 6]> {
        let seen = PuttSeen {
            path: roll
                .path
                .iter()
                .map(|s| {
                    let p = pose.to_green([s.x_mm, s.y_mm]);
                    [s.t_s, p[0], p[1], s.sigma_mm, s.speed_mm_s]
                })
                .collect(),
            launch_mm_s: roll.launch.as_ref().map_or(0.0, |l| l.speed_mm_s),
            cup_mm: cup_mm.map(|c| pose.to_green(c)),
            direction_error_rad: None,
            speed_ratio: None,
            rejected: Vec::new(),
            raw: if smoothed_only {
                Vec::new()
            } else {
                raw_in_green(&roll.raw, pose)
            },
        };
        let k = ROLL_SHARE * G_MM_S2;
        windows(&seen, protocol::golf::CUP_RADIUS_MM)
            .iter()
            .map(|w| {
                let mut t = [0.0; 2];
                let mut m = [0.0; 2];
                for &(p, v, c) in &w.samples {
                    let g = truth(p);
                    t[0] += c * (-a_true * v[0] - k * g[0]);
                    t[1] += c * (-a_true * v[1] - k * g[1]);
                    let gm = self.gradient(p);
                    let am = self.rolling_mm_s2();
                    m[0] += c * (-am * v[0] - k * gm[0]);
                    m[1] += c * (-am * v[1] - k * gm[1]);
                }
                [
                    w.y[0] - t[0],
                    w.y[1] - t[1],
                    w.cov.map_or(w.var, |c| 0.5 * (c[0][0] + c[1][1])).sqrt(),
                    w.y[0] - m[0],
                    w.y[1] - m[1],
                    w.samples[0].0[1],
                ]
            })
            .collect()
    }

    /// Learn one putt already in the green frame.
    pub fn learn_seen(&mut self, seen: PuttSeen) -> Learned {
        let ws = windows(&seen, protocol::golf::CUP_RADIUS_MM);
        let mut reset = None;
        // The factor is taken only on probation (it is put back below): the gate needs it.
        let probation = if self.probation > 0 {
            self.factor.take()
        } else {
            None
        };
        if let Some(f) = probation {
            self.probation -= 1;
            for w in &ws {
                let (rows, z, var) = self.window_rows(w);
                let mut chi2 = 0.0;
                for (row, zz) in rows.iter().zip(z) {
                    let (mean, pvar) = self.predict_row(&f, row);
                    chi2 += (zz - mean).powi(2) / (var + pvar);
                    self.probation_n += 1;
                }
                self.probation_raw += chi2;
                // NaN counts as the cap.
                self.probation_chi2 += if chi2 <= PROBATION_WINDOW_CAP {
                    chi2
                } else {
                    PROBATION_WINDOW_CAP
                };
            }
            self.factor = Some(f);
            let mean = self.probation_raw / self.probation_n.max(1) as f64;
            let beyond = self.probation_chi2 > chi2_quantile(self.probation_n, PROBATION_Z);
            // Judged on six rows at least, or on all the probation's putts gave: a putt over
            // hills may give a single window, and two such putts disagreeing by far more than
            // the quantile are as telling as six windows.
            let enough = self.probation_n >= PROBATION_MIN_ROWS
                || (self.probation == 0 && self.probation_n > 0);
            if enough && beyond {
                let message = format!(
                    "the green model disagrees with this green's first putts (their paths \
                     bend {:.1}× as far from its predictions as their uncertainty allows): it \
                     is of another green and is reset to this session's putts",
                    mean.sqrt()
                );
                let session: Vec<PuttSeen> = self.seen[self.session_from..].to_vec();
                let notices = std::mem::take(&mut self.notices);
                // What the putts showed of the robot, not of the green, survives the reset.
                *self = self.for_new_green();
                self.notices = notices;
                // The session's putts again, each gated against the fit of those before it
                // (the verdicts they had were against the model of the other green).
                for mut s in session {
                    s.rejected.clear();
                    self.add(s, true);
                    self.solve();
                }
                self.notices.push(message.clone());
                reset = Some(message);
            }
        }
        self.add(seen, true);
        self.solve();
        match reset {
            Some(m) => Learned::Reset(m),
            None => Learned::Added,
        }
    }

    /// Accumulate a putt's windows into the normal equations (no solve). A new putt's
    /// windows pass a gate first: one that bends further from the fit so far than its own
    /// variance and the fit's allow (χ² of two degrees of freedom beyond [`GATE_CHI2`]) or
    /// than any green's slope could ([`MAX_GRADE`]) is a tracking fault, not the green; a
    /// putt learned before keeps the gate's verdict it had then.
    fn add(&mut self, mut seen: PuttSeen, gate: bool) {
        let n = self.n();
        let k = ROLL_SHARE * G_MM_S2;
        let factor = if gate { self.factor.take() } else { None };
        for (wi, w) in windows(&seen, protocol::golf::CUP_RADIUS_MM)
            .iter()
            .enumerate()
        {
            let (rows, z, var) = self.window_rows(w);
            if gate {
                let weight: f64 = w.samples.iter().map(|s| s.2).sum();
                let implied = self.window_pull(w) / weight.max(1e-9);
                let mut refuse = implied > MAX_GRADE + rolling_resistance_mm_s2(self.stimp_ft) / k;
                if let (false, Some(f)) = (refuse, &factor) {
                    let chi2: f64 = rows
                        .iter()
                        .zip(z)
                        .map(|(row, zz)| {
                            let (mean, pvar) = self.predict_row(f, row);
                            (zz - mean).powi(2) / (var + pvar)
                        })
                        .sum();
                    refuse = chi2 > GATE_CHI2;
                }
                if refuse {
                    seen.rejected.push(wi);
                }
            }
            if seen.rejected.contains(&wi) {
                self.rejected += 1;
                continue;
            }
            let iw = 1.0 / var;
            for (row, y) in rows.iter().zip(z) {
                for &(i, vi) in row {
                    self.touched[i] = true;
                    self.atb[i] += iw * vi * y;
                    for &(j, vj) in row {
                        self.ata[i * n + j] += iw * vi * vj;
                    }
                }
            }
            self.samples += 1;
        }
        self.seen.push(seen);
    }

    /// The posterior's precision over the weights the data touch, factored.
    fn factor(&self) -> Option<Factor> {
        let n = self.n();
        let act: Vec<usize> = (0..n).filter(|&k| self.touched[k]).collect();
        let m = act.len();
        let mut a = vec![0.0; m * m];
        for (r, &i) in act.iter().enumerate() {
            for (c, &j) in act.iter().enumerate() {
                a[r * m + c] = self.ata[i * n + j];
            }
        }
        let l = cholesky(&a, m)?;
        let mut index = vec![usize::MAX; n];
        for (r, &i) in act.iter().enumerate() {
            index[i] = r;
        }
        Some(Factor { act, index, l })
    }

    /// Refit the weights from the normal equations.
    fn solve(&mut self) {
        let Some(f) = self.factor() else {
            return;
        };
        let b: Vec<f64> = f.act.iter().map(|&i| self.atb[i]).collect();
        let x = f.solve(&b);
        self.weights.iter_mut().for_each(|w| *w = 0.0);
        for (r, &i) in f.act.iter().enumerate() {
            self.weights[i] = x[r];
        }
        self.factor = Some(f);
    }

    /// Mean and posterior variance of a sparse row's value.
    fn predict_row(&self, f: &Factor, row: &[(usize, f64)]) -> (f64, f64) {
        let n = self.n();
        let mean = row.iter().map(|(i, v)| v * self.weights[*i]).sum();
        let mut rhs = vec![0.0; f.act.len()];
        let mut outside = 0.0;
        for &(i, v) in row {
            match f.index[i] {
                usize::MAX => outside += v * v / self.ata[i * n + i],
                r => rhs[r] = v,
            }
        }
        // aᵀ·A⁻¹·a = |L⁻¹a|².
        let half = f.forward(&rhs);
        (mean, half.iter().map(|v| v * v).sum::<f64>() + outside)
    }

    /// Put a loaded model on probation: its next [`PROBATION_PUTTS`] putts check it.
    pub fn start_session(&mut self) {
        self.session_from = self.seen.len();
        if !self.seen.is_empty() {
            self.probation = PROBATION_PUTTS;
            self.probation_chi2 = 0.0;
            self.probation_n = 0;
            self.probation_raw = 0.0;
        }
    }

    /// Mean and spread of a list against a prior spread of `prior_putts` weight.
    fn spread(xs: &[f64], centre: f64, prior: f64) -> (f64, f64) {
        let n = xs.len() as f64;
        let mean = if xs.is_empty() {
            centre
        } else {
            (centre * PRIOR_PUTTS + xs.iter().sum::<f64>()) / (PRIOR_PUTTS + n)
        };
        let ss: f64 = xs.iter().map(|x| (x - mean) * (x - mean)).sum();
        (
            mean,
            ((prior * prior * PRIOR_PUTTS + ss) / (PRIOR_PUTTS + n)).sqrt(),
        )
    }

    /// Note what a stroke of `speed` at `pitch_steps` did: `launched` when it moved the ball.
    /// A stroke that left the ball where it lay marks itself and every shorter backswing of its
    /// speed dead, unless a backswing as short or shorter has launched the ball before (then
    /// it was a miss-hit, not a swing too short to strike); a stroke that launched revives its
    /// backswing and every longer one.
    pub fn note_stroke(&mut self, speed: u8, pitch_steps: i32, launched: bool) {
        let k = match self.short_strokes.iter().position(|s| s.speed == speed) {
            Some(k) => k,
            None => {
                self.short_strokes.push(ShortStrokes {
                    speed,
                    dead_up_to: None,
                    lowest_live: None,
                });
                self.short_strokes.len() - 1
            }
        };
        let s = &mut self.short_strokes[k];
        if launched {
            s.lowest_live = Some(s.lowest_live.map_or(pitch_steps, |l| l.min(pitch_steps)));
            if s.dead_up_to.is_some_and(|d| d >= pitch_steps) {
                s.dead_up_to = Some(pitch_steps - 1);
            }
        } else if s.lowest_live.is_none_or(|l| pitch_steps < l) {
            s.dead_up_to = Some(s.dead_up_to.map_or(pitch_steps, |d| d.max(pitch_steps)));
        }
    }

    /// Learn a short stroke's launch from its roll: the ball left `from` along `direction_rad`
    /// (green frame) and stopped at `rest` (not holed); `table_mm_s` is the putter table's
    /// launch for the stroke. Rolls longer than [`SHORT_ROLL_MM`] are left to the launch the
    /// filter measures.
    pub fn note_stroke_roll(
        &mut self,
        speed: u8,
        pitch_steps: i32,
        table_mm_s: f64,
        from: [f64; 2],
        direction_rad: f64,
        rest: [f64; 2],
    ) {
        let d = (rest[0] - from[0]).hypot(rest[1] - from[1]);
        let short =
            d.is_finite() && d > 2.0 * super::green_model::BALL_RADIUS_MM && d < SHORT_ROLL_MM;
        if !short || !table_mm_s.is_finite() || table_mm_s <= 0.0 {
            return;
        }
        let reach = SHORT_ROLL_MM * 2.0;
        let physics = self.physics(
            [
                from[0] - reach,
                from[0] + reach,
                from[1] - reach,
                from[1] + reach,
            ],
            0.0,
        );
        let rolled = |v: f64| {
            let r = physics
                .roll(
                    from,
                    [f64::INFINITY; 2],
                    Launch {
                        speed_mm_s: v,
                        direction_rad,
                    },
                )
                .rest_mm;
            (r[0] - from[0]).hypot(r[1] - from[1])
        };
        let (mut lo, mut hi) = (0.0, 4.0 * table_mm_s);
        if rolled(hi) < d {
            return;
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if rolled(mid) < d {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let ratio = 0.5 * (lo + hi) / table_mm_s;
        if !plausible_speed_ratio(ratio) {
            return;
        }
        match self
            .stroke_launches
            .iter_mut()
            .find(|s| s.speed == speed && s.pitch_steps == pitch_steps)
        {
            Some(s) => {
                s.n += 1;
                s.sum_ratio += ratio;
            }
            None => self.stroke_launches.push(StrokeLaunches {
                speed,
                pitch_steps,
                n: 1,
                sum_ratio: ratio,
            }),
        }
    }

    /// A stroke's launch ratio to the putter table's: what its own short rolls showed, shrunk
    /// towards the learned launch relation `global` by a putt's worth of prior.
    pub fn stroke_ratio(&self, speed: u8, pitch_steps: i32, global: f64) -> f64 {
        self.stroke_launches
            .iter()
            .find(|s| s.speed == speed && s.pitch_steps == pitch_steps)
            .map_or(global, |s| (s.sum_ratio + global) / (f64::from(s.n) + 1.0))
    }

    /// Whether a stroke is known to leave the ball where it lies ([`Self::note_stroke`]).
    pub fn stroke_is_dead(&self, speed: u8, pitch_steps: i32) -> bool {
        self.short_strokes
            .iter()
            .any(|s| s.speed == speed && s.dead_up_to.is_some_and(|d| pitch_steps <= d))
    }

    /// What each swing speed's short strokes have shown.
    pub fn short_strokes(&self) -> &[ShortStrokes] {
        &self.short_strokes
    }

    /// The strike scatter learned so far, and the mean launch direction error (radians, left
    /// positive) and launch speed ratio.
    pub fn strike(&self) -> (Scatter, f64, f64) {
        let dirs: Vec<f64> = self
            .seen
            .iter()
            .filter_map(|s| s.direction_error_rad)
            .collect();
        let ratios: Vec<f64> = self.seen.iter().filter_map(|s| s.speed_ratio).collect();
        let (bias, ds) = Self::spread(&dirs, 0.0, PRIOR_DIRECTION_SIGMA_RAD);
        let (ratio, ss) = Self::spread(&ratios, 1.0, PRIOR_SPEED_SIGMA);
        (
            Scatter {
                direction_sigma_rad: ds,
                speed_sigma: ss / ratio.max(0.1),
            },
            bias,
            ratio,
        )
    }

    /// The model's physics over the box `[x0, x1, y0, y1]` (green frame, mm) on a 50 mm grid.
    pub fn physics(&self, area: [f64; 4], cup_radius_mm: f64) -> ModelPhysics {
        let spacing = 50.0;
        let nx = ((area[1] - area[0]) / spacing).ceil() as usize + 1;
        let ny = ((area[3] - area[2]) / spacing).ceil() as usize + 1;
        let mut gradient = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                gradient.push(
                    self.gradient([area[0] + i as f64 * spacing, area[2] + j as f64 * spacing]),
                );
            }
        }
        ModelPhysics {
            slope: SlopeGrid {
                origin_mm: [area[0], area[2]],
                spacing_mm: spacing,
                nx,
                ny,
                gradient,
                outside: [self.weights[0], self.weights[1]],
            },
            rolling_mm_s2: self.rolling_mm_s2(),
            cup_radius_mm,
        }
    }

    /// Where the model rolls a logged putt on from its first rolling sample (position and
    /// velocity, base frame of `pose`): what the green model alone predicts of the rest of the
    /// roll. Over `cup` (base frame), if given, the model's ball rides the lip as the real one
    /// did, so a miss that rolled over the hole is compared with a model ball that did too;
    /// `None` where the model's ball drops (its error on a putt that missed is then within the
    /// cup, and its rest tells nothing).
    pub fn predict_rest_of(
        &self,
        roll: &Roll,
        pose: GreenPose,
        cup: Option<[f64; 2]>,
    ) -> Option<[f64; 2]> {
        let (_, rolled) = self.roll_on_of(roll, pose, cup)?;
        (!rolled.holed).then_some(rolled.rest_mm)
    }

    /// [`Self::predict_rest_of`]'s roll: where it starts (green frame) and how it ends.
    fn roll_on_of(
        &self,
        roll: &Roll,
        pose: GreenPose,
        cup: Option<[f64; 2]>,
    ) -> Option<([f64; 2], super::planner::Rolled)> {
        let launch = roll.launch.as_ref().map_or(0.0, |l| l.speed_mm_s);
        let k = early_rolling(&roll.path, launch)?;
        // The velocity from the samples [`REPLAY_HALF_SPAN_S`] either side (at least the
        // neighbours): a chord's direction is the tangent's at its middle to second order,
        // and its noise falls as the span grows (±1 mm over a 0.1 s chord of a ball at
        // 1.8 m/s is 0.9° of direction; over 0.4 s, 0.2°).
        // As many samples either side, so that the chord is centred on the sample.
        let reach = k.min(roll.path.len() - 1 - k);
        let m = (1..=reach)
            .find(|&m| roll.path[k + m].t_s - roll.path[k - m].t_s >= 2.0 * REPLAY_HALF_SPAN_S)
            .unwrap_or(reach)
            .max(1);
        let (a, b) = (roll.path[k - m], roll.path[k + m]);
        let dt = b.t_s - a.t_s;
        if dt <= 0.0 {
            return None;
        }
        let chord = || {
            let d = [
                pose.to_green([b.x_mm, b.y_mm]),
                pose.to_green([a.x_mm, a.y_mm]),
            ];
            (
                pose.to_green([roll.path[k].x_mm, roll.path[k].y_mm]),
                [(d[0][0] - d[1][0]) / dt, (d[0][1] - d[1][1]) / dt],
            )
        };
        // The triangulated points where there are enough, else the smoothed path's chord.
        let (p, v) = raw_state(
            &raw_in_green(&roll.raw, pose),
            roll.path[k].t_s,
            REPLAY_HALF_SPAN_S,
        )
        .unwrap_or_else(chord);
        let reach = v[0].hypot(v[1]).powi(2) / (2.0 * self.rolling_mm_s2()) + 1_000.0;
        let area = [p[0] - reach, p[0] + reach, p[1] - reach, p[1] + reach];
        let rolled = match cup {
            Some(c) => self
                .physics(area, protocol::golf::CUP_RADIUS_MM)
                .roll_rolling(p, v, pose.to_green(c)),
            None => self
                .physics(area, 0.0)
                .roll_rolling(p, v, [f64::INFINITY; 2]),
        };
        Some((p, rolled))
    }

    /// Note the model's error on a missed putt before it is learned: where the model rolls it
    /// on from its first rolling sample ([`Self::predict_rest_of`]) against `rest_mm`, where it
    /// really stopped (base frame of `pose`). The miss is along and across the roll; along, a
    /// distance error δD of a roll D long is the launch speed off by δD/2D (distance goes as
    /// the speed squared); across, δ is a launch direction off by δ/D. Rolls shorter than
    /// [`SHORT_ROLL_MM`] are not noted (a millimetre of tracking is a large share of them),
    /// nor rests more than `MAX_OWN_ERROR_MM` from the model's (a tracking fault, not the
    /// model).
    pub fn note_prediction(
        &mut self,
        roll: &Roll,
        pose: GreenPose,
        rest_mm: [f64; 2],
        cup: Option<[f64; 2]>,
    ) {
        let (Some(first), Some(predicted)) =
            (roll.path.first(), self.predict_rest_of(roll, pose, cup))
        else {
            return;
        };
        let start = pose.to_green([first.x_mm, first.y_mm]);
        let actual = pose.to_green(rest_mm);
        let run = [actual[0] - start[0], actual[1] - start[1]];
        let d = run[0].hypot(run[1]);
        if d.is_nan() || d < SHORT_ROLL_MM {
            return;
        }
        let u = [run[0] / d, run[1] / d];
        let e = [actual[0] - predicted[0], actual[1] - predicted[1]];
        let speed = (e[0] * u[0] + e[1] * u[1]) / (2.0 * d);
        let direction = (u[0] * e[1] - u[1] * e[0]) / d;
        if speed.is_finite() && direction.is_finite() && e[0].hypot(e[1]) < MAX_OWN_ERROR_MM {
            // Only the latest are read: the session's misses need not all be kept.
            self.note_own_error(Some(speed), direction);
        }
    }

    /// Note the model's error on a putt that dropped, before it is learned: the model rolls it
    /// on from its first rolling sample over the cup (`cup`, base frame of `pose`, as the
    /// roll). The real ball's line went through the hole, about its centre; the model's passes
    /// its closest approach from the centre, so the model's line is off by about that: a
    /// launch direction off by it over the distance to the cup. How far the real ball would
    /// have rolled on is unknown: no speed error is noted. Without this the model's scatter
    /// would be taken from its misses alone, and a miss is likelier where the model is wrong.
    pub fn note_holed(&mut self, roll: &Roll, pose: GreenPose, cup: [f64; 2]) {
        let Some((start, rolled)) = self.roll_on_of(roll, pose, Some(cup)) else {
            return;
        };
        let c = pose.to_green(cup);
        let d = (c[0] - start[0]).hypot(c[1] - start[1]);
        if d.is_nan() || d < SHORT_ROLL_MM || rolled.closest_mm > MAX_OWN_ERROR_MM {
            return;
        }
        let direction = rolled.closest_mm / d;
        if direction.is_finite() {
            self.note_own_error(None, direction);
        }
    }

    fn note_own_error(&mut self, speed: Option<f64>, direction: f64) {
        // Only the latest are read: the session's putts need not all be kept.
        if self.own_errors.len() == OWN_ERROR_PUTTS {
            self.own_errors.remove(0);
        }
        self.own_errors.push((speed, direction));
    }

    /// The model's own scatter: the RMS of its errors on the last `OWN_ERROR_PUTTS` misses
    /// noted, as launch speed share and direction, none until `MIN_OWN_ERRORS` have been.
    /// The planner plans under it and the strike's together: a line the model is unsure of
    /// is as uncertain as one the putter strikes unsurely.
    pub fn own_scatter(&self) -> Scatter {
        let recent = &self.own_errors;
        if recent.len() < MIN_OWN_ERRORS {
            return Scatter {
                direction_sigma_rad: 0.0,
                speed_sigma: 0.0,
            };
        }
        let rms = |v: &[f64]| (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt();
        let speeds: Vec<f64> = recent.iter().filter_map(|e| e.0).collect();
        let directions: Vec<f64> = recent.iter().map(|e| e.1).collect();
        Scatter {
            direction_sigma_rad: rms(&directions),
            speed_sigma: rms(&speeds),
        }
    }

    /// Note what the model's error on a missed stroke as it was planned adds to its error on
    /// the rest of the roll, after the miss was learned: where the model rolls the planned
    /// launch from the address against where it rolls the real one on from the first rolling
    /// sample, as the launch speed share (along the roll) and direction (across it) that
    /// would move the one to the other, as [`Self::note_prediction`] reads them. It is the
    /// model's error on the stroke's first metre (the launch relation, the skid on the slope)
    /// and the strike's scatter together, and [`Self::line_gain`] weighs the two.
    pub fn note_line_error(&mut self, speed_share: f64, direction_rad: f64) {
        if !(speed_share.is_finite() && direction_rad.is_finite()) {
            return;
        }
        if self.line_errors.len() == OWN_ERROR_PUTTS {
            self.line_errors.remove(0);
        }
        self.line_errors.push([speed_share, direction_rad]);
    }

    /// How much of the mean of `n` misses' errors on their first metre
    /// ([`Self::note_line_error`]) a try from their spot should aim off by, along the roll and
    /// across it: the share of it that is the model's, not the strike's. Each is the model's
    /// error there (the same for every try from the spot) plus the strike's scatter (new
    /// every try), so the mean square of the session's, less the strike's variance, is the
    /// model's variance; of the mean of `n`, the gain is the model's variance over it and the
    /// strike's over `n` (a Kalman update of a constant). With fewer than `MIN_OWN_ERRORS`
    /// noted the model's accuracy is unknown (one or two errors say little of its variance)
    /// and the whole error is taken, as feedback would.
    pub fn line_gain(&self, n: usize) -> [f64; 2] {
        if self.line_errors.len() < MIN_OWN_ERRORS || n == 0 {
            return [1.0; 2];
        }
        let (strike, _, _) = self.strike();
        let m = self.line_errors.len() as f64;
        let strike_var = [
            strike.speed_sigma.powi(2),
            strike.direction_sigma_rad.powi(2),
        ];
        let mut gain = [1.0; 2];
        for (k, g) in gain.iter_mut().enumerate() {
            let ms = self.line_errors.iter().map(|e| e[k] * e[k]).sum::<f64>() / m;
            let model_var = (ms - strike_var[k]).max(0.0);
            let total = model_var + strike_var[k] / n as f64;
            *g = if total > 0.0 { model_var / total } else { 1.0 };
        }
        gain
    }

    /// Where the model rolls a launch from `from` (green frame), ignoring any cup.
    pub fn predict_rest(&self, from: [f64; 2], launch: Launch) -> [f64; 2] {
        let reach = 2.0 * launch.speed_mm_s.powi(2) / (2.0 * self.rolling_mm_s2()) + 1_000.0;
        let area = [
            from[0] - reach,
            from[0] + reach,
            from[1] - reach,
            from[1] + reach,
        ];
        let physics = self.physics(area, 0.0);
        physics.roll(from, [f64::INFINITY; 2], launch).rest_mm
    }
}

/// The green model file's format name and the version this build writes (and the newest it
/// reads).
pub const MODEL_FORMAT: &str = "arnie-green-model";
pub const MODEL_VERSION: u32 = 1;

/// A green model file: the putts it was learned from (the model is refitted from them on
/// loading, under the session's own Stimp reading and priors).
#[derive(Debug, Serialize, Deserialize)]
struct ModelFile {
    format: String,
    version: u32,
    /// The Stimp reading and priors it was learned under (for the operator's information).
    stimp_ft: f64,
    prior: GreenPrior,
    putts: Vec<PuttSeen>,
    /// What the robot's short strokes have shown (absent from files written before it was
    /// kept).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    short_strokes: Vec<ShortStrokes>,
    /// Short strokes' launches, likewise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    stroke_launches: Vec<StrokeLaunches>,
}

/// Why a green model file could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelFileError {
    #[error("reading green model {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("green model {path} is not a green model file: {reason}")]
    Format { path: String, reason: String },
    #[error(
        "green model {path} is version {found}; this build reads versions up to {MODEL_VERSION}"
    )]
    Version { path: String, found: u32 },
    #[error("writing green model {path}: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
}

impl GreenModel {
    /// Load the putts of a model file and refit them under `stimp_ft` and `prior`; the model
    /// starts a session on probation ([`GreenModel::start_session`]).
    pub fn load(
        path: &std::path::Path,
        stimp_ft: f64,
        prior: GreenPrior,
    ) -> Result<GreenModel, ModelFileError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
            path: shown.clone(),
            source,
        })?;
        let bad = |reason: String| ModelFileError::Format {
            path: shown.clone(),
            reason,
        };
        let head: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if head.get("format").and_then(|f| f.as_str()) != Some(MODEL_FORMAT) {
            return Err(bad(format!("no \"format\": \"{MODEL_FORMAT}\"")));
        }
        let version = head
            .get("version")
            .and_then(|v| v.as_u64())
            .ok_or_else(|| bad("no version".into()))?;
        if version > u64::from(MODEL_VERSION) || version == 0 {
            return Err(ModelFileError::Version {
                path: shown.clone(),
                found: u32::try_from(version).unwrap_or(u32::MAX),
            });
        }
        let file: ModelFile = serde_json::from_value(head).map_err(|e| bad(e.to_string()))?;
        let mut m = GreenModel::with_prior(stimp_ft, prior);
        for (k, p) in file.putts.into_iter().enumerate() {
            let finite = p.path.iter().flatten().all(|v| v.is_finite())
                && p.launch_mm_s.is_finite()
                && p.cup_mm.is_none_or(|c| c.iter().all(|v| v.is_finite()))
                && p.direction_error_rad.is_none_or(f64::is_finite)
                && p.speed_ratio.is_none_or(f64::is_finite);
            if !finite || !p.raw.iter().flatten().all(|v| v.is_finite()) {
                return Err(bad(format!(
                    "putt {} holds a number that is not finite",
                    k + 1
                )));
            }
            if let Some(j) = p
                .raw
                .iter()
                .position(|r| r[3] <= 0.0 || r[5] <= 0.0 || r[3] * r[5] < r[4] * r[4])
            {
                return Err(bad(format!(
                    "putt {} point {} has a covariance that is not positive definite",
                    k + 1,
                    j + 1
                )));
            }
            if p.raw.windows(2).any(|w| w[1][0] < w[0][0]) {
                return Err(bad(format!(
                    "putt {}: its points are not in time order",
                    k + 1
                )));
            }
            m.add(p, false);
        }
        if let Some(s) = file.short_strokes.iter().find(|s| {
            s.dead_up_to
                .is_some_and(|d| !(-10_000..=10_000).contains(&d))
                || s.lowest_live
                    .is_some_and(|l| !(-10_000..=10_000).contains(&l))
        }) {
            return Err(bad(format!(
                "the short strokes of speed {} hold a backswing no arm has",
                s.speed
            )));
        }
        if let Some(s) = file
            .stroke_launches
            .iter()
            .find(|s| s.n == 0 || !(s.sum_ratio / f64::from(s.n)).is_finite() || s.sum_ratio <= 0.0)
        {
            return Err(bad(format!(
                "the launches of the stroke at speed {} pitch {} are not a count and a positive \
                 sum",
                s.speed, s.pitch_steps
            )));
        }
        m.short_strokes = file.short_strokes;
        m.stroke_launches = file.stroke_launches;
        m.solve();
        m.start_session();
        Ok(m)
    }

    /// Save the model's putts to `path`: written to a temporary file beside it and renamed
    /// over it, so a failure never leaves a half-written file or loses the old one.
    pub fn save(&self, path: &std::path::Path) -> Result<(), ModelFileError> {
        let shown = path.display().to_string();
        let err = |source| ModelFileError::Write {
            path: shown.clone(),
            source,
        };
        let file = ModelFile {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            stimp_ft: self.stimp_ft,
            prior: self.prior,
            putts: self.seen.clone(),
            short_strokes: self.short_strokes.clone(),
            stroke_launches: self.stroke_launches.clone(),
        };
        let text =
            serde_json::to_string(&file).map_err(|e| err(std::io::Error::other(e.to_string())))?;
        let mut name = path.file_name().unwrap_or_default().to_os_string();
        name.push(format!(".{}.partial", std::process::id()));
        let tmp = path.with_file_name(name);
        let written = (|| {
            use std::io::Write;
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        if let Err(e) = written {
            // The old file, if any, is untouched; the partial one is removed.
            let _ = std::fs::remove_file(&tmp);
            return Err(err(e));
        }
        Ok(())
    }
}

/// A Cholesky factor of the posterior precision over the active weights.
#[derive(Debug, Clone, PartialEq)]
struct Factor {
    act: Vec<usize>,
    /// Row of each weight in `act` (`usize::MAX` when inactive).
    index: Vec<usize>,
    /// Lower triangle, row-major m × m.
    l: Vec<f64>,
}

impl Factor {
    /// `L⁻¹ b`.
    fn forward(&self, b: &[f64]) -> Vec<f64> {
        let m = self.act.len();
        let mut y = vec![0.0; m];
        for i in 0..m {
            let row = &self.l[i * m..i * m + i];
            let s = b[i] - row.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>();
            y[i] = s / self.l[i * m + i];
        }
        y
    }

    /// `A⁻¹ b`.
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let m = self.act.len();
        let y = self.forward(b);
        let mut x = vec![0.0; m];
        for i in (0..m).rev() {
            let s = y[i] - (i + 1..m).map(|k| self.l[k * m + i] * x[k]).sum::<f64>();
            x[i] = s / self.l[i * m + i];
        }
        x
    }
}

/// The Cholesky factor `L` (row-major lower triangle) of a symmetric positive definite `a`.
fn cholesky(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let (ri, rj) = (&l[i * n..i * n + j], &l[j * n..j * n + j]);
            let s = a[i * n + j] - ri.iter().zip(rj).map(|(x, y)| x * y).sum::<f64>();
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    Some(l)
}

fn cholesky_solve(a: &[f64], b: &[f64], n: usize) -> Option<Vec<f64>> {
    let l = cholesky(a, n)?;
    let f = Factor {
        act: (0..n).collect(),
        index: (0..n).collect(),
        l,
    };
    Some(f.solve(b))
}

/// The putter table's launch relation: the launch speed of `pitch` at `speed` code, from the
/// roll the table gives it (from the base centre, less the ball's `ahead_mm` at address) on a
/// flat green of the calibration's Stimp.
pub fn table_launch_mm_s(
    table: &PutterTable,
    speed: u8,
    pitch: i32,
    ahead_mm: f64,
    calibration_stimp_ft: f64,
) -> Option<f64> {
    let d_in = table.curve(speed)?.distance_in(f64::from(pitch))?;
    Some(flat_speed_for(
        d_in * MM_PER_IN - ahead_mm,
        rolling_resistance_mm_s2(calibration_stimp_ft),
        SKID_MU * G_MM_S2,
    ))
}

/// A stroke whose launch is this far (relative) from the pace planned is planned again at its
/// own pace: about the strike's own speed spread (2 %, the simulated putter's contact error),
/// beyond which the odds of the planned pace no longer tell those of the stroke.
pub const STROKE_SNAP: f64 = 0.03;

/// A plan on the learned model: the turn, the stroke, and what it expects.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedPlan {
    pub turn_rad: f64,
    pub speed: u8,
    pub pitch_steps: i32,
    /// Launch speed the stroke is expected to give, mm/s.
    pub launch_mm_s: f64,
    /// The putter table's launch for the stroke, before what the model learned of it, mm/s.
    pub table_launch_mm_s: f64,
    pub p_holed: f64,
    pub aim_left_in: f64,
    /// Predicted rest point, green frame.
    pub rest_mm: [f64; 2],
    pub holed: bool,
}

/// Plan a putt from `pose` (green frame) at `cup` (green frame) on the model.
#[allow(clippy::too_many_arguments)]
pub fn plan_learned(
    model: &GreenModel,
    pose: GreenPose,
    address_mm: [f64; 2],
    cup: [f64; 2],
    table: &PutterTable,
    pitch_range: [i32; 2],
    calibration_stimp_ft: f64,
    cfg: &PlannerConfig,
) -> Result<LearnedPlan, String> {
    let ball = pose.to_green(address_mm);
    let margin = 1_500.0;
    let area = [
        ball[0].min(cup[0]) - margin,
        ball[0].max(cup[0]) + margin,
        ball[1].min(cup[1]) - margin,
        ball[1].max(cup[1]) + margin,
    ];
    let physics = model.physics(area, protocol::golf::CUP_RADIUS_MM);
    let (strike, _bias, ratio) = model.strike();
    let own = model.own_scatter();
    let scatter = Scatter {
        direction_sigma_rad: strike.direction_sigma_rad.hypot(own.direction_sigma_rad),
        speed_sigma: strike.speed_sigma.hypot(own.speed_sigma),
    };
    let a = physics.rolling_mm_s2;
    let (plan, turn, ball_at) = plan_from_pose(
        &physics,
        pose,
        address_mm,
        cup,
        |d| flat_speed_for(d, a, SKID_MU * G_MM_S2),
        scatter,
        cfg,
    )
    .map_err(|e| e.to_string())?;
    // The strokes the arm can make and the launch each gives on the learned launch relation,
    // less those seen to leave the ball where it lay.
    // (speed code, pitch, expected launch, table launch)
    let mut strokes: Vec<(u8, i32, f64, f64)> = Vec::new();
    for curve in &table.speeds {
        for p in pitch_range[0]..=pitch_range[1] {
            if model.stroke_is_dead(curve.speed, p) {
                continue;
            }
            if let Some(t) =
                table_launch_mm_s(table, curve.speed, p, address_mm[1], calibration_stimp_ft)
            {
                let v = t * model.stroke_ratio(curve.speed, p, ratio);
                if v > 0.0 && v.is_finite() {
                    strokes.push((curve.speed, p, v, t));
                }
            }
        }
    }
    let want = plan.launch.speed_mm_s;
    let mut stroke = strokes
        .iter()
        .copied()
        .min_by(|a, b| (a.2 - want).abs().total_cmp(&(b.2 - want).abs()))
        .ok_or("no stroke of the putter table gives a launch speed")?;
    let (mut plan, mut turn, mut ball_at) = (plan, turn, ball_at);
    // Short putts: the strokes' launches are far apart (a backswing step adds most at the
    // table's short end), and the pace the planner chose may lie between two of them. Then
    // each of the two strokes either side is planned at its own pace (its line and its odds
    // under the scatter) and the better one is played.
    if (stroke.2 - want).abs() > STROKE_SNAP * want {
        let below = strokes
            .iter()
            .copied()
            .filter(|s| s.2 <= want)
            .max_by(|a, b| a.2.total_cmp(&b.2));
        let above = strokes
            .iter()
            .copied()
            .filter(|s| s.2 > want)
            .min_by(|a, b| a.2.total_cmp(&b.2));
        let fixed = PlannerConfig {
            speeds: 1,
            speed_range: [1.0, 1.0],
            ..*cfg
        };
        let mut best: Option<(f64, f64)> = None;
        for s in below.into_iter().chain(above) {
            let Ok((p, t, at)) =
                plan_from_pose(&physics, pose, address_mm, cup, |_| s.2, scatter, &fixed)
            else {
                continue;
            };
            let leave = (p.nominal.rest_mm[0] - cup[0]).hypot(p.nominal.rest_mm[1] - cup[1]);
            if best.is_none_or(|(h, l)| p.p_holed > h || (p.p_holed == h && leave < l)) {
                best = Some((p.p_holed, leave));
                stroke = s;
                (plan, turn, ball_at) = (p, t, at);
            }
        }
    }
    let dist = (cup[0] - ball_at[0]).hypot(cup[1] - ball_at[1]);
    Ok(LearnedPlan {
        // The mean direction error is not corrected for: the filter's launch direction is
        // extrapolated back from the first metre of the roll, which the green has already
        // bent, so its mean holds break as well as face bias.
        turn_rad: turn,
        speed: stroke.0,
        pitch_steps: stroke.1,
        launch_mm_s: stroke.2,
        table_launch_mm_s: stroke.3,
        p_holed: plan.p_holed,
        aim_left_in: plan.aim_left_rad * dist / MM_PER_IN,
        rest_mm: plan.nominal.rest_mm,
        holed: plan.nominal.holed,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
pub(crate) mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The base at the green's origin, facing along its y axis.
    const AT_ORIGIN: GreenPose = GreenPose {
        x_mm: 0.0,
        y_mm: 0.0,
        heading_rad: 0.0,
    };
    /// The prior of the hilly test greens: a 1 % tilt and 1 % hills 600 mm across.
    const HILLY: GreenPrior = GreenPrior {
        tilt: 0.01,
        undulation: 0.01,
        length_mm: 600.0,
    };

    /// Points of a ball decelerating along a diagonal, 60 a second, each with a covariance 25×
    /// longer along the line of sight (the y axis) than across it, and noise drawn to match.
    fn seen_points(rng: &mut rand_chacha::ChaCha8Rng) -> Vec<[f64; 6]> {
        let (v, a) = ([1_200.0, 1_500.0], [-280.0, -350.0]);
        (0..120)
            .map(|i| {
                let t = i as f64 / 60.0;
                let (sx, sy) = (1.0, 5.0);
                let n = |rng: &mut rand_chacha::ChaCha8Rng, s: f64| {
                    let u: f64 = rng.gen_range(f64::EPSILON..1.0);
                    s * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * rng.gen::<f64>()).cos()
                };
                [
                    t,
                    100.0 + v[0] * t + 0.5 * a[0] * t * t + n(rng, sx),
                    200.0 + v[1] * t + 0.5 * a[1] * t * t + n(rng, sy),
                    sx * sx,
                    0.0,
                    sy * sy,
                ]
            })
            .collect()
    }

    #[test]
    fn the_rolling_state_is_read_from_the_points_by_their_own_weights() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut ex, mut ey) = (Vec::new(), Vec::new());
        for _ in 0..200 {
            let raw = seen_points(&mut rng);
            let t = 1.0;
            let (p, v) = raw_state(&raw, t, 0.2).unwrap();
            let truth_v = [1_200.0 - 280.0 * t, 1_500.0 - 350.0 * t];
            let truth_p = [100.0 + 1_200.0 - 140.0, 200.0 + 1_500.0 - 175.0];
            assert!(
                (p[0] - truth_p[0]).abs() < 3.0 && (p[1] - truth_p[1]).abs() < 6.0,
                "{p:?}"
            );
            ex.push(v[0] - truth_v[0]);
            ey.push(v[1] - truth_v[1]);
        }
        let rms = |e: &[f64]| (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
        // Unbiased, and the axis with a fifth of the noise read more than three times as
        // closely as the other.
        assert!(
            mean(&ex).abs() < 1.0 && mean(&ey).abs() < 5.0,
            "{} {}",
            mean(&ex),
            mean(&ey)
        );
        assert!(rms(&ey) > 3.0 * rms(&ex), "{} {}", rms(&ex), rms(&ey));
        assert!(rms(&ex) < 10.0, "{}", rms(&ex));
        // Points on one side of the time only, or too few, read nothing.
        let raw = seen_points(&mut rng);
        assert!(raw_state(&raw, 1.95, 0.2).is_none());
        assert!(raw_state(&raw[..5], 0.04, 0.2).is_none());
        assert!(raw_state(&[], 1.0, 0.2).is_none());
    }

    #[test]
    fn cholesky_solves_a_small_system() {
        let a = [4.0, 2.0, 2.0, 3.0];
        let x = cholesky_solve(&a, &[2.0, 1.0], 2).unwrap();
        assert!((4.0 * x[0] + 2.0 * x[1] - 2.0).abs() < 1e-12);
        assert!((2.0 * x[0] + 3.0 * x[1] - 1.0).abs() < 1e-12);
    }

    /// A ball rolled on a plane of gradient `g` at rolling resistance `a`, from the origin
    /// along `dir` at `v0` (already rolling), sampled every 0.05 s as the putt log keeps it,
    /// with a deterministic millimetre of position noise.
    pub(crate) fn rolled_on_plane(g: [f64; 2], a: f64, v0: f64, dir: f64) -> Roll {
        use crate::putt_log::FilteredSample;
        let k = ROLL_SHARE * G_MM_S2;
        let (mut p, mut v) = ([0.0f64; 2], [v0 * dir.cos(), v0 * dir.sin()]);
        let dt = 1e-4;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(v0.to_bits() ^ dir.to_bits());
        let mut path = Vec::new();
        let mut t = 0.0;
        let mut n = 0usize;
        loop {
            let sp = v[0].hypot(v[1]);
            if n.is_multiple_of(500) {
                // The smoothed path's error: independent, zero-mean, ±1 mm.
                let e: [f64; 2] = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                path.push(FilteredSample {
                    t_s: t,
                    x_mm: p[0] + e[0],
                    y_mm: p[1] + e[1],
                    z_mm: 0.0,
                    sigma_mm: 1.0,
                    speed_mm_s: sp,
                    decel_mm_s2: 0.0,
                    grade_x: 0.0,
                    grade_y: 0.0,
                });
            }
            if sp < 20.0 {
                break;
            }
            let acc = [-a * v[0] / sp - k * g[0], -a * v[1] / sp - k * g[1]];
            p = [p[0] + v[0] * dt, p[1] + v[1] * dt];
            v = [v[0] + acc[0] * dt, v[1] + acc[1] * dt];
            t += dt;
            n += 1;
        }
        Roll {
            end: "still".into(),
            sample_interval_s: 0.05,
            points: path.len() as u32,
            path,
            launch: None,
            predictions: Vec::new(),
            call: None,
            rejected: 0,
            raw: Vec::new(),
        }
    }

    /// A miss that rolled over the hole too fast lost speed at the lip: rolled on by the model
    /// with the cup there, it stops where the real ball did, not where it would have with no
    /// cup; a putt the model's ball would have holed gives no rest to compare.
    #[test]
    fn a_miss_over_the_hole_is_rolled_on_over_the_hole() {
        let a = rolling_resistance_mm_s2(10.0);
        let m = GreenModel::new(10.0);
        let v0 = 2_400.0;
        let roll = rolled_on_plane([0.0, 0.0], a, v0, FRAC_PI_2);
        let no_cup = m.predict_rest_of(&roll, AT_ORIGIN, None).unwrap();
        assert!((no_cup[1] - v0 * v0 / (2.0 * a)).abs() < 30.0, "{no_cup:?}");
        // Over the centre of a cup 1.5 m out: v_out² = v² − v_c² at the rim.
        let r = protocol::golf::CUP_RADIUS_MM;
        let entry = 1_500.0 - r;
        let v2 = v0 * v0 - 2.0 * a * entry;
        let vc = 2.0 * r * (G_MM_S2 / (2.0 * crate::strategy::green_model::BALL_RADIUS_MM)).sqrt();
        let lipped = entry + (v2 - vc * vc) / (2.0 * a);
        let over = m
            .predict_rest_of(&roll, AT_ORIGIN, Some([0.0, 1_500.0]))
            .unwrap();
        assert!(
            (over[1] - lipped).abs() < 30.0,
            "{over:?} against {lipped:.0}"
        );
        assert!(no_cup[1] - over[1] > 1_000.0);
        // A cup where the ball arrives slowly: the model's ball drops.
        assert_eq!(
            m.predict_rest_of(&roll, AT_ORIGIN, Some([0.0, 4_800.0])),
            None
        );
    }

    /// The share of a miss's error on its first metre that a try from the same spot aims off
    /// by: all of it before the session has shown how right the model is; none where the
    /// misses' errors were no larger than the strike scatters; most of it where they were
    /// three times that; and more of the mean of three misses than of one.
    #[test]
    fn a_retry_takes_the_share_of_a_miss_that_is_the_models() {
        let mut m = GreenModel::new(10.0);
        assert_eq!(m.line_gain(1), [1.0; 2]);
        // No putt learned: the strike scatter is the prior's.
        let (strike, _, _) = m.strike();
        let sd = [strike.speed_sigma, strike.direction_sigma_rad];
        assert!(sd[0] > 0.0 && sd[1] > 0.0, "{strike:?}");
        let mut three = m.clone();
        for i in 0..6 {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            m.note_line_error(sign * sd[0], sign * sd[1]);
            three.note_line_error(3.0 * sign * sd[0], 3.0 * sign * sd[1]);
            if i < 2 {
                assert_eq!(m.line_gain(1), [1.0; 2]);
            }
        }
        // Not a number is not noted.
        m.note_line_error(f64::NAN, 0.0);
        assert_eq!(m.line_errors.len(), 6);
        for g in m.line_gain(1) {
            assert!(g.abs() < 1e-9, "{g}");
        }
        // The model's variance is 9 − 1 strike variances: of one miss 8/9 is the model's, of
        // the mean of three 8/(8 + 1/3).
        for (g, three) in three.line_gain(1).into_iter().zip(three.line_gain(3)) {
            assert!((g - 8.0 / 9.0).abs() < 1e-9, "{g}");
            assert!((three - 24.0 / 25.0).abs() < 1e-9, "{three}");
        }
    }

    /// A new green for the same robot: the green's slopes and the putts are gone, as are the
    /// model's own errors and the strike's scatter (read from putts on the other green), but
    /// the strokes seen to leave the ball where it lay and the errors of the missed strokes as
    /// planned (the retries' gain) go on.
    #[test]
    fn a_new_green_keeps_what_the_putts_showed_of_the_robot() {
        let pose = AT_ORIGIN;
        let mut m = GreenModel::with_prior(10.0, HILLY);
        for r in putts_over(&hills, 0, 8) {
            m.learn(&r, pose, None, 0.0);
        }
        m.note_stroke(252, 24, false);
        let (strike, _, _) = m.strike();
        for i in 0..4 {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            m.note_line_error(
                3.0 * sign * strike.speed_sigma,
                3.0 * sign * strike.direction_sigma_rad,
            );
            m.note_own_error(Some(0.05 * sign), 0.01 * sign);
        }
        let p = [300.0, 2_000.0];
        assert!(
            m.gradient(p)[0].hypot(m.gradient(p)[1]) > 1e-3,
            "{:?}",
            m.gradient(p)
        );
        assert!(m.own_scatter().direction_sigma_rad > 0.0);
        let fresh = GreenModel::with_prior(10.0, HILLY);
        let n = m.for_new_green();
        // No putt kept: nor their strikes, which the strike's scatter is read from.
        assert_eq!(n.putts(), 0);
        assert_eq!(n.gradient(p), fresh.gradient(p));
        assert_eq!(n.rolling_mm_s2(), fresh.rolling_mm_s2());
        assert_eq!(n.own_scatter(), fresh.own_scatter());
        assert!(n.stroke_is_dead(252, 24) && !fresh.stroke_is_dead(252, 24));
        assert_eq!(n.line_errors, m.line_errors);
        assert!(n.line_gain(1)[1] < 1.0, "{:?}", n.line_gain(1));
    }

    /// A putt that dropped on a green tilted 1 % across it: a flat model's line, rolled on
    /// from the first rolling sample, passes the cup by the break it does not know, which it
    /// notes as a launch direction off by that over the distance; no speed error is noted (how
    /// far the ball would have run on is not seen). A model that knows the tilt notes next to
    /// nothing.
    #[test]
    fn a_holed_putt_notes_the_models_line_at_the_cup_and_no_speed() {
        let a = rolling_resistance_mm_s2(10.0);
        let (mut flat, mut knows) = (GreenModel::new(10.0), GreenModel::new(10.0));
        learn_plane(&mut knows, [-0.01, 0.0], 20);
        let roll = rolled_on_plane([-0.01, 0.0], a, 2_000.0, FRAC_PI_2);
        // The cup where the ball passed 2.5 m out.
        let at = roll.path.iter().find(|s| s.y_mm >= 2_500.0).unwrap();
        let cup = [at.x_mm, at.y_mm];
        let k = early_rolling(&roll.path, 0.0).unwrap();
        let first = roll.path[k];
        let d = (cup[0] - first.x_mm).hypot(cup[1] - first.y_mm);
        for _ in 0..3 {
            flat.note_holed(&roll, AT_ORIGIN, cup);
            knows.note_holed(&roll, AT_ORIGIN, cup);
        }
        let own = flat.own_scatter();
        // The straight line misses the cup by the break since the first rolling sample.
        let rolled = flat.roll_on_of(&roll, AT_ORIGIN, Some(cup)).unwrap().1;
        assert!(rolled.closest_mm > 30.0, "{rolled:?}");
        assert!(
            (own.direction_sigma_rad - rolled.closest_mm / d).abs() < 1e-12,
            "{own:?}"
        );
        assert_eq!(own.speed_sigma, 0.0);
        let own = knows.own_scatter();
        assert!(own.direction_sigma_rad < 0.2f64.to_radians(), "{own:?}");
        // A miss then shows a speed error as well.
        let last = *roll.path.last().unwrap();
        flat.note_prediction(&roll, AT_ORIGIN, [last.x_mm, last.y_mm + 300.0], None);
        assert!(
            flat.own_scatter().speed_sigma > 0.01,
            "{:?}",
            flat.own_scatter()
        );
    }

    /// A flat model of a green tilted 1 % across the putts: every miss it is shown, rolled on
    /// from its first rolling sample, stops short of the break the green gave. The model
    /// notes that as its own scatter, across the line far more than along it, and the
    /// planner's scatter then holds it; before three misses it holds none.
    #[test]
    fn the_model_notes_its_own_errors_on_misses_as_scatter() {
        let a = rolling_resistance_mm_s2(10.0);
        let mut m = GreenModel::new(10.0);
        let zero = m.own_scatter();
        assert_eq!((zero.direction_sigma_rad, zero.speed_sigma), (0.0, 0.0));
        for i in 0..3 {
            // Putts along +y, the green falling to +x.
            let dir = FRAC_PI_2 + (i as f64 - 1.0) * 0.05;
            let roll = rolled_on_plane([-0.01, 0.0], a, 2_000.0, dir);
            let last = roll.path.last().unwrap();
            m.note_prediction(&roll, AT_ORIGIN, [last.x_mm, last.y_mm], None);
            if i < 2 {
                assert_eq!(m.own_scatter().direction_sigma_rad, 0.0);
            }
        }
        let own = m.own_scatter();
        // The break of a 1 % slope over a 4 m roll: a few degrees of launch direction.
        assert!(
            own.direction_sigma_rad > 1f64.to_radians()
                && own.direction_sigma_rad < 10f64.to_radians(),
            "{own:?}"
        );
        assert!(own.speed_sigma < 0.01, "{own:?}");
        // A model that knows the tilt notes next to nothing.
        let mut knows = GreenModel::new(10.0);
        learn_plane(&mut knows, [-0.01, 0.0], 20);
        for i in 0..3 {
            let dir = FRAC_PI_2 + (i as f64 - 1.0) * 0.05;
            let roll = rolled_on_plane([-0.01, 0.0], a, 2_000.0, dir);
            let last = roll.path.last().unwrap();
            knows.note_prediction(&roll, AT_ORIGIN, [last.x_mm, last.y_mm], None);
        }
        let own = knows.own_scatter();
        assert!(own.direction_sigma_rad < 0.2f64.to_radians(), "{own:?}");
        assert!(own.speed_sigma < 0.005, "{own:?}");
    }

    /// A hilly field: a 0.8 % tilt and four bumps 12 mm high of σ 450 mm (slopes to about
    /// 2 %, as the simulator's rough green has); its gradient.
    fn hills(p: [f64; 2]) -> [f64; 2] {
        hills_shifted(p, [0.0, 0.0])
    }

    /// The same tilt with the same bumps moved by `shift`: another green as hilly.
    fn hills_shifted(p: [f64; 2], shift: [f64; 2]) -> [f64; 2] {
        let bumps = [
            ([-400.0, 1_200.0], 12.0),
            ([500.0, 1_700.0], -12.0),
            ([0.0, 2_300.0], 12.0),
            ([-700.0, 2_000.0], -12.0),
        ];
        let s2 = 450.0f64 * 450.0;
        bumps.iter().fold([-0.006, 0.005], |g, (c, a)| {
            let d = [p[0] - c[0] - shift[0], p[1] - c[1] - shift[1]];
            let phi = a * (-0.5 * (d[0] * d[0] + d[1] * d[1]) / s2).exp();
            [g[0] - phi * d[0] / s2, g[1] - phi * d[1] / s2]
        })
    }

    /// A ball rolled on `field` (gradient) at rolling resistance `a` from `start` along `dir`
    /// at `v0`, already rolling, as the tracking logs it: stereo points 60 times a second with
    /// Gaussian noise of 4 mm across the cameras' line of sight (x) and 25 mm along it (y), as
    /// a stereo pair's points are far worse in range, and a smoothed path every 0.05 s that is
    /// the true path averaged over ±0.25 s: a path that is good to a millimetre where the ball
    /// runs straight but shows less of its bending where the hills turn it.
    fn rolled_on_field(
        field: &dyn Fn([f64; 2]) -> [f64; 2],
        a: f64,
        start: [f64; 2],
        v0: f64,
        dir: f64,
    ) -> Roll {
        use crate::putt_log::{FilteredSample, RawPoint};
        let k = ROLL_SHARE * G_MM_S2;
        let (mut p, mut v) = (start, [v0 * dir.cos(), v0 * dir.sin()]);
        let dt = 1e-4;
        let mut truth: Vec<(f64, [f64; 2], f64)> = Vec::new();
        let mut t = 0.0;
        loop {
            let sp = v[0].hypot(v[1]);
            truth.push((t, p, sp));
            if sp < 20.0 {
                break;
            }
            let g = field(p);
            let acc = [-a * v[0] / sp - k * g[0], -a * v[1] / sp - k * g[1]];
            p = [p[0] + v[0] * dt, p[1] + v[1] * dt];
            v = [v[0] + acc[0] * dt, v[1] + acc[1] * dt];
            t += dt;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(v0.to_bits() ^ dir.to_bits());
        let mut normal = || {
            let (u1, u2): (f64, f64) = (rng.gen_range(1e-12..1.0), rng.gen_range(0.0..1.0));
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        };
        let (sx, sy) = (4.0, 25.0);
        let raw = truth
            .iter()
            .step_by(167)
            .map(|&(t, p, _)| RawPoint {
                t_s: t,
                x_mm: p[0] + sx * normal(),
                y_mm: p[1] + sy * normal(),
                cov_mm2: [[sx * sx, 0.0], [0.0, sy * sy]],
            })
            .collect();
        let half = 2_500usize;
        let path: Vec<FilteredSample> = (0..truth.len())
            .step_by(500)
            .map(|i| {
                let w = &truth[i.saturating_sub(half)..(i + half + 1).min(truth.len())];
                let m = w
                    .iter()
                    .fold([0.0; 2], |m, (_, q, _)| [m[0] + q[0], m[1] + q[1]]);
                let n = w.len() as f64;
                FilteredSample {
                    t_s: truth[i].0,
                    x_mm: m[0] / n,
                    y_mm: m[1] / n,
                    z_mm: 0.0,
                    sigma_mm: 1.0,
                    speed_mm_s: truth[i].2,
                    decel_mm_s2: 0.0,
                    grade_x: 0.0,
                    grade_y: 0.0,
                }
            })
            .collect();
        Roll {
            end: "still".into(),
            sample_interval_s: 0.05,
            points: path.len() as u32,
            path,
            launch: None,
            predictions: Vec::new(),
            call: None,
            rejected: 0,
            raw,
        }
    }

    /// `n` putts from a circle round the hills, the `from`-th on.
    fn putts_over(field: &dyn Fn([f64; 2]) -> [f64; 2], from: usize, n: usize) -> Vec<Roll> {
        let a = rolling_resistance_mm_s2(10.0);
        (from..from + n)
            .map(|i| {
                let dir = (i as f64 * 137.5f64).to_radians();
                let start = [-1_500.0 * dir.cos(), 1_800.0 - 1_500.0 * dir.sin()];
                rolled_on_field(field, a, start, 1_600.0 + 40.0 * (i % 4) as f64, dir)
            })
            .collect()
    }

    /// A model of the hills learned from 16 putts, saved in `dir`: its file.
    fn saved_hilly_model(dir: &std::path::Path) -> std::path::PathBuf {
        let path = dir.join("green.json");
        let mut m = GreenModel::with_prior(10.0, HILLY);
        for r in putts_over(&hills, 0, 16) {
            m.learn(&r, AT_ORIGIN, None, 0.0);
        }
        m.save(&path).unwrap();
        path
    }

    /// `r` with a stretch of its points a third of the way in (0.3 s) shifted 30 mm across
    /// the cameras' line of sight: a mismatched stereo pairing.
    fn with_faulty_stretch(r: &Roll) -> Roll {
        let mut bad = r.clone();
        let t0 = bad.raw[bad.raw.len() / 3].t_s;
        for p in bad.raw.iter_mut().filter(|p| (p.t_s - t0).abs() < 0.15) {
            p.x_mm += 30.0;
        }
        bad
    }

    #[test]
    fn a_model_of_another_hilly_green_as_rough_is_reset() {
        let pose = AT_ORIGIN;
        let prior = HILLY;
        let dir = tempfile::tempdir().unwrap();
        let path = saved_hilly_model(dir.path());
        // The same green: kept through its probation.
        let mut same = GreenModel::load(&path, 10.0, prior).unwrap();
        let got: Vec<Learned> = putts_over(&hills, 16, PROBATION_PUTTS + 1)
            .iter()
            .map(|r| same.learn(r, pose, None, 0.0))
            .collect();
        assert!(got.iter().all(|r| *r == Learned::Added), "{got:?}");
        // A green of the same tilt and as hilly, its hills 0.5 m away: reset.
        let other = |p: [f64; 2]| hills_shifted(p, [400.0, -300.0]);
        let mut moved = GreenModel::load(&path, 10.0, prior).unwrap();
        let got: Vec<Learned> = putts_over(&other, 16, PROBATION_PUTTS)
            .iter()
            .map(|r| moved.learn(r, pose, None, 0.0))
            .collect();
        assert!(
            got.iter().any(|r| matches!(r, Learned::Reset(_))),
            "{got:?}"
        );
        assert_eq!(moved.putts(), PROBATION_PUTTS);
    }

    /// A loaded model of the same green whose first putt on probation has a faulty stretch
    /// (its points shifted 30 mm, a mismatched stereo pairing): the windows over the stretch
    /// bend far beyond the model, the putt's others bear it out, and the model is kept. A
    /// green of the same tilt and as hilly, its hills elsewhere, is still found out by putts
    /// with the same fault.
    #[test]
    fn a_faulty_stretch_on_probation_does_not_reset_a_model_of_the_same_green() {
        let pose = AT_ORIGIN;
        let prior = HILLY;
        let dir = tempfile::tempdir().unwrap();
        let path = saved_hilly_model(dir.path());
        let faulty = with_faulty_stretch;
        let mut same = GreenModel::load(&path, 10.0, prior).unwrap();
        let got: Vec<Learned> = putts_over(&hills, 16, PROBATION_PUTTS + 1)
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let r = if i == 0 { faulty(r) } else { r.clone() };
                same.learn(&r, pose, None, 0.0)
            })
            .collect();
        assert!(got.iter().all(|r| *r == Learned::Added), "{got:?}");
        assert_eq!(same.putts(), 16 + PROBATION_PUTTS + 1);
        let other = |p: [f64; 2]| hills_shifted(p, [400.0, -300.0]);
        let mut moved = GreenModel::load(&path, 10.0, prior).unwrap();
        let got: Vec<Learned> = putts_over(&other, 16, PROBATION_PUTTS)
            .iter()
            .map(|r| moved.learn(&faulty(r), pose, None, 0.0))
            .collect();
        assert!(
            got.iter().any(|r| matches!(r, Learned::Reset(_))),
            "{got:?}"
        );
    }

    /// A stretch of a roll's points shifted across the cameras' line of sight (a mismatched
    /// stereo pairing, say) bends its windows far beyond the fit and their own uncertainty:
    /// the gate refuses them, and the model learns the green as if the putt were clean.
    #[test]
    fn the_gate_refuses_windows_that_bend_beyond_the_fit() {
        let pose = AT_ORIGIN;
        let prior = HILLY;
        let mut clean = GreenModel::with_prior(10.0, prior);
        let mut faulty = GreenModel::with_prior(10.0, prior);
        let putts = putts_over(&hills, 0, 13);
        for r in &putts[..12] {
            clean.learn(r, pose, None, 0.0);
            faulty.learn(r, pose, None, 0.0);
        }
        assert_eq!(faulty.rejected, clean.rejected);
        let bad = with_faulty_stretch(&putts[12]);
        clean.learn(&putts[12], pose, None, 0.0);
        faulty.learn(&bad, pose, None, 0.0);
        let refused = &faulty.seen.last().unwrap().rejected;
        assert!(
            !refused.is_empty(),
            "no window of the shifted stretch refused"
        );
        assert!(
            refused.len() <= clean.seen.last().unwrap().rejected.len() + 3,
            "{refused:?}"
        );
        // The field is learned as from the clean putt.
        for p in [[0.0, 1_500.0], [-400.0, 2_000.0], [300.0, 2_300.0]] {
            let (c, f) = (clean.gradient(p), faulty.gradient(p));
            assert!(
                (c[0] - f[0]).hypot(c[1] - f[1]) < 0.001,
                "{p:?}: clean {c:?}, with the fault {f:?}"
            );
        }
    }

    #[test]
    fn hills_are_learned_from_the_triangulated_points_where_the_smoothed_path_misleads() {
        let a = rolling_resistance_mm_s2(10.0);
        let pose = AT_ORIGIN;
        let prior = HILLY;
        // Putts across the hills from a circle round them, and points along their lines.
        let mut lines = Vec::new();
        let putts: Vec<Roll> = (0..24)
            .map(|i| {
                let dir = (i as f64 * 137.5f64).to_radians();
                let start = [-1_500.0 * dir.cos(), 1_800.0 - 1_500.0 * dir.sin()];
                for j in 0..=20 {
                    let f = j as f64 / 20.0 * 2_400.0;
                    lines.push([start[0] + f * dir.cos(), start[1] + f * dir.sin()]);
                }
                rolled_on_field(&hills, a, start, 1_600.0 + 40.0 * (i % 4) as f64, dir)
            })
            .collect();
        let rms_error = |m: &GreenModel| {
            let se: f64 = lines
                .iter()
                .map(|p| {
                    let (t, g) = (hills(*p), m.gradient(*p));
                    (t[0] - g[0]).powi(2) + (t[1] - g[1]).powi(2)
                })
                .sum();
            (se / lines.len() as f64).sqrt()
        };
        let true_rms = (lines
            .iter()
            .map(|p| {
                let t = hills(*p);
                t[0] * t[0] + t[1] * t[1]
            })
            .sum::<f64>()
            / lines.len() as f64)
            .sqrt();
        let mut raw = GreenModel::with_prior(10.0, prior);
        let mut smoothed = GreenModel::with_prior(10.0, prior);
        for r in &putts {
            raw.learn(r, pose, None, 0.0);
            let mut s = r.clone();
            s.raw.clear();
            smoothed.learn(&s, pose, None, 0.0);
        }
        let (e_raw, e_smoothed) = (rms_error(&raw), rms_error(&smoothed));
        // The triangulated points pin the field to a fifth of its own slope; the smoothed
        // path, which shows the bending of the hills at a wider scale than the windows take it,
        // leaves half as much error again (0.34 % against 0.53 % at Δ = 0.4 s; 0.31 % against
        // 0.65 % at 0.6 s).
        assert!(
            e_raw < 0.2 * true_rms && e_smoothed > 1.4 * e_raw,
            "RMS slope error {:.3} % from the points, {:.3} % from the smoothed path, \
             true RMS slope {:.3} %",
            100.0 * e_raw,
            100.0 * e_smoothed,
            100.0 * true_rms
        );
    }

    #[test]
    fn a_tilted_plane_and_its_speed_are_learned_from_a_few_paths() {
        // Falls at 1 % towards 30°: dz/dx, dz/dy = −0.01·(cos, sin) 30°. The green runs at
        // Stimp 9 where the operator said 10.
        let g = [
            -0.01 * 30f64.to_radians().cos(),
            -0.01 * 30f64.to_radians().sin(),
        ];
        let a = rolling_resistance_mm_s2(9.0);
        let pose = GreenPose {
            x_mm: 300.0,
            y_mm: -200.0,
            heading_rad: 0.3,
        };
        // Putts from points on a circle across its middle, so that the paths cross: the
        // along-path slope and the rolling resistance are told apart by the paths' spread of
        // directions, and the tilt from the undulations where they cross.
        let learn = |m: &mut GreenModel, putts: usize| {
            for i in 0..putts {
                let dir = (i as f64 * 137.5f64).to_radians();
                let start = [-2_000.0 * dir.cos(), 1_500.0 - 2_000.0 * dir.sin()];
                let v0 = 1_700.0 + 60.0 * (i % 5) as f64;
                let mut roll = rolled_on_plane(g, a, v0, dir);
                for s in &mut roll.path {
                    let b = pose.to_base([s.x_mm + start[0], s.y_mm + start[1]]);
                    s.x_mm = b[0];
                    s.y_mm = b[1];
                }
                assert_eq!(m.learn(&roll, pose, None, 0.0), Learned::Added);
            }
        };
        let check = |m: &GreenModel, tol: f64| {
            for p in [[0.0, 1_500.0], [-300.0, 1_200.0], [400.0, 1_800.0]] {
                let got = m.gradient(p);
                let err = (got[0] - g[0]).hypot(got[1] - g[1]);
                assert!(err < tol * 0.01, "at {p:?}: {got:?} against {g:?}");
            }
        };
        // Told the green is a plane (almost no undulation), twelve putts pin it to 2 %.
        let mut m = GreenModel::with_prior(
            10.0,
            GreenPrior {
                tilt: 0.01,
                undulation: 0.0002,
                length_mm: 500.0,
            },
        );
        learn(&mut m, 12);
        check(&m, 0.02);
        // Under the filter's default priors (half a percent of undulation) it takes more.
        let mut m = GreenModel::new(10.0);
        learn(&mut m, 24);
        check(&m, 0.05);
        let stimp = m.stimp_learned_ft();
        assert!((stimp - 9.0).abs() < 0.15, "Stimp {stimp}");
    }

    /// `putts` putts rolled on the plane `g`, learned into `m`; the results of learning.
    pub(crate) fn learn_plane(m: &mut GreenModel, g: [f64; 2], putts: usize) -> Vec<Learned> {
        let a = rolling_resistance_mm_s2(10.0);
        let pose = AT_ORIGIN;
        (0..putts)
            .map(|i| {
                let dir = (i as f64 * 137.5f64).to_radians();
                let start = [-2_000.0 * dir.cos(), 1_500.0 - 2_000.0 * dir.sin()];
                let mut roll = rolled_on_plane(g, a, 1_750.0, dir);
                for s in &mut roll.path {
                    s.x_mm += start[0];
                    s.y_mm += start[1];
                }
                m.learn(&roll, pose, None, 0.0)
            })
            .collect()
    }

    #[test]
    fn a_saved_model_loads_warm_and_a_model_of_another_green_is_reset() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("green.json");
        let fall = |deg: f64| {
            let d = deg.to_radians();
            [-0.01 * d.cos(), -0.01 * d.sin()]
        };
        let mut m = GreenModel::new(10.0);
        learn_plane(&mut m, fall(30.0), 16);
        m.save(&path).unwrap();
        let loaded = GreenModel::load(&path, 10.0, GreenPrior::default()).unwrap();
        assert_eq!(loaded.putts(), 16);
        let (a, b) = (m.gradient([0.0, 1_500.0]), loaded.gradient([0.0, 1_500.0]));
        assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
        // The same green: its putts agree with the loaded model, which keeps them.
        let mut same = loaded.clone();
        let r = learn_plane(&mut same, fall(30.0), PROBATION_PUTTS + 1);
        assert!(r.iter().all(|r| *r == Learned::Added), "{r:?}");
        assert_eq!(same.putts(), 16 + PROBATION_PUTTS + 1);
        // Another green, falling the other way: reset to this session's putts alone.
        let mut other = loaded.clone();
        let r = learn_plane(&mut other, fall(210.0), PROBATION_PUTTS);
        assert!(r.iter().any(|r| matches!(r, Learned::Reset(_))), "{r:?}");
        assert!(other.putts() <= PROBATION_PUTTS, "{}", other.putts());
        assert_eq!(other.notices.len(), 1);
        // A model made fresh (not loaded) is never on probation.
        let mut fresh = GreenModel::new(10.0);
        learn_plane(&mut fresh, fall(30.0), 4);
        let r = learn_plane(&mut fresh, fall(210.0), 2);
        assert!(r.iter().all(|r| *r == Learned::Added));
    }

    #[test]
    fn a_stroke_that_leaves_the_ball_is_not_planned_again_nor_any_shorter() {
        let mut m = GreenModel::new(10.0);
        m.note_stroke(252, 24, false);
        assert!(m.stroke_is_dead(252, 24) && m.stroke_is_dead(252, 20));
        assert!(!m.stroke_is_dead(252, 25) && !m.stroke_is_dead(250, 24));
        m.note_stroke(252, 25, false);
        assert!(m.stroke_is_dead(252, 25));
        // A longer backswing launched: a later failure of it is a miss-hit, not too short.
        m.note_stroke(252, 27, true);
        m.note_stroke(252, 30, false);
        assert!(!m.stroke_is_dead(252, 27) && !m.stroke_is_dead(252, 30));
        assert!(m.stroke_is_dead(252, 25));
        // A stroke seen to launch revives itself.
        m.note_stroke(252, 25, true);
        assert!(!m.stroke_is_dead(252, 25) && m.stroke_is_dead(252, 24));
        // They are the robot's: kept in the model file.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("green.json");
        m.save(&path).unwrap();
        let loaded = GreenModel::load(&path, 10.0, GreenPrior::default()).unwrap();
        assert_eq!(loaded.short_strokes(), m.short_strokes());
    }

    #[test]
    fn a_short_stroke_learns_its_launch_from_how_far_it_rolled() {
        let mut m = GreenModel::new(10.0);
        let from = [0.0, 300.0];
        let dir = FRAC_PI_2;
        // The table says 900 mm/s; the stroke really launches 720 (0.8 of it).
        let rest = m.predict_rest(
            from,
            Launch {
                speed_mm_s: 720.0,
                direction_rad: dir,
            },
        );
        assert!(rest[1] - from[1] > 100.0 && rest[1] - from[1] < SHORT_ROLL_MM);
        assert_eq!(m.stroke_ratio(252, 26, 1.0), 1.0);
        m.note_stroke_roll(252, 26, 900.0, from, dir, rest);
        // One roll, shrunk towards the learned relation by a putt's worth of prior.
        let r = m.stroke_ratio(252, 26, 1.0);
        assert!((r - 0.9).abs() < 0.005, "{r}");
        for _ in 0..9 {
            m.note_stroke_roll(252, 26, 900.0, from, dir, rest);
        }
        let r = m.stroke_ratio(252, 26, 1.0);
        assert!((r - (8.0 + 1.0) / 11.0).abs() < 0.005, "{r}");
        // Other strokes keep the learned relation; a long roll teaches nothing here.
        assert_eq!(m.stroke_ratio(252, 27, 0.97), 0.97);
        m.note_stroke_roll(252, 60, 2_400.0, from, dir, [0.0, 300.0 + 3_000.0]);
        assert_eq!(m.stroke_ratio(252, 60, 1.0), 1.0);
        // Kept in the model file.
        let dir_ = tempfile::tempdir().unwrap();
        let path = dir_.path().join("green.json");
        m.save(&path).unwrap();
        let loaded = GreenModel::load(&path, 10.0, GreenPrior::default()).unwrap();
        assert_eq!(
            loaded.stroke_ratio(252, 26, 1.0),
            m.stroke_ratio(252, 26, 1.0)
        );
    }

    #[test]
    fn a_short_putt_is_planned_with_a_stroke_that_launches_the_ball() {
        let cfg = crate::session::SessionConfig::default();
        let table = &cfg.table;
        let address = cfg.ball_address_mm;
        let pose = AT_ORIGIN;
        let ball = pose.to_green(address);
        // A cup 150 mm past the ball on the flat.
        let cup = [ball[0], ball[1] + 150.0];
        let range = [cfg.stroke.min_pitch_steps, cfg.stroke.max_pitch_steps];
        let mut m = GreenModel::new(10.0);
        // The two shortest backswings that launch by the table were seen to leave the ball.
        let live: Vec<i32> = (range[0]..=range[1])
            .filter(|&p| {
                table_launch_mm_s(table, 252, p, address[1], 10.0).is_some_and(|v| v > 0.0)
            })
            .collect();
        m.note_stroke(252, live[1], false);
        let plan = plan_learned(
            &m,
            pose,
            address,
            cup,
            table,
            range,
            10.0,
            &PlannerConfig::default(),
        )
        .unwrap();
        assert!(plan.pitch_steps > live[1], "{plan:?}");
        let v = table_launch_mm_s(table, 252, plan.pitch_steps, address[1], 10.0).unwrap();
        assert!((plan.launch_mm_s - v).abs() < 1e-9, "{plan:?}");
        assert!(plan.holed && plan.p_holed > 0.5, "{plan:?}");
    }

    #[test]
    fn bad_model_files_are_refused_and_a_failed_save_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("green.json");
        let load = |text: &str| {
            std::fs::write(&path, text).unwrap();
            GreenModel::load(&path, 10.0, GreenPrior::default())
                .unwrap_err()
                .to_string()
        };
        assert!(load("not json").contains("not a green model file"));
        assert!(load(r#"{"format": "something else", "version": 1}"#).contains("format"));
        let e = load(r#"{"format": "arnie-green-model", "version": 99}"#);
        assert!(e.contains("version 99"), "{e}");
        let e = load(
            r#"{"format": "arnie-green-model", "version": 1, "stimp_ft": 10, "prior":
            {"tilt": 0.01, "undulation": 0.005, "length_mm": 500}, "putts": [{"path":
            [[0, 1e999, 0, 1, 100]], "launch_mm_s": 0, "cup_mm": null,
            "direction_error_rad": null, "speed_ratio": null}]}"#,
        );
        assert!(
            e.contains("not finite") || e.contains("not a green model"),
            "{e}"
        );
        let e = load(
            r#"{"format": "arnie-green-model", "version": 1, "stimp_ft": 10, "prior":
            {"tilt": 0.01, "undulation": 0.005, "length_mm": 500}, "putts": [{"path":
            [[0, 0, 0, 1, 100]], "launch_mm_s": 0, "cup_mm": null,
            "direction_error_rad": null, "speed_ratio": null,
            "raw": [[0, 0, 0, 4, 0, 9], [0.02, 0, 30, -4, 0, 9]]}]}"#,
        );
        assert!(
            e.contains("putt 1 point 2") && e.contains("positive definite"),
            "{e}"
        );
        let missing = dir.path().join("none.json");
        assert!(GreenModel::load(&missing, 10.0, GreenPrior::default())
            .unwrap_err()
            .to_string()
            .contains("reading green model"));
        // Saving into a directory that is not there fails and writes nothing.
        let m = GreenModel::new(10.0);
        assert!(m.save(&dir.path().join("no/such/dir/g.json")).is_err());
        // A good file stays whole when a later save fails: the target is a directory.
        m.save(&path).unwrap();
        let before = std::fs::read(&path).unwrap();
        let blocked = dir.path().join("blocked");
        std::fs::create_dir(&blocked).unwrap();
        assert!(m.save(&blocked).is_err());
        assert_eq!(std::fs::read(&path).unwrap(), before);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
