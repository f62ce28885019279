//! Putting sessions: the closed loop of find cup, aim, stroke, track, learn (seed §7–9).
//!
//! [`play_hole`] is the only place that knows the order of the steps. For each hole: find the
//! cup in both cameras and triangulate it; turn the base by θ3, re-measure and turn again to
//! fine-tune; from the distance pick the strategy, speed and pitch; set the putter
//! (ROBOTSMOVE), backswing at speed 96 to P, hold one second, swing −2P at the chosen speed;
//! wait for the ball to cross the trigger line and capture the roll — every frame through the
//! ball filter, calling the result as soon as it is sure (continuous, the default), or the
//! seed's eight snaps splined, paired, triangulated and splined again into the path; read the
//! outcome; write the putt-log record;
//! and, unless holed, turn by the feedback and putt again with the ball replaced, up to the
//! session's tries. Anything the hardware cannot do ends the hole with a log record and no
//! further motion but Stop.

pub mod hardware;
pub mod learned_planner;
pub mod play_out;
pub mod putter_calibration;
pub mod report;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use protocol::limits::check_stroke;
use thiserror::Error;

use crate::capture::CaptureMode;
use crate::putt_log::{AbortReason, HoleAborted, LogError, PuttRecord, PuttSink};
use crate::strategy::{
    aim, feedback, plan_stroke, rotate_frame, Adjustment, FeedbackConfig, PutterTable, Strategy,
    StrokeConfig, StrokePlan, MM_PER_IN, PUTTER_OFFSET_MM,
};
use crate::tracking::outcome::{analyse, HoleGeometry};
use crate::tracking::roll::{Call, RollConfig, RollHole, RollTrack, RollTracker};
use crate::tracking::{track, BallTrack, PuttOutcome, TrackingConfig};

pub use play_out::{NavStage, PlayOutConfig};

pub use hardware::{
    ArmDrive, BallFeeder, BallMiss, BaseDrive, CameraFailure, ControllerError, CupMiss,
    CupSighting, Eyes, HardwareError, LinkLoss, Refusal, Rig, Stereo,
};

/// How the session chooses its next putt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// The seed's heuristics: half-difference angle, roll correction, strategy change.
    Arnie,
    /// Every try the same as the first: the baseline feedback is measured against.
    NoFeedback,
    /// Every try planned by rolling candidate putts through the simulator's true green under
    /// the true strike scatter (simulated rigs only): the ceiling of any strategy.
    Oracle,
    /// Every try planned by rolling candidate putts through the green model learned from the
    /// session's own tracked putts.
    Learned,
}

impl Policy {
    pub fn name(self) -> &'static str {
        match self {
            Policy::Arnie => "arnie",
            Policy::NoFeedback => "no-feedback",
            Policy::Oracle => "oracle",
            Policy::Learned => "learned",
        }
    }
}

/// The putter-set pose: the steps from home that the seed's
/// `ROBOTSMOVE(X=0, Y=5, Z=-1.5, Pitch=90°, Roll=0°)` comes to for this arm.
///
/// The controllers define home so that the wrist sits at the putter-set pitch with the face
/// square (`protocol::limits`: pitch is measured from there, and ±280 steps from it the club
/// hits the base). What is left of ROBOTSMOVE is the shoulder and elbow placing the head at
/// Y = 5 in, Z = −1.5 in: [`PutterSet::default`] takes them from the arm's inverse kinematics
/// (`protocol::kinematics`), which for an arm homed at that pose are zero.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PutterSet {
    pub shoulder_steps: i32,
    pub elbow_steps: i32,
    /// Speed code of the move to the putter-set pose.
    pub speed: u8,
}

impl PutterSet {
    /// The putter-set pose of `arm` by its inverse kinematics, moved to at `speed`.
    pub fn from_kinematics(
        arm: &protocol::kinematics::AlphaII,
        speed: u8,
    ) -> Result<Self, protocol::kinematics::Unreachable> {
        let steps = arm.inverse(&protocol::kinematics::Pose::putter_set())?;
        Ok(PutterSet {
            shoulder_steps: steps[1],
            elbow_steps: steps[2],
            speed,
        })
    }
}

