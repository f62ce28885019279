//! The simulated world the firmware's motors act on and the cameras look at.
//!
//! [`World`] holds the green, the cup, the ball, the robot's body and the putter, all on one
//! virtual clock in microseconds. It implements the firmware's [`ArmHardware`] and
//! [`BaseHardware`] traits: wrist steps swing the club (and strike the ball when the face passes
//! the address pitch), velocity commands turn and drive the base. Between firmware ticks the
//! caller advances time with [`World::advance_to`]. The ball moves on the reference
//! integrator's fixed small time step (`ball::BallState::step`): each putt is rolled ahead at
//! its launch by the fast integrator (`roll`, agreeing with the reference to a millimetre) and
//! read back on that grid (`trace`); `WorldConfig::reference_physics` steps the reference
//! instead. Everything random — the green, strike errors, base slip, sensor noise — is drawn from
//! generators seeded from [`WorldConfig::seed`], so a seed fixes every outcome and every frame.
//!
//! Frames: the world frame is the robot-base frame at power-on (+Y forward, +X right, +Z up,
//! origin at the base centre on the green). Ground truth is available in both frames.

pub mod ball;
pub mod batch;
pub mod camera;
pub mod cup;
pub mod green;
pub mod plant;
pub mod putter;
pub mod render;
pub mod robot;
pub mod roll;
pub mod scripted;
pub mod serving;
pub mod socket;
pub mod survey;
pub mod trace;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use ball::{BallConfig, BallEvent, BallPhase, BallState, Hole};
use camera::{CameraRigConfig, PinholeCamera};
use cup::CupConfig;
use firmware::hal::{ArmHardware, Axis, BaseHardware, Direction, Timer};
use green::{Green, GreenConfig, GreenConfigError};
use putter::{PutterConfig, Strike, WristTracker};
use render::RenderConfig;
use robot::{Robot, RobotConfig};
use roll::{Knot, PuttRoller};
use trace::BallTrace;

/// Everything that defines a world. `Default` is the standard simulated green of the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldConfig {
    /// One seed for the green, the strike errors, the base's slip and the sensor noise.
    pub seed: u64,
    pub green: GreenConfig,
    pub ball: BallConfig,
    pub cup: CupConfig,
    pub putter: PutterConfig,
    pub robot: RobotConfig,
    pub cameras: CameraRigConfig,
    pub render: RenderConfig,
    /// Ground-truth path sampling interval, µs.
    pub path_sample_us: u64,
    /// Integrate the ball with the reference integrator, one fixed step at a time, instead of
    /// rolling each putt ahead with the fast one ([`roll::PuttRoller`]); for comparing the two.
    pub reference_physics: bool,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            seed: 1,
            green: GreenConfig::default(),
            ball: BallConfig::default(),
            cup: CupConfig::default(),
            putter: PutterConfig::default(),
            robot: RobotConfig::default(),
            cameras: CameraRigConfig::default(),
            render: RenderConfig::default(),
            path_sample_us: 5_000,
            reference_physics: false,
        }
    }
}

impl WorldConfig {
    /// The flat, noise-free world: no hills or tilt, perfect strikes, a base that turns exactly.
    pub fn flat_ideal(seed: u64) -> Self {
        WorldConfig {
            seed,
            green: GreenConfig::flat(),
            putter: PutterConfig::default().ideal(),
            robot: RobotConfig::default().ideal(),
            ..WorldConfig::default()
        }
    }
}

/// A world that cannot be built or a request it cannot honour.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorldError {
    #[error(transparent)]
    Green(#[from] GreenConfigError),
    #[error("bad world configuration: {0}")]
    Config(&'static str),
    #[error("position ({x_mm:.1}, {y_mm:.1}) mm is not a finite point on the green")]
    BadPosition { x_mm: f64, y_mm: f64 },
}

/// One sample of the ball's true path, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    pub t_us: u64,
    pub pos_mm: [f64; 3],
}

/// Ground truth of one putt, from the strike on.
#[derive(Debug, Clone, PartialEq)]
pub struct PuttTruth {
    pub strike: Strike,
    /// Launch velocity on the green, world frame, mm/s.
    pub launch_mm_s: [f64; 2],
    /// Sampled every `path_sample_us`, plus the launch, the drop and the stop.
    pub path: Vec<PathSample>,
    /// Where the ball came to rest on the green (None while moving or once holed).
    pub rest_mm: Option<[f64; 3]>,
    /// It dropped into the cup.
    pub dropped: bool,
    /// It lipped out or rolled over the hole at least once.
    pub lipped_out: bool,
    /// Time the ball stopped or came to rest in the cup.
    pub finished_us: Option<u64>,
}

