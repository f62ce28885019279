//! `arnie detect cup|ball|bench` as an operator runs it.

#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

use host::vision::synth::{Ellipse, Lighting, Scene};
use host::vision::BALL_LEVEL;

fn arnie(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_arnie"))
        .args(args)
        .output()
        .expect("run arnie")
}

fn write_scene(dir: &Path, name: &str, cup: Option<Ellipse>, ball: Option<Ellipse>) -> String {
    let mut s = Scene::green(11, Lighting::AFTERNOON);
    s.cup = cup;
    s.balls.extend(ball);
    let p = dir.join(name);
    s.render().save_png(&p).unwrap();
    p.display().to_string()
}

/// A cup of the size the default camera geometry expects on row 300.
fn cup() -> Ellipse {
    let e = host::vision::CameraGeometry::default()
        .expected_at_row(300.3, 640, 480)
        .unwrap();
    Ellipse {
        ci: 250.4,
        cj: 300.3,
        a: 0.5 * e.width_px,
        b: 0.5 * e.height_px,
    }
}

#[test]
fn detect_cup_prints_json_per_frame_and_fails_without_a_cup() {
    let dir = tempfile::tempdir().unwrap();
    let a = write_scene(dir.path(), "a.png", Some(cup()), None);
    let out = arnie(&["detect", "cup", &a]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    for key in [
        "threshold",
        "centroid_i",
        "centroid_j",
        "area_px",
        "perimeter_px",
    ] {
        assert!(v.get(key).is_some(), "{key} missing in {v}");
    }
    assert!(
        (v["centroid_i"].as_f64().unwrap() - cup().ci).abs() < 0.25,
        "{v}"
    );
    assert!(
        (v["centroid_j"].as_f64().unwrap() - cup().cj).abs() < 0.25,
        "{v}"
    );

    let b = write_scene(dir.path(), "b.png", None, None);
    let out = arnie(&["detect", "cup", &a, &b]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no cup found"));
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
}

#[test]
fn detect_ball_and_bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let ball = Ellipse {
        ci: 400.0,
        cj: 200.0,
        a: 8.0,
        b: 8.0,
    };
    let p = write_scene(dir.path(), "ball.png", None, Some(ball));
    let out = arnie(&["detect", "ball", &p]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8(out.stdout).unwrap().trim()).unwrap();
    assert_eq!(v["threshold"], BALL_LEVEL);
    assert!((v["centroid_i"].as_f64().unwrap() - 400.0).abs() < 0.2);

    let junk = dir.path().join("junk.png");
    std::fs::write(&junk, b"not a png").unwrap();
    let out = arnie(&["detect", "cup", junk.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("junk.png"));
}

#[test]
fn detect_bench_reports_a_median() {
    let dir = tempfile::tempdir().unwrap();
    write_scene(dir.path(), "a.png", Some(cup()), None);
    write_scene(dir.path(), "b.png", None, None);
    let out = arnie(&[
        "detect",
        "bench",
        dir.path().to_str().unwrap(),
        "--passes",
        "3",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("2 frames (1 with a cup found)"), "{text}");
    assert!(text.contains("µs per frame"), "{text}");
    let empty = tempfile::tempdir().unwrap();
    let out = arnie(&["detect", "bench", empty.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
}

/// Issue 18: `detect bench --passes 4294967295` aborted allocating the timings. The count is
/// bounded by clap: usage error, exit 2, naming the range.
#[test]
fn detect_bench_passes_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    write_scene(dir.path(), "a.png", Some(cup()), None);
    for passes in ["4294967295", "10001", "0"] {
        let out = arnie(&[
            "detect",
            "bench",
            dir.path().to_str().unwrap(),
            "--passes",
            passes,
        ]);
        assert_eq!(out.status.code(), Some(2), "--passes {passes}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("1..=10000"), "--passes {passes}: {err}");
    }
}
