//! A full putting motion and a base rotation through the real `arnie` binary against the
//! `firmware-sim` binary over pseudo-terminals, on a clean line and on a faulty one.
#![allow(clippy::unwrap_used)]

use std::time::Duration;

use hil_tests::{arnie, json, Sim};

const T: Duration = Duration::from_secs(30);

fn putting_motion(sim: &Sim) {
    let port = sim.arm.as_str();
    let home = json(&arnie(&["arm", "home", "--port", port], T).unwrap()).unwrap();
    assert_eq!(home["positions"], serde_json::json!([0, 0, 0, 0, 0, 0]));
    // Align the arm (base, shoulder, elbow), then the stroke: backswing speed 96 P = 60, hold
    // 1 s, swing −120 at speed 252.
    let align = json(
        &arnie(
            &[
                "arm", "step", "--port", port, "--speed", "200", "--", "40", "-25", "30", "0", "0",
                "0",
            ],
            T,
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(
        align["positions"],
        serde_json::json!([40, -25, 30, 0, 0, 0])
    );
    let t0 = std::time::Instant::now();
    let stroke = json(
        &arnie(
            &[
                "arm",
                "stroke",
                "--port",
                port,
                "--pitch",
                "60",
                "--speed",
                "252",
                "--hold-ms",
                "1000",
            ],
            T,
        )
        .unwrap(),
    )
    .unwrap();
    assert!(
        t0.elapsed() >= Duration::from_secs(1),
        "the hold was skipped"
    );
    assert_eq!(stroke["top"], serde_json::json!([40, -25, 30, 60, 60, 0]));
    assert_eq!(
        stroke["positions"],
        serde_json::json!([40, -25, 30, -60, -60, 0])
    );
    let s = json(&arnie(&["arm", "status", "--port", port], T).unwrap()).unwrap();
    assert_eq!(
        s["positions"],
        serde_json::json!([40, -25, 30, -60, -60, 0])
    );
    assert_eq!(s["fault"], serde_json::Value::Null);
    assert_eq!(s["moving"], false);
}

fn base_rotation(sim: &Sim) {
    let port = sim.base.as_str();
    let r = json(
        &arnie(
            &[
                "base",
                "rotate",
                "--port",
                port,
                "--angle-deg",
                "-12.5",
                "--speed-deg-s",
                "45",
            ],
            T,
        )
        .unwrap(),
    )
    .unwrap();
    let deg = r["heading_deg"].as_f64().unwrap();
    assert!((deg + 12.5).abs() < 0.01, "heading {deg}°");
    let t = json(
        &arnie(
            &["base", "translate", "--port", port, "--distance-mm", "150"],
            T,
        )
        .unwrap(),
    )
    .unwrap();
    assert!(
        (t["odometer_mm"].as_f64().unwrap() - 150.0).abs() < 0.2,
        "{t}"
    );
    let s = json(&arnie(&["base", "status", "--port", port], T).unwrap()).unwrap();
    assert!((s["heading_deg"].as_f64().unwrap() + 12.5).abs() < 0.01);
    assert_eq!(s["fault"], serde_json::Value::Null);
}

#[test]
fn putting_motion_and_base_rotation_on_a_clean_line() {
    let sim = Sim::start(&[]).unwrap();
    putting_motion(&sim);
    base_rotation(&sim);
}

#[test]
fn putting_motion_and_base_rotation_on_a_faulty_slow_line() {
    let sim = Sim::start(&[
        "--corrupt",
        "0.05",
        "--drop",
        "0.02",
        "--duplicate",
        "0.02",
        "--delay-ms",
        "3",
        "--baud",
        "115200",
        "--seed",
        "11",
    ])
    .unwrap();
    putting_motion(&sim);
    base_rotation(&sim);
}

#[test]
fn bad_arguments_and_missing_ports_are_configuration_errors() {
    let out = arnie(&["arm", "status", "--port", "/dev/arnie-no-such-port"], T).unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/dev/arnie-no-such-port"));
    let sim = Sim::start(&[]).unwrap();
    // A stroke beyond the backswing range is refused by the host before anything moves.
    arnie(&["arm", "home", "--port", &sim.arm], T).unwrap();
    let out = arnie(&["arm", "stroke", "--port", &sim.arm, "--pitch", "300"], T).unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("backswing"));
    let s = json(&arnie(&["arm", "status", "--port", &sim.arm], T).unwrap()).unwrap();
    assert_eq!(s["positions"], serde_json::json!([0, 0, 0, 0, 0, 0]));
    // The base on the arm's port is named as such.
    let out = arnie(&["base", "status", "--port", &sim.arm], T).unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("Arm"));
}

/// Issue 18: SIGTERM ended `arnie base` at once, with no Stop, and the base kept turning until
/// the firmware's watchdog. Now it sends Stop, the base halts where it is, and the job exits
/// 130 (interrupted).
#[test]
fn sigterm_mid_rotation_stops_the_base() {
    let sim = Sim::start(&[]).unwrap();
    let port = sim.base.as_str();
    let child = hil_tests::arnie_spawn(&[
        "base",
        "rotate",
        "--port",
        port,
        "--angle-deg",
        "90",
        "--speed-deg-s",
        "10",
    ])
    .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let killed = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let s = json(&arnie(&["base", "status", "--port", port], T).unwrap()).unwrap();
    assert_eq!(s["moving"], false, "{s}");
    assert_eq!(s["fault"], serde_json::Value::Null, "{s}");
    let deg = s["heading_deg"].as_f64().unwrap();
    assert!(deg > 0.0 && deg < 45.0, "the base turned on to {deg}°");
    // And it stays there: no motion continues after Stop.
    std::thread::sleep(Duration::from_millis(500));
    let again = json(&arnie(&["base", "status", "--port", port], T).unwrap()).unwrap();
    assert_eq!(again["heading_deg"], s["heading_deg"], "{again}");
}
