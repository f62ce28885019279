//! The putt log record: what one line of the log says about one putt, or about a hole that
//! ended before its tries were used up. Every field names its unit; positions are in the
//! robot-base frame (origin at the base centre on the green, +Y forward, +X right, +Z up).

use std::fmt;

use serde::{Deserialize, Serialize};
use time::format_description::well_known::Rfc3339;
use time::OffsetDateTime;

/// The schema version this build writes. Readers accept this version and older ones and refuse
/// newer ones, whose meaning they cannot know.
///
/// Version 2 added what continuous capture knows: `capture` and `roll` on a putt (both absent
/// from version 1 records, which read as before).
pub const SCHEMA_VERSION: u32 = 2;

/// One line of the putt log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PuttRecord {
    /// Schema version of this record ([`SCHEMA_VERSION`] when written by this build).
    pub schema_version: u32,
    /// When the event was recorded, RFC 3339 in UTC (e.g. `2026-12-13T08:15:00.123Z`).
    pub time_utc: LogTime,
    /// Identifies the session (one `arnie play` or `arnie sim` run); holes are keyed by
    /// (session id, hole).
    pub session_id: String,
    /// Hole number within the session, from 1.
    pub hole: u32,
    /// Identifies the camera calibration in use (e.g. the rig file's name and creation time).
    pub calibration_id: String,
    /// What happened: a putt, or a hole that ended abnormally.
    #[serde(flatten)]
    pub event: PuttEvent,
}

/// The two kinds of record, tagged in JSON by `"kind": "putt" | "hole_aborted"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
// A record is built, written and dropped one at a time, and most are putts: a boxed putt would
// save no memory worth the indirection in every match on it.
#[allow(clippy::large_enum_variant)]
pub enum PuttEvent {
    /// A putt was struck and tracked.
    Putt(Putt),
    /// The hole ended before it was holed or its tries were used up.
    HoleAborted(HoleAborted),
}

/// A putt that was struck, tracked and judged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Putt {
    /// Try number at this hole, from 1.
    #[serde(rename = "try")]
    pub try_number: u32,
    /// Tries allowed per hole in this session (the hole is finished after this many).
    pub max_tries: u32,
    /// Cup centre as measured by stereo before this putt, mm, robot frame.
    pub cup_mm: PointMm,
    /// Horizontal distance from the robot base to the cup, inches (the seed's D).
    pub distance_in: f64,
    /// The same distance D in millimetres.
    pub distance_mm: f64,
    /// The putting policy driving the session (the `--strategy` name, e.g. `arnie`).
    pub policy: String,
    /// The stroke strategy for this putt: `approach` (stop near the cup) or `hit_hard`.
    pub strategy: String,
    /// Arm speed code of the forward swing (247–252).
    pub speed_code: u8,
    /// Backswing pitch, wrist motor steps (20–280).
    pub pitch_steps: u16,
    /// Base rotation θ3 = θ1 + θ2 used to aim this putt, radians (seed §7).
    pub theta3_rad: f64,
    /// Feedback rotation added to the aim for this putt relative to the geometric θ3
    /// (half-difference rule, seed §9), radians; 0 on a first try.
    pub adjustment_rad: f64,
    /// The tracked 3D path of the ball, in time order.
    pub path: Vec<PathSample>,
    /// Point of the tracked path closest to the cup, mm, robot frame.
    pub closest_mm: PointMm,
    /// Horizontal distance from that point to the cup centre, mm.
    pub closest_distance_mm: f64,
    /// Where the ball came to rest (or vanished, if holed), mm, robot frame.
    pub rest_mm: PointMm,
    /// How the ball missed; `None` when holed.
    pub miss: Option<Miss>,
    /// Whether the ball went in.
    pub holed: bool,
    /// Grey-level thresholds the vision used for this putt.
    pub thresholds: Thresholds,
    /// How the roll was captured: `continuous` or `snaps8` (absent before schema 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capture: Option<String>,
    /// The filtered roll of a continuously captured putt.
    // Boxed: a roll is far larger than the rest of a record.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll: Option<Box<Roll>>,
    /// Where the stroke was played from, in a session that plays every hole out (absent when
    /// the ball is returned to address after a miss, and in older logs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub played_from: Option<PlayedFrom>,
    /// The ball was not found after this stroke of a played-out hole, which then ends
    /// `ball_lost` (the hole's `hole_aborted` record follows, with this try): `rest_mm` is
    /// where it was last seen and `miss` is read from there. Absent (false) otherwise and in
    /// older logs.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub ball_lost: bool,
    /// The break a planning strategy (`learned`, `oracle`) planned for this putt: the aim off
    /// the straight line and the pace past the hole (absent for the seed's strategies and in
    /// older logs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planned: Option<PlannedBreak>,
}

