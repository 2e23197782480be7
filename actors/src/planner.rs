//! The planner actor: the core's [`MissionPlanner`] (RRT family on the scenario's world)
//! behind [`PlanLeg`] and [`FinishPlan`]. It is the one place of the run that reads the wall
//! clock for planning, around each `plan_leg` call (the core never reads a clock); the
//! figure is reported, never used by the simulation.

use std::time::Instant;

use kameo::prelude::*;
use skyrelay::mission::{MissionError, MissionPlan, MissionPlanner, ReplanReply};

use crate::protocol::{FinishPlan, PlanLeg, Replan, TimedLegPlan};

/// The planner, as an actor.
#[derive(Debug)]
pub struct PlannerActor {
    planner: MissionPlanner,
    names: Vec<String>,
    span: tracing::Span,
}

impl PlannerActor {
    /// Wraps `planner`; `names` are the UAVs' scenario names, in relay order (for logs).
    pub fn new(planner: MissionPlanner, names: Vec<String>) -> Self {
        Self {
            planner,
            names,
            span: tracing::info_span!("planner"),
        }
    }
}

impl Actor for PlannerActor {
    type Args = Self;
    type Error = kameo::error::Infallible;

    async fn on_start(args: Self::Args, _me: ActorRef<Self>) -> Result<Self, Self::Error> {
        Ok(args)
    }
}

impl Message<PlanLeg> for PlannerActor {
    type Reply = Result<TimedLegPlan, MissionError>;

    async fn handle(&mut self, msg: PlanLeg, _ctx: &mut Context<Self, Self::Reply>) -> Self::Reply {
        let id = msg.0;
        let t0 = Instant::now();
        let plan = self.planner.plan_leg(id);
        let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
        let uav = self.names.get(id.uav).map_or("?", String::as_str);
        match &plan {
            Ok(p) => tracing::info!(
                parent: &self.span,
                uav,
                leg = id.leg.index(),
                waypoints = p.waypoints_ned.len(),
                length_m = format_args!("{:.2}", p.length_m),
                iterations = p.iterations,
                wall_ms = format_args!("{wall_ms:.3}"),
                "planned"
            ),
            Err(e) => {
                tracing::warn!(parent: &self.span, uav, leg = id.leg.index(), "planning failed: {e}")
            }
        }
        plan.map(|plan| TimedLegPlan { plan, wall_ms })
    }
}

impl Message<FinishPlan> for PlannerActor {
    type Reply = Result<Box<MissionPlan>, MissionError>;

    async fn handle(
        &mut self,
        msg: FinishPlan,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        let plan = self.planner.finish(msg.0).map(Box::new);
        if let Ok(p) = &plan {
            for (i, legs) in p.legs.iter().enumerate() {
                let uav = self.names.get(i).map_or("?", String::as_str);
                let durations: Vec<String> = legs
                    .iter()
                    .map(|l| format!("{:.1}", l.duration_s()))
                    .collect();
                tracing::info!(parent: &self.span, uav, "trajectories timed: legs of {} s", durations.join(" / "));
            }
        }
        plan
    }
}

impl Message<Replan> for PlannerActor {
    type Reply = Box<ReplanReply>;

    async fn handle(&mut self, msg: Replan, _ctx: &mut Context<Self, Self::Reply>) -> Self::Reply {
        let request = &msg.0;
        let t0 = Instant::now();
        let reply = self.planner.replan_reply(request);
        let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
        let uav = self.names.get(request.leg.uav).map_or("?", String::as_str);
        let t_s = format_args!("{:.2}", request.time_s);
        match &reply {
            ReplanReply::NewLeg(leg) => tracing::info!(
                parent: &self.span,
                t_s,
                uav,
                leg = request.leg.leg.index(),
                length_m = format_args!("{:.2}", leg.plan.length_m),
                duration_s = format_args!("{:.2}", leg.duration_s()),
                wall_ms = format_args!("{wall_ms:.3}"),
                "replanned around the moving obstacles"
            ),
            ReplanReply::Failed(e) => {
                tracing::warn!(parent: &self.span, t_s, uav, leg = request.leg.leg.index(), "replan failed: {e}")
            }
        }
        Box::new(reply)
    }
}
