//! The cup finder (seed §7): bottom-up scan, local threshold, Pavlidis border following,
//! acceptance by the blob's own evidence and by its size, sub-pixel centroid.
//!
//! 1. A coarse reference of the green's brightness: the mean of a sparse sample of each 32×32
//!    tile, averaged over the 3×3 tiles around it.
//! 2. Rows are scanned from the bottom (the green nearest the robot) outward, with row and column
//!    strides set from the smallest cup that can be on that row (a cup is never missed between
//!    samples); rows where no cup can be are skipped. A sample darker than `candidate_ratio` ×
//!    reference is a candidate.
//! 3. From the candidate the finder walks down to the darkest pixel near it (the blob's core)
//!    and thresholds half-way between the core and the green. The blob is border-followed in a
//!    window that holds the largest cup possible there; a blob that runs out of the window (the
//!    cup merged with a shadow darker than the green) is re-thresholded half-way nearer the
//!    core. The blob's own window then gives the seed's optimal threshold (so the histogram
//!    really is bimodal), kept when it outlines the same blob. A thin blob whose green is much
//!    brighter on one side than the other (a shadow edge crossing the cup) is cut again with
//!    a level per column, half-way between the core and that column's green. A thin blob
//!    refused under one level is cut again once more where the light around it is uneven, as
//!    the means at the two ends of its window and on the rows above and below it tell: column
//!    by column where the ends differ (an edge across the rows), or against each row's own
//!    green where the rows above and below differ (an edge along the cup's rows, which leaves
//!    the cup's row half-lit).
//! 4. The blob must look like a hole in the green: dark against the green right around it,
//!    solid, an ellipse (not a box), its major axis near horizontal unless it is nearly round,
//!    a smooth border; and of a size a cup can have there: with expected sizes (the nominal
//!    mount or a calibration), the expected cup where it is (row and column: a rolled camera's
//!    rows are not lines of one distance; a cup under 2.5 px tall on level green down to half
//!    its width, which is all the half-way threshold keeps of so thin an ellipse, and a row
//!    and a half of its width more or less in area; one under 2 px as pale as a cup lying
//!    across two rows); without ([`CupFinder::any_mount`]), the size and
//!    aspect of a 108 mm circle seen from *some* mount of the [`MountPrior`].
//! 5. Every blob that passes is a candidate cup; the most cup-like (darkest, most solid) wins.
//!    With expected sizes and none passing, the frame is searched again as from any mount, and
//!    the cup found so is taken where the expected sizes refused the blobs that held its centre
//!    only for their size: as too narrow (a cup partly in a shadow shows only its sunlit part),
//!    or as too wide or too tall where the cup found is smaller than that blob and within the
//!    expected size (the cup merged with shade under the sized pass's level).
//! 6. The centroid is grey-weighted over the region and a 1-pixel rim, against the green on the
//!    same row either side of it (which follows a shadow edge across the cup): anti-aliased rim
//!    pixels count by how dark they are, which makes it sub-pixel even for a cup a pixel tall.
//!    Where a row's pixels brighten steadily past the rim (the partly covered fringe on the
//!    sunlit side of a shadow edge, brighter than the one threshold), the fringe is weighted
//!    too and the green is measured beyond it.

use std::sync::{Arc, Mutex};

use super::border::{row_spans, trace_until, Contour, Heading, TraceError};
use super::geometry::{CameraGeometry, ExpectedCup, ExpectedSizes};
use super::histogram::{Histogram, Rect, ThresholdMethod};
use super::mount::{ImpliedMount, MountPrior, RowBounds};
use crate::frame::{any_below, any_below_either, below_mask, fold_bytes, next_set, GreyFrame};

/// Tuning of the cup finder. The defaults suit the hardware (`CameraGeometry::default`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CupFinderConfig {
    pub geometry: CameraGeometry,
    pub method: ThresholdMethod,
    /// A coarse-scan sample darker than this fraction of the local green is a candidate.
    pub candidate_ratio: f64,
    /// The window's two classes must differ by at least this fraction of the bright mean for
    /// its histogram threshold to be used.
    pub min_contrast: f64,
    /// The blob's core (the darkest three pixels in a row) may be at most this fraction of the
    /// green beside it: (blobs at least 2.5 px tall, thinner ones).
    pub max_dark_ratio: (f64, f64),
    /// Accepted blob area as a multiple of the expected cup area (min, max); for a cup
    /// expected under 2.5 px tall, ± 1.5 rows of the expected width (as for the height).
    pub area_range: (f64, f64),
    /// Accepted width as a multiple of the expected width (min, max).
    pub width_range: (f64, f64),
    /// The least accepted width, as a multiple of the expected width, of a cup expected under
    /// 2.5 px tall. The half-way threshold keeps only the middle of so thin an ellipse: its
    /// core is a pixel or two and noise darkens it (2σ at σ = 6 on a core 30–60 grey levels
    /// below the green), so the ends of the ellipse fall short of the threshold; at 0.5–1 px
    /// tall, 60–70 % of the width is left.
    #[serde(default = "default_thin_width_min")]
    pub thin_width_min: f64,
    /// Accepted height as a multiple of the expected height (min, max), ±1.5 px for far cups a
    /// pixel or two tall whose height the threshold cannot resolve.
    pub height_range: (f64, f64),
    /// Minimum fraction of the enclosed region that is dark.
    pub min_fill: f64,
    /// Maximum area / bounding-box area for a blob at least 8 px in both directions (an ellipse
    /// is π/4 ≈ 0.785, a rectangle 1).
    pub max_box_fill: f64,
    /// Largest angle of the major axis from the horizontal, for blobs not nearly round: roll
    /// and the perspective of a cup off the optic axis.
    pub max_axis_angle_deg: f64,
    /// Largest border length as a multiple of the fitted ellipse's perimeter.
    pub max_perimeter_ratio: f64,
    /// Give up after this many candidates (a frame full of dark clutter).
    pub max_candidates: usize,
}

impl Default for CupFinderConfig {
    fn default() -> Self {
        CupFinderConfig {
            geometry: CameraGeometry::default(),
            method: ThresholdMethod::Optimal,
            candidate_ratio: 0.6,
            min_contrast: 0.35,
            max_dark_ratio: (0.33, 0.45),
            area_range: (0.5, 2.0),
            width_range: (0.7, 1.45),
            thin_width_min: default_thin_width_min(),
            height_range: (0.5, 2.0),
            min_fill: 0.85,
            max_box_fill: 0.92,
            max_axis_angle_deg: 20.0,
            max_perimeter_ratio: 1.35,
            max_candidates: 256,
        }
    }
}

fn default_thin_width_min() -> f64 {
    0.5
}

/// Height under which a cup is thin: its threshold keeps less than its whole width, and its
/// core is too small for the stricter contrast limit.
const THIN_CUP_PX: f64 = 2.5;

/// The dimmer side of a blob's row over the brighter for the green to count as level (no
/// shadow edge between them): shade darkens a green by far more than this, while glare and
/// noise over three-pixel means move it by less.
const LEVEL_GREEN: f64 = 0.85;

/// The least darkening, as a share of the green, of a pixel a cup covers whole: 1 − r for a
/// hole whose inside is r of the green under the same light. A hole reflects a tenth to a fifth
/// of what the green does (r = 0.08–0.22 over the four lights of `ground::Light`, this
/// project's own choice of lights); 0.7 allows for r = 0.3.
const SUB_PIXEL_DARKENING: f64 = 0.7;

/// Tallest first cut (rows) of a blob beside a shadow edge that is cut again column by column
/// ([`CupFinder::across_shadow`]): taller cups hold whole pixels of hole on both sides of the
/// edge, under one level.
const SHADOW_CUT_ROWS: u32 = 4;

impl CupFinderConfig {
    /// The least accepted width factor for a cup expected `height_px` tall. `level_green`: the
    /// green is about as bright on both sides of the blob's row. Where it is not, a shadow
    /// edge may cross the cup and cut off its shaded part, and a thin blob short of the full
    /// width may be that part alone.
    fn min_width_factor(&self, height_px: f64, level_green: bool) -> f64 {
        if height_px < THIN_CUP_PX && level_green {
            self.width_range.0.min(self.thin_width_min)
        } else {
            self.width_range.0
        }
    }

    /// The widest blob accepted for a cup expected `width_px` wide, px.
    fn max_width_px(&self, width_px: f64) -> f64 {
        self.width_range.1 * width_px + 1.0
    }

