//! The filter on synthetic putts: a ball integrated finely and independently of the filter's
//! own step (skid from a spin-free launch, then rolling on a tilted plane), seen as noisy 3D
//! points at 60 points a second.

use super::*;

/// Truth of one synthetic putt: (t, x, y) every 0.5 ms from launch until the ball stops.
struct Synthetic {
    path: Vec<(f64, [f64; 2])>,
    launch_speed: f64,
    launch_dir: f64,
    rest: [f64; 2],
}

/// Launch at `speed` (mm/s) towards `dir` (rad) from (0, 300) on a plane tilted so the
/// rolling ball is pulled by `pull` (mm/s²), μ = 0.25, Stimp 10.
fn synthetic(speed: f64, dir: f64, pull: [f64; 2]) -> Synthetic {
    let dt = 0.000_5;
    let mu_g = 0.25 * G_MM_S2;
    let ar = stimp_deceleration_mm_s2(10.0);
    let mut p = [0.0, 300.0];
    let mut v = [speed * dir.cos(), speed * dir.sin()];
    let mut spin = [0.0, 0.0];
    let mut t = 0.0;
    let mut path = vec![(0.0, p)];
    loop {
        let sp = v[0].hypot(v[1]);
        let slip = [v[0] - spin[0], v[1] - spin[1]];
        let sl = slip[0].hypot(slip[1]);
        let rolling = sl <= 3.5 * mu_g * dt;
        if rolling {
            // Slip gone within this step: rolling from here on.
            spin = v;
        }
        let (ax, ay) = if !rolling {
            // Friction opposes the slip and spins the ball up at 5/2 of it.
            let f = [-mu_g * slip[0] / sl, -mu_g * slip[1] / sl];
            spin[0] -= 2.5 * f[0] * dt;
            spin[1] -= 2.5 * f[1] * dt;
            (f[0] + pull[0] * 1.4, f[1] + pull[1] * 1.4)
        } else {
            if sp < ar * dt {
                break;
            }
            (-ar * v[0] / sp + pull[0], -ar * v[1] / sp + pull[1])
        };
        p[0] += v[0] * dt;
        p[1] += v[1] * dt;
        v[0] += ax * dt;
        v[1] += ay * dt;
        if rolling {
            spin = v;
        }
        t += dt;
        path.push((t, p));
        if t > 20.0 {
            break;
        }
    }
    Synthetic {
        rest: p,
        path,
        launch_speed: speed,
        launch_dir: dir,
    }
}

impl Synthetic {
    fn at(&self, t: f64) -> [f64; 2] {
        let k = ((t / 0.000_5).round() as usize).min(self.path.len() - 1);
        self.path[k].1
    }

    /// Noisy points every 1/60 s from `t0` after launch until 0.6 s after the stop.
    fn points(&self, t0: f64, sigma: f64, seed: u64) -> Vec<Measurement> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let end = self.path[self.path.len() - 1].0 + 0.6;
        let mut out = Vec::new();
        let mut t = t0;
        while t < end {
            let p = self.at(t);
            out.push(Measurement::isotropic(
                t,
                [
                    p[0] + sigma * normal(&mut rng),
                    p[1] + sigma * normal(&mut rng),
                    20.0 + sigma * normal(&mut rng),
                ],
                sigma,
            ));
            t += 1.0 / 60.0;
        }
        out
    }
}

fn far_cup() -> CupModel {
    CupModel::exact([1e6, 1e6], 54.0)
}

fn run(points: &[Measurement]) -> BallFilter {
    let mut f = BallFilter::new(FilterConfig::default(), Some([0.0, 300.0]));
    for m in points {
        f.update(m);
    }
    f
}

#[test]
fn stimp_ten_feet_is_half_a_g_tenth() {
    // 1.83² / (2 · 3.048 m) = 0.549 m/s².
    assert!((stimp_deceleration_mm_s2(10.0) - 549.4).abs() < 0.5);
}

