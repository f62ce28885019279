//! Fast putts: launch to rest in tens of microseconds, agreeing with the reference integrator.
//!
//! [`BallState::step`] integrates the ball with a 0.5 ms fixed step and stays the reference: a
//! 4 m putt is some 8,000 of its steps. [`PuttRoller::roll`] reaches the same rest point in a
//! few hundred steps of classical fourth-order Runge–Kutta, each a whole number of reference
//! steps so that the putt stays on the reference's time grid, and hands back to the
//! reference's own arithmetic wherever that decides the outcome:
//!
//! 1. **Skid, bulk** — Runge–Kutta on the reference's skid, steps under
//!    [`SKID_STEP_CELLS`] of a grid cell.
//! 2. **Skid, last [`SKID_TAIL_STEPS`] steps** — the reference's skid step (without the work
//!    that cannot change the path: rim test and centre height), which alone decides on which
//!    step the skid ends. That matters: the reference switches to rolling on the step grid and
//!    does not move the ball on that step, and the rest point moves with it by up to a step's
//!    travel, about a millimetre.
//! 3. **Roll** — Runge–Kutta on the reference's roll, steps under [`ROLL_STEP_CELLS`] of a
//!    grid cell and short enough that the ball keeps half its speed (the equation is singular
//!    where it stops).
//! 4. **Near the rim and at the stop** — [`BallState::step`] itself: no Runge–Kutta step may
//!    bring the centre within [`RIM_MARGIN_MM`] of the rim, so every rim crossing, capture and
//!    lip-out goes through the reference (and so `cup::resolve_entry`) exactly as there; and the
//!    last millimetre per second before the stop are reference steps too.
//!
//! What the Runge–Kutta steps integrate is not the textbook ball but the equation the
//! reference's discrete step follows to first order in its step `dt` (its "modified
//! equation"), because the reference's own O(dt) error moves rest points by millimetres:
//!
//! - The reference pushes with the slope at the start of each step (explicit Euler): the force
//!   is taken half a step, `dt/2`, back along the path.
//! - It then sets the speed to the *lower* of that update and its energy balance, which reads
//!   the slope from the bilinear height field rather than from the interpolated gradient (the
//!   two differ by a few 1e-4 inside a grid cell): along the motion, the more decelerating of
//!   the two slopes. Ignoring this moves 4 m putts on the hilly greens by 1–8 mm.
//! - Rolling resistance and the trim act along the velocity at the end of the step (half a step
//!   ahead), and the trim reaches the position one step late (half a step behind).
//! - Skidding, the energy balance charges the slip at the start of the step for the whole
//!   step: 7/4·(μg)²·dt of kinetic energy per second more than the continuous skid loses.
//!
//! On a flat or uniformly tilted green this reproduces the reference to a micrometre. On the
//! hills the bilinear height's gradient jumps at cell edges, which Runge–Kutta steps smooth
//! over: that is what is left of the difference (`tests/physics_agreement.rs`).

use super::ball::{BallConfig, BallEvent, BallPhase, BallState, Hole};
use super::green::{Green, G_MM_S2};

/// Longest Runge–Kutta step, in reference steps (80 × 0.5 ms = 40 ms): the slow end of a roll,
/// where the step-length limits below allow long steps.
pub const MAX_STEPS_PER_RK4: u32 = 80;

/// Longest rolling Runge–Kutta step as a fraction of the green's grid cell: within a cell the
/// slope field is smooth, and at most one edge is crossed per step.
pub const ROLL_STEP_CELLS: f64 = 0.8;

/// Longest skidding Runge–Kutta step as a fraction of a grid cell. Shorter than rolling: the
/// skidding ball is fast and its energy trim is the largest term the cell edges disturb.
pub const SKID_STEP_CELLS: f64 = 0.4;

/// How close to the rim a Runge–Kutta step may bring the ball's centre, mm. Closer than this
/// the reference's steps take over, so that the crossing is found on the reference's grid.
pub const RIM_MARGIN_MM: f64 = 2.0;