impl Default for PutterSet {
    fn default() -> Self {
        // The seed's arm is homed at the putter-set pose, which is inside its reach and limits,
        // so the inverse kinematics always answer (with zero steps).
        PutterSet::from_kinematics(&protocol::kinematics::AlphaII::seed(), 96).unwrap_or(
            PutterSet {
                shoulder_steps: 0,
                elbow_steps: 0,
                speed: 96,
            },
        )
    }
}

/// Everything that shapes a session apart from its hardware.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionConfig {
    pub session_id: String,
    pub policy: Policy,
    pub tries: u32,
    pub table: PutterTable,
    pub stroke: StrokeConfig,
    pub feedback: FeedbackConfig,
    pub tracking: TrackingConfig,
    /// How the rolling ball is captured: every frame (the default) or the seed's eight snaps.
    pub capture: CaptureMode,
    /// The ball filter and prediction of continuous capture (its Stimp reading is the green's).
    pub roll: RollConfig,
    pub putter_set: PutterSet,
    /// The putter head's offset right of the forearm (seed: 2.5 in).
    pub putter_offset_mm: f64,
    /// Where the ball sits at address in the base frame (before any turn): the putter offset
    /// to the right, and ahead of the base centre.
    pub ball_address_mm: [f64; 2],
    /// Backswing speed code (seed: 96).
    pub backswing_speed: u8,
    /// How long the club is held back before the swing (seed: 1 s).
    pub hold: Duration,
    /// The cup's radius: a vanished ball heading within it is holed (108 mm hole).
    pub cup_radius_mm: f64,
    /// A fine-tuning turn smaller than this is not made (the base cannot turn that little).
    pub min_turn_rad: f64,
    /// Play every hole out from where the ball lies (`play_out`) instead of returning the
    /// ball to address after a miss (`None`, the seed's way and the default).
    pub play_out: Option<PlayOutConfig>,
    /// Stereo pairs of the still cup averaged at the aimed pose (the seed takes one). Each
    /// pair's centroids carry their own sensor noise, so the cup's range, the least sure of its
    /// coordinates, is known √n times better from n of them.
    pub cup_sightings: u32,
}

impl Default for SessionConfig {
    fn default() -> Self {
        SessionConfig {
            session_id: "session".into(),
            policy: Policy::Arnie,
            tries: 3,
            table: PutterTable::shipped(),
            stroke: StrokeConfig::default(),
            feedback: FeedbackConfig::default(),
            tracking: TrackingConfig::default(),
            capture: CaptureMode::Continuous,
            roll: RollConfig::default(),
            putter_set: PutterSet::default(),
            putter_offset_mm: PUTTER_OFFSET_MM,
            ball_address_mm: [PUTTER_OFFSET_MM, 300.0],
            backswing_speed: 96,
            hold: Duration::from_secs(1),
            cup_radius_mm: protocol::golf::CUP_RADIUS_MM,
            min_turn_rad: 1e-5,
            play_out: None,
            cup_sightings: 1,
        }
    }
}

/// Why a session could not go on at all (a hole that ends early is not an error: it is
/// logged and reported in its [`HoleReport`]).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SessionError {
    #[error("cannot write the putt log: {0}")]
    Log(#[from] LogError),
}

