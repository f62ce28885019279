//! Kak's pinhole camera (seed §4): focal centre C, unit optic axis a, and the pixel-scaled
//! image axes H and V, with its conversions to a 3×4 projection matrix and to the modern
//! intrinsics/extrinsics (K, R, t) form.
//!
//! Image coordinates follow the frame buffer: I counts columns left→right, J counts rows
//! top→bottom, both in pixels from the upper-left corner. The camera frame that goes with it
//! is right-handed: x along increasing I, y along increasing J (down in the image), z = a.

use nalgebra::{Matrix3, Matrix3x4, Point3, Rotation3, Vector3};

/// Why a set of numbers is not a usable camera.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CameraModelError {
    /// A parameter is NaN or infinite.
    #[error("camera parameter is not a finite number")]
    NonFinite,
    /// The left 3×3 block of the projection matrix (rows H, V, a) is singular, so the
    /// focal centre is undefined.
    #[error("projection matrix is singular: H, V and a are linearly dependent")]
    SingularProjection,
    /// The optic axis a is not of unit length.
    #[error("optic axis a is not a unit vector (|a| = {0})")]
    OpticAxisNotUnit(f64),
    /// The image axes and the optic axis form a mirrored (left-handed) frame.
    #[error("image axes form a mirrored frame (det[H; V; a] < 0)")]
    MirroredFrame,
    /// A focal length or pixel pitch is zero, negative or not finite.
    #[error("focal length and pixel sizes must be positive")]
    NonPositiveScale,
}

/// Intrinsic parameters: the upper-triangular K of P = K [R | t], in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length along I, in pixels (f / pixel width).
    pub fx_px: f64,
    /// Focal length along J, in pixels (f / pixel height).
    pub fy_px: f64,
    /// Skew between the I and J axes, in pixels (zero for a square-grid sensor).
    pub skew_px: f64,
    /// Principal point column I0, in pixels.
    pub cx_px: f64,
    /// Principal point row J0, in pixels.
    pub cy_px: f64,
}

impl Intrinsics {
    /// Intrinsics from the lens and sensor, with the principal point at the image centre
    /// (seed eq. 3: Δs = sensor width / columns, I0 = columns / 2).
    pub fn from_sensor(
        focal_mm: f64,
        sensor_width_mm: f64,
        sensor_height_mm: f64,
        width_px: u32,
        height_px: u32,
    ) -> Result<Self, CameraModelError> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if !(ok(focal_mm) && ok(sensor_width_mm) && ok(sensor_height_mm))
            || width_px == 0
            || height_px == 0
        {
            return Err(CameraModelError::NonPositiveScale);
        }
        let pitch_s_mm = sensor_width_mm / f64::from(width_px);
        let pitch_t_mm = sensor_height_mm / f64::from(height_px);
        Ok(Self {
            fx_px: focal_mm / pitch_s_mm,
            fy_px: focal_mm / pitch_t_mm,
            skew_px: 0.0,
            cx_px: f64::from(width_px) / 2.0,
            cy_px: f64::from(height_px) / 2.0,
        })
    }

    /// The seed's hardware (§3–4): 12.5 mm lens, 8.8 × 6.6 mm sensor, 640 × 480 pixels,
    /// I0 = 320, J0 = 240.
    pub fn paper_hardware() -> Self {
        Self {
            fx_px: 12.5 / (8.8 / 640.0),
            fy_px: 12.5 / (6.6 / 480.0),
            skew_px: 0.0,
            cx_px: 320.0,
            cy_px: 240.0,
        }
    }

    /// The 3×3 matrix K.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.fx_px,
            self.skew_px,
            self.cx_px,
            0.0,
            self.fy_px,
            self.cy_px,
            0.0,
            0.0,
            1.0,
        )
    }

    /// Ideal pixel → normalised image coordinates (x, y) = (X_c/Z_c, Y_c/Z_c); K⁻¹ applied.
    pub fn normalise(&self, pixel: (f64, f64)) -> (f64, f64) {
        let y = (pixel.1 - self.cy_px) / self.fy_px;
        let x = (pixel.0 - self.cx_px - self.skew_px * y) / self.fx_px;
        (x, y)
    }

    /// Normalised image coordinates → ideal pixel; K applied.
    pub fn denormalise(&self, xy: (f64, f64)) -> (f64, f64) {
        (
            self.fx_px * xy.0 + self.skew_px * xy.1 + self.cx_px,
            self.fy_px * xy.1 + self.cy_px,
        )
    }
}

