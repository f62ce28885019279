//! `arnie log`: what the operator does with a putt log after a session — the seed paper's
//! success table (`stats`), figures per hole and by distance band (`plot`), and a flat CSV
//! (`export`, as CSV or MCAP). Every subcommand only reads its logs; warnings about skipped lines go to stderr.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;

use super::{Failure, JobResult};
use crate::putt_log::plot::{self, ImageFormat};
use crate::putt_log::stats::{self, PAPER_BANDS};
use crate::putt_log::{export, group_holes, read_log, LoadedLog};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: LogCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum LogCommand {
    /// Success by distance band and try (the seed paper's table), and mean miss distance by try.
    Stats(StatsArgs),
    /// One top-view figure per hole and a success-rate chart.
    Plot(PlotArgs),
    /// One CSV row per record.
    Export(ExportArgs),
}

#[derive(Debug, clap::Args)]
pub struct StatsArgs {
    /// Putt log files (JSON Lines).
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// Distance bands in whole inches, both ends included.
    #[arg(long, default_value = PAPER_BANDS)]
    pub bands: String,
    /// Print the table as JSON.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print the table as CSV.
    #[arg(long)]
    pub csv: bool,
}

#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// Putt log files (JSON Lines).
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// Directory for the figures (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Write SVG instead of PNG.
    #[arg(long)]
    pub svg: bool,
    /// Distance bands for the success chart, whole inches.
    #[arg(long, default_value = PAPER_BANDS)]
    pub bands: String,
}

#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// Putt log files (JSON Lines).
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// Write CSV (one row per putt or aborted hole) to stdout.
    #[arg(long, required_unless_present = "mcap", conflicts_with = "mcap")]
    pub csv: bool,
    /// Write an MCAP file instead: each record on /putt_log, each putt's cup and tracked path
    /// on /scene and its ball speed on /ball/speed, at the record's time.
    #[arg(long, value_name = "FILE.mcap")]
    pub mcap: Option<PathBuf>,
}

pub fn run(args: Args) -> JobResult {
    match args.command {
        LogCommand::Stats(a) => run_stats(a),
        LogCommand::Plot(a) => run_plot(a),
        LogCommand::Export(a) => run_export(a),
    }
}

/// Read every log, printing skipped-line warnings to stderr. The same file given twice (by
/// the same or another path) is refused: its putts would count twice. A session found in more
/// than one file is warned about: its holes are merged.
pub fn load_logs(paths: &[PathBuf]) -> Result<Vec<LoadedLog>, Failure> {
    for (i, a) in paths.iter().enumerate() {
        for b in &paths[..i] {
            if a == b || super::guard::same_file(a, b) {
                return Err(Failure::Config(anyhow::anyhow!(
                    "{} and {} are the same file; give each log once",
                    b.display(),
                    a.display()
                )));
            }
        }
    }
    let mut logs = Vec::with_capacity(paths.len());
    let mut seen: std::collections::BTreeMap<String, usize> = Default::default();
    for (i, p) in paths.iter().enumerate() {
        // A log that cannot be opened or read is a bad input: configuration (exit 2).
        let log = read_log(p).map_err(|e| Failure::Config(anyhow::Error::new(e)))?;
        for w in &log.warnings {
            eprintln!("arnie: warning: {w}");
        }
        let sessions: std::collections::BTreeSet<&str> = log
            .records
            .iter()
            .map(|r| r.record.session_id.as_str())
            .collect();
        for s in sessions {
            match seen.get(s) {
                Some(&first) => eprintln!(
                    "arnie: warning: session {s} is in both {} and {}; its holes are merged",
                    paths[first].display(),
                    p.display()
                ),
                None => {
                    seen.insert(s.to_string(), i);
                }
            }
        }
        logs.push(log);
    }
    Ok(logs)
}

fn bands(s: &str) -> Result<Vec<stats::Band>, Failure> {
    stats::parse_bands(s)
        .context("--bands")
        .map_err(Failure::Config)
}

fn run_stats(a: StatsArgs) -> JobResult {
    let bands = bands(&a.bands)?;
    let logs = load_logs(&a.logs)?;
    let holes = group_holes(&logs);
    let table = stats::compute(&holes, &bands);
    let out = if a.json {
        table.to_json() + "\n"
    } else if a.csv {
        table.to_csv()
    } else {
        table.to_text()
    };
    std::io::stdout()
        .write_all(out.as_bytes())
        .map_err(|e| Failure::Job(super::output::write_failed(e)))?;
    Ok(())
}

fn run_plot(a: PlotArgs) -> JobResult {
    let bands = bands(&a.bands)?;
    let logs = load_logs(&a.logs)?;
    let holes = group_holes(&logs);
    let table = stats::compute(&holes, &bands);
    let format = if a.svg {
        ImageFormat::Svg
    } else {
        ImageFormat::Png
    };
    super::guard::check_output_dir("--out", &a.out)?;
    let written = plot::plot_all(&holes, &table, &a.out, format).map_err(anyhow::Error::new)?;
    let mut list = String::new();
    for p in &written {
        list.push_str(&format!("{}\n", p.display()));
    }
    super::output::text(&list).map_err(|e| Failure::Job(super::output::write_failed(e)))?;
    Ok(())
}

fn run_export(a: ExportArgs) -> JobResult {
    let logs = load_logs(&a.logs)?;
    if let Some(out) = &a.mcap {
        let records: Vec<_> = logs
            .iter()
            .flat_map(|l| l.records.iter().map(|r| r.record.clone()))
            .collect();
        let n = crate::recording::convert::putt_log_to_mcap(&records, out)
            .with_context(|| format!("--mcap {}", out.display()))?;
        println!("{n} records written to {}", out.display());
        return Ok(());
    }
    debug_assert!(a.csv);
    let stdout = std::io::stdout();
    export::write_csv(&logs, stdout.lock()).map_err(anyhow::Error::new)?;
    Ok(())
}
