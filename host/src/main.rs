//! The `arnie` binary. Exit codes: 0 ok, 1 the job failed, 2 usage or configuration error.
fn main() -> std::process::ExitCode {
    host::cli::run()
}
