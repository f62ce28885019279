//! A calibrated stereo pair and triangulation of one pixel pair into a 3D point: Kak's
//! method (seed eq. 21–27, with the two misprints of eq. 24 and eq. 27 corrected) and linear
//! least squares on all four projection equations, each with its reprojection residual and
//! epipolar error.

use std::fmt;

use nalgebra::{Matrix3, Matrix4x3, Point3, Vector3, Vector4};
use time::OffsetDateTime;

use crate::calibration_file::CalibrationContentsError;
use crate::camera::KakCamera;
use crate::lens::{CalibratedCamera, UndistortError};
use crate::Method;

/// One camera of the pair: the robot's camera side, one definition for host, world and here.
pub use protocol::Side;

/// How to intersect the two rays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TriangulationMethod {
    /// The seed's method (eq. 21–27): the direction of D_L from the left pixel, its length
    /// from the right pixel's I coordinate. Ignores jr.
    Kak,
    /// Linear least squares on the four equations (H − I·a)·(P − C) = 0,
    /// (V − J·a)·(P − C) = 0 of both cameras.
    #[default]
    Lsq,
}

impl TriangulationMethod {
    /// `kak` or `lsq`.
    pub fn as_str(self) -> &'static str {
        match self {
            TriangulationMethod::Kak => "kak",
            TriangulationMethod::Lsq => "lsq",
        }
    }
}

impl fmt::Display for TriangulationMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A triangulated point and how well the pair agreed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangulation {
    /// The point in the world (robot-base) frame, mm.
    pub point_mm: Point3<f64>,
    /// RMS over both cameras of the distance between each observed pixel and the point's
    /// reprojection (distortion included), pixels.
    pub residual_px: f64,
    /// Distance of the right pixel from the epipolar line of the left pixel, in the right
    /// image (ideal pixels). Large for a mismatched pair, whatever the method.
    pub epipolar_px: f64,
}

/// Farthest point a pair may be triangulated at, mm (100 m from the midpoint of the focal
/// centres). With a 6 in baseline a point that far is a disparity of a few pixels; beyond
/// it, or at zero disparity (rays parallel, the point "at" thousands of km), the pair almost
/// surely does not match and a number would only mislead.
pub const MAX_RANGE_MM: f64 = 100_000.0;
/// Largest |i| or |j| accepted as an observed pixel: far outside any sensor, so a pixel
/// beyond it is a typo or garbage rather than a measurement.
pub const MAX_PIXEL: f64 = 100_000.0;

/// Ranges (mm) at which a calibration reports its expected 3D error: the near, middle and
/// far end of a putt as ARNIE plays them.
pub const EXPECTED_ERROR_RANGES_MM: [f64; 3] = [2000.0, 4000.0, 6000.0];

/// Why a pixel pair could not be triangulated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TriangulationError {
    /// A pixel could not be undistorted (non-finite, or outside the lens model's range).
    #[error("{camera} pixel: {source}")]
    Undistort {
        camera: Side,
        source: UndistortError,
    },
    /// The rays are parallel or the equations singular (e.g. a point at infinity).
    #[error("the two rays do not determine a point (parallel rays or singular equations)")]
    Singular,
    /// The solved point is not in front of a camera: the pixels cannot be the same point.
    #[error("triangulated point lies behind the {camera} camera: the pixels do not match")]
    BehindCamera { camera: Side },
    /// A pixel far outside any image.
    #[error("{camera} pixel ({i}, {j}) is outside any image (|i|, |j| at most {max} px)")]
    PixelOutOfRange {
        camera: Side,
        i: f64,
        j: f64,
        max: f64,
    },
    /// The point is farther than a stereo pair can range: zero or near-zero disparity.
    #[error(
        "triangulated point is {distance_mm:.0} mm away, farther than the {max_mm:.0} mm a \
         stereo pair can range (zero disparity, or pixels that do not match)"
    )]
    TooFar { distance_mm: f64, max_mm: f64 },
    /// The point's reprojection is not a number: the pair is degenerate.
    #[error("the pair's reprojection error is not a finite number: the pixels are degenerate")]
    NonFiniteResidual,
}

/// Two calibrated cameras in one world frame, and where they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoRig {
    pub left: CalibratedCamera,
    pub right: CalibratedCamera,
    /// The method both cameras were calibrated with.
    pub method: Method,
    /// When the calibration was made (UTC).
    pub created: OffsetDateTime,
    /// Short identifier of this calibration (creation time and a hash of the cameras), to
    /// quote in putt logs, e.g. `20261213T081500Z-3fa2c1d9`.
    pub id: String,
}

