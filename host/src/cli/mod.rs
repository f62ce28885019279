//! The command line: one subcommand per operator job. Each job's arguments and its runner live
//! in a module of their own; this file only dispatches and maps errors to exit codes:
//! 0 ok, 1 the job ran and ended early or failed (including output that cannot be written),
//! 2 usage or configuration, 130 interrupted by SIGINT, SIGTERM or SIGHUP.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod arm;
pub mod base;
pub mod calibrate_cameras;
pub mod calibrate_putter;
pub mod choice;
pub mod detect;
pub mod guard;
pub mod log;
pub mod output;
pub mod play;
pub mod record;
pub mod serial;
pub mod sim;
pub mod triangulate;

/// How a job ended, mapped onto the documented exit codes.
#[derive(Debug)]
pub enum Failure {
    /// The job ran and failed (exit 1), e.g. no cup found.
    Job(anyhow::Error),
    /// Bad usage or configuration (exit 2), e.g. a malformed rig file.
    Config(anyhow::Error),
    /// Stopped by SIGINT (Ctrl-C), SIGTERM or SIGHUP (exit 130) after Stop was sent.
    Interrupted,
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Job(e)
    }
}

pub type JobResult = Result<(), Failure>;

/// What a job that needs the simulated rig says in a build without it (the real robot's
/// `--no-default-features` build, which links neither the simulated world nor its renderer).
#[cfg(not(feature = "sim"))]
fn without_sim(job: &str) -> Failure {
    Failure::Config(anyhow::anyhow!(
        "{job} needs the simulated rig, and this arnie was built without it (cargo feature \
         `sim`); use --rig with a rig file, or build with the default features"
    ))
}

#[derive(Debug, Parser)]
#[command(
    name = "arnie",
    version,
    about = "ARNIE, a putting robot with binocular stereo vision"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Play a putting session (simulated rig by default, real hardware with --rig).
    Play(play::Args),
    /// Drive the arm controller directly: home, step, status.
    Arm(arm::Args),
    /// Drive the mobile base controller directly: rotate, translate, status.
    Base(base::Args),
    /// Calibrate the cameras or the putter.
    #[command(subcommand)]
    Calibrate(Calibrate),
    /// Triangulate stereo pixel pairs into 3D points with a calibrated rig.
    Triangulate(triangulate::Args),
    /// Find the cup or the ball in grey frames.
    Detect(detect::Args),
    /// Analyse putt logs: stats, plots, export.
    Log(log::Args),
    /// Monte Carlo putting on the simulated rig.
    Sim(sim::Args),
    /// Recordings in MCAP: convert a recorded directory.
    Record(record::Args),
}

#[derive(Debug, Subcommand)]
pub enum Calibrate {
    /// Calibrate both cameras from known 3D points and their pixels.
    Cameras(calibrate_cameras::Args),
    /// Build the putter table from putts on a flat green.
    Putter(calibrate_putter::Args),
}

/// Parse the process arguments. Every option that takes a value accepts a negative number
/// (`--angle-deg -10`), so a value out of range gets the option's own message, not clap's
/// "unexpected argument '-1' found".
fn parse() -> Result<Cli, clap::Error> {
    use clap::{CommandFactory, FromArgMatches};
    let matches = negative_numbers(Cli::command()).try_get_matches()?;
    Cli::from_arg_matches(&matches)
}

fn negative_numbers(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| {
        if a.get_action().takes_values() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    })
    .mut_subcommands(negative_numbers)
}

/// Exit code of a job stopped by SIGINT, SIGTERM or SIGHUP (128 + SIGINT, as shells report).
pub const EXIT_INTERRUPTED: u8 = 130;

/// Parse the process arguments, run the job, and return the exit code.
pub fn run() -> ExitCode {
    let cli = match parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result = match cli.command {
        Command::Play(a) => play::run(a),
        Command::Arm(a) => arm::run(a),
        Command::Base(a) => base::run(a),
        Command::Calibrate(Calibrate::Cameras(a)) => calibrate_cameras::run(a),
        Command::Calibrate(Calibrate::Putter(a)) => calibrate_putter::run(a),
        Command::Triangulate(a) => triangulate::run(a),
        Command::Detect(a) => detect::run(a),
        Command::Log(a) => log::run(a),
        Command::Sim(a) => sim::run(a),
        Command::Record(a) => record::run(a),
    };
    // A job that noticed the signal only as a failed motion still ended by the signal.
    let result = match result {
        Err(Failure::Job(e)) if output::interrupted() => {
            eprintln!("arnie: {}", describe(&e));
            Err(Failure::Interrupted)
        }
        r => r,
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Interrupted) => {
            eprintln!("arnie: interrupted (SIGINT, SIGTERM or SIGHUP); Stop was sent");
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(Failure::Job(e)) => {
            eprintln!("arnie: {}", describe(&e));
            ExitCode::from(1)
        }
        Err(Failure::Config(e)) => {
            eprintln!("arnie: {}", describe(&e));
            ExitCode::from(2)
        }
    }
}

/// An error and its causes on one line, outermost first. Many errors already name their
/// cause in their own message; a cause whose text is already there is not repeated.
pub fn describe(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if text.is_empty() || out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

#[cfg(test)]
mod describe_tests {
    use super::describe;

    #[test]
    fn a_cause_already_in_the_message_is_said_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::new(io).context("cannot open log x.jsonl: no such file");
        let e = e.context("--log x.jsonl");
        assert_eq!(
            describe(&e),
            "--log x.jsonl: cannot open log x.jsonl: no such file"
        );
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(describe(&e), "outer: inner");
    }
}
