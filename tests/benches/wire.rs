//! Wire benchmark (prints figures; asserts nothing): bytes on the wire for typical Step frames,
//! median command→ack round trip from the host driver to the `firmware-sim` process over a
//! pseudo-terminal, and commands per second through the send window.
//!
//! Run: `cargo bench -p hil-tests --bench wire`

use std::time::{Duration, Instant};

use hil_tests::Sim;
use host::robot::{Arm, SerialTransport};
use protocol::frame::encode_data;
use protocol::{encode_payload, ArmCommand, ArmReply, Step};

fn wire_len(step: Step) -> usize {
    let mut p = [0u8; 48];
    let n = encode_payload(&ArmCommand::Step(step), &mut p).unwrap_or(0);
    let mut w = [0u8; 64];
    encode_data(17, 16, &p[..n], &mut w).unwrap_or(0)
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn measure(label: &str, args: &[&str]) -> Result<(), Box<dyn std::error::Error>> {
    let sim = Sim::start(args)?;
    let mut arm = Arm::connect(SerialTransport::open(&sim.arm, 115_200)?)?;
    arm.home()?;
    // Round trip: a zero-length Step to its Ack, one at a time.
    let mut p = [0u8; 48];
    let n = encode_payload(
        &ArmCommand::Step(Step {
            speed: 200,
            steps: [0; 6],
        }),
        &mut p,
    )?;
    let mut rtts = Vec::new();
    for _ in 0..1000 {
        let t = Instant::now();
        let r = arm.send_raw(&p[..n])?;
        rtts.push(t.elapsed());
        if !matches!(r, ArmReply::Ack { .. }) {
            return Err(format!("unexpected reply {r:?}").into());
        }
        arm.service()?;
    }
    arm.wait_idle()?;
    // Throughput: pipelined zero-length Steps through the window, each Acked and Done.
    let count = 5000;
    let t = Instant::now();
    for i in 0..count {
        arm.submit_step((i % 255) as u8 + 1, [0; 6])?;
    }
    arm.wait_idle()?;
    let rate = count as f64 / t.elapsed().as_secs_f64();
    let s = arm.status()?;
    let (hn, hcrc) = arm.link().tally();
    println!(
        "{label:<32} median command→ack {:>8.1?}  p90 {:>8.1?}  throughput {:>7.0} commands/s  \
         (exactly-once check: firmware {}/{:#010x}, host {}/{:#010x}; retransmitted {})",
        median(rtts.clone()),
        {
            let mut v = rtts;
            v.sort();
            v[v.len() * 9 / 10]
        },
        rate,
        s.executed,
        s.crc,
        hn,
        hcrc,
        arm.link().link_stats().retransmitted
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let back = Step {
        speed: 96,
        steps: [0, 0, 0, 60, 60, 0],
    };
    let swing = Step {
        speed: 252,
        steps: [0, 0, 0, -120, -120, 0],
    };
    let align = Step {
        speed: 200,
        steps: [120, -450, 300, 0, 0, 0],
    };
    println!("bytes on the wire (COBS + 0x00 included):");
    println!(
        "  backswing Step(96, 0,0,0, 60,60, 0)      {:>2} bytes",
        wire_len(back)
    );
    println!(
        "  swing     Step(252, 0,0,0, -120,-120, 0) {:>2} bytes",
        wire_len(swing)
    );
    println!(
        "  align     Step(200, 120,-450,300, 0,0,0) {:>2} bytes",
        wire_len(align)
    );
    println!("  pure ack/heartbeat frame                  8 bytes");
    measure("pty, unpaced", &[])?;
    measure("pty, 115200 baud", &["--baud", "115200"])?;
    measure(
        "pty, corrupt 5% drop 2% dup 2%",
        &["--corrupt", "0.05", "--drop", "0.02", "--duplicate", "0.02"],
    )?;
    Ok(())
}
