//! Playing every hole out: the ball is played where it lies, the robot drives to it between
//! strokes, up to a stroke limit.
//!
//! The first stroke is the seed's: the ball is put at address, the robot aims at the cup
//! (turn, re-measure, fine-tune) and putts. After each miss:
//!
//! 1. the ball's rest point (the tracked roll's end, base frame) goes into the hole frame —
//!    the base's pose when the hole began — through the base's odometry; a ball at rest off
//!    the green ([`PlayOutConfig::green_mm`], the green's own frame, in which the hole frame
//!    stands at [`PlayOutConfig::on_green`]) ends the hole (`left_green`);
//! 2. the robot drives to the sighting pose behind the ball on the ball–cup line
//!    (`navigation::plan_drive`: turn, roll, turn, round the ball and the cup if they are in
//!    the way);
//! 3. it finds the ball and the cup in both cameras, triangulates both, and predicts where the
//!    ball will lie against the address point once it has stepped in and aimed; while that is
//!    off by more than [`PlayOutConfig::address_tolerance_mm`] it corrects — a shallow
//!    sideways move onto the line when the base stands off it, a turn when only its heading is
//!    off — and looks again, at most [`PlayOutConfig::max_corrections`] times;
//! 4. it rolls straight in by the measured distance, so the ball is at address, aims at the
//!    cup as on the first stroke, and putts. A ball still predicted off the address point
//!    (after the last correction, up to [`PlayOutConfig::arm_reach_mm`]) is addressed with the
//!    arm: its inverse kinematics carry the putter head onto the ball, and the wrist's roll
//!    turns the face back to the stroke's line, which the waist's turn took it off; the arm
//!    returns to the putter-set pose once the roll is tracked.
//!
//! The last check of the ball, in both cameras, is from the sighting pose: at address the
//! ball is under the cameras' bottom row (the trigger line), out of their view. A ball not in
//! view there is looked for backed up and turned either way; a ball the cameras still cannot
//! find, a drive with no clear way, or a ball still off address after the corrections by more
//! than the arm can reach ends the hole (`unreachable`).
//!
//! A stroke is holed only when the ball is seen to drop (it vanishes heading into the cup) or
//! is found in the cup: a ball the tracking did not see come to rest — it never crossed the
//! trigger line, or it left the view away from the cup — is looked for (backed up over the
//! stretch short of the trigger line, and from a view of the cup and the green beyond it). A
//! ball seen there is played from where it lies; one nowhere in view is in the cup only when
//! the cup is in view and the ball was last seen near it (or never crossed the trigger line
//! short of a cup that close); otherwise the hole ends `ball_lost`, after the stroke's own
//! putt record (`ball_lost: true`, its rest point where the ball was last seen).
//!
//! On one green the hole frame stands where the base's spot was surveyed
//! ([`PlayOutConfig::on_green`]), so a ball's rest point is judged against the green's edge
//! ([`PlayOutConfig::green_mm`], the green's frame) from there.
//!
//! Each stroke is a new putt from a new spot: with the seed's strategy it is planned from its
//! own distance (the seed's feedback turns are for a putt repeated from the same spot); with a
//! [`PuttPlanner`] (oracle, learned) the planner plans it from the base's pose at address (in
//! [`PuttSituation::base_pose`]). A planner's turn off the seed's aim would move the address
//! point off the ball, so when it would move it by more than the address tolerance the base
//! backs out to the sighting pose and addresses the ball again with that turn foreseen, and
//! the planner plans again from there.

use crate::navigation::{address_pose, plan_drive, sighting_pose, DrivePlan, Leg, NavConfig};
use crate::navigation::{Obstacle, Pose};
use crate::putt_log::{AbortReason, PlayedFrom, PuttEvent, PuttSink};
use crate::strategy::{aim, plan_stroke, rotate_frame, StrokePlan, MM_PER_IN};
use crate::tracking::outcome::{analyse, HoleGeometry, PuttOutcome, PuttResult};
use crate::tracking::{BallTrack, PathPoint};

use super::{
    aim_at_cup, report, track_roll, track_snaps, AbortState, BallMiss, CaptureMode, CupMiss,
    CupSighting, HardwareError, HoleEnd, HoleReport, HoleRun, PlannedTry, PuttPlanner, PuttReport,
    PuttSituation, Refusal, SessionObserver,
};

/// How a hole is played out.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayOutConfig {
    /// The hole ends unholed after this many strokes (golf's "pick up").
    pub max_strokes: u32,
    pub nav: NavConfig,
    /// The green in its own frame, `[x_min, x_max, y_min, y_max]` mm: a ball at rest outside
    /// it has left the green. `None` when the session does not know the green's edge.
    pub green_mm: Option<[f64; 4]>,
    /// Where the hole frame (the base's pose when the hole began) stands in the green's frame
    /// of [`PlayOutConfig::green_mm`]: the identity when every hole begins at the green's
    /// origin facing +Y (a simulated per-hole green); on one green, the base's surveyed spot
    /// for this hole.
    pub on_green: Pose,
    /// The ball may lie this far from the address point (across or along the stroke), as
    /// predicted from the sighting pose, mm.
    pub address_tolerance_mm: f64,
    /// The base stands on the ball–cup line when it is within this of it, mm; further off it
    /// moves sideways before anything else.
    pub line_tolerance_mm: f64,
    /// Corrections from the sighting pose; after the last the robot steps in if the ball is
    /// predicted within [`PlayOutConfig::accept_mm`], else gives it up as unreachable.
    pub max_corrections: u32,
    /// The most a ball may be predicted off address after the last correction, mm (well
    /// within the 20 mm a putter face's centre can be off the ball's centre), when the arm
    /// does not address it ([`PlayOutConfig::arm_reach_mm`] 0).
    pub accept_mm: f64,
    /// A ball predicted off the address point by more than
    /// [`PlayOutConfig::address_tolerance_mm`] once the base has stepped in — up to this far
    /// after the last correction — is addressed with the arm rather than the base alone: the
    /// waist, shoulder and elbow carry the putter head onto it (`AlphaII::address_pose`) and
    /// the wrist's roll turns the face back to the stroke's line, which the waist's turn
    /// took it off. mm; 0: never. A ball's radius (21.3 mm) and a little: further off, the
    /// base stands wrongly, and the arm's turned swing would need a large roll.
    pub arm_reach_mm: f64,
    /// The steepest angle of a sideways correction to the heading, radians: shallow, so the
    /// turns are small (a turn's error grows with its size).
    pub sideways_angle_rad: f64,
    /// Looking for a ball the stroke's tracking did not see come to rest: the robot stands
    /// where its cameras see the cup this far ahead of the address point, on the stroke's
    /// line, mm. With the simulated rig's cameras (550 mm up, tipped 16° down, ±14.8° by
    /// ±19.4° of view: `firmware-sim`'s camera rig) the ground is in view from about 1 m
    /// ahead of the base out to metres beyond, and about ±0.5 m either side at the cup: the
    /// cup and the green from ~0.8 m short of it on out.
    pub search_back_mm: f64,
    /// A ball nowhere in the search view, with the cup in it, is in the cup only if it was
    /// last seen within this of the cup's centre, mm; else it is lost.
    pub drop_radius_mm: f64,
    /// A ball not in view from the sighting pose is looked for with the base turned this far
    /// either way, radians (a little under the cameras' half-width of view, so the views
    /// overlap).
    pub scan_rad: f64,
    /// How far the base backs up to look for a ball not in view from the sighting pose, mm.
    pub scan_back_mm: f64,
}

impl Default for PlayOutConfig {
    fn default() -> Self {
        PlayOutConfig {
            max_strokes: 6,
            nav: NavConfig::default(),
            green_mm: None,
            on_green: Pose::default(),
            address_tolerance_mm: 4.0,
            line_tolerance_mm: 2.0,
            max_corrections: 4,
            accept_mm: 10.0,
            arm_reach_mm: 25.0,
            sideways_angle_rad: 20f64.to_radians(),
            search_back_mm: 1500.0,
            drop_radius_mm: 300.0,
            scan_rad: 15f64.to_radians(),
            scan_back_mm: 500.0,
        }
    }
}

