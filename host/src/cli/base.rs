//! `arnie base`: drive the mobile base controller directly on its serial port — rotate,
//! translate, stop, reset, status. Every subcommand prints one JSON line on success.

use protocol::BaseStatus;

use super::serial::{failure, SerialArgs};
use super::{Failure, JobResult};
use crate::robot::{Base, BasePose};
use anyhow::anyhow;
use protocol::limits::{MAX_ROTATE_MRAD_S, MAX_TRANSLATE_MM_S};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub serial: SerialArgs,
    #[command(subcommand)]
    pub action: Action,
}

#[derive(Debug, clap::Subcommand)]
pub enum Action {
    /// Turn in place (counter-clockwise seen from above is positive).
    Rotate {
        /// Angle, degrees.
        #[arg(long, allow_hyphen_values = true)]
        angle_deg: f64,
        /// Turn rate, degrees per second.
        #[arg(long, default_value_t = 30.0)]
        speed_deg_s: f64,
    },
    /// Roll straight along the heading (forward is positive).
    Translate {
        /// Distance, millimetres.
        #[arg(long, allow_hyphen_values = true)]
        distance_mm: f64,
        /// Speed, millimetres per second (at most 2000).
        #[arg(long, default_value_t = 200.0)]
        speed_mm_s: f64,
    },
    /// Stop now.
    Stop,
    /// Clear a latched fault.
    Reset,
    /// Print heading, odometry, executed-command count and CRC, fault.
    Status,
}

fn pose_json(p: &BasePose) -> serde_json::Value {
    serde_json::json!({
        "heading_rad": p.heading_rad,
        "heading_deg": p.heading_rad.to_degrees(),
        "odometer_mm": p.odometer_mm,
    })
}

fn status_json(s: &BaseStatus) -> serde_json::Value {
    let p = BasePose::from(s);
    serde_json::json!({
        "heading_rad": p.heading_rad,
        "heading_deg": p.heading_rad.to_degrees(),
        "odometer_mm": p.odometer_mm,
        "executed": s.executed,
        "crc": s.crc,
        "fault": s.fault.map(|f| format!("{f:?}")),
        "moving": s.moving,
    })
}

/// The operator's degrees checked in degrees, with the allowed range, before the port is used
/// for a motion (the driver's own checks speak its radians and micro-units).
fn check_rotate(angle_deg: f64, speed_deg_s: f64) -> Result<(), Failure> {
    // The wire carries the angle in whole micro-radians in an i32.
    let max_angle = (f64::from(i32::MAX) * 1e-6).to_degrees().floor();
    if !(angle_deg.is_finite() && angle_deg.abs() <= max_angle) {
        return Err(Failure::Config(anyhow!(
            "--angle-deg {angle_deg}: the angle must be between -{max_angle} and {max_angle} degrees"
        )));
    }
    let max_speed = (f64::from(MAX_ROTATE_MRAD_S) * 1e-3).to_degrees();
    if !(speed_deg_s.is_finite() && speed_deg_s > 0.0 && speed_deg_s <= max_speed) {
        return Err(Failure::Config(anyhow!(
            "--speed-deg-s {speed_deg_s}: the turn rate must be above 0 and at most \
             {max_speed:.1} degrees per second"
        )));
    }
    Ok(())
}

fn check_translate(distance_mm: f64, speed_mm_s: f64) -> Result<(), Failure> {
    // The wire carries the distance in whole micrometres in an i32.
    let max_distance = (f64::from(i32::MAX) * 1e-3).floor();
    if !(distance_mm.is_finite() && distance_mm.abs() <= max_distance) {
        return Err(Failure::Config(anyhow!(
            "--distance-mm {distance_mm}: the distance must be between -{max_distance} and \
             {max_distance} mm"
        )));
    }
    let max_speed = f64::from(MAX_TRANSLATE_MM_S);
    if !(speed_mm_s.is_finite() && speed_mm_s > 0.0 && speed_mm_s <= max_speed) {
        return Err(Failure::Config(anyhow!(
            "--speed-mm-s {speed_mm_s}: the speed must be above 0 and at most {max_speed} mm/s"
        )));
    }
    Ok(())
}

pub fn run(args: Args) -> JobResult {
    match args.action {
        Action::Rotate {
            angle_deg,
            speed_deg_s,
        } => check_rotate(angle_deg, speed_deg_s)?,
        Action::Translate {
            distance_mm,
            speed_mm_s,
        } => check_translate(distance_mm, speed_mm_s)?,
        _ => {}
    }
    let t = args.serial.open("base")?;
    let mut base = Base::connect(t).map_err(failure)?;
    let stop = base.link().stop_handle();
    // Ctrl-C, SIGTERM and SIGHUP send Stop at the driver's next wait; the job then exits 130.
    super::output::on_interrupt(move || stop.trigger());
    let out = match args.action {
        Action::Rotate {
            angle_deg,
            speed_deg_s,
        } => pose_json({
            &base
                .rotate(angle_deg.to_radians(), speed_deg_s.to_radians())
                .map_err(failure)?
        }),
        Action::Translate {
            distance_mm,
            speed_mm_s,
        } => pose_json(&base.translate(distance_mm, speed_mm_s).map_err(failure)?),
        Action::Stop => pose_json(&base.stop().map_err(failure)?),
        Action::Reset => {
            base.reset().map_err(failure)?;
            status_json(&base.status().map_err(failure)?)
        }
        Action::Status => status_json(&base.status().map_err(failure)?),
    };
    super::output::line(out).map_err(|e| super::Failure::Job(super::output::write_failed(e)))?;
    if super::output::interrupted() {
        return Err(super::Failure::Interrupted);
    }
    Ok(())
}
