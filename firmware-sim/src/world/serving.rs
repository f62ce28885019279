//! Setting up the simulated world for the `firmware-sim` binary: the world with its cup and a
//! ball at address, the plant the serving loop drives, and the camera socket.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};

use protocol::rig_file::{CameraBackend, Cameras, Feeder, RigFile, SerialLink, DEFAULT_BAUD};

use super::green::GreenConfig;
use super::plant::WorldPlant;
use super::putter::PutterConfig;
use super::robot::RobotConfig;
use super::socket::{CameraServer, SharedWorldCameras};
use super::{World, WorldConfig, WorldError};

/// Shortest cup distance the served world accepts, inches (a foot: the ball at address is
/// in front of the base, and a shorter putt is a tap-in the cameras cannot frame).
pub const MIN_CUP_DISTANCE_IN: f64 = 12.0;
/// Longest, inches (50 ft, past what the putter table's strokes reach).
pub const MAX_CUP_DISTANCE_IN: f64 = 600.0;
/// Largest |cup bearing|, degrees: the cup must be in front of the robot.
pub const MAX_CUP_BEARING_DEG: f64 = 90.0;

/// What the binary's world options say.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    pub seed: u64,
    pub flat: bool,
    pub time_scale: f64,
    pub cameras: Option<PathBuf>,
    pub cup_distance_in: f64,
    pub cup_bearing_deg: f64,
}

/// Starting the served world failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServingError {
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(
        "--time-scale must be a number in (0, {max}], got {0}: a faster world would need a \
         heartbeat under the rig file's {min_ms} ms minimum, and arnie would refuse its rig file",
        max = protocol::rig_file::MAX_TIME_SCALE,
        min_ms = protocol::rig_file::HEARTBEAT_MS_MIN
    )]
    TimeScale(f64),
    #[error(
        "--cup-distance-in must be {MIN_CUP_DISTANCE_IN}..={MAX_CUP_DISTANCE_IN} in (a putt \
         from a foot to 50 ft), got {0}"
    )]
    CupDistance(f64),
    #[error("--cup-bearing-deg must be within ±{MAX_CUP_BEARING_DEG}° (in front of the cameras), got {0}")]
    CupBearing(f64),
    #[error("cannot write {path}: {source}")]
    RigDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write the rig file {path}: {source}")]
    RigFile {
        path: PathBuf,
        #[source]
        source: protocol::rig_file::SerializeError,
    },
    #[error("cannot serve the cameras on {path}: {source}")]
    Socket {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// A running world: the plant for `serve` and the camera server (removed on drop).
#[derive(Debug)]
pub struct ServedWorld {
    pub plant: WorldPlant,
    server: CameraServer,
}

impl ServedWorld {
    pub fn socket_path(&self) -> &Path {
        self.server.path()
    }
}

/// What [`write_rig_dir`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RigDir {
    /// The rig file for `arnie play --rig`.
    pub rig: PathBuf,
    /// The surveyed target field for `arnie calibrate cameras --points`.
    pub survey: PathBuf,
    /// Where the rig file expects the calibration (`arnie calibrate cameras --out`).
    pub calibration: PathBuf,
}