impl StereoRig {
    /// A rig from two cameras calibrated with the same method.
    pub fn new(
        left: CalibratedCamera,
        right: CalibratedCamera,
        created: OffsetDateTime,
    ) -> Result<Self, CalibrationContentsError> {
        if left.method != right.method {
            return Err(CalibrationContentsError::MixedMethods {
                left: left.method,
                right: right.method,
            });
        }
        let created = created.to_offset(time::UtcOffset::UTC);
        let id = rig_id(&left, &right, created);
        Ok(Self {
            left,
            right,
            method: left.method,
            created,
            id,
        })
    }

    /// The camera on one side.
    pub fn camera(&self, side: Side) -> &CalibratedCamera {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    /// Triangulate one observed pixel pair (as the cameras delivered them; distortion is
    /// removed first).
    pub fn triangulate(
        &self,
        left_px: (f64, f64),
        right_px: (f64, f64),
        method: TriangulationMethod,
    ) -> Result<Triangulation, TriangulationError> {
        for (camera, (i, j)) in [(Side::Left, left_px), (Side::Right, right_px)] {
            // Non-finite pixels are the undistortion's to refuse, below.
            let out = |x: f64| x.is_finite() && x.abs() > MAX_PIXEL;
            if out(i) || out(j) {
                return Err(TriangulationError::PixelOutOfRange {
                    camera,
                    i,
                    j,
                    max: MAX_PIXEL,
                });
            }
        }
        let il =
            self.left
                .undistort_pixel(left_px)
                .map_err(|source| TriangulationError::Undistort {
                    camera: Side::Left,
                    source,
                })?;
        let ir = self.right.undistort_pixel(right_px).map_err(|source| {
            TriangulationError::Undistort {
                camera: Side::Right,
                source,
            }
        })?;
        let (l, r) = (&self.left.model, &self.right.model);
        let point = match method {
            TriangulationMethod::Kak => kak(l, r, il, ir)?,
            TriangulationMethod::Lsq => least_squares(l, r, il, ir)?,
        };
        if !point.iter().all(|c| c.is_finite()) {
            return Err(TriangulationError::Singular);
        }
        let distance_mm = (point.coords - (l.c + r.c) / 2.0).norm();
        if distance_mm > MAX_RANGE_MM {
            return Err(TriangulationError::TooFar {
                distance_mm,
                max_mm: MAX_RANGE_MM,
            });
        }
        let pl = self
            .left
            .project(&point)
            .ok_or(TriangulationError::BehindCamera { camera: Side::Left })?;
        let pr = self
            .right
            .project(&point)
            .ok_or(TriangulationError::BehindCamera {
                camera: Side::Right,
            })?;
        let el2 = (pl.0 - left_px.0).powi(2) + (pl.1 - left_px.1).powi(2);
        let er2 = (pr.0 - right_px.0).powi(2) + (pr.1 - right_px.1).powi(2);
        let residual_px = ((el2 + er2) / 2.0).sqrt();
        if !residual_px.is_finite() {
            return Err(TriangulationError::NonFiniteResidual);
        }
        Ok(Triangulation {
            point_mm: point,
            residual_px,
            epipolar_px: epipolar_distance(l, r, il, ir).unwrap_or(f64::NAN),
        })
    }
}

impl StereoRig {
    /// Expected RMS 3D error (mm) of a point `range_mm` straight ahead of the pair (from the
    /// midpoint of the focal centres along the mean optic axis), when each camera's pixels
    /// are off by its held-out reprojection error: that error, split equally over I and J,
    /// propagated through the triangulation to first order (central differences of
    /// [`StereoRig::triangulate`]). `None` if a camera has no held-out error, or the point
    /// is not in front of both cameras.
    pub fn expected_error_mm(&self, range_mm: f64) -> Option<f64> {
        let sigma = [self.left.held_out_px?, self.right.held_out_px?];
        self.propagated_error_mm(range_mm, sigma.map(|s| s / 2f64.sqrt()))
    }

