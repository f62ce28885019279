//! The one capture path: the 8-snap bit-masked sequence on two simulated cameras in virtual
//! time, decoded back to the ball of every snap exactly, overlapping balls included.

#![allow(clippy::unwrap_used)]

use std::time::Duration;

use host::capture::{
    CaptureError, CapturePath, CaptureTiming, FnCamera, FrameBuffer, GreyFrame, Side, VirtualClock,
};
use host::clock::Clock;
use host::vision::{binarise_bright, find_ball, BALL_LEVEL};

const W: u32 = 640;
const H: u32 = 480;

/// Where the ball is in each camera at time t: rolling up the image from just below the frame,
/// slowing to rest at t = 1.5 s. The right camera sees it 40 px to the left.
fn ball_at(t: Duration, side: Side) -> (f64, f64) {
    let s = t.as_secs_f64().min(1.5);
    let travel = 300.0 * (1.0 - (1.0 - s / 1.5).powi(2));
    let i = 330.0 + 0.2 * travel - if side == Side::Right { 40.0 } else { 0.0 };
    (i, 490.0 - travel)
}

/// Textured green below 250 with a white ball of radius 9 px (and an anti-aliased rim at
/// 240–252 so the > 250 cut actually matters).
fn render(t: Duration, side: Side) -> GreyFrame {
    let (bi, bj) = ball_at(t, side);
    let mut px = vec![0u8; (W * H) as usize];
    for j in 0..H {
        for i in 0..W {
            let r = (i as f64 - bi).hypot(j as f64 - bj);
            let green = 60 + ((i * 7 + j * 13 + (i * j) % 17) % 150) as u8;
            px[(j * W + i) as usize] = if r <= 9.0 {
                255
            } else if r <= 10.0 {
                (240.0 + 12.0 * (10.0 - r)) as u8
            } else {
                green
            };
        }
    }
    GreyFrame::from_pixels(W, H, px).unwrap()
}

fn path(clock: &VirtualClock, timing: CaptureTiming) -> CapturePath {
    let period = Duration::from_micros(33_333);
    let left = FnCamera::new("left", clock.clone(), period, Duration::ZERO, move |t| {
        Ok(render(t, Side::Left))
    });
    let right = FnCamera::new(
        "right",
        clock.clone(),
        period,
        Duration::from_micros(11_000),
        move |t| Ok(render(t, Side::Right)),
    );
    CapturePath::new(Box::new(left), Box::new(right), W, H, timing)
}

#[test]
fn frame_buffer_writes_only_unmasked_bits() {
    let mut fb = FrameBuffer::new(2, 1);
    let a = GreyFrame::from_pixels(2, 1, vec![0xFF, 0x00]).unwrap();
    fb.write(&a, Side::Left).unwrap();
    assert_eq!(fb.pixels(), &[0xFF, 0x00]);
    fb.vmask(0x0F);
    let b = GreyFrame::from_pixels(2, 1, vec![0x00, 0xFF]).unwrap();
    fb.write(&b, Side::Right).unwrap();
    assert_eq!(fb.pixels(), &[0x0F, 0xF0]);
    let wrong = GreyFrame::filled(3, 1, 0).unwrap();
    assert!(matches!(
        fb.write(&wrong, Side::Left),
        Err(CaptureError::FrameMismatch { .. })
    ));
}

