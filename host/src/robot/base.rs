//! The mobile-base driver: rotate in place, translate, stop, reset, status (heading and
//! odometry) over any [`Transport`]. Units at this edge are radians and millimetres.

use std::time::Duration;

use protocol::limits::{MAX_ROTATE_MRAD_S, MAX_TRANSLATE_MM_S};
use protocol::link::LinkConfig;
use protocol::{
    BaseCommand, BaseReply, BaseStatus, DeviceKind, ErrorCode, HelloAck, Rotate, Translate,
};

use super::channel::{self, ControllerLink, Reply, Route, REPLY_TIMEOUT};
use super::{RobotError, Transport};

impl Reply for BaseReply {
    fn hello_ack(&self) -> Option<HelloAck> {
        match self {
            BaseReply::HelloAck(h) => Some(*h),
            _ => None,
        }
    }
    fn route(&self) -> Route {
        match self {
            BaseReply::HelloAck(_) | BaseReply::Status(_) => Route::NextImmediate,
            BaseReply::Ack { cmd } | BaseReply::Error { cmd, .. } => Route::Immediate(*cmd),
            BaseReply::Done { cmd, .. } => Route::Done(*cmd),
        }
    }
    fn is_ack(&self) -> bool {
        matches!(self, BaseReply::Ack { .. })
    }
    fn error_code(&self) -> Option<ErrorCode> {
        match self {
            BaseReply::Error { code, .. } => Some(*code),
            _ => None,
        }
    }
}

/// Where the base is, from its encoders: heading change and distance rolled since power-on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasePose {
    /// Counter-clockwise seen from above, radians.
    pub heading_rad: f64,
    /// Along the heading, millimetres.
    pub odometer_mm: f64,
}

impl BasePose {
    fn from_raw(heading_urad: i64, odometer_um: i64) -> Self {
        BasePose {
            heading_rad: heading_urad as f64 * 1e-6,
            odometer_mm: odometer_um as f64 * 1e-3,
        }
    }
}

impl From<&BaseStatus> for BasePose {
    fn from(s: &BaseStatus) -> Self {
        BasePose::from_raw(s.heading_urad, s.odometer_um)
    }
}

/// A connected base controller.
#[derive(Debug)]
pub struct Base<T: Transport> {
    ch: ControllerLink<T, BaseReply>,
    connect_status: BaseStatus,
}

impl<T: Transport> Base<T> {
    /// Open a session and read the controller's status.
    pub fn connect(transport: T) -> Result<Self, RobotError> {
        Self::connect_with(transport, LinkConfig::default())
    }

    /// As [`Self::connect`] with the link layer's timers set by `config`.
    pub fn connect_with(transport: T, config: LinkConfig) -> Result<Self, RobotError> {
        let mut ch = ControllerLink::with_config(transport, config);
        ch.handshake(DeviceKind::Base)?;
        let mut b = Base {
            ch,
            connect_status: BaseStatus {
                heading_urad: 0,
                odometer_um: 0,
                executed: 0,
                crc: 0,
                fault: None,
                moving: false,
                queued: 0,
            },
        };
        b.connect_status = b.status()?;
        Ok(b)
    }

    /// The status read right after connecting (reports a fault latched before).
    pub fn connect_status(&self) -> &BaseStatus {
        &self.connect_status
    }

    /// The link to the controller: command tally, link and decoder counters, round-trip
    /// time, and the [`StopHandle`](super::StopHandle) for Ctrl-C handlers.
    pub fn link(&self) -> &ControllerLink<T, BaseReply> {
        &self.ch
    }

    /// Give the transport back (e.g. to reconnect with a fresh session).
    pub fn into_transport(self) -> T {
        self.ch.t
    }

    /// Keep the link alive without blocking (heartbeat, drain replies); sends Stop if a
    /// [`StopHandle`](super::StopHandle) was triggered.
    pub fn service(&mut self) -> Result<(), RobotError> {
        channel::service(self)
    }

    /// Let `d` pass on the transport's clock keeping the link alive.
    pub fn idle(&mut self, d: Duration) -> Result<(), RobotError> {
        channel::idle(self, d)
    }

    pub fn status(&mut self) -> Result<BaseStatus, RobotError> {
        let seq = self.ch.send_cmd(&BaseCommand::Status)?;
        match self.ch.wait_immediate(seq, "Status", REPLY_TIMEOUT)? {
            BaseReply::Status(s) => Ok(s),
            BaseReply::Error { code, .. } => Err(RobotError::Refused {
                command: "Status",
                code,
            }),
            other => Err(RobotError::Protocol(format!(
                "expected Status, got {other:?}"
            ))),
        }
    }

    /// Heading and odometry now.
    pub fn pose(&mut self) -> Result<BasePose, RobotError> {
        Ok(BasePose::from(&self.status()?))
    }

