//! `arnie calibrate cameras`: calibrate both cameras from known 3D points and their pixels
//! (CSV `camera,x_mm,y_mm,z_mm,i_px,j_px`) and write the calibration file.

use std::path::PathBuf;

use anyhow::anyhow;
use calibration::csv_input::{read_points_csv, CameraPoints};
use calibration::{calibrate, CalibrationError, Method, Side, StereoRig};

use super::{output, Failure, JobResult};

/// Calibration method, as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// The seed's Yakimovsky–Cunningham linear method (no lens model).
    Yc,
    /// Hartley-normalised direct linear transform (no lens model).
    Dlt,
    /// DLT refined by Levenberg–Marquardt with radial-tangential distortion.
    Lm,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Yc => Method::Yc,
            MethodArg::Dlt => Method::Dlt,
            MethodArg::Lm => Method::Lm,
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Known points, CSV with header camera,x_mm,y_mm,z_mm,i_px,j_px (camera: left|right;
    /// x, y, z in the robot-base frame).
    #[arg(long, value_name = "FILE.csv")]
    pub points: PathBuf,
    /// Where to write the calibration file (TOML). An existing file is replaced only on success.
    #[arg(long, value_name = "calibration.toml")]
    pub out: PathBuf,
    /// Calibration method.
    #[arg(long, value_enum, default_value_t = MethodArg::Lm)]
    pub method: MethodArg,
}

pub fn run(args: Args) -> JobResult {
    let method = Method::from(args.method);
    super::guard::check_output("--out", &args.out, &[("--points", &args.points)])?;
    let file = std::fs::File::open(&args.points)
        .map_err(|e| Failure::Config(anyhow!("{}: {e}", args.points.display())))?;
    let points = read_points_csv(std::io::BufReader::new(file))
        .map_err(|e| Failure::Config(anyhow!("{}: {e}", args.points.display())))?;
    let left = calibrate_side(&points, Side::Left, method, &args)?;
    let right = calibrate_side(&points, Side::Right, method, &args)?;
    let rig = StereoRig::new(left, right, time::OffsetDateTime::now_utc())
        .map_err(|e| Failure::Job(anyhow!(e)))?;
    // Save first: a reader that has gone (`| head -0`) must not cost the calibration.
    rig.save(&args.out)
        .map_err(|e| Failure::Config(anyhow!(e)))?;
    let mut report = String::new();
    for side in [Side::Left, Side::Right] {
        let cam = rig.camera(side);
        let c = cam.model.c;
        report.push_str(&format!(
            "{side} camera: {} points, RMS {:.4} px ({method}), focal centre C = ({:.2}, {:.2}, {:.2}) mm\n",
            cam.points, cam.rms_px, c.x, c.y, c.z
        ));
    }
    report.push_str(&format!(
        "wrote {} (calibration id {})\n",
        args.out.display(),
        rig.id
    ));
    output::text(&report).map_err(|e| Failure::Job(output::write_failed(e)))?;
    Ok(())
}

fn calibrate_side(
    points: &CameraPoints,
    side: Side,
    method: Method,
    args: &Args,
) -> Result<calibration::CalibratedCamera, Failure> {
    let (pts, lines) = points.side(side);
    let file = args.points.display();
    if pts.is_empty() {
        return Err(Failure::Config(anyhow!(
            "{file}: no points for the {side} camera"
        )));
    }
    let line = |i: usize| lines.get(i).copied().unwrap_or(0);
    calibrate(pts, method).map_err(|e| {
        // Point indices mean nothing to the operator; name the lines of the file instead.
        let message = match e {
            CalibrationError::NonFinite { index } => {
                format!("line {}: not a finite number", line(index))
            }
            CalibrationError::DuplicatePoint { first, second } => format!(
                "line {} repeats the world point of line {}",
                line(second),
                line(first)
            ),
            other => other.to_string(),
        };
        Failure::Config(anyhow!("{file}: {side} camera: {message}"))
    })
}
