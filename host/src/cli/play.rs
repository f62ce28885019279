//! `arnie play`: a putting session. Without `--rig`, a short seeded session on the simulated
//! rig in-process; with `--rig rig.toml`, the same session on the hardware the rig file names.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{anyhow, Context};

use super::choice::{Green, SimRig, Strategy};
use super::{guard, output, Failure, JobResult};
use crate::putt_log::{AbortReason, PuttLog};
use crate::rig::rig_file::{self, LoadRigFile, RigFile};
use crate::session::learned_planner::LearnedPlanner;
use crate::session::report::{putt_line, Summary};
use crate::session::PuttPlanner;
use crate::session::{HoleReport, PuttReport, SessionConfig, SessionObserver};
#[cfg(feature = "sim")]
use crate::sim::{hole_seed, SimConfig, SimRigKind};
use crate::strategy::learned::{GreenModel, GreenPrior};
use crate::strategy::planner::{GreenPose, PlannerConfig};
use crate::strategy::PutterTable;
use crate::tracking::roll::Call;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of holes.
    #[arg(long, default_value_t = 5)]
    pub holes: u32,
    /// Start at hole N of the simulated session (the green, cup and spot each hole from N on
    /// has in a session from hole 1), numbered from N: the next day's holes on one green
    /// (`--one-green`, warm from `--green-model`), or the rest of a session cut short.
    /// Simulated rigs only.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub first_hole: u32,
    /// Seed of the simulated session (cup places, green, strike errors, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Tries per hole.
    #[arg(long, default_value_t = 3)]
    pub tries: u32,
    /// Stereo pairs of the still cup averaged at the aimed pose, 1–64 (the seed takes one).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub cup_sightings: u32,
    /// Putting policy: the seed's heuristics, or no feedback between tries.
    #[arg(long, value_enum, default_value_t = Strategy::Arnie)]
    pub strategy: Strategy,
    /// Simulated green (without --rig).
    #[arg(long, value_enum, default_value_t = Green::Default)]
    pub green: Green,
    /// Simulated rig (without --rig): `rendered` runs the controller firmware behind the wire
    /// protocol and sees rendered camera frames through the capture path and vision; `fast`
    /// projects the true cup and ball into the cameras with pixel noise (what `arnie sim` runs).
    #[arg(long, value_enum, default_value_t = SimRig::Rendered)]
    pub sim_rig: SimRig,
    /// Putts shorter than this (inches from the base) start with hit-hard, longer ones with
    /// approach.
    #[arg(long, value_name = "IN")]
    pub hit_hard_below_in: Option<f64>,
    /// Putter table (TOML); default: the shipped seed speed-252 table.
    #[arg(long, value_name = "FILE")]
    pub table: Option<PathBuf>,
    /// Record the session. A name ending in `.mcap` writes one MCAP file (frames, detections,
    /// cup and ball paths, transforms, putt records; see README "Recordings"); any other name
    /// is a directory of replayable frames (with --rig, or on the rendered simulated rig, one
    /// DIR/hole-NNN per hole).
    #[arg(long, value_name = "DIR|FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Serve the session live over the Foxglove WebSocket protocol on ADDR (default
    /// 127.0.0.1:8765, loopback only unless another address is named).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = super::record::DEFAULT_LIVE_ADDR)]
    pub live: Option<String>,
    /// Say results and adjustments aloud with espeak-ng.
    #[arg(long)]
    pub speak: bool,
    /// Putt log to append to (JSON Lines).
    #[arg(long, value_name = "FILE", default_value = "arnie-putts.jsonl")]
    pub log: PathBuf,
    /// Play on the hardware (or HIL simulator) a rig file describes.
    #[arg(long, value_name = "FILE")]
    pub rig: Option<PathBuf>,
    /// How the rolling ball is captured: `continuous` (every frame, the ball filter, a call
    /// while it rolls) or `snaps8` (the seed's eight snaps).
    #[arg(long, value_name = "MODE", default_value = "continuous", value_parser = crate::capture::CaptureMode::parse)]
    pub capture: crate::capture::CaptureMode,
    /// Play every hole out from where the ball lies: the robot drives to the ball between
    /// strokes (no ball return), up to --max-strokes.
    #[arg(long)]
    pub play_out: bool,
    /// Stroke limit per hole with --play-out (default 6).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub max_strokes: Option<i64>,
    /// Play the whole simulated session on one green (as `arnie sim --one-green`): each hole a
    /// new cup and a new surveyed spot for the base on the green of world seed
    /// hole_seed(--seed, 0). Fast simulated rig only; a rig's session is on one green anyway.
    #[arg(long)]
    pub one_green: bool,
    /// With `--strategy learned`: the green model to start from if the file exists (checked
    /// against the first putts, and reset if it is of another green), saved there at the end
    /// of the session. On the simulated rigs it needs --one-green.
    #[arg(long, value_name = "FILE")]
    pub green_model: Option<PathBuf>,
    /// With --rig: where the base stands on the green when the session starts, in the green
    /// frame its green model is kept in (`X_MM,Y_MM,HEADING_DEG`, heading counter-clockwise;
    /// default 0,0,0: the green frame is the base's pose at the start). The session counts the
    /// base's own turns and drives from there and prints where it ends.
    #[arg(long, value_name = "X_MM,Y_MM,HEADING_DEG", allow_hyphen_values = true)]
    pub base_pose: Option<String>,
}

