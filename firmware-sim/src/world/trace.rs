//! A putt rolled ahead by the fast integrator, read back at any time.
//!
//! When a ball is launched the world rolls the whole putt at once with
//! [`PuttRoller::trace`](super::roll::PuttRoller::trace) and keeps its knots: the state after
//! every Runge–Kutta step (up to 80 reference steps apart) and after every reference step (near
//! the rim, at the end of the skid, at the stop). [`BallTrace::state_at`] gives the ball on any
//! reference step in between: the position by cubic Hermite interpolation between the two knots
//! around it (both ends' positions and velocities; the error is fourth order in the knot
//! spacing, micrometres for the roll's steps), the velocity as that cubic's derivative, the spin
//! linearly, the phase of the knot before (phases change only on knots).

use super::ball::{BallEvent, BallPhase, BallState};
use super::green::Green;
use super::roll::Knot;

/// The knots of one putt from its launch. Reused from putt to putt (no allocation once warm).
#[derive(Debug, Clone, Default)]
pub struct BallTrace {
    knots: Vec<Knot>,
    /// Index of the knot at or before the step last asked for (reads go forward in time).
    cursor: usize,
    /// Index of the first knot whose event has not been reported yet.
    next_event: usize,
}

impl BallTrace {
    /// Start a trace from the launched `ball` (step 0).
    pub fn restart(&mut self, ball: BallState) {
        self.knots.clear();
        self.knots.push(Knot {
            step: 0,
            ball,
            event: BallEvent::None,
        });
        self.cursor = 0;
        self.next_event = 1;
    }

    /// Append the state after one more step.
    pub fn push(&mut self, knot: &Knot) {
        self.knots.push(*knot);
    }

    /// The last step the trace covers.
    pub fn end_step(&self) -> u64 {
        self.knots.last().map_or(0, |k| k.step)
    }

    /// The state at the end of the trace.
    pub fn last(&self) -> Option<&Knot> {
        self.knots.last()
    }

    /// The next knot with an event at or before `step` that has not been taken yet.
    pub fn take_event_until(&mut self, step: u64) -> Option<Knot> {
        while let Some(k) = self.knots.get(self.next_event) {
            if k.step > step {
                return None;
            }
            self.next_event += 1;
            if k.event != BallEvent::None && k.event != BallEvent::StartedRolling {
                return Some(*k);
            }
        }
        None
    }

    /// The step of the next knot with an event that has not been taken yet. The knots without
    /// one that it passes are skipped for good (as [`Self::take_event_until`] would skip them),
    /// so reading a trace forward costs one pass over its knots, however often this is asked.
    pub fn next_event_step(&mut self) -> Option<u64> {
        while let Some(k) = self.knots.get(self.next_event) {
            if k.event != BallEvent::None && k.event != BallEvent::StartedRolling {
                return Some(k.step);
            }
            self.next_event += 1;
        }
        None
    }

    /// The ball on reference step `step` (at most [`BallTrace::end_step`]), `dt_s` the
    /// reference step, its centre `radius_mm` above the green.
    pub fn state_at(&mut self, step: u64, dt_s: f64, green: &Green, radius_mm: f64) -> BallState {
        if self.knots.is_empty() {
            return BallState::resting_at(green, radius_mm, [0.0; 2]);
        }
        if self.knots[self.cursor].step > step {
            self.cursor = 0;
        }
        while self.cursor + 1 < self.knots.len() && self.knots[self.cursor + 1].step <= step {
            self.cursor += 1;
        }
        let a = self.knots[self.cursor];
        let mut ball = match self.knots.get(self.cursor + 1) {
            Some(b) if a.step < step => {
                let n = (b.step - a.step) as f64;
                let s = (step - a.step) as f64 / n;
                let h = n * dt_s;
                hermite(&a.ball, &b.ball, s, h)
            }
            _ => a.ball,
        };
        if !ball.in_cup() {
            ball.z_mm = green.height(ball.pos_mm[0], ball.pos_mm[1]) + radius_mm;
        }
        ball
    }
}

/// The ball a fraction `s` of the way from `a` to `b`, `h` seconds apart.
fn hermite(a: &BallState, b: &BallState, s: f64, h: f64) -> BallState {
    let (s2, s3) = (s * s, s * s * s);
    let (h00, h10, h01, h11) = (
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    );
    // Derivatives of the basis over s.
    let (d00, d10, d01, d11) = (
        6.0 * s2 - 6.0 * s,
        3.0 * s2 - 4.0 * s + 1.0,
        -6.0 * s2 + 6.0 * s,
        3.0 * s2 - 2.0 * s,
    );
    let mut out = *a;
    for k in 0..2 {
        let (p0, p1) = (a.pos_mm[k], b.pos_mm[k]);
        let (m0, m1) = (a.vel_mm_s[k] * h, b.vel_mm_s[k] * h);
        out.pos_mm[k] = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
        out.vel_mm_s[k] = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / h;
        out.spin_mm_s[k] = a.spin_mm_s[k] + (b.spin_mm_s[k] - a.spin_mm_s[k]) * s;
    }
    if a.phase == BallPhase::Rolling {
        out.spin_mm_s = out.vel_mm_s;
    }
    out
}
