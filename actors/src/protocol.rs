//! Every message of the actor runtime, on one page.
//!
//! ```text
//!                    ┌──────────── driver (plain async fn; owns the step counter k) ─────────────┐
//!                    │ asks, in this order, every tick:                                           │
//!   LinkActor    ◀── Deliver { k: 0 } (once), then Exchange { k, sent, deliver_tick: k+1 }         │
//!   UavActor[i]  ◀── Tick(UavTickInput)                    → Box<UavTickReport>   (all i, barrier) │
//!   EstimatorActor[i] ◀── EstimatorStep { inbox, sample }  → f64 payload estimate (when due)      │
//!   CoordinatorActor ◀── EndOfTick { k, reports, delivered } → EndOfTickReply                      │
//!   RecorderActor ◀── RecordFrame / RecordEvents / RecordLinkEvents / RecordOutcome (tell)       │
//!   PlannerActor ◀── PlanLeg(LegId) → TimedLegPlan, FinishPlan(plans) → Box<MissionPlan> (before) │
//!   PlannerActor ◀── Replan(request) → Box<ReplanReply>   (after the UAVs, when one asks)       │
//!                    └──────────────────────────────────────────────────────────────────────────┘
//! ```
//!
//! Replies flow one way: only the driver asks, the actors reply (or, for the recorder, just
//! receive). No actor holds another actor's reference, so no cycle of asks (the silent kameo
//! deadlock, tech-facts §1.5) can exist. Every mailbox is unbounded, so a tell never waits.
//!
//! Radio traffic (UAV ↔ coordinator, coordinator → estimator) is not a kameo message between
//! those actors: it travels inside these messages as [`RadioMessage`]s and always passes
//! through the [`LinkActor`](crate::link::LinkActor), which applies the scenario's latency,
//! jitter, loss and outages. The actors only wrap the pure core objects of
//! [`skyrelay::mission`]: a handler unpacks the message, calls the core and packs the reply.

use kameo::Reply;
use skyrelay::mission::{
    CoordinatorEvent, CoordinatorOutput, EstimatorSample, LegId, LegPlan, LinkEvent, LinkStats,
    Outcome, PayloadSnapshot, PlanningReport, RadioMessage, ReplanRequest, UavEvent, UavTickInput,
    UavTickReport,
};

// ---- UAV --------------------------------------------------------------------------------

/// Step UAV `input.k`: physics, controller, follower, gripper for one lockstep tick.
/// Reply: `Box<UavTickReport>` (boxed: it is large and crosses a channel).
#[derive(Debug, Clone)]
pub struct Tick(pub UavTickInput);

// ---- Estimator --------------------------------------------------------------------------

/// Radio messages for this estimator (mass inheritance) and the UAV's sample when one is due.
/// Reply: the payload-mass estimate for the UAV's next tick [kg].
#[derive(Debug, Clone)]
pub struct EstimatorStep {
    /// Messages to `Endpoint::Estimator(i)`, in delivery order.
    pub inbox: Vec<RadioMessage>,
    /// The UAV's estimator sample of this tick, if it took one.
    pub sample: Option<EstimatorSample>,
}

// ---- Coordinator ------------------------------------------------------------------------

/// End of tick `k`: the UAVs' reports (sorted by UAV) and the radio messages delivered to the
/// coordinator at the start of the tick. Reply: [`EndOfTickReply`].
#[derive(Debug, Clone)]
pub struct EndOfTick {
    /// Tick.
    pub k: u64,
    /// One report per UAV, in relay order (moved in and handed back in the reply).
    pub reports: Vec<UavTickReport>,
    /// Radio messages to `Endpoint::Coordinator`, in delivery order.
    pub delivered: Vec<RadioMessage>,
}

/// The coordinator's decisions of one tick, and the reports it was given, handed back so
/// that the driver can pass their radio traffic to the link and their samples to the
/// recorder without a copy.
#[derive(Debug, Clone, Reply)]
pub struct EndOfTickReply {
    /// Commands, payload contacts, payload snapshot, outcome.
    pub output: CoordinatorOutput,
    /// The reports of [`EndOfTick::reports`], unchanged.
    pub reports: Vec<UavTickReport>,
}

