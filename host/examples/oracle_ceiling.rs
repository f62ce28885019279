//! How good can a first putt be? The oracle's plan for the first try of each hole of a
//! simulated session, made with several planner settings, each plan then scored by rolling it
//! on the true green under many fresh draws of every error the world really makes: the face
//! angle and contact of the strike, and the base's rotation error in the turn to the line
//! (which also moves the ball at address). The mean over the holes is the expected first-try
//! rate of that planner — without the ±4 points of binomial noise that 100 played holes carry.
//!
//! ```sh
//! cargo run --release -p host --example oracle_ceiling                 # rough, one green
//! GREEN=tour HOLES=100 DRAWS=2000 JOBS=2 cargo run --release -p host --example oracle_ceiling
//! CONFIGS=0,2 HOLES=40 cargo run --release -p host --example oracle_ceiling
//! HOST_GRID=25 CONFIGS=0 cargo run --release -p host --example oracle_ceiling   # host physics
//! ```
//!
//! `HOST_GRID=MM` plans on the host's own ball physics (the learned strategy's) over the true
//! slope sampled every MM millimetres instead of the simulator's: a perfect green model.
//!
//! Holes are those of `arnie sim --one-green --seed SEED` (`PER_HOLE=1`: of `arnie sim`), each
//! planned from the base's spot as placed (before the session's own aiming turn).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use firmware_sim::world::survey::gauss;
use host::session::SessionConfig;
use host::sim::oracle::{LaunchTable, OracleDecision, OraclePlanner, TrueGreen};
use host::sim::{hole_seed, GreenPreset, SimConfig, SimHole};
use host::strategy::planner::{Launch, PlannerConfig, PuttPhysics, Rolled};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn env(k: &str, d: f64) -> f64 {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

/// The planner settings compared.
fn configs() -> Vec<(&'static str, PlannerConfig)> {
    let d = PlannerConfig::default();
    vec![
        ("default", d),
        ("samples 128", PlannerConfig { samples: 128, ..d }),
        ("speeds 8", PlannerConfig { speeds: 8, ..d }),
        (
            "speeds 16, samples 128",
            PlannerConfig {
                speeds: 16,
                samples: 128,
                ..d
            },
        ),
        (
            "speeds 16, samples 128, neighbours 4 × 0.05°",
            PlannerConfig {
                speeds: 16,
                samples: 128,
                neighbours: 4,
                neighbour_step_rad: 0.05f64.to_radians(),
                ..d
            },
        ),
        (
            "dense: speeds 24 × 0.8–1.6, samples 256, neighbours 6 × 0.05°",
            PlannerConfig {
                speeds: 24,
                speed_range: [0.8, 1.6],
                samples: 256,
                neighbours: 6,
                neighbour_step_rad: 0.05f64.to_radians(),
                ..d
            },
        ),
    ]
}

/// The fraction of `draws` plays of `d` that hole, every error drawn fresh.
fn score(h: &SimHole, d: &OracleDecision, draws: usize, seed: u64) -> f64 {
    let w = h.world.lock();
    let physics = TrueGreen {
        green: w.green_shared(),
        ball: w.config().ball,
        cup: w.config().cup,
    };
    let (putter, robot) = (w.config().putter, w.config().robot);
    let (address, _) = w.robot().address_in_robot(&putter);
    drop(w);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut holed = 0usize;
    for _ in 0..draws {
        let turn = d.turn_rad * (1.0 + gauss(&mut rng, robot.rotation_scale_sigma))
            + gauss(&mut rng, robot.rotation_settle_sigma_rad);
        let pose = d.pose.turned(turn);
        let ball = pose.to_green(address);
        let launch = Launch {
            speed_mm_s: d.stroke.2 * (1.0 + gauss(&mut rng, putter.contact_sigma)).max(0.0),
            direction_rad: pose.heading_rad
                + std::f64::consts::FRAC_PI_2
                + gauss(&mut rng, putter.face_sigma_rad),
        };
        let mut o = [Rolled::EMPTY];
        physics.roll_batch(ball, d.cup_mm, &[launch], &mut o);
        holed += usize::from(o[0].holed);
    }
    holed as f64 / draws as f64
}

/// The oracle's decision made on the host's physics: the true slope sampled every
/// `spacing_mm` over the green, the true rolling resistance and cup.
fn on_host_physics(
    h: &SimHole,
    o: &OraclePlanner,
    spacing_mm: f64,
) -> Result<OracleDecision, String> {
    use host::strategy::green_model::{ModelPhysics, SlopeGrid};
    let w = h.world.lock();
    let g = w.green();
    let [x0, x1, y0, y1] = w.config().green.extent_mm;
    let nx = ((x1 - x0) / spacing_mm) as usize + 1;
    let ny = ((y1 - y0) / spacing_mm) as usize + 1;
    let mut gradient = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            gradient.push(g.gradient(x0 + i as f64 * spacing_mm, y0 + j as f64 * spacing_mm));
        }
    }
    let a = g.rolling_resistance_mm_s2();
    let physics = ModelPhysics {
        slope: SlopeGrid {
            origin_mm: [x0, y0],
            spacing_mm,
            nx,
            ny,
            gradient,
            outside: [0.0; 2],
        },
        rolling_mm_s2: a,
        cup_radius_mm: w.config().cup.radius_mm,
    };
    drop(w);
    // SCATTER_SCALE=K: plan under K times the true direction scatter (a strike learned from
    // launches measured with more spread than the strike has).
    o.decide_on(&physics, a, env("SCATTER_SCALE", 1.0))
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
    let draws = env("DRAWS", 1000.0) as usize;
    let seed = env("SEED", 5.0) as u64;
    let jobs = env("JOBS", 1.0).max(1.0) as usize;
    let per_hole = env("PER_HOLE", 0.0) != 0.0;
    // HOST_GRID=MM: plan on the host's own ball physics (what the learned strategy rolls its
    // candidates through) over the true slope sampled on a grid of that spacing, and the true
    // rolling resistance: what the learned strategy could make with a perfect green model.
    let host_spacing = env("HOST_GRID", 0.0);
    let sim = SimConfig::new(green);
    let cfg = SessionConfig::default();
    let launches =
        Arc::new(LaunchTable::for_session(&sim.world, &cfg).map_err(|e| anyhow::anyhow!(e))?);
    // CONFIGS: the indices of the settings to compare (default: all).
    let mut configs = configs();
    if let Ok(pick) = std::env::var("CONFIGS") {
        let keep: Vec<usize> = pick
            .split(',')
            .filter_map(|k| k.trim().parse().ok())
            .collect();
        configs = configs
            .into_iter()
            .enumerate()
            .filter(|(k, _)| keep.contains(k))
            .map(|(_, c)| c)
            .collect();
    }
    // Per config: expected holed, planned P(holed), planning seconds, per hole.
    let results: Mutex<Vec<Vec<(f64, f64, f64)>>> =
        Mutex::new(vec![vec![(0.0, 0.0, 0.0); holes]; configs.len()]);
    let next = AtomicUsize::new(0);
    let green_seed = hole_seed(seed, 0);
    let failed: Mutex<Option<String>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= holes {
                    break;
                }
                let h = if per_hole {
                    SimHole::new(&sim, hole_seed(seed, i))
                } else {
                    SimHole::on_green(&sim, green_seed, hole_seed(green_seed, i))
                };
                let h = match h {
                    Ok(h) => h,
                    Err(e) => {
                        *failed.lock().unwrap_or_else(|p| p.into_inner()) = Some(e.to_string());
                        break;
                    }
                };
                for (k, (_, pc)) in configs.iter().enumerate() {
                    let o = OraclePlanner {
                        world: h.world.clone(),
                        launches: launches.clone(),
                        planner: *pc,
                    };
                    let t0 = Instant::now();
                    let d = if host_spacing > 0.0 {
                        on_host_physics(&h, &o, host_spacing)
                    } else {
                        o.decide()
                    };
                    let d = match d {
                        Ok(d) => d,
                        Err(e) => {
                            *failed.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                            return;
                        }
                    };
                    let dt = t0.elapsed().as_secs_f64();
                    let p = score(&h, &d, draws, hole_seed(seed ^ 0x5c07e, i));
                    results.lock().unwrap_or_else(|p| p.into_inner())[k][i] =
                        (p, d.plan.p_holed, dt);
                }
            });
        }
    });
    if let Some(e) = failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
        anyhow::bail!(e);
    }
    let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    println!(
        "{holes} holes, {} green, seed {seed}, {}: first putt from the placed spot, {draws} draws each",
        green.name(),
        if per_hole { "per-hole greens" } else { "one green" }
    );
    println!(
        "{:<62} {:>9} {:>9} {:>10}",
        "planner", "expected", "planned", "plan s"
    );
    for ((name, _), r) in configs.iter().zip(&results) {
        let n = r.len().max(1) as f64;
        println!(
            "{:<62} {:>8.1}% {:>8.1}% {:>10.3}",
            name,
            100.0 * r.iter().map(|x| x.0).sum::<f64>() / n,
            100.0 * r.iter().map(|x| x.1).sum::<f64>() / n,
            r.iter().map(|x| x.2).sum::<f64>() / n,
        );
    }
    Ok(())
}
