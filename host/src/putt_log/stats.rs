//! The seed paper's results table (§9): for each distance band and overall, the number of
//! holes and the share made on the first try, within two and within three tries; and, by try,
//! how far the misses were. Rendered as text, JSON or CSV.
//!
//! Conventions: a hole's distance is its first putt's D rounded to the nearest inch, and a band
//! `lo-hi` holds the holes with lo ≤ D ≤ hi (the paper's bands are whole inches). Only finished
//! holes (made, or every try used) count in the shares; aborted and unfinished holes are
//! counted beside them. Miss distances are averaged over the putts that missed.
//!
//! Text and JSON add golf's scoring ([`super::scoring`]): putts to hole out and strokes gained
//! against the PGA Tour by starting distance, with one- and three-putt rates beside the tour's.

use std::fmt::Write as _;

use serde::Serialize;

use super::holes::{Hole, HoleOutcome};
use super::scoring::{self, GolfScore};

/// Tries shown in the table: the paper's first / within two / within three.
pub const TRIES_SHOWN: usize = 3;

/// The seed paper's bands, inches.
pub const PAPER_BANDS: &str = "120-150,151-170,171-220";

/// A distance band, whole inches, both ends included.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Band {
    pub lo_in: u32,
    pub hi_in: u32,
}

impl Band {
    pub fn contains(&self, distance_in: f64) -> bool {
        let d = distance_in.round();
        d >= f64::from(self.lo_in) && d <= f64::from(self.hi_in)
    }

    pub fn label(&self) -> String {
        format!("{}-{}", self.lo_in, self.hi_in)
    }
}

/// A `--bands` list that does not make sense.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BandsError {
    #[error("band `{0}` is not LO-HI in whole inches (e.g. 120-150)")]
    Syntax(String),
    #[error("band `{0}` has its low end above its high end")]
    Reversed(String),
    #[error("bands {0} and {1} overlap")]
    Overlap(String, String),
    #[error("no bands given")]
    Empty,
}

/// Parse `120-150,151-170,171-220`.
pub fn parse_bands(s: &str) -> Result<Vec<Band>, BandsError> {
    let mut bands = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (lo, hi) = part
            .split_once('-')
            .ok_or_else(|| BandsError::Syntax(part.to_owned()))?;
        let lo: u32 = lo
            .trim()
            .parse()
            .map_err(|_| BandsError::Syntax(part.to_owned()))?;
        let hi: u32 = hi
            .trim()
            .parse()
            .map_err(|_| BandsError::Syntax(part.to_owned()))?;
        if lo > hi {
            return Err(BandsError::Reversed(part.to_owned()));
        }
        bands.push(Band {
            lo_in: lo,
            hi_in: hi,
        });
    }
    if bands.is_empty() {
        return Err(BandsError::Empty);
    }
    let mut sorted = bands.clone();
    sorted.sort_by_key(|b| b.lo_in);
    for w in sorted.windows(2) {
        if w[1].lo_in <= w[0].hi_in {
            return Err(BandsError::Overlap(w[0].label(), w[1].label()));
        }
    }
    Ok(bands)
}

/// One row of the success table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BandRow {
    /// `120-150`, `outside bands` or `all`.
    pub label: String,
    /// The band, if the row is one.
    pub band: Option<Band>,
    /// Finished holes in the row (the denominator of the shares).
    pub holes: usize,
    /// Holes made within k tries, k = 1..=3.
    pub made_within: [usize; TRIES_SHOWN],
    /// `made_within / holes`, as fractions 0–1; `None` when there are no holes.
    pub share_within: [Option<f64>; TRIES_SHOWN],
    /// Holes that ended abnormally.
    pub aborted: usize,
    /// Holes the log stops in the middle of.
    pub unfinished: usize,
}

/// Miss statistics for one try number.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TryRow {
    #[serde(rename = "try")]
    pub try_number: u32,
    pub putts: usize,
    pub holed: usize,
    pub missed: usize,
    /// Mean distance from the closest approach to the cup centre over missed putts, mm.
    pub mean_closest_mm: Option<f64>,
    /// Mean distance from the rest point to the cup centre over missed putts, mm.
    pub mean_rest_mm: Option<f64>,
}

