//! One tick of the schedule, dispatched to the actors ([`TickDriver::tick`]): what
//! `skyrelay run` loops over and the test harness steps.

use anyhow::Context as _;
use skyrelay::fault::Agent;
use skyrelay::mission::{
    AgentAnswers, AgentWork, CoordinatorOutput, Lockstep, TickClock, TickRecord, UavTickInput,
    UavTickReport,
};
use tokio::sync::oneshot;

use super::{MissionActors, RunOptions};
use crate::clock::Pacer;
use crate::logging::SimClock;
use crate::protocol::{BeginTick, EndOfTick, EndTick, EstimatorStep, Hang, Replan, WakeAt};

/// Dispatches the schedule's ticks to the actors, one at a time (see the [module
/// docs](super) for the order of operations). Holds what lasts from tick to tick: the
/// pacing, the radio's log span, the simulated clock of the log, the hung agents.
#[derive(Debug)]
pub struct TickDriver {
    names: Vec<String>,
    sim_clock: Option<SimClock>,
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
            sim_clock: options.sim_clock.clone(),
            pacer: Pacer::new(options.pacing),
            radio_span: tracing::info_span!("radio"),
            hung: Vec::new(),
        }
    }

    /// Lets every hung agent go (at the end of a run: a blocked actor would never stop).
    pub fn release_hung(&mut self) {
        self.hung.clear();
    }

    /// Waits for the wall clock to reach simulated time `time_s` [s] (`--realtime` only; as
    /// fast as possible, it returns at once).
    pub fn pace(&mut self, time_s: f64) {
        self.pacer.pace(time_s);
    }

    /// Runs one tick of `schedule` through `actors`, the schedule and nothing else (the
    /// recorder observes the record it returns: [`StartedMission::step`](super::StartedMission::step));
    /// `None` once the mission has ended or reached its time limit.
    pub async fn tick(
        &mut self,
        actors: &MissionActors,
        schedule: &mut Lockstep,
    ) -> anyhow::Result<Option<TickRecord>> {
        anyhow::ensure!(
            actors.estimators.len() == actors.uavs.len(),
            "one estimator per UAV"
        );
        let Some(inputs) = schedule.begin_tick() else {
            return Ok(None);
        };
        let k = inputs.first().map_or(0, |i| i.k);
        if let Some(t) = &self.sim_clock {
            t.set_seconds(schedule.clock().time_s(k));
        }
        let mut reports = fly(actors, schedule, inputs).await?;
        let work = schedule.uavs_done(&reports);
        self.crash_and_hang(actors, schedule, &work, k).await?;
        log_delivered(&self.radio_span, k, &work);
        let answers = self.ask_agents(actors, schedule.clock(), k, work).await?;
        // Kept in the record too: the schedule's tick digest reads the output.
        let coordinator = answers.coordinator.clone().unwrap_or_default();
        log_sent(&self.radio_span, k, &reports, &coordinator);
        let end = schedule.agents_done(&mut reports, answers);
        Ok(Some(TickRecord {
            reports,
            coordinator,
            end,
        }))
    }

    /// The tick's faults on the agents, before they step: hangs that ended let their agents go
    /// first (a crash ends a hang), then the crashes, then the hangs that start.
    async fn crash_and_hang(
        &mut self,
        actors: &MissionActors,
        schedule: &Lockstep,
        work: &AgentWork,
        k: u64,
    ) -> anyhow::Result<()> {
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
        Ok(())
    }

    /// The ground's agents: replans (rare), then the estimators and the coordinator, which
    /// are independent of each other: post all, then wait. A hung agent's answer is waited
    /// for until the deadline, the end of the tick (on the paused clock of a current-thread
    /// runtime the wait costs no wall time), and is `None`.
    async fn ask_agents(
        &self,
        actors: &MissionActors,
        clock: TickClock,
        k: u64,
        work: AgentWork,
    ) -> anyhow::Result<AgentAnswers> {
        let radio_span = &self.radio_span;
        let deadline = std::time::Duration::from_secs_f64(clock.tick_s);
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
        let coordinator = match coordinator {
            Some(pending) if work.coordinator_hung => {
                missed_deadline(deadline, pending, "the coordinator").await?;
                tracing::debug!(parent: radio_span, k, "the coordinator missed its deadline: no decisions this tick");
                None
            }
            Some(pending) => Some(*pending.await.context("coordinator actor")?),
            None => None,
        };
        Ok(AgentAnswers {
            replans,
            estimates,
            coordinator,
        })
    }
}

/// The UAVs' part of a tick: every UAV's tick start (its vehicle lent; posted to all, then
/// awaited: the barrier), the world's physics, waking a UAV's software where a message of its
/// arrives, and every UAV's tick end (the barrier); their reports, by UAV.
async fn fly(
    actors: &MissionActors,
    schedule: &mut Lockstep,
    inputs: Vec<UavTickInput>,
) -> anyhow::Result<Vec<UavTickReport>> {
    let n = actors.uavs.len();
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
    while let Some((i, step)) = schedule.world_mut().fly() {
        let vehicle = schedule.world_mut().lend(i);
        let lent = actors.uavs[i]
            .ask(WakeAt { step, vehicle })
            .await
            .context("uav actor")?;
        schedule.world_mut().give_back(i, lent.vehicle);
        schedule.world_mut().woke(i, lent.wake);
    }
    let mut pending_end = Vec::with_capacity(n);
    for (i, uav) in actors.uavs.iter().enumerate() {
        let flown = schedule.world_mut().take_flown(i);
        let vehicle = schedule.world_mut().lend(i);
        let ask = EndTick { vehicle, flown };
        pending_end.push(uav.ask(ask).enqueue().await.context("uav actor")?);
    }
    let mut reports = Vec::with_capacity(n);
    for (i, p) in pending_end.into_iter().enumerate() {
        let ended = p.await.context("uav actor")?;
        schedule.world_mut().give_back(i, ended.vehicle);
        reports.push(*ended.report);
    }
    Ok(reports)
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

/// The radio's trace: every message delivered to the ground (estimators, coordinator) in tick
/// `k` (the UAVs' own deliveries are in their inputs).
fn log_delivered(span: &tracing::Span, k: u64, work: &AgentWork) {
    if tracing::enabled!(tracing::Level::DEBUG) {
        let to_ground = work.estimators.iter().flat_map(|w| &w.inbox);
        for m in to_ground.chain(&work.coordinator_inbox) {
            tracing::debug!(parent: span, k, from = ?m.from, to = ?m.to, sent_tick = m.sent_tick, body = ?m.body, "delivered");
        }
    }
}

/// The radio's trace: every message sent at the end of tick `k`, before the radio takes them
/// (it drains them from the reports).
fn log_sent(
    span: &tracing::Span,
    k: u64,
    reports: &[UavTickReport],
    coordinator: &CoordinatorOutput,
) {
    if tracing::enabled!(tracing::Level::DEBUG) {
        let sent = reports
            .iter()
            .flat_map(|r| &r.outgoing)
            .chain(&coordinator.outgoing);
        for m in sent {
            tracing::debug!(parent: span, k, from = ?m.from, to = ?m.to, body = ?m.body, "sent");
        }
    }
}
