//! One tick of the schedule, dispatched to the actors ([`TickDriver::tick`]): what
//! `skyrelay run` loops over and the test harness steps.

use anyhow::Context as _;
use skyrelay::fault::Agent;
use skyrelay::mission::{AgentAnswers, LinkEvent, Lockstep, TickRecord, UavTickReport};
use tokio::sync::oneshot;

use super::{MissionActors, RunOptions};
use crate::clock::Pacer;
use crate::logging::{story_enabled, story_event};
use crate::protocol::{
    BeginTick, EndOfTick, EndTick, EstimatorStep, Hang, RecordEvents, RecordFaultEvents,
    RecordFrame, RecordLinkEvents, RecordOutcome, Replan, WakeAt,
};
use crate::recorder::LinkSample;
use crate::recording;

/// Dispatches the schedule's ticks to the actors, one at a time (see the [module
/// docs](super) for the order of operations). Holds what lasts from tick to tick: the
/// pacing, the radio's log span, the options.
#[derive(Debug)]
pub struct TickDriver {
    names: Vec<String>,
    options: RunOptions,
    pacer: Pacer,
    radio_span: tracing::Span,
    /// The hung agents, each with the sender that lets it go (with the tick it resumes at).
    hung: Vec<(Agent, oneshot::Sender<u64>)>,
}

impl TickDriver {
    /// A driver for the UAVs `names` (relay order) under `options`.
    pub fn new(names: &[String], options: &RunOptions) -> TickDriver {
        TickDriver {
            names: names.to_vec(),
            options: options.clone(),
            pacer: Pacer::new(options.pacing),
            radio_span: tracing::info_span!("radio"),
            hung: Vec::new(),
        }
    }

    /// Lets every hung agent go (at the end of a run: a blocked actor would never stop).
    pub fn release_hung(&mut self) {
        self.hung.clear();
    }

