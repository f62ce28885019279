//! The `arnie` host program as a library: everything the binary does, callable from tests.
//!
//! Data flows capture → vision → stereo (the `calibration` crate) → strategy → robot → tracking →
//! strategy (feedback) → putt log; `session` is the only module that knows the order. The grey
//! frame type (`frame`) sits below both capture and vision, so vision needs nothing of capture.

pub mod capture;
pub mod cli;
pub mod clock;
pub mod frame;
pub mod putt_log;
pub mod rig;
pub mod robot;
pub mod session;
pub mod sim_rig;
pub mod strategy;
pub mod tracking;
pub mod vision;
