//! The white ball (seed §8): pixels brighter than 250, the largest 8-connected blob of them, its
//! centroid; and the trigger, the ball crossing the left camera's bottom row.

use super::border::{trace, Heading};
use crate::frame::{fold_bytes, GreyFrame};

/// Grey level above which a pixel is ball (seed §8: "grey shade > 250").
pub const BALL_LEVEL: u8 = 250;

/// A found ball. Pixel centres are at integer coordinates.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BallDetection {
    /// Bright is `p > threshold`.
    pub threshold: u8,
    pub centroid_i: f64,
    pub centroid_j: f64,
    pub area_px: u32,
    pub perimeter_px: f64,
}

/// The ball in a grey frame: the largest blob of pixels `> BALL_LEVEL` with at least
/// `min_area_px` pixels (smaller ones are glints and noise).
pub fn find_ball(frame: &GreyFrame, min_area_px: u32) -> Option<BallDetection> {
    let px = frame.pixels();
    let w = frame.width() as usize;
    find_ball_in_rows(
        frame.width(),
        frame.height(),
        min_area_px,
        |i, j| px[j * w + i] > BALL_LEVEL,
        |j| row_max(frame.row(j as u32)) > BALL_LEVEL,
    )
    .map(|mut b| {
        b.threshold = BALL_LEVEL;
        b
    })
}

/// The largest blob of a `width × height` binary image given as a predicate (used on bit planes
/// of the capture buffer too); `threshold` in the result is left at `BALL_LEVEL`.
pub fn find_ball_where(
    width: u32,
    height: u32,
    min_area_px: u32,
    lit: impl Fn(usize, usize) -> bool,
) -> Option<BallDetection> {
    find_ball_in_rows(width, height, min_area_px, lit, |_| true)
}

/// The brightest pixel of a row, taken 32 at a time in wide instructions.
pub fn row_max(row: &[u8]) -> u8 {
    fold_bytes(row, 0, u8::max)
}

/// As [`find_ball_where`], with `row_lit(j)` saying cheaply whether row j has any lit pixel:
/// rows without one are not scanned pixel by pixel (the blob's own fill still looks at every
/// neighbour). `row_lit` must not say false for a row that has one.
pub fn find_ball_in_rows(
    width: u32,
    height: u32,
    min_area_px: u32,
    lit: impl Fn(usize, usize) -> bool,
    row_lit: impl Fn(usize) -> bool,
) -> Option<BallDetection> {
    let (w, h) = (width as usize, height as usize);
    // Made at the first lit pixel: most of a frame is green.
    let mut seen: Vec<bool> = Vec::new();
    let mut best: Option<(u32, f64, f64, (usize, usize))> = None;
    let mut stack = Vec::new();
    // Scan bottom-up so each blob's first pixel is its lowest-leftmost: a valid trace start.
    for j in (0..h).rev() {
        if !row_lit(j) {
            continue;
        }
        for i in 0..w {
            if !lit(i, j) {
                continue;
            }
            if seen.is_empty() {
                seen = vec![false; w * h];
            }
            if seen[j * w + i] {
                continue;
            }
            seen[j * w + i] = true;
            stack.push((i, j));
            let (mut n, mut si, mut sj) = (0u32, 0f64, 0f64);
            while let Some((x, y)) = stack.pop() {
                n += 1;
                si += x as f64;
                sj += y as f64;
                for (dx, dy) in [
                    (-1i64, -1i64),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let k = ny as usize * w + nx as usize;
                    if !seen[k] && lit(nx as usize, ny as usize) {
                        seen[k] = true;
                        stack.push((nx as usize, ny as usize));
                    }
                }
            }
            if best.is_none_or(|b| n > b.0) {
                best = Some((n, si, sj, (i, j)));
            }
        }
    }
    let (n, si, sj, start) = best?;
    if n < min_area_px.max(1) {
        return None;
    }
    let dark = |i: i32, j: i32| {
        i >= 0 && j >= 0 && (i as usize) < w && (j as usize) < h && lit(i as usize, j as usize)
    };
    let perimeter_px = trace(
        dark,
        (start.0 as i32, start.1 as i32),
        Heading::NORTH,
        8 * w * h + 16,
    )
    .map(|c| c.perimeter_px())
    .unwrap_or(0.0);
    Some(BallDetection {
        threshold: BALL_LEVEL,
        centroid_i: si / n as f64,
        centroid_j: sj / n as f64,
        area_px: n,
        perimeter_px,
    })
}

/// Where the ball crosses the trigger line — the bottom row of the (left camera's) frame: the
/// first and last column brighter than `BALL_LEVEL`, if any.
pub fn trigger_crossing(frame: &GreyFrame) -> Option<(u32, u32)> {
    trigger_crossing_band(frame, 1, 1)
}

