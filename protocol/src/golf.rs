//! Facts of the game and of the robot that the host and the simulated world both use: one
//! definition each, so the finder, the tracker, the plots and the world never disagree.

/// Millimetres per inch (exact, by the 1959 international yard and pound agreement).
pub const MM_PER_IN: f64 = 25.4;

/// The cup's diameter, mm: 4.25 in (107.95 mm) by the Rules of Golf, Definitions "Hole",
/// rounded to the 108 mm that the seed paper's lab cup and the simulator use.
pub const CUP_DIAMETER_MM: f64 = 108.0;

/// The cup's radius, mm (half of [`CUP_DIAMETER_MM`]).
pub const CUP_RADIUS_MM: f64 = CUP_DIAMETER_MM / 2.0;

/// Which of the robot's two cameras (they sit 6 in apart, left and right of the arm).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// Both cameras, left first (the order of every per-camera array).
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The name used in files and on the command line: `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// The index of this camera in a per-camera array: left 0, right 1.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }

    /// The other camera.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
}

impl core::fmt::Display for Side {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_names_and_indices_agree_with_both() {
        for (i, s) in Side::BOTH.into_iter().enumerate() {
            assert_eq!(s.index(), i);
            assert_eq!(s.other().other(), s);
            assert_ne!(s.other(), s);
        }
        assert_eq!(Side::Left.name(), "left");
        assert_eq!(Side::Right.name(), "right");
    }

    #[test]
    fn cup_radius_is_half_the_diameter() {
        assert_eq!(CUP_RADIUS_MM * 2.0, CUP_DIAMETER_MM);
    }
}
