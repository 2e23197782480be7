//! The coordinator actor: the core's [`Coordinator`] (mission state machine, departure
//! synchronization, handover protocol, mass inheritance, and the referee that measures ground
//! truth) behind [`EndOfTick`] and [`Summarize`].
//!
//! Its decisions come only from the radio messages in [`EndOfTick::delivered`]; the reports
//! feed the referee (payload physics, separation, metrics), never a decision.

use kameo::prelude::*;
use skyrelay::mission::{Coordinator, Endpoint, MissionSummary, RadioBody, RadioMessage};

use crate::protocol::{EndOfTick, EndOfTickReply, Summarize};

/// The coordinator, as an actor.
#[derive(Debug)]
pub struct CoordinatorActor {
    /// Boxed: kameo moves the actor value around inside its task's future, and the core
    /// objects are large (legs, world, referee); a pointer keeps those moves cheap.
    coordinator: Box<Coordinator>,
    names: Vec<String>,
    /// Kinds of command already logged at info, per receiver (resends go to debug).
    logged: Vec<(Endpoint, String)>,
    span: tracing::Span,
}

impl CoordinatorActor {
    /// Wraps `coordinator`; `names` are the UAVs' scenario names, in relay order (for logs).
    pub fn new(coordinator: Coordinator, names: Vec<String>) -> Self {
        Self {
            coordinator: Box::new(coordinator),
            names,
            logged: Vec::new(),
            span: tracing::info_span!("coordinator"),
        }
    }

    fn name(&self, to: Endpoint) -> String {
        match to {
            Endpoint::Coordinator => "coordinator".into(),
            Endpoint::Uav(i) => self
                .names
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("uav#{i}")),
            Endpoint::Estimator(i) => format!(
                "{}'s estimator",
                self.names.get(i).map_or("?", String::as_str)
            ),
        }
    }

    /// Commands are resent until their effect shows; log each kind once per receiver at info
    /// and every send at debug.
    fn log_outgoing(&mut self, k: u64, time_s: f64, outgoing: &[RadioMessage]) {
        for m in outgoing {
            let what = match &m.body {
                RadioBody::Command(c) => format!("{c:?}"),
                RadioBody::InheritMass {
                    handover,
                    payload_mass_kg,
                } => {
                    format!(
                        "InheritMass {{ handover: {handover}, payload_mass_kg: {payload_mass_kg:.4} }}"
                    )
                }
                RadioBody::Telemetry(_) | RadioBody::Event(_) => continue,
            };
            let key = (
                m.to,
                what.split_whitespace()
                    .next()
                    .unwrap_or_default()
                    .to_owned(),
            );
            if self.logged.contains(&key) {
                tracing::debug!(parent: &self.span, k, t_s = format_args!("{time_s:.2}"), to = %self.name(m.to), "resend {what}");
            } else {
                tracing::info!(parent: &self.span, t_s = format_args!("{time_s:.2}"), to = %self.name(m.to), "sends {what}");
                self.logged.push(key);
            }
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
        if tracing::enabled!(tracing::Level::INFO) && !output.outgoing.is_empty() {
            let time_s = msg.reports.first().map_or(0.0, |r| r.time_s);
            self.log_outgoing(msg.k, time_s, &output.outgoing);
        }
        if let Some(outcome) = &output.finished {
            tracing::info!(parent: &self.span, t_s = format_args!("{:.2}", outcome.time_s), outcome = ?outcome.kind, "{}", outcome.reason);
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
