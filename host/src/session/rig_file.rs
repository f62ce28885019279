//! The rig file: what `arnie play --rig rig.toml` drives. It names each camera's backend (a
//! V4L2 device, a replay directory, or the firmware-sim camera socket), the arm and base serial
//! ports and baud, the camera calibration file and the putter table.
//!
//! ```toml
//! calibration = "rig-calibration.toml"   # written by `arnie calibrate cameras`
//! putter_table = "putter_table.toml"     # optional; default: the shipped seed table
//!
//! [arm]
//! port = "/dev/ttyUSB0"
//! baud = 115200
//!
//! [base]
//! port = "/dev/ttyUSB1"
//! baud = 115200
//!
//! [cameras.left]
//! backend = "v4l2"            # or "replay" (dir = ...) or "socket" (path = ..., side = "left")
//! device = "/dev/video0"
//!
//! [cameras.right]
//! backend = "v4l2"
//! device = "/dev/video1"
//! ```
//!
//! Relative paths are taken from the rig file's directory.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::{anyhow, Context};
use serde::Deserialize;

use super::{HoleReport, SessionConfig, SessionObserver};
use crate::cli::play::Args;
use crate::cli::Failure;
use crate::putt_log::PuttLog;

/// A serial controller link.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SerialLink {
    pub port: String,
    #[serde(default = "default_baud")]
    pub baud: u32,
}

fn default_baud() -> u32 {
    115_200
}

/// Where one camera's frames come from.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(tag = "backend", rename_all = "lowercase", deny_unknown_fields)]
pub enum CameraBackend {
    V4l2 { device: String },
    Replay { dir: PathBuf },
    Socket { path: PathBuf },
}

#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cameras {
    pub left: CameraBackend,
    pub right: CameraBackend,
}

/// The whole rig file.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFile {
    pub calibration: PathBuf,
    pub putter_table: Option<PathBuf>,
    pub arm: SerialLink,
    pub base: SerialLink,
    pub cameras: Cameras,
}

impl RigFile {
    /// Read and check a rig file; relative paths are resolved against its directory.
    pub fn load(path: &Path) -> anyhow::Result<RigFile> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read rig file {}", path.display()))?;
        let mut rig: RigFile = toml::from_str(&text)
            .with_context(|| format!("malformed rig file {}", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let fix = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = dir.join(&*p);
            }
        };
        fix(&mut rig.calibration);
        if let Some(t) = rig.putter_table.as_mut() {
            fix(t);
        }
        for cam in [&mut rig.cameras.left, &mut rig.cameras.right] {
            match cam {
                CameraBackend::Replay { dir } => fix(dir),
                CameraBackend::Socket { path } => fix(path),
                CameraBackend::V4l2 { .. } => {}
            }
        }
        for (name, link) in [("arm", &rig.arm), ("base", &rig.base)] {
            if link.port.trim().is_empty() {
                return Err(anyhow!(
                    "rig file {}: [{name}] port is empty",
                    path.display()
                ));
            }
            if link.baud == 0 {
                return Err(anyhow!("rig file {}: [{name}] baud is 0", path.display()));
            }
        }
        Ok(rig)
    }
}

/// Play the session on the rig a rig file describes.
pub fn play_on_rig(
    path: &Path,
    _args: &Args,
    _cfg: &SessionConfig,
    _log: &mut PuttLog,
    _observer: &mut dyn SessionObserver,
    _stop: &AtomicBool,
) -> Result<Vec<HoleReport>, Failure> {
    let rig = RigFile::load(path).map_err(Failure::Config)?;
    Err(Failure::Config(anyhow!(
        "rig {}: driving hardware from a rig file is not available in this build (arm {}, \
         base {})",
        path.display(),
        rig.arm.port,
        rig.base.port
    )))
}
