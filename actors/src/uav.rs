//! One actor per UAV: the core's [`FlightSoftware`] (phases, decisions, holds, replans, its
//! radio) behind [`BeginTick`], [`WakeAt`] and [`EndTick`]; its vehicle is the schedule's
//! physical world's, lent to it for each call. Its events go to the tracing log in the
//! story's words and levels ([`crate::story::describe_uav_event`], the recording's too).
//!
//! A crash of its mission software ([`crate::supervisor::Crash`]) panics it; its supervisor
//! restarts it from the slot the driver filled with [`FlightSoftware::crashed`] of its
//! [`Checkpoint`]. The vehicle is never inside the actor between calls, so it flies on.

use kameo::prelude::*;
use skyrelay::mission::FlightSoftware;

use crate::logging::{story_enabled, story_event};
use crate::protocol::{BeginTick, Checkpoint, EndTick, Ended, Lent, WakeAt};
use crate::story;

/// A UAV's flight software, as an actor.
#[derive(Debug)]
pub struct UavActor {
    /// Boxed: kameo moves the actor value around inside its task's future; a pointer keeps
    /// those moves cheap.
    software: Box<FlightSoftware>,
    /// Every UAV's scenario name, in relay order (the story names the UAV it gives way to).
    names: Vec<String>,
    span: tracing::Span,
}

impl UavActor {
    /// Wraps `software`; `names` are the UAVs' scenario names, in relay order.
    pub fn new(software: FlightSoftware, names: Vec<String>) -> Self {
        let name = names.get(software.index()).map_or("?", String::as_str);
        let span = tracing::info_span!("uav", uav = name);
        Self {
            software: Box::new(software),
            names,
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

impl Message<BeginTick> for UavActor {
    type Reply = Lent;

    async fn handle(&mut self, msg: BeginTick, _ctx: &mut Context<Self, Self::Reply>) -> Lent {
        let BeginTick { input, mut vehicle } = msg;
        if tracing::enabled!(tracing::Level::DEBUG) {
            for d in &input.inbox {
                let m = &d.message;
                tracing::debug!(parent: &self.span, k = input.k, at_step = d.at_step, from = ?m.from, body = ?m.body, "received");
            }
        }
        let wake = self.software.begin(&mut vehicle, input);
        Lent { vehicle, wake }
    }
}

impl Message<WakeAt> for UavActor {
    type Reply = Lent;

    async fn handle(&mut self, msg: WakeAt, _ctx: &mut Context<Self, Self::Reply>) -> Lent {
        let WakeAt { step, mut vehicle } = msg;
        let wake = self.software.wake(&mut vehicle, step);
        Lent { vehicle, wake }
    }
}

impl Message<EndTick> for UavActor {
    type Reply = Ended;

    async fn handle(&mut self, msg: EndTick, _ctx: &mut Context<Self, Self::Reply>) -> Ended {
        let EndTick { mut vehicle, flown } = msg;
        let report = self.software.end(&mut vehicle, flown);
        for event in &report.events {
            let (time_s, level, text) = story::describe_uav_event(&self.names, event);
            if story_enabled!(level) {
                story_event!(level, parent: &self.span, t_s = format_args!("{time_s:.2}"), "{text}");
            }
        }
        Ended {
            vehicle,
            report: Box::new(report),
        }
    }
}

impl Message<Checkpoint> for UavActor {
    type Reply = Box<FlightSoftware>;

    async fn handle(
        &mut self,
        _: Checkpoint,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        self.software.clone()
    }
}

crate::supervisor::crash_handler!(UavActor);
