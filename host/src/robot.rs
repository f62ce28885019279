//! Host-side drivers for the arm and base controllers over a byte transport.
//!
//! - [`Transport`]: the byte link ([`SerialTransport`] for a serial port or pseudo-terminal,
//!   [`MemoryTransport`] for an in-memory pipe, [`InProcess`] (feature `sim`) for a controller in
//!   this thread on virtual time). All link timers read time from [`Transport::now`].
//! - [`Arm`] and [`Base`]: typed drivers speaking the `protocol` crate's wire format, with
//!   handshake, exactly-once delivery, heartbeats, and [`RobotError`] for every failure.
//!
//! While a session waits (the 1 s hold, the 4 s wait for the ball), call `service()` or
//! `idle(d)` on each driver at least every 100 ms: the firmware stops every motor after 500 ms
//! without hearing from the host.

mod channel;
mod error;
mod transport;
mod wire_tap;

pub mod arm;
pub mod base;
#[cfg(feature = "sim")]
pub mod in_process;

pub use arm::Arm;
pub use base::{Base, BasePose};
pub use channel::{ControllerLink, StopHandle};
pub use error::RobotError;
#[cfg(feature = "sim")]
pub use in_process::InProcess;
pub use transport::{MemoryTransport, SerialTransport, Transport};
pub use wire_tap::WireTap;

#[cfg(all(test, feature = "sim"))]
mod tests;
