//! The arm driver: handshake, Home, Step (blocking or pipelined), Stop, Reset, Status, over any
//! [`Transport`].
//!
//! The driver refuses a Step the firmware would refuse (same [`protocol::limits::check_step`]
//! on the position the arm will have when it starts), so a bad stroke never reaches the wire.

use std::collections::VecDeque;
use std::time::Duration;

use protocol::limits::{check_step, check_stroke, StrokeSteps, MOTION_QUEUE_DEPTH};
use protocol::link::LinkConfig;
use protocol::motion::{Profile, HOMING_MAX_TRAVEL_STEPS, HOMING_RATE_STEPS_S};
use protocol::{ArmCommand, ArmReply, ArmStatus, DeviceKind, ErrorCode, Fault, HelloAck, Step};

use super::channel::{self, ControllerLink, Reply, Route, REPLY_TIMEOUT};
use super::{RobotError, Transport};

impl Reply for ArmReply {
    fn hello_ack(&self) -> Option<HelloAck> {
        match self {
            ArmReply::HelloAck(h) => Some(*h),
            _ => None,
        }
    }
    fn route(&self) -> Route {
        match self {
            ArmReply::HelloAck(_) | ArmReply::Status(_) => Route::NextImmediate,
            ArmReply::Ack { cmd } | ArmReply::Error { cmd, .. } => Route::Immediate(*cmd),
            ArmReply::Done { cmd, .. } => Route::Done(*cmd),
        }
    }
    fn is_ack(&self) -> bool {
        matches!(self, ArmReply::Ack { .. })
    }
    fn error_code(&self) -> Option<ErrorCode> {
        match self {
            ArmReply::Error { code, .. } => Some(*code),
            _ => None,
        }
    }
}

/// Time allowed beyond a motion's planned duration before its Done is declared missing.
const DONE_MARGIN: Duration = Duration::from_secs(2);

/// A connected arm controller.
#[derive(Debug)]
pub struct Arm<T: Transport> {
    ch: ControllerLink<T, ArmReply>,
    /// Position once everything submitted has run, if known.
    planned: Option<[i32; 6]>,
    /// Last reported position.
    position: [i32; 6],
    /// Submitted motions whose Done has not been collected: (seq, command name, timeout).
    motions: VecDeque<(u8, &'static str, Duration)>,
    connect_status: ArmStatus,
}

impl<T: Transport> Arm<T> {
    /// Open a session on `transport` and read the controller's status (which reports a fault
    /// latched before this connection, e.g. a watchdog stop).
    pub fn connect(transport: T) -> Result<Self, RobotError> {
        Self::connect_with(transport, LinkConfig::default())
    }

    /// As [`Self::connect`] with the link layer's timers set by `config`.
    pub fn connect_with(transport: T, config: LinkConfig) -> Result<Self, RobotError> {
        let mut ch = ControllerLink::with_config(transport, config);
        ch.handshake(DeviceKind::Arm)?;
        let mut arm = Arm {
            ch,
            planned: None,
            position: [0; 6],
            motions: VecDeque::new(),
            connect_status: ArmStatus {
                positions: [0; 6],
                executed: 0,
                crc: 0,
                fault: None,
                homed: false,
                moving: false,
                queued: 0,
            },
        };
        let s = arm.status()?;
        arm.connect_status = s;
        Ok(arm)
    }

    /// The status read right after connecting.
    pub fn connect_status(&self) -> &ArmStatus {
        &self.connect_status
    }

    /// The position the arm will have when everything submitted has run, if known.
    pub fn planned_position(&self) -> Option<[i32; 6]> {
        self.planned
    }

    /// The link to the controller: command tally, link and decoder counters, round-trip
    /// time, and the [`StopHandle`](super::StopHandle) for Ctrl-C handlers.
    pub fn link(&self) -> &ControllerLink<T, ArmReply> {
        &self.ch
    }

    /// Give the transport back (e.g. to reconnect with a fresh session).
    pub fn into_transport(self) -> T {
        self.ch.t
    }

    /// Keep the link alive without blocking: send a due heartbeat, drain replies. Call at
    /// least every 100 ms while doing something else; the firmware stops after 500 ms of
    /// silence. Sends Stop if a [`StopHandle`](super::StopHandle) was triggered.
    pub fn service(&mut self) -> Result<(), RobotError> {
        channel::service(self)
    }