/// Steps at the end of a skid taken with the reference's arithmetic: the skid ends on the first
/// step whose slip is below 7/2·μg·dt, and only the reference's steps find that step exactly.
pub const SKID_TAIL_STEPS: u32 = 8;

/// The rolling sphere's share of gravity along the slope, 5/7 (I = 2/5·m·r²), as in `ball`.
const ROLL_SHARE: f64 = 5.0 / 7.0;

/// Where one putt ended and how it got there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PuttResult {
    /// Where the ball's centre came to rest, world frame, mm; for a holed putt, where it went
    /// over the rim.
    pub rest_mm: [f64; 2],
    /// Closest approach of the ball's centre to the cup centre on its way, mm; for a holed putt,
    /// the nearest of its way up to the rim crossing and its line there (how near the centre it
    /// would have passed: a putt dropped dead centre reads 0, one that caught the edge nearly
    /// the cup's radius); infinite without a cup.
    pub closest_mm: f64,
    /// It dropped.
    pub holed: bool,
    /// It lipped out or rolled over the hole at least once on the way.
    pub lipped_out: bool,
    /// Ball time from launch to rest or drop, s (the limit if it never settled).
    pub time_s: f64,
    /// It settled (stopped or dropped) within the roller's time limit.
    pub settled: bool,
}

impl PuttResult {
    /// A placeholder to fill output slices with before [`PuttRoller::roll_batch`].
    pub const EMPTY: PuttResult = PuttResult {
        rest_mm: [0.0; 2],
        closest_mm: f64::INFINITY,
        holed: false,
        lipped_out: false,
        time_s: 0.0,
        settled: false,
    };
}

/// The ball after one step of [`PuttRoller::trace`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot {
    /// Reference steps (of the ball's `dt_s`) since the trace began.
    pub step: u64,
    /// The ball's state after the step.
    pub ball: BallState,
    /// What the step did (a reference step's event; `None` for Runge–Kutta steps).
    pub event: BallEvent,
}

/// A ball or cup a roller cannot work with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("bad putt roller configuration: {0}")]
pub struct RollerConfigError(pub &'static str);

/// Rolls putts on one green at one cup. Holds only a shared reference and copies, so one roller
/// can serve many threads at once.
#[derive(Debug, Clone, Copy)]
pub struct PuttRoller<'a> {
    green: &'a Green,
    hole: Option<Hole>,
    cfg: BallConfig,
    /// Give up on a putt after this many reference steps.
    max_steps: u64,
    /// Longest rolling and skidding Runge–Kutta steps, mm.
    roll_step_mm: f64,
    skid_step_mm: f64,
    /// A bound on the rolling ball's acceleration anywhere on this green, mm/s².
    accel_bound: f64,
}

/// Distance from `c` to the segment `a`–`b`.
/// Distance from `c` to the line through `p` along `v` (to `p` itself when `v` is zero).
fn line_distance(p: [f64; 2], v: [f64; 2], c: [f64; 2]) -> f64 {
    let d = [c[0] - p[0], c[1] - p[1]];
    let n = v[0].hypot(v[1]);
    if n > 0.0 {
        (v[0] * d[1] - v[1] * d[0]).abs() / n
    } else {
        d[0].hypot(d[1])
    }
}

