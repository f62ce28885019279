//! The host's own rolling-ball physics over a modelled green: what the planner rolls candidate
//! putts through when it does not have the simulator's true green.
//!
//! The ball leaves the face sliding; it skids against μg (μ = 0.25, a typical ball-on-turf
//! sliding friction, A. R. Penner, "The physics of putting", Can. J. Phys. 80 (2002)) with the
//! whole of gravity along the slope pulling it, until it rolls (5/7 of its launch speed on the
//! level); then it slows at the Stimp's rolling resistance v²/(2S) while the slope pulls it with
//! 5/7·g·grade (a rolling sphere, I = 2/5·m·r²). Integrated with the midpoint rule at 5 ms
//! steps. Given the same slope, it stops balls within a few millimetres of the simulator's
//! integrator (`sim::oracle` tests). It drops when its centre enters the hole slowly enough to
//! fall by its own radius before the far rim: v < chord / √(2r/g), 1.64 m/s over the centre of a
//! 108 mm cup (the capture speed A. R. Penner and B. Holmes give for a centred putt is
//! 1.6 m/s). A faster ball rides over the far lip having lost the energy of the fall it could
//! not complete, as the simulator's does.

use super::planner::{Launch, PuttPhysics, Rolled, G_MM_S2};

/// Share of gravity along the slope that accelerates a rolling sphere.
const ROLL_SHARE: f64 = 5.0 / 7.0;
/// Sliding friction of a ball on a green (Penner 2002: 0.2–0.3).
pub const SKID_MU: f64 = 0.25;
/// Ball radius, mm (a 42.67 mm ball).
pub const BALL_RADIUS_MM: f64 = 21.335;
/// Integration step, s.
const DT_S: f64 = 0.005;
/// Give up after this much ball time, s.
const MAX_S: f64 = 40.0;

/// A slope field on a regular grid, bilinear between nodes, a constant gradient beyond it.
#[derive(Debug, Clone, PartialEq)]
pub struct SlopeGrid {
    /// Lower-left node, mm.
    pub origin_mm: [f64; 2],
    pub spacing_mm: f64,
    pub nx: usize,
    pub ny: usize,
    /// dz/dx, dz/dy per node, row-major (x fastest).
    pub gradient: Vec<[f64; 2]>,
    /// The gradient off the grid.
    pub outside: [f64; 2],
}

impl SlopeGrid {
    #[inline]
    pub fn at(&self, p: [f64; 2]) -> [f64; 2] {
        let fx = (p[0] - self.origin_mm[0]) / self.spacing_mm;
        let fy = (p[1] - self.origin_mm[1]) / self.spacing_mm;
        if !(fx >= 0.0 && fy >= 0.0) {
            return self.outside;
        }
        let (i, j) = (fx as usize, fy as usize);
        if i + 1 >= self.nx || j + 1 >= self.ny {
            return self.outside;
        }
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let g = |i: usize, j: usize| self.gradient[j * self.nx + i];
        let (a, b, c, d) = (g(i, j), g(i + 1, j), g(i, j + 1), g(i + 1, j + 1));
        std::array::from_fn(|k| {
            let top = a[k] + (b[k] - a[k]) * tx;
            let bot = c[k] + (d[k] - c[k]) * tx;
            top + (bot - top) * ty
        })
    }
}

/// The host's ball physics on a slope field with a rolling resistance.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelPhysics {
    pub slope: SlopeGrid,
    /// Rolling resistance, mm/s².
    pub rolling_mm_s2: f64,
    /// Cup radius, mm.
    pub cup_radius_mm: f64,
}

impl ModelPhysics {
    /// A plane of constant gradient (dz/dx, dz/dy).
    pub fn plane(gradient: [f64; 2], rolling_mm_s2: f64) -> Self {
        ModelPhysics {
            slope: SlopeGrid {
                origin_mm: [0.0; 2],
                spacing_mm: 1.0,
                nx: 0,
                ny: 0,
                gradient: Vec::new(),
                outside: gradient,
            },
            rolling_mm_s2,
            cup_radius_mm: protocol::golf::CUP_RADIUS_MM,
        }
    }

