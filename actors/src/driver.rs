//! The lockstep driver: a plain async fn (not an actor: nobody asks it) that owns the step
//! counter and moves the mission forward one tick at a time, exactly in the order of the
//! core's plain loop (`MissionParts::run_to_end`, MODULES.md "The tick"):
//!
//! ```text
//! delivered = link: Deliver { k: 0 }
//! for k in 0..max_ticks:
//!     split delivered by receiver (order kept)
//!     enqueue Tick to every UAV, then await all           ← barrier
//!     ask the planner: Replan, for each UAV that asked (answer goes into its next Tick)
//!     enqueue EstimatorStep where a sample or a message is due; enqueue EndOfTick; await all
//!     tell the recorder: UAV and coordinator events (if any), frame (every record tick, if
//!       frames are on), link events (collected by the link, fetched with its counters)
//!     delivered = link: Exchange { k, sent: uav 0..n outgoing + coordinator outgoing, deliver_tick: k + 1 }
//!     pace against the wall clock (--realtime only); stop if finished
//! ```
//!
//! Every reply is a value that comes back to the driver, and the driver sorts nothing that
//! could depend on scheduling: replies are awaited in relay order, messages go to the link in
//! a fixed order, and the link's queue is keyed by `(due_tick, seq)`. The run is therefore the
//! same on a current-thread and on a multi-thread runtime.

use anyhow::Context as _;
use kameo::actor::{ActorRef, Spawn};
use kameo::mailbox;
use skyrelay::mission::{
    MissionParts, MissionPlanner, MissionSetup, MissionSummary, PayloadContact, PlanningReport,
    ReplanReply, TickClock, TrafficSignal, UavTickInput, UavTickReport, split_inbox,
};

use crate::clock::{Pacer, Pacing};
use crate::coordinator::CoordinatorActor;
use crate::estimator::EstimatorActor;
use crate::link::{LinkActor, LinkStatsReply};
use crate::logging::SimClock;
use crate::planner::PlannerActor;
use crate::protocol::{
    Deliver, EndOfTick, EndOfTickReply, EstimatorStep, Exchange, FinishPlan, FinishRecording,
    LinkStatsRequest, PlanLeg, RecordEvents, RecordFrame, RecordLinkEvents, RecordOutcome, Replan,
    Summarize, Tick,
};
use crate::recorder::{LinkSample, RecordSink, Recorder, RecorderOptions};
use crate::recorder_actor::{RecordSummary, RecorderActor, RecorderLog, RerunSink};
use crate::recording;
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
    /// The radio.
    pub link: ActorRef<LinkActor>,
    /// The sink.
    pub recorder: ActorRef<RecorderActor>,
    /// Plans the legs before the run and serves replan requests during it.
    pub planner: ActorRef<PlannerActor>,
}

impl MissionActors {
    /// Spawns one actor per core object of `parts` (unbounded mailboxes: a tell never waits).
    pub fn spawn(parts: MissionParts, names: &[String]) -> MissionActors {
        let planner = spawn_planner(parts.planner.clone(), names);
        Self::spawn_with(parts, names, RecorderActor::new(), planner)
    }

