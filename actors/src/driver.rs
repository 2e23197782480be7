//! The lockstep driver: a plain async fn (not an actor: nobody asks it) that dispatches the
//! core's one schedule ([`skyrelay::mission::Lockstep`], which owns the clock, the radio and
//! the referee) to the actors:
//!
//! ```text
//! while let Some(inputs) = schedule.begin_tick():
//!     enqueue Tick(inputs[i]) to every UAV, then await all            ← barrier
//!     work = schedule.uavs_done(reports)
//!     ask the planner: Replan, for each request (rare)
//!     enqueue EstimatorStep for each estimator work, EndOfTick to the coordinator; await all
//!     end = schedule.agents_done(reports, answers)                    (referee, radio)
//!     log the link events; tell the recorder: events, link events, frame (every record tick)
//!     pace against the wall clock (--realtime only)
//! ```
//!
//! The order is the schedule's, not the driver's: every reply comes back to the driver and is
//! handed to the schedule in relay order, so the run is the same as the plain loop's and the
//! same on a current-thread and on a multi-thread runtime.

use anyhow::Context as _;
use kameo::actor::{ActorRef, Spawn};
use kameo::mailbox;
use skyrelay::fault::Agent;
use skyrelay::mission::{
    AgentAnswers, CoordinatorOutput, FreshAgents, LinkEvent, Lockstep, MissionParts,
    MissionPlanner, MissionSetup, MissionSummary, PlanningReport, UavTickReport,
};

use crate::clock::{Pacer, Pacing};
use crate::coordinator::CoordinatorActor;
use crate::estimator::EstimatorActor;
use crate::logging::{SimClock, story_enabled, story_event};
use crate::planner::PlannerActor;
use crate::protocol::{
    EndOfTick, EstimatorStep, FinishPlan, FinishRecording, PlanLeg, RecordEvents,
    RecordFaultEvents, RecordFrame, RecordLinkEvents, RecordOutcome, Replan, Tick,
};
use crate::recorder::{LinkSample, RecordSink, Recorder, RecorderOptions};
use crate::recorder_actor::{RecordSummary, RecorderActor, RecorderLog, RerunSink};
use crate::recording;
use crate::supervisor::{Crash, RestartSlot, Supervisor, spawn_supervised};
use crate::uav::UavActor;

/// How to run a mission through the actors.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// As fast as possible (default) or paced against the wall clock.
    pub pacing: Pacing,
    /// Send every recorded frame to the recorder actor (off: only events go there).
    pub record_frames: bool,
    /// Simulated time, written at the start of every tick (log timestamps, see `logging`).
    pub sim_clock: Option<SimClock>,
    /// Where the Rerun recording goes ([`RecordSink::None`]: no recording, no cost).
    pub sink: RecordSink,
    /// Also draw every planner's search tree in the recording.
    pub record_tree: bool,
    /// The tab the recording opens on.
    pub open_on: crate::recorder::OpenOn,
    /// Keep a digest of every tick ([`ActorRun::tick_digests`]).
    pub tick_digests: bool,
}

/// What a mission run through the actors produced.
#[derive(Debug, Clone)]
pub struct ActorRun {
    /// The summary (planning ms filled by the planner actor; `wall_time_s` by the caller).
    pub summary: MissionSummary,
    /// Ticks run.
    pub ticks: u64,
    /// The recorder's event log (and frames, if enabled).
    pub log: RecorderLog,
    /// One digest per tick, if [`RunOptions::tick_digests`] was set (for the equivalence
    /// with the plain loop, [`skyrelay::mission::Lockstep::digests`]).
    pub tick_digests: Option<Vec<u64>>,
}

