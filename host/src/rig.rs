//! The session's hardware traits over the real drivers and cameras: the robot as a
//! [`session::Rig`](crate::session::Rig), either on the bench or in the full-fidelity simulator.
//!
//! - [`links`]: [`ArmDrive`](crate::session::ArmDrive) / [`BaseDrive`](crate::session::BaseDrive)
//!   for the `robot` drivers, driver errors mapped onto
//!   [`HardwareError`](crate::session::HardwareError), and the keep-alive that services both
//!   controller links while the session waits (hold, trigger, rest wait).
//!
//! The module grows with the eyes, the hardware rig and the rendered simulator.

pub mod links;

pub use links::{
    hardware_error, KeepAliveCamera, KeepAliveClock, LinkTransport, Links, RigArm, RigBase,
    DEFAULT_TURN_RATE_RAD_S, SERVICE_PERIOD,
};
