//! One shape for both controllers: a [`Controller`] is the device link plus one controller's
//! state, and [`Firmware`] drives either the same way (bytes in, tick, bytes out), so serving
//! loops and simulated rigs need not know which controller they run.

use protocol::{Crc32, DeviceKind, Hello, HelloAck, PROTOCOL_VERSION, SCHEMA_FINGERPRINT};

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

/// A controller's session with the host: whether one is open, and the count and CRC of the
/// commands accepted in it (SPEC §5.5, §6.2).
#[derive(Debug)]
pub(crate) struct Session {
    pub(crate) open: bool,
    pub(crate) executed: u32,
    pub(crate) crc: Crc32,
}

impl Session {
    pub(crate) fn new() -> Self {
        Session {
            open: false,
            executed: 0,
            crc: Crc32::new(),
        }
    }

    /// Answer a Hello: a compatible one opens a session, which starts the count and CRC afresh;
    /// an incompatible one closes any session. The answer is the same either way.
    pub(crate) fn hello(&mut self, h: &Hello, device: DeviceKind) -> HelloAck {
        self.open = h.compatible();
        if self.open {
            self.executed = 0;
            self.crc = Crc32::new();
        }
        HelloAck {
            version: PROTOCOL_VERSION,
            schema: SCHEMA_FINGERPRINT,
            nonce: h.nonce,
            device,
        }
    }

    /// Count an accepted command, in acceptance order.
    pub(crate) fn accept(&mut self, payload: &[u8]) {
        self.executed = self.executed.wrapping_add(1);
        self.crc.update(payload);
    }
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
