//! The cameras' pictures: green texture, lighting, the black cup, the white ball, sensor noise.
//!
//! A frame is the green as the camera sees it from the robot's current pose — cached, because
//! the robot stands still for most frames — with the ball drawn into a small window around its
//! projection, then sensor noise over everything. The green's grey level is its texture (fine
//! grass grain, low-frequency light and dark patches, mowing stripes) times Lambert shading of
//! the height field's normal under the lighting preset. The cup is matt black; the ball is white
//! and, with the exposure set for the green, overexposed to 255 (the seed's "grey > 250").
//! Cup and ball edges are anti-aliased by supersampling each pixel, and a ball in the hole is
//! seen only through the hole's opening and not through its wall.
//!
//! The green is ray-cast per pixel: each viewing ray meets the tilt plane in closed form and
//! Newton steps on the height field add the hills. How a new pose's background is drawn is a
//! [`BackgroundMethod`]: by default everything but where a ray lands is read from tiles in
//! the green's own coordinates, worked out once per green (`tiles`), with the hills' lift
//! interpolated from a coarse grid of refined samples; the previous method, kept for
//! comparison and bit-identical to [`reference::ReferenceRenderer`], refines and shades every
//! 4th pixel of a row and interpolates between. The texture octaves reuse their lattice corners
//! along a row and the mowing stripes come from a table.
//!
//! Frames are a pure function of the world's state and the frame time: sensor noise is drawn
//! from a table indexed by a hash of (seed, camera, time), so rendering order does not matter.
//! Not modelled: shadows, motion blur, lens vignetting.

pub mod reference;
mod tiles;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::camera::{dot, PinholeCamera, Side};
use super::cup::CupConfig;
use super::green::Green;
use super::robot::Robot;
use super::World;

/// What a frame shows, copied out of the world (the green shared, not copied): the robot's
/// pose and cameras, the cup and the ball. Taking one is cheap, so a thread that shares the
/// world can take it under the lock and render without holding the world.
#[derive(Debug, Clone)]
pub struct Scene {
    green: std::sync::Arc<Green>,
    robot: Robot,
    cameras: [PinholeCamera; 2],
    cup_world_mm: Option<[f64; 3]>,
    cup: CupConfig,
    ball_world_mm: Option<[f64; 3]>,
    ball_in_cup: bool,
    ball_radius_mm: f64,
    now_us: u64,
}

impl Scene {
    /// The world as it is now.
    pub fn of(world: &World) -> Scene {
        Scene {
            green: world.green_shared(),
            robot: world.robot().clone(),
            cameras: *world.cameras(),
            cup_world_mm: world.cup_world_mm(),
            cup: *world.cup_config(),
            ball_world_mm: world.ball_world_mm(),
            ball_in_cup: world.ball_in_cup(),
            ball_radius_mm: world.config().ball.radius_mm,
            now_us: world.now_us(),
        }
    }

    pub fn green(&self) -> &Green {
        &self.green
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn cameras(&self) -> &[PinholeCamera; 2] {
        &self.cameras
    }

    pub fn cup_world_mm(&self) -> Option<[f64; 3]> {
        self.cup_world_mm
    }

    pub fn cup_config(&self) -> &CupConfig {
        &self.cup
    }

    pub fn ball_world_mm(&self) -> Option<[f64; 3]> {
        self.ball_world_mm
    }

    pub fn ball_in_cup(&self) -> bool {
        self.ball_in_cup
    }

    pub fn ball_radius_mm(&self) -> f64 {
        self.ball_radius_mm
    }

    pub fn heading_rad(&self) -> f64 {
        self.robot.heading_rad()
    }

    /// A robot-frame point in the world frame.
    pub fn robot_to_world(&self, p: [f64; 3]) -> [f64; 3] {
        self.robot.to_world(p)
    }

    /// A world-frame point in the robot's frame.
    pub fn world_to_robot(&self, p: [f64; 3]) -> [f64; 3] {
        self.robot.to_robot(p)
    }

    /// World time when the scene was taken, µs.
    pub fn now_us(&self) -> u64 {
        self.now_us
    }
}

/// Where the light comes from and how bright things come out (grey levels at full light).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    /// Sun elevation above the horizon, radians.
    pub sun_elevation_rad: f64,
    /// Sun azimuth, radians from world +X towards +Y.
    pub sun_azimuth_rad: f64,
    /// Share of light that is diffuse sky (the rest is direct sun), 0–1.
    pub ambient: f64,
    /// Grey level of the green under full light.
    pub green_grey: f64,
    /// Grey level of the lab floor beyond the green.
    pub fringe_grey: f64,
    /// Grey level of the inside of the cup.
    pub cup_grey: f64,
    /// Grey level of the ball's shaded side (above 255: overexposed).
    pub ball_grey: f64,
    /// Contrast of the green's texture (1 = nominal).
    pub texture_contrast: f64,
}

/// The three lighting presets of the vision tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LightingPreset {
    /// Low sun from the left-front, long light; a darker, contrasty green.
    Morning,
    /// High sun from the right; the brightest green.
    Afternoon,
    /// Diffuse light only; flat, low contrast.
    Overcast,
}

impl LightingPreset {
    pub const ALL: [LightingPreset; 3] = [
        LightingPreset::Morning,
        LightingPreset::Afternoon,
        LightingPreset::Overcast,
    ];

    pub fn lighting(self) -> Lighting {
        match self {
            LightingPreset::Morning => Lighting {
                sun_elevation_rad: 15f64.to_radians(),
                sun_azimuth_rad: 150f64.to_radians(),
                ambient: 0.45,
                green_grey: 105.0,
                fringe_grey: 150.0,
                cup_grey: 10.0,
                ball_grey: 262.0,
                texture_contrast: 1.2,
            },
            LightingPreset::Afternoon => Lighting {
                sun_elevation_rad: 50f64.to_radians(),
                sun_azimuth_rad: 20f64.to_radians(),
                ambient: 0.35,
                green_grey: 140.0,
                fringe_grey: 185.0,
                cup_grey: 14.0,
                ball_grey: 262.0,
                texture_contrast: 1.0,
            },
            LightingPreset::Overcast => Lighting {
                sun_elevation_rad: 70f64.to_radians(),
                sun_azimuth_rad: 90f64.to_radians(),
                ambient: 0.9,
                green_grey: 110.0,
                fringe_grey: 160.0,
                cup_grey: 16.0,
                ball_grey: 262.0,
                texture_contrast: 0.7,
            },
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            LightingPreset::Morning => "morning",
            LightingPreset::Afternoon => "afternoon",
            LightingPreset::Overcast => "overcast",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|p| p.name().eq_ignore_ascii_case(s.trim()))
    }
}

