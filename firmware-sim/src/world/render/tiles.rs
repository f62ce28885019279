//! The green's appearance in its own coordinates, worked out once per green and reused for
//! every pose: what makes the first frame after the base moves cheap.
//!
//! Everything in a green pixel's grey but where its ray lands is independent of the pose: the
//! shading of the surface's normal, the light and dark patches, the mowing stripes and the
//! fine grass grain. The green is cut into tiles of 16 × 16 grain cells (96 mm square); a tile
//! holds the green's grey at the corners of its grain cells: the grain's value there (the same
//! hashed values [`super::Octave`] draws) times the detail weight, plus the base grey, both of
//! those worked out on nodes 24 mm apart and bilinear between them. A pixel's grey is its
//! cell's corners smoothed between as [`super::Octave`] smooths the grain; the base terms,
//! which change over tens of centimetres, are then smoothed rather than bilinear across the
//! 6 mm cell, a difference well under a grey level (`tests/world_render.rs` holds the frames
//! to the reference renderer's within a grey level). Tiles are filled the first time a ray
//! lands on them, by whichever thread draws that row: filling is a pure function of the tile,
//! so frames are the same whatever the order or the number of threads.
//!
//! A new pose then costs, per pixel, the ray's closed-form hit on the tilt plane, the hills'
//! lift of that hit interpolated from a grid of Newton-refined samples (8 pixels apart along a
//! row; 8 rows apart near the robot, every row far out), and one tile read of four corners. A
//! row is drawn in four passes over arrays — hits, places in the tiles, tile reads, the greys
//! smoothed from the corners read — all but the reads branch-free in single precision so they
//! vectorise, the reads alone and independent of each other so they overlap (neighbouring
//! pixels mostly read the same tile, which is looked up once for them). Most of a frame's time
//! is those reads, which far out meet tiles no row before touched. Each lift sample row takes
//! its Newton steps one at a time across the whole row, for the same reason: the samples'
//! reads of the hills overlap. The lab floor beyond the green has no hills, so its rays meet
//! the bare tilt exactly and only its grain is read per pixel, as before.

use std::sync::{Arc, OnceLock};

use super::super::camera::Side;
use super::super::green::Green;
use super::{floor_split, lattice, Renderer, Scene, Texture};

/// Grain cells along a tile's edge.
const TILE_CELLS: i64 = 16;
/// Lattice values along a tile's edge (its cells' corners).
const LAT: usize = TILE_CELLS as usize + 1;
/// Grain cells between base nodes.
const NODE_CELLS: usize = 4;
/// Base nodes along a tile's edge.
const NODES: usize = TILE_CELLS as usize / NODE_CELLS + 1;
/// Grain cell edge, mm: the fine octave's lattice ([`Texture::new`]).
const GRAIN_MM: f64 = 6.0;
/// Pixels between the hill-lift samples of a frame along a row, and at most between its
/// sample rows.
const LIFT_GRID: usize = 8;
/// Ground distance (mm, on the tilt plane down the middle column) that the rows between two
/// lift sample rows may span: far out, where a row of pixels spans centimetres of green, every
/// row is sampled, since the hills' lift moves the hit by many grain cells there. Chosen by
/// the agreement with the reference renderer: at 64 mm 99.95 % or more of the pixels of the
/// test frames are within a grey level of it, at 200 mm 99.8 %, with lift rows 8 apart
/// everywhere 95 %.
const LIFT_SPAN_MM: f64 = 64.0;
/// At most this many tile slots (a green of about 19,000 m² at 96 mm tiles); a green larger
/// than that is drawn by the row-span method instead.
const MAX_SLOTS: usize = 1 << 21;
/// Grain cell indices stay below this in size, so single precision holds them exactly (and
/// a hit point to a micrometre or so): a green reaching farther than 25 km from the origin is
/// drawn by the row-span method instead.
const MAX_CELL: i64 = 1 << 22;

