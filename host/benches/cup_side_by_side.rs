//! This cup finder against OpenCV's adaptive threshold + findContours + moments, on the same
//! files, in one run: `cargo bench -p host --bench cup_side_by_side [-- DIR]`.
//!
//! Writes a frame set from the ground-plane generator (8 mounts × 4 lights × shadow or not ×
//! 640×480 and 1280×720 × grey (PGM) and colour (PNG), a cup at 1–8 m or a bare green, with
//! leaves, ball marks, glare and σ = 6 noise) and `truth.csv` to DIR (default
//! `target/cup_frames`), loads them back as the operator's `arnie detect` would, times
//! `CupFinder::any_mount` per frame (median of 21 passes per frame, then the median over
//! frames), then runs `python3 benches/opencv_cup.py DIR` (needs
//! `pip install opencv-python-headless numpy`) and prints both side by side with the speed
//! ratio. Without OpenCV it prints this finder's half and says so.

#![allow(clippy::unwrap_used)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use host::capture::GreyFrame;
use host::vision::ground::{scene, Extras, Light, Mount, PinholeCamera};
use host::vision::CupFinder;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MOUNTS: [(f64, f64, f64); 8] = [
    (550.0, 16.0, 0.0),
    (300.0, 8.0, 2.0),
    (400.0, 5.0, -4.0),
    (800.0, 22.0, 3.0),
    (1000.0, 14.0, -2.0),
    (1200.0, 30.0, 5.0),
    (1600.0, 24.0, -5.0),
    (2000.0, 35.0, 1.0),
];

struct Truth {
    file: String,
    size: (u32, u32),
    cup: Option<(f64, f64)>,
    d_mm: f64,
}

fn write_set(dir: &Path) -> Vec<Truth> {
    std::fs::create_dir_all(dir).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut out = Vec::new();
    let mut csv = String::from(
        "file,width,height,has_cup,true_i,true_j,distance_mm,height_mm,tilt_deg,roll_deg,light,shadow,colour\n",
    );
    let mut k = 0u64;
    for &(hm, tilt, roll) in &MOUNTS {
        for light in Light::ALL {
            for shadow in [false, true] {
                for size in [(640u32, 480u32), (1280, 720)] {
                    for colour in [false, true] {
                        k += 1;
                        let cam = PinholeCamera::new(
                            size.0,
                            size.1,
                            Mount {
                                height_mm: hm,
                                tilt_deg: tilt,
                                roll_deg: roll,
                            },
                        );
                        let bare = k.is_multiple_of(5);
                        let extras = Extras {
                            shadow,
                            distractors: 6,
                            glare: 2,
                            noise_sigma: 6.0,
                        };
                        // A distance this mount sees (retry a few draws).
                        let mut made = None;
                        for _ in 0..20 {
                            let d = (!bare).then(|| rng.gen_range(1000.0..8000.0));
                            if let Some(s) = scene(cam, light, 1000 + k, d, extras) {
                                let r = s.render(colour);
                                if bare || r.truth.is_some() {
                                    made = Some((d, r));
                                    break;
                                }
                            }
                        }
                        let Some((d, r)) = made else { continue };
                        let file = format!("{k:04}.{}", if colour { "png" } else { "pgm" });
                        let path = dir.join(&file);
                        match &r.rgb {
                            Some(rgb) => image::save_buffer(
                                &path,
                                rgb,
                                size.0,
                                size.1,
                                image::ExtendedColorType::Rgb8,
                            )
                            .unwrap(),
                            None => {
                                let mut pgm =
                                    format!("P5\n{} {}\n255\n", size.0, size.1).into_bytes();
                                pgm.extend_from_slice(r.grey.pixels());
                                std::fs::write(&path, pgm).unwrap();
                            }
                        }
                        let cup = r.truth.map(|(i, j, _)| (i, j));
                        csv.push_str(&format!(
                            "{file},{},{},{},{},{},{},{hm},{tilt},{roll},{},{},{}\n",
                            size.0,
                            size.1,
                            u8::from(cup.is_some()),
                            cup.map_or(String::new(), |c| format!("{:.4}", c.0)),
                            cup.map_or(String::new(), |c| format!("{:.4}", c.1)),
                            d.map_or(0.0, |d| d.round()),
                            light.name,
                            u8::from(shadow),
                            u8::from(colour)
                        ));
                        out.push(Truth {
                            file,
                            size,
                            cup,
                            d_mm: d.unwrap_or(0.0),
                        });
                    }
                }
            }
        }
    }
    std::fs::write(dir.join("truth.csv"), csv).unwrap();
    out
}

#[derive(Default)]
struct Tally {
    frames: usize,
    times: Vec<f64>,
    errors: Vec<f64>,
    /// The centroid error of each frame whose cup was found, by file.
    per_file: Vec<(String, f64)>,
    missed: usize,
    missed_to_6m: usize,
    false_cups: usize,
}

