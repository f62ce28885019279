//! The putter: from the wrist's step timing to the ball's launch.
//!
//! The club pitches with the differential wrist: pitch = (LW + RW)/2 steps, roll = (LW − RW)/2.
//! The world timestamps every wrist step; when the pitch passes back through the address pitch
//! on the downswing, the face meets the ball. The wrist's angular speed at that instant is
//! measured from the last few step times — whatever timing the firmware really produced — and
//! turned into a club-head speed by the transfer curve below.
//!
//! Transfer curve. The seed's robot holds a cut-down putter between the two fingers of its
//! gripper. Such a club does not follow a fast stepper wrist rigidly: the shaft flexes and the
//! grip slips under the downswing's torque, more the faster the wrist turns, and below a
//! threshold the face only nudges the ball. The curve
//!
//! ```text
//!   v_head = v_ref · ((ω² − ω0²)₊ / ω_ref²)^κ          (ω: wrist pitch speed at impact, rad/s)
//! ```
//!
//! has that shape, and its four constants are fitted (test `speed_252_equation_lands_within_5pct`
//! in `tests/world_putting.rs`) so that, with the firmware's trapezoidal step profile, the seed's
//! speed-252 calibration (Pitch = 21.865 + 0.116·D + 0.001·D², D in inches) holds on the flat
//! green. Ball speed is 1.6 × head speed (a putter's smash factor with a 45.9 g ball); each strike
//! adds a small random contact (speed) error and face-angle error.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Putter geometry, transfer curve and strike errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PutterConfig {
    /// Wrist pitch per pitch step, radians (280 steps ≈ 100°).
    pub wrist_rad_per_step: f64,
    /// Transfer curve: head speed at ω = √(ω0² + ω_ref²), mm/s.
    pub v_ref_mm_s: f64,
    /// Transfer curve: wrist speed below which the strike only nudges the ball, rad/s.
    pub omega0_rad_s: f64,
    /// Transfer curve: reference wrist speed, rad/s.
    pub omega_ref_rad_s: f64,
    /// Transfer curve exponent κ.
    pub exponent: f64,
    /// Ball speed / head speed.
    pub smash_factor: f64,
    /// Standard deviation of the relative launch-speed error of a strike (contact quality).
    pub contact_sigma: f64,
    /// Standard deviation of the face angle at impact, radians.
    pub face_sigma_rad: f64,
    /// The putter head's centre is this far right of the forearm's line, mm (2.5 in, seed §7).
    pub offset_mm: f64,
    /// Forward distance from the base centre to the ball at address, mm.
    pub ball_ahead_mm: f64,
    /// Club face rotation per wrist roll step, radians (roll turns the face about the shaft).
    pub roll_rad_per_step: f64,
    /// A ball resting within this distance of the address point across the stroke line (the
    /// face centre's point of impact) is struck when the robot swings; one further off is
    /// missed. 20 mm is a little less than the ball's radius (21.3 mm): the face's centre still
    /// meets the ball's back.
    pub strike_zone_across_mm: f64,
    /// The same along the stroke line. Near the bottom of the swing the face moves level: for
    /// a club of about 0.9 m, 40 mm from the bottom it is 40²/(2·900) ≈ 0.9 mm higher, so it
    /// still meets the ball square.
    pub strike_zone_along_mm: f64,
}

impl Default for PutterConfig {
    fn default() -> Self {
        PutterConfig {
            wrist_rad_per_step: 100f64.to_radians() / 280.0,
            v_ref_mm_s: 2_111.0,
            omega0_rad_s: 8.406,
            omega_ref_rad_s: 17.76,
            exponent: 0.3106,
            smash_factor: 1.6,
            contact_sigma: 0.02,
            face_sigma_rad: PutterConfig::FACE_SIGMA_DEG.to_radians(),
            offset_mm: 2.5 * protocol::golf::MM_PER_IN,
            ball_ahead_mm: 300.0,
            roll_rad_per_step: 100f64.to_radians() / 280.0,
            strike_zone_across_mm: 20.0,
            strike_zone_along_mm: 40.0,
        }
    }
}

