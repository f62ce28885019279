//! The putting green: a seeded height field of small hills and valleys on a slight tilt, and the
//! Stimpmeter reading that sets how fast a rolling ball slows down.
//!
//! Heights are in millimetres above the plane z = 0 through the robot's power-on position. The
//! hills are Gaussian bumps of random sign, precomputed on a regular grid (height and analytic
//! gradient per node, bilinear between nodes) so that the ball physics and the renderer both read
//! the surface in a few nanoseconds. Tiers and false fronts (smooth tanh steps across a line,
//! [`TierConfig`]) are added into the same grid. Outside the grid the green continues as the
//! bare tilt.

use std::sync::OnceLock;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Standard gravity, mm/s².
pub const G_MM_S2: f64 = 9_806.65;

/// The Stimpmeter's release speed: the ball leaves the ramp at 1.83 m/s (USGA).
pub const STIMPMETER_RELEASE_MM_S: f64 = 1_830.0;

/// Millimetres in one foot.
pub const MM_PER_FT: f64 = 304.8;

/// What the green looks like to a ball. Defaults describe a lab putting green like the seed's:
/// a medium-fast surface (Stimp 10 ft) with gentle undulations — hills and hollows of about
/// ±4 mm over half a metre, local slopes up to about 1 % — on a 0.15 % overall fall (1.5 mm per
/// metre: an indoor carpet green laid on a floor). A 4 m putt breaks by a few centimetres,
/// enough to miss a 108 mm cup when it is ignored, and the same on every try from the same spot,
/// so feedback can learn it. This is the green `arnie play` and `arnie sim` play by default,
/// where the seed's 54 / 76 / 92 % (first try / within two / within three at 120–220 in) are
/// reproduced; [`GreenConfig::outdoor`] breaks more. Amplitude and tilt are the knobs.
#[derive(Debug, Clone, PartialEq)]
pub struct GreenConfig {
    /// Peak height of a typical hill or depth of a valley, mm. Each bump draws its amplitude
    /// uniformly from 0.5–1.5 × this, with a random sign.
    pub amplitude_mm: f64,
    /// Typical hill radius (Gaussian σ), mm. Each bump draws from 0.6–1.4 × this.
    pub hill_size_mm: f64,
    /// Hills and valleys per square metre of green.
    pub hill_density_per_m2: f64,
    /// Overall tilt of the green as a gradient (rise over run): 0.006 = 0.6 %.
    pub tilt: f64,
    /// Direction the green falls towards (downhill), radians from +X towards +Y in the world
    /// frame. `None` draws it from the seed.
    pub tilt_downhill_rad: Option<f64>,
    /// Stimpmeter reading, feet: how far a ball released at 1.83 m/s rolls on the flat.
    pub stimpmeter_ft: f64,
    /// Area the hills cover, world frame, mm: `[x_min, x_max, y_min, y_max]`.
    pub extent_mm: [f64; 4],
    /// Grid spacing of the precomputed height field, mm.
    pub grid_mm: f64,
    /// Tiers, ridges and false fronts: smooth steps in the surface across a line (none on the
    /// lab, outdoor and flat greens).
    pub tiers: Vec<TierConfig>,
}

/// A smooth step in the green across a straight line: the surface rises by `rise_mm` from one
/// side to the other as `rise/2 · (1 + tanh(s / half_width))`, `s` the signed distance from the
/// line along its uphill normal. The steepest slope, at the line, is `rise / (2 · half_width)`.
/// A two-level green's tier is a rise of a few centimetres over a metre or two; a false front
/// is a short steep rise at the green's front edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TierConfig {
    /// Height gained across the step, mm (negative: it falls).
    pub rise_mm: f64,
    /// Half the width of the step (the tanh's scale), mm.
    pub half_width_mm: f64,
    /// The uphill normal's direction, radians from +X towards +Y; `None` draws it from the seed.
    pub uphill_rad: Option<f64>,
    /// The line's signed distance from the origin along the uphill normal, mm; `None` draws a
    /// line through a point of the central square metres of the putting area from the seed.
    pub offset_mm: Option<f64>,
}

