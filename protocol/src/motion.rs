//! Speed codes and the step-timing profile of an arm move: the public contract between the
//! firmware (which emits steps on this schedule) and anything that models the arm's dynamics
//! (the simulated putter derives club-head speed at impact from the actual wrist step times).
//!
//! A Step's *dominant axis* is the one with the most steps, N. It follows a symmetric
//! trapezoidal velocity profile from rest to rest: constant acceleration [`ACCEL_STEPS_S2`] up to
//! the cruise rate `v = step_rate_steps_s(speed)`, cruise, and the mirror-image deceleration;
//! when N is too short to reach v the profile is a triangle peaking at N/2. The dominant axis
//! emits its k-th step (k = 1..=N) at the instant its continuous position s(t) reaches k:
//!
//! ```text
//!   s(t) = a t²/2                      0 ≤ t ≤ t_a       (t_a = v/a, s_a = v²/2a)
//!        = s_a + v (t − t_a)           t_a ≤ t ≤ T − t_a
//!        = N − a (T − t)²/2            T − t_a ≤ t ≤ T
//! ```
//!
//! with T = N/v + v/a for a trapezoid, and v' = √(aN), T = 2√(N/a) for a triangle. Every other
//! axis i with n_i steps is slaved to it: when the dominant axis has emitted k steps, axis i has
//! emitted `floor(|n_i| · k / N)`, so all axes of one Step start and finish together. For the putting swing
//! `Step(S, 0,0,0, −2P, −2P)` the ball sits at the midpoint, so the wrist's rate at impact is the
//! profile's rate at s = P: `min(v, √(2aP))` steps/s.

/// Slowest step rate, speed code 1, steps/s.
pub const MIN_RATE_STEPS_S: f64 = 50.0;
/// Fastest step rate, speed code 255, steps/s.
pub const MAX_RATE_STEPS_S: f64 = 5000.0;
/// Acceleration and deceleration of the dominant axis, steps/s².
pub const ACCEL_STEPS_S2: f64 = 40_000.0;
/// Step rate of every axis while homing, steps/s.
pub const HOMING_RATE_STEPS_S: f64 = 1000.0;
/// An axis that has not found its switch after this many steps has failed to home.
pub const HOMING_MAX_TRAVEL_STEPS: u32 = 20_000;

/// Cruise step rate for a speed code: geometric from 50 steps/s at code 1 to 5000 steps/s at
/// code 255, `50 · 100^((code − 1)/254)`, so each code is ~1.8% faster than the one below.
/// Code 96 (backswing) ≈ 280 steps/s; code 252 ≈ 4735 steps/s. Code 0 is invalid (`None`).
pub fn step_rate_steps_s(speed: u8) -> Option<f64> {
    if speed == 0 {
        return None;
    }
    let x = (speed as f64 - 1.0) / 254.0;
    Some(MIN_RATE_STEPS_S * libm::pow(MAX_RATE_STEPS_S / MIN_RATE_STEPS_S, x))
}

/// The timing of one move of `n` dominant-axis steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    n: f64,
    a: f64,
    /// Peak rate actually reached (cruise rate, or the triangle's apex).
    v: f64,
    /// Duration of the acceleration (and of the deceleration) phase, s.
    t_a: f64,
    /// Total duration, s.
    total: f64,
}

impl Profile {
    /// The profile of `n` steps at cruise rate `v` steps/s (v > 0).
    pub fn new(n: u32, v: f64) -> Self {
        let n = n as f64;
        let a = ACCEL_STEPS_S2;
        if n == 0.0 {
            return Profile {
                n,
                a,
                v,
                t_a: 0.0,
                total: 0.0,
            };
        }
        let s_a = v * v / (2.0 * a);
        if 2.0 * s_a >= n {
            let v_peak = libm::sqrt(a * n);
            let t_a = v_peak / a;
            Profile {
                n,
                a,
                v: v_peak,
                t_a,
                total: 2.0 * t_a,
            }
        } else {
            Profile {
                n,
                a,
                v,
                t_a: v / a,
                total: n / v + v / a,
            }
        }
    }