/// Parse `--base-pose X_MM,Y_MM,HEADING_DEG`.
pub(crate) fn parse_base_pose(text: &str) -> Result<GreenPose, Failure> {
    let bad = |why: &str| {
        Failure::Config(anyhow!(
            "--base-pose {text:?}: {why}; expected X_MM,Y_MM,HEADING_DEG, e.g. 0,-250,12.5"
        ))
    };
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y, h] = parts.as_slice() else {
        return Err(bad("not three numbers"));
    };
    let num = |v: &str| v.parse::<f64>().ok().filter(|v| v.is_finite());
    let (Some(x), Some(y), Some(h)) = (num(x), num(y), num(h)) else {
        return Err(bad("not three finite numbers"));
    };
    // A putt log refuses positions more than 100 m from the robot; a green is far smaller.
    let limit = crate::putt_log::bounds::MAX_COORDINATE_MM;
    if x.abs() > limit || y.abs() > limit {
        return Err(bad(
            "a position more than 100 m from the green frame's origin",
        ));
    }
    if h.abs() > 360.0 {
        return Err(bad("a heading outside ±360°"));
    }
    Ok(GreenPose {
        x_mm: x,
        y_mm: y,
        heading_rad: h.to_radians(),
    })
}

/// Refuse a `--first-hole` of 0, or one whose `holes` (at least 1) end beyond the holes a putt
/// log takes.
pub(crate) fn first_hole_flag(first: u64, holes: u64) -> Result<(), Failure> {
    if first == 0 {
        return Err(Failure::Config(anyhow!("--first-hole counts from 1")));
    }
    let last = first.saturating_add(holes.saturating_sub(1));
    let most = u64::from(crate::putt_log::bounds::MAX_HOLES);
    if last > most {
        return Err(Failure::Config(anyhow!(
            "--first-hole {first} with --holes {holes} ends at hole {last}, more than {most} (a \
             putt log refuses more holes per session)"
        )));
    }
    Ok(())
}

/// The play-out settings `--play-out` and `--max-strokes` ask for (`None`: ball-return mode).
pub(crate) fn play_out_flags(
    play_out: bool,
    max_strokes: Option<i64>,
) -> Result<Option<crate::session::PlayOutConfig>, Failure> {
    let max = crate::putt_log::bounds::MAX_TRIES;
    match (play_out, max_strokes) {
        (false, None) => Ok(None),
        (false, Some(_)) => Err(Failure::Config(anyhow!(
            "--max-strokes is the stroke limit of --play-out; add --play-out"
        ))),
        (true, Some(n)) if n < 1 || n > i64::from(max) => Err(Failure::Config(anyhow!(
            "--max-strokes {n} is outside 1..={max} (a putt log refuses more strokes per hole)"
        ))),
        (true, n) => {
            let mut po = crate::session::PlayOutConfig::default();
            if let Some(n) = n {
                po.max_strokes = n as u32;
            }
            Ok(Some(po))
        }
    }
}

/// Prints each putt, and speaks it when asked. A line that cannot be written (a closed pipe,
/// a full disk) stops the session as Ctrl-C does, and the job then fails with that error.
struct Operator {
    speaker: Option<Speaker>,
    stop: Arc<AtomicBool>,
    write_error: Option<std::io::Error>,
}

impl Operator {
    fn say_line(&mut self, text: impl std::fmt::Display) {
        if self.write_error.is_some() {
            return;
        }
        if let Err(e) = output::line(text) {
            self.write_error = Some(e);
            self.stop.store(true, Ordering::SeqCst);
        }
    }
}

impl SessionObserver for Operator {
    fn putt(&mut self, r: &PuttReport) {
        self.say_line(putt_line(r));
        if let Some(s) = &self.speaker {
            s.say(&spoken(r));
        }
    }

    fn call(&mut self, hole: u32, try_number: u32, call: &Call, after_s: f64) {
        let words = call.words();
        self.say_line(format!(
            "  call: {words} ({after_s:.2} s after the first frame of hole {hole} try {try_number})"
        ));
        if let Some(s) = &self.speaker {
            s.say(&words);
        }
    }

    fn aborted(&mut self, hole: u32, reason: AbortReason, message: &str) {
        self.say_line(format!("hole {hole:3} ended early ({reason}): {message}"));
        if let Some(s) = &self.speaker {
            s.say(&format!("Hole {hole} stopped. {message}"));
        }
    }
}

fn spoken(r: &PuttReport) -> String {
    let o = &r.outcome;
    let mut s = if o.holed() {
        format!("Hole {}, try {}: in the cup.", r.hole, r.try_number)
    } else {
        format!(
            "Hole {}, try {}: missed {} by {:.0} inches.",
            r.hole,
            r.try_number,
            o.side(),
            o.closest_distance_mm / crate::strategy::MM_PER_IN
        )
    };
    if let Some(n) = &r.next {
        s.push(' ');
        s.push_str(&n.reason);
    }
    s
}

/// espeak-ng, found on the PATH.
#[derive(Debug)]
pub struct Speaker {
    program: PathBuf,
}