    /// As [`MissionActors::spawn`], with the given recorder sink and the planner actor that
    /// planned the legs.
    pub fn spawn_with(
        parts: MissionParts,
        names: &[String],
        recorder: RecorderActor,
        planner: ActorRef<PlannerActor>,
    ) -> MissionActors {
        let MissionParts {
            uavs,
            estimators,
            coordinator,
            link,
            ..
        } = parts;
        let name = |i: usize| names.get(i).map_or("?", String::as_str);
        MissionActors {
            uavs: uavs
                .into_iter()
                .enumerate()
                .map(|(i, u)| {
                    UavActor::spawn_with_mailbox(UavActor::new(u, name(i)), mailbox::unbounded())
                })
                .collect(),
            estimators: estimators
                .into_iter()
                .enumerate()
                .map(|(i, e)| {
                    EstimatorActor::spawn_with_mailbox(
                        EstimatorActor::new(e, name(i)),
                        mailbox::unbounded(),
                    )
                })
                .collect(),
            coordinator: CoordinatorActor::spawn_with_mailbox(
                CoordinatorActor::new(coordinator, names.to_vec()),
                mailbox::unbounded(),
            ),
            link: LinkActor::spawn_with_mailbox(
                LinkActor::new(link)
                    .with_names(names.to_vec())
                    .collecting_events(recorder.is_recording()),
                mailbox::unbounded(),
            ),
            recorder: RecorderActor::spawn_with_mailbox(recorder, mailbox::unbounded()),
            planner,
        }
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
        stop!(self.link);
        stop!(self.recorder);
        stop!(self.planner);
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
    let clock = parts.clock;
    let estimates: Vec<f64> = parts
        .estimators
        .iter()
        .map(|e| e.payload_mass_kg())
        .collect();
    let contacts = parts.initial_contacts.clone();
    let actors = MissionActors::spawn_with(parts, &names, recorder_actor, planner);
    let result = async {
        let ticks = drive(&actors, clock, estimates, contacts, options).await?;
        let radio = link_stats(&actors).await?.stats;
        let summary = *actors
            .coordinator
            .ask(Summarize { planning, radio })
            .await
            .context("coordinator actor")?;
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
        })
    }
    .await;
    actors.shutdown().await;
    result
}

