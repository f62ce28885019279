//! The cup from any mount, in any light, in grey and colour frames of two sizes, with and
//! without the true camera as a calibration: frames from the ground-plane generator
//! (`host::vision::ground`), whose truth is the area centroid of the projected hole.
//!
//! The suite runs a modest sample; the full set (8 mounts × 4 lights × shadow or not × 2 sizes
//! × grey and colour × distances 1–8 m, and bare greens) with its table by mount and distance:
//! `cargo test --release -p host --test vision_any_mount -- --ignored --nocapture`.

#![allow(clippy::unwrap_used)]

use host::vision::ground::{scene, Extras, Light, Mount, PinholeCamera};
use host::vision::{CameraGeometry, CupFinder, CupFinderConfig, ExpectedSizes};

/// Heights 0.3–2 m, tilts 5–35°, roll within ±5°: each sees the green from about 1 m out.
const MOUNTS: [Mount; 8] = [
    Mount {
        height_mm: 550.0,
        tilt_deg: 16.0,
        roll_deg: 0.0,
    },
    Mount {
        height_mm: 300.0,
        tilt_deg: 8.0,
        roll_deg: 2.0,
    },
    Mount {
        height_mm: 400.0,
        tilt_deg: 5.0,
        roll_deg: -4.0,
    },
    Mount {
        height_mm: 800.0,
        tilt_deg: 22.0,
        roll_deg: 3.0,
    },
    Mount {
        height_mm: 1000.0,
        tilt_deg: 14.0,
        roll_deg: -2.0,
    },
    Mount {
        height_mm: 1200.0,
        tilt_deg: 30.0,
        roll_deg: 5.0,
    },
    Mount {
        height_mm: 1600.0,
        tilt_deg: 24.0,
        roll_deg: -5.0,
    },
    Mount {
        height_mm: 2000.0,
        tilt_deg: 35.0,
        roll_deg: 1.0,
    },
];

const DISTANCES_MM: [f64; 8] = [
    1000.0, 1500.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 8000.0,
];

/// One frame's outcome.
#[derive(Debug, Clone)]
struct Outcome {
    mount: usize,
    d_mm: Option<f64>,
    /// Error of the centroid, px; None = missed (or, without a cup, correctly none).
    err: Option<f64>,
    /// A cup reported where there is none, or far from the true one.
    false_cup: bool,
}

/// The finder with the true camera as its calibration.
fn calibrated(cam: &PinholeCamera) -> CupFinder {
    let config = CupFinderConfig::default();
    let g = CameraGeometry {
        min_distance_mm: 800.0,
        max_distance_mm: 10_000.0,
        ..config.geometry.clone()
    };
    let sizes = ExpectedSizes::from_camera(&cam.calibrated(), &g, cam.width, cam.height);
    CupFinder::with_sizes(config, sizes)
}

struct Case {
    mount: usize,
    light: Light,
    shadow: bool,
    size: (u32, u32),
    colour: bool,
    d_mm: Option<f64>,
    seed: u64,
}

/// What every frame of the set holds besides the cup: six leaves and ball marks, two glare
/// patches, σ = 6 sensor noise, and a hard shadow edge or not.
fn set_extras(shadow: bool) -> Extras {
    Extras {
        shadow,
        distractors: 6,
        glare: 2,
        noise_sigma: 6.0,
    }
}

/// Render one case and run the finder without and with the true camera on the same frame.
fn run(case: &Case) -> Option<[Outcome; 2]> {
    let cam = PinholeCamera::new(case.size.0, case.size.1, MOUNTS[case.mount]);
    let extras = set_extras(case.shadow);
    let s = scene(cam, case.light, case.seed, case.d_mm, extras)?;
    let r = s.render(case.colour);
    if case.d_mm.is_some() && r.truth.is_none() {
        return None;
    }
    let judge = |finder: CupFinder, path: &str| {
        let search = finder.search(&r.grey);
        let found = search.cup.clone();
        let (err, false_cup) = match (r.truth, &found) {
            (Some((ti, tj, _)), Some(c)) => {
                let e = (c.centroid_i - ti).hypot(c.centroid_j - tj);
                if e > 3.0 {
                    (None, true)
                } else {
                    (Some(e), false)
                }
            }
            (Some(_), None) => (None, false),
            (None, Some(_)) => (None, true),
            (None, None) => (None, false),
        };
        if false_cup || (case.d_mm.is_some() && err.is_none()) {
            eprintln!(
                "{path}: mount {} {} shadow {} {:?} colour {} d {:?} seed {}: truth {:?}, found {:?}",
                case.mount,
                case.light.name,
                case.shadow,
                case.size,
                case.colour,
                case.d_mm,
                case.seed,
                r.truth,
                found
            );
            if let Some((ti, tj, _)) = r.truth {
                for rej in &search.rejected {
                    let g = rej.region;
                    if (g.i0 as f64) < ti + 20.0
                        && (g.i1 as f64) > ti - 20.0
                        && (g.j0 as f64) < tj + 20.0
                        && (g.j1 as f64) > tj - 20.0
                    {
                        eprintln!("    rejected near the cup: {rej:?}");
                    }
                }
            }
        }
        Outcome {
            mount: case.mount,
            d_mm: case.d_mm,
            err,
            false_cup,
        }
    };
    Some([
        judge(CupFinder::any_mount(), "without"),
        judge(calibrated(&cam), "with"),
    ])
}