/// After the last tick: the mission's summary (wall-time fields left `None`).
/// Reply: `Box<MissionSummary>`.
#[derive(Debug, Clone)]
pub struct Summarize {
    /// Planning figures (wall times measured by the planner actor).
    pub planning: PlanningReport,
    /// What the radio did.
    pub radio: LinkStats,
}

// ---- Link -------------------------------------------------------------------------------

/// Messages due at or before tick `k` (used once, for tick 0). Reply: `Vec<RadioMessage>`.
#[derive(Debug, Clone, Copy)]
pub struct Deliver {
    /// Tick.
    pub k: u64,
}

/// Hand the radio traffic sent at the end of tick `k` to the link, then (unless the mission
/// has ended) take out what is due at `deliver_tick`. Reply: `Vec<RadioMessage>`.
#[derive(Debug, Clone)]
pub struct Exchange {
    /// Tick at whose end `sent` was sent.
    pub k: u64,
    /// UAV 0's outgoing, …, UAV n−1's outgoing, then the coordinator's (canonical order).
    pub sent: Vec<RadioMessage>,
    /// Tick whose deliveries to return (`None`: the mission is over).
    pub deliver_tick: Option<u64>,
}

/// Ask the link for its counters and the link events collected since the last request.
/// Reply: [`crate::link::LinkStatsReply`].
#[derive(Debug, Clone, Copy)]
pub struct LinkStatsRequest;

// ---- Planner ----------------------------------------------------------------------------

/// Plan one leg (also serves re-plan requests: a leg planned again gets the same answer, since
/// each leg has its own random stream). Reply: `Result<TimedLegPlan, MissionError>`.
#[derive(Debug, Clone, Copy)]
pub struct PlanLeg(pub LegId);

/// A planned leg and the wall time the planner spent on it.
#[derive(Debug, Clone, Reply)]
pub struct TimedLegPlan {
    /// The plan.
    pub plan: LegPlan,
    /// Planning wall time [ms] (binary side: the core never reads a clock).
    pub wall_ms: f64,
}

/// Time the planned legs and build their trajectories. Reply: `Result<Box<MissionPlan>, MissionError>`.
#[derive(Debug, Clone)]
pub struct FinishPlan(pub Vec<LegPlan>);

/// A new path for the rest of a leg, around the moving obstacles and other UAVs a holding UAV
/// reports.
/// Reply: `Box<ReplanReply>` (a failure is an answer, not an error: the UAV holds on).
#[derive(Debug, Clone)]
pub struct Replan(pub Box<ReplanRequest>);

// ---- Recorder ---------------------------------------------------------------------------

/// The recorder's samples of one tick (a tick holds one or more at a recording rate finer than
/// the tick's, or none): every UAV's report with its `record_samples`, and the payload.
#[derive(Debug, Clone)]
pub struct RecordFrame {
    /// Tick.
    pub k: u64,
    /// Simulated time at the end of the tick [s].
    pub time_s: f64,
    /// One report per UAV, in relay order.
    pub reports: Vec<UavTickReport>,
    /// Where the payload is.
    pub payload: PayloadSnapshot,
    /// One sample per radio link (UAV order); empty unless a Rerun recording is on.
    pub links: Vec<crate::recorder::LinkSample>,
}

/// Events of one tick: `(uav index, event)` in relay order, then the coordinator's.
#[derive(Debug, Clone)]
pub struct RecordEvents {
    /// Tick.
    pub k: u64,
    /// The UAVs' events of this tick.
    pub events: Vec<(usize, UavEvent)>,
    /// The coordinator's decisions and what it heard at the end of this tick
    /// ([`CoordinatorOutput::events`]).
    pub coordinator: Vec<CoordinatorEvent>,
    /// End of the tick [s] (when the coordinator decided).
    pub time_s: f64,
}

/// Link events (drops, delays, outages) collected by the link actor, each with the tick at
/// whose end its message was sent (for an outage: the tick whose messages it first or last
/// affects). They come in batches, a little after their time.
#[derive(Debug, Clone)]
pub struct RecordLinkEvents(pub Vec<(u64, LinkEvent)>);

/// The mission ended.
#[derive(Debug, Clone)]
pub struct RecordOutcome(pub Outcome);

/// Stop recording: flush and hand back the in-memory event log. Reply: [`crate::recorder_actor::RecorderLog`].
#[derive(Debug, Clone, Copy)]
pub struct FinishRecording;