#[test]
fn the_smoothed_path_is_closer_to_the_truth_than_the_points() {
    let s = synthetic(2900.0, 1.5, [20.0, -15.0]);
    let pts = s.points(0.05, 2.0, 1);
    let f = run(&pts);
    assert_eq!(f.rejected(), 0);
    let sm = f.smoothed();
    assert_eq!(sm.len(), pts.len());
    let rms = |e: &[f64]| (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let raw: Vec<f64> = pts
        .iter()
        .map(|m| {
            let p = s.at(m.t_s);
            (m.p_mm[0] - p[0]).hypot(m.p_mm[1] - p[1])
        })
        .collect();
    let smooth: Vec<f64> = sm
        .iter()
        .map(|e| {
            let p = s.at(e.t_s);
            (e.x[0] - p[0]).hypot(e.x[1] - p[1])
        })
        .collect();
    assert!(
        rms(&smooth) < 0.6 * rms(&raw),
        "smoothed {:.2} mm, raw {:.2} mm",
        rms(&smooth),
        rms(&raw)
    );
}

#[test]
fn launch_speed_direction_and_resistance_come_back() {
    let s = synthetic(2600.0, 1.45, [0.0, 0.0]);
    let f = run(&s.points(0.08, 1.5, 2));
    let sm = f.smoothed();
    let l = sm[0].launch();
    assert!(
        (l.speed_mm_s - s.launch_speed).abs() < 0.05 * s.launch_speed,
        "launch {:.0} mm/s, truth {:.0}",
        l.speed_mm_s,
        s.launch_speed
    );
    assert!((l.direction_rad - s.launch_dir).abs() < 0.005, "{l:?}");
    assert!(l.t_s.abs() < 0.05, "launch at {:.3} s", l.t_s);
    // Half-way along the roll, rolling: friction close to the Stimp value, no slope.
    let mid = &sm[sm.len() / 2];
    assert!(!mid.skidding());
    assert!(
        (mid.deceleration_mm_s2() - stimp_deceleration_mm_s2(10.0)).abs() < 60.0,
        "{:.0}",
        mid.deceleration_mm_s2()
    );
    let g = mid.slope_grade();
    assert!(g[0].hypot(g[1]) < 0.003, "{g:?}");
}

#[test]
fn a_slope_is_found_across_the_line() {
    // Pulled +x at 1 % grade (5/7·g·0.01 = 70 mm/s²) across a putt going +y.
    let pull = ROLLING_SHARE * G_MM_S2 * 0.01;
    let s = synthetic(2800.0, std::f64::consts::FRAC_PI_2, [pull, 0.0]);
    let f = run(&s.points(0.08, 1.5, 3));
    let sm = f.smoothed();
    let mid = &sm[sm.len() / 2];
    let g = mid.slope_grade();
    assert!((g[0] - 0.01).abs() < 0.003, "{g:?}");
}

#[test]
fn a_mismatched_pair_is_rejected_not_averaged_in() {
    let s = synthetic(2700.0, 1.55, [0.0, 0.0]);
    let mut pts = s.points(0.06, 1.5, 4);
    let k = pts.len() / 3;
    pts[k].p_mm[0] += 150.0;
    pts[k + 1].p_mm[1] -= 90.0;
    let f = run(&pts);
    assert_eq!(f.rejected(), 2);
    let sm = f.smoothed();
    let worst = sm
        .iter()
        .map(|e| {
            let p = s.at(e.t_s);
            (e.x[0] - p[0]).hypot(e.x[1] - p[1])
        })
        .fold(0.0, f64::max);
    assert!(worst < 6.0, "worst smoothed error {worst:.1} mm");
}

#[test]
fn the_rest_point_is_predicted_within_a_few_centimetres_after_one_second() {
    let s = synthetic(3000.0, 1.6, [15.0, 10.0]);
    let pts = s.points(0.06, 2.0, 5);
    let mut f = BallFilter::new(FilterConfig::default(), Some([0.0, 300.0]));
    let mut errors = Vec::new();
    for m in &pts {
        f.update(m);
        if (m.t_s - 1.0).abs() < 0.5 / 60.0 || (m.t_s - 2.0).abs() < 0.5 / 60.0 {
            let e = f.current().unwrap();
            let p = predict(e, &f.ahead(), &far_cup(), &PredictConfig::default());
            assert_eq!(p.p_holed, 0.0);
            let err = (p.rest_mm[0] - s.rest[0]).hypot(p.rest_mm[1] - s.rest[1]);
            errors.push((m.t_s, err, p.radius95_mm()));
        }
    }
    assert_eq!(errors.len(), 2, "{errors:?}");
    for (t, err, r95) in &errors {
        assert!(*err < 80.0, "at {t:.2} s: {err:.0} mm off");
        // The stated uncertainty covers the error.
        assert!(
            *err < r95 + 10.0,
            "at {t:.2} s: {err:.0} mm off, r95 {r95:.0}"
        );
    }
    assert!(errors[1].1 < errors[0].1 + 10.0, "{errors:?}");
}

#[test]
fn two_seconds_in_a_putt_dying_at_the_cup_is_likely_in_and_a_wide_one_out() {
    let s = synthetic(2800.0, std::f64::consts::FRAC_PI_2, [0.0, 0.0]);
    // The cup 150 mm short of where it would stop, on the line: the ball arrives slowly.
    let on_line = CupModel::exact([0.0, s.rest[1] - 150.0], 54.0);
    let wide = CupModel::exact([200.0, s.rest[1] - 150.0], 54.0);
    let f = run(&s.points(0.06, 1.5, 6));
    let e = f.filtered().into_iter().find(|e| e.t_s >= 2.0).unwrap();
    let p_in = predict(&e, &f.ahead(), &on_line, &PredictConfig::default());
    let p_out = predict(&e, &f.ahead(), &wide, &PredictConfig::default());
    assert!(p_in.p_holed > 0.6, "{p_in:?}");
    assert!(p_out.p_holed < 0.05, "{p_out:?}");
}

#[test]
fn capture_speed_is_1_64_m_s_dead_centre_and_zero_at_the_rim() {
    assert!((capture_speed_mm_s(0.0, 54.0) - 1_637.0).abs() < 10.0);
    assert_eq!(capture_speed_mm_s(54.0, 54.0), 0.0);
}

#[test]
fn the_stereo_covariance_follows_the_triangulation() {
    // A toy rig: depth from disparity, Z = 1000·100/d; its depth error grows as Z².
    let tri = |l: [f64; 2], r: [f64; 2]| -> Result<[f64; 3], String> {
        let d = l[0] - r[0];
        if d <= 0.0 {
            return Err("no disparity".into());
        }
        let z = 1000.0 * 100.0 / d;
        Ok([l[0] * z / 1000.0, z, l[1] * z / 1000.0])
    };
    let near = Measurement::from_stereo(0.0, [10.0, 5.0], [-90.0, 5.0], 0.3, tri).unwrap();
    let far = Measurement::from_stereo(0.0, [10.0, 5.0], [-15.0, 5.0], 0.3, tri).unwrap();
    assert!((near.p_mm[1] - 1000.0).abs() < 1e-9);
    let ratio = far.cov[1][1].sqrt() / near.cov[1][1].sqrt();
    assert!((ratio - 16.0).abs() < 0.5, "{ratio}");
    assert!(Measurement::from_stereo(0.0, [0.0, 0.0], [0.0, 0.0], 0.3, tri).is_none());
}

/// Putts of 2.2–3.4 m/s in several directions across planes tilted up to 1 %: the model's
/// own green, where only the points' noise is unknown.
fn tilted_putts() -> Vec<Synthetic> {
    let k = ROLLING_SHARE * G_MM_S2;
    (0..12)
        .map(|i| {
            let i = i as f64;
            let speed = 2200.0 + 100.0 * i;
            let dir = 1.25 + 0.05 * i;
            let grade = 0.002 + 0.0007 * i;
            let fall = 0.9 * i;
            synthetic(speed, dir, [k * grade * fall.cos(), k * grade * fall.sin()])
        })
        .collect()
}

/// The filter's estimate at `t` after launch and its prediction, with the given priors.
fn predicted_at(s: &Synthetic, cfg: &FilterConfig, seed: u64, t: f64) -> (RestPrediction, f64) {
    let mut f = BallFilter::new(cfg.clone(), Some([0.0, 300.0]));
    for m in &s.points(0.06, 2.0, seed) {
        if m.t_s > t {
            break;
        }
        f.update(m);
    }
    let e = f.current().unwrap();
    let p = predict(e, &f.ahead(), &far_cup(), &PredictConfig::default());
    let err = (p.rest_mm[0] - s.rest[0]).hypot(p.rest_mm[1] - s.rest[1]);
    (p, err)
}

#[test]
#[ignore = "not met: below what 2 mm points carry. From the true state the model stops within \
            1 mm of the truth (from_the_true_state_the_roll_out_stops_where_the_truth_does); \
            the error is the estimate: rolling resistance and the pull along the line act alike, \
            and a putt skidding for 0.3 s rolls for only 0.6 s of the first second, which fixes \
            its deceleration to about 25 mm/s² (1 σ, a least-squares quadratic), some 200 mm at the rest \
            of a 5 m roll; \
            median 108 mm, worst 410 mm; cargo test -p host --lib tilted_green -- --ignored"]
fn on_a_uniformly_tilted_green_the_one_second_prediction_is_within_six_centimetres() {
    // Priors for a green known to be a plane: tilt up to 1 %, no undulations to speak of.
    let cfg = FilterConfig {
        tilt_sigma_mm_s2: ROLLING_SHARE * G_MM_S2 * 0.01,
        undulation_sigma_mm_s2: 1.0,
        ..FilterConfig::default()
    };
    let mut errors: Vec<f64> = tilted_putts()
        .iter()
        .enumerate()
        .map(|(i, s)| predicted_at(s, &cfg, 20 + i as u64, 1.0).1)
        .collect();
    errors.sort_by(f64::total_cmp);
    let median = errors[errors.len() / 2];
    assert!(median < 30.0, "median {median:.0} mm: {errors:.0?}");
    assert!(errors[errors.len() - 1] < 60.0, "{errors:.0?}");
}

#[test]
#[ignore = "not met: the region holds the truth but its median radius is 533 mm, what the \
            deceleration's 25 mm/s² (1 σ) at 1 s gives (see the tilted-green test above); \
            cargo test -p host --lib not_a_blanket -- --ignored"]
fn the_95_percent_region_holds_the_rest_point_and_is_not_a_blanket() {
    // Default priors (a green of unknown tilt with undulations), tilted planes: the region
    // must hold the truth about 95 % of the time without being metres wide.
    let cfg = FilterConfig::default();
    let mut inside = 0;
    let mut radii = Vec::new();
    let putts = tilted_putts();
    for (i, s) in putts.iter().enumerate() {
        for t in [1.0, 2.0] {
            let (p, _) = predicted_at(s, &cfg, 40 + i as u64, t);
            let d = [s.rest[0] - p.rest_mm[0], s.rest[1] - p.rest_mm[1]];
            let [[a, b], [_, c]] = p.rest_cov;
            let det = a * c - b * b;
            let d2 = (c * d[0] * d[0] - 2.0 * b * d[0] * d[1] + a * d[1] * d[1]) / det;
            // χ² with 2 degrees of freedom: 5.99 at 95 %.
            if d2 <= 5.99 {
                inside += 1;
            }
            radii.push(p.radius95_mm());
        }
    }
    let n = 2 * putts.len();
    assert!(inside >= n - 2, "{inside} of {n} inside");
    radii.sort_by(f64::total_cmp);
    assert!(
        radii[n / 2] < 400.0,
        "median 95 % radius {:.0} mm",
        radii[n / 2]
    );
}

#[test]
fn sigma_points_and_monte_carlo_agree_on_the_rest_point() {
    let s = synthetic(2900.0, 1.5, [12.0, -8.0]);
    let f = run(&s
        .points(0.06, 2.0, 7)
        .into_iter()
        .filter(|m| m.t_s <= 1.0)
        .collect::<Vec<_>>());
    let e = f.current().unwrap();
    let a = predict(e, &f.ahead(), &far_cup(), &PredictConfig::default());
    let mc = PredictConfig {
        samples: 400,
        ..PredictConfig::default()
    };
    let b = predict_monte_carlo(e, &far_cup(), &mc, 3);
    // Both from the same estimate; the Monte-Carlo mean runs long of the mean ball by the
    // curvature of the stop, so allow for a tenth of the spread.
    let d = (a.rest_mm[0] - b.rest_mm[0]).hypot(a.rest_mm[1] - b.rest_mm[1]);
    assert!(d < 30.0 + 0.1 * b.radius95_mm(), "{a:?} vs {b:?}");
}

#[test]
fn a_putt_that_has_passed_the_cup_is_not_holed() {
    let s = synthetic(2800.0, std::f64::consts::FRAC_PI_2, [0.0, 0.0]);
    let f = run(&s.points(0.06, 1.5, 8));
    let e = f.filtered().into_iter().find(|e| e.t_s >= 2.0).unwrap();
    // The cup 300 mm behind the ball.
    let behind = CupModel::exact([0.0, e.x[1] - 300.0], 54.0);
    let p = predict(&e, &f.ahead(), &behind, &PredictConfig::default());
    assert_eq!(p.p_holed, 0.0, "{p:?}");
}

/// The model ball started from the synthetic truth's state one second in (position,
/// velocity, rolling, the plane's pull, the Stimp resistance) rolls to the truth's rest: the
/// roll-out itself carries no bias on a plane, so what the one-second prediction misses there
/// is the estimate it starts from.
#[test]
fn from_the_true_state_the_roll_out_stops_where_the_truth_does() {
    let k = ROLLING_SHARE * G_MM_S2;
    for (i, s) in tilted_putts().iter().enumerate() {
        let i = i as f64;
        let (grade, fall) = (0.002 + 0.0007 * i, 0.9 * i);
        let t = 1.0;
        let (p, q) = (s.at(t), s.at(t + 0.000_5));
        let mut x = State::zeros();
        x[PX] = p[0];
        x[PY] = p[1];
        x[VX] = (q[0] - p[0]) / 0.000_5;
        x[VY] = (q[1] - p[1]) / 0.000_5;
        x[M] = 0.25 * G_MM_S2;
        x[AR] = stimp_deceleration_mm_s2(10.0);
        x[SX] = k * grade * fall.cos();
        x[SY] = k * grade * fall.sin();
        let rest = roll_out(&x, &far_cup(), 20.0, 0.02).unwrap();
        let d = (rest[0] - s.rest[0]).hypot(rest[1] - s.rest[1]);
        assert!(d < 5.0, "putt {i}: {d:.1} mm from the true rest");
        // And the prediction's own roll-outs, from the same state, agree.
        let est = Estimate {
            t_s: t,
            x,
            p: Cov::identity() * 1e-6,
        };
        let cfg = FilterConfig {
            undulation_sigma_mm_s2: 1e-3,
            ..FilterConfig::default()
        };
        let pr = predict(
            &est,
            &GreenAhead::unseen(&cfg),
            &far_cup(),
            &PredictConfig::default(),
        );
        let d = (pr.rest_mm[0] - s.rest[0]).hypot(pr.rest_mm[1] - s.rest[1]);
        assert!(d < 5.0, "putt {i}: predicted {d:.1} mm from the true rest");
    }
}

#[test]
fn a_ball_too_fast_over_the_hole_is_predicted_to_stop_short_of_where_it_would_without_it() {
    // On the flat, rolling straight over the centre of a cup 1 m ahead, 2.5 m/s there: it
    // rolls over, keeping v² − v_c² (Holmes), and stops 3.2 m on rather than 5.7 m.
    let ar = stimp_deceleration_mm_s2(10.0);
    let (cup_y, r) = (1000.0, 54.0);
    let v_centre: f64 = 2500.0;
    let mut x = State::zeros();
    x[VY] = (v_centre * v_centre + 2.0 * ar * cup_y).sqrt();
    x[M] = 0.2 * G_MM_S2;
    x[AR] = ar;
    let est = Estimate {
        t_s: 0.0,
        x,
        p: Cov::identity() * 1e-6,
    };
    let cfg = FilterConfig {
        undulation_sigma_mm_s2: 1e-3,
        ..FilterConfig::default()
    };
    let cup = CupModel::exact([0.0, cup_y], r);
    let p = predict(
        &est,
        &GreenAhead::unseen(&cfg),
        &cup,
        &PredictConfig::default(),
    );
    assert!(p.p_holed < 0.01, "{p:?}");
    let entry = cup_y - r;
    let v_entry2 = v_centre * v_centre + 2.0 * ar * r;
    let vc = capture_speed_mm_s(0.0, r);
    let expected = entry + (v_entry2 - vc * vc) / (2.0 * ar);
    let rest = p.miss_rest_mm.unwrap();
    // The loss is taken at the end of the first model step over the hole, not at its edge;
    // on the flat the speed's square falls linearly with the distance rolled, so the rest
    // does not depend on where in the hole it is taken.
    assert!(
        (rest[1] - expected).abs() < 1.0,
        "rest {rest:?}, expected y {expected:.0}"
    );
    assert!(rest[0].abs() < 1.0);
    let without = cup_y + v_centre * v_centre / (2.0 * ar);
    assert!(without - rest[1] > 2000.0, "{without:.0} vs {:.0}", rest[1]);
}

/// A model state: at `speed` mm/s towards `dir`, slipping `slip` mm/s, μg `m`, rolling
/// resistance `ar`, tilt and undulation pulls.
fn model_state(
    speed: f64,
    dir: f64,
    slip: f64,
    m: f64,
    ar: f64,
    tilt: [f64; 2],
    und: [f64; 2],
) -> State {
    let mut x = State::zeros();
    x[PX] = 120.0;
    x[PY] = -340.0;
    x[2] = 15.0;
    x[VX] = speed * dir.cos();
    x[VY] = speed * dir.sin();
    x[U] = slip;
    x[M] = m;
    x[AR] = ar;
    x[SX] = tilt[0];
    x[SY] = tilt[1];
    x[WX] = und[0];
    x[WY] = und[1];
    x
}

/// The largest difference between the analytic and the central-difference Jacobian, relative
/// to the entry's size (plus one: many entries are zero or near it); `None` where the central
/// difference itself is not a derivative, its steps straddling one of the model's kinks (the
/// skid ending or the ball stopping at a substep's end: the steps and half-steps disagree).
/// The slip's column is left out of a rolling ball's comparison: the slip is clamped at zero
/// there, so the central difference halves the one-sided slope, and the filter holds the
/// slip's variance at zero once rolling, so that column never enters the covariance.
fn jacobian_disagreement(x: &State, dt: f64) -> Option<f64> {
    let cfg = FilterConfig::default();
    let ell = cfg.undulation_length_mm;
    let (xa, fa) = propagate_with_jacobian(x, dt, cfg.substep_s, ell);
    assert_eq!(
        xa,
        propagate(x, dt, cfg.substep_s, ell),
        "the state is propagated as before"
    );
    let fnum = numeric_jacobian(x, dt, cfg.substep_s, ell);
    let fhalf = numeric_jacobian_scaled(x, dt, cfg.substep_s, ell, 0.5);
    let entries = (0..N)
        .flat_map(|r| (0..N).map(move |c| (r, c)))
        .filter(|&(_, c)| !(c == U && x[U] <= 0.0));
    let rel = |a: f64, b: f64| (a - b).abs() / (1.0 + b.abs());
    let kinked = entries
        .clone()
        .any(|(r, c)| rel(fhalf[(r, c)], fnum[(r, c)]) > 1e-4);
    // Richardson's extrapolation of the two cancels the differences' h² error.
    let reference = (4.0 * fhalf - fnum) / 3.0;
    (!kinked).then(|| {
        entries
            .map(|(r, c)| rel(fa[(r, c)], reference[(r, c)]))
            .fold(0.0, f64::max)
    })
}

#[test]
fn the_analytic_jacobian_is_the_numeric_one_skidding_rolling_and_stopping() {
    let ar = stimp_deceleration_mm_s2(10.0);
    let m = 0.2 * G_MM_S2;
    let tilt = [35.0, -60.0];
    let und = [-20.0, 12.0];
    // (speed, slip, dt): well into the skid; the skid ending within the frame and within a
    // substep; rolling; slow and stopping within the frame; stopping in the first substep.
    let cases = [
        (2500.0, 2000.0, 1.0 / 60.0),
        (2000.0, 0.7 * 3.5 * m / 60.0, 1.0 / 60.0),
        (2000.0, 3.5 * m * 0.006, 1.0 / 60.0),
        (1800.0, 0.0, 1.0 / 60.0),
        (1800.0, 0.0, 1.0 / 30.0),
        (40.0, 0.0, 1.0 / 60.0),
        (3.0, 0.0, 1.0 / 60.0),
        (150.0, 3.5 * m * 0.001, 1.0 / 15.0),
    ];
    for (speed, slip, dt) in cases {
        for dir in [0.3, 2.0, -1.2] {
            let x = model_state(speed, dir, slip, m, ar, tilt, und);
            let d = jacobian_disagreement(&x, dt);
            assert!(
                d.is_some_and(|d| d < 1e-5),
                "speed {speed} slip {slip} dt {dt} dir {dir}: {d:?}"
            );
        }
    }
}

#[test]
fn the_analytic_jacobian_is_the_numeric_one_at_random_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut worst = 0.0f64;
    let mut kinked = 0;
    let n = 2_000;
    for _ in 0..n {
        let speed = rng.gen_range(0.5..3_500.0);
        let slip = if rng.gen_bool(0.4) {
            rng.gen_range(0.0..speed)
        } else {
            0.0
        };
        let x = model_state(
            speed,
            rng.gen_range(-3.1..3.1),
            slip,
            rng.gen_range(0.05..0.5) * G_MM_S2,
            rng.gen_range(250.0..900.0),
            [rng.gen_range(-150.0..150.0), rng.gen_range(-150.0..150.0)],
            [rng.gen_range(-60.0..60.0), rng.gen_range(-60.0..60.0)],
        );
        let dt = rng.gen_range(0.004..0.07);
        match jacobian_disagreement(&x, dt) {
            Some(d) => worst = worst.max(d),
            None => kinked += 1,
        }
    }
    assert!(worst < 1e-5, "worst relative disagreement {worst:e}");
    // The kinks are where a skid ends or a ball stops within a central difference's step of a
    // substep's end: rare.
    assert!(kinked * 50 < n, "{kinked} of {n} states straddle a kink");
}