/// One putt as the session saw it.
#[derive(Debug, Clone, PartialEq)]
pub struct PuttReport {
    pub hole: u32,
    pub try_number: u32,
    /// Horizontal distance from the base centre to the cup (the seed's D), inches.
    pub distance_in: f64,
    /// Distance from the ball at address to the cup, inches.
    pub roll_in: f64,
    pub plan: StrokePlan,
    /// The aiming turn θ3 of the hole (aim plus fine-tune), radians.
    pub theta3_rad: f64,
    /// Feedback turns made since, radians.
    pub adjustment_rad: f64,
    /// The cup in the base frame this putt was made in.
    pub cup_mm: [f64; 3],
    pub outcome: PuttOutcome,
    /// What feedback decided for the next try (None when holed or on the last try).
    pub next: Option<Adjustment>,
    /// The filtered roll, its launch and predictions (continuous capture).
    pub roll: Option<crate::putt_log::Roll>,
    /// The break a planning strategy planned for this putt (aim off the line, pace past).
    pub planned: Option<crate::putt_log::PlannedBreak>,
}

/// A hole: its putts and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct HoleReport {
    pub hole: u32,
    pub distance_in: Option<f64>,
    pub putts: Vec<PuttReport>,
    /// The try that holed the ball.
    pub holed_on: Option<u32>,
    /// Why the hole ended early, and the operator's message.
    pub aborted: Option<(AbortReason, String)>,
}

/// Hooks for what happens during a hole (printing, speaking).
pub trait SessionObserver {
    fn putt(&mut self, _report: &PuttReport) {}
    fn aborted(&mut self, _hole: u32, _reason: AbortReason, _message: &str) {}
    /// The cup found in both cameras (pixels) and triangulated (mm, base frame).
    fn cup_seen(&mut self, _hole: u32, _sighting: &CupSighting, _cup_mm: [f64; 3]) {}
    /// The ball's sightings in one putt's snaps, per camera.
    fn ball_seen(&mut self, _hole: u32, _snaps: &crate::tracking::SnapSeries) {}
    /// The prediction became confident while the ball rolled: what a caddie would call, and
    /// `after_s` seconds after the first tracked point.
    fn call(&mut self, _hole: u32, _try_number: u32, _call: &Call, _after_s: f64) {}
    /// Playing the ball where it lies: a step of the drive to the ball before stroke `stroke`.
    fn navigated(&mut self, _hole: u32, _stroke: u32, _stage: &NavStage) {}
}

/// What a planner is told before each try: the cup as the session now sees it, and the base
/// turns made since the hole began (so a planner that knows the base's pose at the start of
/// the hole knows it now).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PuttSituation {
    pub hole: u32,
    pub try_number: u32,
    /// The cup in the base frame of this try (before the planner's turn), mm.
    pub cup_mm: [f64; 3],
    /// Base turns since the hole began (aim, fine-tune and earlier tries), radians.
    pub turned_rad: f64,
    /// The ball at address, base frame, mm.
    pub ball_address_mm: [f64; 2],
    /// The base's pose in the hole frame (its pose when the hole began), by odometry: where
    /// a hole played out has driven it, and `(0, 0, turned_rad)` when the ball is returned to
    /// address.
    pub base_pose: crate::navigation::Pose,
}

/// A planned try: the turn to make, then the stroke.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedTry {
    /// Counter-clockwise base turn before the stroke, radians.
    pub turn_rad: f64,
    pub speed: u8,
    pub pitch_steps: i32,
    /// The roll the putter table gives this pitch, inches (for the log's target).
    pub target_in: f64,
    /// One line for the operator: the line and pace chosen and the odds.
    pub note: String,
    /// The line and pace as the log keeps them.
    pub planned: Option<crate::putt_log::PlannedBreak>,
    /// The slopes the planner knows on the green ahead, as their pull in the frame of the
    /// base at the stroke: the rolling ball's prediction rolls on them
    /// ([`crate::tracking::filter::predict_on`]).
    pub green_ahead: Option<std::sync::Arc<crate::tracking::filter::PullMap>>,
}

/// Plans every try of a hole (the oracle and learned strategies) in place of the seed's
/// feedback, and hears how each putt went.
pub trait PuttPlanner {
    /// Plan the next try. An error ends the hole as a refused stroke.
    fn plan(
        &mut self,
        situation: &PuttSituation,
        cfg: &SessionConfig,
    ) -> Result<PlannedTry, String>;
    /// The putt planned as `planned` from `situation` was made; `putt` is what was seen.
    fn learn(&mut self, _situation: &PuttSituation, _planned: &PlannedTry, _putt: &PuttReport) {}
}

