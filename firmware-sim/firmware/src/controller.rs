//! One interface over both controllers, so serving loops and simulated rigs can drive either
//! the same way: bytes in, tick, bytes out.

use crate::arm::ArmController;
use crate::base::BaseController;
use crate::hal::{ArmHardware, BaseHardware};

/// A controller firmware running on hardware `H`.
pub trait Firmware<H> {
    /// Bytes received on the serial line; returns how many fitted the receive buffer.
    fn feed(&mut self, bytes: &[u8]) -> usize;
    /// Run once: commands, motion, watchdog, replies. Time comes from `hw`.
    fn tick(&mut self, hw: &mut H);
    /// Bytes to transmit; returns how many were written into `out`.
    fn drain_tx(&mut self, out: &mut [u8]) -> usize;
}

impl<H: ArmHardware> Firmware<H> for ArmController {
    fn feed(&mut self, bytes: &[u8]) -> usize {
        ArmController::feed(self, bytes)
    }
    fn tick(&mut self, hw: &mut H) {
        ArmController::tick(self, hw)
    }
    fn drain_tx(&mut self, out: &mut [u8]) -> usize {
        ArmController::drain_tx(self, out)
    }
}

impl<H: BaseHardware> Firmware<H> for BaseController {
    fn feed(&mut self, bytes: &[u8]) -> usize {
        BaseController::feed(self, bytes)
    }
    fn tick(&mut self, hw: &mut H) {
        BaseController::tick(self, hw)
    }
    fn drain_tx(&mut self, out: &mut [u8]) -> usize {
        BaseController::drain_tx(self, out)
    }
}
