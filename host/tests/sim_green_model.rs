//! `arnie sim --green-model`: a model file that cannot be used is refused before the first hole,
//! with the file named and left as it was, and the flag is refused where a model has no green.
//! `--first-hole` (`arnie sim` and `arnie play`): a session from a later hole plays that hole's
//! cups, and the flag is refused where there are no seeded holes to go on with.
#![allow(clippy::unwrap_used)]
#![cfg(feature = "sim")]

mod cli_fixture;

use cli_fixture::{arnie, text, write};

#[test]
fn a_bad_green_model_file_is_refused_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.jsonl");
    for (name, body, says) in [
        (
            "other.json",
            r#"{"format": "something", "version": 1}"#,
            "not a green model file",
        ),
        (
            "newer.json",
            r#"{"format": "arnie-green-model", "version": 7}"#,
            "version 7",
        ),
        (
            "broken.json",
            "{\"format\": \"arnie-green-model\", ",
            "not a green model file",
        ),
    ] {
        let path = write(dir.path(), name, body);
        let out = arnie(&[
            "sim",
            "--strategy",
            "learned",
            "--one-green",
            "--holes",
            "1",
            "--green-model",
            &path,
            "--log",
            log.to_str().unwrap(),
        ]);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(name) && stderr.contains(says), "{stderr}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), body);
    }
    assert!(!log.exists() || std::fs::read_to_string(&log).unwrap().is_empty());
}

#[test]
fn green_model_needs_the_learned_strategy_on_one_green() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("model.json");
    for args in [
        &["--strategy", "arnie", "--one-green"][..],
        &["--strategy", "learned"][..],
        &["--strategy", "learned", "--one-green", "--sessions", "2"][..],
    ] {
        let mut all = vec![
            "sim",
            "--holes",
            "1",
            "--green-model",
            model.to_str().unwrap(),
        ];
        all.extend_from_slice(args);
        let out = arnie(&all);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains("--green-model needs"), "{stderr}");
        assert!(!model.exists());
    }
}

/// Putt records of `log` by (hole, try), without the wall-clock time and the session id.
fn putts_by_hole(
    log: &std::path::Path,
) -> std::collections::BTreeMap<(u64, u64), serde_json::Value> {
    std::fs::read_to_string(log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|r| r["kind"] == "putt")
        .map(|mut r| {
            let o = r.as_object_mut().unwrap();
            o.remove("time_utc");
            o.remove("session_id");
            ((r["hole"].as_u64().unwrap(), r["try"].as_u64().unwrap()), r)
        })
        .collect()
}

/// Runs `base` with `--holes 4`, and again with `--holes 2 --first-hole 3`, each with its own log
/// in `dir`: holes 3 and 4 of the second are, record for record, those of the first. The
/// second run's log.
fn later_holes_are_the_same(dir: &std::path::Path, base: &[&str]) -> std::path::PathBuf {
    let (whole, later) = (dir.join("whole.jsonl"), dir.join("later.jsonl"));
    for (log, extra) in [
        (&whole, &["--holes", "4"][..]),
        (&later, &["--holes", "2", "--first-hole", "3"][..]),
    ] {
        let _ = std::fs::remove_file(log);
        let mut args = base.to_vec();
        args.extend_from_slice(&["--log", log.to_str().unwrap()]);
        args.extend_from_slice(extra);
        let out = arnie(&args);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    }
    let (a, b) = (putts_by_hole(&whole), putts_by_hole(&later));
    assert!(b.contains_key(&(3, 1)) && b.keys().all(|&(h, _)| h == 3 || h == 4));
    for (k, r) in &b {
        assert_eq!(Some(r), a.get(k), "{base:?} hole {k:?}");
    }
    later
}

/// `base` with each of `cases`' flags is refused with exit 2, its words on stderr, and no log.
fn refused(dir: &std::path::Path, base: &[&str], cases: &[(&[&str], &str)]) {
    let log = dir.join("refused.jsonl");
    for (args, says) in cases {
        let mut all = base.to_vec();
        all.extend_from_slice(&["--log", log.to_str().unwrap()]);
        all.extend_from_slice(args);
        let out = arnie(&all);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{stderr}");
        assert!(!log.exists());
    }
}

/// A session from a later hole of a green plays the cups and spots a session from hole 1 would
/// have played there (the seed's strategy carries nothing from hole to hole), numbered as
/// those holes and named as a session of its own; the flag is refused where there is no
/// green to go on with.
#[test]
fn a_session_from_a_later_hole_plays_that_holes_cups() {
    let dir = tempfile::tempdir().unwrap();
    let one_green = [
        "sim",
        "--one-green",
        "--green",
        "rough",
        "--seed",
        "7",
        "--jobs",
        "1",
    ];
    let later = later_holes_are_the_same(dir.path(), &one_green);
    let session = std::fs::read_to_string(later).unwrap();
    assert!(session.contains("\"sim-seed7-arnie-rough-one-green-from3\""));
    refused(
        dir.path(),
        &["sim", "--holes", "2"],
        &[
            (&["--first-hole", "2"], "--first-hole needs --one-green"),
            (
                &["--one-green", "--first-hole", "0"],
                "--first-hole counts from 1",
            ),
            (
                &["--one-green", "--first-hole", "1000000"],
                "more than 1000000",
            ),
        ],
    );
}

/// `arnie play` from a later hole plays the holes a session from hole 1 would have played
/// there, per-hole greens and one green alike; on a rig, whose holes are where the operator
/// sets the cup, the flag is refused.
#[test]
fn arnie_play_from_a_later_hole_plays_that_holes_cups() {
    let dir = tempfile::tempdir().unwrap();
    let fast = ["play", "--sim-rig", "fast", "--seed", "3"];
    later_holes_are_the_same(dir.path(), &fast);
    let mut one_green = fast.to_vec();
    one_green.extend_from_slice(&["--one-green", "--green", "rough"]);
    later_holes_are_the_same(dir.path(), &one_green);
    refused(
        dir.path(),
        &["play"],
        &[
            (
                &["--rig", "no-such-rig.toml", "--first-hole", "2"],
                "--first-hole picks among the simulated rig's seeded holes",
            ),
            (&["--first-hole", "0"], "--first-hole counts from 1"),
            (
                &["--first-hole", "999999", "--holes", "5"],
                "more than 1000000",
            ),
        ],
    );
}