/// An observer that does nothing.
#[derive(Debug, Default)]
pub struct Quiet;
impl SessionObserver for Quiet {}

struct HoleRun<'r, 'a> {
    rig: &'r mut Rig<'a>,
    cfg: &'r SessionConfig,
    hole: u32,
    stop: &'r AtomicBool,
}

impl HoleRun<'_, '_> {
    fn check_stop(&mut self) -> Result<(), HardwareError> {
        if self.stop.load(Ordering::SeqCst) {
            Err(HardwareError::Stopped)
        } else {
            Ok(())
        }
    }

    fn measure_cup(&mut self) -> Result<([f64; 3], CupSighting), HardwareError> {
        self.check_stop()?;
        let s = self.rig.eyes.find_cup()?;
        let p = self.rig.stereo.triangulate(s.left, s.right)?;
        Ok((p, s))
    }

    /// The still cup seen `n` times (at least once) and triangulated from the mean of the
    /// sightings that agree with the median of all of them: a frame in which the cup was not
    /// found, or something else was taken for it, adds nothing. Returns the cup, the mean
    /// sighting and how many sightings it is the mean of.
    fn measure_cup_still(&mut self, n: u32) -> Result<([f64; 3], CupSighting, u32), HardwareError> {
        let (p, first) = self.measure_cup()?;
        if n <= 1 {
            return Ok((p, first, 1));
        }
        let mut seen = vec![first];
        for _ in 1..n {
            self.check_stop()?;
            match self.rig.eyes.find_cup() {
                Ok(s) => seen.push(s),
                Err(HardwareError::CupNotFound(_)) => {}
                Err(e) => return Err(e),
            }
        }
        let (mean, n) = mean_sighting(&seen).unwrap_or((first, 1));
        let p = self.rig.stereo.triangulate(mean.left, mean.right)?;
        Ok((p, mean, n))
    }

    fn aim_at(&self, cup: [f64; 3]) -> Result<crate::strategy::Aim, HardwareError> {
        aim(cup, self.cfg.putter_offset_mm)
            .map_err(|e| HardwareError::CupNotFound(CupMiss::Unusable(e)))
    }

    fn turn(&mut self, rad: f64) -> Result<(), HardwareError> {
        self.check_stop()?;
        if rad.abs() >= self.cfg.min_turn_rad {
            self.rig.base.rotate(rad)?;
        }
        Ok(())
    }

    fn arm_step(&mut self, speed: u8, steps: [i32; 6]) -> Result<(), HardwareError> {
        self.check_stop()?;
        self.rig.arm.step(speed, steps)
    }

    /// Seed §7: the stroke. Backswing `@STEP(96, 0,0,0, P, P)`, hold, `@STEP(S, 0,0,0, −2P, −2P)`.
    /// The whole stroke is checked from the putter-set position before the backswing, so a
    /// stroke that could not finish never starts.
    fn stroke(&mut self, plan: &StrokePlan) -> Result<(), HardwareError> {
        let steps = check_stroke(
            &[0; 6],
            self.cfg.backswing_speed,
            plan.pitch_steps,
            plan.speed,
        )
        .map_err(|e| HardwareError::Refused(Refusal::Limit(e)))?;
        self.arm_step(self.cfg.backswing_speed, steps.backswing)?;
        self.check_stop()?;
        self.rig.clock.sleep(self.cfg.hold);
        self.arm_step(plan.speed, steps.swing)
    }

    /// Bring the club from the follow-through (−P) back to the putter-set pitch.
    fn recover(&mut self, plan: &StrokePlan) -> Result<(), HardwareError> {
        let p = plan.pitch_steps;
        self.arm_step(self.cfg.backswing_speed, [0, 0, 0, p, p, 0])
    }
}