/// A step of the drive to the ball, for observers (poses in the hole frame, by odometry).
#[derive(Debug, Clone, PartialEq)]
pub enum NavStage {
    /// The planned drive to the sighting pose is done.
    Drove { plan: DrivePlan, pose: Pose },
    /// The ball and the cup seen from the sighting pose (base frame, mm), and the ball's
    /// predicted offset from the address point after stepping in and aiming (across, along).
    Sighted {
        ball_mm: [f64; 3],
        cup_mm: [f64; 3],
        predicted_offset_mm: [f64; 2],
        corrections: u32,
    },
    /// A correction made (the legs driven).
    Corrected { legs: Vec<Leg>, pose: Pose },
    /// Stepped in: the ball should be at address.
    Addressed { pose: Pose },
    /// The ball predicted `offset_mm` (right, ahead; base frame) off the address point, the
    /// arm moved by `steps` (from the putter-set pose) to address it where it lies.
    ArmAddressed {
        offset_mm: [f64; 2],
        steps: [i32; 6],
    },
    /// Aimed at the cup from address: the pose the stroke is played from.
    Aimed { pose: Pose },
    /// Looked for a ball the stroke's tracking did not see come to rest: from `pose`, the
    /// ball seen there (base frame, mm) if it was, and whether the cup was.
    Searched {
        pose: Pose,
        ball_mm: Option<[f64; 3]>,
        cup_seen: bool,
    },
}

fn unreachable(message: String) -> HoleEnd {
    HoleEnd::Aborted(AbortReason::Unreachable, message)
}

/// Turn, keeping the odometry pose.
fn turn(run: &mut HoleRun<'_, '_>, pose: &mut Pose, rad: f64) -> Result<(), HoleEnd> {
    run.turn(rad)?;
    if rad.abs() >= run.cfg.min_turn_rad {
        *pose = pose.turned(rad);
    }
    Ok(())
}

fn drive(run: &mut HoleRun<'_, '_>, pose: &mut Pose, mm: f64) -> Result<(), HoleEnd> {
    run.check_stop()?;
    if !mm.is_finite() {
        return Err(HardwareError::Refused(Refusal::Drive(mm)).into());
    }
    run.rig.base.translate(mm)?;
    *pose = pose.driven(mm);
    Ok(())
}

fn drive_legs(run: &mut HoleRun<'_, '_>, pose: &mut Pose, legs: &[Leg]) -> Result<(), HoleEnd> {
    for leg in legs {
        match *leg {
            Leg::Turn(r) => turn(run, pose, r)?,
            Leg::Drive(d) => drive(run, pose, d)?,
        }
    }
    Ok(())
}

/// The ball and the cup in both cameras, triangulated (base frame).
type Sight = ([f64; 3], [f64; 3], CupSighting);

fn sight(run: &mut HoleRun<'_, '_>) -> Result<Option<Sight>, HoleEnd> {
    let Some(ball) = find_ball(run)? else {
        return Ok(None);
    };
    let (cup, seen) = run.measure_cup()?;
    Ok(Some((ball, cup, seen)))
}

/// The ball in both cameras, triangulated (base frame), if they see it.
fn find_ball(run: &mut HoleRun<'_, '_>) -> Result<Option<[f64; 3]>, HoleEnd> {
    run.check_stop()?;
    let Some((l, r)) = run.rig.eyes.find_ball()? else {
        return Ok(None);
    };
    Ok(Some(run.rig.stereo.triangulate(l, r)?))
}

/// [`sight`], and when the ball is not in view, look for it: backed up by
/// [`PlayOutConfig::scan_back_mm`] (a ball short of where it was believed to lie — a long
/// roll's rest point is off by a tenth of a metre or more — is under the cameras' bottom
/// row), then from there with the base turned [`PlayOutConfig::scan_rad`] left and right. A
/// ball found turned is put in the frame of the heading the turns began from, which the base
/// turns back to (the cup lies ahead there) to measure the cup.
fn sight_or_scan(
    run: &mut HoleRun<'_, '_>,
    po: &PlayOutConfig,
    pose: &mut Pose,
) -> Result<Option<Sight>, HoleEnd> {
    if let Some(s) = sight(run)? {
        return Ok(Some(s));
    }
    drive(run, pose, -po.scan_back_mm)?;
    if let Some(s) = sight(run)? {
        return Ok(Some(s));
    }
    let start = *pose;
    let mut found = None;
    for t in [po.scan_rad, -2.0 * po.scan_rad] {
        turn(run, pose, t)?;
        if let Some(b) = find_ball(run)? {
            let p = start.to_local(pose.to_frame([b[0], b[1]]));
            found = Some([p[0], p[1], b[2]]);
            break;
        }
    }
    let back = crate::navigation::wrap(start.heading_rad - pose.heading_rad);
    turn(run, pose, back)?;
    let Some(ball) = found else {
        return Ok(None);
    };
    let (cup, seen) = run.measure_cup()?;
    Ok(Some((ball, cup, seen)))
}

/// What the approach leaves the stroke: the ball as last seen (hole frame), and the cup where
/// the sighting pose's view puts it once stepped in (base frame) with that sighting.
struct Approached {
    ball_frame: [f64; 2],
    cup_at_address: [f64; 3],
    cup_sighting: CupSighting,
}

/// Where the ball will lie against the address point (across, along the stroke; mm) if the
/// base, now seeing `ball` and `cup` (base frame), rolls straight ahead by `step_mm`, turns by
/// the seed's aim at the cup, and then by `extra_rad` (a planner's line off the cup).
fn predicted_offset(
    ball: [f64; 3],
    cup: [f64; 3],
    step_mm: f64,
    address: [f64; 2],
    offset_mm: f64,
    extra_rad: f64,
) -> Option<[f64; 2]> {
    let at = Pose::default().driven(step_mm);
    let c = at.to_local([cup[0], cup[1]]);
    let turn = aim([c[0], c[1], cup[2]], offset_mm).ok()?.theta3_rad;
    let b = at.turned(turn + extra_rad).to_local([ball[0], ball[1]]);
    Some([b[0] - address[0], b[1] - address[1]])
}

/// The step in that brings the ball level with the address point, and the offset left.
fn step_in(
    ball: [f64; 3],
    cup: [f64; 3],
    address: [f64; 2],
    offset_mm: f64,
    extra_rad: f64,
) -> Option<(f64, [f64; 2])> {
    let mut step = ball[1] - address[1];
    let mut off = predicted_offset(ball, cup, step, address, offset_mm, extra_rad)?;
    for _ in 0..3 {
        step += off[1];
        off = predicted_offset(ball, cup, step, address, offset_mm, extra_rad)?;
    }
    Some((step, off))
}

/// The pose to stand in before the aim at the cup so that, aimed (by the seed's aim, with the
/// putter `offset_mm` right of the base centre) and then turned `extra_rad` more, the base has
/// the ball at address: facing the heading the aim will leave it at, from where that heading
/// and the extra turn put the address point on the ball. With no extra turn this is the
/// seed's address pose on the ball–cup line; else it is found by fixed-point iteration from
/// there (the aim's heading moves by a fraction of the extra turn).
fn wanted_address(
    ball: [f64; 2],
    cup: [f64; 2],
    address: [f64; 2],
    offset_mm: f64,
    extra_rad: f64,
) -> Option<Pose> {
    let mut p = address_pose(ball, cup, address)?;
    if extra_rad == 0.0 {
        return Some(p);
    }
    for _ in 0..8 {
        let a = Pose::new(0.0, 0.0, p.heading_rad + extra_rad).to_frame(address);
        let at = Pose::new(ball[0] - a[0], ball[1] - a[1], p.heading_rad);
        let c = at.to_local(cup);
        let t = aim([c[0], c[1], 0.0], offset_mm).ok()?.theta3_rad;
        p = at.turned(t);
    }
    Some(p)
}

/// What the base must not drive over: the ball and the cup, each with its clearance.
fn obstacles(po: &PlayOutConfig, ball: [f64; 2], cup: [f64; 2]) -> [Obstacle; 2] {
    [
        Obstacle {
            what: "ball",
            centre_mm: ball,
            radius_mm: po.nav.ball_radius_mm,
        },
        Obstacle {
            what: "cup",
            centre_mm: cup,
            radius_mm: po.nav.cup_radius_mm,
        },
    ]
}

