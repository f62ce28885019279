//! The world as the `firmware-sim` binary's plant: both controllers' hardware on one shared
//! [`World`], advanced from wall time (optionally sped up), so the camera socket can render the
//! same world from its own threads.

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use super::World;
use crate::serve::Plant;
use firmware::hal::{ArmHardware, Axis, BaseHardware, Direction, Timer};

/// A handle on the shared world that implements the hardware traits by locking it per call.
#[derive(Debug, Clone)]
pub struct WorldHandle {
    world: Arc<Mutex<World>>,
}

impl WorldHandle {
    pub fn new(world: Arc<Mutex<World>>) -> Self {
        WorldHandle { world }
    }

    pub fn lock(&self) -> MutexGuard<'_, World> {
        self.world.lock().unwrap_or_else(PoisonError::into_inner)
    }

    pub fn shared(&self) -> Arc<Mutex<World>> {
        self.world.clone()
    }
}

impl Timer for WorldHandle {
    fn now_us(&self) -> u64 {
        self.lock().now_us()
    }
}

impl ArmHardware for WorldHandle {
    fn step(&mut self, axis: Axis, dir: Direction) {
        self.lock().step(axis, dir);
    }
    fn set_drivers_enabled(&mut self, enabled: bool) {
        self.lock().set_drivers_enabled(enabled);
    }
    fn home_switch(&self, axis: Axis) -> bool {
        self.lock().home_switch(axis)
    }
}

impl BaseHardware for WorldHandle {
    fn set_velocity(&mut self, rotate_mrad_s: i32, translate_mm_s: i32) {
        self.lock().set_velocity(rotate_mrad_s, translate_mm_s);
    }
    fn heading_urad(&self) -> i64 {
        self.lock().heading_urad()
    }
    fn odometer_um(&self) -> i64 {
        self.lock().odometer_um()
    }
}

/// The plant: world time = `time_scale` × wall time since serving started.
#[derive(Debug, Clone)]
pub struct WorldPlant {
    arm: WorldHandle,
    base: WorldHandle,
    time_scale: f64,
}

impl WorldPlant {
    /// `time_scale` > 0; 1 runs the world in real time. Firmware timers (the watchdog included)
    /// run on world time, so a host must heartbeat `time_scale` times as often.
    pub fn new(world: Arc<Mutex<World>>, time_scale: f64) -> Self {
        let h = WorldHandle::new(world);
        WorldPlant {
            arm: h.clone(),
            base: h,
            time_scale: if time_scale.is_finite() && time_scale > 0.0 {
                time_scale
            } else {
                1.0
            },
        }
    }

    pub fn shared(&self) -> Arc<Mutex<World>> {
        self.arm.shared()
    }

    /// World seconds per wall second.
    pub fn time_scale(&self) -> f64 {
        self.time_scale
    }
}

impl Plant for WorldPlant {
    type Arm = WorldHandle;
    type Base = WorldHandle;

    fn advance_to(&mut self, now_us: u64) {
        let t = (now_us as f64 * self.time_scale) as u64;
        self.arm.lock().advance_to(t);
    }

    fn arm(&mut self) -> &mut WorldHandle {
        &mut self.arm
    }

    fn base(&mut self) -> &mut WorldHandle {
        &mut self.base
    }

    fn time_scale(&self) -> f64 {
        self.time_scale
    }
}
