//! The host-facing devices of the simulated rig: byte transports to the two controllers, the
//! virtual clock, and the two cameras. All share one [`SimCore`]; waiting in any of them
//! advances the same virtual time.

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use super::core::{Controller, SimCore};
use crate::capture::{Camera, CaptureError, GreyFrame, Side, TimedFrame};
use crate::clock::Clock;
use crate::robot::{RobotError, Transport};

pub(crate) type Shared = Arc<Mutex<SimCore>>;

pub(crate) fn lock(core: &Shared) -> MutexGuard<'_, SimCore> {
    core.lock().unwrap_or_else(PoisonError::into_inner)
}

fn micros(d: Duration) -> u64 {
    u64::try_from(d.as_micros()).unwrap_or(u64::MAX)
}

/// A serial line to one of the simulated controllers. `recv` ticks the firmware and the world
/// until bytes arrive or the timeout passes in virtual time.
#[derive(Debug, Clone)]
pub struct SimTransport {
    core: Shared,
    which: Controller,
}

impl SimTransport {
    pub(crate) fn new(core: Shared, which: Controller) -> Self {
        SimTransport { core, which }
    }
}

impl Transport for SimTransport {
    fn send(&mut self, bytes: &[u8]) -> Result<(), RobotError> {
        lock(&self.core).feed(self.which, bytes);
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, RobotError> {
        let mut core = lock(&self.core);
        let end = core.now_us().saturating_add(micros(timeout));
        core.tick();
        while !core.pending(self.which) && core.now_us() < end {
            core.step_once(end);
        }
        Ok(core.take(self.which, buf))
    }

    fn now(&self) -> Duration {
        Duration::from_micros(lock(&self.core).now_us())
    }
}

/// The rig's virtual clock: `sleep` runs the world (firmware, ball, base) forward.
#[derive(Debug, Clone)]
pub struct EngineClock {
    core: Shared,
}

impl EngineClock {
    pub(crate) fn new(core: Shared) -> Self {
        EngineClock { core }
    }
}

impl Clock for EngineClock {
    fn now(&self) -> Duration {
        Duration::from_micros(lock(&self.core).now_us())
    }

    fn sleep(&mut self, d: Duration) {
        let mut core = lock(&self.core);
        let t = core.now_us().saturating_add(micros(d));
        core.advance_to(t);
    }
}

/// One of the rig's simulated cameras. `next_frame` waits (in virtual time) for the camera's
/// next frame after now and renders the world at that instant.
#[derive(Debug, Clone)]
pub struct SimCamera {
    core: Shared,
    side: Side,
    last_us: Option<u64>,
}

impl SimCamera {
    pub(crate) fn new(core: Shared, side: Side) -> Self {
        SimCamera {
            core,
            side,
            last_us: None,
        }
    }

    pub fn side(&self) -> Side {
        self.side
    }
}

impl Camera for SimCamera {
    fn next_frame(&mut self) -> Result<TimedFrame, CaptureError> {
        let mut core = lock(&self.core);
        let after = core.now_us().max(self.last_us.unwrap_or(0));
        let side = self.side;
        let t = core.world.config().cameras.frame_time_after(side, after);
        core.advance_to(t);
        self.last_us = Some(t);
        let f = core.render(side);
        let frame = GreyFrame::from_pixels(f.width, f.height, f.pixels)?;
        Ok(TimedFrame {
            t: Duration::from_micros(t),
            frame,
        })
    }

    fn describe(&self) -> String {
        let core = lock(&self.core);
        let c = &core.world.config().cameras;
        format!(
            "simulated {} camera ({}x{}, {:.1} frames/s, seed {})",
            self.side,
            c.intrinsics.width,
            c.intrinsics.height,
            c.fps,
            core.world.config().seed
        )
    }
}
