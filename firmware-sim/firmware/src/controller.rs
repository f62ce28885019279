//! One shape for both controllers: a [`Controller`] is the device link plus one controller's
//! state, and [`Firmware`] drives either the same way (bytes in, tick, bytes out), so serving
//! loops and simulated rigs need not know which controller they run.

use crate::link::DeviceLink;

/// A controller firmware running on hardware `H`.
pub trait Firmware<H> {
    /// Bytes received on the serial line; returns how many fitted the receive buffer.
    fn feed(&mut self, bytes: &[u8]) -> usize;
    /// Run once: commands, motion, watchdog, replies. Time comes from `hw`.
    fn tick(&mut self, hw: &mut H);
    /// Bytes to transmit; returns how many were written into `out`.
    fn drain_tx(&mut self, out: &mut [u8]) -> usize;
}

/// What makes one controller differ from the other: its state and its Status.
pub trait Program {
    /// The Status reply's body.
    type Status;
    /// The controller's state as a Status reply would report it.
    fn status(&self) -> Self::Status;
}

/// What one tick of a [`Program`] does with its link and hardware `H`.
pub trait ProgramOn<H>: Program {
    /// Handle received commands, advance motion, check the watchdog and queue replies.
    fn tick(&mut self, link: &mut DeviceLink, hw: &mut H);
}

/// A controller: its serial link and its program state `P`. The arm and base controllers are
/// [`ArmController`](crate::arm::ArmController) and
/// [`BaseController`](crate::base::BaseController).
#[derive(Debug)]
pub struct Controller<P> {
    link: DeviceLink,
    program: P,
}

impl<P> Controller<P> {
    pub(crate) fn with_program(program: P) -> Self {
        Controller {
            link: DeviceLink::new(),
            program,
        }
    }

    /// Bytes received on the serial line. Returns how many fitted the receive buffer.
    pub fn feed(&mut self, bytes: &[u8]) -> usize {
        self.link.feed(bytes)
    }

    /// Bytes to transmit on the serial line; returns how many were written into `out`.
    pub fn drain_tx(&mut self, out: &mut [u8]) -> usize {
        self.link.drain_tx(out)
    }

    /// The device link (diagnostics).
    pub fn device_link(&self) -> &DeviceLink {
        &self.link
    }

    /// The controller's state as a Status reply would report it.
    pub fn status(&self) -> P::Status
    where
        P: Program,
    {
        self.program.status()
    }

    /// Run the firmware once on `hw`: handle received commands, advance motion, check the
    /// watchdog, and queue replies for transmission.
    pub fn tick<H>(&mut self, hw: &mut H)
    where
        P: ProgramOn<H>,
    {
        self.program.tick(&mut self.link, hw)
    }
}

impl<P: Default> Default for Controller<P> {
    fn default() -> Self {
        Self::with_program(P::default())
    }
}

impl<P: ProgramOn<H>, H> Firmware<H> for Controller<P> {
    fn feed(&mut self, bytes: &[u8]) -> usize {
        Controller::feed(self, bytes)
    }
    fn tick(&mut self, hw: &mut H) {
        Controller::tick(self, hw)
    }
    fn drain_tx(&mut self, out: &mut [u8]) -> usize {
        Controller::drain_tx(self, out)
    }
}