    /// Roll one launch.
    pub fn roll(&self, from: [f64; 2], cup: [f64; 2], l: Launch) -> Rolled {
        let (s, c) = l.direction_rad.sin_cos();
        let v0 = l.speed_mm_s.max(0.0);
        let (p, v, closest) = self.skid(from, [c * v0, s * v0], cup);
        self.roll_on(p, v, cup, closest)
    }

    /// The skid from `from` at launch velocity `v` (no spin): the sliding ball feels the whole
    /// of gravity along the slope and the sliding friction μg against its slip (the velocity
    /// of its contact point), which also spins it up at 5/2·μg, so the slip falls at about
    /// 7/2·μg; when it is gone the ball rolls at (5·v + 2·u)/7, the speed that keeps its
    /// angular momentum about the contact point (Penner 2002). On a level green that is 5/7
    /// of the launch speed after 12/49·v₀²/(μg) of travel; on a slope the skid's fifth of a
    /// second already bends the line (a fifth of the whole break of a 1.3 m roll on a 1.5 %
    /// side slope). The position, velocity and closest approach to `cup` when the roll begins.
    fn skid(&self, from: [f64; 2], v: [f64; 2], cup: [f64; 2]) -> ([f64; 2], [f64; 2], f64) {
        let mu_g = SKID_MU * G_MM_S2;
        let (mut p, mut v, mut u) = (from, v, [0.0; 2]);
        let mut closest = (p[0] - cup[0]).hypot(p[1] - cup[1]);
        // Rates of velocity and spin at (p, v, u); `None` once the slip is gone.
        let rates = |p: [f64; 2], v: [f64; 2], u: [f64; 2]| {
            let slip = [v[0] - u[0], v[1] - u[1]];
            let n = slip[0].hypot(slip[1]);
            if n <= 0.0 {
                return None;
            }
            let d = [slip[0] / n, slip[1] / n];
            let g = self.slope.at(p);
            Some((
                [-G_MM_S2 * g[0] - mu_g * d[0], -G_MM_S2 * g[1] - mu_g * d[1]],
                [2.5 * mu_g * d[0], 2.5 * mu_g * d[1]],
            ))
        };
        let mut t = 0.0;
        while t < MAX_S {
            let slip = (v[0] - u[0]).hypot(v[1] - u[1]);
            // The slip is gone within this step: the rest of it is a fraction of a step.
            let dt = (slip / (3.5 * mu_g)).min(DT_S);
            let Some((a0, w0)) = rates(p, v, u) else {
                break;
            };
            let h = 0.5 * dt;
            let (mp, mv, mu) = (
                [p[0] + v[0] * h, p[1] + v[1] * h],
                [v[0] + a0[0] * h, v[1] + a0[1] * h],
                [u[0] + w0[0] * h, u[1] + w0[1] * h],
            );
            let (am, wm) = rates(mp, mv, mu).unwrap_or((a0, w0));
            let np = [p[0] + mv[0] * dt, p[1] + mv[1] * dt];
            closest = closest.min(seg_dist(p, np, cup));
            p = np;
            v = [v[0] + am[0] * dt, v[1] + am[1] * dt];
            u = [u[0] + wm[0] * dt, u[1] + wm[1] * dt];
            t += dt;
            if dt < DT_S {
                break;
            }
        }
        let rolling = [
            (5.0 * v[0] + 2.0 * u[0]) / 7.0,
            (5.0 * v[1] + 2.0 * u[1]) / 7.0,
        ];
        (p, rolling, closest)
    }

    /// Roll a ball already rolling at `p` with velocity `v` (mm/s) on, to rest or the cup.
    pub fn roll_rolling(&self, p: [f64; 2], v: [f64; 2], cup: [f64; 2]) -> Rolled {
        self.roll_on(p, v, cup, (p[0] - cup[0]).hypot(p[1] - cup[1]))
    }

