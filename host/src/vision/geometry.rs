//! How big a cup looks at each image row (and, for a calibrated camera, each column): the
//! acceptance test for a dark blob and the stride of the coarse scan both come from this.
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

/// Columns at which [`ExpectedSizes`] holds the expected cup on each row. A camera rolled about
/// its optic axis does not see a line of constant distance along a row: 5° of roll moves the
/// green's rows by tan 5° ≈ 0.087 rows per column, 28 rows between the middle and the edge of a
/// 640-wide frame, which from a camera 0.3–0.4 m high looking 5 m out is metres of green and a
/// cup half or twice the size. The cup's size changes smoothly across the frame, so a linear
/// interpolation between 17 columns (40 px apart at 640 wide: 3.5 rows of roll between them)
/// follows it to a few percent.
const COLUMNS: usize = 17;

/// Expected cup at each image row and column for one frame size: the table the cup finder
/// scans with.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpectedSizes {
    width: u32,
    height: u32,
    /// Columns sampled, increasing (one column: the same cup along the whole row).
    cols: Vec<f64>,
    /// Row-major, `height × cols.len()`.
    cells: Vec<Option<ExpectedCup>>,
}

/// The smallest and largest expected cup anywhere along one row.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RowExtent {
    pub min_width_px: f64,
    pub max_width_px: f64,
    pub min_height_px: f64,
    pub max_height_px: f64,
}

fn lerp(a: ExpectedCup, b: ExpectedCup, t: f64) -> ExpectedCup {
    ExpectedCup {
        distance_mm: a.distance_mm + t * (b.distance_mm - a.distance_mm),
        width_px: a.width_px + t * (b.width_px - a.width_px),
        height_px: a.height_px + t * (b.height_px - a.height_px),
    }
}

/// Linear between two optional cups; the one there is where only one is.
fn blend(a: Option<ExpectedCup>, b: Option<ExpectedCup>, t: f64) -> Option<ExpectedCup> {
    match (a, b) {
        (Some(a), Some(b)) => Some(lerp(a, b, t)),
        (Some(a), None) => Some(a),
        (None, Some(b)) => Some(b),
        (None, None) => None,
    }
}

impl ExpectedSizes {
    /// The nominal mount (no roll: a row sees one distance, [`CameraGeometry::expected_at_row`]).
    pub fn from_geometry(g: &CameraGeometry, width: u32, height: u32) -> Self {
        Self::from_fn(width, height, |j| {
            g.expected_at_row(j as f64, width, height)
        })
    }

