//! Does a played-out hole count what really happened? Holes played out on the fast simulated
//! rig (seed strategy), every stroke's call — holed or not — checked against the simulator's
//! truth the moment the stroke's record is written: a stroke called holed with the ball not in
//! the cup is a false hole, a ball in the cup called a miss a lost hole. The holes that ended
//! early are listed by reason and the first words of their message, so a class of lost balls
//! shows up as one line.
//!
//! `cargo run --release -p host --example play_out_truth [HOLES] [SEED] [GREEN]`
//! (GREEN: default, rough or tour; all three when left out).

use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

use host::putt_log::{PuttEvent, PuttRecord};
use host::session::{PlayOutConfig, PuttReport, SessionConfig, SessionObserver};
use host::sim::projected::SharedWorld;
use host::sim::{GreenPreset, SimConfig, SimHole};

/// Each stroke's call against the world's truth.
struct Judge {
    world: SharedWorld,
    /// (called holed, ball in the cup) per stroke.
    calls: Vec<(bool, bool)>,
}

impl SessionObserver for Judge {
    fn putt(&mut self, report: &PuttReport) {
        let w = self.world.lock();
        let truth = w.ball_in_cup();
        if std::env::var_os("PLAY_OUT_TRUTH_VERBOSE").is_some() {
            let o = &report.outcome;
            eprintln!(
                "hole {} stroke {}: called holed {} (closest {} mm, rest {:?}), in the cup {}, \
                 ball {:?} (robot frame), cup {:?}, seen cup {:?}",
                report.hole,
                report.try_number,
                o.holed(),
                o.closest_distance_mm.round(),
                o.rest_mm.map(|p| p.map(f64::round)),
                truth,
                w.ball_robot_mm().map(|p| p.map(f64::round)),
                w.cup_robot_mm().map(|p| p.map(f64::round)),
                report.cup_mm.map(f64::round),
            );
        }
        self.calls.push((report.outcome.holed(), truth));
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let holes: usize = args.next().map_or(Ok(100), |s| s.parse())?;
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let greens = match args.next().as_deref() {
        None => vec![GreenPreset::Default, GreenPreset::Rough, GreenPreset::Tour],
        Some("default") => vec![GreenPreset::Default],
        Some("rough") => vec![GreenPreset::Rough],
        Some("tour") => vec![GreenPreset::Tour],
        Some(g) => return Err(format!("unknown green {g}: default, rough or tour").into()),
    };
    let stop = AtomicBool::new(false);
    println!(
        "{:<8} {:>6} {:>7} {:>8} {:>11} {:>10} {:>9} {:>7}",
        "green", "holes", "strokes", "holed", "false holes", "lost holes", "ended", "putts"
    );
    let mut endings: BTreeMap<String, usize> = BTreeMap::new();
    for green in greens {
        let sim = SimConfig::new(green);
        let mut cfg = SessionConfig {
            play_out: Some(PlayOutConfig {
                green_mm: Some(sim.green_mm()),
                ..PlayOutConfig::default()
            }),
            ..SessionConfig::default()
        };
        host::sim::roll_priors(&sim.world.green, &mut cfg.roll.filter);
        let (mut strokes, mut holed, mut false_holes, mut lost_holes, mut ended) = (0, 0, 0, 0, 0);
        let mut putts_holed = 0u64;
        for i in 0..holes {
            let mut hole = SimHole::new(&sim, host::sim::hole_seed(seed, i))?;
            let mut judge = Judge {
                world: hole.world.clone(),
                calls: Vec::new(),
            };
            let mut log: Vec<PuttRecord> = Vec::new();
            let r = hole.play(&cfg, i as u32 + 1, &mut log, &mut judge, &stop)?;
            strokes += judge.calls.len();
            false_holes += judge.calls.iter().filter(|(c, t)| *c && !*t).count();
            lost_holes += judge.calls.iter().filter(|(c, t)| !*c && *t).count();
            if let Some(n) = r.holed_on {
                holed += 1;
                putts_holed += u64::from(n);
            }
            for rec in &log {
                if let PuttEvent::HoleAborted(a) = &rec.event {
                    ended += 1;
                    if std::env::var_os("PLAY_OUT_TRUTH_VERBOSE").is_some() {
                        let w = hole.world.lock();
                        eprintln!(
                            "hole {} ended {}: {} (ball in the cup {}, at {:?} robot frame)",
                            i + 1,
                            a.reason.as_str(),
                            a.message,
                            w.ball_in_cup(),
                            w.ball_robot_mm().map(|p| p.map(f64::round)),
                        );
                    }
                    let words: Vec<&str> = a.message.split_whitespace().take(6).collect();
                    *endings
                        .entry(format!(
                            "{} {}: {}",
                            green.name(),
                            a.reason.as_str(),
                            words.join(" ")
                        ))
                        .or_default() += 1;
                }
            }
        }
        println!(
            "{:<8} {:>6} {:>7} {:>8} {:>11} {:>10} {:>9} {:>7.2}",
            green.name(),
            holes,
            strokes,
            holed,
            false_holes,
            lost_holes,
            ended,
            putts_holed as f64 / holed.max(1) as f64
        );
    }
    println!("\nholes ended early:");
    for (k, n) in &endings {
        println!("{n:>5}  {k}");
    }
    Ok(())
}