fn cases(full: bool) -> Vec<Case> {
    let mut v = Vec::new();
    let mut seed = 1u64;
    let sizes = [(640, 480), (1280, 720)];
    for (mi, _) in MOUNTS.iter().enumerate() {
        for (li, light) in Light::ALL.iter().enumerate() {
            for shadow in [false, true] {
                for (si, &size) in sizes.iter().enumerate() {
                    for colour in [false, true] {
                        let ds: Vec<Option<f64>> = if full {
                            DISTANCES_MM
                                .iter()
                                .map(|&d| Some(d))
                                .chain([None])
                                .collect()
                        } else {
                            // A spread sample: one distance per case, rotating, and a few bare.
                            let k = mi + 3 * li + 5 * usize::from(shadow) + 7 * si;
                            if k.is_multiple_of(3) && !colour {
                                vec![None]
                            } else {
                                vec![Some(DISTANCES_MM[k % 7])]
                            }
                        };
                        if !full
                            && (mi * 5
                                + li * 3
                                + si * 7
                                + usize::from(colour) * 2
                                + usize::from(shadow) * 11)
                                % 16
                                != 0
                        {
                            continue;
                        }
                        for d_mm in ds {
                            seed += 1;
                            v.push(Case {
                                mount: mi,
                                light: *light,
                                shadow,
                                size,
                                colour,
                                d_mm,
                                seed,
                            });
                        }
                    }
                }
            }
        }
    }
    v
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Checks: no false cups anywhere, no missed cup up to 6 m, median error under 0.25 px.
fn check(outcomes: &[Outcome], what: &str) {
    let false_cups: Vec<_> = outcomes.iter().filter(|o| o.false_cup).collect();
    assert!(false_cups.is_empty(), "{what}: false cups {false_cups:?}");
    let missed: Vec<_> = outcomes
        .iter()
        .filter(|o| o.d_mm.is_some_and(|d| d <= 6000.0) && o.err.is_none())
        .collect();
    assert!(missed.is_empty(), "{what}: missed {missed:?}");
    let errs: Vec<f64> = outcomes.iter().filter_map(|o| o.err).collect();
    let m = median(errs);
    assert!(m < 0.25, "{what}: median error {m:.3} px");
}

#[test]
fn any_mount_sample_without_and_with_calibration() {
    let cs = cases(false);
    assert!(cs.len() >= 16, "{}", cs.len());
    let both: Vec<[Outcome; 2]> = cs.iter().filter_map(run).collect();
    assert!(
        both.len() >= 10,
        "only {} of the sample in view",
        both.len()
    );
    let without: Vec<Outcome> = both.iter().map(|b| b[0].clone()).collect();
    let with: Vec<Outcome> = both.iter().map(|b| b[1].clone()).collect();
    check(&without, "without calibration");
    check(&with, "with the true camera");
}

/// Frames smaller than any camera's, odd sizes and one-row frames: an answer, never a panic.
#[test]
fn tiny_and_odd_frames_get_an_answer() {
    let finders = [CupFinder::any_mount(), CupFinder::default()];
    for &(w, h) in &[
        (1, 1),
        (2, 3),
        (7, 5),
        (33, 1),
        (1, 40),
        (31, 17),
        (321, 239),
        (641, 481),
    ] {
        for f in &finders {
            for fill in [0u8, 128, 255] {
                let frame = host::capture::GreyFrame::filled(w, h, fill).unwrap();
                let s = f.search(&frame);
                assert!(s.cup.is_none(), "{w}x{h} filled {fill}: {:?}", s.cup);
            }
            // Noise of every level.
            let px: Vec<u8> = (0..w * h)
                .map(|k| (k.wrapping_mul(2_654_435_761) >> 13) as u8)
                .collect();
            let frame = host::capture::GreyFrame::from_pixels(w, h, px).unwrap();
            let _ = f.search(&frame);
        }
    }
}

#[test]
#[ignore = "the full frame set takes minutes; run with: cargo test --release -p host --test vision_any_mount -- --ignored --nocapture"]
fn any_mount_full_set_with_table() {
    let cs = cases(true);
    let both: Vec<[Outcome; 2]> = cs.iter().filter_map(run).collect();
    for (k, what) in [(0, "without calibration"), (1, "with the true camera")] {
        let outs: Vec<Outcome> = both.iter().map(|b| b[k].clone()).collect();
        println!("\n{what}: {} frames", outs.len());
        print!("{:>22}", "mount \\ distance m");
        for d in DISTANCES_MM {
            print!(" {:>11.1}", d / 1000.0);
        }
        println!(" {:>7}", "bare");
        for (mi, m) in MOUNTS.iter().enumerate() {
            print!(
                "{:>22}",
                format!(
                    "{:.2} m {:.0}° r{:+.0}°",
                    m.height_mm / 1000.0,
                    m.tilt_deg,
                    m.roll_deg
                )
            );
            for d in DISTANCES_MM {
                let o: Vec<_> = outs
                    .iter()
                    .filter(|o| o.mount == mi && o.d_mm == Some(d))
                    .collect();
                if o.is_empty() {
                    print!(" {:>11}", "-");
                    continue;
                }
                let found: Vec<f64> = o.iter().filter_map(|o| o.err).collect();
                print!(
                    " {:>11}",
                    format!("{}/{} {:.2}", found.len(), o.len(), median(found.clone()))
                );
            }
            let bare: Vec<_> = outs
                .iter()
                .filter(|o| o.mount == mi && o.d_mm.is_none())
                .collect();
            let fp = bare.iter().filter(|o| o.false_cup).count();
            println!(" {:>7}", format!("{fp}/{}", bare.len()));
        }
        let errs: Vec<f64> = outs.iter().filter_map(|o| o.err).collect();
        let fc = outs.iter().filter(|o| o.false_cup).count();
        let miss6 = outs
            .iter()
            .filter(|o| o.d_mm.is_some_and(|d| d <= 6000.0) && o.err.is_none())
            .count();
        println!(
            "median error {:.3} px over {} cups found; {} false cups; {} missed up to 6 m",
            median(errs),
            outs.iter().filter(|o| o.err.is_some()).count(),
            fc,
            miss6
        );
    }
    // With the calibration first: a failure without one does not hide how the calibrated
    // finder did.
    for (k, what) in [(1, "with"), (0, "without")] {
        let outs: Vec<Outcome> = both.iter().map(|b| b[k].clone()).collect();
        check(&outs, what);
    }
}

/// A cup 1.6 px tall 6 m from a 0.30 m mount, half in a hard shadow (an oblique edge across
/// it): one level from the shaded green keeps only the shaded two thirds of it, which is
/// narrower than the calibration expects; cut again column by column it is found whole.
#[test]
fn a_thin_cup_cut_by_a_shadow_edge_is_found_whole() {
    let cam = PinholeCamera::new(1280, 720, MOUNTS[1]);
    let extras = set_extras(true);
    let s = scene(cam, Light::MORNING, 350, Some(6000.0), extras).unwrap();
    let r = s.render(false);
    let (ti, tj, _) = r.truth.unwrap();
    let cup = calibrated(&cam).find(&r.grey).expect("the cup");
    let exp = cup.expected.unwrap();
    assert!(exp.height_px < 2.0, "{exp:?}");
    assert!(f64::from(cup.bbox.width()) >= 0.8 * exp.width_px, "{cup:?}");
    let e = (cup.centroid_i - ti).hypot(cup.centroid_j - tj);
    assert!(e < 2.0, "error {e:.2} px: {cup:?}");
}

/// A frame of the set with a shadow's edge across the green and a cup `d_mm` away: its
/// camera, the frame, and the true centroid.
fn shadowed(
    (w, h): (u32, u32),
    mount: usize,
    light: Light,
    seed: u64,
    d_mm: f64,
    colour: bool,
) -> (PinholeCamera, host::capture::GreyFrame, (f64, f64)) {
    let cam = PinholeCamera::new(w, h, MOUNTS[mount]);
    let r = scene(cam, light, seed, Some(d_mm), set_extras(true))
        .unwrap()
        .render(colour);
    let (ti, tj, _) = r.truth.unwrap();
    (cam, r.grey, (ti, tj))
}

/// The cup each finder finds in `grey`, without and with `cam` as the calibration, with which.
fn found_both(
    cam: &PinholeCamera,
    grey: &host::capture::GreyFrame,
) -> [(&'static str, host::vision::CupDetection); 2] {
    [
        ("without", CupFinder::any_mount()),
        ("with", calibrated(cam)),
    ]
    .map(|(what, finder)| (what, finder.find(grey).expect(what)))
}

/// How far a cup's centroid is from the truth, px.
fn off(cup: &host::vision::CupDetection, (ti, tj): (f64, f64)) -> f64 {
    (cup.centroid_i - ti).hypot(cup.centroid_j - tj)
}

/// A cup partly in a shadow, 1.3 px tall 6 m from a 0.30 m mount, with a sunlit part as pale as
/// 0.7 of its green: the calibrated finder takes the part it can see, narrower than expected
/// at its row but as wide as a thin cup keeps, and the finder without a calibration finds it
/// too (a calibration never finds fewer cups than none). The centroid lies about a pixel from
/// the whole cup's (the frame set judges a cup found within 3 px).
#[test]
fn a_cup_half_in_shadow_is_found_with_the_calibration_too() {
    let (cam, grey, truth) = shadowed((640, 480), 1, Light::OVERCAST, 485, 6000.0, true);
    let cup = calibrated(&cam).find(&grey).expect("the cup");
    assert!(off(&cup, truth) < 1.5, "{cup:?}");
    let without = CupFinder::any_mount()
        .find(&grey)
        .expect("the cup from any mount");
    assert!(off(&without, truth) < 1.5, "{without:?}");
}

/// A cup 2 px tall 8 m from a 0.40 m mount rolled 4°, crossed by a steep shadow edge: its
/// sunlit part lies on the row above its shaded part. One level keeps only the shaded part
/// (5 px from the whole cup's centroid); the column-by-column cut, which may use the row on
/// either side of that part's, takes it whole, with and without a calibration.
#[test]
fn a_cup_whose_sunlit_part_is_a_row_above_its_shaded_part_is_found_whole() {
    let (cam, grey, truth) = shadowed((1280, 720), 2, Light::MORNING, 648, 8000.0, true);
    for (what, cup) in found_both(&cam, &grey) {
        assert!(cup.bbox.height() >= 2, "{what}: {cup:?}");
        assert!(off(&cup, truth) < 0.5, "{what}: {cup:?}");
    }
}

/// A cup 1.2 px tall 5 m from a 0.30 m mount in overcast light, beside a shadow's edge: under
/// the level the expected sizes cut it at, it merges with the shade into a blob four rows tall,
/// refused as too tall. The pass as from any mount cuts the cup out of that blob, and the
/// calibrated finder takes it: a refusal of a blob taller than the cup is not the cup's.
#[test]
fn a_cup_merged_into_a_taller_blob_under_the_sized_level_is_found_with_the_calibration() {
    let (cam, grey, truth) = shadowed((640, 480), 1, Light::OVERCAST, 475, 5000.0, false);
    let (ti, tj) = truth;
    let search = calibrated(&cam).search(&grey);
    let cup = search.cup.clone().expect("the cup");
    assert!(
        search.rejected.iter().any(|rej| matches!(
            rej.reason,
            host::vision::Rejection::Height { height_px, .. } if height_px > cup.bbox.height()
        ) && rej.region.contains(ti as u32, tj as u32)),
        "{:?}",
        search.rejected
    );
    assert!(off(&cup, truth) < 1.0, "{cup:?}");
}

/// A cup 0.8 px tall 6 m from a 0.30 m mount in morning light, on the very row a shadow's
/// edge runs along: its row is half-lit, twice as bright as the shade under it, so one level
/// read from the shade, or cut column by column, keeps only the core's third of its width.
/// Cut against its own row's green it is found whole, with and without a calibration.
#[test]
fn a_thin_cup_on_the_row_a_shadow_runs_along_is_found_whole() {
    let (cam, grey, truth) = shadowed((640, 480), 1, Light::MORNING, 341, 6000.0, true);
    for (what, cup) in found_both(&cam, &grey) {
        assert!(cup.bbox.width() >= 12, "{what}: {cup:?}");
        assert!(off(&cup, truth) < 1.0, "{what}: {cup:?}");
    }
}

/// A cup 0.8 px tall 6 m from a 0.30 m mount in overcast light, an oblique shadow's edge
/// through its middle: under one level it merges with the shade into a blob four rows tall,
/// refused as too tall, and the look along its core's row took the light for level (the green
/// either side within 15 %). The two ends of its window differ more, and the column-by-column
/// cut across the edge takes it.
#[test]
fn a_thin_cup_an_edge_crosses_where_its_row_looks_level_is_found_with_the_calibration() {
    let (cam, grey, truth) = shadowed((640, 480), 1, Light::OVERCAST, 476, 6000.0, false);
    let cup = calibrated(&cam).find(&grey).expect("the cup");
    assert!(cup.bbox.height() <= 3, "{cup:?}");
    assert!(off(&cup, truth) < 1.5, "{cup:?}");
}
