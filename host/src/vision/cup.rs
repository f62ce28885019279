//! The cup finder (seed §7): bottom-up scan, local optimal threshold, Pavlidis
//! border following, acceptance by size and shape for the image row, sub-pixel centroid.
//!
//! 1. A coarse reference of the green's brightness: the mean of a sparse sample of each 32×32
//!    tile, averaged over the 3×3 tiles around it.
//! 2. Rows are scanned from the bottom (the green nearest the robot) outward, with row and column
//!    strides set from the cup expected at that row (a cup is never missed between samples);
//!    rows where no cup can be (sky, beyond the distance range) are skipped. A sample darker than
//!    `candidate_ratio` × reference is a candidate.
//! 3. Each candidate gets its own window, sized to hold a cup about a third of its width and
//!    height, and that window's histogram gives the optimal threshold (so the histogram really
//!    is bimodal: green and cup, not sunlit and shaded green).
//! 4. The blob under the candidate is border-followed; if it runs into the window edge the
//!    window is re-centred on it and grown. The enclosed region gives area and fill, the border
//!    the perimeter. The blob is accepted when area, width, height, fill and shape fit the cup
//!    expected at its row; otherwise it is remembered and the scan goes on above it.
//! 5. The centroid is grey-weighted over the region and a 2-pixel rim, against a background
//!    plane fitted to the green around it: anti-aliased rim pixels count by how dark they are,
//!    which is what makes it sub-pixel even for a cup a pixel or two tall.

use super::border::{row_spans, trace, Heading};
use super::geometry::{CameraGeometry, ExpectedCup, ExpectedSizes};
use super::histogram::{Histogram, Rect, ThresholdMethod};
use crate::frame::GreyFrame;

/// Tuning of the cup finder. The defaults suit the hardware (`CameraGeometry::default`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CupFinderConfig {
    pub geometry: CameraGeometry,
    pub method: ThresholdMethod,
    /// A coarse-scan sample darker than this fraction of the local green is a candidate.
    pub candidate_ratio: f64,
    /// The window's two classes must differ by at least this fraction of the bright mean.
    pub min_contrast: f64,
    /// Accepted blob area as a multiple of the expected cup area (min, max).
    pub area_range: (f64, f64),
    /// Accepted width as a multiple of the expected width (min, max).
    pub width_range: (f64, f64),
    /// Accepted height as a multiple of the expected height (min, max), ±1.5 px for far cups a
    /// pixel or two tall whose height the threshold cannot resolve.
    pub height_range: (f64, f64),
    /// Minimum fraction of the enclosed region that is dark.
    pub min_fill: f64,
    /// Maximum area / bounding-box area for a blob at least 8 px in both directions (an ellipse
    /// is π/4 ≈ 0.785, a rectangle 1).
    pub max_box_fill: f64,
    /// Give up after this many candidates (a frame full of dark clutter).
    pub max_candidates: usize,
}

impl Default for CupFinderConfig {
    fn default() -> Self {
        CupFinderConfig {
            geometry: CameraGeometry::default(),
            method: ThresholdMethod::Optimal,
            candidate_ratio: 0.55,
            min_contrast: 0.35,
            area_range: (0.5, 2.0),
            width_range: (0.7, 1.45),
            height_range: (0.5, 2.0),
            min_fill: 0.85,
            max_box_fill: 0.92,
            max_candidates: 256,
        }
    }
}

/// A found cup. Pixel centres are at integer coordinates; i is the column, j the row.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CupDetection {
    /// The local threshold used (dark is `p <= threshold`).
    pub threshold: u8,
    pub centroid_i: f64,
    pub centroid_j: f64,
    /// Pixels in the region the border encloses.
    pub area_px: u32,
    /// Border length, diagonal moves counted √2.
    pub perimeter_px: f64,
    /// Bounding box of the border.
    pub bbox: Rect,
    /// The cup expected at the centroid's row.
    pub expected: ExpectedCup,
}

/// Why a blob or candidate was not the cup.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Rejection {
    /// The candidate's window has no dark class clearly apart from the green.
    NotBimodal,
    /// The candidate is not dark under its window's threshold.
    NotDarkLocally,
    /// The border kept running out of every window tried.
    TooLarge,
    /// The blob touches the frame edge: part of it is out of view.
    AtFrameEdge,
    /// No cup is expected at the blob's row.
    NoCupExpected,
    Area {
        area_px: u32,
        expected_px: f64,
    },
    Width {
        width_px: u32,
        expected_px: f64,
    },
    Height {
        height_px: u32,
        expected_px: f64,
    },
    /// Not solid: too few dark pixels in the enclosed region.
    Fill {
        fill: f64,
    },
    /// Too rectangular for an ellipse.
    Boxy {
        box_fill: f64,
    },
    /// The border could not be followed (never seen; kept so a bad frame cannot panic).
    Trace,
}