    /// The tallest blob accepted for a cup expected `height_px` tall, px (a pixel and a half
    /// more for far cups whose height the threshold cannot resolve).
    fn max_height_px(&self, height_px: f64) -> f64 {
        self.height_range.1 * height_px + 1.5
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
    /// Full axes of the region's ellipse of inertia, pixels.
    pub major_px: f64,
    pub minor_px: f64,
    /// The blob's core (darkest three pixels in a row) over the green beside it.
    pub dark_ratio: f64,
    /// The cup expected at the centroid's row, when the finder has expected sizes.
    pub expected: Option<ExpectedCup>,
    /// The mount the cup implies, when the finder looks from any mount.
    pub implied_mount: Option<ImpliedMount>,
}

/// Why a blob or candidate was not the cup.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Rejection {
    /// The candidate's window has no dark class clearly apart from the green.
    NotBimodal,
    /// The candidate is not dark against the green around it.
    NotDarkLocally,
    /// Larger than any cup can be there, at every threshold tried.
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
    /// Not dark enough against the green around it for a hole.
    Contrast {
        dark_ratio: f64,
    },
    /// Elongated with the major axis far from horizontal.
    Tilted {
        angle_deg: f64,
    },
    /// The border is much longer than the ellipse's.
    Ragged {
        perimeter_ratio: f64,
    },
    /// No camera mount in range sees a cup of this size and aspect here.
    NoMount {
        major_px: f64,
        minor_px: f64,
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
    /// Blobs that passed every test; `cup` is the best of them.
    pub accepted: usize,
    /// Dark samples looked at closely (those no darker than the green a cup's half width to
    /// either side on their row are passed over first).
    pub candidates: usize,
    pub rejected: Vec<Rejected>,
}

/// What the finder knows about cup size.
#[derive(Debug, Clone)]
enum Sizes {
    /// Expected cup per row (nominal mount or calibration).
    Expected(ExpectedSizes),
    /// Any mount of the prior.
    AnyMount(MountPrior),
}

/// Per-row scan plan for one frame size: the smallest and largest cup on each row.
#[derive(Debug)]
struct RowPlan {
    size: (u32, u32),
    rows: Vec<Option<RowBounds>>,
    /// For expected sizes: the table used (scaled to the frame when needed).
    table: Option<ExpectedSizes>,
}

/// Finds the cup in grey frames. Build once, use for every frame.
#[derive(Debug)]
pub struct CupFinder {
    config: CupFinderConfig,
    sizes: Sizes,
    /// The last frame size's plan.
    plan: Mutex<Option<Arc<RowPlan>>>,
    /// With expected sizes: the mount-agnostic finder, asked when no blob fits them (see
    /// [`CupFinder::search`]).
    any_mount: Option<Box<CupFinder>>,
}

impl Clone for CupFinder {
    fn clone(&self) -> Self {
        CupFinder {
            config: self.config.clone(),
            sizes: self.sizes.clone(),
            plan: Mutex::new(None),
            any_mount: self.any_mount.clone(),
        }
    }
}

const TILE_SHIFT: u32 = 5;
/// A tile whose own mean is under this fraction of the 3×3 tiles' mean around it is shaded.
const SHADED_TILE: f64 = 0.75;
const TILE: u32 = 1 << TILE_SHIFT;

impl Default for CupFinder {
    /// The nominal mount's expected sizes (`CameraGeometry::default`).
    fn default() -> Self {
        Self::new(CupFinderConfig::default())
    }
}

/// The threshold a blob is cut at: one level, or one per pixel (beside a shadow edge, half-way
/// between the core's darkness and the green in each column, or on each row).
#[derive(Debug, Clone, Copy)]
enum Level<'a> {
    Flat(u8),
    /// Half-way between the core's share of its green and each pixel's own green, across a
    /// shadow's edge.
    Split(&'a ShadowSplit),
    /// The same against each row's own green, read either side of the blob.
    Rows(&'a RowGreen),
}

impl Level<'_> {
    #[inline]
    fn at(&self, i: i32, j: i32) -> u8 {
        match *self {
            Level::Flat(l) => l,
            Level::Split(s) => (s.share * s.green(i, j)).clamp(0.0, 254.0) as u8,
            Level::Rows(r) => (r.share * r.green(i, j)).clamp(0.0, 254.0) as u8,
        }
    }

    /// The green a pixel is weighed against, if not the row's green either side of the blob
    /// (which [`weighted_centroid`] reads itself).
    #[inline]
    fn green(&self, i: i32, j: i32) -> Option<f64> {
        match *self {
            Level::Flat(_) | Level::Rows(_) => None,
            Level::Split(s) => Some(s.green(i, j)),
        }
    }
}

/// The green of each row around a thin blob, read at the two ends of its window (the mean of
/// [`ROW_GREEN_RUN`] pixels) and taken as straight between them. A cup under a few pixels tall
/// lies on a row or two, and the green of its own rows is what darkens under it, whatever the
/// light does above and below: a shadow's edge along the cup's row leaves that row half-lit,
/// brighter than the shade under it and dimmer than the sun above.
#[derive(Debug)]
struct RowGreen {
    i0: i32,
    i1: i32,
    j0: i32,
    ends: Vec<(f64, f64)>,
    /// The core's darkness as a share of its row's green, half-way to the green: the cut.
    share: f64,
    /// The core's row.
    core_row: i32,
    /// The window's left and right ends differ: a shadow's edge crosses the rows.
    across: bool,
}

/// The rows a thin blob's second cut reads its green on, two either side of its first cut
/// `first`, and the window it is traced in: those rows across `window`, so that the cut may
/// use the first cut's rows and one either side (a blob that reaches the window's border rows
/// has run off along a shadow's edge: it is too large). None at the frame's top or bottom.
fn second_cut_rows(first: Rect, window: Rect, height: u32) -> Option<((i32, i32), Rect)> {
    let (ja, jb) = (first.j0 as i32 - 2, first.j1 as i32 + 1);
    if ja < 0 || jb >= height as i32 {
        return None;
    }
    let traced = Rect {
        j0: ja as u32,
        j1: jb as u32 + 1,
        ..window
    };
    Some(((ja, jb), traced))
}

/// Pixels averaged at each end of a row for [`RowGreen`]: σ = 6 noise becomes 2.7.
const ROW_GREEN_RUN: i32 = 5;

impl RowGreen {
    /// The rows of a thin blob's first cut `first` and two either side, across `window`; None
    /// at the frame's top or bottom, or where the light is level.
    fn around(
        frame: &GreyFrame,
        window: Rect,
        first: Rect,
        (mi, mj, m, _): (u32, u32, u8, f64),
    ) -> Option<Self> {
        let ((ja, jb), _) = second_cut_rows(first, window, frame.height())?;
        RowGreen::new(
            frame,
            (window.i0 as i32, window.i1 as i32),
            (ja, jb),
            (mi as i32, mj as i32, m),
        )
    }

    /// Rows `ja..=jb` between columns `i0` and `i1 - 1`, the blob's core at `(mi, mj)` of grey `m`.
    fn new(
        frame: &GreyFrame,
        (i0, i1): (i32, i32),
        (ja, jb): (i32, i32),
        (mi, mj, m): (i32, i32, u8),
    ) -> Option<Self> {
        if i1 - i0 < 2 * ROW_GREEN_RUN + 1 {
            return None;
        }
        let ends = (ja..=jb)
            .map(|j| {
                let line = frame.row(j as u32);
                let run = |a: i32| {
                    let s: u32 = line[a as usize..(a + ROW_GREEN_RUN) as usize]
                        .iter()
                        .map(|&p| u32::from(p))
                        .sum();
                    f64::from(s) / f64::from(ROW_GREEN_RUN)
                };
                (run(i0), run(i1 - ROW_GREEN_RUN))
            })
            .collect::<Vec<(f64, f64)>>();
        // Under level light the one level has cut the blob as well as this would. Level: the
        // left ends and the right ends, and the top two rows' ends and the bottom two rows',
        // each as bright as the other within [`LEVEL_GREEN`] (means over many pixels, so that
        // noise does not pass for a shadow).
        fn mean(v: impl Iterator<Item = f64>) -> f64 {
            let (s, n) = v.fold((0.0, 0.0), |(s, n), x| (s + x, n + 1.0));
            s / f64::max(n, 1.0)
        }
        let both = |e: &(f64, f64)| 0.5 * (e.0 + e.1);
        let left = mean(ends.iter().map(|e| e.0));
        let right = mean(ends.iter().map(|e| e.1));
        let top = mean(ends.iter().take(2).map(both));
        let bottom = mean(ends.iter().rev().take(2).map(both));
        let level = |a: f64, b: f64| a.min(b) >= LEVEL_GREEN * a.max(b);
        if level(left, right) && level(top, bottom) {
            return None;
        }
        let mut rows = RowGreen {
            i0,
            i1,
            j0: ja,
            ends,
            share: 0.5,
            core_row: mj,
            across: !level(left, right),
        };
        let core_green = rows.green(mi, mj);
        if core_green <= f64::from(m) {
            return None;
        }
        rows.share = 0.5 * (f64::from(m) / core_green + 1.0);
        Some(rows)
    }

    fn green(&self, i: i32, j: i32) -> f64 {
        let k = (j - self.j0).clamp(0, self.ends.len() as i32 - 1).max(0) as usize;
        let Some(&(l, r)) = self.ends.get(k) else {
            return 0.0;
        };
        // The runs' centres.
        let half = f64::from(ROW_GREEN_RUN - 1) / 2.0;
        let (a, b) = (f64::from(self.i0) + half, f64::from(self.i1 - 1) - half);
        let t = ((f64::from(i) - a) / (b - a).max(1.0)).clamp(0.0, 1.0);
        l + t * (r - l)
    }
}

/// The green around a thin blob that a shadow's edge crosses: the three-pixel means of the
/// rows `ja` and `jb` either side of it, column by column, the dimmer and the brighter of the
/// two, and where the edge crosses each row. A pixel's green is the brighter on the sunlit side
/// of the edge, taken as straight between its two crossings, and the dimmer on the shaded side.
/// (An edge that crosses the cup obliquely moves a few columns between the two rows, and in
/// those columns one row is in shade and the other in sun.) Without two crossings of one
/// orientation near the blob, every pixel takes the dimmer green.
#[derive(Debug)]
struct ShadowSplit {
    i0: i32,
    ja: i32,
    jb: i32,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The edge's column on rows `ja` and `jb`, and whether the sunlit side is to the right.
    edge: Option<(f64, f64, bool)>,
    /// The core's darkness as a share of its green, half-way to the green: the cut.
    share: f64,
}

impl ShadowSplit {
    /// `core`: the blob's core column, near which the edge is looked for.
    fn new(frame: &GreyFrame, (i0, i1): (i32, i32), (ja, jb): (i32, i32), core: i32) -> Self {
        let means = |j: i32| -> Vec<f64> {
            let line = frame.row(j as u32);
            (i0..i1).map(|i| mean3(line, i64::from(i))).collect()
        };
        let (a, b) = (means(ja), means(jb));
        let lo: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x.min(*y)).collect();
        let hi: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x.max(*y)).collect();
        let darkest = lo.iter().copied().fold(f64::INFINITY, f64::min);
        let brightest = hi.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mid = 0.5 * (darkest + brightest);
        // The crossing of `mid` nearest the core: its column and whether it brightens rightward.
        let crossing = |g: &[f64]| -> Option<(f64, bool)> {
            g.windows(2)
                .enumerate()
                .filter(|(_, p)| (p[0] < mid) != (p[1] < mid))
                .map(|(k, p)| {
                    let f = ((mid - p[0]) / (p[1] - p[0])).clamp(0.0, 1.0);
                    (f64::from(i0) + k as f64 + f, p[1] > p[0])
                })
                .min_by(|x, y| {
                    (x.0 - f64::from(core))
                        .abs()
                        .total_cmp(&(y.0 - f64::from(core)).abs())
                })
        };
        let edge = match (crossing(&a), crossing(&b)) {
            (Some((ea, ra)), Some((eb, rb))) if ra == rb => Some((ea, eb, ra)),
            _ => None,
        };
        ShadowSplit {
            i0,
            ja,
            jb,
            lo,
            hi,
            edge,
            share: 0.5,
        }
    }

    fn green(&self, i: i32, j: i32) -> f64 {
        let k = (i - self.i0).clamp(0, self.lo.len() as i32 - 1).max(0) as usize;
        let (Some(&lo), Some(&hi)) = (self.lo.get(k), self.hi.get(k)) else {
            return 0.0;
        };
        let Some((ea, eb, right)) = self.edge else {
            return lo;
        };
        let t = f64::from(j - self.ja) / f64::from((self.jb - self.ja).max(1));
        let e = ea + t * (eb - ea);
        let sunlit = if right {
            f64::from(i) > e
        } else {
            f64::from(i) < e
        };
        if sunlit {
            hi
        } else {
            lo
        }
    }
}