/// Play one hole on `rig`, writing one putt-log record per putt (and one for a hole that ends
/// early) to `log` before anything else moves.
pub fn play_hole(
    rig: &mut Rig<'_>,
    cfg: &SessionConfig,
    hole: u32,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
) -> Result<HoleReport, SessionError> {
    play_hole_planned(rig, cfg, hole, log, observer, stop, None)
}

/// [`play_hole`] with every try planned by `planner` (when given) instead of the putter table
/// and the seed's feedback.
pub fn play_hole_planned(
    rig: &mut Rig<'_>,
    cfg: &SessionConfig,
    hole: u32,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
    planner: Option<&mut dyn PuttPlanner>,
) -> Result<HoleReport, SessionError> {
    let calibration_id = rig.stereo.calibration_id();
    let mut report = HoleReport {
        hole,
        distance_in: None,
        putts: Vec::new(),
        holed_on: None,
        aborted: None,
    };
    let mut state = AbortState::default();
    let mut run = HoleRun {
        rig,
        cfg,
        hole,
        stop,
    };
    let result = match &cfg.play_out {
        None => play_tries(
            &mut run,
            &mut report,
            &mut state,
            log,
            observer,
            &calibration_id,
            planner,
        ),
        Some(po) => play_out::play_strokes(
            &mut run,
            po,
            &mut report,
            &mut state,
            log,
            observer,
            &calibration_id,
            planner,
        ),
    };
    if let Err(e) = result {
        let ended = match e {
            HoleEnd::Log(e) => return Err(SessionError::Log(e)),
            HoleEnd::Hardware(e) => (e.abort_reason(), e.to_string()),
            HoleEnd::Aborted(reason, message) => (reason, message),
        };
        // Nothing more moves: Stop both controllers (best effort; the link may be the thing
        // that failed) and record why the hole ended.
        let _ = run.rig.arm.stop();
        let _ = run.rig.base.stop();
        let (reason, message) = ended;
        observer.aborted(hole, reason, &message);
        let record = PuttRecord::hole_aborted(
            &cfg.session_id,
            hole,
            &calibration_id,
            HoleAborted {
                try_number: state.try_number.max(1),
                reason,
                message: message.clone(),
                cup_mm: state.cup_mm.map(report::point),
                distance_in: report.distance_in,
            },
        );
        log.record(&record)?;
        report.aborted = Some((reason, message));
    }
    Ok(report)
}

#[derive(Debug, Default)]
struct AbortState {
    try_number: u32,
    cup_mm: Option<[f64; 3]>,
}

enum HoleEnd {
    Hardware(HardwareError),
    Log(LogError),
    /// Ended by the session itself (playing out: the ball left the green or cannot be
    /// reached), with the reason and the operator's message.
    Aborted(AbortReason, String),
}

impl From<HardwareError> for HoleEnd {
    fn from(e: HardwareError) -> Self {
        HoleEnd::Hardware(e)
    }
}

impl From<LogError> for HoleEnd {
    fn from(e: LogError) -> Self {
        HoleEnd::Log(e)
    }
}

