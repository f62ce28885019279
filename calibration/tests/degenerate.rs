//! Must show 3: every degenerate calibration input gets its own error, never a camera.
#![allow(clippy::unwrap_used)]

use calibration::synthetic::{observe, PaperRig};
use calibration::{calibrate, CalibrationError, Correspondence, Method};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn good_points(n: usize) -> Vec<Correspondence> {
    let rig = PaperRig::new();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let world = rig.points_in_view(&mut rng, n, (1500.0, 7000.0), 10.0);
    observe(&rig.left, &world, 0.0, &mut rng)
}

/// Points on the green's plane z = 0 (or any plane), seen by the left camera.
fn on_plane(n: usize, normal_tilt: f64) -> Vec<Correspondence> {
    let rig = PaperRig::new();
    let mut out = Vec::new();
    for k in 0..n {
        let x = -600.0 + 130.0 * (k % 10) as f64;
        let y = 2500.0 + 300.0 * (k / 10) as f64 + 37.0 * (k % 3) as f64;
        let z = normal_tilt * y;
        let p = nalgebra::Point3::new(x, y, z);
        let px = rig.left.model.project(&p).unwrap();
        out.push(Correspondence {
            world_mm: p,
            pixel: px,
        });
    }
    out
}

#[test]
fn fewer_than_six_points_is_refused_by_name() {
    for method in [Method::Dlt, Method::Lm] {
        let err = calibrate(&good_points(5), method).unwrap_err();
        assert_eq!(
            err,
            CalibrationError::TooFewPoints {
                got: 5,
                needed: 6,
                method
            }
        );
        assert!(err.to_string().contains("at least 6"), "{err}");
    }
    // The seed's I-step has 7 unknowns, one equation per point.
    let err = calibrate(&good_points(6), Method::Yc).unwrap_err();
    assert!(matches!(
        err,
        CalibrationError::TooFewPoints {
            got: 6,
            needed: 7,
            ..
        }
    ));
    assert!(matches!(
        calibrate(&[], Method::Lm),
        Err(CalibrationError::TooFewPoints { got: 0, .. })
    ));
}

#[test]
fn coplanar_points_are_refused() {
    for method in Method::ALL {
        // The green itself, and a tilted plane.
        for tilt in [0.0, 0.2] {
            let err = calibrate(&on_plane(30, tilt), method).unwrap_err();
            assert_eq!(err, CalibrationError::Coplanar, "{method} tilt {tilt}");
        }
    }
}

#[test]
fn collinear_points_are_refused() {
    let rig = PaperRig::new();
    let points: Vec<_> = (0..12)
        .map(|k| {
            let p =
                nalgebra::Point3::new(10.0 * k as f64, 2000.0 + 250.0 * k as f64, 5.0 * k as f64);
            Correspondence {
                world_mm: p,
                pixel: rig.left.model.project(&p).unwrap(),
            }
        })
        .collect();
    for method in Method::ALL {
        assert_eq!(
            calibrate(&points, method).unwrap_err(),
            CalibrationError::Collinear
        );
    }
}

#[test]
fn a_duplicated_point_is_refused_with_both_indices() {
    let mut points = good_points(12);
    points[9] = points[4];
    for method in Method::ALL {
        assert_eq!(
            calibrate(&points, method).unwrap_err(),
            CalibrationError::DuplicatePoint {
                first: 4,
                second: 9
            }
        );
    }
    // Same world point with a different pixel is still the same point measured twice.
    let mut points = good_points(12);
    points[7].world_mm = points[2].world_mm;
    assert!(matches!(
        calibrate(&points, Method::Lm),
        Err(CalibrationError::DuplicatePoint {
            first: 2,
            second: 7
        })
    ));
}

#[test]
fn non_finite_numbers_are_refused_with_their_index() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for field in 0..5 {
            let mut points = good_points(12);
            let p = &mut points[6];
            match field {
                0 => p.world_mm.x = bad,
                1 => p.world_mm.y = bad,
                2 => p.world_mm.z = bad,
                3 => p.pixel.0 = bad,
                _ => p.pixel.1 = bad,
            }
            for method in Method::ALL {
                assert_eq!(
                    calibrate(&points, method).unwrap_err(),
                    CalibrationError::NonFinite { index: 6 }
                );
            }
        }
    }
}

#[test]
fn pixels_that_do_not_belong_to_the_points_are_refused() {
    // Image mirrored left-right: no right-handed camera sees these points like this.
    let mut points = good_points(15);
    for p in &mut points {
        p.pixel.0 = 640.0 - p.pixel.0;
    }
    for method in Method::ALL {
        let err = calibrate(&points, method).unwrap_err();
        assert!(
            matches!(err, CalibrationError::PointsBehindCamera { .. }),
            "{method}: {err:?}"
        );
    }
}

#[test]
fn identical_pixels_for_every_point_are_refused() {
    let mut points = good_points(12);
    for p in &mut points {
        p.pixel = (320.0, 240.0);
    }
    for method in Method::ALL {
        let err = calibrate(&points, method).unwrap_err();
        assert!(
            matches!(
                err,
                CalibrationError::Singular { .. } | CalibrationError::Model(_)
            ),
            "{method}: {err:?}"
        );
    }
}

#[test]
fn errors_read_as_sentences() {
    let msgs = [
        CalibrationError::Coplanar.to_string(),
        CalibrationError::Collinear.to_string(),
        CalibrationError::DuplicatePoint {
            first: 1,
            second: 2,
        }
        .to_string(),
        CalibrationError::NonFinite { index: 3 }.to_string(),
    ];
    assert!(msgs[0].contains("coplanar"));
    assert!(msgs[1].contains("collinear"));
    assert!(msgs[2].contains("1") && msgs[2].contains("2"));
    assert!(msgs[3].contains("finite"));
}