    /// RMS 3D error (mm) at `range_mm` straight ahead for independent pixel errors of
    /// standard deviation `sigma_px[side]` on each coordinate of each camera.
    pub fn propagated_error_mm(&self, range_mm: f64, sigma_px: [f64; 2]) -> Option<f64> {
        if !(range_mm > 0.0 && sigma_px.iter().all(|s| s.is_finite() && *s >= 0.0)) {
            return None;
        }
        let (l, r) = (&self.left.model, &self.right.model);
        let ahead = (l.a + r.a).try_normalize(1e-12)?;
        let target = Point3::from((l.c + r.c) / 2.0 + ahead * range_mm);
        let pixels = [self.left.project(&target)?, self.right.project(&target)?];
        // Step small against any pixel error, large against rounding at 100 m.
        const STEP_PX: f64 = 0.01;
        let mut variance = 0.0;
        for (side, sigma) in sigma_px.iter().enumerate() {
            for coordinate in 0..2 {
                let moved = |by: f64| {
                    let mut p = pixels;
                    if coordinate == 0 {
                        p[side].0 += by;
                    } else {
                        p[side].1 += by;
                    }
                    self.triangulate(p[0], p[1], TriangulationMethod::Lsq)
                        .ok()
                        .map(|t| t.point_mm)
                };
                let derivative = (moved(STEP_PX)? - moved(-STEP_PX)?) / (2.0 * STEP_PX);
                variance += derivative.norm_squared() * sigma * sigma;
            }
        }
        Some(variance.sqrt())
    }
}

/// seed eq. 21–27, on ideal pixels.
fn kak(
    l: &KakCamera,
    r: &KakCamera,
    (il, jl): (f64, f64),
    (ir, _jr): (f64, f64),
) -> Result<Point3<f64>, TriangulationError> {
    // seed eq. 24, with DL·aL = 1 (eq. 22). The printed middle row reads
    // DL_x·VL_x + DL_y·VL_y + DL_z·aL_z = jl; it is DL·VL = jl (eq. 23).
    let m = Matrix3::from_rows(&[l.a.transpose(), l.v.transpose(), l.h.transpose()]);
    let dl = m
        .lu()
        .solve(&Vector3::new(1.0, jl, il))
        .ok_or(TriangulationError::Singular)?;
    // seed eq. 27. Substituting eq. 26 into eq. 25, ir·(k·DL·aR + (CL − CR)·aR) =
    // k·DL·HR + (CL − CR)·HR, gives k = {ir (CR − CL)·aR − (CR − CL)·HR} / (ir DL·aR − DL·HR).
    // The printed denominator (DL·HR − ir DL·aR) has the opposite sign, which would put
    // every point behind the left camera.
    let base = r.c - l.c;
    let denominator = ir * dl.dot(&r.a) - dl.dot(&r.h);
    let numerator = ir * base.dot(&r.a) - base.dot(&r.h);
    if !(denominator.abs() > 1e-12 * dl.norm() * r.h.norm()) {
        return Err(TriangulationError::Singular);
    }
    let k = numerator / denominator;
    // seed eq. 26: P = CL + k·DL
    Ok(Point3::from(l.c + dl * k))
}

/// Linear least squares on all four projection equations.
fn least_squares(
    l: &KakCamera,
    r: &KakCamera,
    (il, jl): (f64, f64),
    (ir, jr): (f64, f64),
) -> Result<Point3<f64>, TriangulationError> {
    // Solve for Q = P − O with O midway between the focal centres, so the right-hand side
    // stays small next to the matrix and the solve keeps its precision.
    let origin = (l.c + r.c) / 2.0;
    let rows = [
        (l.h - l.a * il, l.c),
        (l.v - l.a * jl, l.c),
        (r.h - r.a * ir, r.c),
        (r.v - r.a * jr, r.c),
    ];
    let mut a = Matrix4x3::<f64>::zeros();
    let mut b = Vector4::<f64>::zeros();
    for (k, (n, c)) in rows.iter().enumerate() {
        // Unit rows: each equation then measures a distance in mm off its plane.
        let len = n.norm();
        if !(len > 0.0) {
            return Err(TriangulationError::Singular);
        }
        let n = n / len;
        a.set_row(k, &n.transpose());
        b[k] = n.dot(&(c - origin));
    }
    // The normal equations AᵀA·Q = Aᵀb first: on a well-conditioned system (two cameras
    // seeing a point from well apart, every triangulation of a roll) they lose nothing that
    // matters and cost a fraction of the QR. Their matrix squares A's condition number, so
    // they are taken only where ‖AᵀA‖_F·‖(AᵀA)⁻¹‖_F < 10⁸ (A's condition below about 10⁴, a
    // relative error near 10⁻⁸ at most); any other system goes to the QR below.
    if let Some(q) = normal_equations(&a, &b) {
        return Ok(Point3::from(origin + q));
    }
    // Householder QR: A = QR, the least-squares Q = R⁻¹·(Qᵀb)[0..3]. A and R have the same
    // singular values, and ‖R‖_F·‖R⁻¹‖_F lies between the 2-norm condition number and three
    // times it, so refusing it above 10¹² refuses every system whose smallest singular value
    // is below 10⁻¹² of its largest.
    let qr = a.qr();
    let r = qr.r();
    let Some(r_inv) = r.try_inverse() else {
        return Err(TriangulationError::Singular);
    };
    if !(r.norm() * r_inv.norm() < 1e12) {
        return Err(TriangulationError::Singular);
    }
    let mut qtb = b;
    qr.q_tr_mul(&mut qtb);
    let q = r
        .solve_upper_triangular(&Vector3::new(qtb[0], qtb[1], qtb[2]))
        .ok_or(TriangulationError::Singular)?;
    Ok(Point3::from(origin + q))
}

/// The least-squares solution of A·q = b by the normal equations, if AᵀA is well
/// conditioned (see [`least_squares`]).
fn normal_equations(a: &Matrix4x3<f64>, b: &Vector4<f64>) -> Option<Vector3<f64>> {
    let m = a.transpose() * a;
    let rhs = a.transpose() * b;
    // nalgebra inverts a 3 × 3 by cofactors.
    let inv = m.try_inverse()?;
    if !(m.norm() * inv.norm() < 1e8) {
        return None;
    }
    Some(inv * rhs)
}

/// Distance of the right ideal pixel from the epipolar line of the left one, right-image
/// pixels. Works with the epipole at infinity (parallel cameras): the line is spanned by
/// the images of the left focal centre and of the left ray's point at infinity.
fn epipolar_distance(l: &KakCamera, r: &KakCamera, il: (f64, f64), ir: (f64, f64)) -> Option<f64> {
    let dir = l.ray_direction(il)?;
    let pr = r.to_projection_matrix();
    let epipole = pr * l.c.push(1.0);
    let vanishing = pr * dir.push(0.0);
    let line = epipole.cross(&vanishing);
    // A line through image points: its coefficients are nowhere near overflow.
    let norm = (line.x * line.x + line.y * line.y).sqrt();
    if !(norm > 0.0) {
        return None;
    }
    Some((line.dot(&Vector3::new(ir.0, ir.1, 1.0)) / norm).abs())
}

/// `YYYYMMDDTHHMMSSZ-xxxxxxxx`: the creation time, then 32 bits of an FNV-1a hash over
/// every camera parameter and the exact creation instant.
fn rig_id(left: &CalibratedCamera, right: &CalibratedCamera, created: OffsetDateTime) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            hash ^= u64::from(*b);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for cam in [left, right] {
        let m = &cam.model;
        for v in [m.c, m.a, m.h, m.v] {
            for x in v.iter() {
                eat(&x.to_bits().to_le_bytes());
            }
        }
        for x in cam.distortion.as_array() {
            eat(&x.to_bits().to_le_bytes());
        }
        eat(&cam.rms_px.to_bits().to_le_bytes());
    }
    eat(&created.unix_timestamp_nanos().to_le_bytes());
    let folded = (hash >> 32) ^ (hash & 0xffff_ffff);
    format!(
        "{:04}{:02}{:02}T{:02}{:02}{:02}Z-{:08x}",
        created.year(),
        u8::from(created.month()),
        created.day(),
        created.hour(),
        created.minute(),
        created.second(),
        folded
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn qr_solution(a: &Matrix4x3<f64>, b: &Vector4<f64>) -> Vector3<f64> {
        let qr = a.qr();
        let mut qtb = *b;
        qr.q_tr_mul(&mut qtb);
        qr.r()
            .solve_upper_triangular(&Vector3::new(qtb[0], qtb[1], qtb[2]))
            .unwrap_or_else(Vector3::zeros)
    }

    #[test]
    fn the_normal_equations_agree_with_the_qr_where_they_are_taken() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut taken = 0;
        for _ in 0..1_000 {
            let mut a = Matrix4x3::<f64>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
            for k in 0..4 {
                let n = a.row(k).norm();
                a.set_row(k, &(a.row(k) / n));
            }
            let b = Vector4::from_fn(|_, _| rng.gen_range(-3_000.0..3_000.0));
            let reference = qr_solution(&a, &b);
            if let Some(q) = normal_equations(&a, &b) {
                let scale = reference.norm().max(1.0);
                assert!((q - reference).norm() < 1e-7 * scale, "{q} vs {reference}");
                taken += 1;
            }
        }
        // Random planes are nearly all well conditioned.
        assert!(taken > 900, "{taken} of 1000 by the normal equations");
    }

    #[test]
    fn nearly_parallel_planes_go_to_the_qr() {
        // Four planes through almost the same line: A is rank 2 to within 1e-6.
        let mut a = Matrix4x3::<f64>::zeros();
        for (k, e) in [0.0, 1e-6, -1e-6, 2e-6].into_iter().enumerate() {
            let n = Vector3::new(1.0, e, 0.0).normalize();
            let m = Vector3::new(0.0, e, 1.0).normalize();
            a.set_row(k, &(if k % 2 == 0 { n } else { m }).transpose());
        }
        assert_eq!(
            normal_equations(&a, &Vector4::new(1.0, 2.0, 3.0, 4.0)),
            None
        );
    }
}
