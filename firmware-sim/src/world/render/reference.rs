//! The renderer as it was before the background and ball caches: every frame after a pose
//! change ray-casts the whole green again and every ball sample is worked out. Kept, unchanged
//! in what it draws, as the reference the faster [`super::Renderer`] is compared with bit for
//! bit (tests) and timed against (`cargo bench -p firmware-sim --bench render`); nothing else
//! should render with it.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::super::camera::{dot, PinholeCamera, Side};
use super::super::green::Green;
use super::super::putter::sample;
use super::super::World;
use super::{Frame, Lighting, RenderConfig, Scene};

pub(super) const NOISE_BITS: u32 = 20;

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
pub struct ReferenceRenderer {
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
    /// the thread budget, gives more with [`ReferenceRenderer::with_threads`].
    threads: usize,
}

fn mix(mut h: u64) -> u64 {
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^ (h >> 33)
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

impl ReferenceRenderer {
    /// A renderer for `world`'s cameras and render settings.
    pub fn new(world: &World) -> ReferenceRenderer {
        let cfg = world.config().render;
        let cams = *world.cameras();
        let rays = [Self::ray_table(&cams[0]), Self::ray_table(&cams[1])];
        let mut rng = ChaCha8Rng::seed_from_u64(world.config().seed ^ 0x6e6f_6973_6500_0005);
        let noise = (0..1usize << NOISE_BITS)
            .map(|_| {
                sample(&mut rng, cfg.noise_sigma)
                    .round()
                    .clamp(-127.0, 127.0) as i8
            })
            .collect();
        let l = cfg.lighting;
        let (se, ce) = l.sun_elevation_rad.sin_cos();
        let (sa, ca) = l.sun_azimuth_rad.sin_cos();
        ReferenceRenderer {
            cfg,
            cams,
            rays,
            noise,
            seed: world.config().seed,
            cache: [None, None],
            sun: [ce * ca, ce * sa, se],
            stripes: stripe_table(),
            threads: 1,
        }
    }

    /// Draw each background on up to `threads` threads (at least 1: the calling thread). Rows
    /// are independent, so frames are the same whatever the number. A caller that already
    /// runs one renderer per worker (`arnie sim --jobs N`) keeps 1, so N means N threads in all.
    pub fn with_threads(mut self, threads: usize) -> ReferenceRenderer {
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
        for (n, p) in pixels.iter_mut().enumerate() {
            let v = *p as i16 + self.noise[off.wrapping_add(n) & mask] as i16;
            *p = v.clamp(0, 255) as u8;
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
    /// weight of its fine detail: grey = base + gain · [`ReferenceRenderer::detail`].
    #[inline(always)]
    fn ground_terms(
        &self,
        world: &Scene,
        tex: &mut Texture,
        x: f64,
        y: f64,
        grad: [f64; 2],
    ) -> (Ground, f32, f32) {
        let l = &self.cfg.lighting;
        let [x0, x1, y0, y1] = world.green().config().extent_mm;
        // Lambert on the unit normal (−g, 1)/√(1 + g²), normalised so a level patch under
        // this sun has shading 1.
        let [gx, gy] = grad;
        let cos_in = (self.sun[2] - gx * self.sun[0] - gy * self.sun[1]).max(0.0);
        let lambert = cos_in / ((1.0 + gx * gx + gy * gy).sqrt() * self.sun[2].max(0.05));
        let shade = (l.ambient + (1.0 - l.ambient) * lambert) as f32;
        let c = l.texture_contrast as f32;
        if x < x0 || x > x1 || y < y0 || y > y1 {
            // The lab floor: its grain is the only texture.
            let lit = l.fringe_grey as f32 * shade;
            return (Ground::Fringe, lit, lit * c * 0.04);
        }
        let patch = 0.10 * tex.patch_large.at(x, y) + 0.05 * tex.patch_small.at(x, y);
        // Mowing stripes along +Y, a metre wide.
        let stripe = self.stripe(x);
        let lit = l.green_grey as f32 * shade;
        (
            Ground::Green,
            lit * (1.0 + c * (patch + stripe)),
            lit * c * 0.07,
        )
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
        if t0 > 60_000.0 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().recip() {
            return None;
        }
        Some((t0, slope))
    }

    /// From the tilt-plane hit, the hills (millimetres high) are added by two Newton steps on
    /// f(t) = c_z + t·d_z − tilt(p(t)) − hills(p(t)), whose tilt part is linear in t: the ray
    /// parameter of the hit and the surface gradient there.
    #[inline(always)]
    fn newton(green: &Green, c: [f64; 3], d: [f64; 3], t0: f64, slope: f64) -> (f64, [f64; 2]) {
        let tg = green.tilt_gradient();
        let mut t = t0;
        let mut grad = tg;
        for _ in 0..2 {
            let (x, y) = (c[0] + t * d[0], c[1] + t * d[1]);
            let [h, hx, hy] = green.hills_fast(x, y);
            let f = (t - t0) * slope - h as f64;
            let df = slope - hx as f64 * d[0] - hy as f64 * d[1];
            grad = [tg[0] + hx as f64, tg[1] + hy as f64];
            if df < -1e-9 {
                t -= f / df;
            }
        }
        (t, grad)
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
        let band = rows.div_ceil(threads).max(1) * w;
        if threads == 1 || w == 0 {
            self.render_rows(world, side, &self.rays[k], &mut out);
        } else {
            std::thread::scope(|scope| {
                for (rays, part) in self.rays[k].chunks(band).zip(out.chunks_mut(band)) {
                    scope.spawn(move || self.render_rows(world, side, rays, part));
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
        for (rays, row) in rays.chunks_exact(w).zip(out.chunks_exact_mut(w)) {
            let mut prev: Option<(usize, Option<GroundSample>)> = None;
            let mut a = 0;
            loop {
                let here = self.ground_pixel(world, &mut tex, c, dir(rays[a]));
                if let Some((_, g)) = here {
                    row[a] = grey(g);
                }
                let here = here.map(|h| h.0);
                if let Some((pa, before)) = prev {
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
                                row[i] = grey(base + gain * Self::detail(&mut tex, p.ground, x, y));
                            }
                        }
                        _ => {
                            for i in pa + 1..a {
                                if let Some((_, g)) =
                                    self.ground_pixel(world, &mut tex, c, dir(rays[i]))
                                {
                                    row[i] = grey(g);
                                }
                            }
                        }
                    }
                }
                prev = Some((a, here));
                if a + 1 >= w {
                    break;
                }
                a = (a + SPAN).min(w - 1);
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

    fn sub_ray(&self, world: &Scene, side: Side, i: f64, j: f64) -> [f64; 3] {
        world
            .robot()
            .dir_to_world(self.cams[side.index()].ray(i, j))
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
        for j in j0..=j1 {
            for i in i0..=i1 {
                let mut sum = 0f32;
                let mut inside = 0u32;
                for sj in 0..s {
                    for si in 0..s {
                        let u = i as f64 - 0.5 + (si as f64 + 0.5) * inv;
                        let v = j as f64 - 0.5 + (sj as f64 + 0.5) * inv;
                        let d = self.sub_ray(world, side, u, v);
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
        for j in j0..=j1 {
            for i in i0..=i1 {
                let mut sum = 0f64;
                let mut hits = 0u32;
                for sj in 0..s {
                    for si in 0..s {
                        let u = i as f64 - 0.5 + (si as f64 + 0.5) * inv;
                        let v = j as f64 - 0.5 + (sj as f64 + 0.5) * inv;
                        let d = self.sub_ray(world, side, u, v);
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
