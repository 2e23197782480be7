//! The recorder's one entry: [`MissionRecorder`], which the driver starts once before the
//! first tick, shows every tick as the plain loop shows its observer
//! ([`skyrelay::mission::TickView`]), and finishes with the summary. It tells the environment's
//! story in the tracing log (the agents log their own: the UAVs, the coordinator) and hands
//! each tick to the recorder actor in one message, which keeps the event log and, when a
//! recording is on, feeds the Rerun [`Recorder`](super::Recorder).

use anyhow::Context as _;
use kameo::actor::{ActorRef, Spawn as _};
use kameo::mailbox;
use skyrelay::mission::{
    Lockstep, MissionPlan, MissionSetup, MissionSummary, TickView, UavTickReport,
};

use super::actor::{RecorderActor, RecorderLog, RerunSink};
use super::from_mission::{
    FrameContext, outcome_record, plan_records, scene_record, start_event_records,
};
use super::options::RecorderOptions;
use super::sink::RecordSink;
use super::writer::Recorder;
use crate::logging::{story_enabled, story_event};
use crate::protocol::{FinishRecording, RecordSummary, RecordTick, TickFrame};
use crate::story::{
    describe_fault_event, describe_link_event, link_event_is_recorded, link_event_level,
};

/// What to record of a run.
#[derive(Debug, Clone, Default)]
pub struct RecordingSpec {
    /// Where the Rerun recording goes ([`RecordSink::None`]: none, and no Rerun work).
    pub sink: RecordSink,
    /// Keep a compact trace of every recorded frame in the log ([`RecorderLog::frames`]),
    /// also without a Rerun recording.
    pub keep_frames: bool,
    /// How the Rerun recording is drawn and batched.
    pub options: RecorderOptions,
}

/// The run's recorder, as the driver sees it: one entry per run ([`MissionRecorder::start`]),
/// one per tick ([`MissionRecorder::observe`]), one at the end ([`MissionRecorder::finish`]).
#[derive(Debug)]
pub struct MissionRecorder {
    actor: ActorRef<RecorderActor>,
    names: Vec<String>,
    rerun: bool,
    /// Whether the UAVs' record samples go to the recorder (a Rerun recording or kept frames).
    samples: bool,
    /// The parent span of the radio's and the faults' story lines.
    radio_span: tracing::Span,
}

impl MissionRecorder {
    /// Opens the recording of `setup` flying `plan` and spawns the recorder actor. With a
    /// Rerun sink the sink is opened now (a missing viewer is an error before anything flies)
    /// and the scene, the plans and the start events are logged while the plan is at hand;
    /// without one the actor keeps the event log alone.
    pub fn start(
        setup: &MissionSetup,
        plan: &MissionPlan,
        spec: &RecordingSpec,
    ) -> anyhow::Result<MissionRecorder> {
        let names: Vec<String> = setup.uavs.iter().map(|u| u.name.clone()).collect();
        let rerun = spec.sink.is_enabled();
        let actor = if rerun {
            let mut recorder =
                Recorder::start(&spec.sink, &scene_record(setup), spec.options.clone())?;
            for p in plan_records(setup, plan) {
                recorder.record_plan(&p)?;
            }
            for e in start_event_records(setup, plan) {
                recorder.record_event(&e)?;
            }
            RecorderActor::with_rerun(RerunSink {
                recorder,
                context: FrameContext::new(setup),
                uav_names: names.clone(),
            })
        } else {
            RecorderActor::new()
        };
        Ok(MissionRecorder {
            actor: RecorderActor::spawn_with_mailbox(actor, mailbox::unbounded()),
            names,
            rerun,
            samples: rerun || spec.keep_frames,
            radio_span: tracing::info_span!("radio"),
        })
    }

    /// Whether the UAVs should collect record samples (`PhysicalWorld::set_recording`).
    pub fn wants_samples(&self) -> bool {
        self.samples
    }

    /// Observes one tick after its radio traffic, as the plain loop's observer does: logs the
    /// environment's story (link events, faults, the outcome) and tells the recorder actor
    /// the tick (events, faults, link events, the frames, the outcome) in one message, in
    /// that order. `schedule` gives the tick's clock and the radio links' health.
    pub async fn observe(&self, schedule: &Lockstep, tick: &TickView<'_>) -> anyhow::Result<()> {
        let k = tick.k;
        let end = tick.end;
        let time_s = schedule.clock().time_s(k + 1);
        let span = &self.radio_span;
        let mut links = Vec::new();
        for event in &end.link_events {
            if story_enabled!(link_event_level(event)) {
                let (source, level, text) = describe_link_event(&self.names, event);
                story_event!(level, parent: span, k, link = %source, "{text}");
            }
            if self.rerun && link_event_is_recorded(event) {
                links.push(event.clone());
            }
        }
        for event in &end.fault_events {
            let (source, level, text) = describe_fault_event(event);
            story_event!(level, parent: span, k, fault = %source, "{text}");
        }
        if let Some(outcome) = &end.finished {
            // Info when completed, error when failed: the recording's level.
            let level = outcome_record(k, outcome).level;
            story_event!(level, t_s = format_args!("{:.2}", outcome.time_s), outcome = ?outcome.kind, "{}", outcome.reason);
        }
        // A new kind of the environment's events (a world event of the physics, say) goes
        // here and into `RecordTick`, its record into `from_mission/tick.rs`.
        let record = RecordTick {
            k,
            time_s,
            events: UavTickReport::events_by_uav(tick.reports),
            coordinator: tick.coordinator.events.clone(),
            faults: end.fault_events.clone(),
            links,
            frame: self.frame(schedule, tick),
            outcome: end.finished.clone(),
        };
        if record.is_empty() {
            return Ok(());
        }
        self.actor.tell(record).await.context("recorder actor")
    }

    /// The tick's record samples, by UAV, with the payload and the links; `None` when no
    /// samples are wanted or none fell in this tick.
    fn frame(&self, schedule: &Lockstep, tick: &TickView<'_>) -> Option<TickFrame> {
        if !self.samples || tick.reports.iter().all(|r| r.record_samples.is_empty()) {
            return None;
        }
        Some(TickFrame {
            samples: tick
                .reports
                .iter()
                .map(|r| (r.uav, r.record_samples.clone()))
                .collect(),
            payload: tick.end.payload,
            links: if self.rerun {
                schedule.link_health().to_vec()
            } else {
                Vec::new()
            },
        })
    }

    /// Ends the recording: the summary's contacts and table (with a Rerun recording), the
    /// last flush, the event log. A recording error is in the log
    /// ([`RecorderLog::recording_error`]): it never costs the summary or the exit code.
    pub async fn finish(&self, summary: &MissionSummary) -> anyhow::Result<RecorderLog> {
        if self.rerun {
            self.actor
                .ask(RecordSummary(Box::new(summary.clone())))
                .await
                .context("recorder actor")?;
        }
        self.actor
            .ask(FinishRecording)
            .await
            .context("recorder actor")
    }

    /// Stops the recorder actor after what is queued (a recording not finished still sends
    /// its buffers: [`Recorder`]'s drop).
    pub async fn shutdown(&self) {
        // An actor that already stopped is what we want; nothing to report.
        let _ = self.actor.stop_gracefully().await;
        self.actor.wait_for_shutdown().await;
    }
}