    /// Let `d` pass on the transport's clock (virtual on a simulated rig) keeping the link
    /// alive, e.g. the 1 s hold at the top of the backswing.
    pub fn idle(&mut self, d: Duration) -> Result<(), RobotError> {
        channel::idle(self, d)
    }

    /// Ask for and return the controller's status.
    pub fn status(&mut self) -> Result<ArmStatus, RobotError> {
        let seq = self.ch.send_cmd(&ArmCommand::Status)?;
        match self.ch.wait_immediate(seq, "Status", REPLY_TIMEOUT)? {
            ArmReply::Status(s) => {
                self.position = s.positions;
                if s.homed && self.motions.is_empty() && s.queued == 0 && !s.moving {
                    self.planned = Some(s.positions);
                }
                if !s.homed {
                    self.planned = None;
                }
                Ok(s)
            }
            ArmReply::Error { code, .. } => Err(RobotError::Refused {
                command: "Status",
                code,
            }),
            other => Err(RobotError::Protocol(format!(
                "expected Status, got {other:?}"
            ))),
        }
    }

    fn refusal(&mut self, command: &'static str, code: ErrorCode) -> RobotError {
        if code == ErrorCode::Faulted {
            if let Ok(s) = self.status() {
                if let Some(f) = s.fault {
                    return RobotError::Faulted(f);
                }
            }
        }
        RobotError::Refused { command, code }
    }

    /// Home every axis; returns the position (all zero).
    pub fn home(&mut self) -> Result<[i32; 6], RobotError> {
        let max = Duration::from_secs_f64(HOMING_MAX_TRAVEL_STEPS as f64 / HOMING_RATE_STEPS_S);
        self.submit(&ArmCommand::Home, "Home", max + DONE_MARGIN)?;
        self.planned = Some([0; 6]);
        self.wait_idle()
    }

    /// One Step, waiting for its Done; returns the final position.
    pub fn step(&mut self, speed: u8, steps: [i32; 6]) -> Result<[i32; 6], RobotError> {
        self.submit_step(speed, steps)?;
        self.wait_idle()
    }

    /// A putting stroke from the present position (seed §7): backswing
    /// `Step(backswing_speed, 0,0,0, P, P)`, hold, swing `Step(swing_speed, 0,0,0, −2P, −2P)`.
    /// The whole stroke is checked ([`check_stroke`]) before the backswing is sent, so a stroke
    /// that could not finish never starts and leaves the putter raised. Returns the Steps with
    /// the positions the controller reported at the top and at the end.
    pub fn stroke(
        &mut self,
        backswing_speed: u8,
        pitch: i32,
        swing_speed: u8,
        hold: Duration,
    ) -> Result<StrokeSteps, RobotError> {
        let from = self.planned.ok_or(RobotError::NotHomed)?;
        let plan = check_stroke(&from, backswing_speed, pitch, swing_speed)?;
        let top = self.step(backswing_speed, plan.backswing)?;
        self.idle(hold)?;
        let end = self.step(swing_speed, plan.swing)?;
        Ok(StrokeSteps { top, end, ..plan })
    }

    /// Queue a Step without waiting for it to finish (at most the controller's queue depth
    /// stay outstanding; this waits for room). Returns the command's sequence number.
    pub fn submit_step(&mut self, speed: u8, steps: [i32; 6]) -> Result<u8, RobotError> {
        if speed == 0 {
            return Err(RobotError::InvalidArgument(
                "speed code 0 is not a speed".into(),
            ));
        }
        let from = self.planned.ok_or(RobotError::NotHomed)?;
        let target = check_step(&from, &steps)?;
        let n = steps.iter().map(|s| s.unsigned_abs()).max().unwrap_or(0);
        let dur = Profile::for_step(speed, n).map_or(0.0, |p| p.duration_s());
        let seq = self.submit(
            &ArmCommand::Step(Step { speed, steps }),
            "Step",
            Duration::from_secs_f64(dur) + DONE_MARGIN,
        )?;
        self.planned = Some(target);
        Ok(seq)
    }

