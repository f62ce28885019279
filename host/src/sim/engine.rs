//! The engine under the rendered rig: the world, both controllers and the cameras on a virtual
//! clock, in-process.
//!
//! [`SimRig`] is everything a session needs from a robot, built from one
//! [`WorldConfig`] (one seed): byte transports for the host's `Arm` and `Base` drivers that
//! reach the real controller firmware running on the simulated hardware, the two simulated
//! cameras, and a [`Clock`](crate::clock::Clock) — all on one virtual time that advances only
//! while the host waits (in a transport's `recv`, the clock's `sleep`, or a camera's
//! `next_frame`). It runs on the caller's thread and is deterministic from the seed.
//!
//! It also answers for the world's ground truth: the cup, the ball and its path, whether it
//! dropped, the cameras' true poses and projections — what tests and calibration compare with.

mod core;
mod devices;

use std::sync::{Arc, Mutex};
use std::time::Duration;

pub use firmware_sim::world::camera::PinholeCamera;
pub use firmware_sim::world::render::{Lighting, LightingPreset};
pub use firmware_sim::world::{PuttTruth, World, WorldConfig, WorldError};

pub use self::core::{Controller, FINE_TICK_US, IDLE_TICK_US, TICK_US};
pub use devices::{EngineClock, SimCamera, SimTransport};

use self::core::SimCore;
use crate::capture::Side;
use devices::{lock, Shared};

/// Building the rig failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimRigError {
    #[error("simulated world: {0}")]
    World(#[from] WorldError),
}

/// The simulated robot, green and cameras. Cheap to clone: clones share one world.
#[derive(Debug, Clone)]
pub struct SimRig {
    core: Shared,
}

impl SimRig {
    /// A rig on the world `config` describes. The robot is at the world origin facing +Y, arm
    /// unhomed at its switches, no cup and no ball yet.
    pub fn new(config: WorldConfig) -> Result<SimRig, SimRigError> {
        let world = World::new(config)?;
        Ok(SimRig {
            core: Arc::new(Mutex::new(SimCore::new(world))),
        })
    }

    /// As [`Self::new`], the robot carrying `cameras` (left, right: their true intrinsics and
    /// poses) instead of the ones the world's seed mounts: one robot carried from green to
    /// green ([`crate::sim::SimCameras`]).
    pub fn with_cameras(
        config: WorldConfig,
        cameras: [PinholeCamera; 2],
    ) -> Result<SimRig, SimRigError> {
        let mut world = World::new(config)?;
        world.mount_cameras(cameras);
        Ok(SimRig {
            core: Arc::new(Mutex::new(SimCore::new(world))),
        })
    }

    /// The byte line to the arm controller (hand it to `robot::Arm::connect`).
    pub fn arm_transport(&self) -> SimTransport {
        SimTransport::new(self.core.clone(), Controller::Arm)
    }

    /// The byte line to the base controller (hand it to `robot::Base::connect`).
    pub fn base_transport(&self) -> SimTransport {
        SimTransport::new(self.core.clone(), Controller::Base)
    }

    /// One of the two cameras.
    pub fn camera(&self, side: Side) -> SimCamera {
        SimCamera::new(self.core.clone(), side)
    }

    /// The virtual clock.
    pub fn clock(&self) -> EngineClock {
        EngineClock::new(self.core.clone())
    }

    /// Virtual time since power-on.
    pub fn now(&self) -> Duration {
        Duration::from_micros(lock(&self.core).now_us())
    }

    /// Run `f` on the world (set-up and ground truth beyond the helpers below).
    pub fn with_world<R>(&self, f: impl FnOnce(&mut World) -> R) -> R {
        f(&mut lock(&self.core).world)
    }

    // ---- set-up --------------------------------------------------------------------------

    /// Cut the hole `distance_mm` from the base centre, `bearing_rad` left of the robot's
    /// current forward direction.
    pub fn set_cup_from_robot(
        &self,
        distance_mm: f64,
        bearing_rad: f64,
    ) -> Result<(), SimRigError> {
        Ok(self.with_world(|w| w.set_cup_from_robot(distance_mm, bearing_rad))?)
    }

