//! Whole cup detection on 640×480 synthetic greens: `cargo bench -p host --bench vision`.
//!
//! Frames: a cup at 1–9 m (random column, sub-pixel centre) under morning, afternoon and
//! overcast light with shading, texture and noise; and bare greens, where the scan has to cover
//! every row before it can say "no cup". Reported per frame (throughput = frames).

#![allow(clippy::unwrap_used)]

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use host::capture::GreyFrame;
use host::vision::synth::{Ellipse, Lighting, Scene};
use host::vision::{CameraGeometry, CupFinder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cup_frames(n: usize) -> Vec<GreyFrame> {
    let g = CameraGeometry::default();
    let lights = [Lighting::MORNING, Lighting::AFTERNOON, Lighting::OVERCAST];
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    (0..n)
        .map(|k| {
            // A row whose green is 1–9 m away; the cup there has the size the geometry predicts.
            let e = loop {
                let j = rng.gen_range(30.0..470.0);
                if let Some(e) = g.expected_at_row(j, 640, 480) {
                    if (1000.0..=9000.0).contains(&e.distance_mm) {
                        break (j, e);
                    }
                }
            };
            let (j, e) = e;
            let m = e.width_px + 10.0;
            let mut s = Scene::green(k as u64, lights[k % 3]);
            s.cup = Some(Ellipse {
                ci: rng.gen_range(m..640.0 - m),
                cj: j,
                a: 0.5 * e.width_px,
                b: 0.5 * e.height_px,
            });
            s.render()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let finder = CupFinder::default();
    let with_cup = cup_frames(24);
    let found = with_cup.iter().filter(|f| finder.find(f).is_some()).count();
    eprintln!("cup found in {found} of {} frames", with_cup.len());
    let bare: Vec<GreyFrame> = (0..6)
        .map(|k| {
            let l = [Lighting::MORNING, Lighting::AFTERNOON, Lighting::OVERCAST][k % 3];
            Scene::green(900 + k as u64, l).render()
        })
        .collect();

    // The median over frames of each frame's median time: what `arnie detect bench` reports.
    let mut per_frame: Vec<f64> = with_cup
        .iter()
        .map(|f| {
            let mut t: Vec<f64> = (0..101)
                .map(|_| {
                    let t0 = std::time::Instant::now();
                    black_box(finder.find(black_box(f)));
                    t0.elapsed().as_secs_f64() * 1e6
                })
                .collect();
            t.sort_by(|a, b| a.total_cmp(b));
            t[50]
        })
        .collect();
    per_frame.sort_by(|a, b| a.total_cmp(b));
    eprintln!(
        "per-frame median of cup detection over {} frames: {:.1} µs (fastest frame {:.1}, slowest {:.1})",
        per_frame.len(),
        per_frame[per_frame.len() / 2],
        per_frame[0],
        per_frame[per_frame.len() - 1]
    );

    let mut g = c.benchmark_group("cup_detection_640x480");
    g.throughput(Throughput::Elements(with_cup.len() as u64));
    g.bench_function("cup_1_to_9_m", |b| {
        b.iter(|| {
            for f in &with_cup {
                black_box(finder.find(black_box(f)));
            }
        })
    });
    g.throughput(Throughput::Elements(bare.len() as u64));
    g.bench_function("bare_green", |b| {
        b.iter(|| {
            for f in &bare {
                black_box(finder.find(black_box(f)));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
