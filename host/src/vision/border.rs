//! Pavlidis border following (seed §7, after T. Pavlidis): walk the outer border of an
//! 8-connected blob with the background on the left, looking front-left, front, front-right.
//!
//! The walk stops when the first move (start pixel → second pixel) recurs, not merely when the
//! start pixel is revisited: a blob whose border passes through the start pixel twice (a thin
//! neck, a one-pixel spur) would otherwise be cut short.

/// Headings in image coordinates (row index j grows downwards).
const STEPS: [(i32, i32); 4] = [(0, -1), (1, 0), (0, 1), (-1, 0)];

/// A heading: 0 north (up), 1 east, 2 south, 3 west.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Heading(pub u8);

impl Heading {
    pub const NORTH: Heading = Heading(0);
    pub const EAST: Heading = Heading(1);
    pub const SOUTH: Heading = Heading(2);
    pub const WEST: Heading = Heading(3);

    fn left(self) -> Heading {
        Heading((self.0 + 3) % 4)
    }

    fn right(self) -> Heading {
        Heading((self.0 + 1) % 4)
    }

    fn step(self) -> (i32, i32) {
        STEPS[self.0 as usize]
    }
}

/// A traced border: its pixels in walking order (the start pixel once, at index 0) and the
/// number of axial and diagonal moves.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Contour {
    pub pixels: Vec<(i32, i32)>,
    pub axial_moves: u32,
    pub diagonal_moves: u32,
}

impl Contour {
    /// Border length with diagonal moves counted as √2 pixels.
    pub fn perimeter_px(&self) -> f64 {
        self.axial_moves as f64 + std::f64::consts::SQRT_2 * self.diagonal_moves as f64
    }

    /// Twice the signed area of the polygon through the pixel centres (shoelace). The outer
    /// border walked with the background on the left is clockwise on screen, which is positive
    /// here; a hole's border comes out negative.
    pub fn signed_area2(&self) -> i64 {
        let n = self.pixels.len();
        let mut s = 0i64;
        for k in 0..n {
            let (x0, y0) = self.pixels[k];
            let (x1, y1) = self.pixels[(k + 1) % n];
            s += x0 as i64 * y1 as i64 - x1 as i64 * y0 as i64;
        }
        s
    }

    /// Bounding box (i0, j0, i1, j1), inclusive.
    pub fn bounds(&self) -> Option<(i32, i32, i32, i32)> {
        let mut it = self.pixels.iter();
        let &(x, y) = it.next()?;
        let mut b = (x, y, x, y);
        for &(x, y) in it {
            b.0 = b.0.min(x);
            b.1 = b.1.min(y);
            b.2 = b.2.max(x);
            b.3 = b.3.max(y);
        }
        Some(b)
    }
}

/// Why a trace gave up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum TraceError {
    #[error("the start pixel is not part of the blob")]
    StartNotDark,
    #[error("border longer than {0} moves")]
    TooLong(usize),
    #[error("border reached ({0}, {1}), where it was to stop")]
    Stopped(i32, i32),
}

/// Trace the border through `start`, which must be dark, starting with heading `heading` such
/// that the pixel on the left of `start` (relative to `heading`) is background. `dark(i, j)`
/// answers for any coordinates (false outside the image). At most `max_moves` moves.
pub fn trace<F: Fn(i32, i32) -> bool>(
    dark: F,
    start: (i32, i32),
    heading: Heading,
    max_moves: usize,
) -> Result<Contour, TraceError> {
    trace_until(dark, start, heading, max_moves, |_, _| false)
}

