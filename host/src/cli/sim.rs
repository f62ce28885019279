//! `arnie sim`: Monte Carlo putting on the simulated rig. Holes are spread over worker
//! threads; each hole's world is seeded from (seed, hole index) alone and the records are
//! written in hole order, so the same seed gives the same log whatever the number of jobs.
//! The result is a normal putt log, summarised with the seed paper's table.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use anyhow::{anyhow, Context};

use super::{Failure, JobResult};
use crate::putt_log::stats::{self, PAPER_BANDS};
use clap::ValueEnum;

use super::play::SimRigKind;
use crate::putt_log::{group_holes, read_log, LoadedLog, PuttLog, PuttRecord};
use crate::session::sim::{play_sim_hole, GreenPreset, SimConfig};
use crate::session::{Policy, Quiet, SessionConfig};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of holes to play.
    #[arg(long, default_value_t = 1000)]
    pub holes: usize,
    /// Putting policy (as for `arnie play --strategy`).
    #[arg(long, default_value = "arnie")]
    pub strategy: String,
    /// Worker threads (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Master seed; hole i is seeded from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Green preset of the simulated rig.
    #[arg(long, default_value = "default")]
    pub green: String,
    /// Tries per hole.
    #[arg(long, default_value_t = 3)]
    pub tries: u32,
    /// Simulated rig: `fast` projects the true cup and ball with pixel noise; `rendered` runs
    /// the firmware, wire protocol, rendered frames and vision (about 8× slower).
    #[arg(long, value_enum, default_value_t = SimRigKind::Fast)]
    pub sim_rig: SimRigKind,
    /// Putt log to append to (default: sim-seed<S>-<strategy>-<green>[-rendered].jsonl here).
    // The doc comment is also the `--help` text, where the placeholders read as written.
    #[allow(rustdoc::invalid_html_tags)]
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Distance bands for the summary table, whole inches.
    #[arg(long, default_value = PAPER_BANDS)]
    pub bands: String,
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

/// Play `holes` holes on `jobs` threads with `play(index, hole_seed)`, handing each hole's
/// records to `write` strictly in hole order (index 0, 1, 2, …) as soon as they are ready.
/// `tick` is called once per finished hole, from the writing thread. Stops at the first error.
pub fn run_ordered<P, W, T>(
    holes: usize,
    jobs: usize,
    seed: u64,
    play: P,
    mut write: W,
    mut tick: T,
) -> anyhow::Result<()>
where
    P: Fn(usize, u64) -> anyhow::Result<Vec<PuttRecord>> + Sync,
    W: FnMut(usize, Vec<PuttRecord>) -> anyhow::Result<()>,
    T: FnMut(),
{
    let jobs = jobs.clamp(1, holes.max(1));
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<(usize, anyhow::Result<Vec<PuttRecord>>)>();
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, stop, play) = (&next, &stop, &play);
            scope.spawn(move || loop {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= holes {
                    break;
                }
                let result = play(i, hole_seed(seed, i));
                if tx.send((i, result)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        // Holes finish out of order; keep the early ones until their turn comes.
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
            if outcome.is_err() {
                break;
            }
        }
        if outcome.is_err() {
            stop.store(true, Ordering::Relaxed);
        }
        outcome
    })
}

/// Default log name for a run.
pub fn default_log_path(a: &Args) -> PathBuf {
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    PathBuf::from(format!(
        "sim-seed{}-{}-{}{}.jsonl",
        a.seed,
        clean(&a.strategy),
        clean(&a.green),
        rig_suffix(a)
    ))
}

/// Session id of a run: a function of its parameters only, so J=1 and J=2 logs compare equal.
pub fn session_id(a: &Args) -> String {
    format!(
        "sim-seed{}-{}-{}{}",
        a.seed,
        a.strategy,
        a.green,
        rig_suffix(a)
    )
}

/// Runs on the rendered rig are named apart from the fast rig's.
fn rig_suffix(a: &Args) -> &'static str {
    match a.sim_rig {
        SimRigKind::Fast => "",
        SimRigKind::Rendered => "-rendered",
    }
}