    /// Cut the hole at a world-frame point.
    pub fn set_cup_world(&self, x_mm: f64, y_mm: f64) -> Result<(), SimRigError> {
        Ok(self.with_world(|w| w.set_cup(x_mm, y_mm))?)
    }

    /// Put a ball in front of the putter face as the arm stands now; the wrist's current pitch
    /// is the address pitch (so set the putter first, then place the ball).
    pub fn place_ball_at_address(&self) {
        self.with_world(|w| w.place_ball_at_address());
    }

    /// Put the ball at a world-frame point, not at address.
    pub fn place_ball_world(&self, x_mm: f64, y_mm: f64) -> Result<(), SimRigError> {
        Ok(self.with_world(|w| w.place_ball(x_mm, y_mm))?)
    }

    /// Take the ball off the green.
    pub fn remove_ball(&self) {
        self.with_world(|w| w.remove_ball());
    }

    /// Return the robot to a true pose in the world (e.g. back to the start spot between holes;
    /// the base's encoders are unchanged).
    pub fn set_robot_pose(&self, position_mm: [f64; 2], heading_rad: f64) {
        self.with_world(|w| w.set_robot_pose(position_mm, heading_rad));
    }

    /// Change the lighting of both cameras.
    pub fn set_lighting(&self, lighting: Lighting) {
        lock(&self.core).renderer.set_lighting(lighting);
    }

    // ---- ground truth --------------------------------------------------------------------

    /// Cup centre on the green, in the robot's current frame, mm.
    pub fn cup_robot_mm(&self) -> Option<[f64; 3]> {
        self.with_world(|w| w.cup_robot_mm())
    }

    /// Cup centre on the green, world frame, mm.
    pub fn cup_world_mm(&self) -> Option<[f64; 3]> {
        self.with_world(|w| w.cup_world_mm())
    }

    /// Ball centre in the robot's current frame, mm.
    pub fn ball_robot_mm(&self) -> Option<[f64; 3]> {
        self.with_world(|w| w.ball_robot_mm())
    }

    /// Ball centre, world frame, mm.
    pub fn ball_world_mm(&self) -> Option<[f64; 3]> {
        self.with_world(|w| w.ball_world_mm())
    }

    pub fn ball_moving(&self) -> bool {
        self.with_world(|w| w.ball_moving())
    }

    /// Has the ball dropped into the cup?
    pub fn ball_in_cup(&self) -> bool {
        self.with_world(|w| w.ball_in_cup())
    }

    /// Ground truth of the current or last putt: strike, path, rest point, dropped.
    pub fn putt_truth(&self) -> Option<PuttTruth> {
        self.with_world(|w| w.putt().cloned())
    }

    /// True base heading, radians counter-clockwise from power-on.
    pub fn heading_rad(&self) -> f64 {
        self.with_world(|w| w.heading_rad())
    }

    /// A robot-frame point in the world frame (at the robot's current true pose).
    pub fn robot_to_world(&self, p: [f64; 3]) -> [f64; 3] {
        self.with_world(|w| w.robot_to_world(p))
    }

    /// A world-frame point in the robot's current frame.
    pub fn world_to_robot(&self, p: [f64; 3]) -> [f64; 3] {
        self.with_world(|w| w.world_to_robot(p))
    }

    /// The camera's true intrinsics and pose on the robot (robot frame).
    pub fn true_camera(&self, side: Side) -> PinholeCamera {
        self.with_world(|w| w.cameras()[side.index()])
    }

    /// Where a robot-frame point appears in `side`'s image, through the true camera (with its
    /// distortion): (I, J) with pixel (i, j) centred on (i, j). `None` behind the camera.
    pub fn project_robot(&self, side: Side, p_robot_mm: [f64; 3]) -> Option<(f64, f64)> {
        self.true_camera(side).project(p_robot_mm)
    }

    /// Run virtual time forward (ticking the firmware) until the ball stops, at most `max`.
    pub fn run_until_ball_settles(&self, max: Duration) {
        let mut core = lock(&self.core);
        let end = core.now_us().saturating_add(max.as_micros() as u64);
        while core.world.ball_moving() && core.now_us() < end {
            let t = (core.now_us() + 10_000).min(end);
            core.advance_to(t);
        }
    }
}