/// [`trace`], giving up as soon as the border reaches a pixel where `stop` holds (e.g. the
/// edge of the window a blob must fit in, which its border reaches if and only if the blob
/// does: the outer border holds the blob's extreme pixels).
pub fn trace_until<F: Fn(i32, i32) -> bool, S: Fn(i32, i32) -> bool>(
    dark: F,
    start: (i32, i32),
    heading: Heading,
    max_moves: usize,
    stop: S,
) -> Result<Contour, TraceError> {
    if !dark(start.0, start.1) {
        return Err(TraceError::StartNotDark);
    }
    if stop(start.0, start.1) {
        return Err(TraceError::Stopped(start.0, start.1));
    }
    let mut c = Contour {
        pixels: vec![start],
        ..Contour::default()
    };
    let mut p = start;
    let mut d = heading;
    let mut second: Option<(i32, i32)> = None;
    let mut turns = 0;
    let mut moves = 0usize;
    loop {
        let (fx, fy) = d.step();
        let (lx, ly) = d.left().step();
        let (rx, ry) = d.right().step();
        let front = (p.0 + fx, p.1 + fy);
        let front_left = (front.0 + lx, front.1 + ly);
        let front_right = (front.0 + rx, front.1 + ry);
        let (next, diagonal, new_d) = if dark(front_left.0, front_left.1) {
            (front_left, true, d.left())
        } else if dark(front.0, front.1) {
            (front, false, d)
        } else if dark(front_right.0, front_right.1) {
            (front_right, true, d)
        } else {
            // Blocked: turn right on the spot. Four turns without a move: an isolated pixel.
            d = d.right();
            turns += 1;
            if turns == 4 {
                return Ok(c);
            }
            continue;
        };
        turns = 0;
        if p == start {
            match second {
                None => second = Some(next),
                Some(s) if s == next => return Ok(c),
                Some(_) => {}
            }
        }
        moves += 1;
        if moves > max_moves {
            return Err(TraceError::TooLong(max_moves));
        }
        if diagonal {
            c.diagonal_moves += 1;
        } else {
            c.axial_moves += 1;
        }
        p = next;
        d = new_d;
        if stop(p.0, p.1) {
            return Err(TraceError::Stopped(p.0, p.1));
        }
        if p != start {
            c.pixels.push(p);
        }
    }
}

