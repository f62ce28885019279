//! The cup: a 108 mm hole, 101.6 mm deep, and whether a ball that reaches it drops.
//!
//! Capture follows the fall criterion of Holmes ("The dynamics of golf ball capture by the
//! hole", 1991) as used by Penner ("The physics of putting", 2002): once its centre is over the
//! hole the ball is in free fall, and it is captured if it has dropped by at least its own radius
//! by the time its centre reaches the far rim, so that it strikes the cup wall below its equator
//! instead of riding over the lip. Crossing a chord of length L = 2√(R² − b²) (b the offset of
//! the ball's line from the cup centre) at speed v takes L/v, so the capture speed is
//!
//! ```text
//!   v_c(b) = 2 √(R² − b²) · √(g / (2 r))
//! ```
//!
//! which is 1.64 m/s dead centre for R = 54 mm, r = 21.3 mm, and falls to zero at the rim. A
//! faster ball lips out or rolls over: it leaves at the far end of its chord having lost the
//! kinetic energy of the fall it could not complete (v_out² = v² − v_c²), deflected away from
//! the centre by the far lip.

use super::green::G_MM_S2;

/// The hole's size. The rules fix both: 4.25 in wide, at least 4 in deep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CupConfig {
    pub radius_mm: f64,
    pub depth_mm: f64,
}

impl Default for CupConfig {
    fn default() -> Self {
        CupConfig {
            radius_mm: protocol::golf::CUP_RADIUS_MM,
            depth_mm: 101.6,
        }
    }
}

/// Largest speed at which a ball whose line passes `offset_mm` from the cup centre is captured.
pub fn capture_speed_mm_s(offset_mm: f64, hole_radius_mm: f64, ball_radius_mm: f64) -> f64 {
    let b = offset_mm.abs();
    if b >= hole_radius_mm || ball_radius_mm <= 0.0 {
        return 0.0;
    }
    let chord = 2.0 * (hole_radius_mm * hole_radius_mm - b * b).sqrt();
    chord * (G_MM_S2 / (2.0 * ball_radius_mm)).sqrt()
}

/// What happens to a ball whose centre has just crossed the rim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CupEntry {
    /// It drops.
    Captured,
    /// It rides over the far lip and carries on from `exit_mm` with `velocity_mm_s`.
    LipOut {
        exit_mm: [f64; 2],
        velocity_mm_s: [f64; 2],
    },
}

/// Decide the fate of a ball entering the hole at `entry_mm` (on the rim) with `velocity_mm_s`.
pub fn resolve_entry(
    cup_mm: [f64; 2],
    cup: &CupConfig,
    ball_radius_mm: f64,
    entry_mm: [f64; 2],
    velocity_mm_s: [f64; 2],
) -> CupEntry {
    let v = velocity_mm_s[0].hypot(velocity_mm_s[1]);
    if v <= 0.0 {
        return CupEntry::Captured;
    }
    let d = [velocity_mm_s[0] / v, velocity_mm_s[1] / v];
    // Signed offset of the ball's line from the centre (positive: centre on the line's left).
    let rel = [cup_mm[0] - entry_mm[0], cup_mm[1] - entry_mm[1]];
    let along = rel[0] * d[0] + rel[1] * d[1];
    let offset = d[0] * rel[1] - d[1] * rel[0];
    let vc = capture_speed_mm_s(offset, cup.radius_mm, ball_radius_mm);
    if v < vc {
        return CupEntry::Captured;
    }
    // Far end of the chord: the entry point mirrored through the foot of the perpendicular.
    let chord = (2.0 * along).max(0.0);
    let exit = [entry_mm[0] + d[0] * chord, entry_mm[1] + d[1] * chord];
    let v_out = (v * v - vc * vc).max(0.0).sqrt();
    // The far lip's normal makes asin(b/R) with the line; a ball that only just failed to drop
    // is turned by most of that, a fast one skims over nearly straight.
    let phi = (offset / cup.radius_mm).clamp(-1.0, 1.0).asin();
    let turn = -phi * (vc / v);
    let (s, c) = turn.sin_cos();
    let nd = [d[0] * c - d[1] * s, d[0] * s + d[1] * c];
    CupEntry::LipOut {
        exit_mm: exit,
        velocity_mm_s: [nd[0] * v_out, nd[1] * v_out],
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::field_reassign_with_default)]
mod tests {
    use super::*;
    use protocol::golf::CUP_RADIUS_MM;

    #[test]
    fn dead_centre_capture_speed_is_about_1_63_m_s() {
        let v = capture_speed_mm_s(0.0, CUP_RADIUS_MM, 42.67 / 2.0);
        assert!((v - 1_635.0).abs() < 15.0, "{v}");
        assert!(capture_speed_mm_s(30.0, CUP_RADIUS_MM, 21.335) < v);
        assert_eq!(
            capture_speed_mm_s(CUP_RADIUS_MM, CUP_RADIUS_MM, 21.335),
            0.0
        );
    }

    #[test]
    fn lip_out_turns_away_from_the_centre_and_slows() {
        let cup = CupConfig::default();
        // Line passes 30 mm to the right of the centre (centre on the left of a +Y line).
        let entry = [30.0, -(CUP_RADIUS_MM * CUP_RADIUS_MM - 900.0).sqrt()];
        match resolve_entry([0.0, 0.0], &cup, 21.335, entry, [0.0, 2_000.0]) {
            CupEntry::LipOut {
                exit_mm,
                velocity_mm_s,
            } => {
                assert!((exit_mm[1] + entry[1]).abs() < 1e-9);
                assert!(velocity_mm_s[0] > 0.0, "turned right, away from the centre");
                assert!(velocity_mm_s[0].hypot(velocity_mm_s[1]) < 2_000.0);
            }
            CupEntry::Captured => panic!("2 m/s at 30 mm off centre must lip out"),
        }
    }
}