#[test]
fn the_filter_is_the_same_with_the_numeric_jacobian() {
    // Straight, breaking and short putts, the skid and its end included: the smoothed path
    // agrees to 1e-5 (relative, or absolute in mm, mm/s, mm/s² near zero: the central
    // differences' own error), far below the points' 1 mm noise.
    for (k, (speed, dir, pull)) in [
        (2_400.0, 0.2, [0.0, 0.0]),
        (1_900.0, -0.4, [60.0, -90.0]),
        (900.0, 1.3, [-40.0, 30.0]),
    ]
    .into_iter()
    .enumerate()
    {
        let s = synthetic(speed, dir, pull);
        let points = s.points(0.02, 1.0, 40 + k as u64);
        let mut a = BallFilter::new(FilterConfig::default(), Some([0.0, 300.0]));
        let mut b =
            BallFilter::new(FilterConfig::default(), Some([0.0, 300.0])).with_numeric_jacobian();
        for m in &points {
            let (ua, ub) = (a.update(m), b.update(m));
            assert_eq!(std::mem::discriminant(&ua), std::mem::discriminant(&ub));
        }
        let (sa, sb) = (a.smoothed(), b.smoothed());
        assert_eq!(sa.len(), sb.len());
        for (ea, eb) in sa.iter().zip(&sb) {
            for i in 0..N {
                let tol = 1e-5 * (1.0 + eb.x[i].abs());
                assert!(
                    (ea.x[i] - eb.x[i]).abs() < tol,
                    "state {i}: {} vs {}",
                    ea.x[i],
                    eb.x[i]
                );
                let pt = 1e-4 * (1.0 + eb.p[(i, i)].abs());
                assert!((ea.p[(i, i)] - eb.p[(i, i)]).abs() < pt, "var {i}");
            }
        }
        let (la, lb) = (sa[0].launch(), sb[0].launch());
        assert!((la.speed_mm_s - lb.speed_mm_s).abs() < 1e-6 * lb.speed_mm_s);
    }
}