/// Row spans of the region a contour encloses, taking each row from its leftmost to its
/// rightmost border pixel. Exact (holes filled) for row-convex blobs, which a cup seen from any
/// height is; a blob that is not row-convex gets its concavities filled, and the cup finder's
/// fill test (dark pixels / span pixels) then rejects it.
pub fn row_spans(c: &Contour) -> Option<(i32, Vec<(i32, i32)>)> {
    let (_, j0, _, j1) = c.bounds()?;
    let mut spans = vec![(i32::MAX, i32::MIN); (j1 - j0 + 1) as usize];
    for &(x, y) in &c.pixels {
        let s = &mut spans[(y - j0) as usize];
        s.0 = s.0.min(x);
        s.1 = s.1.max(x);
    }
    Some((j0, spans))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::HashSet;

    #[derive(Clone)]
    struct Img {
        w: i32,
        h: i32,
        px: Vec<bool>,
    }

    impl Img {
        fn dark(&self, i: i32, j: i32) -> bool {
            i >= 0 && j >= 0 && i < self.w && j < self.h && self.px[(j * self.w + i) as usize]
        }

        /// First dark pixel scanning bottom-up, left to right.
        fn bottom_up_start(&self) -> Option<(i32, i32)> {
            (0..self.h)
                .rev()
                .find_map(|j| (0..self.w).find(|&i| self.dark(i, j)).map(|i| (i, j)))
        }

        /// The 8-connected component of `s`.
        fn component(&self, s: (i32, i32)) -> HashSet<(i32, i32)> {
            let mut seen = HashSet::from([s]);
            let mut stack = vec![s];
            while let Some((x, y)) = stack.pop() {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let q = (x + dx, y + dy);
                        if self.dark(q.0, q.1) && seen.insert(q) {
                            stack.push(q);
                        }
                    }
                }
            }
            seen
        }

        /// Background 4-connected to outside the image, restricted to pixels not in `comp`.
        fn outside(&self, comp: &HashSet<(i32, i32)>) -> HashSet<(i32, i32)> {
            let mut seen = HashSet::new();
            let mut stack = vec![(-1, -1)];
            seen.insert((-1, -1));
            while let Some((x, y)) = stack.pop() {
                for (dx, dy) in STEPS {
                    let q = (x + dx, y + dy);
                    if q.0 < -1 || q.1 < -1 || q.0 > self.w || q.1 > self.h {
                        continue;
                    }
                    if !comp.contains(&q) && seen.insert(q) {
                        stack.push(q);
                    }
                }
            }
            seen
        }
    }

    impl std::fmt::Debug for Img {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            for j in 0..self.h {
                let row: String = (0..self.w)
                    .map(|i| if self.dark(i, j) { '#' } else { '.' })
                    .collect();
                writeln!(f, "{row}")?;
            }
            Ok(())
        }
    }

    fn from_rows(rows: &[&str]) -> Img {
        let h = rows.len() as i32;
        let w = rows[0].len() as i32;
        let px = rows
            .iter()
            .flat_map(|r| r.bytes().map(|b| b == b'#'))
            .collect();
        Img { w, h, px }
    }

    fn trace_img(img: &Img) -> Contour {
        let s = img.bottom_up_start().unwrap();
        trace(|i, j| img.dark(i, j), s, Heading::NORTH, 100_000).unwrap()
    }

    #[test]
    fn single_pixel_and_square() {
        let img = from_rows(&["...", ".#.", "..."]);
        let c = trace_img(&img);
        assert_eq!(c.pixels, vec![(1, 1)]);
        assert_eq!(c.perimeter_px(), 0.0);

        let img = from_rows(&["....", ".##.", ".##.", "...."]);
        let c = trace_img(&img);
        assert_eq!(c.pixels.len(), 4);
        assert_eq!(c.axial_moves, 4);
        assert!(c.signed_area2() > 0, "outer border is clockwise on screen");
    }

    #[test]
    fn start_pixel_visited_twice_does_not_stop_early() {
        // The start pixel (bottom of the vertical stroke) joins two lobes: stopping at the
        // first return to it would miss the right lobe.
        let img = from_rows(&[
            "#.....#", //
            "##...##", //
            ".##.##.", //
            "..###..", //
            "...#...", //
        ]);
        let c = trace_img(&img);
        let set: HashSet<_> = c.pixels.iter().copied().collect();
        let all: HashSet<_> = (0..img.h)
            .flat_map(|j| (0..img.w).map(move |i| (i, j)))
            .filter(|&(i, j)| img.dark(i, j))
            .collect();
        assert_eq!(set, all);
    }

    #[test]
    fn a_hole_border_runs_the_other_way() {
        let img = from_rows(&["#####", "#...#", "#...#", "#####"]);
        // Standing on (2, 3) facing east puts the hole (row 2) on the left: the inner border.
        let c = trace(|i, j| img.dark(i, j), (2, 3), Heading::EAST, 1000).unwrap();
        assert!(c.signed_area2() < 0);
        let outer = trace_img(&img);
        assert!(outer.signed_area2() > 0);
    }

    fn blob_strategy() -> impl Strategy<Value = Img> {
        (3i32..14, 3i32..14).prop_flat_map(|(w, h)| {
            proptest::collection::vec(proptest::bool::weighted(0.55), (w * h) as usize)
                .prop_map(move |px| Img { w, h, px })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// The trace visits only pixels of the start's component and every pixel of it that is
        /// 4-adjacent to the outer background.
        #[test]
        fn trace_covers_the_outer_border(img in blob_strategy()) {
            let Some(s) = img.bottom_up_start() else { return Ok(()); };
            let c = trace(|i, j| img.dark(i, j), s, Heading::NORTH, 100_000).unwrap();
            let comp = img.component(s);
            let out = img.outside(&comp);
            let set: HashSet<_> = c.pixels.iter().copied().collect();
            prop_assert!(set.is_subset(&comp));
            for &(x, y) in &comp {
                let touches = STEPS.iter().any(|&(dx, dy)| out.contains(&(x + dx, y + dy)));
                if touches {
                    prop_assert!(set.contains(&(x, y)), "missed border pixel {:?}", (x, y));
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// Told to stop on a line of pixels (a window's edge), the trace stops exactly when the
        /// start's component reaches that line, and otherwise gives the plain trace's border.
        #[test]
        fn a_trace_stops_where_the_blob_reaches_the_line(img in blob_strategy(), k in 0i32..14, column in any::<bool>()) {
            let Some(s) = img.bottom_up_start() else { return Ok(()); };
            let on_line = |i: i32, j: i32| if column { i == k } else { j == k };
            let comp = img.component(s);
            let reaches = comp.iter().any(|&(i, j)| on_line(i, j));
            let plain = trace(|i, j| img.dark(i, j), s, Heading::NORTH, 100_000).unwrap();
            match trace_until(|i, j| img.dark(i, j), s, Heading::NORTH, 100_000, on_line) {
                Err(TraceError::Stopped(i, j)) => {
                    prop_assert!(reaches);
                    prop_assert!(on_line(i, j) && comp.contains(&(i, j)));
                }
                Ok(c) => {
                    prop_assert!(!reaches, "{img:?} line {k} column {column}");
                    prop_assert_eq!(c.pixels, plain.pixels);
                }
                Err(e) => prop_assert!(false, "{e}"),
            }
        }
    }

    #[test]
    fn spans_of_an_ellipse_equal_its_pixels() {
        let (w, h) = (41, 23);
        let px = (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| {
                let x = (i as f64 - 20.3) / 17.0;
                let y = (j as f64 - 11.2) / 8.5;
                x * x + y * y <= 1.0
            })
            .collect();
        let img = Img { w, h, px };
        let c = trace_img(&img);
        let (_, spans) = row_spans(&c).unwrap();
        let area: i32 = spans.iter().map(|s| s.1 - s.0 + 1).sum();
        let n = img.px.iter().filter(|&&b| b).count() as i32;
        assert_eq!(area, n);
    }
}
