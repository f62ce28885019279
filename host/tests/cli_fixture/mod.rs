//! Helpers shared by the tests that run `arnie calibrate cameras` and `arnie triangulate`:
//! run the binary, write an input file, and survey the seed's rig exactly.
#![allow(dead_code, clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::Path;
use std::process::{Command, Output};

use calibration::synthetic::{observe, PaperRig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Run `arnie` with `args` and wait for it.
pub fn arnie(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arnie"))
        .args(args)
        .output()
        .unwrap()
}

/// Output bytes as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Write `contents` to `dir/name`; its path as a command-line argument.
pub fn write(dir: &Path, name: &str, contents: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path.to_str().unwrap().to_owned()
}

/// The seed's rig surveyed exactly: 20 points in view from 1.5 to 7 m, seen by both cameras, as
/// the points CSV `calibrate cameras` reads.
pub fn points_csv(truth: &PaperRig) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let world = truth.points_in_view(&mut rng, 20, (1500.0, 7000.0), 10.0);
    let mut out = String::from("camera,x_mm,y_mm,z_mm,i_px,j_px\n");
    for (name, cam) in [("left", &truth.left), ("right", &truth.right)] {
        for c in observe(cam, &world, 0.0, &mut rng) {
            let p = c.world_mm;
            writeln!(
                out,
                "{name},{},{},{},{},{}",
                p.x, p.y, p.z, c.pixel.0, c.pixel.1
            )
            .unwrap();
        }
    }
    out
}
