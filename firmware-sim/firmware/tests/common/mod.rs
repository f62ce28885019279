//! A minimal host for driving a controller in virtual time from tests: the protocol link on one
//! side, a controller on ideal hardware on the other, bytes passed directly.
#![allow(dead_code, clippy::unwrap_used)]

use firmware::controller::Firmware;
use firmware::hal::Timer;
use firmware::ideal::Advance;
use firmware::virtual_time::{schedule, tick_and_drain};
use protocol::frame::FrameDecoder;
use protocol::link::{Link, LinkConfig, Role, Rx};
use protocol::serde::{de::DeserializeOwned, Serialize};
use protocol::{decode_payload, encode_payload, MAX_PAYLOAD};

pub const TICK_US: u64 = schedule::FIRMWARE_TEST_TICK_US;

pub struct Rig<F, H> {
    pub fw: F,
    pub hw: H,
    pub link: Link,
    dec: FrameDecoder,
    to_dev: Vec<u8>,
    /// Raw bytes to inject toward the device before the next tick.
    pub inject: Vec<u8>,
}

impl<F: Firmware<H>, H: Timer + Advance> Rig<F, H> {
    pub fn new(fw: F, hw: H) -> Self {
        Rig {
            fw,
            hw,
            link: Link::new(Role::Host, LinkConfig::default(), 0),
            dec: FrameDecoder::new(),
            to_dev: Vec::new(),
            inject: Vec::new(),
        }
    }

    pub fn now(&self) -> u64 {
        self.hw.now_us()
    }

    pub fn send<C: Serialize>(&mut self, cmd: &C) -> u8 {
        let mut p = [0u8; MAX_PAYLOAD];
        let n = encode_payload(cmd, &mut p).unwrap();
        self.send_raw_payload(&p[..n])
    }

    pub fn send_raw_payload(&mut self, p: &[u8]) -> u8 {
        let now = self.now();
        let out = &mut self.to_dev;
        self.link
            .send(p, now, &mut |b| out.extend_from_slice(b))
            .unwrap()
    }

    /// Run one tick, then let one tick period pass; returns replies delivered to the host.
    /// The test host's link runs between the tick and the clock's advance, so this ticks first
    /// (unlike `virtual_time::step`, which moves the clock first).
    pub fn step<R: DeserializeOwned>(&mut self) -> Vec<R> {
        let inj = std::mem::take(&mut self.inject);
        self.fw.feed(&inj);
        let bytes = std::mem::take(&mut self.to_dev);
        self.fw.feed(&bytes);
        let mut rx = Vec::new();
        tick_and_drain(&mut self.fw, &mut self.hw, &mut |b| rx.extend_from_slice(b));
        let now = self.now();
        let mut got = Vec::new();
        for &b in &rx {
            if let Some(Ok(f)) = self.dec.push(b) {
                if let Rx::Deliver { .. } = self.link.on_frame(&f, now) {
                    got.push(decode_payload::<R>(f.payload).unwrap());
                }
            }
        }
        let out = &mut self.to_dev;
        self.link.poll(now, &mut |b| out.extend_from_slice(b));
        self.hw.advance_us(TICK_US);
        got
    }

    /// Tick until `pred` holds for a reply, or `max_us` of virtual time passes.
    pub fn until<R: DeserializeOwned + Clone>(
        &mut self,
        max_us: u64,
        mut pred: impl FnMut(&R) -> bool,
    ) -> (Vec<R>, Option<R>) {
        let end = self.now() + max_us;
        let mut all = Vec::new();
        while self.now() < end {
            for r in self.step::<R>() {
                all.push(r.clone());
                if pred(&r) {
                    return (all, Some(r));
                }
            }
        }
        (all, None)
    }

    /// Tick for `us` of virtual time, collecting replies.
    pub fn run<R: DeserializeOwned>(&mut self, us: u64) -> Vec<R> {
        let end = self.now() + us;
        let mut all = Vec::new();
        while self.now() < end {
            all.extend(self.step::<R>());
        }
        all
    }
}
