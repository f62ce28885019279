//! Issue 18, absurd values at the command line: `triangulate` printed inf/NaN or a point
//! 4,300 km away with exit 0, `calibrate cameras` accepted points 10¹² mm away, and a putter
//! table the arm cannot swing loaded and then failed every hole. Each is refused with the
//! reason and the README's exit code.
#![allow(clippy::unwrap_used)]

mod cli_fixture;

use calibration::synthetic::PaperRig;
use cli_fixture::{arnie, points_csv, text, write};

#[test]
fn calibrate_cameras_refuses_a_point_implausibly_far() {
    let dir = tempfile::tempdir().unwrap();
    let good = points_csv(&PaperRig::new());
    let mut lines: Vec<String> = good.lines().map(str::to_owned).collect();
    // Line 4: y 10^12 mm.
    let f: Vec<&str> = lines[3].split(',').collect();
    lines[3] = format!("{},{},1e12,{},{},{}", f[0], f[1], f[3], f[4], f[5]);
    let points = write(dir.path(), "points.csv", &(lines.join("\n") + "\n"));
    let out_path = dir.path().join("calibration.toml");
    let out = arnie(&[
        "calibrate",
        "cameras",
        "--points",
        &points,
        "--out",
        out_path.to_str().unwrap(),
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("line 4") && stderr.contains("y_mm") && stderr.contains("100 m"),
        "{stderr}"
    );
    assert!(!out_path.exists());
}

#[test]
fn triangulate_never_prints_inf_nan_or_a_point_thousands_of_km_away() {
    let truth = PaperRig::new();
    let dir = tempfile::tempdir().unwrap();
    let points = write(dir.path(), "points.csv", &points_csv(&truth));
    let cal = dir.path().join("calibration.toml");
    let cal_s = cal.to_str().unwrap();
    let out = arnie(&["calibrate", "cameras", "--points", &points, "--out", cal_s]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let p = nalgebra::Point3::new(0.0, 3000.0, 0.0);
    let (l, r) = (
        truth.left.observe(&p, 0.0).unwrap(),
        truth.right.observe(&p, 0.0).unwrap(),
    );
    let cases = [
        (
            format!("1e300,{},{},{}", l.1, r.0, r.1),
            &["outside any image"][..],
        ),
        // The right pixel where the left one is: zero disparity, the point at infinity (Kak
        // finds it thousands of km away; least squares finds the rays parallel).
        (
            format!("{},{},{},{}", l.0, l.1, l.0, l.1),
            &["farther than", "parallel rays"][..],
        ),
    ];
    for (row, why) in cases {
        let pairs = write(
            dir.path(),
            "pairs.csv",
            &format!("il,jl,ir,jr\n{},{},{},{}\n{row}\n", l.0, l.1, r.0, r.1),
        );
        for method in ["lsq", "kak"] {
            let out = arnie(&[
                "triangulate",
                "--calibration",
                cal_s,
                "--pairs",
                &pairs,
                "--method",
                method,
                "--epipolar",
            ]);
            let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
            assert_eq!(out.status.code(), Some(1), "{method} {row}: {stderr}");
            assert!(
                stderr.contains("line 3") && why.iter().any(|w| stderr.contains(w)),
                "{method} {row}: {stderr}"
            );
            let low = stdout.to_ascii_lowercase();
            assert!(!low.contains("inf") && !low.contains("nan"), "{stdout}");
            // The good pair before it was printed.
            assert_eq!(stdout.lines().count(), 2, "{stdout}");
        }
    }
}

#[test]
fn play_refuses_a_putter_table_the_arm_cannot_swing_before_the_first_hole() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = include_str!("../putter_table.toml");
    for (edit, why) in [
        (shipped.replace("speed = 252", "speed = 96"), "97..=255"),
        (shipped.replace("speed = 252", "speed = 0"), "97..=255"),
        (
            shipped.replace("max_distance_in = 339", "max_distance_in = 500"),
            "20..=280",
        ),
    ] {
        assert_ne!(edit, shipped, "edit did not apply");
        let table = write(dir.path(), "table.toml", &edit);
        let log = dir.path().join("putts.jsonl");
        let out = arnie(&[
            "play",
            "--holes",
            "1",
            "--sim-rig",
            "fast",
            "--table",
            &table,
            "--log",
            log.to_str().unwrap(),
        ]);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(why), "{stderr}");
        assert!(!text(&out.stdout).contains("hole   1"), "a hole was played");
    }
}
