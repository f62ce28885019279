//! The learned strategy's planner for one hole: plans on the session's [`GreenModel`] from the
//! base's surveyed pose on the green, and teaches the model every putt it sees.
//!
//! After a miss the model has learned the missed putt's path, and the next try is planned on
//! it; what the model still gets wrong about that spot is then measured directly. The model
//! rolls each of the hole's misses again, twice: on from its first rolling sample (the launch
//! that really happened), and from the address at the launch the stroke was planned to give,
//! through the skid. Where the ball would have stopped with no hole there, less where each
//! roll stops, is the model's error on the rest of the roll, and on the whole stroke. A try
//! from the same spot aims at the cup less the mean of the first over the misses from that
//! spot, and less a share of what the second adds to it: that part is the model's error on the
//! stroke's first metre (the launch relation, the skid on the slope) and the strike's scatter
//! together, and the share is the model's, learned from the session's misses
//! ([`GreenModel::line_gain`]). So a model that is wrong where this hole is putted still
//! closes on the cup from try to try, as feedback does, without chasing the strike's scatter
//! where the model is right.

use crate::capture::CaptureMode;
use crate::putt_log::{GreenPoseLog, PlannedBreak};
use crate::session::{PlannedTry, PuttPlanner, PuttReport, PuttSituation, SessionConfig};
use crate::strategy::green_model::seg_dist;
use crate::strategy::green_model::SKID_MU;
use crate::strategy::learned::{plan_learned, GreenModel, Learned, SHORT_ROLL_MM};
use crate::strategy::planner::{flat_speed_for, GreenPose, Launch, PlannerConfig, G_MM_S2};
use crate::strategy::rotate_frame;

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
    /// The last putt planned.
    last: Option<Struck>,
    /// Why the model was reset during this hole (it was of another green), for the operator.
    pub resets: Vec<String>,
    /// The hole's misses so far, as planned and as they ended.
    misses: Vec<Miss>,
}

/// A planned putt as it was struck.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Struck {
    /// The base's pose on the green (surveyed pose and the turns since).
    pose: GreenPose,
    /// The launch speed the model expects of its stroke, and the putter table's, mm/s.
    launch_mm_s: f64,
    table_launch_mm_s: f64,
    /// Its pace ([`Miss::pace`]).
    pace: f64,
}

/// A missed try as it was planned and where its ball stopped, green frame.
#[derive(Debug, Clone, PartialEq)]
struct Miss {
    /// The ball at address, mm.
    ball_mm: [f64; 2],
    /// The launch the stroke was planned to give.
    launch: Launch,
    /// Where the ball stopped, mm.
    rest_mm: [f64; 2],
    /// The cup, mm.
    cup_mm: [f64; 2],
    /// Its roll as tracked, and the base's pose on the green as it was struck.
    roll: crate::putt_log::Roll,
    pose: GreenPose,
    /// The pace it was planned at: its launch over the flat-green launch that stops the ball
    /// at the point it aimed to hole at (the cup, less the aim-off of the misses before).
    pace: f64,
}

/// How far beyond a miss's ball and rest its rolls are modelled, mm (a miss's model roll
/// ends within [`CORRECTION_MAX_MM`] of where the ball stopped).
const MISS_MARGIN_MM: f64 = 3_000.0;

impl Miss {
    /// The area its rolls are modelled over, green frame, mm.
    fn area(&self) -> [f64; 4] {
        [
            self.ball_mm[0].min(self.rest_mm[0]) - MISS_MARGIN_MM,
            self.ball_mm[0].max(self.rest_mm[0]) + MISS_MARGIN_MM,
            self.ball_mm[1].min(self.rest_mm[1]) - MISS_MARGIN_MM,
            self.ball_mm[1].max(self.rest_mm[1]) + MISS_MARGIN_MM,
        ]
    }
}

/// A try whose ball lies within this of a missed putt's address takes that miss's correction
/// (the ball returned to address lies within a few millimetres; one played where it lies is
/// elsewhere, on another line), mm.
const CORRECTION_REACH_MM: f64 = 300.0;
/// A correction larger than this is not the model's error but a tracking fault, mm.
const CORRECTION_MAX_MM: f64 = 1_500.0;
/// A retry's paces: this many, over the miss's pace ÷ and × this (3 % apart: about the
/// strike's own speed spread, so the planner still weighs a firmer or softer roll).
const RETRY_PACES: usize = 5;
const RETRY_PACE_SPAN: f64 = 1.06;

