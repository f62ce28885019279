//! Putt planning: roll candidate putts through a model of the green and choose the launch that
//! holes most often under the robot's strike scatter.
//!
//! The planner knows nothing of where its physics comes from: anything that rolls a batch of
//! launches to their outcomes ([`PuttPhysics`]) will do — the simulator's true green (the
//! oracle, in `host::sim`) or a green learned from the session's own putts
//! ([`crate::strategy::green_model`]).
//!
//! [`plan_putt`] works in two passes, every roll in the green's frame:
//!
//! 1. **Lines.** A grid of launch speeds (from short of the cup to well past it on the flat) by
//!    directions (±[`PlannerConfig::span_rad`] about the straight line) rolled without scatter;
//!    for each speed the direction whose roll passes closest to the cup centre (refined once
//!    between grid lines) is that pace's line.
//! 2. **Odds.** Each pace's line, and its neighbours a fraction of a degree either side, rolled
//!    under the strike scatter: the same [`PlannerConfig::samples`] face-angle and speed errors
//!    for every candidate (common random numbers, from a Halton sequence through Box–Muller, so
//!    the comparison between candidates is not drowned in sampling noise and the plan is a
//!    function of its inputs alone). The candidate with the most holed samples wins; ties go to
//!    the one whose misses finish nearest the cup.
//!
//! A pace that dies at the hole takes the most break but lips out and stops short under a
//! speed error; a firm pace takes less break and holes only near the centre. The samples weigh
//! both. Work is split over the caller's threads (`jobs`); results do not depend on it.

use std::f64::consts::FRAC_PI_2;

/// Standard gravity, mm/s².
pub const G_MM_S2: f64 = 9_806.65;
/// The Stimpmeter's release speed, 1.83 m/s (USGA).
pub const STIMP_RELEASE_MM_S: f64 = 1_830.0;
/// Millimetres in a foot.
pub const MM_PER_FT: f64 = 304.8;

/// Deceleration on the flat from a Stimpmeter reading: a = v²/(2S), v the release speed.
pub fn rolling_resistance_mm_s2(stimp_ft: f64) -> f64 {
    STIMP_RELEASE_MM_S * STIMP_RELEASE_MM_S / (2.0 * stimp_ft * MM_PER_FT)
}

/// One launch on the green: speed and direction of the ball as it leaves the face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Launch {
    pub speed_mm_s: f64,
    /// Green frame, radians from +X towards +Y.
    pub direction_rad: f64,
}

/// Where a rolled launch ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rolled {
    /// Rest point (or where it dropped), green frame, mm.
    pub rest_mm: [f64; 2],
    /// Closest approach of the ball's centre to the cup centre, mm; for a holed roll, how near
    /// the centre its line would have passed (so that among holed lines the centred one is
    /// nearest, as the planner's first pass needs).
    pub closest_mm: f64,
    pub holed: bool,
}

impl Rolled {
    pub const EMPTY: Rolled = Rolled {
        rest_mm: [0.0; 2],
        closest_mm: f64::INFINITY,
        holed: false,
    };
}

/// A physics model of one green: rolls launches from `from_mm` at the cup `cup_mm` (green
/// frame), result `i` for launch `i`. Shared by the planner's threads.
pub trait PuttPhysics: Sync {
    fn roll_batch(
        &self,
        from_mm: [f64; 2],
        cup_mm: [f64; 2],
        launches: &[Launch],
        out: &mut [Rolled],
    );
}

/// The strike's scatter: what differs on every putt however well it is planned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scatter {
    /// Launch direction error (face angle and base turn), radians, 1 σ.
    pub direction_sigma_rad: f64,
    /// Relative launch speed error, 1 σ.
    pub speed_sigma: f64,
}