/// How frames are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderConfig {
    pub lighting: Lighting,
    /// Standard deviation of the sensor noise, grey levels.
    pub noise_sigma: f64,
    /// Sub-samples per pixel edge for anti-aliasing the cup and ball (4 → 16 per pixel).
    pub supersample: u32,
}

impl Default for RenderConfig {
    fn default() -> Self {
        RenderConfig {
            lighting: LightingPreset::Afternoon.lighting(),
            noise_sigma: 2.0,
            supersample: 4,
        }
    }
}

/// One camera frame: row-major grey pixels, pixel (i, j) at `pixels[j * width + i]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub side: Side,
    /// Capture time on the world's clock, µs.
    pub t_us: u64,
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

const NOISE_BITS: u32 = 20;

#[derive(Debug, Clone, PartialEq)]
struct BackgroundKey {
    heading: u64,
    x: u64,
    y: u64,
    cup: Option<(u64, u64)>,
}

#[derive(Debug, Clone)]
struct Background {
    key: BackgroundKey,
    pixels: Vec<u8>,
}

/// Renders both cameras' frames of a [`World`].
#[derive(Debug, Clone)]
pub struct Renderer {
    cfg: RenderConfig,
    cams: [PinholeCamera; 2],
    /// Per camera, per pixel: the viewing ray in the robot frame (unnormalised).
    rays: [Vec<[f32; 3]>; 2],
    noise: Vec<i8>,
    seed: u64,
    cache: [Option<Background>; 2],
    sun: [f64; 3],
    /// The mowing stripes over one period (linear between samples half a millimetre apart).
    stripes: Vec<f32>,
    /// Threads a background is drawn on: 1 (the calling thread) unless the caller, who owns
    /// the thread budget, gives more with [`Renderer::with_threads`].
    threads: usize,
    method: BackgroundMethod,
    /// The green's appearance in its own coordinates, for [`BackgroundMethod::GreenTiles`].
    tiles: Option<tiles::GreenTiles>,
}

/// How the green behind the cup and ball is drawn for a new pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BackgroundMethod {
    /// The green's shading, patches, stripes and grain kept in tiles in the green's own
    /// coordinates (filled as rays first reach them, once per green), the hills' lift
    /// interpolated from a coarse grid of refined samples: a new pose costs a ray–plane hit
    /// and a lookup per pixel. All but a few pixels in ten thousand come out within a grey
    /// level of [`BackgroundMethod::RowSpans`]' (`tests/world_render.rs`). A green too large
    /// for the tiles is drawn by row spans.
    #[default]
    GreenTiles,
    /// Every ray refined onto the hills and every term worked out at every 4th pixel of a row,
    /// interpolated between: frames bit-identical to [`reference::ReferenceRenderer`]'s.
    RowSpans,
}

fn mix(mut h: u64) -> u64 {
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^ (h >> 33)
}

/// The sensor-noise table: `1 << NOISE_BITS` draws of N(0, σ) from the seed's noise stream,
/// each rounded half away from zero to a grey level within ±127. What `putter::sample` gives draw
/// by draw, with the distribution built once instead of per draw and the rounding done without
/// the libm call: the table costs a few milliseconds, once per renderer.
fn noise_table(seed: u64, sigma: f64) -> Vec<i8> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6e6f_6973_6500_0005);
    let normal = if sigma > 0.0 && sigma.is_finite() {
        Normal::new(0.0, sigma).ok()
    } else {
        None
    };
    (0..1usize << NOISE_BITS)
        .map(|_| {
            let z = match &normal {
                Some(n) => n.sample(&mut rng),
                None => 0.0,
            };
            round_to_i8(z)
        })
        .collect()
}

/// `v.round().clamp(-127.0, 127.0) as i8` without the libm call: clamping to whole numbers
/// first gives the same, and below 128 in size the truncation and the remainder it leaves
/// are exact, so the half-away-from-zero test on the remainder is `round`'s. NaN gives 0, as
/// the cast does.
#[inline]
fn round_to_i8(v: f64) -> i8 {
    let c = v.clamp(-127.0, 127.0);
    let t = c as i64;
    let rest = c - t as f64;
    let r = if rest >= 0.5 {
        t + 1
    } else if rest <= -0.5 {
        t - 1
    } else {
        t
    };
    r as i8
}

/// `floor` of `v` as both a float and an integer, without the libm call: identical to
/// `v.floor()` for every finite `v` within the range of `i64`.
#[inline]
fn floor_split(v: f64) -> (f64, i64) {
    let t = v as i64;
    let f = t as f64;
    if f > v {
        (f - 1.0, t - 1)
    } else {
        (f, t)
    }
}

/// The hashed lattice value of one value-noise corner, in [-1, 1).
#[inline]
fn lattice(seed: u64, a: i64, b: i64) -> f32 {
    let h = mix(seed
        ^ (a as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (b as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f));
    (h >> 40) as f32 / (1u64 << 23) as f32 - 1.0
}

/// One octave of value noise in [-1, 1] on a lattice of `cell` mm, remembering the corners of
/// the last cell it was read in: neighbouring pixels of a row mostly land in the same cell or
/// the next one, so corner hashes are reused instead of recomputed. The value at a point does
/// not depend on what was read before.
#[derive(Debug, Clone, Copy)]
struct Octave {
    seed: u64,
    inv_cell: f64,
    ix: i64,
    iy: i64,
    corners: [f32; 4],
}

impl Octave {
    fn new(seed: u64, cell: f64) -> Octave {
        Octave {
            seed,
            inv_cell: 1.0 / cell,
            ix: i64::MIN,
            iy: i64::MIN,
            corners: [0.0; 4],
        }
    }

    #[inline(always)]
    fn at(&mut self, x: f64, y: f64) -> f32 {
        let fx = x * self.inv_cell;
        let fy = y * self.inv_cell;
        let (flx, ix) = floor_split(fx);
        let (fly, iy) = floor_split(fy);
        let tx = (fx - flx) as f32;
        let ty = (fy - fly) as f32;
        if ix != self.ix || iy != self.iy {
            let s = self.seed;
            let [a, b, c, d] = self.corners;
            self.corners = if iy == self.iy && ix == self.ix.wrapping_add(1) {
                [b, lattice(s, ix + 1, iy), d, lattice(s, ix + 1, iy + 1)]
            } else if iy == self.iy && ix == self.ix.wrapping_sub(1) {
                [lattice(s, ix, iy), a, lattice(s, ix, iy + 1), c]
            } else {
                [
                    lattice(s, ix, iy),
                    lattice(s, ix + 1, iy),
                    lattice(s, ix, iy + 1),
                    lattice(s, ix + 1, iy + 1),
                ]
            };
            self.ix = ix;
            self.iy = iy;
        }
        let [a, b, c, d] = self.corners;
        let sx = tx * tx * (3.0 - 2.0 * tx);
        let sy = ty * ty * (3.0 - 2.0 * ty);
        let top = a + (b - a) * sx;
        let bot = c + (d - c) * sx;
        top + (bot - top) * sy
    }
}

/// Samples per period of the mowing-stripe table.
const STRIPE_SAMPLES: usize = 4096;
/// Period of the mowing stripes across X, mm: a light and a dark stripe, a metre each.
const STRIPE_PERIOD_MM: f64 = 2_000.0;

/// The mowing-stripe term `0.035 · clamp(sin(πx/1000), ±0.7) / 0.7` over one period, one more
/// sample than [`STRIPE_SAMPLES`] so interpolation never wraps.
fn stripe_table() -> Vec<f32> {
    (0..=STRIPE_SAMPLES)
        .map(|n| {
            let x = n as f64 * STRIPE_PERIOD_MM / STRIPE_SAMPLES as f64;
            0.035 * ((x * std::f64::consts::PI / 1000.0).sin() as f32).clamp(-0.7, 0.7) / 0.7
        })
        .collect()
}

/// Pixels of a row between two fully worked-out ground samples.
const SPAN: usize = 4;

/// Which ground a ray meets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ground {
    Green,
    /// The lab floor beyond the green's extent.
    Fringe,
}