/// A blob (or candidate) the finder looked at and rejected.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Rejected {
    pub region: Rect,
    pub reason: Rejection,
}

/// The whole outcome of a search, with what was rejected on the way.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct CupSearch {
    pub cup: Option<CupDetection>,
    pub candidates: usize,
    pub rejected: Vec<Rejected>,
}

/// Finds the cup in grey frames. Build once, use for every frame.
#[derive(Debug, Clone)]
pub struct CupFinder {
    config: CupFinderConfig,
    sizes: ExpectedSizes,
}

const TILE_SHIFT: u32 = 5;
const TILE: u32 = 1 << TILE_SHIFT;

impl Default for CupFinder {
    fn default() -> Self {
        Self::new(CupFinderConfig::default())
    }
}

impl CupFinder {
    /// Expected sizes from the config's geometry, for frames of the geometry's size (other sizes
    /// are scaled per call).
    pub fn new(config: CupFinderConfig) -> Self {
        let g = &config.geometry;
        let sizes = ExpectedSizes::from_geometry(g, g.width_px, g.height_px);
        CupFinder { config, sizes }
    }

    /// With a table of expected cup sizes the session computed itself (e.g. from a calibrated
    /// rig); frames must then be of the table's size, other sizes get no cup expected.
    pub fn with_sizes(config: CupFinderConfig, sizes: ExpectedSizes) -> Self {
        CupFinder { config, sizes }
    }

    pub fn config(&self) -> &CupFinderConfig {
        &self.config
    }

    /// The nearest cup, if any.
    pub fn find(&self, frame: &GreyFrame) -> Option<CupDetection> {
        self.search(frame).cup
    }

    /// The nearest cup, with the rejected blobs and candidates on the way.
    pub fn search(&self, frame: &GreyFrame) -> CupSearch {
        let (w, h) = (frame.width(), frame.height());
        let scaled;
        let sizes = if self.sizes.frame_size() == (w, h) {
            &self.sizes
        } else {
            scaled = ExpectedSizes::from_geometry(&self.config.geometry, w, h);
            &scaled
        };
        let refs = TileReference::new(frame, self.config.candidate_ratio);
        let mut out = CupSearch::default();
        let px = frame.pixels();
        let mut j = h as i64 - 1;
        while j >= 0 {
            let row = j as u32;
            let Some(exp) = sizes.at_row(row) else {
                j -= 1;
                continue;
            };
            let row_step = ((0.45 * exp.height_px) as i64).max(1);
            let col_step = ((0.3 * exp.width_px) as usize).max(1);
            let thr_row = refs.row(row);
            let line = &px[row as usize * w as usize..(row as usize + 1) * w as usize];
            let mut i = col_step / 2;
            while i < w as usize {
                if line[i] < thr_row[i >> TILE_SHIFT] {
                    let (ci, cj) = (i as u32, row);
                    if let Some(r) = out.rejected.iter().find(|r| r.region.contains(ci, cj)) {
                        i = (r.region.i1 as usize).max(i + 1);
                        continue;
                    }
                    out.candidates += 1;
                    match self.examine(frame, sizes, (ci, cj), exp) {
                        Ok(cup) => {
                            out.cup = Some(cup);
                            return out;
                        }
                        Err(rej) => {
                            let skip = rej.region.i1 as usize;
                            out.rejected.push(rej);
                            if out.candidates >= self.config.max_candidates {
                                return out;
                            }
                            i = skip.max(i + 1);
                            continue;
                        }
                    }
                }
                i += col_step;
            }
            j -= row_step;
        }
        out
    }

