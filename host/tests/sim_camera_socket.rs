//! The camera socket: frames served by `firmware_sim::world::socket` and read by the host's
//! socket camera backend are the world's frames, in order, with their world timestamps.
#![cfg(feature = "sim")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::{Arc, Mutex};
use std::time::Duration;

use firmware_sim::world::render::Renderer;
use firmware_sim::world::socket::{CameraServer, SharedWorldCameras};
use host::capture::socket::SocketCamera;
use host::capture::{Camera, Side};
use host::sim::engine::{World, WorldConfig};

#[test]
fn socket_frames_are_the_worlds_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cameras.sock");
    let mut world = World::new(WorldConfig::default()).unwrap();
    world.set_cup_from_robot(4_000.0, 0.0).unwrap();
    let reference = world.clone();
    let shared = Arc::new(Mutex::new(world));
    let server =
        CameraServer::bind(&path, Arc::new(SharedWorldCameras::new(shared.clone()))).unwrap();
    // The world's own loop: 2 ms of world time per 0.2 ms of wall time.
    let runner = {
        let shared = shared.clone();
        std::thread::spawn(move || {
            for _ in 0..2_000 {
                shared.lock().unwrap().advance_by(2_000);
                std::thread::sleep(Duration::from_micros(200));
            }
        })
    };
    let mut left = SocketCamera::connect(&path, Side::Left, Duration::from_secs(10)).unwrap();
    let mut right = SocketCamera::connect(&path, Side::Right, Duration::from_secs(10)).unwrap();
    let a = left.next_frame().unwrap();
    let b = left.next_frame().unwrap();
    let c = right.next_frame().unwrap();
    assert!(b.t > a.t);
    // Frames keep the camera's 30 fps clock; a reader slower than the world (this one runs at
    // ten times real time, and the frames are drawn while it runs on) skips frames, as it
    // would on a real camera.
    let gap = (b.t - a.t).as_micros() as f64;
    let frames = (gap / 33_333.333).round();
    assert!(
        frames >= 1.0 && (gap - frames * 33_333.333).abs() <= 1.0,
        "frames {gap} µs apart"
    );
    // Nothing moves in this world, so a frame is a function of its time alone.
    let mut check = reference.clone();
    let mut renderer = Renderer::new(&check);
    for (f, side) in [(&a, Side::Left), (&c, Side::Right)] {
        check.advance_to(f.t.as_micros() as u64);
        let want = renderer.render(&check, side);
        assert!(
            f.frame.pixels() == &want.pixels[..],
            "{side:?} frame differs"
        );
    }
    runner.join().unwrap();
    drop(server);
    assert!(!path.exists(), "socket file removed when the server stops");
}

#[test]
fn a_missing_socket_is_a_clear_error() {
    let err = SocketCamera::connect(
        std::path::Path::new("/nonexistent/arnie-cameras.sock"),
        Side::Left,
        Duration::from_secs(1),
    )
    .unwrap_err();
    assert!(err.to_string().contains("camera socket"), "{err}");
}
