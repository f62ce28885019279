//! The seed paper's table ([`StatsTable`]) added up hole by hole, for a writer that sees each
//! hole's records as it writes them (`arnie sim`): memory holds counts, sums and the rest-point
//! prediction errors (whose median and 90th percentile need every value: 8 bytes per logged
//! prediction), never the holes, so it does not grow with the holes' paths and records.
//!
//! [`StatsStream::table`] equals [`stats::compute`] over the same holes in the same order: the
//! same counts, the same sums in the same order, the same quantiles.

use super::holes::{group_holes, Hole, HoleOutcome};
use super::reader::{LoadedLog, LoggedRecord};
use super::record::PuttRecord;
use super::scoring::GolfStream;
use super::stats::{
    self, Band, BandRow, ChanceCounts, PredictionRow, StatsTable, TryRow, TRIES_SHOWN,
};

/// One row's counts ([`BandRow`] before its shares).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct RowCounts {
    finished: usize,
    made_within: [usize; TRIES_SHOWN],
    aborted: usize,
    unfinished: usize,
}

impl RowCounts {
    fn add(&mut self, h: &Hole) {
        if h.finished() {
            self.finished += 1;
            for (k, m) in self.made_within.iter_mut().enumerate() {
                if h.made_within(k as u32 + 1) {
                    *m += 1;
                }
            }
        }
        match h.outcome {
            HoleOutcome::Aborted => self.aborted += 1,
            HoleOutcome::Unfinished => self.unfinished += 1,
            HoleOutcome::Made(_) | HoleOutcome::Missed => {}
        }
    }

    fn row(&self, label: String, band: Option<Band>) -> BandRow {
        let mut share_within = [None; TRIES_SHOWN];
        if self.finished > 0 {
            for (s, m) in share_within.iter_mut().zip(self.made_within) {
                *s = Some(m as f64 / self.finished as f64);
            }
        }
        BandRow {
            label,
            band,
            holes: self.finished,
            made_within: self.made_within,
            share_within,
            aborted: self.aborted,
            unfinished: self.unfinished,
        }
    }
}

/// One try number's putts and the sums of its misses' distances.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct TryCounts {
    putts: usize,
    missed: usize,
    closest_sum_mm: f64,
    rest_sum_mm: f64,
}

/// The predictions made at one time after launch.
#[derive(Debug, Clone, Default, PartialEq)]
struct PredictionCounts {
    after_s: f64,
    putts: usize,
    right: usize,
    errors_mm: Vec<f64>,
    chances: ChanceCounts,
}

/// The table's counts so far.
#[derive(Debug, Clone, PartialEq)]
pub struct StatsStream {
    bands: Vec<(Band, RowCounts)>,
    outside: RowCounts,
    all: RowCounts,
    putts: usize,
    holes: usize,
    /// Index t − 1 for try t.
    tries: Vec<TryCounts>,
    /// In increasing `after_s`.
    predictions: Vec<PredictionCounts>,
    golf: GolfStream,
}

impl StatsStream {
    pub fn new(bands: &[Band]) -> Self {
        StatsStream {
            bands: bands.iter().map(|b| (*b, RowCounts::default())).collect(),
            outside: RowCounts::default(),
            all: RowCounts::default(),
            putts: 0,
            holes: 0,
            tries: Vec::new(),
            predictions: Vec::new(),
            golf: GolfStream::default(),
        }
    }

    /// Add one whole hole's records (a hole's putts and abort, as a session writes them).
    /// Records of several holes are grouped into holes as a log reader groups them.
    pub fn add_records(&mut self, records: &[PuttRecord]) {
        let log = LoadedLog {
            path: std::path::PathBuf::new(),
            records: records
                .iter()
                .map(|r| LoggedRecord {
                    line: 0,
                    record: r.clone(),
                })
                .collect(),
            warnings: Vec::new(),
        };
        for h in group_holes([&log]) {
            self.add(&h);
        }
    }

    /// Add one hole.
    pub fn add(&mut self, h: &Hole) {
        self.golf.add(h);
        self.holes += 1;
        self.putts += h.putts.len();
        let mut in_a_band = false;
        for (b, counts) in &mut self.bands {
            if h.distance_in.is_some_and(|d| b.contains(d)) {
                counts.add(h);
                in_a_band = true;
            }
        }
        if !in_a_band {
            self.outside.add(h);
        }
        self.all.add(h);
        for p in &h.putts {
            let t = p.try_number as usize;
            if t == 0 {
                continue;
            }
            if self.tries.len() < t {
                self.tries.resize(t, TryCounts::default());
            }
            let c = &mut self.tries[t - 1];
            c.putts += 1;
            if !p.holed {
                c.missed += 1;
                c.closest_sum_mm += p.closest_distance_mm;
                c.rest_sum_mm += p.rest_distance_mm();
            }
        }
        let predictions = h
            .putts
            .iter()
            .filter_map(|p| p.roll.as_ref().map(|r| (r, p.holed)))
            .flat_map(|(r, holed)| r.predictions.iter().map(move |q| (q, holed)));
        for (p, holed) in predictions {
            let i = match self
                .predictions
                .binary_search_by(|c| c.after_s.total_cmp(&p.after_s))
            {
                Ok(i) => i,
                Err(i) => {
                    self.predictions.insert(
                        i,
                        PredictionCounts {
                            after_s: p.after_s,
                            ..PredictionCounts::default()
                        },
                    );
                    i
                }
            };
            let c = &mut self.predictions[i];
            c.putts += 1;
            c.right += usize::from(p.holed_call_right);
            c.errors_mm.extend(p.error_mm);
            c.chances.add(p.p_holed, holed);
        }
    }

