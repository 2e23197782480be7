//! The recorder actor: a sink for frames and events. It never replies inside the tick loop
//! (the driver only `tell`s it), so a slow sink cannot stall the barrier's message order.
//!
//! It keeps an in-memory event log (every UAV event and the outcome, with tick and simulated
//! time: cheap, always on) and, when frames are enabled, a compact trace of every recorded
//! frame. The Rerun encoding (`crate::recorder`, the rerun engineer's module) is fed from
//! here when a recording flag is given.

use kameo::prelude::*;
use skyrelay::DVec3;
use skyrelay::mission::{Outcome, UavEvent};

use crate::protocol::{FinishRecording, RecordEvents, RecordFrame, RecordOutcome};

/// One UAV event, as logged.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedEvent {
    /// Tick.
    pub k: u64,
    /// UAV index in relay order.
    pub uav: usize,
    /// What happened.
    pub event: UavEvent,
}

/// One recorded frame, compact.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSample {
    /// Tick.
    pub k: u64,
    /// Simulated time at the end of the tick [s].
    pub time_s: f64,
    /// Every UAV's true position, world NED [m].
    pub positions_ned: Vec<DVec3>,
    /// Every UAV's payload-mass estimate [kg].
    pub payload_estimates_kg: Vec<f64>,
    /// The payload's position, world NED [m].
    pub payload_ned: DVec3,
}

/// Everything the recorder kept.
#[derive(Debug, Clone, Default, PartialEq, Reply)]
pub struct RecorderLog {
    /// UAV events in the order they happened (tick, then relay order).
    pub events: Vec<LoggedEvent>,
    /// Recorded frames (empty unless frames were enabled).
    pub frames: Vec<FrameSample>,
    /// How the mission ended, if it did before the recorder was finished.
    pub outcome: Option<Outcome>,
}

/// The recorder sink.
#[derive(Debug, Default)]
pub struct RecorderActor {
    log: RecorderLog,
}

impl RecorderActor {
    /// An empty in-memory sink.
    pub fn new() -> Self {
        Self::default()
    }
}

impl Actor for RecorderActor {
    type Args = Self;
    type Error = kameo::error::Infallible;

    async fn on_start(args: Self::Args, _me: ActorRef<Self>) -> Result<Self, Self::Error> {
        Ok(args)
    }
}

impl Message<RecordFrame> for RecorderActor {
    type Reply = ();

    async fn handle(
        &mut self,
        msg: RecordFrame,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        self.log.frames.push(FrameSample {
            k: msg.k,
            time_s: msg.time_s,
            positions_ned: msg.reports.iter().map(|r| r.state.position_ned).collect(),
            payload_estimates_kg: msg.reports.iter().map(|r| r.payload_estimate_kg).collect(),
            payload_ned: msg.payload.position_ned,
        });
    }
}

impl Message<RecordEvents> for RecorderActor {
    type Reply = ();

    async fn handle(
        &mut self,
        msg: RecordEvents,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        self.log
            .events
            .extend(msg.events.into_iter().map(|(uav, event)| LoggedEvent {
                k: msg.k,
                uav,
                event,
            }));
    }
}

impl Message<RecordOutcome> for RecorderActor {
    type Reply = ();

    async fn handle(
        &mut self,
        msg: RecordOutcome,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        self.log.outcome = Some(msg.0);
    }
}

impl Message<FinishRecording> for RecorderActor {
    type Reply = RecorderLog;

    async fn handle(
        &mut self,
        _msg: FinishRecording,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        std::mem::take(&mut self.log)
    }
}
