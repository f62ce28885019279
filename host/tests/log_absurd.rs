//! Issue 18: absurd values in a putt log. A record with `"try": 4294967295` made `log stats`
//! and `log plot` allocate 275 GB and abort; a cup at x = 1e308 mm made `log plot` spin. Every
//! count and coordinate is bounded on reading: such a line is skipped with a warning naming it.
#![allow(clippy::unwrap_used)]

mod log_fixture;

use std::time::{Duration, Instant};

use host::putt_log::*;
use log_fixture::*;

/// The fixture's first putt as JSON, with `edit` applied and the hole renumbered.
fn absurd(hole: u32, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v = serde_json::to_value(&mixed_session()[0]).unwrap();
    v["hole"] = hole.into();
    edit(&mut v);
    serde_json::to_string(&v).unwrap()
}

/// The fixture (18 lines) then one absurd line per case (lines 19..), with what the warning
/// must say.
fn absurd_log(dir: &std::path::Path) -> (std::path::PathBuf, Vec<(usize, &'static str)>) {
    let path = dir.join("putts.jsonl");
    write_log(&path, &mixed_session());
    let cases: Vec<(String, &str)> = vec![
        (absurd(20, |v| v["try"] = u32::MAX.into()), "try 4294967295"),
        (
            absurd(21, |v| v["max_tries"] = u32::MAX.into()),
            "max_tries 4294967295",
        ),
        (absurd(u32::MAX, |_| {}), "hole 4294967295"),
        (
            absurd(22, |v| v["cup_mm"]["x_mm"] = 1e308.into()),
            "cup_mm.x_mm",
        ),
        (
            absurd(23, |v| v["rest_mm"]["y_mm"] = (-2e5).into()),
            "rest_mm.y_mm",
        ),
        (
            absurd(24, |v| v["distance_in"] = 1e12.into()),
            "distance_in",
        ),
        (
            absurd(25, |v| v["path"][0]["x_mm"] = 1e300.into()),
            "path[0].x_mm",
        ),
    ];
    let mut text = std::fs::read_to_string(&path).unwrap();
    let mut expect = Vec::new();
    for (k, (line, why)) in cases.into_iter().enumerate() {
        text.push_str(&line);
        text.push('\n');
        expect.push((19 + k, why));
    }
    std::fs::write(&path, text).unwrap();
    (path, expect)
}

#[test]
fn absurd_counts_and_coordinates_are_skipped_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let (path, expect) = absurd_log(dir.path());
    let log = read_log(&path).unwrap();
    assert_eq!(log.records.len(), 18);
    let got: Vec<(usize, String)> = log
        .warnings
        .iter()
        .map(|w| match w {
            LogWarning::Malformed { line, reason, .. } => (*line, reason.clone()),
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    assert_eq!(got.len(), expect.len(), "{got:?}");
    for ((line, reason), (want_line, want)) in got.iter().zip(&expect) {
        assert_eq!(line, want_line, "{reason}");
        assert!(reason.contains(want), "line {line}: {reason} lacks {want}");
    }
}

/// Run `arnie args`, failing if it takes more than `limit` (the plot used to spin forever).
fn run_within(args: &[&str], limit: Duration) -> std::process::Output {
    let mut child = arnie()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!("{args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn stats_and_plot_survive_absurd_lines() {
    let dir = tempfile::tempdir().unwrap();
    let (path, expect) = absurd_log(dir.path());
    let p = path.to_str().unwrap();
    let figs = dir.path().join("figs");
    let out = run_within(&["log", "stats", p], Duration::from_secs(20));
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.starts_with("16 putts, 11 holes"), "{stdout}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    for (line, _) in &expect {
        assert!(stderr.contains(&format!("line {line}:")), "{stderr}");
    }
    let out = run_within(
        &["log", "plot", "--svg", p, "--out", figs.to_str().unwrap()],
        Duration::from_secs(60),
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One figure per readable hole plus the success chart, none for the absurd ones.
    let n = std::fs::read_dir(&figs).unwrap().count();
    assert!(n > 1 && n <= 12, "{n} figures");
}