    /// The cup as a calibrated camera sees it, at each row and at 17 columns of
    /// `width × height` frames: the ray through pixel (i, j) meets the green (the plane z = 0
    /// of the robot frame) at G; a cup of `g.cup_diameter_mm` centred there is projected
    /// through the camera, lens included, for its width (across the line of sight) and height
    /// (along it). Pixels that see the sky, or green nearer or farther from the robot than
    /// `g`'s distance range, expect no cup. This follows the camera as it is mounted (height,
    /// tilt, roll, lens), where [`Self::from_geometry`] assumes the nominal mount.
    pub fn from_camera(
        cam: &calibration::CalibratedCamera,
        g: &CameraGeometry,
        width: u32,
        height: u32,
    ) -> Self {
        use nalgebra::{Point3, Vector3};
        let c = cam.model.c;
        let r = 0.5 * g.cup_diameter_mm;
        Self::from_fn_at(width, height, COLUMNS, |i, j| {
            let ideal = cam.undistort_pixel((i, j as f64)).ok()?;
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

    /// Any model of cup size by row alone (the same cup along a row): `f(row)`.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(u32) -> Option<ExpectedCup>) -> Self {
        Self::from_fn_at(width, height, 1, |_, j| f(j))
    }

    /// Any model of cup size by pixel, `f(column, row)`, sampled at `columns` columns evenly
    /// spread from the first to the last (one: the middle column) and interpolated between.
    pub fn from_fn_at(
        width: u32,
        height: u32,
        columns: usize,
        f: impl Fn(f64, u32) -> Option<ExpectedCup>,
    ) -> Self {
        let last = (f64::from(width) - 1.0).max(0.0);
        let n = columns.clamp(1, (width as usize).max(1));
        let cols: Vec<f64> = if n == 1 {
            vec![0.5 * last]
        } else {
            (0..n).map(|k| last * k as f64 / (n - 1) as f64).collect()
        };
        let cells = (0..height)
            .flat_map(|j| {
                cols.iter()
                    .map(|&i| f(i, j).filter(|e| e.width_px > 0.0 && e.height_px > 0.0))
                    .collect::<Vec<_>>()
            })
            .collect();
        ExpectedSizes {
            width,
            height,
            cols,
            cells,
        }
    }

    pub fn frame_size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn row_cells(&self, j: u32) -> &[Option<ExpectedCup>] {
        let n = self.cols.len();
        self.cells
            .get(j as usize * n..(j as usize + 1) * n)
            .unwrap_or(&[])
    }

    /// Rows on which a cup is expected somewhere (none: the camera, as calibrated, does not
    /// see the green within the distance range).
    pub fn rows_expecting_a_cup(&self) -> usize {
        (0..self.height)
            .filter(|&j| self.row_cells(j).iter().any(|c| c.is_some()))
            .count()
    }

    /// The range of cups expected along row `j`, if any is.
    pub fn row_extent(&self, j: u32) -> Option<RowExtent> {
        self.row_cells(j)
            .iter()
            .flatten()
            .fold(None, |acc: Option<RowExtent>, e| {
                let mut x = acc.unwrap_or(RowExtent {
                    min_width_px: f64::MAX,
                    max_width_px: 0.0,
                    min_height_px: f64::MAX,
                    max_height_px: 0.0,
                });
                x.min_width_px = x.min_width_px.min(e.width_px);
                x.max_width_px = x.max_width_px.max(e.width_px);
                x.min_height_px = x.min_height_px.min(e.height_px);
                x.max_height_px = x.max_height_px.max(e.height_px);
                Some(x)
            })
    }

    /// The cup expected on row `j` at column `i`, linear between the sampled columns.
    fn on_row(&self, i: f64, j: u32) -> Option<ExpectedCup> {
        let row = self.row_cells(j);
        let n = self.cols.len();
        if n == 1 || row.len() != n {
            return row.first().copied().flatten();
        }
        let step = self.cols[n - 1] / (n - 1) as f64;
        let x = (i / step).clamp(0.0, (n - 1) as f64);
        let k = (x.floor() as usize).min(n - 2);
        blend(row[k], row[k + 1], x - k as f64)
    }

    /// The cup expected centred at pixel (i, j), interpolated between rows and columns.
    pub fn at(&self, i: f64, j: f64) -> Option<ExpectedCup> {
        if !j.is_finite() || !i.is_finite() || j < 0.0 {
            return None;
        }
        let j0 = j.floor() as u32;
        let a = self.on_row(i, j0)?;
        Some(blend(Some(a), self.on_row(i, j0.saturating_add(1)), j - j0 as f64).unwrap_or(a))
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

    /// A rolled camera low over the green: along one row the distance changes by metres, and
    /// the table follows the cup's true size at every column, not the middle column's.
    #[test]
    fn a_rolled_camera_expects_the_cup_seen_at_each_column() {
        use crate::vision::ground::{Mount, PinholeCamera};
        let cam = PinholeCamera::new(
            640,
            480,
            Mount {
                height_mm: 400.0,
                tilt_deg: 5.0,
                roll_deg: -4.0,
            },
        );
        let g = CameraGeometry::default();
        let t = ExpectedSizes::from_camera(&cam.calibrated(), &g, 640, 480);
        let r = 0.5 * g.cup_diameter_mm;
        let (mut lo, mut hi) = (f64::MAX, 0f64);
        for &(x, y) in &[
            (-1500.0, 6000.0),
            (1400.0, 6000.0),
            (-300.0, 3000.0),
            (500.0, 7000.0),
        ] {
            let (u, v) = cam.project([x, y, 0.0]).unwrap();
            // Across the line of sight.
            let d = f64::hypot(x, y);
            let (cx, cy) = (-y / d * r, x / d * r);
            let a = cam.project([x + cx, y + cy, 0.0]).unwrap();
            let b = cam.project([x - cx, y - cy, 0.0]).unwrap();
            let width = (b.0 - a.0).hypot(b.1 - a.1);
            let e = t.at(u, v).unwrap();
            assert!((e.distance_mm - d).abs() < 0.03 * d, "{x} {y}: {e:?}");
            assert!(
                (e.width_px - width).abs() < 0.03 * width,
                "{x} {y}: {e:?} vs {width}"
            );
            let mid = t.at(319.5, v).unwrap();
            lo = lo.min(mid.width_px / width);
            hi = hi.max(mid.width_px / width);
        }
        // The middle column of the same row is far off for the cups at the sides.
        assert!(lo < 0.85 || hi > 1.15, "{lo} {hi}");
    }
}
