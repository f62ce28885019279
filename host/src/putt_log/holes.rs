//! Putts grouped into holes: a hole is keyed by (session id, hole number), its distance is the
//! D measured for its first putt, and its outcome says whether it was made and on which try.

use std::collections::HashMap;

use super::reader::LoadedLog;
use super::record::{HoleAborted, Putt, PuttEvent};

/// How a hole ended, as far as the log tells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoleOutcome {
    /// Holed on this try (from 1).
    Made(u32),
    /// Every allowed try was used and none went in.
    Missed,
    /// Ended abnormally (see the hole's `aborted`).
    Aborted,
    /// The log stops before the hole was finished (e.g. the session was killed).
    Unfinished,
}

/// One hole and its putts in try order.
#[derive(Debug, Clone, PartialEq)]
pub struct Hole {
    pub session_id: String,
    pub hole: u32,
    /// D of the first putt (or of the abort record if no putt was made), inches.
    pub distance_in: Option<f64>,
    pub putts: Vec<Putt>,
    pub aborted: Option<HoleAborted>,
    pub outcome: HoleOutcome,
}

impl Hole {
    /// Whether the hole counts in success rates: made, or missed with every try used.
    pub fn finished(&self) -> bool {
        matches!(self.outcome, HoleOutcome::Made(_) | HoleOutcome::Missed)
    }

    /// Whether it was made within `k` tries.
    pub fn made_within(&self, k: u32) -> bool {
        matches!(self.outcome, HoleOutcome::Made(t) if t <= k)
    }
}

/// Group the records of the given logs into holes, in order of each hole's first record.
pub fn group_holes<'a>(logs: impl IntoIterator<Item = &'a LoadedLog>) -> Vec<Hole> {
    let mut index: HashMap<(String, u32), usize> = HashMap::new();
    let mut holes: Vec<Hole> = Vec::new();
    for log in logs {
        for lr in &log.records {
            let r = &lr.record;
            let key = (r.session_id.clone(), r.hole);
            let i = *index.entry(key).or_insert_with(|| {
                holes.push(Hole {
                    session_id: r.session_id.clone(),
                    hole: r.hole,
                    distance_in: None,
                    putts: Vec::new(),
                    aborted: None,
                    outcome: HoleOutcome::Unfinished,
                });
                holes.len() - 1
            });
            let h = &mut holes[i];
            match &r.event {
                PuttEvent::Putt(p) => h.putts.push(p.clone()),
                PuttEvent::HoleAborted(a) => {
                    if h.aborted.is_none() {
                        h.aborted = Some(a.clone());
                    }
                }
            }
        }
    }
    for h in &mut holes {
        h.putts.sort_by_key(|p| p.try_number);
        h.distance_in = h
            .putts
            .first()
            .map(|p| p.distance_in)
            .or_else(|| h.aborted.as_ref().and_then(|a| a.distance_in));
        h.outcome = outcome_of(h);
    }
    holes
}

fn outcome_of(h: &Hole) -> HoleOutcome {
    if let Some(p) = h.putts.iter().find(|p| p.holed) {
        return HoleOutcome::Made(p.try_number);
    }
    if h.aborted.is_some() {
        return HoleOutcome::Aborted;
    }
    match h.putts.last() {
        Some(last) if last.try_number >= last.max_tries => HoleOutcome::Missed,
        _ => HoleOutcome::Unfinished,
    }
}
