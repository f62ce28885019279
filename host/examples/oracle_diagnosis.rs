//! Where the oracle loses putts: every try of a simulated session planned by the oracle, and
//! set against what the world then did — the launch speed and direction it planned and the
//! launch the strike produced, the ball's planned and true address, the heading reached after
//! the turn, the stroke's quantisation, and whether the true green's batch physics, given the
//! launch that really happened, predicts where the ball really went.
//!
//! ```sh
//! cargo run --release -p host --example oracle_diagnosis                  # rough, one green
//! GREEN=tour HOLES=50 cargo run --release -p host --example oracle_diagnosis
//! GREEN=default PER_HOLE=1 SEED=5 cargo run --release -p host --example oracle_diagnosis
//! ```
//!
//! `SEED` is the master seed as `arnie sim --seed` takes it; `PER_HOLE=1` plays a new green
//! each hole (as `arnie sim` without `--one-green`), otherwise one green for the whole session.
//! `VERBOSE=1` prints every try.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use host::putt_log::PuttRecord;
use host::session::Policy;
use host::session::{PlannedTry, PuttPlanner, PuttReport, PuttSituation, Quiet, SessionConfig};
use host::sim::oracle::{LaunchTable, OracleDecision, OraclePlanner, TrueGreen};
use host::sim::{hole_seed, roll_priors, GreenPreset, SimConfig, SimHole};
use host::strategy::planner::{Launch, PlannerConfig, PuttPhysics, Rolled};

fn env(k: &str, d: f64) -> f64 {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

/// One try: what was planned and what happened.
#[derive(Debug, Clone)]
struct Try {
    hole: u32,
    try_number: u32,
    decision: OracleDecision,
    /// Heading reached after the turn, minus the heading planned, radians.
    heading_err_rad: f64,
    /// True address minus planned, mm.
    address_err_mm: [f64; 2],
    launch_speed_mm_s: f64,
    launch_dir_rad: f64,
    face_rad: f64,
    rest_mm: Option<[f64; 2]>,
    dropped: bool,
    /// The session's verdict (from the cameras).
    seen_holed: bool,
    /// The true launch rolled by the batch physics from the true address.
    replay: Rolled,
    /// The planned launch at the stroke's speed (quantisation alone), no scatter.
    quantised: Rolled,
    /// The cup as the session measured it, minus the true cup, base frame of the try, mm.
    cup_err_mm: [f64; 2],
    /// The ball's last true path point: distance from the cup centre, mm, and its speed, mm/s.
    end_from_cup_mm: f64,
    end_speed_mm_s: f64,
}

struct Diagnose<'a> {
    inner: OraclePlanner,
    tries: &'a mut Vec<Try>,
    last: Option<(OracleDecision, [f64; 2])>,
}

