//! The rest-point prediction of continuous capture against the simulator's truth, putt by
//! putt: where the prediction made 0.25 / 0.5 / 1 / 2 s after launch is off, along the ball's
//! line and across it, how often its 95 % region holds the true rest point, and how often its
//! holed / not-holed call is right (`holed ok`: the likelier outcome, chance ≥ 0.5, over all
//! putts; `decided`: how often the caddie's call is made then, the chance within 5 % of 0 or
//! 1, and `dec. ok` how often that call is right; `sure-wr`: sure and wrong, of all putts).
//! The 95 % region includes the measured cup's uncertainty (`CUP_COV=0`: the cup taken as
//! exact; `CUP_SIGHTINGS=8`: the cup measured as the mean of eight sightings, which draws the
//! simulator's noise in another order and so plays other putts; `D2=1` prints the misses'
//! Mahalanobis quantiles). Runs on the fast rig (the true ball projected into the cameras with
//! centroid noise), so hundreds of putts take seconds; the frames of each putt are tracked
//! again off line, so variants of the prediction are compared on the same putts.
//!
//! ```sh
//! cargo run --release -p host --example roll_prediction              # 300 putts on each green
//! PUTTS=50 TRACE=3 cargo run --release -p host --example roll_prediction   # and 3 traces
//! ```

use std::sync::atomic::AtomicBool;

use host::capture::{CaptureMode, Side};
use host::putt_log::PuttRecord;
use host::session::{Quiet, SessionConfig, Stereo};
use host::sim::{hole_seed, GreenPreset, SimConfig, SimHole};
use host::strategy::MM_PER_IN;
use host::tracking::filter::{
    predict, predict_monte_carlo, roll_out, stimp_deceleration_mm_s2, BallFilter, CupModel,
    Estimate, GreenAhead, Measurement, PredictConfig, RestPrediction, State,
};
use host::tracking::roll::{RollConfig, RollFrame, StereoPairer};