/// Extrinsic parameters: a world point X maps to camera coordinates R·X + t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extrinsics {
    /// World → camera rotation. Its third row is the optic axis a.
    pub rotation: Rotation3<f64>,
    /// World → camera translation, in mm (t = −R·C).
    pub translation_mm: Vector3<f64>,
}

/// Kak's camera (seed eq. 6–7): a point P projects to I = (D·H)/(D·a), J = (D·V)/(D·a)
/// with D = P − C.
///
/// `h` and `v` are the seed's capital H = (f/Δs)·ĥ + I0·a and V = (f/Δt)·v̂ + J0·a, in pixels
/// per unit of depth, not the unit image axes ĥ, v̂. A general 3×4 projection matrix (any
/// skew) is exactly such a camera, which is why the calibration solvers produce one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KakCamera {
    /// Focal centre C in the world frame, mm.
    pub c: Vector3<f64>,
    /// Unit optic axis a, pointing from the focal centre into the scene.
    pub a: Vector3<f64>,
    /// The seed's H (pixels): row of the projection matrix that gives I.
    pub h: Vector3<f64>,
    /// The seed's V (pixels): row of the projection matrix that gives J.
    pub v: Vector3<f64>,
}

/// How far |a| may be from 1 before a camera is refused.
const UNIT_TOLERANCE: f64 = 1e-6;

impl KakCamera {
    /// A camera from its four vectors, checked with [`KakCamera::validate`].
    pub fn new(
        c: Vector3<f64>,
        a: Vector3<f64>,
        h: Vector3<f64>,
        v: Vector3<f64>,
    ) -> Result<Self, CameraModelError> {
        let cam = Self { c, a, h, v };
        cam.validate()?;
        Ok(cam)
    }

    /// Check that every number is finite, |a| = 1, and H, V, a form a right-handed,
    /// non-singular frame.
    pub fn validate(&self) -> Result<(), CameraModelError> {
        let all = [self.c, self.a, self.h, self.v];
        if all.iter().any(|x| x.iter().any(|e| !e.is_finite())) {
            return Err(CameraModelError::NonFinite);
        }
        let n = self.a.norm();
        if (n - 1.0).abs() > UNIT_TOLERANCE {
            return Err(CameraModelError::OpticAxisNotUnit(n));
        }
        let det = self.left_block().determinant();
        let scale = self.h.norm() * self.v.norm();
        if !(det.abs() > 1e-12 * scale) {
            return Err(CameraModelError::SingularProjection);
        }
        if det < 0.0 {
            return Err(CameraModelError::MirroredFrame);
        }
        Ok(())
    }

