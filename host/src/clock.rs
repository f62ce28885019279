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
    fn manual_clock_moves_only_when_slept() {
        let mut c = ManualClock::new();
        assert_eq!(c.now(), Duration::ZERO);
        c.sleep(Duration::from_millis(1500));
        assert_eq!(c.now(), Duration::from_millis(1500));
    }
}
