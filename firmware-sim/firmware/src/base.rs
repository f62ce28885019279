//! The mobile-base controller: rotate in place and translate along the heading through
//! [`BaseHardware`], with heading and odometry telemetry (SPEC.md §6.5).
//!
//! Each motion closes the loop on the encoders: the commanded velocity is the requested speed,
//! capped near the target by the braking curve v = √(2·a·remaining) so the base arrives without
//! overshoot, and the motion ends within its tolerance. Speeds above the limits (2 m/s, 3 rad/s)
//! are refused. Watchdog and fault latching as on the arm.

use protocol::limits::{MAX_ROTATE_MRAD_S, MAX_TRANSLATE_MM_S, MOTION_QUEUE_DEPTH};
use protocol::link::WATCHDOG_US;
use protocol::{decode_payload, BaseCommand, BaseReply, BaseStatus, DeviceKind, ErrorCode, Fault};

use crate::controller::{Controller, Program, ProgramOn, Session};
use crate::hal::BaseHardware;
use crate::link::{DeviceLink, Outbox};

/// Braking deceleration for rotation, mrad/s².
pub const ROTATE_DECEL_MRAD_S2: f64 = 2000.0;
/// Braking deceleration for translation, mm/s².
pub const TRANSLATE_DECEL_MM_S2: f64 = 1000.0;
/// A rotation ends within this many µrad of its target.
pub const ROTATE_TOLERANCE_URAD: i64 = 100;
/// A translation ends within this many µm of its target.
pub const TRANSLATE_TOLERANCE_UM: i64 = 100;
/// Slowest commanded speed while approaching a target (mrad/s or mm/s), so motions finish.
const CREEP: f64 = 5.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Rotate,
    Translate,
}

#[derive(Debug, Clone, Copy)]
struct Motion {
    cmd: u8,
    kind: Kind,
    /// Relative amount: µrad or µm.
    amount: i64,
    /// mrad/s or mm/s.
    speed: u16,
}

#[derive(Debug, Clone, Copy)]
struct Active {
    m: Motion,
    target: i64,
    dir: i64,
}

/// The base controller firmware: the device link and the base program.
pub type BaseController = Controller<BaseState>;

/// The base controller's state (everything but the link), and what a tick does with it.
#[derive(Debug)]
pub struct BaseState {
    session: Session,
    fault: Option<Fault>,
    heading_urad: i64,
    odometer_um: i64,
    queue: heapless::Deque<Motion, MOTION_QUEUE_DEPTH>,
    active: Option<Active>,
    abort: bool,
}

impl BaseController {
    pub fn new() -> Self {
        Controller::with_program(BaseState::default())
    }
}

impl Default for BaseState {
    fn default() -> Self {
        BaseState {
            session: Session::new(),
            fault: None,
            heading_urad: 0,
            odometer_um: 0,
            queue: heapless::Deque::new(),
            active: None,
            abort: false,
        }
    }
}

impl Program for BaseState {
    type Status = BaseStatus;

    fn status(&self) -> BaseStatus {
        BaseState::status(self)
    }
}

impl<H: BaseHardware> ProgramOn<H> for BaseState {
    /// Run the firmware once: handle received commands, steer the current motion, check the
    /// watchdog, and queue replies.
    fn tick(&mut self, link: &mut DeviceLink, hw: &mut H) {
        let now = hw.now_us();
        let st = self;
        st.heading_urad = hw.heading_urad();
        st.odometer_um = hw.odometer_um();
        link.service(now, &mut |d, out| {
            if d.new_session {
                st.session.open = false;
            }
            st.handle(d.seq, d.payload, out);
        });
        if st.abort {
            st.abort = false;
            st.active = None;
            st.queue.clear();
            hw.set_velocity(0, 0);
        }
        if st.session.open && now.saturating_sub(link.last_rx_us()) > WATCHDOG_US {
            if st.active.is_some() || !st.queue.is_empty() {
                st.latch(Fault::Watchdog);
                hw.set_velocity(0, 0);
            }
            st.session.open = false;
        }
        st.run_motion(hw, link);
        link.flush(now);
    }
}

impl BaseState {
    fn status(&self) -> BaseStatus {
        BaseStatus {
            heading_urad: self.heading_urad,
            odometer_um: self.odometer_um,
            executed: self.session.executed,
            crc: self.session.crc.value(),
            fault: self.fault,
            moving: self.active.is_some() || !self.queue.is_empty(),
            queued: self.queue.len() as u8,
        }
    }

