//! `arnie sim`: the same seed gives the same putt log whatever the number of jobs (apart from
//! the timestamps), the log is a normal one that `arnie log stats` reads, and a second run
//! with the same session is refused rather than merged into the first.
//!
//! The full check, 1000 holes at `--jobs 1` and `--jobs 2`, is the ignored test below:
//! `cargo test --release -p host --test log_sim -- --ignored`.

#![allow(clippy::unwrap_used)]

mod log_fixture;

use host::putt_log::{read_log, PuttRecord};
use log_fixture::arnie;

fn sim(dir: &std::path::Path, name: &str, holes: usize, jobs: usize, seed: u64) -> Vec<PuttRecord> {
    sim_on(dir, name, holes, jobs, seed, "fast")
}

fn sim_on(
    dir: &std::path::Path,
    name: &str,
    holes: usize,
    jobs: usize,
    seed: u64,
    rig: &str,
) -> Vec<PuttRecord> {
    sim_with(dir, name, holes, jobs, seed, &["--sim-rig", rig])
}

fn sim_with(
    dir: &std::path::Path,
    name: &str,
    holes: usize,
    jobs: usize,
    seed: u64,
    extra: &[&str],
) -> Vec<PuttRecord> {
    let log = dir.join(name);
    let out = arnie()
        .args([
            "sim",
            "--holes",
            &holes.to_string(),
            "--jobs",
            &jobs.to_string(),
        ])
        .args(extra)
        .args(["--seed", &seed.to_string(), "--log"])
        .arg(&log)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("holes/s"), "{stdout}");
    assert!(stdout.contains(&format!("{holes} holes in")), "{stdout}");
    let loaded = read_log(&log).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    loaded
        .records
        .into_iter()
        .map(|r| {
            let mut rec = r.record;
            // Timestamps are wall-clock; everything else must match.
            rec.time_utc = host::putt_log::LogTime::from_unix_seconds(0).unwrap();
            rec
        })
        .collect()
}

fn same_log_whatever_the_jobs(holes: usize) {
    let dir = tempfile::tempdir().unwrap();
    let one = sim(dir.path(), "j1.jsonl", holes, 1, 11);
    let two = sim(dir.path(), "j2.jsonl", holes, 2, 11);
    let three = sim(dir.path(), "j3.jsonl", holes, 3, 11);
    assert!(one.len() >= holes);
    assert_eq!(one, two);
    assert_eq!(one, three);
    let order: Vec<u32> = one.iter().map(|r| r.hole).collect();
    let mut sorted = order.clone();
    sorted.sort();
    assert_eq!(order, sorted, "records not in hole order");
    assert_eq!(*order.last().unwrap(), holes as u32);
    let other = sim(dir.path(), "other.jsonl", holes, 2, 12);
    assert_ne!(one, other, "a different seed should play differently");
}

#[test]
fn same_seed_same_log_whatever_the_jobs() {
    same_log_whatever_the_jobs(24);
}

/// The learned strategy's per-hole run is one robot carrying what it learned of itself from
/// hole to hole: its holes are played in order whatever `--jobs` is (the threads plan), so the
/// log is the same for any number of them.
#[test]
fn a_learned_per_hole_run_gives_the_same_log_whatever_the_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let learned = ["--strategy", "learned"];
    let one = sim_with(dir.path(), "l1.jsonl", 3, 1, 5, &learned);
    let two = sim_with(dir.path(), "l2.jsonl", 3, 2, 5, &learned);
    assert_eq!(one, two);
    let order: Vec<u32> = one.iter().map(|r| r.hole).collect();
    assert!(order.windows(2).all(|w| w[0] <= w[1]), "{order:?}");
    assert_eq!(order.last(), Some(&3));
    assert!(
        one.iter().all(|r| r.session_id.contains("-learned-")),
        "{}",
        one[0].session_id
    );
}

/// The rendered rig (firmware, wire, frames, vision) is as deterministic as the fast one: the
/// same holes whatever the number of threads, and its session is named apart.
#[test]
fn the_rendered_rig_gives_the_same_log_whatever_the_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let one = sim_on(dir.path(), "r1.jsonl", 4, 1, 5, "rendered");
    let two = sim_on(dir.path(), "r2.jsonl", 4, 2, 5, "rendered");
    assert!(one.len() >= 4);
    assert_eq!(one, two);
    assert!(
        one[0].session_id.ends_with("-rendered"),
        "{}",
        one[0].session_id
    );
}

#[test]
#[ignore = "1000 holes four times; run in release: \
            cargo test --release -p host --test log_sim -- --ignored"]
fn thousand_holes_jobs_1_and_2_give_identical_logs() {
    same_log_whatever_the_jobs(1000);
}

#[test]
fn a_second_run_of_the_same_session_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("sim.jsonl");
    let run = || {
        arnie()
            .args(["sim", "--holes", "2", "--jobs", "1", "--seed", "3", "--log"])
            .arg(&log)
            .output()
            .unwrap()
    };
    assert!(run().status.success());
    let before = std::fs::read(&log).unwrap();
    let again = run();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("already holds session"));
    assert_eq!(std::fs::read(&log).unwrap(), before);
    let stats = arnie().args(["log", "stats"]).arg(&log).output().unwrap();
    assert!(stats.status.success());
}

#[test]
fn unknown_strategy_and_green_are_usage_errors() {
    for args in [["--strategy", "nonsense"], ["--green", "mars"]] {
        let out = arnie()
            .args(["sim", "--holes", "1"])
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("known:"), "{err}");
    }
}

/// SIGTERM, SIGHUP or Ctrl-C stops a long run between holes: exit 130, and the log holds whole
/// holes from the first on — exactly the log an uninterrupted run of that many holes writes.
#[test]
fn a_signal_stops_the_run_with_exit_130_and_whole_holes_in_the_log() {
    for signal in ["TERM", "HUP", "INT"] {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("long.jsonl");
        let child = arnie()
            .args(["sim", "--holes", "100000", "--jobs", "2", "--seed", "21"])
            .arg("--log")
            .arg(&log)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Let it write a few holes first.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        while std::fs::read_to_string(&log).map_or(0, |t| t.lines().count()) < 10 {
            assert!(std::time::Instant::now() < deadline, "no holes written");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let kill = std::process::Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let out = child.wait_with_output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            out.status.code(),
            Some(130),
            "SIG{signal}: {}\n{stdout}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("stopped by the operator after"), "{stdout}");
        let loaded = read_log(&log).unwrap();
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
        let holes = loaded.records.last().unwrap().record.hole as usize;
        assert!(holes < 100_000);
        let strip = |records: Vec<host::putt_log::LoggedRecord>| -> Vec<PuttRecord> {
            records
                .into_iter()
                .map(|r| {
                    let mut rec = r.record;
                    rec.time_utc = host::putt_log::LogTime::from_unix_seconds(0).unwrap();
                    rec
                })
                .collect()
        };
        let cut = strip(loaded.records);
        // The same session in full for as many holes, in a second log.
        let whole = dir.path().join("whole.jsonl");
        let out = arnie()
            .args(["sim", "--holes", &holes.to_string(), "--jobs", "1"])
            .args(["--seed", "21", "--log"])
            .arg(&whole)
            .output()
            .unwrap();
        assert!(out.status.success());
        // The session ids match: they depend on the seed, strategy and green only.
        let full = strip(read_log(&whole).unwrap().records);
        assert_eq!(
            cut, full,
            "SIG{signal}: the stopped log is not whole holes 1..={holes}"
        );
    }
}