/// Drive from `pose` to address the ball believed at `ball` (hole frame), cup at `cup`, and
/// check it there. Returns the ball's position as last seen (hole frame).
fn approach(
    run: &mut HoleRun<'_, '_>,
    po: &PlayOutConfig,
    pose: &mut Pose,
    stroke: u32,
    (ball, cup): ([f64; 2], [f64; 2]),
    extra_rad: f64,
    observer: &mut dyn SessionObserver,
) -> Result<Approached, HoleEnd> {
    let cfg = run.cfg;
    let address = cfg.ball_address_mm;
    let addr =
        wanted_address(ball, cup, address, cfg.putter_offset_mm, extra_rad).ok_or_else(|| {
            unreachable(format!(
                "the ball at ({:.0}, {:.0}) mm lies on the cup's centre",
                ball[0], ball[1]
            ))
        })?;
    let goal = sighting_pose(addr, po.nav.sighting_back_mm);
    let plan = plan_drive(*pose, goal, &obstacles(po, ball, cup), &po.nav)
        .map_err(|e| unreachable(format!("cannot drive to the ball: {e}")))?;
    drive_legs(run, pose, &plan.legs)?;
    observer.navigated(run.hole, stroke, &NavStage::Drove { plan, pose: *pose });
    settle(run, po, pose, stroke, ball, extra_rad, observer)
}

/// From near the sighting pose of the ball believed at `ball` (hole frame): find the ball and
/// the cup, correct until the ball is predicted at address, and step in.
fn settle(
    run: &mut HoleRun<'_, '_>,
    po: &PlayOutConfig,
    pose: &mut Pose,
    stroke: u32,
    ball: [f64; 2],
    extra_rad: f64,
    observer: &mut dyn SessionObserver,
) -> Result<Approached, HoleEnd> {
    let cfg = run.cfg;
    let address = cfg.ball_address_mm;
    let mut corrections = 0;
    loop {
        let Some((b, c, seen)) = sight_or_scan(run, po, pose)? else {
            let at = pose.to_local(ball);
            return Err(unreachable(format!(
                "the ball is not in both cameras' view: expected {:.0} mm ahead, {:.0} mm right \
                 of the base",
                at[1], at[0]
            )));
        };
        let seen_ball = pose.to_frame([b[0], b[1]]);
        let (step, off) =
            step_in(b, c, address, cfg.putter_offset_mm, extra_rad).ok_or_else(|| {
                unreachable(format!(
                    "the cup at ({:.0}, {:.0}) mm cannot be aimed at from the ball",
                    c[0], c[1]
                ))
            })?;
        observer.navigated(
            run.hole,
            stroke,
            &NavStage::Sighted {
                ball_mm: b,
                cup_mm: c,
                predicted_offset_mm: off,
                corrections,
            },
        );
        let worst = off[0].abs().max(off[1].abs());
        let last = corrections == po.max_corrections;
        let accept = po.accept_mm.max(po.arm_reach_mm);
        let good = worst <= po.address_tolerance_mm || (last && worst <= accept);
        if good && step > 0.0 {
            drive(run, pose, step)?;
            observer.navigated(run.hole, stroke, &NavStage::Addressed { pose: *pose });
            return Ok(Approached {
                ball_frame: seen_ball,
                cup_at_address: [c[0], c[1] - step, c[2]],
                cup_sighting: seen,
            });
        }
        if last {
            return Err(unreachable(format!(
                "the ball is still {:.1} mm across and {:.1} mm along from address after {} \
                 corrections",
                off[0], off[1], corrections
            )));
        }
        corrections += 1;
        // The sighting pose as now seen, in the base frame.
        let want = wanted_address(
            [b[0], b[1]],
            [c[0], c[1]],
            address,
            cfg.putter_offset_mm,
            extra_rad,
        )
        .map(|a| sighting_pose(a, po.nav.sighting_back_mm))
        .ok_or_else(|| unreachable("the ball lies on the cup's centre".into()))?;
        let (s, co) = want.heading_rad.sin_cos();
        // Signed distance of the base centre from the wanted line (+ = right of it), and
        // where along it the base stands.
        let right = [co, s];
        let fwd = want.forward();
        let across = -(want.x_mm * right[0] + want.y_mm * right[1]);
        let along = -(want.x_mm * fwd[0] + want.y_mm * fwd[1]);
        let legs = if across.abs() > po.line_tolerance_mm {
            // Back onto the line at a shallow angle.
            let back = across.abs() / po.sideways_angle_rad.tan();
            let target = want.driven(along - back);
            let local = plan_drive(
                Pose::default(),
                target,
                &obstacles(po, [b[0], b[1]], [c[0], c[1]]),
                &po.nav,
            )
            .map_err(|e| unreachable(format!("cannot correct onto the line: {e}")))?;
            local.legs
        } else {
            vec![Leg::Turn(want.heading_rad)]
        };
        drive_legs(run, pose, &legs)?;
        observer.navigated(run.hole, stroke, &NavStage::Corrected { legs, pose: *pose });
    }
}

/// Drive to the ball lying at `lie` (ball, cup; hole frame) — or with `resettle`, look for it
/// from where the base stands, near its sighting pose — check it, step in and aim at the cup,
/// foreseeing a further turn of `extra_rad` after the aim. Returns the cup (base frame, after aiming), its sighting, and the ball as last seen
/// (hole frame).
#[allow(clippy::too_many_arguments)]
fn address_ball(
    run: &mut HoleRun<'_, '_>,
    po: &PlayOutConfig,
    pose: &mut Pose,
    stroke: u32,
    lie: ([f64; 2], [f64; 2]),
    extra_rad: f64,
    resettle: bool,
    state: &mut AbortState,
    observer: &mut dyn SessionObserver,
) -> Result<([f64; 3], CupSighting, [f64; 2], f64), HoleEnd> {
    let a = if resettle {
        settle(run, po, pose, stroke, lie.0, extra_rad, observer)?
    } else {
        approach(run, po, pose, stroke, lie, extra_rad, observer)?
    };
    let (cup, sighting, _, theta3) = match aim_at_cup(run, state, observer) {
        Ok(aimed) => aimed,
        // From address a cup closer than the cameras' bottom row is out of their view: aim at
        // it as seen from the sighting pose.
        Err(HoleEnd::Hardware(HardwareError::CupNotFound(CupMiss::NotSeen(_)))) => {
            let turn = run.aim_at(a.cup_at_address)?.theta3_rad;
            run.turn(turn)?;
            let cup = rotate_frame(a.cup_at_address, turn);
            state.cup_mm = Some(cup);
            (cup, a.cup_sighting, 1, turn)
        }
        Err(e) => return Err(e),
    };
    *pose = pose.turned(theta3);
    observer.navigated(run.hole, stroke, &NavStage::Aimed { pose: *pose });
    Ok((cup, sighting, a.ball_frame, theta3))
}

/// Drive the rig's base from `pose` (hole frame, odometry) to the ball believed at `ball` with
/// the cup at `cup` (hole frame), check it from the sighting pose, step in and aim: what
/// happens before every stroke but the first when a hole is played out. `pose` ends where
/// odometry puts the base. Returns why the ball could not be addressed, if it could not.
#[allow(clippy::too_many_arguments)]
pub fn drive_to_address(
    rig: &mut super::Rig<'_>,
    cfg: &super::SessionConfig,
    po: &PlayOutConfig,
    pose: &mut Pose,
    ball: [f64; 2],
    cup: [f64; 2],
    observer: &mut dyn SessionObserver,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<(), (AbortReason, String)> {
    let mut run = HoleRun {
        rig,
        cfg,
        hole: 0,
        stop,
    };
    let mut state = AbortState::default();
    let lie = (ball, cup);
    match address_ball(&mut run, po, pose, 2, lie, 0.0, false, &mut state, observer) {
        Ok(_) => Ok(()),
        Err(HoleEnd::Hardware(e)) => Err((e.abort_reason(), e.to_string())),
        Err(HoleEnd::Aborted(r, m)) => Err((r, m)),
        Err(HoleEnd::Log(e)) => Err((AbortReason::Fault, e.to_string())),
    }
}

/// Where a ball the stroke's tracking did not see come to rest turned out to be.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Found {
    /// Seen lying here (the stroke's base frame, mm).
    Lies([f64; 3]),
    /// Nowhere on the green in view about the cup it was last seen near: in the cup.
    InCup,
}