    /// Look at the blob under one candidate.
    fn examine(
        &self,
        frame: &GreyFrame,
        sizes: &ExpectedSizes,
        (ci, cj): (u32, u32),
        exp: ExpectedCup,
    ) -> Result<CupDetection, Rejected> {
        let (w, h) = (frame.width(), frame.height());
        let cfg = &self.config;
        let reject = |region: Rect, reason| Rejected { region, reason };
        // The candidate is near the cup's bottom rim; the window reaches mostly upwards.
        let (ew, eh) = (exp.width_px, exp.height_px);
        let near = Rect::clamped(
            ci as i64 - (0.5 * ew) as i64,
            cj as i64 - (eh as i64).max(1),
            ci as i64 + (0.5 * ew) as i64 + 1,
            cj as i64 + 1,
            w,
            h,
        );
        let mut window = Rect::clamped(
            (ci as f64 - 1.3 * ew - 2.0) as i64,
            (cj as f64 - 2.0 * eh - 2.0) as i64,
            (ci as f64 + 1.3 * ew + 3.0) as i64,
            (cj as f64 + 0.8 * eh + 3.0) as i64,
            w,
            h,
        );
        let px = frame.pixels();
        let at = |i: i32, j: i32| px[j as usize * w as usize + i as usize];
        for _attempt in 0..4 {
            let stride = ((window.area() as f64 / 2048.0).sqrt() as u32).max(1);
            let hist = Histogram::of_region(frame, window, stride);
            let Some(t) = cfg.method.apply(&hist) else {
                return Err(reject(near, Rejection::NotBimodal));
            };
            if t.mean_bright - t.mean_dark < cfg.min_contrast * t.mean_bright {
                return Err(reject(near, Rejection::NotBimodal));
            }
            let level = t.level;
            let win = window;
            let dark = |i: i32, j: i32| {
                i >= win.i0 as i32
                    && j >= win.j0 as i32
                    && i < win.i1 as i32
                    && j < win.j1 as i32
                    && at(i, j) <= level
            };
            if !dark(ci as i32, cj as i32) {
                return Err(reject(near, Rejection::NotDarkLocally));
            }
            // Walk down to the blob's lower border; a white run met on the way that turns out
            // to be a hole (its border runs anticlockwise) is stepped over.
            let mut s = (ci as i32, cj as i32);
            let contour = loop {
                while dark(s.0, s.1 + 1) {
                    s.1 += 1;
                }
                let max_moves = 4 * win.area() as usize + 16;
                let Ok(c) = trace(dark, s, Heading::WEST, max_moves) else {
                    return Err(reject(near, Rejection::Trace));
                };
                if c.signed_area2() >= 0 || c.pixels.len() < 4 {
                    break c;
                }
                // A hole: continue below it.
                let mut k = s.1 + 1;
                while k < win.j1 as i32 && !dark(s.0, k) {
                    k += 1;
                }
                if k >= win.j1 as i32 {
                    break c;
                }
                s.1 = k;
            };
            let Some((bi0, bj0, bi1, bj1)) = contour.bounds() else {
                return Err(reject(near, Rejection::Trace));
            };
            let bbox = Rect {
                i0: bi0 as u32,
                j0: bj0 as u32,
                i1: bi1 as u32 + 1,
                j1: bj1 as u32 + 1,
            };
            let grown = Rect::clamped(
                bbox.i0 as i64 - 1,
                bbox.j0 as i64 - 1,
                bbox.i1 as i64 + 1,
                bbox.j1 as i64 + 1,
                w,
                h,
            );
            if bbox.i0 == 0 || bbox.j0 == 0 || bbox.i1 == w || bbox.j1 == h {
                return Err(reject(grown, Rejection::AtFrameEdge));
            }
            let cut =
                bbox.i0 == win.i0 || bbox.j0 == win.j0 || bbox.i1 == win.i1 || bbox.j1 == win.j1;
            if cut {
                // Re-centre on the blob with room for it and the green around it.
                let (bw, bh) = (bbox.width() as i64, bbox.height() as i64);
                let next = Rect::clamped(
                    bbox.i0 as i64 - bw - 4,
                    bbox.j0 as i64 - bh - 4,
                    bbox.i1 as i64 + bw + 4,
                    bbox.j1 as i64 + bh + 4,
                    w,
                    h,
                );
                if next == window {
                    return Err(reject(grown, Rejection::TooLarge));
                }
                window = next;
                continue;
            }
            return self.measure(frame, sizes, &contour, bbox, grown, level);
        }
        Err(reject(window, Rejection::TooLarge))
    }

