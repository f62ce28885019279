//! Setting up the simulated world for the `firmware-sim` binary: the world with its cup and a
//! ball at address, the plant the serving loop drives, and the camera socket.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use super::green::GreenConfig;
use super::plant::WorldPlant;
use super::putter::PutterConfig;
use super::robot::RobotConfig;
use super::socket::{CameraServer, SharedWorldCameras};
use super::{World, WorldConfig, WorldError};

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
    #[error("--time-scale must be a positive number, got {0}")]
    TimeScale(f64),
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

pub fn start(o: &Options) -> Result<ServedWorld, ServingError> {
    if !(o.time_scale.is_finite() && o.time_scale > 0.0) {
        return Err(ServingError::TimeScale(o.time_scale));
    }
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
    world.set_cup_from_robot(o.cup_distance_in * 25.4, o.cup_bearing_deg.to_radians())?;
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