    /// Turn in place by `angle_rad` (counter-clockwise positive) at up to `speed_rad_s`;
    /// returns the pose when the turn is done.
    pub fn rotate(&mut self, angle_rad: f64, speed_rad_s: f64) -> Result<BasePose, RobotError> {
        let angle_urad = to_i32("angle_rad", angle_rad, 1e6)?;
        let max = MAX_ROTATE_MRAD_S as f64 * 1e-3;
        if !(speed_rad_s.is_finite() && speed_rad_s > 0.0 && speed_rad_s <= max) {
            return Err(RobotError::InvalidArgument(format!(
                "rotation speed {speed_rad_s} rad/s outside (0, {max}]"
            )));
        }
        let speed_mrad_s = ((speed_rad_s * 1e3).round() as u16).max(1);
        let est = angle_rad.abs() / speed_rad_s + speed_rad_s / 2.0;
        self.motion(
            &BaseCommand::Rotate(Rotate {
                angle_urad,
                speed_mrad_s,
            }),
            "Rotate",
            Duration::from_secs_f64(2.0 * est + 3.0),
        )
    }

    /// Roll `distance_mm` along the heading (forward positive) at up to `speed_mm_s`.
    pub fn translate(&mut self, distance_mm: f64, speed_mm_s: f64) -> Result<BasePose, RobotError> {
        let distance_um = to_i32("distance_mm", distance_mm, 1e3)?;
        let max = MAX_TRANSLATE_MM_S as f64;
        if !(speed_mm_s.is_finite() && speed_mm_s > 0.0 && speed_mm_s <= max) {
            return Err(RobotError::InvalidArgument(format!(
                "translation speed {speed_mm_s} mm/s outside (0, {max}] (the base's 2 m/s limit)"
            )));
        }
        let speed = (speed_mm_s.round() as u16).max(1);
        let est = distance_mm.abs() / speed_mm_s + speed_mm_s / 1000.0;
        self.motion(
            &BaseCommand::Translate(Translate {
                distance_um,
                speed_mm_s: speed,
            }),
            "Translate",
            Duration::from_secs_f64(2.0 * est + 3.0),
        )
    }

    fn motion(
        &mut self,
        cmd: &BaseCommand,
        name: &'static str,
        timeout: Duration,
    ) -> Result<BasePose, RobotError> {
        let seq = self.ch.send_cmd(cmd)?;
        let r = self.ch.wait_immediate(seq, name, REPLY_TIMEOUT)?;
        if let Some(code) = r.error_code() {
            return Err(self.refusal(name, code));
        }
        let done = self.ch.wait_done_or_stop(seq, name, timeout);
        match done {
            Ok(BaseReply::Done {
                heading_urad,
                odometer_um,
                ..
            }) => Ok(BasePose::from_raw(heading_urad, odometer_um)),
            Ok(other) => Err(RobotError::Protocol(format!(
                "expected Done, got {other:?}"
            ))),
            Err(RobotError::Interrupted) => {
                self.ch.stop_requested();
                self.stop()?;
                Err(RobotError::Interrupted)
            }
            Err(RobotError::Timeout { what, after }) => match self.status() {
                Ok(BaseStatus { fault: Some(f), .. }) => Err(RobotError::Faulted(f)),
                _ => Err(RobotError::Timeout { what, after }),
            },
            Err(e) => Err(e),
        }
    }

    fn refusal(&mut self, command: &'static str, code: ErrorCode) -> RobotError {
        if code == ErrorCode::Faulted {
            if let Ok(BaseStatus { fault: Some(f), .. }) = self.status() {
                return RobotError::Faulted(f);
            }
        }
        RobotError::Refused { command, code }
    }

    /// Stop now; returns the pose where the base stopped.
    pub fn stop(&mut self) -> Result<BasePose, RobotError> {
        let seq = self.ch.command(&BaseCommand::Stop, "Stop")?;
        match self
            .ch
            .wait_done(seq, "Stop", REPLY_TIMEOUT, &mut |_| Ok(()))?
        {
            BaseReply::Done {
                heading_urad,
                odometer_um,
                ..
            } => Ok(BasePose::from_raw(heading_urad, odometer_um)),
            other => Err(RobotError::Protocol(format!(
                "expected Done, got {other:?}"
            ))),
        }
    }

    /// Clear a latched fault.
    pub fn reset(&mut self) -> Result<(), RobotError> {
        self.ch.command(&BaseCommand::Reset, "Reset").map(|_| ())
    }
}

fn to_i32(name: &str, v: f64, scale: f64) -> Result<i32, RobotError> {
    let x = v * scale;
    if !x.is_finite() || x.abs() > i32::MAX as f64 {
        return Err(RobotError::InvalidArgument(format!(
            "{name} = {v} is not a finite value within the command's range"
        )));
    }
    Ok(x.round() as i32)
}

impl<T: Transport> channel::Driver for Base<T> {
    type T = T;
    type R = BaseReply;

    fn channel(&mut self) -> &mut ControllerLink<T, BaseReply> {
        &mut self.ch
    }

    fn send_stop(&mut self) -> Result<(), RobotError> {
        self.stop().map(|_| ())
    }
}
