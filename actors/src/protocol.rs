//! Every message of the actor runtime, on one page.
//!
//! ```text
//!   driver (plain async fn) dispatches the core's schedule (skyrelay::mission::Lockstep),
//!   asking, every tick:
//!   UavActor[i]  ◀── BeginTick { input, vehicle }            → Lent { vehicle, wake } (all i, barrier)
//!   UavActor[i]  ◀── WakeAt { step, vehicle }                → Lent { vehicle, wake } (a message arrives)
//!   UavActor[i]  ◀── EndTick { vehicle, flown }              → Ended { vehicle, report } (all i, barrier)
//!   PlannerActor ◀── Replan(request) → Box<ReplanReply>    (when a UAV asked)           ┐ independent:
//!   EstimatorActor[i] ◀── EstimatorStep { inbox, sample }  → estimate + receipt (when due)   │ posted together,
//!   CoordinatorActor ◀── EndOfTick { k, delivered }        → CoordinatorOutput          ┘ then awaited
//!   RecorderActor ◀── RecordTick (tell, once a tick: events, faults, radio, frames, outcome)
//!   RecorderActor ◀── RecordSummary, FinishRecording → RecorderLog (after the last tick)
//!   PlannerActor ◀── PlanLeg(LegId) → TimedLegPlan, FinishPlan(plans) → Box<MissionPlan> (before)
//! ```
//!
//! Replies flow one way: only the driver asks, the actors reply (or, for the recorder, just
//! receive). No actor holds another actor's reference, so no cycle of asks (the silent kameo
//! deadlock, tech-facts §1.5) can exist. Every mailbox is unbounded, so a tell never waits.
//!
//! Radio traffic (UAV ↔ coordinator, coordinator → estimator) is not a kameo message between
//! those actors: it travels inside these messages as [`RadioMessage`]s and always passes
//! through the radio of the schedule's environment, which applies the scenario's latency,
//! jitter, loss and outages. The actors only wrap the pure core objects of
//! [`skyrelay::mission`]: a handler unpacks the message, calls the core and packs the reply.

use kameo::Reply;
use skyrelay::fault::FaultEvent;
use skyrelay::mission::{
    CoordinatorEvent, EstimatorSample, Flown, LegId, LegPlan, LinkEvent, LinkHealth,
    MissionSummary, Outcome, PayloadSnapshot, RadioMessage, RecordSample, ReplanRequest, UavEvent,
    UavTickInput, UavTickReport, Vehicle, Wake,
};

// ---- UAV --------------------------------------------------------------------------------

// The vehicles are the environment's (the schedule's physical world, which the driver
// flies); a vehicle is lent to its UAV's flight software for each call, moved in the message
// and back in the reply (a pointer: no copy).

/// The start of tick `input.k` for the flight software, with its vehicle to command.
/// Reply: [`Lent`].
#[derive(Debug)]
pub struct BeginTick {
    /// The schedule's input of this tick.
    pub input: UavTickInput,
    /// The vehicle, lent.
    pub vehicle: Box<Vehicle>,
}

/// The world has flown the vehicle to physics step `step` of this tick, where a radio
/// message for this UAV arrives. Reply: [`Lent`].
#[derive(Debug)]
pub struct WakeAt {
    /// Physics step inside the tick (0-based).
    pub step: u32,
    /// The vehicle, lent.
    pub vehicle: Box<Vehicle>,
}

/// The vehicle back, and how far the world flies it before waking the software again.
#[derive(Debug, Reply)]
pub struct Lent {
    /// The vehicle, given back.
    pub vehicle: Box<Vehicle>,
    /// Fly on to this step.
    pub wake: Wake,
}

/// The end of the tick: the vehicle flown to it and what its flight gave. Reply: [`Ended`].
#[derive(Debug)]
pub struct EndTick {
    /// The vehicle, lent.
    pub vehicle: Box<Vehicle>,
    /// Its path, recorder samples and lift-off in this tick.
    pub flown: Flown,
}

/// The vehicle back, and the UAV's report of the tick.
#[derive(Debug, Reply)]
pub struct Ended {
    /// The vehicle, given back.
    pub vehicle: Box<Vehicle>,
    /// The report (boxed: it is large and crosses a channel).
    pub report: Box<UavTickReport>,
}

/// What survives this UAV's mission-software crash: the software as the last tick left it
/// (its flight log), from which the driver builds the next incarnation with
/// [`skyrelay::mission::FlightSoftware::crashed`]; the vehicle is the world's and flies on.
/// Reply: `Box<FlightSoftware>`.
#[derive(Debug, Clone, Copy)]
pub struct Checkpoint;

// ---- Estimator --------------------------------------------------------------------------

