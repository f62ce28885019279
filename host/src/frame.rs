//! The grey frame: row-major 8-bit pixels, loaded from and saved to image files.
//!
//! It sits at the bottom of the host's modules: cameras (`capture`) produce frames and the
//! finders (`vision`) read them, so neither has to import the other for the pixel type.

use std::path::{Path, PathBuf};

/// `op` folded over `bytes` from `init`, 32 lanes at a time so that the compiler can use wide
/// instructions (for min, max, or: any operation where the order of the bytes does not matter,
/// with `init` its identity). A slice of unknown length folded a byte at a time is not
/// vectorised.
#[inline]
pub fn fold_bytes(bytes: &[u8], init: u8, op: impl Fn(u8, u8) -> u8) -> u8 {
    let mut lanes = [init; 32];
    let mut chunks = bytes.chunks_exact(32);
    for c in &mut chunks {
        for (l, &p) in lanes.iter_mut().zip(c) {
            *l = op(*l, p);
        }
    }
    let rest = chunks.remainder().iter().fold(init, |a, &p| op(a, p));
    lanes.iter().fold(rest, |a, &p| op(a, p))
}

/// Whether any byte of `bytes` is below the threshold at the same index of `thresholds` (the
/// shorter slice sets the length). Each lane ORs `threshold − byte` saturated at zero, which is
/// non-zero exactly where the byte is below its threshold: no comparison or branch per byte,
/// and no reduction until the end, so the compiler can use wide instructions.
#[inline]
pub fn any_below(bytes: &[u8], thresholds: &[u8]) -> bool {
    any_below_either(bytes, bytes, thresholds)
}

/// Whether any byte of `a` or of `b` is below the threshold at the same index of `thresholds`
/// (the shortest slice sets the length): one pass over the two rows' byte-wise minimum, each
/// lane ORing `threshold − byte` as [`any_below`] does.
#[inline]
pub fn any_below_either(a: &[u8], b: &[u8], thresholds: &[u8]) -> bool {
    let n = a.len().min(b.len()).min(thresholds.len());
    let (a, b, thresholds) = (&a[..n], &b[..n], &thresholds[..n]);
    let mut lanes = [0u8; 32];
    let mut ca = a.chunks_exact(32);
    let mut cb = b.chunks_exact(32);
    let mut t = thresholds.chunks_exact(32);
    for ((xa, xb), ct) in (&mut ca).zip(&mut cb).zip(&mut t) {
        for (((l, &p), &r), &q) in lanes.iter_mut().zip(xa).zip(xb).zip(ct) {
            *l |= q.saturating_sub(p.min(r));
        }
    }
    let rest = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .zip(t.remainder())
        .any(|((&p, &r), &q)| p.min(r) < q);
    rest || lanes.iter().fold(0, |x, &l| x | l) != 0
}

/// Bit k of `mask[k / 64]` set where `bytes[k] < thresholds[k]` (the shorter slice sets the
/// length; `mask` is resized to hold it). Each 64-byte block is compared whole and its bits
/// packed without a branch, which the compiler turns into wide compares and byte masks: a row
/// with many candidates is then walked by its set bits instead of byte by byte.
pub fn below_mask(bytes: &[u8], thresholds: &[u8], mask: &mut Vec<u64>) {
    let n = bytes.len().min(thresholds.len());
    let (bytes, thresholds) = (&bytes[..n], &thresholds[..n]);
    mask.clear();
    let mut b = bytes.chunks_exact(64);
    let mut t = thresholds.chunks_exact(64);
    for (cb, ct) in (&mut b).zip(&mut t) {
        // 0 or 1 per byte, then eight such bytes at a time packed into the eight bits of the
        // product's top byte: byte i lands on bit i, with no carries between them.
        let mut lt = [0u8; 64];
        for ((l, &p), &q) in lt.iter_mut().zip(cb).zip(ct) {
            *l = u8::from(p < q);
        }
        let mut m = 0u64;
        for (g, eight) in lt.chunks_exact(8).enumerate() {
            let mut v = [0u8; 8];
            v.copy_from_slice(eight);
            let packed = u64::from_le_bytes(v).wrapping_mul(0x0102_0408_1020_4080) >> 56;
            m |= packed << (8 * g);
        }
        mask.push(m);
    }
    let (rb, rt) = (b.remainder(), t.remainder());
    if !rb.is_empty() {
        let mut m = 0u64;
        for (k, (&p, &q)) in rb.iter().zip(rt).enumerate() {
            m |= u64::from(p < q) << k;
        }
        mask.push(m);
    }
}

