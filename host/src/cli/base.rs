//! `arnie base`: drive the mobile base controller directly on its serial port — rotate,
//! translate, stop, reset, status. Every subcommand prints one JSON line on success.

use protocol::BaseStatus;

use super::serial::{failure, SerialArgs};
use super::JobResult;
use crate::robot::{Base, BasePose};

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

pub fn run(args: Args) -> JobResult {
    let t = args.serial.open("base")?;
    let mut base = Base::connect(t).map_err(failure)?;
    let stop = base.link().stop_handle();
    let _ = ctrlc::set_handler(move || stop.trigger());
    let out = match args.action {
        Action::Rotate {
            angle_deg,
            speed_deg_s,
        } => pose_json(
            &base
                .rotate(angle_deg.to_radians(), speed_deg_s.to_radians())
                .map_err(failure)?,
        ),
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
    println!("{out}");
    Ok(())
}
