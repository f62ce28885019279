//! A surveyed target field for calibrating the simulated cameras, as a surveyor would measure
//! one on a real green: known 3D points in the robot-base frame (markers on the green and on
//! 300 mm posts, 1.5–7 m out, spread across both cameras' views) and the pixel where each
//! camera sees each one, read with a little noise.
//!
//! The CSV is what `arnie calibrate cameras --points` reads: a header
//! `camera,x_mm,y_mm,z_mm,i_px,j_px`, then one row per point and camera that sees it.

use std::fmt::Write as _;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::camera::{PinholeCamera, Side};

/// One surveyed point as one camera sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurveyPoint {
    pub side: Side,
    /// Robot-base frame, mm.
    pub xyz_mm: [f64; 3],
    /// Image column and row, pixels (with the reading noise).
    pub ij_px: (f64, f64),
}

/// The target field's points, robot-base frame, mm: seven markers across each of six ranges
/// from 1.5 to 7 m, fanning out at ±21 % of the range, on the green and on 300 mm posts.
pub fn target_field() -> Vec<[f64; 3]> {
    let mut field = Vec::new();
    for &y in &[1500.0, 2200.0, 3000.0, 4000.0, 5500.0, 7000.0] {
        for k in -3..=3 {
            for &z in &[0.0, 300.0] {
                field.push([f64::from(k) * y * 0.07, y, z]);
            }
        }
    }
    field
}

/// Survey `cameras` ([left, right]): every target-field point each camera sees inside its
/// frame, its pixel read with Gaussian noise of `noise_px` (1 σ), seeded.
pub fn survey(cameras: &[PinholeCamera; 2], noise_px: f64, seed: u64) -> Vec<SurveyPoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6361_6c69_6272_6174);
    let field = target_field();
    let mut out = Vec::new();
    for (cam, side) in cameras.iter().zip([Side::Left, Side::Right]) {
        for &p in &field {
            let Some(ij) = cam.project(p) else { continue };
            if !cam.in_frame(ij) {
                continue;
            }
            out.push(SurveyPoint {
                side,
                xyz_mm: p,
                ij_px: (
                    ij.0 + gauss(&mut rng, noise_px),
                    ij.1 + gauss(&mut rng, noise_px),
                ),
            });
        }
    }
    out
}

/// The survey as `arnie calibrate cameras` reads it.
pub fn survey_csv(points: &[SurveyPoint]) -> String {
    let mut s = String::from("camera,x_mm,y_mm,z_mm,i_px,j_px\n");
    for p in points {
        let side = p.side.name();
        let [x, y, z] = p.xyz_mm;
        let _ = writeln!(
            s,
            "{side},{x:.3},{y:.3},{z:.3},{:.4},{:.4}",
            p.ij_px.0, p.ij_px.1
        );
    }
    s
}

/// One normal draw with standard deviation `sigma` by the Box–Muller transform (two uniform
/// draws; none for `sigma` = 0): the reading noise of surveys and simulated centroids.
pub fn gauss(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    if sigma == 0.0 {
        return 0.0;
    }
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.gen();
    sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::world::{World, WorldConfig};

    #[test]
    fn both_cameras_see_most_of_the_field_and_the_csv_has_a_row_each() {
        let w = World::new(WorldConfig::default()).unwrap();
        let pts = survey(w.cameras(), 0.2, 1);
        for side in [Side::Left, Side::Right] {
            let n = pts.iter().filter(|p| p.side == side).count();
            assert!(n >= 40, "{side:?} camera sees {n} of 84 points");
        }
        let csv = survey_csv(&pts);
        assert_eq!(csv.lines().count(), pts.len() + 1);
        assert!(csv.starts_with("camera,x_mm,y_mm,z_mm,i_px,j_px\nleft,"));
        // Noise-free readings are the projections.
        let exact = survey(w.cameras(), 0.0, 1);
        let p = exact[0];
        let cam = &w.cameras()[0];
        assert_eq!(cam.project(p.xyz_mm), Some(p.ij_px));
    }
}
