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
use crate::strategy::learned::{GreenModel, GreenPrior};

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
    /// Also draw this green model (`--green-model` of `arnie play` / `arnie sim`): its slope
    /// as arrows over the area putted on, with its putts, into `green-model.png`.
    #[arg(long, value_name = "FILE")]
    pub green_model: Option<PathBuf>,
    /// In simulation: draw the simulator's true green of this preset beside the model (with
    /// --green-model and --world-seed).
    #[arg(long, value_name = "GREEN", requires_all = ["green_model", "world_seed"])]
    pub true_green: Option<super::choice::Green>,
    /// The world seed of that green, as the one-green session printed it.
    #[arg(long, value_name = "SEED", requires = "true_green")]
    pub world_seed: Option<u64>,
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
    // The model is read (and its truth built) before anything else, and any figure written.
    let model = match &a.green_model {
        Some(p) => Some(load_model_as_saved(p)?),
        None => None,
    };
    let truth = match (a.true_green, a.world_seed) {
        (Some(g), Some(seed)) => Some(true_green(g, seed)?),
        _ => None,
    };
    let logs = load_logs(&a.logs)?;
    let holes = group_holes(&logs);
    let table = stats::compute(&holes, &bands);
    let format = if a.svg {
        ImageFormat::Svg
    } else {
        ImageFormat::Png
    };
    super::guard::check_output_dir("--out", &a.out)?;
    let mut written = plot::plot_all(&holes, &table, &a.out, format).map_err(anyhow::Error::new)?;
    if let (Some(m), Some(file)) = (&model, &a.green_model) {
        let path = a.out.join(format!("green-model.{}", format.extension()));
        plot_green_model(m, file, truth.as_ref(), &path, format)?;
        written.push(path);
    }
    let mut list = String::new();
    for p in &written {
        list.push_str(&format!("{}\n", p.display()));
    }
    super::output::text(&list).map_err(|e| Failure::Job(super::output::write_failed(e)))?;
    Ok(())
}

/// A green model file as the session that saved it learned it: refitted under the Stimp
/// reading and priors the file records.
fn load_model_as_saved(path: &std::path::Path) -> Result<GreenModel, Failure> {
    let bad = |why: String| Failure::Config(anyhow::anyhow!("--green-model: {why}"));
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(format!("reading green model {}: {e}", path.display())))?;
    let head: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        bad(format!(
            "green model {} is not a green model file: {e}",
            path.display()
        ))
    })?;
    let stimp_ft = head
        .get("stimp_ft")
        .and_then(serde_json::Value::as_f64)
        .filter(|s| s.is_finite() && *s > 0.0 && *s <= MAX_STIMP_FT);
    let prior = head
        .get("prior")
        .cloned()
        .and_then(|p| serde_json::from_value::<GreenPrior>(p).ok())
        .filter(|p| {
            [p.tilt, p.undulation, p.length_mm]
                .iter()
                .all(|v| v.is_finite() && *v > 0.0)
                && p.length_mm >= 1.0
        });
    let m = match (stimp_ft, prior) {
        (Some(stimp_ft), Some(prior)) => {
            GreenModel::load(path, stimp_ft, prior).map_err(|e| bad(e.to_string()))?
        }
        // The load names what is wrong with a file that is no model file (its format, its
        // version, a number not finite); one that is, but records no usable reading, is
        // named here.
        _ => {
            GreenModel::load(path, 10.0, GreenPrior::default()).map_err(|e| bad(e.to_string()))?;
            return Err(bad(format!(
                "green model {} has no usable stimp_ft (0-{MAX_STIMP_FT} ft) or prior \
                 (positive tilt, undulation and length_mm)",
                path.display()
            )));
        }
    };
    if m.putts() == 0 {
        return Err(bad(format!(
            "green model {} holds no putts: nothing has been learned to draw",
            path.display()
        )));
    }
    Ok(m)
}

