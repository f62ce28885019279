//! The oracle: the putt planner with everything true — the simulator's green (its fast batch
//! physics, `PuttRoller::roll_batch`), the true cup and base pose, the true strike scatter
//! (the putter's face and contact spreads) and the true launch speed of every stroke the putter
//! table can command, measured on the simulated putter. No strategy can do better on average:
//! results are reported against it.

use std::sync::Arc;

use firmware::hal::ArmHardware;
use firmware_sim::world::ball::{BallConfig, Hole};
use firmware_sim::world::batch::Candidate;
use firmware_sim::world::cup::CupConfig;
use firmware_sim::world::green::{Green, GreenConfig, G_MM_S2};
use firmware_sim::world::putter::PutterConfig;
use firmware_sim::world::robot::RobotConfig;
use firmware_sim::world::roll::{PuttResult, PuttRoller};
use firmware_sim::world::{scripted, World, WorldConfig};

use super::projected::SharedWorld;
use crate::session::{PlannedTry, PuttPlanner, PuttSituation, SessionConfig};
use crate::strategy::planner::{
    flat_speed_for, heading_for, plan_from_pose, wrap, GreenPose, Launch, PlannedLaunch,
    PlannerConfig, PuttPhysics, Rolled, Scatter,
};
use crate::strategy::{PutterTable, MM_PER_IN};

/// The simulator's true green behind the planner's physics trait.
#[derive(Debug, Clone)]
pub struct TrueGreen {
    pub green: Arc<Green>,
    pub ball: BallConfig,
    pub cup: CupConfig,
}

impl PuttPhysics for TrueGreen {
    fn roll_batch(&self, from: [f64; 2], cup: [f64; 2], launches: &[Launch], out: &mut [Rolled]) {
        let hole = Hole {
            centre_mm: cup,
            config: self.cup,
        };
        let Ok(roller) = PuttRoller::new(&self.green, Some(hole), self.ball) else {
            out.fill(Rolled::EMPTY);
            return;
        };
        let roller = roller.with_max_s(30.0);
        let cands: Vec<Candidate> = launches
            .iter()
            .map(|l| Candidate {
                speed_mm_s: l.speed_mm_s,
                direction_rad: l.direction_rad,
            })
            .collect();
        let mut res = vec![PuttResult::EMPTY; cands.len()];
        if roller.roll_batch(from, &cands, &mut res).is_err() {
            out.fill(Rolled::EMPTY);
            return;
        }
        for (r, o) in res.iter().zip(out.iter_mut()) {
            *o = Rolled {
                rest_mm: r.rest_mm,
                closest_mm: r.closest_mm,
                holed: r.holed,
            };
        }
    }
}

/// Every stroke a putter table can command and the ball speed it launches: (speed code,
/// pitch steps, launch mm/s), measured with a perfect strike of the simulated putter.
#[derive(Debug, Clone, PartialEq)]
pub struct LaunchTable {
    pub strokes: Vec<(u8, i32, f64)>,
}

impl LaunchTable {
    /// Measure every stroke a session configured by `cfg` can command (its putter table, at
    /// every pitch its stroke limits allow) on `world`'s putter.
    pub fn for_session(world: &WorldConfig, cfg: &SessionConfig) -> Result<Self, String> {
        Self::measure(
            world,
            &cfg.table,
            cfg.stroke.min_pitch_steps,
            cfg.stroke.max_pitch_steps,
        )
    }