/// The slowly varying terms of one pixel's ground, for interpolating its neighbours.
#[derive(Debug, Clone, Copy)]
struct GroundSample {
    ground: Ground,
    /// Ray parameter of the hit over that of the tilt-plane hit: the hills' lift.
    ratio: f64,
    base: f32,
    gain: f32,
}

/// The green's texture octaves (and the floor's grain) for one pass over the image.
#[derive(Debug, Clone, Copy)]
struct Texture {
    fringe: Octave,
    fine: Octave,
    patch_large: Octave,
    patch_small: Octave,
}

impl Texture {
    fn new(seed: u64) -> Texture {
        Texture {
            fringe: Octave::new(seed ^ 0xf1, 20.0),
            fine: Octave::new(seed ^ 0x11, 6.0),
            patch_large: Octave::new(seed ^ 0x22, 900.0),
            patch_small: Octave::new(seed ^ 0x33, 350.0),
        }
    }
}

impl Renderer {
    /// A renderer for `world`'s cameras and render settings.
    pub fn new(world: &World) -> Renderer {
        let cfg = world.config().render;
        let cams = *world.cameras();
        let rays = [Self::ray_table(&cams[0]), Self::ray_table(&cams[1])];
        let noise = noise_table(world.config().seed, cfg.noise_sigma);
        let l = cfg.lighting;
        let (se, ce) = l.sun_elevation_rad.sin_cos();
        let (sa, ca) = l.sun_azimuth_rad.sin_cos();
        Renderer {
            cfg,
            cams,
            rays,
            noise,
            seed: world.config().seed,
            cache: [None, None],
            sun: [ce * ca, ce * sa, se],
            stripes: stripe_table(),
            threads: 1,
            method: BackgroundMethod::default(),
            tiles: None,
        }
    }

    /// Draw new poses' backgrounds by `method`.
    pub fn with_method(mut self, method: BackgroundMethod) -> Renderer {
        self.method = method;
        self.tiles = None;
        self
    }

    pub fn method(&self) -> BackgroundMethod {
        self.method
    }

    /// Draw each background on up to `threads` threads (at least 1: the calling thread). Rows
    /// are independent, so frames are the same whatever the number. A caller that already
    /// runs one renderer per worker (`arnie sim --jobs N`) keeps 1, so N means N threads in all.
    pub fn with_threads(mut self, threads: usize) -> Renderer {
        self.threads = threads.max(1);
        self
    }

    fn ray_table(cam: &PinholeCamera) -> Vec<[f32; 3]> {
        let w = cam.intrinsics.width;
        let h = cam.intrinsics.height;
        let mut out = Vec::with_capacity((w * h) as usize);
        for j in 0..h {
            for i in 0..w {
                let r = cam.ray(i as f64, j as f64);
                out.push([r[0] as f32, r[1] as f32, r[2] as f32]);
            }
        }
        out
    }

    pub fn config(&self) -> &RenderConfig {
        &self.cfg
    }

    /// The true cameras this renderer draws with.
    pub fn cameras(&self) -> &[PinholeCamera; 2] {
        &self.cams
    }

    /// Change the lighting (the background cache is dropped).
    pub fn set_lighting(&mut self, lighting: Lighting) {
        self.cfg.lighting = lighting;
        let (se, ce) = lighting.sun_elevation_rad.sin_cos();
        let (sa, ca) = lighting.sun_azimuth_rad.sin_cos();
        self.sun = [ce * ca, ce * sa, se];
        self.cache = [None, None];
        self.tiles = None;
    }

    /// Render `side`'s frame of the world as it is now, stamped `world.now_us()`.
    pub fn render(&mut self, world: &World, side: Side) -> Frame {
        self.render_stamped(world, side, world.now_us())
    }

    /// Render the world as it is now, as the frame of capture time `t_us` (its timestamp and
    /// its sensor noise), for a caller whose world runs a little past the frame time.
    pub fn render_stamped(&mut self, world: &World, side: Side, t_us: u64) -> Frame {
        self.render_scene(&Scene::of(world), side, t_us)
    }

    /// Render a [`Scene`] taken from the world, as the frame of capture time `t_us`: what a
    /// caller sharing the world with other threads uses, so the world is not held while the
    /// frame is drawn.
    pub fn render_scene(&mut self, world: &Scene, side: Side, t_us: u64) -> Frame {
        let k = side.index();
        let key = BackgroundKey {
            heading: world.heading_rad().to_bits(),
            x: world.robot().position_mm()[0].to_bits(),
            y: world.robot().position_mm()[1].to_bits(),
            cup: world
                .cup_world_mm()
                .map(|c| (c[0].to_bits(), c[1].to_bits())),
        };
        let fresh = self.cache[k].as_ref().is_some_and(|b| b.key == key);
        if !fresh {
            if self.method == BackgroundMethod::GreenTiles
                && !self.tiles.as_ref().is_some_and(|t| t.of(&world.green))
            {
                self.tiles = tiles::GreenTiles::new(world.green.clone());
            }
            let pixels = self.render_background(world, side);
            self.cache[k] = Some(Background { key, pixels });
        }
        let mut pixels = match &self.cache[k] {
            Some(b) => b.pixels.clone(),
            None => Vec::new(),
        };
        self.draw_ball(world, side, &mut pixels);
        self.add_noise(side, t_us, &mut pixels);
        let cam = &self.cams[k];
        Frame {
            side,
            t_us,
            width: cam.intrinsics.width,
            height: cam.intrinsics.height,
            pixels,
        }
    }