fn segment_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ac = [c[0] - a[0], c[1] - a[1]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if l2 > 0.0 {
        ((ac[0] * ab[0] + ac[1] * ab[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let e = [ac[0] - ab[0] * t, ac[1] - ab[1] * t];
    len(e)
}

/// Length of a vector (`hypot` is exact to the last bit and several times slower; nothing here
/// needs the last bit).
#[inline]
fn len(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

impl<'a> PuttRoller<'a> {
    /// A roller for `green` with the cup (if any) `hole` and the ball `cfg` (its `dt_s` is the
    /// reference step). Putts that have not settled after 60 s of ball time are given up. The
    /// ball and cup are checked as [`super::World::new`] checks them.
    pub fn new(
        green: &'a Green,
        hole: Option<Hole>,
        cfg: BallConfig,
    ) -> Result<Self, RollerConfigError> {
        if !(cfg.radius_mm > 0.0 && cfg.radius_mm.is_finite()) {
            return Err(RollerConfigError("ball radius must be positive"));
        }
        if !(cfg.dt_s > 0.0 && cfg.dt_s <= 0.01) {
            return Err(RollerConfigError("ball time step must be in (0, 10 ms]"));
        }
        if !(cfg.skid_friction > 0.0 && cfg.skid_friction.is_finite()) {
            return Err(RollerConfigError("skid friction must be positive"));
        }
        if let Some(h) = &hole {
            let c = &h.config;
            let finite = h.centre_mm.iter().all(|v| v.is_finite());
            if !(finite && c.radius_mm > cfg.radius_mm && c.depth_mm > 2.0 * cfg.radius_mm) {
                return Err(RollerConfigError(
                    "the cup must be on the green, wider and deeper than the ball",
                ));
            }
        }
        let cell = green.config().grid_mm;
        Ok(PuttRoller {
            green,
            hole,
            cfg,
            max_steps: (60.0 / cfg.dt_s) as u64,
            roll_step_mm: ROLL_STEP_CELLS * cell,
            skid_step_mm: SKID_STEP_CELLS * cell,
            // Resistance, the slope's pull, and the energy trim (at most the pull again).
            accel_bound: green.rolling_resistance_mm_s2()
                + 2.0 * ROLL_SHARE * G_MM_S2 * green.max_slope(),
        })
    }

    /// The same roller giving up after `max_s` seconds of ball time.
    pub fn with_max_s(self, max_s: f64) -> Self {
        let steps = (max_s / self.cfg.dt_s).max(0.0);
        PuttRoller {
            max_steps: if steps.is_finite() {
                steps as u64
            } else {
                self.max_steps
            },
            ..self
        }
    }

    pub fn green(&self) -> &'a Green {
        self.green
    }

    pub fn hole(&self) -> Option<&Hole> {
        self.hole.as_ref()
    }

    fn launched(&self, from_mm: [f64; 2], speed_mm_s: f64, direction_rad: f64) -> BallState {
        let mut ball = BallState::resting_at(self.green, self.cfg.radius_mm, from_mm);
        let (s, c) = direction_rad.sin_cos();
        ball.launch([c * speed_mm_s, s * speed_mm_s]);
        ball
    }

    fn cup_distance(&self, p: [f64; 2]) -> f64 {
        match &self.hole {
            Some(h) => len([p[0] - h.centre_mm[0], p[1] - h.centre_mm[1]]),
            None => f64::INFINITY,
        }
    }

    fn closest_on(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        match &self.hole {
            Some(h) => segment_distance(a, b, h.centre_mm),
            None => f64::INFINITY,
        }
    }

    /// The putt with the reference integrator alone: [`BallState::step`] at `dt_s` until the ball
    /// stops or drops.
    pub fn roll_reference(
        &self,
        from_mm: [f64; 2],
        speed_mm_s: f64,
        direction_rad: f64,
    ) -> PuttResult {
        let mut ball = self.launched(from_mm, speed_mm_s, direction_rad);
        let mut track = Track::new(self.cup_distance(from_mm));
        while track.steps < self.max_steps && !track.done(&ball) {
            self.reference_step(&mut ball, &mut track, &mut |_: &Knot| {});
        }
        track.result(&ball, self.cfg.dt_s)
    }

    /// The putt with the fast integrator (see the module documentation).
    pub fn roll(&self, from_mm: [f64; 2], speed_mm_s: f64, direction_rad: f64) -> PuttResult {
        let ball = self.launched(from_mm, speed_mm_s, direction_rad);
        self.run(ball, &mut |_: &Knot| {})
    }

    /// The putt of `ball` (any state: a launched, a rolling or a resting ball) with the fast
    /// integrator, handing `observe` the state after every step it takes, in order: each
    /// Runge–Kutta step (spanning several reference steps) and each reference-arithmetic step,
    /// with the reference's event where one happened. The last knot is where the roll ended:
    /// at rest, over the rim into the cup (`Dropped`, the ball still [`BallPhase::Dropping`]),
    /// or at the time limit. Knot states between Runge–Kutta steps carry no centre height
    /// (`z_mm` is that of the last reference step). Allocation-free; the caller keeps what it
    /// needs.
    pub fn trace(&self, ball: BallState, mut observe: impl FnMut(&Knot)) -> PuttResult {
        self.run(ball, &mut observe)
    }

    fn run<O: FnMut(&Knot)>(&self, mut ball: BallState, observe: &mut O) -> PuttResult {
        let mut track = Track::new(self.cup_distance(ball.pos_mm));
        let model = Modified::new(self.green, &self.cfg);
        let dt = self.cfg.dt_s;
        // The surface under the ball, carried from one reference-arithmetic skid step to the
        // next (None when it must be looked up).
        let mut surface = None;
        while track.steps < self.max_steps && !track.done(&ball) {
            let left = self.max_steps - track.steps;
            let before = ball.pos_mm;
            match ball.phase {
                BallPhase::Skidding => {
                    let m = self.skid_rk4_steps(&model, &ball, left);
                    if m > 0 {
                        model.skid_rk4(&mut ball, f64::from(m) * dt);
                        surface = None;
                        track.steps += u64::from(m);
                    } else if self.clear_of_rim(&ball, dt) {
                        let s = surface
                            .unwrap_or_else(|| self.green.surface(ball.pos_mm[0], ball.pos_mm[1]));
                        surface = Some(self.skid_step(&mut ball, s));
                        track.steps += 1;
                    } else {
                        surface = None;
                        self.reference_step(&mut ball, &mut track, observe);
                        continue;
                    }
                }
                BallPhase::Rolling => {
                    let m = self.roll_rk4_steps(&ball, left);
                    if m == 0 {
                        self.reference_step(&mut ball, &mut track, observe);
                        continue;
                    }
                    let (p, v) = model.roll_rk4(ball.pos_mm, ball.vel_mm_s, f64::from(m) * dt);
                    ball.pos_mm = p;
                    ball.vel_mm_s = v;
                    ball.spin_mm_s = v;
                    track.steps += u64::from(m);
                }
                _ => {
                    self.reference_step(&mut ball, &mut track, observe);
                    continue;
                }
            }
            track.closest = track.closest.min(self.closest_on(before, ball.pos_mm));
            observe(&Knot {
                step: track.steps,
                ball,
                event: BallEvent::None,
            });
        }
        track.result(&ball, dt)
    }

    /// The ball cannot reach within [`RIM_MARGIN_MM`] of the rim in `h` seconds at no more than
    /// its present speed (true without a cup).
    fn clear_of_rim(&self, ball: &BallState, h: f64) -> bool {
        match &self.hole {
            Some(hole) => {
                self.cup_distance(ball.pos_mm) - hole.config.radius_mm - RIM_MARGIN_MM
                    > len(ball.vel_mm_s) * h
            }
            None => true,
        }
    }

    /// One skid step with exactly the arithmetic of the reference's (`BallState::step` for a
    /// skidding ball), less what does not change the path away from the cup: no rim test, no
    /// centre height, and the surface at the end of the step (`surface` at its start) looked up
    /// once for both this step's energy balance and the next step's slope. Returns the surface
    /// under the ball afterwards.
    fn skid_step(&self, ball: &mut BallState, surface: (f64, [f64; 2])) -> (f64, [f64; 2]) {
        let energy = |v: [f64; 2], u: [f64; 2], h: f64| {
            0.5 * (v[0] * v[0] + v[1] * v[1]) + 0.2 * (u[0] * u[0] + u[1] * u[1]) + G_MM_S2 * h
        };
        let dt = self.cfg.dt_s;
        let [x, y] = ball.pos_mm;
        let (h0, g0) = surface;
        let v = ball.vel_mm_s;
        let u = ball.spin_mm_s;
        let slip = [v[0] - u[0], v[1] - u[1]];
        let s = (slip[0] * slip[0] + slip[1] * slip[1]).sqrt();
        let mu_g = self.cfg.skid_friction * G_MM_S2;
        if s <= 3.5 * mu_g * dt {
            let r = [
                (5.0 * v[0] + 2.0 * u[0]) / 7.0,
                (5.0 * v[1] + 2.0 * u[1]) / 7.0,
            ];
            ball.vel_mm_s = r;
            ball.spin_mm_s = r;
            ball.phase = BallPhase::Rolling;
            return surface;
        }
        let sh = [slip[0] / s, slip[1] / s];
        let n = (1.0 + g0[0] * g0[0] + g0[1] * g0[1]).sqrt();
        let a = [
            -G_MM_S2 * g0[0] / n - mu_g * sh[0],
            -G_MM_S2 * g0[1] / n - mu_g * sh[1],
        ];
        let mut v1 = [v[0] + a[0] * dt, v[1] + a[1] * dt];
        let mut u1 = [
            u[0] + 2.5 * mu_g * sh[0] * dt,
            u[1] + 2.5 * mu_g * sh[1] * dt,
        ];
        let p1 = [x + 0.5 * (v[0] + v1[0]) * dt, y + 0.5 * (v[1] + v1[1]) * dt];
        let after = self.green.surface(p1[0], p1[1]);
        let e_target = energy(v, u, h0) - mu_g * s * dt;
        let k_target = e_target - G_MM_S2 * after.0;
        let k_now = energy(v1, u1, 0.0);
        ball.pos_mm = p1;
        if k_target <= 0.0 || k_now <= 0.0 {
            ball.vel_mm_s = [0.0; 2];
            ball.spin_mm_s = [0.0; 2];
            ball.phase = BallPhase::Rolling;
            return after;
        }
        let f = (k_target / k_now).sqrt().min(1.0);
        for k in 0..2 {
            v1[k] *= f;
            u1[k] *= f;
        }
        ball.vel_mm_s = v1;
        ball.spin_mm_s = u1;
        after
    }

    fn reference_step<O: FnMut(&Knot)>(
        &self,
        ball: &mut BallState,
        track: &mut Track,
        observe: &mut O,
    ) {
        let before = ball.pos_mm;
        let event = ball.step(self.green, self.hole.as_ref(), &self.cfg, self.cfg.dt_s);
        track.steps += 1;
        track.closest = track.closest.min(self.closest_on(before, ball.pos_mm));
        match event {
            BallEvent::Dropped => {
                track.holed = true;
                // Over the rim into the cup: how near the centre its line would have passed.
                if let Some(h) = &self.hole {
                    track.closest =
                        track
                            .closest
                            .min(line_distance(ball.pos_mm, ball.vel_mm_s, h.centre_mm));
                }
            }
            BallEvent::LippedOut => track.lipped_out = true,
            _ => {}
        }
        observe(&Knot {
            step: track.steps,
            ball: *ball,
            event,
        });
    }

    /// How many reference steps the next Runge–Kutta step of a skid may span, at most `left`
    /// (0: take reference steps). It must leave [`SKID_TAIL_STEPS`] of the skid to the
    /// reference's arithmetic and stay clear of the rim.
    fn skid_rk4_steps(&self, model: &Modified<'_>, ball: &BallState, left: u64) -> u32 {
        let (v, u) = (ball.vel_mm_s, ball.spin_mm_s);
        let s = len([v[0] - u[0], v[1] - u[1]]);
        let dt = self.cfg.dt_s;
        // Slip shrinks at 7/2·μg, give or take the slope's pull (g times the steepest slope).
        let rate_max = 3.5 * model.mu_g + G_MM_S2 * self.green.max_slope();
        let tail = f64::from(SKID_TAIL_STEPS) * 3.5 * model.mu_g * dt;
        let m = ((s - tail) / (rate_max * dt))
            .min(self.skid_step_mm / (len(v) * dt))
            .min(f64::from(MAX_STEPS_PER_RK4))
            .min(left as f64)
            .floor();
        if m.is_nan() || m < 1.0 || !self.clear_of_rim(ball, m * dt) {
            return 0;
        }
        m as u32
    }

    /// How many reference steps the next rolling Runge–Kutta step may span, at most `left`
    /// (0: take a reference step).
    fn roll_rk4_steps(&self, ball: &BallState, left: u64) -> u32 {
        let vel = ball.vel_mm_s;
        let v = len(vel);
        if v.is_nan() || v <= 0.0 {
            return 0;
        }
        let a = self.accel_bound;
        // Keep at least half the speed: away from the stop, where the equation is smooth.
        let mut h = (0.5 * v / a).min(self.roll_step_mm / v);
        if let Some(hole) = &self.hole {
            let c = hole.centre_mm;
            let keep_out = hole.config.radius_mm + RIM_MARGIN_MM;
            let to_cup = [c[0] - ball.pos_mm[0], c[1] - ball.pos_mm[1]];
            let d = len(to_cup);
            let gap = d - keep_out;
            if gap <= 0.0 {
                return 0;
            }
            // Within h the ball travels less than v·h + a·h²/2: the h that just closes the gap.
            let h_gap = 2.0 * gap / (v + (v * v + 2.0 * a * gap).sqrt());
            // Or: its line passes the cup at `miss` (at its distance now if it is moving away),
            // and within h the path strays from that line by less than a·h²/2: allow it half
            // the clearance.
            let along = (to_cup[0] * vel[0] + to_cup[1] * vel[1]) / v;
            let miss = if along > 0.0 {
                (to_cup[0] * vel[1] - to_cup[1] * vel[0]).abs() / v
            } else {
                d
            };
            let h_line = ((miss - keep_out).max(0.0) / a).sqrt();
            h = h.min(h_gap.max(h_line));
        }
        let m = (h / self.cfg.dt_s)
            .min(f64::from(MAX_STEPS_PER_RK4))
            .min(left as f64)
            .floor();
        if m >= 1.0 {
            m as u32
        } else {
            0
        }
    }
}

/// Bookkeeping shared by both integrators.
struct Track {
    steps: u64,
    closest: f64,
    holed: bool,
    lipped_out: bool,
}

impl Track {
    fn new(closest: f64) -> Self {
        Track {
            steps: 0,
            closest,
            holed: false,
            lipped_out: false,
        }
    }

    fn done(&self, ball: &BallState) -> bool {
        self.holed || !ball.is_moving()
    }

    fn result(&self, ball: &BallState, dt: f64) -> PuttResult {
        PuttResult {
            rest_mm: ball.pos_mm,
            closest_mm: self.closest,
            holed: self.holed || ball.in_cup(),
            lipped_out: self.lipped_out,
            time_s: self.steps as f64 * dt,
            settled: self.done(ball),
        }
    }
}

/// The modified equations of the reference's skid and roll (see the module documentation).
struct Modified<'a> {
    green: &'a Green,
    /// Rolling resistance, mm/s².
    a_r: f64,
    /// Sliding friction's deceleration μ·g, mm/s².
    mu_g: f64,
    /// Half the reference step, s: how far its force lags and its trims lead or lag.
    lag: f64,
}

impl<'a> Modified<'a> {
    fn new(green: &'a Green, cfg: &BallConfig) -> Self {
        Modified {
            green,
            a_r: green.rolling_resistance_mm_s2(),
            mu_g: cfg.skid_friction * G_MM_S2,
            lag: 0.5 * cfg.dt_s,
        }
    }

    /// The slope as the reference's step feels it at `p` moving at `v` (see the module
    /// documentation): the interpolated gradient half a step back along the path (moved there
    /// by its derivative across the cell), 1/n = 1/√(1 + |∇h|²) of it, and the rate the ball
    /// climbs as the energy balance sees it, dh/dt in mm/s: the bilinear height's difference
    /// across one step of travel centred on `p`. (Inside a cell that is the bilinear height's
    /// gradient; a step that straddles a cell edge blends the two cells' slopes, and since the
    /// balance only ever lowers the speed, the blend does not average out: on the rough green it
    /// moves rest points by some 0.1 mm.)
    #[inline]
    fn slope(&self, p: [f64; 2], v: [f64; 2]) -> ([f64; 2], f64, f64) {
        let half = [v[0] * self.lag, v[1] * self.lag];
        let slope = self.green.slope_sample(p[0], p[1], half);
        let (g, j) = (slope.gradient, slope.jacobian);
        let gi = [
            g[0] - j[0][0] * half[0] - j[0][1] * half[1],
            g[1] - j[1][0] * half[0] - j[1][1] * half[1],
        ];
        let g2 = gi[0] * gi[0] + gi[1] * gi[1];
        // 1/√(1 + g²) by its series up to 5 % slope (the first omitted term, 5/16·g⁶, is below
        // 5e-9 there), exactly where it is steeper.
        let inv_n = if g2 < 0.0025 {
            1.0 - g2 * (0.5 - 0.375 * g2)
        } else {
            1.0 / (1.0 + g2).sqrt()
        };
        (gi, inv_n, slope.rise / (2.0 * self.lag))
    }

    /// Time derivative of a rolling ball's (x, y, vx, vy), `v` non-zero.
    #[inline]
    fn roll_rate(&self, y: &[f64; 4]) -> [f64; 4] {
        let (p, v) = ([y[0], y[1]], [y[2], y[3]]);
        let (gi, inv_n, climb) = self.slope(p, v);
        let k = -ROLL_SHARE * G_MM_S2 * inv_n;
        let a_s = [k * gi[0], k * gi[1]];
        let inv_sp = 1.0 / (v[0] * v[0] + v[1] * v[1]).sqrt();
        let d = [v[0] * inv_sp, v[1] * inv_sp];
        let along_force = a_s[0] * d[0] + a_s[1] * d[1];
        let along_energy = -ROLL_SHARE * G_MM_S2 * climb * inv_sp;
        // The reference keeps the lower of the two speeds each step, after it has moved the
        // ball with the force's: the correction reaches the position half a step late.
        let corr = (along_energy - along_force).min(0.0);
        // It slows the ball along where the slope has turned it by the end of the step, half a
        // step ahead of the velocity.
        // (To first order in the lag, as the lag itself.)
        let turn = self.lag * inv_sp;
        let e = [
            d[0] + (a_s[0] - along_force * d[0]) * turn,
            d[1] + (a_s[1] - along_force * d[1]) * turn,
        ];
        let extra = corr - self.a_r;
        let late = corr * self.lag;
        [
            v[0] - e[0] * late,
            v[1] - e[1] * late,
            a_s[0] + e[0] * extra,
            a_s[1] + e[1] * extra,
        ]
    }

    /// Time derivative of a skidding ball's (x, y, vx, vy, ux, uy) (`u` the spin as a contact
    /// speed, as in [`BallState`]), the slip non-zero. The reference's skid step, as for the
    /// roll, pushes with the slope and the friction at the start of the step and then trims
    /// both speeds by one factor to its energy balance; that balance charges the slip at the
    /// start of the step for the whole step, which costs 7/4·(μg)²·dt of kinetic energy per
    /// second beyond the continuous skid.
    #[inline]
    fn skid_rate(&self, y: &[f64; 6]) -> [f64; 6] {
        let (p, v, u) = ([y[0], y[1]], [y[2], y[3]], [y[4], y[5]]);
        let (gi, inv_n, climb) = self.slope(p, v);
        let a_g = [-G_MM_S2 * gi[0] * inv_n, -G_MM_S2 * gi[1] * inv_n];
        let mu_g = self.mu_g;
        let slip = [v[0] - u[0], v[1] - u[1]];
        let inv_s = 1.0 / (slip[0] * slip[0] + slip[1] * slip[1]).sqrt();
        let sh = [slip[0] * inv_s, slip[1] * inv_s];
        // The slip's direction at the start of the step: turned back by the slope's pull across
        // it (friction only shortens it), to first order in the lag.
        let across = a_g[0] * sh[0] + a_g[1] * sh[1];
        let turn = self.lag * inv_s;
        let sb = [
            sh[0] - (a_g[0] - across * sh[0]) * turn,
            sh[1] - (a_g[1] - across * sh[1]) * turn,
        ];
        let a = [a_g[0] - mu_g * sb[0], a_g[1] - mu_g * sb[1]];
        let b = [2.5 * mu_g * sb[0], 2.5 * mu_g * sb[1]];
        // Energy target less the force update's kinetic energy, per second.
        let slope_diff = G_MM_S2 * ((v[0] * gi[0] + v[1] * gi[1]) * inv_n - climb);
        let charged = mu_g * (3.5 * mu_g - (a_g[0] * sb[0] + a_g[1] * sb[1])) * self.lag;
        let q = (slope_diff - charged).min(0.0);
        let lambda = q / (v[0] * v[0] + v[1] * v[1] + 0.4 * (u[0] * u[0] + u[1] * u[1]));
        // Trimmed at the end of the step: along the velocities half a step on, and reaching the
        // position half a step late.
        let vl = [v[0] + a[0] * self.lag, v[1] + a[1] * self.lag];
        let ul = [u[0] + b[0] * self.lag, u[1] + b[1] * self.lag];
        let late = lambda * self.lag;
        [
            v[0] - vl[0] * late,
            v[1] - vl[1] * late,
            a[0] + lambda * vl[0],
            a[1] + lambda * vl[1],
            b[0] + lambda * ul[0],
            b[1] + lambda * ul[1],
        ]
    }

    /// One classical Runge–Kutta step of the skidding ball over `h` seconds.
    fn skid_rk4(&self, ball: &mut BallState, h: f64) {
        let (p, v, u) = (ball.pos_mm, ball.vel_mm_s, ball.spin_mm_s);
        let y = rk4([p[0], p[1], v[0], v[1], u[0], u[1]], h, |y| {
            self.skid_rate(y)
        });
        ball.pos_mm = [y[0], y[1]];
        ball.vel_mm_s = [y[2], y[3]];
        ball.spin_mm_s = [y[4], y[5]];
    }

    /// One classical Runge–Kutta step of the rolling ball over `h` seconds.
    fn roll_rk4(&self, p: [f64; 2], v: [f64; 2], h: f64) -> ([f64; 2], [f64; 2]) {
        let y = rk4([p[0], p[1], v[0], v[1]], h, |y| self.roll_rate(y));
        ([y[0], y[1]], [y[2], y[3]])
    }
}

/// One classical fourth-order Runge–Kutta step of `y' = f(y)` over `h`.
#[inline]
fn rk4<const N: usize>(y: [f64; N], h: f64, f: impl Fn(&[f64; N]) -> [f64; N]) -> [f64; N] {
    let at = |k: &[f64; N], s: f64| -> [f64; N] { std::array::from_fn(|i| y[i] + k[i] * s) };
    let k1 = f(&y);
    let k2 = f(&at(&k1, 0.5 * h));
    let k3 = f(&at(&k2, 0.5 * h));
    let k4 = f(&at(&k3, h));
    let s = h / 6.0;
    std::array::from_fn(|i| y[i] + s * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}