/// One generated step (see [`TierConfig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tier {
    pub rise_mm: f64,
    pub half_width_mm: f64,
    /// Unit uphill normal.
    pub normal: [f64; 2],
    /// Signed distance of the line from the origin along `normal`, mm.
    pub offset_mm: f64,
}

impl Tier {
    /// Height (mm) and gradient of the step at (x, y).
    #[inline]
    pub fn surface(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        let s = (x * self.normal[0] + y * self.normal[1] - self.offset_mm) / self.half_width_mm;
        let t = s.tanh();
        let h = 0.5 * self.rise_mm * (1.0 + t);
        let d = 0.5 * self.rise_mm * (1.0 - t * t) / self.half_width_mm;
        (h, [d * self.normal[0], d * self.normal[1]])
    }
}

impl Default for GreenConfig {
    fn default() -> Self {
        GreenConfig {
            amplitude_mm: 4.0,
            hill_size_mm: 550.0,
            hill_density_per_m2: 0.35,
            tilt: 0.0015,
            tilt_downhill_rad: None,
            stimpmeter_ft: 10.0,
            extent_mm: [-5_000.0, 5_000.0, -2_500.0, 11_000.0],
            grid_mm: 25.0,
            tiers: Vec::new(),
        }
    }
}

impl GreenConfig {
    /// A strongly breaking green, like an outdoor practice green with real contours: ±12 mm
    /// hills on a 0.6 % tilt. First putts from 120–220 in mostly miss on the break.
    pub fn outdoor() -> Self {
        GreenConfig {
            amplitude_mm: 12.0,
            tilt: 0.006,
            ..GreenConfig::default()
        }
    }

    /// A green like those the professional tours putt on: fast, Stimp 11.5 ft, on a 1.2 % fall
    /// with undulations over metres (±10 mm hills of 1.6 m σ, adding up to about 0.4 %), a tier
    /// crossing the putting area (40 mm over a 2 m wide step: 2 % at its steepest, 3 % where it
    /// adds to the fall) and a false front at the front edge (50 mm over 1 m: 5 %).
    ///
    /// Speeds: USGA Stimpmeter guidance calls 10.5 ft fast for regular play, and tournament
    /// greens run 11–13 ft (J. Lemons, "Putting Green Speeds, Slopes, and 'Non-Conforming'
    /// Hole Locations", USGA Green Section Record, 2008). Slopes: the same paper's chart of
    /// maximum slope against green speed puts the recommended limit for hole locations at
    /// about 1.5° (2.6 %) at 11–12 ft, with steeper slopes away from the holes; putting
    /// surfaces on tour are typically graded at 1–3 %, steeper only at tiers and false fronts.
    pub fn tour() -> Self {
        GreenConfig {
            amplitude_mm: 10.0,
            hill_size_mm: 1_600.0,
            hill_density_per_m2: 0.08,
            tilt: 0.012,
            stimpmeter_ft: 11.5,
            tiers: vec![
                // The tier: somewhere across the middle of the putting area, any direction.
                TierConfig {
                    rise_mm: 40.0,
                    half_width_mm: 1_000.0,
                    uphill_rad: None,
                    offset_mm: None,
                },
                // The false front: the green's front edge (behind the robot's power-on spot),
                // rising onto the green towards +Y.
                TierConfig {
                    rise_mm: 50.0,
                    half_width_mm: 500.0,
                    uphill_rad: Some(std::f64::consts::FRAC_PI_2),
                    offset_mm: Some(-1_800.0),
                },
            ],
            ..GreenConfig::default()
        }
    }

    /// A billiard-table green: no hills, no tilt, same speed.
    pub fn flat() -> Self {
        GreenConfig {
            amplitude_mm: 0.0,
            hill_density_per_m2: 0.0,
            tilt: 0.0,
            tilt_downhill_rad: Some(0.0),
            ..GreenConfig::default()
        }
    }

    /// A plane of constant slope `tilt` falling towards `downhill_rad`: for tests of the slope
    /// physics.
    pub fn plane(tilt: f64, downhill_rad: f64) -> Self {
        GreenConfig {
            tilt,
            tilt_downhill_rad: Some(downhill_rad),
            ..GreenConfig::flat()
        }
    }

