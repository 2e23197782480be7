//! The actors of one mission: spawned from the core's [`MissionParts`], crashed and
//! restarted as the schedule says, stopped at the end.

use anyhow::Context as _;
use kameo::actor::{ActorRef, Spawn};
use kameo::mailbox;
use skyrelay::fault::Agent;
use skyrelay::mission::{FreshAgents, Lockstep, MissionParts, MissionPlanner};

use crate::coordinator::CoordinatorActor;
use crate::estimator::EstimatorActor;
use crate::planner::PlannerActor;
use crate::protocol::Checkpoint;
use crate::supervisor::{Crash, RestartSlot, Supervisor, spawn_supervised};
use crate::uav::UavActor;

/// The actors of one mission, as the driver sees them.
#[derive(Debug)]
pub struct MissionActors {
    /// One per UAV, in relay order (supervised: a crash of its mission software restarts it).
    pub uavs: Vec<ActorRef<UavActor>>,
    /// Where each UAV's next incarnation waits, by UAV.
    pub uav_slots: Vec<RestartSlot<UavActor>>,
    /// One per UAV, in relay order.
    pub estimators: Vec<ActorRef<EstimatorActor>>,
    /// The ground station.
    pub coordinator: ActorRef<CoordinatorActor>,
    /// Plans the legs before the run and serves replan requests during it.
    pub planner: ActorRef<PlannerActor>,
    /// Supervises the UAVs, the estimators, the coordinator and the planner (the agents a
    /// crash fault can hit).
    pub supervisor: ActorRef<Supervisor>,
    /// Where each estimator's next incarnation waits, by UAV.
    pub estimator_slots: Vec<RestartSlot<EstimatorActor>>,
    /// Where the coordinator's next incarnation waits.
    pub coordinator_slot: RestartSlot<CoordinatorActor>,
    /// Where the planner's next incarnation waits.
    pub planner_slot: RestartSlot<PlannerActor>,
    /// Whether the planner times its planning (a restarted one too).
    planner_timed: bool,
    /// The agents as built, which a crashed one restarts from.
    pub fresh: FreshAgents,
    /// The UAVs' names.
    pub(super) names: Vec<String>,
}

/// The planner actor under its supervisor, spawned before the mission is assembled (it plans
/// the legs first).
#[derive(Debug)]
pub struct SupervisedPlanner {
    /// The supervisor of the planner and, once the mission is assembled, of the estimators
    /// and the coordinator.
    pub supervisor: ActorRef<Supervisor>,
    /// The planner.
    pub planner: ActorRef<PlannerActor>,
    /// Where its next incarnation waits.
    pub slot: RestartSlot<PlannerActor>,
    /// Whether it times its planning with the wall clock (a restart keeps this).
    pub timed: bool,
}

impl SupervisedPlanner {
    /// Spawns a supervisor and `planner` under it.
    pub async fn spawn(planner: MissionPlanner, names: &[String], timed: bool) -> Self {
        let supervisor = Supervisor::spawn(());
        let slot = RestartSlot::new(PlannerActor::with_timing(planner, names.to_vec(), timed));
        let planner = spawn_supervised(&supervisor, slot.clone()).await;
        SupervisedPlanner {
            supervisor,
            planner,
            slot,
            timed,
        }
    }

    /// Stops the planner and its supervisor (a mission that was never assembled).
    pub async fn stop(self) {
        let _ = self.planner.stop_gracefully().await;
        self.planner.wait_for_shutdown().await;
        let _ = self.supervisor.stop_gracefully().await;
        self.supervisor.wait_for_shutdown().await;
    }
}

impl MissionActors {
    /// Spawns one actor per agent of `parts` (unbounded mailboxes: a tell never waits)
    /// beside the planner that planned the legs; returns them and the schedule, which stays
    /// with the driver.
    pub async fn spawn_with(
        parts: MissionParts,
        names: &[String],
        planner: SupervisedPlanner,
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
        let SupervisedPlanner {
            supervisor,
            planner,
            slot: planner_slot,
            timed: planner_timed,
        } = planner;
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
        let uav_slots: Vec<_> = uavs
            .into_iter()
            .map(|u| RestartSlot::new(UavActor::new(u, names.to_vec())))
            .collect();
        let mut uav_refs = Vec::with_capacity(uav_slots.len());
        for slot in &uav_slots {
            uav_refs.push(spawn_supervised(&supervisor, slot.clone()).await);
        }
        let actors = MissionActors {
            uavs: uav_refs,
            uav_slots,
            estimators: estimator_refs,
            coordinator: coordinator_ref,
            planner,
            supervisor,
            estimator_slots,
            coordinator_slot,
            planner_slot,
            planner_timed,
            fresh,
            names: names.to_vec(),
        };
        (actors, schedule)
    }

    /// The crashes of this tick, before the agents step: a restarted agent's actor panics
    /// and its supervisor brings it back from its slot, which holds what the core says it
    /// restarts as; one that is not restarted is stopped.
    pub async fn crash(
        &self,
        crashes: &[skyrelay::mission::Crash],
        world: &skyrelay::mission::PhysicalWorld,
    ) -> anyhow::Result<()> {
        for c in crashes {
            let message = Crash { fault: c.fault };
            match (c.agent, c.restart) {
                // Restarted or not, the UAV's actor comes back, its mission software down
                // until `back_at_s`; the vehicle is the world's and flies on.
                (Agent::Uav(i), _) => {
                    let software = self.uavs[i]
                        .ask(Checkpoint)
                        .await
                        .context("uav actor checkpoint")?;
                    let departed = world.vehicle(i).leg().is_some();
                    self.uav_slots[i].fill(UavActor::new(
                        software.crashed(c.back_at_s, departed),
                        self.names.clone(),
                    ));
                    let _ = self.uavs[i].ask(message).await;
                    self.uavs[i].wait_for_startup().await;
                }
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
                (Agent::Planner, true) => {
                    self.planner_slot.fill(PlannerActor::with_timing(
                        self.fresh.planner(),
                        self.names.clone(),
                        self.planner_timed,
                    ));
                    let _ = self.planner.ask(message).await;
                    self.planner.wait_for_startup().await;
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
                (Agent::Planner, false) => {
                    let _ = self.planner.stop_gracefully().await;
                    self.planner.wait_for_shutdown().await;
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
        stop!(self.planner);
        stop!(self.supervisor);
    }
}

/// Spawns `planner` with an unbounded mailbox.
pub(super) fn spawn_planner(planner: PlannerActor) -> ActorRef<PlannerActor> {
    PlannerActor::spawn_with_mailbox(planner, mailbox::unbounded())
}
