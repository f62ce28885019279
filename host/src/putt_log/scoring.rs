//! Golf's scoring of putting: putts to hole out by starting distance, and strokes gained per
//! hole against the PGA Tour's putting baseline, with one-putt and three-putt rates beside the
//! tour's at the same distances.
//!
//! # The baseline
//!
//! The tour's average putts to hole out and one-putt rates by distance are Mark Broadie's
//! ShotLink figures (M. Broadie, *Every Shot Counts*, Gotham Books 2014, the putting tables of
//! ch. 3 and 7; the same benchmark as his "Assessing golfer performance on the PGA TOUR",
//! *Interfaces* 42(2), 2012, behind the tour's strokes-gained-putting statistic): ≈ 1.5 putts
//! from 8 ft, 1.61 from 10 ft, 1.87 from 20 ft, 2.0 from 33 ft; one putt in 40 % of tries from
//! 10 ft, 23 % from 15 ft, 15 % from 20 ft. Between tabulated distances both are interpolated
//! linearly; from 1 ft and closer every tour putt drops. The tour's three-putt rate is not
//! tabulated separately: with one, two or three putts making up (almost) every hole,
//! `average = 1 + (1 − one-putt) + three-putt`, so `three-putt = average − 2 + one-putt` (four
//! putts count as a three-putt twice; at tour distances they are rare). That gives 1 % from
//! 10 ft, 2 % from 20 ft and 10 % from 40 ft, the tour's published three-putt shares.
//!
//! # What is scored
//!
//! A hole is the records of one (session id, hole). Its starting distance is its first stroke's
//! `played_from.ball_to_cup_mm` when the record has it (sessions that play the ball where it
//! lies); otherwise the ball at address to the cup as measured for the first putt, with the
//! ball where the session places it by default, [`BALL_ADDRESS_MM`] in the base frame (the log
//! does not keep the session's address). A hole holed on stroke (try) k took k putts; its
//! strokes gained = baseline(start) − k.
//!
//! A play-out hole picked up at the stroke limit is scored as golf's strokes gained scores any
//! run of strokes: each stroke gains baseline(before) − baseline(after) − 1, so its k strokes
//! gain baseline(start) − baseline(where the ball was left) − k, and its putts to hole out are
//! k plus the tour's putts from there. Leaving such holes out would flatter a strategy that
//! fails outright on some holes.
//!
//! Play-out holes (with `played_from`) and ball-return holes (without: after a miss the ball is
//! put back at address) are scored apart. In ball-return mode every retry starts from the
//! original distance, so its count is stricter than golf's, which plays the next putt from
//! where the ball stopped. Other holes that were not holed out — the try limit of ball return,
//! an aborted hole, a log that stops mid-hole, a picked-up ball whose rest was not seen — are
//! not scored: each section counts them separately by why. So are holes beyond the tour's
//! table (90 ft).

use std::fmt::Write as _;

use serde::Serialize;

use super::holes::{Hole, HoleOutcome};

/// Millimetres per foot.
const MM_PER_FT: f64 = 12.0 * protocol::golf::MM_PER_IN;

/// Where the session places the ball at address when a record does not say, base frame, mm:
/// the putter's 2.5 in offset (seed §7) to the right and 300 mm ahead of the base centre (the session's default,
/// `SessionConfig::default().ball_address_mm`).
pub const BALL_ADDRESS_MM: [f64; 2] = [2.5 * protocol::golf::MM_PER_IN, 300.0];

/// PGA Tour average putts to hole out by distance (feet, putts): Broadie (2014, 2012).
const TOUR_PUTTS: [(f64, f64); 17] = [
    (1.0, 1.00),
    (2.0, 1.01),
    (3.0, 1.04),
    (4.0, 1.13),
    (5.0, 1.23),
    (6.0, 1.34),
    (7.0, 1.42),
    (8.0, 1.50),
    (9.0, 1.56),
    (10.0, 1.61),
    (15.0, 1.78),
    (20.0, 1.87),
    (30.0, 1.98),
    (40.0, 2.06),
    (50.0, 2.14),
    (60.0, 2.21),
    (90.0, 2.40),
];