/// The line and pace a planning strategy chose, as it expected them to play.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlannedBreak {
    /// The aim off the straight line from the ball to the cup, measured across the line at
    /// the cup's distance, mm: positive to the left (the break is expected to bring the ball
    /// back from there).
    pub aim_left_mm: f64,
    /// Where the planned putt would come to rest with no hole there, mm along the line beyond
    /// the cup: positive past the hole, negative short of it (the pace: a putt that dies at
    /// the hole against one struck firmer through the break).
    pub past_mm: f64,
    /// The chance of holing the planner gave the putt under the strike scatter it plans with.
    pub p_holed: f64,
    /// The launch speed the stroke was chosen to give, mm/s.
    pub launch_mm_s: f64,
    /// Where the base stood on the green when it struck the putt, as the planner knew it
    /// (survey and odometry): the frame its green is described in. Absent when the planner
    /// plans in the hole's frame alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub green_pose: Option<GreenPoseLog>,
    /// Putts the green model had learned when it planned this one (learned strategy).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_putts: Option<u32>,
}

impl PlannedBreak {
    /// The operator's words for it: "aim 3.1 in left, dies 14 in past".
    pub fn words(&self) -> String {
        let aim_in = self.aim_left_mm / protocol::golf::MM_PER_IN;
        let aim = if aim_in.abs() < 0.05 {
            "aim straight at the cup".to_owned()
        } else {
            format!(
                "aim {:.1} in {}",
                aim_in.abs(),
                if aim_in > 0.0 { "left" } else { "right" }
            )
        };
        let past_in = self.past_mm / protocol::golf::MM_PER_IN;
        let pace = if past_in.abs() < 0.5 {
            "dies at the hole".to_owned()
        } else if past_in > 0.0 {
            format!("dies {past_in:.0} in past")
        } else {
            format!("dies {:.0} in short", -past_in)
        };
        format!("{aim}, {pace}")
    }
}

/// A base pose on the green: the green frame's x and y of the base centre, mm, and its heading,
/// radians counter-clockwise (heading 0: the base faces the green frame's +Y).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GreenPoseLog {
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_rad: f64,
}

/// Where a stroke was played from when the robot plays the ball where it lies. The hole's
/// frame is the base's pose when the hole began: origin at the base centre, +Y forward, +X to
/// the right; poses in it are the base's odometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlayedFrom {
    /// Horizontal distance from the ball to the cup centre before the stroke, mm (what golf's
    /// putts-by-distance tables count).
    pub ball_to_cup_mm: f64,
    /// The ball before the stroke, hole frame, mm.
    pub ball_mm: [f64; 2],
    /// The base centre at the stroke, hole frame, mm.
    pub base_mm: [f64; 2],
    /// The base's heading at the stroke, radians counter-clockwise from its heading when the
    /// hole began.
    pub base_heading_rad: f64,
}

/// The filtered roll of a continuously captured putt (schema 2). Times are seconds since the
/// launch the filter found (back through the skid from the first tracked point).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Roll {
    /// Why capture stopped: `still`, `left_view`, `vanished` or `timeout`.
    pub end: String,
    /// The smoothed path is kept every this many seconds (decimated from every stereo pair).
    pub sample_interval_s: f64,
    pub path: Vec<FilteredSample>,
    pub launch: Option<LaunchLog>,
    /// The rest-point prediction as it stood at fixed times after launch.
    pub predictions: Vec<PredictionLog>,
    /// What was called while the ball rolled, if the prediction got confident.
    pub call: Option<CallLog>,
    /// Stereo points triangulated, and rejected by the filter's gate.
    pub points: u32,
    pub rejected: u32,
    /// Every stereo point the filter accepted, as triangulated (not smoothed): what the green
    /// model is fitted to. Absent from older logs (the green model then falls back to the
    /// smoothed path).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub raw: Vec<RawPoint>,
}

/// One triangulated stereo point of a roll on the green, with its covariance from the
/// triangulation. Written as the array `[t_s, x_mm, y_mm, cxx_mm2, cxy_mm2, cyy_mm2]` (seconds
/// since the launch; robot frame; the ground-plane block of the point's covariance) to keep
/// a record compact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 6]", into = "[f64; 6]")]
pub struct RawPoint {
    pub t_s: f64,
    pub x_mm: f64,
    pub y_mm: f64,
    /// Covariance on the green, mm²: `[[cxx, cxy], [cxy, cyy]]`.
    pub cov_mm2: [[f64; 2]; 2],
}