    /// Deceleration of a ball rolling on the flat: a = v²/(2S), v = 1.83 m/s, S the reading.
    pub fn rolling_resistance_mm_s2(&self) -> f64 {
        let s = self.stimpmeter_ft * MM_PER_FT;
        STIMPMETER_RELEASE_MM_S * STIMPMETER_RELEASE_MM_S / (2.0 * s)
    }

    fn check(&self) -> Result<(), &'static str> {
        let finite = [
            self.amplitude_mm,
            self.hill_size_mm,
            self.hill_density_per_m2,
            self.tilt,
            self.stimpmeter_ft,
            self.grid_mm,
        ]
        .iter()
        .chain(self.extent_mm.iter())
        .copied()
        .chain(self.tiers.iter().flat_map(|t| {
            [
                t.rise_mm,
                t.half_width_mm,
                t.uphill_rad.unwrap_or(0.0),
                t.offset_mm.unwrap_or(0.0),
            ]
        }))
        .all(|v| v.is_finite());
        if !finite {
            return Err("green parameters must be finite");
        }
        if self.stimpmeter_ft <= 0.0 {
            return Err("Stimpmeter reading must be positive");
        }
        if self.grid_mm < 1.0 {
            return Err("green grid spacing must be at least 1 mm");
        }
        if self.hill_size_mm <= 0.0 && self.amplitude_mm != 0.0 && self.hill_density_per_m2 > 0.0 {
            return Err("hill size must be positive");
        }
        if self.amplitude_mm < 0.0 || self.hill_density_per_m2 < 0.0 {
            return Err("hill amplitude and density must not be negative");
        }
        if self.hill_density_per_m2 > 50.0 {
            return Err("hill density above 50 per m² is not a putting green");
        }
        if self
            .tiers
            .iter()
            .any(|t| t.half_width_mm < 10.0 || t.rise_mm.abs() / (2.0 * t.half_width_mm) > 0.2)
        {
            return Err("a tier must be at least 10 mm wide and no steeper than 20 %");
        }
        if self.tilt.abs() > 0.5 {
            return Err("tilt above 50 % is not a putting green");
        }
        let [x0, x1, y0, y1] = self.extent_mm;
        if x1 <= x0 || y1 <= y0 {
            return Err("green extent must have x_max > x_min and y_max > y_min");
        }
        let cells = ((x1 - x0) / self.grid_mm) * ((y1 - y0) / self.grid_mm);
        if cells > 16.0e6 {
            return Err("green grid would exceed 16 million cells");
        }
        Ok(())
    }
}

/// One Gaussian hill (positive amplitude) or valley (negative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hill {
    pub x_mm: f64,
    pub y_mm: f64,
    pub amplitude_mm: f64,
    pub sigma_mm: f64,
}

/// The generated green surface.
#[derive(Debug, Clone)]
pub struct Green {
    config: GreenConfig,
    hills: Vec<Hill>,
    tiers: Vec<Tier>,
    /// The hill grid in square tiles of [`TILE`] cells, each computed when first read (a
    /// putt and the cameras see a few square metres of a green of a hundred): per node, hill
    /// height (mm), d/dx, d/dy (of the hills only; the tilt is analytic). A tile holds its
    /// edge nodes shared with the next, so every cell's four nodes are in one tile.
    tiles: Vec<OnceLock<Box<[[f32; 3]]>>>,
    /// Tiles across.
    tnx: usize,
    /// Nodes across and along.
    nx: usize,
    ny: usize,
    /// 1 / grid spacing, for lookups that multiply instead of divide.
    inv_grid_mm: f64,
    /// Tilt gradient (dz/dx, dz/dy).
    tilt_grad: [f64; 2],
    rolling_mm_s2: f64,
    /// A bound on the steepest gradient anywhere (hills plus the tilt).
    max_slope: f64,
}