/// Radio messages for this estimator (mass inheritance) and the UAV's sample when one is due.
/// Reply: `Box<OnboardEstimate>`, the payload-mass estimate for the UAV's next tick and the
/// inheritance receipt.
#[derive(Debug, Clone)]
pub struct EstimatorStep {
    /// Tick (a step given while the estimator hung is ignored when it resumes).
    pub k: u64,
    /// Messages to `Endpoint::Estimator(i)`, in delivery order.
    pub inbox: Vec<RadioMessage>,
    /// The UAV's estimator sample of this tick, if it took one.
    pub sample: Option<EstimatorSample>,
}

/// Hang (a hang fault): the actor blocks, answering nothing, until the driver sends the tick
/// from which it answers again; work given to it before that tick is ignored. Sent to an
/// estimator or the coordinator. Reply: `()` (nobody waits for it).
#[derive(Debug)]
pub struct Hang {
    /// The tick from which it answers again.
    pub resume_at: tokio::sync::oneshot::Receiver<u64>,
}

// ---- Coordinator ------------------------------------------------------------------------

/// End of tick `k`: the radio messages delivered to the coordinator at the start of the
/// tick. Reply: [`skyrelay::mission::CoordinatorOutput`].
#[derive(Debug, Clone)]
pub struct EndOfTick {
    /// Tick.
    pub k: u64,
    /// End of the tick [s] (log timestamps).
    pub time_s: f64,
    /// Radio messages to `Endpoint::Coordinator`, in delivery order.
    pub delivered: Vec<RadioMessage>,
}

/// What the coordinator knows now. Reply: `Box<skyrelay::mission::CoordinatorView>` (the
/// test harness reads it between two ticks).
#[derive(Debug, Clone, Copy)]
pub struct Inspect;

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
    /// Planning wall time [ms] (binary side: the core never reads a clock; `None` from an
    /// untimed planner, as the test harness runs it).
    pub wall_ms: Option<f64>,
}

/// Time the planned legs and build their trajectories. Reply: `Result<Box<MissionPlan>, MissionError>`.
#[derive(Debug, Clone)]
pub struct FinishPlan(pub Vec<LegPlan>);

/// A new path for the rest of a leg, around the moving obstacles and other UAVs a holding UAV
/// reports.
/// Reply: `Box<ReplanReply>` (a failure is an answer, not an error: the UAV holds on).
#[derive(Debug, Clone)]
pub struct Replan {
    /// Tick it is asked in (a planner that hung skips what it was given meanwhile).
    pub k: u64,
    /// The request.
    pub request: Box<ReplanRequest>,
}

// ---- Recorder ---------------------------------------------------------------------------

/// One tick for the recorder, told once per tick by
/// [`MissionRecorder::observe`](crate::recorder::MissionRecorder::observe) when it holds
/// anything: the UAVs' and the coordinator's events, the environment's (faults, radio), the
/// frames, the outcome. The recorder takes them in this order.
#[derive(Debug, Clone)]
pub struct RecordTick {
    /// Tick.
    pub k: u64,
    /// End of the tick [s] (when the coordinator decided).
    pub time_s: f64,
    /// The UAVs' events of this tick, `(uav index, event)` in relay order.
    pub events: Vec<(usize, UavEvent)>,
    /// The coordinator's decisions and what it heard at the end of this tick
    /// ([`CoordinatorOutput::events`](skyrelay::mission::CoordinatorOutput::events)).
    pub coordinator: Vec<CoordinatorEvent>,
    /// Faults that started or ended in this tick.
    pub faults: Vec<FaultEvent>,
    /// Link events (drops, delays, outages) of this tick's messages, the ones a recording
    /// shows (only while a Rerun recording is on).
    pub links: Vec<LinkEvent>,
    /// The recorder's samples of this tick, if samples are wanted and any fell in it.
    pub frame: Option<TickFrame>,
    /// How the mission ended, in the tick it did.
    pub outcome: Option<Outcome>,
}

impl RecordTick {
    /// Whether there is nothing to tell.
    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
            && self.coordinator.is_empty()
            && self.faults.is_empty()
            && self.links.is_empty()
            && self.frame.is_none()
            && self.outcome.is_none()
    }
}

/// The recorder's samples of one tick (a tick holds one or more at a recording rate finer than
/// the tick's, or none).
#[derive(Debug, Clone)]
pub struct TickFrame {
    /// Every UAV's samples, `(uav index, samples)` in relay order.
    pub samples: Vec<(usize, Vec<RecordSample>)>,
    /// Where the payload is at the tick's end.
    pub payload: PayloadSnapshot,
    /// Every radio link's health at the tick's end (UAV order); empty unless a Rerun
    /// recording is on.
    pub links: Vec<LinkHealth>,
}

/// The mission's summary, for the end of the recording: its safety contacts become markers and
/// events, its table the last event. Sent after the schedule summarised, before
/// [`FinishRecording`].
#[derive(Debug, Clone)]
pub struct RecordSummary(pub Box<MissionSummary>);

/// Stop recording: flush and hand back the in-memory event log. Reply:
/// [`RecorderLog`](crate::recorder::RecorderLog).
#[derive(Debug, Clone, Copy)]
pub struct FinishRecording;
