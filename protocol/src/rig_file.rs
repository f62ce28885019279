//! The hardware rig file: what `arnie play --rig rig.toml` drives, and what `firmware-sim
//! --world --rig-dir` writes for its served world. One schema for both sides: the host parses it
//! with [`RigFile::from_toml`] (and resolves its paths and checks its ranges), the world writes
//! it with [`RigFile::to_toml`]. Golden tests in `tests/rig_file.rs` pin the text.
//!
//! It names each camera's backend (a V4L2 device, a replay directory, or the firmware-sim camera
//! socket), the arm and base serial ports and baud, the camera calibration file and the putter
//! table.
//!
//! ```toml
//! calibration = "rig-calibration.toml"   # written by `arnie calibrate cameras`
//! putter_table = "putter_table.toml"     # optional; default: the shipped seed table
//! heartbeat_ms = 100                      # optional; idle-link ping, 5–100 ms (default 100)
//! time_scale = 1                          # optional; a simulator's world runs this much faster (≤ 20)
//!
//! [arm]
//! port = "/dev/ttyUSB0"
//! baud = 115200               # optional; default 115200
//!
//! [base]
//! port = "/dev/ttyUSB1"
//! baud = 115200
//!
//! [cameras.left]
//! backend = "v4l2"            # or "replay" (dir = ...) or "socket" (path = ...)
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
//! Unknown keys are refused. Relative paths are meant from the rig file's directory; resolving
//! them is the reader's job, since only it knows where the file was.

extern crate std;

use std::path::PathBuf;
use std::string::String;

use serde::{Deserialize, Serialize};

/// Why a rig file's text cannot be parsed: the line, column and key, and what was expected.
pub type ParseError = toml::de::Error;
/// Why a rig file cannot be written (a path that is not UTF-8).
pub type SerializeError = toml::ser::Error;

/// The baud of a serial link the rig file does not give one for.
pub const DEFAULT_BAUD: u32 = 115_200;

/// A serial controller link.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SerialLink {
    pub port: String,
    #[serde(default = "default_baud")]
    pub baud: u32,
}

fn default_baud() -> u32 {
    DEFAULT_BAUD
}

/// Where one camera's frames come from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "backend", rename_all = "lowercase", deny_unknown_fields)]
pub enum CameraBackend {
    V4l2 { device: String },
    Replay { dir: PathBuf },
    Socket { path: PathBuf },
}

/// Both cameras' backends.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cameras {
    pub left: CameraBackend,
    pub right: CameraBackend,
}

/// Who puts the ball back at address before each try.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(tag = "backend", rename_all = "lowercase", deny_unknown_fields)]
pub enum Feeder {
    /// A person: asked and waited for when the terminal is interactive, told otherwise.
    #[default]
    Operator,
    /// The `firmware-sim` world's ball return, asked over its camera socket.
    Socket { path: PathBuf },
}

/// Fastest idle-link heartbeat a rig file may ask for, ms.
pub const HEARTBEAT_MS_MIN: u64 = 5;
/// Slowest idle-link heartbeat, ms (the protocol's, well inside the 500 ms watchdog).
pub const HEARTBEAT_MS_MAX: u64 = 100;
/// Largest `time_scale`: a world k times faster than real time needs a heartbeat every
/// 100/k ms, and the fastest allowed is [`HEARTBEAT_MS_MIN`], so k ≤ 100/5 = 20.
pub const MAX_TIME_SCALE: f64 = (HEARTBEAT_MS_MAX / HEARTBEAT_MS_MIN) as f64;

/// The whole rig file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFile {
    pub calibration: PathBuf,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub putter_table: Option<PathBuf>,
    /// Ping an idle controller link this often, ms (the protocol's 100 ms by default; a
    /// simulator running k times faster than real time needs 100/k).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heartbeat_ms: Option<u64>,
    /// A simulator's world time per wall second (`firmware-sim --time-scale`): the session's
    /// holds and waits are scaled to it. 1 (the default) on real hardware.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_scale: Option<f64>,
    pub arm: SerialLink,
    pub base: SerialLink,
    pub cameras: Cameras,
    #[serde(default)]
    pub feeder: Feeder,
}

impl RigFile {
    /// Parse a rig file's text. The error names the line, column and key that is wrong.
    pub fn from_toml(text: &str) -> Result<RigFile, ParseError> {
        toml::from_str(text)
    }

    /// The rig file's text: the keys in schema order, one table per link, camera and feeder.
    /// Fails only for a path that is not UTF-8 (TOML strings are).
    pub fn to_toml(&self) -> Result<String, SerializeError> {
        toml::to_string(self)
    }
}
