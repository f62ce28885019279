//! Grey-level histograms and the two automatic thresholds: the iterative bimodal "optimal
//! threshold" (Horn; Ridler–Calvard), which the seed uses (§7), and Otsu's as an option.
//!
//! Convention everywhere in vision: a pixel is *dark* when `p <= threshold`.

use crate::frame::GreyFrame;

/// A rectangle of pixels: columns `i0..i1`, rows `j0..j1` (half-open).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Rect {
    pub i0: u32,
    pub j0: u32,
    pub i1: u32,
    pub j1: u32,
}

impl Rect {
    /// The rectangle centred-ish on nothing: the whole frame.
    pub fn full(frame: &GreyFrame) -> Self {
        Rect {
            i0: 0,
            j0: 0,
            i1: frame.width(),
            j1: frame.height(),
        }
    }

    /// A rectangle from signed bounds, clamped to a `width × height` frame.
    pub fn clamped(i0: i64, j0: i64, i1: i64, j1: i64, width: u32, height: u32) -> Self {
        let c = |v: i64, hi: u32| v.clamp(0, hi as i64) as u32;
        let (i0, i1) = (c(i0, width), c(i1, width));
        let (j0, j1) = (c(j0, height), c(j1, height));
        Rect {
            i0,
            j0,
            i1: i1.max(i0),
            j1: j1.max(j0),
        }
    }

    pub fn width(&self) -> u32 {
        self.i1 - self.i0
    }

    pub fn height(&self) -> u32 {
        self.j1 - self.j0
    }

    pub fn area(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }

    pub fn contains(&self, i: u32, j: u32) -> bool {
        i >= self.i0 && i < self.i1 && j >= self.j0 && j < self.j1
    }

    /// The two share at least one pixel.
    pub fn overlaps(&self, other: &Rect) -> bool {
        self.i0 < other.i1 && other.i0 < self.i1 && self.j0 < other.j1 && other.j0 < self.j1
    }
}

/// Counts of each grey level.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Histogram {
    pub counts: [u32; 256],
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram { counts: [0; 256] }
    }
}

impl Histogram {
    /// Histogram of a whole frame.
    pub fn of_frame(frame: &GreyFrame) -> Self {
        let mut h = Histogram::default();
        for &p in frame.pixels() {
            h.counts[p as usize] += 1;
        }
        h
    }

    /// Histogram of a rectangle (clipped to the frame), sampling every `stride`-th pixel of
    /// every `stride`-th row (stride 1 = every pixel). A stride keeps the histogram of a large
    /// window cheap while it keeps the same shape.
    pub fn of_region(frame: &GreyFrame, r: Rect, stride: u32) -> Self {
        let stride = stride.max(1) as usize;
        let mut h = Histogram::default();
        let w = frame.width() as usize;
        let (i0, i1) = (
            r.i0.min(frame.width()) as usize,
            r.i1.min(frame.width()) as usize,
        );
        let (j0, j1) = (
            r.j0.min(frame.height()) as usize,
            r.j1.min(frame.height()) as usize,
        );
        let px = frame.pixels();
        // Four tallies in turn, added at the end: neighbouring pixels of one grey level would
        // otherwise each wait for the last one's increment.
        let mut tallies = [[0u32; 256]; 4];
        for j in (j0..j1).step_by(stride) {
            let row = &px[j * w + i0..j * w + i1];
            for (k, &p) in row.iter().step_by(stride).enumerate() {
                tallies[k & 3][p as usize] += 1;
            }
        }
        for (v, c) in h.counts.iter_mut().enumerate() {
            *c = tallies.iter().map(|t| t[v]).sum();
        }
        h
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().map(|&c| c as u64).sum()
    }

    /// Mean grey level, or None if empty.
    pub fn mean(&self) -> Option<f64> {
        let (n, s) = self.moments(0, 255);
        (n > 0).then(|| s / n as f64)
    }

    /// (count, sum of grey levels) over levels lo..=hi.
    fn moments(&self, lo: usize, hi: usize) -> (u64, f64) {
        let mut n = 0u64;
        let mut s = 0u64;
        for g in lo..=hi {
            let c = self.counts[g] as u64;
            n += c;
            s += c * g as u64;
        }
        (n, s as f64)
    }

