//! ARNIE's simulated hardware and the serving loop that runs the controller firmware on it.
//!
//! The firmware itself is the `firmware` crate (`#![no_std]`, no heap). This crate holds the
//! simulated world — green, ball, putter, robot and cameras — that implements the firmware's
//! `hal` traits, the serving loop, and the `firmware-sim` binary that serves both controllers
//! on pseudo-terminals.

pub mod serve;
pub mod world;
