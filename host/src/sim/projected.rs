//! The projected rig: the simulator's world behind the session's hardware traits, without the
//! firmware, the renderer or the vision; its cameras calibrated like real ones, and one seeded
//! hole at a time. What `arnie sim` runs by default (`--sim-rig fast`).
//!
//! The arm plays each Step on the firmware's own step schedule (`protocol::motion`, through
//! `firmware_sim::world::scripted`) after the same soft-limit check the firmware makes; the base
//! turns by commanding the world's drive; the eyes see the world through the simulator's true
//! pinhole cameras at their frame times: cup and ball centres are projected with Gaussian
//! pixel noise, which is what the vision's sub-pixel centroids deliver on rendered frames, and
//! the snap sequence keeps the seed's timing — the trigger on the left camera's bottom row,
//! L R L R L R each on the selected camera's next frame after a camera-switch lag, the wait,
//! then L R; or, in continuous capture, every frame alternating L R until the ball is still,
//! gone or 12 s have passed. A ball in the cup is not seen (black cup, white ball).
//!
//! The session never sees the true cameras: they are calibrated with the calibration crate
//! from known 3D points projected through them with a little pixel noise, as a surveyor's
//! target field would be on a real green. A hole of its own ([`SimHole::new`]) mounts and
//! calibrates its cameras; a run of many holes mounts and calibrates one robot's cameras once
//! ([`SimCameras`]) and plays every hole with them ([`SimHole::on_rig`]), as a real robot
//! is calibrated once per session, not before every putt.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use calibration::StereoRig;
use firmware::hal::{ArmHardware, BaseHardware};
use firmware_sim::world::camera::PinholeCamera;
use firmware_sim::world::survey::gauss;
use firmware_sim::world::{scripted, World, WorldConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{calibrate_cameras, SimCameras, SimConfig, SimError};
use crate::capture::{RollSighting, RollTiming, RollWatch, Side};
use crate::clock::Clock;
use crate::putt_log::PuttSink;
use crate::session::{
    play_hole, ArmDrive, BallFeeder, BallMiss, BaseDrive, CupMiss, CupSighting, Eyes,
    HardwareError, HoleReport, Refusal, Rig, SessionConfig, SessionError, SessionObserver,
};
use crate::strategy::MM_PER_IN;
use crate::tracking::roll::{RollFrame, RollSeries};
use crate::tracking::{Pixel, Sighting, SnapSeries};

/// The world shared by the rig's parts (one thread; the lock is never contended).
#[derive(Debug, Clone)]
pub struct SharedWorld(Arc<Mutex<World>>);

impl SharedWorld {
    pub fn new(world: World) -> Self {
        SharedWorld(Arc::new(Mutex::new(world)))
    }

    pub fn lock(&self) -> MutexGuard<'_, World> {
        // A poisoned lock means a panic elsewhere already ended the test or program; the world
        // itself is still consistent between calls.
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The arm: Steps on the firmware's schedule, after the firmware's limit check.
#[derive(Debug)]
pub struct SimArm {
    world: SharedWorld,
    position: [i32; 6],
}

impl ArmDrive for SimArm {
    fn home(&mut self) -> Result<(), HardwareError> {
        // The controller energises the drivers when it homes.
        self.world.lock().set_drivers_enabled(true);
        let back = self.position.map(|p| -p);
        if back.iter().any(|&s| s != 0) {
            scripted::play_step(&mut self.world.lock(), 96, back)
                .map_err(|_| HardwareError::Refused(Refusal::Speed(96)))?;
        }
        self.position = [0; 6];
        Ok(())
    }

    fn step(&mut self, speed: u8, steps: [i32; 6]) -> Result<(), HardwareError> {
        let target = protocol::limits::check_step(&self.position, &steps)
            .map_err(|e| HardwareError::Refused(Refusal::Limit(e)))?;
        scripted::play_step(&mut self.world.lock(), speed, steps)
            .map_err(|_| HardwareError::Refused(Refusal::Speed(speed)))?;
        self.position = target;
        Ok(())
    }

    fn stop(&mut self) -> Result<(), HardwareError> {
        Ok(())
    }
}

/// The base: turns in place and drives along its heading by commanding the world's drive for
/// the time the angle or distance takes.
#[derive(Debug)]
pub struct SimBase {
    world: SharedWorld,
    rate_mrad_s: i32,
    drive_mm_s: i32,
}

impl BaseDrive for SimBase {
    fn rotate(&mut self, turn_rad: f64) -> Result<(), HardwareError> {
        if !turn_rad.is_finite() {
            return Err(HardwareError::Refused(Refusal::Turn(turn_rad)));
        }
        let rate = self.rate_mrad_s.max(1);
        let us = (turn_rad.abs() / (f64::from(rate) * 1e-3) * 1e6).round() as u64;
        if us == 0 {
            return Ok(());
        }
        let mut w = self.world.lock();
        w.set_velocity(if turn_rad > 0.0 { rate } else { -rate }, 0);
        w.advance_by(us);
        w.set_velocity(0, 0);
        Ok(())
    }

    fn translate(&mut self, distance_mm: f64) -> Result<(), HardwareError> {
        if !distance_mm.is_finite() {
            return Err(HardwareError::Refused(Refusal::Drive(distance_mm)));
        }
        let rate = self.drive_mm_s.max(1);
        let us = (distance_mm.abs() / f64::from(rate) * 1e6).round() as u64;
        if us == 0 {
            return Ok(());
        }
        let mut w = self.world.lock();
        w.set_velocity(0, if distance_mm > 0.0 { rate } else { -rate });
        w.advance_by(us);
        w.set_velocity(0, 0);
        Ok(())
    }

    fn stop(&mut self) -> Result<(), HardwareError> {
        self.world.lock().set_velocity(0, 0);
        Ok(())
    }
}

/// Puts the ball at address in front of the putter.
#[derive(Debug)]
pub struct SimFeeder {
    world: SharedWorld,
}

impl BallFeeder for SimFeeder {
    fn place_ball(&mut self) -> Result<(), HardwareError> {
        self.world.lock().place_ball_at_address();
        Ok(())
    }
}

/// Virtual time: sleeping advances the world.
#[derive(Debug)]
pub struct WorldClock {
    world: SharedWorld,
}

impl Clock for WorldClock {
    fn now(&self) -> Duration {
        Duration::from_micros(self.world.lock().now_us())
    }

    fn sleep(&mut self, d: Duration) {
        self.world.lock().advance_by(d.as_micros() as u64);
    }
}

/// The eyes: the world seen through its true cameras at their frame times.
#[derive(Debug)]
pub struct SimEyes {
    world: SharedWorld,
    cameras: [PinholeCamera; 2],
    rng: ChaCha8Rng,
    noise_px: f64,
    fps: f64,
    right_phase: f64,
    lag_us: u64,
    rest_wait_us: u64,
    trigger_timeout_us: u64,
    /// The ground-truth ball position at each snap of the last tracking sequence (for
    /// accuracy checks of the tracker).
    pub last_truth: Vec<(f64, Option<[f64; 3]>)>,
    /// The last tracking sequence's snaps, as handed to the session.
    pub last_series: Option<SnapSeries>,
}

impl SimEyes {
    /// Time of `side`'s first frame at or after `t_us`.
    fn next_frame_us(&self, side: usize, t_us: u64) -> u64 {
        let period = 1e6 / self.fps;
        let phase = if side == 0 { 0.0 } else { self.right_phase };
        let k = ((t_us as f64 / period) - phase).ceil().max(0.0);
        ((k + phase) * period).round() as u64
    }

    fn see(&mut self, side: usize, p: [f64; 3]) -> Option<Pixel> {
        let cam = &self.cameras[side];
        let ij = cam.project(p)?;
        if !cam.in_frame(ij) {
            return None;
        }
        Some(Pixel {
            i_px: ij.0 + gauss(&mut self.rng, self.noise_px),
            j_px: ij.1 + gauss(&mut self.rng, self.noise_px),
        })
    }

    /// The ball as a camera sees it now: hidden in the cup, or out of frame.
    fn ball_seen(&mut self, side: usize) -> (Option<Pixel>, Option<[f64; 3]>) {
        let (p, in_cup) = {
            let w = self.world.lock();
            (w.ball_robot_mm(), w.ball_in_cup())
        };
        match p {
            Some(p) if !in_cup => (self.see(side, p), Some(p)),
            _ => (None, None),
        }
    }

    fn snap(&mut self, side: usize, after_us: u64) -> (Sighting, Option<[f64; 3]>, u64) {
        let t = self.next_frame_us(side, after_us);
        self.world.lock().advance_to(t);
        let (ball, truth) = self.ball_seen(side);
        (
            Sighting {
                t_s: t as f64 * 1e-6,
                ball,
            },
            truth,
            t,
        )
    }
}

impl SimEyes {
    /// Scan the left camera's bottom row frame by frame until the ball is on or above it;
    /// the trigger frame's time.
    fn wait_for_trigger(&mut self) -> Result<u64, HardwareError> {
        let start = self.world.lock().now_us();
        let bottom = f64::from(self.cameras[0].intrinsics.height) - 1.0;
        let mut t = start;
        loop {
            t = self.next_frame_us(0, t + 1);
            if t > start + self.trigger_timeout_us {
                return Err(HardwareError::BallNeverSeen(BallMiss::NotSeen(format!(
                    "nothing crossed the left camera's bottom row within {:.1} s",
                    self.trigger_timeout_us as f64 * 1e-6
                ))));
            }
            self.world.lock().advance_to(t);
            if let (Some(px), _) = self.ball_seen(0) {
                if px.j_px <= bottom {
                    return Ok(t);
                }
            }
        }
    }
}

impl Eyes for SimEyes {
    fn find_cup(&mut self) -> Result<CupSighting, HardwareError> {
        let (cup, now) = {
            let w = self.world.lock();
            (w.cup_robot_mm(), w.now_us())
        };
        let cup = cup.ok_or_else(|| {
            HardwareError::CupNotFound(CupMiss::NotSeen("no cup on the green".into()))
        })?;
        let tl = self.next_frame_us(0, now);
        let tr = self.next_frame_us(1, tl + self.lag_us);
        self.world.lock().advance_to(tr);
        let l = self.see(0, cup);
        let r = self.see(1, cup);
        match (l, r) {
            (Some(left), Some(right)) => Ok(CupSighting {
                left,
                right,
                threshold_left: 0,
                threshold_right: 0,
            }),
            (None, _) => Err(HardwareError::CupNotFound(CupMiss::NotSeen(
                "no cup in the left camera's view".into(),
            ))),
            (_, None) => Err(HardwareError::CupNotFound(CupMiss::NotSeen(
                "no cup in the right camera's view".into(),
            ))),
        }
    }

    fn track_roll(
        &mut self,
        on_frame: &mut dyn FnMut(&RollFrame),
    ) -> Result<RollSeries, HardwareError> {
        let t = self.wait_for_trigger()?;
        self.last_truth.clear();
        let intr = &self.cameras[0].intrinsics;
        let mut watch = RollWatch::new(RollTiming::default(), intr.width, intr.height);
        let mut frames = Vec::new();
        let mut after = t + self.lag_us;
        let mut side = 0;
        let end = loop {
            let (s, truth, at) = self.snap(side, after);
            self.last_truth.push((s.t_s, truth));
            let f = RollFrame {
                side: if side == 0 { Side::Left } else { Side::Right },
                t_s: s.t_s,
                ball: s.ball,
            };
            on_frame(&f);
            frames.push(f);
            let seen = RollSighting {
                side: f.side,
                t: Duration::from_micros(at),
                centroid: f.ball.map(|b| (b.i_px, b.j_px)),
            };
            if let Some(end) = watch.push(&seen) {
                break end;
            }
            side = 1 - side;
            after = at + self.lag_us;
        };
        let series = RollSeries { frames, end };
        self.last_series = Some(series.as_snaps());
        Ok(series)
    }

    fn find_ball(&mut self) -> Result<Option<(Pixel, Pixel)>, HardwareError> {
        let now = self.world.lock().now_us();
        let (l, _, tl) = self.snap(0, now);
        let (r, _, _) = self.snap(1, tl + self.lag_us);
        Ok(l.ball.zip(r.ball))
    }

    fn track_ball(&mut self) -> Result<SnapSeries, HardwareError> {
        let t = self.wait_for_trigger()?;
        let mut series = SnapSeries::default();
        self.last_truth.clear();
        let mut after = t + self.lag_us;
        for k in 0..8 {
            if k == 6 {
                after += self.rest_wait_us;
            }
            let side = k % 2;
            let (s, truth, at) = self.snap(side, after);
            self.last_truth.push((s.t_s, truth));
            if side == 0 {
                series.left.push(s);
            } else {
                series.right.push(s);
            }
            after = at + self.lag_us;
        }
        self.last_series = Some(series.clone());
        Ok(series)
    }
}

/// One simulated hole, ready to play: the world with its cup cut, and the rig's parts.
#[derive(Debug)]
pub struct SimHole {
    pub world: SharedWorld,
    pub arm: SimArm,
    pub base: SimBase,
    pub eyes: SimEyes,
    pub feeder: SimFeeder,
    pub clock: WorldClock,
    pub stereo: StereoRig,
    /// Where the cup was cut: distance from the base centre and bearing (left positive).
    pub cup_distance_in: f64,
    pub cup_bearing_rad: f64,
}

impl SimHole {
    /// Build the world for hole seed `seed`: draw the cup's distance and bearing, cut it,
    /// and calibrate the cameras.
    pub fn new(sim: &SimConfig, seed: u64) -> Result<Self, SimError> {
        let (distance_in, bearing) = sim.draw_cup(seed);
        Self::with_cup(sim, seed, distance_in, bearing)
    }

    /// Build the world with the cup at a given distance and bearing.
    pub fn with_cup(
        sim: &SimConfig,
        seed: u64,
        distance_in: f64,
        bearing_rad: f64,
    ) -> Result<Self, SimError> {
        Self::build(sim, seed, None, distance_in, bearing_rad)
    }

    /// Hole seed `seed` played by a robot whose cameras are already mounted and calibrated:
    /// the green, the cup, the strikes' and the base's errors from `seed` as for
    /// [`Self::new`], the cameras and their calibration `rig`'s. What a per-hole run plays:
    /// one robot, a new green every hole.
    pub fn on_rig(sim: &SimConfig, rig: &SimCameras, seed: u64) -> Result<Self, SimError> {
        let (distance_in, bearing) = sim.draw_cup(seed);
        Self::build(sim, seed, Some(rig), distance_in, bearing)
    }

    /// The world of seed `seed` with the cup at `distance_in`, `bearing_rad`; the cameras
    /// `rig`'s, or (`None`) the ones the seed mounts, calibrated here.
    fn build(
        sim: &SimConfig,
        seed: u64,
        rig: Option<&SimCameras>,
        distance_in: f64,
        bearing_rad: f64,
    ) -> Result<Self, SimError> {
        let cfg = WorldConfig {
            seed,
            ..sim.world.clone()
        };
        let mut world = World::new(cfg)?;
        world.set_cup_from_robot(distance_in * MM_PER_IN, bearing_rad)?;
        let stereo = match rig {
            Some(rig) => {
                world.mount_cameras(rig.truth);
                rig.stereo.clone()
            }
            None => calibrate_cameras(world.cameras(), sim.calibration_noise_px, seed)?,
        };
        let cameras = *world.cameras();
        let fps = sim.world.cameras.fps;
        let right_phase = sim.world.cameras.right_phase_frames;
        let world = SharedWorld::new(world);
        Ok(SimHole {
            arm: SimArm {
                world: world.clone(),
                position: [0; 6],
            },
            base: SimBase {
                world: world.clone(),
                rate_mrad_s: sim.turn_rate_mrad_s,
                drive_mm_s: sim.drive_rate_mm_s,
            },
            eyes: SimEyes {
                world: world.clone(),
                cameras,
                rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6579_6573),
                noise_px: sim.centroid_noise_px,
                fps,
                right_phase,
                lag_us: sim.switch_lag.as_micros() as u64,
                rest_wait_us: sim.rest_wait.as_micros() as u64,
                trigger_timeout_us: sim.trigger_timeout.as_micros() as u64,
                last_truth: Vec::new(),
                last_series: None,
            },
            feeder: SimFeeder {
                world: world.clone(),
            },
            clock: WorldClock {
                world: world.clone(),
            },
            world,
            stereo,
            cup_distance_in: distance_in,
            cup_bearing_rad: bearing_rad,
        })
    }

    /// Hole `hole_seed` of a session on one green: the world (green and cameras) built from
    /// `green_seed`, the same for every hole of the session; the strikes' and base's errors,
    /// the robot's spot on the green and the cup drawn from `hole_seed` (see
    /// [`SimConfig::draw_spot`]).
    pub fn on_green(sim: &SimConfig, green_seed: u64, hole_seed: u64) -> Result<Self, SimError> {
        Self::on_green_of(
            sim,
            &SimCameras::new(sim, green_seed)?,
            green_seed,
            hole_seed,
        )
    }

    /// As [`Self::on_green`], the cameras `rig`'s: those of [`SimCameras::new`]`(sim,
    /// green_seed)` give the same hole, calibrated once for the whole session rather than
    /// before every hole.
    pub fn on_green_of(
        sim: &SimConfig,
        rig: &SimCameras,
        green_seed: u64,
        hole_seed: u64,
    ) -> Result<Self, SimError> {
        let h = Self::build(sim, green_seed, Some(rig), 200.0, 0.0)?;
        {
            let mut w = h.world.lock();
            w.reseed_noise(hole_seed);
            let (position, heading) = sim.draw_spot(hole_seed);
            w.set_robot_pose(position, heading);
            let (distance_in, bearing) = sim.draw_cup(hole_seed);
            w.set_cup_from_robot(distance_in * MM_PER_IN, bearing)?;
        }
        let (distance_in, bearing) = sim.draw_cup(hole_seed);
        Ok(SimHole {
            cup_distance_in: distance_in,
            cup_bearing_rad: bearing,
            eyes: SimEyes {
                rng: ChaCha8Rng::seed_from_u64(hole_seed ^ 0x6579_6573),
                ..h.eyes
            },
            ..h
        })
    }

    /// Where the operator placed the base, as surveyed: the true pose with the survey's
    /// error ([`SimConfig::survey_sigma_mm`], [`SimConfig::survey_sigma_rad`]) drawn from
    /// `seed`.
    pub fn surveyed_pose(&self, sim: &SimConfig, seed: u64) -> crate::strategy::planner::GreenPose {
        let w = self.world.lock();
        let p = w.robot().position_mm();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7375_7276_6579);
        crate::strategy::planner::GreenPose {
            x_mm: p[0] + gauss(&mut rng, sim.survey_sigma_mm),
            y_mm: p[1] + gauss(&mut rng, sim.survey_sigma_mm),
            heading_rad: w.heading_rad() + gauss(&mut rng, sim.survey_sigma_rad),
        }
    }

    /// Play this hole with every try planned by `planner`.
    pub fn play_planned(
        &mut self,
        cfg: &SessionConfig,
        hole: u32,
        log: &mut dyn PuttSink,
        observer: &mut dyn SessionObserver,
        stop: &std::sync::atomic::AtomicBool,
        planner: Option<&mut dyn crate::session::PuttPlanner>,
    ) -> Result<HoleReport, SessionError> {
        let mut rig = self.rig();
        crate::session::play_hole_planned(&mut rig, cfg, hole, log, observer, stop, planner)
    }

    /// A world without a cup (for calibrating the putter).
    pub fn without_cup(sim: &SimConfig, seed: u64) -> Result<Self, SimError> {
        let h = Self::with_cup(sim, seed, 200.0, 0.0)?;
        h.world.lock().remove_cup();
        Ok(h)
    }

    /// The rig's parts as the session drives them.
    pub fn rig(&mut self) -> Rig<'_> {
        Rig {
            arm: &mut self.arm,
            base: &mut self.base,
            eyes: &mut self.eyes,
            stereo: &self.stereo,
            feeder: &mut self.feeder,
            clock: &mut self.clock,
        }
    }

    /// Play this hole.
    pub fn play(
        &mut self,
        cfg: &SessionConfig,
        hole: u32,
        log: &mut dyn PuttSink,
        observer: &mut dyn SessionObserver,
        stop: &std::sync::atomic::AtomicBool,
    ) -> Result<HoleReport, SessionError> {
        let mut rig = self.rig();
        play_hole(&mut rig, cfg, hole, log, observer, stop)
    }
}

/// Play hole number `hole` of a simulated session seeded `seed` for this hole, on a robot of
/// its own (cameras mounted and calibrated from `seed`): what `arnie play` runs per hole.
pub fn play_sim_hole(
    cfg: &SessionConfig,
    sim: &SimConfig,
    hole: u32,
    seed: u64,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<HoleReport, SimError> {
    let mut h = SimHole::new(sim, seed)?;
    Ok(h.play(cfg, hole, log, observer, stop)?)
}

/// Play hole number `hole`, seeded `seed`, on the robot whose cameras are `rig`
/// ([`SimHole::on_rig`]): what `arnie sim` runs per hole.
#[allow(clippy::too_many_arguments)]
pub fn play_rig_hole(
    cfg: &SessionConfig,
    sim: &SimConfig,
    rig: &SimCameras,
    hole: u32,
    seed: u64,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<HoleReport, SimError> {
    let mut h = SimHole::on_rig(sim, rig, seed)?;
    Ok(h.play(cfg, hole, log, observer, stop)?)
}