/// Look for the ball after a stroke whose tracking did not see it come to rest: one that never
/// crossed the trigger line (`short`: it stopped under the cameras' bottom row, or dropped
/// into a cup that close) or one that vanished from view without heading into the cup.
/// `last_seen` and `cup` are in the stroke's base frame, `stroke_pose` is that frame in the
/// hole frame.
///
/// The views, in order: for a short ball, backing up by the sighting distance, which brings
/// the whole stretch from the address point to the trigger line into view; then the cup view,
/// the pose on the stroke's line from which the cameras see the cup
/// [`PlayOutConfig::search_back_mm`] beyond the address point (the green from short of the
/// cup to metres past it). A ball seen in a view lies where it is seen. A ball in none of
/// them is in the cup only when the cup view saw the cup and the ball was last seen within
/// [`PlayOutConfig::drop_radius_mm`] of it; otherwise it is lost (`ball_lost`) — never counted
/// holed for not being seen.
#[allow(clippy::too_many_arguments)]
fn search(
    run: &mut HoleRun<'_, '_>,
    po: &PlayOutConfig,
    pose: &mut Pose,
    stroke_pose: Pose,
    (last_seen, cup): ([f64; 3], [f64; 3]),
    short: bool,
    stroke: u32,
    observer: &mut dyn SessionObserver,
) -> Result<Found, HoleEnd> {
    let in_stroke_frame = |pose: &Pose, b: [f64; 3]| {
        let p = stroke_pose.to_local(pose.to_frame([b[0], b[1]]));
        [p[0], p[1], b[2]]
    };
    if short {
        drive(run, pose, -po.nav.sighting_back_mm)?;
        let (seen, cup_seen) = look(run, pose, stroke, observer)?;
        if let Some(b) = seen {
            return Ok(Found::Lies(in_stroke_frame(pose, b)));
        }
        // The trigger line is nearer the stroke pose than the sighting distance (from the
        // sighting pose the cameras see the ball that far ahead), so a ball that never
        // crossed it and is nowhere from the address point to beyond the cup has dropped —
        // when the cup itself is short of that distance and in view.
        let reach = run.cfg.ball_address_mm[1] + po.nav.sighting_back_mm;
        if cup_seen && cup[1] <= reach {
            return Ok(Found::InCup);
        }
    }
    // The cup view: a ball lying at the cup, putted along the stroke's line, seen from
    // `search_back_mm` behind its address pose.
    let cup_h = stroke_pose.to_frame([cup[0], cup[1]]);
    let start_h = stroke_pose.to_frame(run.cfg.ball_address_mm);
    let line = [cup_h[0] - start_h[0], cup_h[1] - start_h[1]];
    let len = line[0].hypot(line[1]);
    let dir = if len > 1.0 {
        [line[0] / len, line[1] / len]
    } else {
        stroke_pose.forward()
    };
    let seen_h = stroke_pose.to_frame([last_seen[0], last_seen[1]]);
    let view = address_pose(
        cup_h,
        [cup_h[0] + dir[0], cup_h[1] + dir[1]],
        run.cfg.ball_address_mm,
    )
    .map(|a| sighting_pose(a, po.search_back_mm))
    .ok_or_else(|| unreachable("no line to look along for the ball".into()))?;
    let obstacles = [
        Obstacle {
            what: "cup",
            centre_mm: cup_h,
            radius_mm: po.nav.cup_radius_mm,
        },
        Obstacle {
            what: "ball",
            centre_mm: seen_h,
            radius_mm: po.nav.ball_radius_mm,
        },
    ];
    let lost = |why: String| HoleEnd::Aborted(AbortReason::BallLost, why);
    let plan = plan_drive(*pose, view, &obstacles, &po.nav).map_err(|e| {
        lost(format!(
            "the ball was not seen to stop, and cannot look for it: {e}"
        ))
    })?;
    drive_legs(run, pose, &plan.legs)?;
    let (seen, cup_seen) = look(run, pose, stroke, observer)?;
    if let Some(b) = seen {
        return Ok(Found::Lies(in_stroke_frame(pose, b)));
    }
    let from_cup = (last_seen[0] - cup[0]).hypot(last_seen[1] - cup[1]);
    if cup_seen && from_cup <= po.drop_radius_mm {
        return Ok(Found::InCup);
    }
    Err(lost(format!(
        "the ball was last seen {:.0} mm from the cup and is nowhere in view of it{}",
        from_cup,
        if cup_seen { "" } else { " (nor is the cup)" }
    )))
}

/// The point `rest` of the hole frame on the green (the green's frame) if it lies off the
/// green's edge ([`PlayOutConfig::green_mm`], with the hole frame at
/// [`PlayOutConfig::on_green`]); `None` when it is on the green or the edge is not known.
fn off_green(po: &PlayOutConfig, rest: [f64; 2]) -> Option<[f64; 2]> {
    let [x0, x1, y0, y1] = po.green_mm?;
    let g = po.on_green.to_frame(rest);
    (!(x0..=x1).contains(&g[0]) || !(y0..=y1).contains(&g[1])).then_some(g)
}

/// The arm's move (steps from the putter-set pose, `putter_set`) that addresses a ball lying
/// `off_mm` (right, ahead; base frame) from the address point `address` and sends it towards
/// `target` (base frame): [`AlphaII::address_pose`] puts the head on the ball, its swing
/// turned with the waist, and the wrist's roll turns the face by what is left between that
/// swing and the line from the ball to the target (the face angle turns the launch as the
/// roll turns the face: positive, left). Refused with the joint or reach that stops it.
///
/// [`AlphaII::address_pose`]: protocol::kinematics::AlphaII::address_pose
fn arm_address(
    putter_set: &super::PutterSet,
    address: [f64; 2],
    off_mm: [f64; 2],
    target: [f64; 2],
) -> Result<[i32; 6], protocol::kinematics::Unreachable> {
    let arm = protocol::kinematics::AlphaII::seed();
    let a = arm.address_pose(off_mm)?;
    let ball = [address[0] + off_mm[0], address[1] + off_mm[1]];
    let line = crate::navigation::heading_of([target[0] - ball[0], target[1] - ball[1]]);
    let swing = crate::navigation::wrap(a.angles.waist - arm.home.waist);
    let face = crate::navigation::wrap(line - swing);
    let q = protocol::kinematics::JointAngles {
        roll: a.angles.roll + face,
        ..a.angles
    };
    let mut steps = arm.steps(&q)?;
    steps[1] -= putter_set.shoulder_steps;
    steps[2] -= putter_set.elbow_steps;
    Ok(steps)
}

/// A search's verdict, with a ball it could not find (`ball_lost`) taken out as `None` and
/// its reason kept in `lost`: the stroke is logged before the hole ends.
fn found_or_lost(
    found: Result<Found, HoleEnd>,
    lost: &mut Option<String>,
) -> Result<Option<Found>, HoleEnd> {
    match found {
        Ok(f) => Ok(Some(f)),
        Err(HoleEnd::Aborted(AbortReason::BallLost, why)) => {
            *lost = Some(why);
            Ok(None)
        }
        Err(e) => Err(e),
    }
}

/// An outcome read from a path whose ball was then not found: lost, with no rest point.
fn lost_at(o: PuttOutcome) -> PuttOutcome {
    PuttOutcome {
        result: PuttResult::Lost,
        rest_mm: None,
        rest_distance_mm: None,
        along_mm: None,
        ..o
    }
}

/// Look from `pose` during a search: the ball if the cameras find it, else whether the cup is
/// in view; the look is reported to the observer.
fn look(
    run: &mut HoleRun<'_, '_>,
    pose: &Pose,
    stroke: u32,
    observer: &mut dyn SessionObserver,
) -> Result<(Option<[f64; 3]>, bool), HoleEnd> {
    let seen = find_ball(run)?;
    let cup_seen = seen.is_none() && cup_in_view(run)?;
    observer.navigated(
        run.hole,
        stroke,
        &NavStage::Searched {
            pose: *pose,
            ball_mm: seen,
            cup_seen,
        },
    );
    Ok((seen, cup_seen))
}

