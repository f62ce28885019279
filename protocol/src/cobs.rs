//! Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999): rewrites a frame so it holds no
//! 0x00 byte, which then delimits frames on the serial line. Overhead is one byte per started
//! run of 254 non-zero bytes, so a frame of n ≤ 254 bytes becomes n + 1 bytes.
//!
//! Encoding: the output is a sequence of blocks `[code, b1 .. b(code-1)]`; each block stands for
//! its `code - 1` data bytes followed by a 0x00, except that the final block's implied zero is
//! dropped, and a block with code 0xFF (254 data bytes) implies no zero.

/// Errors decoding a COBS block sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CobsError {
    #[error("COBS data holds a zero byte")]
    ZeroInData,
    #[error("a COBS block runs past the end of the frame")]
    Truncated,
    #[error("COBS output does not fit the buffer")]
    Overflow,
}

/// The largest encoded size of `n` input bytes.
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// Encode `input` into `out` (no delimiter is written). Returns the encoded length.
pub fn encode(input: &[u8], out: &mut [u8]) -> Result<usize, CobsError> {
    if out.len() < max_encoded_len(input.len()) {
        return Err(CobsError::Overflow);
    }
    let mut code_at = 0;
    let mut w = 1;
    let mut code: u8 = 1;
    for &b in input {
        if b == 0 {
            out[code_at] = code;
            code_at = w;
            w += 1;
            code = 1;
        } else {
            out[w] = b;
            w += 1;
            code += 1;
            if code == 0xFF {
                out[code_at] = code;
                code_at = w;
                w += 1;
                code = 1;
            }
        }
    }
    out[code_at] = code;
    Ok(w)
}

/// Decode one COBS frame (without its delimiter) into `out`. Returns the decoded length.
pub fn decode(input: &[u8], out: &mut [u8]) -> Result<usize, CobsError> {
    let mut r = 0;
    let mut w = 0;
    while r < input.len() {
        let code = input[r];
        if code == 0 {
            return Err(CobsError::ZeroInData);
        }
        r += 1;
        let run = code as usize - 1;
        if r + run > input.len() {
            return Err(CobsError::Truncated);
        }
        for &b in &input[r..r + run] {
            if b == 0 {
                return Err(CobsError::ZeroInData);
            }
            if w >= out.len() {
                return Err(CobsError::Overflow);
            }
            out[w] = b;
            w += 1;
        }
        r += run;
        // A block implies a trailing zero unless it is full (0xFF) or the last one.
        if code != 0xFF && r < input.len() {
            if w >= out.len() {
                return Err(CobsError::Overflow);
            }
            out[w] = 0;
            w += 1;
        }
    }
    Ok(w)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn roundtrip(data: &[u8]) -> usize {
        let mut enc = [0u8; 600];
        let n = encode(data, &mut enc).unwrap();
        assert!(!enc[..n].contains(&0));
        let mut dec = [0u8; 600];
        let m = decode(&enc[..n], &mut dec).unwrap();
        assert_eq!(&dec[..m], data);
        n
    }

    #[test]
    fn known_vectors() {
        let mut enc = [0u8; 16];
        let n = encode(&[0x11, 0x22, 0x00, 0x33], &mut enc).unwrap();
        assert_eq!(&enc[..n], &[0x03, 0x11, 0x22, 0x02, 0x33]);
        let n = encode(&[0x00], &mut enc).unwrap();
        assert_eq!(&enc[..n], &[0x01, 0x01]);
        let n = encode(&[], &mut enc).unwrap();
        assert_eq!(&enc[..n], &[0x01]);
    }

    #[test]
    fn long_runs_roundtrip() {
        let v: [u8; 520] = core::array::from_fn(|i| (i % 255) as u8 + 1);
        assert_eq!(roundtrip(&v), max_encoded_len(520));
        let z = [0u8; 300];
        roundtrip(&z);
        let mut m = [7u8; 254];
        m[100] = 0;
        roundtrip(&m);
    }

    #[test]
    fn rejects_bad_blocks() {
        let mut out = [0u8; 16];
        assert_eq!(decode(&[0x05, 1, 2], &mut out), Err(CobsError::Truncated));
        assert_eq!(decode(&[0x02, 0], &mut out), Err(CobsError::ZeroInData));
    }
}
