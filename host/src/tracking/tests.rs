//! Tracking against synthetic cameras with an exact pinhole model and a known ball motion.

use super::outcome::{analyse, HoleGeometry};
use super::*;
use nalgebra::{Matrix4x3, Vector3, Vector4};

/// A forward-looking pinhole camera of the seed's hardware, tilted down at the green.
struct TestCamera {
    c: Vector3<f64>,
    a: Vector3<f64>,
    h: Vector3<f64>,
    v: Vector3<f64>,
    f_px: f64,
}

impl TestCamera {
    fn new(x_mm: f64) -> Self {
        let tilt: f64 = 0.25;
        TestCamera {
            c: Vector3::new(x_mm, 0.0, 700.0),
            a: Vector3::new(0.0, tilt.cos(), -tilt.sin()),
            h: Vector3::new(1.0, 0.0, 0.0),
            v: Vector3::new(0.0, -tilt.sin(), -tilt.cos()),
            f_px: 12.5 / 8.8 * 640.0,
        }
    }

    fn project(&self, p: [f64; 3]) -> Pixel {
        let d = Vector3::from(p) - self.c;
        Pixel {
            i_px: 320.0 + self.f_px * d.dot(&self.h) / d.dot(&self.a),
            j_px: 240.0 + self.f_px * d.dot(&self.v) / d.dot(&self.a),
        }
    }
}

struct TestRig {
    left: TestCamera,
    right: TestCamera,
}

impl TestRig {
    fn new() -> Self {
        TestRig {
            left: TestCamera::new(-76.2),
            right: TestCamera::new(76.2),
        }
    }

    /// Linear least squares on the four projection equations.
    fn triangulate(&self, l: Pixel, r: Pixel) -> Result<[f64; 3], String> {
        let mut m = Matrix4x3::zeros();
        let mut b = Vector4::zeros();
        let rows = [
            (&self.left, l.i_px - 320.0, true),
            (&self.left, l.j_px - 240.0, false),
            (&self.right, r.i_px - 320.0, true),
            (&self.right, r.j_px - 240.0, false),
        ];
        for (k, (cam, px, is_i)) in rows.iter().enumerate() {
            let axis = if *is_i { cam.h } else { cam.v };
            let row = axis * cam.f_px - cam.a * *px;
            m.set_row(k, &row.transpose());
            b[k] = row.dot(&cam.c);
        }
        let x = m.svd(true, true).solve(&b, 1e-12)?;
        Ok([x[0], x[1], x[2]])
    }
}

const BALL_Z: f64 = 21.335;

/// A ball rolling from (63.5, 300) along `heading` (radians right of +Y), decelerating.
fn ball_at(t: f64, heading: f64, v0: f64) -> [f64; 3] {
    let a = 0.6; // m/s²
    let t_stop = v0 / a;
    let tt = t.clamp(0.0, t_stop);
    let s_mm = 1000.0 * (v0 * tt - 0.5 * a * tt * tt);
    [
        63.5 + s_mm * heading.sin(),
        300.0 + s_mm * heading.cos(),
        BALL_Z,
    ]
}

/// The seed's snap schedule: L R L R L R, wait 4 s, L R, one frame (lag) between snaps.
fn snap_times() -> [f64; 8] {
    let frame = 1.0 / 30.0;
    let mut t = [0.0; 8];
    for (k, slot) in t.iter_mut().enumerate().take(6) {
        *slot = k as f64 * frame;
    }
    t[6] = 5.0 * frame + 4.0;
    t[7] = 6.0 * frame + 4.0;
    t
}