/// A blob traced and rejected: the region its first (widest) cut enclosed, as row spans from
/// row `j0`, and the grey level of the core it was cut from.
struct Traced {
    j0: i32,
    spans: Vec<(i32, i32)>,
    core: u8,
}

impl Traced {
    fn holds(&self, i: i32, j: i32) -> bool {
        usize::try_from(j - self.j0)
            .ok()
            .and_then(|k| self.spans.get(k))
            .is_some_and(|&(a, b)| a <= i && i <= b)
    }
}

/// A blob that passed, with its ranking score.
struct Candidate {
    cup: CupDetection,
    score: f64,
}

impl CupFinder {
    /// Expected sizes from the config's geometry, for frames of the geometry's size (other sizes
    /// are scaled per call).
    pub fn new(config: CupFinderConfig) -> Self {
        let g = &config.geometry;
        let sizes = ExpectedSizes::from_geometry(g, g.width_px, g.height_px);
        Self::with_sizes(config, sizes)
    }

    /// With a table of expected cup sizes the session computed itself (e.g. from a calibrated
    /// rig); frames of another size are matched against the config's geometry instead.
    pub fn with_sizes(config: CupFinderConfig, sizes: ExpectedSizes) -> Self {
        CupFinder {
            any_mount: Some(Box::new(Self::any_mount_with(
                config.clone(),
                MountPrior::default(),
            ))),
            config,
            sizes: Sizes::Expected(sizes),
            plan: Mutex::new(None),
        }
    }

    /// Without a calibration: a cup as seen from any mount of `prior`.
    pub fn any_mount_with(config: CupFinderConfig, prior: MountPrior) -> Self {
        CupFinder {
            config,
            sizes: Sizes::AnyMount(prior),
            plan: Mutex::new(None),
            any_mount: None,
        }
    }

    /// Without a calibration, the default prior (heights 0.3–2 m, tilts 5–35°, roll ±5°).
    pub fn any_mount() -> Self {
        Self::any_mount_with(CupFinderConfig::default(), MountPrior::default())
    }

    pub fn config(&self) -> &CupFinderConfig {
        &self.config
    }

    /// The nearest cup, if any.
    pub fn find(&self, frame: &GreyFrame) -> Option<CupDetection> {
        self.search(frame).cup
    }

    fn plan(&self, w: u32, h: u32) -> Arc<RowPlan> {
        let mut slot = self.plan.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = slot.as_ref().filter(|p| p.size == (w, h)) {
            return p.clone();
        }
        let cfg = &self.config;
        let plan = match &self.sizes {
            Sizes::AnyMount(prior) => RowPlan {
                size: (w, h),
                rows: prior.row_bounds(w, h),
                table: None,
            },
            Sizes::Expected(table) => {
                let table = if table.frame_size() == (w, h) {
                    table.clone()
                } else {
                    ExpectedSizes::from_geometry(&cfg.geometry, w, h)
                };
                let rows = (0..h)
                    .map(|j| {
                        table.row_extent(j).map(|e| RowBounds {
                            min_width_px: cfg.min_width_factor(e.min_height_px, true)
                                * e.min_width_px,
                            max_width_px: cfg.max_width_px(e.max_width_px),
                            min_height_px: (cfg.height_range.0 * e.min_height_px - 1.5).max(0.5),
                            max_height_px: cfg.max_height_px(e.max_height_px),
                        })
                    })
                    .collect();
                RowPlan {
                    size: (w, h),
                    rows,
                    table: Some(table),
                }
            }
        };
        let plan = Arc::new(plan);
        *slot = Some(plan.clone());
        plan
    }

    /// The best cup, with the rejected blobs and candidates on the way.
    ///
    /// With expected sizes, a frame where no blob fits them is searched again as from any
    /// mount. A cup found so is taken if the expected sizes refused the blobs that held its
    /// centre only for their size: as too narrow (a cup partly in a shadow shows only its
    /// sunlit part, narrower than the whole cup the sizes expect, but by its own evidence still
    /// a cup), or as too wide or too tall where the cup found is narrower or shorter than the
    /// refused blob and within the expected size (under the sized pass's level the cup merged
    /// with shade beside it, which the pass from any mount cut it out of). A blob refused for
    /// anything else (too pale for its size, ragged, in no place a cup is expected), or as too
    /// large when the cup found is as large, stays refused.
    pub fn search(&self, frame: &GreyFrame) -> CupSearch {
        let mut out = self.search_sized(frame);
        let Some(any) = self.any_mount.as_deref().filter(|_| out.cup.is_none()) else {
            return out;
        };
        let alt = any.search_sized(frame);
        out.candidates += alt.candidates;
        if let Some(cup) = alt.cup {
            let cfg = &self.config;
            let (ci, cj) = (cup.centroid_i.round(), cup.centroid_j.round());
            let (cw, ch) = (f64::from(cup.bbox.width()), f64::from(cup.bbox.height()));
            // The refusals of blobs that held the cup's centre: the cup itself, or a blob the
            // cup was merged into under the sized pass's level.
            let mut refused = out
                .rejected
                .iter()
                .filter(|r| ci >= 0.0 && cj >= 0.0 && r.region.contains(ci as u32, cj as u32))
                .peekable();
            let only_size = refused.peek().is_some()
                && refused.all(|r| match r.reason {
                    // The sunlit part of a cup partly in a shadow.
                    Rejection::Width {
                        width_px,
                        expected_px,
                    } if f64::from(width_px) < expected_px => true,
                    // A blob wider or taller than a cup, which the pass from any mount cut
                    // the cup out of: the cup itself is narrower (shorter) than that blob and
                    // within the expected size.
                    Rejection::Width {
                        width_px,
                        expected_px,
                    } => cw < f64::from(width_px) && cw <= cfg.max_width_px(expected_px),
                    Rejection::Height {
                        height_px,
                        expected_px,
                    } => ch < f64::from(height_px) && ch <= cfg.max_height_px(expected_px),
                    _ => false,
                });
            if only_size {
                out.accepted += 1;
                out.cup = Some(cup);
            }
        }
        out.rejected.extend(alt.rejected);
        out
    }

