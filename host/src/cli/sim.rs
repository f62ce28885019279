//! `arnie sim`: Monte Carlo putting on the simulated rig. Holes are spread over worker
//! threads; each hole's world is seeded from (seed, hole index) alone and the records are
//! written in hole order, so the same seed gives the same log whatever the number of jobs.
//! The result is a normal putt log, summarised with the seed paper's table.

use std::path::PathBuf;

use super::choice::{Green, Known, SimRig, Strategy};
use super::JobResult;
use crate::putt_log::stats::PAPER_BANDS;
#[cfg(feature = "sim")]
use {
    super::Failure,
    crate::putt_log::stats,
    crate::putt_log::summary::StatsStream,
    crate::putt_log::{read_log, PuttLog, PuttRecord},
    crate::session::{Policy, Quiet, SessionConfig},
    crate::sim::{play_rig_hole, run_ordered, GreenPreset, SimConfig, SimRigKind},
    anyhow::{anyhow, Context},
    std::sync::atomic::{AtomicBool, Ordering},
    std::sync::Arc,
    std::time::Instant,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of holes to play.
    #[arg(long, default_value_t = 1000)]
    pub holes: usize,
    /// Putting policy (as for `arnie play --strategy`; any case).
    #[arg(long, value_parser = Known::<Strategy>::ignore_case(), default_value = "arnie")]
    pub strategy: Strategy,
    /// Worker threads (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Master seed; hole i is seeded from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Green preset of the simulated rig.
    #[arg(long, value_parser = Known::<Green>::exact(), default_value = "default")]
    pub green: Green,
    /// Tries per hole.
    #[arg(long, default_value_t = 3)]
    pub tries: u32,
    /// Stereo pairs of the still cup averaged at the aimed pose, 1–64 (the seed takes one).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub cup_sightings: u32,
    /// Simulated rig: `fast` projects the true cup and ball with pixel noise; `rendered` runs
    /// the firmware, wire protocol, rendered frames and vision (about 8× slower).
    #[arg(long, value_enum, default_value_t = SimRig::Fast)]
    pub sim_rig: SimRig,
    /// Putt log to append to (default: sim-seed<S>-<strategy>-<green>[-rendered].jsonl here).
    // The doc comment is also the `--help` text, where the placeholders read as written.
    #[allow(rustdoc::invalid_html_tags)]
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Distance bands for the summary table, whole inches.
    #[arg(long, default_value = PAPER_BANDS)]
    pub bands: String,
    /// How the rolling ball is captured: `continuous` (every frame and the ball filter) or
    /// `snaps8` (the seed's eight snaps).
    #[arg(long, value_name = "MODE", default_value = "continuous", value_parser = crate::capture::CaptureMode::parse)]
    pub capture: crate::capture::CaptureMode,
    /// Play every hole out from where the ball lies (as for `arnie play --play-out`); with
    /// `--one-green` too, on the session's green from each hole's surveyed spot.
    #[arg(long)]
    pub play_out: bool,
    /// Stroke limit per hole with --play-out (default 6).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub max_strokes: Option<i64>,
    /// Play the whole session on one green (one world seed), each hole a new cup and a new
    /// spot for the base on it; holes are played in order, the threads go into planning or
    /// into independent sessions (`--sessions`).
    #[arg(long)]
    pub one_green: bool,
    /// With `--one-green`: this many independent one-green sessions, each on its own green,
    /// spread over the threads.
    #[arg(long, default_value_t = 1)]
    pub sessions: usize,
    /// With `--strategy learned --one-green`: the green model to start from if the file
    /// exists (checked against the first putts, and reset if it is of another green), saved
    /// there at the end of the session.
    #[arg(long, value_name = "FILE")]
    pub green_model: Option<PathBuf>,
    /// With `--one-green`: start the session at this hole of its green (the cups and spots a
    /// session from hole 1 would have played from there on), as a later session on the same
    /// practice green would, e.g. warm from `--green-model`.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub first_hole: usize,
}

#[cfg(feature = "sim")]
/// Default log name for a run.
pub fn default_log_path(a: &Args) -> PathBuf {
    PathBuf::from(format!("{}.jsonl", session_id(a)))
}