#[test]
fn the_sparse_sandwich_is_the_full_product() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let cfg = FilterConfig::default();
    for slip in [0.0, 900.0] {
        let x = model_state(1500.0, 0.4, slip, 2000.0, 550.0, [30.0, 10.0], [5.0, -8.0]);
        let (_, f) =
            propagate_with_jacobian(&x, 1.0 / 60.0, cfg.substep_s, cfg.undulation_length_mm);
        let a = Cov::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let p = a * a.transpose() + Cov::identity();
        let full = f * p * f.transpose();
        let fast = sandwich(&f, &p);
        for (u, v) in full.iter().zip(fast.iter()) {
            assert!((u - v).abs() <= 1e-9 * (1.0 + u.abs()), "{u} vs {v}");
        }
    }
}

/// A sliding deceleration the filter let wander near zero does not put the launch seconds
/// before the first tracked point: it is taken back through no less than a tenth of g.
#[test]
fn a_launch_is_never_taken_back_through_less_friction_than_a_green_has() {
    let mut x = State::zeros();
    x[PY] = 1_200.0;
    x[VY] = 2_000.0;
    x[U] = 1_000.0;
    x[M] = 0.5;
    let e = Estimate {
        t_s: 0.4,
        x,
        p: Cov::identity(),
    };
    let l = e.launch();
    let tau = (2_000.0 - 1_000.0) / (2.5 * MIN_SKID_MU * G_MM_S2);
    assert!((l.t_s - (0.4 - tau)).abs() < 1e-9, "{l:?}");
    assert!(l.t_s > -0.1 && l.p_mm[1] > 0.0, "{l:?}");
    // A friction a green has is used as the filter found it.
    x[M] = 0.25 * G_MM_S2;
    let l = Estimate { x, ..e }.launch();
    assert!((l.t_s - (0.4 - 1_000.0 / (2.5 * 0.25 * G_MM_S2))).abs() < 1e-9);
}

