//! How well the learned green model knows the simulator's true green as putts accumulate: a
//! one-green session with `--strategy learned`, and after 5, 20, 50 and 100 putts (and every
//! further 100):
//!
//! - the RMS error of the modelled slope (percent) against the true green's, at points along
//!   every line putted so far (ball to cup), beside the RMS of the true slope there;
//! - the next putts' predicted-versus-actual rest point: before learning each putt, the model
//!   rolls it on from its first rolling sample (half a second after the launch, past the skid),
//!   and the RMS distance from where it really stopped is reported over the putts since the
//!   last line (missed putts only: a holed ball's rest is the cup);
//! - first-try holes so far;
//! - over the holes since the last line, the model's slope error on each hole's line from
//!   ball to cup *before* it was putted (what its plan had to go on), along the line and
//!   across it, over the whole line and over its last metre.
//!
//! With `WINDOWS=1` it also prints, over the putts since the last line, how far the model's
//! windows (the tent-weighted second differences it is fitted to) stray from what the true
//! green gives along the same path: RMS in mm and as a multiple of the windows' own assumed
//! 1 σ, for the windows read from the triangulated points and from the smoothed path.
//!
//! GREEN is `default`, `rough`, `tour`, `flat` or `plane` (a 1 % plane falling at 30°, where
//! the answer is known exactly).
//!
//! ```sh
//! cargo run --release -p host --example learn_green -- [GREEN] [PUTTS] [SEED]   # rough 100 5
//! ```

use std::sync::atomic::AtomicBool;

use host::session::learned_planner::LearnedPlanner;
use host::session::{
    PlannedTry, Policy, PuttPlanner, PuttReport, PuttSituation, Quiet, SessionConfig,
};
use host::sim::{hole_seed, roll_priors, GreenPreset, SimConfig, SimHole};
use host::strategy::learned::{GreenModel, GreenPrior};
use host::strategy::planner::PlannerConfig;

/// The learned planner, and before each putt is learned, the model's prediction of its rest.
struct Measured<'m> {
    inner: LearnedPlanner<'m>,
    /// Squared rest errors (mm²) of the putts not yet reported.
    rest_sq: Vec<f64>,
    /// The true green, when the windows are compared with it, and the comparisons: per
    /// window, squared stray (mm²) and squared stray over the assumed variance, raw then
    /// smoothed.
    truth: Option<firmware_sim::world::green::Green>,
    strays: [Vec<[f64; 2]>; 2],
    /// JSON bytes of each roll's triangulated points and of the rest of its log record, and
    /// the points.
    bytes: Vec<[usize; 3]>,
}