#[cfg(feature = "sim")]
/// Session id of a run: a function of its parameters only, so J=1 and J=2 logs compare equal.
pub fn session_id(a: &Args) -> String {
    format!(
        "sim-seed{}-{}-{}{}{}{}{}",
        a.seed,
        Policy::from(a.strategy).name(),
        GreenPreset::from(a.green).name(),
        if a.one_green { "-one-green" } else { "" },
        rig_suffix(a),
        if a.play_out { "-play-out" } else { "" },
        // A later session on the same green is a session of its own.
        if a.first_hole > 1 {
            format!("-from{}", a.first_hole)
        } else {
            String::new()
        }
    )
}

#[cfg(feature = "sim")]
/// Session id of one-green session `k` of a run (the run's id when it has one session).
fn one_green_session_id(a: &Args, k: usize) -> String {
    if a.sessions <= 1 {
        session_id(a)
    } else {
        format!("{}-s{}", session_id(a), k + 1)
    }
}

#[cfg(feature = "sim")]
/// Runs on the rendered rig are named apart from the fast rig's.
fn rig_suffix(a: &Args) -> &'static str {
    match SimRigKind::from(a.sim_rig) {
        SimRigKind::Fast => "",
        SimRigKind::Rendered => "-rendered",
    }
}

#[cfg(feature = "sim")]
pub fn run(a: Args) -> JobResult {
    let bands = stats::parse_bands(&a.bands)
        .context("--bands")
        .map_err(Failure::Config)?;
    if a.holes == 0 {
        return Err(Failure::Config(anyhow!("--holes must be at least 1")));
    }
    if a.holes > crate::putt_log::bounds::MAX_HOLES as usize {
        return Err(Failure::Config(anyhow!(
            "--holes {} is more than {} (a putt log refuses more holes per session)",
            a.holes,
            crate::putt_log::bounds::MAX_HOLES
        )));
    }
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
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        return Err(Failure::Config(anyhow!("--jobs must be at least 1")));
    }
    let play_out = super::play::play_out_flags(a.play_out, a.max_strokes)?;
    if a.sessions == 0 {
        return Err(Failure::Config(anyhow!("--sessions must be at least 1")));
    }
    if a.sessions > 1 && !a.one_green {
        return Err(Failure::Config(anyhow!(
            "--sessions needs --one-green (per-hole greens are already independent holes)"
        )));
    }
    super::play::first_hole_flag(a.first_hole as u64, a.holes as u64)?;
    if a.first_hole > 1 && !a.one_green {
        return Err(Failure::Config(anyhow!(
            "--first-hole needs --one-green (per-hole greens are each a hole of their own)"
        )));
    }
    if a.one_green && SimRigKind::from(a.sim_rig) != SimRigKind::Fast {
        return Err(Failure::Config(anyhow!(
            "--one-green runs on the fast rig only (--sim-rig fast)"
        )));
    }
    let planned = matches!(Policy::from(a.strategy), Policy::Oracle | Policy::Learned);
    if planned && SimRigKind::from(a.sim_rig) != SimRigKind::Fast {
        return Err(Failure::Config(anyhow!(
            "--strategy {} runs on the fast rig only (--sim-rig fast)",
            Policy::from(a.strategy).name()
        )));
    }
    if a.green_model.is_some()
        && (Policy::from(a.strategy) != Policy::Learned || !a.one_green || a.sessions != 1)
    {
        return Err(Failure::Config(anyhow!(
            "--green-model needs --strategy learned --one-green with one session (a model \
             is of one green)"
        )));
    }
    let (units, player) = if a.one_green {
        let planner_jobs = if a.sessions == 1 { jobs } else { 1 };
        (
            a.sessions,
            session_player(&a, planner_jobs, play_out).map_err(Failure::Config)?,
        )
    } else if Policy::from(a.strategy) == Policy::Learned {
        // One robot learning as it goes: its holes one after another, planning on the threads.
        (
            a.holes,
            robot_player(&a, jobs, play_out).map_err(Failure::Config)?,
        )
    } else {
        (a.holes, hole_player(&a, play_out).map_err(Failure::Config)?)
    };
    let log_path = a.log.clone().unwrap_or_else(|| default_log_path(&a));
    let session = session_id(&a);
    let sessions: Vec<String> = if a.one_green {
        (0..a.sessions)
            .map(|k| one_green_session_id(&a, k))
            .collect()
    } else {
        vec![session.clone()]
    };
    super::guard::check_log("--log", &log_path, &[])?;
    for s in &sessions {
        refuse_duplicate_session(&log_path, s)?;
    }
    let mut log =
        PuttLog::open_append(&log_path).map_err(|e| Failure::Config(anyhow::Error::new(e)))?;

    // Ctrl-C, SIGTERM or SIGHUP: start no new hole, write the ones under way, exit 130.
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    super::output::on_interrupt(move || s.store(true, Ordering::SeqCst));
    let mut progress = Progress::new(units);
    // The summary is added up as the holes are written, never read back from the log, so a
    // run of any length needs the same memory.
    let mut summary = StatsStream::new(&bands);
    let mut tally = a
        .play_out
        .then(crate::session::play_out::PlayOutTally::default);
    let mut holes_written = 0usize;
    let started = Instant::now();
    // A simulated run's log is synced to stable storage every LOG_SYNC_EVERY and at the end,
    // not after every record (a rerun of the seed rebuilds it): a thousand holes a second
    // would otherwise wait on the disk.
    let mut last_sync = Instant::now();
    // The learned strategy's per-hole holes carry what it learned of the robot from each to
    // the next: they are played in order on one thread (its planning has the others).
    let unit_jobs = if !a.one_green && Policy::from(a.strategy) == Policy::Learned {
        1
    } else {
        jobs
    };
    let played = run_ordered(
        units,
        unit_jobs,
        a.seed,
        &stop,
        &player,
        |_, records| {
            log.append_unsynced(&records)?;
            if last_sync.elapsed() >= LOG_SYNC_EVERY {
                log.sync()?;
                last_sync = Instant::now();
            }
            summary.add_records(&records);
            holes_written += records
                .iter()
                .map(|r| (r.session_id.as_str(), r.hole))
                .collect::<std::collections::BTreeSet<_>>()
                .len();
            if let Some(t) = tally.as_mut() {
                let hole: Vec<&PuttRecord> = records.iter().collect();
                t.add(&crate::session::play_out::PlayOutTally::of(&hole));
            }
            Ok(())
        },
        || progress.tick(),
    );
    // What was written reaches the disk whether or not the run went to its end.
    let synced = log.sync();
    let played = played?;
    synced.map_err(|e| Failure::Job(anyhow::Error::new(e)))?;
    let elapsed = started.elapsed().as_secs_f64();
    progress.finish();
    let stopped = stop.load(Ordering::SeqCst);

    let played_out = match &tally {
        Some(t) => format!("{t}\n"),
        None => String::new(),
    };
    let played = if a.one_green { holes_written } else { played };
    let report = format!(
        "{}\n{played_out}{} holes in {:.2} s on {} thread(s): {:.1} holes/s; log {}",
        summary.table().to_text(),
        played,
        elapsed,
        jobs,
        played as f64 / elapsed.max(1e-9),
        log_path.display()
    );
    super::output::line(report).map_err(|e| Failure::Job(super::output::write_failed(e)))?;
    if stopped {
        super::output::line(format!(
            "stopped by the operator after {played} of {} holes; the log holds whole holes",
            a.holes
        ))
        .map_err(|e| Failure::Job(super::output::write_failed(e)))?;
        return Err(Failure::Interrupted);
    }
    Ok(())
}

