//! The recorder actor: a sink for frames and events. It never replies inside the tick loop
//! (the driver only `tell`s it), so a slow sink cannot stall the barrier's message order.
//!
//! It keeps an in-memory event log (every UAV and coordinator event and the outcome, with tick
//! and simulated time: cheap, always on; link events while recording) and, when frames are enabled, a compact trace of every recorded
//! frame. When a recording flag is given it also owns a Rerun [`Recorder`] and feeds it every
//! frame, event and the outcome (converted by [`crate::recording`]); without one it owns no
//! recorder and does no Rerun work.

use kameo::prelude::*;
use skyrelay::DVec3;
use skyrelay::mission::{CoordinatorEvent, LinkEvent, MissionSummary, Outcome, UavEvent};

use crate::protocol::{
    FinishRecording, RecordEvents, RecordFaultEvents, RecordFrame, RecordLinkEvents, RecordOutcome,
};
use crate::recorder::Recorder;
use crate::recording::{self, FrameContext};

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

/// One coordinator event, as logged.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedCoordinatorEvent {
    /// Tick at whose end the coordinator decided or heard it.
    pub k: u64,
    /// What it decided or heard.
    pub event: CoordinatorEvent,
}

/// One recorded frame, compact.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSample {
    /// Tick.
    pub k: u64,
    /// Simulated time of the sample [s].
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
    /// Coordinator events in the order they happened.
    pub coordinator_events: Vec<LoggedCoordinatorEvent>,
    /// Link events with the tick their message was sent at (only while a recording is on: the
    /// driver hands them over while recording), in the order they arrived.
    pub link_events: Vec<(u64, LinkEvent)>,
    /// Faults starting and ending, with their tick, in order.
    pub fault_events: Vec<(u64, skyrelay::fault::FaultEvent)>,
    /// Recorded frames (empty unless frames were enabled).
    pub frames: Vec<FrameSample>,
    /// How the mission ended, if it did before the recorder was finished.
    pub outcome: Option<Outcome>,
    /// The first error of the Rerun recording, if any (the run goes on; the caller reports it
    /// as a warning: a recording never costs the summary or the exit code).
    pub recording_error: Option<String>,
    /// The live viewer went away; its view lacks the data after about this time [s].
    pub viewer_lost_after_s: Option<f64>,
}

/// The mission's summary, for the end of the recording: its safety contacts become markers and
/// events, its table the last event. Sent after the coordinator summarised, before
/// [`FinishRecording`].
#[derive(Debug, Clone)]
pub struct RecordSummary(pub Box<MissionSummary>);

/// The Rerun side of the sink.
#[derive(Debug)]
pub struct RerunSink {
    /// The started recorder (scene and plans already logged).
    pub recorder: Recorder,
    /// What the frame conversion needs.
    pub context: FrameContext,
    /// UAV names, in relay order (event sources).
    pub uav_names: Vec<String>,
}

/// The recorder sink.
#[derive(Debug, Default)]
pub struct RecorderActor {
    log: RecorderLog,
    rerun: Option<RerunSink>,
    /// Tick of the last frame or event (the outcome's step).
    last_k: u64,
}

impl RecorderActor {
    /// An empty in-memory sink.
    pub fn new() -> Self {
        Self::default()
    }

    /// An in-memory sink that also writes to Rerun.
    pub fn with_rerun(rerun: RerunSink) -> Self {
        Self {
            rerun: Some(rerun),
            ..Self::default()
        }
    }

    fn keep_error(&mut self, result: Result<(), crate::recorder::RecorderError>) {
        if let Err(e) = result
            && self.log.recording_error.is_none()
        {
            tracing::warn!(error = %e, "rerun recording: the run goes on without it");
            self.log.recording_error = Some(e.to_string());
        }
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
        self.last_k = msg.k;
        // Every UAV samples at the same instants (one clock), so sample j of each report
        // makes frame j of this tick.
        let per_tick = msg
            .reports
            .iter()
            .map(|r| r.record_samples.len())
            .min()
            .unwrap_or(0);
        for j in 0..per_tick {
            let samples: Vec<_> = msg
                .reports
                .iter()
                .map(|r| (r.uav, &r.record_samples[j]))
                .collect();
            if let Some(rr) = self.rerun.as_mut() {
                let frame = recording::frame_record(
                    &rr.context,
                    msg.k,
                    &samples,
                    &msg.payload,
                    msg.links.clone(),
                );
                let result = rr.recorder.record_frame(&frame);
                self.keep_error(result);
            }
            self.log.frames.push(FrameSample {
                k: msg.k,
                time_s: samples.first().map_or(msg.time_s, |(_, s)| s.time_s),
                positions_ned: samples.iter().map(|(_, s)| s.state.position_ned).collect(),
                payload_estimates_kg: samples.iter().map(|(_, s)| s.payload_estimate_kg).collect(),
                payload_ned: msg.payload.position_ned,
            });
        }
    }
}