fn snaps_for(rig: &TestRig, path: impl Fn(f64) -> Option<[f64; 3]>) -> SnapSeries {
    let mut s = SnapSeries::default();
    for (k, t) in snap_times().iter().enumerate() {
        let p = path(*t);
        if k % 2 == 0 {
            s.left.push(Sighting {
                t_s: *t,
                ball: p.map(|p| rig.left.project(p)),
            });
        } else {
            s.right.push(Sighting {
                t_s: *t,
                ball: p.map(|p| rig.right.project(p)),
            });
        }
    }
    s
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn test_rig_triangulates_exactly() {
    let rig = TestRig::new();
    let p = [120.0, 3500.0, 21.0];
    let q = rig
        .triangulate(rig.left.project(p), rig.right.project(p))
        .unwrap();
    // Depth from a 152 mm baseline at 3.5 m is ill-conditioned; 1e-4 mm is round-off.
    assert!(dist(p, q) < 1e-4, "{q:?}");
}

#[test]
fn spline_pairs_beat_naive_pairs_while_the_ball_rolls() {
    let rig = TestRig::new();
    let snaps = snaps_for(&rig, |t| Some(ball_at(t, 0.01, 2.0)));
    let track = track(
        &snaps,
        |l, r| rig.triangulate(l, r),
        &TrackingConfig::default(),
    )
    .unwrap();
    let naive = naive_pairs(&snaps, |l, r| rig.triangulate(l, r)).unwrap();
    let truth: Vec<[f64; 3]> = (0..4000)
        .map(|k| ball_at(k as f64 * 1e-3, 0.01, 2.0))
        .collect();
    // While moving (the three pairs before the wait) the naive pairs are off the true path
    // because the right snap came one frame later; spline pairs are synchronized.
    let moving_end = snap_times()[5];
    let spline_err: Vec<f64> = track
        .points
        .iter()
        .filter(|p| p.t_s <= moving_end)
        .map(|p| path_error_mm(p.p_mm, &truth))
        .collect();
    let naive_err: Vec<f64> = naive[..3]
        .iter()
        .map(|p| path_error_mm(p.p_mm, &truth))
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!(
        "moving-ball 3D error: spline pairs {:.2} mm, naive pairs {:.2} mm",
        mean(&spline_err),
        mean(&naive_err)
    );
    assert!(!spline_err.is_empty());
    assert!(
        mean(&spline_err) < 0.5 * mean(&naive_err),
        "spline {:.2} mm vs naive {:.2} mm",
        mean(&spline_err),
        mean(&naive_err)
    );
    // The at-rest pair needs no compensation and is exact.
    let rest = track.rest.unwrap();
    assert!(dist(rest.p_mm, ball_at(10.0, 0.01, 2.0)) < 1e-4);
}

#[test]
fn a_ball_rolling_right_of_the_cup_misses_right_and_long() {
    let rig = TestRig::new();
    let heading = 0.03;
    let snaps = snaps_for(&rig, |t| Some(ball_at(t, heading, 2.0)));
    let track = track(
        &snaps,
        |l, r| rig.triangulate(l, r),
        &TrackingConfig::default(),
    )
    .unwrap();
    let cup = [63.5, 2800.0, 0.0];
    let out = analyse(
        &track,
        &HoleGeometry {
            start_mm: [63.5, 300.0, 0.0],
            cup_mm: cup,
            capture_radius_mm: protocol::golf::CUP_RADIUS_MM,
            cup_cov_mm2: [[0.0; 2]; 2],
        },
    );
    assert_eq!(out.result, PuttResult::Missed);
    assert_eq!(out.side(), "right");
    assert_eq!(out.length(), Some("long"));
    // The rest point is exact (both after-wait snaps see a stopped ball): 3.333 m of travel.
    let stop = ball_at(10.0, heading, 2.0);
    assert!(dist(out.rest_mm.unwrap(), stop) < 1e-4);
    assert!((out.along_mm.unwrap() - (stop[1] - 2800.0)).abs() < 5.0);
    // The closest approach: the true path passes 2500·tan(0.03) ≈ 75 mm right of the cup.
    let true_lateral = 2500.0 * heading.tan();
    assert!(
        (out.lateral_mm - true_lateral).abs() < 25.0,
        "lateral {} vs {}",
        out.lateral_mm,
        true_lateral
    );
}

#[test]
fn a_ball_left_of_the_cup_and_short() {
    let rig = TestRig::new();
    let snaps = snaps_for(&rig, |t| Some(ball_at(t, -0.03, 1.6)));
    let track = track(
        &snaps,
        |l, r| rig.triangulate(l, r),
        &TrackingConfig::default(),
    )
    .unwrap();
    let out = analyse(
        &track,
        &HoleGeometry {
            start_mm: [63.5, 300.0, 0.0],
            cup_mm: [63.5, 2800.0, 0.0],
            capture_radius_mm: protocol::golf::CUP_RADIUS_MM,
            cup_cov_mm2: [[0.0; 2]; 2],
        },
    );
    assert_eq!(out.side(), "left");
    assert_eq!(out.length(), Some("short"));
    assert!(out.closest_distance_mm <= out.rest_distance_mm.unwrap() + 1e-9);
}

#[test]
fn a_ball_that_vanishes_at_the_cup_is_holed() {
    let rig = TestRig::new();
    let cup = [63.5, 2600.0, 0.0];
    let snaps = snaps_for(&rig, |t| {
        let p = ball_at(t, 0.0, 2.0);
        (p[1] < cup[1]).then_some(p)
    });
    let track = track(
        &snaps,
        |l, r| rig.triangulate(l, r),
        &TrackingConfig::default(),
    )
    .unwrap();
    assert!(track.vanished);
    let out = analyse(
        &track,
        &HoleGeometry {
            start_mm: [63.5, 300.0, 0.0],
            cup_mm: cup,
            capture_radius_mm: protocol::golf::CUP_RADIUS_MM,
            cup_cov_mm2: [[0.0; 2]; 2],
        },
    );
    assert!(out.holed());
}

#[test]
fn a_ball_that_vanishes_away_from_the_cup_is_lost_not_holed() {
    let rig = TestRig::new();
    let cup = [63.5, 2600.0, 0.0];
    let snaps = snaps_for(&rig, |t| {
        let p = ball_at(t, 0.2, 2.0);
        (t < 1.0).then_some(p)
    });
    let track = track(
        &snaps,
        |l, r| rig.triangulate(l, r),
        &TrackingConfig::default(),
    )
    .unwrap();
    let out = analyse(
        &track,
        &HoleGeometry {
            start_mm: [63.5, 300.0, 0.0],
            cup_mm: cup,
            capture_radius_mm: protocol::golf::CUP_RADIUS_MM,
            cup_cov_mm2: [[0.0; 2]; 2],
        },
    );
    assert_eq!(out.result, PuttResult::Lost);
    assert_eq!(out.side(), "right");
}

#[test]
fn too_few_sightings_is_an_error() {
    let rig = TestRig::new();
    let snaps = snaps_for(&rig, |t| (t < 0.04).then(|| ball_at(t, 0.0, 2.0)));
    let err = track(
        &snaps,
        |l, r| rig.triangulate(l, r),
        &TrackingConfig::default(),
    )
    .unwrap_err();
    assert_eq!(
        err,
        TrackingError::TooFewSightings {
            camera: "left",
            seen: 1
        }
    );
}

#[test]
fn a_failed_triangulation_is_reported() {
    let rig = TestRig::new();
    let snaps = snaps_for(&rig, |t| Some(ball_at(t, 0.0, 2.0)));
    let err = track(
        &snaps,
        |_, _| Err::<[f64; 3], _>("parallel rays"),
        &TrackingConfig::default(),
    )
    .unwrap_err();
    assert_eq!(err, TrackingError::Triangulation("parallel rays".into()));
}

#[test]
fn a_ball_seen_up_to_where_it_vanished_near_a_roughly_measured_cup_is_holed() {
    // Continuous capture sees the ball up to the hole: here it vanishes 75 mm past the
    // measured centre, the cup having been measured 60 mm short in range (σ 35 mm along y).
    let path: Vec<PathPoint> = (0..=40)
        .map(|k| PathPoint {
            t_s: 0.05 * k as f64,
            p_mm: [
                63.5,
                300.0 + 100.0 * k as f64 + 75.0 * (k == 40) as u8 as f64,
                BALL_Z,
            ],
        })
        .collect();
    let vanish = path[path.len() - 1].p_mm;
    let cup = [63.5, vanish[1] - 75.0, 0.0];
    let track = BallTrack::from_path(path, None, true).unwrap();
    let rough = HoleGeometry {
        start_mm: [63.5, 300.0, 0.0],
        cup_mm: cup,
        capture_radius_mm: protocol::golf::CUP_RADIUS_MM,
        cup_cov_mm2: [[4.0, 0.0], [0.0, 35.0 * 35.0]],
    };
    assert!(analyse(&track, &rough).holed());
    // Taken as exact, the cup is behind the ball's last heading: the ball is lost, not holed.
    let exact = HoleGeometry {
        cup_cov_mm2: [[0.0; 2]; 2],
        ..rough
    };
    assert_eq!(analyse(&track, &exact).result, PuttResult::Lost);
    // Vanishing 300 mm past it, three of the cup's σ do not reach: lost.
    let far = HoleGeometry {
        cup_mm: [63.5, vanish[1] - 300.0, 0.0],
        ..rough
    };
    assert_eq!(analyse(&track, &far).result, PuttResult::Lost);
}