/// The actors of one mission, as the driver sees them.
#[derive(Debug)]
pub struct MissionActors {
    /// One per UAV, in relay order.
    pub uavs: Vec<ActorRef<UavActor>>,
    /// One per UAV, in relay order.
    pub estimators: Vec<ActorRef<EstimatorActor>>,
    /// The ground station.
    pub coordinator: ActorRef<CoordinatorActor>,
    /// The sink.
    pub recorder: ActorRef<RecorderActor>,
    /// Plans the legs before the run and serves replan requests during it.
    pub planner: ActorRef<PlannerActor>,
    /// Supervises the estimators and the coordinator (the agents a crash fault can hit).
    pub supervisor: ActorRef<Supervisor>,
    /// Where each estimator's next incarnation waits, by UAV.
    pub estimator_slots: Vec<RestartSlot<EstimatorActor>>,
    /// Where the coordinator's next incarnation waits.
    pub coordinator_slot: RestartSlot<CoordinatorActor>,
    /// The agents as built, which a crashed one restarts from.
    pub fresh: FreshAgents,
    /// The UAVs' names.
    names: Vec<String>,
}

impl MissionActors {
    /// Spawns one actor per agent of `parts` (unbounded mailboxes: a tell never waits);
    /// returns them and the schedule, which stays with the driver.
    pub async fn spawn(parts: MissionParts, names: &[String]) -> (MissionActors, Lockstep) {
        let planner = spawn_planner(parts.planner.clone(), names);
        Self::spawn_with(parts, names, RecorderActor::new(), planner).await
    }

    /// As [`MissionActors::spawn`], with the given recorder sink and the planner actor that
    /// planned the legs.
    pub async fn spawn_with(
        parts: MissionParts,
        names: &[String],
        recorder: RecorderActor,
        planner: ActorRef<PlannerActor>,
    ) -> (MissionActors, Lockstep) {
        let MissionParts {
            uavs,
            estimators,
            coordinator,
            schedule,
            fresh,
            ..
        } = parts;
        let name = |i: usize| names.get(i).map_or("?", String::as_str);
        let supervisor = Supervisor::spawn(());
        let estimator_slots: Vec<_> = estimators
            .into_iter()
            .enumerate()
            .map(|(i, e)| RestartSlot::new(EstimatorActor::new(e, name(i))))
            .collect();
        let mut estimator_refs = Vec::with_capacity(estimator_slots.len());
        for slot in &estimator_slots {
            estimator_refs.push(spawn_supervised(&supervisor, slot.clone()).await);
        }
        let coordinator_slot = RestartSlot::new(CoordinatorActor::new(coordinator, names.to_vec()));
        let coordinator_ref = spawn_supervised(&supervisor, coordinator_slot.clone()).await;
        let actors = MissionActors {
            uavs: uavs
                .into_iter()
                .map(|u| {
                    UavActor::spawn_with_mailbox(
                        UavActor::new(u, names.to_vec()),
                        mailbox::unbounded(),
                    )
                })
                .collect(),
            estimators: estimator_refs,
            coordinator: coordinator_ref,
            recorder: RecorderActor::spawn_with_mailbox(recorder, mailbox::unbounded()),
            planner,
            supervisor,
            estimator_slots,
            coordinator_slot,
            fresh,
            names: names.to_vec(),
        };
        (actors, schedule)
    }

    /// The crashes of this tick, before the agents step: a restarted agent's actor panics
    /// and its supervisor brings it back from its slot, which holds what the core says it
    /// restarts as; one that is not restarted is stopped.
    pub async fn crash(&self, crashes: &[skyrelay::mission::Crash]) -> anyhow::Result<()> {
        for c in crashes {
            let message = Crash { fault: c.fault };
            match (c.agent, c.restart) {
                (Agent::Estimator(i), true) => {
                    let last = c
                        .last_estimate
                        .context("an estimator crash has its estimate")?;
                    let name = self.names.get(i).map_or("?", String::as_str);
                    self.estimator_slots[i]
                        .fill(EstimatorActor::new(self.fresh.estimator(i, last), name));
                    // The panic is the fault: the ask fails, the supervisor restarts it.
                    let _ = self.estimators[i].ask(message).await;
                    self.estimators[i].wait_for_startup().await;
                }
                (Agent::Coordinator, true) => {
                    self.coordinator_slot.fill(CoordinatorActor::new(
                        self.fresh.coordinator(),
                        self.names.clone(),
                    ));
                    let _ = self.coordinator.ask(message).await;
                    self.coordinator.wait_for_startup().await;
                }
                // Gone for good: a graceful stop is not restarted.
                (Agent::Estimator(i), false) => {
                    let _ = self.estimators[i].stop_gracefully().await;
                    self.estimators[i].wait_for_shutdown().await;
                }
                (Agent::Coordinator, false) => {
                    let _ = self.coordinator.stop_gracefully().await;
                    self.coordinator.wait_for_shutdown().await;
                }
            }
        }
        Ok(())
    }

