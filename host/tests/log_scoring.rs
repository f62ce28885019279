//! `arnie log stats` scores holes the way golf scores putting: putts to hole out and strokes
//! gained against the PGA Tour from each hole's starting distance, with holes that were not
//! holed out counted apart, on hand-made logs whose figures are worked out below.
#![allow(clippy::unwrap_used)]

mod log_fixture;

use host::putt_log::*;
use log_fixture::*;
use protocol::golf::MM_PER_IN;

const MM_PER_FT: f64 = 12.0 * MM_PER_IN;

/// A stroke of a played-out hole: the ball `start_ft` from the cup before it.
fn stroke(hole: u32, n: u32, start_ft: f64, holed: bool) -> PuttRecord {
    let mut r = putt("po", hole, n, start_ft * 12.0 + 12.0, holed, 60.0, 400.0);
    if let PuttEvent::Putt(p) = &mut r.event {
        p.max_tries = 6;
        p.played_from = Some(PlayedFrom {
            ball_to_cup_mm: start_ft * MM_PER_FT,
            ball_mm: [0.0, 0.0],
            base_mm: [0.0, -300.0],
            base_heading_rad: 0.0,
        });
    }
    r
}

/// Hole 1: one putt from 10 ft (tour 1.61: +0.61). Hole 2: two from 20 ft (1.87: −0.13).
/// Hole 3: three from 15 ft (1.78: −1.22). Hole 4: six strokes from 11 ft, none holed (the
/// stroke limit), the last leaving the ball 400 mm past (1.31 ft, tour 1.0031): 7.0031 putts to
/// hole out against the tour's 1.644 from 11 ft. Hole 5: a miss from 8 ft, then the ball left the green (aborted). Hole 6:
/// holed in three from 100 ft, beyond the tour's 90 ft table. Hole 7: one stroke and the log
/// ends.
fn played_out() -> Vec<PuttRecord> {
    let mut v = vec![
        stroke(1, 1, 10.0, true),
        stroke(2, 1, 20.0, false),
        stroke(2, 2, 2.0, true),
        stroke(3, 1, 15.0, false),
        stroke(3, 2, 5.0, false),
        stroke(3, 3, 1.5, true),
    ];
    for n in 1..=6 {
        v.push(stroke(4, n, 12.0 - f64::from(n), false));
    }
    v.push(stroke(5, 1, 8.0, false));
    v.push(aborted("po", 5, 2, AbortReason::Fault, Some(100.0)));
    v.push(stroke(6, 1, 100.0, false));
    v.push(stroke(6, 2, 10.0, false));
    v.push(stroke(6, 3, 1.0, true));
    v.push(stroke(7, 1, 14.0, false));
    v
}