/// The whole table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatsTable {
    pub putts: usize,
    pub holes_seen: usize,
    pub bands: Vec<BandRow>,
    /// Holes whose distance falls in no band (or is unknown); omitted from output when empty.
    pub outside: BandRow,
    pub all: BandRow,
    pub by_try: Vec<TryRow>,
    /// The rest-point prediction of continuously captured putts by time since launch (empty,
    /// and left out, for a log without them).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub predictions: Vec<PredictionRow>,
    /// Golf's scoring of the holed-out holes against the tour.
    pub golf: GolfScore,
}

/// How well the rest point was predicted a given time after launch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredictionRow {
    pub after_s: f64,
    /// Putts with a prediction at this time (and a known rest point for the errors).
    pub putts: usize,
    pub median_error_mm: Option<f64>,
    pub p90_error_mm: Option<f64>,
    /// Share of putts whose holed / not-holed call (chance ≥ 0.5) was right.
    pub holed_call_right: Option<f64>,
    /// Mean square of the stated chance of holing less the outcome (1 dropped, 0 not): the
    /// Brier score (Brier 1950), 0 for calls always sure and right, 0.25 for a chance of one
    /// half every time. Unlike the share of calls right it rewards a chance that says how sure
    /// it is, and it is lowest for chances that come true as often as they say.
    pub brier: Option<f64>,
    /// The stated chances in [`CHANCE_BINS`] bins of equal width, against the share of their
    /// putts that dropped: a chance that says what it means drops as often as it states.
    pub calibration: Vec<ChanceBin>,
}

/// Bins of the stated chance of holing in [`PredictionRow::calibration`].
pub const CHANCE_BINS: usize = 5;

/// The putts whose stated chance of holing lay in `[from, to)` (the last bin holds 1 too).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChanceBin {
    pub from: f64,
    pub to: f64,
    pub putts: usize,
    /// Mean stated chance of the bin's putts.
    pub mean_stated: Option<f64>,
    /// Share of the bin's putts that dropped.
    pub dropped: Option<f64>,
}

/// The stated chances of one time after launch and their outcomes, summed in the order added
/// (so that [`super::summary::StatsStream`] and [`compute`] agree to the bit).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct ChanceCounts {
    squares: f64,
    putts: usize,
    bins: [(usize, usize, f64); CHANCE_BINS],
}

impl ChanceCounts {
    /// One prediction: its stated chance (clamped to 0–1; a chance that is not a number
    /// is left out) and whether the putt dropped.
    pub(crate) fn add(&mut self, p_holed: f64, dropped: bool) {
        if p_holed.is_nan() {
            return;
        }
        let p = p_holed.clamp(0.0, 1.0);
        let outcome = if dropped { 1.0 } else { 0.0 };
        self.squares += (p - outcome) * (p - outcome);
        self.putts += 1;
        let k = ((p * CHANCE_BINS as f64) as usize).min(CHANCE_BINS - 1);
        let b = &mut self.bins[k];
        b.0 += 1;
        b.1 += usize::from(dropped);
        b.2 += p;
    }

    pub(crate) fn brier(&self) -> Option<f64> {
        (self.putts > 0).then(|| self.squares / self.putts as f64)
    }

    pub(crate) fn bins(&self) -> Vec<ChanceBin> {
        let n_bins = CHANCE_BINS as f64;
        self.bins
            .iter()
            .enumerate()
            .map(|(k, &(n, dropped, sum))| ChanceBin {
                from: k as f64 / n_bins,
                to: (k + 1) as f64 / n_bins,
                putts: n,
                mean_stated: (n > 0).then(|| sum / n as f64),
                dropped: (n > 0).then(|| dropped as f64 / n as f64),
            })
            .collect()
    }
}

pub(crate) fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    (!sorted.is_empty()).then(|| sorted[((sorted.len() - 1) as f64 * q).round() as usize])
}