fn median(v: &mut [f64]) -> Option<f64> {
    v.sort_by(|a, b| a.total_cmp(b));
    v.get(v.len() / 2).copied()
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let dir = args
        .first()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/cup_frames"));
    let truth = write_set(&dir);
    let finder = CupFinder::any_mount();
    let mut tallies: std::collections::BTreeMap<(u32, u32), Tally> = Default::default();
    for t in &truth {
        let frame = GreyFrame::load(dir.join(&t.file)).unwrap();
        let s = tallies.entry(t.size).or_default();
        s.frames += 1;
        let mut times: Vec<f64> = (0..21)
            .map(|_| {
                let t0 = Instant::now();
                std::hint::black_box(finder.find(std::hint::black_box(&frame)));
                t0.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        s.times.push(median(&mut times).unwrap());
        let found = finder.find(&frame);
        match (t.cup, found) {
            (Some((ti, tj)), Some(c)) => {
                let e = (c.centroid_i - ti).hypot(c.centroid_j - tj);
                if e > 3.0 {
                    s.false_cups += 1;
                    s.missed += 1;
                    s.missed_to_6m += usize::from(t.d_mm <= 6000.0);
                } else {
                    s.errors.push(e);
                    s.per_file.push((t.file.clone(), e));
                }
            }
            (Some(_), None) => {
                s.missed += 1;
                s.missed_to_6m += usize::from(t.d_mm <= 6000.0);
            }
            (None, Some(_)) => s.false_cups += 1,
            (None, None) => {}
        }
    }
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../benches/opencv_cup.py");
    let cv = std::process::Command::new("python3")
        .arg(&script)
        .arg(&dir)
        .output();
    let cv: Option<serde_json::Value> = match cv {
        Ok(o) if o.status.success() => serde_json::from_slice(&o.stdout).ok(),
        Ok(o) => {
            eprintln!(
                "OpenCV reference did not run ({}): {}",
                o.status,
                String::from_utf8_lossy(&o.stdout).trim()
            );
            None
        }
        Err(e) => {
            eprintln!("python3: {e}");
            None
        }
    };
    let mut out = std::io::stdout().lock();
    writeln!(out, "frames in {}", dir.display()).unwrap();
    if let Some(v) = cv.as_ref().and_then(|v| v.get("opencv")) {
        writeln!(out, "OpenCV {v}").unwrap();
    }
    writeln!(
        out,
        "{:>9} {:>9} | {:>8} {:>7} {:>6} {:>6} {:>7} | {:>8} {:>7} {:>6} {:>6} {:>7} | {:>6}",
        "size",
        "frames",
        "ours µs",
        "found",
        "miss",
        "miss6",
        "false",
        "cv µs",
        "found",
        "miss",
        "miss6",
        "false",
        "speed×"
    )
    .unwrap();
    for (size, t) in tallies.iter_mut() {
        let key = format!("{}x{}", size.0, size.1);
        let ours = median(&mut t.times).unwrap_or(f64::NAN);
        let err = median(&mut t.errors).unwrap_or(f64::NAN);
        let c = cv.as_ref().and_then(|v| v["sizes"].get(&key));
        let g = |k: &str| c.and_then(|c| c[k].as_f64()).unwrap_or(f64::NAN);
        writeln!(
            out,
            "{:>9} {:>9} | {:>8.1} {:>7} {:>6} {:>6} {:>7} | {:>8.1} {:>7} {:>6} {:>6} {:>7} | {:>6.1}",
            key,
            t.frames,
            ours,
            format!("{}", t.errors.len()),
            t.missed,
            t.missed_to_6m,
            t.false_cups,
            g("median_us"),
            g("found"),
            g("missed"),
            g("missed_to_6m"),
            g("false"),
            g("median_us") / ours
        )
        .unwrap();
        writeln!(
            out,
            "{:>9} median centroid error: ours {:.3} px, OpenCV {:.3} px",
            "",
            err,
            g("median_error_px")
        )
        .unwrap();
        // Each finder's median over the same cups: those both found.
        let theirs = c.and_then(|c| c["per_file"].as_object());
        if let Some(theirs) = theirs {
            let (mut a, mut b): (Vec<f64>, Vec<f64>) = t
                .per_file
                .iter()
                .filter_map(|(f, e)| theirs.get(f).and_then(|v| v.as_f64()).map(|o| (*e, o)))
                .unzip();
            writeln!(
                out,
                "{:>9} on the {} cups both found: ours {:.3} px, OpenCV {:.3} px",
                "",
                a.len(),
                median(&mut a).unwrap_or(f64::NAN),
                median(&mut b).unwrap_or(f64::NAN)
            )
            .unwrap();
        }
    }
}