    fn add_noise(&self, side: Side, t_us: u64, pixels: &mut [u8]) {
        if self.cfg.noise_sigma <= 0.0 {
            return;
        }
        let mask = (1usize << NOISE_BITS) - 1;
        let off = mix(self.seed ^ mix(t_us ^ ((side.index() as u64 + 1) << 56))) as usize;
        // Pixel n takes noise entry (off + n) mod the table: contiguous runs of the table, so
        // the saturating adds vectorise.
        let mut n = 0;
        while n < pixels.len() {
            let start = off.wrapping_add(n) & mask;
            let run = (mask + 1 - start).min(pixels.len() - n);
            for (p, &z) in pixels[n..n + run]
                .iter_mut()
                .zip(&self.noise[start..start + run])
            {
                *p = p.saturating_add_signed(z);
            }
            n += run;
        }
    }

    /// The mowing-stripe term at `x` from the table.
    #[inline]
    fn stripe(&self, x: f64) -> f32 {
        let u = x * (1.0 / STRIPE_PERIOD_MM);
        let (fl, _) = floor_split(u);
        let pos = (u - fl) * STRIPE_SAMPLES as f64;
        let n = (pos as usize).min(STRIPE_SAMPLES - 1);
        let f = (pos - n as f64) as f32;
        let a = self.stripes[n];
        a + (self.stripes[n + 1] - a) * f
    }

    /// The slowly varying part of the ground's grey at world point (x, y) with surface
    /// gradient `grad` — Lambert shading times the texture's patches and stripes — and the
    /// weight of its fine detail: grey = base + gain · [`Renderer::detail`].
    #[inline(always)]
    fn ground_terms(
        &self,
        world: &Scene,
        tex: &mut Texture,
        x: f64,
        y: f64,
        grad: [f64; 2],
    ) -> (Ground, f32, f32) {
        let [x0, x1, y0, y1] = world.green().config().extent_mm;
        let shade = self.shade(grad);
        if x < x0 || x > x1 || y < y0 || y > y1 {
            let (base, gain) = self.fringe_terms(shade);
            return (Ground::Fringe, base, gain);
        }
        let (base, gain) = self.green_terms(tex, x, y, shade);
        (Ground::Green, base, gain)
    }

    /// Lambert shading of a surface of gradient `grad`: the unit normal (−g, 1)/√(1 + g²)
    /// against the sun, normalised so a level patch under this sun has shading 1, with the
    /// ambient share added.
    #[inline(always)]
    fn shade(&self, grad: [f64; 2]) -> f32 {
        let l = &self.cfg.lighting;
        let [gx, gy] = grad;
        let cos_in = (self.sun[2] - gx * self.sun[0] - gy * self.sun[1]).max(0.0);
        let lambert = cos_in / ((1.0 + gx * gx + gy * gy).sqrt() * self.sun[2].max(0.05));
        (l.ambient + (1.0 - l.ambient) * lambert) as f32
    }

    /// The lab floor's base grey and detail weight under shading `shade`: its grain is the
    /// only texture.
    #[inline(always)]
    fn fringe_terms(&self, shade: f32) -> (f32, f32) {
        let l = &self.cfg.lighting;
        let lit = l.fringe_grey as f32 * shade;
        (lit, lit * l.texture_contrast as f32 * 0.04)
    }

    /// The green's base grey (shading times patches and stripes) and detail weight at (x, y)
    /// under shading `shade`.
    #[inline(always)]
    fn green_terms(&self, tex: &mut Texture, x: f64, y: f64, shade: f32) -> (f32, f32) {
        let l = &self.cfg.lighting;
        let c = l.texture_contrast as f32;
        let patch = 0.10 * tex.patch_large.at(x, y) + 0.05 * tex.patch_small.at(x, y);
        // Mowing stripes along +Y, a metre wide.
        let stripe = self.stripe(x);
        let lit = l.green_grey as f32 * shade;
        (lit * (1.0 + c * (patch + stripe)), lit * c * 0.07)
    }

    /// The fine texture at (x, y): grass grain on the green, the floor's grain beyond it.
    #[inline(always)]
    fn detail(tex: &mut Texture, ground: Ground, x: f64, y: f64) -> f32 {
        match ground {
            Ground::Green => tex.fine.at(x, y),
            Ground::Fringe => tex.fringe.at(x, y),
        }
    }

    /// Grey level of the green (or floor beyond it) at world point (x, y) whose surface
    /// gradient is `grad`, without the cup.
    #[inline]
    fn ground_grey(&self, world: &Scene, tex: &mut Texture, x: f64, y: f64, grad: [f64; 2]) -> f32 {
        let (ground, base, gain) = self.ground_terms(world, tex, x, y, grad);
        base + gain * Self::detail(tex, ground, x, y)
    }

    /// Where a world ray from `c` along `d` meets the tilt plane (the green without its
    /// hills, a plane through the origin): the ray parameter t₀ and d/dt of the ray's height
    /// above that plane. `None` if it runs off towards the horizon (or beyond 60 m).
    #[inline(always)]
    fn tilt_hit(tg: [f64; 2], c: [f64; 3], d: [f64; 3]) -> Option<(f64, f64)> {
        if d[2] >= -1e-4 {
            return None;
        }
        let slope = d[2] - tg[0] * d[0] - tg[1] * d[1];
        if slope >= -1e-9 {
            return None;
        }
        let t0 = (tg[0] * c[0] + tg[1] * c[1] - c[2]) / slope;
        let n = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        // Nearer than 59.9 m by far more than rounding, without the root: only hits close to
        // the 60 m limit take the exact test.
        if t0 * t0 * n < 3.588e9 {
            return Some((t0, slope));
        }
        if t0 > 60_000.0 * n.sqrt().recip() {
            return None;
        }
        Some((t0, slope))
    }

    /// From the tilt-plane hit, the hills (millimetres high) are added by two Newton steps on
    /// f(t) = c_z + t·d_z − tilt(p(t)) − hills(p(t)), whose tilt part is linear in t: the ray
    /// parameter of the hit and the surface gradient there.
    #[inline(always)]
    fn newton(green: &Green, c: [f64; 3], d: [f64; 3], t0: f64, slope: f64) -> (f64, [f64; 2]) {
        let mut t = t0;
        let mut grad = green.tilt_gradient();
        for _ in 0..2 {
            (t, grad) = Self::newton_step(green, c, d, t0, slope, t);
        }
        (t, grad)
    }