/// 1.5 · 2²³: a single-precision value below 2²² in size plus this lies in [2²³, 2²⁴), where
/// the spacing of representable values is 1, so the sum is the value rounded to an integer.
const ROUNDER: f32 = 12_582_912.0;

/// `v.floor()` and its integer, exact for |v| < 2²² (the grain cells' range, [`MAX_CELL`]),
/// by adds, compares and bit moves only, so a loop of them vectorises (a float-to-int cast
/// saturates, which keeps it scalar). Any other `v`, NaN too, gives an integer of at least
/// 2²² in size, off the tiles.
#[inline(always)]
fn floor_small(v: f32) -> (f32, i32) {
    let big = v + ROUNDER;
    let near = big - ROUNDER;
    let i = (big.to_bits() as i32).wrapping_sub(ROUNDER.to_bits() as i32);
    let below = (near > v) as i32;
    (near - below as f32, i - below)
}

/// `v` as a grey level: clamped to 0–255 and truncated, as `v.clamp(0.0, 255.0) as u8` does
/// for any `v` not NaN (NaN gives 0), but by compares and adds only ([`floor_small`]), so a
/// loop of them vectorises.
#[inline(always)]
#[allow(
    clippy::manual_clamp,
    reason = "`max` first takes NaN to 0, which `clamp` keeps"
)]
fn grey_level(v: f32) -> u8 {
    floor_small(v.max(0.0).min(255.0)).1 as u8
}

/// One tile: the green's grey at its grain lattice's corners, the grain's hashed value
/// there weighted and added to the base grey, both bilinear between the base nodes.
#[derive(Clone)]
struct Tile {
    grey: [f32; LAT * LAT],
}

/// The tiles of one green under one lighting, filled as rays reach them.
#[derive(Clone)]
pub(super) struct GreenTiles {
    green: Arc<Green>,
    /// Lattice index of the grain cell holding the green's low corner.
    a0: i64,
    b0: i64,
    /// Grain cells across the green.
    na: i64,
    nb: i64,
    /// Tiles across the green (along X).
    tp: usize,
    tiles: Vec<OnceLock<Box<Tile>>>,
}

impl std::fmt::Debug for GreenTiles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GreenTiles")
            .field("slots", &self.tiles.len())
            .field("filled", &self.filled())
            .finish()
    }
}

/// One sample ray of a lift row ([`Renderer::lift_row`]): its world direction, its tilt-plane
/// hit parameter and slope (`t0` NaN where it meets no ground), and its Newton iterate.
#[derive(Debug, Clone, Copy)]
struct LiftRay {
    d: [f64; 3],
    t0: f64,
    slope: f64,
    t: f64,
}

/// A row's points on the green located in the tiles ([`GreenTiles::locate_row`]), one
/// array per field so the row's locating vectorises.
#[derive(Debug, Clone, Default)]
struct Spots {
    /// The tile's slot.
    slot: Vec<u32>,
    /// The grain cell's low corner in the tile's lattice (column + [`LAT`] × row).
    corner: Vec<u16>,
    /// The point's place in its grain cell.
    tx: Vec<f32>,
    ty: Vec<f32>,
}

impl Spots {
    fn new(w: usize) -> Spots {
        Spots {
            slot: vec![0; w],
            corner: vec![0; w],
            tx: vec![0.0; w],
            ty: vec![0.0; w],
        }
    }
}

impl GreenTiles {
    /// Empty tiles over `green`'s extent, or `None` if it would need more than
    /// [`MAX_SLOTS`] of them or reach beyond [`MAX_CELL`] grain cells from the origin.
    pub(super) fn new(green: Arc<Green>) -> Option<GreenTiles> {
        let [x0, x1, y0, y1] = green.config().extent_mm;
        let inv = 1.0 / GRAIN_MM;
        let cell = |v: f64| floor_split(v * inv).1;
        let (a0, b0) = (cell(x0), cell(y0));
        let (na, nb) = (cell(x1) - a0 + 1, cell(y1) - b0 + 1);
        let fits = |a: i64, n: i64| n > 0 && a.abs() < MAX_CELL && (a + n).abs() < MAX_CELL;
        if !(fits(a0, na) && fits(b0, nb)) {
            return None;
        }
        let tp = (na as usize).div_ceil(TILE_CELLS as usize);
        let tq = (nb as usize).div_ceil(TILE_CELLS as usize);
        let slots = tp.checked_mul(tq).filter(|&n| n <= MAX_SLOTS)?;
        Some(GreenTiles {
            green,
            a0,
            b0,
            na,
            nb,
            tp,
            tiles: (0..slots).map(|_| OnceLock::new()).collect(),
        })
    }