fn play_tries(
    run: &mut HoleRun<'_, '_>,
    report: &mut HoleReport,
    state: &mut AbortState,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    calibration_id: &str,
    mut planner: Option<&mut dyn PuttPlanner>,
) -> Result<(), HoleEnd> {
    let cfg = run.cfg;
    // Home, then set the putter (ROBOTSMOVE).
    run.check_stop()?;
    run.rig.arm.home()?;
    let ps = cfg.putter_set;
    if ps.shoulder_steps != 0 || ps.elbow_steps != 0 {
        run.arm_step(ps.speed, [0, ps.shoulder_steps, ps.elbow_steps, 0, 0, 0])?;
    }

    // On a green without the last hole's ball in view.
    run.rig.feeder.clear_green()?;
    let (mut cup, sighting, sightings, theta3) = aim_at_cup(run, state, observer)?;
    // How well the cup is known, for the roll's holed chance: the sighting's centroid noise
    // (of a mean of `sightings`) through the triangulation, turned with the frame below.
    let mut cup_cov = {
        let stereo = run.rig.stereo;
        crate::tracking::filter::Measurement::from_stereo(
            0.0,
            [sighting.left.i_px, sighting.left.j_px],
            [sighting.right.i_px, sighting.right.j_px],
            cfg.roll.sigma_px / f64::from(sightings.max(1)).sqrt(),
            |l, r| {
                let px = |p: [f64; 2]| crate::tracking::Pixel {
                    i_px: p[0],
                    j_px: p[1],
                };
                stereo.triangulate(px(l), px(r))
            },
        )
        .map_or([[0.0; 2]; 2], |m| crate::tracking::roll::ground_cov(&m.cov))
    };
    let distance_in = cup[0].hypot(cup[1]) / MM_PER_IN;
    report.distance_in = Some(distance_in);

    let ball = [cfg.ball_address_mm[0], cfg.ball_address_mm[1], 0.0];
    let roll_in = (cup[0] - ball[0]).hypot(cup[1] - ball[1]) / MM_PER_IN;
    // The putter table's D is the seed's: from the base centre (where the stops are measured
    // from when the table is calibrated), so strategy and pitch are chosen from it.
    let mut strategy = cfg.stroke.initial_strategy(distance_in);
    let mut correction_in = 0.0;
    let mut adjustment_rad = 0.0;

    let mut turned_rad = theta3;
    for try_number in 1..=cfg.tries {
        state.try_number = try_number;
        run.check_stop()?;
        let situation = PuttSituation {
            hole: run.hole,
            try_number,
            cup_mm: cup,
            turned_rad,
            ball_address_mm: cfg.ball_address_mm,
            base_pose: crate::navigation::Pose::new(0.0, 0.0, turned_rad),
        };
        let planned = match planner.as_deref_mut() {
            Some(p) => {
                let t = p
                    .plan(&situation, cfg)
                    .map_err(|e| HardwareError::Refused(Refusal::NoPlan(e)))?;
                run.turn(t.turn_rad)?;
                turned_rad += t.turn_rad;
                adjustment_rad += t.turn_rad;
                cup = rotate_frame(cup, t.turn_rad);
                cup_cov = crate::tracking::roll::rotate_cov(cup_cov, t.turn_rad);
                state.cup_mm = Some(cup);
                Some(t)
            }
            None => None,
        };
        run.rig.feeder.place_ball()?;
        let plan = match &planned {
            Some(t) => StrokePlan {
                strategy,
                distance_in,
                target_in: t.target_in,
                speed: t.speed,
                pitch_steps: t.pitch_steps,
            },
            None => plan_stroke(
                distance_in,
                strategy,
                correction_in,
                &cfg.table,
                &cfg.stroke,
            )
            .map_err(|e| HardwareError::Refused(Refusal::NoSafeStroke(e)))?,
        };
        run.stroke(&plan)?;
        let geometry = HoleGeometry {
            start_mm: ball,
            cup_mm: cup,
            capture_radius_mm: cfg.cup_radius_mm,
            cup_cov_mm2: cup_cov,
        };
        let (track, roll) = match cfg.capture {
            CaptureMode::Snaps8 => (track_snaps(run, &plan, observer)?, None),
            CaptureMode::Continuous => {
                let ahead = planned.as_ref().and_then(|t| t.green_ahead.clone());
                let roll = track_roll(run, &plan, observer, try_number, &geometry, ahead)?;
                (roll.track.clone(), Some(roll))
            }
        };
        let outcome = analyse(&track, &geometry);
        let roll = roll.map(|r| report::roll_log(&r, &outcome));
        let holed = outcome.holed();
        let last = try_number == cfg.tries;
        let next = (!holed && !last).then(|| match cfg.policy {
            Policy::Arnie => feedback(
                &outcome,
                cup,
                distance_in,
                plan.target_in,
                plan.strategy,
                &cfg.feedback,
            ),
            Policy::NoFeedback => Adjustment {
                rotate_rad: 0.0,
                roll_correction_in: 0.0,
                strategy: plan.strategy,
                reason: "no feedback: same putt again".into(),
            },
            Policy::Oracle | Policy::Learned => Adjustment {
                rotate_rad: 0.0,
                roll_correction_in: 0.0,
                strategy: plan.strategy,
                reason: "re-plan the next putt".into(),
            },
        });
        let putt = PuttReport {
            hole: run.hole,
            try_number,
            distance_in,
            roll_in,
            plan,
            theta3_rad: theta3,
            adjustment_rad,
            cup_mm: cup,
            outcome,
            next: next.clone(),
            roll,
            planned: planned.as_ref().and_then(|t| t.planned),
        };
        let record = report::putt_record(
            cfg,
            calibration_id,
            &putt,
            &track,
            (
                sighting.threshold_left,
                sighting.threshold_right,
                run.rig.eyes.ball_threshold(),
            ),
        );
        // On stable storage before the next putt begins.
        log.record(&record)?;
        if let (Some(p), Some(t)) = (planner.as_deref_mut(), &planned) {
            p.learn(&situation, t, &putt);
        }
        observer.putt(&putt);
        report.putts.push(putt);
        if holed {
            report.holed_on = Some(try_number);
            break;
        }
        if let Some(adj) = next {
            run.turn(adj.rotate_rad)?;
            turned_rad += adj.rotate_rad;
            adjustment_rad += adj.rotate_rad;
            cup = rotate_frame(cup, adj.rotate_rad);
            cup_cov = crate::tracking::roll::rotate_cov(cup_cov, adj.rotate_rad);
            state.cup_mm = Some(cup);
            correction_in += adj.roll_correction_in;
            strategy = adj.strategy;
        }
    }
    Ok(())
}