    /// Measure the launch of every speed code of `table` at every pitch `min..=max` steps of
    /// `cfg`'s putter, on a flat world.
    pub fn measure(
        world: &WorldConfig,
        table: &PutterTable,
        min: i32,
        max: i32,
    ) -> Result<Self, String> {
        let mut cfg = world.clone();
        cfg.green = GreenConfig::flat();
        cfg.putter = cfg.putter.ideal();
        let mut w = World::new(cfg).map_err(|e| e.to_string())?;
        w.set_drivers_enabled(true);
        let mut strokes = Vec::new();
        for curve in &table.speeds {
            for p in min..=max {
                w.place_ball_at_address();
                scripted::play_step(&mut w, 96, [0, 0, 0, p, p, 0])
                    .map_err(|_| "backswing speed 96 refused".to_string())?;
                w.advance_by(100_000);
                scripted::play_step(&mut w, curve.speed, [0, 0, 0, -2 * p, -2 * p, 0])
                    .map_err(|_| format!("speed code {} refused", curve.speed))?;
                let v = w.putt().map(|t| t.strike.ball_speed_mm_s).unwrap_or(0.0);
                scripted::play_step(&mut w, 96, [0, 0, 0, p, p, 0])
                    .map_err(|_| "recovery refused".to_string())?;
                w.remove_ball();
                if v > 0.0 {
                    strokes.push((curve.speed, p, v));
                }
            }
        }
        if strokes.is_empty() {
            return Err("no stroke of the putter table launches the ball".into());
        }
        Ok(LaunchTable { strokes })
    }

    /// The stroke whose launch is nearest `speed_mm_s`.
    pub fn nearest(&self, speed_mm_s: f64) -> (u8, i32, f64) {
        let mut best = self.strokes[0];
        for s in &self.strokes {
            if (s.2 - speed_mm_s).abs() < (best.2 - speed_mm_s).abs() {
                best = *s;
            }
        }
        best
    }
}

/// What the oracle decided for one try, and everything it assumed: the inputs it read from the
/// world and the launch it planned, before the stroke is chosen from the launch table.
#[derive(Debug, Clone, PartialEq)]
pub struct OracleDecision {
    /// The base's true pose when the try was planned (before its turn).
    pub pose: GreenPose,
    /// The true cup centre, green frame, mm.
    pub cup_mm: [f64; 2],
    /// Where the ball will sit at address after the turn, green frame, mm.
    pub ball_mm: [f64; 2],
    /// The counter-clockwise base turn to the planned line, radians.
    pub turn_rad: f64,
    /// The launch chosen and what the true green does with it.
    pub plan: PlannedLaunch,
    /// The stroke that realises it: speed code, pitch steps and its perfect-strike launch speed.
    pub stroke: (u8, i32, f64),
}

/// The true scatter of a launch that follows a base turn of `turn_rad`: the putter's face
/// angle and contact errors, and the base's rotation error (a proportional error of the turn
/// and a settling error when it stops, both drawn afresh every turn), independent normal
/// errors whose variances add.
pub fn true_scatter(putter: &PutterConfig, robot: &RobotConfig, turn_rad: f64) -> Scatter {
    let turn = robot.rotation_scale_sigma * turn_rad.abs();
    let settle = robot.rotation_settle_sigma_rad;
    Scatter {
        direction_sigma_rad: (putter.face_sigma_rad.powi(2) + settle * settle + turn * turn).sqrt(),
        speed_sigma: putter.contact_sigma,
    }
}

/// The oracle planner for one hole of a simulated world.
#[derive(Debug)]
pub struct OraclePlanner {
    pub world: SharedWorld,
    pub launches: Arc<LaunchTable>,
    pub planner: PlannerConfig,
}

impl OraclePlanner {
    /// Plan the next try from the world as it truly stands.
    pub fn decide(&self) -> Result<OracleDecision, String> {
        let physics = {
            let w = self.world.lock();
            TrueGreen {
                green: w.green_shared(),
                ball: w.config().ball,
                cup: w.config().cup,
            }
        };
        let a = physics.green.rolling_resistance_mm_s2();
        self.decide_on(&physics, a, 1.0)
    }

