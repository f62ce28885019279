//! Helpers for the hardware-in-the-loop tests in `tests/tests/`: locating and starting the
//! `firmware-sim` and `arnie` binaries as separate processes.