impl Speaker {
    /// The speaker, or why there is none.
    pub fn find() -> Result<Speaker, String> {
        let path = std::env::var_os("PATH").unwrap_or_default();
        for dir in std::env::split_paths(&path) {
            let p = dir.join("espeak-ng");
            if p.is_file() {
                return Ok(Speaker { program: p });
            }
        }
        Err(
            "espeak-ng is not installed (not found on PATH; on Debian: apt-get install \
             espeak-ng), so results are printed only"
                .into(),
        )
    }

    fn say(&self, text: &str) {
        // Speech is a courtesy: a failure to speak never stops the session.
        if let Err(e) = Command::new(&self.program).arg(text).status() {
            eprintln!("arnie: --speak: {e}");
        }
    }
}

/// Session id: the start time to the nanosecond, the process id and the seed, so two sessions
/// started in the same second (even with the same seed) never share an id in a log.
fn session_id(seed: u64) -> String {
    let now = time::OffsetDateTime::now_utc();
    format!(
        "play-{}.{:09}-p{}-seed{seed}",
        now.unix_timestamp(),
        now.nanosecond(),
        std::process::id()
    )
}

pub(crate) fn session_config(a: &Args, session_id: String) -> Result<SessionConfig, Failure> {
    if a.tries == 0 {
        return Err(Failure::Config(anyhow!("--tries must be at least 1")));
    }
    if a.tries > crate::putt_log::bounds::MAX_TRIES {
        return Err(Failure::Config(anyhow!(
            "--tries {} is more than {} (a putt log refuses more tries per hole)",
            a.tries,
            crate::putt_log::bounds::MAX_TRIES
        )));
    }
    if a.holes == 0 {
        return Err(Failure::Config(anyhow!("--holes must be at least 1")));
    }
    if a.holes > crate::putt_log::bounds::MAX_HOLES {
        return Err(Failure::Config(anyhow!(
            "--holes {} is more than {} (a putt log refuses more holes per session)",
            a.holes,
            crate::putt_log::bounds::MAX_HOLES
        )));
    }
    first_hole_flag(a.first_hole.into(), a.holes.into())?;
    if a.first_hole > 1 && a.rig.is_some() {
        return Err(Failure::Config(anyhow!(
            "--first-hole picks among the simulated rig's seeded holes; on a rig the holes \
             are where the operator sets the cup"
        )));
    }
    let table = match &a.table {
        Some(p) => PutterTable::load(p)
            .with_context(|| format!("--table {}", p.display()))
            .map_err(Failure::Config)?,
        None => PutterTable::shipped(),
    };
    let policy: crate::session::Policy = a.strategy.into();
    if policy == crate::session::Policy::Oracle {
        return Err(Failure::Config(anyhow!(
            "--strategy {} is played by `arnie sim --sim-rig fast` (it needs the simulated \
             world's true green)",
            policy.name()
        )));
    }
    check_green_flags(a, policy)?;
    let mut cfg = SessionConfig {
        session_id,
        policy,
        tries: a.tries,
        table,
        capture: a.capture,
        cup_sightings: a.cup_sightings,
        ..SessionConfig::default()
    };
    cfg.play_out = play_out_flags(a.play_out, a.max_strokes)?;
    #[cfg(feature = "sim")]
    if a.rig.is_none() {
        let sim = SimConfig::new(a.green.into());
        // The simulated green's Stimp reading, as an operator would measure it.
        crate::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
        if let Some(po) = cfg.play_out.as_mut() {
            po.green_mm = Some(sim.green_mm());
        }
    }
    if let Some(t) = a.hit_hard_below_in {
        if !t.is_finite() || t < 0.0 {
            return Err(Failure::Config(anyhow!(
                "--hit-hard-below-in must be a distance in inches"
            )));
        }
        cfg.stroke.hit_hard_below_in = t;
    }
    Ok(cfg)
}

/// The numbers of the holes a simulated session plays (`--first-hole` on, `--holes` of them;
/// checked to stay within a putt log's holes before a session starts).
fn hole_numbers(a: &Args) -> std::ops::RangeInclusive<u32> {
    a.first_hole..=a.first_hole.saturating_add(a.holes.saturating_sub(1))
}

/// Refuse the one-green, green-model and base-pose flags where they mean nothing.
fn check_green_flags(a: &Args, policy: crate::session::Policy) -> Result<(), Failure> {
    let refuse = |why: &str| Err(Failure::Config(anyhow!("{why}")));
    if a.green_model.is_some() && policy != crate::session::Policy::Learned {
        return refuse(
            "--green-model is the learned strategy's model of the green; add --strategy learned",
        );
    }
    match &a.rig {
        Some(_) => {
            if let Some(p) = &a.base_pose {
                parse_base_pose(p)?;
            }
        }
        None => {
            if a.base_pose.is_some() {
                return refuse(
                    "--base-pose is where the base stands on a rig's green (--rig); the \
                     simulated rigs survey their own spots",
                );
            }
            if a.one_green && a.sim_rig != SimRig::Fast {
                return refuse("--one-green runs on the fast simulated rig (--sim-rig fast)");
            }
            if a.one_green && a.play_out {
                return refuse(
                    "--play-out and --one-green cannot be combined yet: play-out holes are \
                     per-hole greens",
                );
            }
            if a.green_model.is_some() && !a.one_green {
                return refuse(
                    "--green-model on the simulated rigs needs --one-green (a model is of one \
                     green; per-hole greens start every hole afresh)",
                );
            }
        }
    }
    Ok(())
}