    fn search_sized(&self, frame: &GreyFrame) -> CupSearch {
        let (w, h) = (frame.width(), frame.height());
        let plan = self.plan(w, h);
        let refs = TileReference::new(frame, self.config.candidate_ratio);
        let mut out = CupSearch::default();
        let mut found: Vec<Candidate> = Vec::new();
        // Regions already looked at: rejected blobs and accepted ones.
        let mut seen: Vec<Rect> = Vec::new();
        // Blobs traced and failed, with their cores.
        let mut traced: Vec<Traced> = Vec::new();
        let mut examined = 0usize;
        let px = frame.pixels();
        // The candidate threshold of every pixel of the tile row being scanned.
        let mut thr_px = vec![0u8; w as usize];
        let mut thr_px_tile_row = None;
        let mut below = Vec::with_capacity((w as usize).div_ceil(64));
        let mut pair_rows = true;
        let mut j = h as i64 - 1;
        'rows: while j >= 0 {
            let row = j as u32;
            let Some(rb) = plan.rows[row as usize] else {
                j -= 1;
                continue;
            };
            let step = row_step(rb);
            let thr_row = refs.row(row);
            let line = &px[row as usize * w as usize..(row as usize + 1) * w as usize];
            // Most rows hold no candidate at all: the whole row against its pixels' thresholds
            // at once (which vectorises), then the tiles of a row that does.
            let tile_row = row >> TILE_SHIFT;
            if thr_px_tile_row != Some(tile_row) {
                for (tile, &t) in thr_px.chunks_mut(TILE as usize).zip(thr_row) {
                    tile.fill(t);
                }
                thr_px_tile_row = Some(tile_row);
            }
            // Where the next row is scanned too, under the same thresholds, the two are tested
            // in one pass while rows come without candidates.
            if step == 1 && pair_rows && j >= 1 && ((j - 1) as u32) >> TILE_SHIFT == tile_row {
                let next = (j - 1) as usize;
                let scanned = plan.rows[next].is_some_and(|b| row_step(b) == 1);
                let next_line = &px[next * w as usize..(next + 1) * w as usize];
                if scanned && !any_below_either(line, next_line, &thr_px) {
                    j -= 2;
                    continue;
                }
            }
            if !any_below(line, &thr_px) {
                pair_rows = true;
                j -= step;
                continue;
            }
            pair_rows = false;
            // The row's candidates as bits (which vectorises), walked from one to the next.
            below_mask(line, &thr_px, &mut below);
            let mut i = 0usize;
            while let Some(next) = next_set(&below, i) {
                let (ci, cj) = (next as u32, row);
                if let Some(r) = seen.iter().find(|r| r.contains(ci, cj)) {
                    i = (r.i1 as usize).max(ci as usize + 1);
                    continue;
                }
                if !darker_than_a_side(line, ci as usize, rb.min_width_px) {
                    i = ci as usize + 2;
                    continue;
                }
                let bg = refs.green(ci, cj);
                // The run of candidates this one starts, at most the widest cup long, shares
                // its darkest three pixels on this row: where even they are too pale against
                // the green beside them (the shade along a shadow's edge), the rest of the run
                // is passed over. The rows through a cup's middle hold its darkest pixels, and
                // the scan's rows are under half the least cup's height apart.
                if line.len() >= 3 {
                    let cap = (ci as usize + (rb.max_width_px as usize).max(4)).min(line.len());
                    let run_end = ci as usize
                        + line[ci as usize..cap]
                            .iter()
                            .zip(&thr_px[ci as usize..cap])
                            .position(|(&p, &t)| p >= t)
                            .unwrap_or(cap - ci as usize);
                    let core = (ci as usize..run_end.max(ci as usize + 1))
                        .min_by_key(|&k| sum3(line, k as i64))
                        .unwrap_or(ci as usize);
                    if sides_too_dim(line, core, rb, self.config.candidate_ratio, bg) {
                        i = run_end.max(ci as usize + 1);
                        continue;
                    }
                }
                out.candidates += 1;
                match self.examine(frame, &plan, (ci, cj), rb, bg, &mut traced) {
                    Ok(c) => {
                        let b = c.cup.bbox;
                        seen.push(grow(b, 1, w, h));
                        i = (b.i1 as usize).max(ci as usize + 1);
                        found.push(c);
                        examined += 1;
                    }
                    Err(None) => i = ci as usize + 2,
                    Err(Some(rej)) => {
                        let skip = rej.region.i1 as usize;
                        seen.push(rej.region);
                        out.rejected.push(rej);
                        i = skip.max(ci as usize + 1);
                        examined += 1;
                    }
                }
                if examined >= self.config.max_candidates {
                    break 'rows;
                }
            }
            j -= step;
        }
        out.accepted = found.len();
        out.cup = found
            .into_iter()
            .max_by(|a, b| a.score.total_cmp(&b.score))
            .map(|c| c.cup);
        out
    }

    /// Look at the blob under one candidate.
    fn examine(
        &self,
        frame: &GreyFrame,
        plan: &RowPlan,
        (ci, cj): (u32, u32),
        rb: RowBounds,
        bg: f64,
        traced: &mut Vec<Traced>,
    ) -> Result<Candidate, Option<Rejected>> {
        let (w, h) = (frame.width(), frame.height());
        let cfg = &self.config;
        let px = frame.pixels();
        let at = |i: u32, j: u32| px[j as usize * w as usize + i as usize];
        let reject = |region: Rect, reason| Some(Rejected { region, reason });
        let near = Rect::clamped(
            ci as i64 - (0.5 * rb.min_width_px) as i64,
            cj as i64 - (rb.min_height_px as i64).max(1),
            ci as i64 + (0.5 * rb.min_width_px) as i64 + 1,
            cj as i64 + 1,
            w,
            h,
        );
        // The blob's core: walk to the darkest pixel around the candidate.
        let (mut mi, mut mj) = (ci, cj);
        let mut m = at(mi, mj);
        for _ in 0..64 {
            let mut best = (mi, mj, m);
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    let (ni, nj) = (mi as i64 + di, mj as i64 + dj);
                    if ni < 0 || nj < 0 || ni >= w as i64 || nj >= h as i64 {
                        continue;
                    }
                    let p = at(ni as u32, nj as u32);
                    if p < best.2 {
                        best = (ni as u32, nj as u32, p);
                    }
                }
            }
            if best.2 >= m {
                break;
            }
            (mi, mj, m) = best;
        }
        // A core inside a blob already traced and failed, no darker than that blob's core,
        // gives the same cuts again (a leaf or a shadow's shade seen from many candidates). A
        // cup merged with such a blob, or lying in the same shade, has a darker core.
        if traced
            .iter()
            .any(|t| m >= t.core && t.holds(mi as i32, mj as i32))
        {
            return Err(None);
        }
        // A lone dark pixel (sensor noise, a blade's shadow) is not a blob: the core and its
        // row neighbours together must be dark, against the green either side on the same
        // row (the brightest three-pixel mean out to the widest cup's half width, the dimmer
        // side of the two): green in the same shadow as the candidate is not a cup.
        let line = frame.row(mj);
        if w < 3 {
            return Err(None);
        }
        let mean3 = mean3(line, mi as i64);
        if sides_too_dim(line, mi as usize, rb, cfg.candidate_ratio, bg) {
            return Err(None);
        }
        // The same above and below the core, out to the tallest cup's height: a strip of shade
        // with sun either side of it on the row is as dark above and below.
        if column_too_dim(frame, (mi, mj), rb, cfg.candidate_ratio, mean3, bg) {
            return Err(None);
        }
        let (step, reach) = side_reach(rb);
        // The brightest three-pixel mean going `dir` (−1 left, +1 right) out to the reach.
        let brightest = |dir: i64| {
            let mut best = 0u16;
            let mut d = step;
            while d <= reach {
                best = best.max(sum3(line, mi as i64 + dir * d));
                d += step;
            }
            f64::from(best) / 3.0
        };
        let (left, right) = (brightest(-1), brightest(1));
        let local = left.min(right).min(bg * 1.5);
        let level_green = left.min(right) >= LEVEL_GREEN * left.max(right);
        if mean3 > cfg.candidate_ratio * local {
            return Err(None);
        }
        // Too pale to pass as a hole's core whatever its outline: against the green beside
        // the blob, which the brighter side's brightest mean bounds from above (the dimmer
        // side's may be a shadow while `measure` weighs both), no cup is paler than the thin
        // limit, except a sub-pixel cup where sizes expect one under 2.5 px tall (whose
        // allowance `measure` works out at the blob's centroid).
        let sub_pixel_possible = match (&self.sizes, &plan.table) {
            (Sizes::Expected(_), Some(table)) => table
                .at(f64::from(mi), f64::from(mj))
                .is_none_or(|e| e.height_px < THIN_CUP_PX),
            _ => false,
        };
        let brighter = left.max(right);
        if !sub_pixel_possible && mean3 > cfg.max_dark_ratio.1 * brighter {
            return Err(reject(
                near,
                Rejection::Contrast {
                    dark_ratio: mean3 / brighter,
                },
            ));
        }
        let bg = local;
        // Room for the largest cup possible here, with green around it.
        let (hw, hh) = (0.6 * rb.max_width_px + 4.0, 1.1 * rb.max_height_px + 4.0);
        let window = Rect::clamped(
            (mi as f64 - hw) as i64,
            (mj as f64 - hh) as i64,
            (mi as f64 + hw) as i64 + 1,
            (mj as f64 + hh) as i64 + 1,
            w,
            h,
        );
        let mut level = ((f64::from(m) + bg) / 2.0).clamp(0.0, 254.0) as u8;
        let mut last = Rejection::TooLarge;
        let mut last_region = near;
        // The region of the first cut traced (the widest), kept if the blob fails.
        let mut first_cut = None;
        let mut second_tried = false;
        // The core, as the cuts after the first take it.
        let core = (mi, mj, m, mean3);
        let outcome = 'cuts: {
            for _ in 0..4 {
                match trace_blob(frame, window, Level::Flat(level), (mi, mj)) {
                    // Merged with a shadow darker than the green, or cut by the frame: try nearer
                    // the core.
                    Err(r @ (Rejection::TooLarge | Rejection::AtFrameEdge)) => {
                        last = r;
                        last_region = near;
                    }
                    Err(r) => break 'cuts Err(reject(near, r)),
                    Ok((contour, bbox)) => {
                        // Not a thin blob by a shadow's edge: the column-by-column cut that
                        // finds such a cup whole depends on where its core is.
                        let thin_by_shadow = !level_green && bbox.height() <= SHADOW_CUT_ROWS;
                        if first_cut.is_none() && !thin_by_shadow {
                            first_cut = row_spans(&contour);
                        }
                        if thin_by_shadow {
                            if let Some(c) =
                                self.across_shadow(frame, plan, window, bbox, core, true)
                            {
                                break 'cuts Ok(c);
                            }
                        }
                        let cut = bbox;
                        let (contour, bbox, lvl) = self.refine(frame, contour, bbox, level, m, bg);
                        let lvl = Level::Flat(lvl);
                        let mut measured =
                            self.measure(frame, plan, &contour, bbox, lvl, (mean3, level_green));
                        // A thin blob refused under one level may be a cup in uneven light that
                        // the look along its core's row took for level: cut across the shadow's
                        // edge column by column where the two ends of the window differ, and
                        // against each row's own green where the rows above and below do (an
                        // edge along the cup's rows).
                        if measured.is_err() && !second_tried && cut.height() <= SHADOW_CUT_ROWS {
                            second_tried = true;
                            let second = match RowGreen::around(frame, window, cut, core) {
                                Some(rows) if rows.across => (!thin_by_shadow)
                                    .then(|| {
                                        self.across_shadow(frame, plan, window, cut, core, false)
                                    })
                                    .flatten(),
                                Some(rows) => {
                                    self.across_rows(frame, plan, window, cut, &rows, core)
                                }
                                None => None,
                            };
                            if let Some(c) = second {
                                measured = Ok(c);
                            }
                        }
                        match measured {
                            Ok(c) => break 'cuts Ok(c),
                            // Merged with something darker than the green around it (a shadow, a
                            // leaf at its rim): try nearer the core.
                            Err(Rejected {
                                region,
                                reason:
                                    r @ (Rejection::Fill { .. }
                                    | Rejection::Ragged { .. }
                                    | Rejection::Boxy { .. }
                                    | Rejection::Tilted { .. }),
                            }) => {
                                last = r;
                                // A merged blob's box may hold the cup: skip only its core's row.
                                last_region = if matches!(r, Rejection::Fill { .. }) {
                                    near
                                } else {
                                    region
                                };
                            }
                            // Too pale: only this candidate's neighbourhood is done with (shaded
                            // green around a cup in the same shadow must not hide the cup).
                            Err(Rejected {
                                reason: r @ Rejection::Contrast { .. },
                                ..
                            }) => break 'cuts Err(reject(near, r)),
                            Err(r) => break 'cuts Err(Some(r)),
                        }
                    }
                }
                let next = ((u16::from(m) + u16::from(level)) / 2) as u8;
                if next <= m || next == level {
                    break;
                }
                level = next;
            }
            Err(reject(last_region, last))
        };
        if outcome.is_err() {
            if let Some((j0, spans)) = first_cut {
                traced.push(Traced { j0, spans, core: m });
            }
        }
        outcome
    }

    /// A thin blob beside a shadow edge, cut again half-way between the core's darkness and the
    /// green of each column. One level set from the dimmer green keeps only the shaded part of a
    /// cup a few pixels tall: on the sunlit side its partly covered pixels mix the hole with a
    /// green twice as bright or more and stay above it. The green of a column is the dimmer of the
    /// three-pixel means two rows above and below the first cut (so a column the shadow's edge
    /// crosses counts as shaded). Kept when it passes as a cup (at the full width expected, if
    /// sizes are) and, with `widen`, is wider than the first cut (a first cut that passed as a
    /// cup is kept over one no wider).
    fn across_shadow(
        &self,
        frame: &GreyFrame,
        plan: &RowPlan,
        window: Rect,
        first: Rect,
        (mi, mj, m, core): (u32, u32, u8, f64),
        widen: bool,
    ) -> Option<Candidate> {
        let ((ja, jb), traced) = second_cut_rows(first, window, frame.height())?;
        if frame.width() < 3 {
            return None;
        }
        let mut split = ShadowSplit::new(
            frame,
            (window.i0 as i32, window.i1 as i32),
            (ja, jb),
            mi as i32,
        );
        let g_core = split.green(mi as i32, mj as i32);
        if g_core <= f64::from(m) {
            return None;
        }
        // Half-way between the core's share of its green and the green itself.
        split.share = 0.5 * (f64::from(m) / g_core + 1.0);
        let level = Level::Split(&split);
        // The cup is as tall in the sun as in the shade: the new cut stays within the first
        // cut's rows and the one either side, or it has run off along the shadow's edge.
        let (contour, bbox) = trace_blob(frame, traced, level, (mi, mj)).ok()?;
        if widen && bbox.width() <= first.width() {
            return None;
        }
        // Cut on both sides of the edge, a thin cup keeps the middle of its width as on level
        // green; without the edge found, the sunlit part may still be cut off, so the thin
        // cup's allowance does not apply.
        let whole = split.edge.is_some();
        self.measure(frame, plan, &contour, bbox, level, (core, whole))
            .ok()
    }

    /// A thin blob cut again half-way between the core's darkness and the green of each row
    /// (`rows`, read for the rows of the first cut and two either side), within the first
    /// cut's rows and one either side. Kept when it passes as a cup.
    fn across_rows(
        &self,
        frame: &GreyFrame,
        plan: &RowPlan,
        window: Rect,
        first: Rect,
        rows: &RowGreen,
        (mi, mj, _, core): (u32, u32, u8, f64),
    ) -> Option<Candidate> {
        let (_, traced) = second_cut_rows(first, window, frame.height())?;
        let level = Level::Rows(rows);
        // As across a shadow's edge: a blob on the window's border rows or columns has run off
        // beyond the rows and columns the green was read for.
        let (contour, bbox) = trace_blob(frame, traced, level, (mi, mj)).ok()?;
        self.measure(frame, plan, &contour, bbox, level, (core, true))
            .ok()
    }

    /// The seed's threshold from the blob's own neighbourhood, kept if it outlines the same
    /// blob (the window's histogram is then bimodal: green and this blob).
    fn refine(
        &self,
        frame: &GreyFrame,
        contour: Contour,
        bbox: Rect,
        level: u8,
        m: u8,
        bg: f64,
    ) -> (Contour, Rect, u8) {
        let (w, h) = (frame.width(), frame.height());
        let cfg = &self.config;
        let (bw, bh) = (bbox.width() as i64, bbox.height() as i64);
        let pad = bw.max(bh).max(4);
        let own = Rect::clamped(
            bbox.i0 as i64 - pad,
            bbox.j0 as i64 - pad,
            bbox.i1 as i64 + pad,
            bbox.j1 as i64 + pad,
            w,
            h,
        );
        let stride = ((own.area() as f64 / 2048.0).sqrt() as u32).max(1);
        if let Some(t) = cfg.method.apply(&Histogram::of_region(frame, own, stride)) {
            let bimodal = t.mean_bright - t.mean_dark >= cfg.min_contrast * t.mean_bright;
            if bimodal && t.level > m && f64::from(t.level) < bg && t.level != level {
                // The blob's own core is where the trace starts.
                let start = contour.pixels.first().map(|&(i, j)| (i as u32, j as u32));
                let flat = Level::Flat(t.level);
                if let Some(Ok((c2, b2))) = start.map(|s| trace_blob(frame, own, flat, s)) {
                    let a0 = bbox.area() as f64;
                    let a1 = b2.area() as f64;
                    if a1 >= 0.7 * a0 && a1 <= 1.4 * a0 {
                        return (c2, b2, t.level);
                    }
                }
            }
        }
        (contour, bbox, level)
    }

    /// Area, shape and centroid of a traced blob; accept or reject it.
    fn measure(
        &self,
        frame: &GreyFrame,
        plan: &RowPlan,
        contour: &Contour,
        bbox: Rect,
        level: Level<'_>,
        (core, level_green): (f64, bool),
    ) -> Result<Candidate, Rejected> {
        let cfg = &self.config;
        let (fw, fh) = (frame.width(), frame.height());
        let grown = grow(bbox, 1, fw, fh);
        let reject = |reason| Rejected {
            region: grown,
            reason,
        };
        let w = fw as usize;
        let px = frame.pixels();
        let Some((sj0, spans)) = row_spans(contour) else {
            return Err(reject(Rejection::Trace));
        };
        let mut area = 0u32;
        let mut dark = 0u32;
        // Moments of the enclosed region.
        let (mut si, mut sj, mut sii, mut sjj, mut sij) = (0f64, 0f64, 0f64, 0f64, 0f64);
        for (k, &(a, b)) in spans.iter().enumerate() {
            let j = (sj0 + k as i32) as usize;
            let n = (b - a + 1) as u32;
            area += n;
            let (a, b) = (a as f64, b as f64);
            let nf = n as f64;
            let s1 = nf * (a + b) / 2.0;
            let s2 = (b * (b + 1.0) * (2.0 * b + 1.0) - (a - 1.0) * a * (2.0 * a - 1.0)) / 6.0;
            let jf = j as f64;
            si += s1;
            sj += nf * jf;
            sii += s2;
            sjj += nf * jf * jf;
            sij += s1 * jf;
            let line = &px[j * w + a as usize..=j * w + b as usize];
            match level {
                Level::Flat(l) => dark += line.iter().filter(|&&p| p <= l).count() as u32,
                Level::Split(_) | Level::Rows(_) => {
                    for (t, &p) in line.iter().enumerate() {
                        if p <= level.at(a as i32 + t as i32, j as i32) {
                            dark += 1;
                        }
                    }
                }
            }
        }
        let n = f64::from(area.max(1));
        let (mi, mj) = (si / n, sj / n);
        // Pixel quantisation: each pixel adds 1/12 to the variance along each axis.
        let cii = (sii / n - mi * mi + 1.0 / 12.0).max(1.0 / 12.0);
        let cjj = (sjj / n - mj * mj + 1.0 / 12.0).max(1.0 / 12.0);
        let cij = sij / n - mi * mj;
        let tr = 0.5 * (cii + cjj);
        let disc = (0.25 * (cii - cjj).powi(2) + cij * cij).sqrt();
        // A uniform ellipse of full axis L has variance L²/16 along it.
        let major = 4.0 * (tr + disc).sqrt();
        let minor = 4.0 * (tr - disc).max(0.0).sqrt();
        let angle_deg = (0.5 * (2.0 * cij).atan2(cii - cjj)).to_degrees();
        let (bw, bh) = (bbox.width(), bbox.height());

        let fill = dark as f64 / n;
        if fill < cfg.min_fill {
            return Err(reject(Rejection::Fill { fill }));
        }
        let box_fill = area as f64 / (bw as f64 * bh as f64);
        if bw >= 8 && bh >= 8 && box_fill > cfg.max_box_fill {
            return Err(reject(Rejection::Boxy { box_fill }));
        }
        if major >= 6.0 && minor < 0.8 * major && angle_deg.abs() > cfg.max_axis_angle_deg {
            return Err(reject(Rejection::Tilted { angle_deg }));
        }
        if major >= 10.0 && minor >= 3.0 {
            let (a, b) = (major / 2.0, minor / 2.0);
            let ellipse =
                std::f64::consts::PI * (3.0 * (a + b) - ((3.0 * a + b) * (a + 3.0 * b)).sqrt());
            let perimeter_ratio = contour.perimeter_px() / ellipse;
            if perimeter_ratio > cfg.max_perimeter_ratio {
                return Err(reject(Rejection::Ragged { perimeter_ratio }));
            }
        }
        let core_row = match level {
            Level::Rows(r) => Some(r.core_row),
            _ => None,
        };
        let Some(cent) = weighted_centroid(frame, sj0, &spans, level, core_row) else {
            return Err(reject(Rejection::NotDarkLocally));
        };
        // Cut row by row, the core is weighed against the green beside the blob on its own row.
        let green = cent.core_row_green.unwrap_or(cent.green);
        let dark_ratio = core / green.max(1.0);
        let max_ratio = if minor >= THIN_CUP_PX {
            cfg.max_dark_ratio.0
        } else {
            cfg.max_dark_ratio.1
        };
        // A cup expected h < 2 px tall may lie across two rows, covering as little as h/2 of
        // the pixels of the darker one: its core can be as pale as 1 − (1 − r)·h/2 of the
        // green, r the hole's own share.
        let sub_pixel = match (&self.sizes, &plan.table) {
            (Sizes::Expected(_), Some(table)) => table
                .at(mi, mj)
                .filter(|e| e.height_px < 2.0)
                .map(|e| 1.0 - SUB_PIXEL_DARKENING * 0.5 * e.height_px.max(0.0)),
            _ => None,
        };
        let max_ratio = max_ratio.max(sub_pixel.unwrap_or(0.0));
        if dark_ratio > max_ratio {
            return Err(reject(Rejection::Contrast { dark_ratio }));
        }
        let (expected, implied_mount) = match (&self.sizes, &plan.table) {
            (Sizes::Expected(_), Some(table)) => {
                let Some(exp) = table.at(mi, mj) else {
                    return Err(reject(Rejection::NoCupExpected));
                };
                let exp_area = exp.area_px();
                // As for the height, a pixel row more or less on a cup a pixel or two tall:
                // its region is whole rows, each as wide as the cup.
                let rows = if exp.height_px < THIN_CUP_PX {
                    1.5 * exp.width_px
                } else {
                    0.0
                };
                if (area as f64) < cfg.area_range.0 * exp_area - rows
                    || (area as f64) > cfg.area_range.1 * exp_area + rows
                {
                    return Err(reject(Rejection::Area {
                        area_px: area,
                        expected_px: exp_area,
                    }));
                }
                if (bw as f64) < cfg.min_width_factor(exp.height_px, level_green) * exp.width_px
                    || (bw as f64) > cfg.max_width_px(exp.width_px)
                {
                    return Err(reject(Rejection::Width {
                        width_px: bw,
                        expected_px: exp.width_px,
                    }));
                }
                if (bh as f64) < cfg.height_range.0 * exp.height_px - 1.5
                    || (bh as f64) > cfg.max_height_px(exp.height_px)
                {
                    return Err(reject(Rejection::Height {
                        height_px: bh,
                        expected_px: exp.height_px,
                    }));
                }
                (Some(table.at(cent.i, cent.j).unwrap_or(exp)), None)
            }
            (Sizes::AnyMount(prior), _) => {
                // The threshold at half depth outlines the hole's area: its ellipse's axes.
                // A far cup a pixel or two tall reads at least a pixel tall.
                let minor_est = minor.max(if bh <= 2 { 0.0 } else { 1.0 });
                let Some(m) = prior.implied((cent.i, cent.j), major, minor_est, fw, fh) else {
                    return Err(reject(Rejection::NoMount {
                        major_px: major,
                        minor_px: minor,
                    }));
                };
                (None, Some(m))
            }
            (Sizes::Expected(_), None) => return Err(reject(Rejection::NoCupExpected)),
        };
        let score = (1.0 - dark_ratio.min(1.0)) * fill;
        Ok(Candidate {
            cup: CupDetection {
                threshold: level.at(cent.i.round() as i32, cent.j.round() as i32),
                centroid_i: cent.i,
                centroid_j: cent.j,
                area_px: area,
                perimeter_px: contour.perimeter_px(),
                bbox,
                major_px: major,
                minor_px: minor,
                dark_ratio,
                expected,
                implied_mount,
            },
            score,
        })
    }
}

