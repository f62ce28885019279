//! The seed's putter calibration on the simulated flat green gives a table whose predicted
//! distances are within 5 % of the measured stops. (The CLI runs all six speeds:
//! `cargo run --release -- calibrate putter`.)
#![cfg(feature = "sim")]
#![allow(clippy::unwrap_used)]

use std::sync::atomic::AtomicBool;

use host::session::putter_calibration::{calibrate_putter, PutterCalibrationConfig};
use host::sim::{GreenPreset, SimConfig, SimHole};

#[test]
fn calibrated_table_predicts_stops_within_five_percent() {
    let sim = SimConfig::new(GreenPreset::Flat);
    let mut hole = SimHole::without_cup(&sim, 7).unwrap();
    let cfg = PutterCalibrationConfig {
        speeds: vec![249, 252],
        ..PutterCalibrationConfig::default()
    };
    let stop = AtomicBool::new(false);
    let cal = calibrate_putter(&mut hole.rig(), &cfg, &stop, |_| {}).unwrap();
    assert_eq!(cal.table.speeds.len(), 2);
    let mut checked = 0;
    for s in cal.stops.iter().filter(|s| s.kept) {
        let measured = s.mean_in().unwrap();
        let curve = cal.table.curve(s.speed).unwrap();
        let predicted = curve.distance_in(f64::from(s.pitch_steps)).unwrap();
        let err = (predicted - measured).abs() / measured;
        eprintln!(
            "speed {} pitch {:3}: measured {measured:6.1} in, predicted {predicted:6.1} in",
            s.speed, s.pitch_steps
        );
        assert!(
            err < 0.05,
            "speed {} pitch {}: {:.1} %",
            s.speed,
            s.pitch_steps,
            err * 100.0
        );
        checked += 1;
    }
    // At least 10 of the 14 pitches per speed are usable on the flat green.
    assert!(checked >= 20, "{checked} pitches checked");
    // And the table round-trips through its file format.
    let back = host::strategy::PutterTable::from_toml(&cal.table.to_toml()).unwrap();
    assert_eq!(back.speeds.len(), 2);
}