    /// The two class means split at `t` (dark: `<= t`), if both classes are non-empty.
    pub fn class_means(&self, t: u8) -> Option<(f64, f64)> {
        let (n0, s0) = self.moments(0, t as usize);
        let (n1, s1) = self.moments(t as usize + 1, 255);
        (n0 > 0 && n1 > 0).then(|| (s0 / n0 as f64, s1 / n1 as f64))
    }
}

/// The result of an automatic threshold: the level and the two class means it separates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    /// Dark is `p <= level`.
    pub level: u8,
    pub mean_dark: f64,
    pub mean_bright: f64,
    /// Fraction of the histogram in the dark class.
    pub dark_fraction: f64,
}

impl Threshold {
    fn from_level(h: &Histogram, level: u8) -> Option<Self> {
        let (m0, m1) = h.class_means(level)?;
        let (n0, _) = h.moments(0, level as usize);
        Some(Threshold {
            level,
            mean_dark: m0,
            mean_bright: m1,
            dark_fraction: n0 as f64 / h.total() as f64,
        })
    }
}

/// The iterative optimal threshold (Ridler–Calvard; Horn's "optimal binary threshold", seed §7):
/// start at the mean, then T ← ⌊(μ_dark(T) + μ_bright(T)) / 2⌋ until T settles. None when the
/// histogram has fewer than two distinct levels (nothing to separate).
pub fn optimal_threshold(h: &Histogram) -> Option<Threshold> {
    let mean = h.mean()?;
    // Prefix sums make each iteration O(1).
    let mut cn = [0u64; 257];
    let mut cs = [0u64; 257];
    for g in 0..256 {
        cn[g + 1] = cn[g] + h.counts[g] as u64;
        cs[g + 1] = cs[g] + h.counts[g] as u64 * g as u64;
    }
    let total_n = cn[256];
    let total_s = cs[256];
    let split = |t: usize| -> Option<f64> {
        let (n0, s0) = (cn[t + 1], cs[t + 1]);
        let (n1, s1) = (total_n - n0, total_s - s0);
        (n0 > 0 && n1 > 0).then(|| 0.5 * (s0 as f64 / n0 as f64 + s1 as f64 / n1 as f64))
    };
    let mut t = (mean.floor() as usize).min(254);
    // If the mean leaves one class empty (e.g. all pixels but one level), nudge down.
    if split(t).is_none() {
        t = (0..255).find(|&g| split(g).is_some())?;
    }
    // The iteration is monotone and converges in a handful of steps; the bound only guards
    // against a two-cycle, in which case the lower of the two levels is kept.
    for _ in 0..256 {
        let next = split(t)?.floor() as usize;
        let next = next.min(254);
        if next == t {
            break;
        }
        if split(next).is_none() {
            break;
        }
        if let Some(after) = split(next).map(|v| (v.floor() as usize).min(254)) {
            if after == t {
                t = t.min(next);
                break;
            }
        }
        t = next;
    }
    Threshold::from_level(h, t as u8)
}

/// Otsu's threshold: the level maximising the between-class variance. None when the histogram
/// has fewer than two distinct levels.
pub fn otsu_threshold(h: &Histogram) -> Option<Threshold> {
    let total = h.total();
    if total == 0 {
        return None;
    }
    let sum_all: f64 = (0..256).map(|g| g as f64 * h.counts[g] as f64).sum();
    let mut w0 = 0f64;
    let mut s0 = 0f64;
    let mut best: Option<(f64, usize)> = None;
    for g in 0..255 {
        w0 += h.counts[g] as f64;
        s0 += g as f64 * h.counts[g] as f64;
        let w1 = total as f64 - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let m0 = s0 / w0;
        let m1 = (sum_all - s0) / w1;
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if best.is_none_or(|(b, _)| between > b) {
            best = Some((between, g));
        }
    }
    let (_, g) = best?;
    Threshold::from_level(h, g as u8)
}

/// Which automatic threshold to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ThresholdMethod {
    /// The iterative optimal threshold of the seed (default).
    #[default]
    Optimal,
    Otsu,
}

