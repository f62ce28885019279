//! Natural cubic splines through timestamped samples: what the Unix `spline` tool fits.
//!
//! A natural spline has zero second derivative at both ends, so with four snaps per camera it
//! bends no more than the data ask. Outside the knots it continues along the end tangent (a
//! straight line), which is what a natural spline's zero end curvature implies.

use thiserror::Error;

/// Why a spline could not be fitted.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum SplineError {
    #[error("a spline needs at least 2 samples, got {0}")]
    TooFewSamples(usize),
    #[error("sample {index} is not finite")]
    NonFinite { index: usize },
    #[error("sample times must increase strictly (sample {index} does not)")]
    TimesNotIncreasing { index: usize },
    #[error("{xs} sample times but {ys} values")]
    LengthMismatch { xs: usize, ys: usize },
}

/// One natural cubic spline y(x).
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Second derivatives at the knots (zero at both ends).
    m: Vec<f64>,
}

impl CubicSpline {
    /// Fit the natural cubic spline through `(xs[k], ys[k])`. `xs` must increase strictly.
    pub fn natural(xs: &[f64], ys: &[f64]) -> Result<Self, SplineError> {
        if xs.len() != ys.len() {
            return Err(SplineError::LengthMismatch {
                xs: xs.len(),
                ys: ys.len(),
            });
        }
        let n = xs.len();
        if n < 2 {
            return Err(SplineError::TooFewSamples(n));
        }
        for k in 0..n {
            if !xs[k].is_finite() || !ys[k].is_finite() {
                return Err(SplineError::NonFinite { index: k });
            }
            if k > 0 && xs[k] <= xs[k - 1] {
                return Err(SplineError::TimesNotIncreasing { index: k });
            }
        }
        // Tridiagonal system for the interior second derivatives (Thomas algorithm):
        // h[k-1] m[k-1] + 2 (h[k-1] + h[k]) m[k] + h[k] m[k+1] = 6 (d[k] - d[k-1]).
        let mut m = vec![0.0; n];
        if n > 2 {
            let h: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
            let d: Vec<f64> = (0..n - 1).map(|k| (ys[k + 1] - ys[k]) / h[k]).collect();
            let inner = n - 2;
            let mut diag = vec![0.0; inner];
            let mut rhs = vec![0.0; inner];
            for r in 0..inner {
                let k = r + 1;
                diag[r] = 2.0 * (h[k - 1] + h[k]);
                rhs[r] = 6.0 * (d[k] - d[k - 1]);
            }
            for r in 1..inner {
                let sub = h[r]; // coefficient of m[r] in row r+1 (knot r+1)
                let w = sub / diag[r - 1];
                diag[r] -= w * h[r];
                rhs[r] -= w * rhs[r - 1];
            }
            for r in (0..inner).rev() {
                let upper = if r + 1 < inner {
                    h[r + 1] * m[r + 2]
                } else {
                    0.0
                };
                m[r + 1] = (rhs[r] - upper) / diag[r];
            }
        }
        Ok(CubicSpline {
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            m,
        })
    }

    /// First and last knot.
    pub fn domain(&self) -> (f64, f64) {
        (self.xs[0], self.xs[self.xs.len() - 1])
    }

    /// Index of the interval holding `x` (clamped to the end intervals).
    fn interval(&self, x: f64) -> usize {
        let n = self.xs.len();
        match self.xs.partition_point(|&k| k <= x) {
            0 => 0,
            p if p >= n => n - 2,
            p => p - 1,
        }
    }

    /// The spline's value at `x`; outside the knots, the end tangent line.
    pub fn eval(&self, x: f64) -> f64 {
        let (x0, x1) = self.domain();
        if x < x0 {
            return self.ys[0] + self.slope(x0) * (x - x0);
        }
        if x > x1 {
            let n = self.ys.len();
            return self.ys[n - 1] + self.slope(x1) * (x - x1);
        }
        let k = self.interval(x);
        let h = self.xs[k + 1] - self.xs[k];
        let a = (self.xs[k + 1] - x) / h;
        let b = (x - self.xs[k]) / h;
        a * self.ys[k]
            + b * self.ys[k + 1]
            + ((a * a * a - a) * self.m[k] + (b * b * b - b) * self.m[k + 1]) * h * h / 6.0
    }