    fn submit(
        &mut self,
        cmd: &ArmCommand,
        name: &'static str,
        timeout: Duration,
    ) -> Result<u8, RobotError> {
        while self.motions.len() >= MOTION_QUEUE_DEPTH {
            self.collect_one()?;
        }
        let seq = self.ch.send_cmd(cmd)?;
        self.motions.push_back((seq, name, timeout));
        // Refusals surface as early as possible: check replies that are already here.
        self.ch.pump(Duration::ZERO)?;
        self.check_refusals()?;
        Ok(seq)
    }

    /// Fail on the first queued motion the controller refused.
    fn check_refusals(&mut self) -> Result<(), RobotError> {
        let refused = self.motions.iter().find_map(|(seq, name, _)| {
            self.ch
                .peek_immediate(*seq)
                .and_then(Reply::error_code)
                .map(|code| (*seq, *name, code))
        });
        if let Some((seq, name, code)) = refused {
            self.ch.take_immediate(seq);
            self.motions.retain(|(s, _, _)| *s != seq);
            self.planned = None;
            return Err(self.refusal(name, code));
        }
        Ok(())
    }

    /// Wait for the oldest outstanding motion's Done.
    fn collect_one(&mut self) -> Result<(), RobotError> {
        let Some((seq, name, timeout)) = self.motions.front().copied() else {
            return Ok(());
        };
        let ack = self.ch.wait_immediate(seq, name, REPLY_TIMEOUT)?;
        if let Some(code) = ack.error_code() {
            self.motions.pop_front();
            self.planned = None;
            return Err(self.refusal(name, code));
        }
        let done = self.ch.wait_done_or_stop(seq, name, timeout);
        match done {
            Ok(ArmReply::Done { positions, .. }) => {
                self.motions.pop_front();
                self.position = positions;
                Ok(())
            }
            Ok(other) => Err(RobotError::Protocol(format!(
                "expected Done, got {other:?}"
            ))),
            Err(RobotError::Interrupted) => {
                self.ch.stop_requested();
                self.stop()?;
                Err(RobotError::Interrupted)
            }
            Err(RobotError::Timeout { what, after }) => {
                // A motion that never finished: most likely a fault stopped it.
                self.motions.clear();
                self.planned = None;
                match self.status() {
                    Ok(ArmStatus { fault: Some(f), .. }) => Err(RobotError::Faulted(f)),
                    _ => Err(RobotError::Timeout { what, after }),
                }
            }
            Err(e) => Err(e),
        }
    }

    /// Wait until every submitted motion is Done; returns the final position.
    pub fn wait_idle(&mut self) -> Result<[i32; 6], RobotError> {
        while !self.motions.is_empty() {
            self.collect_one()?;
        }
        Ok(self.position)
    }

    /// Stop every motor now and drop queued motion; returns where the arm stopped. Usable
    /// after any error as long as the link is up.
    pub fn stop(&mut self) -> Result<[i32; 6], RobotError> {
        let seq = self.ch.command(&ArmCommand::Stop, "Stop")?;
        let done = self
            .ch
            .wait_done(seq, "Stop", REPLY_TIMEOUT, &mut |_| Ok(()))?;
        self.motions.clear();
        if let ArmReply::Done { positions, .. } = done {
            self.position = positions;
        }
        self.planned = None;
        let _ = self.status();
        Ok(self.position)
    }

    /// Clear a latched fault and any queued motion.
    pub fn reset(&mut self) -> Result<(), RobotError> {
        self.ch.command(&ArmCommand::Reset, "Reset")?;
        self.motions.clear();
        self.planned = None;
        self.status()?;
        Ok(())
    }

    /// The fault latched in the controller, if any (asks for Status).
    pub fn fault(&mut self) -> Result<Option<Fault>, RobotError> {
        Ok(self.status()?.fault)
    }

    /// Send an arbitrary payload as a command and return the controller's immediate reply
    /// (diagnostics and tests of malformed input).
    pub fn send_raw(&mut self, payload: &[u8]) -> Result<ArmReply, RobotError> {
        let seq = self.ch.send_payload(payload)?;
        self.ch.wait_immediate(seq, "reply", REPLY_TIMEOUT)
    }
}

impl<T: Transport> channel::Driver for Arm<T> {
    type T = T;
    type R = ArmReply;

    fn channel(&mut self) -> &mut ControllerLink<T, ArmReply> {
        &mut self.ch
    }

    fn send_stop(&mut self) -> Result<(), RobotError> {
        self.stop().map(|_| ())
    }
}