/// PGA Tour one-putt rate by distance (feet, share): Broadie (2014).
const TOUR_ONE_PUTT: [(f64, f64); 16] = [
    (1.0, 1.00),
    (2.0, 0.99),
    (3.0, 0.96),
    (4.0, 0.88),
    (5.0, 0.77),
    (6.0, 0.66),
    (7.0, 0.58),
    (8.0, 0.50),
    (9.0, 0.45),
    (10.0, 0.40),
    (15.0, 0.23),
    (20.0, 0.15),
    (30.0, 0.07),
    (40.0, 0.04),
    (50.0, 0.03),
    (60.0, 0.02),
];

/// Linear interpolation in a table of (distance, value); the first value at and below its
/// distance, `None` beyond the last.
fn interpolate(table: &[(f64, f64)], ft: f64) -> Option<f64> {
    let (first, last) = (table.first()?, table.last()?);
    if !ft.is_finite() || ft < 0.0 || ft > last.0 {
        return None;
    }
    if ft <= first.0 {
        return Some(first.1);
    }
    table.windows(2).find_map(|w| {
        let ((d0, v0), (d1, v1)) = (w[0], w[1]);
        (ft <= d1).then(|| v0 + (v1 - v0) * (ft - d0) / (d1 - d0))
    })
}

/// The tour's average putts to hole out from `ft` feet (`None` beyond 90 ft).
pub fn tour_putts(ft: f64) -> Option<f64> {
    interpolate(&TOUR_PUTTS, ft)
}

/// The tour's one-putt rate from `ft` feet (`None` beyond 60 ft).
pub fn tour_one_putt(ft: f64) -> Option<f64> {
    interpolate(&TOUR_ONE_PUTT, ft)
}

/// The tour's rate of three putts or more from `ft` feet, from the two tables (see the module
/// doc; `None` beyond 60 ft).
pub fn tour_three_putt(ft: f64) -> Option<f64> {
    Some((tour_putts(ft)? - 2.0 + tour_one_putt(ft)?).max(0.0))
}

/// Starting-distance bands of the scoring table, feet: `[lo, hi)`, the last closed at 90.
pub const SCORE_BANDS_FT: [(f64, f64); 8] = [
    (0.0, 3.0),
    (3.0, 6.0),
    (6.0, 10.0),
    (10.0, 15.0),
    (15.0, 20.0),
    (20.0, 30.0),
    (30.0, 60.0),
    (60.0, 90.0),
];

/// How holes were played: the ball played where it lay, or returned to address after a miss.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    PlayOut,
    BallReturn,
}

impl Mode {
    /// The section's heading: what its holes are and how their count compares with golf's.
    fn title(self) -> &'static str {
        match self {
            Mode::PlayOut => {
                "golf scoring, play-out holes (the ball played where it lay), against the PGA \
                 Tour (Broadie)"
            }
            Mode::BallReturn => {
                "golf scoring, ball-return holes, against the PGA Tour (Broadie)\n\
                 (each retry starts again from the full distance: a stricter count than golf's)"
            }
        }
    }
}

/// One band of the scoring table (or the section's total).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreRow {
    /// `10-15 ft` or `all`.
    pub label: String,
    /// Holes scored in the row: holed out, or picked up at the stroke limit.
    pub holes: usize,
    /// Of them, picked up at the stroke limit (play-out), scored from where the ball was left.
    pub picked_up: usize,
    /// Mean starting distance, feet.
    pub mean_start_ft: Option<f64>,
    /// Mean putts to hole out.
    pub mean_putts: Option<f64>,
    /// The tour's mean from the same starting distances.
    pub tour_mean_putts: Option<f64>,
    /// Mean strokes gained per hole against the tour (positive: fewer putts than the tour).
    pub strokes_gained_per_hole: Option<f64>,
    /// Total strokes gained over the row's holes.
    pub strokes_gained_total: f64,
    pub one_putt_rate: Option<f64>,
    /// The tour's one-putt rate from the same distances (holes within its 60 ft table).
    pub tour_one_putt_rate: Option<f64>,
    /// Share of holes that took three putts or more.
    pub three_putt_rate: Option<f64>,
    pub tour_three_putt_rate: Option<f64>,
}

