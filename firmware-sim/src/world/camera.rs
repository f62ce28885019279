//! The simulator's own pinhole cameras: the ground truth that calibration is tested against.
//!
//! Kak's notation (seed §4): focal centre C, unit optic axis a (pointing into the scene), unit
//! image axes h (increasing column I) and v (increasing row J), with h × v = a. A point P with
//! D = P − C projects to
//!
//! ```text
//!   x = D·h / D·a,  y = D·v / D·a                     (seed eq. 2, over f)
//!   I = I0 + (f/Δs)·x_d,  J = J0 + (f/Δt)·y_d         (seed eq. 4–5)
//! ```
//!
//! where (x_d, y_d) is (x, y) through the optional radial-tangential lens distortion
//! (k1, k2, p1, p2, k3, the usual Brown–Conrady form). Without distortion this is exactly
//! I = D·H / D·a with H = (f/Δs)·h + I0·a (seed eq. 6–7). Pixel (i, j) of a frame is centred on
//! (I, J) = (i, j). Δs, Δt are the pixel pitch in mm (8.8 mm / 640 and 6.6 mm / 480).
//!
//! The cameras sit rigidly on the robot: their poses are in the robot-base frame. Each camera's
//! true pose is its nominal mounting plus a small seeded mounting error, so a session has to
//! calibrate to know it.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::putter::sample;

/// Which camera: the robot's camera side, one definition for host, calibration and world.
pub use protocol::Side;

/// Lens distortion coefficients (Brown–Conrady), all zero for an ideal pinhole.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Distortion {
    pub k1: f64,
    pub k2: f64,
    pub p1: f64,
    pub p2: f64,
    pub k3: f64,
}

impl Distortion {
    pub fn is_zero(&self) -> bool {
        *self == Distortion::default()
    }

    /// Distort normalised image coordinates.
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        if self.is_zero() {
            return (x, y);
        }
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        (
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        )
    }

    /// Undo [`Distortion::apply`] by fixed-point iteration (converges for realistic lenses).
    pub fn remove(&self, xd: f64, yd: f64) -> (f64, f64) {
        if self.is_zero() {
            return (xd, yd);
        }
        let (mut x, mut y) = (xd, yd);
        for _ in 0..20 {
            let (fx, fy) = self.apply(x, y);
            x -= fx - xd;
            y -= fy - yd;
        }
        (x, y)
    }
}

/// Sensor and lens: the seed's hardware by default (§3–4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub focal_mm: f64,
    pub sensor_width_mm: f64,
    pub sensor_height_mm: f64,
    pub i0: f64,
    pub j0: f64,
    pub distortion: Distortion,
}

impl Default for Intrinsics {
    fn default() -> Self {
        Intrinsics {
            width: 640,
            height: 480,
            focal_mm: 12.5,
            sensor_width_mm: 8.8,
            sensor_height_mm: 6.6,
            i0: 320.0,
            j0: 240.0,
            distortion: Distortion::default(),
        }
    }
}

impl Intrinsics {
    /// f/Δs: focal length in pixel columns.
    pub fn fx(&self) -> f64 {
        self.focal_mm / (self.sensor_width_mm / self.width as f64)
    }

    /// f/Δt: focal length in pixel rows.
    pub fn fy(&self) -> f64 {
        self.focal_mm / (self.sensor_height_mm / self.height as f64)
    }
}

/// Where a camera sits and looks, robot-base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Focal centre C, mm.
    pub centre_mm: [f64; 3],
    /// Image column axis h (unit).
    pub h: [f64; 3],
    /// Image row axis v (unit).
    pub v: [f64; 3],
    /// Optic axis a (unit, into the scene).
    pub a: [f64; 3],
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Rotate `p` about unit `axis` by `angle` (Rodrigues).
fn rotate(p: [f64; 3], axis: [f64; 3], angle: f64) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    let k = cross(axis, p);
    let d = dot(axis, p) * (1.0 - c);
    [
        p[0] * c + k[0] * s + axis[0] * d,
        p[1] * c + k[1] * s + axis[1] * d,
        p[2] * c + k[2] * s + axis[2] * d,
    ]
}

impl CameraPose {
    /// A camera at `centre_mm` looking along robot +Y, turned left by `pan_rad` (about +Z), then
    /// tipped down by `tilt_down_rad`.
    pub fn looking_forward(centre_mm: [f64; 3], pan_rad: f64, tilt_down_rad: f64) -> Self {
        let (st, ct) = tilt_down_rad.sin_cos();
        let a = [0.0, ct, -st];
        let h = [1.0, 0.0, 0.0];
        let v = [0.0, -st, -ct];
        let z = [0.0, 0.0, 1.0];
        CameraPose {
            centre_mm,
            h: rotate(h, z, pan_rad),
            v: rotate(v, z, pan_rad),
            a: rotate(a, z, pan_rad),
        }
    }