/// Whether both cameras find the cup from here.
fn cup_in_view(run: &mut HoleRun<'_, '_>) -> Result<bool, HoleEnd> {
    match run.measure_cup() {
        Ok(_) => Ok(true),
        Err(HardwareError::CupNotFound(_)) => Ok(false),
        Err(e) => Err(e.into()),
    }
}

/// Play the hole out: the first stroke from address, every further one from where the ball
/// lies, until it is holed, the stroke limit, or the ball cannot be played.
#[allow(clippy::too_many_arguments)]
pub(super) fn play_strokes(
    run: &mut HoleRun<'_, '_>,
    po: &PlayOutConfig,
    hole_report: &mut HoleReport,
    state: &mut AbortState,
    log: &mut dyn PuttSink,
    observer: &mut dyn SessionObserver,
    calibration_id: &str,
    mut planner: Option<&mut dyn PuttPlanner>,
) -> Result<(), HoleEnd> {
    let cfg = run.cfg;
    run.check_stop()?;
    run.rig.arm.home()?;
    let ps = cfg.putter_set;
    if ps.shoulder_steps != 0 || ps.elbow_steps != 0 {
        run.arm_step(ps.speed, [0, ps.shoulder_steps, ps.elbow_steps, 0, 0, 0])?;
    }
    let address = cfg.ball_address_mm;
    // The base's pose in the hole frame, from its odometry.
    let mut pose = Pose::default();
    // Where the ball and the cup were last seen, hole frame.
    let mut lie: Option<([f64; 2], [f64; 2])> = None;

    for stroke in 1..=po.max_strokes {
        state.try_number = stroke;
        // On the first stroke the ball is put at address after aiming (and the planner's
        // turn), as the seed does.
        let (mut cup, mut sighting, mut ball_frame, mut theta3) = match lie {
            None => {
                let (cup, sighting, _, theta3) = aim_at_cup(run, state, observer)?;
                pose = pose.turned(theta3);
                (cup, sighting, pose.to_frame(address), theta3)
            }
            Some(l) => address_ball(run, po, &mut pose, stroke, l, 0.0, false, state, observer)?,
        };
        // A planner plans the stroke from where the base stands at address; its turn off the
        // seed's aim moves the address point over the green, so a turn that would take it off
        // the ball sends the base back to the sighting pose to address the ball again with
        // that turn foreseen, and the stroke is planned again from there.
        let mut planned: Option<(PuttSituation, PlannedTry)> = None;
        if let Some(p) = planner.as_deref_mut() {
            let lever = address[0].hypot(address[1]);
            let mut foreseen = 0.0;
            for pass in 0..2 {
                run.check_stop()?;
                let situation = PuttSituation {
                    hole: run.hole,
                    try_number: stroke,
                    cup_mm: cup,
                    turned_rad: pose.heading_rad,
                    ball_address_mm: address,
                    base_pose: pose,
                };
                let t = p
                    .plan(&situation, cfg)
                    .map_err(|e| HardwareError::Refused(Refusal::NoPlan(e)))?;
                let off_mm = (t.turn_rad - foreseen).abs() * lever;
                if let (Some(l), 0) = (lie, pass) {
                    if off_mm > po.address_tolerance_mm {
                        foreseen = t.turn_rad;
                        drive(run, &mut pose, -po.nav.sighting_back_mm)?;
                        let lie = (ball_frame, l.1);
                        (cup, sighting, ball_frame, theta3) = address_ball(
                            run, po, &mut pose, stroke, lie, foreseen, true, state, observer,
                        )?;
                        continue;
                    }
                }
                turn(run, &mut pose, t.turn_rad)?;
                cup = rotate_frame(cup, t.turn_rad);
                state.cup_mm = Some(cup);
                planned = Some((situation, t));
                break;
            }
        }
        if lie.is_none() {
            run.check_stop()?;
            run.rig.feeder.place_ball()?;
            ball_frame = pose.to_frame(address);
        }
        // A ball the base's corrections left off the address point is addressed with the
        // arm, its face rolled to the stroke's line: the line from the address point, ahead
        // to the cup's distance.
        let mut start = address;
        let mut arm_moved: Option<[i32; 6]> = None;
        if lie.is_some() && po.arm_reach_mm > 0.0 {
            let b = pose.to_local(ball_frame);
            let off = [b[0] - address[0], b[1] - address[1]];
            if off[0].abs().max(off[1].abs()) > po.address_tolerance_mm {
                let reach = (cup[0] - address[0]).hypot(cup[1] - address[1]);
                let target = [address[0], address[1] + reach];
                let steps = arm_address(&cfg.putter_set, address, off, target).map_err(|e| {
                    unreachable(format!(
                        "the ball is {:.1} mm across and {:.1} mm along from address, and the \
                         arm cannot address it: {e}",
                        off[0], off[1]
                    ))
                })?;
                run.check_stop()?;
                run.arm_step(cfg.putter_set.speed, steps)?;
                observer.navigated(
                    run.hole,
                    stroke,
                    &NavStage::ArmAddressed {
                        offset_mm: off,
                        steps,
                    },
                );
                arm_moved = Some(steps);
                start = b;
            }
        }
        let ball_at_address = [start[0], start[1], 0.0];
        let distance_in = cup[0].hypot(cup[1]) / MM_PER_IN;
        if stroke == 1 {
            hole_report.distance_in = Some(distance_in);
        }
        let roll_in = (cup[0] - start[0]).hypot(cup[1] - start[1]) / MM_PER_IN;
        let strategy = cfg.stroke.initial_strategy(distance_in);
        let plan = match &planned {
            Some((_, t)) => StrokePlan {
                strategy,
                distance_in,
                target_in: t.target_in,
                speed: t.speed,
                pitch_steps: t.pitch_steps,
            },
            None => plan_stroke(distance_in, strategy, 0.0, &cfg.table, &cfg.stroke)
                .map_err(|e| HardwareError::Refused(Refusal::NoSafeStroke(e)))?,
        };
        run.stroke(&plan)?;
        let geometry = HoleGeometry {
            start_mm: ball_at_address,
            cup_mm: cup,
            capture_radius_mm: cfg.cup_radius_mm,
            // The cup here is carried from the sighting pose through the drive, whose error is
            // not propagated: taken as exact.
            cup_cov_mm2: [[0.0; 2]; 2],
        };
        let stroke_pose = pose;
        let tracked = match cfg.capture {
            CaptureMode::Snaps8 => track_snaps(run, &plan, observer).map(|t| (t, None)),
            CaptureMode::Continuous => {
                let ahead = planned.as_ref().and_then(|(_, t)| t.green_ahead.clone());
                track_roll(run, &plan, observer, stroke, &geometry, ahead)
                    .map(|roll| (roll.track.clone(), Some(roll)))
            }
        };
        // The arm back at the putter-set pose before the base moves again.
        if let Some(steps) = arm_moved {
            run.arm_step(cfg.putter_set.speed, steps.map(|s| -s))?;
        }
        // A ball the tracking did not see come to rest is looked for; what is found decides
        // the stroke's outcome. A ball the search cannot find (`lost`, why) is logged as its
        // stroke's own record, a lost ball, before the hole ends `ball_lost`.
        let point = |p_mm: [f64; 3]| PathPoint { t_s: 0.0, p_mm };
        let mut lost: Option<String> = None;
        let (track, roll, outcome) = match tracked {
            Ok((track, roll)) => {
                let outcome = analyse(&track, &geometry);
                if outcome.result == PuttResult::Lost {
                    let last = track.points.last().map_or(ball_at_address, |p| p.p_mm);
                    let found = search(
                        run,
                        po,
                        &mut pose,
                        stroke_pose,
                        (last, cup),
                        false,
                        stroke,
                        observer,
                    );
                    match found_or_lost(found, &mut lost)? {
                        None => (track, roll, outcome),
                        Some(Found::InCup) => (track, roll, PuttOutcome::holed_at(cup)),
                        Some(Found::Lies(p)) => {
                            let mut points = track.points.clone();
                            let t_s = points.last().map_or(0.0, |q| q.t_s) + 1.0;
                            points.push(PathPoint { t_s, p_mm: p });
                            let track = BallTrack::from_path(
                                points,
                                Some(PathPoint { t_s, p_mm: p }),
                                false,
                            )
                            .map_err(|e| HardwareError::BallNeverSeen(BallMiss::Untracked(e)))?;
                            let outcome = analyse(&track, &geometry);
                            (track, roll, outcome)
                        }
                    }
                } else {
                    (track, roll, outcome)
                }
            }
            // Never seen crossing the trigger line, or seen in too few frames to track.
            Err(HoleEnd::Hardware(HardwareError::BallNeverSeen(_))) => {
                let found = search(
                    run,
                    po,
                    &mut pose,
                    stroke_pose,
                    (ball_at_address, cup),
                    true,
                    stroke,
                    observer,
                );
                let (track, outcome) = match found_or_lost(found, &mut lost)? {
                    None => {
                        let track = BallTrack::from_path(vec![point(ball_at_address)], None, false)
                            .map_err(|e| HardwareError::BallNeverSeen(BallMiss::Untracked(e)))?;
                        let outcome = lost_at(analyse(&track, &geometry));
                        (track, outcome)
                    }
                    Some(Found::InCup) => {
                        let track = BallTrack::from_path(vec![point(ball_at_address)], None, false)
                            .map_err(|e| HardwareError::BallNeverSeen(BallMiss::Untracked(e)))?;
                        (track, PuttOutcome::holed_at(cup))
                    }
                    Some(Found::Lies(p)) => {
                        let rest = PathPoint { t_s: 1.0, p_mm: p };
                        let track = BallTrack::from_path(
                            vec![point(ball_at_address), rest],
                            Some(rest),
                            false,
                        )
                        .map_err(|e| HardwareError::BallNeverSeen(BallMiss::Untracked(e)))?;
                        let outcome = analyse(&track, &geometry);
                        (track, outcome)
                    }
                };
                (track, None, outcome)
            }
            Err(e) => return Err(e),
        };
        let roll = roll.map(|r| report::roll_log(&r, &outcome));
        let holed = outcome.holed();
        let putt = PuttReport {
            hole: run.hole,
            try_number: stroke,
            distance_in,
            roll_in,
            plan,
            theta3_rad: theta3,
            adjustment_rad: planned.as_ref().map_or(0.0, |(_, t)| t.turn_rad),
            cup_mm: cup,
            outcome: outcome.clone(),
            next: None,
            roll,
            planned: planned.as_ref().and_then(|(_, t)| t.planned),
        };
        let mut record = report::putt_record(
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
        if let PuttEvent::Putt(p) = &mut record.event {
            p.max_tries = po.max_strokes;
            p.played_from = Some(PlayedFrom {
                ball_to_cup_mm: roll_in * MM_PER_IN,
                ball_mm: ball_frame,
                base_mm: stroke_pose.position(),
                base_heading_rad: stroke_pose.heading_rad,
            });
            p.ball_lost = lost.is_some();
        }
        log.record(&record)?;
        if let (Some(p), Some((situation, t))) = (planner.as_deref_mut(), &planned) {
            p.learn(situation, t, &putt);
        }
        observer.putt(&putt);
        hole_report.putts.push(putt);
        if let Some(why) = lost {
            return Err(HoleEnd::Aborted(AbortReason::BallLost, why));
        }
        if holed {
            hole_report.holed_on = Some(stroke);
            return Ok(());
        }
        if stroke == po.max_strokes {
            return Ok(());
        }
        // Where the ball stopped, into the hole frame.
        let rest = outcome
            .rest_mm
            .or_else(|| track.points.last().map(|p| p.p_mm))
            .ok_or_else(|| unreachable("the ball was not seen coming to rest".into()))?;
        let rest = stroke_pose.to_frame([rest[0], rest[1]]);
        if let (Some(g), Some([x0, x1, y0, y1])) = (off_green(po, rest), po.green_mm) {
            return Err(HoleEnd::Aborted(
                AbortReason::LeftGreen,
                format!(
                    "the ball came to rest off the green, at ({:.0}, {:.0}) mm in the hole's \
                     frame, ({:.0}, {:.0}) mm on the green (its edges x {x0:.0}..{x1:.0}, y \
                     {y0:.0}..{y1:.0})",
                    rest[0], rest[1], g[0], g[1]
                ),
            ));
        }
        lie = Some((rest, stroke_pose.to_frame([cup[0], cup[1]])));
    }
    Ok(())
}

/// What a played-out session scored: putts to hole out, three-putts, and the holes the robot
/// could not finish, from its putt-log records.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlayOutTally {
    /// Holes with any record.
    pub holes: usize,
    /// Holes holed, and the putts they took in all.
    pub holed: usize,
    pub putts_holed: u64,
    /// Holes that reached the stroke limit unholed.
    pub picked_up: usize,
    /// Holes that took three or more strokes (holed or picked up).
    pub three_putts: usize,
    /// Holes ended early, by reason.
    pub aborted: std::collections::BTreeMap<String, usize>,
    /// Strokes played from where the ball lay (after a drive), and strokes struck in all.
    pub strokes_after_drive: u64,
    pub strokes: u64,
}

