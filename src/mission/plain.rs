//! The plain loop: the schedule ([`super::lockstep`]) dispatched by function calls, on the
//! same objects as the actor run. The benchmark's baseline and the bit-exactness reference
//! of the actor runtime.

use crate::fault::{Agent, Fault};

use super::coordinator::CoordinatorOutput;
use super::lockstep::{AgentAnswers, ScheduleError, TickEnd};
use super::planner::{MissionPlanner, PlanningReport};
use super::setup::MissionSetup;
use super::summary::MissionSummary;
use super::uav::UavTickReport;
use super::{MissionError, MissionParts};

/// What the plain loop shows its observer at the end of each tick.
#[derive(Debug, Clone, Copy)]
pub struct TickView<'a> {
    /// Tick index.
    pub k: u64,
    /// Every UAV's report, by UAV (their radio messages already handed to the radio).
    pub reports: &'a [UavTickReport],
    /// The coordinator's output: its radio messages and events.
    pub coordinator: &'a CoordinatorOutput,
    /// What the environment did: link events, the payload, the outcome.
    pub end: &'a TickEnd,
}

/// Plans, assembles and runs the mission of `setup` without a clock (wall-time fields
/// `None`).
pub fn run_plain(setup: &MissionSetup) -> Result<MissionSummary, MissionError> {
    run_plain_timed(setup, &mut || 0.0).map(|s| s.without_wall_times())
}

/// As [`run_plain`], timing each planned leg and the whole run with the caller's clock
/// `now_s` (seconds, any origin).
pub fn run_plain_timed(
    setup: &MissionSetup,
    now_s: &mut dyn FnMut() -> f64,
) -> Result<MissionSummary, MissionError> {
    run_plain_with(setup, now_s, None)
}

/// As [`run_plain_timed`] with a plain function as the clock, which also times each MPC
/// solve (the summary's `wall.mpc_solves`).
pub fn run_plain_clocked(
    setup: &MissionSetup,
    clock: crate::control::SolveClock,
) -> Result<MissionSummary, MissionError> {
    run_plain_with(setup, &mut || clock(), Some(clock))
}

fn run_plain_with(
    setup: &MissionSetup,
    now_s: &mut dyn FnMut() -> f64,
    solve_clock: Option<crate::control::SolveClock>,
) -> Result<MissionSummary, MissionError> {
    let t_start = now_s();
    let (mut parts, planning) = MissionParts::planned(setup, Some(now_s))?;
    if solve_clock.is_some() {
        parts.schedule.world_mut().set_solve_clock(solve_clock);
    }
    parts.run_to_end(&mut |_| {});
    let mut summary = parts.schedule.summary(&planning);
    summary.wall.run_s = Some(now_s() - t_start);
    Ok(summary)
}

/// One tick as it happened, owned: what [`MissionParts::step`] (and the actor driver's
/// tick) hands back.
#[derive(Debug, Clone)]
pub struct TickRecord {
    /// Every UAV's report, by UAV (their radio messages already handed to the radio).
    pub reports: Vec<UavTickReport>,
    /// The coordinator's output: its radio messages and events.
    pub coordinator: CoordinatorOutput,
    /// What the environment did: link events, faults, the payload, the outcome.
    pub end: TickEnd,
}

impl TickRecord {
    /// The borrowed view of this tick.
    pub fn view(&self) -> TickView<'_> {
        TickView {
            k: self.end.k,
            reports: &self.reports,
            coordinator: &self.coordinator,
            end: &self.end,
        }
    }
}

impl MissionParts {
    /// Plans every leg of `setup` (canonical leg order) and assembles the mission; with a
    /// clock `now_s` (seconds, any origin) each leg's planning is timed, without one the
    /// report's wall times are `None`.
    pub fn planned(
        setup: &MissionSetup,
        mut now_s: Option<&mut dyn FnMut() -> f64>,
    ) -> Result<(MissionParts, PlanningReport), MissionError> {
        let planner = MissionPlanner::new(setup)?;
        let mut plans = Vec::new();
        let mut leg_ms = Vec::new();
        for id in planner.legs() {
            match now_s.as_mut() {
                Some(now_s) => {
                    let t0 = now_s();
                    plans.push(planner.plan_leg(id)?);
                    leg_ms.push((now_s() - t0) * 1e3);
                }
                None => plans.push(planner.plan_leg(id)?),
            }
        }
        let plan = planner.finish(plans)?;
        let planning = PlanningReport::new(&plan, &leg_ms);
        Ok((MissionParts::new(setup, plan)?, planning))
    }