    /// The table of every hole added.
    pub fn table(&self) -> StatsTable {
        let mean = |sum: f64, n: usize| (n > 0).then(|| sum / n as f64);
        let by_try = self
            .tries
            .iter()
            .enumerate()
            .map(|(i, c)| TryRow {
                try_number: i as u32 + 1,
                putts: c.putts,
                holed: c.putts - c.missed,
                missed: c.missed,
                mean_closest_mm: mean(c.closest_sum_mm, c.missed),
                mean_rest_mm: mean(c.rest_sum_mm, c.missed),
            })
            .collect();
        let predictions = self
            .predictions
            .iter()
            .map(|c| {
                let mut e = c.errors_mm.clone();
                e.sort_by(f64::total_cmp);
                PredictionRow {
                    after_s: c.after_s,
                    putts: c.putts,
                    median_error_mm: stats::quantile(&e, 0.5),
                    p90_error_mm: stats::quantile(&e, 0.9),
                    holed_call_right: (c.putts > 0).then(|| c.right as f64 / c.putts as f64),
                    brier: c.chances.brier(),
                    calibration: c.chances.bins(),
                }
            })
            .collect();
        StatsTable {
            putts: self.putts,
            holes_seen: self.holes,
            bands: self
                .bands
                .iter()
                .map(|(b, c)| c.row(b.label(), Some(*b)))
                .collect(),
            outside: self.outside.row("outside bands".into(), None),
            all: self.all.row("all".into(), None),
            by_try,
            predictions,
            golf: self.golf.score(),
        }
    }
}

#[cfg(all(test, feature = "sim"))]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::putt_log::stats::{compute, parse_bands, PAPER_BANDS};

    /// A simulated session's records, hole by hole, on the fast rig with continuous capture
    /// (so that the putts carry their roll predictions).
    fn session_holes(holes: usize) -> Vec<Vec<PuttRecord>> {
        use crate::session::{Quiet, SessionConfig};
        use crate::sim::{hole_seed, play_sim_hole, GreenPreset, SimConfig};
        let sim = SimConfig::new(GreenPreset::Default);
        let cfg = SessionConfig {
            session_id: "summary-test".into(),
            ..SessionConfig::default()
        };
        let stop = std::sync::atomic::AtomicBool::new(false);
        (0..holes)
            .map(|i| {
                let mut records: Vec<PuttRecord> = Vec::new();
                play_sim_hole(
                    &cfg,
                    &sim,
                    i as u32 + 1,
                    hole_seed(3, i),
                    &mut records,
                    &mut Quiet,
                    &stop,
                )
                .unwrap();
                records
            })
            .collect()
    }

    #[test]
    fn hole_by_hole_equals_the_table_of_the_whole_log() {
        let holes = session_holes(12);
        // Bands that leave some holes outside, so every row is exercised.
        for bands in [PAPER_BANDS, "120-160", "100-130,131-150,200-260"] {
            let bands = parse_bands(bands).unwrap();
            let mut stream = StatsStream::new(&bands);
            for h in &holes {
                stream.add_records(h);
            }
            let log = LoadedLog {
                path: std::path::PathBuf::new(),
                records: holes
                    .iter()
                    .flatten()
                    .enumerate()
                    .map(|(line, r)| LoggedRecord {
                        line: line + 1,
                        record: r.clone(),
                    })
                    .collect(),
                warnings: Vec::new(),
            };
            let whole = compute(&group_holes([&log]), &bands);
            assert_eq!(stream.table(), whole);
            assert_eq!(whole.holes_seen, 12);
            assert!(whole.putts > 12, "{whole:?}");
            assert!(!whole.predictions.is_empty(), "{whole:?}");
            // Every prediction is in one bin of its time's calibration, and scored.
            for p in &whole.predictions {
                let binned: usize = p.calibration.iter().map(|b| b.putts).sum();
                assert_eq!(binned, p.putts, "{p:?}");
                assert!(p.brier.is_some_and(|b| (0.0..=1.0).contains(&b)), "{p:?}");
            }
            assert!(whole.by_try.len() >= 2, "{whole:?}");
        }
    }
}