fn prediction_rows(holes: &[Hole]) -> Vec<PredictionRow> {
    // Each prediction with whether its putt dropped.
    let preds: Vec<(&super::record::PredictionLog, bool)> = holes
        .iter()
        .flat_map(|h| h.putts.iter())
        .filter_map(|p| p.roll.as_ref().map(|r| (r, p.holed)))
        .flat_map(|(r, holed)| r.predictions.iter().map(move |q| (q, holed)))
        .collect();
    let mut times: Vec<f64> = preds.iter().map(|p| p.0.after_s).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
        .into_iter()
        .map(|t| {
            let at: Vec<_> = preds.iter().filter(|p| p.0.after_s == t).collect();
            let mut e: Vec<f64> = at.iter().filter_map(|p| p.0.error_mm).collect();
            e.sort_by(f64::total_cmp);
            let right = at.iter().filter(|p| p.0.holed_call_right).count();
            let mut chances = ChanceCounts::default();
            for (p, holed) in &at {
                chances.add(p.p_holed, *holed);
            }
            PredictionRow {
                after_s: t,
                putts: at.len(),
                median_error_mm: quantile(&e, 0.5),
                p90_error_mm: quantile(&e, 0.9),
                holed_call_right: (!at.is_empty()).then(|| right as f64 / at.len() as f64),
                brier: chances.brier(),
                calibration: chances.bins(),
            }
        })
        .collect()
}

fn row(label: String, band: Option<Band>, holes: &[&Hole]) -> BandRow {
    let finished: Vec<&&Hole> = holes.iter().filter(|h| h.finished()).collect();
    let mut made_within = [0usize; TRIES_SHOWN];
    let mut share_within = [None; TRIES_SHOWN];
    for k in 0..TRIES_SHOWN {
        let tries = k as u32 + 1;
        made_within[k] = finished.iter().filter(|h| h.made_within(tries)).count();
        if !finished.is_empty() {
            share_within[k] = Some(made_within[k] as f64 / finished.len() as f64);
        }
    }
    BandRow {
        label,
        band,
        holes: finished.len(),
        made_within,
        share_within,
        aborted: holes
            .iter()
            .filter(|h| h.outcome == HoleOutcome::Aborted)
            .count(),
        unfinished: holes
            .iter()
            .filter(|h| h.outcome == HoleOutcome::Unfinished)
            .count(),
    }
}

fn mean(xs: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// Compute the table for `holes` over `bands`.
pub fn compute(holes: &[Hole], bands: &[Band]) -> StatsTable {
    let all: Vec<&Hole> = holes.iter().collect();
    let band_rows = bands
        .iter()
        .map(|b| {
            let in_band: Vec<&Hole> = holes
                .iter()
                .filter(|h| h.distance_in.is_some_and(|d| b.contains(d)))
                .collect();
            row(b.label(), Some(*b), &in_band)
        })
        .collect();
    let outside: Vec<&Hole> = holes
        .iter()
        .filter(|h| {
            !h.distance_in
                .is_some_and(|d| bands.iter().any(|b| b.contains(d)))
        })
        .collect();
    let max_try = holes
        .iter()
        .flat_map(|h| h.putts.iter().map(|p| p.try_number))
        .max()
        .unwrap_or(0);
    let by_try = (1..=max_try)
        .map(|t| {
            let putts: Vec<_> = holes
                .iter()
                .flat_map(|h| h.putts.iter())
                .filter(|p| p.try_number == t)
                .collect();
            let missed: Vec<_> = putts.iter().filter(|p| !p.holed).collect();
            TryRow {
                try_number: t,
                putts: putts.len(),
                holed: putts.len() - missed.len(),
                missed: missed.len(),
                mean_closest_mm: mean(missed.iter().map(|p| p.closest_distance_mm)),
                mean_rest_mm: mean(missed.iter().map(|p| p.rest_distance_mm())),
            }
        })
        .collect();
    StatsTable {
        putts: holes.iter().map(|h| h.putts.len()).sum(),
        holes_seen: holes.len(),
        bands: band_rows,
        outside: row("outside bands".into(), None, &outside),
        all: row("all".into(), None, &all),
        by_try,
        predictions: prediction_rows(holes),
        golf: scoring::compute(holes),
    }
}

fn pct(s: Option<f64>) -> String {
    s.map_or_else(|| "-".into(), |v| format!("{:.1}%", v * 100.0))
}

fn mm(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.1}"))
}