/// Runs ticks until the coordinator reports an outcome or the time limit; returns the number
/// of ticks run. See the [module docs](self) for the order of operations.
pub async fn drive(
    actors: &MissionActors,
    clock: TickClock,
    mut estimates: Vec<f64>,
    mut contacts: Vec<PayloadContact>,
    options: &RunOptions,
) -> anyhow::Result<u64> {
    let n = actors.uavs.len();
    anyhow::ensure!(
        actors.estimators.len() == n && estimates.len() == n && contacts.len() == n,
        "one estimator and contact per UAV"
    );
    let mut pacer = Pacer::new(options.pacing);
    let mut delivered = actors
        .link
        .ask(Deliver { k: 0 })
        .await
        .context("link actor")?;
    let mut pending_uav = Vec::with_capacity(n);
    let mut pending_est = Vec::with_capacity(n);
    let mut reports: Vec<UavTickReport> = Vec::with_capacity(n);
    let mut replans: Vec<Option<ReplanReply>> = vec![None; n];
    let rerun = options.sink.is_enabled();
    let send_frames = options.record_frames || rerun;
    // Latency of the last message delivered on each UAV's link [s] (NaN until the first).
    let mut latency_s = vec![f64::NAN; n];
    // The UAVs' traffic broadcasts of the last tick (they reach each other at the next).
    let mut traffic: Vec<TrafficSignal> = Vec::with_capacity(n);
    for k in 0..clock.max_ticks {
        if let Some(t) = &options.sim_clock {
            t.set_seconds(clock.time_s(k));
        }
        if rerun {
            // Sent at the end of `sent_tick`, delivered at the start of `k`.
            for m in &delivered {
                if let Some(i) = m.to.uav_index().or(m.from.uav_index())
                    && let Some(l) = latency_s.get_mut(i)
                {
                    *l = clock.time_s(k) - clock.time_s(m.sent_tick + 1);
                }
            }
        }
        let inbox = split_inbox(std::mem::take(&mut delivered), n);

        // Barrier: post every UAV's tick first, then wait for all of them.
        for (i, (uav, uav_inbox)) in actors.uavs.iter().zip(inbox.uav).enumerate() {
            let input = UavTickInput {
                k,
                inbox: uav_inbox,
                payload_estimate_kg: estimates[i],
                contact: contacts[i],
                replan: replans[i].take(),
                traffic: traffic.clone(),
            };
            pending_uav.push(uav.ask(Tick(input)).enqueue().await.context("uav actor")?);
        }
        reports.clear();
        for p in pending_uav.drain(..) {
            reports.push(*p.await.context("uav actor")?);
        }
        traffic.clear();
        traffic.extend(reports.iter().map(|r| r.traffic.clone()));
        // Replan requests (rare): answered now, flown from the next tick.
        for r in &reports {
            if let Some(request) = &r.replan_request {
                let reply = actors
                    .planner
                    .ask(Replan(Box::new(request.clone())))
                    .await
                    .context("planner actor")?;
                replans[r.uav] = Some(*reply);
            }
        }

        // Estimators (only when they have something to do; see estimator.rs) and the
        // coordinator are independent of each other: post all, then wait.
        for (i, est_inbox) in inbox.estimator.into_iter().enumerate() {
            let sample = reports[i].estimator_sample;
            if est_inbox.is_empty() && sample.is_none() {
                continue;
            }
            let step = EstimatorStep {
                inbox: est_inbox,
                sample,
            };
            pending_est.push((
                i,
                actors.estimators[i]
                    .ask(step)
                    .enqueue()
                    .await
                    .context("estimator actor")?,
            ));
        }
        let record = reports.iter().any(|r| !r.record_samples.is_empty());
        let events: Vec<_> = reports
            .iter()
            .flat_map(|r| r.events.iter().map(move |e| (r.uav, *e)))
            .collect();
        let end = EndOfTick {
            k,
            reports: std::mem::take(&mut reports),
            delivered: inbox.coordinator,
        };
        let coordinator = actors
            .coordinator
            .ask(end)
            .enqueue()
            .await
            .context("coordinator actor")?;
        for (i, p) in pending_est.drain(..) {
            estimates[i] = p.await.context("estimator actor")?;
        }
        let EndOfTickReply {
            mut output,
            reports: mut returned,
        } = coordinator.await.context("coordinator actor")?;
        let coordinator_events = std::mem::take(&mut output.events);

        // Radio traffic of this tick, in canonical order: UAV 0..n, then the coordinator.
        let mut sent = Vec::new();
        for r in &mut returned {
            sent.append(&mut r.outgoing);
        }
        sent.extend(output.outgoing);
        let finished = output.finished.is_some() || k + 1 == clock.max_ticks;
        let exchange = Exchange {
            k,
            sent,
            deliver_tick: (!finished).then_some(k + 1),
        };
        let next = actors
            .link
            .ask(exchange)
            .enqueue()
            .await
            .context("link actor")?;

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
        if send_frames && record {
            let time_s = returned.first().map_or(clock.time_s(k + 1), |r| r.time_s);
            let links = if rerun {
                // Queued behind this tick's exchange, so it counts this tick's drops.
                let dropped = link_stats(actors).await?.dropped_per_uav;
                (0..n)
                    .map(|i| LinkSample {
                        latency_s: latency_s[i],
                        dropped_total: dropped.get(i).copied().unwrap_or(0),
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let frame = RecordFrame {
                k,
                time_s,
                reports: returned,
                payload: output.payload,
                links,
            };
            actors
                .recorder
                .tell(frame)
                .await
                .context("recorder actor")?;
        } else {
            reports = returned; // reuse the allocation
        }
        delivered = next.await.context("link actor")?;
        contacts = output.contacts;
        pacer.pace(clock.time_s(k + 1));
        if let Some(outcome) = output.finished {
            actors
                .recorder
                .tell(RecordOutcome(outcome))
                .await
                .context("recorder actor")?;
            return Ok(k + 1);
        }
    }
    Ok(clock.max_ticks)
}

/// The link's counters; the radio events it kept since the last call go to the recorder.
async fn link_stats(actors: &MissionActors) -> anyhow::Result<LinkStatsReply> {
    let mut link = actors
        .link
        .ask(LinkStatsRequest)
        .await
        .context("link actor")?;
    let events = std::mem::take(&mut link.events);
    if !events.is_empty() {
        actors
            .recorder
            .tell(RecordLinkEvents(events))
            .await
            .context("recorder actor")?;
    }
    Ok(link)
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