    /// Plan the next try from the world as it stands, rolling the candidates on `physics`
    /// (whose rolling resistance is `rolling_mm_s2`) instead of the true green, under the true
    /// scatter with its direction spread `direction_scale` times as wide: how the plan fares
    /// on another model of the same green, or with a strike known less well.
    pub fn decide_on(
        &self,
        physics: &dyn PuttPhysics,
        rolling_mm_s2: f64,
        direction_scale: f64,
    ) -> Result<OracleDecision, String> {
        let (pose, cup, putter, robot, ball, address) = {
            let w = self.world.lock();
            let cup = w.cup_world_mm().ok_or("no cup on the green")?;
            let p = w.robot().position_mm();
            let (address, _) = w.robot().address_in_robot(&w.config().putter);
            (
                GreenPose {
                    x_mm: p[0],
                    y_mm: p[1],
                    heading_rad: w.heading_rad(),
                },
                [cup[0], cup[1]],
                w.config().putter,
                w.config().robot,
                w.config().ball,
                address,
            )
        };
        // The turn to the straight line, for the base's rotation error: the line the plan
        // takes is within degrees of it, and the error is a percent of the turn.
        let ball0 = pose.to_green(address);
        let straight = (cup[1] - ball0[1]).atan2(cup[0] - ball0[0]);
        let turn0 = wrap(heading_for(straight) - pose.heading_rad);
        let mut scatter = true_scatter(&putter, &robot, turn0);
        scatter.direction_sigma_rad *= direction_scale;
        let mu_g = ball.skid_friction * G_MM_S2;
        let (plan, turn, ball_at) = plan_from_pose(
            physics,
            pose,
            address,
            cup,
            |d| flat_speed_for(d, rolling_mm_s2, mu_g),
            scatter,
            &self.planner,
        )
        .map_err(|e| e.to_string())?;
        let stroke = self.launches.nearest(plan.launch.speed_mm_s);
        Ok(OracleDecision {
            pose,
            cup_mm: cup,
            ball_mm: ball_at,
            turn_rad: turn,
            plan,
            stroke,
        })
    }
}

impl OracleDecision {
    /// The try to make: the turn and the stroke, with the operator's line.
    pub fn planned_try(&self, cfg: &SessionConfig) -> PlannedTry {
        let (plan, cup) = (&self.plan, self.cup_mm);
        let (speed, pitch, v) = self.stroke;
        let dist = (cup[0] - self.ball_mm[0]).hypot(cup[1] - self.ball_mm[1]);
        PlannedTry {
            turn_rad: self.turn_rad,
            speed,
            pitch_steps: pitch,
            target_in: cfg
                .table
                .curve(speed)
                .and_then(|c| c.distance_in(f64::from(pitch)))
                .unwrap_or(0.0),
            note: format!(
                "oracle: aim {:.1} in {}, launch {:.0} mm/s (stroke {:.0}), P(holed) {:.0} %, dies {:.0} in {}",
                plan.aim_left_rad.abs() * dist / MM_PER_IN,
                if plan.aim_left_rad >= 0.0 { "left" } else { "right" },
                plan.launch.speed_mm_s,
                v,
                plan.p_holed * 100.0,
                (plan.nominal.rest_mm[0] - cup[0]).hypot(plan.nominal.rest_mm[1] - cup[1])
                    / MM_PER_IN,
                if plan.nominal.holed { "(holed)" } else { "from the cup" },
            ),
            planned: None,
            green_ahead: None,
        }
    }
}

