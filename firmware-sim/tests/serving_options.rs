//! Issue 18: `firmware-sim --time-scale 200` wrote a rig file `arnie` refuses, and
//! `--cup-distance-in 0` or `1e9` were accepted. The world's options are checked against the
//! rig file's bounds and a plausible putt before anything is bound or written.
#![allow(clippy::unwrap_used)]

use firmware_sim::world::serving::{check, start, Options, ServingError};

fn options() -> Options {
    Options {
        seed: 1,
        flat: true,
        time_scale: 1.0,
        cameras: None,
        cup_distance_in: 170.0,
        cup_bearing_deg: 0.0,
    }
}

#[test]
fn options_outside_what_the_rig_file_and_a_green_allow_are_refused() {
    assert!(check(&options()).is_ok());
    for t in [20.0, 4.0, 0.5] {
        assert!(
            check(&Options {
                time_scale: t,
                ..options()
            })
            .is_ok(),
            "{t}"
        );
    }
    for t in [200.0, 20.5, 0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = check(&Options {
            time_scale: t,
            ..options()
        })
        .unwrap_err();
        assert!(matches!(e, ServingError::TimeScale(_)), "{t}: {e}");
        assert!(e.to_string().contains("(0, 20]"), "{e}");
    }
    for d in [12.0, 600.0] {
        assert!(
            check(&Options {
                cup_distance_in: d,
                ..options()
            })
            .is_ok(),
            "{d}"
        );
    }
    for d in [0.0, 11.9, 600.5, 1e9, -5.0, f64::NAN] {
        let e = check(&Options {
            cup_distance_in: d,
            ..options()
        })
        .unwrap_err();
        assert!(matches!(e, ServingError::CupDistance(_)), "{d}: {e}");
        assert!(e.to_string().contains("12..=600 in"), "{e}");
    }
    for b in [91.0, -1e9, f64::NAN] {
        let e = check(&Options {
            cup_bearing_deg: b,
            ..options()
        })
        .unwrap_err();
        assert!(matches!(e, ServingError::CupBearing(_)), "{b}: {e}");
    }
}

#[test]
fn start_refuses_before_binding_the_camera_socket() {
    let dir = tempfile::tempdir().unwrap();
    let sock = dir.path().join("cameras.sock");
    let e = start(&Options {
        time_scale: 200.0,
        cameras: Some(sock.clone()),
        ..options()
    })
    .unwrap_err();
    assert!(matches!(e, ServingError::TimeScale(_)), "{e}");
    assert!(
        !sock.exists(),
        "the socket was bound before the options were checked"
    );
}
