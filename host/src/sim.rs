//! Host's simulated rigs, behind the default `sim` cargo feature (a build for the real robot,
//! `--no-default-features`, links neither the simulated world nor its renderer):
//!
//! - [`projected`]: the fast rig. The world's true cup and ball projected into its cameras
//!   with pixel noise, motion on the firmware's step schedule; no firmware, frames or vision.
//! - [`rendered`]: the full-fidelity rig. The real controller firmware behind the wire
//!   protocol, rendered camera frames, the capture path and the vision.
//! - [`engine`]: what the rendered rig runs on: the world, both controllers' firmware and the
//!   cameras on one virtual clock.
//!
//! This module holds what both rigs share: the named greens and hole layout ([`SimConfig`]),
//! the cameras' survey calibration, and how a seeded run is spread over threads and written in
//! hole order ([`hole_seed`], [`run_ordered`]). Threads are the caller's: a rig plays one hole
//! on the thread that calls it.
//!
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use host::sim::rendered::RenderedSimRig;
//! use host::sim::{GreenPreset, SimConfig};
//! use host::session::{Quiet, SessionConfig};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut log = host::putt_log::PuttLog::open_append("putts.jsonl")?;
//! let sim = SimConfig::new(GreenPreset::Flat);
//! let mut rig = RenderedSimRig::for_hole(&sim, 7)?;
//! let report = rig.play(&SessionConfig::default(), 1, &mut log, &mut Quiet, &AtomicBool::new(false))?;
//! # let _ = report; Ok(()) }
//! ```

pub mod engine;
pub mod oracle;
pub mod projected;
pub mod rendered;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Condvar, Mutex};
use std::time::Duration;

use calibration::{calibrate, Correspondence, Method, StereoRig};
use firmware_sim::world::camera::{PinholeCamera, Side};
use firmware_sim::world::green::GreenConfig;
use firmware_sim::world::putter::PutterConfig;
use firmware_sim::world::robot::RobotConfig;
use firmware_sim::world::WorldConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use crate::putt_log::PuttRecord;
use crate::session::SessionError;

pub use projected::{play_rig_hole, play_sim_hole, SimHole};

/// A named simulated green.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GreenPreset {
    /// The simulator's default world (`WorldConfig::default()`, also what `firmware-sim
    /// --world` serves): a lab putting surface like the seed's, a 0.15 % tilt with ±4 mm
    /// undulations, and a putter whose face is off by 0.55° (1 σ) at impact. See
    /// [`SimConfig::new`] for why.
    Default,
    /// A strongly breaking outdoor green (`GreenConfig::outdoor()`: 0.6 % tilt, ±12 mm hills)
    /// and a rigidly clamped putter (0.25° face error).
    Rough,
    /// A green like the tour's (`GreenConfig::tour()`: Stimp 11.5 ft, a 1.2 % fall with
    /// undulations over metres, a tier and a false front) and the rigidly clamped putter.
    Tour,
    /// A flat green, with the standard strike and base errors.
    Flat,
    /// Flat and noise-free: perfect strikes, exact turns, noise-free cameras.
    Ideal,
}

impl GreenPreset {
    pub fn name(self) -> &'static str {
        match self {
            GreenPreset::Default => "default",
            GreenPreset::Rough => "rough",
            GreenPreset::Tour => "tour",
            GreenPreset::Flat => "flat",
            GreenPreset::Ideal => "ideal",
        }
    }

    /// Every preset, in the order the command line lists them.
    pub const ALL: [GreenPreset; 5] = [
        GreenPreset::Default,
        GreenPreset::Rough,
        GreenPreset::Tour,
        GreenPreset::Flat,
        GreenPreset::Ideal,
    ];
}