/// The fastest green a model file may claim, Stimp ft: far past any putting surface (the
/// simulator's tour green, after measured tour speeds, runs at 11.5 ft; `GreenConfig::tour`).
const MAX_STIMP_FT: f64 = 20.0;

/// The simulator's green of preset `g` and world seed `seed`: what a one-green session of that
/// seed putted on.
#[cfg(feature = "sim")]
fn true_green(
    g: super::choice::Green,
    seed: u64,
) -> Result<firmware_sim::world::green::Green, Failure> {
    let sim = crate::sim::SimConfig::new(g.into());
    firmware_sim::world::green::Green::generate(&sim.world.green, seed)
        .map_err(|e| Failure::Config(anyhow::anyhow!("--true-green: {e}")))
}

#[cfg(not(feature = "sim"))]
fn true_green(_: super::choice::Green, _: u64) -> Result<NoTruth, Failure> {
    Err(super::without_sim("arnie log plot --true-green"))
}

/// A build without the simulator has no true green to draw.
#[cfg(not(feature = "sim"))]
enum NoTruth {}

#[cfg(not(feature = "sim"))]
impl NoTruth {
    fn gradient(&self, _: f64, _: f64) -> [f64; 2] {
        match *self {}
    }
}

/// The true green a figure is drawn beside.
#[cfg(feature = "sim")]
type Truth = firmware_sim::world::green::Green;
#[cfg(not(feature = "sim"))]
type Truth = NoTruth;