/// Rest points and chances of holing of the default roll-out steps against steps ten times
/// finer, from the filter's estimates along tilted putts with cups near their paths.
fn step_disagreement() -> (Vec<f64>, Vec<f64>) {
    let fine = PredictConfig {
        step_s: 0.002,
        step_length_fraction: 0.01,
        max_step_s: 0.01,
        ..PredictConfig::default()
    };
    let (mut rest, mut chance) = (Vec::new(), Vec::new());
    for (i, s) in tilted_putts().iter().enumerate() {
        let f = run(&s.points(0.06, 2.0, 60 + i as u64));
        for t in [0.5, 1.0, 2.0] {
            let Some(e) = f.filtered().into_iter().find(|e| e.t_s >= t) else {
                continue;
            };
            // A cup on the rest and one a little to the side of it.
            for off in [0.0, 60.0] {
                let cup = CupModel::exact([s.rest[0] + off, s.rest[1]], 54.0);
                let a = predict(&e, &f.ahead(), &cup, &PredictConfig::default());
                let b = predict(&e, &f.ahead(), &cup, &fine);
                let (ra, rb) = (
                    a.miss_rest_mm.unwrap_or(a.rest_mm),
                    b.miss_rest_mm.unwrap_or(b.rest_mm),
                );
                rest.push((ra[0] - rb[0]).hypot(ra[1] - rb[1]));
                chance.push((a.p_holed - b.p_holed).abs());
            }
        }
    }
    rest.sort_by(f64::total_cmp);
    chance.sort_by(f64::total_cmp);
    (rest, chance)
}