impl From<[f64; 6]> for RawPoint {
    fn from(a: [f64; 6]) -> Self {
        RawPoint {
            t_s: a[0],
            x_mm: a[1],
            y_mm: a[2],
            cov_mm2: [[a[3], a[4]], [a[4], a[5]]],
        }
    }
}

impl From<RawPoint> for [f64; 6] {
    /// Rounded to what the stereo rig can tell (0.1 ms, 0.01 mm, 0.01 mm²): about 45 bytes a
    /// point in JSON instead of 110.
    fn from(p: RawPoint) -> Self {
        let r = |v: f64, q: f64| (v * q).round() / q;
        [
            r(p.t_s, 1e4),
            r(p.x_mm, 100.0),
            r(p.y_mm, 100.0),
            r(p.cov_mm2[0][0], 100.0),
            r(p.cov_mm2[0][1], 100.0),
            r(p.cov_mm2[1][1], 100.0),
        ]
    }
}

/// One sample of the smoothed path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FilteredSample {
    pub t_s: f64,
    pub x_mm: f64,
    pub y_mm: f64,
    pub z_mm: f64,
    /// 1 σ of the position along its worst direction on the green, mm.
    pub sigma_mm: f64,
    pub speed_mm_s: f64,
    /// Deceleration along the path, mm/s² (friction less the slope's pull).
    pub decel_mm_s2: f64,
    /// Local slope the filter implies: grade (rise over run) downhill towards +X and +Y.
    pub grade_x: f64,
    pub grade_y: f64,
}

/// The ball as it left the putter, robot frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LaunchLog {
    pub x_mm: f64,
    pub y_mm: f64,
    pub speed_mm_s: f64,
    pub speed_sigma_mm_s: f64,
    /// Radians from +X towards +Y.
    pub direction_rad: f64,
}

/// The rest-point prediction at one time after launch, and how it turned out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PredictionLog {
    pub after_s: f64,
    /// Mean predicted rest point (the cup centre for the samples that drop), mm.
    pub rest_x_mm: f64,
    pub rest_y_mm: f64,
    /// Radius holding the predicted rest point at about 95 %, mm.
    pub radius95_mm: f64,
    pub p_holed: f64,
    /// Distance from the predicted to the actual rest point, mm (the cup centre when holed;
    /// absent when the ball was lost from view).
    pub error_mm: Option<f64>,
    /// Whether the holed/not call (p_holed ≥ 0.5) was right.
    pub holed_call_right: bool,
}

/// A call made while the ball rolled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CallLog {
    /// "in", "short", "long left", …
    pub words: String,
    pub after_s: f64,
}

/// A hole that ended abnormally, with the operator-facing message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HoleAborted {
    /// The try that was under way when the hole ended, from 1.
    #[serde(rename = "try")]
    pub try_number: u32,
    /// Why the hole ended.
    pub reason: AbortReason,
    /// Human-readable detail, e.g. the controller's fault text.
    pub message: String,
    /// Cup centre if it had been measured, mm, robot frame.
    pub cup_mm: Option<PointMm>,
    /// Distance D to the cup if known, inches.
    pub distance_in: Option<f64>,
}

/// Why a hole ended abnormally.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AbortReason {
    /// A controller reported a fault.
    Fault,
    /// A serial link stopped answering.
    LinkLost,
    /// No cup was found in one or both cameras.
    CupNotFound,
    /// The ball was never seen crossing the trigger line.
    BallNeverSeen,
    /// A camera went away mid-hole (its socket closed, the device unplugged).
    CameraLost,
    /// The operator stopped the session (Ctrl-C).
    OperatorStop,
    /// Playing the ball where it lies: it came to rest off the green.
    LeftGreen,
    /// Playing the ball where it lies: the robot could not drive to it, find it again, or
    /// bring it to address.
    Unreachable,
    /// Playing the ball where it lies: after a stroke the ball was not seen to drop and could
    /// not be found on the green (nowhere in the search views, nor lying near the cup it was
    /// last seen heading for).
    BallLost,
}