impl<'m> LearnedPlanner<'m> {
    pub fn new(model: &'m mut GreenModel, pose: GreenPose, planner: PlannerConfig) -> Self {
        LearnedPlanner {
            model,
            pose,
            planner,
            last: None,
            resets: Vec::new(),
            misses: Vec::new(),
        }
    }
}

impl LearnedPlanner<'_> {
    /// The base's pose on the green as the last planned putt was struck (surveyed pose and the
    /// turns since), and the launch speed it expected.
    pub fn stroke_pose(&self) -> Option<(GreenPose, f64)> {
        self.last.map(|l| (l.pose, l.launch_mm_s))
    }

    /// The model's errors on a miss (green frame, mm): where the ball would have stopped with
    /// no hole there ([`Self::rest_without_cup`]) less where the model, as it now stands,
    /// rolls it on from its first rolling sample (the launch that really happened), and less
    /// where the model rolls the planned launch from the address. The first is the model's
    /// error on the rest of the roll; the second holds as well its error on the stroke's
    /// first metre (the launch relation, the skid on the slope) and the strike's scatter.
    /// Neither has the hole in it: a lip-out is compared as the roll it would have been, and
    /// a line the model drops is compared as well as one it misses. An error is `None` where
    /// it is further off than [`CORRECTION_MAX_MM`] (a tracking fault, not the model).
    ///
    /// Returned as the first, and what the second adds to it (the second less the first, or
    /// the whole second where the first is `None`).
    fn miss_errors(&self, m: &Miss) -> (Option<[f64; 2]>, Option<[f64; 2]>) {
        let rest = self.rest_without_cup(m);
        let off = |r: [f64; 2]| {
            let d = [rest[0] - r[0], rest[1] - r[1]];
            (d[0].hypot(d[1]) < CORRECTION_MAX_MM).then_some(d)
        };
        let rolled_on = self
            .model
            .predict_rest_of(&m.roll, m.pose, None)
            .and_then(off);
        let planned = off(self
            .model
            .physics(m.area(), 0.0)
            .roll(m.ball_mm, [f64::INFINITY; 2], m.launch)
            .rest_mm);
        let r = rolled_on.unwrap_or([0.0; 2]);
        (rolled_on, planned.map(|p| [p[0] - r[0], p[1] - r[1]]))
    }

    /// Where a miss's ball would have stopped with no hole there (green frame, mm): where it
    /// stopped, unless its tracked path passed over the hole; then the model rolls it on from
    /// the last sample before the hole (its position and speed, along the chord to it),
    /// since a ball too fast to drop rides the lip slower and turned, and how much says
    /// nothing of the green.
    fn rest_without_cup(&self, m: &Miss) -> [f64; 2] {
        let path: Vec<([f64; 2], f64)> = m
            .roll
            .path
            .iter()
            .map(|p| (m.pose.to_green([p.x_mm, p.y_mm]), p.speed_mm_s))
            .collect();
        // The first stretch between samples whose line comes within the cup's radius: the
        // ball's centre was over the hole.
        let Some(k) = path
            .windows(2)
            .position(|w| seg_dist(w[0].0, w[1].0, m.cup_mm) < protocol::golf::CUP_RADIUS_MM)
        else {
            return m.rest_mm;
        };
        // The last sample before it, and the chord to it from the one before.
        let (Some(&(a, _)), Some(&(b, speed))) =
            (k.checked_sub(1).and_then(|i| path.get(i)), path.get(k))
        else {
            return m.rest_mm;
        };
        let chord = (b[0] - a[0]).hypot(b[1] - a[1]);
        if !(chord > 0.0 && speed.is_finite()) {
            return m.rest_mm;
        }
        let v = [speed * (b[0] - a[0]) / chord, speed * (b[1] - a[1]) / chord];
        let area = [
            b[0] - MISS_MARGIN_MM,
            b[0] + MISS_MARGIN_MM,
            b[1] - MISS_MARGIN_MM,
            b[1] + MISS_MARGIN_MM,
        ];
        self.model
            .physics(area, 0.0)
            .roll_rolling(b, v, [f64::INFINITY; 2])
            .rest_mm
    }

    /// The hole's misses addressed within `CORRECTION_REACH_MM` of `ball_mm` (green frame),
    /// in the order they were played: those a try from there takes its aim-off and pace from.
    fn misses_near(&self, ball_mm: [f64; 2]) -> impl DoubleEndedIterator<Item = &Miss> {
        self.misses.iter().filter(move |m| {
            (m.ball_mm[0] - ball_mm[0]).hypot(m.ball_mm[1] - ball_mm[1]) < CORRECTION_REACH_MM
        })
    }

    /// The pace of the latest of the misses near `ball_mm` ([`Self::misses_near`]), if any
    /// and finite.
    fn retry_pace(&self, ball_mm: [f64; 2]) -> Option<f64> {
        self.misses_near(ball_mm)
            .next_back()
            .map(|m| m.pace)
            .filter(|p| p.is_finite() && *p > 0.0)
    }

    /// What a try from `ball_mm` (green frame) aims off by, from the hole's misses addressed
    /// within `CORRECTION_REACH_MM` of it (`miss_errors`): the mean of the model's
    /// errors on the rest of their rolls, all of it (no strike scatter is in them), and the
    /// mean of what their errors as planned add to that (the first metre, and the strike),
    /// along the roll and across it each weighed by the share of it that is the model's and
    /// not the strike's ([`GreenModel::line_gain`]). Green frame, mm; `None` without such a
    /// miss.
    pub fn correction_mm(&self, ball_mm: [f64; 2]) -> Option<[f64; 2]> {
        let (mut rest, mut first) = ([0.0; 2], [0.0; 2]);
        let (mut n_rest, mut n_first) = (0usize, 0usize);
        let mut direction = None;
        for m in self.misses_near(ball_mm) {
            let (rolled_on, adds) = self.miss_errors(m);
            if let Some(r) = rolled_on {
                rest = [rest[0] + r[0], rest[1] + r[1]];
                n_rest += 1;
            }
            if let Some(d) = adds {
                first = [first[0] + d[0], first[1] + d[1]];
                n_first += 1;
            }
            if rolled_on.is_some() || adds.is_some() {
                direction = Some(m.launch.direction_rad);
            }
        }
        let direction = direction?;
        let mean = |v: [f64; 2], n: usize| {
            if n == 0 {
                [0.0; 2]
            } else {
                [v[0] / n as f64, v[1] / n as f64]
            }
        };
        let (rest, first) = (mean(rest, n_rest), mean(first, n_first));
        let (s, c) = direction.sin_cos();
        let (along, across) = (first[0] * c + first[1] * s, -first[0] * s + first[1] * c);
        let [ka, kc] = self.model.line_gain(n_first);
        let (along, across) = (ka * along, kc * across);
        Some([
            rest[0] + along * c - across * s,
            rest[1] + along * s + across * c,
        ])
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

/// Spacing of the map of the model's pull a putt's prediction rolls on, mm: the planner's
/// own grid ([`GreenModel::physics`]).
const AHEAD_SPACING_MM: f64 = 50.0;
/// How far the map reaches beyond the ball and the cup, mm: a miss's roll past the cup, and
/// the break either side.
const AHEAD_MARGIN_MM: f64 = 1_500.0;
/// Points along the line to the cup at which the model's uncertainty is read, less one.
const AHEAD_SIGMA_POINTS: usize = 8;

/// The model's slopes between `ball` and `cup` (green frame) and around them, as their pull
/// in the frame of the base at the stroke (`struck`): what the rolling ball's prediction
/// rolls on. `None` for a model that has learned no putt (it knows no slope).
fn green_ahead(
    model: &GreenModel,
    struck: GreenPose,
    ball: [f64; 2],
    cup: [f64; 2],
) -> Option<crate::tracking::filter::PullMap> {
    if model.putts() == 0 {
        return None;
    }
    let (b, c) = (struck.to_base(ball), struck.to_base(cup));
    let lo = [
        b[0].min(c[0]) - AHEAD_MARGIN_MM,
        b[1].min(c[1]) - AHEAD_MARGIN_MM,
    ];
    let hi = [
        b[0].max(c[0]) + AHEAD_MARGIN_MM,
        b[1].max(c[1]) + AHEAD_MARGIN_MM,
    ];
    let nodes = |a: f64, z: f64| ((z - a) / AHEAD_SPACING_MM).ceil() as usize + 1;
    let k = crate::tracking::filter::ROLLING_SHARE * crate::tracking::filter::G_MM_S2;
    // The map's error: the model's posterior spread of the grade along the line to the cup.
    let along: Vec<f64> = (0..=AHEAD_SIGMA_POINTS)
        .filter_map(|i| {
            let f = i as f64 / AHEAD_SIGMA_POINTS as f64;
            model.gradient_sigma([
                ball[0] + f * (cup[0] - ball[0]),
                ball[1] + f * (cup[1] - ball[1]),
            ])
        })
        .collect();
    let sigma = (along.iter().map(|s| s * s).sum::<f64>() / along.len().max(1) as f64).sqrt();
    let mut map = crate::tracking::filter::PullMap::sample(
        lo,
        AHEAD_SPACING_MM,
        nodes(lo[0], hi[0]),
        nodes(lo[1], hi[1]),
        |q| {
            // The pull is 5/7·g down the slope, turned from the green's frame into the base's.
            let g = model.gradient(struck.to_green(q));
            let down = rotate_frame([-k * g[0], -k * g[1], 0.0], struck.heading_rad);
            [down[0], down[1]]
        },
    )?;
    map.sigma_mm_s2 = k * sigma;
    Some(map)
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
        let shift = self.correction_mm(ball).unwrap_or([0.0; 2]);
        let target = [cup[0] - shift[0], cup[1] - shift[1]];
        let flat = |to: [f64; 2]| {
            flat_speed_for(
                (to[0] - ball[0]).hypot(to[1] - ball[1]),
                self.model.rolling_mm_s2(),
                SKID_MU * G_MM_S2,
            )
        };
        // A retry from the spot of a miss is played at the miss's pace: the line the model
        // was shown, shifted by its error on it. At another pace the ball would take
        // another line through the hole's slopes, one the model has not been shown.
        let planner = match self.retry_pace(ball) {
            Some(pace) => PlannerConfig {
                speeds: RETRY_PACES,
                speed_range: [pace / RETRY_PACE_SPAN, pace * RETRY_PACE_SPAN],
                ..self.planner
            },
            None => self.planner,
        };
        let p = plan_learned(
            self.model,
            now,
            s.ball_address_mm,
            target,
            &cfg.table,
            [cfg.stroke.min_pitch_steps, cfg.stroke.max_pitch_steps],
            TABLE_CALIBRATION_STIMP_FT,
            &planner,
        )?;
        let struck = now.turned(p.turn_rad);
        self.last = Some(Struck {
            pose: struck,
            launch_mm_s: p.launch_mm_s,
            table_launch_mm_s: p.table_launch_mm_s,
            pace: p.launch_mm_s / flat(target).max(f64::MIN_POSITIVE),
        });
        let planned = planned_break(self.model, struck, s.ball_address_mm, cup, &p);
        // Where the plan would leave the ball against the real cup, the model's error on
        // this line allowed for.
        let past = (p.rest_mm[0] + shift[0] - cup[0]).hypot(p.rest_mm[1] + shift[1] - cup[1])
            / crate::strategy::MM_PER_IN;
        let corrected = if shift == [0.0; 2] {
            String::new()
        } else {
            format!(
                ", aimed off {:.1} in for the misses from here",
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
            // Only a continuously captured roll is predicted as it rolls.
            green_ahead: (cfg.capture == CaptureMode::Continuous)
                .then(|| green_ahead(self.model, struck, ball, cup))
                .flatten()
                .map(std::sync::Arc::new),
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
        if let (Some(last), false, Some(rest), Some(true)) =
            (self.last, putt.outcome.holed(), putt.outcome.rest_mm, moved)
        {
            let pose = last.pose;
            self.model.note_stroke_roll(
                planned.speed,
                planned.pitch_steps,
                last.table_launch_mm_s,
                pose.to_green(s.ball_address_mm),
                pose.heading_rad + std::f64::consts::FRAC_PI_2,
                pose.to_green([rest[0], rest[1]]),
            );
        }
        if let (Some(last), Some(roll)) = (self.last.take(), &putt.roll) {
            let (pose, v) = (last.pose, last.launch_mm_s);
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
            if let (false, Some(rest)) = (putt.outcome.holed(), putt.outcome.rest_mm) {
                let miss = Miss {
                    ball_mm: pose.to_green(s.ball_address_mm),
                    // A launch straight ahead of the base leaves along its heading + 90°.
                    launch: Launch {
                        speed_mm_s: v,
                        direction_rad: pose.heading_rad + std::f64::consts::FRAC_PI_2,
                    },
                    rest_mm: pose.to_green([rest[0], rest[1]]),
                    cup_mm: pose.to_green(cup),
                    roll: roll.clone(),
                    pose,
                    pace: last.pace,
                };
                // What the error as planned adds to the error on the rest of the roll, as
                // launch speed share and direction, as the model's own errors are read
                // (`GreenModel::note_prediction`).
                let run = [
                    miss.rest_mm[0] - miss.ball_mm[0],
                    miss.rest_mm[1] - miss.ball_mm[1],
                ];
                let len = run[0].hypot(run[1]);
                if let ((_, Some(d)), true) = (self.miss_errors(&miss), len >= SHORT_ROLL_MM) {
                    let (s, c) = miss.launch.direction_rad.sin_cos();
                    self.model.note_line_error(
                        (d[0] * c + d[1] * s) / (2.0 * len),
                        (-d[0] * s + d[1] * c) / len,
                    );
                }
                self.misses.push(miss);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn a_putts_prediction_rolls_on_the_models_pull_in_the_frame_of_the_stroke() {
        use crate::strategy::learned::tests::learn_plane;
        use crate::tracking::filter::{G_MM_S2, ROLLING_SHARE};
        let (ball, cup) = ([300.0, 200.0], [900.0, 4_000.0]);
        let struck = GreenPose {
            x_mm: 400.0,
            y_mm: -300.0,
            heading_rad: 0.4,
        };
        // A model that has learned nothing knows no slope.
        let mut model = GreenModel::new(10.0);
        assert!(green_ahead(&model, struck, ball, cup).is_none());
        // Putts on a plane falling 1 % towards +x, from points around the area.
        learn_plane(&mut model, [-0.01, 0.0], 8);
        let map = green_ahead(&model, struck, ball, cup).unwrap();
        // Ball and cup are on it, with the margin beyond.
        for p in [ball, cup] {
            let q = struck.to_base(p);
            assert!(
                map.at([q[0], q[1] + AHEAD_MARGIN_MM - 60.0]).is_some(),
                "{p:?}"
            );
        }
        // At its nodes it is the model's pull, 5/7·g down the slope, in the base's frame.
        let k = ROLLING_SHARE * G_MM_S2;
        let (s, c) = struck.heading_rad.sin_cos();
        for (i, j) in [(0, 0), (7, 30), (map.nx - 1, map.ny - 1)] {
            let q = [
                map.origin_mm[0] + i as f64 * map.spacing_mm,
                map.origin_mm[1] + j as f64 * map.spacing_mm,
            ];
            let gr = model.gradient(struck.to_green(q));
            let down = [-k * gr[0], -k * gr[1]];
            let want = [c * down[0] + s * down[1], -s * down[0] + c * down[1]];
            let got = map.at(q).unwrap();
            assert!(
                (got[0] - want[0]).abs() < 1e-9 && (got[1] - want[1]).abs() < 1e-9,
                "node {i}, {j}: {got:?} against {want:?}"
            );
        }
        // The plane's pull is 70 mm/s² towards the green's +x, which the base faces 0.4 rad
        // to the left of: in its frame, towards −y as much as +x.
        let mid = map.at(struck.to_base([600.0, 2_000.0])).unwrap();
        let want = [k * 0.01 * c, -k * 0.01 * s];
        assert!(
            (mid[0] - want[0]).hypot(mid[1] - want[1]) < 0.2 * k * 0.01,
            "{mid:?} against {want:?}"
        );
        // And it says how sure the model is: some error, less than a green's whole slope.
        assert!(
            map.sigma_mm_s2 > 0.0 && map.sigma_mm_s2 < k * 0.05,
            "{}",
            map.sigma_mm_s2
        );
    }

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

    /// A miss on a green that falls 1 % to the right of the line (+x), seen by a model that
    /// knows nothing of it: the next try from the spot aims off by where the ball stopped less
    /// where the model rolls the planned stroke, the whole break. Once the session's misses
    /// have erred no more than the strike scatters, only the model's error on the rest of the
    /// roll is taken, the break after the first rolling sample. With the cup on the model's
    /// straight line, where the model's ball drops, the try aims off by how far right of the
    /// cup the ball passed, and not along (it reached the hole).
    #[test]
    fn a_retry_aims_off_by_the_models_error_on_the_missed_stroke() {
        use crate::strategy::learned::tests::rolled_on_plane;
        let a = crate::strategy::planner::rolling_resistance_mm_s2(10.0);
        let mut model = GreenModel::new(10.0);
        let at = GreenPose {
            x_mm: 0.0,
            y_mm: 0.0,
            heading_rad: 0.0,
        };
        // Rolling at 1.8 m/s from the address along +y: a stroke launching 7/5 of it (the
        // skid takes 2/7 of a launch).
        let roll = rolled_on_plane([-0.01, 0.0], a, 1_800.0, FRAC_PI_2);
        let rest = roll.path.last().map(|p| [p.x_mm, p.y_mm]).unwrap();
        assert!(rest[0] > 100.0 && rest[1] > 2_500.0, "{rest:?}");
        let miss = |cup: [f64; 2]| Miss {
            ball_mm: [0.0; 2],
            launch: Launch {
                speed_mm_s: 1_800.0 * 7.0 / 5.0,
                direction_rad: FRAC_PI_2,
            },
            rest_mm: rest,
            cup_mm: cup,
            roll: roll.clone(),
            pose: at,
            pace: 1.0,
        };
        let mut p = LearnedPlanner::new(&mut model, at, PlannerConfig::default());
        assert_eq!(p.correction_mm([0.0; 2]), None);
        // The cup well off the line: no ball drops.
        p.misses.push(miss([3_000.0, 1_000.0]));
        let whole = p.correction_mm([0.0; 2]).unwrap();
        assert!((whole[0] - rest[0]).abs() < 2.0, "{whole:?} {rest:?}");
        // A ball addressed elsewhere is on another line.
        assert_eq!(p.correction_mm([0.0, 400.0]), None);
        let (strike, _, _) = p.model.strike();
        for i in 0..6 {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            p.model
                .note_line_error(sign * strike.speed_sigma, sign * strike.direction_sigma_rad);
        }
        let rolled_on = p.correction_mm([0.0; 2]).unwrap();
        assert!(
            rolled_on[0] > 0.2 * whole[0] && rolled_on[0] < 0.9 * whole[0],
            "{rolled_on:?} {whole:?}"
        );
        // On a flat green, a ball that rode over the hole and was slowed and turned by it is
        // compared as the roll it would have been: the flat model's error is then the same as
        // on the roll that missed the hole.
        let flat = rolled_on_plane([0.0, 0.0], a, 1_800.0, FRAC_PI_2);
        let free = flat.path.last().map(|p| [p.x_mm, p.y_mm]).unwrap();
        let mut model = GreenModel::new(10.0);
        let mut p = LearnedPlanner::new(&mut model, at, PlannerConfig::default());
        p.misses.push(Miss {
            rest_mm: free,
            roll: flat.clone(),
            ..miss([3_000.0, 1_000.0])
        });
        let missed = p.correction_mm([0.0; 2]).unwrap();
        p.misses[0].cup_mm = [0.0, 1_500.0];
        p.misses[0].rest_mm = [40.0, 2_500.0];
        let lipped = p.correction_mm([0.0; 2]).unwrap();
        assert!(
            (lipped[0] - missed[0]).hypot(lipped[1] - missed[1]) < 10.0,
            "{lipped:?} {missed:?}"
        );
        // Without the roll on, the lip's turn and the lost half metre would be taken for the
        // model's.
        p.misses[0].roll.path.clear();
        let unseen = p.correction_mm([0.0; 2]).unwrap();
        assert!(unseen[1] < missed[1] - 300.0, "{unseen:?} {missed:?}");
    }

    type RoughLearned = (
        crate::sim::SimConfig,
        SessionConfig,
        crate::strategy::learned::GreenPrior,
        crate::sim::SimCameras,
        PlannerConfig,
    );

    /// The rough green's simulator and robot, a session of the learned strategy on it, its
    /// green prior, and a small planner's search (these tests check what retries aim at, not
    /// how good a plan is).
    fn rough_learned() -> RoughLearned {
        use crate::sim::{rig_seed, GreenPreset, SimCameras, SimConfig};
        let sim = SimConfig::new(GreenPreset::Rough);
        let mut cfg = SessionConfig {
            policy: crate::session::Policy::Learned,
            ..SessionConfig::default()
        };
        crate::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
        let prior = crate::strategy::learned::GreenPrior::from_filter(&cfg.roll.filter);
        let cameras = SimCameras::new(&sim, rig_seed(5)).unwrap();
        let planner = PlannerConfig {
            speeds: 4,
            samples: 8,
            neighbours: 1,
            ..PlannerConfig::default()
        };
        (sim, cfg, prior, cameras, planner)
    }

    /// Play one hole's tries as `planner` plans them; the hole's putt records.
    fn play_hole(
        h: &mut crate::sim::SimHole,
        cfg: &SessionConfig,
        planner: &mut dyn PuttPlanner,
    ) -> Vec<crate::putt_log::PuttRecord> {
        let stop = std::sync::atomic::AtomicBool::new(false);
        let mut log = Vec::new();
        h.play_planned(
            cfg,
            1,
            &mut log,
            &mut crate::session::Quiet,
            &stop,
            Some(planner),
        )
        .unwrap();
        log
    }

    /// Across the line, where a putt passed the cup: its tracked path's nearest point to the
    /// cup, signed left of the line from where the path starts to the cup (mm).
    fn across_at_cup(r: &crate::putt_log::PuttRecord) -> Option<f64> {
        let crate::putt_log::PuttEvent::Putt(r) = &r.event else {
            return None;
        };
        let b = r.path.first()?;
        let (c, n) = (r.cup_mm, r.closest_mm);
        let d = [c.x_mm - b.x_mm, c.y_mm - b.y_mm];
        let len = d[0].hypot(d[1]);
        (len > 0.0).then(|| (-(n.x_mm - c.x_mm) * d[1] + (n.y_mm - c.y_mm) * d[0]) / len)
    }

    /// Retries on the rough green, each hole's green new to the model (per-hole greens): a try
    /// after a miss passes the cup nearer across the line than the miss did, and the misses
    /// do not keep falling on one side, as they do when a retry takes too little of what the
    /// model got wrong (a model learned from one putt is far from the green, and its error on
    /// the stroke's first metre is much of the miss).
    #[test]
    fn retries_on_a_green_new_to_the_model_close_on_the_cup() {
        use crate::sim::{hole_seed, SimHole};
        let (sim, cfg, prior, cameras, planner) = rough_learned();
        let (mut before, mut after, mut same, mut pairs) = (0.0, 0.0, 0, 0);
        for i in 0..24 {
            let seed = hole_seed(5, i);
            let mut h = SimHole::on_rig(&sim, &cameras, seed).unwrap();
            let mut model = GreenModel::with_prior(cfg.roll.filter.stimp_ft, prior);
            let mut p = LearnedPlanner::new(&mut model, h.surveyed_pose(&sim, seed), planner);
            let log = play_hole(&mut h, &cfg, &mut p);
            for w in log.windows(2) {
                let (Some(a), Some(b)) = (across_at_cup(&w[0]), across_at_cup(&w[1])) else {
                    continue;
                };
                before += a.abs();
                after += b.abs();
                if matches!(&w[1].event, crate::putt_log::PuttEvent::Putt(p) if !p.holed) {
                    pairs += 1;
                    same += usize::from(a * b > 0.0);
                }
            }
        }
        eprintln!("retries: |across| {before:.0} -> {after:.0} mm; {same} of {pairs} missed on the same side");
        assert!(after < 0.35 * before, "{after} {before}");
        assert!(pairs >= 5 && same * 3 <= pairs * 2, "{same} of {pairs}");
    }

    /// Records the notes and paces ([`Miss::pace`]) of the tries a learned planner plans.
    struct Notes<'m> {
        inner: LearnedPlanner<'m>,
        notes: Vec<String>,
        paces: Vec<f64>,
    }

    impl<'m> Notes<'m> {
        fn new(inner: LearnedPlanner<'m>) -> Self {
            Notes {
                inner,
                notes: Vec::new(),
                paces: Vec::new(),
            }
        }
    }

    impl PuttPlanner for Notes<'_> {
        fn plan(&mut self, s: &PuttSituation, cfg: &SessionConfig) -> Result<PlannedTry, String> {
            let p = self.inner.plan(s, cfg)?;
            self.notes.push(p.note.clone());
            self.paces.extend(self.inner.last.map(|l| l.pace));
            Ok(p)
        }

        fn learn(&mut self, s: &PuttSituation, p: &PlannedTry, putt: &PuttReport) {
            self.inner.learn(s, p, putt);
        }
    }

    /// Hole `i` of seed 5 on the rough green of [`rough_learned`], its green new to the model:
    /// the notes and paces of its tries.
    fn record_hole(setup: &RoughLearned, i: usize) -> (Vec<String>, Vec<f64>) {
        use crate::sim::{hole_seed, SimHole};
        let (sim, cfg, prior, cameras, planner) = setup;
        let seed = hole_seed(5, i);
        let mut h = SimHole::on_rig(sim, cameras, seed).unwrap();
        let mut model = GreenModel::with_prior(cfg.roll.filter.stimp_ft, *prior);
        let pose = h.surveyed_pose(sim, seed);
        let mut rec = Notes::new(LearnedPlanner::new(&mut model, pose, *planner));
        play_hole(&mut h, cfg, &mut rec);
        (rec.notes, rec.paces)
    }

    /// A retry is played at the pace of the miss before it, within the planner's narrow
    /// range about it and the putter table's step between strokes; a first try is not held.
    #[test]
    fn a_retry_keeps_the_pace_of_the_miss() {
        let setup = rough_learned();
        let mut retries = 0;
        let mut first = Vec::new();
        for i in 0..12 {
            let (_, paces) = record_hole(&setup, i);
            first.push(paces[0]);
            for w in paces.windows(2) {
                let r = w[1] / w[0];
                let step = 1.0 + crate::strategy::learned::STROKE_SNAP;
                assert!(
                    r > 1.0 / (RETRY_PACE_SPAN * step) && r < RETRY_PACE_SPAN * step,
                    "{:?}",
                    paces
                );
                retries += 1;
            }
        }
        assert!(retries >= 5, "{retries} retries");
        // The first tries' paces are the planner's own choice over its whole range.
        let (lo, hi) = first
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &p| (a.min(p), b.max(p)));
        assert!(hi / lo > RETRY_PACE_SPAN * RETRY_PACE_SPAN, "{first:?}");
    }

    /// After a miss the ball is returned to address, a few millimetres from where the miss
    /// was struck and far from where its roll was first seen (half a second on): the next
    /// try aims off by the model's error on the missed line.
    #[test]
    fn a_try_from_where_a_miss_was_struck_aims_off_for_it() {
        let setup = rough_learned();
        for i in 0..8 {
            let (notes, _) = record_hole(&setup, i);
            if notes.len() >= 2 {
                assert!(!notes[0].contains("aimed off"), "{:?}", notes);
                assert!(notes[1].contains("aimed off"), "{:?}", notes);
                return;
            }
        }
        panic!("none of eight holes was missed on its first try");
    }
}
