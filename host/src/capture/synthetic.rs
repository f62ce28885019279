//! Cameras in virtual time: a shared virtual clock and a camera that renders each frame from a
//! closure of its capture time. The simulated rig and the tests build their cameras from these.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use super::{Camera, CaptureError, GreyFrame, TimedFrame};
use crate::clock::Clock;

/// A virtual clock shared between the session (as its `Clock`) and simulated cameras: a camera
/// waiting for its next frame advances it, and so does the session when it sleeps.
#[derive(Debug, Clone, Default)]
pub struct VirtualClock {
    now: Arc<Mutex<Duration>>,
}

impl VirtualClock {
    pub fn new() -> Self {
        Self::default()
    }

    /// Move time forward to `t` (never backwards).
    pub fn advance_to(&self, t: Duration) {
        let mut now = self.now.lock().unwrap_or_else(PoisonError::into_inner);
        if t > *now {
            *now = t;
        }
    }
}

impl Clock for VirtualClock {
    fn now(&self) -> Duration {
        *self.now.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn sleep(&mut self, d: Duration) {
        let mut now = self.now.lock().unwrap_or_else(PoisonError::into_inner);
        *now += d;
    }
}

/// A camera that takes a frame every `period` (frame k at `phase + k·period`) and renders it
/// with `render(t)`. `next_frame` returns the first frame strictly after the clock's now and
/// advances the clock to that frame's time.
pub struct FnCamera<F> {
    clock: VirtualClock,
    period: Duration,
    phase: Duration,
    name: String,
    render: F,
    last: Option<Duration>,
}

impl<F> std::fmt::Debug for FnCamera<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FnCamera")
            .field("name", &self.name)
            .field("period", &self.period)
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl<F> FnCamera<F>
where
    F: FnMut(Duration) -> Result<GreyFrame, CaptureError> + Send,
{
    /// `period` must be non-zero (a zero period is treated as 1 µs so time still moves).
    pub fn new(
        name: impl Into<String>,
        clock: VirtualClock,
        period: Duration,
        phase: Duration,
        render: F,
    ) -> Self {
        let period = period.max(Duration::from_micros(1));
        FnCamera {
            clock,
            period,
            phase,
            name: name.into(),
            render,
            last: None,
        }
    }

    /// The first frame time strictly after `now` (and after the last frame returned).
    fn next_time(&self, now: Duration) -> Duration {
        let after = match self.last {
            Some(l) if l >= now => l,
            _ => now,
        };
        if after < self.phase {
            return self.phase;
        }
        let p = self.period.as_nanos();
        let k = (after - self.phase).as_nanos() / p + 1;
        let t = self.phase.as_nanos() + k * p;
        Duration::from_nanos(u64::try_from(t).unwrap_or(u64::MAX))
    }
}

impl<F> Camera for FnCamera<F>
where
    F: FnMut(Duration) -> Result<GreyFrame, CaptureError> + Send,
{
    fn next_frame(&mut self) -> Result<TimedFrame, CaptureError> {
        let t = self.next_time(self.clock.now());
        self.clock.advance_to(t);
        self.last = Some(t);
        let frame = (self.render)(t)?;
        Ok(TimedFrame { t, frame })
    }

    fn describe(&self) -> String {
        format!(
            "simulated camera {} ({:.1} frames/s)",
            self.name,
            1.0 / self.period.as_secs_f64()
        )
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn frames_come_on_the_frame_grid_after_now() {
        let clock = VirtualClock::new();
        let mut cam = FnCamera::new(
            "t",
            clock.clone(),
            Duration::from_millis(10),
            Duration::from_millis(3),
            |_t| Ok(GreyFrame::filled(2, 2, 0)?),
        );
        let a = cam.next_frame().unwrap().t;
        assert_eq!(a, Duration::from_millis(3));
        let b = cam.next_frame().unwrap().t;
        assert_eq!(b, Duration::from_millis(13));
        let mut c2 = clock.clone();
        c2.sleep(Duration::from_millis(25)); // now 38 ms
        assert_eq!(cam.next_frame().unwrap().t, Duration::from_millis(43));
        assert_eq!(clock.now(), Duration::from_millis(43));
    }
}
