//! Reading a putt log back, tolerating what a crash can leave behind: a torn last line is
//! skipped with a warning naming it, a malformed line elsewhere is reported by number and
//! skipped, and a record from a newer schema is refused outright rather than misread.
//! The file is opened read-only.

use std::fmt;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::record::{PuttRecord, SCHEMA_VERSION};
use super::LogError;

/// A record and the line it came from (1-based).
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedRecord {
    pub line: usize,
    pub record: PuttRecord,
}

/// Something skipped while reading, to tell the operator about.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogWarning {
    /// The last line has no newline and does not parse: a write cut short by a crash.
    TornLastLine { path: PathBuf, line: usize },
    /// A line that is not a valid record, with why.
    Malformed {
        path: PathBuf,
        line: usize,
        reason: String,
    },
}

impl fmt::Display for LogWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogWarning::TornLastLine { path, line } => write!(
                f,
                "{}: skipping torn last line {line} (incomplete record, likely a crash mid-write)",
                path.display()
            ),
            LogWarning::Malformed { path, line, reason } => write!(
                f,
                "{}: skipping malformed line {line}: {reason}",
                path.display()
            ),
        }
    }
}

/// Everything readable from one log file.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedLog {
    pub path: PathBuf,
    pub records: Vec<LoggedRecord>,
    pub warnings: Vec<LogWarning>,
}

/// Just enough of a record to learn its schema version before trusting its layout.
#[derive(Deserialize)]
struct VersionProbe {
    schema_version: Option<u32>,
}

/// Read every record of the log at `path`.
pub fn read_log(path: impl AsRef<Path>) -> Result<LoadedLog, LogError> {
    let path = path.as_ref().to_path_buf();
    let file = File::open(&path).map_err(|source| LogError::Read {
        path: path.clone(),
        source,
    })?;
    read_log_from(BufReader::new(file), &path)
}

/// Read records from any buffered source; `path` names it in messages.
pub fn read_log_from(mut src: impl BufRead, path: &Path) -> Result<LoadedLog, LogError> {
    let mut records = Vec::new();
    let mut warnings = Vec::new();
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let n = src
            .read_until(b'\n', &mut buf)
            .map_err(|source| LogError::Read {
                path: path.to_path_buf(),
                source,
            })?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let terminated = buf.last() == Some(&b'\n');
        let body = trim_ascii(&buf);
        if body.is_empty() {
            continue;
        }
        match parse_line(body) {
            Ok(record) => records.push(LoggedRecord {
                line: line_no,
                record,
            }),
            Err(LineError::Newer(found)) => {
                return Err(LogError::NewerSchema {
                    path: path.to_path_buf(),
                    line: line_no,
                    found,
                    supported: SCHEMA_VERSION,
                })
            }
            // Only the very last line can be torn: the writer puts each record in one write
            // ending with a newline, and restarts on a fresh line after a torn one.
            Err(LineError::Bad(_)) if !terminated => warnings.push(LogWarning::TornLastLine {
                path: path.to_path_buf(),
                line: line_no,
            }),
            Err(LineError::Bad(reason)) => warnings.push(LogWarning::Malformed {
                path: path.to_path_buf(),
                line: line_no,
                reason,
            }),
        }
    }
    Ok(LoadedLog {
        path: path.to_path_buf(),
        records,
        warnings,
    })
}

enum LineError {
    Newer(u32),
    Bad(String),
}

fn parse_line(body: &[u8]) -> Result<PuttRecord, LineError> {
    let probe: VersionProbe = serde_json::from_slice(body)
        .map_err(|e| LineError::Bad(format!("not a JSON object: {e}")))?;
    match probe.schema_version {
        None => return Err(LineError::Bad("no schema_version field".into())),
        Some(v) if v > SCHEMA_VERSION => return Err(LineError::Newer(v)),
        Some(0) => return Err(LineError::Bad("schema_version 0 does not exist".into())),
        Some(_) => {}
    }
    let record: PuttRecord =
        serde_json::from_slice(body).map_err(|e| LineError::Bad(e.to_string()))?;
    validate(&record).map_err(LineError::Bad)?;
    Ok(record)
}

/// Checks serde cannot express: values a real session never writes.
fn validate(r: &PuttRecord) -> Result<(), String> {
    super::bounds::check_record(r)
}

fn trim_ascii(b: &[u8]) -> &[u8] {
    let start = b
        .iter()
        .position(|c| !c.is_ascii_whitespace())
        .unwrap_or(b.len());
    let end = b
        .iter()
        .rposition(|c| !c.is_ascii_whitespace())
        .map_or(start, |i| i + 1);
    &b[start..end.max(start)]
}
