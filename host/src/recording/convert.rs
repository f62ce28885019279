//! Turning ARNIE's older files into MCAP: a recorded directory (`index.csv` and its images)
//! into a recording's camera channels, and a putt log into its putt-log, scene and ball-speed
//! channels.

use std::path::Path;
use std::time::Duration;

use super::{RecordingError, SessionRecording};
use crate::capture::replay::read_index;
use crate::capture::{CaptureError, GreyFrame, TimedFrame};
use crate::putt_log::PuttRecord;

/// What went wrong converting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConvertError {
    #[error(transparent)]
    Capture(#[from] CaptureError),
    #[error(transparent)]
    Recording(#[from] RecordingError),
}

/// Write the frames of the recorded directory `dir` to a new MCAP file `out`, in capture-time
/// order. Returns the number of frames written.
pub fn directory_to_mcap(dir: &Path, out: &Path) -> Result<u64, ConvertError> {
    let mut entries = read_index(dir)?;
    entries.sort_by_key(|e| (e.t, e.side));
    let rec = SessionRecording::new()?.record_to(out)?;
    let mut n = 0;
    for e in &entries {
        let frame = GreyFrame::load(dir.join(&e.file)).map_err(CaptureError::from)?;
        rec.frame(e.side, &TimedFrame { t: e.t, frame });
        n += 1;
    }
    rec.finish()?;
    Ok(n)
}

/// Write putt-log records to a new MCAP file `out`, each at its own log time (`time_utc`),
/// with each putt's cup, path and ball speed. Returns the number of records written.
pub fn putt_log_to_mcap(records: &[PuttRecord], out: &Path) -> Result<u64, ConvertError> {
    let unix_ns =
        |r: &PuttRecord| u64::try_from(r.time_utc.datetime().unix_timestamp_nanos()).unwrap_or(0);
    let start = records.iter().map(unix_ns).min().unwrap_or(0);
    let rec = SessionRecording::starting_at(start)?.record_to(out)?;
    let mut n = 0;
    for r in records {
        rec.advance_to(Duration::from_nanos(unix_ns(r).saturating_sub(start)));
        rec.putt_record(r);
        n += 1;
    }
    rec.finish()?;
    Ok(n)
}