/// How hard the planner looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    /// Launch speeds tried, spread geometrically over `speed_range` × the flat-green speed
    /// that stops the ball at the cup.
    pub speeds: usize,
    pub speed_range: [f64; 2],
    /// Directions tried either side of the straight line, and the grid step, radians.
    pub span_rad: f64,
    pub step_rad: f64,
    /// Scatter samples per candidate.
    pub samples: usize,
    /// Neighbours of each pace's line evaluated under scatter, this far apart, radians.
    pub neighbours: usize,
    pub neighbour_step_rad: f64,
    /// Threads to roll on.
    pub jobs: usize,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            // 16 paces 3.6 % apart: the oracle's first putts on the rough green hole 92.3 % of
            // the time in expectation, with 8 (7.9 % apart, four times the strike's 2 % speed
            // spread) 91.0 %; 128 samples instead of 32 gain 0.6 points at 3.5 times the time
            // (`examples/oracle_ceiling.rs`, 40 holes, seed 5).
            speeds: 16,
            speed_range: [0.85, 1.45],
            span_rad: 5f64.to_radians(),
            step_rad: 0.25f64.to_radians(),
            samples: 32,
            neighbours: 2,
            neighbour_step_rad: 0.1f64.to_radians(),
            jobs: 1,
        }
    }
}

/// The chosen launch and what the model expects of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedLaunch {
    pub launch: Launch,
    /// Fraction of the scatter samples that holed.
    pub p_holed: f64,
    /// The launch rolled without scatter.
    pub nominal: Rolled,
    /// How far left of the straight line to the cup it starts, radians (positive = left).
    pub aim_left_rad: f64,
}

/// Why no plan could be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    #[error("the ball and the cup must be distinct finite points on the green")]
    BadGeometry,
    #[error("the planner needs at least one speed, one direction and one sample")]
    BadConfig,
}

/// Roll `launches` on up to `jobs` threads of the caller's.
pub fn roll_parallel(
    physics: &dyn PuttPhysics,
    from: [f64; 2],
    cup: [f64; 2],
    launches: &[Launch],
    jobs: usize,
) -> Vec<Rolled> {
    let mut out = vec![Rolled::EMPTY; launches.len()];
    let jobs = jobs.clamp(1, launches.len().max(1));
    if jobs == 1 {
        physics.roll_batch(from, cup, launches, &mut out);
        return out;
    }
    let chunk = launches.len().div_ceil(jobs);
    std::thread::scope(|s| {
        for (l, o) in launches.chunks(chunk).zip(out.chunks_mut(chunk)) {
            s.spawn(move || physics.roll_batch(from, cup, l, o));
        }
    });
    out
}

/// The `k`-th point of the base-`b` van der Corput sequence, in (0, 1).
fn van_der_corput(mut k: usize, b: usize) -> f64 {
    let (mut q, mut bk) = (0.0, 1.0 / b as f64);
    k += 1;
    while k > 0 {
        q += (k % b) as f64 * bk;
        k /= b;
        bk /= b as f64;
    }
    q
}

/// `n` pairs of standard normal draws, evenly spread: Halton (2, 3) through Box–Muller.
pub fn normal_pairs(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            let u = van_der_corput(k, 2).clamp(1e-12, 1.0);
            let v = van_der_corput(k, 3);
            let r = (-2.0 * u.ln()).sqrt();
            let a = std::f64::consts::TAU * v;
            [r * a.cos(), r * a.sin()]
        })
        .collect()
}

/// The flat-green launch speed that stops a ball `distance_mm` away: a sliding launch loses
/// 2/7 of its speed skidding (friction `mu_g`), over 12/49 · v²/μg, then rolls v_r²/(2a) on.
pub fn flat_speed_for(distance_mm: f64, rolling_mm_s2: f64, mu_g_mm_s2: f64) -> f64 {
    let per_v2 = 12.0 / 49.0 / mu_g_mm_s2 + 25.0 / 49.0 / (2.0 * rolling_mm_s2);
    (distance_mm.max(0.0) / per_v2).sqrt()
}

/// Choose the launch from `from_mm` at `cup_mm` that holes most often under `scatter`.
/// `flat_speed_mm_s` is the launch speed that would stop the ball at the cup on the flat (the
/// centre of the speed grid).
pub fn plan_putt(
    physics: &dyn PuttPhysics,
    from_mm: [f64; 2],
    cup_mm: [f64; 2],
    flat_speed_mm_s: f64,
    scatter: Scatter,
    cfg: &PlannerConfig,
) -> Result<PlannedLaunch, PlanError> {
    plan_putt_about(
        physics,
        from_mm,
        cup_mm,
        flat_speed_mm_s,
        scatter,
        cfg,
        None,
    )
}