    /// The same pose turned by the small rotation vector `w` (radians) about its centre.
    pub fn perturbed(&self, w: [f64; 3], shift_mm: [f64; 3]) -> Self {
        let angle = dot(w, w).sqrt();
        let (h, v, a) = if angle > 0.0 {
            let axis = [w[0] / angle, w[1] / angle, w[2] / angle];
            (
                rotate(self.h, axis, angle),
                rotate(self.v, axis, angle),
                rotate(self.a, axis, angle),
            )
        } else {
            (self.h, self.v, self.a)
        };
        CameraPose {
            centre_mm: [
                self.centre_mm[0] + shift_mm[0],
                self.centre_mm[1] + shift_mm[1],
                self.centre_mm[2] + shift_mm[2],
            ],
            h,
            v,
            a,
        }
    }
}

/// One camera: intrinsics and true pose on the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    pub intrinsics: Intrinsics,
    pub pose: CameraPose,
}

impl PinholeCamera {
    /// Project a robot-frame point to (I, J). `None` if it is not in front of the camera.
    pub fn project(&self, p_robot_mm: [f64; 3]) -> Option<(f64, f64)> {
        let d = sub(p_robot_mm, self.pose.centre_mm);
        let za = dot(d, self.pose.a);
        if za <= 1e-9 {
            return None;
        }
        let x = dot(d, self.pose.h) / za;
        let y = dot(d, self.pose.v) / za;
        let (xd, yd) = self.intrinsics.distortion.apply(x, y);
        Some((
            self.intrinsics.i0 + self.intrinsics.fx() * xd,
            self.intrinsics.j0 + self.intrinsics.fy() * yd,
        ))
    }

    /// Whether (I, J) falls on the sensor.
    pub fn in_frame(&self, ij: (f64, f64)) -> bool {
        let w = self.intrinsics.width as f64;
        let h = self.intrinsics.height as f64;
        ij.0 >= -0.5 && ij.1 >= -0.5 && ij.0 < w - 0.5 && ij.1 < h - 0.5
    }

    /// Normalised undistorted coordinates (x, y) of image point (I, J).
    pub fn normalised(&self, i: f64, j: f64) -> (f64, f64) {
        let xd = (i - self.intrinsics.i0) / self.intrinsics.fx();
        let yd = (j - self.intrinsics.j0) / self.intrinsics.fy();
        self.intrinsics.distortion.remove(xd, yd)
    }

    /// The viewing ray of (I, J) as an (unnormalised) robot-frame direction h·x + v·y + a.
    pub fn ray(&self, i: f64, j: f64) -> [f64; 3] {
        let (x, y) = self.normalised(i, j);
        let p = &self.pose;
        [
            p.h[0] * x + p.v[0] * y + p.a[0],
            p.h[1] * x + p.v[1] * y + p.a[1],
            p.h[2] * x + p.v[2] * y + p.a[2],
        ]
    }

    /// The 3×4 projection matrix [Hᵀ −H·C; Vᵀ −V·C; aᵀ −a·C] of the undistorted camera.
    pub fn projection_matrix(&self) -> [[f64; 4]; 3] {
        let p = &self.pose;
        let k = &self.intrinsics;
        let hh: [f64; 3] = std::array::from_fn(|n| k.fx() * p.h[n] + k.i0 * p.a[n]);
        let vv: [f64; 3] = std::array::from_fn(|n| k.fy() * p.v[n] + k.j0 * p.a[n]);
        let c = p.centre_mm;
        [
            [hh[0], hh[1], hh[2], -dot(hh, c)],
            [vv[0], vv[1], vv[2], -dot(vv, c)],
            [p.a[0], p.a[1], p.a[2], -dot(p.a, c)],
        ]
    }
}

/// How the two cameras are mounted and how they run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraRigConfig {
    pub intrinsics: Intrinsics,
    /// Distance between the two focal centres, mm (6 in, seed §3).
    pub baseline_mm: f64,
    /// Height of the focal centres above the green at the base centre, mm.
    pub height_mm: f64,
    /// Forward position of the focal centres, mm.
    pub forward_mm: f64,
    /// Downward tilt of both optic axes, radians.
    pub tilt_down_rad: f64,
    /// Each camera turned inwards by this, radians (0 = parallel axes).
    pub toe_in_rad: f64,
    /// Standard deviation of each camera's mounting rotation error (per axis), radians.
    pub mount_rotation_sigma_rad: f64,
    /// Standard deviation of each camera's mounting position error (per axis), mm.
    pub mount_position_sigma_mm: f64,
    /// Frame rate of each camera, frames/s.
    pub fps: f64,
    /// The right camera's frames come this fraction of a frame period after the left's.
    pub right_phase_frames: f64,
}

impl Default for CameraRigConfig {
    fn default() -> Self {
        CameraRigConfig {
            intrinsics: Intrinsics::default(),
            baseline_mm: 152.4,
            height_mm: 550.0,
            forward_mm: 100.0,
            tilt_down_rad: 16f64.to_radians(),
            toe_in_rad: 0.0,
            mount_rotation_sigma_rad: 0.3f64.to_radians(),
            mount_position_sigma_mm: 2.0,
            fps: 30.0,
            right_phase_frames: 0.5,
        }
    }
}

