//! A known scene for tests, benchmarks and simulated rigs: the seed's camera hardware
//! mounted on the robot looking down the green, random points in view, and their pixels
//! with optional lens distortion and Gaussian pixel noise.

use nalgebra::{Point3, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::camera::{Intrinsics, KakCamera};
use crate::lens::{distort_pixel, Distortion};
use crate::points::Correspondence;

/// Image size of the seed's frame grabber.
pub const WIDTH_PX: u32 = 640;
/// Image size of the seed's frame grabber.
pub const HEIGHT_PX: u32 = 480;
/// Distance between the two focal centres: six inches.
pub const BASELINE_MM: f64 = 152.4;
/// Height of the focal centres above the green in this scene.
pub const CAMERA_HEIGHT_MM: f64 = 900.0;
/// Where on the green (straight ahead) both optic axes point.
pub const AIM_DISTANCE_MM: f64 = 4000.0;

/// A true camera: the pinhole and its lens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueCamera {
    pub model: KakCamera,
    pub distortion: Distortion,
}

impl TrueCamera {
    /// The observed pixel of a world point, `None` if not in front or outside the image
    /// by more than `margin_px` inwards.
    pub fn observe(&self, p: &Point3<f64>, margin_px: f64) -> Option<(f64, f64)> {
        let ideal = self.model.project(p)?;
        let px = if self.distortion.is_none() {
            ideal
        } else {
            let k = self.model.intrinsics().ok()?;
            distort_pixel(&k, &self.distortion, ideal)
        };
        let inside = px.0 >= margin_px
            && px.0 <= f64::from(WIDTH_PX) - margin_px
            && px.1 >= margin_px
            && px.1 <= f64::from(HEIGHT_PX) - margin_px;
        inside.then_some(px)
    }
}

/// The seed's stereo pair on the robot: 12.5 mm lenses on 8.8 × 6.6 mm sensors at
/// 640 × 480, focal centres 6 in apart at x = ∓76.2 mm, 900 mm above the green, optic axes
/// parallel, pointing along +Y and down at the green 4 m ahead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperRig {
    pub left: TrueCamera,
    pub right: TrueCamera,
}

impl PaperRig {
    /// The rig with ideal lenses.
    pub fn new() -> Self {
        Self::with_distortion(Distortion::NONE)
    }

    /// The rig with the same lens distortion on both cameras.
    pub fn with_distortion(distortion: Distortion) -> Self {
        Self::with_lenses(distortion, distortion)
    }

    /// The rig with a different lens distortion on each camera.
    pub fn with_lenses(left: Distortion, right: Distortion) -> Self {
        let k = Intrinsics::paper_hardware();
        let cam = |x: f64, distortion: Distortion| {
            let model = KakCamera::look_at(
                &Point3::new(x, 0.0, CAMERA_HEIGHT_MM),
                &Point3::new(x, AIM_DISTANCE_MM, 0.0),
                &Vector3::z(),
                &k,
            );
            TrueCamera {
                // look_at only fails for a degenerate aim, which these constants are not.
                model: model.unwrap_or_else(|_| unreachable!("fixed, valid geometry")),
                distortion,
            }
        };
        Self {
            left: cam(-BASELINE_MM / 2.0, left),
            right: cam(BASELINE_MM / 2.0, right),
        }
    }

    /// A moderate real-lens distortion (barrel, slight decentring), as a 12.5 mm C-mount
    /// lens shows: about 9 px at the image corners.
    pub fn typical_distortion() -> Distortion {
        Distortion {
            k1: -0.12,
            k2: 0.05,
            p1: 4e-4,
            p2: -3e-4,
            k3: 0.0,
        }
    }

    /// A second lens of the same type with its own manufacturing spread: weaker barrel
    /// and a different decentring, as two real copies of one lens model differ.
    pub fn typical_distortion_second_lens() -> Distortion {
        Distortion {
            k1: -0.09,
            k2: 0.03,
            p1: -2e-4,
            p2: 5e-4,
            k3: 0.0,
        }
    }