    /// Area, shape and centroid of a traced blob; accept or reject it.
    fn measure(
        &self,
        frame: &GreyFrame,
        sizes: &ExpectedSizes,
        contour: &super::border::Contour,
        bbox: Rect,
        grown: Rect,
        level: u8,
    ) -> Result<CupDetection, Rejected> {
        let cfg = &self.config;
        let reject = |reason| Rejected {
            region: grown,
            reason,
        };
        let w = frame.width() as usize;
        let px = frame.pixels();
        let Some((sj0, spans)) = row_spans(contour) else {
            return Err(reject(Rejection::Trace));
        };
        let mut area = 0u32;
        let mut dark = 0u32;
        let mut sum_j = 0f64;
        for (k, &(a, b)) in spans.iter().enumerate() {
            let j = (sj0 + k as i32) as usize;
            let n = (b - a + 1) as u32;
            area += n;
            sum_j += n as f64 * j as f64;
            let line = &px[j * w + a as usize..=j * w + b as usize];
            dark += line.iter().filter(|&&p| p <= level).count() as u32;
        }
        let centre_j = sum_j / area.max(1) as f64;
        let Some(exp) = sizes.at(centre_j) else {
            return Err(reject(Rejection::NoCupExpected));
        };
        let (bw, bh) = (bbox.width(), bbox.height());
        let exp_area = exp.area_px();
        if (area as f64) < cfg.area_range.0 * exp_area
            || (area as f64) > cfg.area_range.1 * exp_area
        {
            return Err(reject(Rejection::Area {
                area_px: area,
                expected_px: exp_area,
            }));
        }
        if (bw as f64) < cfg.width_range.0 * exp.width_px
            || (bw as f64) > cfg.width_range.1 * exp.width_px + 1.0
        {
            return Err(reject(Rejection::Width {
                width_px: bw,
                expected_px: exp.width_px,
            }));
        }
        if (bh as f64) < cfg.height_range.0 * exp.height_px - 1.5
            || (bh as f64) > cfg.height_range.1 * exp.height_px + 1.5
        {
            return Err(reject(Rejection::Height {
                height_px: bh,
                expected_px: exp.height_px,
            }));
        }
        let fill = dark as f64 / area.max(1) as f64;
        if fill < cfg.min_fill {
            return Err(reject(Rejection::Fill { fill }));
        }
        let box_fill = area as f64 / (bw as f64 * bh as f64);
        if bw >= 8 && bh >= 8 && box_fill > cfg.max_box_fill {
            return Err(reject(Rejection::Boxy { box_fill }));
        }
        let (ci, cj) = weighted_centroid(frame, sj0, &spans, bbox, level);
        Ok(CupDetection {
            threshold: level,
            centroid_i: ci,
            centroid_j: cj,
            area_px: area,
            perimeter_px: contour.perimeter_px(),
            bbox,
            expected: sizes.at(cj).unwrap_or(exp),
        })
    }
}

/// Rim of anti-aliased pixels counted into the centroid (the binarised blob already holds every
/// pixel more than about half covered, so one more pixel holds the rest; a wider rim only adds
/// the grass texture's noise), and the width of the background ring beyond it.
const RIM: i32 = 1;
const RING: i32 = 3;

/// Grey-weighted centroid over the region dilated by `RIM`, weighting each pixel by its
/// darkness relative to the green there, w = 1 − p / bg(i, j), where bg is a plane
/// a + b·i + c·j fitted to a ring of green around the blob. A pixel a fraction c covered by a
/// cup of reflectance ratio r under the same light has p = bg·(1 − c(1 − r)), so w = c(1 − r):
/// linear in coverage whatever the light, which makes the centroid sub-pixel and unbiased by
/// shading across the cup. Falls back to the region's plain centroid if there is no ring.
fn weighted_centroid(
    frame: &GreyFrame,
    sj0: i32,
    spans: &[(i32, i32)],
    bbox: Rect,
    level: u8,
) -> (f64, f64) {
    let (w, h) = (frame.width() as i32, frame.height() as i32);
    let px = frame.pixels();
    let at = |i: i32, j: i32| px[(j * w + i) as usize] as f64;
    // Background plane from the ring between RIM+1 and RIM+RING outside the bounding box,
    // leaving out dark pixels (another blob nearby must not pull it down).
    let (oi0, oj0) = (bbox.i0 as i32 - RIM - RING, bbox.j0 as i32 - RIM - RING);
    let (oi1, oj1) = (
        bbox.i1 as i32 - 1 + RIM + RING,
        bbox.j1 as i32 - 1 + RIM + RING,
    );
    let (ii0, ij0) = (bbox.i0 as i32 - RIM - 1, bbox.j0 as i32 - RIM - 1);
    let (ii1, ij1) = (bbox.i1 as i32 + RIM, bbox.j1 as i32 + RIM);
    let (ci0, cj0) = (
        (bbox.i0 + bbox.i1) as f64 / 2.0,
        (bbox.j0 + bbox.j1) as f64 / 2.0,
    );
    // Normal equations for (a, b, c) in centred coordinates.
    let mut m = [[0f64; 3]; 3];
    let mut v = [0f64; 3];
    for j in oj0.max(0)..=oj1.min(h - 1) {
        for i in oi0.max(0)..=oi1.min(w - 1) {
            let inner = i > ii0 && i < ii1 && j > ij0 && j < ij1;
            if inner {
                // Jump over the inside of the ring.
                continue;
            }
            let p = at(i, j);
            if p <= level as f64 {
                continue;
            }
            let x = [1.0, i as f64 - ci0, j as f64 - cj0];
            for r in 0..3 {
                for c in 0..3 {
                    m[r][c] += x[r] * x[c];
                }
                v[r] += x[r] * p;
            }
        }
    }
    if let Some(plane) = solve3(m, v) {
        let n = spans.len() as i32;
        let (mut sw, mut si, mut sj) = (0f64, 0f64, 0f64);
        for k in -RIM..n + RIM {
            let j = sj0 + k;
            if j < 0 || j >= h {
                continue;
            }
            // The row's span, widened by the spans of the RIM rows either side and RIM columns.
            let mut a = i32::MAX;
            let mut b = i32::MIN;
            for kk in (k - RIM).max(0)..=(k + RIM).min(n - 1) {
                let s = spans[kk as usize];
                a = a.min(s.0);
                b = b.max(s.1);
            }
            if a > b {
                continue;
            }
            let row_bg = plane[0] + plane[2] * (j as f64 - cj0);
            for i in (a - RIM).max(0)..=(b + RIM).min(w - 1) {
                let bg = row_bg + plane[1] * (i as f64 - ci0);
                if bg <= 1.0 {
                    continue;
                }
                let wgt = 1.0 - at(i, j) / bg;
                sw += wgt;
                si += wgt * i as f64;
                sj += wgt * j as f64;
            }
        }
        if sw > 0.0 {
            return (si / sw, sj / sw);
        }
    }
    // Plain centroid of the enclosed region.
    let (mut n, mut ci, mut cj) = (0f64, 0f64, 0f64);
    for (k, &(a, b)) in spans.iter().enumerate() {
        let c = (b - a + 1) as f64;
        n += c;
        ci += c * (a + b) as f64 / 2.0;
        cj += c * (sj0 + k as i32) as f64;
    }
    (ci / n, cj / n)
}

