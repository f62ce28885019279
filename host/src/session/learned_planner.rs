//! The learned strategy's planner for one hole: plans on the session's [`GreenModel`] from the
//! base's surveyed pose on the green, and teaches the model every putt it sees.
//!
//! After a miss the model has learned the missed putt's path, and the next try is planned on
//! it; what the model still gets wrong about that line is then measured directly: the model
//! rolls the missed putt on from its first rolling sample (the launch that really happened,
//! so no strike scatter is in it), and where the ball really stopped less where the model
//! stops it is the model's own error on that line. A try from the same spot aims at the cup
//! less that error, so a model that is wrong where this hole is putted still closes on the
//! cup from try to try, as feedback does; where the model is right the error is small and
//! the aim barely moves.

use crate::putt_log::{GreenPoseLog, PlannedBreak};
use crate::session::{PlannedTry, PuttPlanner, PuttReport, PuttSituation, SessionConfig};
use crate::strategy::learned::{plan_learned, GreenModel, Learned};
use crate::strategy::planner::{GreenPose, Launch, PlannerConfig};

/// The Stimp of the flat green the putter table was calibrated on (`arnie calibrate putter`
/// putts on the simulator's flat green, Stimp 10 ft), for the table's launch relation.
pub const TABLE_CALIBRATION_STIMP_FT: f64 = 10.0;

/// Plans one hole's tries on `model`.
#[derive(Debug)]
pub struct LearnedPlanner<'m> {
    pub model: &'m mut GreenModel,
    /// The base's pose on the green at the start of the hole, as surveyed.
    pub pose: GreenPose,
    pub planner: PlannerConfig,
    /// The last putt planned: its pose as struck, predicted launch speed, and the putter
    /// table's launch for its stroke.
    last: Option<(GreenPose, f64, f64)>,
    /// Why the model was reset during this hole (it was of another green), for the operator.
    pub resets: Vec<String>,
    /// After a miss: where its ball was struck from and the model's error at its rest
    /// (actual less predicted), green frame, mm.
    correction: Option<([f64; 2], [f64; 2])>,
}

/// A try whose ball lies within this of the missed putt's start takes the miss's correction
/// (the ball returned to address lies within a few millimetres; one played where it lies is
/// elsewhere, on another line), mm.
const CORRECTION_REACH_MM: f64 = 300.0;
/// A correction larger than this is not the model's error but a tracking fault, mm.
const CORRECTION_MAX_MM: f64 = 1_500.0;

impl<'m> LearnedPlanner<'m> {
    pub fn new(model: &'m mut GreenModel, pose: GreenPose, planner: PlannerConfig) -> Self {
        LearnedPlanner {
            model,
            pose,
            planner,
            last: None,
            resets: Vec::new(),
            correction: None,
        }
    }
}

impl LearnedPlanner<'_> {
    /// The base's pose on the green as the last planned putt was struck (surveyed pose and the
    /// turns since), and the launch speed it expected.
    pub fn stroke_pose(&self) -> Option<(GreenPose, f64)> {
        self.last.map(|(pose, v, _)| (pose, v))
    }

    /// The model's error at the last miss's rest (actual less predicted, green frame, mm),
    /// which a try from the same spot aims off by.
    pub fn correction_mm(&self) -> Option<[f64; 2]> {
        self.correction.map(|c| c.1)
    }
}

