//! The session's simulated rig: the simulator's world behind the session's hardware traits, its
//! cameras calibrated like real ones, and one seeded hole at a time.
//!
//! The arm plays each Step on the firmware's own step schedule (`protocol::motion`, through
//! `firmware_sim::world::scripted`) after the same soft-limit check the firmware makes; the base
//! turns by commanding the world's drive; the eyes see the world through the simulator's true
//! pinhole cameras at their frame times: cup and ball centres are projected with Gaussian
//! pixel noise, which is what the vision's sub-pixel centroids deliver on rendered frames, and
//! the snap sequence keeps the seed's timing — the trigger on the left camera's bottom row,
//! L R L R L R each on the selected camera's next frame after a camera-switch lag, the wait,
//! then L R. A ball in the cup is not seen (black cup, white ball).
//!
//! The session never sees the true cameras: at the start of each hole the two cameras are
//! calibrated with the calibration crate from known 3D points projected through them with a
//! little pixel noise, as a surveyor's target field would be on a real green.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use calibration::{calibrate, Correspondence, Method, StereoRig};
use firmware_sim::hal::{ArmHardware, BaseHardware};
use firmware_sim::world::camera::{CameraSide, PinholeCamera};
use firmware_sim::world::green::GreenConfig;
use firmware_sim::world::putter::PutterConfig;
use firmware_sim::world::robot::RobotConfig;
use firmware_sim::world::survey::gauss;
use firmware_sim::world::{scripted, World, WorldConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use super::hardware::{
    ArmDrive, BallFeeder, BallMiss, BaseDrive, CupMiss, CupSighting, Eyes, HardwareError, Refusal,
    Rig,
};
use super::{play_hole, HoleReport, SessionConfig, SessionError, SessionObserver};
use crate::clock::Clock;
use crate::putt_log::{PuttRecord, PuttSink};
use crate::strategy::MM_PER_IN;
use crate::tracking::{Pixel, Sighting, SnapSeries};

/// A named simulated green.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GreenPreset {
    /// The simulator's default world (`WorldConfig::default()`, also what `firmware-sim
    /// --world` serves): a lab putting surface like the seed's, a 0.15 % tilt with ±4 mm
    /// undulations, and a putter whose face is off by 0.55° (1 σ) at impact. See
    /// [`SimConfig::new`] for why.
    Default,
    /// A strongly breaking outdoor green (`GreenConfig::outdoor()`: 0.6 % tilt, ±12 mm hills)
    /// and a rigidly clamped putter (0.25° face error).
    Rough,
    /// A flat green, with the standard strike and base errors.
    Flat,
    /// Flat and noise-free: perfect strikes, exact turns, noise-free cameras.
    Ideal,
}

impl GreenPreset {
    pub fn name(self) -> &'static str {
        match self {
            GreenPreset::Default => "default",
            GreenPreset::Rough => "rough",
            GreenPreset::Flat => "flat",
            GreenPreset::Ideal => "ideal",
        }
    }

    /// Every preset, in the order the command line lists them.
    pub const ALL: [GreenPreset; 4] = [
        GreenPreset::Default,
        GreenPreset::Rough,
        GreenPreset::Flat,
        GreenPreset::Ideal,
    ];
}

/// How the simulated holes are laid out and seen.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    pub green: GreenPreset,
    /// Holes are cut this far from the base centre (seed: 120–220 in).
    pub min_distance_in: f64,
    pub max_distance_in: f64,
    /// And this far off the robot's forward direction, either way.
    pub max_bearing_rad: f64,
    /// Noise of the cup and ball centroids, pixels (1 σ).
    pub centroid_noise_px: f64,
    /// Noise of the calibration target's pixels, pixels (1 σ).
    pub calibration_noise_px: f64,
    /// Time to switch camera and video mask between snaps.
    pub switch_lag: Duration,
    /// Wait between the sixth and seventh snap for the ball to stop (seed: 4 s).
    pub rest_wait: Duration,
    /// Give up on the trigger after this long.
    pub trigger_timeout: Duration,
    /// Base turning rate, mrad/s.
    pub turn_rate_mrad_s: i32,
    /// The world template (green, ball, cup, putter, robot, cameras); its seed is replaced
    /// per hole.
    pub world: WorldConfig,
}

