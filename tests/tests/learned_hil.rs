//! Hardware in the loop: the learned strategy through `arnie play --rig`, with `firmware-sim
//! --world` as a separate process. The robot learns the green from its own tracked putts on
//! the rig, keeps the model in `--green-model`, and a second session loads it warm from where
//! the first left the base (`--base-pose`, by odometry). Also the simulated one-green session
//! of `arnie play`, the plot of its model beside the simulator's green, and the errors a bad
//! model file or a misplaced flag get.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::time::Duration;

use hil_tests::{arnie, calibrate, WorldSim};

/// Run `arnie` and return (exit code, stdout, stderr).
fn run(args: &[&str], timeout_s: u64) -> (Option<i32>, String, String) {
    let out = arnie(args, Duration::from_secs(timeout_s)).unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    eprintln!("arnie {}:\n{stdout}\n{stderr}", args.join(" "));
    (out.status.code(), stdout, stderr)
}

fn putts(log: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|r| r["kind"] == "putt")
        .collect()
}

/// The number of putts a green model file holds.
fn model_putts(file: &Path) -> usize {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    assert_eq!(m["format"], "arnie-green-model");
    m["putts"].as_array().unwrap().len()
}

#[test]
fn the_learned_strategy_learns_on_a_rig_saves_its_model_and_starts_warm_from_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut sim = WorldSim::start(
        d,
        &[
            "--world-seed",
            "3",
            "--cup-distance-in",
            "150",
            "--time-scale",
            "4",
        ],
    )
    .unwrap();
    let rig = sim.rig().to_string();
    calibrate(d).unwrap();
    let model = d.join("green.json");
    let log1 = d.join("putts-1.jsonl");
    let (code, out1, _) = run(
        &[
            "play",
            "--rig",
            &rig,
            "--holes",
            "2",
            "--tries",
            "2",
            "--strategy",
            "learned",
            "--green-model",
            model.to_str().unwrap(),
            "--log",
            log1.to_str().unwrap(),
        ],
        300,
    );
    assert_eq!(code, Some(0), "{out1}");
    let first = putts(&log1);
    assert!(first.len() >= 2, "{out1}");
    // Every putt was planned on the model, its break in the record and on the putt line,
    // and the model knew one putt more each time.
    for (k, p) in first.iter().enumerate() {
        assert_eq!(p["policy"], "learned");
        let b = &p["planned"];
        assert!(b["aim_left_mm"].as_f64().unwrap().is_finite(), "{p}");
        assert!(b["past_mm"].as_f64().unwrap().is_finite(), "{p}");
        assert!(b["green_pose"]["heading_rad"].as_f64().is_some(), "{p}");
        assert_eq!(b["model_putts"].as_u64().unwrap(), k as u64, "{p}");
    }
    let lines = out1
        .lines()
        .filter(|l| l.starts_with("hole ") && l.contains(" try "));
    assert!(
        lines.clone().count() == first.len()
            && lines
                .clone()
                .all(|l| l.contains("planned: aim") && l.contains("dies")),
        "{out1}"
    );
    // The second hole began where the first left the base: the same spot, turned.
    let pose = |p: &serde_json::Value| {
        let g = &p["planned"]["green_pose"];
        [g["x_mm"].as_f64().unwrap(), g["y_mm"].as_f64().unwrap()]
    };
    let (a, b) = (pose(&first[0]), pose(first.last().unwrap()));
    assert!(
        a[0].hypot(a[1]) < 1e-6 && b[0].hypot(b[1]) < 1e-6,
        "{a:?} {b:?}"
    );
    let saved = model_putts(&model);
    assert_eq!(saved, first.len(), "{out1}");
    assert!(out1.contains(&format!("saved: {saved} putts")), "{out1}");
    // Where the base ended, for the next session on the same rig.
    let base_pose = out1
        .split("--base-pose ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .unwrap()
        .to_string();

    let log2 = d.join("putts-2.jsonl");
    let (code, out2, _) = run(
        &[
            "play",
            "--rig",
            &rig,
            "--holes",
            "1",
            "--tries",
            "1",
            "--strategy",
            "learned",
            "--green-model",
            model.to_str().unwrap(),
            "--base-pose",
            &base_pose,
            "--log",
            log2.to_str().unwrap(),
        ],
        300,
    );
    sim.kill();
    assert_eq!(code, Some(0), "{out2}");
    assert!(out2.contains(&format!("loaded: {saved} putts")), "{out2}");
    let second = putts(&log2);
    assert_eq!(second.len(), 1, "{out2}");
    // Warm: the first putt of the second session was planned on the first session's putts,
    // from the pose the first session ended in.
    assert_eq!(
        second[0]["planned"]["model_putts"].as_u64().unwrap(),
        saved as u64,
        "{out2}"
    );
    let h1 = first.last().unwrap()["planned"]["green_pose"]["heading_rad"]
        .as_f64()
        .unwrap();
    let h2 = second[0]["planned"]["green_pose"]["heading_rad"]
        .as_f64()
        .unwrap();
    // Both strike headings are on the line to the same cup, within the aim's few degrees.
    assert!((h1 - h2).abs() < 5f64.to_radians(), "{h1} {h2}");
    assert!(!out2.contains("reset"), "{out2}");
    assert_eq!(model_putts(&model), saved + 1, "{out2}");
}

