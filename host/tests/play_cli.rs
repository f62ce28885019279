//! `arnie play` as the operator runs it.
#![allow(clippy::unwrap_used)]

use std::process::Command;

fn arnie() -> Command {
    Command::new(env!("CARGO_BIN_EXE_arnie"))
}

#[test]
fn play_with_no_rig_plays_a_short_simulated_session() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    let out = arnie()
        .args(["play", "--holes", "3", "--seed", "4", "--log"])
        .arg(&log)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let putt_lines = text.lines().filter(|l| l.starts_with("hole ")).count();
    assert!(putt_lines >= 3, "{text}");
    for field in ["D ", "speed", "pitch", "θ", "closest", "rest"] {
        assert!(text.contains(field), "missing {field}: {text}");
    }
    assert!(
        text.contains("1st try") && text.contains("within 3"),
        "{text}"
    );
    // One log record per putt line.
    let records = std::fs::read_to_string(&log).unwrap().lines().count();
    assert_eq!(records, putt_lines);
}

#[test]
fn speak_without_espeak_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = arnie()
        .args(["play", "--holes", "1", "--speak", "--log"])
        .arg(dir.path().join("l.jsonl"))
        .env("PATH", dir.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("espeak-ng is not installed"));
}

#[test]
fn the_example_rig_file_parses_and_a_missing_calibration_is_a_config_error() {
    let rig = concat!(env!("CARGO_MANIFEST_DIR"), "/../rigs/firmware-sim.toml");
    use host::rig::rig_file::LoadRigFile;
    let parsed = host::rig::rig_file::RigFile::load(std::path::Path::new(rig)).unwrap();
    assert_eq!(parsed.arm.baud, 115_200);
    let dir = tempfile::tempdir().unwrap();
    let out = arnie()
        .args(["play", "--rig", rig, "--log"])
        .arg(dir.path().join("l.jsonl"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_malformed_rig_file_is_a_config_error() {
    let dir = tempfile::tempdir().unwrap();
    let rig = dir.path().join("rig.toml");
    std::fs::write(&rig, "calibration = 3\n").unwrap();
    let out = arnie()
        .args(["play", "--rig"])
        .arg(&rig)
        .arg("--log")
        .arg(dir.path().join("l.jsonl"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("malformed rig file"));
}

#[test]
fn the_rendered_rig_records_each_holes_frames_for_replay() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    let out = arnie()
        .args([
            "play", "--holes", "1", "--tries", "1", "--seed", "2", "--log",
        ])
        .arg(dir.path().join("l.jsonl"))
        .arg("--record")
        .arg(&frames)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("simulated rig (rendered)"), "{text}");
    let index = std::fs::read_to_string(frames.join("hole-001").join("index.csv")).unwrap();
    let rows: Vec<&str> = index.lines().skip(1).collect();
    // The cup sightings (L R, three times) and the trigger watch and snaps at least.
    assert!(rows.len() >= 14, "{} frames recorded", rows.len());
    for side in ["left", "right"] {
        let row = rows.iter().find(|r| r.contains(side)).unwrap();
        let file = row.rsplit(',').next().unwrap();
        assert!(frames.join("hole-001").join(file).is_file(), "{row}");
    }
    // A second session into the same directory refuses rather than overwrites.
    let again = arnie()
        .args(["play", "--holes", "1", "--log"])
        .arg(dir.path().join("l.jsonl"))
        .arg("--record")
        .arg(&frames)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("hole-001"));
}

#[test]
fn recording_the_fast_rig_is_a_config_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = arnie()
        .args(["play", "--sim-rig", "fast", "--holes", "1", "--log"])
        .arg(dir.path().join("l.jsonl"))
        .arg("--record")
        .arg(dir.path().join("frames"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--sim-rig rendered"));
    assert!(!dir.path().join("frames").exists());
}
