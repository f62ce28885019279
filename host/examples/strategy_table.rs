//! The strategies side by side: every strategy on the same holes of each green, per-hole
//! greens and one-green sessions, as `arnie sim` plays them (the fast rig, 120–220 in, three
//! tries, the ball returned to address after a miss).
//!
//! ```sh
//! JOBS=2 cargo run --release -p host --example strategy_table                # 300 holes, seed 5
//! HOLES=100 STRATEGIES=oracle ROWS=rough JOBS=2 cargo run --release -p host --example strategy_table
//! ```
//!
//! Rows: each of `STRATEGIES` (default `arnie,oracle`; `learned` is accepted) on the default
//! and rough greens with per-hole greens and `--one-green`, and on the tour green with
//! `--one-green`. `ROWS` keeps only the rows whose name contains one of its comma-separated
//! words (e.g. `ROWS=tour,rough/one`). Rows run in parallel on `JOBS` threads (default 1);
//! each row is played in order on one thread, so the table does not depend on `JOBS`.
//!
//! Hole `i` of a per-hole row is `arnie sim --seed SEED` hole `i`; a one-green row is the
//! first session of `arnie sim --one-green --seed SEED`. Per row:
//!
//! - **seen 1/2/3**: holed within one, two, three tries as the session judged it from its
//!   cameras (what `arnie sim` prints), and the mean tries to hole (a hole not holed in three
//!   counts four);
//! - **true 1/2/3**: the same from the world's truth — the first try whose ball really
//!   dropped. The two differ where the session misjudges a holed ball as a miss (it then
//!   putts again) or the reverse;
//! - **1st 21+**: the seen first-try rate over holes 21 onwards (one-green rows: after the
//!   learned strategy has had 20 holes to learn the green);
//! - **plan ms**: wall time of each planned putt's planning (median, p90), one thread per
//!   row; the seed's strategy has no planning step.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use host::putt_log::PuttRecord;
use host::session::learned_planner::LearnedPlanner;
use host::session::{
    PlannedTry, Policy, PuttPlanner, PuttReport, PuttSituation, SessionConfig, SessionObserver,
};
use host::sim::oracle::{LaunchTable, OraclePlanner};
use host::sim::projected::SharedWorld;
use host::sim::{hole_seed, rig_seed, roll_priors, GreenPreset, SimCameras, SimConfig, SimHole};
use host::strategy::learned::{GreenModel, GreenPrior};
use host::strategy::planner::PlannerConfig;

fn env(k: &str, d: f64) -> f64 {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

/// One row of the table.
#[derive(Debug, Clone, Copy)]
struct Row {
    policy: Policy,
    green: GreenPreset,
    one_green: bool,
}

impl Row {
    fn name(&self) -> String {
        format!(
            "{}/{}/{}",
            policy_name(self.policy),
            self.green.name(),
            if self.one_green {
                "one-green"
            } else {
                "per-hole"
            }
        )
    }
}

fn policy_name(p: Policy) -> &'static str {
    match p {
        Policy::Arnie => "arnie",
        Policy::NoFeedback => "no-feedback",
        Policy::Oracle => "oracle",
        Policy::Learned => "learned",
    }
}

fn parse_policy(s: &str) -> anyhow::Result<Policy> {
    match s.trim() {
        "arnie" => Ok(Policy::Arnie),
        "no-feedback" => Ok(Policy::NoFeedback),
        "oracle" => Ok(Policy::Oracle),
        "learned" => Ok(Policy::Learned),
        other => anyhow::bail!(
            "STRATEGIES: unknown strategy {other:?} (known: arnie, no-feedback, oracle, learned)"
        ),
    }
}

/// What one hole's tries did: per try, (seen holed, truly dropped); and each planning time.
#[derive(Debug, Default, Clone)]
struct HoleTally {
    tries: Vec<(bool, bool)>,
    plan_s: Vec<f64>,
}

/// Reads the world's truth after every putt the session reports.
struct Truth {
    world: SharedWorld,
    tries: Vec<(bool, bool)>,
}

impl SessionObserver for Truth {
    fn putt(&mut self, r: &PuttReport) {
        let dropped = self.world.lock().putt().is_some_and(|t| t.dropped);
        self.tries.push((r.outcome.holed(), dropped));
    }
}

/// Times a planner's planning.
struct Timed<'a> {
    inner: Box<dyn PuttPlanner + 'a>,
    plan_s: Vec<f64>,
}

