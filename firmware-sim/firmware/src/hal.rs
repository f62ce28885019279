//! The hardware-abstraction traits the controller firmware is written against.
//!
//! A real board implements them with GPIO step/dir pins, limit switches, wheel encoders and a
//! microsecond timer; the simulated world implements them with physics. The firmware never
//! touches anything else, so the same controller code runs on both.

/// The six stepper axes of the arm, in the order they appear in a Step command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Axis {
    Base = 0,
    Shoulder = 1,
    Elbow = 2,
    LeftWrist = 3,
    RightWrist = 4,
    Gripper = 5,
}

impl Axis {
    pub const ALL: [Axis; 6] = [
        Axis::Base,
        Axis::Shoulder,
        Axis::Elbow,
        Axis::LeftWrist,
        Axis::RightWrist,
        Axis::Gripper,
    ];

    pub const fn index(self) -> usize {
        self as usize
    }
}

/// Step direction on one axis: `Forward` adds one to the axis position, `Reverse` subtracts one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Forward,
    Reverse,
}

/// A free-running microsecond timer. Monotonic; wraps only after ~584,000 years.
pub trait Timer {
    fn now_us(&self) -> u64;
}

/// The arm's stepper drivers and home switches.
pub trait ArmHardware: Timer {
    /// Emit one step pulse on `axis` in `dir`.
    fn step(&mut self, axis: Axis, dir: Direction);
    /// Energise (`true`) or release (`false`) every stepper driver. Released motors hold nothing.
    fn set_drivers_enabled(&mut self, enabled: bool);
    /// Whether the axis's home switch is closed (the axis sits at its home position).
    fn home_switch(&self, axis: Axis) -> bool;
}

/// The mobile base's drive: a synchro-drive that turns in place or rolls straight ahead.
pub trait BaseHardware: Timer {
    /// Command the wheel velocities: `rotate_mrad_s` turns the base in place (positive =
    /// counter-clockwise seen from above), `translate_mm_s` drives it along its heading.
    /// The firmware commands one of the two at a time; zero both to stop.
    fn set_velocity(&mut self, rotate_mrad_s: i32, translate_mm_s: i32);
    /// Heading change since power-on, from the steering encoder, in microradians.
    fn heading_urad(&self) -> i64;
    /// Distance rolled since power-on along the heading, from the drive encoder, in micrometres.
    fn odometer_um(&self) -> i64;
}