/// Cells per side of a tile of the hill grid (16 × 25 mm = 0.4 m on the standard greens): a
/// putt's path reads a strip of tiles a few cells wide, so small tiles compute few nodes it
/// never reads.
const TILE: usize = 16;
/// Cells per side of the squares the steepest-gradient bound is taken over (32 × 25 mm =
/// 0.8 m), apart from the storage tiles so that the bound, and with it the fast physics' step
/// sizes, stays what it was when the two were one.
const BOUND_TILE: usize = 32;
/// Nodes per row of a tile.
const TILE_ROW: usize = TILE + 1;

/// The slope under the ball for the fast ball physics in `roll`: the interpolated analytic
/// gradient (what [`Green::gradient`] returns) with its derivative across the cell, and the
/// rise of the bilinear height (what [`Green::height`] returns) across a short span. The two
/// slopes differ by up to a few 1e-4 inside a cell; the reference integrator feels both (its
/// force from the first, its energy balance from the second).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SlopeSample {
    /// (dz/dx, dz/dy), interpolated.
    pub gradient: [f64; 2],
    /// height(p + half) − height(p − half), mm.
    pub rise: f64,
    /// `jacobian[k][l]`: d(gradient[k]) / d(x, y)[l], per mm.
    pub jacobian: [[f64; 2]; 2],
}

