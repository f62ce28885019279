//! The learned strategy's planner for one hole: plans on the session's [`GreenModel`] from the
//! base's surveyed pose on the green, and teaches the model every putt it sees.

use crate::session::{PlannedTry, PuttPlanner, PuttReport, PuttSituation, SessionConfig};
use crate::strategy::learned::{plan_learned, GreenModel, Learned};
use crate::strategy::planner::{GreenPose, PlannerConfig};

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
    /// The last putt planned: its pose as struck and predicted launch speed.
    last: Option<(GreenPose, f64)>,
    /// Why the model was reset during this hole (it was of another green), for the operator.
    pub resets: Vec<String>,
}

impl<'m> LearnedPlanner<'m> {
    pub fn new(model: &'m mut GreenModel, pose: GreenPose, planner: PlannerConfig) -> Self {
        LearnedPlanner {
            model,
            pose,
            planner,
            last: None,
            resets: Vec::new(),
        }
    }
}

impl LearnedPlanner<'_> {
    /// The base's pose on the green as the last planned putt was struck (surveyed pose and the
    /// turns since), and the launch speed it expected.
    pub fn stroke_pose(&self) -> Option<(GreenPose, f64)> {
        self.last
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
        let p = plan_learned(
            self.model,
            now,
            s.ball_address_mm,
            cup,
            &cfg.table,
            [cfg.stroke.min_pitch_steps, cfg.stroke.max_pitch_steps],
            TABLE_CALIBRATION_STIMP_FT,
            &self.planner,
        )?;
        self.last = Some((now.turned(p.turn_rad), p.launch_mm_s));
        let past =
            (p.rest_mm[0] - cup[0]).hypot(p.rest_mm[1] - cup[1]) / crate::strategy::MM_PER_IN;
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
                "learned ({} putts): aim {:.1} in {}, {} {:.0} in, P(holed) {:.0} %",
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
                p.p_holed * 100.0
            ),
        })
    }

    fn learn(&mut self, _s: &PuttSituation, _planned: &PlannedTry, putt: &PuttReport) {
        if let (Some((pose, v)), Some(roll)) = (self.last.take(), &putt.roll) {
            let cup = [putt.cup_mm[0], putt.cup_mm[1]];
            if let Learned::Reset(message) = self.model.learn(roll, pose, Some(cup), v) {
                self.resets.push(message);
            }
        }
    }
}