#[test]
fn a_simulated_one_green_session_learns_and_its_model_is_drawn_beside_the_true_green() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let model = d.join("green.json");
    let log = d.join("putts.jsonl");
    let args = |log: &Path| {
        vec![
            "play".to_string(),
            "--sim-rig".into(),
            "fast".into(),
            "--one-green".into(),
            "--green".into(),
            "rough".into(),
            "--seed".into(),
            "4".into(),
            "--holes".into(),
            "2".into(),
            "--tries".into(),
            "2".into(),
            "--strategy".into(),
            "learned".into(),
            "--green-model".into(),
            model.to_str().unwrap().into(),
            "--log".into(),
            log.to_str().unwrap().into(),
        ]
    };
    let a: Vec<String> = args(&log);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, out, _) = run(&a, 300);
    // A hole may end unholed after its tries (exit 0) but never early.
    assert_eq!(code, Some(0), "{out}");
    let n = putts(&log).len();
    assert!(n >= 2 && model_putts(&model) == n, "{out}");
    // The session prints how to draw what it learned beside the simulator's green.
    let seed = out
        .split("--world-seed ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .unwrap()
        .to_string();
    let figs = d.join("figs");
    let (code, listed, err) = run(
        &[
            "log",
            "plot",
            log.to_str().unwrap(),
            "--out",
            figs.to_str().unwrap(),
            "--green-model",
            model.to_str().unwrap(),
            "--true-green",
            "rough",
            "--world-seed",
            &seed,
        ],
        120,
    );
    assert_eq!(code, Some(0), "{err}");
    let fig = figs.join("green-model.png");
    assert!(listed.contains(fig.to_str().unwrap()), "{listed}");
    let png = std::fs::read(&fig).unwrap();
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 20_000,
        "{}",
        png.len()
    );

    // A second session on the same green loads the model.
    let log2 = d.join("putts-2.jsonl");
    let a: Vec<String> = args(&log2);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, out, _) = run(&a, 300);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains(&format!("loaded: {n} putts")), "{out}");
    assert!(model_putts(&model) > n, "{out}");
}

#[test]
fn a_bad_green_model_file_or_a_misplaced_flag_is_refused_before_anything_moves() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bad = d.join("bad.json");
    std::fs::write(&bad, "not json").unwrap();
    let log = d.join("p.jsonl");
    let (log_s, bad_s) = (log.to_str().unwrap(), bad.to_str().unwrap());
    let fast = ["play", "--sim-rig", "fast", "--holes", "1", "--log", log_s];
    let refused = |extra: &[&str], says: &str| {
        let args: Vec<&str> = fast.iter().chain(extra).copied().collect();
        let (code, _, err) = run(&args, 60);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains(says), "{err}");
    };
    refused(
        &[
            "--one-green",
            "--strategy",
            "learned",
            "--green-model",
            bad_s,
        ],
        "not a green model file",
    );
    refused(
        &["--one-green", "--green-model", bad_s],
        "add --strategy learned",
    );
    refused(
        &["--strategy", "learned", "--green-model", bad_s],
        "needs --one-green",
    );
    refused(
        &["--base-pose", "0,0,0"],
        "--base-pose is where the base stands",
    );
    refused(&["--strategy", "oracle"], "arnie sim --sim-rig fast");
    // Nothing was played or logged.
    assert!(!log.exists());
    // The plot refuses it too, naming the file.
    let (code, _, err) = run(
        &[
            "log",
            "plot",
            log_s,
            "--out",
            d.join("figs").to_str().unwrap(),
            "--green-model",
            bad_s,
        ],
        60,
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("not a green model file"), "{err}");
}
