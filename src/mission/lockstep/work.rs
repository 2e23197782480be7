//! What the schedule hands the agents in a tick and what it takes back: the work of the
//! agents other than the UAVs, their answers, and what the environment did at the tick's end.

use super::super::coordinator::CoordinatorOutput;
use super::super::estimator_unit::{EstimatorSample, OnboardEstimate};
use super::super::link::LinkEvent;
use super::super::planner::{ReplanReply, ReplanRequest};
use super::super::protocol::RadioMessage;
use super::super::referee::PayloadSnapshot;
use super::super::summary::Outcome;
use super::super::vehicle::CustodyEvent;
use crate::fault::{Agent, FaultEvent};

/// One estimator's work in a tick.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorWork {
    /// Whose estimator.
    pub uav: usize,
    /// Radio messages for it (inheritance), in delivery order.
    pub inbox: Vec<RadioMessage>,
    /// The sample due at the end of this tick, if any.
    pub sample: Option<EstimatorSample>,
    /// It hangs in this tick (a hang fault): it will not answer by the deadline, the end of
    /// the tick; its answer is `None` and the work is lost.
    pub hung: bool,
}

/// A software agent crashing in this tick, before its step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crash {
    /// The crash fault (index in `[[faults]]`).
    pub fault: usize,
    /// Who crashes.
    pub agent: Agent,
    /// Restarted at once (the dispatcher replaces it by its recovered self, then steps it as
    /// usual), or gone for good (the dispatcher stops it; it gets no more work).
    pub restart: bool,
    /// An estimator's last answer to its UAV, which a restarted one resumes from.
    pub last_estimate: Option<OnboardEstimate>,
    /// When the agent works again [s]: the crash time for an agent restarted at once, that
    /// plus the reboot time for a UAV's mission software, infinite if it is not restarted.
    /// A UAV's actor is restarted either way, with its mission software down until then: it
    /// hosts the autopilot and the plant, which keep flying.
    pub back_at_s: f64,
}

/// What the agents other than the UAVs do in tick `k`, once every UAV has reported. The three
/// kinds are independent of each other: a dispatcher may run them in any order or at once.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentWork {
    /// Tick index.
    pub k: u64,
    /// Agents that crash in this tick, before their steps below.
    pub crashes: Vec<Crash>,
    /// Whether the coordinator is there to step (it is not after a crash without restart;
    /// its answer is then `None`).
    pub coordinator_alive: bool,
    /// The coordinator hangs in this tick: it will not answer by the deadline (its answer is
    /// `None`, its inbox of this tick is lost).
    pub coordinator_hung: bool,
    /// Agents that hang from this tick on (a dispatcher whose agents can really block, the
    /// actor driver, makes them block now).
    pub hangs_started: Vec<Agent>,
    /// Agents whose hang ended before this tick: they answer again from this tick, and
    /// ignore the work they were given while hung.
    pub hangs_ended: Vec<Agent>,
    /// Replan requests, by UAV (answered now, flown from the next tick). Empty while the
    /// planner is gone: the schedule answers them itself.
    pub replans: Vec<ReplanRequest>,
    /// The planner hangs in this tick: it will not answer the replans by the deadline (their
    /// answers are `None`; each UAV holds on and asks again later).
    pub planner_hung: bool,
    /// The estimators that have something to do, by UAV.
    pub estimators: Vec<EstimatorWork>,
    /// Radio messages for the coordinator, in delivery order.
    pub coordinator_inbox: Vec<RadioMessage>,
}

/// The agents' answers to an [`AgentWork`], in its order.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentAnswers {
    /// One per [`AgentWork::replans`], same order; `None`: no answer by the deadline (a
    /// hung planner).
    pub replans: Vec<Option<ReplanReply>>,
    /// One answer per [`AgentWork::estimators`], same order; `None`: no answer by the
    /// deadline (a hung estimator): its UAV keeps the last estimate.
    pub estimates: Vec<Option<OnboardEstimate>>,
    /// The coordinator's decisions; `None`: no answer (hung, or gone after a crash).
    pub coordinator: Option<CoordinatorOutput>,
}

/// What the environment did at the end of a tick.
#[derive(Debug, Clone, PartialEq)]
pub struct TickEnd {
    /// Tick index.
    pub k: u64,
    /// What the radio reported while taking this tick's messages: outage boundaries first,
    /// then drops and delays in send order (UAVs by index, then the coordinator).
    pub link_events: Vec<LinkEvent>,
    /// Faults that started or ended in this tick (a boundary in `(k·tick, (k + 1)·tick]`,
    /// or at 0 for the first tick), in scenario order.
    pub fault_events: Vec<FaultEvent>,
    /// Where the payload is at the tick's end (the physical world's).
    pub payload: PayloadSnapshot,
    /// What became of the payload in this tick (grips, lift-offs, releases, puts, drops,
    /// landings), at their physics steps, in order.
    pub custody: Vec<CustodyEvent>,
    /// Set when the mission ended at this tick.
    pub finished: Option<Outcome>,
}

/// How one UAV's radio link is doing, for the recording.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkHealth {
    /// Latency of the last message delivered on this link, from leaving to delivery [s]
    /// (NaN until the first).
    pub last_latency_s: f64,
    /// Messages dropped on this link so far (lost or blacked out).
    pub dropped_total: u64,
}