impl PuttPlanner for OraclePlanner {
    fn plan(&mut self, _s: &PuttSituation, cfg: &SessionConfig) -> Result<PlannedTry, String> {
        Ok(self.decide()?.planned_try(cfg))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::putt_log::PuttRecord;
    use crate::session::{Policy, PuttReport, Quiet};
    use crate::sim::{GreenPreset, SimConfig, SimHole};
    use firmware_sim::world::robot::RobotConfig;

    #[test]
    fn the_scatter_adds_the_base_rotation_error_to_the_face() {
        let putter = PutterConfig::default();
        let robot = RobotConfig::default();
        let still = true_scatter(&putter, &robot, 0.0);
        let face = putter.face_sigma_rad;
        let settle = robot.rotation_settle_sigma_rad;
        assert!((still.direction_sigma_rad - face.hypot(settle)).abs() < 1e-12);
        let turned = true_scatter(&putter, &robot, -0.2);
        let scale = robot.rotation_scale_sigma * 0.2;
        assert!(
            (turned.direction_sigma_rad - (face * face + settle * settle + scale * scale).sqrt())
                .abs()
                < 1e-12
        );
        assert_eq!(turned.speed_sigma, putter.contact_sigma);
        let exact = true_scatter(&putter.ideal(), &robot.ideal(), 0.3);
        assert_eq!(exact.direction_sigma_rad, 0.0);
    }

    /// Records each decision and, after the putt, the world's truth.
    struct Recorder {
        inner: OraclePlanner,
        seen: Vec<(OracleDecision, firmware_sim::world::PuttTruth)>,
        last: Option<OracleDecision>,
    }

    impl PuttPlanner for Recorder {
        fn plan(&mut self, _s: &PuttSituation, cfg: &SessionConfig) -> Result<PlannedTry, String> {
            let d = self.inner.decide()?;
            let t = d.planned_try(cfg);
            self.last = Some(d);
            Ok(t)
        }

        fn learn(&mut self, _s: &PuttSituation, _p: &PlannedTry, _putt: &PuttReport) {
            let truth = self.inner.world.lock().putt().cloned().unwrap();
            self.seen.push((self.last.take().unwrap(), truth));
        }
    }

    /// With exact turns and perfect strikes, what the oracle assumes is what the world does:
    /// the ball sits where it planned it, leaves along the planned line at the stroke's
    /// measured speed, and the batch physics given that launch stops it where the world does.
    #[test]
    fn with_exact_turns_and_strikes_the_world_does_what_the_oracle_assumed() {
        let mut sim = SimConfig::new(GreenPreset::Rough);
        sim.world.putter = sim.world.putter.ideal();
        sim.world.robot = sim.world.robot.ideal();
        let mut cfg = SessionConfig {
            policy: Policy::Oracle,
            ..SessionConfig::default()
        };
        crate::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
        let launches = Arc::new(LaunchTable::for_session(&sim.world, &cfg).unwrap());
        let mut h = SimHole::on_green(&sim, 11, 12).unwrap();
        let mut rec = Recorder {
            inner: OraclePlanner {
                world: h.world.clone(),
                launches,
                // A small search: this test checks the plan is carried out, not how good it is.
                planner: PlannerConfig {
                    speeds: 3,
                    samples: 4,
                    neighbours: 1,
                    ..PlannerConfig::default()
                },
            },
            seen: Vec::new(),
            last: None,
        };
        let mut log: Vec<PuttRecord> = Vec::new();
        let stop = std::sync::atomic::AtomicBool::new(false);
        h.play_planned(&cfg, 1, &mut log, &mut Quiet, &stop, Some(&mut rec))
            .unwrap();
        assert!(!rec.seen.is_empty());
        let w = h.world.lock();
        let physics = TrueGreen {
            green: w.green_shared(),
            ball: w.config().ball,
            cup: w.config().cup,
        };
        for (d, truth) in &rec.seen {
            let start = truth.path[0].pos_mm;
            let off = (start[0] - d.ball_mm[0]).hypot(start[1] - d.ball_mm[1]);
            assert!(off < 0.05, "ball {off} mm from where it was planned");
            let v = truth.launch_mm_s;
            let dir = v[1].atan2(v[0]);
            assert!(
                (dir - d.plan.launch.direction_rad).abs() < 1e-5,
                "launched {dir} rad, planned {}",
                d.plan.launch.direction_rad
            );
            let speed = v[0].hypot(v[1]);
            assert!(
                (speed / d.stroke.2 - 1.0).abs() < 1e-3,
                "launched {speed} mm/s, the stroke's table says {}",
                d.stroke.2
            );
            let mut o = [Rolled::EMPTY];
            physics.roll_batch(
                [start[0], start[1]],
                d.cup_mm,
                &[Launch {
                    speed_mm_s: speed,
                    direction_rad: dir,
                }],
                &mut o,
            );
            assert_eq!(o[0].holed, truth.dropped);
            if let Some(r) = truth.rest_mm {
                let e = (r[0] - o[0].rest_mm[0]).hypot(r[1] - o[0].rest_mm[1]);
                assert!(e < 1.0, "rest {e} mm from the batch physics' rest");
            }
        }
    }

    /// The host's ball physics (what the learned strategy plans on) rolls as the simulator's
    /// does, given the same slope: on a 1.5 % side slope, putts of 1.3–2.5 m stop within a few
    /// millimetres of the simulator's rest, across the line as well as along it. The skid's
    /// fifth of a second on the slope is a fifth of a short putt's break; a model that left
    /// it out stopped these balls 20–40 mm low of the simulator's.
    #[test]
    fn the_host_physics_rolls_as_the_simulator_on_a_side_slope() {
        use crate::strategy::green_model::ModelPhysics;
        let green = Arc::new(Green::generate(&GreenConfig::plane(0.015, 0.0), 1).unwrap());
        let truth = TrueGreen {
            green: green.clone(),
            ball: BallConfig::default(),
            cup: CupConfig::default(),
        };
        // The plane falls towards +X: dz/dx = −0.015.
        let host = ModelPhysics::plane([-0.015, 0.0], green.rolling_resistance_mm_s2());
        for v in [1_500.0, 1_800.0, 2_100.0] {
            for a in [-0.02, 0.0, 0.02] {
                let l = [Launch {
                    speed_mm_s: v,
                    direction_rad: std::f64::consts::FRAC_PI_2 + a,
                }];
                let (mut s, mut h) = ([Rolled::EMPTY], [Rolled::EMPTY]);
                let far = [1e6, 1e6];
                truth.roll_batch([0.0, 0.0], far, &l, &mut s);
                host.roll_batch([0.0, 0.0], far, &l, &mut h);
                let d = [
                    h[0].rest_mm[0] - s[0].rest_mm[0],
                    h[0].rest_mm[1] - s[0].rest_mm[1],
                ];
                let (sn, cs) = l[0].direction_rad.sin_cos();
                let off_line = sn * s[0].rest_mm[0] - cs * s[0].rest_mm[1];
                assert!(off_line > 100.0, "the slope breaks the putt: {s:?}");
                assert!(d[0].abs() < 2.0 && d[1].abs() < 4.0, "v {v} a {a}: {d:?}");
            }
        }
    }

    /// A holed roll's closest approach is how near the centre its line passed, in the
    /// simulator's roller and in the host's physics alike: dead centre reads 0, a putt that
    /// caught the edge nearly the cup's radius. (Read as the distance where it went over the
    /// rim, every holed line was equally near, and the planner's first pass took any of them
    /// for the line of its pace.)
    #[test]
    fn a_holed_roll_is_as_close_as_its_line() {
        use crate::strategy::green_model::ModelPhysics;
        let green = Green::generate(&GreenConfig::flat(), 1).unwrap();
        let a = green.rolling_resistance_mm_s2();
        let truth = TrueGreen {
            green: Arc::new(green),
            ball: BallConfig::default(),
            cup: CupConfig::default(),
        };
        let host = ModelPhysics::plane([0.0, 0.0], a);
        let v = flat_speed_for(4_300.0, a, 0.25 * G_MM_S2);
        let cup = [0.0, 4_000.0];
        for offset in [0.0, 20.0, 45.0] {
            let l = [Launch {
                speed_mm_s: v,
                direction_rad: std::f64::consts::FRAC_PI_2 - (offset / 4_000.0f64).atan(),
            }];
            for physics in [&truth as &dyn PuttPhysics, &host] {
                let mut o = [Rolled::EMPTY];
                physics.roll_batch([0.0, 0.0], cup, &l, &mut o);
                assert!(o[0].holed, "{offset}: {o:?}");
                assert!((o[0].closest_mm - offset).abs() < 1.0, "{offset}: {o:?}");
            }
        }
    }
}
