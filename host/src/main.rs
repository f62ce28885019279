//! The `arnie` binary. Exit codes: 0 ok, 1 the job ran and ended early or failed, 2 usage or
//! configuration error, 130 interrupted (SIGINT, SIGTERM or SIGHUP).
fn main() -> std::process::ExitCode {
    host::cli::run()
}