impl PutterConfig {
    /// The seed's robot holds a cut-down putter between two gripper fingers; its face turns by
    /// about half a degree (1 σ) at impact, a good amateur golfer's face-angle spread.
    pub const FACE_SIGMA_DEG: f64 = 0.55;

    /// A putter clamped in a rigid fixture: a quarter of a degree of face error.
    pub fn rigid(mut self) -> Self {
        self.face_sigma_rad = 0.25f64.to_radians();
        self
    }

    /// The same putter with perfect strikes (no contact or face error).
    pub fn ideal(mut self) -> Self {
        self.contact_sigma = 0.0;
        self.face_sigma_rad = 0.0;
        self
    }

    /// Club-head speed for a wrist pitch speed at impact, mm/s (the transfer curve).
    pub fn head_speed_mm_s(&self, omega_rad_s: f64) -> f64 {
        let w2 = omega_rad_s * omega_rad_s - self.omega0_rad_s * self.omega0_rad_s;
        if w2 <= 0.0 || self.omega_ref_rad_s <= 0.0 {
            return 0.0;
        }
        self.v_ref_mm_s * (w2 / (self.omega_ref_rad_s * self.omega_ref_rad_s)).powf(self.exponent)
    }
}

/// One strike of the ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strike {
    /// Virtual time of impact, µs.
    pub t_us: u64,
    /// Backswing: how far the pitch went back from address, steps.
    pub backswing_steps: f64,
    /// Wrist pitch speed at impact, steps/s (measured from the step times).
    pub wrist_rate_steps_s: f64,
    pub head_speed_mm_s: f64,
    pub ball_speed_mm_s: f64,
    /// Face angle at impact (roll plus random error), radians, positive = face turned left.
    pub face_angle_rad: f64,
}

/// Tracks the wrist's pitch and step timing and detects the strike.
#[derive(Debug, Clone)]
pub struct WristTracker {
    /// LW + RW, in wrist steps (pitch × 2).
    pitch2: i64,
    /// LW − RW.
    roll2: i64,
    /// pitch2 at address (when the ball was placed), if a ball is waiting.
    address2: Option<i64>,
    /// Highest pitch2 since address.
    peak2: i64,
    /// The last few (time µs, pitch2) at each change of pitch.
    recent: [(u64, i64); 6],
    n_recent: usize,
}

impl Default for WristTracker {
    fn default() -> Self {
        Self::new()
    }
}

impl WristTracker {
    pub fn new() -> Self {
        WristTracker {
            pitch2: 0,
            roll2: 0,
            address2: None,
            peak2: 0,
            recent: [(0, 0); 6],
            n_recent: 0,
        }
    }

    /// Pitch in steps (LW and RW moving together).
    pub fn pitch_steps(&self) -> f64 {
        self.pitch2 as f64 / 2.0
    }

    /// Roll in steps (LW and RW moving oppositely).
    pub fn roll_steps(&self) -> f64 {
        self.roll2 as f64 / 2.0
    }

    /// The ball has been placed in front of the face at the current pitch.
    pub fn set_address(&mut self) {
        self.address2 = Some(self.pitch2);
        self.peak2 = self.pitch2;
    }

    /// Whether a ball waits in front of the face.
    pub fn has_address(&self) -> bool {
        self.address2.is_some()
    }

    /// No ball in front of the face any more.
    pub fn clear_address(&mut self) {
        self.address2 = None;
    }

