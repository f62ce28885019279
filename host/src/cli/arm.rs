//! `arnie arm`: drive the arm controller directly on its serial port — home, step, a whole
//! putting stroke, stop, reset, status. Every subcommand prints one JSON line on success.

use std::time::Duration;

use protocol::limits::BACKSWING_SPEED;
use protocol::ArmStatus;

use super::serial::{failure, SerialArgs};
use super::{Failure, JobResult};
use crate::robot::Arm;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub serial: SerialArgs,
    #[command(subcommand)]
    pub action: Action,
}

#[derive(Debug, clap::Subcommand)]
pub enum Action {
    /// Find every axis's home switch; positions become zero.
    Home,
    /// One relative move of all six axes (base, shoulder, elbow, left wrist, right wrist,
    /// gripper), waiting until it is done.
    Step {
        /// Speed code 1..=255 (96 backswing, 247–252 swings).
        #[arg(long)]
        speed: u8,
        /// Six relative step counts.
        #[arg(num_args = 6, allow_hyphen_values = true, value_name = "STEPS")]
        steps: Vec<i32>,
    },
    /// A putting stroke from the putter-set position: backswing Step(96, 0,0,0, P,P), hold,
    /// swing Step(S, 0,0,0, −2P,−2P). The whole stroke is checked before the backswing.
    Stroke {
        /// Backswing P in wrist steps (20..=280).
        #[arg(long)]
        pitch: i32,
        /// Swing speed code, 97..=255 (faster than the backswing's 96).
        #[arg(long, default_value_t = 252)]
        speed: u8,
        /// Hold at the top of the backswing, milliseconds.
        #[arg(long, default_value_t = 1000)]
        hold_ms: u64,
    },
    /// Stop every motor now.
    Stop,
    /// Clear a latched fault.
    Reset,
    /// Print positions, executed-command count and CRC, fault.
    Status,
}

fn status_json(s: &ArmStatus) -> serde_json::Value {
    serde_json::json!({
        "positions": s.positions,
        "executed": s.executed,
        "crc": s.crc,
        "fault": s.fault.map(|f| format!("{f:?}")),
        "homed": s.homed,
        "moving": s.moving,
        "queued": s.queued,
    })
}

pub fn run(args: Args) -> JobResult {
    let t = args.serial.open("arm")?;
    let mut arm = Arm::connect(t).map_err(failure)?;
    let stop = arm.link().stop_handle();
    // Ctrl-C, SIGTERM and SIGHUP send Stop at the driver's next wait; the job then exits 130.
    super::output::on_interrupt(move || stop.trigger());
    let out = match args.action {
        Action::Home => serde_json::json!({ "positions": arm.home().map_err(failure)? }),
        Action::Step { speed, steps } => {
            let steps: [i32; 6] = steps
                .try_into()
                .map_err(|_| Failure::Config(anyhow::anyhow!("step needs exactly six counts")))?;
            serde_json::json!({ "positions": arm.step(speed, steps).map_err(failure)? })
        }
        Action::Stroke {
            pitch,
            speed,
            hold_ms,
        } => {
            let s = arm
                .stroke(
                    BACKSWING_SPEED,
                    pitch,
                    speed,
                    Duration::from_millis(hold_ms),
                )
                .map_err(failure)?;
            serde_json::json!({ "top": s.top, "positions": s.end })
        }
        Action::Stop => serde_json::json!({ "positions": arm.stop().map_err(failure)? }),
        Action::Reset => {
            arm.reset().map_err(failure)?;
            status_json(&arm.status().map_err(failure)?)
        }
        Action::Status => status_json(&arm.status().map_err(failure)?),
    };
    super::output::line(out).map_err(|e| super::Failure::Job(super::output::write_failed(e)))?;
    if super::output::interrupted() {
        return Err(super::Failure::Interrupted);
    }
    Ok(())
}