/// The learned strategy's state across a session: the green model, the file it came from and
/// goes back to, and the planner's settings.
// Without the simulated rigs nothing starts a model afresh per hole.
#[cfg_attr(not(feature = "sim"), allow(dead_code))]
struct Learning {
    model: GreenModel,
    file: Option<PathBuf>,
    planner: PlannerConfig,
}

#[cfg_attr(not(feature = "sim"), allow(dead_code))]
impl Learning {
    /// The learned strategy's state for this session (`None` for the other strategies): the
    /// model loaded from `--green-model` if that file exists, else nothing learned yet.
    fn open(a: &Args, cfg: &SessionConfig) -> Result<Option<Learning>, Failure> {
        if cfg.policy != crate::session::Policy::Learned {
            return Ok(None);
        }
        let stimp_ft = cfg.roll.filter.stimp_ft;
        let prior = GreenPrior::from_filter(&cfg.roll.filter);
        let model = match &a.green_model {
            Some(p) if std::fs::symlink_metadata(p).is_ok() => {
                let m = GreenModel::load(p, stimp_ft, prior)
                    .map_err(|e| Failure::Config(anyhow!("--green-model: {e}")))?;
                output::line(format_args!(
                    "green model {} loaded: {} putts (checked against this session's first \
                     putts)",
                    p.display(),
                    m.putts()
                ))
                .map_err(|e| Failure::Job(output::write_failed(e)))?;
                m
            }
            _ => GreenModel::with_prior(stimp_ft, prior),
        };
        Ok(Some(Learning {
            model,
            file: a.green_model.clone(),
            planner: PlannerConfig {
                jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
                ..PlannerConfig::default()
            },
        }))
    }

    /// A new green for the same robot (each hole of a per-hole simulated session): nothing
    /// of the green learned, what the robot's putts showed of the robot kept
    /// ([`GreenModel::for_new_green`]).
    fn new_green(&mut self) {
        self.model = self.model.for_new_green();
    }

    /// The planner of one hole, from the base's pose on the green as the hole begins.
    fn planner(&mut self, pose: GreenPose) -> LearnedPlanner<'_> {
        LearnedPlanner::new(&mut self.model, pose, self.planner)
    }

    /// Tell the operator what the model found during hole `hole` (a model of another green
    /// reset).
    fn report(&mut self, hole: u32, observer: &mut Operator) {
        for n in self.model.notices.drain(..) {
            observer.say_line(format_args!("hole {hole:3}: green model: {n}"));
        }
    }

    /// Save the model where it came from, if it has a file.
    fn save(&self) -> Result<(), Failure> {
        let Some(p) = &self.file else {
            return Ok(());
        };
        self.model
            .save(p)
            .map_err(|e| Failure::Job(anyhow!("--green-model: {e}")))?;
        output::line(format_args!(
            "green model {} saved: {} putts, Stimp {:.2} ft as learned",
            p.display(),
            self.model.putts(),
            self.model.stimp_learned_ft()
        ))
        .map_err(|e| Failure::Job(output::write_failed(e)))
    }
}

/// A base driver that counts what it is told to do: the base's pose on the green by
/// odometry, from the pose it started in. A move that fails leaves the count where it was
/// (the hole ends there, and the operator's stop with it on a fault).
struct Odometer<'b> {
    inner: &'b mut dyn crate::session::BaseDrive,
    pose: &'b mut GreenPose,
}

impl crate::session::BaseDrive for Odometer<'_> {
    fn rotate(&mut self, turn_rad: f64) -> Result<(), crate::session::HardwareError> {
        self.inner.rotate(turn_rad)?;
        *self.pose = self.pose.turned(turn_rad);
        Ok(())
    }

    fn translate(&mut self, distance_mm: f64) -> Result<(), crate::session::HardwareError> {
        self.inner.translate(distance_mm)?;
        let [x_mm, y_mm] = self.pose.to_green([0.0, distance_mm]);
        *self.pose = GreenPose {
            x_mm,
            y_mm,
            ..*self.pose
        };
        Ok(())
    }

    fn stop(&mut self) -> Result<(), crate::session::HardwareError> {
        self.inner.stop()
    }
}

/// Stop on Ctrl-C, SIGTERM or SIGHUP: the flag is checked before every motion.
fn install_stop() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    output::on_interrupt(move || s.store(true, Ordering::SeqCst));
    stop
}

