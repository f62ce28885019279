//! Hardware in the loop: one full hole through `arnie play --rig`, with `firmware-sim` as a
//! separate process serving the arm and base controllers on pseudo-terminals and the rendered
//! cameras on its Unix socket. The cameras are calibrated beforehand, as on a real rig, from
//! known points projected through the simulator's cameras; the session itself only ever sees
//! the rig file and what comes over the wire and the socket.
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use firmware_sim::world::green::GreenConfig;
use firmware_sim::world::putter::PutterConfig;
use firmware_sim::world::robot::RobotConfig;
use firmware_sim::world::{World, WorldConfig};
use hil_tests::{arnie, binaries};

/// The world runs in real time (`--time-scale 1`), so the firmware's watchdog and link timers
/// see the host's keepalives as a real controller would. The simulator's ball return (the rig
/// file's `[feeder]`) puts the ball at address once the base has aimed.
#[test]
fn one_full_hole_through_arnie_play_rig() {
    let bins = binaries().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let socket = dir.path().join("cameras.sock");
    let seed = 3u64;
    let mut sim = Command::new(&bins.firmware_sim)
        .args(["--world", "--flat", "--world-seed", &seed.to_string()])
        .args(["--time-scale", "1", "--cup-distance-in", "150"])
        .arg("--cameras")
        .arg(&socket)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(sim.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let ports: serde_json::Value = serde_json::from_str(&line).unwrap();

    // The same world the binary built (`--flat`), for its cameras only: calibrate them from a
    // target field, as a surveyor would on the real rig.
    let world = World::new(WorldConfig {
        green: GreenConfig::flat(),
        putter: PutterConfig::default().ideal(),
        robot: RobotConfig::default().ideal(),
        ..WorldConfig::flat_ideal(seed)
    })
    .unwrap();
    let stereo = host::session::sim::calibrate_cameras(world.cameras(), 0.1, seed).unwrap();
    let calibration = dir.path().join("calibration.toml");
    stereo.save(&calibration).unwrap();

    let rig = dir.path().join("rig.toml");
    let s = |k: &str| ports[k].as_str().unwrap().to_string();
    std::fs::write(
        &rig,
        format!(
            "calibration = {cal:?}\n\n[arm]\nport = {arm:?}\n\n[base]\nport = {base:?}\n\n\
             [cameras.left]\nbackend = \"socket\"\npath = {cams:?}\n\n\
             [cameras.right]\nbackend = \"socket\"\npath = {cams:?}\n\n\
             [feeder]\nbackend = \"socket\"\npath = {cams:?}\n",
            cal = calibration.display().to_string(),
            arm = s("arm"),
            base = s("base"),
            cams = s("cameras"),
        ),
    )
    .unwrap();
    let log = dir.path().join("putts.jsonl");
    let out = arnie(
        &[
            "play",
            "--rig",
            rig.to_str().unwrap(),
            "--holes",
            "1",
            "--tries",
            "1",
            "--log",
            log.to_str().unwrap(),
        ],
        Duration::from_secs(120),
    )
    .unwrap();
    let _ = sim.kill();
    let _ = sim.wait();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}\n{stderr}");
    assert!(out.status.success(), "arnie play --rig failed: {stderr}");
    // One putt line, holed on the flat, noise-free green, and its log record.
    let putt = stdout
        .lines()
        .find(|l| l.starts_with("hole   1 try 1"))
        .unwrap();
    assert!(putt.contains("HOLED"), "{putt}");
    let records = std::fs::read_to_string(&log).unwrap();
    let rec: serde_json::Value = serde_json::from_str(records.lines().next().unwrap()).unwrap();
    assert_eq!(rec["kind"], "putt");
    assert_eq!(rec["holed"], true);
    // The tracked path came from the rendered frames, through the calibration: it starts near
    // the ball's address and ends at the cup, 150 in out.
    let path = rec["path"].as_array().unwrap();
    assert!(path.len() >= 8, "{} path samples", path.len());
    let d = rec["distance_in"].as_f64().unwrap();
    assert!((d - 150.0).abs() < 2.0, "measured D {d} in");
}
