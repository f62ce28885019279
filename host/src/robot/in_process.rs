//! A transport to a controller running in this thread on virtual time: `recv` ticks the
//! firmware and advances its hardware's clock instead of sleeping, so a session against a
//! simulated controller runs as fast as the CPU allows and is deterministic.

use std::time::Duration;

use firmware::controller::Firmware;
use firmware::hal::Timer;
use firmware::ideal::Advance;

use super::{RobotError, Transport};

/// Virtual time per firmware tick inside `recv`, µs. Fine enough for the fastest step rate
/// (5000 steps/s is one step per 200 µs).
pub const TICK_US: u64 = 50;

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

    fn tick(&mut self) {
        self.firmware.tick(&mut self.hardware);
        let mut buf = [0u8; 1024];
        loop {
            let n = self.firmware.drain_tx(&mut buf);
            if n == 0 {
                break;
            }
            self.pending.extend_from_slice(&buf[..n]);
        }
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
        while self.pending.is_empty() && self.hardware.now_us() < end {
            let dt = TICK_US.min(end - self.hardware.now_us());
            self.hardware.advance_us(dt);
            self.tick();
        }
        let n = buf.len().min(self.pending.len());
        buf[..n].copy_from_slice(&self.pending[..n]);
        self.pending.drain(..n);
        Ok(n)
    }

    fn now(&self) -> Duration {
        Duration::from_micros(self.hardware.now_us())
    }
}