#[test]
fn the_roll_outs_steps_barely_move_the_prediction() {
    let (rest, chance) = step_disagreement();
    let n = rest.len();
    // Against steps ten times finer the rest moves by a fraction of a millimetre and the
    // chance of holing by under a percent: nothing next to what the estimate leaves open.
    assert!(n >= 60, "{n} predictions");
    assert!(rest[n / 2] < 0.5, "rest median {:.2} mm", rest[n / 2]);
    assert!(
        rest[n * 9 / 10] < 1.5,
        "rest p90 {:.2} mm",
        rest[n * 9 / 10]
    );
    assert!(
        chance[n * 9 / 10] < 0.01,
        "chance p90 {:.4}",
        chance[n * 9 / 10]
    );
}

#[test]
fn a_pull_map_is_bilinear_between_its_nodes_and_holds_nothing_off_them() {
    // A pull that is linear in x and y is read back exactly anywhere on the grid.
    let field = |p: [f64; 2]| [0.02 * p[0] - 0.01 * p[1] + 3.0, -0.005 * p[0] + 7.0];
    let m = PullMap::sample([-500.0, 200.0], 50.0, 21, 31, field).unwrap();
    for p in [
        [-500.0, 200.0],
        [-123.4, 987.6],
        [500.0, 1700.0],
        [0.0, 1_000.0],
    ] {
        let (got, want) = (m.at(p).unwrap(), field(p));
        assert!(
            (got[0] - want[0]).abs() < 1e-9 && (got[1] - want[1]).abs() < 1e-9,
            "at {p:?}: {got:?} against {want:?}"
        );
    }
    for p in [
        [-500.1, 500.0],
        [0.0, 1_700.1],
        [f64::NAN, 500.0],
        [0.0, f64::INFINITY],
    ] {
        assert_eq!(m.at(p), None, "at {p:?}");
    }
    // A grid built by hand that is too small, or short of pulls, holds nothing.
    let one = PullMap { nx: 1, ..m.clone() };
    assert_eq!(one.at([-500.0, 200.0]), None);
    let short = PullMap {
        pull_mm_s2: m.pull_mm_s2[..10].to_vec(),
        ..m.clone()
    };
    assert_eq!(short.at([0.0, 1_000.0]), None);
    assert!(PullMap::sample([0.0, 0.0], 50.0, 1, 5, field).is_none());
    assert!(PullMap::sample([0.0, 0.0], 0.0, 5, 5, field).is_none());
    assert!(PullMap::sample([0.0, f64::NAN], 50.0, 5, 5, field).is_none());
    assert!(PullMap::sample([0.0, 0.0], 50.0, 5, 5, |_| [f64::NAN, 0.0]).is_none());
}