impl CameraRigConfig {
    pub(crate) fn check(&self) -> Result<(), &'static str> {
        let k = &self.intrinsics;
        if k.width == 0 || k.height == 0 || k.width > 8192 || k.height > 8192 {
            return Err("camera frame size must be 1..=8192 pixels each way");
        }
        let vals = [
            k.focal_mm,
            k.sensor_width_mm,
            k.sensor_height_mm,
            k.i0,
            k.j0,
            self.baseline_mm,
            self.height_mm,
            self.forward_mm,
            self.tilt_down_rad,
            self.toe_in_rad,
            self.mount_rotation_sigma_rad,
            self.mount_position_sigma_mm,
            self.fps,
            self.right_phase_frames,
        ];
        if !vals.iter().all(|v| v.is_finite()) {
            return Err("camera parameters must be finite");
        }
        if k.focal_mm <= 0.0 || k.sensor_width_mm <= 0.0 || k.sensor_height_mm <= 0.0 {
            return Err("focal length and sensor size must be positive");
        }
        if self.fps <= 0.0 || self.fps > 10_000.0 {
            return Err("frame rate must be in (0, 10000] frames/s");
        }
        if self.height_mm <= 0.0 {
            return Err("cameras must be above the green");
        }
        Ok(())
    }

    /// Time of `side`'s first frame strictly after `t_us`, µs: frame k of the left camera is at
    /// k / fps, the right camera's are `right_phase_frames` of a period later.
    pub fn frame_time_after(&self, side: Side, t_us: u64) -> u64 {
        let period = 1e6 / self.fps;
        let phase = match side {
            Side::Left => 0.0,
            Side::Right => self.right_phase_frames.rem_euclid(1.0) * period,
        };
        let t = t_us as f64;
        let mut k = ((t - phase) / period).floor().max(-1.0) + 1.0;
        loop {
            let f = (phase + k * period).round();
            if f > t {
                return f as u64;
            }
            k += 1.0;
        }
    }

    /// The two true camera poses: nominal mounting plus seeded mounting errors.
    pub fn build(&self, seed: u64) -> [PinholeCamera; 2] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6361_6d65_7261_0004);
        let half = self.baseline_mm / 2.0;
        let mut out = [PinholeCamera {
            intrinsics: self.intrinsics,
            pose: CameraPose::looking_forward([0.0; 3], 0.0, 0.0),
        }; 2];
        for (k, cam) in out.iter_mut().enumerate() {
            // Left camera at −X turns right (negative pan) to toe in, and vice versa.
            let (x, pan) = if k == 0 {
                (-half, -self.toe_in_rad)
            } else {
                (half, self.toe_in_rad)
            };
            let nominal = CameraPose::looking_forward(
                [x, self.forward_mm, self.height_mm],
                pan,
                self.tilt_down_rad,
            );
            let rs = self.mount_rotation_sigma_rad;
            let ps = self.mount_position_sigma_mm;
            let w = [
                sample(&mut rng, rs),
                sample(&mut rng, rs),
                sample(&mut rng, rs),
            ];
            let s = [
                sample(&mut rng, ps),
                sample(&mut rng, ps),
                sample(&mut rng, ps),
            ];
            cam.pose = nominal.perturbed(w, s);
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn projection_matrix_agrees_with_kak_projection() {
        let cams = CameraRigConfig::default().build(9);
        for cam in cams {
            let m = cam.projection_matrix();
            let p = [120.0, 3_500.0, 10.0];
            let w = m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2] + m[2][3];
            let i = (m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2] + m[0][3]) / w;
            let j = (m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2] + m[1][3]) / w;
            let (pi, pj) = cam.project(p).unwrap();
            assert!((pi - i).abs() < 1e-9 && (pj - j).abs() < 1e-9);
        }
    }

    #[test]
    fn ray_of_a_projected_point_passes_through_it() {
        let mut cfg = CameraRigConfig::default();
        cfg.intrinsics.distortion = Distortion {
            k1: -0.2,
            k2: 0.05,
            p1: 0.001,
            p2: -0.0005,
            k3: 0.0,
        };
        let cam = cfg.build(3)[0];
        let p = [400.0, 2_500.0, 0.0];
        let (i, j) = cam.project(p).unwrap();
        let r = cam.ray(i, j);
        let d = sub(p, cam.pose.centre_mm);
        let c = cross(r, d);
        let err = dot(c, c).sqrt() / (dot(r, r).sqrt() * dot(d, d).sqrt());
        assert!(err < 1e-9, "{err}");
    }

    #[test]
    fn default_rig_sees_the_cup_range_and_looks_down() {
        let [l, r] = CameraRigConfig::default().build(1);
        for d_in in [120.0, 220.0, 339.0] {
            let p = [0.0, d_in * protocol::golf::MM_PER_IN, 0.0];
            assert!(l.in_frame(l.project(p).unwrap()));
            assert!(r.in_frame(r.project(p).unwrap()));
        }
        // The ball at address is below the bottom row: the trigger row sees it only once putted.
        let (_, j) = l.project([63.5, 300.0, 21.0]).unwrap();
        assert!(j > 480.0, "{j}");
        let dx = r.pose.centre_mm[0] - l.pose.centre_mm[0];
        assert!((dx - 152.4).abs() < 10.0);
    }
}