/// A sighting within this of the median of a still cup's sightings, in every coordinate, is
/// the cup (the centroid's noise is a few tenths of a pixel; another blob is pixels away).
const SIGHTINGS_AGREE_PX: f64 = 1.0;

/// The mean of the sightings that agree with their median (the first sighting alone if none
/// do), and how many that is; `None` without any.
fn mean_sighting(seen: &[CupSighting]) -> Option<(CupSighting, u32)> {
    let first = *seen.first()?;
    let coords = |s: &CupSighting| [s.left.i_px, s.left.j_px, s.right.i_px, s.right.j_px];
    let median: Vec<f64> = (0..4)
        .map(|k| {
            let mut v: Vec<f64> = seen.iter().map(|s| coords(s)[k]).collect();
            v.sort_by(f64::total_cmp);
            let m = v.len() / 2;
            if v.len() % 2 == 1 {
                v[m]
            } else {
                0.5 * (v[m - 1] + v[m])
            }
        })
        .collect();
    let agree: Vec<[f64; 4]> = seen
        .iter()
        .map(coords)
        .filter(|c| (0..4).all(|k| (c[k] - median[k]).abs() <= SIGHTINGS_AGREE_PX))
        .collect();
    if agree.is_empty() {
        return Some((first, 1));
    }
    let n = agree.len() as f64;
    let sum = agree.iter().fold([0.0; 4], |mut a, c| {
        for k in 0..4 {
            a[k] += c[k];
        }
        a
    });
    let px = |k: usize| sum[k] / n;
    Some((
        CupSighting {
            left: crate::tracking::Pixel {
                i_px: px(0),
                j_px: px(1),
            },
            right: crate::tracking::Pixel {
                i_px: px(2),
                j_px: px(3),
            },
            ..first
        },
        u32::try_from(agree.len()).unwrap_or(u32::MAX),
    ))
}