    /// Runs one tick of `schedule` through `actors`; `None` once the mission has ended or
    /// reached its time limit. The record's reports are empty when they went to the
    /// recorder as a frame (a recording run; the test harness records none).
    pub async fn tick(
        &mut self,
        actors: &MissionActors,
        schedule: &mut Lockstep,
    ) -> anyhow::Result<Option<TickRecord>> {
        let n = actors.uavs.len();
        anyhow::ensure!(actors.estimators.len() == n, "one estimator per UAV");
        let clock = schedule.clock();
        let rerun = self.options.sink.is_enabled();
        let send_frames = self.options.record_frames || rerun;
        let radio_span = &self.radio_span;
        let Some(inputs) = schedule.begin_tick() else {
            return Ok(None);
        };
        let k = inputs.first().map_or(0, |i| i.k);
        if let Some(t) = &self.options.sim_clock {
            t.set_seconds(clock.time_s(k));
        }

        // Barrier: post every UAV's tick start first (its vehicle lent), then wait for all.
        let mut pending_uav = Vec::with_capacity(n);
        for (i, (uav, input)) in actors.uavs.iter().zip(inputs).enumerate() {
            let vehicle = schedule.world_mut().lend(i);
            let ask = BeginTick { input, vehicle };
            pending_uav.push(uav.ask(ask).enqueue().await.context("uav actor")?);
        }
        for (i, p) in pending_uav.into_iter().enumerate() {
            let lent = p.await.context("uav actor")?;
            schedule.world_mut().give_back(i, lent.vehicle);
            schedule.world_mut().woke(i, lent.wake);
        }
        // The world's physics, waking a UAV's software where a message of its arrives.
        while let Some((i, step)) = schedule.world_mut().fly() {
            let vehicle = schedule.world_mut().lend(i);
            let lent = actors.uavs[i]
                .ask(WakeAt { step, vehicle })
                .await
                .context("uav actor")?;
            schedule.world_mut().give_back(i, lent.vehicle);
            schedule.world_mut().woke(i, lent.wake);
        }
        // Barrier: the tick's end.
        let mut pending_end = Vec::with_capacity(n);
        for (i, uav) in actors.uavs.iter().enumerate() {
            let flown = schedule.world_mut().take_flown(i);
            let vehicle = schedule.world_mut().lend(i);
            let ask = EndTick { vehicle, flown };
            pending_end.push(uav.ask(ask).enqueue().await.context("uav actor")?);
        }
        let mut reports: Vec<UavTickReport> = Vec::with_capacity(n);
        for (i, p) in pending_end.into_iter().enumerate() {
            let ended = p.await.context("uav actor")?;
            schedule.world_mut().give_back(i, ended.vehicle);
            reports.push(*ended.report);
        }
        let work = schedule.uavs_done(&reports);
        // Hangs that ended let their agents go before anything else (a crash ends a hang).
        for agent in &work.hangs_ended {
            if let Some(at) = self.hung.iter().position(|(a, _)| a == agent) {
                // An agent that already stopped cannot be let go: nothing to do.
                let _ = self.hung.swap_remove(at).1.send(k);
            }
        }
        actors.crash(&work.crashes, schedule.world()).await?;
        for &agent in &work.hangs_started {
            let (tx, rx) = oneshot::channel();
            let hang = Hang { resume_at: rx };
            match agent {
                Agent::Estimator(i) => actors.estimators[i].tell(hang).await,
                Agent::Coordinator => actors.coordinator.tell(hang).await,
                Agent::Planner => actors.planner.tell(hang).await,
                Agent::Uav(i) => anyhow::bail!(
                    "faults: uav{}'s mission software cannot hang (scenario validation refuses it)",
                    i + 1
                ),
            }
            .context("hang fault")?;
            self.hung.push((agent, tx));
        }
        // A hung agent's answer is waited for until the deadline, the end of the tick: on the
        // paused clock of a current-thread runtime the wait costs no wall time.
        let deadline = std::time::Duration::from_secs_f64(clock.tick_s);
        if tracing::enabled!(tracing::Level::DEBUG) {
            let to_ground = work.estimators.iter().flat_map(|w| &w.inbox);
            for m in to_ground.chain(&work.coordinator_inbox) {
                tracing::debug!(parent: radio_span, k, from = ?m.from, to = ?m.to, sent_tick = m.sent_tick, body = ?m.body, "delivered");
            }
        }

        // Replans (rare), then the estimators and the coordinator, which are independent of
        // each other: post all, then wait.
        let mut replans = Vec::with_capacity(work.replans.len());
        for request in work.replans {
            let ask = Replan {
                k,
                request: Box::new(request),
            };
            replans.push(if work.planner_hung {
                let pending = actors
                    .planner
                    .ask(ask)
                    .enqueue()
                    .await
                    .context("planner actor")?;
                missed_deadline(deadline, pending, "the planner").await?;
                tracing::debug!(parent: radio_span, k, "the planner missed its deadline: the replan goes unanswered");
                None
            } else {
                Some(*actors.planner.ask(ask).await.context("planner actor")?)
            });
        }
        let mut pending_est = Vec::with_capacity(work.estimators.len());
        for w in work.estimators {
            let step = EstimatorStep {
                k,
                inbox: w.inbox,
                sample: w.sample,
            };
            let pending = actors.estimators[w.uav]
                .ask(step)
                .enqueue()
                .await
                .context("estimator actor")?;
            pending_est.push((w.uav, w.hung, pending));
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
        for (uav, hung, p) in pending_est {
            estimates.push(if hung {
                let name = self.names.get(uav).map_or("?", String::as_str);
                missed_deadline(deadline, p, &format!("{name}'s estimator")).await?;
                tracing::debug!(parent: radio_span, k, "{name}'s estimator missed its deadline: {name} flies on its last estimate");
                None
            } else {
                Some(*p.await.context("estimator actor")?)
            });
        }
        let output = match coordinator {
            Some(pending) if work.coordinator_hung => {
                missed_deadline(deadline, pending, "the coordinator").await?;
                tracing::debug!(parent: radio_span, k, "the coordinator missed its deadline: no decisions this tick");
                None
            }
            Some(pending) => Some(*pending.await.context("coordinator actor")?),
            None => None,
        };
        // Kept in the record too: the schedule's tick digest reads the output.
        let coordinator_output = output.clone().unwrap_or_default();
        if tracing::enabled!(tracing::Level::DEBUG) {
            let sent = reports
                .iter()
                .flat_map(|r| &r.outgoing)
                .chain(&coordinator_output.outgoing);
            for m in sent {
                tracing::debug!(parent: radio_span, k, from = ?m.from, to = ?m.to, body = ?m.body, "sent");
            }
        }
        let end = schedule.agents_done(
            &mut reports,
            AgentAnswers {
                replans,
                estimates,
                coordinator: output,
            },
        );

        let mut recorded_link_events = Vec::new();
        for event in &end.link_events {
            log_link_event(radio_span, &self.names, k, event);
            if rerun && recording::link_event_is_recorded(event) {
                recorded_link_events.push((k, event.clone()));
            }
        }
        let events = UavTickReport::events_by_uav(&reports);
        if !events.is_empty() || !coordinator_output.events.is_empty() {
            actors
                .recorder
                .tell(RecordEvents {
                    k,
                    events,
                    coordinator: coordinator_output.events.clone(),
                    time_s: clock.time_s(k + 1),
                })
                .await
                .context("recorder actor")?;
        }
        for event in &end.fault_events {
            let (source, level, text) = recording::describe_fault_event(event);
            story_event!(level, parent: radio_span, k, fault = %source, "{text}");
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
                reports: std::mem::take(&mut reports),
                payload: end.payload,
                links,
            };
            actors
                .recorder
                .tell(frame)
                .await
                .context("recorder actor")?;
        }
        self.pacer.pace(clock.time_s(k + 1));
        if let Some(outcome) = &end.finished {
            // Info when completed, error when failed: the recording's level.
            let level = recording::outcome_record(k, outcome).level;
            story_event!(level, t_s = format_args!("{:.2}", outcome.time_s), outcome = ?outcome.kind, "{}", outcome.reason);
            actors
                .recorder
                .tell(RecordOutcome(outcome.clone()))
                .await
                .context("recorder actor")?;
        }
        Ok(Some(TickRecord {
            reports,
            coordinator: coordinator_output,
            end,
        }))
    }
}

/// Waits for a hung agent's answer until `deadline` and makes sure none came (a hung actor
/// is blocked: an answer would mean the hang did not hold, and the run would no longer be
/// the schedule's).
async fn missed_deadline<F, T, E>(
    deadline: std::time::Duration,
    pending: F,
    who: &str,
) -> anyhow::Result<()>
where
    F: std::future::Future<Output = Result<T, E>>,
{
    match tokio::time::timeout(deadline, pending).await {
        Err(_elapsed) => Ok(()),
        Ok(_) => anyhow::bail!("{who} answered while it hung"),
    }
}

/// The radio's story: what happened to a message that did not simply arrive on time, and the
/// outages, in the recording's words and levels.
fn log_link_event(span: &tracing::Span, names: &[String], k: u64, event: &LinkEvent) {
    if story_enabled!(recording::link_event_level(event)) {
        let (source, level, text) = recording::describe_link_event(names, event);
        story_event!(level, parent: span, k, link = %source, "{text}");
    }
}