/// Whether the ball has crossed the trigger line by this frame. The putted ball enters the
/// view from below, and between two frames it can move further than its own image is tall
/// (about 30 px per frame near the bottom at 30 fps for a 5 m putt), so the one frame in which
/// it lies on the bottom row can fall between frames, or be skipped by a late reader. The
/// line counts as crossed when at least `min_px` pixels brighter than `BALL_LEVEL` lie in
/// the `band_rows` rows that end at the bottom row. Returns the first and last bright column
/// on the lowest row of the band that has any.
pub fn trigger_crossing_band(frame: &GreyFrame, band_rows: u32, min_px: u32) -> Option<(u32, u32)> {
    let h = frame.height();
    let top = h.saturating_sub(band_rows.max(1));
    let mut count = 0u32;
    let mut lowest = None;
    for j in (top..h).rev() {
        let row = frame.row(j);
        let n = row.iter().filter(|&&p| p > BALL_LEVEL).count() as u32;
        if n == 0 {
            continue;
        }
        count += n;
        if lowest.is_none() {
            let first = row.iter().position(|&p| p > BALL_LEVEL).unwrap_or(0);
            let last = row.iter().rposition(|&p| p > BALL_LEVEL).unwrap_or(first);
            lowest = Some((first as u32, last as u32));
        }
    }
    if count >= min_px.max(1) {
        lowest
    } else {
        None
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::vision::synth::{Ellipse, Lighting, Scene};

    /// Skipping the rows without a lit pixel changes nothing: frames of scattered bright
    /// blobs and glints of every size, the brightest of a row anywhere in it (and in the last,
    /// partial chunk of 32), against the scan of every pixel.
    #[test]
    fn skipping_dark_rows_finds_the_same_ball() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for &(w, h) in &[(67usize, 41usize), (640, 480), (33, 5), (1, 9)] {
            for _ in 0..20 {
                let mut px = vec![0u8; w * h];
                for p in px.iter_mut() {
                    *p = (next() % 240) as u8;
                }
                for _ in 0..(next() % 6) {
                    let (ci, cj) = ((next() % w as u64) as usize, (next() % h as u64) as usize);
                    let r = (next() % 5) as usize;
                    for j in cj.saturating_sub(r)..(cj + r + 1).min(h) {
                        for i in ci.saturating_sub(r)..(ci + r + 1).min(w) {
                            px[j * w + i] = 251 + (next() % 5) as u8;
                        }
                    }
                }
                let frame = GreyFrame::from_pixels(w as u32, h as u32, px.clone()).unwrap();
                let every =
                    find_ball_where(w as u32, h as u32, 1, |i, j| px[j * w + i] > BALL_LEVEL);
                assert_eq!(
                    find_ball(&frame, 1),
                    every.map(|mut b| {
                        b.threshold = BALL_LEVEL;
                        b
                    })
                );
                for j in 0..h {
                    let row = &px[j * w..(j + 1) * w];
                    assert_eq!(row_max(row), row.iter().copied().max().unwrap_or(0));
                }
            }
        }
    }

    #[test]
    fn ball_centroid_on_a_green() {
        let mut s = Scene::green(3, Lighting::AFTERNOON);
        s.balls.push(Ellipse {
            ci: 200.0,
            cj: 300.0,
            a: 9.0,
            b: 5.0,
        });
        let f = s.render();
        let b = find_ball(&f, 4).unwrap();
        assert!((b.centroid_i - 200.0).abs() < 0.2, "{b:?}");
        assert!((b.centroid_j - 300.0).abs() < 0.2, "{b:?}");
        assert!(b.area_px > 100 && b.area_px < 180, "{b:?}");
        assert!(trigger_crossing(&f).is_none());
    }

    #[test]
    fn no_ball_on_a_bare_green_and_the_trigger_fires_on_the_bottom_row() {
        let mut s = Scene::green(4, Lighting::AFTERNOON);
        assert!(find_ball(&s.render(), 4).is_none());
        s.balls.push(Ellipse {
            ci: 320.0,
            cj: 476.0,
            a: 12.0,
            b: 7.0,
        });
        let (a, b) = trigger_crossing(&s.render()).unwrap();
        assert!(a > 305 && a < 320 && b > 320 && b < 335, "{a} {b}");
    }

    #[test]
    fn a_ball_that_crossed_between_frames_is_caught_by_the_band() {
        let mut s = Scene::green(4, Lighting::AFTERNOON);
        // Wholly above the bottom row: 40 rows up, 15 px tall.
        s.balls.push(Ellipse {
            ci: 200.0,
            cj: 440.0,
            a: 9.0,
            b: 7.0,
        });
        let f = s.render();
        assert!(trigger_crossing(&f).is_none());
        let (a, b) = trigger_crossing_band(&f, 64, 3).unwrap();
        assert!(
            (191..=200).contains(&a) && (200..210).contains(&b),
            "{a} {b}"
        );
        // Higher than the band: not yet (or no longer) crossing.
        assert!(trigger_crossing_band(&f, 30, 3).is_none());
        // A single hot pixel is not a ball.
        let mut px = Scene::green(4, Lighting::AFTERNOON).render();
        let w = px.width() as usize;
        px.pixels_mut()[470 * w + 100] = 255;
        assert!(trigger_crossing_band(&px, 64, 3).is_none());
        assert!(trigger_crossing_band(&px, 64, 1).is_some());
    }
}
