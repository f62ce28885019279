//! `arnie sim --one-green --play-out`: holes played out on one green, each from the base's
//! surveyed spot, give the same log whatever the number of jobs, every stroke a record with
//! where it was played from.
#![allow(clippy::unwrap_used)]
#![cfg(feature = "sim")]

mod log_fixture;

use host::putt_log::{read_log, PuttEvent, PuttRecord};
use log_fixture::arnie;

fn play(dir: &std::path::Path, name: &str, jobs: usize, extra: &[&str]) -> Vec<PuttRecord> {
    let log = dir.join(name);
    let out = arnie()
        .args(["sim", "--one-green", "--play-out", "--seed", "4"])
        .args(["--jobs", &jobs.to_string()])
        .args(extra)
        .arg("--log")
        .arg(&log)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("played out:"), "{stdout}");
    let loaded = read_log(&log).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    loaded
        .records
        .into_iter()
        .map(|r| {
            let mut rec = r.record;
            rec.time_utc = host::putt_log::LogTime::from_unix_seconds(0).unwrap();
            rec
        })
        .collect()
}

#[test]
fn one_green_holes_play_out_the_same_whatever_the_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["--holes", "4", "--green", "tour", "--sessions", "2"];
    let one = play(dir.path(), "j1.jsonl", 1, &args);
    let two = play(dir.path(), "j2.jsonl", 2, &args);
    assert_eq!(one, two);
    let mut drives = 0;
    let mut holes = std::collections::BTreeSet::new();
    for r in &one {
        assert!(
            r.session_id.contains("-one-green") && r.session_id.ends_with(|c: char| c.is_numeric()),
            "{}",
            r.session_id
        );
        holes.insert((r.session_id.clone(), r.hole));
        if let PuttEvent::Putt(p) = &r.event {
            let pf = p
                .played_from
                .expect("a played-out stroke says where it was played from");
            assert_eq!(p.max_tries, 6);
            if p.try_number > 1 {
                drives += 1;
                // Played from where the previous stroke stopped: not the first address.
                assert!(pf.base_mm[0].hypot(pf.base_mm[1]) > 100.0, "{pf:?}");
            }
        }
    }
    assert_eq!(holes.len(), 8, "two sessions of four holes");
    assert!(drives > 0, "no stroke played after a drive");
}