impl ThresholdMethod {
    pub fn apply(self, h: &Histogram) -> Option<Threshold> {
        match self {
            ThresholdMethod::Optimal => optimal_threshold(h),
            ThresholdMethod::Otsu => otsu_threshold(h),
        }
    }
}

/// Binarise a frame: dark (`p <= level`) → 255, else 0; the dark set is what the border
/// follower traces.
pub fn binarise_dark(frame: &GreyFrame, level: u8) -> GreyFrame {
    map_pixels(frame, |p| if p <= level { 255 } else { 0 })
}

/// Binarise for the ball: bright (`p > level`) → 255, else 0 (seed §8 step 1 with level 250).
pub fn binarise_bright(frame: &GreyFrame, level: u8) -> GreyFrame {
    map_pixels(frame, |p| if p > level { 255 } else { 0 })
}

fn map_pixels(frame: &GreyFrame, f: impl Fn(u8) -> u8) -> GreyFrame {
    let mut out = frame.clone();
    for p in out.pixels_mut() {
        *p = f(*p);
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn bimodal(dark: u8, n_dark: u32, bright: u8, n_bright: u32, spread: u8) -> Histogram {
        let mut h = Histogram::default();
        for d in 0..=spread {
            h.counts[(dark + d) as usize] += n_dark;
            h.counts[(bright - d) as usize] += n_bright;
        }
        h
    }

    #[test]
    fn rects_overlap_only_where_they_share_a_pixel() {
        let r = |i0, j0, i1, j1| Rect { i0, j0, i1, j1 };
        let a = r(10, 10, 20, 14);
        assert!(a.overlaps(&r(19, 13, 30, 30)) && r(19, 13, 30, 30).overlaps(&a));
        assert!(a.overlaps(&r(12, 11, 13, 12)) && a.overlaps(&a));
        // Edge to edge (the ends are exclusive) shares none.
        assert!(!a.overlaps(&r(20, 10, 25, 14)) && !a.overlaps(&r(10, 14, 20, 18)));
        assert!(!a.overlaps(&r(0, 0, 5, 5)));
    }

    #[test]
    fn optimal_threshold_splits_two_modes() {
        let h = bimodal(20, 10, 120, 90, 10);
        let t = optimal_threshold(&h).unwrap();
        assert!(t.level > 30 && t.level < 110, "{t:?}");
        assert!((t.mean_dark - 25.0).abs() < 1e-9);
        assert!((t.mean_bright - 115.0).abs() < 1e-9);
        // Fixed point: T = floor((25 + 115) / 2) = 70.
        assert_eq!(t.level, 70);
    }

    #[test]
    fn otsu_splits_two_modes() {
        let h = bimodal(20, 30, 200, 70, 5);
        let t = otsu_threshold(&h).unwrap();
        assert!(t.level >= 25 && t.level < 195, "{t:?}");
        assert!((t.dark_fraction - 0.3).abs() < 1e-9);
    }

    #[test]
    fn flat_histograms_have_no_threshold() {
        let mut h = Histogram::default();
        assert!(optimal_threshold(&h).is_none());
        h.counts[77] = 1000;
        assert!(optimal_threshold(&h).is_none());
        assert!(otsu_threshold(&h).is_none());
        h.counts[78] = 1;
        assert_eq!(optimal_threshold(&h).unwrap().level, 77);
    }

    #[test]
    fn region_histogram_counts_the_region() {
        let px: Vec<u8> = (0..100).map(|k| k as u8).collect();
        let f = GreyFrame::from_pixels(10, 10, px).unwrap();
        let h = Histogram::of_region(
            &f,
            Rect {
                i0: 2,
                j0: 3,
                i1: 5,
                j1: 5,
            },
            1,
        );
        assert_eq!(h.total(), 6);
        assert_eq!(h.counts[32], 1);
        assert_eq!(h.counts[44], 1);
        assert_eq!(h.counts[45], 0);
        assert_eq!(Histogram::of_frame(&f).total(), 100);
        let b = binarise_dark(&f, 9);
        assert_eq!(b.pixels().iter().filter(|&&p| p == 255).count(), 10);
    }
}