    fn roll_on(&self, mut p: [f64; 2], mut v: [f64; 2], cup: [f64; 2], mut closest: f64) -> Rolled {
        let r = self.cup_radius_mm;
        let accel = |p: [f64; 2], v: [f64; 2]| {
            let g = self.slope.at(p);
            let sp = v[0].hypot(v[1]).max(1e-9);
            [
                -self.rolling_mm_s2 * v[0] / sp - ROLL_SHARE * G_MM_S2 * g[0],
                -self.rolling_mm_s2 * v[1] / sp - ROLL_SHARE * G_MM_S2 * g[1],
            ]
        };
        let mut t = 0.0;
        // Whether the ball is over the hole (it lips out once per crossing).
        let mut over = false;
        while t < MAX_S {
            let sp = v[0].hypot(v[1]);
            // Stops within this step: coast to rest along the current direction.
            let a0 = accel(p, v);
            let along = -(a0[0] * v[0] + a0[1] * v[1]) / sp.max(1e-9);
            let dt = if along > 0.0 && sp / along < DT_S {
                sp / along
            } else {
                DT_S
            };
            let mid_p = [p[0] + v[0] * dt * 0.5, p[1] + v[1] * dt * 0.5];
            let mid_v = [v[0] + a0[0] * dt * 0.5, v[1] + a0[1] * dt * 0.5];
            let am = accel(mid_p, mid_v);
            let np = [p[0] + mid_v[0] * dt, p[1] + mid_v[1] * dt];
            let nv = [v[0] + am[0] * dt, v[1] + am[1] * dt];
            let b = seg_dist(p, np, cup);
            closest = closest.min(b);
            let mut nv = nv;
            if b < r && !over {
                // Its centre is over the hole: the line's offset from the centre sets the chord
                // and the capture speed, decided once, as the ball enters (as the simulator's
                // cup decides it, firmware-sim `world::cup`, after Holmes 1991).
                let d = [cup[0] - p[0], cup[1] - p[1]];
                let offset = (v[0] * d[1] - v[1] * d[0]) / sp.max(1e-9);
                let vc = crate::tracking::filter::capture_speed_mm_s(offset, r);
                if sp < vc {
                    return Rolled {
                        rest_mm: cup,
                        closest_mm: closest.min(offset.abs()),
                        holed: true,
                    };
                }
                // Too fast to drop: it rides over the far lip with the energy of the fall it
                // could not complete taken off (v_out² = v² − v_c²), turned away from the
                // centre by up to the lip normal's angle asin(b/R), the more the nearer it
                // came to dropping.
                let phi = (offset / r).clamp(-1.0, 1.0).asin();
                let (sn, cs) = (-phi * (vc / sp)).sin_cos();
                let nsp = nv[0].hypot(nv[1]).max(1e-9);
                let k = (nsp * nsp - vc * vc).max(0.0).sqrt() / nsp;
                nv = [k * (nv[0] * cs - nv[1] * sn), k * (nv[0] * sn + nv[1] * cs)];
            }
            over = b < r;
            p = np;
            t += dt;
            if dt < DT_S || nv[0] * v[0] + nv[1] * v[1] <= 0.0 {
                break;
            }
            v = nv;
        }
        Rolled {
            rest_mm: p,
            closest_mm: closest,
            holed: false,
        }
    }
}

impl PuttPhysics for ModelPhysics {
    fn roll_batch(&self, from: [f64; 2], cup: [f64; 2], launches: &[Launch], out: &mut [Rolled]) {
        for (l, o) in launches.iter().zip(out.iter_mut()) {
            *o = self.roll(from, cup, *l);
        }
    }
}

