//! The simulated rig's one shared state: the world, both controllers' firmware, the renderer,
//! and the bytes each controller has sent that the host has not read yet.
//!
//! Time moves only through [`SimCore::advance_to`], which ticks both firmwares on the world at a
//! period chosen for what is happening: 5 µs while the wrist swings fast (so the step timing the
//! putter measures is exact to a few µs), 50 µs while anything moves or a reply is awaited, and
//! 200 µs when all is still.

use firmware::arm::ArmController;
use firmware::base::BaseController;
use firmware::virtual_time::{self, schedule, VirtualRig};
use firmware_sim::world::camera::Side;
use firmware_sim::world::render::{Frame, Renderer};
use firmware_sim::world::World;

/// Tick period while the arm steps faster than once per 1.5 ms, µs.
pub const FINE_TICK_US: u64 = schedule::RIG_FINE_TICK_US;
/// Tick period while anything moves, µs.
pub const TICK_US: u64 = schedule::RIG_TICK_US;
/// Tick period when everything is at rest, µs.
pub const IDLE_TICK_US: u64 = schedule::RIG_IDLE_TICK_US;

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

    /// Run both firmwares once at the current time and collect what they transmit.
    pub fn tick(&mut self) {
        VirtualRig::tick(self);
    }

    /// One tick period forward (not past `limit_us`), then tick.
    pub fn step_once(&mut self, limit_us: u64) {
        virtual_time::step(self, limit_us);
    }

    /// Advance virtual time to `t_us`, ticking the firmware all the way.
    pub fn advance_to(&mut self, t_us: u64) {
        virtual_time::run_until(self, t_us, |_| false);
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
    pub fn render(&mut self, side: Side) -> Frame {
        self.renderer.render(&self.world, side)
    }
}

impl VirtualRig for SimCore {
    fn now_us(&self) -> u64 {
        self.world.now_us()
    }

    /// The rig's schedule: fine while the wrist swings fast, coarse when all is still.
    fn period_us(&self) -> u64 {
        let now = self.world.now_us();
        if let Some((last, interval)) = self.world.last_arm_step() {
            let since = now.saturating_sub(last);
            if since < schedule::RIG_FINE_WINDOW_US
                && interval < schedule::RIG_FINE_STEP_INTERVAL_US
            {
                return FINE_TICK_US;
            }
            if since < schedule::RIG_MOVING_WINDOW_US {
                return TICK_US;
            }
        }
        if self.world.base_moving() || self.world.ball_moving() || self.arm.status().moving {
            TICK_US
        } else {
            IDLE_TICK_US
        }
    }

    fn advance_to(&mut self, t_us: u64) {
        self.world.advance_to(t_us);
    }

    /// Run both firmwares once at the current time and collect what they transmit.
    fn tick(&mut self) {
        let SimCore {
            world,
            arm,
            base,
            arm_out,
            base_out,
            ..
        } = self;
        virtual_time::tick_and_drain(arm, world, &mut |b| arm_out.extend_from_slice(b));
        virtual_time::tick_and_drain(base, world, &mut |b| base_out.extend_from_slice(b));
    }
}