impl PuttTruth {
    /// The ball is no longer moving.
    pub fn finished(&self) -> bool {
        self.finished_us.is_some()
    }

    /// Closest approach of the ball's centre to a point on the green, from the sampled path:
    /// (distance mm, sample).
    pub fn closest_to(&self, p_mm: [f64; 2]) -> Option<(f64, PathSample)> {
        self.path
            .iter()
            .map(|s| ((s.pos_mm[0] - p_mm[0]).hypot(s.pos_mm[1] - p_mm[1]), *s))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }
}

/// The simulated world.
#[derive(Debug, Clone)]
pub struct World {
    cfg: WorldConfig,
    green: std::sync::Arc<Green>,
    hole: Option<Hole>,
    ball: Option<BallState>,
    robot: Robot,
    wrist: WristTracker,
    now_us: u64,
    physics_us: u64,
    dt_us: u64,
    next_sample_us: u64,
    rng_strike: ChaCha8Rng,
    rng_base: ChaCha8Rng,
    putt: Option<PuttTruth>,
    strikes: u64,
    cameras: [PinholeCamera; 2],
    /// Time of the latest arm step and the interval before it, µs.
    last_arm_step_us: Option<u64>,
    arm_step_interval_us: u64,
    /// The putt rolled ahead at its launch, while the ball follows it (`tracing`), and the
    /// launch time it counts steps from.
    trace: BallTrace,
    tracing: bool,
    launch_us: u64,
    /// Exposures a camera asked for and the scene each one took, in the order asked
    /// ([`World::expose_at`]).
    exposures: Vec<Exposure>,
    next_exposure: u64,
}

/// One camera exposure asked of the world: its ticket, its time, and the scene once the
/// world's clock has reached it.
#[derive(Debug, Clone)]
struct Exposure {
    ticket: u64,
    t_us: u64,
    scene: Option<render::Scene>,
}

/// The most exposures the world keeps waiting at once: two per camera for a handful of
/// clients. One asked for and never collected (its client gone) is dropped, oldest first,
/// beyond it.
const MAX_EXPOSURES: usize = 64;

