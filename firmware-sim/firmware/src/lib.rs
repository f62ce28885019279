//! ARNIE's controller firmware, as it would be flashed: `#![no_std]`, no heap, driven by ticks
//! through the [`hal`] traits.
//!
//! A real board implements the traits with GPIO, switches, encoders and a microsecond timer;
//! the `firmware-sim` crate implements them with a simulated world and serves both controllers
//! on pseudo-terminals. [`ideal`] is exact hardware for tests and in-process rigs.
#![no_std]

pub mod arm;
pub mod base;
pub mod controller;
pub mod hal;
pub mod ideal;
pub mod link;
pub mod virtual_time;