/// A candidate's three-pixel mean must be under [`SIDE_RATIO`] of the brightest three-pixel
/// mean one, two or four times half the narrowest cup's width (at least 3 px) to its left or
/// right on the row: the green beside a cup, on one side or the other, whichever part of the
/// cup the sample is in. A sample in the even darkness of a shadow (darker than the coarse
/// reference near a shadow's edge) has the same shade all round and is passed over without
/// the close look.
fn darker_than_a_side(line: &[u8], ci: usize, min_width_px: f64) -> bool {
    if line.len() < 3 {
        return true;
    }
    let m3 = |i: usize| mean3(line, i as i64);
    let k = ((0.5 * min_width_px) as usize).max(3);
    let side = [k, 2 * k, 4 * k]
        .iter()
        .map(|&d| m3(ci.saturating_sub(d)).max(m3(ci + d)))
        .fold(0.0, f64::max);
    m3(ci) <= SIDE_RATIO * side
}

/// Rows from one scanned row to the next: under half the least cup's height there.
fn row_step(rb: RowBounds) -> i64 {
    ((0.45 * rb.min_height_px) as i64).max(1)
}

/// How far either side of a core, on its row, its green is looked for: every `step` pixels out
/// to `reach`, past the widest cup's half width.
fn side_reach(rb: RowBounds) -> (i64, i64) {
    let reach = (0.7 * rb.max_width_px).max(4.0) as i64;
    let step = ((0.25 * rb.min_width_px) as i64).max(2);
    (step, reach)
}