    /// The first derivative at `x` (inside the knots; the end slope outside).
    pub fn slope(&self, x: f64) -> f64 {
        let (x0, x1) = self.domain();
        let x = x.clamp(x0, x1);
        let k = self.interval(x);
        let h = self.xs[k + 1] - self.xs[k];
        let a = (self.xs[k + 1] - x) / h;
        let b = (x - self.xs[k]) / h;
        (self.ys[k + 1] - self.ys[k]) / h
            + ((1.0 - 3.0 * a * a) * self.m[k] + (3.0 * b * b - 1.0) * self.m[k + 1]) * h / 6.0
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_every_knot() {
        let xs = [0.0, 0.1, 0.35, 0.5, 4.6];
        let ys = [3.0, -1.0, 2.5, 7.0, 7.2];
        let s = CubicSpline::natural(&xs, &ys).unwrap();
        for (x, y) in xs.iter().zip(ys) {
            assert!((s.eval(*x) - y).abs() < 1e-12);
        }
    }

    #[test]
    fn reproduces_a_straight_line_exactly() {
        let xs = [0.0, 0.3, 0.4, 1.7];
        let ys: Vec<f64> = xs.iter().map(|x| 2.0 * x - 1.0).collect();
        let s = CubicSpline::natural(&xs, &ys).unwrap();
        for k in 0..50 {
            let x = -0.5 + k as f64 * 0.05;
            assert!((s.eval(x) - (2.0 * x - 1.0)).abs() < 1e-12, "x = {x}");
            assert!((s.slope(x) - 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn matches_a_hand_solved_natural_spline() {
        // Knots (0,0), (1,1), (2,0): m1 solves 4 m1 = 6 (-1 - 1), so m1 = -3 and
        // S(0.5) = 0.5 + (0.125 - 0.5) * (-3) / 6 = 0.6875.
        let s = CubicSpline::natural(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0]).unwrap();
        assert!((s.eval(0.5) - 0.6875).abs() < 1e-12);
        assert!((s.eval(1.5) - 0.6875).abs() < 1e-12);
        // Natural ends: the slope at 0 is 1 - m1/6 ... = 1.5.
        assert!((s.slope(0.0) - 1.5).abs() < 1e-12);
    }

    #[test]
    fn has_zero_curvature_at_the_ends() {
        let xs = [0.0, 0.2, 0.5, 0.9, 1.0];
        let ys = [0.0, 0.7, 0.1, 0.9, -0.2];
        let s = CubicSpline::natural(&xs, &ys).unwrap();
        let e = 1e-5;
        for x in [0.0 + e, 1.0 - e] {
            let c = (s.eval(x + e) - 2.0 * s.eval(x) + s.eval(x - e)) / (e * e);
            // One-sided near the end: curvature tends to zero linearly with distance.
            assert!(c.abs() < 1e-1, "curvature {c} at {x}");
        }
    }

    #[test]
    fn rejects_bad_samples() {
        assert_eq!(
            CubicSpline::natural(&[1.0], &[2.0]),
            Err(SplineError::TooFewSamples(1))
        );
        assert_eq!(
            CubicSpline::natural(&[0.0, 0.0], &[1.0, 2.0]),
            Err(SplineError::TimesNotIncreasing { index: 1 })
        );
        assert_eq!(
            CubicSpline::natural(&[0.0, f64::NAN], &[1.0, 2.0]),
            Err(SplineError::NonFinite { index: 1 })
        );
        assert_eq!(
            CubicSpline::natural(&[0.0, 1.0], &[1.0]),
            Err(SplineError::LengthMismatch { xs: 2, ys: 1 })
        );
    }
}
