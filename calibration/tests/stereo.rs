//! Triangulation beyond exact pairs: mismatched pairs are detectable, impossible ones are
//! refused, and the two methods agree on consistent pairs.
#![allow(clippy::unwrap_used)]

use calibration::synthetic::{observe, PaperRig};
use calibration::{calibrate, Method, StereoRig, TriangulationError, TriangulationMethod};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn rig() -> (PaperRig, StereoRig) {
    let truth = PaperRig::with_distortion(PaperRig::typical_distortion());
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let world = truth.points_in_view(&mut rng, 20, (1500.0, 7000.0), 10.0);
    let l = calibrate(&observe(&truth.left, &world, 0.0, &mut rng), Method::Lm).unwrap();
    let r = calibrate(&observe(&truth.right, &world, 0.0, &mut rng), Method::Lm).unwrap();
    let rig = StereoRig::new(l, r, time::OffsetDateTime::UNIX_EPOCH).unwrap();
    (truth, rig)
}

#[test]
fn a_mismatched_pair_shows_in_the_epipolar_error_and_residual() {
    let (truth, rig) = rig();
    let p = nalgebra::Point3::new(100.0, 3000.0, 0.0);
    let q = nalgebra::Point3::new(-300.0, 4500.0, 0.0);
    let pl = truth.left.observe(&p, 0.0).unwrap();
    let qr = truth.right.observe(&q, 0.0).unwrap();
    for method in [TriangulationMethod::Kak, TriangulationMethod::Lsq] {
        let good = rig
            .triangulate(pl, truth.right.observe(&p, 0.0).unwrap(), method)
            .unwrap();
        assert!(good.epipolar_px < 1e-6);
        match rig.triangulate(pl, qr, method) {
            Ok(t) => {
                assert!(t.epipolar_px > 20.0, "{method}: epipolar {}", t.epipolar_px);
                assert!(t.residual_px > 5.0, "{method}: residual {}", t.residual_px);
            }
            Err(e) => assert!(matches!(e, TriangulationError::BehindCamera { .. })),
        }
    }
}

#[test]
fn kak_ignores_jr_while_lsq_uses_it() {
    let (truth, rig) = rig();
    let p = nalgebra::Point3::new(250.0, 4000.0, 50.0);
    let pl = truth.left.observe(&p, 0.0).unwrap();
    let mut pr = truth.right.observe(&p, 0.0).unwrap();
    pr.1 += 3.0;
    let kak = rig.triangulate(pl, pr, TriangulationMethod::Kak).unwrap();
    let lsq = rig.triangulate(pl, pr, TriangulationMethod::Lsq).unwrap();
    // A vertical error in the right image barely moves Kak's point (it uses ir only) …
    assert!(
        (kak.point_mm - p).norm() < 1.0,
        "{}",
        (kak.point_mm - p).norm()
    );
    // … and both flag the pair: it is 3 px off its epipolar line.
    assert!((kak.epipolar_px - 3.0).abs() < 0.2, "{}", kak.epipolar_px);
    assert!((lsq.epipolar_px - 3.0).abs() < 0.2);
    assert!(lsq.residual_px > 0.5 && kak.residual_px > 1.0);
}

#[test]
fn points_behind_and_non_finite_pixels_are_refused() {
    let (truth, rig) = rig();
    let p = nalgebra::Point3::new(0.0, 3000.0, 0.0);
    let pl = truth.left.observe(&p, 0.0).unwrap();
    let pr = truth.right.observe(&p, 0.0).unwrap();
    // Swapping the images puts the disparity the wrong way round: the rays meet behind.
    let err = rig
        .triangulate(pr, pl, TriangulationMethod::Kak)
        .unwrap_err();
    assert!(
        matches!(err, TriangulationError::BehindCamera { .. }),
        "{err:?}"
    );
    for method in [TriangulationMethod::Kak, TriangulationMethod::Lsq] {
        let err = rig.triangulate((f64::NAN, 1.0), pr, method).unwrap_err();
        assert!(matches!(
            err,
            TriangulationError::Undistort {
                camera: calibration::Side::Left,
                ..
            }
        ));
        let err = rig
            .triangulate(pl, (1.0, f64::INFINITY), method)
            .unwrap_err();
        assert!(matches!(
            err,
            TriangulationError::Undistort {
                camera: calibration::Side::Right,
                ..
            }
        ));
    }
}

/// Issue 18: `triangulate` printed inf/NaN for a pixel of 1e300 and a point 4,300 km away for
/// zero disparity, both with exit 0. Such pairs are refused with the reason.
#[test]
fn absurd_pixels_and_zero_disparity_are_refused() {
    let (truth, rig) = rig();
    let p = nalgebra::Point3::new(0.0, 3000.0, 0.0);
    let pl = truth.left.observe(&p, 0.0).unwrap();
    let pr = truth.right.observe(&p, 0.0).unwrap();
    for method in [TriangulationMethod::Kak, TriangulationMethod::Lsq] {
        let err = rig.triangulate((1e300, pl.1), pr, method).unwrap_err();
        assert!(
            matches!(
                err,
                TriangulationError::PixelOutOfRange {
                    camera: calibration::Side::Left,
                    ..
                }
            ),
            "{method}: {err:?}"
        );
        let err = rig.triangulate(pl, (pr.0, -1e300), method).unwrap_err();
        assert!(matches!(err, TriangulationError::PixelOutOfRange { .. }));
    }
    // A point far down the left ray: its right pixel has (nearly) the left one's disparity
    // at infinity. 10 km is past the range; 50 m is inside it.
    let c = truth.left.model.c;
    let dir = (p.coords - c).normalize();
    for (d, ok) in [(1.0e7, false), (5.0e4, true)] {
        let q = nalgebra::Point3::from(c + dir * d);
        let ql = truth.left.observe(&q, 0.0).unwrap();
        let qr = truth.right.observe(&q, 0.0).unwrap();
        for method in [TriangulationMethod::Kak, TriangulationMethod::Lsq] {
            let t = rig.triangulate(ql, qr, method);
            if ok {
                assert!(t.is_ok(), "{method} at {d} mm: {t:?}");
            } else {
                assert!(
                    matches!(t, Err(TriangulationError::TooFar { .. })),
                    "{method} at {d} mm: {t:?}"
                );
            }
        }
    }
}