/// Whether no pixel on one side of the core at column `ci` of `line` (a line of at least 3
/// pixels), out to the reach of [`side_reach`], is bright enough for the core's three-pixel mean
/// to be under `ratio` of it (or of 1.5 × `bg`). Then no three-pixel mean of that side is either,
/// and the core fails against that side whatever the other holds. One wide max over the pixels
/// the side's means read: this rejects the many candidates in a shadow by its edge.
fn sides_too_dim(line: &[u8], ci: usize, rb: RowBounds, ratio: f64, bg: f64) -> bool {
    let (step, reach) = side_reach(rb);
    if reach < step {
        return false;
    }
    let core = mean3(line, ci as i64);
    let n = line.len() as i64;
    let pixels = |dir: i64| {
        let (a, b) = (ci as i64 + dir * step, ci as i64 + dir * reach);
        let (lo, hi) = (a.min(b) - 1, a.max(b) + 1);
        let (lo, hi) = (lo.clamp(0, n - 3), hi.clamp(2, n - 1));
        f64::from(fold_bytes(&line[lo as usize..=hi as usize], 0, u8::max))
    };
    [-1, 1]
        .into_iter()
        .any(|dir| core > ratio * pixels(dir).min(bg * 1.5))
}

/// Whether no pixel above the core at (i, j), or none below it, out to the tallest cup's height
/// (from the row after the core's), is bright enough for the core's three-pixel mean `core` to
/// be under `ratio` of it (or of 1.5 × `bg`). A cup has green within its own height above and
/// below its core, in sun or shade. A side that runs off the frame first is not judged.
fn column_too_dim(
    frame: &GreyFrame,
    (i, j): (u32, u32),
    rb: RowBounds,
    ratio: f64,
    core: f64,
    bg: f64,
) -> bool {
    let (w, h) = (frame.width() as usize, frame.height() as i64);
    let reach = (rb.max_height_px.ceil() as i64).max(2);
    let px = frame.pixels();
    let brightest = |dir: i64| -> Option<u8> {
        let last = i64::from(j) + dir * reach;
        if !(0..h).contains(&last) {
            return None;
        }
        Some(
            (1..=reach)
                .map(|d| px[(i64::from(j) + dir * d) as usize * w + i as usize])
                .fold(0, u8::max),
        )
    };
    [-1, 1]
        .into_iter()
        .any(|dir| brightest(dir).is_some_and(|b| core > ratio * f64::from(b).min(bg * 1.5)))
}

/// The mean of the three pixels of `line` centred on column i, moved inward at the ends; a line
/// of at least 3 pixels.
#[inline]
fn mean3(line: &[u8], i: i64) -> f64 {
    f64::from(sum3(line, i)) / 3.0
}

/// The sum of the three pixels around `i`, clamped to the row (at least three wide).
#[inline(always)]
fn sum3(line: &[u8], i: i64) -> u16 {
    let i = i.clamp(1, line.len() as i64 - 2) as usize;
    u16::from(line[i - 1]) + u16::from(line[i]) + u16::from(line[i + 1])
}

/// See [`darker_than_a_side`]: far looser than the close look's own test (the core at most
/// `candidate_ratio` of the green either side), so no cup it would accept is passed over.
const SIDE_RATIO: f64 = 0.9;

fn grow(b: Rect, by: i64, w: u32, h: u32) -> Rect {
    Rect::clamped(
        b.i0 as i64 - by,
        b.j0 as i64 - by,
        b.i1 as i64 + by,
        b.j1 as i64 + by,
        w,
        h,
    )
}

/// Follow the outer border of the blob of pixels at or below `level` inside `win` that holds
/// `start`: its contour and bounding box, which lies strictly inside `win`. A blob that reaches
/// the edge of `win` is [`Rejection::TooLarge`] (or [`Rejection::AtFrameEdge`] where that edge
/// is the frame's).
fn trace_blob(
    frame: &GreyFrame,
    win: Rect,
    level: Level<'_>,
    start: (u32, u32),
) -> Result<(Contour, Rect), Rejection> {
    // One level is a constant the trace's every look compiles down to.
    match level {
        Level::Flat(l) => trace_blob_at(frame, win, move |_, _| l, start),
        Level::Split(_) | Level::Rows(_) => trace_blob_at(frame, win, |i, j| level.at(i, j), start),
    }
}

/// [`trace_blob`] with the level of each pixel from `level_at`.
fn trace_blob_at<L: Fn(i32, i32) -> u8>(
    frame: &GreyFrame,
    win: Rect,
    level_at: L,
    start: (u32, u32),
) -> Result<(Contour, Rect), Rejection> {
    let w = frame.width() as usize;
    let px = frame.pixels();
    let dark = |i: i32, j: i32| {
        i >= win.i0 as i32
            && j >= win.j0 as i32
            && i < win.i1 as i32
            && j < win.j1 as i32
            && px[j as usize * w + i as usize] <= level_at(i, j)
    };
    let (ci, cj) = (start.0 as i32, start.1 as i32);
    if !dark(ci, cj) {
        return Err(Rejection::NotDarkLocally);
    }
    // Walk down to the blob's lower border; a white run met on the way that turns out to be a
    // hole (its border runs anticlockwise) is stepped over.
    // A blob that reaches the window's edge is too large for it (or cut by the frame's edge):
    // its border is not followed further.
    let on_edge = |i: i32, j: i32| {
        i == win.i0 as i32 || j == win.j0 as i32 || i == win.i1 as i32 - 1 || j == win.j1 as i32 - 1
    };
    let (fw, fh) = (frame.width() as i32, frame.height() as i32);
    let ran_out = |i: i32, j: i32| {
        if i == 0 || j == 0 || i == fw - 1 || j == fh - 1 {
            Rejection::AtFrameEdge
        } else {
            Rejection::TooLarge
        }
    };
    // A blob whose run from the start, left, right or up, reaches the window's edge reaches
    // it: its border is not followed at all (a shade's ragged border is long).
    for (di, dj) in [(-1, 0), (1, 0), (0, -1)] {
        let mut p = (ci, cj);
        while dark(p.0 + di, p.1 + dj) {
            p = (p.0 + di, p.1 + dj);
        }
        if on_edge(p.0, p.1) {
            return Err(ran_out(p.0, p.1));
        }
    }
    let mut s = (ci, cj);
    let contour = loop {
        while dark(s.0, s.1 + 1) {
            s.1 += 1;
        }
        if on_edge(s.0, s.1) {
            return Err(ran_out(s.0, s.1));
        }
        let max_moves = 4 * win.area() as usize + 16;
        let c = match trace_until(dark, s, Heading::WEST, max_moves, on_edge) {
            Ok(c) => c,
            Err(TraceError::Stopped(i, j)) => return Err(ran_out(i, j)),
            Err(_) => return Err(Rejection::Trace),
        };
        if c.signed_area2() >= 0 || c.pixels.len() < 4 {
            break c;
        }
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
        return Err(Rejection::Trace);
    };
    let bbox = Rect {
        i0: bi0 as u32,
        j0: bj0 as u32,
        i1: bi1 as u32 + 1,
        j1: bj1 as u32 + 1,
    };
    Ok((contour, bbox))
}

