//! What a session tells the operator and the putt log: one record and one line per putt, and
//! the summary table at the end (the seed's success rates by try).

use std::fmt::Write as _;

use crate::putt_log::{
    CallLog, FilteredSample, LaunchLog, Length, Miss, MissSide, PathSample, PointMm, PredictionLog,
    Putt, PuttRecord, RawPoint, Roll, Thresholds,
};
use crate::strategy::MM_PER_IN;
use crate::tracking::roll::RollTrack;
use crate::tracking::{BallTrack, PuttOutcome, PuttResult};

use super::{strategy_log_name, HoleReport, PuttReport, SessionConfig};

/// How many samples of the path spline go into the log.
const LOGGED_PATH_SAMPLES: usize = 40;

/// The smoothed path goes into the log every this many seconds: 20 samples a second keep the
/// path's shape and speed profile (a rolling ball moves at most ~100 mm between samples at
/// 2 m/s, curving gently) at about a third of the stereo pairs of continuous capture.
pub const ROLL_SAMPLE_INTERVAL_S: f64 = 0.05;

pub use crate::tracking::roll::PREDICTION_TIMES_S;

/// Lateral misses below this are "centre" in the log: the tracker cannot resolve less.
const CENTRE_MM: f64 = 1.0;

pub fn point(p: [f64; 3]) -> PointMm {
    PointMm::new(p[0], p[1], p[2])
}

/// The putt-log record of one putt.
pub fn putt_record(
    cfg: &SessionConfig,
    calibration_id: &str,
    putt: &PuttReport,
    track: &BallTrack,
    (cup_left, cup_right, ball): (u8, u8, u8),
) -> PuttRecord {
    let o = &putt.outcome;
    let t0 = track.points.first().map_or(0.0, |p| p.t_s);
    let path = track
        .polyline(LOGGED_PATH_SAMPLES)
        .into_iter()
        .map(|p| PathSample {
            t_s: p.t_s - t0,
            x_mm: p.p_mm[0],
            y_mm: p.p_mm[1],
            z_mm: p.p_mm[2],
        })
        .collect();
    let rest = o
        .rest_mm
        .or_else(|| track.points.last().map(|p| p.p_mm))
        .unwrap_or(o.closest_mm);
    let miss = (!o.holed()).then(|| Miss {
        side: if o.lateral_mm.abs() < CENTRE_MM {
            MissSide::Centre
        } else if o.lateral_mm > 0.0 {
            MissSide::Right
        } else {
            MissSide::Left
        },
        lateral_mm: o.lateral_mm.abs(),
        length: match o.along_mm {
            Some(a) if a < 0.0 => Length::Short,
            _ => Length::Long,
        },
        along_mm: o.along_mm.unwrap_or(0.0).abs(),
    });
    PuttRecord::putt(
        &cfg.session_id,
        putt.hole,
        calibration_id,
        Putt {
            try_number: putt.try_number,
            max_tries: cfg.tries,
            cup_mm: point(putt.cup_mm),
            distance_in: putt.distance_in,
            distance_mm: putt.distance_in * MM_PER_IN,
            policy: cfg.policy.name().into(),
            strategy: strategy_log_name(putt.plan.strategy).into(),
            speed_code: putt.plan.speed,
            pitch_steps: putt.plan.pitch_steps.clamp(0, i32::from(u16::MAX)) as u16,
            theta3_rad: putt.theta3_rad,
            adjustment_rad: putt.adjustment_rad,
            path,
            closest_mm: point(o.closest_mm),
            closest_distance_mm: o.closest_distance_mm,
            rest_mm: point(rest),
            miss,
            holed: o.holed(),
            thresholds: Thresholds {
                cup_left,
                cup_right,
                ball,
            },
            capture: Some(cfg.capture.name().into()),
            roll: putt.roll.clone().map(Box::new),
            played_from: None,
            ball_lost: false,
            planned: putt.planned,
        },
    )
}