impl SimConfig {
    /// The cup of hole seed `seed`: its distance from the base centre (inches) and bearing
    /// (radians, left of forward), drawn within this configuration's ranges. Every simulated
    /// rig draws its holes here, so one seed is the same hole on each of them.
    pub fn draw_cup(&self, seed: u64) -> (f64, f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x686f_6c65);
        let distance_in = rng.gen_range(self.min_distance_in..=self.max_distance_in);
        let bearing = rng.gen_range(-self.max_bearing_rad..=self.max_bearing_rad);
        (distance_in, bearing)
    }

    /// The rig for a preset.
    ///
    /// The default green is where the seed's results (54 % first try, 76 % within two, 92 %
    /// within three at 120–220 in) are reproduced. What sets those rates is the balance between
    /// errors the feedback can learn — the green's break, the same on every try from the same
    /// spot — and errors it cannot, which differ on every strike. An outdoor green (0.6 % tilt,
    /// ±12 mm hills) with a rigidly clamped putter (0.25° face error) is mostly break: missed
    /// first putts pass a mean 205 mm from the cup, feedback brings that to 136 and 113 mm on
    /// the second and third, and 300 holes make 24 % / 59 % / 80 %. A laboratory green like the
    /// seed's is flatter — a 0.15 % fall (1.5 mm per metre, a carpet or indoor green laid on a
    /// floor) with undulations of ±4 mm over half a metre — and the seed's robot holds a
    /// cut-down putter between two gripper fingers, whose face turns by about half a degree at
    /// impact (a good amateur's face-angle spread). There missed putts pass a mean 116 mm from
    /// the cup on every try: what is left after the first is strike scatter, which feedback
    /// cannot learn. That is the simulator's default world; on it the
    /// session measures 53 % / 79 % / 90 % over 300 holes (fast rig; 54 / 81 / 92 % rendered).
    pub fn new(green: GreenPreset) -> Self {
        let mut world = WorldConfig::default();
        let (centroid, calib) = match green {
            GreenPreset::Default => (0.25, 0.2),
            GreenPreset::Rough => {
                world.green = GreenConfig::outdoor();
                world.putter = world.putter.rigid();
                (0.25, 0.2)
            }
            GreenPreset::Flat => {
                world.green = GreenConfig::flat();
                (0.25, 0.2)
            }
            GreenPreset::Ideal => {
                world.green = GreenConfig::flat();
                world.putter = PutterConfig::default().ideal();
                world.robot = RobotConfig::default().ideal();
                world.cameras.mount_position_sigma_mm = 0.0;
                world.cameras.mount_rotation_sigma_rad = 0.0;
                (0.0, 0.0)
            }
        };
        SimConfig {
            green,
            min_distance_in: 120.0,
            max_distance_in: 220.0,
            max_bearing_rad: 8f64.to_radians(),
            centroid_noise_px: centroid,
            calibration_noise_px: calib,
            switch_lag: Duration::from_millis(2),
            rest_wait: Duration::from_secs(4),
            trigger_timeout: Duration::from_secs(3),
            turn_rate_mrad_s: 500,
            world,
        }
    }
}

/// Which simulated rig plays a hole: `Rendered` runs the controller firmware behind the wire
/// protocol and sees rendered camera frames through the capture path and vision; `Fast`
/// projects the true cup and ball into the cameras with pixel noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimRigKind {
    Rendered,
    Fast,
}

impl SimRigKind {
    pub fn name(self) -> &'static str {
        match self {
            SimRigKind::Rendered => "rendered",
            SimRigKind::Fast => "fast",
        }
    }
}