/// Holes of a section that were not scored, by why.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct NotScored {
    /// Every allowed try used without holing (ball return), or every stroke with the ball's
    /// rest not seen (play-out).
    pub limit_reached: usize,
    /// Ended abnormally (ball off the green, unreachable, hardware, …).
    pub aborted: usize,
    /// The log stops before the hole ended.
    pub unfinished: usize,
    /// Holed, but from beyond the tour's table (over 90 ft) or with no starting distance.
    pub no_baseline: usize,
}

/// The scoring of one mode's holes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreSection {
    pub mode: Mode,
    pub bands: Vec<ScoreRow>,
    pub all: ScoreRow,
    pub not_scored: NotScored,
}

/// Golf scoring of a log: a section per mode present.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GolfScore {
    pub sections: Vec<ScoreSection>,
}

/// A hole holed out (or picked up) from a known distance.
#[derive(Debug, Clone, Copy)]
struct Scored {
    start_ft: f64,
    /// Putts to hole out: the strokes played, and for a ball picked up the tour's putts from
    /// where it lay.
    putts: f64,
    tour: f64,
    picked_up: bool,
}

/// The hole's starting distance, mm (see the module doc).
pub fn start_distance_mm(hole: &Hole) -> Option<f64> {
    let first = hole.putts.first()?;
    if let Some(pf) = &first.played_from {
        return Some(pf.ball_to_cup_mm);
    }
    let c = &first.cup_mm;
    Some((c.x_mm - BALL_ADDRESS_MM[0]).hypot(c.y_mm - BALL_ADDRESS_MM[1]))
}

fn mode_of(hole: &Hole) -> Mode {
    if hole.putts.iter().any(|p| p.played_from.is_some()) {
        Mode::PlayOut
    } else {
        Mode::BallReturn
    }
}

/// Running sums of a band's scored holes: every figure of a [`ScoreRow`] is a mean or a share,
/// so a row can be added up hole by hole in constant memory.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct RowSums {
    holes: usize,
    picked_up: usize,
    start_ft: f64,
    putts: f64,
    tour: f64,
    one_putts: usize,
    three_putts: usize,
    tour_one_putt: (f64, usize),
    tour_three_putt: (f64, usize),
}

impl RowSums {
    fn add(&mut self, h: &Scored) {
        self.holes += 1;
        self.picked_up += usize::from(h.picked_up);
        self.start_ft += h.start_ft;
        self.putts += h.putts;
        self.tour += h.tour;
        self.one_putts += usize::from(!h.picked_up && h.putts == 1.0);
        self.three_putts += usize::from(h.putts >= 3.0);
        if let Some(p) = tour_one_putt(h.start_ft) {
            self.tour_one_putt.0 += p;
            self.tour_one_putt.1 += 1;
        }
        if let Some(p) = tour_three_putt(h.start_ft) {
            self.tour_three_putt.0 += p;
            self.tour_three_putt.1 += 1;
        }
    }

    fn row(&self, label: String) -> ScoreRow {
        let n = self.holes;
        let per = |sum: f64, count: usize| (count > 0).then(|| sum / count as f64);
        let gained = self.tour - self.putts;
        ScoreRow {
            label,
            holes: n,
            picked_up: self.picked_up,
            mean_start_ft: per(self.start_ft, n),
            mean_putts: per(self.putts, n),
            tour_mean_putts: per(self.tour, n),
            strokes_gained_per_hole: per(gained, n),
            strokes_gained_total: gained,
            one_putt_rate: per(self.one_putts as f64, n),
            three_putt_rate: per(self.three_putts as f64, n),
            tour_one_putt_rate: per(self.tour_one_putt.0, self.tour_one_putt.1),
            tour_three_putt_rate: per(self.tour_three_putt.0, self.tour_three_putt.1),
        }
    }
}

