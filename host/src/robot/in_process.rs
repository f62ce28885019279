//! A transport to a controller running in this thread on virtual time: `recv` ticks the
//! firmware and advances its hardware's clock instead of sleeping, so a session against a
//! simulated controller runs as fast as the CPU allows and is deterministic.

use std::time::Duration;

use firmware::controller::Firmware;
use firmware::hal::Timer;
use firmware::ideal::Advance;
use firmware::virtual_time::{self, schedule, VirtualRig};

use super::{RobotError, Transport};

/// Virtual time per firmware tick inside `recv`, µs ([`schedule::IN_PROCESS_TICK_US`]).
pub const TICK_US: u64 = schedule::IN_PROCESS_TICK_US;

/// A controller `F` on hardware `H`, reached through bytes like a serial port.
#[derive(Debug)]
pub struct InProcess<F, H> {
    pub firmware: F,
    pub hardware: H,
    pending: Vec<u8>,
}

impl<F: Firmware<H>, H: Timer + Advance> InProcess<F, H> {
    pub fn new(firmware: F, hardware: H) -> Self {
        InProcess {
            firmware,
            hardware,
            pending: Vec::new(),
        }
    }
}

impl<F: Firmware<H>, H: Timer + Advance> VirtualRig for InProcess<F, H> {
    fn now_us(&self) -> u64 {
        self.hardware.now_us()
    }

    fn period_us(&self) -> u64 {
        TICK_US
    }

    fn advance_to(&mut self, t_us: u64) {
        let dt = t_us.saturating_sub(self.hardware.now_us());
        self.hardware.advance_us(dt);
    }

    fn tick(&mut self) {
        let pending = &mut self.pending;
        virtual_time::tick_and_drain(&mut self.firmware, &mut self.hardware, &mut |b| {
            pending.extend_from_slice(b)
        });
    }
}

impl<F: Firmware<H> + Send, H: Timer + Advance + Send> Transport for InProcess<F, H> {
    fn send(&mut self, bytes: &[u8]) -> Result<(), RobotError> {
        let mut rest = bytes;
        while !rest.is_empty() {
            let n = self.firmware.feed(rest);
            rest = &rest[n..];
            if !rest.is_empty() {
                // Receive buffer full: let the firmware consume it, as a UART would drain.
                self.tick();
            }
        }
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, RobotError> {
        let end = self.hardware.now_us() + timeout.as_micros() as u64;
        self.tick();
        virtual_time::run_until(self, end, |r| !r.pending.is_empty());
        let n = buf.len().min(self.pending.len());
        buf[..n].copy_from_slice(&self.pending[..n]);
        self.pending.drain(..n);
        Ok(n)
    }

    fn now(&self) -> Duration {
        Duration::from_micros(self.hardware.now_us())
    }
}