/// Check every output before the first hole: the log, and each hole's recording directory.
fn check_outputs(a: &Args) -> Result<(), Failure> {
    let mut inputs: Vec<guard::Input<'_>> = Vec::new();
    if let Some(t) = &a.table {
        inputs.push(("--table", t));
    }
    // The files the rig file names are inputs too; a rig file that does not load is reported
    // when the rig is opened.
    let rig = a.rig.as_deref().and_then(|r| RigFile::load(r).ok());
    if let Some(r) = &a.rig {
        inputs.push(("--rig", r));
    }
    if let Some(rig) = &rig {
        inputs.push(("the rig file's calibration", &rig.calibration));
        if let Some(t) = &rig.putter_table {
            inputs.push(("the rig file's putter_table", t));
        }
    }
    if let Some(m) = &a.green_model {
        // Read when it exists, and written over at the end: an output, never another input.
        guard::check_output("--green-model", m, &inputs)?;
        inputs.push(("--green-model", m));
    }
    guard::check_log("--log", &a.log, &inputs)?;
    if let Some(file) = a
        .record
        .as_deref()
        .filter(|p| crate::recording::mcap_replay::is_mcap(p))
    {
        // One MCAP file per session, created new: a recording is never written over.
        if std::fs::symlink_metadata(file).is_ok() {
            return Err(Failure::Config(anyhow!(
                "--record {} already exists; a recording is never written over",
                file.display()
            )));
        }
        guard::check_output("--record", file, &inputs)?;
    } else if let Some(dir) = &a.record {
        guard::check_output_dir("--record", dir)?;
        // With --rig the whole session is one recording; on the simulated rig, one per hole.
        let dirs: Vec<PathBuf> = if a.rig.is_some() {
            vec![dir.clone()]
        } else {
            hole_numbers(a)
                .map(|h| dir.join(format!("hole-{h:03}")))
                .collect()
        };
        for d in dirs {
            guard::check_output_dir("--record", &d)?;
            if d.join(crate::capture::replay::INDEX_FILE).exists() {
                return Err(Failure::Config(anyhow!(
                    "--record {}: {} already holds a recording",
                    dir.display(),
                    d.display()
                )));
            }
        }
    }
    Ok(())
}

pub fn run(a: Args) -> JobResult {
    let speaker = if a.speak {
        match Speaker::find() {
            Ok(s) => Some(s),
            Err(why) => {
                eprintln!("arnie: --speak: {why}");
                None
            }
        }
    } else {
        None
    };
    let id = session_id(a.seed);
    let cfg = session_config(&a, id)?;
    check_outputs(&a)?;
    let stop = install_stop();
    let mut observer = Operator {
        speaker,
        stop: stop.clone(),
        write_error: None,
    };
    let mut learning = Learning::open(&a, &cfg)?;
    let mut log = open_log(&a.log)?;
    let recording = super::record::open_session_recording(a.record.as_deref(), a.live.as_deref())?;
    let played = match &a.rig {
        Some(rig) => play_on_rig(
            rig,
            &a,
            &cfg,
            &mut log,
            &mut observer,
            &stop,
            recording.as_ref(),
            learning.as_mut(),
        )?,
        None => {
            if (a.record.is_some() || a.live.is_some()) && a.sim_rig == SimRig::Fast {
                return Err(Failure::Config(anyhow!(
                    "--record needs camera frames; the fast simulated rig projects the cup and \
                     ball without rendering: use --sim-rig rendered or --rig"
                )));
            }
            play_simulated(
                &a,
                &cfg,
                &mut log,
                &mut observer,
                &stop,
                recording.as_ref(),
                learning.as_mut(),
            )?
        }
    };
    super::record::close_session_recording(recording)?;
    if let Some(l) = &learning {
        l.save()?;
    }
    if let Some(e) = observer.write_error.take() {
        return Err(Failure::Job(output::write_failed(e)));
    }
    finish(&played, &a.log, output::interrupted())
}

/// What a session keeps of the holes it played: the summary table's counts and how they
/// ended, never the holes themselves, so a session of any length holds the same memory.
#[derive(Debug, Default)]
struct Played {
    summary: Summary,
    ended_early: u32,
    link_lost: bool,
}

impl Played {
    fn add(&mut self, r: &HoleReport) {
        self.summary.add(r);
        if let Some((reason, _)) = &r.aborted {
            self.ended_early += 1;
            self.link_lost |= *reason == AbortReason::LinkLost;
        }
    }

    fn holes(&self) -> u32 {
        self.summary.all().holes
    }
}

/// Whether a hole that ended early for `reason` ends a session on hardware. A cup not found
/// or a ball never seen, off the green or out of the base's reach is that hole's alone: nothing is wrong with the rig, and the next
/// hole starts afresh. A controller fault or a lost controller or camera needs the operator
/// before anything else moves, and the operator's stop ends the session.
fn ends_session(reason: AbortReason) -> bool {
    match reason {
        AbortReason::CupNotFound
        | AbortReason::BallNeverSeen
        | AbortReason::LeftGreen
        | AbortReason::Unreachable
        | AbortReason::BallLost => false,
        AbortReason::Fault
        | AbortReason::LinkLost
        | AbortReason::CameraLost
        | AbortReason::OperatorStop => true,
    }
}

pub(crate) fn open_log(path: &Path) -> Result<PuttLog, Failure> {
    PuttLog::open_append(path)
        .with_context(|| format!("--log {}", path.display()))
        .map_err(Failure::Config)
}

