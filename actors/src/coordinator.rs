//! The coordinator actor: the core's [`Coordinator`] (mission state machine, departure
//! synchronization, handover protocol, mass inheritance) behind [`EndOfTick`].
//!
//! Its decisions come only from the radio messages in [`EndOfTick::delivered`] (ground truth
//! is the environment's, in the driver's schedule). What it decided
//! and heard ([`skyrelay::mission::CoordinatorEvent`]) goes to the tracing log in the words and
//! at the levels of the recording ([`story::describe_coordinator_event`]): first sends and
//! confirmations heard at info, resends and commands taking effect at debug.

use kameo::prelude::*;
use skyrelay::mission::{Coordinator, CoordinatorOutput, CoordinatorView};

use crate::logging::{story_enabled, story_event};
use crate::protocol::{EndOfTick, Hang, Inspect};
use crate::story;

/// The coordinator, as an actor.
#[derive(Debug)]
pub struct CoordinatorActor {
    /// Boxed: kameo moves the actor value around inside its task's future, and the core
    /// objects are large (legs, world); a pointer keeps those moves cheap.
    coordinator: Box<Coordinator>,
    names: Vec<String>,
    /// Ticks before this one were given while it hung: ignored.
    resumed_at: u64,
    span: tracing::Span,
}

impl CoordinatorActor {
    /// Wraps `coordinator`; `names` are the UAVs' scenario names, in relay order (for logs).
    pub fn new(coordinator: Coordinator, names: Vec<String>) -> Self {
        Self {
            coordinator: Box::new(coordinator),
            names,
            resumed_at: 0,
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
    type Reply = Box<CoordinatorOutput>;

    async fn handle(
        &mut self,
        msg: EndOfTick,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        if msg.k < self.resumed_at {
            // Given while it hung: the driver stopped waiting at the deadline.
            return Box::new(CoordinatorOutput::default());
        }
        let output = self.coordinator.end_of_tick(msg.k, &msg.delivered);
        if !output.events.is_empty() && tracing::enabled!(tracing::Level::INFO) {
            for event in &output.events {
                let (level, text) = story::describe_coordinator_event(&self.names, event);
                if story_enabled!(level) {
                    story_event!(level, parent: &self.span, k = msg.k, t_s = format_args!("{:.2}", msg.time_s), "{text}");
                }
            }
        }
        Box::new(output)
    }
}

crate::supervisor::crash_handler!(CoordinatorActor);

impl Message<Inspect> for CoordinatorActor {
    type Reply = Box<CoordinatorView>;

    async fn handle(&mut self, _: Inspect, _ctx: &mut Context<Self, Self::Reply>) -> Self::Reply {
        Box::new(self.coordinator.view())
    }
}

impl Message<Hang> for CoordinatorActor {
    type Reply = ();

    async fn handle(&mut self, msg: Hang, _ctx: &mut Context<Self, Self::Reply>) {
        if let Some(k) = crate::supervisor::hang_now(&self.span, msg, "decisions").await {
            self.resumed_at = k;
        }
    }
}
