//! One estimator actor per UAV: the core's [`EstimatorUnit`] (online payload-mass estimate,
//! mass inheritance) behind an [`EstimatorStep`] message.
//!
//! The driver only asks it when it has something to do (a sample is due or a radio message
//! arrived); `EstimatorUnit::step(&[], None)` returns the current estimate and changes
//! nothing, so skipping those asks gives the same numbers as the plain loop, which steps every
//! tick (the determinism tests compare the two bit for bit).

use kameo::prelude::*;
use skyrelay::mission::{EstimatorUnit, OnboardEstimate, RadioBody};

use crate::protocol::{EstimatorStep, Hang};

/// An estimator, as an actor.
#[derive(Debug)]
pub struct EstimatorActor {
    /// Boxed: kameo moves the actor value around inside its task's future, and the core
    /// objects are large (legs, world, referee); a pointer keeps those moves cheap.
    unit: Box<EstimatorUnit>,
    /// Handovers whose inherited mass was already logged (the coordinator resends it).
    logged_handovers: Vec<usize>,
    /// Steps of ticks before this one were given while it hung: ignored.
    resumed_at: u64,
    span: tracing::Span,
}

impl EstimatorActor {
    /// Wraps `unit`; `name` is its UAV's scenario name.
    pub fn new(unit: EstimatorUnit, name: &str) -> Self {
        let span = tracing::info_span!("estimator", uav = name);
        Self {
            unit: Box::new(unit),
            logged_handovers: Vec::new(),
            resumed_at: 0,
            span,
        }
    }
}

impl Actor for EstimatorActor {
    type Args = Self;
    type Error = kameo::error::Infallible;

    async fn on_start(args: Self::Args, _me: ActorRef<Self>) -> Result<Self, Self::Error> {
        Ok(args)
    }
}

impl Message<EstimatorStep> for EstimatorActor {
    /// Boxed: kameo's `Reply` is implemented for boxes of core types.
    type Reply = Box<OnboardEstimate>;

    async fn handle(
        &mut self,
        msg: EstimatorStep,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        if msg.k < self.resumed_at {
            // Given while it hung: the driver stopped waiting at the deadline.
            return Box::new(self.unit.estimate());
        }
        for m in &msg.inbox {
            if let RadioBody::InheritMass {
                handover,
                payload_mass_kg,
            } = m.body
            {
                if self.logged_handovers.contains(&handover) {
                    tracing::debug!(parent: &self.span, handover, "inherited mass received again");
                } else {
                    self.logged_handovers.push(handover);
                    let sent_tick = m.sent_tick;
                    tracing::info!(parent: &self.span, handover, sent_tick, payload_mass_kg = format_args!("{payload_mass_kg:.4}"), "inherits the giver's estimate");
                }
            }
        }
        Box::new(self.unit.step(&msg.inbox, msg.sample.as_ref()))
    }
}

crate::supervisor::crash_handler!(EstimatorActor);

impl Message<Hang> for EstimatorActor {
    type Reply = ();

    async fn handle(&mut self, msg: Hang, _ctx: &mut Context<Self, Self::Reply>) {
        if let Some(k) = crate::supervisor::hang_now(&self.span, msg, "answers").await {
            self.resumed_at = k;
        }
    }
}