#[cfg(feature = "sim")]
/// How often a run's putt log is synced to stable storage while it runs.
const LOG_SYNC_EVERY: std::time::Duration = std::time::Duration::from_secs(1);

#[cfg(feature = "sim")]
/// Progress on stderr: a bar with the rate and an ETA when stderr is a terminal; otherwise
/// (a file, a pipe, a CI log) a plain line every [`Progress::PLAIN_EVERY`], so that a long run
/// shows it is alive without filling the log with redraws.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    done: usize,
    started: Instant,
    last_line: Instant,
}

#[cfg(feature = "sim")]
impl Progress {
    const PLAIN_EVERY: std::time::Duration = std::time::Duration::from_secs(10);

    fn new(total: usize) -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} holes ({per_sec}, eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        });
        let now = Instant::now();
        Progress {
            bar,
            total,
            done: 0,
            started: now,
            last_line: now,
        }
    }

    fn tick(&mut self) {
        self.done += 1;
        if let Some(bar) = &self.bar {
            bar.inc(1);
            return;
        }
        if self.last_line.elapsed() >= Self::PLAIN_EVERY && self.done < self.total {
            self.last_line = Instant::now();
            let s = self.started.elapsed().as_secs_f64();
            let rate = self.done as f64 / s.max(1e-9);
            let eta = (self.total - self.done) as f64 / rate.max(1e-9);
            eprintln!(
                "arnie sim: {}/{} holes, {rate:.0} holes/s, eta {eta:.0} s",
                self.done, self.total
            );
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

#[cfg(feature = "sim")]
/// Appending a second run with the same session id would merge two runs' holes; refuse.
fn refuse_duplicate_session(path: &std::path::Path, session: &str) -> JobResult {
    if !path.exists() {
        return Ok(());
    }
    let existing = read_log(path).map_err(|e| Failure::Config(anyhow::Error::new(e)))?;
    if existing
        .records
        .iter()
        .any(|r| r.record.session_id == session)
    {
        return Err(Failure::Config(anyhow!(
            "{} already holds session {session}; choose another --log or --seed",
            path.display()
        )));
    }
    Ok(())
}

#[cfg(feature = "sim")]
type HolePlayer = Box<dyn Fn(usize, u64) -> anyhow::Result<Vec<PuttRecord>> + Sync>;

#[cfg(feature = "sim")]
/// The run's simulated green and the session configuration its flags give, with the ball
/// filter's priors from the green (its Stimp reading, as an operator would measure it).
fn run_config(a: &Args) -> (SimConfig, SessionConfig) {
    let sim = SimConfig::new(GreenPreset::from(a.green));
    let mut cfg = SessionConfig {
        session_id: session_id(a),
        policy: Policy::from(a.strategy),
        tries: a.tries,
        capture: a.capture,
        cup_sightings: a.cup_sightings,
        ..SessionConfig::default()
    };
    crate::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
    (sim, cfg)
}

#[cfg(feature = "sim")]
/// A run's world and session settings ([`run_config`]; played out, each hole knows the green's
/// edge) and what its planned strategies share, planning on `planner_jobs` threads.
fn run_setup(
    a: &Args,
    planner_jobs: usize,
    play_out: Option<crate::session::PlayOutConfig>,
) -> anyhow::Result<(SimConfig, SessionConfig, Planners)> {
    let (sim, mut cfg) = run_config(a);
    cfg.play_out = play_out.map(|po| crate::session::PlayOutConfig {
        green_mm: Some(sim.green_mm()),
        ..po
    });
    let planners = Planners::new(Policy::from(a.strategy), &sim, &cfg, planner_jobs)?;
    Ok((sim, cfg, planners))
}

#[cfg(feature = "sim")]
/// Build the per-hole player for these arguments on the simulated rig: hole `i` is played as
/// hole number i + 1 of the session, on a world built from its own seed, and its records are
/// collected in memory so the writer can put them in hole order.
fn hole_player(
    a: &Args,
    play_out: Option<crate::session::PlayOutConfig>,
) -> anyhow::Result<HolePlayer> {
    let policy = Policy::from(a.strategy);
    let (sim, cfg, planners) = run_setup(a, 1, play_out)?;
    // Nothing stops a simulated hole half-way: a signal stops the run between holes.
    let stop = AtomicBool::new(false);
    let rig = SimRigKind::from(a.sim_rig);
    // The robot: its cameras mounted and calibrated once for the run, from the master seed;
    // every hole is a new green for it, on either rig.
    let cameras = crate::sim::SimCameras::new(&sim, crate::sim::rig_seed(a.seed))
        .context("calibrating the simulated robot's cameras")?;
    Ok(Box::new(move |i, seed| {
        let mut records: Vec<PuttRecord> = Vec::new();
        let hole = u32::try_from(i + 1).context("hole number")?;
        match rig {
            SimRigKind::Fast if policy == Policy::Oracle => {
                // Per-hole greens: a new green each hole, known to the oracle.
                let mut h = crate::sim::SimHole::on_rig(&sim, &cameras, seed)?;
                planners
                    .session()
                    .play(&mut h, &sim, seed, &cfg, hole, &mut records, &stop)?;
            }
            SimRigKind::Fast => {
                play_rig_hole(
                    &cfg,
                    &sim,
                    &cameras,
                    hole,
                    seed,
                    &mut records,
                    &mut Quiet,
                    &stop,
                )?;
            }
            SimRigKind::Rendered => {
                crate::sim::rendered::play_rendered_rig_hole(
                    &cfg,
                    &sim,
                    &cameras,
                    hole,
                    seed,
                    &mut records,
                    &mut Quiet,
                    &stop,
                )?;
            }
        }
        Ok(records)
    }))
}

#[cfg(feature = "sim")]
/// Build the player of a per-hole run of the learned strategy: hole `i` on the green of its
/// own world seed (the holes of every other strategy's per-hole run), played by one robot.
/// Each new green's model starts from nothing of the green but from what the putts on the
/// greens before showed of the robot
/// ([`crate::strategy::learned::GreenModel::for_new_green`]), so the holes must be played in
/// order, one at a time ([`run_ordered`] on one thread does); planning uses `planner_jobs`
/// threads.
fn robot_player(
    a: &Args,
    planner_jobs: usize,
    play_out: Option<crate::session::PlayOutConfig>,
) -> anyhow::Result<HolePlayer> {
    let (sim, cfg, planners) = run_setup(a, planner_jobs, play_out)?;
    let cameras = crate::sim::SimCameras::new(&sim, crate::sim::rig_seed(a.seed))
        .context("calibrating the simulated robot's cameras")?;
    // What the robot has learned so far, and the hole it is for: a hole played out of turn
    // would be planned from the wrong holes, so it is refused.
    let robot = std::sync::Mutex::new((0usize, planners.session().model));
    let stop = AtomicBool::new(false);
    Ok(Box::new(move |i, seed| {
        let mut records: Vec<PuttRecord> = Vec::new();
        let hole = u32::try_from(i + 1).context("hole number")?;
        let mut robot = robot.lock().unwrap_or_else(|p| p.into_inner());
        anyhow::ensure!(
            robot.0 == i,
            "hole {hole} of the learned strategy played before hole {}",
            robot.0 + 1
        );
        let mut h = crate::sim::SimHole::on_rig(&sim, &cameras, seed)?;
        let mut session = planners.session();
        session.model = robot.1.for_new_green();
        session.play(&mut h, &sim, seed, &cfg, hole, &mut records, &stop)?;
        *robot = (i + 1, session.model);
        Ok(records)
    }))
}

#[cfg(feature = "sim")]
/// Build the player of whole one-green sessions: session `k` of the run (seeded `seed` by
/// [`run_ordered`]) plays `--holes` holes in order on the green of world seed `seed`, hole `i`
/// with its own cup, spot and errors from `hole_seed(seed, i)`; planning uses `planner_jobs`
/// threads. A signal stops the session between holes. Played out (`play_out`), each hole
/// knows the green's edge in the green's frame and stands in it where the base's spot was
/// surveyed, the same survey the learned strategy plans from.
fn session_player(
    a: &Args,
    planner_jobs: usize,
    play_out: Option<crate::session::PlayOutConfig>,
) -> anyhow::Result<HolePlayer> {
    let (sim, cfg, planners) = run_setup(a, planner_jobs, play_out)?;
    let green_model = a.green_model.clone();
    let warm = match &green_model {
        Some(p) if p.exists() => {
            let m = crate::strategy::learned::GreenModel::load(
                p,
                cfg.roll.filter.stimp_ft,
                crate::strategy::learned::GreenPrior::from_filter(&cfg.roll.filter),
            )?;
            eprintln!(
                "arnie sim: green model {} loaded: {} putts",
                p.display(),
                m.putts()
            );
            Some(m)
        }
        _ => None,
    };
    let holes = a.first_hole - 1..a.first_hole - 1 + a.holes;
    let ids: Vec<String> = (0..a.sessions)
        .map(|k| one_green_session_id(a, k))
        .collect();
    let stop = AtomicBool::new(false);
    Ok(Box::new(move |k, green_seed| {
        let mut cfg = cfg.clone();
        cfg.session_id = ids.get(k).cloned().unwrap_or_else(|| ids[0].clone());
        let mut records: Vec<PuttRecord> = Vec::new();
        let mut session = planners.session();
        // One robot on one green: its cameras calibrated once for the session.
        let cameras = crate::sim::SimCameras::new(&sim, green_seed)?;
        if let Some(m) = &warm {
            session.model = m.clone();
        }
        for i in holes.clone() {
            if super::output::interrupted() {
                break;
            }
            let hole = u32::try_from(i + 1).context("hole number")?;
            let seed = crate::sim::hole_seed(green_seed, i);
            let mut h = crate::sim::SimHole::on_green_of(&sim, &cameras, green_seed, seed)?;
            if let Some(po) = cfg.play_out.as_mut() {
                let s = h.surveyed_pose(&sim, seed);
                po.on_green = crate::navigation::Pose::new(s.x_mm, s.y_mm, s.heading_rad);
            }
            session.play(&mut h, &sim, seed, &cfg, hole, &mut records, &stop)?;
            for n in session.model.notices.drain(..) {
                eprintln!("arnie sim: hole {hole}: {n}");
            }
        }
        if let Some(p) = &green_model {
            session.model.save(p)?;
            eprintln!(
                "arnie sim: green model {} saved: {} putts, Stimp {:.2} ft as learned",
                p.display(),
                session.model.putts(),
                session.model.stimp_learned_ft()
            );
        }
        Ok(records)
    }))
}

#[cfg(feature = "sim")]
/// What the planned strategies share across a run: the putter's true launch table (oracle).
pub(crate) struct Planners {
    policy: Policy,
    launches: Option<Arc<crate::sim::oracle::LaunchTable>>,
    planner: crate::strategy::planner::PlannerConfig,
    stimp_ft: f64,
    prior: crate::strategy::learned::GreenPrior,
}

#[cfg(feature = "sim")]
impl Planners {
    pub(crate) fn new(
        policy: Policy,
        sim: &SimConfig,
        cfg: &SessionConfig,
        jobs: usize,
    ) -> anyhow::Result<Self> {
        let launches = match policy {
            Policy::Oracle => Some(Arc::new(
                crate::sim::oracle::LaunchTable::for_session(&sim.world, cfg)
                    .map_err(|e| anyhow!("measuring the simulated putter: {e}"))?,
            )),
            _ => None,
        };
        Ok(Planners {
            policy,
            stimp_ft: cfg.roll.filter.stimp_ft,
            prior: crate::strategy::learned::GreenPrior::from_filter(&cfg.roll.filter),
            launches,
            planner: crate::strategy::planner::PlannerConfig {
                jobs: jobs.max(1),
                ..Default::default()
            },
        })
    }

    /// A session's planning state (what the learned strategy carries from hole to hole).
    pub(crate) fn session(&self) -> SessionPlanning<'_> {
        SessionPlanning {
            shared: self,
            model: crate::strategy::learned::GreenModel::with_prior(self.stimp_ft, self.prior),
        }
    }
}

#[cfg(feature = "sim")]
pub(crate) struct SessionPlanning<'a> {
    shared: &'a Planners,
    /// The learned strategy's green, carried from hole to hole.
    pub(crate) model: crate::strategy::learned::GreenModel,
}