impl World {
    pub fn new(cfg: WorldConfig) -> Result<World, WorldError> {
        let b = &cfg.ball;
        if !(b.radius_mm > 0.0 && b.radius_mm.is_finite()) {
            return Err(WorldError::Config("ball radius must be positive"));
        }
        if !(b.dt_s > 0.0 && b.dt_s <= 0.01) {
            return Err(WorldError::Config("ball time step must be in (0, 10 ms]"));
        }
        if !(b.skid_friction > 0.0 && b.skid_friction.is_finite()) {
            return Err(WorldError::Config("skid friction must be positive"));
        }
        if !(cfg.cup.radius_mm > b.radius_mm && cfg.cup.depth_mm > 2.0 * b.radius_mm) {
            return Err(WorldError::Config(
                "the cup must be wider and deeper than the ball",
            ));
        }
        let p = &cfg.putter;
        let finite = [
            p.wrist_rad_per_step,
            p.v_ref_mm_s,
            p.omega0_rad_s,
            p.omega_ref_rad_s,
            p.exponent,
            p.smash_factor,
            p.contact_sigma,
            p.face_sigma_rad,
            p.offset_mm,
            p.ball_ahead_mm,
            p.roll_rad_per_step,
            p.strike_zone_across_mm,
            p.strike_zone_along_mm,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite
            || p.omega_ref_rad_s <= 0.0
            || p.wrist_rad_per_step <= 0.0
            || p.strike_zone_across_mm < 0.0
            || p.strike_zone_along_mm < 0.0
        {
            return Err(WorldError::Config(
                "putter parameters must be finite, with positive wrist resolution and ω_ref",
            ));
        }
        if cfg.path_sample_us == 0 {
            return Err(WorldError::Config("path sample interval must be positive"));
        }
        cfg.cameras.check().map_err(WorldError::Config)?;
        let r = &cfg.render;
        if !(r.noise_sigma.is_finite() && r.noise_sigma >= 0.0 && (1..=16).contains(&r.supersample))
        {
            return Err(WorldError::Config(
                "render noise must be finite and non-negative, supersampling 1..=16",
            ));
        }
        let green = Green::generate(&cfg.green, cfg.seed)?;
        let cameras = cfg.cameras.build(cfg.seed);
        let dt_us = ((b.dt_s * 1e6).round() as u64).max(1);
        Ok(World {
            green: std::sync::Arc::new(green),
            hole: None,
            ball: None,
            robot: Robot::new(cfg.robot),
            wrist: WristTracker::new(),
            now_us: 0,
            physics_us: 0,
            dt_us,
            next_sample_us: 0,
            rng_strike: ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x7374_7269_6b65_0002),
            rng_base: ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x6261_7365_0000_0003),
            putt: None,
            strikes: 0,
            cameras,
            last_arm_step_us: None,
            arm_step_interval_us: u64::MAX,
            trace: BallTrace::default(),
            tracing: false,
            launch_us: 0,
            exposures: Vec::new(),
            next_exposure: 0,
            cfg,
        })
    }

    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// The green, shared (it never changes once the world is built).
    pub fn green_shared(&self) -> std::sync::Arc<Green> {
        self.green.clone()
    }

    pub fn green(&self) -> &Green {
        &self.green
    }

    /// The two cameras' true intrinsics and poses on the robot (left, right).
    pub fn cameras(&self) -> &[PinholeCamera; 2] {
        &self.cameras
    }

    /// Mount these cameras (left, right) instead of the ones drawn from the world's seed: a
    /// robot whose cameras were mounted (and calibrated) once, carried from green to green.
    pub fn mount_cameras(&mut self, cameras: [PinholeCamera; 2]) {
        self.cameras = cameras;
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Virtual time, µs since power-on.
    pub fn now_us(&self) -> u64 {
        self.now_us
    }

    /// Advance virtual time to `t_us` (never backwards), integrating the ball and the base.
    ///
    /// The ball moves on the reference integrator's time grid (`ball.dt_s`): a putt rolled
    /// ahead at launch is read back at the last grid step before `t_us`, its path sampled as
    /// the reference would sample it; where the roll ahead ended (at rest, over the rim, at its
    /// time limit) or was cut short (the cup moved), the reference's steps take over.
    pub fn advance_to(&mut self, t_us: u64) {
        if t_us <= self.now_us {
            return;
        }
        self.robot.advance(t_us);
        if self.tracing {
            self.follow_trace(t_us);
        }
        let moving = self.ball.is_some_and(|b| b.is_moving());
        if !moving {
            self.physics_us = t_us;
        } else {
            while self.physics_us + self.dt_us <= t_us {
                self.physics_us += self.dt_us;
                self.step_ball();
                if !self.ball.is_some_and(|b| b.is_moving()) {
                    self.physics_us = t_us;
                    break;
                }
            }
        }
        self.now_us = t_us;
        self.take_due_exposures();
    }

    /// Ask for the scene at world time `t_us`, as a camera's shutter would take it: the world
    /// as it is at the end of the first advance that reaches `t_us` (within one of the
    /// caller's steps of it), however long after that the scene is collected. A thread that
    /// renders frames beside the loop that advances the world so shows each frame's scene at
    /// its own time, not at whenever the thread was next scheduled. Collect it with
    /// [`World::take_exposure`].
    pub fn expose_at(&mut self, t_us: u64) -> u64 {
        let ticket = self.next_exposure;
        self.next_exposure += 1;
        if self.exposures.len() >= MAX_EXPOSURES {
            self.exposures.remove(0);
        }
        self.exposures.push(Exposure {
            ticket,
            t_us,
            scene: None,
        });
        self.take_due_exposures();
        ticket
    }

    /// The scene of exposure `ticket` and its time, once the world has reached that time (the
    /// exposure is then forgotten); `None` before, or for a ticket it does not hold.
    pub fn take_exposure(&mut self, ticket: u64) -> Option<(render::Scene, u64)> {
        let i = self
            .exposures
            .iter()
            .position(|e| e.ticket == ticket && e.scene.is_some())?;
        let e = self.exposures.remove(i);
        e.scene.map(|s| (s, e.t_us))
    }

    /// Whether the world still holds exposure `ticket` (taken or waiting).
    pub fn holds_exposure(&self, ticket: u64) -> bool {
        self.exposures.iter().any(|e| e.ticket == ticket)
    }

    fn take_due_exposures(&mut self) {
        if self
            .exposures
            .iter()
            .any(|e| e.scene.is_none() && e.t_us <= self.now_us)
        {
            let scene = render::Scene::of(self);
            for e in &mut self.exposures {
                if e.scene.is_none() && e.t_us <= self.now_us {
                    e.scene = Some(scene.clone());
                }
            }
        }
    }

    /// Advance virtual time by `dt_us`.
    pub fn advance_by(&mut self, dt_us: u64) {
        self.advance_to(self.now_us.saturating_add(dt_us));
    }

    /// Move the ball along the rolled-ahead putt to the last grid step at or before `t_us`,
    /// recording the path samples and events on the way.
    fn follow_trace(&mut self, t_us: u64) {
        let dt = self.dt_us;
        let dt_s = self.cfg.ball.dt_s;
        let t0 = self.launch_us;
        let r = self.cfg.ball.radius_mm;
        let end = self.trace.end_step();
        let target = ((t_us - t0) / dt).min(end);
        if self.putt.is_some() {
            loop {
                let sample = self.next_sample_us.saturating_sub(t0).div_ceil(dt);
                let event = self.trace.next_event_step();
                let step = match event {
                    Some(e) if e <= sample => e,
                    _ => sample,
                };
                if step > target {
                    break;
                }
                let t = t0 + step * dt;
                let (state, event) = if event == Some(step) {
                    match self.trace.take_event_until(step) {
                        Some(k) => (k.ball, k.event),
                        None => break,
                    }
                } else {
                    let b = self.trace.state_at(step, dt_s, &self.green, r);
                    (b, ball::BallEvent::None)
                };
                self.record(t, &state, event, true);
            }
        }
        if target == end {
            self.ball = self.trace.last().map(|k| k.ball);
            self.tracing = false;
        } else {
            self.ball = Some(self.trace.state_at(target, dt_s, &self.green, r));
        }
        self.physics_us = t0 + target * dt;
    }

    /// Roll the ball's putt ahead with the fast integrator from its present state (unless the
    /// configuration asks for the reference, or the ball is not moving).
    fn start_trace(&mut self) {
        self.tracing = false;
        let Some(ball) = self.ball else { return };
        if self.cfg.reference_physics || !ball.is_moving() {
            return;
        }
        let Ok(roller) = PuttRoller::new(&self.green, self.hole, self.cfg.ball) else {
            return;
        };
        let (green, r) = (&*self.green, self.cfg.ball.radius_mm);
        let trace = &mut self.trace;
        trace.restart(ball);
        roller.trace(ball, |k: &Knot| {
            let mut k = *k;
            if !k.ball.in_cup() {
                k.ball.z_mm = green.height(k.ball.pos_mm[0], k.ball.pos_mm[1]) + r;
            }
            trace.push(&k);
        });
        self.tracing = true;
        self.launch_us = self.now_us;
    }

    /// Stop following the rolled-ahead putt (the ball or the cup changed under it): the
    /// reference steps on from the ball's present state.
    fn end_trace(&mut self) {
        self.tracing = false;
    }

    /// Note the ball's state after a step at `t`: its event, and a path sample if one is due
    /// (`due`) or the event calls for one.
    fn record(&mut self, t: u64, state: &BallState, event: BallEvent, due: bool) {
        let Some(putt) = self.putt.as_mut() else {
            return;
        };
        let sample = PathSample {
            t_us: t,
            pos_mm: [state.pos_mm[0], state.pos_mm[1], state.z_mm],
        };
        let mut record = due;
        match event {
            BallEvent::Stopped => {
                putt.rest_mm = Some(sample.pos_mm);
                putt.finished_us = Some(t);
                record = true;
            }
            BallEvent::Dropped => {
                putt.dropped = true;
                record = true;
            }
            BallEvent::CameToRestInCup => {
                putt.finished_us = Some(t);
                record = true;
            }
            BallEvent::LippedOut => {
                putt.lipped_out = true;
                record = true;
            }
            BallEvent::StartedRolling | BallEvent::None => {}
        }
        if record {
            putt.path.push(sample);
            self.next_sample_us = t + self.cfg.path_sample_us;
        }
    }

    fn step_ball(&mut self) {
        let Some(ball) = self.ball.as_mut() else {
            return;
        };
        let dt = self.dt_us as f64 * 1e-6;
        let event = ball.step(&self.green, self.hole.as_ref(), &self.cfg.ball, dt);
        let state = *ball;
        let t = self.physics_us;
        self.record(t, &state, event, t >= self.next_sample_us);
    }

    // ---- set-up -------------------------------------------------------------------------------

    /// Cut the hole at (x, y) in the world frame.
    pub fn set_cup(&mut self, x_mm: f64, y_mm: f64) -> Result<(), WorldError> {
        if !(x_mm.is_finite() && y_mm.is_finite()) {
            return Err(WorldError::BadPosition { x_mm, y_mm });
        }
        self.end_trace();
        self.hole = Some(Hole {
            centre_mm: [x_mm, y_mm],
            config: self.cfg.cup,
        });
        Ok(())
    }

    /// Cut the hole `distance_mm` from the base centre, `bearing_rad` from the robot's current
    /// forward direction (positive = to the left, counter-clockwise).
    pub fn set_cup_from_robot(
        &mut self,
        distance_mm: f64,
        bearing_rad: f64,
    ) -> Result<(), WorldError> {
        let p = [
            -distance_mm * bearing_rad.sin(),
            distance_mm * bearing_rad.cos(),
            0.0,
        ];
        let w = self.robot.to_world(p);
        self.set_cup(w[0], w[1])
    }

    /// Take the hole away (the green without a cup).
    pub fn remove_cup(&mut self) {
        self.end_trace();
        self.hole = None;
    }

    /// Put a ball at rest in front of the putter face at its current pose; the wrist's current
    /// pitch becomes the address pitch. Clears the previous putt's ground truth.
    pub fn place_ball_at_address(&mut self) {
        let (p, _) = self.robot.address_in_robot(&self.cfg.putter);
        let w = self.robot.to_world([p[0], p[1], 0.0]);
        self.ball = Some(BallState::resting_at(
            &self.green,
            self.cfg.ball.radius_mm,
            [w[0], w[1]],
        ));
        self.wrist.set_address();
        self.putt = None;
        self.end_trace();
    }

    /// Whether a ball rests within the putter's strike zone of the address point: where a
    /// swing from the current pose strikes it (`PutterConfig::strike_zone_across_mm`, `strike_zone_along_mm`).
    pub fn ball_in_strike_zone(&self) -> bool {
        let Some(ball) = self.ball else {
            return false;
        };
        if ball.phase != BallPhase::Resting {
            return false;
        }
        let (p, dir) = self.robot.address_in_robot(&self.cfg.putter);
        let b = self.robot.to_robot([ball.pos_mm[0], ball.pos_mm[1], 0.0]);
        let d = [b[0] - p[0], b[1] - p[1]];
        let along = d[0] * dir[0] + d[1] * dir[1];
        let across = d[0] * dir[1] - d[1] * dir[0];
        let p = &self.cfg.putter;
        along.abs() <= p.strike_zone_along_mm && across.abs() <= p.strike_zone_across_mm
    }

    /// Put a ball at rest anywhere (world frame), not at address: it is struck only if the
    /// robot later stands so that it lies in the putter's strike zone.
    pub fn place_ball(&mut self, x_mm: f64, y_mm: f64) -> Result<(), WorldError> {
        if !(x_mm.is_finite() && y_mm.is_finite()) {
            return Err(WorldError::BadPosition { x_mm, y_mm });
        }
        self.ball = Some(BallState::resting_at(
            &self.green,
            self.cfg.ball.radius_mm,
            [x_mm, y_mm],
        ));
        self.wrist.clear_address();
        self.putt = None;
        self.end_trace();
        Ok(())
    }

    /// Remove the ball from the green.
    pub fn remove_ball(&mut self) {
        self.end_trace();
        self.ball = None;
        self.wrist.clear_address();
    }

    /// Launch the ball directly (physics-only putts): `speed_mm_s` towards `direction_rad`
    /// (world frame, radians from +X towards +Y), sliding without spin.
    pub fn launch_ball(&mut self, speed_mm_s: f64, direction_rad: f64) {
        let strike = Strike {
            t_us: self.now_us,
            backswing_steps: 0.0,
            wrist_rate_steps_s: 0.0,
            head_speed_mm_s: speed_mm_s / self.cfg.putter.smash_factor,
            ball_speed_mm_s: speed_mm_s,
            face_angle_rad: 0.0,
        };
        self.launch_with(strike, [direction_rad.cos(), direction_rad.sin()]);
    }

    /// Like [`World::launch_ball`], but the ball starts already rolling without slip.
    pub fn roll_ball(&mut self, speed_mm_s: f64, direction_rad: f64) {
        self.launch_ball(speed_mm_s, direction_rad);
        if let Some(b) = self.ball.as_mut() {
            b.launch_rolling(b.vel_mm_s);
        }
        self.start_trace();
    }

    fn launch_with(&mut self, strike: Strike, dir: [f64; 2]) {
        let Some(ball) = self.ball.as_mut() else {
            return;
        };
        let v = [
            dir[0] * strike.ball_speed_mm_s,
            dir[1] * strike.ball_speed_mm_s,
        ];
        ball.launch(v);
        self.wrist.clear_address();
        self.physics_us = self.now_us;
        self.next_sample_us = self.now_us + self.cfg.path_sample_us;
        self.strikes += 1;
        self.putt = Some(PuttTruth {
            strike,
            launch_mm_s: v,
            path: vec![PathSample {
                t_us: self.now_us,
                pos_mm: [ball.pos_mm[0], ball.pos_mm[1], ball.z_mm],
            }],
            rest_mm: None,
            dropped: false,
            lipped_out: false,
            finished_us: if ball.is_moving() {
                None
            } else {
                Some(self.now_us)
            },
        });
        self.start_trace();
    }

    /// Run physics until the ball stops or drops, at most `max_s` seconds; returns the truth.
    pub fn run_until_ball_settles(&mut self, max_s: f64) -> Option<&PuttTruth> {
        let end = self.now_us + (max_s * 1e6) as u64;
        while self.now_us < end && self.ball.is_some_and(|b| b.is_moving()) {
            self.advance_by(10_000);
        }
        self.putt.as_ref()
    }

    // ---- ground truth -------------------------------------------------------------------------

    /// Cup centre on the green surface, world frame.
    pub fn cup_world_mm(&self) -> Option<[f64; 3]> {
        self.hole.map(|h| {
            let [x, y] = h.centre_mm;
            [x, y, self.green.height(x, y)]
        })
    }

    /// Cup centre on the green surface in the robot's current frame (as the stereo system
    /// should measure it).
    pub fn cup_robot_mm(&self) -> Option<[f64; 3]> {
        self.cup_world_mm().map(|p| self.robot.to_robot(p))
    }

    pub fn cup_config(&self) -> &CupConfig {
        &self.cfg.cup
    }

    /// The ball's state, if there is one on the green.
    pub fn ball(&self) -> Option<&BallState> {
        self.ball.as_ref()
    }

    /// The ball's centre, world frame.
    pub fn ball_world_mm(&self) -> Option<[f64; 3]> {
        self.ball.map(|b| [b.pos_mm[0], b.pos_mm[1], b.z_mm])
    }

    /// The ball's centre in the robot's current frame.
    pub fn ball_robot_mm(&self) -> Option<[f64; 3]> {
        self.ball_world_mm().map(|p| self.robot.to_robot(p))
    }

    /// Is the ball moving (skidding, rolling or dropping)?
    pub fn ball_moving(&self) -> bool {
        self.ball.is_some_and(|b| b.is_moving())
    }

    /// Did the ball drop?
    pub fn ball_in_cup(&self) -> bool {
        self.ball.is_some_and(|b| b.in_cup())
    }

    /// Phase of the ball, if there is one.
    pub fn ball_phase(&self) -> Option<BallPhase> {
        self.ball.map(|b| b.phase)
    }

    /// Ground truth of the current or last putt.
    pub fn putt(&self) -> Option<&PuttTruth> {
        self.putt.as_ref()
    }

    /// How many strikes have launched a ball since power-on.
    pub fn strikes(&self) -> u64 {
        self.strikes
    }

    /// Time of the latest arm step, µs, and the interval between the latest two distinct step
    /// instants (for callers that choose how finely to tick the firmware).
    pub fn last_arm_step(&self) -> Option<(u64, u64)> {
        self.last_arm_step_us
            .map(|t| (t, self.arm_step_interval_us))
    }

    /// Is the base turning or driving?
    pub fn base_moving(&self) -> bool {
        self.robot.is_moving()
    }

    /// Wrist pitch from the step counts (LW + RW)/2, steps.
    pub fn wrist_pitch_steps(&self) -> f64 {
        self.wrist.pitch_steps()
    }

    /// Wrist roll (LW − RW)/2, steps.
    pub fn wrist_roll_steps(&self) -> f64 {
        self.wrist.roll_steps()
    }

    /// Arm joint positions, steps, in [`Axis`] order.
    pub fn arm_steps(&self) -> [i64; 6] {
        self.robot.arm_steps()
    }

    /// True base heading, radians counter-clockwise from the power-on heading.
    pub fn heading_rad(&self) -> f64 {
        self.robot.heading_rad()
    }

    /// Draw the strikes' and the base's errors from `seed` from now on: for a session of many
    /// holes on one green (one world seed for the green and cameras), each hole its own errors.
    pub fn reseed_noise(&mut self, seed: u64) {
        self.rng_strike = ChaCha8Rng::seed_from_u64(seed ^ 0x7374_7269_6b65_0002);
        self.rng_base = ChaCha8Rng::seed_from_u64(seed ^ 0x6261_7365_0000_0003);
    }

    /// Place the robot (for setting up a test): true pose only, the encoders are unchanged.
    pub fn set_robot_pose(&mut self, position_mm: [f64; 2], heading_rad: f64) {
        self.robot.set_pose(position_mm, heading_rad);
    }

    /// A robot-frame point in the world frame.
    pub fn robot_to_world(&self, p: [f64; 3]) -> [f64; 3] {
        self.robot.to_world(p)
    }

    /// A world point in the robot's current frame.
    pub fn world_to_robot(&self, p: [f64; 3]) -> [f64; 3] {
        self.robot.to_robot(p)
    }
}