    /// Whether these are the tiles of `green`.
    pub(super) fn of(&self, green: &Arc<Green>) -> bool {
        Arc::ptr_eq(&self.green, green)
    }

    /// Tiles filled so far.
    pub(super) fn filled(&self) -> usize {
        self.tiles.iter().filter(|t| t.get().is_some()).count()
    }

    /// Work out tile `slot` (at tile column `p`, row `q`).
    fn fill(&self, r: &Renderer, p: i64, q: i64) -> Tile {
        let fine = r.seed ^ 0x11;
        let (a, b) = (self.a0 + p * TILE_CELLS, self.b0 + q * TILE_CELLS);
        let tg = self.green.tilt_gradient();
        let mut tex = Texture::new(r.seed);
        let mut terms = [[0.0f32; 2]; NODES * NODES];
        for l in 0..NODES {
            for k in 0..NODES {
                let x = (a + (k * NODE_CELLS) as i64) as f64 * GRAIN_MM;
                let y = (b + (l * NODE_CELLS) as i64) as f64 * GRAIN_MM;
                let [_, hx, hy] = self.green.hills_fast(x, y);
                let shade = r.shade([tg[0] + hx as f64, tg[1] + hy as f64]);
                let (base, gain) = r.green_terms(&mut tex, x, y, shade);
                terms[k + NODES * l] = [base, gain];
            }
        }
        let mut t = Tile {
            grey: [0.0; LAT * LAT],
        };
        for n in 0..LAT {
            for m in 0..LAT {
                // The base terms bilinear between the nodes around this corner.
                let (k, l) = (
                    (m / NODE_CELLS).min(NODES - 2),
                    (n / NODE_CELLS).min(NODES - 2),
                );
                let u = (m - k * NODE_CELLS) as f32 * (1.0 / NODE_CELLS as f32);
                let v = (n - l * NODE_CELLS) as f32 * (1.0 / NODE_CELLS as f32);
                let i = k + NODES * l;
                let (p00, p10, p01, p11) = (
                    terms[i],
                    terms[i + 1],
                    terms[i + NODES],
                    terms[i + NODES + 1],
                );
                let bil = |e: usize| {
                    let top = p00[e] + (p10[e] - p00[e]) * u;
                    let bot = p01[e] + (p11[e] - p01[e]) * u;
                    top + (bot - top) * v
                };
                let grain = lattice(fine, a + m as i64, b + n as i64);
                t.grey[m + LAT * n] = bil(0) + bil(1) * grain;
            }
        }
        t
    }

