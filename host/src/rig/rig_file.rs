//! Reading the rig file that `arnie play --rig rig.toml` drives. Its schema is
//! [`protocol::rig_file`], the one definition the simulated world writes with; this module adds
//! what only the reader can do: resolve relative paths against the file's directory and refuse
//! values outside their ranges, naming the file and the field.

use std::path::{Path, PathBuf};

pub use protocol::rig_file::{CameraBackend, Cameras, Feeder, RigFile, SerialLink, DEFAULT_BAUD};
use protocol::rig_file::{HEARTBEAT_MS_MAX, HEARTBEAT_MS_MIN, MAX_TIME_SCALE};

/// Why a rig file cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RigFileError {
    #[error("cannot read rig file {}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{} is a calibration file, not a rig file (a rig file names its calibration file in \
         `calibration = \"...\"`)", path.display()
    )]
    CalibrationFile { path: PathBuf },
    #[error("malformed rig file {}", path.display())]
    Malformed {
        path: PathBuf,
        #[source]
        source: protocol::rig_file::ParseError,
    },
    #[error(
        "rig file {}: heartbeat_ms = {ms}: must be 5-100 ms (the controllers' watchdog is \
         500 ms)", path.display()
    )]
    Heartbeat { path: PathBuf, ms: u64 },
    #[error(
        "rig file {}: time_scale = {scale}: must be a number in (0, {max}] (a faster world \
         needs a heartbeat under {min_ms} ms)",
        path.display(),
        max = protocol::rig_file::MAX_TIME_SCALE,
        min_ms = protocol::rig_file::HEARTBEAT_MS_MIN
    )]
    TimeScale { path: PathBuf, scale: f64 },
    #[error("rig file {}: [{link}] port is empty", path.display())]
    EmptyPort { path: PathBuf, link: &'static str },
    #[error("rig file {}: [{link}] baud is 0", path.display())]
    ZeroBaud { path: PathBuf, link: &'static str },
}

/// Whether TOML text is a calibration file (what `calibrate cameras` writes) rather than a rig
/// file: the commonest mix-up, worth its own message.
fn is_calibration_file(text: &str) -> bool {
    text.parse::<toml::Table>().is_ok_and(|t| {
        t.get("format").and_then(|v| v.as_str()) == Some(calibration::CALIBRATION_FORMAT)
    })
}

/// Reading a [`RigFile`] from disk (a trait, as the schema lives in `protocol`).
pub trait LoadRigFile: Sized {
    /// Read and check a rig file; relative paths are resolved against its directory.
    fn load(path: &Path) -> Result<Self, RigFileError>;
}

impl LoadRigFile for RigFile {
    fn load(path: &Path) -> Result<RigFile, RigFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| RigFileError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let mut rig = RigFile::from_toml(&text).map_err(|source| {
            if is_calibration_file(&text) {
                RigFileError::CalibrationFile {
                    path: path.to_path_buf(),
                }
            } else {
                RigFileError::Malformed {
                    path: path.to_path_buf(),
                    source,
                }
            }
        })?;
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
        let path = path.to_path_buf();
        if let Some(ms) = rig.heartbeat_ms {
            if !(HEARTBEAT_MS_MIN..=HEARTBEAT_MS_MAX).contains(&ms) {
                return Err(RigFileError::Heartbeat { path, ms });
            }
        }
        if let Some(scale) = rig.time_scale {
            if !(scale.is_finite() && scale > 0.0 && scale <= MAX_TIME_SCALE) {
                return Err(RigFileError::TimeScale { path, scale });
            }
        }
        for (link, serial) in [("arm", &rig.arm), ("base", &rig.base)] {
            if serial.port.trim().is_empty() {
                return Err(RigFileError::EmptyPort { path, link });
            }
            if serial.baud == 0 {
                return Err(RigFileError::ZeroBaud { path, link });
            }
        }
        Ok(rig)
    }
}