impl PuttPlanner for Timed<'_> {
    fn plan(&mut self, s: &PuttSituation, cfg: &SessionConfig) -> Result<PlannedTry, String> {
        let t0 = Instant::now();
        let p = self.inner.plan(s, cfg);
        self.plan_s.push(t0.elapsed().as_secs_f64());
        p
    }

    fn learn(&mut self, s: &PuttSituation, p: &PlannedTry, putt: &PuttReport) {
        self.inner.learn(s, p, putt);
    }
}

/// What a row's strategy carries: the oracle's launch table, the learned strategy's model.
struct Planning {
    policy: Policy,
    launches: Option<Arc<LaunchTable>>,
    model: GreenModel,
    planner: PlannerConfig,
}

impl Planning {
    /// The planner of one hole, built as `arnie sim` builds it (none for the seed's
    /// strategies).
    fn for_hole<'a>(
        &'a mut self,
        h: &SimHole,
        sim: &SimConfig,
        seed: u64,
    ) -> Option<Box<dyn PuttPlanner + 'a>> {
        match self.policy {
            Policy::Oracle => self.launches.as_ref().map(|l| {
                Box::new(OraclePlanner {
                    world: h.world.clone(),
                    launches: l.clone(),
                    planner: self.planner,
                }) as Box<dyn PuttPlanner>
            }),
            Policy::Learned => Some(Box::new(LearnedPlanner::new(
                &mut self.model,
                h.surveyed_pose(sim, seed),
                self.planner,
            ))),
            Policy::Arnie | Policy::NoFeedback => None,
        }
    }
}

fn play_row(row: Row, holes: usize, seed: u64) -> anyhow::Result<Vec<HoleTally>> {
    let sim = SimConfig::new(row.green);
    let mut cfg = SessionConfig {
        session_id: row.name(),
        policy: row.policy,
        ..SessionConfig::default()
    };
    roll_priors(&sim.world.green, &mut cfg.roll.filter);
    let prior = GreenPrior::from_filter(&cfg.roll.filter);
    let launches = match row.policy {
        Policy::Oracle => Some(Arc::new(
            LaunchTable::for_session(&sim.world, &cfg)
                .map_err(|e| anyhow::anyhow!("measuring the simulated putter: {e}"))?,
        )),
        _ => None,
    };
    let mut planning = Planning {
        policy: row.policy,
        launches: launches.clone(),
        model: GreenModel::with_prior(cfg.roll.filter.stimp_ft, prior),
        planner: PlannerConfig::default(),
    };

    let stop = AtomicBool::new(false);
    let green_seed = hole_seed(seed, 0);
    // One robot, calibrated once, as `arnie sim` plays: per run for per-hole greens, per
    // session for one green.
    let cameras = if row.one_green {
        SimCameras::new(&sim, green_seed)?
    } else {
        SimCameras::new(&sim, rig_seed(seed))?
    };
    let mut out = Vec::with_capacity(holes);
    for i in 0..holes {
        let (mut h, hs) = if row.one_green {
            let hs = hole_seed(green_seed, i);
            (SimHole::on_green_of(&sim, &cameras, green_seed, hs)?, hs)
        } else {
            // Per-hole greens: what is learned of the green lasts one hole; what the learned
            // strategy learned of the robot goes on, as in `arnie sim`.
            planning.model = planning.model.for_new_green();
            let hs = hole_seed(seed, i);
            (SimHole::on_rig(&sim, &cameras, hs)?, hs)
        };
        let mut truth = Truth {
            world: h.world.clone(),
            tries: Vec::new(),
        };
        let mut records: Vec<PuttRecord> = Vec::new();
        let hole = u32::try_from(i + 1)?;
        let plan_s = match planning.for_hole(&h, &sim, hs) {
            Some(inner) => {
                let mut timed = Timed {
                    inner,
                    plan_s: Vec::new(),
                };
                h.play_planned(
                    &cfg,
                    hole,
                    &mut records,
                    &mut truth,
                    &stop,
                    Some(&mut timed),
                )?;
                timed.plan_s
            }
            None => {
                h.play(&cfg, hole, &mut records, &mut truth, &stop)?;
                Vec::new()
            }
        };
        out.push(HoleTally {
            tries: truth.tries,
            plan_s,
        });
    }
    Ok(out)
}

/// A row's holes and its wall time, seconds.
type RowResult = anyhow::Result<(Vec<HoleTally>, f64)>;

