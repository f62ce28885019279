//! `arnie sim --green-model`: a model file that cannot be used is refused before the first hole,
//! with the file named and left as it was, and the flag is refused where a model has no green.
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
