//! The full-fidelity simulated rig: the simulator's world with the real controller firmware
//! reached by the real drivers through in-process byte lines, rendered camera frames through
//! the real capture path and vision, on the simulator's virtual clock.
//!
//! Compared with the session's fast rig (`sim::projected`, ground truth projected with noise),
//! everything between the session and the world here is the code that drives the robot: the
//! wire protocol and link timers, the step schedules of the firmware, the frame buffer and its
//! bit planes, the cup and ball finders. Only the cameras' calibration is made from ground
//! truth: known 3D points projected through the true cameras, as a surveyed target field would
//! be (`sim::calibrate_cameras`).

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use calibration::StereoRig;

use super::engine::{EngineClock, SimRig, WorldConfig};
use super::{calibrate_cameras, SimCameras, SimConfig};
use crate::capture::{Camera, CaptureTiming, FrameSink, RecordingCamera, Side};
use crate::putt_log::PuttSink;
use crate::rig::eyes::{calibrated_finders, CameraEyes};
use crate::rig::links::Links;
use crate::rig::parts::{Capture, DriverRig};
use crate::rig::RigError;
use crate::session::{
    play_hole, BallFeeder, HardwareError, HoleReport, Rig, SessionConfig, SessionObserver,
};
use crate::strategy::MM_PER_IN;

/// Puts the ball at address through the simulator's set-up API (what the operator does on a
/// real green).
#[derive(Debug, Clone)]
pub struct SimBallFeeder {
    sim: SimRig,
}

impl BallFeeder for SimBallFeeder {
    fn place_ball(&mut self) -> Result<(), HardwareError> {
        self.sim.place_ball_at_address();
        Ok(())
    }
}

/// The simulated robot, green and cameras behind the session's hardware traits.
#[derive(Debug)]
pub struct RenderedSimRig {
    sim: SimRig,
    parts: DriverRig<EngineClock, SimBallFeeder>,
}

impl RenderedSimRig {
    /// A rig on the world `world` describes (no cup yet: cut one through [`Self::sim`]),
    /// handshaken with both controllers, its cameras calibrated with `calibration_noise_px` of
    /// pixel noise on the target field. `timing` sets the capture path's lags and waits.
    pub fn new(
        world: WorldConfig,
        calibration_noise_px: f64,
        timing: CaptureTiming,
    ) -> Result<Self, RigError> {
        Self::recording(world, calibration_noise_px, timing, None)
    }

    /// As [`Self::new`], writing every frame the capture path takes into `recorder` (a
    /// directory the `replay` camera backend plays back).
    pub fn recording(
        world: WorldConfig,
        calibration_noise_px: f64,
        timing: CaptureTiming,
        recorder: Option<Arc<Mutex<dyn FrameSink>>>,
    ) -> Result<Self, RigError> {
        Self::build(world, Err(calibration_noise_px), timing, recorder)
    }

    /// As [`Self::new`], the robot's cameras `rig`'s: mounted and calibrated once, carried to
    /// this world (as the fast rig's [`crate::sim::SimHole::on_rig`]).
    pub fn on_rig(
        world: WorldConfig,
        rig: &SimCameras,
        timing: CaptureTiming,
        recorder: Option<Arc<Mutex<dyn FrameSink>>>,
    ) -> Result<Self, RigError> {
        Self::build(world, Ok(rig), timing, recorder)
    }

    /// `cameras`: the robot's mounted and calibrated cameras, or the calibration noise (px)
    /// for calibrating the cameras the world's seed mounts.
    fn build(
        world: WorldConfig,
        cameras: Result<&SimCameras, f64>,
        timing: CaptureTiming,
        recorder: Option<Arc<Mutex<dyn FrameSink>>>,
    ) -> Result<Self, RigError> {
        let seed = world.seed;
        let (width, height) = (
            world.cameras.intrinsics.width,
            world.cameras.intrinsics.height,
        );
        let (sim, stereo) = match cameras {
            Ok(rig) => (
                SimRig::with_cameras(world, rig.truth).map_err(|e| RigError::Sim(e.into()))?,
                rig.stereo.clone(),
            ),
            Err(calibration_noise_px) => {
                let sim = SimRig::new(world).map_err(|e| RigError::Sim(e.into()))?;
                let cameras = [sim.true_camera(Side::Left), sim.true_camera(Side::Right)];
                let stereo = calibrate_cameras(&cameras, calibration_noise_px, seed)
                    .map_err(|e| RigError::Sim(e.into()))?;
                (sim, stereo)
            }
        };
        let links = Links::connect(
            Box::new(sim.arm_transport()),
            Box::new(sim.base_transport()),
        )?;
        let camera = |side| -> Box<dyn Camera> {
            let cam: Box<dyn Camera> = Box::new(sim.camera(side));
            match &recorder {
                Some(rec) => Box::new(RecordingCamera::new(cam, side, rec.clone())),
                None => cam,
            }
        };
        let capture = Capture {
            cameras: [camera(Side::Left), camera(Side::Right)],
            frame_size: (width, height),
            timing,
            finders: calibrated_finders(&stereo, (width, height))
                .map_err(|e| RigError::Sim(e.into()))?,
        };
        let feeder = SimBallFeeder { sim: sim.clone() };
        let parts = DriverRig::assemble(links, capture, sim.clock(), stereo, feeder);
        Ok(RenderedSimRig { sim, parts })
    }

