//! The planner actor: the core's [`MissionPlanner`] (RRT family on the scenario's world)
//! behind [`PlanLeg`] and [`FinishPlan`]. It is the one place of the run that reads the wall
//! clock for planning, around each `plan_leg` call (the core never reads a clock); the
//! figure is reported, never used by the simulation, and an [untimed](PlannerActor::with_timing)
//! planner (the test harness's) reads no clock at all.

use std::time::Instant;

use kameo::prelude::*;
use skyrelay::mission::{MissionError, MissionPlan, MissionPlanner, NoPlanner, ReplanReply};

use crate::protocol::{FinishPlan, Hang, PlanLeg, Replan, TimedLegPlan};

/// The planner, as an actor.
#[derive(Debug)]
pub struct PlannerActor {
    planner: MissionPlanner,
    names: Vec<String>,
    /// Time each planning call with the wall clock (off: the test harness, which reads none).
    timed: bool,
    /// The tick it answers again from after a hang (requests of earlier ticks went
    /// unanswered at their deadline; it skips them).
    resumed_at: u64,
    span: tracing::Span,
}

impl PlannerActor {
    /// Wraps `planner`; `names` are the UAVs' scenario names, in relay order (for logs).
    pub fn new(planner: MissionPlanner, names: Vec<String>) -> Self {
        Self {
            planner,
            names,
            timed: true,
            resumed_at: 0,
            span: tracing::info_span!("planner"),
        }
    }

    /// As [`PlannerActor::new`], timing its planning with the wall clock only if `timed`
    /// (untimed, as the test harness runs it, it reads no clock: planning times are `None`).
    pub fn with_timing(planner: MissionPlanner, names: Vec<String>, timed: bool) -> Self {
        Self {
            timed,
            ..Self::new(planner, names)
        }
    }

    /// Runs `f`, timed with the wall clock if this planner is timed [ms].
    fn time<T>(&self, f: impl FnOnce(&MissionPlanner) -> T) -> (T, Option<f64>) {
        if self.timed {
            let t0 = Instant::now();
            let out = f(&self.planner);
            (out, Some(t0.elapsed().as_secs_f64() * 1e3))
        } else {
            (f(&self.planner), None)
        }
    }
}

/// A wall time for the log ("-" when untimed).
fn ms(wall_ms: Option<f64>) -> String {
    wall_ms.map_or_else(|| "-".to_owned(), |ms| format!("{ms:.3}"))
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
        let (plan, wall_ms) = self.time(|p| p.plan_leg(id));
        let uav = self.names.get(id.uav).map_or("?", String::as_str);
        match &plan {
            Ok(p) => tracing::info!(
                parent: &self.span,
                uav,
                leg = id.leg.index(),
                waypoints = p.waypoints_ned.len(),
                length_m = format_args!("{:.2}", p.length_m),
                iterations = p.iterations,
                wall_ms = ms(wall_ms),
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
        if msg.k < self.resumed_at {
            // Given while it hung: the driver stopped waiting at the deadline.
            return Box::new(ReplanReply::Unanswered(NoPlanner::Hung));
        }
        let request = &msg.request;
        let (reply, wall_ms) = self.time(|p| p.replan_reply(request));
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
                wall_ms = ms(wall_ms),
                "replanned around the movers and UAVs in the way"
            ),
            ReplanReply::Failed(e) => {
                tracing::warn!(parent: &self.span, t_s, uav, leg = request.leg.leg.index(), "replan failed: {e}")
            }
            ReplanReply::Unanswered(_) => {}
        }
        Box::new(reply)
    }
}

crate::supervisor::crash_handler!(PlannerActor);

impl Message<Hang> for PlannerActor {
    type Reply = ();

    async fn handle(&mut self, msg: Hang, _ctx: &mut Context<Self, Self::Reply>) {
        if let Some(k) = crate::supervisor::hang_now(&self.span, msg, "plans").await {
            self.resumed_at = k;
        }
    }
}
