//! The arm controller: six stepper axes driven through [`ArmHardware`], commanded over its own
//! serial link (SPEC.md §6).
//!
//! - Step moves all six axes by relative step counts on the trapezoidal profile of
//!   [`protocol::motion`]: the axis with most steps sets the timing, the others are slaved to it
//!   so all finish together.
//! - The wrist is differential (pitch = (left + right)/2); soft limits from
//!   [`protocol::limits`] are checked against the position the arm will have when the Step
//!   starts, before anything moves.
//! - Home seeks each axis's switch edge (SPEC §6.4).
//! - A watchdog stops every motor when the host's frames cease during motion, and the fault
//!   stays latched until Reset.
//!
//! No heap: the motion queue and every buffer are fixed-size. Call [`ArmController::tick`] as
//! often as the fastest step rate (≥ 5 kHz) for accurate step timing; slower ticks emit the
//! steps that fell due in between all at once.

use protocol::limits::{check_step, LimitError, MOTION_QUEUE_DEPTH};
use protocol::link::WATCHDOG_US;
use protocol::motion::{Profile, HOMING_MAX_TRAVEL_STEPS, HOMING_RATE_STEPS_S};
use protocol::{
    decode_payload, ArmCommand, ArmReply, ArmStatus, DeviceKind, ErrorCode, Fault, Step,
};

use crate::controller::{Controller, Program, ProgramOn, Session};
use crate::hal::{ArmHardware, Axis, Direction};
use crate::link::{DeviceLink, Outbox};

#[derive(Debug, Clone, Copy)]
enum Motion {
    Home { cmd: u8 },
    Step { cmd: u8, step: Step },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum HomePhase {
    /// Switch open: step in reverse until it closes.
    Seek,
    /// Switch closed at the start: step forward until it opens, then seek.
    Leave,
    Found,
}

#[derive(Debug, Clone, Copy)]
enum Active {
    Step {
        cmd: u8,
        start_us: u64,
        profile: Profile,
        delta: [i32; 6],
        dominant: u32,
        emitted: [u32; 6],
    },
    Home {
        cmd: u8,
        start_us: u64,
        ticks_done: u64,
        phase: [HomePhase; 6],
        travel: [u32; 6],
    },
}

/// The arm controller firmware: the device link and the arm program.
pub type ArmController = Controller<ArmState>;

/// The arm controller's state (everything but the link), and what a tick does with it.
#[derive(Debug)]
pub struct ArmState {
    session: Session,
    fault: Option<Fault>,
    homed: bool,
    /// Where the axes are, from the steps emitted.
    pos: [i32; 6],
    /// Where they will be once everything queued has run (limits are checked against this).
    planned: [i32; 6],
    /// Whether `planned` is known (false while a Home is queued or running).
    planned_known: bool,
    queue: heapless::Deque<Motion, MOTION_QUEUE_DEPTH>,
    active: Option<Active>,
    /// Set by command handling, applied to the hardware at the next tick.
    abort: bool,
    drivers_on: bool,
    booted: bool,
}

impl ArmController {
    pub fn new() -> Self {
        Controller::with_program(ArmState::new())
    }
}

impl Default for ArmState {
    fn default() -> Self {
        Self::new()
    }
}

impl Program for ArmState {
    type Status = ArmStatus;

    fn status(&self) -> ArmStatus {
        ArmState::status(self)
    }
}

impl<H: ArmHardware> ProgramOn<H> for ArmState {
    /// Run the firmware once: handle received commands, advance motion, check the watchdog,
    /// and queue replies for transmission.
    fn tick(&mut self, link: &mut DeviceLink, hw: &mut H) {
        let now = hw.now_us();
        let st = self;
        if !st.booted {
            st.booted = true;
            hw.set_drivers_enabled(true);
            st.drivers_on = true;
        }
        link.service(now, &mut |d, out| {
            if d.new_session {
                st.session.open = false;
            }
            st.handle(d.seq, d.payload, out);
        });
        if !st.drivers_on {
            hw.set_drivers_enabled(true);
            st.drivers_on = true;
        }
        if st.abort {
            st.abort = false;
            st.active = None;
            st.queue.clear();
        }
        if st.session.open && now.saturating_sub(link.last_rx_us()) > WATCHDOG_US {
            // The host has gone quiet. Motors in motion are stopped and the fault latched; an
            // idle arm just ends the session (SPEC §5.3).
            if st.active.is_some() || !st.queue.is_empty() {
                st.latch(Fault::Watchdog);
            }
            st.session.open = false;
        }
        st.run_motion(hw, now, link);
        link.flush(now);
    }
}

impl ArmState {
    fn new() -> Self {
        ArmState {
            session: Session::new(),
            fault: None,
            homed: false,
            pos: [0; 6],
            planned: [0; 6],
            planned_known: false,
            queue: heapless::Deque::new(),
            active: None,
            abort: false,
            drivers_on: false,
            booted: false,
        }
    }

