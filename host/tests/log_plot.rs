//! `arnie log plot` writes one decodable figure per hole with putts plus the success chart,
//! as PNG by default and SVG with `--svg`.
#![allow(clippy::unwrap_used)]

mod log_fixture;

use log_fixture::*;

#[test]
fn png_per_hole_and_success_chart() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    write_log(&log, &mixed_session());
    let out_dir = dir.path().join("figs");
    let out = arnie()
        .args([
            "log",
            "plot",
            log.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Holes 1-10 have putts; hole 11 was aborted before any.
    for hole in 1..=10 {
        let p = out_dir.join(format!("fixture-hole{hole:03}.png"));
        let img = image::open(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(
            (img.width(), img.height()),
            host::putt_log::plot::HOLE_FIGURE_PX
        );
    }
    assert!(!out_dir.join("fixture-hole011.png").exists());
    let chart = image::open(out_dir.join("success-by-band.png")).unwrap();
    assert_eq!(
        (chart.width(), chart.height()),
        host::putt_log::plot::SUCCESS_FIGURE_PX
    );
    // The figure holds drawn paths: each try's colour appears on the hole-3 figure.
    let img = image::open(out_dir.join("fixture-hole003.png"))
        .unwrap()
        .to_rgb8();
    for colour in [[31u8, 119, 180], [255, 127, 14], [148, 103, 189]] {
        let n = img.pixels().filter(|p| p.0 == colour).count();
        assert!(n > 200, "colour {colour:?} drawn on only {n} pixels");
    }
}

#[test]
fn svg_with_text_from_the_embedded_font() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("putts.jsonl");
    write_log(&log, &mixed_session()[..3]);
    let out_dir = dir.path().join("svg");
    let out = arnie()
        .args([
            "log",
            "plot",
            "--svg",
            log.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(out_dir.join("fixture-hole002.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
    assert!(svg.contains("hole 2"));
    assert!(svg.contains("polyline"));
    assert!(out_dir.join("success-by-band.svg").exists());
}