/// The first index at or after `from` whose bit is set in `mask` (see [`below_mask`]).
#[inline]
pub fn next_set(mask: &[u64], from: usize) -> Option<usize> {
    let mut w = from / 64;
    let mut bits = mask.get(w)? & (u64::MAX << (from % 64));
    loop {
        if bits != 0 {
            return Some(w * 64 + bits.trailing_zeros() as usize);
        }
        w += 1;
        bits = *mask.get(w)?;
    }
}

/// What can go wrong making, loading or saving a frame.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    #[error("frame size {width}x{height} with {len} pixel bytes: {why}")]
    BadFrameSize {
        width: u32,
        height: u32,
        len: usize,
        why: &'static str,
    },
    /// The decoder's error is kept in `error` rather than as the source: its own message ends
    /// in a Debug dump of the PNG chunk type, and the operator gets one line instead.
    #[error("cannot read image {path}: {}", image_reason(error))]
    ImageRead {
        path: PathBuf,
        error: image::ImageError,
    },
    #[error("cannot write image {path}: {source}")]
    ImageWrite {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    #[error("I/O error on {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// A decoder error on one line: the png crate names a chunk as `ChunkType { type: IHDR, ... }`;
/// keep only the chunk's name.
fn image_reason(e: &image::ImageError) -> String {
    let text = e.to_string();
    let Some(at) = text.find(" while decoding ChunkType { type: ") else {
        return text.trim_end_matches('.').to_string();
    };
    let rest = &text[at + " while decoding ChunkType { type: ".len()..];
    let chunk = rest.split([',', ' ', '}']).next().unwrap_or("?");
    format!("{} (in the {chunk} chunk)", &text[..at])
}

impl FrameError {
    fn io(path: &Path, source: std::io::Error) -> Self {
        FrameError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// An 8-bit grey image, row-major: pixel (i, j) — column i, row j — is `pixels[j * width + i]`.
/// Row 0 is the top of the image; the bottom row sees the green nearest the robot.
#[derive(Clone, PartialEq, Eq)]
pub struct GreyFrame {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
}

impl std::fmt::Debug for GreyFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GreyFrame")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

impl GreyFrame {
    /// The hardware's frame size (seed §3).
    pub const DEFAULT_WIDTH: u32 = 640;
    pub const DEFAULT_HEIGHT: u32 = 480;

    /// A frame from its pixels; the length must be exactly width × height and both non-zero.
    pub fn from_pixels(width: u32, height: u32, pixels: Vec<u8>) -> Result<Self, FrameError> {
        let bad = |why| FrameError::BadFrameSize {
            width,
            height,
            len: pixels.len(),
            why,
        };
        if width == 0 || height == 0 {
            return Err(bad("width and height must be non-zero"));
        }
        let n = (width as u64) * (height as u64);
        if n > (1 << 31) {
            return Err(bad("frame too large"));
        }
        if pixels.len() as u64 != n {
            return Err(bad("pixel count is not width × height"));
        }
        Ok(GreyFrame {
            width,
            height,
            pixels,
        })
    }

    /// A frame of one grey level.
    pub fn filled(width: u32, height: u32, value: u8) -> Result<Self, FrameError> {
        let n = (width as usize).saturating_mul(height as usize);
        if n > (1 << 31) {
            return Err(FrameError::BadFrameSize {
                width,
                height,
                len: 0,
                why: "frame too large",
            });
        }
        Self::from_pixels(width, height, vec![value; n])
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    pub fn pixels_mut(&mut self) -> &mut [u8] {
        &mut self.pixels
    }

    pub fn into_pixels(self) -> Vec<u8> {
        self.pixels
    }

    /// Pixel at column i, row j, or None outside the frame.
    pub fn get(&self, i: u32, j: u32) -> Option<u8> {
        if i < self.width && j < self.height {
            Some(self.pixels[(j * self.width + i) as usize])
        } else {
            None
        }
    }

    /// One row of pixels (row 0 at the top). Panics only on a row index out of range, which is
    /// a programming error, never data.
    pub fn row(&self, j: u32) -> &[u8] {
        let w = self.width as usize;
        let s = j as usize * w;
        &self.pixels[s..s + w]
    }

    /// Load a PNG or PGM (any format the `image` crate reads with the enabled features); colour
    /// and 16-bit images are converted to 8-bit grey.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, FrameError> {
        let path = path.as_ref();
        let img = image::ImageReader::open(path)
            .map_err(|e| FrameError::io(path, e))?
            .with_guessed_format()
            .map_err(|e| FrameError::io(path, e))?
            .decode()
            .map_err(|error| FrameError::ImageRead {
                path: path.to_path_buf(),
                error,
            })?;
        Self::from_image(img)
    }

    /// Decode an image held in memory (PNG or PGM).
    pub fn decode(bytes: &[u8], name: &Path) -> Result<Self, FrameError> {
        let img = image::load_from_memory(bytes).map_err(|error| FrameError::ImageRead {
            path: name.to_path_buf(),
            error,
        })?;
        Self::from_image(img)
    }

    /// Grey from any decoded image: 8-bit grey as is; 16-bit grey rounded to 8 bits; colour
    /// to its luma with the ITU-R BT.601 weights (Y = 0.299 R + 0.587 G + 0.114 B, Rec. ITU-R
    /// BT.601-7 §2.5.1), computed in the image's own bit depth; alpha dropped.
    pub fn from_image(img: image::DynamicImage) -> Result<Self, FrameError> {
        use image::DynamicImage as D;
        let (w, h) = (img.width(), img.height());
        let px = match img {
            D::ImageLuma8(g) => g.into_raw(),
            D::ImageLumaA8(g) => g.into_raw().chunks_exact(2).map(|p| p[0]).collect(),
            D::ImageLuma16(g) => g.into_raw().into_iter().map(down16).collect(),
            D::ImageLumaA16(g) => g.into_raw().chunks_exact(2).map(|p| down16(p[0])).collect(),
            D::ImageRgb8(c) => return Self::from_rgb8(w, h, c.as_raw()),
            D::ImageRgba8(c) => c
                .into_raw()
                .chunks_exact(4)
                .map(|p| luma601_8(p[0], p[1], p[2]))
                .collect(),
            D::ImageRgb16(c) => c
                .into_raw()
                .chunks_exact(3)
                .map(|p| luma601(p[0].into(), p[1].into(), p[2].into(), 65535.0))
                .collect(),
            D::ImageRgba16(c) => c
                .into_raw()
                .chunks_exact(4)
                .map(|p| luma601(p[0].into(), p[1].into(), p[2].into(), 65535.0))
                .collect(),
            other => other.into_luma8().into_raw(),
        };
        Self::from_pixels(w, h, px)
    }

    /// Grey from packed RGB (3 bytes per pixel), by BT.601 luma (see [`Self::from_image`]).
    pub fn from_rgb8(width: u32, height: u32, rgb: &[u8]) -> Result<Self, FrameError> {
        let n = (width as u64) * (height as u64);
        if rgb.len() as u64 != 3 * n {
            return Err(FrameError::BadFrameSize {
                width,
                height,
                len: rgb.len(),
                why: "RGB byte count is not 3 × width × height",
            });
        }
        let px = rgb
            .chunks_exact(3)
            .map(|p| luma601_8(p[0], p[1], p[2]))
            .collect();
        Self::from_pixels(width, height, px)
    }

    /// Save as an 8-bit grey PNG (whatever the file name's extension says).
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), FrameError> {
        let path = path.as_ref();
        let werr = |source| FrameError::ImageWrite {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::create(path).map_err(|e| FrameError::io(path, e))?;
        let mut out = std::io::BufWriter::new(file);
        image::write_buffer_with_format(
            &mut out,
            &self.pixels,
            self.width,
            self.height,
            image::ExtendedColorType::L8,
            image::ImageFormat::Png,
        )
        .map_err(werr)?;
        use std::io::Write;
        out.flush().map_err(|e| FrameError::io(path, e))
    }
}

/// A 16-bit level to 8 bits, rounded (65535 → 255).
fn down16(v: u16) -> u8 {
    ((u32::from(v) * 255 + 32767) / 65535) as u8
}

/// BT.601 luma of (r, g, b) at full scale `max`, as 8 bits.
fn luma601(r: f64, g: f64, b: f64, max: f64) -> u8 {
    let y = (0.299 * r + 0.587 * g + 0.114 * b) * 255.0 / max;
    y.round().clamp(0.0, 255.0) as u8
}

/// [`luma601`] of 8-bit (r, g, b), the same byte for every input, in integers: Y = N / 1000
/// with N = 299 R + 587 G + 114 B, rounded. Only at a half (N ≡ 500 mod 1000) do the
/// floating-point weights, a little off their decimals, decide which way it goes, and those
/// inputs take [`luma601`] itself. A frame converts several times faster so.
#[inline]
fn luma601_8(r: u8, g: u8, b: u8) -> u8 {
    let n = 299 * u32::from(r) + 587 * u32::from(g) + 114 * u32::from(b);
    if n % 1000 == 500 {
        luma601(r.into(), g.into(), b.into(), 255.0)
    } else {
        ((n + 500) / 1000) as u8
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The integer luma of 8-bit colour is the floating-point one, for all 2²⁴ colours.
    #[test]
    fn the_integer_luma_is_the_floating_point_one_for_every_colour() {
        for r in 0..=255u8 {
            for g in 0..=255u8 {
                for b in 0..=255u8 {
                    let want = luma601(r.into(), g.into(), b.into(), 255.0);
                    assert_eq!(luma601_8(r, g, b), want, "({r}, {g}, {b})");
                }
            }
        }
    }

    /// Folded 32 at a time, min, max and or give what a byte-by-byte fold gives, for every
    /// length around the chunk size and with the extreme byte anywhere.
    #[test]
    fn wide_folds_are_the_plain_folds() {
        for n in 0..100usize {
            for at in 0..n.max(1) {
                let bytes: Vec<u8> = (0..n)
                    .map(|k| {
                        if k == at {
                            3
                        } else {
                            100 + (k * 37 % 50) as u8
                        }
                    })
                    .collect();
                let plain =
                    |init: u8, op: fn(u8, u8) -> u8| bytes.iter().fold(init, |a, &b| op(a, b));
                assert_eq!(
                    fold_bytes(&bytes, u8::MAX, u8::min),
                    plain(u8::MAX, u8::min)
                );
                assert_eq!(fold_bytes(&bytes, 0, u8::max), plain(0, u8::max));
                assert_eq!(fold_bytes(&bytes, 0, |a, b| a | b), plain(0, |a, b| a | b));
            }
        }
    }

    /// Below its own threshold anywhere, at any length around the chunk size: as a plain scan.
    #[test]
    fn any_below_is_the_plain_scan() {
        for n in 0..100usize {
            let thr: Vec<u8> = (0..n).map(|k| 50 + (k * 13 % 40) as u8).collect();
            let above: Vec<u8> = thr.iter().map(|&t| t + (t % 3)).collect();
            assert!(!any_below(&above, &thr), "{n}");
            for at in 0..n {
                let mut b = above.clone();
                b[at] = thr[at] - 1;
                assert!(any_below(&b, &thr), "{n} {at}");
                // The shorter slice sets the length.
                assert!(!any_below(&b, &thr[..at]), "{n} {at}");
            }
        }
        assert!(!any_below(&[], &[]));
    }

    #[test]
    fn any_below_either_is_either_row_below() {
        for n in [0usize, 1, 31, 32, 33, 64, 100] {
            let thr: Vec<u8> = (0..n).map(|k| 50 + (k * 13 % 40) as u8).collect();
            let above: Vec<u8> = thr.iter().map(|&t| t + (t % 3)).collect();
            assert!(!any_below_either(&above, &above, &thr), "{n}");
            for at in 0..n {
                let mut b = above.clone();
                b[at] = thr[at] - 1;
                assert!(any_below_either(&above, &b, &thr), "{n} {at}");
                assert!(any_below_either(&b, &above, &thr), "{n} {at}");
                assert!(!any_below_either(&b, &above, &thr[..at]), "{n} {at}");
            }
        }
    }

    #[test]
    fn below_mask_walked_by_next_set_is_the_plain_scan() {
        let mut mask = Vec::new();
        for n in [0usize, 1, 5, 63, 64, 65, 127, 128, 200, 640] {
            let thr: Vec<u8> = (0..n).map(|k| 50 + (k * 13 % 40) as u8).collect();
            let bytes: Vec<u8> = (0..n).map(|k| 30 + (k * 29 % 70) as u8).collect();
            below_mask(&bytes, &thr, &mut mask);
            let want: Vec<usize> = (0..n).filter(|&k| bytes[k] < thr[k]).collect();
            let mut got = Vec::new();
            let mut from = 0;
            while let Some(k) = next_set(&mask, from) {
                got.push(k);
                from = k + 1;
            }
            assert_eq!(got, want, "{n}");
            for from in 0..n + 2 {
                assert_eq!(
                    next_set(&mask, from),
                    want.iter().copied().find(|&k| k >= from),
                    "{n} {from}"
                );
            }
            // The shorter slice sets the length.
            below_mask(&bytes, &thr[..n / 2], &mut mask);
            assert_eq!(next_set(&mask, n / 2), None, "{n}");
        }
    }

    #[test]
    fn sizes_are_validated() {
        assert!(GreyFrame::from_pixels(4, 3, vec![0; 12]).is_ok());
        assert!(matches!(
            GreyFrame::from_pixels(4, 3, vec![0; 11]),
            Err(FrameError::BadFrameSize { .. })
        ));
        assert!(matches!(
            GreyFrame::from_pixels(0, 3, vec![]),
            Err(FrameError::BadFrameSize { .. })
        ));
    }

    #[test]
    fn png_and_pgm_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let px: Vec<u8> = (0..(7 * 5)).map(|k| (k * 7) as u8).collect();
        let f = GreyFrame::from_pixels(7, 5, px).unwrap();
        let p = dir.path().join("f.png");
        f.save_png(&p).unwrap();
        assert_eq!(GreyFrame::load(&p).unwrap(), f);
        // A PGM written by hand (P5, binary).
        let mut pgm = b"P5\n7 5\n255\n".to_vec();
        pgm.extend_from_slice(f.pixels());
        let q = dir.path().join("f.pgm");
        std::fs::write(&q, pgm).unwrap();
        assert_eq!(GreyFrame::load(&q).unwrap(), f);
    }

    #[test]
    fn bad_files_are_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("nope.png");
        assert!(matches!(
            GreyFrame::load(&missing),
            Err(FrameError::Io { .. })
        ));
        let junk = dir.path().join("junk.png");
        std::fs::write(&junk, b"this is not an image").unwrap();
        let e = GreyFrame::load(&junk).unwrap_err();
        assert!(matches!(e, FrameError::ImageRead { .. }), "{e}");
        assert!(e.to_string().contains("junk.png"));
    }

    #[test]
    fn sixteen_bit_and_colour_files_become_grey() {
        let dir = tempfile::tempdir().unwrap();
        // 16-bit grey PNG and PGM (maxval 65535, big-endian samples).
        let v16: Vec<u16> = vec![0, 257, 32896, 65535, 1000, 50000];
        let img = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(3, 2, v16.clone()).unwrap();
        let p = dir.path().join("g16.png");
        img.save(&p).unwrap();
        let f = GreyFrame::load(&p).unwrap();
        assert_eq!(f.pixels(), &[0, 1, 128, 255, 4, 195]);
        let mut pgm = b"P5\n3 2\n65535\n".to_vec();
        for v in &v16 {
            pgm.extend_from_slice(&v.to_be_bytes());
        }
        let q = dir.path().join("g16.pgm");
        std::fs::write(&q, pgm).unwrap();
        assert_eq!(GreyFrame::load(&q).unwrap(), f);
        // RGB and RGBA: BT.601 luma, alpha ignored.
        let rgb: Vec<u8> = vec![255, 0, 0, 0, 255, 0, 0, 0, 255, 100, 150, 50];
        let img = image::RgbImage::from_raw(2, 2, rgb.clone()).unwrap();
        let p = dir.path().join("c.png");
        img.save(&p).unwrap();
        let f = GreyFrame::load(&p).unwrap();
        let want = [76u8, 150, 29, 124];
        assert_eq!(f.pixels(), &want);
        let rgba: Vec<u8> = rgb.chunks(3).flat_map(|c| [c[0], c[1], c[2], 7]).collect();
        let img = image::RgbaImage::from_raw(2, 2, rgba).unwrap();
        let p = dir.path().join("c4.png");
        img.save(&p).unwrap();
        assert_eq!(GreyFrame::load(&p).unwrap().pixels(), &want);
        assert!(GreyFrame::from_rgb8(2, 2, &rgb[..11]).is_err());
    }
}