/// How the simulated holes are laid out and seen.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    pub green: GreenPreset,
    /// Holes are cut this far from the base centre (seed: 120–220 in).
    pub min_distance_in: f64,
    pub max_distance_in: f64,
    /// And this far off the robot's forward direction, either way.
    pub max_bearing_rad: f64,
    /// Noise of the cup and ball centroids, pixels (1 σ).
    pub centroid_noise_px: f64,
    /// Noise of the calibration target's pixels, pixels (1 σ).
    pub calibration_noise_px: f64,
    /// Time to switch camera and video mask between snaps.
    pub switch_lag: Duration,
    /// Wait between the sixth and seventh snap for the ball to stop (seed: 4 s).
    pub rest_wait: Duration,
    /// Give up on the trigger after this long.
    pub trigger_timeout: Duration,
    /// Base turning rate, mrad/s.
    pub turn_rate_mrad_s: i32,
    /// Base driving speed, mm/s.
    pub drive_rate_mm_s: i32,
    /// The world template (green, ball, cup, putter, robot, cameras); its seed is replaced
    /// per hole.
    pub world: WorldConfig,
    /// On one green (`--one-green`), the base is placed on a marked spot within this area of
    /// the green (world frame, mm: `[x_min, x_max, y_min, y_max]`), facing up to
    /// `spot_max_heading_rad` either side of +Y.
    pub spot_area_mm: [f64; 4],
    pub spot_max_heading_rad: f64,
    /// How well the operator's survey of a marked spot knows where the base stands: 1 σ of
    /// its position (mm) and heading (radians). A tape and a sighted line on marks: 5 mm and
    /// 0.1°.
    pub survey_sigma_mm: f64,
    pub survey_sigma_rad: f64,
}

impl SimConfig {
    /// The cup of hole seed `seed`: its distance from the base centre (inches) and bearing
    /// (radians, left of forward), drawn within this configuration's ranges. Every simulated
    /// rig draws its holes here, so one seed is the same hole on each of them.
    pub fn draw_cup(&self, seed: u64) -> (f64, f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x686f_6c65);
        let distance_in = rng.gen_range(self.min_distance_in..=self.max_distance_in);
        let bearing = rng.gen_range(-self.max_bearing_rad..=self.max_bearing_rad);
        (distance_in, bearing)
    }

    /// The green's edge in the world frame, `[x_min, x_max, y_min, y_max]` mm: the world's
    /// green extent. A per-hole simulated hole begins with the robot at the world origin,
    /// facing +Y, so there the hole frame is the world frame; on one green the hole frame
    /// stands at the base's spot (`PlayOutConfig::on_green`).
    pub fn green_mm(&self) -> [f64; 4] {
        self.world.green.extent_mm
    }

    /// The base's spot on a one-green session's hole `seed`: position (world frame, mm) and
    /// heading (radians from the power-on heading), drawn within `spot_area_mm` and
    /// `spot_max_heading_rad`.
    pub fn draw_spot(&self, seed: u64) -> ([f64; 2], f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7370_6f74);
        let [x0, x1, y0, y1] = self.spot_area_mm;
        let p = [rng.gen_range(x0..=x1), rng.gen_range(y0..=y1)];
        let h = rng.gen_range(-self.spot_max_heading_rad..=self.spot_max_heading_rad);
        (p, h)
    }

    /// The rig for a preset.
    ///
    /// The default green is where the seed's results (54 % first try, 76 % within two, 92 %
    /// within three at 120–220 in) are reproduced. What sets those rates is the balance between
    /// errors the feedback can learn — the green's break, the same on every try from the same
    /// spot — and errors it cannot, which differ on every strike. An outdoor green (0.6 % tilt,
    /// ±12 mm hills) with a rigidly clamped putter (0.25° face error) is mostly break: missed
    /// first putts pass a mean 205 mm from the cup, feedback brings that to 136 and 113 mm on
    /// the second and third, and 300 holes make 24 % / 59 % / 80 %. A laboratory green like the
    /// seed's is flatter — a 0.15 % fall (1.5 mm per metre, a carpet or indoor green laid on a
    /// floor) with undulations of ±4 mm over half a metre — and the seed's robot holds a
    /// cut-down putter between two gripper fingers, whose face turns by about half a degree at
    /// impact (a good amateur's face-angle spread). There missed putts pass a mean 116 mm from
    /// the cup on every try: what is left after the first is strike scatter, which feedback
    /// cannot learn. That is the simulator's default world; on it the
    /// session measures 53 % / 79 % / 91 % over 300 holes (fast rig; 54 / 81 / 92 % rendered).
    pub fn new(green: GreenPreset) -> Self {
        let mut world = WorldConfig::default();
        let (centroid, calib) = match green {
            GreenPreset::Default => (0.25, 0.2),
            GreenPreset::Rough => {
                world.green = GreenConfig::outdoor();
                world.putter = world.putter.rigid();
                (0.25, 0.2)
            }
            GreenPreset::Tour => {
                world.green = GreenConfig::tour();
                world.putter = world.putter.rigid();
                (0.25, 0.2)
            }
            GreenPreset::Flat => {
                world.green = GreenConfig::flat();
                (0.25, 0.2)
            }
            GreenPreset::Ideal => {
                world.green = GreenConfig::flat();
                world.putter = PutterConfig::default().ideal();
                world.robot = RobotConfig::default().ideal();
                world.cameras.mount_position_sigma_mm = 0.0;
                world.cameras.mount_rotation_sigma_rad = 0.0;
                (0.0, 0.0)
            }
        };
        SimConfig {
            green,
            min_distance_in: 120.0,
            max_distance_in: 220.0,
            max_bearing_rad: 8f64.to_radians(),
            centroid_noise_px: centroid,
            calibration_noise_px: calib,
            switch_lag: Duration::from_millis(2),
            rest_wait: Duration::from_secs(4),
            trigger_timeout: Duration::from_secs(3),
            turn_rate_mrad_s: 500,
            drive_rate_mm_s: 200,
            world,
            // Within the greens' 10 × 13.5 m: cups 3–5.6 m ahead stay more than half a metre
            // inside the edges.
            spot_area_mm: [-1_500.0, 1_500.0, -500.0, 2_000.0],
            spot_max_heading_rad: 25f64.to_radians(),
            survey_sigma_mm: 5.0,
            survey_sigma_rad: 0.1f64.to_radians(),
        }
    }
}

