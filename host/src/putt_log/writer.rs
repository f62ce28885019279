//! Appending records to a putt log durably: one line per record, flushed and fsynced before
//! `append` returns, so a putt the session reports complete survives a crash or a power cut.
//! The writer never rewrites, truncates or seeks back: it only ever adds bytes at the end.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::record::PuttRecord;
use super::LogError;

/// An open putt log, positioned for appending.
#[derive(Debug)]
pub struct PuttLog {
    file: File,
    path: PathBuf,
    /// The file does not end with a newline (a torn record from a crash, or a failed write of
    /// ours), so the next record must start on a fresh line.
    needs_newline: bool,
}

impl PuttLog {
    /// Open `path` for appending, creating it (and fsyncing its directory) if it does not
    /// exist. Existing content is never altered; if it ends mid-line, the next record starts
    /// on a new line so the torn one stays a separate, skippable line.
    pub fn open_append(path: impl AsRef<Path>) -> Result<Self, LogError> {
        let path = path.as_ref().to_path_buf();
        let existed = path.exists();
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(&path)
            .map_err(|source| LogError::Open {
                path: path.clone(),
                source,
            })?;
        let needs_newline = ends_mid_line(&mut file).map_err(|source| LogError::Open {
            path: path.clone(),
            source,
        })?;
        if !existed {
            sync_parent_dir(&path).map_err(|source| LogError::Sync {
                path: path.clone(),
                source,
            })?;
        }
        Ok(PuttLog {
            file,
            path,
            needs_newline,
        })
    }

    /// The log's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Append one record as one JSON line, then flush and fsync. When this returns `Ok` the
    /// record is on stable storage.
    pub fn append(&mut self, record: &PuttRecord) -> Result<(), LogError> {
        self.append_unsynced(std::slice::from_ref(record))?;
        self.sync()
    }

    /// Append `records` as JSON lines in one write, without waiting for stable storage: for
    /// simulated runs that write thousands of holes a second and call [`Self::sync`] now and
    /// then and at the end. A crash may lose the lines not yet synced, whole, and tear at
    /// most the last one.
    pub fn append_unsynced(&mut self, records: &[PuttRecord]) -> Result<(), LogError> {
        let mut lines = Vec::with_capacity(1024 * records.len());
        if self.needs_newline {
            lines.push(b'\n');
        }
        for record in records {
            serde_json::to_writer(&mut lines, record).map_err(LogError::Encode)?;
            lines.push(b'\n');
        }
        // One write of the whole lines: with O_APPEND a crash leaves at most one torn line.
        if let Err(source) = self.file.write_all(&lines) {
            // Part of a line may have reached the file; start the next one afresh.
            self.needs_newline = true;
            return Err(LogError::Write {
                path: self.path.clone(),
                source,
            });
        }
        self.needs_newline = false;
        self.file.flush().map_err(|source| LogError::Write {
            path: self.path.clone(),
            source,
        })
    }

    /// Wait until everything appended is on stable storage (fsync).
    pub fn sync(&mut self) -> Result<(), LogError> {
        self.file.sync_data().map_err(|source| LogError::Sync {
            path: self.path.clone(),
            source,
        })
    }
}

/// Where a session puts its records: the durable log file for a real session, or memory for
/// simulations that collect a hole's records on a worker thread and write them in hole order.
pub trait PuttSink {
    /// Take one record. For a [`PuttLog`], `Ok` means it is on stable storage.
    fn record(&mut self, record: &PuttRecord) -> Result<(), LogError>;
}

impl PuttSink for PuttLog {
    fn record(&mut self, record: &PuttRecord) -> Result<(), LogError> {
        self.append(record)
    }
}

impl PuttSink for Vec<PuttRecord> {
    fn record(&mut self, record: &PuttRecord) -> Result<(), LogError> {
        self.push(record.clone());
        Ok(())
    }
}

/// Whether the file's last byte is something other than a newline. Reads only the last byte;
/// the file stays in append mode, so the read position does not affect where writes go.
fn ends_mid_line(file: &mut File) -> std::io::Result<bool> {
    let len = file.metadata()?.len();
    if len == 0 {
        return Ok(false);
    }
    file.seek(SeekFrom::Start(len - 1))?;
    let mut last = [0u8; 1];
    file.read_exact(&mut last)?;
    Ok(last[0] != b'\n')
}

