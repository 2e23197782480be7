//! The recorder actor: a sink for the ticks. It never replies inside the tick loop (the
//! driver only `tell`s it, through [`MissionRecorder`](super::MissionRecorder)), so a slow sink
//! cannot stall the barrier's message order.
//!
//! It keeps an in-memory event log (every UAV and coordinator event and the outcome, with tick
//! and simulated time: cheap, always on; link events while recording) and, when frames are
//! kept, a compact trace of every recorded frame. With a Rerun sink it also owns the
//! [`Recorder`] and feeds it every frame, event and the outcome (converted by
//! [`from_mission`](super::from_mission)); without one it does no Rerun work.

use kameo::prelude::*;
use skyrelay::DVec3;
use skyrelay::mission::{CoordinatorEvent, LinkEvent, Outcome, UavEvent};

use super::error::RecorderError;
use super::from_mission::{
    FrameContext, contact_event_record, contact_records, coordinator_event_record, event_record,
    fault_event_record, frame_record, link_event_record, outcome_record, summary_event_record,
};
use super::records::LinkSample;
use super::writer::Recorder;
use crate::protocol::{FinishRecording, RecordSummary, RecordTick, TickFrame};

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
    /// Link events with the tick their message was sent at (only while a recording is on),
    /// in the order they arrived.
    pub link_events: Vec<(u64, LinkEvent)>,
    /// Faults starting and ending, with their tick, in order.
    pub fault_events: Vec<(u64, skyrelay::fault::FaultEvent)>,
    /// Recorded frames (empty unless frames were kept).
    pub frames: Vec<FrameSample>,
    /// How the mission ended, if it did before the recorder was finished.
    pub outcome: Option<Outcome>,
    /// The first error of the Rerun recording, if any (the run goes on; the caller reports it
    /// as a warning: a recording never costs the summary or the exit code).
    pub recording_error: Option<String>,
    /// The live viewer went away; its view lacks the data after about this time [s].
    pub viewer_lost_after_s: Option<f64>,
}

/// The Rerun side of the sink.
#[derive(Debug)]
pub(super) struct RerunSink {
    /// The started recorder (scene and plans already logged).
    pub(super) recorder: Recorder,
    /// What the frame conversion needs.
    pub(super) context: FrameContext,
    /// UAV names, in relay order (event sources).
    pub(super) uav_names: Vec<String>,
}

/// The recorder sink.
#[derive(Debug, Default)]
pub struct RecorderActor {
    log: RecorderLog,
    rerun: Option<RerunSink>,
    /// Tick of the last frame or UAV or coordinator event (the outcome's and the summary's
    /// step).
    last_k: u64,
}

impl RecorderActor {
    /// An empty in-memory sink.
    pub(super) fn new() -> Self {
        Self::default()
    }

    /// An in-memory sink that also writes to Rerun.
    pub(super) fn with_rerun(rerun: RerunSink) -> Self {
        Self {
            rerun: Some(rerun),
            ..Self::default()
        }
    }

    fn keep_error(&mut self, result: Result<(), RecorderError>) {
        if let Err(e) = result
            && self.log.recording_error.is_none()
        {
            tracing::warn!(error = %e, "rerun recording: the run goes on without it");
            self.log.recording_error = Some(e.to_string());
        }
    }

    /// The UAVs' and the coordinator's events of tick `k`, decided at `time_s`.
    fn record_events(&mut self, msg: &mut RecordTick) {
        if let Some(rr) = self.rerun.as_mut() {
            let mut result = Ok(());
            for (uav, event) in &msg.events {
                if let Some(record) = event_record(msg.k, *uav, &rr.uav_names, event) {
                    result = result.and(rr.recorder.record_event(&record));
                }
            }
            for event in &msg.coordinator {
                let record = coordinator_event_record(msg.k, msg.time_s, &rr.uav_names, event);
                result = result.and(rr.recorder.record_event(&record));
            }
            self.keep_error(result);
        }
        let k = msg.k;
        self.log.coordinator_events.extend(
            msg.coordinator
                .drain(..)
                .map(|event| LoggedCoordinatorEvent { k, event }),
        );
        self.log
            .events
            .extend(
                msg.events
                    .drain(..)
                    .map(|(uav, event)| LoggedEvent { k, uav, event }),
            );
    }

    /// The environment's events of tick `k`: faults starting and ending, then the radio's.
    fn record_environment(&mut self, msg: &mut RecordTick) {
        let k = msg.k;
        if let Some(rr) = self.rerun.as_mut() {
            let mut result = Ok(());
            for event in &msg.faults {
                result = result.and(rr.recorder.record_event(&fault_event_record(k, event)));
            }
            for event in &msg.links {
                let record = link_event_record(k, rr.context.tick_s, &rr.uav_names, event);
                result = result.and(rr.recorder.record_event(&record));
            }
            self.keep_error(result);
        }
        self.log
            .fault_events
            .extend(msg.faults.drain(..).map(|e| (k, e)));
        self.log
            .link_events
            .extend(msg.links.drain(..).map(|e| (k, e)));
    }

    /// The tick's frames: sample `j` of every UAV makes frame `j` (one clock, so every UAV
    /// samples at the same instants).
    fn record_frames(&mut self, k: u64, time_s: f64, frame: &TickFrame) {
        let per_tick = frame
            .samples
            .iter()
            .map(|(_, s)| s.len())
            .min()
            .unwrap_or(0);
        for j in 0..per_tick {
            let samples: Vec<_> = frame.samples.iter().map(|(uav, s)| (*uav, &s[j])).collect();
            if let Some(rr) = self.rerun.as_mut() {
                let links = frame
                    .links
                    .iter()
                    .map(|l| LinkSample {
                        latency_s: l.last_latency_s,
                        dropped_total: l.dropped_total,
                    })
                    .collect();
                let record = frame_record(&rr.context, k, &samples, &frame.payload, links);
                let result = rr.recorder.record_frame(&record);
                self.keep_error(result);
            }
            self.log.frames.push(FrameSample {
                k,
                time_s: samples.first().map_or(time_s, |(_, s)| s.time_s),
                positions_ned: samples.iter().map(|(_, s)| s.state.position_ned).collect(),
                payload_estimates_kg: samples.iter().map(|(_, s)| s.payload_estimate_kg).collect(),
                payload_ned: frame.payload.position_ned,
            });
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

impl Message<RecordTick> for RecorderActor {
    type Reply = ();

    /// Events, the environment's events, the frames, the outcome: the order in which the
    /// recording has always received them.
    async fn handle(
        &mut self,
        mut msg: RecordTick,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        if !msg.events.is_empty() || !msg.coordinator.is_empty() || msg.frame.is_some() {
            self.last_k = msg.k;
        }
        self.record_events(&mut msg);
        self.record_environment(&mut msg);
        if let Some(frame) = &msg.frame {
            self.record_frames(msg.k, msg.time_s, frame);
        }
        if let Some(outcome) = msg.outcome {
            if let Some(rr) = self.rerun.as_mut() {
                let result = rr
                    .recorder
                    .record_event(&outcome_record(self.last_k, &outcome));
                self.keep_error(result);
            }
            self.log.outcome = Some(outcome);
        }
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
        let contacts = contact_records(&msg.0, &rr.uav_names, rr.context.tick_s);
        let mut result = Ok(());
        for c in &contacts {
            let event = contact_event_record(&rr.uav_names, c);
            result = result.and(rr.recorder.record_contact(c, &event));
        }
        result = result.and(
            rr.recorder
                .record_event(&summary_event_record(self.last_k, &msg.0)),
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