impl Message<RecordEvents> for RecorderActor {
    type Reply = ();

    async fn handle(
        &mut self,
        msg: RecordEvents,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        self.last_k = msg.k;
        if let Some(rr) = self.rerun.as_mut() {
            let mut result = Ok(());
            for (uav, event) in &msg.events {
                if let Some(record) = recording::event_record(msg.k, *uav, &rr.uav_names, event) {
                    result = result.and(rr.recorder.record_event(&record));
                }
            }
            for event in &msg.coordinator {
                let record =
                    recording::coordinator_event_record(msg.k, msg.time_s, &rr.uav_names, event);
                result = result.and(rr.recorder.record_event(&record));
            }
            self.keep_error(result);
        }
        self.log.coordinator_events.extend(
            msg.coordinator
                .into_iter()
                .map(|event| LoggedCoordinatorEvent { k: msg.k, event }),
        );
        self.log
            .events
            .extend(msg.events.into_iter().map(|(uav, event)| LoggedEvent {
                k: msg.k,
                uav,
                event,
            }));
    }
}

impl Message<RecordLinkEvents> for RecorderActor {
    type Reply = ();

    async fn handle(
        &mut self,
        msg: RecordLinkEvents,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        if let Some(rr) = self.rerun.as_mut() {
            let mut result = Ok(());
            for (k, event) in &msg.0 {
                let record =
                    recording::link_event_record(*k, rr.context.tick_s, &rr.uav_names, event);
                result = result.and(rr.recorder.record_event(&record));
            }
            self.keep_error(result);
        }
        self.log.link_events.extend(msg.0);
    }
}

impl Message<RecordFaultEvents> for RecorderActor {
    type Reply = ();

    async fn handle(
        &mut self,
        msg: RecordFaultEvents,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        if let Some(rr) = self.rerun.as_mut() {
            let mut result = Ok(());
            for (k, event) in &msg.0 {
                result = result.and(
                    rr.recorder
                        .record_event(&recording::fault_event_record(*k, event)),
                );
            }
            self.keep_error(result);
        }
        self.log.fault_events.extend(msg.0);
    }
}

impl Message<RecordOutcome> for RecorderActor {
    type Reply = ();

    async fn handle(
        &mut self,
        msg: RecordOutcome,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        if let Some(rr) = self.rerun.as_mut() {
            let result = rr
                .recorder
                .record_event(&recording::outcome_record(self.last_k, &msg.0));
            self.keep_error(result);
        }
        self.log.outcome = Some(msg.0);
    }
}

impl Message<RecordSummary> for RecorderActor {
    type Reply = ();

    async fn handle(
        &mut self,
        msg: RecordSummary,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        let Some(rr) = self.rerun.as_mut() else {
            return;
        };
        let contacts = recording::contact_records(&msg.0, &rr.uav_names, rr.context.tick_s);
        let mut result = Ok(());
        for c in &contacts {
            let event = recording::contact_event_record(&rr.uav_names, c);
            result = result.and(rr.recorder.record_contact(c, &event));
        }
        result = result.and(
            rr.recorder
                .record_event(&recording::summary_event_record(self.last_k, &msg.0)),
        );
        self.keep_error(result);
    }
}

impl Message<FinishRecording> for RecorderActor {
    type Reply = RecorderLog;

    async fn handle(
        &mut self,
        _msg: FinishRecording,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        // Finish before replying, so the `.rrd` is complete when the run returns.
        if let Some(rr) = self.rerun.take() {
            match rr.recorder.finish() {
                Ok(report) => self.log.viewer_lost_after_s = report.viewer_lost_after_s,
                Err(e) => self.keep_error(Err(e)),
            }
        }
        std::mem::take(&mut self.log)
    }
}