impl AbortReason {
    /// The snake_case name used in the log and in exports.
    pub fn as_str(self) -> &'static str {
        match self {
            AbortReason::Fault => "fault",
            AbortReason::LinkLost => "link_lost",
            AbortReason::CupNotFound => "cup_not_found",
            AbortReason::BallNeverSeen => "ball_never_seen",
            AbortReason::CameraLost => "camera_lost",
            AbortReason::OperatorStop => "operator_stop",
            AbortReason::LeftGreen => "left_green",
            AbortReason::Unreachable => "unreachable",
            AbortReason::BallLost => "ball_lost",
        }
    }
}

impl fmt::Display for AbortReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A point in the robot-base frame, millimetres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PointMm {
    /// +X to the robot's right, mm.
    pub x_mm: f64,
    /// +Y forward, mm.
    pub y_mm: f64,
    /// +Z up, mm.
    pub z_mm: f64,
}

impl PointMm {
    pub fn new(x_mm: f64, y_mm: f64, z_mm: f64) -> Self {
        PointMm { x_mm, y_mm, z_mm }
    }

    /// Distance to `other` in the green's plane (X, Y), mm.
    pub fn horizontal_distance_mm(&self, other: &PointMm) -> f64 {
        (self.x_mm - other.x_mm).hypot(self.y_mm - other.y_mm)
    }
}

/// One sample of the tracked ball path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathSample {
    /// Time since the trigger line was crossed, seconds.
    pub t_s: f64,
    /// Ball centre X, mm, robot frame.
    pub x_mm: f64,
    /// Ball centre Y, mm, robot frame.
    pub y_mm: f64,
    /// Ball centre Z, mm, robot frame.
    pub z_mm: f64,
}

/// How a putt missed, seen from the robot looking at the cup.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Miss {
    /// Which side of the cup the ball passed.
    pub side: MissSide,
    /// Sideways distance of the closest-approach point from the cup centre, measured
    /// perpendicular to the putt line (ball start → cup) on the green, mm (≥ 0).
    pub lateral_mm: f64,
    /// Whether the ball stopped past the cup or short of it.
    pub length: Length,
    /// How far past or short of the cup the ball stopped, along the putt line, mm (≥ 0).
    pub along_mm: f64,
}

/// Side of the cup the ball passed, as the robot sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissSide {
    Left,
    Right,
    /// Dead on line (lateral offset below the tracker's resolution).
    Centre,
}

/// Whether the ball stopped past (long) or before (short) the cup.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Length {
    Long,
    Short,
}

/// Grey-level thresholds used by the vision for a putt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Thresholds {
    /// Optimal cup threshold in the left camera, grey level 0–255.
    pub cup_left: u8,
    /// Optimal cup threshold in the right camera, grey level 0–255.
    pub cup_right: u8,
    /// Ball threshold (ball = grey above this), grey level 0–255; the seed uses 250.
    pub ball: u8,
}

/// A UTC instant written as RFC 3339.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LogTime(OffsetDateTime);

impl LogTime {
    /// The current time, UTC.
    pub fn now() -> Self {
        LogTime(OffsetDateTime::now_utc())
    }

    /// Wrap an instant, converting it to UTC.
    pub fn from_datetime(t: OffsetDateTime) -> Self {
        LogTime(t.to_offset(time::UtcOffset::UTC))
    }

    /// Seconds since the Unix epoch (UTC); handy for deterministic timestamps in simulation.
    pub fn from_unix_seconds(s: i64) -> Option<Self> {
        OffsetDateTime::from_unix_timestamp(s).ok().map(LogTime)
    }

    pub fn datetime(&self) -> OffsetDateTime {
        self.0
    }

    /// RFC 3339 text, e.g. `2026-12-13T08:15:00.123Z`.
    pub fn to_rfc3339(&self) -> String {
        // Formatting a UTC OffsetDateTime as RFC 3339 only fails for years outside 0–9999,
        // which `from_*` cannot produce from a clock; fall back to the Unix time if it does.
        self.0
            .format(&Rfc3339)
            .unwrap_or_else(|_| format!("@{}", self.0.unix_timestamp()))
    }

    /// Parse RFC 3339 text, converting to UTC.
    pub fn parse(s: &str) -> Result<Self, time::error::Parse> {
        OffsetDateTime::parse(s, &Rfc3339).map(Self::from_datetime)
    }
}

impl fmt::Display for LogTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_rfc3339())
    }
}

impl Serialize for LogTime {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let text = self.0.format(&Rfc3339).map_err(serde::ser::Error::custom)?;
        s.serialize_str(&text)
    }
}

impl<'de> Deserialize<'de> for LogTime {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        LogTime::parse(&text)
            .map_err(|e| serde::de::Error::custom(format!("time `{text}` is not RFC 3339: {e}")))
    }
}

