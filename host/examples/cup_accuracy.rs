//! The cup finder's accuracy and detection rate over the whole 1–9 m range, for the record:
//! synthetic greens with analytic ground truth (as in `tests/vision_cup.rs`, whose tests hold
//! the finder to 0.5 px from 1 to 6 m), 20 frames per distance and lighting.
//!
//! ```sh
//! cargo run --release -p host --example cup_accuracy
//! ```

use host::vision::synth::{Lighting, Scene};
use host::vision::{CameraGeometry, CupFinder};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let finder = CupFinder::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    println!("distance_m lighting found/n median_px worst_px");
    for d_m in 1..=9 {
        for (name, light) in Lighting::NAMED {
            let mut errs = Vec::new();
            let n = 20;
            for k in 0..n {
                let Some((scene, truth)) = Scene::with_cup_at_distance(
                    &mut rng,
                    &CameraGeometry::default(),
                    1000 + k,
                    light,
                    d_m as f64 * 1000.0,
                ) else {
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
