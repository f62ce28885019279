//! Serves the simulated arm and base controllers on pseudo-terminals.
fn main() {
    eprintln!("firmware-sim: not built yet");
    std::process::exit(2);
}