    /// A camera at `centre_mm` looking at `target_mm`, with `up` (world) appearing upwards
    /// in the image. Useful to describe a mounted camera by where it points.
    pub fn look_at(
        centre_mm: &Point3<f64>,
        target_mm: &Point3<f64>,
        up: &Vector3<f64>,
        intrinsics: &Intrinsics,
    ) -> Result<Self, CameraModelError> {
        let a = (target_mm - centre_mm)
            .try_normalize(1e-12)
            .ok_or(CameraModelError::SingularProjection)?;
        // x (image right) = a × up; y (image down) = a × x; then x × y = a (right-handed).
        let right = a
            .cross(up)
            .try_normalize(1e-12)
            .ok_or(CameraModelError::SingularProjection)?;
        let down = a.cross(&right);
        let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
            right.transpose(),
            down.transpose(),
            a.transpose(),
        ]));
        let extrinsics = Extrinsics {
            rotation,
            translation_mm: -(rotation * centre_mm.coords),
        };
        Self::from_intrinsics_extrinsics(intrinsics, &extrinsics)
    }

    /// Build from K, R, t (seed eq. 7 in matrix form: [H; V; a] = K·R).
    pub fn from_intrinsics_extrinsics(
        k: &Intrinsics,
        e: &Extrinsics,
    ) -> Result<Self, CameraModelError> {
        let r = e.rotation.matrix();
        let r1: Vector3<f64> = r.row(0).transpose();
        let r2: Vector3<f64> = r.row(1).transpose();
        let r3: Vector3<f64> = r.row(2).transpose();
        let c = -(e.rotation.inverse() * e.translation_mm);
        Self::new(
            c,
            r3,
            r1 * k.fx_px + r2 * k.skew_px + r3 * k.cx_px,
            r2 * k.fy_px + r3 * k.cy_px,
        )
    }

    /// Split into K, R, t by Gram–Schmidt on the rows a, V, H (an RQ decomposition).
    pub fn intrinsics_extrinsics(&self) -> Result<(Intrinsics, Extrinsics), CameraModelError> {
        self.validate()?;
        let (k, r1, r2) = self.decompose();
        let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
            r1.transpose(),
            r2.transpose(),
            self.a.transpose(),
        ]));
        let translation_mm = -(rotation * self.c);
        Ok((
            k,
            Extrinsics {
                rotation,
                translation_mm,
            },
        ))
    }

    /// Intrinsics alone (see [`KakCamera::intrinsics_extrinsics`]).
    pub fn intrinsics(&self) -> Result<Intrinsics, CameraModelError> {
        self.validate()?;
        Ok(self.decompose().0)
    }

    /// RQ decomposition without validation: V = fy·r2 + cy·a, H = fx·r1 + s·r2 + cx·a.
    fn decompose(&self) -> (Intrinsics, Vector3<f64>, Vector3<f64>) {
        let a = self.a;
        let cy = self.v.dot(&a);
        let v_perp = self.v - a * cy;
        let fy = v_perp.norm();
        let r2 = v_perp / fy;
        let cx = self.h.dot(&a);
        let skew = self.h.dot(&r2);
        let h_perp = self.h - a * cx - r2 * skew;
        let fx = h_perp.norm();
        let r1 = h_perp / fx;
        (
            Intrinsics {
                fx_px: fx,
                fy_px: fy,
                skew_px: skew,
                cx_px: cx,
                cy_px: cy,
            },
            r1,
            r2,
        )
    }

    /// The 3×4 projection matrix [Hᵀ, −H·C; Vᵀ, −V·C; aᵀ, −a·C].
    pub fn to_projection_matrix(&self) -> Matrix3x4<f64> {
        Matrix3x4::new(
            self.h.x,
            self.h.y,
            self.h.z,
            -self.h.dot(&self.c),
            self.v.x,
            self.v.y,
            self.v.z,
            -self.v.dot(&self.c),
            self.a.x,
            self.a.y,
            self.a.z,
            -self.a.dot(&self.c),
        )
    }

    /// From any projection matrix of a right-handed camera. P is defined up to scale; it is
    /// scaled so its third row has |a| = 1 and signed so det[H; V; a] > 0, which puts points
    /// in front of the camera at positive depth D·a.
    pub fn from_projection_matrix(p: &Matrix3x4<f64>) -> Result<Self, CameraModelError> {
        if p.iter().any(|e| !e.is_finite()) {
            return Err(CameraModelError::NonFinite);
        }
        let m = p.fixed_view::<3, 3>(0, 0).into_owned();
        let det = m.determinant();
        // Compare with the block's own scale: the fourth column (−H·C) can be far larger.
        let scale = m.norm();
        if !(det.abs() > 1e-12 * scale * scale * scale) {
            return Err(CameraModelError::SingularProjection);
        }
        let a_norm = m.row(2).norm();
        let s = det.signum() / a_norm;
        let p = p * s;
        let m = m * s;
        let p4 = p.column(3).into_owned();
        let c = m
            .lu()
            .solve(&(-p4))
            .ok_or(CameraModelError::SingularProjection)?;
        Self::new(
            c,
            m.row(2).transpose(),
            m.row(0).transpose(),
            m.row(1).transpose(),
        )
    }

    /// Depth of a point along the optic axis, D·a, in mm (negative behind the camera).
    pub fn depth_mm(&self, p: &Point3<f64>) -> f64 {
        (p.coords - self.c).dot(&self.a)
    }

    /// Ideal (distortion-free) pixel of a point, seed eq. 6; `None` if the point is not in
    /// front of the camera.
    pub fn project(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        let d = p.coords - self.c;
        let w = d.dot(&self.a);
        if !(w > 0.0) {
            return None;
        }
        Some((d.dot(&self.h) / w, d.dot(&self.v) / w))
    }

    /// Direction (unit, world frame) of the ray through an ideal pixel.
    pub fn ray_direction(&self, pixel: (f64, f64)) -> Option<Vector3<f64>> {
        // The ray D satisfies (H − I·a)·D = 0 and (V − J·a)·D = 0, with D·a > 0.
        let n1 = self.h - self.a * pixel.0;
        let n2 = self.v - self.a * pixel.1;
        let d = n1.cross(&n2).try_normalize(1e-15)?;
        Some(if d.dot(&self.a) < 0.0 { -d } else { d })
    }

    fn left_block(&self) -> Matrix3<f64> {
        Matrix3::from_rows(&[self.h.transpose(), self.v.transpose(), self.a.transpose()])
    }
}
