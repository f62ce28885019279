//! Must show 1: on exact pixels from the seed's hardware, every calibration method recovers
//! the focal centre within 0.01 mm and reprojects within 1e-6 px, and triangulation (both
//! methods) recovers points within 1e-6 mm.
#![allow(clippy::unwrap_used)]

use calibration::synthetic::{observe, PaperRig, TrueCamera};
use calibration::{calibrate, CalibratedCamera, Method, StereoRig, TriangulationMethod};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn calibrate_exact(truth: &TrueCamera, method: Method, seed: u64, n: usize) -> CalibratedCamera {
    let rig = PaperRig::new();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let world = rig.points_in_view(&mut rng, n, (1500.0, 7000.0), 10.0);
    let points = observe(truth, &world, 0.0, &mut rng);
    assert_eq!(points.len(), n);
    calibrate(&points, method).unwrap()
}

#[test]
fn every_method_recovers_the_focal_centre_and_reprojects_exactly() {
    let rig = PaperRig::new();
    for method in Method::ALL {
        for (side, truth) in [("left", &rig.left), ("right", &rig.right)] {
            let cam = calibrate_exact(truth, method, 11, 20);
            let dc = (cam.model.c - truth.model.c).norm();
            assert!(dc < 0.01, "{method} {side}: C off by {dc} mm");
            assert!(cam.rms_px < 1e-6, "{method} {side}: RMS {} px", cam.rms_px);
            // Reprojection of fresh points, not only the calibration ones.
            let mut rng = ChaCha8Rng::seed_from_u64(99);
            for p in rig.points_in_view(&mut rng, 50, (1000.0, 9000.0), 0.0) {
                let want = truth.model.project(&p).unwrap();
                let got = cam.project(&p).unwrap();
                let err = (want.0 - got.0).hypot(want.1 - got.1);
                assert!(
                    err < 1e-6,
                    "{method} {side}: held-out reprojection {err} px"
                );
            }
            let (k, _) = cam.model.intrinsics_extrinsics().unwrap();
            assert!(
                (k.fx_px - 12.5 / (8.8 / 640.0)).abs() < 1e-4,
                "{method}: fx {}",
                k.fx_px
            );
            assert!((k.cy_px - 240.0).abs() < 1e-4, "{method}: cy {}", k.cy_px);
        }
    }
}

#[test]
fn the_minimum_point_counts_suffice_on_exact_data() {
    let rig = PaperRig::new();
    for method in Method::ALL {
        let cam = calibrate_exact(&rig.left, method, 5, method.min_points());
        let dc = (cam.model.c - rig.left.model.c).norm();
        assert!(
            dc < 0.01,
            "{method} with {} points: C off by {dc} mm",
            method.min_points()
        );
    }
}

#[test]
fn triangulation_recovers_points_exactly() {
    let truth = PaperRig::new();
    for method in Method::ALL {
        let left = calibrate_exact(&truth.left, method, 21, 20);
        let right = calibrate_exact(&truth.right, method, 22, 20);
        let rig = StereoRig::new(left, right, time::OffsetDateTime::UNIX_EPOCH).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        for p in truth.points_on_green(&mut rng, 100, (2000.0, 6000.0), (0.0, 300.0)) {
            let pl = truth.left.observe(&p, 0.0).unwrap();
            let pr = truth.right.observe(&p, 0.0).unwrap();
            for tm in [TriangulationMethod::Kak, TriangulationMethod::Lsq] {
                let t = rig.triangulate(pl, pr, tm).unwrap();
                let err = (t.point_mm - p).norm();
                assert!(err < 1e-6, "{method}/{tm}: point off by {err} mm at {p}");
                assert!(
                    t.residual_px < 1e-6,
                    "{method}/{tm}: residual {}",
                    t.residual_px
                );
                assert!(
                    t.epipolar_px < 1e-6,
                    "{method}/{tm}: epipolar {}",
                    t.epipolar_px
                );
            }
        }
    }
}

#[test]
fn exact_distorted_data_is_recovered_by_lm() {
    let truth = PaperRig::with_distortion(PaperRig::typical_distortion());
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let world = truth.points_in_view(&mut rng, 20, (1500.0, 7000.0), 10.0);
    let left = calibrate(&observe(&truth.left, &world, 0.0, &mut rng), Method::Lm).unwrap();
    let right = calibrate(&observe(&truth.right, &world, 0.0, &mut rng), Method::Lm).unwrap();
    assert!(left.rms_px < 1e-6, "RMS {}", left.rms_px);
    assert!((left.model.c - truth.left.model.c).norm() < 0.01);
    let d = left.distortion;
    let want = PaperRig::typical_distortion();
    assert!(
        (d.k1 - want.k1).abs() < 1e-6 && (d.p1 - want.p1).abs() < 1e-7,
        "{d:?}"
    );
    let rig = StereoRig::new(left, right, time::OffsetDateTime::UNIX_EPOCH).unwrap();
    for p in truth.points_on_green(&mut rng, 50, (2000.0, 6000.0), (0.0, 100.0)) {
        let pl = truth.left.observe(&p, 0.0).unwrap();
        let pr = truth.right.observe(&p, 0.0).unwrap();
        let t = rig.triangulate(pl, pr, TriangulationMethod::Lsq).unwrap();
        assert!(
            (t.point_mm - p).norm() < 1e-6,
            "off by {}",
            (t.point_mm - p).norm()
        );
    }
}

#[test]
fn yc_handles_an_optic_axis_along_any_world_axis() {
    use calibration::synthetic::TrueCamera;
    use calibration::{Distortion, Intrinsics, KakCamera};
    use nalgebra::{Point3, Vector3};
    let k = Intrinsics::paper_hardware();
    let centre = Point3::new(100.0, -200.0, 900.0);
    let axes: [Vector3<f64>; 6] = [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::new(0.05, 0.02, -1.0),
        Vector3::new(0.03, -0.04, 1.0),
    ];
    for axis in axes {
        let up = if axis.z.abs() > 0.5 {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let model = KakCamera::look_at(&centre, &(centre + axis * 4000.0), &up, &k).unwrap();
        let truth = TrueCamera {
            model,
            distortion: Distortion::NONE,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut points = Vec::new();
        while points.len() < 20 {
            use rand::Rng;
            let i = rng.gen_range(10.0..630.0);
            let j = rng.gen_range(10.0..470.0);
            let d = model.ray_direction((i, j)).unwrap();
            let p = Point3::from(model.c + d * rng.gen_range(1500.0..7000.0));
            points.extend(observe(&truth, &[p], 0.0, &mut rng));
        }
        for method in Method::ALL {
            let cam = calibrate(&points, method).unwrap();
            let dc = (cam.model.c - model.c).norm();
            assert!(
                dc < 0.01,
                "{method} looking along {axis:?}: C off by {dc} mm"
            );
            assert!((cam.model.a - model.a).norm() < 1e-9);
        }
    }
}