/// The plan's break as the operator reads it: the aim off the straight line at the cup's
/// distance, and where the planned launch would stop on the model with no hole there, along
/// the line from the ball through the cup (the pace).
pub fn planned_break(
    model: &GreenModel,
    struck: GreenPose,
    address_mm: [f64; 2],
    cup: [f64; 2],
    p: &crate::strategy::learned::LearnedPlan,
) -> PlannedBreak {
    let ball = struck.to_green(address_mm);
    // A launch straight ahead of the base leaves along its heading + 90° (green frame).
    let direction_rad = struck.heading_rad + std::f64::consts::FRAC_PI_2;
    let margin = 1_500.0;
    let area = [
        ball[0].min(cup[0]) - margin,
        ball[0].max(cup[0]) + margin,
        ball[1].min(cup[1]) - margin,
        ball[1].max(cup[1]) + margin,
    ];
    // No cup: the rest point of the roll the hole would otherwise have swallowed.
    let rest = model
        .physics(area, 0.0)
        .roll(
            ball,
            [f64::INFINITY; 2],
            Launch {
                speed_mm_s: p.launch_mm_s,
                direction_rad,
            },
        )
        .rest_mm;
    let line = [cup[0] - ball[0], cup[1] - ball[1]];
    let len = line[0].hypot(line[1]).max(1e-9);
    let past_mm = ((rest[0] - cup[0]) * line[0] + (rest[1] - cup[1]) * line[1]) / len;
    PlannedBreak {
        aim_left_mm: p.aim_left_in * crate::strategy::MM_PER_IN,
        past_mm,
        p_holed: p.p_holed,
        launch_mm_s: p.launch_mm_s,
        green_pose: Some(GreenPoseLog {
            x_mm: struck.x_mm,
            y_mm: struck.y_mm,
            heading_rad: struck.heading_rad,
        }),
        model_putts: u32::try_from(model.putts()).ok(),
    }
}