pub fn run(a: Args) -> JobResult {
    let bands = stats::parse_bands(&a.bands)
        .context("--bands")
        .map_err(Failure::Config)?;
    if a.holes == 0 {
        return Err(Failure::Config(anyhow!("--holes must be at least 1")));
    }
    if a.tries == 0 {
        return Err(Failure::Config(anyhow!("--tries must be at least 1")));
    }
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        return Err(Failure::Config(anyhow!("--jobs must be at least 1")));
    }
    let player = hole_player(&a).map_err(Failure::Config)?;
    let log_path = a.log.clone().unwrap_or_else(|| default_log_path(&a));
    let session = session_id(&a);
    refuse_duplicate_session(&log_path, &session)?;
    let mut log = PuttLog::open_append(&log_path).map_err(anyhow::Error::new)?;

    let bar = indicatif::ProgressBar::new(a.holes as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} holes ({per_sec}, eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    run_ordered(
        a.holes,
        jobs,
        a.seed,
        &player,
        |_, records| {
            for r in &records {
                log.append(r)?;
            }
            Ok(())
        },
        || bar.inc(1),
    )?;
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let loaded = read_log(&log_path).map_err(anyhow::Error::new)?;
    let ours = LoadedLog {
        records: loaded
            .records
            .into_iter()
            .filter(|r| r.record.session_id == session)
            .collect(),
        ..loaded
    };
    let holes = group_holes([&ours]);
    print!("{}", stats::compute(&holes, &bands).to_text());
    println!();
    println!(
        "{} holes in {:.2} s on {} thread(s): {:.1} holes/s; log {}",
        a.holes,
        elapsed,
        jobs,
        a.holes as f64 / elapsed.max(1e-9),
        log_path.display()
    );
    Ok(())
}

/// Appending a second run with the same session id would merge two runs' holes; refuse.
fn refuse_duplicate_session(path: &std::path::Path, session: &str) -> JobResult {
    if !path.exists() {
        return Ok(());
    }
    let existing = read_log(path).map_err(anyhow::Error::new)?;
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

type HolePlayer = Box<dyn Fn(usize, u64) -> anyhow::Result<Vec<PuttRecord>> + Sync>;

/// Build the per-hole player for these arguments on the simulated rig: hole `i` is played as
/// hole number i + 1 of the session, on a world built from its own seed, and its records are
/// collected in memory so the writer can put them in hole order.
fn hole_player(a: &Args) -> anyhow::Result<HolePlayer> {
    let policy = Policy::from_str(&a.strategy, true).map_err(|_| {
        anyhow!(
            "unknown --strategy `{}`; known: {}",
            a.strategy,
            known_names(Policy::value_variants().iter().map(|p| p.name()))
        )
    })?;
    let green = GreenPreset::parse(&a.green).ok_or_else(|| {
        anyhow!(
            "unknown --green `{}`; known: {}",
            a.green,
            known_names(GreenPreset::value_variants().iter().map(|g| g.name()))
        )
    })?;
    let sim = SimConfig::new(green);
    let cfg = SessionConfig {
        session_id: session_id(a),
        policy,
        tries: a.tries,
        ..SessionConfig::default()
    };
    // Nothing stops a simulated hole half-way; Ctrl-C ends the process, and the holes
    // already written are whole.
    let stop = AtomicBool::new(false);
    let rig = a.sim_rig;
    Ok(Box::new(move |i, seed| {
        let mut records: Vec<PuttRecord> = Vec::new();
        let hole = u32::try_from(i + 1).context("hole number")?;
        match rig {
            SimRigKind::Fast => {
                play_sim_hole(&cfg, &sim, hole, seed, &mut records, &mut Quiet, &stop)?;
            }
            SimRigKind::Rendered => {
                crate::rig::play_rendered_hole(
                    &cfg,
                    &sim,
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

fn known_names<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names.collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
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
            |i, s| {
                if i == 17 {
                    Err(anyhow!("link lost"))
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