fn stats(records: &[PuttRecord], json: bool) -> String {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    write_log(&log, records);
    let mut cmd = arnie();
    cmd.args(["log", "stats"]);
    if json {
        cmd.arg("--json");
    }
    let out = cmd.arg(&log).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn played_out_holes_are_scored_against_the_tour() {
    let v: serde_json::Value = serde_json::from_str(&stats(&played_out(), true)).unwrap();
    let sections = v["golf"]["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 1, "only play-out holes in this log");
    let s = &sections[0];
    assert_eq!(s["mode"], "play_out");
    let all = &s["all"];
    let near = |v: &serde_json::Value, want: f64| (v.as_f64().unwrap() - want).abs() < 1e-9;
    // Hole 4 picked up: its six strokes and the tour's putts from 400 mm.
    let left = 1.0 + 0.01 * (400.0 / MM_PER_FT - 1.0);
    let h4 = 6.0 + left;
    let tour11 = 1.61 + (1.78 - 1.61) / 5.0;
    assert_eq!(all["holes"], 4);
    assert_eq!(all["picked_up"], 1);
    assert!(near(&all["mean_putts"], (1.0 + 2.0 + 3.0 + h4) / 4.0));
    assert!(near(
        &all["tour_mean_putts"],
        (1.61 + 1.87 + 1.78 + tour11) / 4.0
    ));
    let gained = 0.61 - 0.13 - 1.22 + (tour11 - h4);
    assert!(near(&all["strokes_gained_total"], gained));
    assert!(near(&all["strokes_gained_per_hole"], gained / 4.0));
    // A hole picked up is no one-putt, and six strokes are a three-putt.
    assert!(near(&all["one_putt_rate"], 1.0 / 4.0));
    let one11 = 0.40 + (0.23 - 0.40) / 5.0;
    assert!(near(
        &all["tour_one_putt_rate"],
        (0.40 + 0.15 + 0.23 + one11) / 4.0
    ));
    assert!(near(&all["three_putt_rate"], 2.0 / 4.0));
    // Tour three-putts: 1 % from 10, 11 and 15 ft, 2 % from 20 ft.
    assert!(near(
        &all["tour_three_putt_rate"],
        (0.01 + 0.02 + 0.01 + (tour11 - 2.0 + one11)) / 4.0
    ));
    let ns = &s["not_scored"];
    assert_eq!(ns["limit_reached"], 0);
    assert_eq!(ns["aborted"], 1);
    assert_eq!(ns["unfinished"], 1);
    assert_eq!(ns["no_baseline"], 1);
    // By band: 10 ft opens the 10-15 band, 15 ft the 15-20 band, 20 ft the 20-30 band.
    let bands = s["bands"].as_array().unwrap();
    let band = |label: &str| bands.iter().find(|b| b["label"] == label).unwrap();
    assert_eq!(band("10-15 ft")["holes"], 2);
    assert!(near(
        &band("10-15 ft")["strokes_gained_per_hole"],
        (0.61 + tour11 - h4) / 2.0
    ));
    assert!(near(&band("15-20 ft")["strokes_gained_per_hole"], -1.22));
    assert!(near(&band("20-30 ft")["mean_putts"], 2.0));
    assert_eq!(band("6-10 ft")["holes"], 0);

    let text = stats(&played_out(), false);
    assert!(text.contains("golf scoring, play-out holes"), "{text}");
    assert!(
        text.contains(
            "all               4      14.0   3.25   1.73    -1.52     25%     29%     50%      1%"
        ),
        "{text}"
    );
    assert!(
        text.contains(
            "picked up at the stroke limit: 1, scored as the strokes played and the tour's putts \
             from where the ball was left"
        ),
        "{text}"
    );
    assert!(
        text.contains(
            "not holed out, not scored: 0 at the stroke limit with the ball not seen, 1 aborted, \
             1 unfinished; 1 holed beyond the tour's 90 ft table"
        ),
        "{text}"
    );
}

#[test]
fn ball_return_holes_are_scored_apart_from_the_ball_address() {
    // Ball-return holes start from the ball at address (2.5 in right, 300 mm ahead of the base)
    // to the cup: D = 130 in puts the cup 3302 mm ahead, the ball 3002.7 mm = 9.851 ft from it,
    // where the tour takes 1.56 + 0.851 × 0.05 = 1.6026 putts.
    let mut records = played_out();
    records.push(putt("br", 1, 1, 130.0, true, 0.0, 0.0));
    records.push(putt("br", 2, 1, 140.0, false, 100.0, 500.0));
    records.push(putt("br", 2, 2, 140.0, false, 100.0, 500.0));
    records.push(putt("br", 2, 3, 140.0, false, 100.0, 500.0));
    let v: serde_json::Value = serde_json::from_str(&stats(&records, true)).unwrap();
    let sections = v["golf"]["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 2);
    let br = &sections[1];
    assert_eq!(br["mode"], "ball_return");
    assert_eq!(br["all"]["holes"], 1);
    let start_ft = (63.5f64).hypot(130.0 * MM_PER_IN - 300.0) / MM_PER_FT;
    assert!((br["all"]["mean_start_ft"].as_f64().unwrap() - start_ft).abs() < 1e-9);
    let sg = br["all"]["strokes_gained_per_hole"].as_f64().unwrap();
    let tour = 1.56 + (start_ft - 9.0) * 0.05;
    assert!((sg - (tour - 1.0)).abs() < 1e-9, "{sg}");
    // Three tries without holing: the try limit, not scored.
    assert_eq!(br["not_scored"]["limit_reached"], 1);
    // The play-out section is unchanged by the other session's holes.
    assert_eq!(sections[0]["all"]["holes"], 4);
}