/// Make a newly created file's directory entry durable too.
fn sync_parent_dir(path: &Path) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    // Directories can be opened read-only and fsynced on Unix; elsewhere this is best effort.
    match File::open(dir) {
        Ok(d) => match d.sync_all() {
            Ok(()) => Ok(()),
            Err(e) if cfg!(unix) => Err(e),
            Err(_) => Ok(()),
        },
        Err(e) if cfg!(unix) => Err(e),
        Err(_) => Ok(()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::putt_log::record::*;

    fn sample(hole: u32, try_number: u32, holed: bool) -> PuttRecord {
        PuttRecord::putt(
            "s1",
            hole,
            "rig-test",
            Putt {
                try_number,
                max_tries: 3,
                cup_mm: PointMm::new(100.0, 4000.0, 0.0),
                distance_in: 157.6,
                distance_mm: 4001.2,
                policy: "arnie".into(),
                strategy: "approach".into(),
                speed_code: 252,
                pitch_steps: 65,
                theta3_rad: 0.05,
                adjustment_rad: 0.0,
                path: vec![PathSample {
                    t_s: 0.0,
                    x_mm: 0.0,
                    y_mm: 300.0,
                    z_mm: 21.3,
                }],
                closest_mm: PointMm::new(140.0, 4000.0, 21.3),
                closest_distance_mm: 40.0,
                rest_mm: PointMm::new(150.0, 4200.0, 21.3),
                miss: (!holed).then_some(Miss {
                    side: MissSide::Right,
                    lateral_mm: 40.0,
                    length: Length::Long,
                    along_mm: 200.0,
                }),
                holed,
                thresholds: Thresholds {
                    cup_left: 60,
                    cup_right: 62,
                    ball: 250,
                },
                capture: None,
                roll: None,
                played_from: None,
                ball_lost: false,
                planned: None,
            },
        )
    }

    #[test]
    fn appends_one_line_per_record_and_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("putts.jsonl");
        let a = sample(1, 1, false);
        let b = sample(1, 2, true);
        PuttLog::open_append(&path).unwrap().append(&a).unwrap();
        PuttLog::open_append(&path).unwrap().append(&b).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        assert!(text.ends_with('\n'));
        let back: PuttRecord = serde_json::from_str(lines[0]).unwrap();
        assert_eq!(back, a);
        let back: PuttRecord = serde_json::from_str(lines[1]).unwrap();
        assert_eq!(back, b);
        assert!(lines[0].contains("\"kind\":\"putt\""));
        assert!(lines[0].contains("\"try\":1"));
        let v = crate::putt_log::SCHEMA_VERSION;
        assert!(lines[0].contains(&format!("\"schema_version\":{v}")));
    }

    #[test]
    fn a_batch_is_one_line_per_record_after_a_torn_tail() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("putts.jsonl");
        std::fs::write(&path, "{\"torn").unwrap();
        let recs = [sample(1, 1, false), sample(1, 2, false), sample(1, 3, true)];
        let mut log = PuttLog::open_append(&path).unwrap();
        log.append_unsynced(&recs[..2]).unwrap();
        log.append_unsynced(&recs[2..]).unwrap();
        log.sync().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4, "{text}");
        assert_eq!(lines[0], "{\"torn");
        for (line, rec) in lines[1..].iter().zip(&recs) {
            assert_eq!(&serde_json::from_str::<PuttRecord>(line).unwrap(), rec);
        }
        assert!(text.ends_with('\n'));
    }

    #[test]
    fn torn_tail_is_kept_and_next_record_starts_on_a_fresh_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("putts.jsonl");
        let good = serde_json::to_string(&sample(1, 1, false)).unwrap();
        let torn = &good[..good.len() / 2];
        let before = format!("{good}\n{torn}");
        std::fs::write(&path, &before).unwrap();
        let next = sample(1, 2, true);
        PuttLog::open_append(&path).unwrap().append(&next).unwrap();
        let after = std::fs::read_to_string(&path).unwrap();
        assert!(after.starts_with(&before), "old bytes must be untouched");
        let lines: Vec<&str> = after.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[1], torn);
        let back: PuttRecord = serde_json::from_str(lines[2]).unwrap();
        assert_eq!(back, next);
    }

    #[test]
    fn aborted_hole_round_trips() {
        let rec = PuttRecord::hole_aborted(
            "s1",
            4,
            "rig-test",
            HoleAborted {
                try_number: 2,
                reason: AbortReason::LinkLost,
                message: "arm controller stopped answering".into(),
                cup_mm: None,
                distance_in: Some(150.0),
            },
        );
        let text = serde_json::to_string(&rec).unwrap();
        assert!(text.contains("\"kind\":\"hole_aborted\""));
        assert!(text.contains("\"reason\":\"link_lost\""));
        assert_eq!(serde_json::from_str::<PuttRecord>(&text).unwrap(), rec);
    }

    #[test]
    fn time_is_rfc3339_utc() {
        let t = LogTime::from_unix_seconds(1_800_000_000).unwrap();
        assert_eq!(t.to_rfc3339(), "2027-01-15T08:00:00Z");
        let rec = sample(1, 1, true);
        let text = serde_json::to_string(&rec).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let s = v["time_utc"].as_str().unwrap();
        assert!(s.ends_with('Z'), "{s}");
    }

    #[test]
    fn missing_directory_is_a_typed_error() {
        let dir = tempfile::tempdir().unwrap();
        let err = PuttLog::open_append(dir.path().join("no/such/dir/log.jsonl")).unwrap_err();
        assert!(matches!(err, LogError::Open { .. }), "{err}");
    }
}