/// A green configuration that cannot be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("bad green configuration: {0}")]
pub struct GreenConfigError(pub &'static str);

impl Green {
    /// Build the green for `config`, drawing hills (and the tilt direction, when not given) from
    /// `seed`.
    pub fn generate(config: &GreenConfig, seed: u64) -> Result<Green, GreenConfigError> {
        config.check().map_err(GreenConfigError)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6772_6565_6e00_0001);
        let downhill = match config.tilt_downhill_rad {
            Some(a) => a,
            None => rng.gen_range(0.0..std::f64::consts::TAU),
        };
        // Falling towards `downhill` means the height increases the other way.
        let tilt_grad = [-config.tilt * downhill.cos(), -config.tilt * downhill.sin()];
        let [x0, x1, y0, y1] = config.extent_mm;
        let area_m2 = (x1 - x0) * (y1 - y0) * 1e-6;
        let count = if config.amplitude_mm > 0.0 {
            (config.hill_density_per_m2 * area_m2).round() as usize
        } else {
            0
        };
        let hills: Vec<Hill> = (0..count)
            .map(|_| {
                let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                Hill {
                    x_mm: rng.gen_range(x0..x1),
                    y_mm: rng.gen_range(y0..y1),
                    amplitude_mm: sign * config.amplitude_mm * rng.gen_range(0.5..1.5),
                    sigma_mm: config.hill_size_mm * rng.gen_range(0.6..1.4),
                }
            })
            .collect();
        // Drawn after the hills, so that greens without tiers draw exactly what they always did.
        let tiers: Vec<Tier> = config
            .tiers
            .iter()
            .map(|t| {
                let up = match t.uphill_rad {
                    Some(a) => a,
                    None => rng.gen_range(0.0..std::f64::consts::TAU),
                };
                let normal = [up.cos(), up.sin()];
                let offset_mm = match t.offset_mm {
                    Some(o) => o,
                    None => {
                        // Through a point of the area putts are played on: ±1.5 m across, 1–5 m
                        // ahead of the power-on spot.
                        let p = [
                            rng.gen_range(-1_500.0..1_500.0),
                            rng.gen_range(1_000.0..5_000.0),
                        ];
                        p[0] * normal[0] + p[1] * normal[1]
                    }
                };
                Tier {
                    rise_mm: t.rise_mm,
                    half_width_mm: t.half_width_mm,
                    normal,
                    offset_mm,
                }
            })
            .collect();
        let tier_slope: f64 = tiers
            .iter()
            .map(|t| t.rise_mm.abs() / (2.0 * t.half_width_mm))
            .sum();
        let nx = ((x1 - x0) / config.grid_mm).ceil() as usize + 1;
        let ny = ((y1 - y0) / config.grid_mm).ceil() as usize + 1;
        let cell = config.grid_mm;
        // Tiles across and along.
        let (tnx, tny) = ((nx - 1).div_ceil(TILE), (ny - 1).div_ceil(TILE));
        // Bound squares across and along, and their side.
        let (bnx, bny) = ((nx - 1).div_ceil(BOUND_TILE), (ny - 1).div_ceil(BOUND_TILE));
        let tile_mm = BOUND_TILE as f64 * cell;
        // The steepest a square can be: each hill's steepest within the square, summed. A bump's
        // slope |A|/σ·u·e^(−u²/2) at u = r/σ peaks at u = 1 and falls beyond, so over a tile
        // whose nearest point is r_min away it is at most that at max(u_min, 1). Interpolation
        // between nodes cannot exceed the nodes' largest.
        // A hill more than 4√2 σ from a square along either axis is farther than that in all
        // and adds nothing: that test spares the distance for most hills of most squares.
        let mut max_hill_slope: f64 = 0.0;
        for tj in 0..bny {
            for ti in 0..bnx {
                let (ax, ay) = (x0 + ti as f64 * tile_mm, y0 + tj as f64 * tile_mm);
                let bound: f64 = hills
                    .iter()
                    .map(|h| {
                        let dx = (ax - h.x_mm).max(h.x_mm - ax - tile_mm).max(0.0);
                        let dy = (ay - h.y_mm).max(h.y_mm - ay - tile_mm).max(0.0);
                        let far = 4.0 * std::f64::consts::SQRT_2;
                        if dx / h.sigma_mm > far || dy / h.sigma_mm > far {
                            return 0.0;
                        }
                        let u = dx.hypot(dy) / h.sigma_mm;
                        if u > 4.0 * std::f64::consts::SQRT_2 {
                            return 0.0;
                        }
                        let u = u.max(1.0);
                        h.amplitude_mm.abs() / h.sigma_mm * u * (-0.5 * u * u).exp()
                    })
                    .sum();
                max_hill_slope = max_hill_slope.max(bound);
            }
        }
        // Node values are rounded to f32: allow for it.
        max_hill_slope *= 1.0 + 1e-5;
        let tiles = (0..tnx * tny).map(|_| OnceLock::new()).collect();
        Ok(Green {
            max_slope: max_hill_slope + tier_slope + config.tilt.abs(),
            rolling_mm_s2: config.rolling_resistance_mm_s2(),
            config: config.clone(),
            hills,
            tiers,
            tiles,
            tnx,
            nx,
            ny,
            inv_grid_mm: 1.0 / config.grid_mm,
            tilt_grad,
        })
    }

    pub fn config(&self) -> &GreenConfig {
        &self.config
    }

    pub fn hills(&self) -> &[Hill] {
        &self.hills
    }

    /// The tiers, ridges and false fronts, as generated.
    pub fn tiers(&self) -> &[Tier] {
        &self.tiers
    }

    /// Deceleration of a rolling ball on the flat from the Stimpmeter reading, mm/s².
    pub fn rolling_resistance_mm_s2(&self) -> f64 {
        self.rolling_mm_s2
    }

    /// An upper bound on the gradient's magnitude anywhere on the green.
    pub(crate) fn max_slope(&self) -> f64 {
        self.max_slope
    }

    /// The tilt as a gradient (dz/dx, dz/dy).
    pub fn tilt_gradient(&self) -> [f64; 2] {
        self.tilt_grad
    }

    /// The four nodes of cell (i, j) (both within the grid): (i, j), (i+1, j), (i, j+1),
    /// (i+1, j+1).
    #[inline]
    fn quad(&self, i: usize, j: usize) -> [[f32; 3]; 4] {
        let (ti, tj) = (i / TILE, j / TILE);
        let tile = self.tiles[tj * self.tnx + ti].get_or_init(|| self.tile(ti, tj));
        let k = (j - tj * TILE) * TILE_ROW + (i - ti * TILE);
        [
            tile[k],
            tile[k + 1],
            tile[k + TILE_ROW],
            tile[k + TILE_ROW + 1],
        ]
    }

    /// Compute tile (ti, tj): every hill within reach of each node, in the hills' order. A
    /// Gaussian bump is separable, exp(−(dx² + dy²)/2σ²) = exp(−dx²/2σ²)·exp(−dy²/2σ²), so a
    /// hill costs one exponential per row and per column of the tile, not one per node.
    fn tile(&self, ti: usize, tj: usize) -> Box<[[f32; 3]]> {
        let [x0, _, y0, _] = self.config.extent_mm;
        let cell = self.config.grid_mm;
        let mut nodes = vec![[0f32; 3]; TILE_ROW * TILE_ROW].into_boxed_slice();
        let (gi0, gj0) = (ti * TILE, tj * TILE);
        let (gi1, gj1) = ((gi0 + TILE).min(self.nx - 1), (gj0 + TILE).min(self.ny - 1));
        let mut ex = [0f64; TILE_ROW];
        let mut ey = [0f64; TILE_ROW];
        for hill in &self.hills {
            // Beyond 4σ a bump is below 0.04 % of its peak: leave it out.
            let reach = 4.0 * hill.sigma_mm;
            let i_lo = (((hill.x_mm - reach - x0) / cell).floor().max(0.0)) as usize;
            let i_hi = ((((hill.x_mm + reach - x0) / cell).ceil()) as usize).min(self.nx - 1);
            let j_lo = (((hill.y_mm - reach - y0) / cell).floor().max(0.0)) as usize;
            let j_hi = ((((hill.y_mm + reach - y0) / cell).ceil()) as usize).min(self.ny - 1);
            let (i_lo, i_hi) = (i_lo.max(gi0), i_hi.min(gi1));
            let (j_lo, j_hi) = (j_lo.max(gj0), j_hi.min(gj1));
            if i_lo > i_hi || j_lo > j_hi {
                continue;
            }
            let inv2s2 = 1.0 / (2.0 * hill.sigma_mm * hill.sigma_mm);
            let k = 1.0 / (hill.sigma_mm * hill.sigma_mm);
            for i in i_lo..=i_hi {
                let dx = x0 + i as f64 * cell - hill.x_mm;
                ex[i - gi0] = (-dx * dx * inv2s2).exp();
            }
            for j in j_lo..=j_hi {
                let dy = y0 + j as f64 * cell - hill.y_mm;
                ey[j - gj0] = hill.amplitude_mm * (-dy * dy * inv2s2).exp();
            }
            for j in j_lo..=j_hi {
                let dy = y0 + j as f64 * cell - hill.y_mm;
                let row = &mut nodes[(j - gj0) * TILE_ROW..];
                for i in i_lo..=i_hi {
                    let dx = x0 + i as f64 * cell - hill.x_mm;
                    let h = ey[j - gj0] * ex[i - gi0];
                    let n = &mut row[i - gi0];
                    n[0] += h as f32;
                    n[1] += (-h * dx * k) as f32;
                    n[2] += (-h * dy * k) as f32;
                }
            }
        }
        if !self.tiers.is_empty() {
            for j in gj0..=gj1 {
                let y = y0 + j as f64 * cell;
                for i in gi0..=gi1 {
                    let x = x0 + i as f64 * cell;
                    let n = &mut nodes[(j - gj0) * TILE_ROW + (i - gi0)];
                    for t in &self.tiers {
                        let (h, g) = t.surface(x, y);
                        n[0] += h as f32;
                        n[1] += g[0] as f32;
                        n[2] += g[1] as f32;
                    }
                }
            }
        }
        nodes
    }

    /// Bilinear sample of the hill grid: (height, d/dx, d/dy).
    #[inline]
    fn hills_at(&self, x: f64, y: f64) -> [f64; 3] {
        let [x0, _, y0, _] = self.config.extent_mm;
        let fx = (x - x0) / self.config.grid_mm;
        let fy = (y - y0) / self.config.grid_mm;
        if !(fx >= 0.0 && fy >= 0.0) {
            return [0.0; 3];
        }
        let i = fx as usize;
        let j = fy as usize;
        if i + 1 >= self.nx || j + 1 >= self.ny {
            return [0.0; 3];
        }
        let tx = (fx - i as f64) as f32;
        let ty = (fy - j as f64) as f32;
        let [a, b, c, d] = self.quad(i, j);
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            let top = a[k] + (b[k] - a[k]) * tx;
            let bot = c[k] + (d[k] - c[k]) * tx;
            *o = (top + (bot - top) * ty) as f64;
        }
        out
    }

    /// Bilinear sample of the hill grid's height only: the same value as `hills_at(x, y)[0]`
    /// at a third of the work.
    #[inline]
    fn hill_height_at(&self, x: f64, y: f64) -> f64 {
        let [x0, _, y0, _] = self.config.extent_mm;
        let fx = (x - x0) / self.config.grid_mm;
        let fy = (y - y0) / self.config.grid_mm;
        if !(fx >= 0.0 && fy >= 0.0) {
            return 0.0;
        }
        let i = fx as usize;
        let j = fy as usize;
        if i + 1 >= self.nx || j + 1 >= self.ny {
            return 0.0;
        }
        let tx = (fx - i as f64) as f32;
        let ty = (fy - j as f64) as f32;
        let [a, b, c, d] = self.quad(i, j).map(|n| n[0]);
        let top = a + (b - a) * tx;
        let bot = c + (d - c) * tx;
        (top + (bot - top) * ty) as f64
    }

    /// The hills alone at (x, y): (height mm, d/dx, d/dy), bilinear in the grid, zero off it.
    /// For the renderer, which reads it per pixel: it agrees with [`Green::surface`] less the
    /// tilt to float rounding, with a multiply where that divides.
    #[inline]
    pub(crate) fn hills_fast(&self, x: f64, y: f64) -> [f32; 3] {
        let [x0, _, y0, _] = self.config.extent_mm;
        let fx = (x - x0) * self.inv_grid_mm;
        let fy = (y - y0) * self.inv_grid_mm;
        if !(fx >= 0.0 && fy >= 0.0) {
            return [0.0; 3];
        }
        let i = fx as usize;
        let j = fy as usize;
        if i + 1 >= self.nx || j + 1 >= self.ny {
            return [0.0; 3];
        }
        let tx = (fx - i as f64) as f32;
        let ty = (fy - j as f64) as f32;
        let [a, b, c, d] = self.quad(i, j);
        std::array::from_fn(|k| {
            let top = a[k] + (b[k] - a[k]) * tx;
            let bot = c[k] + (d[k] - c[k]) * tx;
            top + (bot - top) * ty
        })
    }

    /// The slope at (x, y) for the fast ball physics, in one lookup where it can (see
    /// [`SlopeSample`]); `half` is half the span its `rise` is taken over, mm.
    #[inline]
    pub(crate) fn slope_sample(&self, x: f64, y: f64, half: [f64; 2]) -> SlopeSample {
        let t = self.tilt_grad;
        let across_cells = |g: [f64; 2]| SlopeSample {
            gradient: g,
            jacobian: [[0.0; 2]; 2],
            rise: self.height(x + half[0], y + half[1]) - self.height(x - half[0], y - half[1]),
        };
        let [x0, _, y0, _] = self.config.extent_mm;
        let fx = (x - x0) * self.inv_grid_mm;
        let fy = (y - y0) * self.inv_grid_mm;
        if !(fx >= 0.0 && fy >= 0.0) {
            return across_cells(t);
        }
        let i = fx as usize;
        let j = fy as usize;
        if i + 1 >= self.nx || j + 1 >= self.ny {
            return across_cells(t);
        }
        let (txf, tyf) = (fx - i as f64, fy - j as f64);
        let tx = txf as f32;
        let ty = tyf as f32;
        let [a, b, c, d] = self.quad(i, j);
        let k = self.inv_grid_mm;
        // Channel `ch` of the cell: its bilinear value and that value's d/dx, d/dy.
        let cell = |ch: usize| {
            let top = a[ch] + (b[ch] - a[ch]) * tx;
            let bot = c[ch] + (d[ch] - c[ch]) * tx;
            let ddx = (b[ch] - a[ch]) + ((d[ch] - c[ch]) - (b[ch] - a[ch])) * ty;
            (
                (top + (bot - top) * ty) as f64,
                [ddx as f64 * k, (bot - top) as f64 * k],
            )
        };
        let (gx, jx) = cell(1);
        let (gy, jy) = cell(2);
        let gradient = [gx + t[0], gy + t[1]];
        let (hx, hy) = (half[0] * k, half[1] * k);
        let inside = |f: f64, h: f64| f - h.abs() >= 0.0 && f + h.abs() <= 1.0;
        if !(inside(txf, hx) && inside(tyf, hy)) {
            return SlopeSample {
                jacobian: [jx, jy],
                ..across_cells(gradient)
            };
        }
        // Within one cell the bilinear height's central difference is exactly its gradient at
        // the centre times the span (the cross term cancels too).
        let (_, dh) = cell(0);
        SlopeSample {
            gradient,
            jacobian: [jx, jy],
            rise: 2.0 * ((dh[0] + t[0]) * half[0] + (dh[1] + t[1]) * half[1]),
        }
    }

    /// Surface height at (x, y), mm.
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.hill_height_at(x, y) + self.tilt_grad[0] * x + self.tilt_grad[1] * y
    }

    /// Surface gradient (dz/dx, dz/dy) at (x, y).
    #[inline]
    pub fn gradient(&self, x: f64, y: f64) -> [f64; 2] {
        let h = self.hills_at(x, y);
        [h[1] + self.tilt_grad[0], h[2] + self.tilt_grad[1]]
    }

    /// Height and gradient in one lookup.
    #[inline]
    pub fn surface(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        let h = self.hills_at(x, y);
        (
            h[0] + self.tilt_grad[0] * x + self.tilt_grad[1] * y,
            [h[1] + self.tilt_grad[0], h[2] + self.tilt_grad[1]],
        )
    }

    /// Unit surface normal at (x, y).
    pub fn normal(&self, x: f64, y: f64) -> [f64; 3] {
        let [gx, gy] = self.gradient(x, y);
        let n = (gx * gx + gy * gy + 1.0).sqrt();
        [-gx / n, -gy / n, 1.0 / n]
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::field_reassign_with_default)]
mod tests {
    use super::*;