impl PlayOutTally {
    /// Tally `records` (any order; holes are keyed by session and hole number).
    pub fn of(records: &[&crate::putt_log::PuttRecord]) -> Self {
        use std::collections::BTreeMap;
        #[derive(Default)]
        struct Hole {
            strokes: u32,
            holed: Option<u32>,
            aborted: Option<AbortReason>,
        }
        let mut holes: BTreeMap<(&str, u32), Hole> = BTreeMap::new();
        for r in records {
            let h = holes.entry((r.session_id.as_str(), r.hole)).or_default();
            match &r.event {
                PuttEvent::Putt(p) => {
                    h.strokes = h.strokes.max(p.try_number);
                    if p.holed {
                        h.holed = Some(p.try_number);
                    }
                }
                PuttEvent::HoleAborted(a) => h.aborted = Some(a.reason),
            }
        }
        let mut t = PlayOutTally {
            holes: holes.len(),
            ..PlayOutTally::default()
        };
        for h in holes.values() {
            t.strokes += u64::from(h.strokes);
            t.strokes_after_drive += u64::from(h.strokes.saturating_sub(1));
            if let Some(reason) = h.aborted {
                *t.aborted.entry(reason.as_str().to_owned()).or_default() += 1;
                continue;
            }
            match h.holed {
                Some(n) => {
                    t.holed += 1;
                    t.putts_holed += u64::from(n);
                }
                None => t.picked_up += 1,
            }
            if h.strokes >= 3 {
                t.three_putts += 1;
            }
        }
        t
    }

    /// Add the tally of other holes (e.g. one hole's, as a run writes it).
    pub fn add(&mut self, other: &PlayOutTally) {
        self.holes += other.holes;
        self.holed += other.holed;
        self.putts_holed += other.putts_holed;
        self.picked_up += other.picked_up;
        self.three_putts += other.three_putts;
        for (reason, n) in &other.aborted {
            *self.aborted.entry(reason.clone()).or_default() += n;
        }
        self.strokes_after_drive += other.strokes_after_drive;
        self.strokes += other.strokes;
    }

    /// Mean putts of the holes holed.
    pub fn mean_putts(&self) -> Option<f64> {
        (self.holed > 0).then(|| self.putts_holed as f64 / self.holed as f64)
    }

    /// Holes finished (holed or picked up) that took three strokes or more, percent.
    pub fn three_putt_pct(&self) -> Option<f64> {
        let finished = self.holed + self.picked_up;
        (finished > 0).then(|| 100.0 * self.three_putts as f64 / finished as f64)
    }

    /// Strokes played with no human between them and the previous one: every stroke after a
    /// drive, against those and the holes a human had to end (ball lost, unreachable or off
    /// the green), percent.
    pub fn unattended_pct(&self) -> Option<f64> {
        let needed: usize = self
            .aborted
            .iter()
            .filter(|(k, _)| matches!(k.as_str(), "unreachable" | "left_green" | "ball_lost"))
            .map(|(_, n)| n)
            .sum();
        let all = self.strokes_after_drive + needed as u64;
        (all > 0).then(|| 100.0 * self.strokes_after_drive as f64 / all as f64)
    }
}

