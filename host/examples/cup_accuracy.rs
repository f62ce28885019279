//! The cup finder's accuracy and detection rate over the whole 1–9 m range, for the record:
//! synthetic greens with analytic ground truth (as in `tests/vision_cup.rs`, whose tests hold
//! the finder to 0.5 px from 1 to 6 m), 20 frames per distance and lighting.
//!
//! ```sh
//! cargo run --release -p host --example cup_accuracy
//! ```

use host::vision::synth::{Ellipse, Lighting, Scene};
use host::vision::{CameraGeometry, CupFinder, ExpectedCup};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LIGHTS: [(&str, Lighting); 3] = [
    ("morning", Lighting::MORNING),
    ("afternoon", Lighting::AFTERNOON),
    ("overcast", Lighting::OVERCAST),
];

/// The row whose green lies at ground distance `d_mm`, and the cup expected there.
fn row_at_distance(g: &CameraGeometry, d_mm: f64) -> Option<(f64, ExpectedCup)> {
    let mut lo = 0.0;
    let mut hi = 479.0;
    // Distance falls with the row index: bisect.
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        match g.expected_at_row(mid, 640, 480) {
            Some(e) if e.distance_mm > d_mm => lo = mid,
            Some(_) => hi = mid,
            None => lo = mid,
        }
    }
    let j = 0.5 * (lo + hi);
    Some((j, g.expected_at_row(j, 640, 480)?))
}

/// A scene with a cup at distance `d_mm`, a random sub-pixel centre and lateral position.
fn cup_scene(
    rng: &mut ChaCha8Rng,
    seed: u64,
    light: Lighting,
    d_mm: f64,
) -> Option<(Scene, Ellipse)> {
    let g = CameraGeometry::default();
    let (j, e) = row_at_distance(&g, d_mm)?;
    let margin = e.width_px + 10.0;
    let cup = Ellipse {
        ci: rng.gen_range(margin..640.0 - margin),
        cj: j + rng.gen_range(-0.5..0.5),
        a: 0.5 * e.width_px,
        b: 0.5 * e.height_px,
    };
    let mut s = Scene::green(seed, light);
    s.cup = Some(cup);
    Some((s, cup))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let finder = CupFinder::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    println!("distance_m lighting found/n median_px worst_px");
    for d_m in 1..=9 {
        for (name, light) in LIGHTS {
            let mut errs = Vec::new();
            let n = 20;
            for k in 0..n {
                let Some((scene, truth)) =
                    cup_scene(&mut rng, 1000 + k, light, d_m as f64 * 1000.0)
                else {
                    println!("  {d_m} m: no green row at that distance");
                    continue;
                };
                if let Some(cup) = finder.find(&scene.render()) {
                    let (di, dj) = (cup.centroid_i - truth.ci, cup.centroid_j - truth.cj);
                    if di.hypot(dj) > 0.6 {
                        println!("  {name} {d_m} m: di {di:.3} dj {dj:.3} {cup:?}");
                    }
                    errs.push(di.hypot(dj));
                }
            }
            let found = errs.len();
            let (m, w) = if found > 0 {
                let w = errs.iter().cloned().fold(0.0, f64::max);
                (median(&mut errs), w)
            } else {
                (f64::NAN, f64::NAN)
            };
            println!("{d_m} {name} {found}/{n} {m:.3} {w:.3}");
        }
    }
}