    #[test]
    fn stimpmeter_ten_feet_gives_textbook_deceleration() {
        // 1.83² / (2 × 3.048) = 0.549 m/s²
        let a = GreenConfig::default().rolling_resistance_mm_s2();
        assert!((a - 549.4).abs() < 0.5, "{a}");
    }

    #[test]
    fn grid_gradient_matches_finite_difference_of_height() {
        let g = Green::generate(&GreenConfig::default(), 7).unwrap();
        assert!(!g.hills().is_empty());
        for &(x, y) in &[(100.0, 2000.0), (-1200.0, 4100.0), (900.0, 7300.0)] {
            let e = 2.0;
            let dx = (g.height(x + e, y) - g.height(x - e, y)) / (2.0 * e);
            let dy = (g.height(x, y + e) - g.height(x, y - e)) / (2.0 * e);
            let [gx, gy] = g.gradient(x, y);
            assert!(
                (dx - gx).abs() < 2e-3 && (dy - gy).abs() < 2e-3,
                "{dx} {gx} {dy} {gy}"
            );
        }
    }

    #[test]
    fn flat_preset_is_flat_and_plane_has_its_slope() {
        let f = Green::generate(&GreenConfig::flat(), 1).unwrap();
        assert_eq!(f.height(1234.0, 5678.0), 0.0);
        let p = Green::generate(&GreenConfig::plane(0.05, 0.0), 1).unwrap();
        // Falls towards +X: higher at -X.
        assert!((p.height(-1000.0, 0.0) - 50.0).abs() < 1e-9);
    }

    #[test]
    fn bad_configs_are_refused() {
        let mut c = GreenConfig::default();
        c.stimpmeter_ft = 0.0;
        assert!(Green::generate(&c, 0).is_err());
        let mut c = GreenConfig::default();
        c.amplitude_mm = f64::NAN;
        assert!(Green::generate(&c, 0).is_err());
        let mut c = GreenConfig::default();
        c.extent_mm = [0.0, -1.0, 0.0, 1.0];
        assert!(Green::generate(&c, 0).is_err());
    }
}
