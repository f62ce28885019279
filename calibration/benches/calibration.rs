//! Speed of calibration (each method, 20 points) and of triangulation (each method), on the
//! seed's hardware with lens distortion and 0.3 px noise.
//! Run: `cargo bench -p calibration --bench calibration`.

use calibration::synthetic::{observe, PaperRig};
use calibration::{calibrate, Method, StereoRig, TriangulationMethod};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let truth = PaperRig::with_distortion(PaperRig::typical_distortion());
    let world = truth.points_in_view(&mut rng, 20, (1500.0, 7000.0), 10.0);
    let left = observe(&truth.left, &world, 0.3, &mut rng);
    let right = observe(&truth.right, &world, 0.3, &mut rng);

    let mut group = c.benchmark_group("calibrate_20_points");
    for method in Method::ALL {
        group.bench_function(method.as_str(), |b| {
            b.iter(|| calibrate(black_box(&left), method))
        });
    }
    group.finish();

    let (Ok(l), Ok(r)) = (calibrate(&left, Method::Lm), calibrate(&right, Method::Lm)) else {
        panic!("benchmark scene failed to calibrate");
    };
    let Ok(rig) = StereoRig::new(l, r, time::OffsetDateTime::UNIX_EPOCH) else {
        panic!("benchmark rig invalid");
    };
    let target = truth.points_on_green(&mut rng, 1, (2000.0, 6000.0), (0.0, 100.0))[0];
    let (Some(pl), Some(pr)) = (
        truth.left.observe(&target, 0.0),
        truth.right.observe(&target, 0.0),
    ) else {
        panic!("benchmark point not visible");
    };
    let mut group = c.benchmark_group("triangulate_distorted_pair");
    for method in [TriangulationMethod::Kak, TriangulationMethod::Lsq] {
        group.bench_function(method.as_str(), |b| {
            b.iter(|| rig.triangulate(black_box(pl), black_box(pr), method))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