#[cfg(feature = "sim")]
fn play_simulated(
    a: &Args,
    cfg: &SessionConfig,
    log: &mut PuttLog,
    observer: &mut Operator,
    stop: &AtomicBool,
    recording: Option<&Arc<crate::recording::SessionRecording>>,
    mut learning: Option<&mut Learning>,
) -> Result<Played, Failure> {
    let sim = SimConfig::new(a.green.into());
    let sim_rig = SimRigKind::from(a.sim_rig);
    // One green: the world of this seed for every hole (the green `arnie sim --one-green`
    // plays as its first session), its cameras calibrated once.
    let one_green = if a.one_green {
        let green_seed = hole_seed(a.seed, 0);
        let cameras = crate::sim::SimCameras::new(&sim, green_seed)
            .context("calibrating the simulated robot's cameras")
            .map_err(Failure::Job)?;
        Some((green_seed, cameras))
    } else {
        None
    };
    output::line(format_args!(
        "simulated rig ({}): {} green{}, holes {:.0}-{:.0} in, seed {}, {} tries, strategy {}",
        sim_rig.name(),
        sim.green.name(),
        match &one_green {
            Some((g, _)) => format!(" (one green, world seed {g})"),
            None => String::new(),
        },
        sim.min_distance_in,
        sim.max_distance_in,
        a.seed,
        cfg.tries,
        cfg.policy.name()
    ))
    .map_err(|e| Failure::Job(output::write_failed(e)))?;
    let mut played = Played::default();
    for hole in hole_numbers(a) {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let index = hole as usize - 1;
        let r = match (&one_green, sim_rig, recording) {
            (Some((green_seed, cameras)), _, _) => {
                let seed = hole_seed(*green_seed, index);
                let mut h = crate::sim::SimHole::on_green_of(&sim, cameras, *green_seed, seed)
                    .with_context(|| format!("hole {hole}"))?;
                // Where the operator placed the base for this hole, as surveyed.
                let pose = h.surveyed_pose(&sim, seed);
                let mut planner = learning.as_deref_mut().map(|l| l.planner(pose));
                h.play_planned(cfg, hole, log, observer, stop, as_planner(&mut planner))
                    .with_context(|| format!("hole {hole}"))?
            }
            (None, SimRigKind::Fast, _) => {
                let seed = hole_seed(a.seed, index);
                let mut h =
                    crate::sim::SimHole::new(&sim, seed).with_context(|| format!("hole {hole}"))?;
                let pose = h.surveyed_pose(&sim, seed);
                // A new green every hole: what is learned of it lasts the hole.
                let mut planner = learning.as_deref_mut().map(|l| {
                    l.new_green();
                    l.planner(pose)
                });
                h.play_planned(cfg, hole, log, observer, stop, as_planner(&mut planner))
                    .with_context(|| format!("hole {hole}"))?
            }
            // An MCAP file or a live view: frames, detections and putt records go to it.
            (None, SimRigKind::Rendered, Some(rec)) => {
                let seed = hole_seed(a.seed, index);
                let mut planner = learning.as_deref_mut().map(|l| {
                    l.new_green();
                    l.planner(HOLE_FRAME)
                });
                super::record::play_recorded_sim_hole(
                    rec,
                    cfg,
                    &sim,
                    hole,
                    seed,
                    log,
                    observer,
                    stop,
                    as_planner(&mut planner),
                )
                .with_context(|| format!("hole {hole}"))?
            }
            (None, SimRigKind::Rendered, None) => {
                let seed = hole_seed(a.seed, index);
                let recorder = match &a.record {
                    Some(dir) => {
                        let d = dir.join(format!("hole-{hole:03}"));
                        let rec = crate::capture::Recorder::create(&d)
                            .with_context(|| format!("--record {}", d.display()))
                            .map_err(Failure::Config)?;
                        let rec: Arc<std::sync::Mutex<dyn crate::capture::FrameSink>> =
                            Arc::new(std::sync::Mutex::new(rec));
                        Some(rec)
                    }
                    None => None,
                };
                let (distance_in, bearing) = sim.draw_cup(seed);
                let mut rig = crate::sim::rendered::RenderedSimRig::with_cup_recording(
                    &sim,
                    seed,
                    distance_in,
                    bearing,
                    recorder,
                )
                .with_context(|| format!("hole {hole}"))?;
                let mut planner = learning.as_deref_mut().map(|l| {
                    l.new_green();
                    l.planner(HOLE_FRAME)
                });
                crate::session::play_hole_planned(
                    &mut rig.rig(),
                    cfg,
                    hole,
                    log,
                    observer,
                    stop,
                    as_planner(&mut planner),
                )
                .with_context(|| format!("hole {hole}"))?
            }
        };
        if let Some(l) = learning.as_deref_mut() {
            l.report(hole, observer);
        }
        played.add(&r);
    }
    if let (Some((green_seed, _)), Some(l)) = (&one_green, &learning) {
        // The operator's view of what was learned, against the simulator's green.
        if let Some(f) = &l.file {
            output::line(format_args!(
                "to see the learned green beside the true one: arnie log plot {} --out DIR \
                 --green-model {} --true-green {} --world-seed {green_seed}",
                a.log.display(),
                f.display(),
                sim.green.name()
            ))
            .map_err(|e| Failure::Job(output::write_failed(e)))?;
        }
    }
    Ok(played)
}

/// The hole's own frame (the base's pose when the hole began), for a simulated hole on a
/// green of its own, where every hole starts with the base at the world's origin facing +Y.
#[cfg(feature = "sim")]
const HOLE_FRAME: GreenPose = GreenPose {
    x_mm: 0.0,
    y_mm: 0.0,
    heading_rad: 0.0,
};

/// The planner of a hole as the session takes it.
fn as_planner<'p>(p: &'p mut Option<LearnedPlanner<'_>>) -> Option<&'p mut dyn PuttPlanner> {
    p.as_mut().map(|p| p as &mut dyn PuttPlanner)
}

