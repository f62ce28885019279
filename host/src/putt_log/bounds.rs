//! What a real session can write, as bounds a record read back must keep: counts (holes,
//! tries) and coordinates from outside are checked before anything sizes a table or a plot
//! by them. A log record beyond them is skipped with a warning naming its line, so one
//! absurd line (`"try": 4294967295`, a cup at 1e308 mm) cannot exhaust memory or hang a plot.

use super::record::{HoleAborted, PointMm, Putt, PuttEvent, PuttRecord};

/// Most tries per hole a session may be run with (`--tries`); the seed plays 3.
pub const MAX_TRIES: u32 = 100;
/// Most holes in one session (`--holes`).
pub const MAX_HOLES: u32 = 1_000_000;
/// Largest |x|, |y| or |z| of a position on a green, mm: 100 m from the robot.
pub const MAX_COORDINATE_MM: f64 = 100_000.0;
/// Largest putt distance D, inches (the same 100 m).
pub const MAX_DISTANCE_IN: f64 = MAX_COORDINATE_MM / 25.4;
/// Longest a tracked path may last, seconds.
pub const MAX_PATH_TIME_S: f64 = 3600.0;

/// Check that `r` is something a session could have written; the reason otherwise.
pub fn check_record(r: &PuttRecord) -> Result<(), String> {
    if r.hole == 0 {
        return Err("hole numbers start at 1".into());
    }
    if r.hole > MAX_HOLES {
        return Err(format!(
            "hole {} is more than the {MAX_HOLES} holes a session may have",
            r.hole
        ));
    }
    match &r.event {
        PuttEvent::Putt(p) => check_putt(p),
        PuttEvent::HoleAborted(a) => check_aborted(a),
    }
}

fn check_try(try_number: u32) -> Result<(), String> {
    if try_number == 0 {
        return Err("try numbers start at 1".into());
    }
    if try_number > MAX_TRIES {
        return Err(format!(
            "try {try_number} is more than the {MAX_TRIES} tries a hole may have"
        ));
    }
    Ok(())
}

fn check_distance_in(field: &str, d: f64) -> Result<(), String> {
    if !d.is_finite() || d < 0.0 {
        return Err(format!("{field} {} is not a distance", num(d)));
    }
    if d > MAX_DISTANCE_IN {
        return Err(format!(
            "{field} {} is farther than a green (at most {MAX_DISTANCE_IN:.0} in, 100 m)",
            num(d)
        ));
    }
    Ok(())
}

/// A number as an operator can read it: 1e308, not 309 digits.
fn num(v: f64) -> String {
    if v.is_finite() && v.abs() >= 1e7 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn check_mm(field: &str, v: f64) -> Result<(), String> {
    if !v.is_finite() || v.abs() > MAX_COORDINATE_MM {
        return Err(format!(
            "{field} {} is not on a green (finite, within ±{MAX_COORDINATE_MM} mm)",
            num(v)
        ));
    }
    Ok(())
}

fn check_point(field: &str, p: &PointMm) -> Result<(), String> {
    check_mm(&format!("{field}.x_mm"), p.x_mm)?;
    check_mm(&format!("{field}.y_mm"), p.y_mm)?;
    check_mm(&format!("{field}.z_mm"), p.z_mm)
}

fn check_angle(field: &str, rad: f64) -> Result<(), String> {
    if !rad.is_finite() || rad.abs() > std::f64::consts::TAU {
        return Err(format!(
            "{field} {rad} is not a turn (finite, within ±2π rad)"
        ));
    }
    Ok(())
}

fn check_putt(p: &Putt) -> Result<(), String> {
    check_try(p.try_number)?;
    if p.max_tries == 0 || p.max_tries > MAX_TRIES {
        return Err(format!(
            "max_tries {} is outside 1..={MAX_TRIES}",
            p.max_tries
        ));
    }
    if p.try_number > p.max_tries {
        return Err(format!(
            "try {} is past the {} tries of its hole",
            p.try_number, p.max_tries
        ));
    }
    check_distance_in("distance_in", p.distance_in)?;
    check_mm("distance_mm", p.distance_mm)?;
    check_point("cup_mm", &p.cup_mm)?;
    check_point("closest_mm", &p.closest_mm)?;
    check_point("rest_mm", &p.rest_mm)?;
    check_mm("closest_distance_mm", p.closest_distance_mm)?;
    check_angle("theta3_rad", p.theta3_rad)?;
    check_angle("adjustment_rad", p.adjustment_rad)?;
    for (k, s) in p.path.iter().enumerate() {
        if !s.t_s.is_finite() || s.t_s.abs() > MAX_PATH_TIME_S {
            return Err(format!("path[{k}].t_s {} is not a time on a putt", s.t_s));
        }
        check_mm(&format!("path[{k}].x_mm"), s.x_mm)?;
        check_mm(&format!("path[{k}].y_mm"), s.y_mm)?;
        check_mm(&format!("path[{k}].z_mm"), s.z_mm)?;
    }
    if let Some(m) = &p.miss {
        check_mm("miss.lateral_mm", m.lateral_mm)?;
        check_mm("miss.along_mm", m.along_mm)?;
    }
    Ok(())
}

fn check_aborted(a: &HoleAborted) -> Result<(), String> {
    check_try(a.try_number)?;
    if let Some(c) = &a.cup_mm {
        check_point("cup_mm", c)?;
    }
    if let Some(d) = a.distance_in {
        check_distance_in("distance_in", d)?;
    }
    Ok(())
}