    fn status(&self) -> ArmStatus {
        ArmStatus {
            positions: self.pos,
            executed: self.session.executed,
            crc: self.session.crc.value(),
            fault: self.fault,
            homed: self.homed,
            moving: self.active.is_some() || !self.queue.is_empty(),
            queued: self.queue.len() as u8,
        }
    }

    fn latch(&mut self, f: Fault) {
        self.fault = Some(f);
        self.active = None;
        self.queue.clear();
        self.planned = self.pos;
        self.planned_known = self.homed;
    }

    fn handle(&mut self, seq: u8, payload: &[u8], out: &mut Outbox<'_>) {
        let cmd = match decode_payload::<ArmCommand>(payload) {
            Ok(c) => c,
            Err(_) => {
                out.push(&ArmReply::Error {
                    cmd: seq,
                    code: ErrorCode::Malformed,
                });
                return;
            }
        };
        if let ArmCommand::Hello(h) = cmd {
            out.push(&ArmReply::HelloAck(self.session.hello(&h, DeviceKind::Arm)));
            return;
        }
        if !self.session.open {
            out.push(&ArmReply::Error {
                cmd: seq,
                code: ErrorCode::HandshakeRequired,
            });
            return;
        }
        let refuse = |out: &mut Outbox<'_>, code| out.push(&ArmReply::Error { cmd: seq, code });
        match cmd {
            ArmCommand::Hello(_) => {}
            ArmCommand::Status => out.push(&ArmReply::Status(self.status())),
            ArmCommand::Stop => {
                self.accept(payload, seq, out);
                self.abort = true;
                self.active = None;
                self.queue.clear();
                self.planned = self.pos;
                self.planned_known = self.homed;
                out.push(&ArmReply::Done {
                    cmd: seq,
                    positions: self.pos,
                });
            }
            ArmCommand::Reset => {
                self.accept(payload, seq, out);
                self.abort = true;
                self.active = None;
                self.queue.clear();
                self.fault = None;
                self.drivers_on = false;
                self.planned = self.pos;
                self.planned_known = self.homed;
            }
            ArmCommand::Home => {
                if self.fault.is_some() {
                    return refuse(out, ErrorCode::Faulted);
                }
                if self.queue.is_full() {
                    return refuse(out, ErrorCode::QueueFull);
                }
                let _ = self.queue.push_back(Motion::Home { cmd: seq });
                self.planned = [0; 6];
                self.planned_known = true;
                self.accept(payload, seq, out);
            }
            ArmCommand::Step(step) => {
                if self.fault.is_some() {
                    return refuse(out, ErrorCode::Faulted);
                }
                if self.queue.is_full() {
                    return refuse(out, ErrorCode::QueueFull);
                }
                if step.speed == 0 {
                    return refuse(out, ErrorCode::BadSpeed);
                }
                if !self.planned_known {
                    return refuse(out, ErrorCode::NotHomed);
                }
                match check_step(&self.planned, &step.steps) {
                    Ok(target) => {
                        let _ = self.queue.push_back(Motion::Step { cmd: seq, step });
                        self.planned = target;
                        self.accept(payload, seq, out);
                    }
                    Err(LimitError::TooLarge { .. }) => refuse(out, ErrorCode::TooLarge),
                    Err(_) => refuse(out, ErrorCode::LimitExceeded),
                }
            }
        }
    }

