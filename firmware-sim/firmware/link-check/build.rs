//! A `no_main` binary on the build machine's own target: link without the C start files (entry
//! is `_start` in main.rs) but with the C library, which supplies `memcpy`/`memcmp` as a board's
//! runtime would. The binary is only linked, never run.
fn main() {
    println!("cargo:rustc-link-arg-bins=-nostartfiles");
    println!("cargo:rustc-link-arg-bins=-lc");
}