impl PuttPlanner for Diagnose<'_> {
    fn plan(&mut self, s: &PuttSituation, cfg: &SessionConfig) -> Result<PlannedTry, String> {
        let d = self.inner.decide()?;
        let t = d.planned_try(cfg);
        let cup = self.inner.world.lock().cup_robot_mm().ok_or("no cup")?;
        self.last = Some((d, [s.cup_mm[0] - cup[0], s.cup_mm[1] - cup[1]]));
        Ok(t)
    }

    fn learn(&mut self, s: &PuttSituation, _p: &PlannedTry, putt: &PuttReport) {
        let Some((d, cup_err_mm)) = self.last.take() else {
            return;
        };
        let w = self.inner.world.lock();
        let Some(truth) = w.putt() else { return };
        let physics = TrueGreen {
            green: w.green_shared(),
            ball: w.config().ball,
            cup: w.config().cup,
        };
        let start = truth.path[0].pos_mm;
        let v = truth.launch_mm_s;
        let launch = Launch {
            speed_mm_s: v[0].hypot(v[1]),
            direction_rad: v[1].atan2(v[0]),
        };
        let mut replay = [Rolled::EMPTY];
        physics.roll_batch([start[0], start[1]], d.cup_mm, &[launch], &mut replay);
        let mut quantised = [Rolled::EMPTY];
        physics.roll_batch(
            d.ball_mm,
            d.cup_mm,
            &[Launch {
                speed_mm_s: d.stroke.2,
                ..d.plan.launch
            }],
            &mut quantised,
        );
        let heading_planned = d.pose.heading_rad + d.turn_rad;
        let n = truth.path.len();
        let end = truth.path[n - 1];
        let end_speed_mm_s = if n >= 2 {
            let b = truth.path[n - 2];
            let dt = (end.t_us - b.t_us).max(1) as f64 * 1e-6;
            (end.pos_mm[0] - b.pos_mm[0]).hypot(end.pos_mm[1] - b.pos_mm[1]) / dt
        } else {
            0.0
        };
        self.tries.push(Try {
            hole: s.hole,
            try_number: s.try_number,
            heading_err_rad: w.heading_rad() - heading_planned,
            address_err_mm: [start[0] - d.ball_mm[0], start[1] - d.ball_mm[1]],
            launch_speed_mm_s: launch.speed_mm_s,
            launch_dir_rad: launch.direction_rad,
            face_rad: truth.strike.face_angle_rad,
            rest_mm: truth.rest_mm.map(|r| [r[0], r[1]]),
            dropped: truth.dropped,
            seen_holed: putt.outcome.holed(),
            replay: replay[0],
            quantised: quantised[0],
            cup_err_mm,
            end_from_cup_mm: (end.pos_mm[0] - d.cup_mm[0]).hypot(end.pos_mm[1] - d.cup_mm[1]),
            end_speed_mm_s,
            decision: d,
        });
    }
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len().max(1) as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, v.sqrt())
}

