//! Crash safety of the putt log: an `arnie play` session is killed with SIGKILL at random
//! moments, 50 times. After each kill, every putt the session had reported complete on its
//! stdout is in the log, and `arnie log stats` reads the file.
//!
//! A putt line is printed only after its record was appended and fsynced, so a reported putt
//! that is missing from the log is a lost record. The kill lands after a random number of
//! reported putts plus a random sub-putt delay, so it falls anywhere in a putt: mid-swing,
//! mid-tracking, or mid-write of the next record (leaving a torn last line).

#![allow(clippy::unwrap_used)]

mod log_fixture;

use std::io::{BufRead, BufReader};
use std::process::{Child, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use host::putt_log::{read_log, PuttEvent};
use log_fixture::arnie;
use rand::{Rng, SeedableRng};

const KILLS: usize = 50;

/// `hole 12 try 2  D ...` → (12, 2).
fn reported_putt(line: &str) -> Option<(u32, u32)> {
    let mut words = line.split_whitespace();
    if words.next()? != "hole" {
        return None;
    }
    let hole = words.next()?.parse().ok()?;
    if words.next()? != "try" {
        return None;
    }
    let try_number = words.next()?.parse().ok()?;
    Some((hole, try_number))
}

/// Start a session and forward its complete stdout lines (those ending in a newline: a line
/// cut short by the kill was not reported) over a channel.
fn start(log: &std::path::Path, seed: u64) -> (Child, mpsc::Receiver<String>) {
    let mut child = arnie()
        .args([
            "play",
            "--holes",
            "500",
            "--seed",
            &seed.to_string(),
            "--log",
        ])
        .arg(log)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = Vec::new();
        loop {
            buf.clear();
            match out.read_until(b'\n', &mut buf) {
                Ok(0) | Err(_) => break,
                Ok(_) if buf.last() == Some(&b'\n') => {
                    let line = String::from_utf8_lossy(&buf).trim_end().to_string();
                    if tx.send(line).is_err() {
                        break;
                    }
                }
                Ok(_) => break,
            }
        }
    });
    (child, rx)
}

/// One kill: start a session, let it report a random number of putts (0–3), wait a random
/// further 0–2.5 s (a simulated hole takes a few seconds in a debug build, most of it before
/// its first putt), SIGKILL it, and check the log against what it reported.
/// Returns (putts reported, lines the reader skipped).
fn kill_once(run: u64, dir: &std::path::Path) -> (usize, usize) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x6b69_6c6c ^ run);
    let log = dir.join(format!("run{run:02}.jsonl"));
    let (mut child, rx) = start(&log, run + 1);
    let wait_putts = rng.gen_range(0..=3);
    let mut reported = Vec::new();
    while reported.len() < wait_putts {
        match rx.recv_timeout(Duration::from_secs(120)) {
            Ok(line) => {
                if let Some(p) = reported_putt(&line) {
                    reported.push(p);
                }
            }
            Err(_) => break,
        }
    }
    std::thread::sleep(Duration::from_micros(rng.gen_range(0..2_500_000)));
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    // Lines completed before the kill may still be in the pipe.
    while let Ok(line) = rx.recv_timeout(Duration::from_secs(5)) {
        if let Some(p) = reported_putt(&line) {
            reported.push(p);
        }
    }
    if !log.exists() {
        assert!(reported.is_empty(), "run {run}: putts reported but no log");
        return (0, 0);
    }
    let loaded = read_log(&log).unwrap();
    let logged: Vec<(u32, u32)> = loaded
        .records
        .iter()
        .filter_map(|r| match &r.record.event {
            PuttEvent::Putt(p) => Some((r.record.hole, p.try_number)),
            PuttEvent::HoleAborted(_) => None,
        })
        .collect();
    for p in &reported {
        assert!(
            logged.contains(p),
            "run {run}: putt hole {} try {} was reported but is not in the log",
            p.0,
            p.1
        );
    }
    let out = arnie().args(["log", "stats"]).arg(&log).output().unwrap();
    assert!(
        out.status.success(),
        "run {run}: arnie log stats failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (reported.len(), loaded.warnings.len())
}

#[test]
fn sigkill_at_random_moments_never_loses_a_reported_putt() {
    let dir = tempfile::tempdir().unwrap();
    // Two sessions at a time, each run with its own seeded choices.
    let results: Vec<(usize, usize)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..2u64)
            .map(|w| {
                let dir = dir.path();
                scope.spawn(move || {
                    (0..KILLS as u64)
                        .filter(|run| run % 2 == w)
                        .map(|run| kill_once(run, dir))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    assert_eq!(results.len(), KILLS);
    let reported: usize = results.iter().map(|r| r.0).sum();
    let skipped: usize = results.iter().map(|r| r.1).sum();
    // The test must have exercised something: most kills came after reported putts.
    assert!(
        reported >= KILLS,
        "only {reported} putts reported in {KILLS} runs"
    );
    eprintln!("{KILLS} kills: {reported} reported putts all found in their logs; {skipped} torn lines skipped");
}