    /// Stops every actor after it has handled what is queued, and waits for it.
    pub async fn shutdown(self) {
        macro_rules! stop {
            ($a:expr) => {{
                // An actor that already stopped is what we want; nothing to report.
                let _ = $a.stop_gracefully().await;
                $a.wait_for_shutdown().await;
            }};
        }
        for a in &self.uavs {
            stop!(a);
        }
        for a in &self.estimators {
            stop!(a);
        }
        stop!(self.coordinator);
        stop!(self.recorder);
        stop!(self.planner);
        stop!(self.supervisor);
    }
}

fn spawn_planner(planner: MissionPlanner, names: &[String]) -> ActorRef<PlannerActor> {
    PlannerActor::spawn_with_mailbox(
        PlannerActor::new(planner, names.to_vec()),
        mailbox::unbounded(),
    )
}

/// Plans every leg through a planner actor (canonical leg order), then times the legs.
/// Returns the plan and the planning report with wall-clock milliseconds filled in.
pub async fn plan_mission(
    setup: &MissionSetup,
) -> anyhow::Result<(skyrelay::mission::MissionPlan, PlanningReport)> {
    let names: Vec<String> = setup.uavs.iter().map(|u| u.name.clone()).collect();
    let actor = spawn_planner(MissionPlanner::new(setup)?, &names);
    let result = plan_with(&actor, setup).await;
    let _ = actor.stop_gracefully().await;
    actor.wait_for_shutdown().await;
    result
}

/// Plans every leg of `setup` through `actor` (canonical leg order), then times the legs.
async fn plan_with(
    actor: &ActorRef<PlannerActor>,
    setup: &MissionSetup,
) -> anyhow::Result<(skyrelay::mission::MissionPlan, PlanningReport)> {
    let legs = MissionPlanner::legs_of(setup.uavs.len());
    async {
        let mut plans = Vec::with_capacity(legs.len());
        let mut leg_ms = Vec::with_capacity(legs.len());
        for id in legs {
            let timed = actor.ask(PlanLeg(id)).await.map_err(flatten)?;
            plans.push(timed.plan);
            leg_ms.push(timed.wall_ms);
        }
        let plan = *actor.ask(FinishPlan(plans)).await.map_err(flatten)?;
        let report = PlanningReport::new(&plan, &leg_ms);
        anyhow::Ok((plan, report))
    }
    .await
}

/// Plans, assembles and runs the mission of `setup` through the actors, on the current tokio
/// runtime. `summary.wall_time_s` is left `None` (the caller times the run).
pub async fn run_mission(setup: &MissionSetup, options: &RunOptions) -> anyhow::Result<ActorRun> {
    let names: Vec<String> = setup.uavs.iter().map(|u| u.name.clone()).collect();
    let planner = spawn_planner(MissionPlanner::new(setup)?, &names);
    let (plan, planning) = match plan_with(&planner, setup).await {
        Ok(p) => p,
        Err(e) => {
            let _ = planner.stop_gracefully().await;
            planner.wait_for_shutdown().await;
            return Err(e);
        }
    };
    // Open the recording before the first tick: a missing viewer is an error at once, and the
    // plans are logged while the plan is still at hand.
    let recorder_actor = if options.sink.is_enabled() {
        let scene = recording::scene_record(setup);
        let mut recorder = Recorder::start(
            &options.sink,
            &scene,
            RecorderOptions {
                record_tree: options.record_tree,
                open_on: options.open_on,
                ..RecorderOptions::default()
            },
        )?;
        for p in recording::plan_records(setup, &plan) {
            recorder.record_plan(&p)?;
        }
        for e in recording::start_event_records(setup, &plan) {
            recorder.record_event(&e)?;
        }
        RecorderActor::with_rerun(RerunSink {
            recorder,
            context: recording::FrameContext::new(setup),
            uav_names: names.clone(),
        })
    } else {
        RecorderActor::new()
    };
    let mut parts = MissionParts::new(setup, plan)?;
    if options.record_frames || options.sink.is_enabled() {
        for u in &mut parts.uavs {
            u.set_recording(true);
        }
    }
    if options.tick_digests {
        parts.schedule.keep_digests();
    }
    let (actors, mut schedule) =
        MissionActors::spawn_with(parts, &names, recorder_actor, planner).await;
    let result = async {
        let ticks = drive(&actors, &mut schedule, &names, options).await?;
        let summary = schedule.summary(&planning);
        if options.sink.is_enabled() {
            actors
                .recorder
                .ask(RecordSummary(Box::new(summary.clone())))
                .await
                .context("recorder actor")?;
        }
        // A recording error is reported by the caller (`log.recording_error`): it never costs
        // the summary or the exit code.
        let log = actors
            .recorder
            .ask(FinishRecording)
            .await
            .context("recorder actor")?;
        anyhow::Ok(ActorRun {
            summary,
            ticks,
            log,
            tick_digests: schedule.digests().map(<[u64]>::to_vec),
        })
    }
    .await;
    actors.shutdown().await;
    result
}

