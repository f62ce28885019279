//! What every rig built on the real drivers and the real capture path shares, whatever is
//! behind them (serial ports and cameras, or the simulator in this process): both controller
//! links, the two cameras behind the capture path and the cup and ball finders, the camera
//! calibration, a ball feeder, and the rig's clock, each wait of which keeps the links alive.

use calibration::StereoRig;

use super::eyes::CameraEyes;
use super::links::{KeepAliveCamera, KeepAliveClock, Links, RigArm, RigBase};
use crate::capture::{Camera, CapturePath, CaptureTiming};
use crate::clock::Clock;
use crate::session::{BallFeeder, Rig};
use crate::vision::CupFinder;

/// The session's hardware traits over connected [`Links`], a capture path and a feeder.
#[derive(Debug)]
pub struct DriverRig<C, F> {
    links: Links,
    arm: RigArm,
    base: RigBase,
    eyes: CameraEyes,
    stereo: StereoRig,
    feeder: F,
    clock: KeepAliveClock<C>,
}

/// The capture side of a [`DriverRig`]: the two cameras (left, right), their frame size, the
/// capture path's timing and one cup finder per camera.
pub struct Capture {
    pub cameras: [Box<dyn Camera>; 2],
    pub frame_size: (u32, u32),
    pub timing: CaptureTiming,
    pub finders: [CupFinder; 2],
}

impl std::fmt::Debug for Capture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Capture")
            .field("left", &self.cameras[0].describe())
            .field("right", &self.cameras[1].describe())
            .field("frame_size", &self.frame_size)
            .finish_non_exhaustive()
    }
}

impl<C: Clock + Clone + 'static, F: BallFeeder> DriverRig<C, F> {
    /// Put the parts together: every camera frame and every wait on `clock` services both
    /// links first.
    pub fn assemble(
        links: Links,
        capture: Capture,
        clock: C,
        stereo: StereoRig,
        feeder: F,
    ) -> Self {
        let [left, right] = capture.cameras;
        let path = CapturePath::new(
            Box::new(KeepAliveCamera::new(left, links.clone())),
            Box::new(KeepAliveCamera::new(right, links.clone())),
            capture.frame_size.0,
            capture.frame_size.1,
            capture.timing,
        );
        let clock = KeepAliveClock::new(clock, links.clone());
        let eyes = CameraEyes::new(path, capture.finders, Box::new(clock.clone()));
        DriverRig {
            arm: links.arm(),
            base: links.base(),
            links,
            eyes,
            stereo,
            feeder,
            clock,
        }
    }

    /// Both controller drivers (status, reset, stop handles, link counters).
    pub fn links(&self) -> &Links {
        &self.links
    }

    /// The capture path and vision (the last tracking snaps).
    pub fn eyes(&self) -> &CameraEyes {
        &self.eyes
    }

    /// The calibration the session triangulates with.
    pub fn stereo(&self) -> &StereoRig {
        &self.stereo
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
}