/// Rim of anti-aliased pixels counted into the centroid (the binarised blob already holds every
/// pixel more than about half covered, so one more pixel holds the rest; a wider rim only adds
/// the grass texture's noise), and the width of the green sampled beyond it on each side.
const RIM: i32 = 1;
const RING: i32 = 3;
/// A run of `RING` pixels beyond the rim whose mean is at least this fraction of the brightest
/// such run nearby is the green; darker runs before it are the blob's own fringe.
const GREEN_FRACTION: f64 = 0.92;
/// The first run is the green unless it is darker than this fraction of the brightest: under
/// one light the green's own texture and noise keep its runs well within it.
const FRINGE_FRACTION: f64 = 0.75;
/// Farthest (pixels) the fringe of a blob may run past its binarised span on a row.
const MAX_FRINGE: i32 = 16;

/// `sum / n` for a sum of n ≤ [`RING`] grey levels, as f64 division gives it, without
/// dividing: a sum over three is looked up (the divisions were most of the time spent finding
/// the green beside a blob).
#[inline]
fn mean_of(sum: u16, n: u32) -> f64 {
    match n {
        1 => f64::from(sum),
        2 => 0.5 * f64::from(sum),
        3 => THIRDS[usize::from(sum).min(THIRDS.len() - 1)],
        _ => f64::from(sum) / f64::from(n),
    }
}

/// `s / 3.0` for every sum s of three grey levels.
static THIRDS: [f64; 766] = {
    let mut t = [0.0; 766];
    let mut s = 0;
    while s < t.len() {
        t[s] = s as f64 / 3.0;
        s += 1;
    }
    t
};

/// A weighted centroid and the green around the blob.
struct Centroid {
    i: f64,
    j: f64,
    green: f64,
    /// The green either side of the blob on the core's row, when asked for and found.
    core_row_green: Option<f64>,
}

/// Grey-weighted centroid over the region dilated by `RIM` and by the blob's fringe, weighting
/// each pixel by its darkness relative to the green there, w = 1 − p / bg. A pixel a fraction
/// c covered by a cup of reflectance ratio r under the same light has p = bg·(1 − c(1 − r)),
/// so w = c(1 − r): linear in coverage whatever the light. bg on each row runs linearly
/// between the green found left and right of the row's span, so a shadow edge across the cup
/// moves the green under it instead of biasing the centroid. A blob cut column by column
/// ([`CupFinder::across_shadow`]) is weighed against each column's own green instead.
///
/// The green on a side is the run of `RING` pixels (brighter than the blob's level) next to
/// the rim, unless that run is darker than [`FRINGE_FRACTION`] of the brightest run up to the
/// blob's width away (at most [`MAX_FRINGE`]) and the runs brighten steadily from it: then
/// the green is the first run within [`GREEN_FRACTION`] of the brightest, and the pixels before
/// it are the blob's fringe, weighted too. Under one light the first run is the green. Where a
/// shadow edge crosses the blob, one threshold cannot split both sides at half coverage: the
/// partly covered pixels on the sunlit side are brighter than the level yet darker than their
/// green, and without the fringe they would both drop out of the centroid and darken the green
/// it is measured against. None when no green is found beside the blob.
fn weighted_centroid(
    frame: &GreyFrame,
    sj0: i32,
    spans: &[(i32, i32)],
    level: Level<'_>,
    core_row: Option<i32>,
) -> Option<Centroid> {
    let (w, h) = (frame.width() as i32, frame.height() as i32);
    let px = frame.pixels();
    let at = |i: i32, j: i32| f64::from(px[(j * w + i) as usize]);
    let lo = spans.iter().map(|s| s.0).min()?;
    let hi = spans.iter().map(|s| s.1).max()?;
    let reach = (hi - lo + 1).clamp(RING, MAX_FRINGE);
    // The green beyond `edge` going `dir`: the mean of the pixels brighter than the level in
    // each RING-pixel run starting 0, 1, … pixels out, for the runs that hold one and stay in
    // the frame; each pixel out to the reach read once (this runs twice a row).
    let side = |edge: i32, dir: i32, j: i32| -> Option<(i32, f64)> {
        // Each pixel's grey if brighter than the level, else 0, and whether it is.
        let mut value = [0u16; MAX_FRINGE as usize];
        let mut bright = [0u32; MAX_FRINGE as usize];
        let mut inside = 0usize;
        for (t, (v, b)) in value
            .iter_mut()
            .zip(&mut bright)
            .take(reach as usize)
            .enumerate()
        {
            let i = edge + dir * t as i32;
            if i < 0 || i >= w {
                break;
            }
            let p = px[(j * w + i) as usize];
            let is = p > level.at(i, j);
            *v = u16::from(p) * u16::from(is);
            *b = u32::from(is);
            inside = t + 1;
        }
        let mut held = [(0i32, 0f64); (MAX_FRINGE - RING + 1) as usize];
        let mut count = 0;
        for t in 0..=(reach - RING) as usize {
            if t + RING as usize > inside {
                break;
            }
            let s: u16 = value[t..t + RING as usize].iter().sum();
            let n: u32 = bright[t..t + RING as usize].iter().sum();
            if n > 0 {
                held[count] = (t as i32, mean_of(s, n));
                count += 1;
            }
        }
        let runs = &held[..count];
        let first = *runs.first()?;
        let brightest = runs.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
        if first.1 >= FRINGE_FRACTION * brightest {
            return Some(first);
        }
        // A fringe brightens steadily towards the green; a plateau first (a shadowed strip
        // beside the blob) is the green on this side.
        let mut previous = first;
        for &r in runs {
            if r.1 >= GREEN_FRACTION * brightest {
                return Some(r);
            }
            if r.0 > previous.0 && r.1 <= previous.1 {
                return Some(first);
            }
            previous = r;
        }
        Some(first)
    };
    let n = spans.len() as i32;
    let mut weights: Vec<f64> = Vec::new();
    let (mut sw, mut si, mut sj) = (0f64, 0f64, 0f64);
    let (mut gsum, mut gn) = (0f64, 0f64);
    let mut core_row_green = None;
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
        let (mut a, mut b) = (a - RIM, b + RIM);
        let left = side(a - 1, -1, j);
        let right = side(b + 1, 1, j);
        if let Some((t, _)) = left {
            a -= t;
        }
        if let Some((t, _)) = right {
            b += t;
        }
        let (gl, gr) = match (left, right) {
            (Some(l), Some(r)) => (l.1, r.1),
            (Some(l), None) => (l.1, l.1),
            (None, Some(r)) => (r.1, r.1),
            (None, None) => continue,
        };
        gsum += gl + gr;
        gn += 2.0;
        if core_row == Some(j) {
            core_row_green = Some(0.5 * (gl + gr));
        }
        let span = f64::from((b - a).max(1));
        let (i0, i1) = (a.max(0), b.min(w - 1));
        if i0 > i1 {
            continue;
        }
        // Under one level the green runs straight from the left side's to the right's, above
        // 1 all the way when both ends are: the weights of the row are worked out first (which
        // vectorises), then summed in order.
        if matches!(level, Level::Flat(_)) && gl.min(gr) > 1.0 {
            let line = &px[(j * w + i0) as usize..=(j * w + i1) as usize];
            weights.clear();
            weights.extend(line.iter().zip(i0..).map(|(&p, i)| {
                let t = f64::from(i - a) / span;
                1.0 - f64::from(p) / (gl + t * (gr - gl))
            }));
            for (&wgt, i) in weights.iter().zip(i0..) {
                sw += wgt;
                si += wgt * f64::from(i);
                sj += wgt * f64::from(j);
            }
            continue;
        }
        for i in i0..=i1 {
            let t = f64::from(i - a) / span;
            let wgt = match level.green(i, j) {
                // A column's green is the dimmer of two rows: a pixel brighter than it is
                // sunlit green on a column the shadow's edge crosses, not a brighter hole.
                Some(bg) if bg > 1.0 => (1.0 - at(i, j) / bg).max(0.0),
                Some(_) => continue,
                None => {
                    let bg = gl + t * (gr - gl);
                    if bg <= 1.0 {
                        continue;
                    }
                    1.0 - at(i, j) / bg
                }
            };
            sw += wgt;
            si += wgt * f64::from(i);
            sj += wgt * f64::from(j);
        }
    }
    (sw > 0.0 && gn > 0.0).then(|| Centroid {
        i: si / sw,
        j: sj / sw,
        green: gsum / gn,
        core_row_green,
    })
}

/// Per-tile candidate thresholds: `ratio` × the mean of the 3×3 tiles around each tile, each
/// tile's mean from a sparse (every 8th pixel, every 8th row) sample.
struct TileReference {
    tiles_w: usize,
    thr: Vec<u8>,
    /// The 3×3-tile mean itself.
    green: Vec<f32>,
}

