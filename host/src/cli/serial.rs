//! `--port` and `--baud`, shared by `arnie arm` and `arnie base`: one definition of the flags,
//! of opening the controller's port, and of which driver errors are configuration mistakes.

use super::Failure;
use crate::robot::{RobotError, SerialTransport};

/// The controller's serial line.
#[derive(Debug, clap::Args)]
pub struct SerialArgs {
    /// Serial port of the controller (e.g. /dev/ttyUSB0, or a firmware-sim pty).
    #[arg(long, global = true, default_value = "")]
    pub port: String,
    /// Line speed, bits per second.
    #[arg(long, global = true, default_value_t = 115_200)]
    pub baud: u32,
}

impl SerialArgs {
    /// Open the port of the `controller` named in the error (`arm`, `base`) when `--port` is
    /// missing.
    pub fn open(&self, controller: &str) -> Result<SerialTransport, Failure> {
        if self.port.is_empty() {
            return Err(Failure::Config(anyhow::anyhow!(
                "--port is required (the {controller} controller's serial port)"
            )));
        }
        SerialTransport::open(&self.port, self.baud).map_err(failure)
    }
}

/// Map driver errors onto exit codes: a missing or unusable port is configuration (2),
/// anything the robot did or refused is a failed job (1).
pub(crate) fn failure(e: RobotError) -> Failure {
    match e {
        RobotError::Open { .. }
        | RobotError::SchemaMismatch { .. }
        | RobotError::WrongDevice { .. } => Failure::Config(e.into()),
        e => Failure::Job(e.into()),
    }
}