    fn latch(&mut self, f: Fault) {
        self.fault = Some(f);
        self.active = None;
        self.queue.clear();
    }

    fn accept(&mut self, payload: &[u8], seq: u8, out: &mut Outbox<'_>) {
        self.session.accept(payload);
        out.push(&BaseReply::Ack { cmd: seq });
    }

    fn handle(&mut self, seq: u8, payload: &[u8], out: &mut Outbox<'_>) {
        let refuse = |out: &mut Outbox<'_>, code| out.push(&BaseReply::Error { cmd: seq, code });
        let cmd = match decode_payload::<BaseCommand>(payload) {
            Ok(c) => c,
            Err(_) => return refuse(out, ErrorCode::Malformed),
        };
        if let BaseCommand::Hello(h) = cmd {
            out.push(&BaseReply::HelloAck(
                self.session.hello(&h, DeviceKind::Base),
            ));
            return;
        }
        if !self.session.open {
            return refuse(out, ErrorCode::HandshakeRequired);
        }
        let motion = match cmd {
            BaseCommand::Hello(_) => return,
            BaseCommand::Status => return out.push(&BaseReply::Status(self.status())),
            BaseCommand::Stop => {
                self.accept(payload, seq, out);
                self.abort = true;
                self.active = None;
                self.queue.clear();
                return out.push(&BaseReply::Done {
                    cmd: seq,
                    heading_urad: self.heading_urad,
                    odometer_um: self.odometer_um,
                });
            }
            BaseCommand::Reset => {
                self.accept(payload, seq, out);
                self.abort = true;
                self.fault = None;
                return;
            }
            BaseCommand::Rotate(r) => {
                if r.speed_mrad_s == 0 || r.speed_mrad_s > MAX_ROTATE_MRAD_S {
                    return refuse(out, ErrorCode::BadSpeed);
                }
                Motion {
                    cmd: seq,
                    kind: Kind::Rotate,
                    amount: r.angle_urad as i64,
                    speed: r.speed_mrad_s,
                }
            }
            BaseCommand::Translate(t) => {
                if t.speed_mm_s == 0 || t.speed_mm_s > MAX_TRANSLATE_MM_S {
                    return refuse(out, ErrorCode::BadSpeed);
                }
                Motion {
                    cmd: seq,
                    kind: Kind::Translate,
                    amount: t.distance_um as i64,
                    speed: t.speed_mm_s,
                }
            }
        };
        if self.fault.is_some() {
            return refuse(out, ErrorCode::Faulted);
        }
        if self.queue.push_back(motion).is_err() {
            return refuse(out, ErrorCode::QueueFull);
        }
        self.accept(payload, seq, out);
    }

    fn run_motion<H: BaseHardware>(&mut self, hw: &mut H, link: &mut DeviceLink) {
        if self.active.is_none() {
            let Some(m) = self.queue.pop_front() else {
                return;
            };
            let start = match m.kind {
                Kind::Rotate => self.heading_urad,
                Kind::Translate => self.odometer_um,
            };
            self.active = Some(Active {
                m,
                target: start + m.amount,
                dir: m.amount.signum(),
            });
        }
        let Some(a) = self.active else { return };
        let (now_val, decel, tol) = match a.m.kind {
            Kind::Rotate => (
                self.heading_urad,
                ROTATE_DECEL_MRAD_S2,
                ROTATE_TOLERANCE_URAD,
            ),
            Kind::Translate => (
                self.odometer_um,
                TRANSLATE_DECEL_MM_S2,
                TRANSLATE_TOLERANCE_UM,
            ),
        };
        let rem = a.target - now_val;
        // Done when within tolerance, or past the target in the direction of travel.
        if rem.abs() <= tol || rem.signum() != a.dir {
            hw.set_velocity(0, 0);
            self.active = None;
            link.reply(&BaseReply::Done {
                cmd: a.m.cmd,
                heading_urad: self.heading_urad,
                odometer_um: self.odometer_um,
            });
            return;
        }
        // rem is in µrad (µm); decel in mrad/s² (mm/s²): v = √(2·a·rem) in mrad/s (mm/s).
        let brake = libm::sqrt(2.0 * decel * (rem.abs() as f64 * 1e-3));
        let v = (a.m.speed as f64).min(brake).max(CREEP) as i32 * a.dir as i32;
        match a.m.kind {
            Kind::Rotate => hw.set_velocity(v, 0),
            Kind::Translate => hw.set_velocity(0, v),
        }
    }
}