impl TileReference {
    fn new(frame: &GreyFrame, ratio: f64) -> Self {
        let (w, h) = (frame.width() as usize, frame.height() as usize);
        let tw = w.div_ceil(TILE as usize);
        let th = h.div_ceil(TILE as usize);
        let mut sum = vec![0u32; tw * th];
        let mut cnt = vec![0u32; tw * th];
        let px = frame.pixels();
        // A tile's samples are summed in a register and stored once per sampled row: adding
        // each sample into memory would chain every sample of a tile through a store and load.
        for j in (4..h).step_by(8) {
            let trow = (j >> TILE_SHIFT) * tw;
            let line = &px[j * w..(j + 1) * w];
            for (t, tile) in line.chunks(TILE as usize).enumerate() {
                let (mut s, mut c) = (0u32, 0u32);
                for k in (4..tile.len()).step_by(8) {
                    s += u32::from(tile[k]);
                    c += 1;
                }
                sum[trow + t] += s;
                cnt[trow + t] += c;
            }
        }
        let mean: Vec<f64> = sum
            .iter()
            .zip(&cnt)
            .map(|(&s, &c)| if c > 0 { s as f64 / c as f64 } else { -1.0 })
            .collect();
        let mut thr = vec![0u8; tw * th];
        let mut green = vec![0f32; tw * th];
        // The 3×3 sums of the sampled tiles' means, three across and then three down.
        let mut across = vec![(0f64, 0f64); tw * th];
        for ty in 0..th {
            let row = &mean[ty * tw..(ty + 1) * tw];
            for tx in 0..tw {
                let mut sn = (0.0, 0.0);
                for &m in &row[tx.saturating_sub(1)..=(tx + 1).min(tw - 1)] {
                    if m >= 0.0 {
                        sn = (sn.0 + m, sn.1 + 1.0);
                    }
                }
                across[ty * tw + tx] = sn;
            }
        }
        for ty in 0..th {
            for tx in 0..tw {
                let (mut s, mut n) = (0.0, 0.0);
                for y in ty.saturating_sub(1)..=(ty + 1).min(th - 1) {
                    let (a, b) = across[y * tw + tx];
                    s += a;
                    n += b;
                }
                let r = if n > 0.0 { s / n } else { 0.0 };
                green[ty * tw + tx] = r as f32;
                // A tile much darker than the tiles around it is in a shadow: its candidates
                // are what is dark against the shaded green itself, not every shaded pixel
                // by a shadow's edge. (A cup, even one filling a third of a tile, darkens it
                // by less, and its pixels are far darker than either threshold.)
                let own = mean[ty * tw + tx];
                let r = if own >= 0.0 && own < SHADED_TILE * r {
                    own
                } else {
                    r
                };
                // Rounded to the nearest level (halves up, the cast saturating): `f64::round`
                // is a library call on the baseline x86-64 target.
                thr[ty * tw + tx] = (ratio * r + 0.5) as u8;
            }
        }
        TileReference {
            tiles_w: tw,
            thr,
            green,
        }
    }

    /// Candidate thresholds for the tiles of row `j`, indexed by `i >> TILE_SHIFT`.
    fn row(&self, j: u32) -> &[u8] {
        let s = (j >> TILE_SHIFT) as usize * self.tiles_w;
        &self.thr[s..s + self.tiles_w]
    }

    /// The green's reference level at pixel (i, j).
    fn green(&self, i: u32, j: u32) -> f64 {
        let k = (j >> TILE_SHIFT) as usize * self.tiles_w + (i >> TILE_SHIFT) as usize;
        f64::from(self.green.get(k).copied().unwrap_or(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 320 × 240 frame of `base(i, j)` with ±6 grey levels of hashed noise.
    fn noisy_frame(base: impl Fn(u32, u32) -> u32) -> GreyFrame {
        let (w, h) = (320u32, 240u32);
        let noise =
            |i: u32, j: u32| ((i.wrapping_mul(2_654_435_761) ^ j.wrapping_mul(40_503)) >> 7) % 13;
        let px: Vec<u8> = (0..h)
            .flat_map(|j| (0..w).map(move |i| (j, i)))
            .map(|(j, i)| (base(i, j) + noise(i, j) - 6) as u8)
            .collect();
        GreyFrame::from_pixels(w, h, px).unwrap()
    }

    /// Whether (i, j) lies in the axis-aligned ellipse centred on `c` with half-axes `r`.
    fn in_ellipse((i, j): (u32, u32), c: (f64, f64), r: (f64, f64)) -> bool {
        let (x, y) = ((f64::from(i) - c.0) / r.0, (f64::from(j) - c.1) / r.1);
        x * x + y * y <= 1.0
    }

    /// A blob too pale for a hole but dark enough to be cut (a leaf, 60 on a noisy green of
    /// 150) is cut and rejected from a few of its cores, not again from every candidate inside
    /// it; the search still finds a cup beside it.
    #[test]
    fn a_blob_already_rejected_is_not_cut_again_from_its_own_candidates() {
        let frame = noisy_frame(|i, j| {
            if in_ellipse((i, j), (130.0, 150.0), (30.0, 9.0)) {
                60
            } else if in_ellipse((i, j), (230.0, 150.0), (14.0, 5.0)) {
                15
            } else {
                150
            }
        });
        let s = CupFinder::any_mount().search(&frame);
        let c = s.cup.expect("the cup beside the blob");
        assert!(
            (c.centroid_i - 230.0).abs() < 1.0 && (c.centroid_j - 150.0).abs() < 1.0,
            "{c:?}"
        );
        let on_l = s
            .rejected
            .iter()
            .filter(|r| r.region.i0 < 165 && r.region.i1 > 95)
            .count();
        assert!(s.candidates > 40, "{} candidates", s.candidates);
        assert!(
            on_l <= 6,
            "{on_l} rejections of the L from {} candidates",
            s.candidates
        );
    }

    /// A strip of shade down the frame, narrower than a near cup, with sun either side: on its
    /// rows it is dark against green both sides, like a cup, but it is as dark above and below,
    /// and it is passed over without tracing its ragged border. The cup beside it is found.
    #[test]
    fn a_strip_of_shade_is_passed_over_by_the_column_through_its_core() {
        let frame = noisy_frame(|i, j| {
            if in_ellipse((i, j), (240.0, 200.0), (12.0, 5.0)) {
                20
            } else if (120..150).contains(&i) {
                60
            } else {
                150
            }
        });
        let s = CupFinder::any_mount().search(&frame);
        let c = s.cup.expect("the cup beside the strip");
        assert!(
            (c.centroid_i - 240.0).abs() < 0.5 && (c.centroid_j - 200.0).abs() < 0.5,
            "{c:?}"
        );
        let on_strip = s.rejected.iter().filter(|r| r.region.i0 < 150).count();
        assert!(
            on_strip <= 2,
            "{on_strip} blobs of the strip cut: {:?}",
            s.rejected
        );
    }

    /// The looked-up means are the divisions they stand for, bit for bit.
    #[test]
    fn mean_of_is_the_division() {
        for n in 1..=3u32 {
            for sum in 0..=255 * n as u16 {
                let want = f64::from(sum) / f64::from(n);
                assert_eq!(mean_of(sum, n).to_bits(), want.to_bits(), "{sum} / {n}");
            }
        }
    }

    /// A hard shadow edge down the whole frame (shade 60 left of it, sun 150 right): the
    /// coarse tiles the edge crosses take every shaded pixel near it for a candidate, and each
    /// row's run of them is passed over at once. A cup in the sun beside the edge, and one in
    /// the shade, are still found.
    #[test]
    fn the_shade_along_a_shadow_edge_is_passed_over_run_by_run() {
        let frame_with_cup = |ci: f64, cj: f64| {
            noisy_frame(move |i, j| {
                let green = if f64::from(i) < 150.0 + 0.2 * f64::from(j) {
                    60
                } else {
                    150
                };
                if in_ellipse((i, j), (ci, cj), (10.0, 4.0)) {
                    green / 8 + 4
                } else {
                    green
                }
            })
        };
        // In the sun, its left end 6 px from the edge; in the shade, 8 px from it.
        for (ci, cj) in [(190.0, 120.0), (162.0, 200.0)] {
            let s = CupFinder::any_mount().search(&frame_with_cup(ci, cj));
            let Some(c) = s.cup else {
                panic!("no cup at ({ci}, {cj}): {:?}", s.rejected);
            };
            assert!(
                (c.centroid_i - ci).abs() < 0.5 && (c.centroid_j - cj).abs() < 0.5,
                "{c:?}"
            );
            assert!(s.candidates <= 40, "{} candidates", s.candidates);
        }
    }

    /// A hard edge falling one column per row (shade 60 to its left, sun 150 to its right):
    /// between the two rows the green is measured on, the edge is where a straight line puts
    /// it, so the pixels the edge has passed are sunlit though one of the two rows above and
    /// below them is in shade; with no edge every pixel takes the dimmer green.
    #[test]
    fn the_green_across_an_oblique_shadow_edge_follows_the_edge() {
        let (w, h) = (64u32, 20u32);
        let edge_at = |j: u32| 20.0 + j as f64;
        let px: Vec<u8> = (0..h)
            .flat_map(|j| (0..w).map(move |i| if (i as f64) < edge_at(j) { 60 } else { 150 }))
            .collect();
        let frame = GreyFrame::from_pixels(w, h, px).unwrap();
        let split = ShadowSplit::new(&frame, (2, 62), (6, 12), 30);
        let (ea, eb, right) = split.edge.unwrap();
        assert!(right);
        assert!(
            (ea - 26.0).abs() < 1.0 && (eb - 32.0).abs() < 1.0,
            "{ea} {eb}"
        );
        for j in 7..12 {
            for i in 10..55 {
                // The true green, away from the edge's own pixel.
                let d = i as f64 - edge_at(j);
                if d.abs() < 1.5 {
                    continue;
                }
                let want = if d > 0.0 { 150.0 } else { 60.0 };
                assert!((split.green(i, j as i32) - want).abs() < 1.0, "({i}, {j})");
            }
        }
        // Uniform green: no crossing, the dimmer of the two rows everywhere.
        let flat = GreyFrame::filled(w, h, 100).unwrap();
        let split = ShadowSplit::new(&flat, (2, 62), (6, 12), 30);
        assert!(split.edge.is_none());
        assert_eq!(split.green(30, 9), 100.0);
    }
}