/// The try (1-based) on which `pick` first holds.
fn holed_on(t: &HoleTally, pick: impl Fn(&(bool, bool)) -> bool) -> Option<usize> {
    t.tries.iter().position(pick).map(|k| k + 1)
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

fn line(name: &str, tallies: &[HoleTally]) -> String {
    let n = tallies.len().max(1) as f64;
    let rates = |pick: &dyn Fn(&(bool, bool)) -> bool| {
        let on: Vec<Option<usize>> = tallies.iter().map(|t| holed_on(t, pick)).collect();
        let within =
            |k: usize| 100.0 * on.iter().filter(|h| h.is_some_and(|t| t <= k)).count() as f64 / n;
        let mean = on.iter().map(|h| h.unwrap_or(4) as f64).sum::<f64>() / n;
        (within(1), within(2), within(3), mean)
    };
    let seen = rates(&|t| t.0);
    let truth = rates(&|t| t.1);
    let late: Vec<&HoleTally> = tallies.iter().skip(20).collect();
    let late_first = if late.is_empty() {
        f64::NAN
    } else {
        100.0
            * late
                .iter()
                .filter(|t| t.tries.first().is_some_and(|x| x.0))
                .count() as f64
            / late.len() as f64
    };
    let mut plan: Vec<f64> = tallies
        .iter()
        .flat_map(|t| t.plan_s.iter().copied())
        .collect();
    plan.sort_by(f64::total_cmp);
    let ms = |q: f64| {
        if plan.is_empty() {
            "–".to_string()
        } else {
            format!("{:.0}", 1e3 * quantile(&plan, q))
        }
    };
    format!(
        "{:<26} {:>5} {:>5.1} {:>5.1} {:>5.1} {:>5.2}   {:>5.1} {:>5.1} {:>5.1} {:>5.2}   {:>7.1}   {:>6} {:>6}",
        name,
        tallies.len(),
        seen.0,
        seen.1,
        seen.2,
        seen.3,
        truth.0,
        truth.1,
        truth.2,
        truth.3,
        late_first,
        ms(0.5),
        ms(0.9),
    )
}

fn main() -> anyhow::Result<()> {
    let holes = env("HOLES", 300.0) as usize;
    let seed = env("SEED", 5.0) as u64;
    let jobs = env("JOBS", 1.0).max(1.0) as usize;
    let strategies: Vec<Policy> = std::env::var("STRATEGIES")
        .unwrap_or_else(|_| "arnie,oracle".into())
        .split(',')
        .map(parse_policy)
        .collect::<anyhow::Result<_>>()?;
    let filter: Vec<String> = std::env::var("ROWS")
        .map(|r| r.split(',').map(|s| s.trim().to_string()).collect())
        .unwrap_or_default();
    let mut rows = Vec::new();
    for &policy in &strategies {
        for green in [GreenPreset::Default, GreenPreset::Rough] {
            for one_green in [false, true] {
                rows.push(Row {
                    policy,
                    green,
                    one_green,
                });
            }
        }
        rows.push(Row {
            policy,
            green: GreenPreset::Tour,
            one_green: true,
        });
    }
    rows.retain(|r| filter.is_empty() || filter.iter().any(|f| r.name().contains(f.as_str())));
    let next = AtomicUsize::new(0);
    let done: Mutex<HashMap<usize, RowResult>> = Mutex::new(HashMap::new());
    std::thread::scope(|s| {
        for _ in 0..jobs.min(rows.len().max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&row) = rows.get(k) else { break };
                let t0 = Instant::now();
                let r = play_row(row, holes, seed).map(|t| (t, t0.elapsed().as_secs_f64()));
                eprintln!("{} done in {:.0} s", row.name(), t0.elapsed().as_secs_f64());
                done.lock().unwrap_or_else(|p| p.into_inner()).insert(k, r);
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_else(|p| p.into_inner());
    println!(
        "{holes} holes at 120–220 in, seed {seed}, three tries, fast rig; rows on {jobs} thread(s), planning on one"
    );
    println!(
        "{:<26} {:>5} {:>5} {:>5} {:>5} {:>5}   {:>5} {:>5} {:>5} {:>5}   {:>7}   {:>6} {:>6}",
        "strategy/green/layout",
        "holes",
        "seen1",
        "2",
        "3",
        "tries",
        "true1",
        "2",
        "3",
        "tries",
        "1st 21+",
        "ms p50",
        "p90"
    );
    for (k, row) in rows.iter().enumerate() {
        match done.remove(&k) {
            Some(Ok((t, _))) => println!("{}", line(&row.name(), &t)),
            Some(Err(e)) => println!("{:<26} failed: {e:#}", row.name()),
            None => println!("{:<26} not run", row.name()),
        }
    }
    Ok(())
}