#[cfg(not(feature = "sim"))]
fn play_simulated(
    _: &Args,
    _: &SessionConfig,
    _: &mut PuttLog,
    _: &mut Operator,
    _: &AtomicBool,
    _: Option<&Arc<crate::recording::SessionRecording>>,
    _: Option<&mut Learning>,
) -> Result<Played, Failure> {
    Err(super::without_sim("arnie play without --rig"))
}

fn finish(played: &Played, log: &Path, stopped: bool) -> JobResult {
    let summary = format!("\n{}putt log: {}", played.summary.table(), log.display());
    output::line(summary).map_err(|e| Failure::Job(output::write_failed(e)))?;
    if stopped {
        output::line("stopped by the operator: both controllers were sent Stop")
            .map_err(|e| Failure::Job(output::write_failed(e)))?;
        return Err(Failure::Interrupted);
    }
    if played.ended_early > 0 {
        return Err(Failure::Job(anyhow!(
            "{} of {} holes ended early (see the messages above)",
            played.ended_early,
            played.holes()
        )));
    }
    Ok(())
}

/// Play the session on the rig a rig file describes: open it (calibration, cameras, both
/// controllers with their handshakes), then play `--holes` holes. The ball is placed by the
/// rig's feeder: the operator (asked before each try when the terminal is interactive) or the
/// simulator's ball return.
// The session's parts are borrowed each in its own way (the log and the model mutably, the
// recording shared with its writer thread): a struct of them would only rename the list.
#[allow(clippy::too_many_arguments)]
fn play_on_rig(
    path: &Path,
    args: &Args,
    cfg: &SessionConfig,
    log: &mut PuttLog,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
    recording: Option<&Arc<crate::recording::SessionRecording>>,
    learning: Option<&mut Learning>,
) -> Result<Played, Failure> {
    use std::io::IsTerminal;
    let rig = RigFile::load(path)
        .map_err(anyhow::Error::new)
        .map_err(Failure::Config)?;
    let mut cfg = cfg.clone();
    if let (Some(t), None) = (&rig.putter_table, &args.table) {
        cfg.table = crate::strategy::PutterTable::load(t)
            .with_context(|| format!("rig {}: putter_table", path.display()))
            .map_err(Failure::Config)?;
    }
    let opts = crate::rig::OpenOptions {
        record_dir: args
            .record
            .clone()
            .filter(|p| !crate::recording::mcap_replay::is_mcap(p)),
        frame_sink: recording.map(|r| r.frame_sink()),
        time_scale: rig.time_scale.unwrap_or(1.0),
        heartbeat: rig
            .heartbeat_ms
            .map_or(crate::rig::OpenOptions::default().heartbeat, |ms| {
                std::time::Duration::from_millis(ms)
            }),
        feeder: match &rig.feeder {
            rig_file::Feeder::Socket { path } => crate::rig::FeederMode::Socket(path.clone()),
            rig_file::Feeder::Operator if std::io::stdin().is_terminal() => {
                crate::rig::FeederMode::Prompt
            }
            rig_file::Feeder::Operator => crate::rig::FeederMode::Announce,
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
    output::line(format_args!(
        "rig {}: arm {}, base {}, calibration {}",
        path.display(),
        rig.arm.port,
        rig.base.port,
        hw.stereo().id
    ))
    .map_err(|e| Failure::Job(output::write_failed(e)))?;
    // Ctrl-C must stop a motion in progress, not only the next one: the drivers send Stop at
    // their next wait when their stop handle is triggered.
    let handles = (
        hw.links().with_arm(|a| a.link().stop_handle()),
        hw.links().with_base(|b| b.link().stop_handle()),
    );
    let session_over = std::sync::atomic::AtomicBool::new(false);
    let played = std::thread::scope(|scope| {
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
        if let Some(rec) = recording {
            rec.camera_mounts(super::record::camera_mounts(hw.stereo()));
            rec.calibration(hw.stereo());
            super::record::tap_links(rec, hw.links());
        }
        let result = match recording {
            Some(rec) => {
                let mut log = crate::recording::RecordingLog {
                    log,
                    recording: rec,
                };
                let mut observer = crate::recording::RecordingObserver {
                    inner: observer,
                    recording: rec,
                };
                play_holes(&mut hw, args, &cfg, &mut log, &mut observer, stop, learning)
            }
            None => play_holes(&mut hw, args, &cfg, log, observer, stop, learning),
        };
        session_over.store(true, std::sync::atomic::Ordering::SeqCst);
        result
    })?;
    account_links(&hw, &played)?;
    Ok(played)
}

/// Print each controller's exactly-once account (commands and CRC, host against controller);
/// a controller that executed other commands than the host counted fails the session. Not
/// asked after a hole that ended on a lost link: that controller is gone.
fn account_links(hw: &crate::rig::HardwareRig, played: &Played) -> Result<(), Failure> {
    if played.link_lost {
        return Ok(());
    }
    let accounts = match hw.links().accounts() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("arnie: the controllers' command accounts are unavailable: {e}");
            return Ok(());
        }
    };
    for a in &accounts {
        output::line(a).map_err(|e| Failure::Job(output::write_failed(e)))?;
    }
    match accounts.iter().find(|a| !a.agrees()) {
        Some(a) => Err(Failure::Job(anyhow!("{a}"))),
        None => Ok(()),
    }
}