    /// Where each point (`xs[i]`, `ys[i]`) on the green lies in the tiles, into `spots`:
    /// its slot, its grain cell in the tile and its place in that cell (0–1 each way); a
    /// point of kind 2 (on the green) that is off the tiles becomes kind 1 (the floor).
    /// Branch-free single precision over slices of one length, so it vectorises: hit points
    /// within 60 m are kept to well under a micrometre.
    fn locate_row(&self, xs: &[f32], ys: &[f32], kinds: &mut [u8], spots: &mut Spots) {
        let n = xs.len().min(ys.len()).min(kinds.len());
        let (xs, ys, kinds) = (&xs[..n], &ys[..n], &mut kinds[..n]);
        let slots = &mut spots.slot[..n];
        let corners = &mut spots.corner[..n];
        let txs = &mut spots.tx[..n];
        let tys = &mut spots.ty[..n];
        let inv = (1.0 / GRAIN_MM) as f32;
        let (a0, b0) = (self.a0 as i32, self.b0 as i32);
        let (na, nb) = (self.na as i32, self.nb as i32);
        let tp = self.tp as u32;
        let shift = TILE_CELLS.trailing_zeros();
        let mask = TILE_CELLS as i32 - 1;
        for i in 0..n {
            let (fx, fy) = (xs[i] * inv, ys[i] * inv);
            let (flx, ix) = floor_small(fx);
            let (fly, iy) = floor_small(fy);
            let (a, b) = (ix - a0, iy - b0);
            let on = (a >= 0) & (b >= 0) & (a < na) & (b < nb);
            let (a, b) = (a.max(0), b.max(0));
            slots[i] = ((b >> shift) as u32)
                .wrapping_mul(tp)
                .wrapping_add((a >> shift) as u32);
            corners[i] = ((a & mask) + LAT as i32 * (b & mask)) as u16;
            txs[i] = fx - flx;
            tys[i] = fy - fly;
            kinds[i] = kinds[i].min(1 + on as u8);
        }
    }

    /// The tile in `slot`, filled first if no ray reached it before; `None` off the tiles.
    #[inline(always)]
    fn tile(&self, r: &Renderer, slot: u32) -> Option<&Tile> {
        let slot = slot as usize;
        let cell = self.tiles.get(slot)?;
        Some(match cell.get() {
            Some(t) => t,
            None => cell.get_or_init(|| {
                let p = (slot % self.tp) as i64;
                let q = (slot / self.tp) as i64;
                Box::new(self.fill(r, p, q))
            }),
        })
    }
}

impl Tile {
    /// The greys at the corners of the grain cell whose low corner is `corner`.
    #[inline(always)]
    fn corners(&self, corner: u16) -> [f32; 4] {
        let n = (corner as usize).min(LAT * (LAT - 1) - 2);
        let g = &self.grey[n..n + LAT + 2];
        [g[0], g[1], g[LAT], g[LAT + 1]]
    }

    /// Grey at place (`tx`, `ty`) in a grain cell of corner greys `q` ([`Tile::corners`]):
    /// the corners smoothed between as [`super::Octave::at`] smooths the grain.
    #[inline(always)]
    fn smooth(q: [f32; 4], tx: f32, ty: f32) -> f32 {
        let [ca, cb, cc, cd] = q;
        let sx = tx * tx * (3.0 - 2.0 * tx);
        let sy = ty * ty * (3.0 - 2.0 * ty);
        let top = ca + (cb - ca) * sx;
        let bot = cc + (cd - cc) * sx;
        top + (bot - top) * sy
    }
}

impl Renderer {
    /// The rows of `side`'s image whose hill lift is sampled (ascending, the first and the
    /// last row among them): every [`LIFT_GRID`]th row near the robot, every row where the
    /// rows in between would span more than [`LIFT_SPAN_MM`] of ground.
    fn lift_rows(&self, world: &Scene, side: Side) -> Vec<usize> {
        let k = side.index();
        let cam = &self.cams[k];
        let (w, h) = (
            cam.intrinsics.width as usize,
            cam.intrinsics.height as usize,
        );
        let c = world.robot_to_world(cam.pose.centre_mm);
        let (sh, ch) = world.heading_rad().sin_cos();
        let tg = world.green().tilt_gradient();
        // Where the middle column's ray of row j meets the tilt plane.
        let hit = |j: usize| -> Option<[f64; 2]> {
            let r = self.rays[k][j * w + w / 2];
            let d = [
                ch * r[0] as f64 - sh * r[1] as f64,
                sh * r[0] as f64 + ch * r[1] as f64,
                r[2] as f64,
            ];
            let (t0, _) = Self::tilt_hit(tg, c, d)?;
            Some([c[0] + t0 * d[0], c[1] + t0 * d[1]])
        };
        let mut rows = Vec::with_capacity(h / LIFT_GRID + 2);
        if w == 0 || h == 0 {
            return rows;
        }
        let mut j = 0;
        loop {
            rows.push(j);
            if j + 1 >= h {
                break;
            }
            let step = match (hit(j), hit(j + 1)) {
                (Some(p), Some(q)) => {
                    let per_row = (p[0] - q[0]).hypot(p[1] - q[1]);
                    (LIFT_SPAN_MM / per_row).clamp(1.0, LIFT_GRID as f64) as usize
                }
                _ => 1,
            };
            j = (j + step).min(h - 1);
        }
        rows
    }

