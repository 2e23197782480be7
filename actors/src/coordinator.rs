//! The coordinator actor: the core's [`Coordinator`] (mission state machine, departure
//! synchronization, handover protocol, mass inheritance, and the referee that measures ground
//! truth) behind [`EndOfTick`] and [`Summarize`].
//!
//! Its decisions come only from the radio messages in [`EndOfTick::delivered`]; the reports
//! feed the referee (payload physics, separation, metrics), never a decision. What it decided
//! and heard ([`skyrelay::mission::CoordinatorEvent`]) goes to the tracing log in the words and
//! at the levels of the recording ([`recording::describe_coordinator_event`]): first sends and
//! confirmations heard at info, resends and commands taking effect at debug.

use kameo::prelude::*;
use skyrelay::mission::{Coordinator, MissionSummary};

use crate::logging::{story_enabled, story_event};
use crate::protocol::{EndOfTick, EndOfTickReply, Summarize};
use crate::recording;

/// The coordinator, as an actor.
#[derive(Debug)]
pub struct CoordinatorActor {
    /// Boxed: kameo moves the actor value around inside its task's future, and the core
    /// objects are large (legs, world, referee); a pointer keeps those moves cheap.
    coordinator: Box<Coordinator>,
    names: Vec<String>,
    span: tracing::Span,
}

impl CoordinatorActor {
    /// Wraps `coordinator`; `names` are the UAVs' scenario names, in relay order (for logs).
    pub fn new(coordinator: Coordinator, names: Vec<String>) -> Self {
        Self {
            coordinator: Box::new(coordinator),
            names,
            span: tracing::info_span!("coordinator"),
        }
    }
}

impl Actor for CoordinatorActor {
    type Args = Self;
    type Error = kameo::error::Infallible;

    async fn on_start(args: Self::Args, _me: ActorRef<Self>) -> Result<Self, Self::Error> {
        Ok(args)
    }
}

impl Message<EndOfTick> for CoordinatorActor {
    type Reply = EndOfTickReply;

    async fn handle(
        &mut self,
        msg: EndOfTick,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        let output = self
            .coordinator
            .end_of_tick(msg.k, &msg.reports, &msg.delivered);
        if !output.events.is_empty() && tracing::enabled!(tracing::Level::INFO) {
            let time_s = msg.reports.first().map_or(0.0, |r| r.time_s);
            for event in &output.events {
                let (level, text) = recording::describe_coordinator_event(&self.names, event);
                if story_enabled!(level) {
                    story_event!(level, parent: &self.span, k = msg.k, t_s = format_args!("{time_s:.2}"), "{text}");
                }
            }
        }
        if let Some(outcome) = &output.finished {
            // Info when completed, error when failed: the recording's level.
            let level = recording::outcome_record(msg.k, outcome).level;
            story_event!(level, parent: &self.span, t_s = format_args!("{:.2}", outcome.time_s), outcome = ?outcome.kind, "{}", outcome.reason);
        }
        EndOfTickReply {
            output,
            reports: msg.reports,
        }
    }
}

impl Message<Summarize> for CoordinatorActor {
    type Reply = Box<MissionSummary>;

    async fn handle(
        &mut self,
        msg: Summarize,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        Box::new(self.coordinator.summary(&msg.planning, msg.radio))
    }
}