    /// The profile of a Step with this speed code and dominant-axis step count.
    pub fn for_step(speed: u8, n: u32) -> Option<Self> {
        step_rate_steps_s(speed).map(|v| Profile::new(n, v))
    }

    /// Total duration, seconds.
    pub fn duration_s(&self) -> f64 {
        self.total
    }

    /// Peak step rate reached, steps/s.
    pub fn peak_rate_steps_s(&self) -> f64 {
        self.v
    }

    /// Continuous dominant-axis position s(t), steps, clamped to 0..=N.
    pub fn position_at(&self, t: f64) -> f64 {
        if t <= 0.0 {
            return 0.0;
        }
        if t >= self.total {
            return self.n;
        }
        let s_a = 0.5 * self.a * self.t_a * self.t_a;
        let s = if t <= self.t_a {
            0.5 * self.a * t * t
        } else if t <= self.total - self.t_a {
            s_a + self.v * (t - self.t_a)
        } else {
            let r = self.total - t;
            self.n - 0.5 * self.a * r * r
        };
        s.clamp(0.0, self.n)
    }

    /// Step rate at dominant-axis position `s` (0..=N), steps/s.
    pub fn rate_at_position(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, self.n);
        let from_end = self.n - s;
        let ramp = libm::sqrt(2.0 * self.a * s.min(from_end));
        ramp.min(self.v)
    }

    /// Instant of the dominant axis's k-th step (1-based), seconds from the start.
    pub fn time_of_step(&self, k: u32) -> f64 {
        let k = (k as f64).min(self.n);
        let s_a = 0.5 * self.a * self.t_a * self.t_a;
        if k <= s_a {
            libm::sqrt(2.0 * k / self.a)
        } else if k <= self.n - s_a {
            self.t_a + (k - s_a) / self.v
        } else {
            self.total - libm::sqrt(2.0 * (self.n - k) / self.a)
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn speed_codes_span_the_documented_range() {
        assert_eq!(step_rate_steps_s(0), None);
        assert!((step_rate_steps_s(1).unwrap() - 50.0).abs() < 1e-9);
        assert!((step_rate_steps_s(255).unwrap() - 5000.0).abs() < 1e-6);
        let r96 = step_rate_steps_s(96).unwrap();
        assert!((270.0..290.0).contains(&r96), "{r96}");
        let mut last = 0.0;
        for c in 1..=255u8 {
            let r = step_rate_steps_s(c).unwrap();
            assert!(r > last);
            last = r;
        }
    }

    #[test]
    fn profile_is_continuous_and_inverts() {
        for &(n, speed) in &[(120u32, 252u8), (60, 96), (560, 252), (1, 1), (8000, 200)] {
            let p = Profile::for_step(speed, n).unwrap();
            assert_eq!(p.position_at(p.duration_s()), n as f64);
            for k in 1..=n {
                let t = p.time_of_step(k);
                assert!((p.position_at(t) - k as f64).abs() < 1e-6, "n={n} k={k}");
            }
            // monotone
            let mut last = 0.0;
            for i in 0..=1000 {
                let s = p.position_at(p.duration_s() * i as f64 / 1000.0);
                assert!(s + 1e-9 >= last);
                last = s;
            }
        }
    }

    #[test]
    fn impact_rate_grows_with_backswing_until_cruise() {
        let low = Profile::for_step(252, 2 * 60)
            .unwrap()
            .rate_at_position(60.0);
        let high = Profile::for_step(252, 2 * 200)
            .unwrap()
            .rate_at_position(200.0);
        assert!((low - (2.0 * ACCEL_STEPS_S2 * 60.0).sqrt()).abs() < 1e-6);
        assert!(high > low);
        let capped = Profile::for_step(247, 560).unwrap().rate_at_position(280.0);
        assert!((capped - step_rate_steps_s(247).unwrap()).abs() < 1e-6);
    }
}
