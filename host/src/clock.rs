//! Time as the session sees it. Hardware runs on the system clock; the simulated rig runs on a
//! virtual clock whose `sleep` advances the world, so a three-try hole takes milliseconds and is
//! deterministic from a seed.

use std::time::{Duration, Instant};

/// A source of time that can also wait. `now` is monotonic from an arbitrary origin.
pub trait Clock: Send {
    fn now(&self) -> Duration;
    fn sleep(&mut self, d: Duration);
}

/// The system's monotonic clock; `sleep` really sleeps.
#[derive(Debug, Clone)]
pub struct SystemClock {
    origin: Instant,
}

impl SystemClock {
    pub fn new() -> Self {
        SystemClock {
            origin: Instant::now(),
        }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.origin.elapsed()
    }

    fn sleep(&mut self, d: Duration) {
        std::thread::sleep(d);
    }
}

/// A clock that runs `scale` times as fast as `inner`: `now` reads `scale` × the inner time and
/// `sleep(d)` waits d / `scale` on it. For a simulator whose world runs faster than real time
/// (`firmware-sim --time-scale`), so the session's holds and waits last what they would on
/// the world's clock.
#[derive(Debug, Clone)]
pub struct ScaledClock<C> {
    inner: C,
    scale: f64,
}

impl<C: Clock> ScaledClock<C> {
    /// `scale` must be positive and finite; anything else runs at 1.
    pub fn new(inner: C, scale: f64) -> Self {
        let scale = if scale.is_finite() && scale > 0.0 {
            scale
        } else {
            1.0
        };
        ScaledClock { inner, scale }
    }
}

impl<C: Clock> Clock for ScaledClock<C> {
    fn now(&self) -> Duration {
        self.inner.now().mul_f64(self.scale)
    }

    fn sleep(&mut self, d: Duration) {
        self.inner.sleep(d.div_f64(self.scale));
    }
}

/// A clock that only moves when told to. Useful in tests of anything that waits.
#[derive(Debug, Clone, Default)]
pub struct ManualClock {
    now: Duration,
}

impl ManualClock {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn advance(&mut self, d: Duration) {
        self.now += d;
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Duration {
        self.now
    }

    fn sleep(&mut self, d: Duration) {
        self.advance(d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scaled_clock_reads_and_waits_in_its_own_time() {
        let mut c = ScaledClock::new(ManualClock::new(), 4.0);
        c.sleep(Duration::from_secs(2));
        assert_eq!(c.now(), Duration::from_secs(2));
        assert_eq!(c.inner.now(), Duration::from_millis(500));
        let odd = ScaledClock::new(ManualClock::new(), f64::NAN);
        assert_eq!(odd.scale, 1.0);
    }

    #[test]
    fn manual_clock_moves_only_when_slept() {
        let mut c = ManualClock::new();
        assert_eq!(c.now(), Duration::ZERO);
        c.sleep(Duration::from_millis(1500));
        assert_eq!(c.now(), Duration::from_millis(1500));
    }
}
