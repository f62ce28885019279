//! The ball on the green: skid, then roll, then stop — or drop.
//!
//! A putted ball leaves the face sliding without spin. Sliding friction μ·g slows it and spins it
//! up (for a solid sphere, I = 2/5·m·r², the contact-point speed ω·r grows at 5/2·μ·g) until the
//! slip vanishes at 5/7 of the launch speed; from then on it rolls. A rolling ball slows by the
//! green's rolling resistance (a = v²/2S from the Stimpmeter reading) and is pulled downhill by
//! 5/7·g·sinθ (the rolling sphere's share of gravity). It stops when friction can cancel its
//! speed within a step — and stays stopped only if the slope cannot overcome rolling resistance
//! (5/7·g·sinθ ≤ a); otherwise it starts to roll down again.
//!
//! The integrator uses a small fixed step and is energy-consistent: after each step the speed is
//! set so that kinetic + potential energy equals the previous total minus the work done by
//! friction over the step. Mechanical energy therefore never increases, and the speed cannot drift
//! on long putts over hills.

use super::cup::{resolve_entry, CupConfig, CupEntry};
use super::green::{Green, G_MM_S2};

/// The ball and its contact with the green.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallConfig {
    /// 42.67 mm diameter (the rules' minimum).
    pub radius_mm: f64,
    /// 45.93 g (the rules' maximum).
    pub mass_kg: f64,
    /// Coefficient of sliding friction between ball and grass during the skid.
    pub skid_friction: f64,
    /// Integration step, seconds.
    pub dt_s: f64,
}

impl Default for BallConfig {
    fn default() -> Self {
        BallConfig {
            radius_mm: 42.67 / 2.0,
            mass_kg: 0.045_93,
            skid_friction: 0.25,
            dt_s: 0.000_5,
        }
    }
}

/// Where the ball is in its life.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BallPhase {
    /// At rest on the green (at address, or where it stopped).
    Resting,
    /// Sliding: the contact point moves over the grass.
    Skidding,
    /// Rolling without slip.
    Rolling,
    /// Captured: falling into the cup, `t_s` seconds since it went over the rim.
    Dropping { t_s: f64 },
    /// At the bottom of the cup.
    InCup,
}

/// The ball's state in the world frame. `spin_mm_s` is the velocity of the ball's surface at the
/// contact point relative to its centre, sign-flipped (ω × r expressed as the speed it would roll
/// at): equal to `vel_mm_s` when rolling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallState {
    pub pos_mm: [f64; 2],
    /// Height of the ball's centre, mm.
    pub z_mm: f64,
    pub vel_mm_s: [f64; 2],
    pub spin_mm_s: [f64; 2],
    pub phase: BallPhase,
}

/// Something that happened during a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BallEvent {
    None,
    StartedRolling,
    Stopped,
    Dropped,
    LippedOut,
    CameToRestInCup,
}

/// The cup as the ball sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hole {
    pub centre_mm: [f64; 2],
    pub config: CupConfig,
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

impl BallState {
    /// A ball at rest at (x, y) on the green.
    pub fn resting_at(green: &Green, radius_mm: f64, pos_mm: [f64; 2]) -> Self {
        BallState {
            pos_mm,
            z_mm: green.height(pos_mm[0], pos_mm[1]) + radius_mm,
            vel_mm_s: [0.0; 2],
            spin_mm_s: [0.0; 2],
            phase: BallPhase::Resting,
        }
    }

    /// Start a putt: sliding at `vel_mm_s` with no spin.
    pub fn launch(&mut self, vel_mm_s: [f64; 2]) {
        self.vel_mm_s = vel_mm_s;
        self.spin_mm_s = [0.0; 2];
        self.phase = if norm(vel_mm_s) > 0.0 {
            BallPhase::Skidding
        } else {
            BallPhase::Resting
        };
    }