    /// One of [`Renderer::newton`]'s steps from ray parameter `t`: the next `t`, and the
    /// surface gradient at `t`.
    #[inline(always)]
    fn newton_step(
        green: &Green,
        c: [f64; 3],
        d: [f64; 3],
        t0: f64,
        slope: f64,
        t: f64,
    ) -> (f64, [f64; 2]) {
        let tg = green.tilt_gradient();
        let (x, y) = (c[0] + t * d[0], c[1] + t * d[1]);
        let [h, hx, hy] = green.hills_fast(x, y);
        let f = (t - t0) * slope - h as f64;
        let df = slope - hx as f64 * d[0] - hy as f64 * d[1];
        let grad = [tg[0] + hx as f64, tg[1] + hy as f64];
        (if df < -1e-9 { t - f / df } else { t }, grad)
    }

    /// Where a world ray from `c` along `d` meets the green, and the surface gradient there.
    /// `None` if it runs off towards the horizon (or beyond 60 m).
    #[cfg(test)]
    fn hit_ground(green: &Green, c: [f64; 3], d: [f64; 3]) -> Option<([f64; 2], [f64; 2])> {
        let (t0, slope) = Self::tilt_hit(green.tilt_gradient(), c, d)?;
        let (t, grad) = Self::newton(green, c, d, t0, slope);
        Some(([c[0] + t * d[0], c[1] + t * d[1]], grad))
    }

    /// One pixel of ground worked out in full: its grey and its slowly varying terms.
    #[inline(always)]
    fn ground_pixel(
        &self,
        world: &Scene,
        tex: &mut Texture,
        c: [f64; 3],
        d: [f64; 3],
    ) -> Option<(GroundSample, f32)> {
        let green = world.green();
        let (t0, slope) = Self::tilt_hit(green.tilt_gradient(), c, d)?;
        let (t, grad) = Self::newton(green, c, d, t0, slope);
        let (x, y) = (c[0] + t * d[0], c[1] + t * d[1]);
        let (ground, base, gain) = self.ground_terms(world, tex, x, y, grad);
        let grey = base + gain * Self::detail(tex, ground, x, y);
        Some((
            GroundSample {
                ground,
                ratio: t / t0,
                base,
                gain,
            },
            grey,
        ))
    }

    /// The green (or floor, or the lab wall above the horizon) behind everything else.
    ///
    /// Shading, patches, stripes and the hills' lift of the hit point vary over tens of
    /// centimetres, a pixel covers a few millimetres: they are worked out in full at every
    /// [`SPAN`]th pixel of a row and interpolated between, while each pixel still meets the
    /// tilt plane itself and reads the fine texture at its own hit point. Spans whose ends see
    /// different ground (green edge, horizon) are worked out pixel by pixel.
    fn render_background(&self, world: &Scene, side: Side) -> Vec<u8> {
        let k = side.index();
        let cam = &self.cams[k];
        let wall = (self.cfg.lighting.fringe_grey * 1.1).min(235.0) as u8;
        let w = cam.intrinsics.width as usize;
        let mut out = vec![wall; self.rays[k].len()];
        // Rows are independent (the texture cache only remembers lattice corners), so bands
        // of rows can be drawn on the caller's thread budget with identical results.
        let threads = self.threads;
        let rows = self.rays[k].len() / w.max(1);
        let band_rows = rows.div_ceil(threads).max(1);
        let band = band_rows * w;
        let tiles = match self.method {
            BackgroundMethod::GreenTiles => self.tiles.as_ref().filter(|t| t.of(&world.green)),
            BackgroundMethod::RowSpans => None,
        };
        let draw = |n: usize, rays: &[[f32; 3]], part: &mut [u8]| match tiles {
            Some(t) => self.render_rows_tiled(world, side, t, n * band_rows, rays, part),
            None => self.render_rows(world, side, rays, part),
        };
        if threads == 1 || w == 0 {
            draw(0, &self.rays[k], &mut out);
        } else {
            std::thread::scope(|scope| {
                let parts = self.rays[k].chunks(band).zip(out.chunks_mut(band));
                for (n, (rays, part)) in parts.enumerate() {
                    scope.spawn(move || draw(n, rays, part));
                }
            });
        }
        if let Some(cup) = world.cup_world_mm() {
            self.draw_cup(world, side, cup, &mut out);
        }
        out
    }