impl Timer for World {
    fn now_us(&self) -> u64 {
        self.now_us
    }
}

impl ArmHardware for World {
    fn step(&mut self, axis: Axis, dir: Direction) {
        let d = match dir {
            Direction::Forward => 1,
            Direction::Reverse => -1,
        };
        if !self.robot.step_axis(axis, d) {
            return;
        }
        if let Some(last) = self.last_arm_step_us {
            if self.now_us > last {
                self.arm_step_interval_us = self.now_us - last;
            }
        }
        self.last_arm_step_us = Some(self.now_us);
        let (dl, dr) = match axis {
            Axis::LeftWrist => (d, 0),
            Axis::RightWrist => (0, d),
            _ => return,
        };
        if !self.wrist.has_address() && self.ball_in_strike_zone() {
            // A ball the robot drove up to (not placed by hand): the face stands at its
            // address pitch when the swing begins.
            self.wrist.set_address();
        }
        let t = self.now_us;
        if let Some((back, rate)) = self.wrist.on_step(t, dl, dr) {
            let Some(ball) = self.ball else { return };
            if ball.phase != BallPhase::Resting {
                return;
            }
            let s = putter::strike(
                &self.cfg.putter,
                t,
                back,
                rate,
                self.wrist.roll_steps(),
                &mut self.rng_strike,
            );
            let (_, dir_r) = self.robot.address_in_robot(&self.cfg.putter);
            // The face angle turns the launch direction (positive = left, counter-clockwise).
            let (sn, cs) = s.face_angle_rad.sin_cos();
            let d_r = [cs * dir_r[0] - sn * dir_r[1], sn * dir_r[0] + cs * dir_r[1]];
            let d_w = self.robot.dir_to_world([d_r[0], d_r[1], 0.0]);
            self.launch_with(s, [d_w[0], d_w[1]]);
        }
    }

    fn set_drivers_enabled(&mut self, enabled: bool) {
        self.robot.set_drivers_enabled(enabled);
    }

    fn home_switch(&self, axis: Axis) -> bool {
        self.robot.home_switch(axis)
    }
}

impl BaseHardware for World {
    fn set_velocity(&mut self, rotate_mrad_s: i32, translate_mm_s: i32) {
        self.robot.set_velocity(
            self.now_us,
            rotate_mrad_s,
            translate_mm_s,
            &mut self.rng_base,
        );
    }

    fn heading_urad(&self) -> i64 {
        self.robot.encoder_heading_urad()
    }

    fn odometer_um(&self) -> i64 {
        self.robot.odometer_um()
    }
}