/// Seed §7: find the cup, turn by θ3, re-measure, fine-tune. Returns the cup as seen after
/// the fine-tuning turn (the mean of [`SessionConfig::cup_sightings`] sightings), that
/// sighting, how many sightings it is the mean of, and the whole turn made (θ3, radians).
fn aim_at_cup(
    run: &mut HoleRun<'_, '_>,
    state: &mut AbortState,
    observer: &mut dyn SessionObserver,
) -> Result<([f64; 3], CupSighting, u32, f64), HoleEnd> {
    let (cup0, s0) = run.measure_cup()?;
    observer.cup_seen(run.hole, &s0, cup0);
    state.cup_mm = Some(cup0);
    let aim0 = run.aim_at(cup0)?;
    run.turn(aim0.theta3_rad)?;
    let (cup1, s1) = run.measure_cup()?;
    observer.cup_seen(run.hole, &s1, cup1);
    state.cup_mm = Some(cup1);
    let aim1 = run.aim_at(cup1)?;
    run.turn(aim1.theta3_rad)?;
    let (cup, sighting, n) = run.measure_cup_still(run.cfg.cup_sightings)?;
    observer.cup_seen(run.hole, &sighting, cup);
    state.cup_mm = Some(cup);
    Ok((cup, sighting, n, aim0.theta3_rad + aim1.theta3_rad))
}

/// The seed's eight snaps after the trigger, splined and triangulated (seed §8).
fn track_snaps(
    run: &mut HoleRun<'_, '_>,
    plan: &StrokePlan,
    observer: &mut dyn SessionObserver,
) -> Result<BallTrack, HoleEnd> {
    let snaps = run.rig.eyes.track_ball();
    // Whatever the cameras saw, the club goes back to address before anything else.
    run.recover(plan)?;
    let snaps = snaps?;
    observer.ball_seen(run.hole, &snaps);
    let stereo = run.rig.stereo;
    track(&snaps, |l, r| stereo.triangulate(l, r), &run.cfg.tracking)
        .map_err(|e| HardwareError::BallNeverSeen(BallMiss::Untracked(e)).into())
}

/// Continuous capture after the trigger, the ball filter fed frame by frame, the call made as
/// soon as the prediction is confident, then the smoothed roll.
fn track_roll(
    run: &mut HoleRun<'_, '_>,
    plan: &StrokePlan,
    observer: &mut dyn SessionObserver,
    try_number: u32,
    geometry: &HoleGeometry,
    green_ahead: Option<std::sync::Arc<crate::tracking::filter::PullMap>>,
) -> Result<RollTrack, HoleEnd> {
    let mut tracker = RollTracker::new(
        run.cfg.roll.clone(),
        RollHole {
            start_mm: geometry.start_mm,
            cup_mm: geometry.cup_mm,
            cup_radius_mm: geometry.capture_radius_mm,
            cup_cov_mm2: geometry.cup_cov_mm2,
        },
    )
    .with_green_ahead(green_ahead);
    let stereo = run.rig.stereo;
    let hole = run.hole;
    let mut first: Option<f64> = None;
    let series = run.rig.eyes.track_roll(&mut |f| {
        if f.ball.is_some() {
            first.get_or_insert(f.t_s);
        }
        if let Some(call) = tracker.push(f, |l, r| stereo.triangulate(l, r)) {
            observer.call(hole, try_number, &call, f.t_s - first.unwrap_or(f.t_s));
        }
    });
    run.recover(plan)?;
    let series = series?;
    observer.ball_seen(run.hole, &series.as_snaps());
    tracker
        .finish(series.end)
        .map_err(|e| HardwareError::BallNeverSeen(BallMiss::Untracked(e)).into())
}

/// The strategy name as the putt log spells it.
pub fn strategy_log_name(s: Strategy) -> &'static str {
    match s {
        Strategy::Approach => "approach",
        Strategy::HitHard => "hit_hard",
    }
}

#[cfg(all(test, feature = "sim"))]
#[allow(clippy::unwrap_used)]
mod tests;
