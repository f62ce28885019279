//! The rig file: what `arnie play --rig rig.toml` drives. It names each camera's backend (a
//! V4L2 device, a replay directory, or the firmware-sim camera socket), the arm and base serial
//! ports and baud, the camera calibration file and the putter table.
//!
//! ```toml
//! calibration = "rig-calibration.toml"   # written by `arnie calibrate cameras`
//! putter_table = "putter_table.toml"     # optional; default: the shipped seed table
//! heartbeat_ms = 100                      # optional; idle-link ping, 5–100 ms (default 100)
//! time_scale = 1                          # optional; a simulator's world runs this much faster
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
//!
//! [feeder]                    # optional; default: the operator
//! backend = "operator"        # or "socket" (path = ...): firmware-sim's ball return
//! ```
//!
//! Relative paths are taken from the rig file's directory.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context};
use serde::Deserialize;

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

/// Who puts the ball back at address before each try.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
#[serde(tag = "backend", rename_all = "lowercase", deny_unknown_fields)]
pub enum Feeder {
    /// A person: asked and waited for when the terminal is interactive, told otherwise.
    #[default]
    Operator,
    /// The `firmware-sim` world's ball return, asked over its camera socket.
    Socket { path: PathBuf },
}

/// The whole rig file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFile {
    pub calibration: PathBuf,
    pub putter_table: Option<PathBuf>,
    /// Ping an idle controller link this often, ms (the protocol's 100 ms by default; a
    /// simulator running k times faster than real time needs 100/k).
    pub heartbeat_ms: Option<u64>,
    /// A simulator's world time per wall second (`firmware-sim --time-scale`): the session's
    /// holds and waits are scaled to it. 1 (the default) on real hardware.
    pub time_scale: Option<f64>,
    pub arm: SerialLink,
    pub base: SerialLink,
    pub cameras: Cameras,
    #[serde(default)]
    pub feeder: Feeder,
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
        if let Feeder::Socket { path } = &mut rig.feeder {
            fix(path);
        }
        if let Some(h) = rig.heartbeat_ms {
            if !(5..=100).contains(&h) {
                return Err(anyhow!(
                    "rig file {}: heartbeat_ms = {h}: must be 5-100 ms (the controllers' \
                     watchdog is 500 ms)",
                    path.display()
                ));
            }
        }
        if let Some(k) = rig.time_scale {
            if !(k.is_finite() && k > 0.0 && k <= 100.0) {
                return Err(anyhow!(
                    "rig file {}: time_scale = {k}: must be a number in (0, 100]",
                    path.display()
                ));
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