    /// Count an accepted command into the executed tally and acknowledge it.
    fn accept(&mut self, payload: &[u8], seq: u8, out: &mut Outbox<'_>) {
        self.session.accept(payload);
        out.push(&ArmReply::Ack { cmd: seq });
    }

    fn run_motion<H: ArmHardware>(&mut self, hw: &mut H, now: u64, link: &mut DeviceLink) {
        if self.active.is_none() {
            self.active = match self.queue.pop_front() {
                None => return,
                Some(Motion::Step { cmd, step }) => {
                    let dominant = step
                        .steps
                        .iter()
                        .map(|s| s.unsigned_abs())
                        .max()
                        .unwrap_or(0);
                    // Speed 0 was refused on receipt; fall back to the slowest rate regardless.
                    let profile = Profile::for_step(step.speed.max(1), dominant)
                        .unwrap_or_else(|| Profile::new(dominant, 50.0));
                    Some(Active::Step {
                        cmd,
                        start_us: now,
                        profile,
                        delta: step.steps,
                        dominant,
                        emitted: [0; 6],
                    })
                }
                Some(Motion::Home { cmd }) => {
                    let mut phase = [HomePhase::Seek; 6];
                    for a in Axis::ALL {
                        if hw.home_switch(a) {
                            phase[a.index()] = HomePhase::Leave;
                        }
                    }
                    Some(Active::Home {
                        cmd,
                        start_us: now,
                        ticks_done: 0,
                        phase,
                        travel: [0; 6],
                    })
                }
            };
        }
        let finished = match &mut self.active {
            None => None,
            Some(Active::Step {
                cmd,
                start_us,
                profile,
                delta,
                dominant,
                emitted,
            }) => {
                let t = now.saturating_sub(*start_us) as f64 * 1e-6;
                let k = libm::floor(profile.position_at(t) + 1e-9) as u32;
                let k = k.min(*dominant);
                for a in Axis::ALL {
                    let i = a.index();
                    let n = delta[i].unsigned_abs();
                    if *dominant == 0 || n == 0 {
                        continue;
                    }
                    let want = (n as u64 * k as u64 / *dominant as u64) as u32;
                    let dir = if delta[i] > 0 {
                        Direction::Forward
                    } else {
                        Direction::Reverse
                    };
                    while emitted[i] < want {
                        hw.step(a, dir);
                        emitted[i] += 1;
                        self.pos[i] += if delta[i] > 0 { 1 } else { -1 };
                    }
                }
                (k >= *dominant).then_some(*cmd)
            }
            Some(Active::Home {
                cmd,
                start_us,
                ticks_done,
                phase,
                travel,
            }) => {
                let due =
                    (now.saturating_sub(*start_us) as f64 * 1e-6 * HOMING_RATE_STEPS_S) as u64;
                let mut failed = false;
                while *ticks_done < due && !failed {
                    *ticks_done += 1;
                    for a in Axis::ALL {
                        let i = a.index();
                        match phase[i] {
                            HomePhase::Found => continue,
                            HomePhase::Seek => {
                                if hw.home_switch(a) {
                                    phase[i] = HomePhase::Found;
                                    continue;
                                }
                                hw.step(a, Direction::Reverse);
                            }
                            HomePhase::Leave => {
                                if !hw.home_switch(a) {
                                    phase[i] = HomePhase::Seek;
                                    continue;
                                }
                                hw.step(a, Direction::Forward);
                            }
                        }
                        travel[i] += 1;
                        if travel[i] > HOMING_MAX_TRAVEL_STEPS {
                            failed = true;
                        }
                    }
                    if phase.iter().all(|p| *p == HomePhase::Found) {
                        break;
                    }
                }
                if failed {
                    self.homed = false;
                    self.latch(Fault::HomeFailed);
                    self.planned_known = false;
                    return;
                }
                if phase.iter().all(|p| *p == HomePhase::Found) {
                    self.pos = [0; 6];
                    self.homed = true;
                    Some(*cmd)
                } else {
                    None
                }
            }
        };
        if let Some(cmd) = finished {
            self.active = None;
            link.reply(&ArmReply::Done {
                cmd,
                positions: self.pos,
            });
        }
    }
}
