//! One actor per UAV: the core's [`UavUnit`] (plant, flight controller, trajectory
//! follower, gripper and phases) behind a [`Tick`] message. Its events go to the tracing log
//! in the story's words and levels ([`crate::story::describe_uav_event`], the recording's too).
//!
//! A crash of its mission software ([`crate::supervisor::Crash`]) panics it; its supervisor
//! restarts it from the slot the driver filled with [`UavUnit::crashed`] of its
//! [`Checkpoint`]: the plant and the autopilot it hosts fly on in the new incarnation.

use kameo::prelude::*;
use skyrelay::mission::{UavTickReport, UavUnit};

use crate::logging::{story_enabled, story_event};
use crate::protocol::{AddFault, Checkpoint, Tick};
use crate::story;

/// A UAV, as an actor.
#[derive(Debug)]
pub struct UavActor {
    /// Boxed: kameo moves the actor value around inside its task's future, and the core
    /// objects are large (legs, world, referee); a pointer keeps those moves cheap.
    unit: Box<UavUnit>,
    /// Every UAV's scenario name, in relay order (the story names the UAV it gives way to).
    names: Vec<String>,
    span: tracing::Span,
}

impl UavActor {
    /// Wraps `unit`; `names` are the UAVs' scenario names, in relay order.
    pub fn new(unit: UavUnit, names: Vec<String>) -> Self {
        let name = names.get(unit.index()).map_or("?", String::as_str);
        let span = tracing::info_span!("uav", uav = name);
        Self {
            unit: Box::new(unit),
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

impl Message<Tick> for UavActor {
    type Reply = Box<UavTickReport>;

    async fn handle(&mut self, msg: Tick, _ctx: &mut Context<Self, Self::Reply>) -> Self::Reply {
        let report = self.unit.tick(&msg.0);
        for event in &report.events {
            let (time_s, level, text) = story::describe_uav_event(&self.names, event);
            if story_enabled!(level) {
                story_event!(level, parent: &self.span, t_s = format_args!("{time_s:.2}"), "{text}");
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

impl Message<Checkpoint> for UavActor {
    type Reply = Box<UavUnit>;

    async fn handle(
        &mut self,
        _: Checkpoint,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        self.unit.clone()
    }
}

crate::supervisor::crash_handler!(UavActor);

impl Message<AddFault> for UavActor {
    type Reply = bool;

    async fn handle(&mut self, msg: AddFault, _ctx: &mut Context<Self, Self::Reply>) -> bool {
        self.unit.add_fault(msg.index, &msg.fault, msg.seed)
    }
}