impl PuttRecord {
    /// A record of a putt, stamped now with the current schema version.
    pub fn putt(session_id: &str, hole: u32, calibration_id: &str, putt: Putt) -> Self {
        PuttRecord {
            schema_version: SCHEMA_VERSION,
            time_utc: LogTime::now(),
            session_id: session_id.to_owned(),
            hole,
            calibration_id: calibration_id.to_owned(),
            event: PuttEvent::Putt(putt),
        }
    }

    /// A record of a hole that ended abnormally, stamped now.
    pub fn hole_aborted(
        session_id: &str,
        hole: u32,
        calibration_id: &str,
        aborted: HoleAborted,
    ) -> Self {
        PuttRecord {
            schema_version: SCHEMA_VERSION,
            time_utc: LogTime::now(),
            session_id: session_id.to_owned(),
            hole,
            calibration_id: calibration_id.to_owned(),
            event: PuttEvent::HoleAborted(aborted),
        }
    }

    /// The putt, if this record is one.
    pub fn as_putt(&self) -> Option<&Putt> {
        match &self.event {
            PuttEvent::Putt(p) => Some(p),
            PuttEvent::HoleAborted(_) => None,
        }
    }
}

impl Putt {
    /// θ3 in degrees, for people.
    pub fn theta3_deg(&self) -> f64 {
        self.theta3_rad.to_degrees()
    }

    /// The feedback adjustment in degrees, for people.
    pub fn adjustment_deg(&self) -> f64 {
        self.adjustment_rad.to_degrees()
    }

    /// Horizontal distance from the rest point to the cup centre, mm.
    pub fn rest_distance_mm(&self) -> f64 {
        self.rest_mm.horizontal_distance_mm(&self.cup_mm)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A putt written by schema 1 (no capture, no roll) still reads, as a putt without a roll.
    #[test]
    fn a_schema_1_putt_reads_without_a_roll() {
        let line = r#"{"schema_version":1,"time_utc":"2026-12-13T08:15:00Z","session_id":"s","hole":1,"calibration_id":"c","kind":"putt","try":1,"max_tries":3,"cup_mm":{"x_mm":0.0,"y_mm":4000.0,"z_mm":0.0},"distance_in":157.5,"distance_mm":4000.0,"policy":"arnie","strategy":"approach","speed_code":252,"pitch_steps":80,"theta3_rad":0.0,"adjustment_rad":0.0,"path":[],"closest_mm":{"x_mm":10.0,"y_mm":4000.0,"z_mm":0.0},"closest_distance_mm":10.0,"rest_mm":{"x_mm":10.0,"y_mm":4100.0,"z_mm":0.0},"miss":null,"holed":false,"thresholds":{"cup_left":80,"cup_right":80,"ball":250}}"#;
        let r: PuttRecord = serde_json::from_str(line).unwrap();
        let p = r.as_putt().unwrap();
        assert_eq!(p.capture, None);
        assert_eq!(p.roll, None);
        // Written back, it gains no fields it did not have.
        let back = serde_json::to_string(&r).unwrap();
        assert!(
            !back.contains("roll") && !back.contains("capture"),
            "{back}"
        );
    }

    /// A roll logged before the triangulated points were kept reads with none; one with them
    /// writes each as a six-number array, rounded, and reads it back.
    #[test]
    fn a_roll_reads_with_or_without_its_raw_points() {
        let old = r#"{"end":"still","sample_interval_s":0.05,"path":[],"launch":null,
            "predictions":[],"call":null,"points":0,"rejected":0}"#;
        let r: Roll = serde_json::from_str(old).unwrap();
        assert!(r.raw.is_empty());
        assert!(!serde_json::to_string(&r).unwrap().contains("raw"));
        let mut r = r;
        r.raw.push(RawPoint {
            t_s: 0.123_456_7,
            x_mm: 12.345_6,
            y_mm: -3_000.004,
            cov_mm2: [[4.001, -0.5], [-0.5, 36.0]],
        });
        let text = serde_json::to_string(&r).unwrap();
        assert!(
            text.contains(r#""raw":[[0.1235,12.35,-3000.0,4.0,-0.5,36.0]]"#),
            "{text}"
        );
        let back: Roll = serde_json::from_str(&text).unwrap();
        assert_eq!(back.raw[0].cov_mm2, [[4.0, -0.5], [-0.5, 36.0]]);
        assert!((back.raw[0].t_s - 0.1235).abs() < 1e-12);
    }
}
