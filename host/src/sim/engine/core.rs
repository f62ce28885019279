//! The simulated rig's one shared state: the world, both controllers' firmware, the renderer,
//! and the bytes each controller has sent that the host has not read yet.
//!
//! Time moves only through [`SimCore::advance_to`], which ticks both firmwares on the world at a
//! period chosen for what is happening: 5 µs while the wrist swings fast (so the step timing the
//! putter measures is exact to a few µs), 50 µs while anything moves or a reply is awaited, and
//! 200 µs when all is still.

use firmware_sim::arm::ArmController;
use firmware_sim::base::BaseController;
use firmware_sim::world::camera::CameraSide;
use firmware_sim::world::render::{Frame, Renderer};
use firmware_sim::world::World;

/// Tick period while the arm steps faster than once per 1.5 ms, µs.
pub const FINE_TICK_US: u64 = 5;
/// Tick period while anything moves, µs.
pub const TICK_US: u64 = 50;
/// Tick period when everything is at rest, µs.
pub const IDLE_TICK_US: u64 = 200;

/// Which controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Controller {
    Arm,
    Base,
}

#[derive(Debug)]
pub struct SimCore {
    pub world: World,
    pub arm: ArmController,
    pub base: BaseController,
    pub renderer: Renderer,
    arm_out: Vec<u8>,
    base_out: Vec<u8>,
}

impl SimCore {
    pub fn new(world: World) -> Self {
        let renderer = Renderer::new(&world);
        SimCore {
            world,
            arm: ArmController::new(),
            base: BaseController::new(),
            renderer,
            arm_out: Vec::new(),
            base_out: Vec::new(),
        }
    }

    pub fn now_us(&self) -> u64 {
        self.world.now_us()
    }

    fn tick_period(&self) -> u64 {
        let now = self.world.now_us();
        if let Some((last, interval)) = self.world.last_arm_step() {
            if now.saturating_sub(last) < 3_000 && interval < 1_500 {
                return FINE_TICK_US;
            }
            if now.saturating_sub(last) < 20_000 {
                return TICK_US;
            }
        }
        if self.world.base_moving() || self.world.ball_moving() || self.arm.status().moving {
            TICK_US
        } else {
            IDLE_TICK_US
        }
    }

    /// Run both firmwares once at the current time and collect what they transmit.
    pub fn tick(&mut self) {
        self.arm.tick(&mut self.world);
        self.base.tick(&mut self.world);
        let mut buf = [0u8; 512];
        loop {
            let n = self.arm.drain_tx(&mut buf);
            if n == 0 {
                break;
            }
            self.arm_out.extend_from_slice(&buf[..n]);
        }
        loop {
            let n = self.base.drain_tx(&mut buf);
            if n == 0 {
                break;
            }
            self.base_out.extend_from_slice(&buf[..n]);
        }
    }

    /// One tick period forward (not past `limit_us`), then tick.
    pub fn step_once(&mut self, limit_us: u64) {
        let now = self.world.now_us();
        if now >= limit_us {
            return;
        }
        let next = (now + self.tick_period()).min(limit_us);
        self.world.advance_to(next);
        self.tick();
    }

    /// Advance virtual time to `t_us`, ticking the firmware all the way.
    pub fn advance_to(&mut self, t_us: u64) {
        while self.world.now_us() < t_us {
            self.step_once(t_us);
        }
    }

    /// Bytes from the host to a controller's serial receive line.
    pub fn feed(&mut self, which: Controller, mut bytes: &[u8]) {
        while !bytes.is_empty() {
            let n = match which {
                Controller::Arm => self.arm.feed(bytes),
                Controller::Base => self.base.feed(bytes),
            };
            bytes = &bytes[n..];
            if !bytes.is_empty() {
                // Receive buffer full: the firmware drains it as a UART would, in real time.
                let t = self.world.now_us() + TICK_US;
                self.advance_to(t);
            }
        }
    }

    /// Bytes a controller has sent, up to `buf.len()`.
    pub fn take(&mut self, which: Controller, buf: &mut [u8]) -> usize {
        let out = match which {
            Controller::Arm => &mut self.arm_out,
            Controller::Base => &mut self.base_out,
        };
        let n = buf.len().min(out.len());
        buf[..n].copy_from_slice(&out[..n]);
        out.drain(..n);
        n
    }

    pub fn pending(&self, which: Controller) -> bool {
        match which {
            Controller::Arm => !self.arm_out.is_empty(),
            Controller::Base => !self.base_out.is_empty(),
        }
    }

    /// Render `side`'s frame of the world as it is now.
    pub fn render(&mut self, side: CameraSide) -> Frame {
        self.renderer.render(&self.world, side)
    }
}
