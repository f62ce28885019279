//! Hardware in the loop: a hole played out through `arnie play --rig --play-out`, with
//! `firmware-sim --world` serving the arm and base controllers on pseudo-terminals and the
//! rendered cameras on its socket. After a miss nothing puts the ball back: the base's
//! translate and rotate commands drive the robot over the simulated green to where the ball
//! lies, the cameras find it and the cup again from there, and the next stroke is played from
//! that spot. The putt log must tell the hole's story: strokes numbered from 1, each with the
//! base pose and the distance it was played from, and an ending (holed, the stroke limit, or
//! a hole-aborted record with its reason).
#![allow(clippy::unwrap_used)]

use std::time::Duration;

use hil_tests::{arnie, calibrate, WorldSim};

#[test]
fn a_hole_is_played_out_through_the_rig_with_a_drive_to_the_ball() {
    let dir = tempfile::tempdir().unwrap();
    // A 210 in putt 5° left on the default green (slope, undulations, strike and base errors)
    // whose first stroke misses (this world seed), the world at four times real time.
    let mut sim = WorldSim::start(
        dir.path(),
        &[
            "--time-scale",
            "4",
            "--world-seed",
            "3",
            "--cup-distance-in",
            "210",
            "--cup-bearing-deg",
            "5",
        ],
    )
    .unwrap();
    let rig = sim.rig().to_string();
    calibrate(dir.path()).unwrap();
    let log = dir.path().join("putts.jsonl");
    let out = arnie(
        &[
            "play",
            "--rig",
            &rig,
            "--holes",
            "1",
            "--play-out",
            "--max-strokes",
            "4",
            "--log",
            log.to_str().unwrap(),
        ],
        Duration::from_secs(180),
    )
    .unwrap();
    sim.kill();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}\n{stderr}");
    assert!(out.status.success(), "arnie play --rig failed: {stderr}");
    let records: Vec<serde_json::Value> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let putts: Vec<&serde_json::Value> = records.iter().filter(|r| r["kind"] == "putt").collect();
    // The first stroke misses, so the robot drove to the ball at least once.
    assert!(putts.len() >= 2, "{stdout}");
    assert!(
        putts.len() <= 4,
        "more strokes than --max-strokes: {stdout}"
    );
    for (k, p) in putts.iter().enumerate() {
        assert_eq!(p["hole"], 1, "{p}");
        assert_eq!(p["try"], k as u64 + 1, "strokes numbered in order: {p}");
        assert_eq!(p["max_tries"], 4, "{p}");
        let pf = &p["played_from"];
        assert!(pf.is_object(), "stroke {} without played_from: {p}", k + 1);
        let to_cup = pf["ball_to_cup_mm"].as_f64().unwrap();
        assert!(to_cup > 0.0 && to_cup < 8000.0, "{pf}");
        let base = pf["base_mm"].as_array().unwrap();
        let moved = base[0].as_f64().unwrap().hypot(base[1].as_f64().unwrap());
        if k == 0 {
            // The first stroke is the seed's, from where the hole began.
            assert!(moved < 1e-9, "{pf}");
            let d = to_cup / 25.4;
            assert!((d - 198.0).abs() < 6.0, "first stroke from {d:.1} in");
        } else {
            // Played from where the previous stroke stopped: the base drove there.
            assert!(moved > 100.0, "stroke {} not after a drive: {pf}", k + 1);
            let prev_rest = &putts[k - 1]["rest_mm"];
            assert!(prev_rest.is_object(), "{}", putts[k - 1]);
        }
    }
    // Every stroke but the last missed; the hole ended holed, at the stroke limit, or with a
    // hole-aborted record that names its reason.
    for p in &putts[..putts.len() - 1] {
        assert_eq!(p["holed"], false, "{p}");
    }
    let last = records.last().unwrap();
    let ended = match last["kind"].as_str().unwrap() {
        "putt" => last["holed"] == true || putts.len() == 4,
        "hole_aborted" => {
            let reason = last["reason"].as_str().unwrap();
            eprintln!("hole ended: {reason}: {}", last["message"]);
            ["left_green", "unreachable", "ball_lost", "ball_never_seen"].contains(&reason)
                && !last["message"].as_str().unwrap().is_empty()
        }
        other => panic!("unexpected record kind {other}"),
    };
    assert!(ended, "{last}");
}