    /// Set the ball rolling without slip at `vel_mm_s` (tests of the roll and the cup).
    pub fn launch_rolling(&mut self, vel_mm_s: [f64; 2]) {
        self.vel_mm_s = vel_mm_s;
        self.spin_mm_s = vel_mm_s;
        self.phase = if norm(vel_mm_s) > 0.0 {
            BallPhase::Rolling
        } else {
            BallPhase::Resting
        };
    }

    pub fn is_moving(&self) -> bool {
        matches!(
            self.phase,
            BallPhase::Skidding | BallPhase::Rolling | BallPhase::Dropping { .. }
        )
    }

    pub fn in_cup(&self) -> bool {
        matches!(self.phase, BallPhase::Dropping { .. } | BallPhase::InCup)
    }

    /// Speed over the green, mm/s.
    pub fn speed_mm_s(&self) -> f64 {
        norm(self.vel_mm_s)
    }

    /// Mechanical energy per unit mass (mm²/s²): translational + rotational kinetic energy plus
    /// g·h of the centre above the surface datum.
    pub fn energy_per_kg(&self, green: &Green) -> f64 {
        let h = green.height(self.pos_mm[0], self.pos_mm[1]);
        Self::energy(self.vel_mm_s, self.spin_mm_s, h)
    }

    fn energy(v: [f64; 2], u: [f64; 2], h: f64) -> f64 {
        0.5 * (v[0] * v[0] + v[1] * v[1]) + 0.2 * (u[0] * u[0] + u[1] * u[1]) + G_MM_S2 * h
    }

    /// Advance by one step of `dt` seconds.
    pub fn step(
        &mut self,
        green: &Green,
        hole: Option<&Hole>,
        cfg: &BallConfig,
        dt: f64,
    ) -> BallEvent {
        match self.phase {
            BallPhase::Resting | BallPhase::InCup => BallEvent::None,
            BallPhase::Dropping { t_s } => self.step_drop(green, hole, cfg, t_s, dt),
            BallPhase::Skidding | BallPhase::Rolling => {
                let before = self.pos_mm;
                let mut event = if self.phase == BallPhase::Skidding {
                    self.step_skid(green, cfg, dt)
                } else {
                    self.step_roll(green, dt)
                };
                if let Some(h) = hole {
                    if let Some(e) = self.check_hole(green, h, cfg, before) {
                        event = e;
                    }
                }
                if !self.in_cup() {
                    self.z_mm = green.height(self.pos_mm[0], self.pos_mm[1]) + cfg.radius_mm;
                }
                event
            }
        }
    }

    fn step_skid(&mut self, green: &Green, cfg: &BallConfig, dt: f64) -> BallEvent {
        let [x, y] = self.pos_mm;
        let (h0, g0) = green.surface(x, y);
        let v = self.vel_mm_s;
        let u = self.spin_mm_s;
        let slip = [v[0] - u[0], v[1] - u[1]];
        let s = norm(slip);
        let mu_g = cfg.skid_friction * G_MM_S2;
        // Slip shrinks at 7/2·μ·g; if it would vanish within this step, the ball rolls from here
        // on at the speed conserving angular momentum about the contact point: (5v + 2u)/7.
        if s <= 3.5 * mu_g * dt {
            let r = [
                (5.0 * v[0] + 2.0 * u[0]) / 7.0,
                (5.0 * v[1] + 2.0 * u[1]) / 7.0,
            ];
            self.vel_mm_s = r;
            self.spin_mm_s = r;
            self.phase = BallPhase::Rolling;
            return BallEvent::StartedRolling;
        }
        let sh = [slip[0] / s, slip[1] / s];
        let n = (1.0 + g0[0] * g0[0] + g0[1] * g0[1]).sqrt();
        let a = [
            -G_MM_S2 * g0[0] / n - mu_g * sh[0],
            -G_MM_S2 * g0[1] / n - mu_g * sh[1],
        ];
        let mut v1 = [v[0] + a[0] * dt, v[1] + a[1] * dt];
        let mut u1 = [
            u[0] + 2.5 * mu_g * sh[0] * dt,
            u[1] + 2.5 * mu_g * sh[1] * dt,
        ];
        let p1 = [x + 0.5 * (v[0] + v1[0]) * dt, y + 0.5 * (v[1] + v1[1]) * dt];
        let h1 = green.height(p1[0], p1[1]);
        // Energy balance: sliding friction dissipates μ·g·|slip| per unit mass and time.
        let e_target = Self::energy(v, u, h0) - mu_g * s * dt;
        let k_target = e_target - G_MM_S2 * h1;
        let k_now = Self::energy(v1, u1, 0.0);
        if k_target <= 0.0 || k_now <= 0.0 {
            self.pos_mm = p1;
            self.vel_mm_s = [0.0; 2];
            self.spin_mm_s = [0.0; 2];
            self.phase = BallPhase::Rolling;
            return BallEvent::StartedRolling;
        }
        let f = (k_target / k_now).sqrt().min(1.0);
        for k in 0..2 {
            v1[k] *= f;
            u1[k] *= f;
        }
        self.pos_mm = p1;
        self.vel_mm_s = v1;
        self.spin_mm_s = u1;
        BallEvent::None
    }

