//! The actors of one mission: spawned from the core's [`MissionParts`], crashed and
//! restarted as the schedule says, stopped at the end.

use anyhow::Context as _;
use kameo::actor::{ActorRef, Spawn};
use kameo::mailbox;
use skyrelay::fault::Agent;
use skyrelay::mission::{FreshAgents, Lockstep, MissionParts};

use crate::coordinator::CoordinatorActor;
use crate::estimator::EstimatorActor;
use crate::planner::PlannerActor;
use crate::recorder_actor::RecorderActor;
use crate::supervisor::{Crash, RestartSlot, Supervisor, spawn_supervised};
use crate::uav::UavActor;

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
    pub(super) names: Vec<String>,
}

impl MissionActors {
    /// Spawns one actor per agent of `parts` (unbounded mailboxes: a tell never waits);
    /// returns them and the schedule, which stays with the driver.
    pub async fn spawn(parts: MissionParts, names: &[String]) -> (MissionActors, Lockstep) {
        let planner = spawn_planner(PlannerActor::new(parts.planner.clone(), names.to_vec()));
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

/// Spawns `planner` with an unbounded mailbox.
pub(super) fn spawn_planner(planner: PlannerActor) -> ActorRef<PlannerActor> {
    PlannerActor::spawn_with_mailbox(planner, mailbox::unbounded())
}