    /// The rig for one hole of a simulated session: the world of `sim` seeded `seed`, the cup
    /// cut at the distance and bearing the fast rig draws for the same seed
    /// (`sim::SimHole::new`), the capture path on `sim`'s rest wait and trigger
    /// timeout.
    pub fn for_hole(sim: &SimConfig, seed: u64) -> Result<Self, RigError> {
        let (distance_in, bearing) = sim.draw_cup(seed);
        Self::with_cup(sim, seed, distance_in, bearing)
    }

    /// As [`Self::for_hole`] with the cup `distance_in` from the base centre, `bearing_rad`
    /// left of forward.
    pub fn with_cup(
        sim: &SimConfig,
        seed: u64,
        distance_in: f64,
        bearing_rad: f64,
    ) -> Result<Self, RigError> {
        Self::with_cup_recording(sim, seed, distance_in, bearing_rad, None)
    }

    /// As [`Self::with_cup`], recording the frames into `recorder`.
    pub fn with_cup_recording(
        sim: &SimConfig,
        seed: u64,
        distance_in: f64,
        bearing_rad: f64,
        recorder: Option<Arc<Mutex<dyn FrameSink>>>,
    ) -> Result<Self, RigError> {
        let world = WorldConfig {
            seed,
            ..sim.world.clone()
        };
        let rig = Self::recording(world, sim.calibration_noise_px, timing_for(sim), recorder)?;
        rig.cut_cup(distance_in, bearing_rad)
    }

    /// Hole seed `seed` of a simulated session played by the robot whose cameras are `rig`:
    /// the green, the cup, the strikes' and base's errors from `seed` as for
    /// [`Self::for_hole`], the cameras mounted and calibrated once for the run instead of for
    /// the hole (the fast rig's [`crate::sim::SimHole::on_rig`]).
    pub fn for_hole_on_rig(sim: &SimConfig, rig: &SimCameras, seed: u64) -> Result<Self, RigError> {
        let (distance_in, bearing) = sim.draw_cup(seed);
        let world = WorldConfig {
            seed,
            ..sim.world.clone()
        };
        Self::on_rig(world, rig, timing_for(sim), None)?.cut_cup(distance_in, bearing)
    }

    fn cut_cup(self, distance_in: f64, bearing_rad: f64) -> Result<Self, RigError> {
        self.sim
            .set_cup_from_robot(distance_in * MM_PER_IN, bearing_rad)
            .map_err(|e| RigError::Sim(e.into()))?;
        Ok(self)
    }

    /// The simulator: set-up and ground truth.
    pub fn sim(&self) -> &SimRig {
        &self.sim
    }

    /// Both controller drivers (status, faults, link counters).
    pub fn links(&self) -> &Links {
        self.parts.links()
    }

    /// The capture path and vision (the last tracking snaps).
    pub fn eyes(&self) -> &CameraEyes {
        self.parts.eyes()
    }

    /// The calibration the session triangulates with.
    pub fn stereo(&self) -> &StereoRig {
        self.parts.stereo()
    }

    /// The rig's parts as the session drives them.
    pub fn rig(&mut self) -> Rig<'_> {
        self.parts.rig()
    }

    /// Play one hole on this rig.
    pub fn play(
        &mut self,
        cfg: &SessionConfig,
        hole: u32,
        log: &mut dyn PuttSink,
        observer: &mut dyn SessionObserver,
        stop: &AtomicBool,
    ) -> Result<HoleReport, RigError> {
        let mut rig = self.rig();
        Ok(play_hole(&mut rig, cfg, hole, log, observer, stop)?)
    }
}

/// The capture path's timing on the simulated rig: the simulated session's rest wait and
/// trigger timeout, the capture path's own lags.
pub fn timing_for(sim: &SimConfig) -> CaptureTiming {
    CaptureTiming {
        rest_wait: sim.rest_wait,
        trigger_timeout: sim.trigger_timeout,
        ..CaptureTiming::default()
    }
}

/// Play hole number `hole` of a simulated session on the rendered rig, seeded `seed` for this
/// hole: the same hole `sim::play_sim_hole` plays on the fast rig.
pub fn play_rendered_hole(
    cfg: &SessionConfig,
    sim: &SimConfig,
    hole: u32,
    seed: u64,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
) -> Result<HoleReport, RigError> {
    RenderedSimRig::for_hole(sim, seed)?.play(cfg, hole, log, observer, stop)
}

/// As [`play_rendered_hole`], on the robot whose cameras are `rig` (mounted and calibrated
/// once for the run): what `arnie sim --sim-rig rendered` plays, the fast rig's
/// [`crate::sim::play_rig_hole`] on rendered frames.
#[allow(clippy::too_many_arguments)]
pub fn play_rendered_rig_hole(
    cfg: &SessionConfig,
    sim: &SimConfig,
    rig: &SimCameras,
    hole: u32,
    seed: u64,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
) -> Result<HoleReport, RigError> {
    RenderedSimRig::for_hole_on_rig(sim, rig, seed)?.play(cfg, hole, log, observer, stop)
}

/// As [`play_rendered_hole`], recording the hole's frames into `recorder`.
#[allow(clippy::too_many_arguments)]
pub fn play_rendered_hole_recording(
    cfg: &SessionConfig,
    sim: &SimConfig,
    hole: u32,
    seed: u64,
    recorder: Option<Arc<Mutex<dyn FrameSink>>>,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
) -> Result<HoleReport, RigError> {
    let (distance_in, bearing) = sim.draw_cup(seed);
    RenderedSimRig::with_cup_recording(sim, seed, distance_in, bearing, recorder)?
        .play(cfg, hole, log, observer, stop)
}