    /// The green's hills' lift (hit ray parameter over that of the tilt plane) along one
    /// sample row `j` of the lift grid, at columns 0, [`LIFT_GRID`], … and the last; 1 where
    /// the ray meets no ground (the pixels there find that out themselves). [`Renderer::newton`]
    /// for each sample, a step at a time over the whole row, so that the samples' reads of
    /// the hills overlap instead of each waiting on the one before.
    fn lift_row(
        &self,
        world: &Scene,
        side: Side,
        j: usize,
        out: &mut Vec<f64>,
        rays: &mut Vec<LiftRay>,
    ) {
        let k = side.index();
        let cam = &self.cams[k];
        let w = cam.intrinsics.width as usize;
        let c = world.robot_to_world(cam.pose.centre_mm);
        let (sh, ch) = world.heading_rad().sin_cos();
        let green = world.green();
        let tg = green.tilt_gradient();
        rays.clear();
        let mut i = 0;
        loop {
            let r = self.rays[k][j * w + i];
            let d = [
                ch * r[0] as f64 - sh * r[1] as f64,
                sh * r[0] as f64 + ch * r[1] as f64,
                r[2] as f64,
            ];
            rays.push(match Self::tilt_hit(tg, c, d) {
                Some((t0, slope)) => LiftRay {
                    d,
                    t0,
                    slope,
                    t: t0,
                },
                None => LiftRay {
                    d,
                    t0: f64::NAN,
                    slope: 0.0,
                    t: f64::NAN,
                },
            });
            if i + 1 >= w {
                break;
            }
            i = (i + LIFT_GRID).min(w - 1);
        }
        for _ in 0..2 {
            for r in rays.iter_mut().filter(|r| !r.t0.is_nan()) {
                r.t = Self::newton_step(green, c, r.d, r.t0, r.slope, r.t).0;
            }
        }
        out.clear();
        out.extend(
            rays.iter()
                .map(|r| if r.t0.is_nan() { 1.0 } else { r.t / r.t0 }),
        );
    }