/// The putt log's view of a filtered roll: the smoothed path every
/// [`ROLL_SAMPLE_INTERVAL_S`], the launch, and the prediction at [`PREDICTION_TIMES_S`] with
/// its error against where the ball ended (`outcome`).
pub fn roll_log(r: &RollTrack, outcome: &PuttOutcome) -> Roll {
    let t0 = r.launch_time_s();
    let mut path = Vec::new();
    let mut next = f64::NEG_INFINITY;
    let last = r.smoothed.len().saturating_sub(1);
    for (k, e) in r.smoothed.iter().enumerate() {
        if e.t_s < next && k != last {
            continue;
        }
        next = e.t_s + ROLL_SAMPLE_INTERVAL_S;
        let [[a, b], [_, d]] = e.position_cov();
        let tr = a + d;
        let big = 0.5 * tr + (0.25 * tr * tr - (a * d - b * b)).max(0.0).sqrt();
        let p = e.position_mm();
        let g = e.slope_grade();
        path.push(FilteredSample {
            t_s: e.t_s - t0,
            x_mm: p[0],
            y_mm: p[1],
            z_mm: p[2],
            sigma_mm: big.max(0.0).sqrt(),
            speed_mm_s: e.speed_mm_s(),
            decel_mm_s2: e.deceleration_mm_s2(),
            grade_x: g[0],
            grade_y: g[1],
        });
    }
    let actual = match outcome.result {
        PuttResult::Holed => Some(outcome.closest_mm),
        PuttResult::Missed => outcome.rest_mm,
        PuttResult::Lost => None,
    };
    let holed = outcome.holed();
    let predictions = PREDICTION_TIMES_S
        .iter()
        .filter_map(|&after| {
            let p = r.prediction_at(t0 + after)?;
            Some(PredictionLog {
                after_s: after,
                rest_x_mm: p.rest_mm[0],
                rest_y_mm: p.rest_mm[1],
                radius95_mm: p.radius95_mm(),
                p_holed: p.p_holed,
                error_mm: actual.map(|a| (a[0] - p.rest_mm[0]).hypot(a[1] - p.rest_mm[1])),
                holed_call_right: (p.p_holed >= 0.5) == holed,
            })
        })
        .collect();
    let launch = r
        .launch
        .filter(|l| l.speed_mm_s.is_finite() && l.direction_rad.is_finite())
        .map(|l| LaunchLog {
            x_mm: l.p_mm[0],
            y_mm: l.p_mm[1],
            speed_mm_s: l.speed_mm_s,
            speed_sigma_mm_s: l.speed_sigma_mm_s,
            direction_rad: l.direction_rad,
        });
    Roll {
        end: match r.end {
            crate::capture::RollEnd::Still => "still",
            crate::capture::RollEnd::LeftView => "left_view",
            crate::capture::RollEnd::Vanished => "vanished",
            crate::capture::RollEnd::Timeout => "timeout",
        }
        .into(),
        sample_interval_s: ROLL_SAMPLE_INTERVAL_S,
        path,
        launch,
        predictions,
        call: r.call.map(|(t, c)| CallLog {
            words: c.words(),
            after_s: t - t0,
        }),
        points: r.points as u32,
        rejected: r.rejected as u32,
        raw: r
            .accepted
            .iter()
            .map(|m| RawPoint {
                t_s: m.t_s - t0,
                x_mm: m.p_mm[0],
                y_mm: m.p_mm[1],
                cov_mm2: crate::tracking::roll::ground_cov(&m.cov),
            })
            .collect(),
    }
}