fn main() -> anyhow::Result<()> {
    let green = match std::env::var("GREEN") {
        Ok(name) => GreenPreset::ALL
            .into_iter()
            .find(|g| g.name() == name)
            .ok_or_else(|| anyhow::anyhow!("GREEN={name}: not a green preset"))?,
        Err(_) => GreenPreset::Rough,
    };
    let holes = env("HOLES", 100.0) as usize;
    let seed = env("SEED", 5.0) as u64;
    let per_hole = env("PER_HOLE", 0.0) != 0.0;
    let verbose = env("VERBOSE", 0.0) != 0.0;
    let sim = SimConfig::new(green);
    let mut cfg = SessionConfig {
        policy: Policy::Oracle,
        ..SessionConfig::default()
    };
    roll_priors(&sim.world.green, &mut cfg.roll.filter);
    let launches =
        Arc::new(LaunchTable::for_session(&sim.world, &cfg).map_err(|e| anyhow::anyhow!(e))?);
    let planner = PlannerConfig {
        jobs: env("JOBS", 1.0) as usize,
        ..PlannerConfig::default()
    };
    let stop = AtomicBool::new(false);
    let mut records: Vec<PuttRecord> = Vec::new();
    let mut tries: Vec<Try> = Vec::new();
    let mut holed_on: Vec<Option<u32>> = Vec::new();
    let green_seed = hole_seed(seed, 0);
    for i in 0..holes {
        let mut h = if per_hole {
            SimHole::new(&sim, hole_seed(seed, i))?
        } else {
            SimHole::on_green(&sim, green_seed, hole_seed(green_seed, i))?
        };
        let mut d = Diagnose {
            inner: OraclePlanner {
                world: h.world.clone(),
                launches: launches.clone(),
                planner,
            },
            tries: &mut tries,
            last: None,
        };
        let r = h.play_planned(
            &cfg,
            i as u32 + 1,
            &mut records,
            &mut Quiet,
            &stop,
            Some(&mut d),
        )?;
        holed_on.push(r.holed_on);
    }
    let within = |k: u32| {
        holed_on
            .iter()
            .filter(|h| h.is_some_and(|t| t <= k))
            .count()
    };
    println!(
        "{} holes, {} green, seed {seed}, {}: holed within 1/2/3: {} / {} / {}",
        holes,
        green.name(),
        if per_hole {
            "per-hole greens"
        } else {
            "one green"
        },
        within(1),
        within(2),
        within(3)
    );
    if verbose {
        println!("hole try  plan v  strk v  true v   dv%   plan dir  true dir  ddir°  face°  head°  addr mm    P   world seen replay quant  cup err mm   end mm  end v");
        for t in &tries {
            let d = &t.decision;
            println!(
                "{:4} {:3} {:7.0} {:7.0} {:7.0} {:5.1} {:9.4} {:9.4} {:6.3} {:6.3} {:6.3} {:5.1},{:5.1} {:4.2} {:5} {:5} {:5} {:5} {:6.1},{:6.1} {:6.0} {:6.0}",
                t.hole,
                t.try_number,
                d.plan.launch.speed_mm_s,
                d.stroke.2,
                t.launch_speed_mm_s,
                (t.launch_speed_mm_s / d.plan.launch.speed_mm_s - 1.0) * 100.0,
                d.plan.launch.direction_rad,
                t.launch_dir_rad,
                (t.launch_dir_rad - d.plan.launch.direction_rad).to_degrees(),
                t.face_rad.to_degrees(),
                t.heading_err_rad.to_degrees(),
                t.address_err_mm[0],
                t.address_err_mm[1],
                d.plan.p_holed,
                t.dropped,
                t.seen_holed,
                t.replay.holed,
                t.quantised.holed,
                t.cup_err_mm[0],
                t.cup_err_mm[1],
                t.end_from_cup_mm,
                t.end_speed_mm_s,
            );
        }
    }
    let n = tries.len() as f64;
    let col = |f: &dyn Fn(&Try) -> f64| tries.iter().map(f).collect::<Vec<f64>>();
    let report = |name: &str, x: Vec<f64>| {
        let (m, s) = mean_sd(&x);
        println!("{name:<52} mean {m:9.4}  sd {s:9.4}");
    };
    println!("{} tries", tries.len());
    report(
        "stroke speed / planned speed − 1 (%)",
        col(&|t| (t.decision.stroke.2 / t.decision.plan.launch.speed_mm_s - 1.0) * 100.0),
    );
    report(
        "true launch speed / stroke speed − 1 (%)",
        col(&|t| (t.launch_speed_mm_s / t.decision.stroke.2 - 1.0) * 100.0),
    );
    report(
        "true direction − planned direction (deg)",
        col(&|t| (t.launch_dir_rad - t.decision.plan.launch.direction_rad).to_degrees()),
    );
    report("face angle drawn (deg)", col(&|t| t.face_rad.to_degrees()));
    report(
        "direction − planned − face (deg)",
        col(&|t| {
            (t.launch_dir_rad - t.decision.plan.launch.direction_rad - t.face_rad).to_degrees()
        }),
    );
    report(
        "heading reached − planned (deg)",
        col(&|t| t.heading_err_rad.to_degrees()),
    );
    report("address error x (mm)", col(&|t| t.address_err_mm[0]));
    report("address error y (mm)", col(&|t| t.address_err_mm[1]));
    report("measured cup − true cup, x (mm)", col(&|t| t.cup_err_mm[0]));
    report("measured cup − true cup, y (mm)", col(&|t| t.cup_err_mm[1]));
    let rest: Vec<f64> = tries
        .iter()
        .filter_map(|t| {
            t.rest_mm
                .filter(|_| !t.replay.holed)
                .map(|r| (r[0] - t.replay.rest_mm[0]).hypot(r[1] - t.replay.rest_mm[1]))
        })
        .collect();
    report("replayed rest − true rest (mm, both missed)", rest);
    let count = |f: &dyn Fn(&Try) -> bool| tries.iter().filter(|t| f(t)).count();
    println!(
        "world dropped {} · seen holed {} · disagree {}",
        count(&|t| t.dropped),
        count(&|t| t.seen_holed),
        count(&|t| t.dropped != t.seen_holed)
    );
    println!(
        "replay holed {} · replay disagrees with world {}",
        count(&|t| t.replay.holed),
        count(&|t| t.replay.holed != t.dropped)
    );
    println!(
        "planned nominal holed {} · quantised nominal holed {}",
        count(&|t| t.decision.plan.nominal.holed),
        count(&|t| t.quantised.holed)
    );
    let p: f64 = tries.iter().map(|t| t.decision.plan.p_holed).sum::<f64>() / n;
    println!(
        "mean planned P(holed) {:.3} · actual holed rate per try {:.3}",
        p,
        count(&|t| t.dropped) as f64 / n
    );
    Ok(())
}