/// Distance from `c` to the segment `a`–`b`.
pub(crate) fn seg_dist(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ac = [c[0] - a[0], c[1] - a[1]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if l2 > 0.0 {
        ((ac[0] * ab[0] + ac[1] * ab[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (ac[0] - ab[0] * t).hypot(ac[1] - ab[1] * t)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::strategy::planner::{flat_speed_for, rolling_resistance_mm_s2};

    #[test]
    fn flat_speed_stops_the_ball_at_the_distance_and_a_slope_curves_it() {
        let a = rolling_resistance_mm_s2(10.0);
        let flat = ModelPhysics::plane([0.0, 0.0], a);
        let v = flat_speed_for(3_000.0, a, SKID_MU * G_MM_S2);
        let r = flat.roll(
            [0.0, 0.0],
            [1e6, 0.0],
            Launch {
                speed_mm_s: v,
                direction_rad: std::f64::consts::FRAC_PI_2,
            },
        );
        assert!((r.rest_mm[1] - 3_000.0).abs() < 15.0, "{r:?}");
        assert!(r.rest_mm[0].abs() < 1e-6);
        // Falling towards +X: the ball ends to the right.
        let side = ModelPhysics::plane([-0.01, 0.0], a);
        let r = side.roll(
            [0.0, 0.0],
            [1e6, 0.0],
            Launch {
                speed_mm_s: v,
                direction_rad: std::f64::consts::FRAC_PI_2,
            },
        );
        assert!(r.rest_mm[0] > 100.0, "{r:?}");
        // Dead centre at a gentle pace drops; a rocket does not.
        let hole = |speed: f64| {
            flat.roll(
                [0.0, 0.0],
                [0.0, 2_000.0],
                Launch {
                    speed_mm_s: speed,
                    direction_rad: std::f64::consts::FRAC_PI_2,
                },
            )
        };
        assert!(hole(flat_speed_for(2_300.0, a, SKID_MU * G_MM_S2)).holed);
        assert!(!hole(6_000.0).holed);
    }

    /// A ball straight over the centre too fast to drop loses the energy of the fall it could
    /// not complete, v_out² = v² − v_c², and stops that much shorter than with no cup there; a
    /// ball over the edge of the hole is turned away from the centre.
    #[test]
    fn a_ball_too_fast_over_the_hole_rides_the_lip_slower() {
        let a = rolling_resistance_mm_s2(10.0);
        let flat = ModelPhysics::plane([0.0, 0.0], a);
        let r = flat.cup_radius_mm;
        let cup = [0.0, 1_000.0];
        let v0 = 2_800.0;
        let rolled = flat.roll_rolling([0.0, 0.0], [0.0, v0], cup);
        assert!(!rolled.holed, "{rolled:?}");
        let entry = cup[1] - r;
        let v_entry2 = v0 * v0 - 2.0 * a * entry;
        let vc = 2.0 * r * (G_MM_S2 / (2.0 * BALL_RADIUS_MM)).sqrt();
        assert!(
            v_entry2 > vc * vc,
            "the ball reaches the hole faster than it could drop"
        );
        let expect = entry + (v_entry2 - vc * vc) / (2.0 * a);
        assert!(
            (rolled.rest_mm[1] - expect).abs() < 15.0,
            "{rolled:?} against {expect:.0}"
        );
        assert!(rolled.rest_mm[0].abs() < 1e-6);
        let no_cup = flat.roll_rolling([0.0, 0.0], [0.0, v0], [f64::INFINITY; 2]);
        assert!(
            (no_cup.rest_mm[1] - v0 * v0 / (2.0 * a)).abs() < 15.0,
            "{no_cup:?}"
        );
        assert!(no_cup.rest_mm[1] - rolled.rest_mm[1] > 400.0);
        // Its line 30 mm left of the centre (the cup to its right): turned further left.
        let edge = flat.roll_rolling([-30.0, 0.0], [0.0, v0], cup);
        assert!(!edge.holed && edge.rest_mm[0] < -40.0, "{edge:?}");
    }
}