/// One mode's holes, added up as they come.
#[derive(Debug, Clone, Default, PartialEq)]
struct SectionSums {
    bands: [RowSums; SCORE_BANDS_FT.len()],
    all: RowSums,
    not_scored: NotScored,
}

impl SectionSums {
    fn add(&mut self, h: &Hole, mode: Mode) {
        let start = || {
            start_distance_mm(h)
                .map(|mm| mm / MM_PER_FT)
                .and_then(|ft| tour_putts(ft).map(|t| (ft, t)))
        };
        let scored = match h.outcome {
            HoleOutcome::Made(putts) => match start() {
                Some((start_ft, tour)) => Scored {
                    start_ft,
                    putts: f64::from(putts),
                    tour,
                    picked_up: false,
                },
                None => {
                    self.not_scored.no_baseline += 1;
                    return;
                }
            },
            HoleOutcome::Missed => {
                // Picked up: the strokes played and the tour's putts from where the last one
                // left the ball.
                let left = h
                    .putts
                    .last()
                    .map(|p| p.rest_distance_mm() / MM_PER_FT)
                    .and_then(tour_putts);
                match (mode, left, start()) {
                    (Mode::PlayOut, Some(left), Some((start_ft, tour))) => Scored {
                        start_ft,
                        putts: h.putts.len() as f64 + left,
                        tour,
                        picked_up: true,
                    },
                    (Mode::PlayOut, Some(_), None) => {
                        self.not_scored.no_baseline += 1;
                        return;
                    }
                    _ => {
                        self.not_scored.limit_reached += 1;
                        return;
                    }
                }
            }
            HoleOutcome::Aborted => {
                self.not_scored.aborted += 1;
                return;
            }
            HoleOutcome::Unfinished => {
                self.not_scored.unfinished += 1;
                return;
            }
        };
        self.all.add(&scored);
        let last = SCORE_BANDS_FT.len() - 1;
        if let Some(i) = SCORE_BANDS_FT
            .iter()
            .enumerate()
            .position(|(i, &(lo, hi))| {
                scored.start_ft >= lo
                    && (scored.start_ft < hi || (i == last && scored.start_ft <= hi))
            })
        {
            self.bands[i].add(&scored);
        }
    }

    fn section(&self, mode: Mode) -> ScoreSection {
        ScoreSection {
            mode,
            bands: SCORE_BANDS_FT
                .iter()
                .zip(&self.bands)
                .map(|(&(lo, hi), sums)| sums.row(format!("{lo}-{hi} ft")))
                .collect(),
            all: self.all.row("all".into()),
            not_scored: self.not_scored.clone(),
        }
    }
}

/// Golf scoring added up hole by hole in constant memory (what `arnie sim` keeps while it
/// writes a run of any length); [`compute`] is this over a whole log.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GolfStream {
    play_out: Option<SectionSums>,
    ball_return: Option<SectionSums>,
}

impl GolfStream {
    pub fn add(&mut self, hole: &Hole) {
        let mode = mode_of(hole);
        let sums = match mode {
            Mode::PlayOut => &mut self.play_out,
            Mode::BallReturn => &mut self.ball_return,
        };
        sums.get_or_insert_with(SectionSums::default)
            .add(hole, mode);
    }

    /// A section per mode seen, play-out first.
    pub fn score(&self) -> GolfScore {
        let sections = [
            (Mode::PlayOut, &self.play_out),
            (Mode::BallReturn, &self.ball_return),
        ]
        .into_iter()
        .filter_map(|(mode, sums)| sums.as_ref().map(|s| s.section(mode)))
        .collect();
        GolfScore { sections }
    }
}

/// Score `holes`: a section for the play-out holes and one for the ball-return holes, each
/// present only if the log has such holes.
pub fn compute(holes: &[Hole]) -> GolfScore {
    let mut stream = GolfStream::default();
    for h in holes {
        stream.add(h);
    }
    stream.score()
}

fn num(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.digits$}"))
}

fn signed(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:+.2}"))
}

fn pct(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{:.0}%", v * 100.0))
}

