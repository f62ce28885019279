//! ARNIE's controller firmware and the simulated hardware it runs on.
//!
//! Without the `std` feature this crate is the firmware as it would be flashed: `#![no_std]`, no
//! heap, driven by ticks through the [`hal`] traits. With `std` (the default) it also holds the
//! simulated world — green, ball, putter, robot and cameras — that implements those traits, and
//! the `firmware-sim` binary that serves both controllers on pseudo-terminals.
#![cfg_attr(not(feature = "std"), no_std)]

pub mod arm;
pub mod base;
pub mod controller;
pub mod hal;
pub mod ideal;
pub mod link;
#[cfg(feature = "std")]
pub mod serve;
#[cfg(feature = "std")]
pub mod world;
