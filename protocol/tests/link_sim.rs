//! The link state machine over a simulated lossy line (drops, corruption, duplication, delay)
//! in virtual time: every message is delivered exactly once and in order, in both directions.

#![allow(clippy::unwrap_used)]

use std::collections::VecDeque;

use protocol::frame::FrameDecoder;
use protocol::link::{Link, LinkConfig, Role, Rx};

/// xorshift64*, enough randomness for fault injection without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
}

struct Line {
    /// (arrival time µs, frame bytes)
    q: VecDeque<(u64, Vec<u8>)>,
    latency_us: u64,
    drop: f64,
    corrupt: f64,
    dup: f64,
}

impl Line {
    fn put(&mut self, now: u64, bytes: &[u8], rng: &mut Rng) {
        if rng.chance(self.drop) {
            return;
        }
        let mut b = bytes.to_vec();
        if rng.chance(self.corrupt) {
            let i = (rng.next() % b.len() as u64) as usize;
            b[i] ^= 1 << (rng.next() % 8);
        }
        let t = self.q.back().map_or(now, |(t, _)| (*t).max(now)) + self.latency_us;
        if rng.chance(self.dup) {
            self.q.push_back((t, b.clone()));
        }
        self.q.push_back((t, b));
    }
}

fn run(n: u32, drop: f64, corrupt: f64, dup: f64, seed: u64) {
    let mut rng = Rng(seed);
    let mut host: Link = Link::new(Role::Host, LinkConfig::default(), 0);
    let mut dev: Link = Link::new(Role::Device, LinkConfig::default(), 0);
    let mk = || Line {
        q: VecDeque::new(),
        latency_us: 300,
        drop,
        corrupt,
        dup,
    };
    let (mut h2d, mut d2h) = (mk(), mk());
    let (mut hdec, mut ddec) = (FrameDecoder::new(), FrameDecoder::new());
    let mut sent = 0u32;
    let mut got_dev = Vec::new();
    let mut got_host = Vec::new();
    let mut now = 0u64;
    let mut outbox = VecDeque::new();
    while (got_dev.len() as u32) < n || (got_host.len() as u32) < n {
        assert!(
            now < 600_000_000,
            "stalled at {} / {}",
            got_dev.len(),
            got_host.len()
        );
        // Host sends as fast as the window allows.
        while sent < n && host.window_free() > 0 && sent - (got_host.len() as u32) < 8 {
            let mut out = Vec::new();
            host.send(&sent.to_le_bytes(), now, &mut |b| out.extend_from_slice(b))
                .unwrap();
            h2d.put(now, &out, &mut rng);
            sent += 1;
        }
        // Deliver what has arrived.
        while h2d.q.front().is_some_and(|(t, _)| *t <= now) {
            let (_, bytes) = h2d.q.pop_front().unwrap();
            for b in bytes {
                if let Some(Ok(f)) = ddec.push(b) {
                    if let Rx::Deliver { .. } = dev.on_frame(&f, now) {
                        let v = u32::from_le_bytes(f.payload.try_into().unwrap());
                        got_dev.push(v);
                        // The device answers every command with one reply, queued until
                        // its window has room.
                        outbox.push_back(v);
                    }
                }
            }
        }
        while d2h.q.front().is_some_and(|(t, _)| *t <= now) {
            let (_, bytes) = d2h.q.pop_front().unwrap();
            for b in bytes {
                if let Some(Ok(f)) = hdec.push(b) {
                    if let Rx::Deliver { .. } = host.on_frame(&f, now) {
                        got_host.push(u32::from_le_bytes(f.payload.try_into().unwrap()));
                    }
                }
            }
        }
        while dev.window_free() > 0 {
            let Some(v) = outbox.pop_front() else { break };
            let mut out = Vec::new();
            dev.send(&v.to_le_bytes(), now, &mut |b| out.extend_from_slice(b))
                .unwrap();
            d2h.put(now, &out, &mut rng);
        }
        assert!(outbox.len() <= 8, "host bounds outstanding replies");
        let mut out = Vec::new();
        host.poll(now, &mut |b| out.extend_from_slice(b));
        if !out.is_empty() {
            h2d.put(now, &out, &mut rng);
        }
        let mut out = Vec::new();
        dev.poll(now, &mut |b| out.extend_from_slice(b));
        if !out.is_empty() {
            d2h.put(now, &out, &mut rng);
        }
        now += 100;
    }
    let want: Vec<u32> = (0..n).collect();
    assert_eq!(got_dev, want, "device side");
    assert_eq!(got_host, want, "host side");
    if drop > 0.0 {
        assert!(host.stats.retransmitted > 0);
        assert!(dev.stats.duplicates > 0 || dev.stats.out_of_order > 0);
    }
}

#[test]
fn clean_line_delivers_everything_once() {
    run(3000, 0.0, 0.0, 0.0, 1);
}

#[test]
fn lossy_line_delivers_everything_once_in_order() {
    run(5000, 0.02, 0.05, 0.02, 7);
    run(2000, 0.10, 0.10, 0.10, 99);
}

#[test]
fn rto_adapts_to_the_measured_round_trip() {
    let mut host: Link = Link::new(Role::Host, LinkConfig::default(), 0);
    let mut dev: Link = Link::new(Role::Device, LinkConfig::default(), 0);
    let mut dec = FrameDecoder::new();
    let mut hdec = FrameDecoder::new();
    let mut now = 0;
    for i in 0..50u32 {
        let mut w = Vec::new();
        host.send(&i.to_le_bytes(), now, &mut |b| w.extend_from_slice(b))
            .unwrap();
        now += 2_000; // 2 ms each way
        for b in w {
            if let Some(Ok(f)) = dec.push(b) {
                dev.on_frame(&f, now);
            }
        }
        let mut r = Vec::new();
        dev.poll(now, &mut |b| r.extend_from_slice(b));
        now += 2_000;
        for b in r {
            if let Some(Ok(f)) = hdec.push(b) {
                host.on_frame(&f, now);
            }
        }
    }
    let srtt = host.srtt_us().unwrap();
    assert!((3_900..=4_100).contains(&srtt), "srtt {srtt}");
    assert!(host.rto_us() >= 10_000 && host.rto_us() < 200_000);
}
