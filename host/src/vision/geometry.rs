//! How big a cup looks at each image row: the acceptance test for a dark blob and the stride of
//! the coarse scan both come from this.
//!
//! A camera at height H above a flat green, optic axis depressed by `tilt` below the horizon.
//! The ray through row j (centre column) meets the green at ground distance
//! d = H / tan(tilt + atan((j − J0)/f_y)); a cup of radius R there spans the rows of its near and
//! far rims (d ∓ R) and a width of f_x·2R/z, z = d·cos(tilt) + H·sin(tilt) its depth along the
//! optic axis. Off-centre columns see the cup a few percent narrower; the tolerances cover it.

/// The camera and green as far as cup size is concerned. Millimetres and radians.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CameraGeometry {
    pub width_px: u32,
    pub height_px: u32,
    pub focal_mm: f64,
    pub sensor_width_mm: f64,
    pub sensor_height_mm: f64,
    /// Principal point (I0, J0) in pixels.
    pub principal_i_px: f64,
    pub principal_j_px: f64,
    /// Height of the focal centre above the green.
    pub camera_height_mm: f64,
    /// Depression of the optic axis below the horizon.
    pub tilt_rad: f64,
    pub cup_diameter_mm: f64,
    /// Ground distances at which a cup is looked for.
    pub min_distance_mm: f64,
    pub max_distance_mm: f64,
}

impl Default for CameraGeometry {
    /// The hardware (seed §3–4): 640×480, f 12.5 mm, 8.8×6.6 mm sensor, I0 = 320, J0 = 240;
    /// camera 550 mm above the green tilted 16° down, so rows 446 … 39 see the green from 1 m to
    /// 9 m; a 108 mm cup looked for from 0.8 m to 10 m.
    fn default() -> Self {
        CameraGeometry {
            width_px: 640,
            height_px: 480,
            focal_mm: 12.5,
            sensor_width_mm: 8.8,
            sensor_height_mm: 6.6,
            principal_i_px: 320.0,
            principal_j_px: 240.0,
            camera_height_mm: 550.0,
            tilt_rad: 16f64.to_radians(),
            cup_diameter_mm: protocol::golf::CUP_DIAMETER_MM,
            min_distance_mm: 800.0,
            max_distance_mm: 10_000.0,
        }
    }
}

/// The expected look of a cup whose centre is on a given row.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ExpectedCup {
    pub distance_mm: f64,
    pub width_px: f64,
    pub height_px: f64,
}

impl ExpectedCup {
    /// Area of the ellipse, π/4·w·h.
    pub fn area_px(&self) -> f64 {
        std::f64::consts::FRAC_PI_4 * self.width_px * self.height_px
    }
}

impl CameraGeometry {
    /// Focal lengths in pixels for a frame of `width × height` (a binned or cropped-down sensor
    /// read-out scales them).
    fn scaled(&self, width: u32, height: u32) -> (f64, f64, f64, f64) {
        let sx = width as f64 / self.width_px.max(1) as f64;
        let sy = height as f64 / self.height_px.max(1) as f64;
        let fx = self.focal_mm / self.sensor_width_mm * self.width_px as f64 * sx;
        let fy = self.focal_mm / self.sensor_height_mm * self.height_px as f64 * sy;
        (fx, fy, self.principal_i_px * sx, self.principal_j_px * sy)
    }

    /// Row (fractional) where the green at ground distance `d_mm` appears, if in front.
    fn row_of_distance(&self, d_mm: f64, fy: f64, j0: f64) -> f64 {
        let depression = (self.camera_height_mm / d_mm).atan();
        j0 + fy * (depression - self.tilt_rad).tan()
    }

    /// The cup expected with its centre on row `j` of a `width × height` frame, or None when
    /// that row sees the sky, the horizon, or green outside the distance range.
    pub fn expected_at_row(&self, j: f64, width: u32, height: u32) -> Option<ExpectedCup> {
        let (fx, fy, _i0, j0) = self.scaled(width, height);
        let depression = self.tilt_rad + ((j - j0) / fy).atan();
        if !(depression > 1e-6 && depression < std::f64::consts::FRAC_PI_2) {
            return None;
        }
        let h = self.camera_height_mm;
        let d = h / depression.tan();
        if !(d >= self.min_distance_mm && d <= self.max_distance_mm) {
            return None;
        }
        let r = 0.5 * self.cup_diameter_mm;
        let near = self.row_of_distance((d - r).max(1.0), fy, j0);
        let far = self.row_of_distance(d + r, fy, j0);
        let z = d * self.tilt_rad.cos() + h * self.tilt_rad.sin();
        Some(ExpectedCup {
            distance_mm: d,
            width_px: fx * 2.0 * r / z,
            height_px: (near - far).max(0.0),
        })
    }
}

/// Expected cup per image row for one frame size: the table the cup finder scans with.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpectedSizes {
    width: u32,
    height: u32,
    rows: Vec<Option<ExpectedCup>>,
}

impl ExpectedSizes {
    pub fn from_geometry(g: &CameraGeometry, width: u32, height: u32) -> Self {
        Self::from_fn(width, height, |j| {
            g.expected_at_row(j as f64, width, height)
        })
    }

