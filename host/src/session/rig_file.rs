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

/// Play the session on the rig a rig file describes: open it (calibration, cameras, both
/// controllers with their handshakes), then play `--holes` holes. The ball is placed by the
/// rig's feeder: the operator (asked before each try when the terminal is interactive) or the
/// simulator's ball return.
pub fn play_on_rig(
    path: &Path,
    args: &Args,
    cfg: &SessionConfig,
    log: &mut PuttLog,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
) -> Result<Vec<HoleReport>, Failure> {
    use std::io::IsTerminal;
    let rig = RigFile::load(path).map_err(Failure::Config)?;
    let mut cfg = cfg.clone();
    if let (Some(t), None) = (&rig.putter_table, &args.table) {
        cfg.table = crate::strategy::PutterTable::load(t)
            .with_context(|| format!("rig {}: putter_table", path.display()))
            .map_err(Failure::Config)?;
    }
    let opts = crate::rig::OpenOptions {
        record_dir: args.record.clone(),
        time_scale: rig.time_scale.unwrap_or(1.0),
        heartbeat: rig
            .heartbeat_ms
            .map_or(crate::rig::OpenOptions::default().heartbeat, |ms| {
                std::time::Duration::from_millis(ms)
            }),
        feeder: match &rig.feeder {
            Feeder::Socket { path } => crate::rig::FeederMode::Socket(path.clone()),
            Feeder::Operator if std::io::stdin().is_terminal() => crate::rig::FeederMode::Prompt,
            Feeder::Operator => crate::rig::FeederMode::Announce,
        },
        ..crate::rig::OpenOptions::default()
    };
    let mut hw = match crate::rig::HardwareRig::open(&rig, &opts) {
        Ok(hw) => hw,
        // What the rig file names cannot be opened: a configuration error.
        Err(e @ crate::rig::RigError::Open(_)) => {
            return Err(Failure::Config(
                anyhow::Error::new(e).context(format!("rig {}", path.display())),
            ))
        }
        Err(e) => {
            return Err(Failure::Job(
                anyhow::Error::new(e).context(format!("rig {}", path.display())),
            ))
        }
    };
    println!(
        "rig {}: arm {}, base {}, calibration {}",
        path.display(),
        rig.arm.port,
        rig.base.port,
        hw.stereo().id
    );
    // Ctrl-C must stop a motion in progress, not only the next one: the drivers send Stop at
    // their next wait when their stop handle is triggered.
    let handles = (
        hw.links().with_arm(|a| a.link().stop_handle()),
        hw.links().with_base(|b| b.link().stop_handle()),
    );
    let session_over = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        if let (Ok(arm), Ok(base)) = handles {
            let over = &session_over;
            scope.spawn(move || {
                while !over.load(std::sync::atomic::Ordering::SeqCst) {
                    if stop.load(std::sync::atomic::Ordering::SeqCst) {
                        arm.trigger();
                        base.trigger();
                        break;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
            });
        }
        let result = play_holes(&mut hw, args, &cfg, log, observer, stop);
        session_over.store(true, std::sync::atomic::Ordering::SeqCst);
        result
    })
}

fn play_holes(
    hw: &mut crate::rig::HardwareRig,
    args: &Args,
    cfg: &SessionConfig,
    log: &mut PuttLog,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
) -> Result<Vec<HoleReport>, Failure> {
    let mut reports = Vec::new();
    for hole in 1..=args.holes {
        if stop.load(std::sync::atomic::Ordering::SeqCst) {
            break;
        }
        let r = super::play_hole(&mut hw.rig(), cfg, hole, log, observer, stop)
            .with_context(|| format!("hole {hole}"))
            .map_err(Failure::Job)?;
        let ended = r.aborted.is_some();
        reports.push(r);
        if ended {
            // A fault or lost link on real hardware needs the operator before anything else.
            break;
        }
    }
    Ok(reports)
}