/// Draw the learned green (and the true one beside it) to `path`.
fn plot_green_model(
    m: &GreenModel,
    file: &std::path::Path,
    truth: Option<&Truth>,
    path: &std::path::Path,
    format: ImageFormat,
) -> JobResult {
    let learned = |p: [f64; 2]| m.gradient(p);
    let true_fn = |p: [f64; 2]| truth.map_or([f64::NAN; 2], |t| t.gradient(p[0], p[1]));
    let paths: Vec<Vec<[f64; 2]>> = m
        .seen
        .iter()
        .map(|s| s.path.iter().map(|q| [q[1], q[2]]).collect())
        .collect();
    let mut cups: Vec<[f64; 2]> = Vec::new();
    for c in m.seen.iter().filter_map(|s| s.cup_mm) {
        if !cups.iter().any(|k| (k[0] - c[0]).hypot(k[1] - c[1]) < 1.0) {
            cups.push(c);
        }
    }
    let (scatter, _, _) = m.strike();
    let mut notes = vec![format!(
        "{} putts learned; Stimp {:.2} ft as learned ({:.2} ft read by the operator); strike \
         scatter {:.2}° in direction, {:.1} % in speed (1 σ)",
        m.putts(),
        m.stimp_learned_ft(),
        m.stimp_ft,
        scatter.direction_sigma_rad.to_degrees(),
        scatter.speed_sigma * 100.0
    )];
    let mut views = vec![plot::SlopeView {
        title: format!("Learned green ({})", file.display()),
        gradient: &learned,
    }];
    if truth.is_some() {
        // How far the learned slope is from the truth where the putts rolled.
        let (mut se, mut st, mut n) = (0.0, 0.0, 0usize);
        for q in paths.iter().flatten() {
            let (a, b) = (learned(*q), true_fn(*q));
            se += (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
            st += b[0] * b[0] + b[1] * b[1];
            n += 1;
        }
        let n = n.max(1) as f64;
        notes.push(format!(
            "along the putts' paths: RMS slope error {:.2} % against an RMS true slope of {:.2} %",
            (se / n).sqrt() * 100.0,
            (st / n).sqrt() * 100.0
        ));
        views.push(plot::SlopeView {
            title: "True green (simulator)".into(),
            gradient: &true_fn,
        });
    }
    let fig = plot::GreenFigure {
        title: format!("The green as learned from {} putts", m.putts()),
        views,
        paths,
        cups,
        seen_within_mm: m.prior.length_mm,
        notes,
    };
    plot::plot_green(&fig, path, format).map_err(|e| Failure::Job(anyhow::Error::new(e)))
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

#[cfg(all(test, feature = "sim"))]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::strategy::learned::PuttSeen;

    /// A putt rolled straight up +Y from `x0` on a plane falling 1 % towards +X, sampled
    /// every 0.05 s (green frame): enough of a path for the model to learn from.
    fn rolled(x0: f64) -> PuttSeen {
        let (a, k) = (600.0, 5.0 / 7.0 * 9_806.65);
        let (mut p, mut v) = ([x0, 0.0f64], [0.0f64, 1_800.0f64]);
        let mut path = Vec::new();
        let dt = 1e-3;
        for n in 0..20_000 {
            let sp = v[0].hypot(v[1]);
            if n % 50 == 0 {
                path.push([n as f64 * dt, p[0], p[1], 1.0, sp]);
            }
            if sp < 20.0 {
                break;
            }
            let acc = [-a * v[0] / sp + k * 0.01, -a * v[1] / sp];
            p = [p[0] + v[0] * dt, p[1] + v[1] * dt];
            v = [v[0] + acc[0] * dt, v[1] + acc[1] * dt];
        }
        PuttSeen {
            path,
            launch_mm_s: 2_520.0,
            cup_mm: Some([x0, 2_500.0]),
            direction_error_rad: None,
            speed_ratio: None,
            rejected: Vec::new(),
            raw: Vec::new(),
        }
    }

    #[test]
    fn a_saved_model_is_drawn_beside_the_true_green() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("green.json");
        let mut m = GreenModel::new(10.0);
        for x0 in [-600.0, 0.0, 600.0] {
            m.learn_seen(rolled(x0));
        }
        m.save(&file).unwrap();
        let loaded = load_model_as_saved(&file).unwrap();
        assert_eq!(loaded.putts(), 3);
        // The model learned a fall towards +X where the putts rolled: its arrows point there.
        assert!(loaded.gradient([0.0, 1_000.0])[0] < 0.0);
        let truth = true_green(super::super::choice::Green::Rough, 7).unwrap();
        let png = dir.path().join("green-model.png");
        plot_green_model(&loaded, &file, Some(&truth), &png, ImageFormat::Png).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "not a PNG");
        let svg = dir.path().join("green-model.svg");
        plot_green_model(&loaded, &file, None, &svg, ImageFormat::Svg).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("Learned green") && !text.contains("True green"));
    }

    #[test]
    fn a_bad_model_file_is_refused_naming_what_is_wrong() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("green.json");
        let refused = |text: &str| {
            std::fs::write(&file, text).unwrap();
            match load_model_as_saved(&file) {
                Err(Failure::Config(e)) => e.to_string(),
                Err(e) => panic!("not a configuration error: {e:?}"),
                Ok(_) => panic!("{text} was loaded"),
            }
        };
        assert!(refused("not json").contains("not a green model file"));
        assert!(refused(r#"{"format": "other", "version": 1}"#).contains("format"));
        let e = refused(
            r#"{"format": "arnie-green-model", "version": 1, "stimp_ft": -3, "prior":
            {"tilt": 0.01, "undulation": 0.005, "length_mm": 500}, "putts": []}"#,
        );
        assert!(e.contains("no usable stimp_ft"), "{e}");
        // A model with nothing learned has nothing to draw.
        GreenModel::new(10.0).save(&file).unwrap();
        let e = match load_model_as_saved(&file) {
            Err(e) => format!("{e:?}"),
            Ok(_) => panic!("an empty model was loaded"),
        };
        assert!(e.contains("holds no putts"), "{e}");
        let missing = dir.path().join("none.json");
        let e = match load_model_as_saved(&missing) {
            Err(e) => format!("{e:?}"),
            Ok(_) => panic!("a missing file was loaded"),
        };
        assert!(e.contains("reading green model"), "{e}");
    }
}
