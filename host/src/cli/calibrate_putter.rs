//! `arnie calibrate putter`.

use super::JobResult;

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> JobResult {
    Err(super::Failure::Job(anyhow::anyhow!(
        "`arnie calibrate putter` is not built yet"
    )))
}
