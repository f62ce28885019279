//! The command line: one subcommand per operator job. Each job's arguments and its runner live
//! in a module of their own; this file only dispatches and maps errors to exit codes.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// How a job ended, mapped onto the documented exit codes.
#[derive(Debug)]
pub enum Failure {
    /// The job ran and failed (exit 1), e.g. no cup found.
    Job(anyhow::Error),
    /// Bad usage or configuration (exit 2), e.g. a malformed rig file.
    Config(anyhow::Error),
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Job(e)
    }
}

pub type JobResult = Result<(), Failure>;

#[derive(Debug, Parser)]
#[command(name = "arnie", version, about = "ARNIE, a putting robot with binocular stereo vision")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Play a putting session (simulated rig by default, real hardware with --rig).
    Play,
}

/// Parse the process arguments, run the job, and return the exit code.
pub fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    let result = match cli.command {
        Command::Play => {
            println!("arnie play: the session is not built yet");
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Job(e)) => {
            eprintln!("arnie: {e:#}");
            ExitCode::from(1)
        }
        Err(Failure::Config(e)) => {
            eprintln!("arnie: {e:#}");
            ExitCode::from(2)
        }
    }
}