    /// Record one wrist step: `dl`, `dr` ∈ {-1, 0, 1}. Returns (backswing steps, rate steps/s)
    /// if this step carried the face through the ball.
    pub fn on_step(&mut self, t_us: u64, dl: i64, dr: i64) -> Option<(f64, f64)> {
        let before = self.pitch2;
        self.pitch2 += dl + dr;
        self.roll2 += dl - dr;
        if self.pitch2 != before {
            // Both wrists step on the same instant for a pure pitch move: keep one entry per
            // instant so the rate is measured over distinct step times.
            if self.n_recent > 0 && self.recent[self.n_recent - 1].0 == t_us {
                self.recent[self.n_recent - 1].1 = self.pitch2;
            } else {
                if self.n_recent == self.recent.len() {
                    self.recent.copy_within(1.., 0);
                    self.n_recent -= 1;
                }
                self.recent[self.n_recent] = (t_us, self.pitch2);
                self.n_recent += 1;
            }
        }
        let address = self.address2?;
        self.peak2 = self.peak2.max(self.pitch2);
        // A swing takes the face back at least a whole pitch step. A roll at address steps
        // one wrist motor and then the other, so the pitch rises half a step and comes back:
        // that turns the face, and strikes nothing.
        if before > address && self.pitch2 <= address && self.peak2 - address >= 2 {
            self.address2 = None;
            let back = (self.peak2 - address) as f64 / 2.0;
            return Some((back, self.rate_steps_s()));
        }
        None
    }

    /// Pitch rate over the recorded step instants, steps/s (0 with fewer than two instants).
    fn rate_steps_s(&self) -> f64 {
        if self.n_recent < 2 {
            return 0.0;
        }
        // The entry before the first of the window marks the start of the first interval.
        let (t0, p0) = self.recent[0];
        let (t1, p1) = self.recent[self.n_recent - 1];
        if t1 <= t0 {
            return 0.0;
        }
        ((p0 - p1) as f64 / 2.0).abs() / ((t1 - t0) as f64 * 1e-6)
    }
}

/// Turn a detected strike into a launch, drawing the strike's errors from `rng`.
pub fn strike(
    cfg: &PutterConfig,
    t_us: u64,
    backswing_steps: f64,
    wrist_rate_steps_s: f64,
    roll_steps: f64,
    rng: &mut ChaCha8Rng,
) -> Strike {
    let omega = wrist_rate_steps_s * cfg.wrist_rad_per_step;
    let head = cfg.head_speed_mm_s(omega);
    let contact = sample(rng, cfg.contact_sigma);
    let face = sample(rng, cfg.face_sigma_rad) + roll_steps * cfg.roll_rad_per_step;
    Strike {
        t_us,
        backswing_steps,
        wrist_rate_steps_s,
        head_speed_mm_s: head,
        ball_speed_mm_s: (head * cfg.smash_factor * (1.0 + contact)).max(0.0),
        face_angle_rad: face,
    }
}

/// One normal draw with standard deviation `sigma` (0 without consuming randomness).
pub(crate) fn sample(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    if sigma > 0.0 && sigma.is_finite() {
        match Normal::new(0.0, sigma) {
            Ok(n) => n.sample(rng),
            Err(_) => 0.0,
        }
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A roll at address (each wrist motor in turn, opposite ways) turns the face without
    /// striking; a backswing and swing through the ball then strikes it, with the roll kept.
    #[test]
    fn a_roll_at_address_strikes_nothing_and_a_swing_does() {
        let mut w = WristTracker::new();
        w.set_address();
        let mut t = 0;
        for _ in 0..10 {
            t += 1000;
            assert_eq!(w.on_step(t, 1, 0), None);
            assert_eq!(w.on_step(t, 0, -1), None);
        }
        assert_eq!(w.roll_steps(), 10.0);
        assert_eq!(w.pitch_steps(), 0.0);
        for _ in 0..20 {
            t += 1000;
            assert_eq!(w.on_step(t, 1, 0), None);
            assert_eq!(w.on_step(t, 0, 1), None);
        }
        let mut struck = None;
        for _ in 0..40 {
            t += 100;
            struck = struck.or(w.on_step(t, -1, 0)).or(w.on_step(t, 0, -1));
        }
        let (back, rate) = struck.expect("the swing strikes the ball");
        assert_eq!(back, 20.0);
        assert!(rate > 5000.0, "{rate}");
        assert_eq!(w.roll_steps(), 10.0);
    }
}