/// [`plan_putt`] with the fan of directions centred on `about_rad` (default: the straight
/// line to the cup).
pub fn plan_putt_about(
    physics: &dyn PuttPhysics,
    from_mm: [f64; 2],
    cup_mm: [f64; 2],
    flat_speed_mm_s: f64,
    scatter: Scatter,
    cfg: &PlannerConfig,
    about_rad: Option<f64>,
) -> Result<PlannedLaunch, PlanError> {
    let d = [cup_mm[0] - from_mm[0], cup_mm[1] - from_mm[1]];
    let dist = d[0].hypot(d[1]);
    if !(dist.is_finite() && dist > 1.0 && flat_speed_mm_s.is_finite() && flat_speed_mm_s > 0.0) {
        return Err(PlanError::BadGeometry);
    }
    let bad_angle = |a: f64| a.is_nan() || a < 0.0;
    if cfg.speeds == 0
        || cfg.samples == 0
        || bad_angle(cfg.step_rad)
        || cfg.step_rad == 0.0
        || bad_angle(cfg.span_rad)
    {
        return Err(PlanError::BadConfig);
    }
    let straight = d[1].atan2(d[0]);
    let centre = about_rad.unwrap_or(straight);
    let n_dir = (cfg.span_rad / cfg.step_rad).round() as usize;
    let dirs: Vec<f64> = (0..=2 * n_dir)
        .map(|k| centre + (k as f64 - n_dir as f64) * cfg.step_rad)
        .collect();
    let [lo, hi] = cfg.speed_range;
    let speeds: Vec<f64> = (0..cfg.speeds)
        .map(|k| {
            let f = if cfg.speeds == 1 {
                0.5
            } else {
                k as f64 / (cfg.speeds - 1) as f64
            };
            flat_speed_mm_s * lo * (hi / lo).powf(f)
        })
        .collect();
    // Pass 1: the line for each pace.
    let grid: Vec<Launch> = speeds
        .iter()
        .flat_map(|&v| {
            dirs.iter().map(move |&a| Launch {
                speed_mm_s: v,
                direction_rad: a,
            })
        })
        .collect();
    let rolled = roll_parallel(physics, from_mm, cup_mm, &grid, cfg.jobs);
    let mut lines: Vec<Launch> = Vec::with_capacity(speeds.len());
    let mut refine: Vec<Launch> = Vec::new();
    for (si, &v) in speeds.iter().enumerate() {
        let row = &rolled[si * dirs.len()..(si + 1) * dirs.len()];
        let best = (0..row.len())
            .min_by(|&a, &b| row[a].closest_mm.total_cmp(&row[b].closest_mm))
            .unwrap_or(n_dir);
        lines.push(Launch {
            speed_mm_s: v,
            direction_rad: dirs[best],
        });
        for h in [-0.5, 0.5] {
            refine.push(Launch {
                speed_mm_s: v,
                direction_rad: dirs[best] + h * cfg.step_rad,
            });
        }
    }
    let refined = roll_parallel(physics, from_mm, cup_mm, &refine, cfg.jobs);
    for (si, line) in lines.iter_mut().enumerate() {
        let row = &rolled[si * dirs.len()..(si + 1) * dirs.len()];
        let here = row
            .iter()
            .map(|r| r.closest_mm)
            .fold(f64::INFINITY, f64::min);
        for k in 0..2 {
            if refined[2 * si + k].closest_mm < here {
                *line = refine[2 * si + k];
            }
        }
    }
    // Pass 2: the odds of each pace's line and its neighbours.
    let mut candidates: Vec<Launch> = Vec::new();
    for line in &lines {
        for k in 0..=2 * cfg.neighbours {
            candidates.push(Launch {
                direction_rad: line.direction_rad
                    + (k as f64 - cfg.neighbours as f64) * cfg.neighbour_step_rad,
                ..*line
            });
        }
    }
    let z = normal_pairs(cfg.samples);
    let sampled: Vec<Launch> = candidates
        .iter()
        .flat_map(|c| {
            z.iter().map(move |zz| Launch {
                speed_mm_s: c.speed_mm_s * (1.0 + scatter.speed_sigma * zz[1]).max(0.0),
                direction_rad: c.direction_rad + scatter.direction_sigma_rad * zz[0],
            })
        })
        .collect();
    let out = roll_parallel(physics, from_mm, cup_mm, &sampled, cfg.jobs);
    let mut best: Option<(usize, usize, f64)> = None;
    for (ci, chunk) in out.chunks(z.len()).enumerate() {
        let holed = chunk.iter().filter(|r| r.holed).count();
        let misses = chunk.len() - holed;
        let leave = if misses == 0 {
            0.0
        } else {
            chunk
                .iter()
                .filter(|r| !r.holed)
                .map(|r| (r.rest_mm[0] - cup_mm[0]).hypot(r.rest_mm[1] - cup_mm[1]))
                .sum::<f64>()
                / misses as f64
        };
        let better = match best {
            None => true,
            Some((_, h, l)) => holed > h || (holed == h && leave < l),
        };
        if better {
            best = Some((ci, holed, leave));
        }
    }
    let (ci, holed, _) = best.ok_or(PlanError::BadConfig)?;
    let launch = candidates[ci];
    let mut nominal = [Rolled::EMPTY];
    physics.roll_batch(from_mm, cup_mm, &[launch], &mut nominal);
    let mut left = launch.direction_rad - straight;
    while left > std::f64::consts::PI {
        left -= std::f64::consts::TAU;
    }
    while left < -std::f64::consts::PI {
        left += std::f64::consts::TAU;
    }
    Ok(PlannedLaunch {
        launch,
        p_holed: holed as f64 / z.len() as f64,
        nominal: nominal[0],
        aim_left_rad: left,
    })
}

