//! Flat export of a putt log: one CSV row per record (putts, and holes that ended abnormally),
//! with units in the column names, for spreadsheets and notebooks.

use std::io::Write;

use super::reader::LoadedLog;
use super::record::{Length, MissSide, PuttEvent};

/// The CSV header, in column order.
pub const CSV_COLUMNS: &[&str] = &[
    "file",
    "line",
    "kind",
    "time_utc",
    "session_id",
    "hole",
    "try",
    "max_tries",
    "calibration_id",
    "cup_x_mm",
    "cup_y_mm",
    "cup_z_mm",
    "distance_in",
    "distance_mm",
    "policy",
    "strategy",
    "speed_code",
    "pitch_steps",
    "theta3_rad",
    "theta3_deg",
    "adjustment_rad",
    "adjustment_deg",
    "path_samples",
    "closest_x_mm",
    "closest_y_mm",
    "closest_distance_mm",
    "rest_x_mm",
    "rest_y_mm",
    "rest_distance_mm",
    "miss_side",
    "miss_lateral_mm",
    "miss_length",
    "miss_along_mm",
    "holed",
    "cup_threshold_left",
    "cup_threshold_right",
    "ball_threshold",
    "abort_reason",
    "message",
];

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("cannot write CSV: {0}")]
    Csv(#[from] csv::Error),
}

/// Write every record of `logs` as CSV to `out`.
pub fn write_csv<'a>(
    logs: impl IntoIterator<Item = &'a LoadedLog>,
    out: impl Write,
) -> Result<(), ExportError> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(CSV_COLUMNS)?;
    let f = |v: f64| format!("{v}");
    for log in logs {
        let file = log.path.display().to_string();
        for lr in &log.records {
            let r = &lr.record;
            let mut row: Vec<String> = vec![
                file.clone(),
                lr.line.to_string(),
                String::new(),
                r.time_utc.to_rfc3339(),
                r.session_id.clone(),
                r.hole.to_string(),
            ];
            match &r.event {
                PuttEvent::Putt(p) => {
                    row[2] = "putt".into();
                    let (side, lateral, length, along) = match &p.miss {
                        Some(m) => (
                            match m.side {
                                MissSide::Left => "left",
                                MissSide::Right => "right",
                                MissSide::Centre => "centre",
                            },
                            f(m.lateral_mm),
                            match m.length {
                                Length::Long => "long",
                                Length::Short => "short",
                            },
                            f(m.along_mm),
                        ),
                        None => ("", String::new(), "", String::new()),
                    };
                    row.extend([
                        p.try_number.to_string(),
                        p.max_tries.to_string(),
                        r.calibration_id.clone(),
                        f(p.cup_mm.x_mm),
                        f(p.cup_mm.y_mm),
                        f(p.cup_mm.z_mm),
                        f(p.distance_in),
                        f(p.distance_mm),
                        p.policy.clone(),
                        p.strategy.clone(),
                        p.speed_code.to_string(),
                        p.pitch_steps.to_string(),
                        f(p.theta3_rad),
                        f(p.theta3_deg()),
                        f(p.adjustment_rad),
                        f(p.adjustment_deg()),
                        p.path.len().to_string(),
                        f(p.closest_mm.x_mm),
                        f(p.closest_mm.y_mm),
                        f(p.closest_distance_mm),
                        f(p.rest_mm.x_mm),
                        f(p.rest_mm.y_mm),
                        f(p.rest_distance_mm()),
                        side.into(),
                        lateral,
                        length.into(),
                        along,
                        p.holed.to_string(),
                        p.thresholds.cup_left.to_string(),
                        p.thresholds.cup_right.to_string(),
                        p.thresholds.ball.to_string(),
                        String::new(),
                        String::new(),
                    ]);
                }
                PuttEvent::HoleAborted(a) => {
                    row[2] = "hole_aborted".into();
                    let cup = |c: fn(&super::PointMm) -> f64| a.cup_mm.as_ref().map(c).map(f);
                    row.extend([
                        a.try_number.to_string(),
                        String::new(),
                        r.calibration_id.clone(),
                        cup(|c| c.x_mm).unwrap_or_default(),
                        cup(|c| c.y_mm).unwrap_or_default(),
                        cup(|c| c.z_mm).unwrap_or_default(),
                        a.distance_in.map(f).unwrap_or_default(),
                        a.distance_in
                            .map(|d| f(d * protocol::golf::MM_PER_IN))
                            .unwrap_or_default(),
                    ]);
                    // Stroke, path and miss columns are empty for an aborted hole.
                    row.resize(CSV_COLUMNS.len() - 2, String::new());
                    row.push(a.reason.as_str().into());
                    row.push(a.message.clone());
                }
            }
            debug_assert_eq!(row.len(), CSV_COLUMNS.len());
            w.write_record(&row)?;
        }
    }
    w.flush().map_err(csv::Error::from)?;
    Ok(())
}