fn env(k: &str, d: f64) -> f64 {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

const AFTER_S: [f64; 4] = [0.25, 0.5, 1.0, 2.0];

/// Sightings of the still cup averaged before the putt (`CUP_SIGHTINGS`, default 1).
fn cup_sightings() -> u32 {
    env("CUP_SIGHTINGS", 1.0).clamp(1.0, 64.0) as u32
}

/// One prediction against the truth.
#[derive(Debug, Clone, Copy)]
struct Scored {
    after: f64,
    err: f64,
    along: f64,
    across: f64,
    /// Squared Mahalanobis distance of the truth under the predicted covariance.
    d2: f64,
    holed_right: bool,
    /// The prediction was sure (chance within 5 % of 0 or 1) and wrong.
    confident_wrong: bool,
    /// The prediction was sure: the caddie's call ("in" or a miss) is made, not "undecided".
    sure: bool,
}

/// What one putt gave: per variant, the scored predictions.
#[derive(Debug, Default)]
struct Row {
    scored: Vec<Vec<Scored>>,
    /// Seconds spent in each variant.
    cost_s: Vec<f64>,
    /// Missed putts' scored predictions only (the truth then is in the filter's own frame).
    missed: bool,
    /// The smoothed track's last point against the true rest (the tracking floor).
    floor_mm: Option<f64>,
    trace: Vec<String>,
}

struct Hole {
    frames: Vec<RollFrame>,
    stereo: calibration::StereoRig,
    cup: [f64; 3],
    start: [f64; 2],
    rest: [f64; 2],
    dropped: bool,
    distance_m: f64,
}

fn play(sim: &SimConfig, seed: u64) -> anyhow::Result<Option<Hole>> {
    let mut cfg = SessionConfig {
        tries: 1,
        capture: CaptureMode::Continuous,
        cup_sightings: cup_sightings(),
        ..SessionConfig::default()
    };
    host::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
    // Predictions are made off line here.
    cfg.roll.predict_every = 1_000_000;
    let mut h = SimHole::new(sim, seed)?;
    let mut records: Vec<PuttRecord> = Vec::new();
    h.play(&cfg, 1, &mut records, &mut Quiet, &AtomicBool::new(false))?;
    let Some(putt) = records.iter().find_map(|r| r.as_putt().cloned()) else {
        return Ok(None);
    };
    let w = h.world.lock();
    let Some(truth) = w.putt().cloned() else {
        return Ok(None);
    };
    let cup_true = w.cup_robot_mm().unwrap_or([0.0; 3]);
    if std::env::var("WRONG").is_ok() {
        eprintln!(
            "cup error {:.0} mm at {:.1} m",
            (putt.cup_mm.x_mm - cup_true[0]).hypot(putt.cup_mm.y_mm - cup_true[1]),
            putt.distance_mm * 1e-3
        );
    }
    let rest = if truth.dropped {
        [cup_true[0], cup_true[1]]
    } else {
        let Some(r) = truth.rest_mm.map(|p| w.world_to_robot(p)) else {
            return Ok(None);
        };
        [r[0], r[1]]
    };
    drop(w);
    let Some(series) = h.eyes.last_series.clone() else {
        return Ok(None);
    };
    let mut frames: Vec<RollFrame> = series
        .left
        .iter()
        .map(|s| (Side::Left, s))
        .chain(series.right.iter().map(|s| (Side::Right, s)))
        .map(|(side, s)| RollFrame {
            side,
            t_s: s.t_s,
            ball: s.ball,
        })
        .collect();
    frames.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(Some(Hole {
        frames,
        stereo: h.stereo,
        cup: [putt.cup_mm.x_mm, putt.cup_mm.y_mm, putt.cup_mm.z_mm],
        start: cfg.ball_address_mm,
        rest,
        dropped: truth.dropped,
        distance_m: putt.distance_mm * 1e-3,
    }))
}

/// The variants compared: name and prediction.
type Variant = (
    &'static str,
    Box<dyn Fn(&Estimate, &GreenAhead, &[Estimate], &CupModel) -> RestPrediction + Sync>,
);

fn det(x: &State, cup: &CupModel) -> RestPrediction {
    let r = roll_out(x, cup, 20.0, 0.01);
    RestPrediction {
        t_s: 0.0,
        p_holed: if r.is_none() { 1.0 } else { 0.0 },
        rest_mm: r.unwrap_or(cup.centre_mm),
        rest_cov: [[0.0; 2]; 2],
        miss_rest_mm: r,
    }
}

fn variants() -> Vec<Variant> {
    let ar0 = stimp_deceleration_mm_s2(env("STIMP", 10.0));
    vec![
        (
            "sigma points",
            Box::new(
                |e: &Estimate, a: &GreenAhead, _: &[Estimate], cup: &CupModel| {
                    predict(e, a, cup, &PredictConfig::default())
                },
            ),
        ),
        (
            "monte-carlo 64",
            Box::new(
                |e: &Estimate, _: &GreenAhead, _: &[Estimate], cup: &CupModel| {
                    predict_monte_carlo(e, cup, &PredictConfig::default(), 1)
                },
            ),
        ),
        (
            "mean",
            Box::new(|e: &Estimate, _: &GreenAhead, _: &[Estimate], cup: &CupModel| det(&e.x, cup)),
        ),
        (
            "no slope",
            Box::new(
                |e: &Estimate, _: &GreenAhead, _: &[Estimate], cup: &CupModel| {
                    let mut x = e.x;
                    x[8] = 0.0;
                    x[9] = 0.0;
                    x[10] = 0.0;
                    x[11] = 0.0;
                    det(&x, cup)
                },
            ),
        ),
        (
            "ar prior",
            Box::new(
                move |e: &Estimate, _: &GreenAhead, _: &[Estimate], cup: &CupModel| {
                    let mut x = e.x;
                    x[7] = ar0;
                    det(&x, cup)
                },
            ),
        ),
        (
            "ar prior,no sl",
            Box::new(
                move |e: &Estimate, _: &GreenAhead, _: &[Estimate], cup: &CupModel| {
                    let mut x = e.x;
                    x[7] = ar0;
                    x[8] = 0.0;
                    x[9] = 0.0;
                    x[10] = 0.0;
                    x[11] = 0.0;
                    det(&x, cup)
                },
            ),
        ),
        (
            "ar pri,mean sl",
            Box::new(
                move |e: &Estimate, _: &GreenAhead, h: &[Estimate], cup: &CupModel| {
                    let mut x = e.x;
                    let roll: Vec<&Estimate> = h.iter().filter(|e| !e.skidding()).collect();
                    let n = roll.len().max(1) as f64;
                    x[7] = ar0;
                    x[8] = roll.iter().map(|e| e.x[8]).sum::<f64>() / n;
                    x[9] = roll.iter().map(|e| e.x[9]).sum::<f64>() / n;
                    det(&x, cup)
                },
            ),
        ),
        (
            "mean sl",
            Box::new(
                move |e: &Estimate, _: &GreenAhead, h: &[Estimate], cup: &CupModel| {
                    let mut x = e.x;
                    let roll: Vec<&Estimate> = h.iter().filter(|e| !e.skidding()).collect();
                    let n = roll.len().max(1) as f64;
                    x[8] = roll.iter().map(|e| e.x[8]).sum::<f64>() / n;
                    x[9] = roll.iter().map(|e| e.x[9]).sum::<f64>() / n;
                    det(&x, cup)
                },
            ),
        ),
    ]
}

fn hole(sim: &SimConfig, seed: u64, roll: &RollConfig, trace: bool) -> anyhow::Result<Row> {
    let Some(h) = play(sim, seed)? else {
        return Ok(Row::default());
    };
    let measurements: Vec<Measurement> = {
        let mut pairer = StereoPairer::new(roll.max_pair_gap_s);
        h.frames
            .iter()
            .filter_map(|f| pairer.push(f))
            .filter_map(|p| {
                Measurement::from_stereo(
                    p.t_s,
                    [p.left.i_px, p.left.j_px],
                    [p.right.i_px, p.right.j_px],
                    roll.sigma_px,
                    |l, r| {
                        Stereo::triangulate(
                            &h.stereo,
                            host::tracking::Pixel {
                                i_px: l[0],
                                j_px: l[1],
                            },
                            host::tracking::Pixel {
                                i_px: r[0],
                                j_px: r[1],
                            },
                        )
                    },
                )
            })
            .collect()
    };
    let mut filter = BallFilter::new(roll.filter.clone(), Some(h.start));
    for m in &measurements {
        filter.update(m);
    }
    if trace {
        for e in filter.filtered().iter().step_by(6) {
            let v = e.velocity_mm_s();
            let sp = v[0].hypot(v[1]).max(1e-9);
            let (ux, uy) = (v[0] / sp, v[1] / sp);
            let g: [(usize, f64); 5] = [(7, 1.0), (8, -ux), (9, -uy), (10, -ux), (11, -uy)];
            let var_dec: f64 = g
                .iter()
                .flat_map(|&(i, a)| g.iter().map(move |&(j, b)| a * b * e.p[(i, j)]))
                .sum();
            println!(
                "t {:.2} v {:.0} u {:.0} M {:.0} ar {:.0} decel {:.0} σdec {:.1} σpos {:.1} {:.1}",
                e.t_s,
                sp,
                e.x[5],
                e.x[6],
                e.x[7],
                e.deceleration_mm_s2(),
                var_dec.sqrt(),
                e.p[(0, 0)].sqrt(),
                e.p[(1, 1)].sqrt()
            );
        }
        for m in measurements.iter().step_by(30) {
            println!(
                "meas t {:.2} σ {:.1} {:.1} {:.1}",
                m.t_s,
                m.cov[0][0].sqrt(),
                m.cov[1][1].sqrt(),
                m.cov[2][2].sqrt()
            );
        }
    }
    let smoothed = filter.smoothed();
    let Some(first) = smoothed.first() else {
        return Ok(Row::default());
    };
    let t0 = first.launch().t_s;
    // The measured cup's covariance, from the centroid noise of a mean of the sightings
    // through the triangulation (CUP_COV=0: the cup taken as exact).
    let cup_cov = if env("CUP_COV", 1.0) > 0.0 {
        host::tracking::uncertainty::point_covariance(
            &h.stereo,
            h.cup,
            host::tracking::uncertainty::CENTROID_SIGMA_PX / f64::from(cup_sightings()).sqrt(),
        )
        .map_or([[0.0; 2]; 2], |c| [[c[0][0], c[0][1]], [c[1][0], c[1][1]]])
    } else {
        [[0.0; 2]; 2]
    };
    let cup = CupModel {
        centre_mm: [h.cup[0], h.cup[1]],
        radius_mm: SessionConfig::default().cup_radius_mm,
        cov_mm2: cup_cov,
    };
    let mut row = Row {
        floor_mm: (!h.dropped).then(|| {
            let l = smoothed[smoothed.len() - 1].position_mm();
            (l[0] - h.rest[0]).hypot(l[1] - h.rest[1])
        }),
        ..Row::default()
    };
    // Again, stopping at each prediction time with the filter as it was then.
    let mut at: Vec<(f64, Estimate, GreenAhead, Vec<Estimate>)> = Vec::new();
    let mut filter = BallFilter::new(roll.filter.clone(), Some(h.start));
    let mut next = 0;
    for (i, m) in measurements.iter().enumerate() {
        filter.update(m);
        let later = measurements.get(i + 1).map_or(f64::INFINITY, |n| n.t_s);
        while next < AFTER_S.len() && later > t0 + AFTER_S[next] {
            if filter.accepted() > 3 && m.t_s <= t0 + AFTER_S[next] {
                if let Some(e) = filter.current() {
                    at.push((AFTER_S[next], *e, filter.ahead(), filter.filtered()));
                }
            }
            next += 1;
        }
    }
    let vs = variants();
    row.scored = vec![Vec::new(); vs.len()];
    row.cost_s = vec![0.0; vs.len()];
    row.missed = !h.dropped;
    for (after, e, ahead, hist) in &at {
        let (after, e) = (*after, e);
        for (vi, (name, f)) in vs.iter().enumerate() {
            let clock = std::time::Instant::now();
            let p = f(e, ahead, hist, &cup);
            row.cost_s[vi] += clock.elapsed().as_secs_f64();
            let d = [h.rest[0] - p.rest_mm[0], h.rest[1] - p.rest_mm[1]];
            let v = e.velocity_mm_s();
            let s = v[0].hypot(v[1]).max(1e-9);
            let (ux, uy) = (v[0] / s, v[1] / s);
            let [[a, b], [_, dd]] = p.rest_cov;
            let det = a * dd - b * b;
            let d2 = if det > 0.0 {
                (dd * d[0] * d[0] - 2.0 * b * d[0] * d[1] + a * d[1] * d[1]) / det
            } else {
                f64::INFINITY
            };
            let holed_right = (p.p_holed >= 0.5) == h.dropped;
            if std::env::var("WRONG").is_ok()
                && !holed_right
                && *name == "sigma points"
                && after >= 1.0
            {
                let c = [h.cup[0] - p.rest_mm[0], h.cup[1] - p.rest_mm[1]];
                eprintln!(
                    "wrong at {after}: dropped {} p {:.2} err {:.0} pred-rest to cup {:.0} true rest to meas cup {:.0} dist {:.1}",
                    h.dropped, p.p_holed, d[0].hypot(d[1]), c[0].hypot(c[1]),
                    (h.rest[0]-h.cup[0]).hypot(h.rest[1]-h.cup[1]), h.distance_m
                );
            }
            row.scored[vi].push(Scored {
                after,
                err: d[0].hypot(d[1]),
                along: d[0] * ux + d[1] * uy,
                across: -d[0] * uy + d[1] * ux,
                d2,
                holed_right,
                confident_wrong: !holed_right && (p.p_holed >= 0.95 || p.p_holed <= 0.05),
                sure: p.p_holed >= 0.95 || p.p_holed <= 0.05,
            });
            if trace && vi == 0 {
                let g: [(usize, f64); 5] = [(7, 1.0), (8, -ux), (9, -uy), (10, -ux), (11, -uy)];
                let var_dec: f64 = g
                    .iter()
                    .flat_map(|&(i, a)| g.iter().map(move |&(j, b)| a * b * e.p[(i, j)]))
                    .sum();
                let var_far: f64 = g[..3]
                    .iter()
                    .flat_map(|&(i, a)| g[..3].iter().map(move |&(j, b)| a * b * e.p[(i, j)]))
                    .sum();
                let var_v =
                    ux * ux * e.p[(3, 3)] + 2.0 * ux * uy * e.p[(3, 4)] + uy * uy * e.p[(4, 4)];
                row.trace.push(format!(
                    "    σ speed {:.1}  σ decel now {:.1}  σ decel far {:.1}  σ ar {:.1} σ tilt {:.1} σ und {:.1} u {:.1} M {:.0}",
                    var_v.sqrt(), var_dec.sqrt(), var_far.sqrt(), e.p[(7,7)].sqrt(), e.p[(8,8)].sqrt(), e.p[(10,10)].sqrt(), e.x[5], e.x[6]
                ));
                row.trace.push(format!(
                    "  {name:<14} {after:>4} s  speed {:>5.0}  ar {:>4.0}  pull ({:>+4.0},{:>+4.0})  err along {:>+5.0} across {:>+5.0}  r95 {:>4.0}  p_in {:.2}",
                    e.speed_mm_s(),
                    e.rolling_resistance_mm_s2(),
                    e.slope_grade()[0] * 7.0e3,
                    e.slope_grade()[1] * 7.0e3,
                    d[0] * ux + d[1] * uy,
                    -d[0] * uy + d[1] * ux,
                    p.radius95_mm(),
                    p.p_holed
                ));
            }
        }
    }
    if trace {
        row.trace.insert(
            0,
            format!(
                "putt {:.1} m, {}, floor {:?}",
                h.distance_m,
                if h.dropped { "holed" } else { "missed" },
                row.floor_mm.map(|f| f.round())
            ),
        );
    }
    Ok(row)
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

pub fn main() -> anyhow::Result<()> {
    let putts = env("PUTTS", 300.0) as usize;
    let traces = env("TRACE", 0.0) as usize;
    let (min_m, max_m) = (env("MIN_M", 2.0), env("MAX_M", 6.0));
    let master = env("SEED", 1.0) as u64;
    let greens: Vec<GreenPreset> = match std::env::var("GREEN").as_deref() {
        Ok("default") => vec![GreenPreset::Default],
        Ok("rough") => vec![GreenPreset::Rough],
        Ok("flat") => vec![GreenPreset::Flat],
        Ok("tour") => vec![GreenPreset::Tour],
        _ => vec![GreenPreset::Default, GreenPreset::Rough],
    };
    let names: Vec<&str> = variants().iter().map(|v| v.0).collect();
    for green in greens {
        let mut sim = SimConfig::new(green);
        let address = SessionConfig::default().ball_address_mm[1];
        sim.min_distance_in = (min_m * 1000.0 + address) / MM_PER_IN;
        sim.max_distance_in = (max_m * 1000.0 + address) / MM_PER_IN;
        let mut roll = RollConfig::default();
        host::sim::roll_priors(&sim.world.green, &mut roll.filter);
        roll.filter.tilt_sigma_mm_s2 = env("TILT", roll.filter.tilt_sigma_mm_s2);
        roll.filter.q_accel = env("Q_ACCEL", roll.filter.q_accel);
        roll.filter.undulation_sigma_mm_s2 = env("UND", roll.filter.undulation_sigma_mm_s2);
        roll.filter.undulation_length_mm = env("ELL", roll.filter.undulation_length_mm);
        roll.filter.q_resistance = env("Q_AR", roll.filter.q_resistance);
        let mut rows = Vec::new();
        for i in 0..putts {
            match hole(&sim, hole_seed(master, i), &roll, i < traces) {
                Ok(r) => rows.push(r),
                Err(e) => eprintln!("hole {i}: {e:#}"),
            }
        }
        println!(
            "\n== {} green, {} putts {min_m}-{max_m} m, fast rig ==",
            green.name(),
            rows.len()
        );
        for r in rows.iter().filter(|r| !r.trace.is_empty()) {
            for l in &r.trace {
                println!("{l}");
            }
        }
        cost_table(&rows, &names);
        let mut floor: Vec<f64> = rows.iter().filter_map(|r| r.floor_mm).collect();
        println!(
            "tracked rest vs true rest (floor): median {:.0} mm, p90 {:.0} mm",
            quantile(&mut floor, 0.5),
            quantile(&mut floor, 0.9)
        );
        println!(
            "{:<16} {:>5} {:>6} {:>7} {:>6} {:>9} {:>9} {:>8} {:>8} {:>8} {:>7} {:>8} {:>8}",
            "variant",
            "after",
            "putts",
            "median",
            "p90",
            "along md",
            "across md",
            "cover95",
            "c95 miss",
            "holed ok",
            "sure-wr",
            "decided",
            "dec. ok"
        );
        for (vi, name) in names.iter().enumerate() {
            for after in AFTER_S {
                let s: Vec<Scored> = rows
                    .iter()
                    .filter_map(|r| r.scored.get(vi))
                    .flat_map(|v| v.iter().filter(|s| s.after == after).copied())
                    .collect();
                let n = s.len().max(1) as f64;
                let mut e: Vec<f64> = s.iter().map(|s| s.err).collect();
                let mut al: Vec<f64> = s.iter().map(|s| s.along.abs()).collect();
                let mut ac: Vec<f64> = s.iter().map(|s| s.across.abs()).collect();
                // χ² with 2 degrees of freedom, 95 %: 5.99.
                let cover = s.iter().filter(|s| s.d2 <= 5.99).count() as f64 / n;
                let sm: Vec<Scored> = rows
                    .iter()
                    .filter(|r| r.missed)
                    .filter_map(|r| r.scored.get(vi))
                    .flat_map(|v| v.iter().filter(|s| s.after == after).copied())
                    .collect();
                let cover_miss =
                    sm.iter().filter(|s| s.d2 <= 5.99).count() as f64 / sm.len().max(1) as f64;
                let mut d2m: Vec<f64> = sm.iter().map(|s| s.d2).collect();
                if std::env::var("D2").is_ok() {
                    println!(
                        "  {name} {after}: misses' d² q50 {:.2} q90 {:.1} q95 {:.1} (χ²₂: 1.39, 4.61, 5.99)",
                        quantile(&mut d2m, 0.5),
                        quantile(&mut d2m, 0.9),
                        quantile(&mut d2m, 0.95)
                    );
                }
                let ok = s.iter().filter(|s| s.holed_right).count() as f64 / n;
                let sure_wrong = s.iter().filter(|s| s.confident_wrong).count() as f64 / n;
                let sure = s.iter().filter(|s| s.sure).count() as f64;
                let sure_ok = s.iter().filter(|s| s.sure && !s.confident_wrong).count() as f64;
                println!(
                    "{:<16} {:>5} {:>6} {:>7.0} {:>6.0} {:>9.0} {:>9.0} {:>7.1}% {:>7.1}% {:>7.1}% {:>6.1}% {:>7.1}% {:>7.1}%",
                    name,
                    after,
                    s.len(),
                    quantile(&mut e, 0.5),
                    quantile(&mut e, 0.9),
                    quantile(&mut al, 0.5),
                    quantile(&mut ac, 0.5),
                    100.0 * cover,
                    100.0 * cover_miss,
                    100.0 * ok,
                    100.0 * sure_wrong,
                    100.0 * sure / n,
                    100.0 * sure_ok / sure.max(1.0)
                );
            }
        }
    }
    Ok(())
}

fn cost_table(rows: &[Row], names: &[&str]) {
    let calls: usize = rows
        .iter()
        .map(|r| r.scored.first().map_or(0, Vec::len))
        .sum();
    let base: f64 = rows.iter().filter_map(|r| r.cost_s.get(1)).sum();
    println!("cost per prediction ({calls} predictions each, same putts, same run):");
    for (vi, name) in names.iter().enumerate() {
        let t: f64 = rows.iter().filter_map(|r| r.cost_s.get(vi)).sum();
        println!(
            "  {name:<16} {:>8.1} µs   {:.3} × monte-carlo 64",
            1e6 * t / calls.max(1) as f64,
            t / base.max(1e-12)
        );
    }
}