    /// Dispatches the schedule by function calls until the mission ends or the time limit;
    /// `observe` sees every tick (for a recorder or a test). Returns the number of ticks run.
    pub fn run_to_end(&mut self, observe: &mut dyn FnMut(&TickView)) -> u64 {
        while let Some(tick) = self.step() {
            observe(&tick.view());
        }
        self.schedule.ticks_run()
    }

    /// Dispatches one tick of the schedule by function calls; `None` once the mission has
    /// ended or reached its time limit.
    pub fn step(&mut self) -> Option<TickRecord> {
        let inputs = self.schedule.begin_tick()?;
        // The software at the tick's start, then the world's physics, waking a UAV's
        // software at each physics step where a message of its reaches it, then the software
        // at the tick's end (`lockstep.rs` says the order).
        for (i, input) in inputs.into_iter().enumerate() {
            let world = self.schedule.world_mut();
            let wake = self.uavs[i].begin(world.vehicle_mut(i), input);
            world.woke(i, wake);
        }
        while let Some((i, step)) = self.schedule.world_mut().fly() {
            let world = self.schedule.world_mut();
            let wake = self.uavs[i].wake(world.vehicle_mut(i), step);
            world.woke(i, wake);
        }
        let mut reports: Vec<UavTickReport> = Vec::with_capacity(self.uavs.len());
        for (i, software) in self.uavs.iter_mut().enumerate() {
            let world = self.schedule.world_mut();
            let flown = world.take_flown(i);
            reports.push(software.end(world.vehicle_mut(i), flown));
        }
        let work = self.schedule.uavs_done(&reports);
        for c in &work.crashes {
            if let Agent::Uav(i) = c.agent {
                // Restarted or not, the vehicle flies on: its mission software is down until
                // `back_at_s`.
                let departed = self.schedule.world().vehicle(i).leg().is_some();
                self.uavs[i] = self.uavs[i].crashed(c.back_at_s, departed);
                continue;
            }
            if !c.restart {
                continue;
            }
            match (c.agent, c.last_estimate) {
                (Agent::Estimator(i), Some(last)) => {
                    self.estimators[i] = self.fresh.estimator(i, last)
                }
                (Agent::Coordinator, _) => self.coordinator = self.fresh.coordinator(),
                (Agent::Planner, _) => self.planner = self.fresh.planner(),
                (Agent::Estimator(_), None) => {
                    unreachable!("an estimator crash has its estimate")
                }
                (Agent::Uav(_), _) => unreachable!("handled above"),
            }
        }
        let answers = AgentAnswers {
            // A hung agent gives no answer by the deadline, and its work is lost.
            replans: work
                .replans
                .iter()
                .map(|r| (!work.planner_hung).then(|| self.planner.replan_reply(r)))
                .collect(),
            estimates: work
                .estimators
                .iter()
                .map(|w| {
                    (!w.hung).then(|| self.estimators[w.uav].step(&w.inbox, w.sample.as_ref()))
                })
                .collect(),
            coordinator: (work.coordinator_alive && !work.coordinator_hung).then(|| {
                self.coordinator
                    .end_of_tick(work.k, &work.coordinator_inbox)
            }),
        };
        let coordinator = answers.coordinator.clone().unwrap_or_default();
        let end = self.schedule.agents_done(&mut reports, answers);
        Some(TickRecord {
            reports,
            coordinator,
            end,
        })
    }

    /// Adds `fault` between two ticks ([`super::Lockstep::add_fault`]: the radio, the
    /// vehicles and the schedule take it); returns its index.
    pub fn add_fault(&mut self, fault: Fault) -> Result<usize, ScheduleError> {
        self.schedule.add_fault(fault)
    }
}