    /// The green (without the cup) on whole rows from the green's tiles: `rays` and `out`
    /// hold the same rows, the first of them row `j_first` of the image.
    pub(super) fn render_rows_tiled(
        &self,
        world: &Scene,
        side: Side,
        tiles: &GreenTiles,
        j_first: usize,
        rays: &[[f32; 3]],
        out: &mut [u8],
    ) {
        let cam = &self.cams[side.index()];
        let w = cam.intrinsics.width as usize;
        if w == 0 {
            return;
        }
        let c = world.robot_to_world(cam.pose.centre_mm);
        let (sh, ch) = world.heading_rad().sin_cos();
        let tg = world.green().tilt_gradient();
        let [x0, x1, y0, y1] = world.green().config().extent_mm;
        let (fringe_base, fringe_gain) = self.fringe_terms(self.shade(tg));
        let mut tex = Texture::new(self.seed);
        let grey = |v: f32| v.clamp(0.0, 255.0) as u8;
        let (mut top, mut bot) = (Vec::new(), Vec::new());
        let mut lift_rays = Vec::new();
        let mut sample_rows = (usize::MAX, usize::MAX);
        let lift_rows = self.lift_rows(world, side);
        if lift_rows.is_empty() {
            return;
        }
        // Index in `lift_rows` of the first sample row below the current row.
        let mut next = 0;
        let mut lift = vec![1.0f32; w];
        let (mut xs, mut ys, mut t0s) = (vec![0.0f32; w], vec![0.0f32; w], vec![0.0f32; w]);
        let mut kinds = vec![0u8; w];
        let mut spots = Spots::new(w);
        let (mut ca, mut cb) = (vec![0.0f32; w], vec![0.0f32; w]);
        let (mut cc, mut cd) = (vec![0.0f32; w], vec![0.0f32; w]);
        let mut floor: Vec<usize> = Vec::with_capacity(w);
        // Single precision from here: the frame's constants, the camera centre and the tilt.
        let (chf, shf) = (ch as f32, sh as f32);
        let [cx, cy] = [c[0] as f32, c[1] as f32];
        let [tgx, tgy] = [tg[0] as f32, tg[1] as f32];
        let num = (tg[0] * c[0] + tg[1] * c[1] - c[2]) as f32;
        let [x0f, x1f, y0f, y1f] = [x0 as f32, x1 as f32, y0 as f32, y1 as f32];
        for (n, (rays, row)) in rays
            .chunks_exact(w)
            .zip(out.chunks_exact_mut(w))
            .enumerate()
        {
            let j = j_first + n;
            // The lift grid's rows above and below this one.
            while next < lift_rows.len() - 1 && lift_rows[next] <= j {
                next += 1;
            }
            let js1 = lift_rows[next];
            let js0 = if js1 > j { lift_rows[next - 1] } else { js1 };
            if sample_rows != (js0, js1) {
                if sample_rows.1 == js0 {
                    std::mem::swap(&mut top, &mut bot);
                } else {
                    self.lift_row(world, side, js0, &mut top, &mut lift_rays);
                }
                self.lift_row(world, side, js1, &mut bot, &mut lift_rays);
                sample_rows = (js0, js1);
            }
            let fj = if js1 > js0 {
                (j - js0) as f64 / (js1 - js0) as f64
            } else {
                0.0
            };
            // This row's lift at every pixel, linear between the grid's columns: whole
            // spans of the grid in fixed-length runs, the last (shorter) span alone.
            for (s, pair) in top.windows(2).zip(bot.windows(2)).enumerate() {
                let (pa, pb) = (pair.0, pair.1);
                let a = pa[0] + (pb[0] - pa[0]) * fj;
                let b = pa[1] + (pb[1] - pa[1]) * fj;
                let i0 = s * LIFT_GRID;
                let i1 = (i0 + LIFT_GRID).min(w - 1);
                if i1 - i0 == LIFT_GRID {
                    let (a, d) = (a as f32, ((b - a) / LIFT_GRID as f64) as f32);
                    let run: &mut [f32; LIFT_GRID] = match (&mut lift[i0..i1]).try_into() {
                        Ok(r) => r,
                        Err(_) => continue,
                    };
                    for (k, l) in run.iter_mut().enumerate() {
                        *l = a + d * k as f32;
                    }
                    lift[i1] = b as f32;
                } else {
                    let inv = 1.0 / (i1 - i0) as f64;
                    for (i, l) in lift[i0..=i1].iter_mut().enumerate() {
                        *l = (a + (b - a) * (i as f64 * inv)) as f32;
                    }
                }
            }
            // Pass 1, branch-free so it vectorises: every pixel's hit on the tilt plane,
            // lifted onto the hills, and whether it lands on ground at all (a ray that runs
            // off towards the horizon or beyond 60 m keeps the wall's grey).
            for (i, ray) in rays.iter().enumerate() {
                let d = [
                    chf * ray[0] - shf * ray[1],
                    shf * ray[0] + chf * ray[1],
                    ray[2],
                ];
                let slope = d[2] - tgx * d[0] - tgy * d[1];
                let t0 = num / slope;
                let n = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let hit = (d[2] < -1e-4) & (slope < -1e-9) & (t0 * t0 * n <= 3.6e9);
                let t = t0 * lift[i];
                let (x, y) = (cx + t * d[0], cy + t * d[1]);
                let on = (x >= x0f) & (x <= x1f) & (y >= y0f) & (y <= y1f);
                xs[i] = x;
                ys[i] = y;
                t0s[i] = t0;
                kinds[i] = hit as u8 * (1 + on as u8);
            }
            // Pass 2: where each pixel lies in the tiles (arithmetic only, so that the tile
            // reads of the next pass are independent of each other and overlap).
            tiles.locate_row(&xs, &ys, &mut kinds, &mut spots);
            // Pass 3: each green pixel's four cell corners from its tile (neighbouring pixels
            // mostly fall in the same tile: the last one found is kept), one array per corner;
            // a pixel off the tiles becomes floor, and the floor's pixels are listed. Only the
            // reads here, so they overlap one another.
            let mut last: Option<(u32, &Tile)> = None;
            floor.clear();
            for i in 0..w {
                match kinds[i] {
                    2 => {}
                    1 => {
                        floor.push(i);
                        continue;
                    }
                    _ => continue,
                }
                let slot = spots.slot[i];
                let tile = match last {
                    Some((s, t)) if s == slot => Some(t),
                    _ => tiles.tile(self, slot),
                };
                match tile {
                    Some(t) => {
                        last = Some((slot, t));
                        let q = t.corners(spots.corner[i]);
                        (ca[i], cb[i], cc[i], cd[i]) = (q[0], q[1], q[2], q[3]);
                    }
                    None => {
                        kinds[i] = 1;
                        floor.push(i);
                    }
                }
            }
            // Pass 4, branch-free so it vectorises: the green pixels' greys from their
            // corners.
            for (i, px) in row.iter_mut().enumerate() {
                let q = [ca[i], cb[i], cc[i], cd[i]];
                let v = grey_level(Tile::smooth(q, spots.tx[i], spots.ty[i]));
                *px = if kinds[i] == 2 { v } else { *px };
            }
            // The lab floor has no hills: the ray meets the bare tilt.
            for &i in &floor {
                let d = rays[i];
                let d = [chf * d[0] - shf * d[1], shf * d[0] + chf * d[1]];
                let (x, y) = (cx + t0s[i] * d[0], cy + t0s[i] * d[1]);
                row[i] = grey(fringe_base + fringe_gain * tex.fringe.at(x as f64, y as f64));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grey_level_is_the_clamped_cast() {
        let mut vs = vec![
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.0,
            255.0,
            254.999_98,
            255.000_02,
            1e30,
            -1e30,
        ];
        // Every step of 1/256 over −8 to 264, and each integer's neighbours.
        vs.extend((-2048..67_584).map(|n| n as f32 / 256.0));
        for n in -4..260 {
            let v = n as f32;
            vs.extend([v.next_down(), v, v.next_up()]);
        }
        for v in vs {
            let want = if v.is_nan() {
                0
            } else {
                v.clamp(0.0, 255.0) as u8
            };
            assert_eq!(grey_level(v), want, "{v}");
        }
    }

    #[test]
    fn floor_small_is_floor_within_the_grain_range_and_off_the_tiles_beyond() {
        let edge = MAX_CELL as f32;
        let mut vs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            2.5,
            -2.5,
            0.999_999_9,
            -0.999_999_9,
        ];
        vs.extend([
            1e-30,
            -1e-30,
            edge - 1.0,
            1.0 - edge,
            edge - 0.5,
            0.5 - edge,
        ]);
        let mut x: u32 = 0x9e37_79b9;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            // Spread over the binades below 2^22, either sign.
            let mag = (x >> 8) as f32 / (1u32 << 24) as f32 * 2f32.powi((x % 23) as i32);
            vs.push(if x & 1 == 0 { mag } else { -mag });
        }
        for v in vs {
            assert!(v.abs() < edge);
            let (f, i) = floor_small(v);
            assert_eq!(f, v.floor(), "{v}");
            assert_eq!(i, v.floor() as i32, "{v}");
        }
        let beyond = [
            edge,
            -edge,
            3e7,
            -3e7,
            1e30,
            -1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        for v in beyond.into_iter().chain([f32::NAN]) {
            let (_, i) = floor_small(v);
            assert!(i.unsigned_abs() >= MAX_CELL as u32, "{v}: {i}");
        }
    }
}