impl GolfScore {
    /// The operator's tables, one per section (bands without holes are left out).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for sec in &self.sections {
            let _ = writeln!(s);
            let _ = writeln!(s, "{}", sec.mode.title());
            let _ = writeln!(
                s,
                "{:<12} {:>6} {:>9} {:>6} {:>6} {:>8} {:>7} {:>7} {:>7} {:>7}",
                "start",
                "holes",
                "mean ft",
                "putts",
                "tour",
                "SG/hole",
                "1-putt",
                "tour",
                "3-putt",
                "tour"
            );
            for r in sec.bands.iter().filter(|r| r.holes > 0).chain([&sec.all]) {
                let _ = writeln!(
                    s,
                    "{:<12} {:>6} {:>9} {:>6} {:>6} {:>8} {:>7} {:>7} {:>7} {:>7}",
                    r.label,
                    r.holes,
                    num(r.mean_start_ft, 1),
                    num(r.mean_putts, 2),
                    num(r.tour_mean_putts, 2),
                    signed(r.strokes_gained_per_hole),
                    pct(r.one_putt_rate),
                    pct(r.tour_one_putt_rate),
                    pct(r.three_putt_rate),
                    pct(r.tour_three_putt_rate)
                );
            }
            if sec.mode == Mode::PlayOut {
                let _ = writeln!(
                    s,
                    "picked up at the stroke limit: {}, scored as the strokes played and the \
                     tour's putts from where the ball was left",
                    sec.all.picked_up
                );
            }
            let n = &sec.not_scored;
            let _ = writeln!(
                s,
                "not holed out, not scored: {} at the {} limit{}, {} aborted, {} unfinished; \
                 {} holed beyond the tour's 90 ft table",
                n.limit_reached,
                match sec.mode {
                    Mode::PlayOut => "stroke",
                    Mode::BallReturn => "try",
                },
                match sec.mode {
                    Mode::PlayOut => " with the ball not seen",
                    Mode::BallReturn => "",
                },
                n.aborted,
                n.unfinished,
                n.no_baseline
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
    fn the_baseline_holds_the_published_anchor_points() {
        let near = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol;
        assert!(near(tour_putts(8.0).unwrap(), 1.50, 1e-12));
        assert!(near(tour_putts(22.0).unwrap(), 1.9, 0.01));
        assert!(near(tour_putts(33.0).unwrap(), 2.0, 0.01));
        assert!(near(tour_one_putt(10.0).unwrap(), 0.40, 1e-12));
        assert!(near(tour_one_putt(15.0).unwrap(), 0.23, 1e-12));
        assert!(near(tour_one_putt(20.0).unwrap(), 0.15, 1e-12));
        // Interpolated halfway between 10 and 15 ft.
        assert!(near(tour_putts(12.5).unwrap(), (1.61 + 1.78) / 2.0, 1e-12));
        // Three-putt shares implied by the two tables.
        assert!(near(tour_three_putt(10.0).unwrap(), 0.01, 1e-9));
        assert!(near(tour_three_putt(20.0).unwrap(), 0.02, 1e-9));
        assert!(near(tour_three_putt(40.0).unwrap(), 0.10, 1e-9));
        assert!(near(tour_three_putt(5.0).unwrap(), 0.0, 1e-9));
        // Inside a foot every putt drops; beyond the tables there is no baseline.
        assert_eq!(tour_putts(0.2), Some(1.0));
        assert_eq!(tour_putts(91.0), None);
        assert_eq!(tour_one_putt(61.0), None);
        assert_eq!(tour_putts(f64::NAN), None);
        assert_eq!(tour_putts(-1.0), None);
        // The baseline never falls with distance.
        let mut last = 0.0;
        for i in 0..=900 {
            let t = tour_putts(f64::from(i) / 10.0).unwrap();
            assert!(t >= last);
            last = t;
        }
    }

    #[test]
    fn the_default_address_is_the_sessions() {
        assert_eq!(
            BALL_ADDRESS_MM,
            crate::session::SessionConfig::default().ball_address_mm
        );
    }
}