fn play_holes(
    hw: &mut crate::rig::HardwareRig,
    args: &Args,
    cfg: &SessionConfig,
    log: &mut dyn crate::putt_log::PuttSink,
    observer: &mut dyn SessionObserver,
    stop: &AtomicBool,
    mut learning: Option<&mut Learning>,
) -> Result<Played, Failure> {
    let mut played = Played::default();
    // The base's pose on the green: as the operator surveyed it at the start, then by
    // odometry (every turn and drive the session commands), hole after hole.
    let mut pose = match &args.base_pose {
        Some(p) => parse_base_pose(p)?,
        None => GreenPose {
            x_mm: 0.0,
            y_mm: 0.0,
            heading_rad: 0.0,
        },
    };
    for hole in 1..=args.holes {
        if stop.load(std::sync::atomic::Ordering::SeqCst) {
            break;
        }
        let start = pose;
        let mut planner = learning.as_deref_mut().map(|l| l.planner(start));
        let rig = hw.rig();
        let mut odometer = Odometer {
            inner: rig.base,
            pose: &mut pose,
        };
        let mut rig = crate::session::Rig {
            arm: rig.arm,
            base: &mut odometer,
            eyes: rig.eyes,
            stereo: rig.stereo,
            feeder: rig.feeder,
            clock: rig.clock,
        };
        let r = crate::session::play_hole_planned(
            &mut rig,
            cfg,
            hole,
            log,
            observer,
            stop,
            as_planner(&mut planner),
        )
        .with_context(|| format!("hole {hole}"))
        .map_err(Failure::Job)?;
        drop(planner);
        if let Some(l) = learning.as_deref_mut() {
            for n in l.model.notices.drain(..) {
                output::line(format_args!("hole {hole:3}: green model: {n}"))
                    .map_err(|e| Failure::Job(output::write_failed(e)))?;
            }
        }
        played.add(&r);
        if r.aborted
            .as_ref()
            .is_some_and(|(why, _)| ends_session(*why))
        {
            break;
        }
    }
    if learning.is_some() {
        output::line(format_args!(
            "the base ends the session at x {:.0} mm, y {:.0} mm, heading {:.2}° on the green \
             by odometry (--base-pose {:.0},{:.0},{:.2} to go on from here)",
            pose.x_mm,
            pose.y_mm,
            pose.heading_rad.to_degrees(),
            pose.x_mm,
            pose.y_mm,
            pose.heading_rad.to_degrees()
        ))
        .map_err(|e| Failure::Job(output::write_failed(e)))?;
    }
    Ok(played)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_base_pose_is_three_numbers_and_anything_else_is_refused() {
        let p = parse_base_pose("120, -35.5,-12.5").unwrap();
        assert_eq!((p.x_mm, p.y_mm), (120.0, -35.5));
        assert!((p.heading_rad - (-12.5f64).to_radians()).abs() < 1e-12);
        for bad in [
            "", "1,2", "1,2,3,4", "a,b,c", "1,2,nan", "1,2,inf", "1e9,0,0", "0,0,400",
        ] {
            let e = match parse_base_pose(bad) {
                Err(Failure::Config(e)) => e.to_string(),
                other => panic!("{bad:?}: {other:?}"),
            };
            assert!(
                e.contains("--base-pose") && e.contains("X_MM,Y_MM,HEADING_DEG"),
                "{e}"
            );
        }
    }

    /// A base that does what it is told, or fails when told to.
    struct Obedient {
        fail: bool,
    }

    impl crate::session::BaseDrive for Obedient {
        fn rotate(&mut self, _: f64) -> Result<(), crate::session::HardwareError> {
            if self.fail {
                return Err(crate::session::HardwareError::Stopped);
            }
            Ok(())
        }
        fn translate(&mut self, _: f64) -> Result<(), crate::session::HardwareError> {
            if self.fail {
                return Err(crate::session::HardwareError::Stopped);
            }
            Ok(())
        }
        fn stop(&mut self) -> Result<(), crate::session::HardwareError> {
            Ok(())
        }
    }

    #[test]
    fn the_odometer_counts_turns_and_drives_from_the_surveyed_pose() {
        use crate::session::BaseDrive;
        let mut pose = GreenPose {
            x_mm: 100.0,
            y_mm: 200.0,
            heading_rad: 0.0,
        };
        let mut base = Obedient { fail: false };
        let mut odo = Odometer {
            inner: &mut base,
            pose: &mut pose,
        };
        // A quarter turn left, then 500 mm forward: the base now faces -X.
        odo.rotate(std::f64::consts::FRAC_PI_2).unwrap();
        odo.translate(500.0).unwrap();
        assert!((pose.x_mm - (100.0 - 500.0)).abs() < 1e-9, "{pose:?}");
        assert!((pose.y_mm - 200.0).abs() < 1e-9, "{pose:?}");
        // A move that fails is not counted.
        let before = pose;
        let mut broken = Obedient { fail: true };
        let mut odo = Odometer {
            inner: &mut broken,
            pose: &mut pose,
        };
        assert!(odo.rotate(1.0).is_err() && odo.translate(10.0).is_err());
        assert_eq!(pose, before);
    }
}
