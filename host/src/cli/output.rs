//! What the operator's terminal sees and sends: stdout lines written through a checked writer
//! (a closed pipe or a full disk is an error that ends the job, never a panic), and the
//! signals that interrupt a job (Ctrl-C, SIGTERM, SIGHUP), all handled alike.

use std::fmt::Display;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

/// Write one line to stdout and flush it, so a reader that has gone is noticed at once.
pub fn line(text: impl Display) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{text}")?;
    out.flush()
}

/// Write text as it is (no newline added) to stdout and flush it.
pub fn text(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()
}

/// A stdout write that failed, as the job's error: "writing output: Broken pipe".
pub fn write_failed(e: std::io::Error) -> anyhow::Error {
    anyhow::Error::new(e).context("writing output")
}

type Action = Box<dyn Fn() + Send + Sync>;

struct Signals {
    raised: Arc<AtomicBool>,
    actions: Mutex<Vec<Action>>,
}

static SIGNALS: OnceLock<Result<Signals, String>> = OnceLock::new();

fn signals() -> &'static Result<Signals, String> {
    SIGNALS.get_or_init(|| {
        let raised = Arc::new(AtomicBool::new(false));
        let flag = raised.clone();
        ctrlc::set_handler(move || {
            flag.store(true, Ordering::SeqCst);
            if let Some(Ok(s)) = SIGNALS.get() {
                for a in s
                    .actions
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .iter()
                {
                    a();
                }
            }
        })
        .map_err(|e| e.to_string())?;
        Ok(Signals {
            raised,
            actions: Mutex::new(Vec::new()),
        })
    })
}

/// Catch SIGINT, SIGTERM and SIGHUP: the returned flag is set on the first of them, and
/// `action` runs then (e.g. trigger a controller's Stop). The flag is shared by every caller.
pub fn on_interrupt(action: impl Fn() + Send + Sync + 'static) -> Arc<AtomicBool> {
    match signals() {
        Ok(s) => {
            s.actions
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .push(Box::new(action));
            s.raised.clone()
        }
        Err(e) => {
            eprintln!(
                "arnie: cannot catch Ctrl-C, SIGTERM or SIGHUP ({e}); the job cannot be \
                 stopped cleanly"
            );
            Arc::new(AtomicBool::new(false))
        }
    }
}

/// Whether SIGINT, SIGTERM or SIGHUP has arrived since [`on_interrupt`] was first called.
pub fn interrupted() -> bool {
    matches!(SIGNALS.get(), Some(Ok(s)) if s.raised.load(Ordering::SeqCst))
}