    /// The green (without the cup) on whole rows: `rays` and `out` hold the same rows.
    fn render_rows(&self, world: &Scene, side: Side, rays: &[[f32; 3]], out: &mut [u8]) {
        let cam = &self.cams[side.index()];
        let c = world.robot_to_world(cam.pose.centre_mm);
        let (sh, ch) = world.heading_rad().sin_cos();
        let tg = world.green().tilt_gradient();
        let w = cam.intrinsics.width as usize;
        let mut tex = Texture::new(self.seed);
        let dir = |r: [f32; 3]| -> [f64; 3] {
            [
                ch * r[0] as f64 - sh * r[1] as f64,
                sh * r[0] as f64 + ch * r[1] as f64,
                r[2] as f64,
            ]
        };
        let grey = |v: f32| v.clamp(0.0, 255.0) as u8;
        // Each row in two passes with the same arithmetic per pixel: first the worked-out
        // samples, whose Newton steps are independent of each other and so overlap in the
        // processor instead of waiting on one another's divisions, then the pixels between.
        // The texture octaves give the same value whatever was read before, so each pass
        // keeps its own corner cache.
        let mut samples: Vec<(usize, Option<GroundSample>)> = Vec::with_capacity(w / SPAN + 2);
        let mut tex_between = Texture::new(self.seed);
        for (rays, row) in rays.chunks_exact(w).zip(out.chunks_exact_mut(w)) {
            samples.clear();
            let mut a = 0;
            loop {
                let here = self.ground_pixel(world, &mut tex, c, dir(rays[a]));
                if let Some((_, g)) = here {
                    row[a] = grey(g);
                }
                samples.push((a, here.map(|h| h.0)));
                if a + 1 >= w {
                    break;
                }
                a = (a + SPAN).min(w - 1);
            }
            let tex = &mut tex_between;
            for pair in samples.windows(2) {
                let [(pa, before), (a, here)] = [pair[0], pair[1]];
                match (before, here) {
                    (Some(p), Some(q)) if p.ground == q.ground => {
                        let inv = 1.0 / (a - pa) as f64;
                        for i in pa + 1..a {
                            let d = dir(rays[i]);
                            let Some((t0, _)) = Self::tilt_hit(tg, c, d) else {
                                continue;
                            };
                            let f = (i - pa) as f64 * inv;
                            let t = t0 * (p.ratio + (q.ratio - p.ratio) * f);
                            let (x, y) = (c[0] + t * d[0], c[1] + t * d[1]);
                            let f = f as f32;
                            let base = p.base + (q.base - p.base) * f;
                            let gain = p.gain + (q.gain - p.gain) * f;
                            row[i] = grey(base + gain * Self::detail(tex, p.ground, x, y));
                        }
                    }
                    _ => {
                        for i in pa + 1..a {
                            if let Some((_, g)) = self.ground_pixel(world, tex, c, dir(rays[i])) {
                                row[i] = grey(g);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Pixel box (inclusive) around a set of world points, clipped to the frame.
    fn window(&self, world: &Scene, side: Side, pts: &[[f64; 3]], margin: f64) -> Option<[i64; 4]> {
        let cam = &self.cams[side.index()];
        let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
        for p in pts {
            let (i, j) = cam.project(world.world_to_robot(*p))?;
            b = [b[0].min(i), b[1].min(j), b[2].max(i), b[3].max(j)];
        }
        let w = cam.intrinsics.width as i64;
        let h = cam.intrinsics.height as i64;
        let i0 = ((b[0] - margin).floor() as i64).max(0);
        let j0 = ((b[1] - margin).floor() as i64).max(0);
        let i1 = ((b[2] + margin).ceil() as i64).min(w - 1);
        let j1 = ((b[3] + margin).ceil() as i64).min(h - 1);
        (i0 <= i1 && j0 <= j1).then_some([i0, j0, i1, j1])
    }

    fn sub_rays(&self, world: &Scene, side: Side) -> SubRays {
        let cam = &self.cams[side.index()];
        let (sin, cos) = world.heading_rad().sin_cos();
        SubRays {
            cam: *cam,
            fx: cam.intrinsics.fx(),
            fy: cam.intrinsics.fy(),
            sin,
            cos,
        }
    }

    fn draw_cup(&self, world: &Scene, side: Side, cup: [f64; 3], out: &mut [u8]) {
        let rad = world.cup_config().radius_mm;
        let rim: Vec<[f64; 3]> = (0..24)
            .map(|n| {
                let a = n as f64 * std::f64::consts::TAU / 24.0;
                [cup[0] + rad * a.cos(), cup[1] + rad * a.sin(), cup[2]]
            })
            .collect();
        let Some([i0, j0, i1, j1]) = self.window(world, side, &rim, 2.0) else {
            return;
        };
        let cam = &self.cams[side.index()];
        let c = world.robot_to_world(cam.pose.centre_mm);
        let g = world.green().gradient(cup[0], cup[1]);
        let s = self.cfg.supersample.max(1);
        let inv = 1.0 / s as f64;
        let width = cam.intrinsics.width as i64;
        let cup_grey = self.cfg.lighting.cup_grey as f32;
        let mut tex = Texture::new(self.seed);
        let rays = self.sub_rays(world, side);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let mut sum = 0f32;
                let mut inside = 0u32;
                for sj in 0..s {
                    for si in 0..s {
                        let u = i as f64 - 0.5 + (si as f64 + 0.5) * inv;
                        let v = j as f64 - 0.5 + (sj as f64 + 0.5) * inv;
                        let d = rays.at(u, v);
                        // The rim's tangent plane: z = z_c + g·(p − c).
                        let denom = d[2] - g[0] * d[0] - g[1] * d[1];
                        if denom >= -1e-9 {
                            continue;
                        }
                        let t = (cup[2] - c[2] + g[0] * (c[0] - cup[0]) + g[1] * (c[1] - cup[1]))
                            / denom;
                        let p = [c[0] + t * d[0], c[1] + t * d[1]];
                        if (p[0] - cup[0]).hypot(p[1] - cup[1]) < rad {
                            sum += cup_grey;
                            inside += 1;
                        } else {
                            let grad = world.green().gradient(p[0], p[1]);
                            sum += self.ground_grey(world, &mut tex, p[0], p[1], grad);
                        }
                    }
                }
                if inside > 0 {
                    let v = sum / (s * s) as f32;
                    out[(j * width + i) as usize] = v.clamp(0.0, 255.0) as u8;
                }
            }
        }
    }

    fn draw_ball(&self, world: &Scene, side: Side, out: &mut [u8]) {
        let Some(b) = world.ball_world_mm() else {
            return;
        };
        let r = world.ball_radius_mm();
        let cam = &self.cams[side.index()];
        let c = world.robot_to_world(cam.pose.centre_mm);
        // Box from the sphere's extreme points along the image axes, seen from the camera.
        let hw = world.robot().dir_to_world(cam.pose.h);
        let vw = world.robot().dir_to_world(cam.pose.v);
        let aw = world.robot().dir_to_world(cam.pose.a);
        let depth = dot([b[0] - c[0], b[1] - c[1], b[2] - c[2]], aw);
        if depth <= r * 1.5 {
            return;
        }
        let grow = r * 1.3;
        let pts = [
            [
                b[0] + hw[0] * grow,
                b[1] + hw[1] * grow,
                b[2] + hw[2] * grow,
            ],
            [
                b[0] - hw[0] * grow,
                b[1] - hw[1] * grow,
                b[2] - hw[2] * grow,
            ],
            [
                b[0] + vw[0] * grow,
                b[1] + vw[1] * grow,
                b[2] + vw[2] * grow,
            ],
            [
                b[0] - vw[0] * grow,
                b[1] - vw[1] * grow,
                b[2] - vw[2] * grow,
            ],
        ];
        let Some([i0, j0, i1, j1]) = self.window(world, side, &pts, 2.0) else {
            return;
        };
        let hole = world.cup_world_mm();
        let hole_r = world.cup_config().radius_mm;
        let green = world.green();
        // The surface near the ball: the rim plane if it is in the hole, else its tangent plane.
        let (sp, sg) = match hole {
            Some(h) if world.ball_in_cup() => (h, green.gradient(h[0], h[1])),
            _ => {
                let z = green.height(b[0], b[1]);
                ([b[0], b[1], z], green.gradient(b[0], b[1]))
            }
        };
        let l = &self.cfg.lighting;
        let s = self.cfg.supersample.max(1);
        let inv = 1.0 / s as f64;
        let width = cam.intrinsics.width as i64;
        // Pixels whose centre ray passes the ball by more than it can miss by and still have
        // a sub-sample hit (every sub-sample lies within 0.71 pixel of the centre, and a pixel
        // spans at most 1/f radians) are left as they are without tracing their samples: what
        // the full trace would do to them too. Through a distorting lens every pixel is traced.
        let rays = self.sub_rays(world, side);
        let cull = cam.intrinsics.distortion.is_zero().then(|| {
            let e = [b[0] - c[0], b[1] - c[1], b[2] - c[2]];
            let dist = dot(e, e).sqrt();
            let f = cam.intrinsics.fx().min(cam.intrinsics.fy());
            let reach = (r / dist).asin() + 2.0 / f;
            let e = [e[0] / dist, e[1] / dist, e[2] / dist];
            (e, reach.min(std::f64::consts::PI).cos())
        });
        // Pixels well inside the ball's outline, whose centre ray meets the ball well above
        // the surface, are white to the last sub-sample where the ball's grey is at least
        // 255 before shading (a sub-sample above the surface is never darker than that): the
        // full trace would give them 255, as they get here without it. Well inside: within
        // 80 % of the outline's angular radius less the sub-samples' reach (there the rays
        // meet the sphere at 53° or less from its normal, so across a pixel the hit moves
        // by under 1.2 pixels' width at the ball's range); well above: by four such widths
        // and the surface's rise over them.
        let solid = cull
            .filter(|_| {
                l.ball_grey >= 255.0 && (0.0..=1.0).contains(&l.ambient) && !world.ball_in_cup()
            })
            .and_then(|_| {
                let to_ball = [b[0] - c[0], b[1] - c[1], b[2] - c[2]];
                let dist = dot(to_ball, to_ball).sqrt();
                let f = cam.intrinsics.fx().min(cam.intrinsics.fy());
                let inner = 0.8 * (r / dist).asin() - 2.0 / f;
                let pixel_mm = dist / f;
                let margin = 4.0 * pixel_mm * (1.0 + sg[0].abs() + sg[1].abs());
                (inner > 0.0).then(|| (inner.cos(), margin))
            });
        for j in j0..=j1 {
            for i in i0..=i1 {
                if let Some((e, cos_reach)) = cull {
                    let d = rays.at(i as f64, j as f64);
                    let along = dot(d, e);
                    let length = dot(d, d).sqrt();
                    if along < cos_reach * length {
                        continue;
                    }
                    let inside = solid.filter(|&(cos_inner, _)| along >= cos_inner * length);
                    if let Some((_, margin)) = inside {
                        if let Some(t_b) = sphere_hit(c, d, b, r) {
                            let q = [c[0] + t_b * d[0], c[1] + t_b * d[1], c[2] + t_b * d[2]];
                            let surf = sp[2] + sg[0] * (q[0] - sp[0]) + sg[1] * (q[1] - sp[1]);
                            if q[2] - surf > margin {
                                out[(j * width + i) as usize] = 255;
                                continue;
                            }
                        }
                    }
                }
                let mut sum = 0f64;
                let mut hits = 0u32;
                for sj in 0..s {
                    for si in 0..s {
                        let u = i as f64 - 0.5 + (si as f64 + 0.5) * inv;
                        let v = j as f64 - 0.5 + (sj as f64 + 0.5) * inv;
                        let d = rays.at(u, v);
                        let Some(t_b) = sphere_hit(c, d, b, r) else {
                            continue;
                        };
                        let q = [c[0] + t_b * d[0], c[1] + t_b * d[1], c[2] + t_b * d[2]];
                        let surf = sp[2] + sg[0] * (q[0] - sp[0]) + sg[1] * (q[1] - sp[1]);
                        let mut grey_scale = 1.0;
                        if q[2] < surf {
                            // Below the surface: visible only through the hole's opening and
                            // before the ray meets the cup's wall.
                            let Some(h) = hole else { continue };
                            let denom = d[2] - sg[0] * d[0] - sg[1] * d[1];
                            if denom >= -1e-12 {
                                continue;
                            }
                            let t_g =
                                (sp[2] - c[2] + sg[0] * (c[0] - sp[0]) + sg[1] * (c[1] - sp[1]))
                                    / denom;
                            let g = [c[0] + t_g * d[0], c[1] + t_g * d[1]];
                            if (g[0] - h[0]).hypot(g[1] - h[1]) >= hole_r {
                                continue;
                            }
                            match cylinder_exit(c, d, h, hole_r) {
                                Some(t_w) if t_b <= t_w => {}
                                _ => continue,
                            }
                            // Inside the cup little light reaches it.
                            grey_scale = 0.45;
                        }
                        let n = [(q[0] - b[0]) / r, (q[1] - b[1]) / r, (q[2] - b[2]) / r];
                        let lit = dot(n, self.sun).max(0.0);
                        sum += grey_scale * (l.ball_grey + 120.0 * (1.0 - l.ambient) * lit);
                        hits += 1;
                    }
                }
                if hits > 0 {
                    let idx = (j * width + i) as usize;
                    let n = (s * s) as f64;
                    let cover = hits as f64 / n;
                    let ball = (sum / hits as f64).min(255.0);
                    let v = out[idx] as f64 * (1.0 - cover) + ball * cover;
                    out[idx] = v.round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    }

    /// The true projection of a world point through `side`'s camera at the robot's pose.
    pub fn project_world(&self, world: &World, side: Side, p: [f64; 3]) -> Option<(f64, f64)> {
        self.cams[side.index()].project(world.world_to_robot(p))
    }
}

/// World-frame viewing rays through any point of one camera's image at one heading: what
/// `robot.dir_to_world(cam.ray(i, j))` gives, to the bit, with the heading's sine and cosine and
/// the focal lengths worked out once instead of at every sub-sample.
#[derive(Debug, Clone, Copy)]
struct SubRays {
    cam: PinholeCamera,
    fx: f64,
    fy: f64,
    sin: f64,
    cos: f64,
}

impl SubRays {
    #[inline(always)]
    fn at(&self, i: f64, j: f64) -> [f64; 3] {
        let k = &self.cam.intrinsics;
        let xd = (i - k.i0) / self.fx;
        let yd = (j - k.j0) / self.fy;
        let (x, y) = k.distortion.remove(xd, yd);
        let p = &self.cam.pose;
        let d = [
            p.h[0] * x + p.v[0] * y + p.a[0],
            p.h[1] * x + p.v[1] * y + p.a[1],
            p.h[2] * x + p.v[2] * y + p.a[2],
        ];
        let (s, c) = (self.sin, self.cos);
        [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]
    }
}

/// Nearest positive hit of the ray c + t·d with the sphere (b, r).
fn sphere_hit(c: [f64; 3], d: [f64; 3], b: [f64; 3], r: f64) -> Option<f64> {
    let oc = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
    let qa = dot(d, d);
    let qb = 2.0 * dot(oc, d);
    let qc = dot(oc, oc) - r * r;
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return None;
    }
    let t = (-qb - disc.sqrt()) / (2.0 * qa);
    (t > 0.0).then_some(t)
}

/// Where the ray c + t·d leaves the vertical cylinder of radius `r` about `h` (far root).
fn cylinder_exit(c: [f64; 3], d: [f64; 3], h: [f64; 3], r: f64) -> Option<f64> {
    let o = [c[0] - h[0], c[1] - h[1]];
    let qa = d[0] * d[0] + d[1] * d[1];
    if qa <= 0.0 {
        return Some(f64::MAX);
    }
    let qb = 2.0 * (o[0] * d[0] + o[1] * d[1]);
    let qc = o[0] * o[0] + o[1] * o[1] - r * r;
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return None;
    }
    Some((-qb + disc.sqrt()) / (2.0 * qa))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::world::green::GreenConfig;
    use crate::world::putter::sample;

    /// The value noise written out plainly, without the corner cache.
    fn value_noise(seed: u64, x: f64, y: f64, cell: f64) -> f32 {
        let fx = x / cell;
        let fy = y / cell;
        let (ix, iy) = (fx.floor(), fy.floor());
        let (tx, ty) = ((fx - ix) as f32, (fy - iy) as f32);
        let (ix, iy) = (ix as i64, iy as i64);
        let sx = tx * tx * (3.0 - 2.0 * tx);
        let sy = ty * ty * (3.0 - 2.0 * ty);
        let top = lattice(seed, ix, iy) + (lattice(seed, ix + 1, iy) - lattice(seed, ix, iy)) * sx;
        let bot = lattice(seed, ix, iy + 1)
            + (lattice(seed, ix + 1, iy + 1) - lattice(seed, ix, iy + 1)) * sx;
        top + (bot - top) * sy
    }

    #[test]
    fn round_to_i8_is_round_clamp_cast() {
        let mut vals = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            1.5,
            2.5,
            -2.5,
            126.5,
            127.49,
            127.5,
            -127.5,
            -128.7,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        vals.extend((0..20_000).map(|n| (n as f64 - 10_000.0) * 0.013_7));
        for v in vals {
            assert_eq!(round_to_i8(v), v.round().clamp(-127.0, 127.0) as i8, "{v}");
        }
    }

    #[test]
    fn noise_table_is_the_per_draw_formula() {
        for (seed, sigma) in [(0, 2.0), (7, 0.0), (11, 35.0), (3, f64::NAN)] {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6e6f_6973_6500_0005);
            let want: Vec<i8> = (0..1usize << NOISE_BITS)
                .map(|_| sample(&mut rng, sigma).round().clamp(-127.0, 127.0) as i8)
                .collect();
            assert!(
                noise_table(seed, sigma) == want,
                "seed {seed} sigma {sigma}"
            );
        }
    }

    #[test]
    fn floor_split_is_floor() {
        for v in [
            -3.0, -2.5, -1e-12, 0.0, 1e-12, 0.999_999, 1.0, 7.25, -1234.75, 1e15,
        ] {
            let (f, i) = floor_split(v);
            assert_eq!(f, v.floor(), "{v}");
            assert_eq!(i, v.floor() as i64, "{v}");
        }
    }

    #[test]
    fn cached_octave_matches_plain_value_noise_in_any_order() {
        let mut o = Octave::new(42, 6.0);
        // A row walked forwards, then backwards, then jumps.
        let mut pts: Vec<(f64, f64)> = (0..400)
            .map(|n| (-600.0 + n as f64 * 2.7, 1_234.5))
            .collect();
        pts.extend((0..400).rev().map(|n| (-600.0 + n as f64 * 3.1, -77.0)));
        pts.extend([
            (5_000.0, 9_000.0),
            (-4_999.9, -2_499.1),
            (0.0, 0.0),
            (5_000.0, 9_000.0),
        ]);
        for (x, y) in pts {
            let want = value_noise(42, x, y, 6.0);
            let got = o.at(x, y);
            assert!((want - got).abs() < 1e-5, "({x}, {y}): {got} vs {want}");
            assert!((-1.0..=1.0).contains(&got));
        }
    }

    #[test]
    fn stripe_table_matches_the_stripe_formula() {
        let w = crate::world::World::new(crate::world::WorldConfig::default()).unwrap();
        let r = Renderer::new(&w);
        for n in 0..2_000 {
            let x = -4_321.0 + n as f64 * 4.37;
            let want =
                0.035 * ((x * std::f64::consts::PI / 1000.0).sin() as f32).clamp(-0.7, 0.7) / 0.7;
            assert!((r.stripe(x) - want).abs() < 1e-5, "{x}");
        }
    }

    #[test]
    fn ray_hits_lie_on_the_hilly_surface() {
        let cfg = GreenConfig {
            amplitude_mm: 12.0,
            ..GreenConfig::default()
        };
        let green = Green::generate(&cfg, 5).unwrap();
        let c = [30.0, 100.0, 550.0];
        let mut hits = 0;
        for n in 0..200 {
            let a = n as f64 * 0.013;
            let d = [a.sin() * 0.3, 1.0, -0.04 - 0.002 * (n % 50) as f64];
            let Some(([x, y], grad)) = Renderer::hit_ground(&green, c, d) else {
                continue;
            };
            hits += 1;
            // The hit is on the ray (height there from its forward distance) ...
            let t = (y - c[1]) / d[1];
            assert!((c[0] + t * d[0] - x).abs() < 1e-6 * t.max(1.0));
            let z = c[2] + t * d[2];
            // ... and on the surface, to well under a millimetre ...
            let (h, g) = green.surface(x, y);
            assert!((z - h).abs() < 0.05, "ray {n}: z {z} surface {h}");
            // ... with the surface's slope for shading.
            assert!((g[0] - grad[0]).abs() < 2e-3 && (g[1] - grad[1]).abs() < 2e-3);
        }
        assert!(hits > 150, "{hits}");
    }

    #[test]
    fn interpolated_background_matches_pixel_by_pixel_ground() {
        for preset in LightingPreset::ALL {
            let mut cfg = crate::world::WorldConfig::default();
            cfg.render.lighting = preset.lighting();
            let mut w = crate::world::World::new(cfg).unwrap();
            w.set_robot_pose([100.0, 50.0], 0.4);
            let r = Renderer::new(&w).with_method(BackgroundMethod::RowSpans);
            let scene = Scene::of(&w);
            let bg = r.render_background(&scene, Side::Left);
            let cam = &r.cams[0];
            let c = w.robot_to_world(cam.pose.centre_mm);
            let (sh, ch) = w.heading_rad().sin_cos();
            let mut tex = Texture::new(r.seed);
            let wall = (r.cfg.lighting.fringe_grey * 1.1).min(235.0) as u8;
            let (mut off_by_one, mut worse) = (0usize, 0usize);
            for (n, ray) in r.rays[0].iter().enumerate() {
                let d = [
                    ch * ray[0] as f64 - sh * ray[1] as f64,
                    sh * ray[0] as f64 + ch * ray[1] as f64,
                    ray[2] as f64,
                ];
                let full = r
                    .ground_pixel(&scene, &mut tex, c, d)
                    .map_or(wall, |p| p.1.clamp(0.0, 255.0) as u8);
                match full.abs_diff(bg[n]) {
                    0 => {}
                    1 => off_by_one += 1,
                    _ => worse += 1,
                }
            }
            // Interpolating the slow terms moves a grey level across a rounding step now and
            // then; more than a level only where a span straddles an edge.
            assert!(off_by_one < bg.len() / 100, "{preset:?}: {off_by_one}");
            assert!(worse < 50, "{preset:?}: {worse}");
        }
    }
}
