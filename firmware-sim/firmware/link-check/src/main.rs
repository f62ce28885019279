//! Links the arm and base controllers into a bare binary with no std, so a dependency that
//! needs std fails the build (a second `panic_impl` lang item, or unresolved std symbols).
//! Never run: the loop below only makes sure the controllers' code is reachable and linked.
#![no_std]
#![no_main]

use core::hint::black_box;
use core::panic::PanicInfo;

use firmware::arm::ArmController;
use firmware::base::BaseController;
use firmware::controller::Firmware;
use firmware::ideal::{Advance, IdealArm, IdealBase};

#[panic_handler]
fn panic(_: &PanicInfo<'_>) -> ! {
    loop {}
}

/// The prebuilt `core` for this (hosted) target was compiled for unwinding and names the
/// personality routine; with `panic = "abort"` it is never called. Board targets need no stub.
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}

fn run<F: Firmware<H>, H: Advance>(fw: &mut F, hw: &mut H, out: &mut [u8]) -> usize {
    fw.feed(black_box(&[0u8; 16]));
    fw.tick(hw);
    hw.advance_us(100);
    fw.drain_tx(out)
}

#[no_mangle]
pub extern "C" fn _start() -> ! {
    let mut out = [0u8; 256];
    let mut arm = ArmController::new();
    let mut arm_hw = IdealArm::new([0; 6]);
    let mut base = BaseController::new();
    let mut base_hw = IdealBase::new();
    loop {
        black_box(run(&mut arm, &mut arm_hw, &mut out));
        black_box(run(&mut base, &mut base_hw, &mut out));
        black_box(arm.status());
        black_box(base.status());
    }
}