    fn step_roll(&mut self, green: &Green, dt: f64) -> BallEvent {
        let [x, y] = self.pos_mm;
        let (h0, g0) = green.surface(x, y);
        let a_r = green.rolling_resistance_mm_s2();
        let n = (1.0 + g0[0] * g0[0] + g0[1] * g0[1]).sqrt();
        // The rolling sphere's share of gravity along the slope: 5/7·g·sinθ downhill.
        let a_s = [
            -5.0 / 7.0 * G_MM_S2 * g0[0] / n,
            -5.0 / 7.0 * G_MM_S2 * g0[1] / n,
        ];
        let a_s_mag = norm(a_s);
        let v = self.vel_mm_s;
        let mut v1 = [v[0] + a_s[0] * dt, v[1] + a_s[1] * dt];
        let sp1 = norm(v1);
        let dv = a_r * dt;
        if sp1 <= dv {
            if a_s_mag <= a_r {
                self.vel_mm_s = [0.0; 2];
                self.spin_mm_s = [0.0; 2];
                self.phase = BallPhase::Resting;
                return BallEvent::Stopped;
            }
            // Too steep to hold: it sets off downhill with what the slope beats friction by.
            let k = (a_s_mag - a_r) * dt / a_s_mag;
            v1 = [a_s[0] * k, a_s[1] * k];
        } else {
            let k = 1.0 - dv / sp1;
            v1 = [v1[0] * k, v1[1] * k];
        }
        let p1 = [x + 0.5 * (v[0] + v1[0]) * dt, y + 0.5 * (v[1] + v1[1]) * dt];
        let h1 = green.height(p1[0], p1[1]);
        let ds = (p1[0] - x).hypot(p1[1] - y);
        // Energy balance: rolling resistance does 7/5·a·ds of work per unit mass (it slows the
        // translational speed at a, and the spin with it).
        let e0 = 0.7 * (v[0] * v[0] + v[1] * v[1]) + G_MM_S2 * h0;
        let k_target = e0 - 1.4 * a_r * ds - G_MM_S2 * h1;
        let sp = norm(v1);
        self.pos_mm = p1;
        if k_target <= 0.0 || sp == 0.0 {
            // Climbed as far as its energy allows: momentarily at rest.
            self.vel_mm_s = [0.0; 2];
        } else {
            let target = (k_target / 0.7).sqrt().min(sp);
            self.vel_mm_s = [v1[0] / sp * target, v1[1] / sp * target];
        }
        self.spin_mm_s = self.vel_mm_s;
        if self.vel_mm_s == [0.0; 2] && a_s_mag <= a_r {
            self.phase = BallPhase::Resting;
            return BallEvent::Stopped;
        }
        BallEvent::None
    }

