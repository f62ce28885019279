//! Holes played out, scored as golf scores putting: for each row (green, strategy, layout),
//! `arnie sim --play-out` over the same holes, then its log scored as `arnie log stats` scores
//! it — holes holed out, mean putts to hole out, the PGA Tour's mean from the same starting
//! distances (Broadie's table) and strokes gained per hole — beside the session's own tally
//! (holes that took three strokes or more, holed or picked up; strokes played without a human;
//! holes ended early by reason).
//!
//! `ROWS=tour/learned/one,tour/arnie HOLES=300 SEED=1 JOBS=2 OUT=DIR cargo run --release -p
//! host --example play_out_table`
//!
//! A row is `GREEN/STRATEGY` (per-hole greens) or `GREEN/STRATEGY/one` (`--one-green`: one
//! green for the session, each hole from a surveyed spot on it; the learned strategy needs it).
//! Each row's log is `OUT/GREEN-STRATEGY[-one].jsonl` (default `OUT`:
//! `target/play-out-table`); a row whose log is already there is scored from it rather than
//! played again, so rows can be played by separate runs in parallel and the table printed by a
//! last run naming them all.

use std::path::{Path, PathBuf};

use clap::Parser;
use host::putt_log::scoring::{self, Mode};
use host::putt_log::{group_holes, read_log, PuttRecord};
use host::session::play_out::PlayOutTally;

/// `arnie sim`'s arguments, parsed as its command line parses them.
#[derive(Parser)]
struct Sim {
    #[command(flatten)]
    args: host::cli::sim::Args,
}

const DEFAULT_ROWS: &str = "default/arnie,rough/arnie,tour/arnie,default/oracle/one,\
                            rough/oracle/one,tour/oracle/one,default/learned/one,\
                            rough/learned/one,tour/learned/one";

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> Result<T, String> {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .map_err(|_| format!("{name}={v} is not understood")),
        Err(_) => Ok(default),
    }
}

/// Play the row into `log` unless it is already there.
fn play(row: &[&str], log: &Path, holes: usize, seed: u64, jobs: usize) -> Result<(), String> {
    if log.exists() {
        eprintln!(
            "play_out_table: {} is there, scored as it is",
            log.display()
        );
        return Ok(());
    }
    // The first word is the program's name, as on a command line.
    let mut argv: Vec<String> = [
        "arnie sim",
        "--play-out",
        "--green",
        row[0],
        "--strategy",
        row[1],
        "--holes",
        &holes.to_string(),
        "--seed",
        &seed.to_string(),
        "--jobs",
        &jobs.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if row.get(2) == Some(&"one") {
        argv.push("--one-green".into());
    }
    argv.push("--log".into());
    argv.push(log.display().to_string());
    let sim = Sim::try_parse_from(&argv).map_err(|e| e.to_string())?;
    host::cli::sim::run(sim.args).map_err(|e| format!("{}: {e:?}", row.join("/")))
}

fn main() -> Result<(), String> {
    let rows: String = env_or("ROWS", DEFAULT_ROWS.to_string())?;
    let holes: usize = env_or("HOLES", 300)?;
    let seed: u64 = env_or("SEED", 1)?;
    let jobs: usize = env_or("JOBS", 2)?;
    let out: PathBuf = env_or("OUT", PathBuf::from("target/play-out-table"))?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut table = vec![
        "| green | strategy | layout | holed out | putts to hole out | tour from the same starts \
         | 3 putts or more | strokes gained / hole | strokes without a human | ended early |"
            .to_string(),
        "|---|---|---|---|---|---|---|---|---|---|".to_string(),
    ];
    for spec in rows.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let row: Vec<&str> = spec.split('/').collect();
        if row.len() < 2 || row.len() > 3 || (row.len() == 3 && row[2] != "one") {
            return Err(format!(
                "row {spec}: expected GREEN/STRATEGY or GREEN/STRATEGY/one"
            ));
        }
        let log = out.join(format!("{}.jsonl", row.join("-")));
        let started = std::time::Instant::now();
        play(&row, &log, holes, seed, jobs)?;
        eprintln!(
            "play_out_table: {spec} in {:.0} s",
            started.elapsed().as_secs_f64()
        );
        let loaded = read_log(&log).map_err(|e| format!("{}: {e}", log.display()))?;
        let records: Vec<&PuttRecord> = loaded.records.iter().map(|r| &r.record).collect();
        let tally = PlayOutTally::of(&records);
        let score = scoring::compute(&group_holes([&loaded]));
        let section = score
            .sections
            .iter()
            .find(|s| s.mode == Mode::PlayOut)
            .ok_or_else(|| format!("{}: no played-out holes", log.display()))?;
        let a = &section.all;
        let f = |v: Option<f64>, d: usize| v.map_or("-".to_owned(), |v| format!("{v:.d$}"));
        let pct = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.1} %"));
        let early: Vec<String> = tally
            .aborted
            .iter()
            .map(|(k, n)| format!("{n} {k}"))
            .collect();
        table.push(format!(
            "| {} | `{}` | {} | {} / {} | {} | {} | {} | {} | {} | {} |",
            row[0],
            row[1],
            if row.len() == 3 {
                "one green"
            } else {
                "per hole"
            },
            tally.holed,
            tally.holes,
            f(a.mean_putts, 2),
            f(a.tour_mean_putts, 2),
            pct(tally.three_putt_pct()),
            a.strokes_gained_per_hole
                .map_or("-".to_owned(), |v| format!("{v:+.2}")),
            pct(tally.unattended_pct()),
            if early.is_empty() {
                "-".to_owned()
            } else {
                early.join(", ")
            },
        ));
    }
    println!("{}", table.join("\n"));
    Ok(())
}