/// Which simulated rig plays a hole: `Rendered` runs the controller firmware behind the wire
/// protocol and sees rendered camera frames through the capture path and vision; `Fast`
/// projects the true cup and ball into the cameras with pixel noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimRigKind {
    Rendered,
    Fast,
}

impl SimRigKind {
    pub fn name(self) -> &'static str {
        match self {
            SimRigKind::Rendered => "rendered",
            SimRigKind::Fast => "fast",
        }
    }
}

/// The ball filter's priors for a green from its description, as a survey of the green would
/// give them: the Stimp reading (rolling resistance), the overall tilt (its size as the 1 σ of
/// the tilt pull on each axis, its direction unknown), and the undulations. For a field of
/// Gaussian hills of height A (drawn uniformly from 0.5–1.5 × the amplitude, random sign),
/// size σ and density n per area, the slope on each axis has variance n·E\[A²\]·π/2
/// (∫(∂h/∂x)² over one hill is A²·π/2), and it decorrelates over about a hill's size.
pub fn roll_priors(green: &GreenConfig, filter: &mut crate::tracking::filter::FilterConfig) {
    use crate::tracking::filter::{G_MM_S2, ROLLING_SHARE};
    let k = ROLLING_SHARE * G_MM_S2;
    filter.stimp_ft = green.stimpmeter_ft;
    filter.tilt_sigma_mm_s2 = k * green.tilt.abs();
    // E[A²] for A uniform on [0.5, 1.5]·a: a²·(1.5³ − 0.5³)/3.
    let mean_a2 = green.amplitude_mm.powi(2) * (1.5f64.powi(3) - 0.5f64.powi(3)) / 3.0;
    let density_per_mm2 = green.hill_density_per_m2 * 1e-6;
    let slope_var = density_per_mm2 * mean_a2 * std::f64::consts::FRAC_PI_2;
    filter.undulation_sigma_mm_s2 = k * slope_var.sqrt();
    if green.hill_size_mm > 0.0 && slope_var > 0.0 {
        filter.undulation_length_mm = green.hill_size_mm;
    }
}