/// Solve a 3×3 system by Cramer's rule; None if singular.
fn solve3(m: [[f64; 3]; 3], v: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if d.abs() < 1e-9 * (m[0][0].abs().max(1.0)).powi(3) {
        return None;
    }
    let mut out = [0f64; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mut a = m;
        for r in 0..3 {
            a[r][c] = v[r];
        }
        *o = det(a) / d;
    }
    Some(out)
}

/// Per-tile candidate thresholds: `ratio` × the mean of the 3×3 tiles around each tile, each
/// tile's mean from a sparse (every 8th pixel, every 8th row) sample.
struct TileReference {
    tiles_w: usize,
    thr: Vec<u8>,
}

impl TileReference {
    fn new(frame: &GreyFrame, ratio: f64) -> Self {
        let (w, h) = (frame.width() as usize, frame.height() as usize);
        let tw = w.div_ceil(TILE as usize);
        let th = h.div_ceil(TILE as usize);
        let mut sum = vec![0u32; tw * th];
        let mut cnt = vec![0u32; tw * th];
        let px = frame.pixels();
        for j in (4..h).step_by(8) {
            let trow = (j >> TILE_SHIFT) * tw;
            let line = &px[j * w..(j + 1) * w];
            for i in (4..w).step_by(8) {
                let t = trow + (i >> TILE_SHIFT);
                sum[t] += line[i] as u32;
                cnt[t] += 1;
            }
        }
        let mean: Vec<f64> = sum
            .iter()
            .zip(&cnt)
            .map(|(&s, &c)| if c > 0 { s as f64 / c as f64 } else { -1.0 })
            .collect();
        let mut thr = vec![0u8; tw * th];
        for ty in 0..th {
            for tx in 0..tw {
                let (mut s, mut n) = (0.0, 0.0);
                for y in ty.saturating_sub(1)..=(ty + 1).min(th - 1) {
                    for x in tx.saturating_sub(1)..=(tx + 1).min(tw - 1) {
                        let m = mean[y * tw + x];
                        if m >= 0.0 {
                            s += m;
                            n += 1.0;
                        }
                    }
                }
                let r = if n > 0.0 { s / n } else { 0.0 };
                thr[ty * tw + tx] = (ratio * r).round().clamp(0.0, 255.0) as u8;
            }
        }
        TileReference { tiles_w: tw, thr }
    }

    /// Candidate thresholds for the tiles of row `j`, indexed by `i >> TILE_SHIFT`.
    fn row(&self, j: u32) -> &[u8] {
        let s = (j >> TILE_SHIFT) as usize * self.tiles_w;
        &self.thr[s..s + self.tiles_w]
    }
}