/// The one line printed per putt.
pub fn putt_line(p: &PuttReport) -> String {
    let o = &p.outcome;
    let result = match o.result {
        PuttResult::Holed => "HOLED".to_string(),
        PuttResult::Missed => format!(
            "missed {} {:.1} in, {} {:.1} in",
            o.side(),
            o.lateral_mm.abs() / MM_PER_IN,
            o.length().unwrap_or("?"),
            o.along_mm.unwrap_or(0.0).abs() / MM_PER_IN
        ),
        PuttResult::Lost => format!("lost from view, passed {}", o.side()),
    };
    let rest = o
        .rest_distance_mm
        .map_or("  ?  ".to_string(), |d| format!("{:5.1}", d / MM_PER_IN));
    format!(
        "hole {:3} try {}  D {:6.1} in  {:8}  speed {}  pitch {:3}  θ {:+6.2}°{}  closest {:5.1} in  rest {} in  {}{}",
        p.hole,
        p.try_number,
        p.distance_in,
        p.plan.strategy.name(),
        p.plan.speed,
        p.plan.pitch_steps,
        p.theta3_rad.to_degrees(),
        if p.adjustment_rad != 0.0 {
            format!(" ({:+.2}°)", p.adjustment_rad.to_degrees())
        } else {
            String::new()
        },
        o.closest_distance_mm / MM_PER_IN,
        rest,
        result,
        p.planned
            .map_or(String::new(), |b| format!("  planned: {}", b.words()))
    )
}

/// Counts for the summary table.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    pub holes: u32,
    pub aborted: u32,
    /// Holes made within k tries, k = 1..=3 (index k-1).
    pub within: [u32; 3],
    pub putts: u32,
}

impl Tally {
    pub fn add(&mut self, h: &HoleReport) {
        self.holes += 1;
        self.putts += h.putts.len() as u32;
        if h.aborted.is_some() {
            self.aborted += 1;
        }
        if let Some(k) = h.holed_on {
            for (i, w) in self.within.iter_mut().enumerate() {
                if k as usize <= i + 1 {
                    *w += 1;
                }
            }
        }
    }

    pub fn rate(&self, k: usize) -> f64 {
        if self.holes == 0 {
            0.0
        } else {
            100.0 * f64::from(self.within[k - 1]) / f64::from(self.holes)
        }
    }
}

/// The summary table's distance bands: (label, from, to) in inches, the seed's 120–220 in.
const SUMMARY_BANDS: [(&str, f64, f64); 3] = [
    ("120-150 in", 0.0, 150.5),
    ("151-170 in", 150.5, 170.5),
    ("171-220 in", 170.5, f64::INFINITY),
];

/// The summary table's counts, added hole by hole as a session plays, so a session of any
/// length keeps only these counts, never its holes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Summary {
    bands: [Tally; 3],
    all: Tally,
}

impl Summary {
    pub fn add(&mut self, h: &HoleReport) {
        let d = h.distance_in.unwrap_or(f64::NAN);
        for ((_, lo, hi), t) in SUMMARY_BANDS.iter().zip(&mut self.bands) {
            if d >= *lo && d < *hi {
                t.add(h);
            }
        }
        self.all.add(h);
    }

    /// Every hole added.
    pub fn all(&self) -> &Tally {
        &self.all
    }

    /// The summary table: holes by distance band and overall, share made within 1, 2 and 3
    /// tries, next to the seed's figures for 120–220 in.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:<12} {:>6} {:>9} {:>11} {:>12} {:>8}",
            "band", "holes", "1st try", "within 2", "within 3", "aborted"
        );
        for ((name, _, _), t) in SUMMARY_BANDS.iter().zip(&self.bands) {
            if t.holes > 0 {
                let _ = writeln!(out, "{}", row(name, t));
            }
        }
        let _ = writeln!(out, "{}", row("all", &self.all));
        let _ = writeln!(
            out,
            "{:<12} {:>6} {:>8}% {:>10}% {:>11}%",
            "seed paper", 195, 54, 76, 92
        );
        out
    }
}

/// The summary table of `holes` ([`Summary::table`]).
pub fn summary_table(holes: &[HoleReport]) -> String {
    let mut s = Summary::default();
    for h in holes {
        s.add(h);
    }
    s.table()
}

fn row(name: &str, t: &Tally) -> String {
    format!(
        "{:<12} {:>6} {:>8.1}% {:>10.1}% {:>11.1}% {:>8}",
        name,
        t.holes,
        t.rate(1),
        t.rate(2),
        t.rate(3),
        t.aborted
    )
}
