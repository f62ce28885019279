//! 10,000 Step commands from the host driver over a pseudo-terminal to the `firmware-sim`
//! process all execute exactly once and in order: the firmware's executed count and running
//! CRC-32 of executed payloads equal the host's, on a clean line and under
//! `--corrupt 0.05 --drop 0.02 --duplicate 0.02`.
#![allow(clippy::unwrap_used)]

use hil_tests::Sim;
use host::robot::{Arm, SerialTransport};
use protocol::link::LinkConfig;
use protocol::{ArmCommand, Crc32, Step};

const N: u32 = 10_000;

/// The i-th command: the speed code varies with i, so any reordering, loss or repetition
/// changes the CRC; every 97th command also moves the base axis one step, out and back.
fn command(i: u32) -> Step {
    let speed = (i % 255) as u8 + 1;
    let mut steps = [0i32; 6];
    if i % 97 == 0 {
        steps[0] = if (i / 97) % 2 == 0 { 1 } else { -1 };
    }
    Step { speed, steps }
}

fn expected_crc(n: u32) -> u32 {
    let mut c = Crc32::new();
    for i in 0..n {
        let mut p = [0u8; 48];
        let k = protocol::encode_payload(&ArmCommand::Step(command(i)), &mut p).unwrap();
        c.update(&p[..k]);
    }
    c.value()
}

fn run(args: &[&str]) {
    let sim = Sim::start(args).unwrap();
    // On a clean line nothing is lost, so no frame should ever need resending. There the
    // retransmission timer's floor is raised from 10 ms to 250 ms so that a scheduling stall
    // of a loaded test machine cannot pass for a loss; the faulty line keeps the protocol's
    // own timers.
    let config = if args.is_empty() {
        LinkConfig {
            rto_min_us: 250_000,
            rto_initial_us: 250_000,
            ..LinkConfig::default()
        }
    } else {
        LinkConfig::default()
    };
    let mut arm =
        Arm::connect_with(SerialTransport::open(&sim.arm, 115_200).unwrap(), config).unwrap();
    arm.home().unwrap();
    // Count from after Home: compare the tally deltas.
    let (n0, _) = arm.link().tally();
    let s0 = arm.status().unwrap();
    assert_eq!(s0.executed, n0);
    for i in 0..N {
        let s = command(i);
        arm.submit_step(s.speed, s.steps).unwrap();
    }
    let end = arm.wait_idle().unwrap();
    let s = arm.status().unwrap();
    let (n, crc) = arm.link().tally();
    assert_eq!(s.executed, n, "firmware vs host count");
    assert_eq!(s.crc, crc, "firmware vs host CRC");
    assert_eq!(n - n0, N, "every Step accepted once");
    // The host's tally includes Home; recompute the CRC independently from the commands.
    let mut c = Crc32::new();
    c.update(&[1]); // Home
    let mut p = [0u8; 48];
    for i in 0..N {
        let k = protocol::encode_payload(&ArmCommand::Step(command(i)), &mut p).unwrap();
        c.update(&p[..k]);
    }
    assert_eq!(s.crc, c.value(), "firmware CRC vs the commands in order");
    assert_ne!(expected_crc(N), expected_crc(N - 1));
    let net: i32 = (0..N).map(|i| command(i).steps[0]).sum();
    assert_eq!(end[0], net);
    assert_eq!(s.positions[0], net);
    let ls = arm.link().link_stats();
    eprintln!("{args:?}: link {ls:?}, srtt {:?}", arm.link().srtt());
    if args.is_empty() {
        assert_eq!(
            ls.retransmitted, 0,
            "clean line should need no retransmission"
        );
        assert_eq!(
            ls.naks_sent + ls.naks_received + ls.out_of_order,
            0,
            "{ls:?}"
        );
    } else {
        assert!(
            ls.retransmitted > 0,
            "faults should have forced retransmissions"
        );
    }
}

#[test]
fn ten_thousand_steps_exactly_once_on_a_clean_line() {
    run(&[]);
}

#[test]
fn ten_thousand_steps_exactly_once_under_faults() {
    run(&[
        "--corrupt",
        "0.05",
        "--drop",
        "0.02",
        "--duplicate",
        "0.02",
        "--seed",
        "5",
    ]);
}