/// The seed of hole `index` under master seed `seed`: SplitMix64 of both, so neighbouring
/// holes and neighbouring master seeds get unrelated streams.
pub fn hole_seed(seed: u64, index: usize) -> u64 {
    fn splitmix64(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    splitmix64(seed ^ splitmix64(index as u64))
}

/// How many holes each worker of [`run_ordered`] may run ahead of the oldest hole not yet
/// written: the bound on what is held in memory waiting for its turn.
pub const AHEAD_PER_JOB: usize = 8;

/// Play `holes` holes on `jobs` threads with `play(index, hole_seed)`, handing each hole's
/// records to `write` strictly in hole order (index 0, 1, 2, …) as soon as they are ready.
/// `tick` is called once per finished hole, from the writing thread.
///
/// Memory stays flat however many holes: a worker does not start hole `i` until `i` is within
/// `jobs ×` [`AHEAD_PER_JOB`] of the oldest hole not yet written (it waits), so at most that
/// many finished holes wait in memory. Stops at the first error; and once `stop` is set, no new
/// hole is started, the holes under way are finished and written, and the count written so far
/// is returned (a log of whole holes, 0 to n − 1).
pub fn run_ordered<P, W, T>(
    holes: usize,
    jobs: usize,
    seed: u64,
    stop: &AtomicBool,
    play: P,
    mut write: W,
    mut tick: T,
) -> anyhow::Result<usize>
where
    P: Fn(usize, u64) -> anyhow::Result<Vec<PuttRecord>> + Sync,
    W: FnMut(usize, Vec<PuttRecord>) -> anyhow::Result<()>,
    T: FnMut(),
{
    let jobs = jobs.clamp(1, holes.max(1));
    let window = jobs * AHEAD_PER_JOB;
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    // The oldest hole not yet written, for the workers to wait on.
    let written = (Mutex::new(0usize), Condvar::new());
    let halted = || failed.load(Ordering::Relaxed) || stop.load(Ordering::Relaxed);
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<(usize, anyhow::Result<Vec<PuttRecord>>)>();
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, play, written, halted) = (&next, &play, &written, &halted);
            scope.spawn(move || loop {
                if halted() {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= holes {
                    break;
                }
                {
                    let mut oldest = written.0.lock().unwrap_or_else(|p| p.into_inner());
                    while i >= *oldest + window && !halted() {
                        // Woken when a hole is written; the timeout only bounds how late a stop
                        // is noticed.
                        oldest = written
                            .1
                            .wait_timeout(oldest, Duration::from_millis(50))
                            .unwrap_or_else(|p| p.into_inner())
                            .0;
                    }
                }
                if halted() {
                    break;
                }
                let result = play(i, hole_seed(seed, i));
                if tx.send((i, result)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        // Holes finish out of order; keep the early ones (at most `window`) until their turn.
        let mut pending: BTreeMap<usize, Vec<PuttRecord>> = BTreeMap::new();
        let mut expected = 0usize;
        let mut outcome = Ok(());
        for (i, result) in rx {
            match result {
                Ok(records) => {
                    pending.insert(i, records);
                }
                Err(e) => {
                    outcome = Err(e.context(format!("hole {}", i + 1)));
                    break;
                }
            }
            while let Some(records) = pending.remove(&expected) {
                if let Err(e) = write(expected, records) {
                    outcome = Err(e);
                    break;
                }
                tick();
                expected += 1;
            }
            *written.0.lock().unwrap_or_else(|p| p.into_inner()) = expected;
            written.1.notify_all();
            if outcome.is_err() {
                break;
            }
        }
        if outcome.is_err() {
            failed.store(true, Ordering::Relaxed);
            written.1.notify_all();
        }
        outcome.map(|()| expected)
    })
}

/// Why a simulated hole could not be set up.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    #[error("the simulated world cannot be built: {0}")]
    World(#[from] firmware_sim::world::WorldError),
    #[error("the simulated cameras cannot be calibrated: {0}")]
    Calibration(#[from] calibration::CalibrationError),
    #[error("the simulated cameras cannot be paired: {0}")]
    Pairing(#[from] calibration::CalibrationContentsError),
    #[error(transparent)]
    Session(#[from] SessionError),
}

/// A simulated robot's two cameras: as mounted (their true poses, the mounting errors drawn
/// from a seed) and as the session knows them (their survey calibration). A real robot's
/// cameras are mounted and calibrated once and then serve every putt of a session; the holes
/// built on one of these ([`SimHole::on_rig`], [`SimHole::on_green_of`]) reuse both instead of
/// surveying and calibrating again.
#[derive(Debug, Clone)]
pub struct SimCameras {
    /// The true cameras (left, right) on the robot.
    pub truth: [PinholeCamera; 2],
    /// Their calibration from the surveyed target field.
    pub stereo: StereoRig,
}

impl SimCameras {
    /// Mount the cameras of `sim`'s world with the mounting errors drawn from `seed` (the
    /// cameras a world seeded `seed` has) and calibrate them from a survey read with
    /// `sim.calibration_noise_px` of pixel noise, also seeded `seed`.
    pub fn new(sim: &SimConfig, seed: u64) -> Result<Self, SimError> {
        let truth = sim.world.cameras.build(seed);
        let stereo = calibrate_cameras(&truth, sim.calibration_noise_px, seed)?;
        Ok(SimCameras { truth, stereo })
    }
}

/// The seed of the robot's cameras (their mounting errors and survey) in a per-hole run under
/// master seed `seed`: one robot plays every hole of the run, each hole on its own green.
/// Derived apart from every [`hole_seed`] of the run, so the cameras are unrelated to any
/// hole's green.
pub fn rig_seed(seed: u64) -> u64 {
    hole_seed(seed ^ 0x6361_6d65_7261_7321, usize::MAX)
}

/// Calibrate both simulated cameras from the simulator's surveyed target field
/// (`firmware_sim::world::survey`): known points in front of the robot, projected through the
/// true cameras with `noise_px` of pixel noise.
pub fn calibrate_cameras(
    cameras: &[PinholeCamera; 2],
    noise_px: f64,
    seed: u64,
) -> Result<StereoRig, SimError> {
    let survey = firmware_sim::world::survey::survey(cameras, noise_px, seed);
    let solve = |side: Side| {
        let points: Vec<Correspondence> = survey
            .iter()
            .filter(|p| p.side == side)
            .map(|p| {
                let [x, y, z] = p.xyz_mm;
                Correspondence::new(x, y, z, p.ij_px.0, p.ij_px.1)
            })
            .collect();
        calibrate(&points, Method::Lm)
    };
    let (left, right) = (solve(Side::Left)?, solve(Side::Right)?);
    Ok(StereoRig::new(
        left,
        right,
        time::OffsetDateTime::UNIX_EPOCH,
    )?)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod run_tests {
    use super::*;
    use crate::putt_log::record::*;

    /// A stand-in hole whose records depend only on its seed, taking a seed-dependent time.
    fn fake_hole(i: usize, seed: u64) -> anyhow::Result<Vec<PuttRecord>> {
        std::thread::sleep(std::time::Duration::from_micros(seed % 500));
        let tries = 1 + (seed % 3) as u32;
        Ok((1..=tries)
            .map(|t| {
                PuttRecord::hole_aborted(
                    "test",
                    i as u32 + 1,
                    &format!("{seed}"),
                    HoleAborted {
                        try_number: t,
                        reason: AbortReason::BallNeverSeen,
                        message: String::new(),
                        cup_mm: None,
                        distance_in: None,
                    },
                )
            })
            .collect())
    }

    fn collect(holes: usize, jobs: usize, seed: u64) -> Vec<(u32, String)> {
        let mut out = Vec::new();
        let mut ticks = 0;
        run_ordered(
            holes,
            jobs,
            seed,
            &AtomicBool::new(false),
            fake_hole,
            |_, recs| {
                out.extend(recs.into_iter().map(|r| (r.hole, r.calibration_id)));
                Ok(())
            },
            || ticks += 1,
        )
        .unwrap();
        assert_eq!(ticks, holes);
        out
    }

    #[test]
    fn same_seed_same_records_in_hole_order_whatever_the_jobs() {
        let one = collect(200, 1, 42);
        let four = collect(200, 4, 42);
        assert_eq!(one, four);
        let holes: Vec<u32> = one.iter().map(|(h, _)| *h).collect();
        let mut sorted = holes.clone();
        sorted.sort();
        assert_eq!(holes, sorted);
        assert_eq!(*holes.last().unwrap(), 200);
        assert_ne!(collect(200, 2, 43), one);
    }

    #[test]
    fn workers_never_run_more_than_the_window_ahead_of_the_writer() {
        let jobs = 4;
        let written = AtomicUsize::new(0);
        let ahead = AtomicUsize::new(0);
        let n = run_ordered(
            400,
            jobs,
            3,
            &AtomicBool::new(false),
            |i, s| {
                // Every 40th hole is slow, so the others race ahead until the window holds
                // them.
                if i % 40 == 0 {
                    std::thread::sleep(std::time::Duration::from_millis(15));
                }
                ahead.fetch_max(i - written.load(Ordering::SeqCst), Ordering::SeqCst);
                fake_hole(i, s)
            },
            |_, _| {
                written.fetch_add(1, Ordering::SeqCst);
                Ok(())
            },
            || {},
        )
        .unwrap();
        assert_eq!(n, 400);
        let most = ahead.load(Ordering::SeqCst);
        assert!(
            most < jobs * AHEAD_PER_JOB,
            "a worker ran {most} holes ahead"
        );
        // The slow holes did hold the others back against the window.
        assert!(most >= jobs * AHEAD_PER_JOB / 2, "only {most} ahead");
    }

    #[test]
    fn a_stop_finishes_the_holes_under_way_and_writes_whole_holes_in_order() {
        let stop = AtomicBool::new(false);
        let mut seen = Vec::new();
        let n = run_ordered(
            10_000,
            3,
            5,
            &stop,
            |i, s| {
                if i == 100 {
                    stop.store(true, Ordering::SeqCst);
                }
                fake_hole(i, s)
            },
            |i, _| {
                seen.push(i);
                Ok(())
            },
            || {},
        )
        .unwrap();
        assert!((101..10_000).contains(&n), "{n} holes written");
        assert_eq!(seen, (0..n).collect::<Vec<_>>());
    }

    #[test]
    fn hole_seeds_differ_between_holes_and_seeds() {
        let mut seen = std::collections::HashSet::new();
        for s in 0..20 {
            for i in 0..200 {
                assert!(seen.insert(hole_seed(s, i)));
            }
        }
    }

    #[test]
    fn a_failing_hole_stops_the_run_with_its_number() {
        let err = run_ordered(
            50,
            3,
            7,
            &AtomicBool::new(false),
            |i, s| {
                if i == 17 {
                    Err(anyhow::anyhow!("link lost"))
                } else {
                    fake_hole(i, s)
                }
            },
            |_, _| Ok(()),
            || {},
        )
        .unwrap_err();
        assert!(format!("{err:#}").contains("hole 18"), "{err:#}");
    }
}
