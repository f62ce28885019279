//! The `arnie` host program as a library: everything the binary does, callable from tests.
//!
//! Data flows capture → vision → stereo (the `calibration` crate) → strategy → robot → tracking →
//! strategy (feedback) → putt log; `session` is the only module that knows the order.

pub mod capture;
pub mod cli;
pub mod clock;
pub mod putt_log;
pub mod rig;
pub mod robot;
pub mod session;
#[cfg(feature = "sim")]
pub mod sim;
pub mod strategy;
pub mod tracking;
pub mod vision;