    /// The cup as a calibrated camera sees it, row by row, for `width × height` frames: the
    /// ray through the middle column of row `j` meets the green (the plane z = 0 of the robot
    /// frame) at G; a cup of `g.cup_diameter_mm` centred there is projected through the camera,
    /// lens included, for its width (across the line of sight) and height (along it). Rows that
    /// see the sky, or green nearer or farther from the robot than `g`'s distance range, expect
    /// no cup. This follows the camera as it is mounted (height, tilt, roll, lens), where
    /// [`Self::from_geometry`] assumes the nominal mount.
    pub fn from_camera(
        cam: &calibration::CalibratedCamera,
        g: &CameraGeometry,
        width: u32,
        height: u32,
    ) -> Self {
        use nalgebra::{Point3, Vector3};
        let c = cam.model.c;
        let r = 0.5 * g.cup_diameter_mm;
        let i_mid = 0.5 * (width as f64 - 1.0);
        Self::from_fn(width, height, |j| {
            let ideal = cam.undistort_pixel((i_mid, j as f64)).ok()?;
            let ray = cam.model.ray_direction(ideal)?;
            // A ray that does not fall towards the green (or is not a number) sees no cup.
            if ray.z.is_nan() || ray.z >= -1e-9 {
                return None;
            }
            let t = -c.z / ray.z;
            let ground = c + ray * t;
            let d = ground.x.hypot(ground.y);
            if !(t > 0.0 && d >= g.min_distance_mm && d <= g.max_distance_mm) {
                return None;
            }
            let along = Vector3::new(ray.x, ray.y, 0.0).try_normalize(1e-12)?;
            let across = Vector3::new(-along.y, along.x, 0.0);
            let px = |v: Vector3<f64>| cam.project(&Point3::from(ground + v));
            let (a, b) = (px(across * r)?, px(-across * r)?);
            let (n, f) = (px(-along * r)?, px(along * r)?);
            Some(ExpectedCup {
                distance_mm: d,
                width_px: (a.0 - b.0).hypot(a.1 - b.1),
                height_px: (n.1 - f.1).abs(),
            })
        })
    }

    /// Any model of cup size the session has (e.g. from a calibrated rig): `f(row)`.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(u32) -> Option<ExpectedCup>) -> Self {
        let rows = (0..height)
            .map(|j| f(j).filter(|e| e.width_px > 0.0 && e.height_px > 0.0))
            .collect();
        ExpectedSizes {
            width,
            height,
            rows,
        }
    }

    pub fn frame_size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Rows on which a cup is expected at all (none: the camera, as calibrated, does not see
    /// the green within the distance range).
    pub fn rows_expecting_a_cup(&self) -> usize {
        self.rows.iter().filter(|r| r.is_some()).count()
    }

    pub fn at_row(&self, j: u32) -> Option<ExpectedCup> {
        self.rows.get(j as usize).copied().flatten()
    }

    /// Interpolated between rows, for a sub-pixel centre row.
    pub fn at(&self, j: f64) -> Option<ExpectedCup> {
        if !j.is_finite() || j < 0.0 {
            return None;
        }
        let j0 = j.floor() as u32;
        let a = self.at_row(j0)?;
        let Some(b) = self.at_row(j0 + 1) else {
            return Some(a);
        };
        let t = j - j0 as f64;
        Some(ExpectedCup {
            distance_mm: a.distance_mm + t * (b.distance_mm - a.distance_mm),
            width_px: a.width_px + t * (b.width_px - a.width_px),
            height_px: a.height_px + t * (b.height_px - a.height_px),
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn default_geometry_sees_one_to_nine_metres() {
        let g = CameraGeometry::default();
        let near = g.expected_at_row(446.0, 640, 480).unwrap();
        let far = g.expected_at_row(39.0, 640, 480).unwrap();
        assert!((near.distance_mm - 1000.0).abs() < 30.0, "{near:?}");
        assert!((far.distance_mm - 9000.0).abs() < 300.0, "{far:?}");
        // At 1 m the 108 mm cup is ~90 px wide and ~45 px tall; at 9 m ~11 px by < 1 px.
        assert!(near.width_px > 80.0 && near.width_px < 105.0, "{near:?}");
        assert!(near.height_px > 35.0 && near.height_px < 55.0, "{near:?}");
        assert!(far.width_px > 9.0 && far.width_px < 13.0, "{far:?}");
        assert!(far.height_px < 1.0, "{far:?}");
        // Above the horizon: nothing.
        assert!(g.expected_at_row(0.0, 640, 480).is_none());
    }

    #[test]
    fn a_half_size_frame_halves_the_cup() {
        let g = CameraGeometry::default();
        let a = g.expected_at_row(300.0, 640, 480).unwrap();
        let b = g.expected_at_row(150.0, 320, 240).unwrap();
        assert!((a.distance_mm - b.distance_mm).abs() < 1e-6);
        assert!((a.width_px - 2.0 * b.width_px).abs() < 1e-9);
    }
}