impl PuttPlanner for Measured<'_> {
    fn plan(&mut self, s: &PuttSituation, cfg: &SessionConfig) -> Result<PlannedTry, String> {
        self.inner.plan(s, cfg)
    }

    fn learn(&mut self, s: &PuttSituation, planned: &PlannedTry, putt: &PuttReport) {
        if let Some(roll) = putt.roll.as_ref() {
            let raw = serde_json::to_string(&roll.raw).map_or(0, |t| t.len());
            let mut rest = roll.clone();
            rest.raw.clear();
            let rest = serde_json::to_string(&rest).map_or(0, |t| t.len());
            self.bytes.push([raw, rest, roll.raw.len()]);
        }
        if let (Some((pose, _)), Some(roll), Some(rest), false) = (
            self.inner.stroke_pose(),
            putt.roll.as_ref(),
            putt.outcome.rest_mm,
            putt.outcome.holed(),
        ) {
            if let Some(predicted) =
                self.inner
                    .model
                    .predict_rest_of(roll, pose, Some([putt.cup_mm[0], putt.cup_mm[1]]))
            {
                let actual = pose.to_green([rest[0], rest[1]]);
                self.rest_sq
                    .push((predicted[0] - actual[0]).powi(2) + (predicted[1] - actual[1]).powi(2));
            }
        }
        if let (Some((pose, _)), Some(roll), Some(g)) =
            (self.inner.stroke_pose(), putt.roll.as_ref(), &self.truth)
        {
            let cup = Some([putt.cup_mm[0], putt.cup_mm[1]]);
            let truth = |p: [f64; 2]| g.gradient(p[0], p[1]);
            let a = g.rolling_resistance_mm_s2();
            for (k, smoothed) in [false, true].into_iter().enumerate() {
                for w in self
                    .inner
                    .model
                    .window_residuals(roll, pose, cup, &truth, a, smoothed)
                {
                    let sq = 0.5 * (w[0] * w[0] + w[1] * w[1]);
                    self.strays[k].push([sq, sq / (w[2] * w[2]).max(1e-9)]);
                }
            }
        }
        self.inner.learn(s, planned, putt);
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("rough");
    let mut sim = SimConfig::new(match name {
        "default" => GreenPreset::Default,
        "tour" => GreenPreset::Tour,
        "flat" | "plane" => GreenPreset::Flat,
        "rough" => GreenPreset::Rough,
        other => anyhow::bail!("unknown green {other}: default, rough, tour, flat or plane"),
    });
    if name == "plane" {
        sim.world.green = firmware_sim::world::green::GreenConfig::plane(0.01, 30f64.to_radians());
    }
    let putts: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(100);
    let seed: u64 = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(5);
    let mut cfg = SessionConfig {
        session_id: "learn-green".into(),
        policy: Policy::Learned,
        ..SessionConfig::default()
    };
    roll_priors(&sim.world.green, &mut cfg.roll.filter);
    let green_seed = hole_seed(seed, 0);
    let mut model = GreenModel::with_prior(
        cfg.roll.filter.stimp_ft,
        GreenPrior::from_filter(&cfg.roll.filter),
    );
    let stop = AtomicBool::new(false);
    let mut points: Vec<[f64; 2]> = Vec::new();
    let mut marks = [5usize, 20, 50, 100]
        .into_iter()
        .chain((2..).map(|k| 100 * k))
        .peekable();
    let (mut made, mut first) = (0, 0);
    let mut rest_sq: Vec<f64> = Vec::new();
    let mut bytes: Vec<[usize; 3]> = Vec::new();
    let windows = std::env::var("WINDOWS").is_ok_and(|v| v == "1");
    let mut strays: [Vec<[f64; 2]>; 2] = [Vec::new(), Vec::new()];
    let mut ahead: Vec<[f64; 3]> = Vec::new();
    println!(
        "green {name}, seed {seed}: true Stimp {:.2} ft",
        sim.world.green.stimpmeter_ft
    );
    println!(
        "putts  holes  rms slope error (%)  rms true slope (%)  next-putt rest error (mm, n)  \
         learned Stimp (ft)  first-try holed"
    );
    let mut i = 0;
    while made < putts {
        let s = hole_seed(green_seed, i);
        let mut h = SimHole::on_green(&sim, green_seed, s)?;
        let pose = h.surveyed_pose(&sim, s);
        {
            let w = h.world.lock();
            let cup = w.cup_world_mm().unwrap_or([0.0; 3]);
            let p0 = w.robot().position_mm();
            // The model's error on this hole's line before it is played, along the line and
            // across it, over the whole line and over its last metre.
            let d = [cup[0] - p0[0], cup[1] - p0[1]];
            let len = d[0].hypot(d[1]).max(1.0);
            let u = [d[0] / len, d[1] / len];
            for k in 0..=20 {
                let t = k as f64 / 20.0;
                let p = [p0[0] + t * d[0], p0[1] + t * d[1]];
                points.push(p);
                let g = w.green().gradient(p[0], p[1]);
                let m = model.gradient(p);
                let e = [m[0] - g[0], m[1] - g[1]];
                let along = e[0] * u[0] + e[1] * u[1];
                let across = -e[0] * u[1] + e[1] * u[0];
                let near = (1.0 - t) * len < 1_000.0;
                ahead.push([along * along, across * across, f64::from(u8::from(near))]);
            }
        }
        let mut records = Vec::new();
        let mut p = Measured {
            inner: LearnedPlanner::new(
                &mut model,
                pose,
                PlannerConfig {
                    jobs: 2,
                    ..Default::default()
                },
            ),
            rest_sq: Vec::new(),
            truth: windows.then(|| h.world.lock().green().clone()),
            strays: [Vec::new(), Vec::new()],
            bytes: Vec::new(),
        };
        let report = h.play_planned(
            &cfg,
            i as u32 + 1,
            &mut records,
            &mut Quiet,
            &stop,
            Some(&mut p),
        )?;
        rest_sq.append(&mut p.rest_sq);
        bytes.append(&mut p.bytes);
        for (all, new) in strays.iter_mut().zip(p.strays.iter_mut()) {
            all.append(new);
        }
        i += 1;
        if report.holed_on == Some(1) {
            first += 1;
        }
        made += report.putts.len();
        while let Some(&n) = marks.peek() {
            if made < n {
                break;
            }
            marks.next();
            let w = h.world.lock();
            let g = w.green();
            let (mut se, mut st) = (0.0, 0.0);
            for p in &points {
                let t = g.gradient(p[0], p[1]);
                let m = model.gradient(*p);
                se += (t[0] - m[0]).powi(2) + (t[1] - m[1]).powi(2);
                st += t[0] * t[0] + t[1] * t[1];
            }
            let n_p = points.len() as f64;
            let rest = if rest_sq.is_empty() {
                "-".to_string()
            } else {
                format!(
                    "{:.0} ({})",
                    (rest_sq.iter().sum::<f64>() / rest_sq.len() as f64).sqrt(),
                    rest_sq.len()
                )
            };
            rest_sq.clear();
            let rms = |near: bool, k: usize| {
                let v: Vec<f64> = ahead
                    .iter()
                    .filter(|a| !near || a[2] > 0.5)
                    .map(|a| a[k])
                    .collect();
                100.0 * (v.iter().sum::<f64>() / v.len().max(1) as f64).sqrt()
            };
            println!(
                "       next lines before they are putted: slope error along / across % {:.3} / {:.3}, last metre {:.3} / {:.3}",
                rms(false, 0),
                rms(false, 1),
                rms(true, 0),
                rms(true, 1)
            );
            ahead.clear();
            println!(
                "{made:5}  {i:5}  {:19.3}  {:18.3}  {rest:>28}  {:18.2}  {first}/{i}",
                100.0 * (se / n_p).sqrt(),
                100.0 * (st / n_p).sqrt(),
                model.stimp_learned_ft(),
            );
            if windows {
                for (name, s) in ["raw points", "smoothed path"]
                    .iter()
                    .zip(strays.iter_mut())
                {
                    let n = s.len().max(1) as f64;
                    println!(
                        "       windows of the {name}: {} strays RMS {:.1} mm, {:.2} × their σ",
                        s.len(),
                        (s.iter().map(|v| v[0]).sum::<f64>() / n).sqrt(),
                        (s.iter().map(|v| v[1]).sum::<f64>() / n).sqrt(),
                    );
                    s.clear();
                }
            }
        }
    }
    let n = bytes.len().max(1);
    let sum = |k: usize| bytes.iter().map(|b| b[k]).sum::<usize>() / n;
    println!(
        "log: a roll's {} triangulated points take {} bytes of JSON beside the rest of its \
         roll's {} (mean of {} putts)",
        sum(2),
        sum(0),
        sum(1),
        bytes.len()
    );
    Ok(())
}
