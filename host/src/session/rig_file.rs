//! The rig file for real hardware and HIL (filled in below).