impl std::fmt::Display for PlayOutTally {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let opt = |v: Option<f64>, d: usize| v.map_or("-".to_owned(), |v| format!("{v:.d$}"));
        write!(
            f,
            "played out: {} holes, {} holed in {} putts on average, {} picked up at the stroke \
             limit; 3 putts or more {} %; strokes after a drive {} ({} % without a human)",
            self.holes,
            self.holed,
            opt(self.mean_putts(), 2),
            self.picked_up,
            opt(self.three_putt_pct(), 1),
            self.strokes_after_drive,
            opt(self.unattended_pct(), 1),
        )?;
        if !self.aborted.is_empty() {
            let list: Vec<String> = self
                .aborted
                .iter()
                .map(|(k, n)| format!("{n} {k}"))
                .collect();
            write!(f, "; ended early: {}", list.join(", "))?;
        }
        Ok(())
    }
}

#[cfg(all(test, feature = "sim"))]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::sync::atomic::AtomicBool;

    use super::*;
    use crate::putt_log::PuttRecord;
    use crate::session::{Quiet, SessionConfig};
    use crate::sim::{GreenPreset, SimConfig, SimHole};

    fn play_out_cfg(sim: &SimConfig) -> SessionConfig {
        let mut cfg = SessionConfig {
            play_out: Some(PlayOutConfig {
                green_mm: Some(sim.green_mm()),
                ..PlayOutConfig::default()
            }),
            ..SessionConfig::default()
        };
        cfg.roll.filter.stimp_ft = sim.world.green.stimpmeter_ft;
        cfg
    }

    /// A few holes played out on the fast rig: every stroke is logged with its number and
    /// where it was played from, later strokes from where the previous one stopped.
    #[test]
    fn holes_are_played_out_from_where_the_ball_lies() {
        let sim = SimConfig::new(GreenPreset::Default);
        let cfg = play_out_cfg(&sim);
        let stop = AtomicBool::new(false);
        let mut drives = 0;
        for h in 1..=6u32 {
            let mut log: Vec<PuttRecord> = Vec::new();
            let mut hole = SimHole::new(&sim, crate::sim::hole_seed(3, h as usize)).unwrap();
            let r = hole.play(&cfg, h, &mut log, &mut Quiet, &stop).unwrap();
            eprintln!("hole {h}: {:?} {:?}", r.holed_on, r.aborted);
            for (k, rec) in log.iter().enumerate() {
                if let Some(p) = rec.as_putt() {
                    assert_eq!(p.try_number as usize, k + 1);
                    let pf = p.played_from.unwrap();
                    eprintln!("  {pf:?}");
                    if k > 0 {
                        drives += 1;
                    }
                }
            }
        }
        assert!(drives > 0);
    }

    /// Takes the ball away once the base has aimed at it for stroke 2 (someone picked it up),
    /// when the cup is more than 1.5 m off: a ball that vanishes at address short of a cup
    /// nearer than the sighting pose's view has dropped, as the search rightly concludes.
    struct TakeAway(crate::sim::projected::SharedWorld, bool);

    impl crate::session::SessionObserver for TakeAway {
        fn navigated(&mut self, _hole: u32, stroke: u32, stage: &NavStage) {
            if stroke == 2 && matches!(stage, NavStage::Aimed { .. }) {
                let mut w = self.0.lock();
                if w.cup_robot_mm().is_some_and(|c| c[0].hypot(c[1]) > 1500.0) {
                    w.remove_ball();
                    self.1 = true;
                }
            }
        }
    }

    /// A stroke whose ball cannot be found after it is logged as its own putt record, marked
    /// lost, before the record that ends the hole `ball_lost` with the same stroke number.
    #[test]
    fn a_lost_balls_stroke_has_its_own_record() {
        let sim = SimConfig::new(GreenPreset::Tour);
        let cfg = play_out_cfg(&sim);
        let stop = AtomicBool::new(false);
        for h in 1..=30u32 {
            let mut log: Vec<PuttRecord> = Vec::new();
            let mut hole = SimHole::new(&sim, crate::sim::hole_seed(9, h as usize)).unwrap();
            let mut taker = TakeAway(hole.world.clone(), false);
            let r = hole.play(&cfg, h, &mut log, &mut taker, &stop).unwrap();
            if !taker.1 {
                continue;
            }
            assert_eq!(r.aborted.as_ref().map(|a| a.0), Some(AbortReason::BallLost));
            let putts: Vec<_> = log.iter().filter_map(|r| r.as_putt()).collect();
            assert_eq!(putts.len(), 2, "{log:?}");
            assert!(!putts[0].ball_lost);
            assert!(putts[1].ball_lost && !putts[1].holed && putts[1].try_number == 2);
            match &log.last().unwrap().event {
                PuttEvent::HoleAborted(a) => {
                    assert_eq!((a.reason, a.try_number), (AbortReason::BallLost, 2));
                }
                e => panic!("{e:?}"),
            }
            let refs: Vec<&PuttRecord> = log.iter().collect();
            let t = PlayOutTally::of(&refs);
            assert_eq!((t.strokes, t.strokes_after_drive), (2, 1));
            // The field round-trips, and a record without it (an older log) reads as not lost.
            let line = serde_json::to_string(&log[1]).unwrap();
            assert!(line.contains("\"ball_lost\":true"), "{line}");
            let old = serde_json::to_string(&log[0]).unwrap();
            assert!(!old.contains("ball_lost"), "{old}");
            let back: PuttRecord = serde_json::from_str(&old).unwrap();
            assert!(!back.as_putt().unwrap().ball_lost);
            return;
        }
        panic!("no hole left a second stroke from more than 1.5 m");
    }

    /// The green's edge is in the green's frame: a hole begun on a spot turned and away from
    /// the green's origin judges a rest point by where it lies on the green, not by its
    /// coordinates in the hole's frame.
    #[test]
    fn the_green_edge_is_judged_on_the_green_from_the_holes_spot() {
        let mut po = PlayOutConfig {
            green_mm: Some([-5000.0, 5000.0, -4000.0, 9500.0]),
            ..PlayOutConfig::default()
        };
        // Per-hole: the hole frame is the green's.
        assert_eq!(off_green(&po, [4900.0, 9400.0]), None);
        assert_eq!(off_green(&po, [5100.0, 0.0]), Some([5100.0, 0.0]));
        // Hole begun 1.5 m right of the origin, turned 25° left (heading +25°).
        po.on_green = Pose::new(1500.0, 2000.0, 25f64.to_radians());
        // 4 m right of the base: x 4000 is inside the edge as a hole-frame number, but on the
        // green it stands at x = 1500 + 4000 cos 25° = 5125, off it.
        let g = off_green(&po, [4000.0, 0.0]).expect("off the green");
        assert!((g[0] - (1500.0 + 4000.0 * 25f64.to_radians().cos())).abs() < 1e-9);
        // 8 m ahead stands at y = 2000 + 8000 cos 25° = 9250, x = 1500 − 8000 sin 25° = −1881
        // on the green, inside; 8.5 m ahead at y = 9704, beyond the far edge.
        assert_eq!(off_green(&po, [0.0, 8000.0]), None);
        assert!(off_green(&po, [0.0, 8500.0]).is_some());
        // 6 m left of the base: x = 1500 − 6000 cos 25° = −3938, y = −536, on the green.
        assert_eq!(off_green(&po, [-6000.0, 0.0]), None);
        po.green_mm = None;
        assert_eq!(off_green(&po, [1e6, 1e6]), None);
    }

    /// A ball off the address point is addressed with the arm: the head carried onto it (the
    /// world strikes it), the face rolled so that it starts along the line from where it lies
    /// to the target, and the arm back at the putter-set pose after. On the ideal green (no
    /// strike errors, flat) the ball rolls straight, so its rest point shows the launch.
    #[test]
    fn the_arm_addresses_a_ball_off_the_spot_and_sends_it_along_the_line() {
        use crate::session::ArmDrive;
        let sim = SimConfig::new(GreenPreset::Ideal);
        let cfg = SessionConfig::default();
        let address = cfg.ball_address_mm;
        let target = [address[0], address[1] + 2500.0];
        for off in [[14.0, 3.0], [-16.0, -5.0], [6.0, 12.0], [-20.0, 8.0]] {
            let mut hole = SimHole::with_cup(&sim, 3, 200.0, 0.3).unwrap();
            // Homing energises the drivers, as a session does before its first stroke.
            hole.arm.home().unwrap();
            let ball = [address[0] + off[0], address[1] + off[1]];
            hole.world.lock().place_ball(ball[0], ball[1]).unwrap();
            let steps = arm_address(&cfg.putter_set, address, off, target).unwrap();
            hole.arm.step(cfg.putter_set.speed, steps).unwrap();
            assert!(hole.world.lock().ball_in_strike_zone(), "{off:?}");
            let s = protocol::limits::check_stroke(&[0; 6], 96, 120, 250).unwrap();
            hole.arm.step(96, s.backswing).unwrap();
            hole.arm.step(250, s.swing).unwrap();
            let mut w = hole.world.lock();
            for _ in 0..200 {
                if !w.ball_moving() {
                    break;
                }
                w.advance_by(100_000);
            }
            let rest = w.ball_robot_mm().unwrap();
            let d = [rest[0] - ball[0], rest[1] - ball[1]];
            assert!(d[1] > 300.0, "{off:?}: rolled {d:?}");
            let want = crate::navigation::heading_of([target[0] - ball[0], target[1] - ball[1]]);
            let err = crate::navigation::wrap(crate::navigation::heading_of(d) - want);
            // A whole roll step is 0.36°: the face is set within half of it.
            assert!(
                err.abs().to_degrees() < 0.2,
                "{off:?}: {:.3}°",
                err.to_degrees()
            );
            drop(w);
            hole.arm.step(96, [0, 0, 0, 120, 120, 0]).unwrap();
            hole.arm
                .step(cfg.putter_set.speed, steps.map(|s| -s))
                .unwrap();
            let p = hole.world.lock().arm_steps();
            assert_eq!(p, [0; 6], "{off:?}");
        }
        // Beyond the arm's reach: refused with the reason.
        assert!(arm_address(&cfg.putter_set, address, [0.0, -400.0], target).is_err());
    }

    /// Look for a ball after a stroke on a hole whose cup is 3 m ahead, the ball at `ball`
    /// (hole frame) or off the green, last seen at `last_seen` (the stroke's frame, which is
    /// the hole's). Returns what the search concluded, or the reason it ended the hole.
    fn search_on(
        ball: Option<[f64; 2]>,
        last_seen: [f64; 2],
        short: bool,
    ) -> Result<Found, (AbortReason, String)> {
        let sim = SimConfig::new(GreenPreset::Default);
        let cfg = play_out_cfg(&sim);
        let po = cfg.play_out.clone().unwrap();
        let stop = AtomicBool::new(false);
        let mut hole = SimHole::with_cup(&sim, 7, 3000.0 / MM_PER_IN, 0.0).unwrap();
        let cup = hole.world.lock().cup_robot_mm().unwrap();
        {
            let mut w = hole.world.lock();
            match ball {
                Some(b) => w.place_ball(b[0], b[1]).unwrap(),
                None => w.remove_ball(),
            }
        }
        let mut rig = hole.rig();
        let mut run = HoleRun {
            rig: &mut rig,
            cfg: &cfg,
            hole: 1,
            stop: &stop,
        };
        let mut pose = Pose::default();
        let seen = [last_seen[0], last_seen[1], 0.0];
        let found = search(
            &mut run,
            &po,
            &mut pose,
            Pose::default(),
            (seen, cup),
            short,
            1,
            &mut Quiet,
        );
        match found {
            Ok(f) => Ok(f),
            Err(HoleEnd::Aborted(r, m)) => Err((r, m)),
            Err(HoleEnd::Hardware(e)) => Err((e.abort_reason(), e.to_string())),
            Err(HoleEnd::Log(e)) => Err((AbortReason::Fault, e.to_string())),
        }
    }

    /// A ball the stroke's tracking did not see stop is found where it lies; one nowhere on
    /// the green is holed only when it was last seen near the cup (or never crossed the
    /// trigger line short of a cup that close), and lost otherwise: never holed for not being
    /// seen.
    #[test]
    fn a_ball_not_seen_to_stop_is_found_holed_near_the_cup_or_lost() {
        let cup = [0.0, 3000.0];
        // Rolled past the cup and out of the tracking's sight: found there.
        let lies = [cup[0] + 150.0, cup[1] + 400.0];
        match search_on(Some(lies), [cup[0] + 40.0, cup[1] - 300.0], false) {
            Ok(Found::Lies(p)) => {
                let e = (p[0] - lies[0]).hypot(p[1] - lies[1]);
                assert!(e < 60.0, "found {e:.0} mm from where it lies");
            }
            other => panic!("{other:?}"),
        }
        // Vanished 150 mm from the cup and nowhere on the green: in the cup.
        assert_eq!(
            search_on(None, [cup[0] + 100.0, cup[1] - 110.0], false),
            Ok(Found::InCup)
        );
        // Vanished a metre from the cup and nowhere in view: lost, not holed.
        match search_on(None, [cup[0] - 300.0, cup[1] - 1000.0], false) {
            Err((AbortReason::BallLost, m)) => assert!(m.contains("nowhere"), "{m}"),
            other => panic!("{other:?}"),
        }
        // Struck but never across the trigger line (a whiff): found at address.
        let address = SessionConfig::default().ball_address_mm;
        match search_on(Some(address), address, true) {
            Ok(Found::Lies(p)) => {
                let e = (p[0] - address[0]).hypot(p[1] - address[1]);
                assert!(e < 30.0, "found {e:.0} mm from address");
            }
            other => panic!("{other:?}"),
        }
        // Never across the trigger line with the cup 3 m off, and nowhere: lost.
        assert!(matches!(
            search_on(None, address, true),
            Err((AbortReason::BallLost, _))
        ));
    }

    /// A few drives of 0.3–2.5 m to a ball laid on the green, round the cup where it is in
    /// the way: each ends with the ball in the putter's strike zone, the base within a few
    /// centimetres (the step in rolls 1 % long or short) and a fraction of a degree of the
    /// true address pose (the release example `navigation_accuracy` measures 200: p95 22 mm,
    /// 0.44°).
    #[test]
    fn drives_end_with_the_ball_at_address() {
        let sim = SimConfig::new(GreenPreset::Default);
        let cfg = play_out_cfg(&sim);
        let po = cfg.play_out.clone().unwrap();
        let stop = AtomicBool::new(false);
        // (address pose distance, bearing, putt line; cup beyond the ball), the last with the
        // cup between the robot and the ball.
        let layouts = [
            (300.0, 0.2, 0.1, 1500.0),
            (1200.0, -1.0, 2.0, 800.0),
            (2500.0, 2.5, -0.5, 3000.0),
            (2600.0, 0.0, std::f64::consts::PI, 1200.0),
        ];
        for (k, &(d, bearing, line, beyond)) in layouts.iter().enumerate() {
            let at = Pose::new(-d * f64::sin(bearing), d * f64::cos(bearing), line);
            let ball = at.to_frame(cfg.ball_address_mm);
            let f = at.forward();
            let cup = [ball[0] + beyond * f[0], ball[1] + beyond * f[1]];
            let mut hole = SimHole::with_cup(&sim, 100 + k as u64, 150.0, 0.0).unwrap();
            {
                let mut w = hole.world.lock();
                w.set_cup(cup[0], cup[1]).unwrap();
                w.place_ball(ball[0], ball[1]).unwrap();
            }
            let mut pose = Pose::default();
            let told = (
                [ball[0] + 8.0, ball[1] - 6.0],
                [cup[0] - 10.0, cup[1] + 5.0],
            );
            let r = drive_to_address(
                &mut hole.rig(),
                &cfg,
                &po,
                &mut pose,
                told.0,
                told.1,
                &mut Quiet,
                &stop,
            );
            assert!(r.is_ok(), "layout {k}: {r:?}");
            let w = hole.world.lock();
            assert!(
                w.ball_in_strike_zone(),
                "layout {k}: {:?}",
                w.ball_robot_mm()
            );
            let want = address_pose(ball, cup, cfg.ball_address_mm).unwrap();
            let p = w.robot().position_mm();
            let mm = (p[0] - want.x_mm).hypot(p[1] - want.y_mm);
            let deg = crate::navigation::wrap(w.heading_rad() - want.heading_rad)
                .to_degrees()
                .abs();
            assert!(
                mm < 30.0 && deg < 0.6,
                "layout {k}: {mm:.1} mm, {deg:.2} deg"
            );
        }
    }
}
