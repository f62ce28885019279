//! `arnie sim`.

use super::JobResult;

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> JobResult {
    Err(super::Failure::Job(anyhow::anyhow!(
        "`arnie sim` is not built yet"
    )))
}
