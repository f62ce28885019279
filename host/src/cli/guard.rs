//! What a job may write to, checked before it starts: an output replaces only a regular file
//! (never a symlink, FIFO, device or directory) and never one of the job's own inputs; a putt
//! log is appended to only when it is new, empty, or already a putt log.

use std::io::{BufRead, Read};
use std::path::Path;

use anyhow::anyhow;

use super::Failure;
use crate::putt_log::PuttRecord;

/// An input of the same job, by the flag that named it.
pub type Input<'a> = (&'a str, &'a Path);

/// Whether two paths name the same file (same device and inode), both existing.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

fn kind(ft: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_socket() {
            return "a socket";
        }
        if ft.is_block_device() || ft.is_char_device() {
            return "a device";
        }
    }
    if ft.is_symlink() {
        "a symbolic link"
    } else if ft.is_dir() {
        "a directory"
    } else if ft.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// Check an output file before the job runs: a new path in an existing directory, or an
/// existing regular file that is none of `inputs`.
pub fn check_output(flag: &str, out: &Path, inputs: &[Input<'_>]) -> Result<(), Failure> {
    let shown = out.display();
    match std::fs::symlink_metadata(out) {
        Ok(m) if !m.file_type().is_file() => {
            return Err(Failure::Config(anyhow!(
                "{flag} {shown} is {}; an output replaces only a regular file",
                kind(m.file_type())
            )))
        }
        Ok(_) => {
            for (in_flag, input) in inputs {
                if same_file(out, input) {
                    return Err(Failure::Config(anyhow!(
                        "{flag} {shown} is the same file as {in_flag} {}; refusing to write \
                         over an input",
                        input.display()
                    )));
                }
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let dir = match out.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            if !dir.is_dir() {
                return Err(Failure::Config(anyhow!(
                    "{flag} {shown}: directory {} does not exist",
                    dir.display()
                )));
            }
        }
        Err(e) => return Err(Failure::Config(anyhow!("{flag} {shown}: {e}"))),
    }
    Ok(())
}

/// Check an output directory before the job runs: a directory or a new path, not a file.
pub fn check_output_dir(flag: &str, out: &Path) -> Result<(), Failure> {
    match std::fs::metadata(out) {
        Ok(m) if !m.is_dir() => Err(Failure::Config(anyhow!(
            "{flag} {} is {}, not a directory",
            out.display(),
            kind(m.file_type())
        ))),
        _ => Ok(()),
    }
}

/// Check a putt log before the job appends to it: an output as [`check_output`] has it, and,
/// when it has content, a file whose first line is a putt record.
pub fn check_log(flag: &str, log: &Path, inputs: &[Input<'_>]) -> Result<(), Failure> {
    check_output(flag, log, inputs)?;
    let Ok(file) = std::fs::File::open(log) else {
        return Ok(()); // New; opening it for appending reports any other trouble.
    };
    let mut first = String::new();
    // A record is a few kilobytes; a first "line" longer than this is no putt log.
    let read = std::io::BufReader::new(file)
        .take(4 << 20)
        .read_line(&mut first);
    let first = match read {
        Ok(0) => return Ok(()),
        Ok(_) => first,
        Err(e) => {
            return Err(Failure::Config(anyhow!(
                "{flag} {}: not a putt log ({e})",
                log.display()
            )))
        }
    };
    if first.trim().is_empty() {
        return Ok(());
    }
    serde_json::from_str::<PuttRecord>(first.trim_end()).map_err(|e| {
        Failure::Config(anyhow!(
            "{flag} {} is not a putt log (line 1 is not a putt record: {e}); give a new file or \
             an existing putt log",
            log.display()
        ))
    })?;
    Ok(())
}