/// Dispatches `schedule` to the actors until the mission ends or the time limit; returns the
/// number of ticks run. See the [module docs](self) for the order of operations.
pub async fn drive(
    actors: &MissionActors,
    schedule: &mut Lockstep,
    names: &[String],
    options: &RunOptions,
) -> anyhow::Result<u64> {
    let n = actors.uavs.len();
    anyhow::ensure!(actors.estimators.len() == n, "one estimator per UAV");
    let clock = schedule.clock();
    let mut pacer = Pacer::new(options.pacing);
    let rerun = options.sink.is_enabled();
    let send_frames = options.record_frames || rerun;
    let radio_span = tracing::info_span!("radio");
    let mut pending_uav = Vec::with_capacity(n);
    let mut pending_est = Vec::with_capacity(n);
    let mut reports: Vec<UavTickReport> = Vec::with_capacity(n);
    while let Some(inputs) = schedule.begin_tick() {
        let k = inputs.first().map_or(0, |i| i.k);
        if let Some(t) = &options.sim_clock {
            t.set_seconds(clock.time_s(k));
        }

        // Barrier: post every UAV's tick first, then wait for all of them.
        for (uav, input) in actors.uavs.iter().zip(inputs) {
            pending_uav.push(uav.ask(Tick(input)).enqueue().await.context("uav actor")?);
        }
        reports.clear();
        for p in pending_uav.drain(..) {
            reports.push(*p.await.context("uav actor")?);
        }
        let work = schedule.uavs_done(&reports);
        actors.crash(&work.crashes).await?;
        if tracing::enabled!(tracing::Level::DEBUG) {
            let to_ground = work.estimators.iter().flat_map(|w| &w.inbox);
            for m in to_ground.chain(&work.coordinator_inbox) {
                tracing::debug!(parent: &radio_span, k, from = ?m.from, to = ?m.to, sent_tick = m.sent_tick, body = ?m.body, "delivered");
            }
        }

        // Replans (rare), then the estimators and the coordinator, which are independent of
        // each other: post all, then wait.
        let mut replans = Vec::with_capacity(work.replans.len());
        for request in work.replans {
            let reply = actors
                .planner
                .ask(Replan(Box::new(request)))
                .await
                .context("planner actor")?;
            replans.push(*reply);
        }
        for w in work.estimators {
            let step = EstimatorStep {
                inbox: w.inbox,
                sample: w.sample,
            };
            pending_est.push(
                actors.estimators[w.uav]
                    .ask(step)
                    .enqueue()
                    .await
                    .context("estimator actor")?,
            );
        }
        let coordinator = if work.coordinator_alive {
            Some(
                actors
                    .coordinator
                    .ask(EndOfTick {
                        k,
                        time_s: clock.time_s(k + 1),
                        delivered: work.coordinator_inbox,
                    })
                    .enqueue()
                    .await
                    .context("coordinator actor")?,
            )
        } else {
            None
        };
        let mut estimates = Vec::with_capacity(pending_est.len());
        for p in pending_est.drain(..) {
            estimates.push(*p.await.context("estimator actor")?);
        }
        let output = match coordinator {
            Some(pending) => *pending.await.context("coordinator actor")?,
            None => CoordinatorOutput::default(),
        };
        // Kept in the output too: the schedule's tick digest reads them.
        let coordinator_events = output.events.clone();
        if tracing::enabled!(tracing::Level::DEBUG) {
            let sent = reports
                .iter()
                .flat_map(|r| &r.outgoing)
                .chain(&output.outgoing);
            for m in sent {
                tracing::debug!(parent: &radio_span, k, from = ?m.from, to = ?m.to, body = ?m.body, "sent");
            }
        }
        let events: Vec<_> = reports
            .iter()
            .flat_map(|r| r.events.iter().map(move |e| (r.uav, *e)))
            .collect();
        let end = schedule.agents_done(
            &mut reports,
            AgentAnswers {
                replans,
                estimates,
                coordinator: output,
            },
        );

        let mut recorded_link_events = Vec::new();
        for event in end.link_events {
            log_link_event(&radio_span, names, k, &event);
            if rerun && recording::link_event_is_recorded(&event) {
                recorded_link_events.push((k, event));
            }
        }
        if !events.is_empty() || !coordinator_events.is_empty() {
            actors
                .recorder
                .tell(RecordEvents {
                    k,
                    events,
                    coordinator: coordinator_events,
                    time_s: clock.time_s(k + 1),
                })
                .await
                .context("recorder actor")?;
        }
        for event in &end.fault_events {
            let (source, level, text) = recording::describe_fault_event(event);
            story_event!(level, parent: &radio_span, k, fault = %source, "{text}");
        }
        if !end.fault_events.is_empty() {
            let faults = end.fault_events.iter().map(|e| (k, e.clone())).collect();
            actors
                .recorder
                .tell(RecordFaultEvents(faults))
                .await
                .context("recorder actor")?;
        }
        if !recorded_link_events.is_empty() {
            actors
                .recorder
                .tell(RecordLinkEvents(recorded_link_events))
                .await
                .context("recorder actor")?;
        }
        if send_frames && reports.iter().any(|r| !r.record_samples.is_empty()) {
            let time_s = reports.first().map_or(clock.time_s(k + 1), |r| r.time_s);
            let links = if rerun {
                schedule
                    .link_health()
                    .iter()
                    .map(|l| LinkSample {
                        latency_s: l.last_latency_s,
                        dropped_total: l.dropped_total,
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let frame = RecordFrame {
                k,
                time_s,
                reports: std::mem::replace(&mut reports, Vec::with_capacity(n)),
                payload: end.payload,
                links,
            };
            actors
                .recorder
                .tell(frame)
                .await
                .context("recorder actor")?;
        }
        pacer.pace(clock.time_s(k + 1));
        if let Some(outcome) = end.finished {
            // Info when completed, error when failed: the recording's level.
            let level = recording::outcome_record(k, &outcome).level;
            story_event!(level, t_s = format_args!("{:.2}", outcome.time_s), outcome = ?outcome.kind, "{}", outcome.reason);
            actors
                .recorder
                .tell(RecordOutcome(outcome))
                .await
                .context("recorder actor")?;
        }
    }
    Ok(schedule.ticks_run())
}

/// The radio's story: what happened to a message that did not simply arrive on time, and the
/// outages, in the recording's words and levels.
fn log_link_event(span: &tracing::Span, names: &[String], k: u64, event: &LinkEvent) {
    if story_enabled!(recording::link_event_level(event)) {
        let (source, level, text) = recording::describe_link_event(names, event);
        story_event!(level, parent: span, k, link = %source, "{text}");
    }
}

/// Keeps a planner's own error (a [`skyrelay::mission::MissionError`]) as the error, so the
/// caller can tell bad input from a broken actor.
fn flatten<M, E>(e: kameo::error::SendError<M, E>) -> anyhow::Error
where
    E: std::error::Error + Send + Sync + 'static,
{
    match e {
        kameo::error::SendError::HandlerError(e) => anyhow::Error::new(e),
        other => anyhow::anyhow!("planner actor: {other}"),
    }
}
