//! Issue 18, what a careless or hostile operator does: the same file twice, a log that is
//! not a putt log, outputs that are not regular files, a reader that goes away, a full disk,
//! signals, negative numbers and missing inputs. Each test names the damage it guards against.
#![allow(clippy::unwrap_used)]

use std::io::Read;
use std::path::Path;
use std::process::{Command, Output, Stdio};

fn arnie() -> Command {
    Command::new(env!("CARGO_BIN_EXE_arnie"))
}

fn run(args: &[&str]) -> Output {
    arnie().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Session ids of a putt log, in order of first appearance.
fn sessions(log: &Path) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for line in std::fs::read_to_string(log).unwrap().lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let id = v["session_id"].as_str().unwrap().to_string();
        if !out.contains(&id) {
            out.push(id);
        }
    }
    out
}

fn play_fast(log: &Path, holes: &str) -> Command {
    let mut c = arnie();
    c.args([
        "play",
        "--sim-rig",
        "fast",
        "--holes",
        holes,
        "--log",
        s(log),
    ]);
    c
}

#[test]
fn sessions_started_in_the_same_second_with_the_same_seed_get_different_ids() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    let a = play_fast(&log, "1").stdout(Stdio::null()).spawn().unwrap();
    let b = play_fast(&log, "1").stdout(Stdio::null()).spawn().unwrap();
    assert!(a.wait_with_output().unwrap().status.success());
    assert!(b.wait_with_output().unwrap().status.success());
    let ids = sessions(&log);
    assert_eq!(ids.len(), 2, "{ids:?}");
    let out = run(&["log", "stats", "--json", s(&log)]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn the_same_log_twice_is_refused_and_a_session_in_two_files_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    assert!(play_fast(&log, "1").output().unwrap().status.success());
    let out = run(&["log", "stats", s(&log), s(&log)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("same file"), "{}", stderr(&out));
    // Another path to the same file (a symlink) is the same file.
    let link = dir.path().join("link.jsonl");
    std::os::unix::fs::symlink(&log, &link).unwrap();
    for cmd in [["log", "stats"], ["log", "export"]] {
        let mut args = cmd.to_vec();
        args.extend([s(&log), s(&link)]);
        if cmd[1] == "export" {
            args.push("--csv");
        }
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    }
    // A copy is another file holding the same session: counted, with a warning.
    let copy = dir.path().join("copy.jsonl");
    std::fs::copy(&log, &copy).unwrap();
    let out = run(&["log", "stats", s(&log), s(&copy)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("warning: session") && stderr(&out).contains("merged"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn the_putt_log_is_only_a_new_file_or_a_putt_log_never_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let notes = dir.path().join("notes.csv");
    std::fs::write(&notes, "a,b\n1,2\n").unwrap();
    let out = play_fast(&notes, "1").output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("not a putt log"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "a,b\n1,2\n");
    // sim refuses it too.
    let out = run(&["sim", "--holes", "1", "--log", s(&notes)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "a,b\n1,2\n");
    // The typo --table t.toml --log t.toml.
    let table = dir.path().join("t.toml");
    let shipped = host::strategy::PutterTable::shipped().to_toml();
    std::fs::write(&table, &shipped).unwrap();
    let out = run(&[
        "play",
        "--sim-rig",
        "fast",
        "--holes",
        "1",
        "--table",
        s(&table),
        "--log",
        s(&table),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--table"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&table).unwrap(), shipped);
    // An empty file and an existing putt log are fine.
    let empty = dir.path().join("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    assert!(play_fast(&empty, "1").output().unwrap().status.success());
    assert!(play_fast(&empty, "1").output().unwrap().status.success());
    assert_eq!(sessions(&empty).len(), 2);
}

#[test]
fn a_closed_stdout_ends_play_with_a_message_not_a_panic_and_the_log_is_whole() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    let mut child = play_fast(&log, "20")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // `| head -1`: read one line, then go away.
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 1];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("writing output: Broken pipe"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // Every line of the log is a whole record, and the session stopped early.
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.ends_with('\n'));
    let holes: std::collections::BTreeSet<u64> = text
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["hole"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert!(
        holes.len() < 20,
        "{} holes played after the pipe closed",
        holes.len()
    );
}

#[test]
fn a_full_disk_on_stdout_is_an_error_not_a_panic() {
    if !Path::new("/dev/full").exists() {
        eprintln!("skipped: no /dev/full here");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let out = play_fast(&log, "3").stdout(full()).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("writing output: No space left"),
        "{}",
        stderr(&out)
    );
    assert!(!stderr(&out).contains("panicked"));
    for args in [
        vec!["log", "stats", s(&log)],
        vec!["sim", "--holes", "2", "--log"],
    ] {
        let mut args = args;
        let simlog = dir.path().join("sim.jsonl");
        if args[0] == "sim" {
            args.push(s(&simlog));
        }
        let out = arnie().args(&args).stdout(full()).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("writing output"), "{}", stderr(&out));
        assert!(!stderr(&out).contains("panicked"));
    }
    let plots = dir.path().join("plots");
    let out = arnie()
        .args(["log", "plot", s(&log), "--svg", "--out", s(&plots)])
        .stdout(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(!stderr(&out).contains("panicked"));
}

#[test]
fn sigterm_stops_play_with_its_own_exit_code_and_the_log_whole() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    let mut child = arnie()
        .args(["play", "--holes", "50", "--log", s(&log)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first putt line, then send SIGTERM as systemd would.
    let mut stdout = child.stdout.take().unwrap();
    let mut seen = Vec::new();
    let mut byte = [0u8; 1];
    while !String::from_utf8_lossy(&seen).contains("\nhole ") {
        stdout.read_exact(&mut byte).unwrap();
        seen.push(byte[0]);
    }
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let mut rest = String::new();
    stdout.read_to_string(&mut rest).unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(rest.contains("stopped by the operator"), "{rest}");
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.ends_with('\n'));
    for l in text.lines() {
        serde_json::from_str::<serde_json::Value>(l).unwrap();
    }
}

#[test]
fn record_directories_are_checked_before_the_first_hole() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir_all(frames.join("hole-002")).unwrap();
    std::fs::write(frames.join("hole-002").join("index.csv"), "x\n").unwrap();
    let log = dir.path().join("putts.jsonl");
    let out = run(&[
        "play",
        "--holes",
        "2",
        "--log",
        s(&log),
        "--record",
        s(&frames),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("hole-002"), "{}", stderr(&out));
    assert!(!frames.join("hole-001").exists(), "hole 1 was played first");
    assert!(!log.exists(), "the log was written before the check");
}

#[test]
fn calibrate_putter_checks_its_output_and_speeds_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let started = std::time::Instant::now();
    let out = run(&["calibrate", "putter", "--out", s(dir.path())]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("directory"), "{}", stderr(&out));
    let missing = dir.path().join("no/such/t.toml");
    let out = run(&["calibrate", "putter", "--out", s(&missing)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let table = dir.path().join("t.toml");
    let out = run(&[
        "calibrate",
        "putter",
        "--speeds",
        "247-252,252",
        "--out",
        s(&table),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("speed 252 is given twice"),
        "{}",
        stderr(&out)
    );
    assert!(started.elapsed().as_secs() < 5, "refused only after a run");
}

#[test]
fn outputs_replace_only_regular_files() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("precious.txt");
    std::fs::write(&target, "keep").unwrap();
    let link = dir.path().join("link.toml");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let out = run(&["calibrate", "putter", "--out", s(&link)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("symbolic link"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
    // A device: /dev/null exists everywhere, and a non-root run could not replace it anyway,
    // but the refusal comes before any attempt.
    let out = run(&["calibrate", "putter", "--out", "/dev/null"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("a device"), "{}", stderr(&out));
    // A file as the plot directory.
    let log = dir.path().join("putts.jsonl");
    assert!(play_fast(&log, "1").output().unwrap().status.success());
    let out = run(&["log", "plot", s(&log), "--out", s(&target)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("is a regular file, not a directory"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
}

#[test]
fn negative_values_get_the_options_own_message() {
    let out = run(&[
        "base",
        "rotate",
        "--angle-deg",
        "-10",
        "--speed-deg-s",
        "-5",
        "--port",
        "x",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(!err.contains("unexpected argument"), "{err}");
    assert!(
        err.contains("--speed-deg-s -5") && err.contains("degrees per second"),
        "{err}"
    );
    let out = run(&["base", "rotate", "--angle-deg", "1e9", "--port", "x"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("degrees"), "{}", stderr(&out));
    assert!(!stderr(&out).contains("rad"), "{}", stderr(&out));
    let out = run(&["play", "--holes", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        !stderr(&out).contains("unexpected argument"),
        "{}",
        stderr(&out)
    );
    let out = run(&["play", "--hit-hard-below-in", "-3", "--sim-rig", "fast"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("--hit-hard-below-in"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn dev_null_is_not_a_serial_port() {
    for controller in ["arm", "base"] {
        let out = run(&[controller, "--port", "/dev/null", "status"]);
        assert_eq!(out.status.code(), Some(2));
        let err = stderr(&out);
        assert!(err.contains("not a serial port"), "{err}");
        assert!(!err.contains("typewriter"), "{err}");
    }
}

#[test]
fn a_png_with_a_bad_crc_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.png");
    host::frame::GreyFrame::from_pixels(4, 4, vec![128; 16])
        .unwrap()
        .save_png(&good)
        .unwrap();
    let mut bytes = std::fs::read(&good).unwrap();
    bytes[29] ^= 0xff; // inside the IHDR chunk's CRC
    let bad = dir.path().join("bad.png");
    std::fs::write(&bad, &bytes).unwrap();
    let out = run(&["detect", "cup", s(&bad)]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("bad.png") && err.contains("CRC"), "{err}");
    assert!(!err.contains("ChunkType {"), "{err}");
}

/// The exit-code contract: a missing input file is a configuration error (2) for every
/// command that reads one.
#[test]
fn every_command_exits_2_on_a_missing_input() {
    let dir = tempfile::tempdir().unwrap();
    let gone = dir.path().join("missing");
    let gone = s(&gone);
    let out_file = dir.path().join("out.toml");
    let out_file = s(&out_file);
    let log = dir.path().join("l.jsonl");
    let log = s(&log);
    let cases: Vec<Vec<&str>> = vec![
        vec!["play", "--sim-rig", "fast", "--table", gone, "--log", log],
        vec!["play", "--rig", gone, "--log", log],
        vec!["arm", "--port", gone, "status"],
        vec!["base", "--port", gone, "status"],
        vec!["calibrate", "cameras", "--points", gone, "--out", out_file],
        vec!["calibrate", "putter", "--out", "/nonexistent-dir/t.toml"],
        vec!["triangulate", "--calibration", gone, "--pairs", gone],
        vec!["detect", "cup", gone],
        vec!["detect", "ball", gone],
        vec!["log", "stats", gone],
        vec!["log", "plot", gone, "--out", out_file],
        vec!["log", "export", "--csv", gone],
        vec!["sim", "--holes", "1", "--log", "/nonexistent-dir/l.jsonl"],
    ];
    for args in cases {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(!stderr(&out).contains("panicked"), "{args:?}");
    }
}