/// The seed of hole `index` under master seed `seed`: SplitMix64 of both, so neighbouring
/// holes and neighbouring master seeds get unrelated streams.
pub fn hole_seed(seed: u64, index: usize) -> u64 {
    fn splitmix64(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    splitmix64(seed ^ splitmix64(index as u64))
}

/// Play `holes` holes on `jobs` threads with `play(index, hole_seed)`, handing each hole's
/// records to `write` strictly in hole order (index 0, 1, 2, …) as soon as they are ready.
/// `tick` is called once per finished hole, from the writing thread. Stops at the first error.
pub fn run_ordered<P, W, T>(
    holes: usize,
    jobs: usize,
    seed: u64,
    play: P,
    mut write: W,
    mut tick: T,
) -> anyhow::Result<()>
where
    P: Fn(usize, u64) -> anyhow::Result<Vec<PuttRecord>> + Sync,
    W: FnMut(usize, Vec<PuttRecord>) -> anyhow::Result<()>,
    T: FnMut(),
{
    let jobs = jobs.clamp(1, holes.max(1));
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<(usize, anyhow::Result<Vec<PuttRecord>>)>();
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, stop, play) = (&next, &stop, &play);
            scope.spawn(move || loop {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= holes {
                    break;
                }
                let result = play(i, hole_seed(seed, i));
                if tx.send((i, result)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        // Holes finish out of order; keep the early ones until their turn comes.
        let mut pending: BTreeMap<usize, Vec<PuttRecord>> = BTreeMap::new();
        let mut expected = 0usize;
        let mut outcome = Ok(());
        for (i, result) in rx {
            match result {
                Ok(records) => {
                    pending.insert(i, records);
                }
                Err(e) => {
                    outcome = Err(e.context(format!("hole {}", i + 1)));
                    break;
                }
            }
            while let Some(records) = pending.remove(&expected) {
                if let Err(e) = write(expected, records) {
                    outcome = Err(e);
                    break;
                }
                tick();
                expected += 1;
            }
            if outcome.is_err() {
                break;
            }
        }
        if outcome.is_err() {
            stop.store(true, Ordering::Relaxed);
        }
        outcome
    })
}

/// Why a simulated hole could not be set up.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    #[error("the simulated world cannot be built: {0}")]
    World(String),
    #[error("the simulated cameras cannot be calibrated: {0}")]
    Calibration(String),
    #[error(transparent)]
    Session(#[from] SessionError),
}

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

/// The base: turns in place by commanding the world's drive for the time the angle takes.
#[derive(Debug)]
pub struct SimBase {
    world: SharedWorld,
    rate_mrad_s: i32,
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
pub struct SimClock {
    world: SharedWorld,
}

impl Clock for SimClock {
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

    fn find_ball(&mut self) -> Result<Option<(Pixel, Pixel)>, HardwareError> {
        let now = self.world.lock().now_us();
        let (l, _, tl) = self.snap(0, now);
        let (r, _, _) = self.snap(1, tl + self.lag_us);
        Ok(l.ball.zip(r.ball))
    }

    fn track_ball(&mut self) -> Result<SnapSeries, HardwareError> {
        let start = self.world.lock().now_us();
        let bottom = f64::from(self.cameras[0].intrinsics.height) - 1.0;
        // Scan the left camera's bottom row frame by frame until the ball is on or above it.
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
                    break;
                }
            }
        }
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

/// Calibrate both simulated cameras from the simulator's surveyed target field
/// (`firmware_sim::world::survey`): known points in front of the robot, projected through the
/// true cameras with `noise_px` of pixel noise.
pub fn calibrate_cameras(
    cameras: &[PinholeCamera; 2],
    noise_px: f64,
    seed: u64,
) -> Result<StereoRig, SimError> {
    let survey = firmware_sim::world::survey::survey(cameras, noise_px, seed);
    let mut solved = Vec::new();
    for side in [CameraSide::Left, CameraSide::Right] {
        let points: Vec<Correspondence> = survey
            .iter()
            .filter(|p| p.side == side)
            .map(|p| {
                let [x, y, z] = p.xyz_mm;
                Correspondence::new(x, y, z, p.ij_px.0, p.ij_px.1)
            })
            .collect();
        solved.push(
            calibrate(&points, Method::Lm).map_err(|e| SimError::Calibration(e.to_string()))?,
        );
    }
    let right = solved.pop();
    let left = solved.pop();
    match (left, right) {
        (Some(l), Some(r)) => StereoRig::new(l, r, time::OffsetDateTime::UNIX_EPOCH)
            .map_err(|e| SimError::Calibration(e.to_string())),
        _ => Err(SimError::Calibration("two cameras expected".into())),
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
    pub clock: SimClock,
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
        let cfg = WorldConfig {
            seed,
            ..sim.world.clone()
        };
        let mut world = World::new(cfg).map_err(|e| SimError::World(e.to_string()))?;
        world
            .set_cup_from_robot(distance_in * MM_PER_IN, bearing_rad)
            .map_err(|e| SimError::World(e.to_string()))?;
        let cameras = *world.cameras();
        let fps = sim.world.cameras.fps;
        let right_phase = sim.world.cameras.right_phase_frames;
        let stereo = calibrate_cameras(&cameras, sim.calibration_noise_px, seed)?;
        let world = SharedWorld::new(world);
        Ok(SimHole {
            arm: SimArm {
                world: world.clone(),
                position: [0; 6],
            },
            base: SimBase {
                world: world.clone(),
                rate_mrad_s: sim.turn_rate_mrad_s,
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
            clock: SimClock {
                world: world.clone(),
            },
            world,
            stereo,
            cup_distance_in: distance_in,
            cup_bearing_rad: bearing_rad,
        })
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

/// Play hole number `hole` of a simulated session seeded `seed` for this hole: what
/// `arnie play` and `arnie sim` run per hole.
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod run_tests {
    use super::*;
    use crate::putt_log::record::*;

    /// A stand-in hole whose records depend only on its seed, taking a seed-dependent time.
    fn fake_hole(i: usize, seed: u64) -> anyhow::Result<Vec<PuttRecord>> {
        std::thread::sleep(std::time::Duration::from_micros(seed % 500));
        let tries = 1 + (seed % 3) as u32;
        Ok((1..=tries)
            .map(|t| {
                PuttRecord::hole_aborted(
                    "test",
                    i as u32 + 1,
                    &format!("{seed}"),
                    HoleAborted {
                        try_number: t,
                        reason: AbortReason::BallNeverSeen,
                        message: String::new(),
                        cup_mm: None,
                        distance_in: None,
                    },
                )
            })
            .collect())
    }

    fn collect(holes: usize, jobs: usize, seed: u64) -> Vec<(u32, String)> {
        let mut out = Vec::new();
        let mut ticks = 0;
        run_ordered(
            holes,
            jobs,
            seed,
            fake_hole,
            |_, recs| {
                out.extend(recs.into_iter().map(|r| (r.hole, r.calibration_id)));
                Ok(())
            },
            || ticks += 1,
        )
        .unwrap();
        assert_eq!(ticks, holes);
        out
    }

    #[test]
    fn same_seed_same_records_in_hole_order_whatever_the_jobs() {
        let one = collect(200, 1, 42);
        let four = collect(200, 4, 42);
        assert_eq!(one, four);
        let holes: Vec<u32> = one.iter().map(|(h, _)| *h).collect();
        let mut sorted = holes.clone();
        sorted.sort();
        assert_eq!(holes, sorted);
        assert_eq!(*holes.last().unwrap(), 200);
        assert_ne!(collect(200, 2, 43), one);
    }

    #[test]
    fn hole_seeds_differ_between_holes_and_seeds() {
        let mut seen = std::collections::HashSet::new();
        for s in 0..20 {
            for i in 0..200 {
                assert!(seen.insert(hole_seed(s, i)));
            }
        }
    }

    #[test]
    fn a_failing_hole_stops_the_run_with_its_number() {
        let err = run_ordered(
            50,
            3,
            7,
            |i, s| {
                if i == 17 {
                    Err(anyhow::anyhow!("link lost"))
                } else {
                    fake_hole(i, s)
                }
            },
            |_, _| Ok(()),
            || {},
        )
        .unwrap_err();
        assert!(format!("{err:#}").contains("hole 18"), "{err:#}");
    }
}
