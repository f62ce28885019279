//! Helpers for the hardware-in-the-loop tests in `tests/tests/`: locating and starting the
//! `firmware-sim` and `arnie` binaries as separate processes.
//!
//! The binaries are built once per test process with the same cargo and target directory as
//! the tests themselves (`cargo build --profile test -p host -p firmware-sim --bins`, or
//! `--profile release` for benchmarks), so they always run the code of this checkout.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Paths of the two executables.
#[derive(Debug, Clone)]
pub struct Binaries {
    pub arnie: PathBuf,
    pub firmware_sim: PathBuf,
}

/// Errors starting the binaries.
#[derive(Debug)]
pub enum HilError {
    Build(String),
    Spawn(String),
    Ports(String),
}

impl std::fmt::Display for HilError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HilError::Build(s) => write!(f, "building the binaries failed: {s}"),
            HilError::Spawn(s) => write!(f, "starting a binary failed: {s}"),
            HilError::Ports(s) => write!(f, "firmware-sim did not report its ports: {s}"),
        }
    }
}

impl std::error::Error for HilError {}

/// The profile directory the running test executable lives in (`target/<profile>`).
fn profile_dir() -> Result<PathBuf, HilError> {
    let exe = std::env::current_exe().map_err(|e| HilError::Build(e.to_string()))?;
    // target/<profile>/deps/<test>
    exe.parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .ok_or_else(|| HilError::Build(format!("unexpected test path {}", exe.display())))
}

/// Build (once) and locate the binaries.
pub fn binaries() -> Result<&'static Binaries, HilError> {
    static BINS: OnceLock<Result<Binaries, String>> = OnceLock::new();
    BINS.get_or_init(|| {
        let dir = profile_dir().map_err(|e| e.to_string())?;
        let target = dir
            .parent()
            .ok_or_else(|| "no target directory".to_string())?
            .to_path_buf();
        // Benchmarks run from target/release (bench profile), tests from target/debug.
        let profile = if dir.ends_with("release") {
            "release"
        } else {
            "test"
        };
        let status = Command::new(env!("CARGO"))
            .args([
                "build",
                "--profile",
                profile,
                "-p",
                "host",
                "-p",
                "firmware-sim",
                "--bins",
            ])
            .env("CARGO_TARGET_DIR", &target)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(Stdio::null())
            .status()
            .map_err(|e| e.to_string())?;
        if !status.success() {
            return Err(format!("cargo build exited with {status}"));
        }
        let exe = |n: &str| dir.join(format!("{n}{}", std::env::consts::EXE_SUFFIX));
        Ok(Binaries {
            arnie: exe("arnie"),
            firmware_sim: exe("firmware-sim"),
        })
    })
    .as_ref()
    .map_err(|e| HilError::Build(e.clone()))
}

/// A running `firmware-sim`. Killed when dropped; it also exits by itself when its standard
/// input (held here) closes, so a crashed test leaves nothing behind.
#[derive(Debug)]
pub struct Sim {
    child: Child,
    _stdin: ChildStdin,
    pub arm: String,
    pub base: String,
}

impl Sim {
    /// Start `firmware-sim` with extra arguments and wait for its port line.
    pub fn start(args: &[&str]) -> Result<Sim, HilError> {
        let bins = binaries()?;
        let mut child = Command::new(&bins.firmware_sim)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| HilError::Spawn(e.to_string()))?;
        let stdin = child
            .stdin
            .take()
            .ok_or_else(|| HilError::Spawn("no stdin".into()))?;
        let stdout = child
            .stdout
            .take()
            .ok_or_else(|| HilError::Spawn("no stdout".into()))?;
        let mut line = String::new();
        BufReader::new(stdout)
            .read_line(&mut line)
            .map_err(|e| HilError::Ports(e.to_string()))?;
        let v: serde_json::Value =
            serde_json::from_str(&line).map_err(|e| HilError::Ports(format!("{e}: {line:?}")))?;
        let port = |k: &str| {
            v[k].as_str()
                .map(str::to_string)
                .ok_or_else(|| HilError::Ports(format!("no {k:?} in {line:?}")))
        };
        Ok(Sim {
            arm: port("arm")?,
            base: port("base")?,
            child,
            _stdin: stdin,
        })
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Run `arnie` with `args` to completion (killed after `timeout`).
pub fn arnie(args: &[&str], timeout: Duration) -> Result<Output, HilError> {
    let bins = binaries()?;
    let mut child = Command::new(&bins.arnie)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| HilError::Spawn(e.to_string()))?;
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if start.elapsed() > timeout => {
                let _ = child.kill();
                break;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(HilError::Spawn(e.to_string())),
        }
    }
    child
        .wait_with_output()
        .map_err(|e| HilError::Spawn(e.to_string()))
}

/// Start `arnie` without waiting for it.
pub fn arnie_spawn(args: &[&str]) -> Result<Child, HilError> {
    let bins = binaries()?;
    Command::new(&bins.arnie)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| HilError::Spawn(e.to_string()))
}

/// The one JSON line an `arnie arm|base` subcommand prints, or the process's stderr.
pub fn json(out: &Output) -> Result<serde_json::Value, String> {
    if !out.status.success() {
        return Err(format!(
            "arnie failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let s = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(s.trim()).map_err(|e| format!("{e}: {s:?}"))
}
