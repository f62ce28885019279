//! `arnie triangulate`: turn stereo pixel pairs (CSV `il,jl,ir,jr`) into 3D points with a
//! calibrated rig, written as CSV `x_mm,y_mm,z_mm,residual_px` on stdout.

use std::io::Write;
use std::path::PathBuf;

use anyhow::anyhow;
use calibration::csv_input::read_pairs_csv;
use calibration::{StereoRig, TriangulationMethod};

use super::{Failure, JobResult};

/// Triangulation method, as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TriangulationArg {
    /// The seed's method (eq. 21–27): direction from the left pixel, depth from ir.
    Kak,
    /// Linear least squares on all four projection equations.
    Lsq,
}

impl From<TriangulationArg> for TriangulationMethod {
    fn from(m: TriangulationArg) -> Self {
        match m {
            TriangulationArg::Kak => TriangulationMethod::Kak,
            TriangulationArg::Lsq => TriangulationMethod::Lsq,
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The calibration file written by `arnie calibrate cameras`.
    // `--rig` was this flag's first name; it stays as a hidden alias so old scripts still run.
    #[arg(long, value_name = "calibration.toml", alias = "rig")]
    pub calibration: PathBuf,
    /// Pixel pairs, CSV with header il,jl,ir,jr (observed pixels, distortion and all).
    #[arg(long, value_name = "PAIRS.csv")]
    pub pairs: PathBuf,
    /// Triangulation method.
    #[arg(long, value_enum, default_value_t = TriangulationArg::Lsq)]
    pub method: TriangulationArg,
    /// Add a column `epipolar_px`: distance of the right pixel from the left pixel's
    /// epipolar line, which is large for a mismatched pair.
    #[arg(long)]
    pub epipolar: bool,
}

pub fn run(args: Args) -> JobResult {
    let rig = StereoRig::load(&args.calibration).map_err(|e| Failure::Config(anyhow!(e)))?;
    let file = std::fs::File::open(&args.pairs)
        .map_err(|e| Failure::Config(anyhow!("{}: {e}", args.pairs.display())))?;
    let pairs = read_pairs_csv(std::io::BufReader::new(file))
        .map_err(|e| Failure::Config(anyhow!("{}: {e}", args.pairs.display())))?;
    let method = TriangulationMethod::from(args.method);
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let write_err = |e: std::io::Error| Failure::Job(anyhow!("writing output: {e}"));
    if args.epipolar {
        writeln!(out, "x_mm,y_mm,z_mm,residual_px,epipolar_px").map_err(write_err)?;
    } else {
        writeln!(out, "x_mm,y_mm,z_mm,residual_px").map_err(write_err)?;
    }
    for pair in &pairs {
        let t = rig
            .triangulate(pair.left_px, pair.right_px, method)
            .map_err(|e| {
                Failure::Job(anyhow!("{}: line {}: {e}", args.pairs.display(), pair.line))
            })?;
        let p = t.point_mm;
        if args.epipolar && !t.epipolar_px.is_finite() {
            return Err(Failure::Job(anyhow!(
                "{}: line {}: the pair has no epipolar distance (degenerate pixels)",
                args.pairs.display(),
                pair.line
            )));
        }
        if args.epipolar {
            writeln!(
                out,
                "{:.4},{:.4},{:.4},{:.6},{:.6}",
                p.x, p.y, p.z, t.residual_px, t.epipolar_px
            )
        } else {
            writeln!(out, "{:.4},{:.4},{:.4},{:.6}", p.x, p.y, p.z, t.residual_px)
        }
        .map_err(write_err)?;
    }
    out.flush().map_err(write_err)?;
    Ok(())
}