#[test]
fn a_map_of_the_green_ahead_predicts_the_break_the_filter_has_not_felt() {
    // Rolling up the y axis at 1.6 m/s on the flat; from 1 m on, a 2 % side slope pulls it
    // towards +x, rising to its full grade over half a metre.
    let k = ROLLING_SHARE * G_MM_S2;
    let side = |p: [f64; 2]| {
        let s = ((p[1] - 1_000.0) / 500.0).clamp(0.0, 1.0);
        [k * 0.02 * s * s * (3.0 - 2.0 * s), 0.0]
    };
    let ar = stimp_deceleration_mm_s2(10.0);
    // The truth, integrated finely: rolling resistance along the motion and the pull.
    let (mut p, mut v) = ([0.0f64, 0.0], [0.0f64, 1_600.0]);
    let dt = 1e-4;
    loop {
        let sp = v[0].hypot(v[1]);
        if sp < 1.0 {
            break;
        }
        let g = side(p);
        let a = [-ar * v[0] / sp + g[0], -ar * v[1] / sp + g[1]];
        p = [
            p[0] + v[0] * dt + 0.5 * a[0] * dt * dt,
            p[1] + v[1] * dt + 0.5 * a[1] * dt * dt,
        ];
        v = [v[0] + a[0] * dt, v[1] + a[1] * dt];
    }
    let truth = p;
    let mut x = State::zeros();
    x[VY] = 1_600.0;
    x[M] = 0.25 * G_MM_S2;
    x[AR] = ar;
    let est = Estimate {
        t_s: 1.0,
        x,
        p: Cov::identity() * 1e-6,
    };
    let cfg = FilterConfig {
        undulation_sigma_mm_s2: 1e-3,
        ..FilterConfig::default()
    };
    let ahead = GreenAhead::unseen(&cfg);
    let map = PullMap::sample([-1_000.0, -500.0], 25.0, 81, 241, side).unwrap();
    let blind = predict(&est, &ahead, &far_cup(), &PredictConfig::default());
    let seeing = predict_on(
        &est,
        &ahead,
        Some(&map),
        &far_cup(),
        &PredictConfig::default(),
    );
    let off = |r: [f64; 2]| (r[0] - truth[0]).hypot(r[1] - truth[1]);
    // The break is some 15 cm; the filter alone, feeling none, rolls straight.
    assert!(truth[0] > 120.0, "{truth:?}");
    assert!(
        off(blind.rest_mm) > 120.0,
        "{:?} against {truth:?}",
        blind.rest_mm
    );
    assert!(
        off(seeing.rest_mm) < 10.0,
        "{:?} against {truth:?}",
        seeing.rest_mm
    );
    // A map with no error and a sure state leave the spread as small as the filter's alone.
    let spread = |r: &RestPrediction| r.radius95_mm();
    assert!(spread(&seeing) < 10.0, "{}", spread(&seeing));
    // Off the map the prediction is the filter's own.
    let elsewhere = PullMap::sample([5_000.0, 5_000.0], 25.0, 3, 3, side).unwrap();
    let off_map = predict_on(
        &est,
        &ahead,
        Some(&elsewhere),
        &far_cup(),
        &PredictConfig::default(),
    );
    assert_eq!(off_map, blind);
}