#[test]
fn eight_snaps_decode_to_the_eight_balls_exactly() {
    let mut clock = VirtualClock::new();
    let timing = CaptureTiming::default();
    let mut cap = path(&clock, timing.clone());
    let trig = cap.wait_for_trigger(&mut clock).unwrap();
    assert!(trig.columns.0 <= 330 && trig.columns.1 >= 330, "{trig:?}");
    let snaps = cap.track_sequence(&mut clock).unwrap();
    let decoded = snaps.decode(timing.ball_min_area_px);

    let mut overlaps = 0;
    for (k, s) in decoded.iter().enumerate() {
        let rec = snaps.snaps[k];
        assert_eq!(rec.index as usize, k);
        assert_eq!(rec.mask as u16, (1u16 << k) - 1);
        assert_eq!(rec.side, if k % 2 == 0 { Side::Left } else { Side::Right });
        assert_eq!((s.side, s.t), (rec.side, rec.t));
        // The frame that camera delivered at that time, binarised on its own.
        let alone = binarise_bright(&render(rec.t, rec.side), BALL_LEVEL);
        for (n, &p) in alone.pixels().iter().enumerate() {
            let bit = snaps.buffer.pixels()[n] >> k & 1;
            assert_eq!(bit == 1, p == 255, "snap {k}, pixel {n}");
        }
        let want = find_ball(&render(rec.t, rec.side), timing.ball_min_area_px).unwrap();
        let got = s.ball.clone().expect("ball decoded");
        assert_eq!(got, want, "snap {k}");
        let (ti, tj) = ball_at(rec.t, rec.side);
        if tj + 10.0 < H as f64 {
            // Wholly in view: the centroid is the disc's centre, up to the digitisation of a
            // 9 px disc.
            let e = (got.centroid_i - ti).hypot(got.centroid_j - tj);
            assert!(e < 0.2, "snap {k}: {e} px from the disc centre");
        }
        if k >= 2 {
            let prev = ball_at(snaps.snaps[k - 2].t, rec.side);
            if (prev.0 - ti).hypot(prev.1 - tj) < 18.0 {
                overlaps += 1;
            }
        }
    }
    // The last snaps of each camera see the ball at rest on top of each other, and the first
    // ones overlap too: the test exercises overlapping balls.
    assert!(overlaps >= 2, "only {overlaps} overlapping pairs");

    // Timing: camera-switch and mask lags between snaps, the 4 s rest wait after snap 5.
    let t: Vec<Duration> = snaps.snaps.iter().map(|s| s.t).collect();
    for k in 1..8 {
        assert!(
            t[k] >= t[k - 1] + timing.camera_switch_lag + timing.vmask_lag,
            "{k}: {t:?}"
        );
    }
    assert!(t[6] - t[5] >= timing.rest_wait);
    assert!(t[5] - t[0] < Duration::from_millis(400), "{t:?}");
    assert!(clock.now() >= t[7]);
}

#[test]
fn the_trigger_gives_up_after_its_timeout() {
    let mut clock = VirtualClock::new();
    let timing = CaptureTiming {
        trigger_timeout: Duration::from_secs(2),
        ..CaptureTiming::default()
    };
    let frame = GreyFrame::filled(W, H, 120).unwrap();
    let f2 = frame.clone();
    let left = FnCamera::new(
        "left",
        clock.clone(),
        Duration::from_millis(40),
        Duration::ZERO,
        move |_| Ok(frame.clone()),
    );
    let right = FnCamera::new(
        "right",
        clock.clone(),
        Duration::from_millis(40),
        Duration::ZERO,
        move |_| Ok(f2.clone()),
    );
    let mut cap = CapturePath::new(Box::new(left), Box::new(right), W, H, timing);
    match cap.wait_for_trigger(&mut clock) {
        Err(CaptureError::TriggerTimeout { waited }) => {
            assert!(waited >= Duration::from_secs(2) && waited < Duration::from_millis(2100))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn grab_returns_a_grey_frame_through_the_buffer() {
    let mut clock = VirtualClock::new();
    let mut cap = path(&clock, CaptureTiming::default());
    let a = cap.grab(Side::Right, &mut clock).unwrap();
    assert_eq!(a.frame, render(a.t, Side::Right));
    assert_eq!(cap.buffer().pixels(), a.frame.pixels());
    assert!(a.t >= CaptureTiming::default().camera_switch_lag);
    let b = cap.grab(Side::Left, &mut clock).unwrap();
    assert!(b.t > a.t);
}