impl StatsTable {
    fn rows(&self) -> Vec<&BandRow> {
        let mut rows: Vec<&BandRow> = self.bands.iter().collect();
        if self.outside.holes + self.outside.aborted + self.outside.unfinished > 0 {
            rows.push(&self.outside);
        }
        rows.push(&self.all);
        rows
    }

    /// The operator's table.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} putts, {} holes ({} finished, {} aborted, {} unfinished)",
            self.putts, self.holes_seen, self.all.holes, self.all.aborted, self.all.unfinished
        );
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "{:<15} {:>6} {:>9} {:>9} {:>9} {:>8} {:>11}",
            "distance (in)", "holes", "1st try", "within 2", "within 3", "aborted", "unfinished"
        );
        for r in self.rows() {
            let _ = writeln!(
                s,
                "{:<15} {:>6} {:>9} {:>9} {:>9} {:>8} {:>11}",
                r.label,
                r.holes,
                pct(r.share_within[0]),
                pct(r.share_within[1]),
                pct(r.share_within[2]),
                r.aborted,
                r.unfinished
            );
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "{:<4} {:>6} {:>6} {:>7} {:>20} {:>18}",
            "try", "putts", "holed", "missed", "mean closest (mm)", "mean rest (mm)"
        );
        for t in &self.by_try {
            let _ = writeln!(
                s,
                "{:<4} {:>6} {:>6} {:>7} {:>20} {:>18}",
                t.try_number,
                t.putts,
                t.holed,
                t.missed,
                mm(t.mean_closest_mm),
                mm(t.mean_rest_mm)
            );
        }
        let _ = writeln!(
            s,
            "(mean closest / rest: distance from the cup centre over missed putts)"
        );
        if !self.predictions.is_empty() {
            let _ = writeln!(s);
            let _ = writeln!(
                s,
                "{:<14} {:>6} {:>20} {:>16} {:>18}",
                "after launch", "putts", "median error (mm)", "p90 error (mm)", "holed call right"
            );
            for p in &self.predictions {
                let _ = writeln!(
                    s,
                    "{:<14} {:>6} {:>20} {:>16} {:>18}",
                    format!("{} s", p.after_s),
                    p.putts,
                    mm(p.median_error_mm),
                    mm(p.p90_error_mm),
                    pct(p.holed_call_right)
                );
            }
            let _ = writeln!(
                s,
                "(rest-point prediction of continuously captured putts, against where the ball \
                 stopped)"
            );
            let _ = writeln!(s);
            let _ = write!(s, "{:<14}", "after launch");
            let width = 100 / CHANCE_BINS;
            for k in 0..CHANCE_BINS {
                let _ = write!(s, " {:>12}", format!("{}-{} %", k * width, (k + 1) * width));
            }
            let _ = writeln!(s, " {:>7}", "Brier");
            for p in &self.predictions {
                let _ = write!(s, "{:<14}", format!("{} s", p.after_s));
                for b in &p.calibration {
                    let cell = match b.dropped {
                        Some(d) => format!("{:.0}% ({})", d * 100.0, b.putts),
                        None => "-".into(),
                    };
                    let _ = write!(s, " {cell:>12}");
                }
                let b = p.brier.map_or_else(|| "-".into(), |b| format!("{b:.3}"));
                let _ = writeln!(s, " {b:>7}");
            }
            let _ = writeln!(
                s,
                "(the stated chance of holing, by its bin, against the share of those putts that \
                 dropped, and how many;\n Brier: mean square of the chance less the outcome)"
            );
        }
        s.push_str(&self.golf.to_text());
        s
    }

    /// Pretty JSON of the whole table.
    pub fn to_json(&self) -> String {
        // Serializing plain structs of numbers and strings into a String cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// One CSV: `table=band` rows for the success table, `table=try` rows for misses by try
    /// (golf scoring is in the text and JSON forms).
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "table,label,holes,made_first_try,made_within_2,made_within_3,share_first_try,\
             share_within_2,share_within_3,aborted,unfinished,try,putts,holed,missed,\
             mean_closest_mm,mean_rest_mm\n",
        );
        let f = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:.6}"));
        for r in self.rows() {
            let _ = writeln!(
                s,
                "band,{},{},{},{},{},{},{},{},{},{},,,,,,",
                r.label,
                r.holes,
                r.made_within[0],
                r.made_within[1],
                r.made_within[2],
                f(r.share_within[0]),
                f(r.share_within[1]),
                f(r.share_within[2]),
                r.aborted,
                r.unfinished
            );
        }
        for t in &self.by_try {
            let _ = writeln!(
                s,
                "try,,,,,,,,,,,{},{},{},{},{},{}",
                t.try_number,
                t.putts,
                t.holed,
                t.missed,
                f(t.mean_closest_mm),
                f(t.mean_rest_mm)
            );
        }
        s
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn bands_parse_and_reject_nonsense() {
        let b = parse_bands(PAPER_BANDS).unwrap();
        assert_eq!(b.len(), 3);
        assert_eq!(
            b[1],
            Band {
                lo_in: 151,
                hi_in: 170
            }
        );
        assert!(matches!(parse_bands("120"), Err(BandsError::Syntax(_))));
        assert!(matches!(parse_bands("a-b"), Err(BandsError::Syntax(_))));
        assert!(matches!(
            parse_bands("150-120"),
            Err(BandsError::Reversed(_))
        ));
        assert!(matches!(
            parse_bands("120-150,150-170"),
            Err(BandsError::Overlap(_, _))
        ));
        assert_eq!(parse_bands(" , "), Err(BandsError::Empty));
    }

    #[test]
    fn stated_chances_are_binned_against_what_dropped_and_scored() {
        let mut c = ChanceCounts::default();
        // (stated chance, dropped)
        let calls = [
            (0.05, false),
            (0.1, true),
            (0.3, false),
            (0.5, true),
            (0.55, false),
            (0.9, true),
            (1.0, true),
            // Out of range and not a number: clamped, and left out.
            (1.2, true),
            (-0.1, false),
            (f64::NAN, true),
        ];
        for (p, d) in calls {
            c.add(p, d);
        }
        let bins = c.bins();
        assert_eq!(bins.len(), CHANCE_BINS);
        let counts: Vec<usize> = bins.iter().map(|b| b.putts).collect();
        // 0–0.2: 0.05, 0.1, −0.1 (as 0); 0.2–0.4: 0.3; 0.4–0.6: 0.5, 0.55; 0.8–1: 0.9, 1, 1.2.
        assert_eq!(counts, [3, 1, 2, 0, 3]);
        assert_eq!(bins[0].dropped, Some(1.0 / 3.0));
        assert_eq!(bins[2].dropped, Some(0.5));
        assert_eq!(bins[3].dropped, None);
        assert_eq!(bins[4].dropped, Some(1.0));
        assert!((bins[2].mean_stated.unwrap() - 0.525).abs() < 1e-12);
        assert_eq!((bins[3].from, bins[3].to, bins[4].to), (0.6, 0.8, 1.0));
        // Brier: the squares 0.0025, 0.81, 0.09, 0.25, 0.3025, 0.01, 0, 0, 0 over 9.
        let want = (0.0025 + 0.81 + 0.09 + 0.25 + 0.3025 + 0.01) / 9.0;
        assert!((c.brier().unwrap() - want).abs() < 1e-12, "{:?}", c.brier());
        assert_eq!(ChanceCounts::default().brier(), None);
    }

    #[test]
    fn band_membership_rounds_to_the_inch() {
        let b = Band {
            lo_in: 120,
            hi_in: 150,
        };
        assert!(b.contains(150.4));
        assert!(!b.contains(150.5));
        assert!(b.contains(119.5));
        assert!(!b.contains(119.4));
    }
}