impl PuttPlanner for LearnedPlanner<'_> {
    fn plan(&mut self, s: &PuttSituation, cfg: &SessionConfig) -> Result<PlannedTry, String> {
        // Where the base stands now on the green: its pose in the hole frame from the pose
        // the hole began in.
        let [x_mm, y_mm] = self.pose.to_green(s.base_pose.position());
        let now = GreenPose {
            x_mm,
            y_mm,
            heading_rad: self.pose.heading_rad + s.base_pose.heading_rad,
        };
        let cup = now.to_green([s.cup_mm[0], s.cup_mm[1]]);
        let ball = now.to_green(s.ball_address_mm);
        let shift = self
            .correction
            .filter(|(from, _)| (ball[0] - from[0]).hypot(ball[1] - from[1]) < CORRECTION_REACH_MM)
            .map_or([0.0; 2], |c| c.1);
        let target = [cup[0] - shift[0], cup[1] - shift[1]];
        let p = plan_learned(
            self.model,
            now,
            s.ball_address_mm,
            target,
            &cfg.table,
            [cfg.stroke.min_pitch_steps, cfg.stroke.max_pitch_steps],
            TABLE_CALIBRATION_STIMP_FT,
            &self.planner,
        )?;
        let struck = now.turned(p.turn_rad);
        self.last = Some((struck, p.launch_mm_s, p.table_launch_mm_s));
        let planned = planned_break(self.model, struck, s.ball_address_mm, cup, &p);
        // Where the plan would leave the ball against the real cup, the model's error on
        // this line allowed for.
        let past = (p.rest_mm[0] + shift[0] - cup[0]).hypot(p.rest_mm[1] + shift[1] - cup[1])
            / crate::strategy::MM_PER_IN;
        let corrected = if shift == [0.0; 2] {
            String::new()
        } else {
            format!(
                ", aimed off {:.1} in for the last miss",
                shift[0].hypot(shift[1]) / crate::strategy::MM_PER_IN
            )
        };
        Ok(PlannedTry {
            turn_rad: p.turn_rad,
            speed: p.speed,
            pitch_steps: p.pitch_steps,
            target_in: cfg
                .table
                .curve(p.speed)
                .and_then(|c| c.distance_in(f64::from(p.pitch_steps)))
                .unwrap_or(0.0),
            note: format!(
                "learned ({} putts): aim {:.1} in {}, {} {:.0} in, P(holed) {:.0} %{}",
                self.model.putts(),
                p.aim_left_in.abs(),
                if p.aim_left_in >= 0.0 {
                    "left"
                } else {
                    "right"
                },
                if p.holed {
                    "holed, would rest"
                } else {
                    "rests"
                },
                past,
                p.p_holed * 100.0,
                corrected
            ),
            planned: Some(planned),
        })
    }

    fn learn(&mut self, s: &PuttSituation, planned: &PlannedTry, putt: &PuttReport) {
        // Whether the stroke moved the ball: a launch the filter found, the ball holed, or a
        // rest point more than a ball's width from where it was addressed. A ball not seen
        // again tells nothing.
        let launched =
            putt.roll.as_ref().is_some_and(|r| r.launch.is_some()) || putt.outcome.holed();
        let moved = putt.outcome.rest_mm.map(|r| {
            (r[0] - s.ball_address_mm[0]).hypot(r[1] - s.ball_address_mm[1])
                > 2.0 * crate::strategy::green_model::BALL_RADIUS_MM
        });
        if launched || moved.is_some() {
            self.model.note_stroke(
                planned.speed,
                planned.pitch_steps,
                launched || moved == Some(true),
            );
        }
        // A short roll that stopped tells its stroke's launch by how far it went.
        if let (Some((pose, _, table_mm_s)), false, Some(rest), Some(true)) =
            (self.last, putt.outcome.holed(), putt.outcome.rest_mm, moved)
        {
            self.model.note_stroke_roll(
                planned.speed,
                planned.pitch_steps,
                table_mm_s,
                pose.to_green(s.ball_address_mm),
                pose.heading_rad + std::f64::consts::FRAC_PI_2,
                pose.to_green([rest[0], rest[1]]),
            );
        }
        if let (Some((pose, v, _)), Some(roll)) = (self.last.take(), &putt.roll) {
            let cup = [putt.cup_mm[0], putt.cup_mm[1]];
            match (putt.outcome.holed(), putt.outcome.rest_mm) {
                (false, Some(rest)) => {
                    self.model
                        .note_prediction(roll, pose, [rest[0], rest[1]], Some(cup));
                }
                (true, _) => self.model.note_holed(roll, pose, cup),
                (false, None) => {}
            }
            if let Learned::Reset(message) = self.model.learn(roll, pose, Some(cup), v) {
                self.resets.push(message);
            }
            self.correction = None;
            if let (false, Some(rest)) = (putt.outcome.holed(), putt.outcome.rest_mm) {
                if let Some(predicted) = self.model.predict_rest_of(roll, pose, Some(cup)) {
                    let actual = pose.to_green([rest[0], rest[1]]);
                    let d = [actual[0] - predicted[0], actual[1] - predicted[1]];
                    if d[0].hypot(d[1]) < CORRECTION_MAX_MM {
                        self.correction = Some((pose.to_green(s.ball_address_mm), d));
                    }
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_planned_break_is_the_aim_off_the_line_and_where_the_ball_would_die() {
        let model = GreenModel::new(10.0);
        let cfg = SessionConfig::default();
        // The base 20° left of the line to a cup 4 m away, on a flat green.
        let pose = GreenPose {
            x_mm: 0.0,
            y_mm: 0.0,
            heading_rad: 20f64.to_radians(),
        };
        let cup = [0.0, 4_000.0];
        let p = plan_learned(
            &model,
            pose,
            cfg.ball_address_mm,
            cup,
            &cfg.table,
            [cfg.stroke.min_pitch_steps, cfg.stroke.max_pitch_steps],
            TABLE_CALIBRATION_STIMP_FT,
            &PlannerConfig::default(),
        )
        .unwrap();
        let struck = pose.turned(p.turn_rad);
        let b = planned_break(&model, struck, cfg.ball_address_mm, cup, &p);
        // Flat: the line is the straight one, and a putt that holes is struck to reach the
        // hole, not to die short of it (nor run metres past). The planner scores each aim by
        // sampling the strike scatter, and on a flat green that score is level (to the
        // sampling noise) over every aim whose lines stay well inside the cup, so "straight"
        // is within half the cup's radius: a breaking line would be off by more.
        assert!(
            b.aim_left_mm.abs() < protocol::golf::CUP_RADIUS_MM / 2.0,
            "{b:?}"
        );
        assert!(p.p_holed > 0.3, "{p:?}");
        assert!(
            b.past_mm > -protocol::golf::CUP_RADIUS_MM && b.past_mm < 1_500.0,
            "{b:?}"
        );
        assert_eq!(b.model_putts, Some(0));
        let g = b.green_pose.unwrap();
        assert!((g.heading_rad - struck.heading_rad).abs() < 1e-12);
        // Its words name the side and the pace.
        let w = b.words();
        assert!(w.starts_with("aim ") && w.contains("dies"), "{w}");
        let left = PlannedBreak {
            aim_left_mm: 3.1 * 25.4,
            past_mm: 14.0 * 25.4,
            ..b
        };
        assert_eq!(left.words(), "aim 3.1 in left, dies 14 in past");
        let right = PlannedBreak {
            aim_left_mm: -2.0 * 25.4,
            past_mm: -3.0 * 25.4,
            ..b
        };
        assert_eq!(right.words(), "aim 2.0 in right, dies 3 in short");
    }

    /// Records the notes of the tries a learned planner plans.
    struct Notes<'m> {
        inner: LearnedPlanner<'m>,
        notes: Vec<String>,
    }

    impl PuttPlanner for Notes<'_> {
        fn plan(&mut self, s: &PuttSituation, cfg: &SessionConfig) -> Result<PlannedTry, String> {
            let p = self.inner.plan(s, cfg)?;
            self.notes.push(p.note.clone());
            Ok(p)
        }

        fn learn(&mut self, s: &PuttSituation, p: &PlannedTry, putt: &PuttReport) {
            self.inner.learn(s, p, putt);
        }
    }

    /// After a miss the ball is returned to address, a few millimetres from where the miss
    /// was struck and far from where its roll was first seen (half a second on): the next
    /// try aims off by the model's error on the missed line.
    #[test]
    fn a_try_from_where_a_miss_was_struck_aims_off_for_it() {
        use crate::sim::{hole_seed, rig_seed, GreenPreset, SimCameras, SimConfig, SimHole};
        let sim = SimConfig::new(GreenPreset::Rough);
        let mut cfg = SessionConfig {
            policy: crate::session::Policy::Learned,
            ..SessionConfig::default()
        };
        crate::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
        let prior = crate::strategy::learned::GreenPrior::from_filter(&cfg.roll.filter);
        let cameras = SimCameras::new(&sim, rig_seed(5)).unwrap();
        let stop = std::sync::atomic::AtomicBool::new(false);
        // A small search: this test checks what a retry aims at, not how good the plan is.
        let planner = PlannerConfig {
            speeds: 4,
            samples: 8,
            neighbours: 1,
            ..PlannerConfig::default()
        };
        for i in 0..8 {
            let seed = hole_seed(5, i);
            let mut h = SimHole::on_rig(&sim, &cameras, seed).unwrap();
            let mut model = GreenModel::with_prior(cfg.roll.filter.stimp_ft, prior);
            let mut rec = Notes {
                inner: LearnedPlanner::new(&mut model, h.surveyed_pose(&sim, seed), planner),
                notes: Vec::new(),
            };
            let mut log = Vec::new();
            h.play_planned(
                &cfg,
                1,
                &mut log,
                &mut crate::session::Quiet,
                &stop,
                Some(&mut rec),
            )
            .unwrap();
            if rec.notes.len() >= 2 {
                assert!(!rec.notes[0].contains("aimed off"), "{:?}", rec.notes);
                assert!(rec.notes[1].contains("aimed off"), "{:?}", rec.notes);
                return;
            }
        }
        panic!("none of eight holes was missed on its first try");
    }
}
