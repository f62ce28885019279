//! Hand-made putt logs with a known mix of outcomes, shared by the `log_*` tests.
#![allow(dead_code, clippy::unwrap_used)]

use host::putt_log::*;
use protocol::golf::MM_PER_IN;

/// Cup at `distance_in` straight ahead; the ball's closest approach `closest_mm` to the right
/// of the cup and its rest `rest_mm` beyond it (or in the cup when holed).
pub fn putt(
    session: &str,
    hole: u32,
    try_number: u32,
    distance_in: f64,
    holed: bool,
    closest_mm: f64,
    rest_mm: f64,
) -> PuttRecord {
    let d_mm = distance_in * MM_PER_IN;
    let cup = PointMm::new(0.0, d_mm, 0.0);
    let (closest, rest) = if holed {
        (cup, cup)
    } else {
        (
            PointMm::new(closest_mm, d_mm, 21.3),
            PointMm::new(0.0, d_mm + rest_mm, 21.3),
        )
    };
    let path: Vec<PathSample> = (0..=20)
        .map(|i| {
            let f = f64::from(i) / 20.0;
            PathSample {
                t_s: f * 3.0,
                x_mm: closest.x_mm * f,
                y_mm: 250.0 + (rest.y_mm - 250.0) * f,
                z_mm: 21.3,
            }
        })
        .collect();
    let mut rec = PuttRecord::putt(
        session,
        hole,
        "rig-fixture",
        Putt {
            try_number,
            max_tries: 3,
            cup_mm: cup,
            distance_in,
            distance_mm: d_mm,
            policy: "arnie".into(),
            strategy: "approach".into(),
            speed_code: 252,
            pitch_steps: 60 + try_number as u16,
            theta3_rad: 0.06,
            adjustment_rad: if try_number > 1 { -0.004 } else { 0.0 },
            path,
            closest_distance_mm: closest.horizontal_distance_mm(&cup),
            closest_mm: closest,
            rest_mm: rest,
            miss: (!holed).then_some(Miss {
                side: MissSide::Right,
                lateral_mm: closest_mm,
                length: Length::Long,
                along_mm: rest_mm,
            }),
            holed,
            thresholds: Thresholds {
                cup_left: 58,
                cup_right: 61,
                ball: host::vision::BALL_LEVEL,
            },
            capture: None,
            roll: None,
            played_from: None,
            ball_lost: false,
            planned: None,
        },
    );
    rec.time_utc =
        LogTime::from_unix_seconds(1_800_000_000 + i64::from(hole * 10 + try_number)).unwrap();
    rec
}

pub fn aborted(
    session: &str,
    hole: u32,
    try_number: u32,
    reason: AbortReason,
    distance_in: Option<f64>,
) -> PuttRecord {
    PuttRecord::hole_aborted(
        session,
        hole,
        "rig-fixture",
        HoleAborted {
            try_number,
            reason,
            message: format!("{reason} during try {try_number}"),
            cup_mm: distance_in.map(|d| PointMm::new(0.0, d * MM_PER_IN, 0.0)),
            distance_in,
        },
    )
}

/// The fixed mix (see `log_stats.rs` for the table it must give).
pub fn mixed_session() -> Vec<PuttRecord> {
    let s = "fixture";
    vec![
        // 120-150 in
        putt(s, 1, 1, 130.0, true, 0.0, 0.0),
        putt(s, 2, 1, 140.0, false, 100.0, 500.0),
        putt(s, 2, 2, 140.0, true, 0.0, 0.0),
        putt(s, 3, 1, 145.0, false, 200.0, 600.0),
        putt(s, 3, 2, 145.0, false, 80.0, 150.0),
        putt(s, 3, 3, 145.0, false, 30.0, 90.0),
        // 151-170 in
        putt(s, 4, 1, 160.0, true, 0.0, 0.0),
        putt(s, 5, 1, 165.0, false, 300.0, 100.0),
        putt(s, 5, 2, 165.0, false, 40.0, 250.0),
        putt(s, 5, 3, 165.0, true, 0.0, 0.0),
        // 171-220 in
        putt(s, 6, 1, 200.0, false, 50.0, 200.0),
        putt(s, 6, 2, 200.0, true, 0.0, 0.0),
        putt(s, 7, 1, 210.0, true, 0.0, 0.0),
        putt(s, 8, 1, 180.0, false, 150.0, 300.0),
        aborted(s, 8, 2, AbortReason::LinkLost, Some(180.0)),
        putt(s, 9, 1, 190.0, false, 400.0, 700.0),
        // outside the bands
        putt(s, 10, 1, 100.0, true, 0.0, 0.0),
        aborted(s, 11, 1, AbortReason::CupNotFound, None),
    ]
}

/// Write records as a log via the real writer.
pub fn write_log(path: &std::path::Path, records: &[PuttRecord]) {
    let mut log = PuttLog::open_append(path).unwrap();
    for r in records {
        log.append(r).unwrap();
    }
}

pub fn arnie() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_arnie"))
}