#[cfg(feature = "sim")]
impl SessionPlanning<'_> {
    /// The planner for one hole (none for the seed's strategies).
    pub(crate) fn for_hole(
        &mut self,
        h: &crate::sim::SimHole,
        sim: &SimConfig,
        seed: u64,
    ) -> Option<Box<dyn crate::session::PuttPlanner + '_>> {
        match self.shared.policy {
            Policy::Oracle => self.shared.launches.as_ref().map(|l| {
                Box::new(crate::sim::oracle::OraclePlanner {
                    world: h.world.clone(),
                    launches: l.clone(),
                    planner: self.shared.planner,
                }) as Box<dyn crate::session::PuttPlanner>
            }),
            Policy::Learned => Some(Box::new(
                crate::session::learned_planner::LearnedPlanner::new(
                    &mut self.model,
                    h.surveyed_pose(sim, seed),
                    self.shared.planner,
                ),
            )),
            _ => None,
        }
    }

    /// Play hole `hole` (seeded `seed`) on `h`, every try planned as the strategy plans it.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn play(
        &mut self,
        h: &mut crate::sim::SimHole,
        sim: &SimConfig,
        seed: u64,
        cfg: &SessionConfig,
        hole: u32,
        records: &mut Vec<PuttRecord>,
        stop: &AtomicBool,
    ) -> Result<crate::session::HoleReport, crate::session::SessionError> {
        let mut planner = self.for_hole(h, sim, seed);
        h.play_planned(
            cfg,
            hole,
            records,
            &mut Quiet,
            stop,
            planner
                .as_mut()
                .map(|p| p.as_mut() as &mut dyn crate::session::PuttPlanner),
        )
    }
}

#[cfg(not(feature = "sim"))]
pub fn run(_: Args) -> JobResult {
    Err(super::without_sim("arnie sim"))
}