/// A base pose on the green: position of the base centre and heading (the robot's forward,
/// its +Y, points along heading + 90° in the green frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreenPose {
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_rad: f64,
}

impl GreenPose {
    /// A base-frame point in the green frame.
    pub fn to_green(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.heading_rad.sin_cos();
        [
            self.x_mm + c * p[0] - s * p[1],
            self.y_mm + s * p[0] + c * p[1],
        ]
    }

    /// A green-frame point in the base frame.
    pub fn to_base(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.heading_rad.sin_cos();
        let d = [p[0] - self.x_mm, p[1] - self.y_mm];
        [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
    }

    /// The same base turned by `turn_rad` in place.
    pub fn turned(&self, turn_rad: f64) -> GreenPose {
        GreenPose {
            heading_rad: self.heading_rad + turn_rad,
            ..*self
        }
    }
}

/// The heading that launches the ball from the address `address_mm` (base frame) straight
/// along `direction_rad` (green frame): a launch straight ahead leaves along heading + 90°.
pub fn heading_for(direction_rad: f64) -> f64 {
    direction_rad - FRAC_PI_2
}

/// Plan from a base pose: the ball sits at `address_mm` in the base frame, so it moves a
/// little as the base turns to the chosen line. Plans at the current heading, turns, and plans
/// again from where the ball then sits, about the first plan's aim off the straight line from
/// there. Returns the plan and the turn to make, radians.
pub fn plan_from_pose(
    physics: &dyn PuttPhysics,
    pose: GreenPose,
    address_mm: [f64; 2],
    cup_mm: [f64; 2],
    flat_speed: impl Fn(f64) -> f64,
    scatter: Scatter,
    cfg: &PlannerConfig,
) -> Result<(PlannedLaunch, f64, [f64; 2]), PlanError> {
    let ball = pose.to_green(address_mm);
    let dist = (cup_mm[0] - ball[0]).hypot(cup_mm[1] - ball[1]);
    let first = plan_putt(physics, ball, cup_mm, flat_speed(dist), scatter, cfg)?;
    let turn = wrap(heading_for(first.launch.direction_rad) - pose.heading_rad);
    let turned = pose.turned(turn);
    let ball2 = turned.to_green(address_mm);
    let dist2 = (cup_mm[0] - ball2[0]).hypot(cup_mm[1] - ball2[1]);
    // The ball moved with the turn (by a tenth of a metre across the line for a turn of 20°
    // with the ball 0.3 m from the base's centre), but the break barely changes over that:
    // search a narrow fan about the first plan's aim off the new straight line.
    let straight2 = (cup_mm[1] - ball2[1]).atan2(cup_mm[0] - ball2[0]);
    let narrow = PlannerConfig {
        span_rad: cfg.span_rad.min(4.0 * cfg.step_rad),
        ..*cfg
    };
    let second = plan_putt_about(
        physics,
        ball2,
        cup_mm,
        flat_speed(dist2),
        scatter,
        &narrow,
        Some(straight2 + first.aim_left_rad),
    )?;
    let turn2 = wrap(heading_for(second.launch.direction_rad) - pose.heading_rad);
    Ok((second, turn2, pose.turned(turn2).to_green(address_mm)))
}

/// An angle in (−π, π].
pub fn wrap(mut a: f64) -> f64 {
    while a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    }
    while a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A plane falling towards +X at `tilt`, rolled analytically enough for a test: the
    /// integrator of the green model on a constant gradient.
    struct Plane(crate::strategy::green_model::ModelPhysics);