    /// `n` points seen by both cameras (at least `margin_px` inside each image), spread
    /// over the left image and over depths `depth_mm` along the left optic axis.
    pub fn points_in_view(
        &self,
        rng: &mut impl Rng,
        n: usize,
        depth_mm: (f64, f64),
        margin_px: f64,
    ) -> Vec<Point3<f64>> {
        let l = &self.left.model;
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let i = rng.gen_range(0.0..f64::from(WIDTH_PX));
            let j = rng.gen_range(0.0..f64::from(HEIGHT_PX));
            let depth = rng.gen_range(depth_mm.0..depth_mm.1);
            let Some(dir) = l.ray_direction((i, j)) else {
                continue;
            };
            let p = Point3::from(l.c + dir * (depth / dir.dot(&l.a)));
            if self.left.observe(&p, margin_px).is_some()
                && self.right.observe(&p, margin_px).is_some()
            {
                out.push(p);
            }
        }
        out
    }

    /// `n` points on or just above the green (z in `z_mm`), `y_mm` ahead of the robot,
    /// seen by both cameras.
    pub fn points_on_green(
        &self,
        rng: &mut impl Rng,
        n: usize,
        y_mm: (f64, f64),
        z_mm: (f64, f64),
    ) -> Vec<Point3<f64>> {
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let y = rng.gen_range(y_mm.0..y_mm.1);
            let half_width = 0.3 * y;
            let p = Point3::new(
                rng.gen_range(-half_width..half_width),
                y,
                rng.gen_range(z_mm.0..z_mm.1),
            );
            if self.left.observe(&p, 5.0).is_some() && self.right.observe(&p, 5.0).is_some() {
                out.push(p);
            }
        }
        out
    }
}

impl Default for PaperRig {
    fn default() -> Self {
        Self::new()
    }
}

/// Correspondences of `points` in `camera`, each pixel coordinate with Gaussian noise of
/// standard deviation `noise_px` (0 for exact pixels). Points the camera cannot see are
/// skipped.
pub fn observe(
    camera: &TrueCamera,
    points: &[Point3<f64>],
    noise_px: f64,
    rng: &mut impl Rng,
) -> Vec<Correspondence> {
    let noise = Normal::new(0.0, noise_px.max(0.0)).ok();
    points
        .iter()
        .filter_map(|p| {
            let (mut i, mut j) = camera.observe(p, 0.0)?;
            if let (Some(n), true) = (noise, noise_px > 0.0) {
                i += n.sample(rng);
                j += n.sample(rng);
            }
            Some(Correspondence {
                world_mm: *p,
                pixel: (i, j),
            })
        })
        .collect()
}

/// 3D error (mm) of triangulating each of `points` with `rig`, from the pixels the true
/// cameras see plus Gaussian noise of `noise_px`. A pair that fails to triangulate counts
/// as an infinite error, so a failure can never look like accuracy.
pub fn triangulation_errors_mm(
    rig: &crate::StereoRig,
    truth: &PaperRig,
    points: &[Point3<f64>],
    method: crate::TriangulationMethod,
    noise_px: f64,
    rng: &mut impl Rng,
) -> Vec<f64> {
    let noise = Normal::new(0.0, noise_px.max(0.0)).ok();
    let mut jitter = |(i, j): (f64, f64)| match (noise, noise_px > 0.0) {
        (Some(n), true) => (i + n.sample(rng), j + n.sample(rng)),
        _ => (i, j),
    };
    points
        .iter()
        .map(|p| {
            let (Some(l), Some(r)) = (truth.left.observe(p, 0.0), truth.right.observe(p, 0.0))
            else {
                return f64::INFINITY;
            };
            let (l, r) = (jitter(l), jitter(r));
            rig.triangulate(l, r, method)
                .map_or(f64::INFINITY, |t| (t.point_mm - p).norm())
        })
        .collect()
}
