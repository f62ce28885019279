//! Cup finder accuracy on synthetic greens with analytic ground truth: an anti-aliased ellipse
//! of the size the default camera geometry predicts, on textured, shaded green with sensor
//! noise, under three lighting levels. The accuracy over the whole 1–9 m range, for the
//! record: `cargo run --release -p host --example cup_accuracy`.

#![allow(clippy::unwrap_used)]

use host::vision::synth::{row_at_distance, Ellipse, Lighting, Scene};
use host::vision::{CameraGeometry, CupFinder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// 1–6 m: the cup is at least 2 px tall. Every frame must yield the cup within 0.5 px, the
/// median error under 0.25 px, in each lighting.
#[test]
fn cup_centroid_within_a_quarter_pixel_from_one_to_six_metres() {
    let finder = CupFinder::default();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for (name, light) in Lighting::NAMED {
        let mut errs = Vec::new();
        for k in 0..12 {
            let d = 1000.0 + 5000.0 * k as f64 / 11.0;
            let (scene, truth) = Scene::with_cup_at_distance(
                &mut rng,
                &CameraGeometry::default(),
                100 + k,
                light,
                d,
            )
            .unwrap();
            let frame = scene.render();
            let found = finder.search(&frame);
            let cup = found
                .cup
                .clone()
                .unwrap_or_else(|| panic!("{name}: no cup at {d} mm: {found:?}"));
            let err = (cup.centroid_i - truth.ci).hypot(cup.centroid_j - truth.cj);
            assert!(
                err < 0.5,
                "{name} at {d:.0} mm: error {err:.3} px, {cup:?} vs {truth:?}"
            );
            errs.push(err);
        }
        let m = median(&mut errs);
        assert!(m < 0.25, "{name}: median error {m:.3} px");
    }
}

#[test]
fn no_cup_on_a_bare_green() {
    let finder = CupFinder::default();
    for (name, light) in Lighting::NAMED {
        for seed in 0..4 {
            let frame = Scene::green(500 + seed, light).render();
            let s = finder.search(&frame);
            assert!(s.cup.is_none(), "{name} seed {seed}: {:?}", s.cup);
        }
    }
}

/// Dark blobs smaller than a cup at their row (half its size or less, round or elongated),
/// placed nearer the robot than the cup, are passed over and the cup above them is found.
#[test]
fn small_dark_distractors_are_rejected() {
    let finder = CupFinder::default();
    let g = CameraGeometry::default();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (name, light) in Lighting::NAMED {
        for k in 0..4 {
            let (mut scene, truth) = Scene::with_cup_at_distance(
                &mut rng,
                &CameraGeometry::default(),
                700 + k,
                light,
                4500.0,
            )
            .unwrap();
            let mut without_cup = scene.clone();
            without_cup.cup = None;
            for _ in 0..6 {
                let d = rng.gen_range(1200.0..4000.0);
                let (j, e) = row_at_distance(&g, d, 640, 480).unwrap();
                let scale = rng.gen_range(0.25..0.5);
                let stretch = rng.gen_range(0.6..1.6);
                let blob = Ellipse {
                    ci: rng.gen_range(60.0..580.0),
                    cj: j,
                    a: 0.5 * e.width_px * scale * stretch,
                    b: 0.5 * e.height_px * scale / stretch,
                };
                scene.distractors.push(blob);
                without_cup.distractors.push(blob);
            }
            let s = finder.search(&scene.render());
            let cup = s
                .cup
                .clone()
                .unwrap_or_else(|| panic!("{name}: cup lost: {s:?}"));
            let err = (cup.centroid_i - truth.ci).hypot(cup.centroid_j - truth.cj);
            assert!(err < 0.5, "{name}: picked {cup:?}, cup at {truth:?}");
            assert!(
                !s.rejected.is_empty(),
                "the distractors were never looked at"
            );
            let s = finder.search(&without_cup.render());
            assert!(
                s.cup.is_none(),
                "{name}: distractor taken for the cup: {:?}",
                s.cup
            );
        }
    }
}
