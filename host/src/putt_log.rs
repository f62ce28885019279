//! The putt log: one JSON Lines record per putt (or per hole that ended abnormally), appended
//! and fsynced before the next putt begins, and everything done with it afterwards — a reader
//! that survives torn and malformed lines, the seed paper's success table, golf scoring against
//! the tour, plots and export.
//!
//! The log is append-only. Nothing in this module ever rewrites or truncates a log file.

use std::path::PathBuf;

pub mod bounds;
pub mod export;
pub mod holes;
pub mod plot;
pub mod reader;
pub mod record;
pub mod scoring;
pub mod stats;
pub mod summary;
pub mod writer;

pub use holes::{group_holes, Hole, HoleOutcome};
pub use reader::{read_log, LoadedLog, LogWarning, LoggedRecord};
pub use record::{
    AbortReason, CallLog, FilteredSample, GreenPoseLog, HoleAborted, LaunchLog, Length, LogTime,
    Miss, MissSide, PathSample, PlannedBreak, PlayedFrom, PointMm, PredictionLog, Putt, PuttEvent,
    PuttRecord, RawPoint, Roll, Thresholds, SCHEMA_VERSION,
};
pub use stats::{parse_bands, Band, StatsTable};
pub use writer::{PuttLog, PuttSink};

/// What can go wrong writing or reading a putt log.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    #[error("cannot open putt log {path}: {source}")]
    Open {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write to putt log {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot fsync putt log {path}: {source}")]
    Sync {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot read putt log {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot encode putt record: {0}")]
    Encode(serde_json::Error),
    #[error(
        "{path} line {line}: record has schema version {found}, newer than the {supported} \
         this build of arnie understands; use a newer arnie to read this log"
    )]
    NewerSchema {
        path: PathBuf,
        line: usize,
        found: u32,
        supported: u32,
    },
}