    fn plane(tilt: f64) -> Plane {
        Plane(crate::strategy::green_model::ModelPhysics::plane(
            [-tilt, 0.0],
            rolling_resistance_mm_s2(10.0),
        ))
    }

    impl PuttPhysics for Plane {
        fn roll_batch(&self, f: [f64; 2], c: [f64; 2], l: &[Launch], o: &mut [Rolled]) {
            self.0.roll_batch(f, c, l, o)
        }
    }

    #[test]
    fn on_a_side_slope_the_plan_aims_uphill_and_holes() {
        let p = plane(0.02);
        let scatter = Scatter {
            direction_sigma_rad: 0.3f64.to_radians(),
            speed_sigma: 0.02,
        };
        let cup = [0.0, 4_000.0];
        let v0 = flat_speed_for(4_000.0, rolling_resistance_mm_s2(10.0), 0.25 * G_MM_S2);
        let plan = plan_putt(&p, [0.0, 0.0], cup, v0, scatter, &PlannerConfig::default()).unwrap();
        // Falls towards +X, so aim left of the straight line (towards −X): positive angle.
        assert!(plan.aim_left_rad > 0.5f64.to_radians(), "{plan:?}");
        assert!(plan.nominal.holed && plan.p_holed > 0.3, "{plan:?}");
        // A straight putt at the same pace misses low.
        let mut o = [Rolled::EMPTY];
        p.roll_batch(
            [0.0, 0.0],
            cup,
            &[Launch {
                direction_rad: FRAC_PI_2,
                ..plan.launch
            }],
            &mut o,
        );
        assert!(!o[0].holed && o[0].rest_mm[0] > 50.0, "{o:?}");
        // Threads do not change the plan.
        let two = plan_putt(
            &p,
            [0.0, 0.0],
            cup,
            v0,
            scatter,
            &PlannerConfig {
                jobs: 2,
                ..PlannerConfig::default()
            },
        )
        .unwrap();
        assert_eq!(two, plan);
    }

    #[test]
    fn bad_geometry_is_refused() {
        let p = plane(0.0);
        let s = Scatter {
            direction_sigma_rad: 0.0,
            speed_sigma: 0.0,
        };
        let c = PlannerConfig::default();
        assert!(plan_putt(&p, [0.0, 0.0], [0.0, 0.0], 1000.0, s, &c).is_err());
        assert!(plan_putt(&p, [f64::NAN, 0.0], [0.0, 1.0e3], 1000.0, s, &c).is_err());
    }

    #[test]
    fn poses_round_trip() {
        let p = GreenPose {
            x_mm: 100.0,
            y_mm: -50.0,
            heading_rad: 0.4,
        };
        let q = p.to_base(p.to_green([12.0, 300.0]));
        assert!((q[0] - 12.0).abs() < 1e-9 && (q[1] - 300.0).abs() < 1e-9);
    }
}
