//! Ideal hardware for the controllers: motors that count steps exactly, home switches at zero,
//! a base that integrates its commanded velocity exactly, and a clock that only moves when told.
//!
//! Used by firmware unit tests, by the `firmware-sim` binary until a physical world is plugged
//! in, and by in-process virtual-time rigs (see [`Advance`]).

use crate::hal::{ArmHardware, Axis, BaseHardware, Direction, Timer};

/// Hardware whose clock a simulation moves forward.
pub trait Advance {
    /// Let `dt_us` microseconds pass (and the physics with them).
    fn advance_us(&mut self, dt_us: u64);
    /// Set the clock to an absolute time (never backwards).
    fn set_now_us(&mut self, now_us: u64);
}

/// An arm whose steppers never miss a step. Each axis's home switch is closed at or below
/// position 0 (the reverse side of home), open above it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IdealArm {
    pub now_us: u64,
    /// True step positions; power-on positions are arbitrary (set them to test homing).
    pub positions: [i64; 6],
    pub drivers_enabled: bool,
    /// Steps emitted per axis while the drivers were disabled (they do nothing).
    pub lost_steps: u64,
    /// Total steps emitted.
    pub steps: u64,
    /// Time of the most recent step on each axis, µs.
    pub last_step_us: [u64; 6],
}

impl IdealArm {
    /// An arm at power-on, each axis `offsets[i]` steps from its home edge.
    pub fn new(offsets: [i64; 6]) -> Self {
        IdealArm {
            now_us: 0,
            positions: offsets,
            drivers_enabled: false,
            lost_steps: 0,
            steps: 0,
            last_step_us: [0; 6],
        }
    }
}

impl Default for IdealArm {
    fn default() -> Self {
        IdealArm::new([0; 6])
    }
}

impl Timer for IdealArm {
    fn now_us(&self) -> u64 {
        self.now_us
    }
}

impl ArmHardware for IdealArm {
    fn step(&mut self, axis: Axis, dir: Direction) {
        if !self.drivers_enabled {
            self.lost_steps += 1;
            return;
        }
        self.positions[axis.index()] += match dir {
            Direction::Forward => 1,
            Direction::Reverse => -1,
        };
        self.steps += 1;
        self.last_step_us[axis.index()] = self.now_us;
    }

    fn set_drivers_enabled(&mut self, enabled: bool) {
        self.drivers_enabled = enabled;
    }

    fn home_switch(&self, axis: Axis) -> bool {
        self.positions[axis.index()] <= 0
    }
}

impl Advance for IdealArm {
    fn advance_us(&mut self, dt_us: u64) {
        self.now_us += dt_us;
    }
    fn set_now_us(&mut self, now_us: u64) {
        self.now_us = self.now_us.max(now_us);
    }
}

/// A base that follows its commanded velocity exactly.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct IdealBase {
    pub now_us: u64,
    rotate_mrad_s: i32,
    translate_mm_s: i32,
    /// Heading in nanoradians and distance in nanometres (mrad/s · µs = nrad): exact integers.
    heading_nrad: i64,
    odometer_nm: i64,
}

impl IdealBase {
    pub fn new() -> Self {
        Self::default()
    }

    /// The commanded velocities (rotate mrad/s, translate mm/s).
    pub fn velocity(&self) -> (i32, i32) {
        (self.rotate_mrad_s, self.translate_mm_s)
    }
}

impl Timer for IdealBase {
    fn now_us(&self) -> u64 {
        self.now_us
    }
}

impl BaseHardware for IdealBase {
    fn set_velocity(&mut self, rotate_mrad_s: i32, translate_mm_s: i32) {
        self.rotate_mrad_s = rotate_mrad_s;
        self.translate_mm_s = translate_mm_s;
    }
    fn heading_urad(&self) -> i64 {
        self.heading_nrad / 1000
    }
    fn odometer_um(&self) -> i64 {
        self.odometer_nm / 1000
    }
}

impl Advance for IdealBase {
    fn advance_us(&mut self, dt_us: u64) {
        let dt = dt_us as i64;
        self.heading_nrad += self.rotate_mrad_s as i64 * dt;
        self.odometer_nm += self.translate_mm_s as i64 * dt;
        self.now_us += dt_us;
    }
    fn set_now_us(&mut self, now_us: u64) {
        if now_us > self.now_us {
            self.advance_us(now_us - self.now_us);
        }
    }
}
