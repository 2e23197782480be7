//! One actor per UAV: the core's [`UavUnit`] (plant, flight controller, trajectory
//! follower, gripper and phases) behind a [`Tick`] message.

use kameo::prelude::*;
use skyrelay::DVec3;
use skyrelay::mission::{HoldCause, UavEvent, UavTickReport, UavUnit};

use crate::protocol::Tick;

/// A UAV, as an actor.
#[derive(Debug)]
pub struct UavActor {
    /// Boxed: kameo moves the actor value around inside its task's future, and the core
    /// objects are large (legs, world, referee); a pointer keeps those moves cheap.
    unit: Box<UavUnit>,
    span: tracing::Span,
}

impl UavActor {
    /// Wraps `unit`; `name` is the UAV's scenario name (for the tracing span).
    pub fn new(unit: UavUnit, name: &str) -> Self {
        let span = tracing::info_span!("uav", uav = name);
        Self {
            unit: Box::new(unit),
            span,
        }
    }
}

impl Actor for UavActor {
    type Args = Self;
    type Error = kameo::error::Infallible;

    async fn on_start(args: Self::Args, _me: ActorRef<Self>) -> Result<Self, Self::Error> {
        Ok(args)
    }
}

impl Message<Tick> for UavActor {
    type Reply = Box<UavTickReport>;

    async fn handle(&mut self, msg: Tick, _ctx: &mut Context<Self, Self::Reply>) -> Self::Reply {
        let report = self.unit.tick(&msg.0);
        if !report.events.is_empty() {
            let _entered = self.span.enter();
            for event in &report.events {
                log_event(event);
            }
        }
        if tracing::enabled!(tracing::Level::DEBUG) {
            for d in &msg.0.inbox {
                let m = &d.message;
                tracing::debug!(parent: &self.span, k = msg.0.k, at_step = d.at_step, from = ?m.from, body = ?m.body, "received");
            }
        }
        Box::new(report)
    }
}

/// The story of the mission, one line per event, with its simulated time.
fn log_event(event: &UavEvent) {
    match *event {
        UavEvent::PhaseChanged { phase, time_s } => {
            tracing::info!(t_s = format_args!("{time_s:.2}"), %phase, "phase")
        }
        UavEvent::LegStarted {
            leg,
            time_s,
            duration_s,
        } => {
            tracing::info!(
                t_s = format_args!("{time_s:.2}"),
                leg,
                duration_s = format_args!("{duration_s:.2}"),
                "leg started"
            )
        }
        UavEvent::Attached {
            time_s,
            position_ned,
        } => {
            tracing::info!(t_s = format_args!("{time_s:.2}"), position_ned = %fmt_ned(position_ned), "payload attached")
        }
        UavEvent::Released {
            time_s,
            position_ned,
            payload_estimate_kg,
        } => {
            tracing::info!(t_s = format_args!("{time_s:.2}"), position_ned = %fmt_ned(position_ned), payload_estimate_kg = format_args!("{payload_estimate_kg:.4}"), "payload released")
        }
        UavEvent::HoldStarted {
            time_s,
            cause: HoldCause::Mover,
        } => tracing::info!(
            t_s = format_args!("{time_s:.2}"),
            "holding for a moving obstacle"
        ),
        UavEvent::HoldStarted {
            time_s,
            cause: HoldCause::Uav(other),
        } => tracing::info!(
            t_s = format_args!("{time_s:.2}"),
            gives_way_to = other,
            "holding for another UAV"
        ),
        UavEvent::HoldEnded { time_s } => {
            tracing::info!(t_s = format_args!("{time_s:.2}"), "hold ended")
        }
        UavEvent::Replanned {
            time_s,
            leg,
            length_m,
            duration_s,
        } => tracing::info!(
            t_s = format_args!("{time_s:.2}"),
            leg,
            length_m = format_args!("{length_m:.2}"),
            duration_s = format_args!("{duration_s:.2}"),
            "flies a new path around the moving obstacles"
        ),
        UavEvent::ReplanFailed { time_s, leg } => tracing::warn!(
            t_s = format_args!("{time_s:.2}"),
            leg,
            "no path around the moving obstacles: holds on"
        ),
    }
}

fn fmt_ned(p: DVec3) -> String {
    format!("[{:.2}, {:.2}, {:.2}]", p.x, p.y, p.z)
}