    /// If this step carried the centre over the rim, decide capture or lip-out.
    fn check_hole(
        &mut self,
        green: &Green,
        hole: &Hole,
        cfg: &BallConfig,
        before: [f64; 2],
    ) -> Option<BallEvent> {
        let c = hole.centre_mm;
        let r = hole.config.radius_mm;
        let d0 = (before[0] - c[0]).hypot(before[1] - c[1]);
        let d1 = (self.pos_mm[0] - c[0]).hypot(self.pos_mm[1] - c[1]);
        if d0 < r || d1 >= r {
            return None;
        }
        // Entry point on the rim along the step's segment.
        let seg = [self.pos_mm[0] - before[0], self.pos_mm[1] - before[1]];
        let f = [before[0] - c[0], before[1] - c[1]];
        let qa = seg[0] * seg[0] + seg[1] * seg[1];
        let qb = 2.0 * (f[0] * seg[0] + f[1] * seg[1]);
        let qc = f[0] * f[0] + f[1] * f[1] - r * r;
        let disc = (qb * qb - 4.0 * qa * qc).max(0.0);
        let t = if qa > 0.0 {
            ((-qb - disc.sqrt()) / (2.0 * qa)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let entry = [before[0] + seg[0] * t, before[1] + seg[1] * t];
        let vel = if norm(self.vel_mm_s) > 0.0 {
            self.vel_mm_s
        } else {
            seg
        };
        match resolve_entry(c, &hole.config, cfg.radius_mm, entry, self.vel_mm_s) {
            CupEntry::Captured => {
                self.pos_mm = entry;
                self.vel_mm_s = if norm(self.vel_mm_s) > 0.0 {
                    vel
                } else {
                    [0.0; 2]
                };
                self.phase = BallPhase::Dropping { t_s: 0.0 };
                Some(BallEvent::Dropped)
            }
            CupEntry::LipOut {
                exit_mm,
                velocity_mm_s,
            } => {
                // Nudge just past the rim so the exit is not read as a new entry.
                let sp = norm(velocity_mm_s).max(1e-9);
                self.pos_mm = [
                    exit_mm[0] + velocity_mm_s[0] / sp * 1e-3,
                    exit_mm[1] + velocity_mm_s[1] / sp * 1e-3,
                ];
                self.vel_mm_s = velocity_mm_s;
                self.spin_mm_s = velocity_mm_s;
                self.phase = BallPhase::Rolling;
                let _ = green;
                Some(BallEvent::LippedOut)
            }
        }
    }

    /// Free fall inside the cup: carries on across the hole until it meets the wall, falls to
    /// the bottom, stays there.
    fn step_drop(
        &mut self,
        green: &Green,
        hole: Option<&Hole>,
        cfg: &BallConfig,
        t_s: f64,
        dt: f64,
    ) -> BallEvent {
        let Some(hole) = hole else {
            self.phase = BallPhase::InCup;
            return BallEvent::CameToRestInCup;
        };
        let c = hole.centre_mm;
        let rim_z = green.height(c[0], c[1]);
        let t = t_s + dt;
        let mut p = [
            self.pos_mm[0] + self.vel_mm_s[0] * dt,
            self.pos_mm[1] + self.vel_mm_s[1] * dt,
        ];
        let inner = (hole.config.radius_mm - cfg.radius_mm).max(0.0);
        let off = [p[0] - c[0], p[1] - c[1]];
        let d = norm(off);
        if d > inner {
            p = [c[0] + off[0] / d * inner, c[1] + off[1] / d * inner];
            self.vel_mm_s = [0.0; 2];
        }
        self.pos_mm = p;
        self.spin_mm_s = self.vel_mm_s;
        let top = rim_z + cfg.radius_mm;
        let bottom = rim_z - hole.config.depth_mm + cfg.radius_mm;
        let z = top - 0.5 * G_MM_S2 * t * t;
        if z <= bottom {
            self.z_mm = bottom;
            self.vel_mm_s = [0.0; 2];
            self.spin_mm_s = [0.0; 2];
            self.phase = BallPhase::InCup;
            return BallEvent::CameToRestInCup;
        }
        self.z_mm = z;
        self.phase = BallPhase::Dropping { t_s: t };
        BallEvent::None
    }
}