/// Write a hardware-in-the-loop rig directory for this served world: `rig.toml` naming the
/// arm and base pseudo-terminals, the camera socket for both cameras and as the ball return,
/// and `calibration.toml`; and `survey.csv`, the world's cameras surveyed on the target field
/// with `survey_noise_px` of reading noise. Both files are rewritten on every start (the ports
/// change); the calibration is left alone, and must be redone when the world seed changes.
pub fn write_rig_dir(
    dir: &Path,
    arm_port: &str,
    base_port: &str,
    served: &ServedWorld,
    survey_noise_px: f64,
) -> Result<RigDir, ServingError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ServingError::RigDir { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let (cameras, seed) = {
        let w = served.plant.shared();
        let w = w.lock().unwrap_or_else(PoisonError::into_inner);
        (*w.cameras(), w.config().seed)
    };
    let points = super::survey::survey(&cameras, survey_noise_px.max(0.0), seed);
    let out = RigDir {
        rig: dir.join("rig.toml"),
        survey: dir.join("survey.csv"),
        calibration: dir.join("calibration.toml"),
    };
    std::fs::write(&out.survey, super::survey::survey_csv(&points)).map_err(io(&out.survey))?;
    let socket = served.socket_path().to_path_buf();
    // The firmware's watchdog and session timeout run on world time: a host must ping k times
    // as often when the world runs k times faster than real time.
    let scale = served.plant.time_scale();
    let (time_scale, heartbeat_ms, note) = if scale > 1.0 {
        let ms = (100.0 / scale).floor().max(5.0);
        let warn = if 100.0 / scale < 5.0 {
            " (too slow for this time scale: expect watchdog stops)"
        } else {
            ""
        };
        (
            Some(scale),
            // At least 5 and at most 100 (scale > 1): a whole number of ms in range.
            Some(ms as u64),
            format!("# World time runs {scale}x faster than wall time{warn}.\n"),
        )
    } else {
        (None, None, String::new())
    };
    let link = |port: &str| SerialLink {
        port: port.to_string(),
        baud: DEFAULT_BAUD,
    };
    let file = RigFile {
        calibration: PathBuf::from("calibration.toml"),
        putter_table: None,
        heartbeat_ms,
        time_scale,
        arm: link(arm_port),
        base: link(base_port),
        cameras: Cameras {
            left: CameraBackend::Socket {
                path: socket.clone(),
            },
            right: CameraBackend::Socket {
                path: socket.clone(),
            },
        },
        feeder: Feeder::Socket { path: socket },
    };
    let body = file.to_toml().map_err(|source| ServingError::RigFile {
        path: out.rig.clone(),
        source,
    })?;
    let rig = format!(
        "# Written by firmware-sim for its world (seed {seed}); rewritten on every start.\n\
         # Calibrate first:  arnie calibrate cameras --points survey.csv --out calibration.toml\n\
         # Then:             arnie play --rig rig.toml\n{note}\n{body}"
    );
    std::fs::write(&out.rig, rig).map_err(io(&out.rig))?;
    Ok(out)
}

/// Refuse options the world, or the rig file written for it, could not honour, before
/// anything is bound or written.
pub fn check(o: &Options) -> Result<(), ServingError> {
    let t = o.time_scale;
    if !(t.is_finite() && t > 0.0 && t <= protocol::rig_file::MAX_TIME_SCALE) {
        return Err(ServingError::TimeScale(t));
    }
    let d = o.cup_distance_in;
    if !(MIN_CUP_DISTANCE_IN..=MAX_CUP_DISTANCE_IN).contains(&d) {
        return Err(ServingError::CupDistance(d));
    }
    let b = o.cup_bearing_deg;
    if !(b.is_finite() && b.abs() <= MAX_CUP_BEARING_DEG) {
        return Err(ServingError::CupBearing(b));
    }
    Ok(())
}

pub fn start(o: &Options) -> Result<ServedWorld, ServingError> {
    check(o)?;
    let cfg = if o.flat {
        WorldConfig {
            green: GreenConfig::flat(),
            putter: PutterConfig::default().ideal(),
            robot: RobotConfig::default().ideal(),
            ..WorldConfig::flat_ideal(o.seed)
        }
    } else {
        WorldConfig {
            seed: o.seed,
            ..WorldConfig::default()
        }
    };
    let mut world = World::new(cfg)?;
    world.set_cup_from_robot(
        o.cup_distance_in * protocol::golf::MM_PER_IN,
        o.cup_bearing_deg.to_radians(),
    )?;
    // The arm powers on at its home switches, which is the address pitch.
    world.place_ball_at_address();
    let shared = Arc::new(Mutex::new(world));
    let path = o.cameras.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("firmware-sim-{}-cameras.sock", std::process::id()))
    });
    let server = CameraServer::bind(&path, Arc::new(SharedWorldCameras::new(shared.clone())))
        .map_err(|source| ServingError::Socket {
            path: path.clone(),
            source,
        })?;
    Ok(ServedWorld {
        plant: WorldPlant::new(shared, o.time_scale),
        server,
    })
}
