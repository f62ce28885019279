//! `arnie record`: recordings in MCAP (`convert` a recorded directory), and the MCAP and
//! Foxglove live-view side of `arnie play --record FILE.mcap` / `--live`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{anyhow, Context};

use super::{Failure, JobResult};
use crate::recording::convert::directory_to_mcap;
use crate::recording::mcap_replay::is_mcap;
use crate::recording::SessionRecording;

/// Where `arnie play --live` serves when no address is named: loopback only.
pub const DEFAULT_LIVE_ADDR: &str = "127.0.0.1:8765";

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: RecordCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum RecordCommand {
    /// Convert a recorded directory (index.csv and its images) into an MCAP file.
    Convert(ConvertArgs),
}

#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// The recorded directory.
    pub dir: PathBuf,
    /// The MCAP file to write (must not exist).
    #[arg(long, value_name = "FILE.mcap")]
    pub out: PathBuf,
}

pub fn run(a: Args) -> JobResult {
    match a.command {
        RecordCommand::Convert(c) => {
            let n = directory_to_mcap(&c.dir, &c.out)
                .with_context(|| format!("{} → {}", c.dir.display(), c.out.display()))
                .map_err(Failure::Job)?;
            println!("{n} frames written to {}", c.out.display());
            Ok(())
        }
    }
}

/// The session recording `arnie play` asked for: an MCAP file when `--record` names one, a
/// live view with `--live`; `None` when neither.
pub(crate) fn open_session_recording(
    record: Option<&Path>,
    live: Option<&str>,
) -> Result<Option<Arc<SessionRecording>>, Failure> {
    let mcap = record.filter(|p| is_mcap(p));
    if mcap.is_none() && live.is_none() {
        return Ok(None);
    }
    let mut rec = SessionRecording::new()
        .map_err(anyhow::Error::new)
        .map_err(Failure::Job)?;
    if let Some(p) = mcap {
        rec = rec
            .record_to(p)
            .with_context(|| format!("--record {}", p.display()))
            .map_err(Failure::Config)?;
    }
    if let Some(addr) = live {
        rec = rec
            .serve(addr)
            .with_context(|| format!("--live {addr}"))
            .map_err(Failure::Config)?;
        println!(
            "live view: ws://{}:{} (open it in Foxglove: Open connection, Foxglove WebSocket)",
            addr.rsplit_once(':').map_or(addr, |(h, _)| h),
            rec.live_port().unwrap_or(0)
        );
    }
    Ok(Some(Arc::new(rec)))
}

/// Close the session's recording, if any, and say where it is.
pub(crate) fn close_session_recording(rec: Option<Arc<SessionRecording>>) -> JobResult {
    let Some(rec) = rec else { return Ok(()) };
    let path = rec.mcap_path().map(Path::to_path_buf);
    let rec = Arc::into_inner(rec).ok_or_else(|| {
        Failure::Job(anyhow!(
            "the session recording is still in use and was not closed"
        ))
    })?;
    rec.finish().map_err(anyhow::Error::new)?;
    if let Some(p) = path {
        println!("recording: {}", p.display());
    }
    Ok(())
}

/// Put both links' traffic into the recording, their handshakes first.
pub(crate) fn tap_links(rec: &Arc<SessionRecording>, links: &crate::rig::Links) {
    use crate::recording::WireLink;
    // A link that is not connected has no traffic to record.
    let _ = links.with_arm(|a| a.link().set_wire_tap(rec.wire_tap(WireLink::Arm)));
    let _ = links.with_base(|b| b.link().set_wire_tap(rec.wire_tap(WireLink::Base)));
}

/// Each camera's focal centre (mm) and optic axis in the base frame, from the calibration.
pub(crate) fn camera_mounts(stereo: &calibration::StereoRig) -> [([f64; 3], [f64; 3]); 2] {
    let m = |c: &calibration::CalibratedCamera| {
        let (p, a) = (c.model.c, c.model.a);
        ([p.x, p.y, p.z], [a.x, a.y, a.z])
    };
    [m(&stereo.left), m(&stereo.right)]
}

/// One hole on the rendered simulated rig with its frames and putt records in `rec`: as
/// `sim::rendered::play_rendered_hole_recording`, with the hole placed on the recording's
/// timeline and the camera mounts recorded first.
#[cfg(feature = "sim")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn play_recorded_sim_hole(
    rec: &Arc<SessionRecording>,
    cfg: &crate::session::SessionConfig,
    sim: &crate::sim::SimConfig,
    hole: u32,
    seed: u64,
    log: &mut dyn crate::putt_log::PuttSink,
    observer: &mut dyn crate::session::SessionObserver,
    stop: &std::sync::atomic::AtomicBool,
    planner: Option<&mut dyn crate::session::PuttPlanner>,
) -> anyhow::Result<crate::session::HoleReport> {
    use crate::sim::rendered::RenderedSimRig;
    let (distance_in, bearing) = sim.draw_cup(seed);
    let mut rig = RenderedSimRig::with_cup_recording(
        sim,
        seed,
        distance_in,
        bearing,
        Some(rec.frame_sink()),
    )?;
    rec.begin_hole();
    tap_links(rec, rig.links());
    rec.calibration(rig.stereo());
    rec.transforms(0.0, camera_mounts(rig.stereo()));
    let mut log = crate::recording::RecordingLog {
        log,
        recording: rec,
    };
    let mut observer = crate::recording::RecordingObserver {
        inner: observer,
        recording: rec,
    };
    Ok(crate::session::play_hole_planned(
        &mut rig.rig(),
        cfg,
        hole,
        &mut log,
        &mut observer,
        stop,
        planner,
    )?)
}
