//! Calibration correspondences, the checks that refuse degenerate sets of them, and the
//! Hartley normalisation both linear solvers work in.

use nalgebra::{Matrix3, Matrix4, Point3, SymmetricEigen};

use crate::{CalibrationError, Method};

/// One known point: where it is in the world and where the camera saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correspondence {
    /// The point in the world (robot-base) frame, mm.
    pub world_mm: Point3<f64>,
    /// Its observed pixel (I column, J row), as the camera delivered it (distortion and all).
    pub pixel: (f64, f64),
}

impl Correspondence {
    /// A correspondence from world coordinates in mm and a pixel.
    pub fn new(x_mm: f64, y_mm: f64, z_mm: f64, i_px: f64, j_px: f64) -> Self {
        Self {
            world_mm: Point3::new(x_mm, y_mm, z_mm),
            pixel: (i_px, j_px),
        }
    }
}

/// Two world points closer than this (mm) are the same point measured twice.
pub const DUPLICATE_TOLERANCE_MM: f64 = 1e-6;

/// The points' spread perpendicular to their best line (collinear) or plane (coplanar),
/// as a fraction of their largest spread, below which calibration is refused. Points that
/// close to a plane leave the camera's depth axis undetermined up to noise.
pub const FLATNESS_RATIO: f64 = 1e-3;

/// Refuse inputs from which no camera can be calibrated. Checked in this order: non-finite
/// numbers, too few points for `method`, duplicated world points, collinear, coplanar.
pub fn check_correspondences(
    points: &[Correspondence],
    method: Method,
) -> Result<(), CalibrationError> {
    if let Some(index) = points.iter().position(|p| {
        !(p.world_mm.iter().all(|c| c.is_finite())
            && p.pixel.0.is_finite()
            && p.pixel.1.is_finite())
    }) {
        return Err(CalibrationError::NonFinite { index });
    }
    let needed = method.min_points();
    if points.len() < needed {
        return Err(CalibrationError::TooFewPoints {
            got: points.len(),
            needed,
            method,
        });
    }
    for (second, q) in points.iter().enumerate() {
        if let Some(first) = points[..second]
            .iter()
            .position(|p| (p.world_mm - q.world_mm).norm() < DUPLICATE_TOLERANCE_MM)
        {
            return Err(CalibrationError::DuplicatePoint { first, second });
        }
    }
    // Spreads along the principal axes: square roots of the scatter matrix's eigenvalues.
    let n = points.len() as f64;
    let centroid = points
        .iter()
        .map(|p| p.world_mm.coords)
        .sum::<nalgebra::Vector3<f64>>()
        / n;
    let scatter: Matrix3<f64> = points
        .iter()
        .map(|p| {
            let d = p.world_mm.coords - centroid;
            d * d.transpose()
        })
        .sum::<Matrix3<f64>>()
        / n;
    let mut spread: Vec<f64> = SymmetricEigen::new(scatter)
        .eigenvalues
        .iter()
        .map(|e| e.max(0.0).sqrt())
        .collect();
    spread.sort_by(|a, b| b.total_cmp(a));
    if spread[1] <= FLATNESS_RATIO * spread[0] {
        return Err(CalibrationError::Collinear);
    }
    if spread[2] <= FLATNESS_RATIO * spread[0] {
        return Err(CalibrationError::Coplanar);
    }
    Ok(())
}

/// Similarity transforms that centre the points and pixels on the origin and scale them to
/// mean distance √3 (world) and √2 (image), after Hartley. Linear solvers are run on the
/// normalised data, then mapped back with `P = image⁻¹ · P' · world`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Normalisation {
    pub world: Matrix4<f64>,
    pub image: Matrix3<f64>,
    pub image_inverse: Matrix3<f64>,
}

/// A normalised correspondence: world point and pixel after the similarity transforms.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NormalisedPoint {
    pub p: nalgebra::Vector3<f64>,
    pub i: f64,
    pub j: f64,
}

impl Normalisation {
    pub(crate) fn new(points: &[Correspondence]) -> Self {
        let n = points.len() as f64;
        let cw = points
            .iter()
            .map(|p| p.world_mm.coords)
            .sum::<nalgebra::Vector3<f64>>()
            / n;
        let mean_w = points
            .iter()
            .map(|p| (p.world_mm.coords - cw).norm())
            .sum::<f64>()
            / n;
        let sw = 3f64.sqrt() / mean_w;
        let ci = points.iter().map(|p| p.pixel.0).sum::<f64>() / n;
        let cj = points.iter().map(|p| p.pixel.1).sum::<f64>() / n;
        let mean_i = points
            .iter()
            .map(|p| (p.pixel.0 - ci).hypot(p.pixel.1 - cj))
            .sum::<f64>()
            / n;
        // Pixels that all coincide carry no information; keep the scale finite so the
        // solvers report the singular system instead of dividing by zero here.
        let si = if mean_i > 0.0 {
            2f64.sqrt() / mean_i
        } else {
            1.0
        };
        let world = Matrix4::new(
            sw,
            0.0,
            0.0,
            -sw * cw.x,
            0.0,
            sw,
            0.0,
            -sw * cw.y,
            0.0,
            0.0,
            sw,
            -sw * cw.z,
            0.0,
            0.0,
            0.0,
            1.0,
        );
        let image = Matrix3::new(si, 0.0, -si * ci, 0.0, si, -si * cj, 0.0, 0.0, 1.0);
        let image_inverse = Matrix3::new(1.0 / si, 0.0, ci, 0.0, 1.0 / si, cj, 0.0, 0.0, 1.0);
        Self {
            world,
            image,
            image_inverse,
        }
    }

    pub(crate) fn apply(&self, points: &[Correspondence]) -> Vec<NormalisedPoint> {
        points
            .iter()
            .map(|c| {
                let p = self.world * c.world_mm.to_homogeneous();
                let q = self.image * nalgebra::Vector3::new(c.pixel.0, c.pixel.1, 1.0);
                NormalisedPoint {
                    p: p.xyz(),
                    i: q.x,
                    j: q.y,
                }
            })
            .collect()
    }

    /// Map a projection matrix found for normalised data back to world/pixel units.
    pub(crate) fn denormalise(&self, p: &nalgebra::Matrix3x4<f64>) -> nalgebra::Matrix3x4<f64> {
        self.image_inverse * p * self.world
    }
}
