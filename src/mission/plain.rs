//! The plain loop: the same objects as the actor run, stepped by function calls in the
//! same order (MODULES.md, "The tick"). The benchmark's baseline and the bit-exactness
//! reference of the actor runtime.

use crate::scenario::Scenario;

use super::coordinator::CoordinatorOutput;
use super::link::LinkEvent;
use super::planner::{MissionPlanner, PlanningReport, ReplanReply};
use super::setup::MissionSetup;
use super::summary::MissionSummary;
use super::traffic::TrafficSignal;
use super::uav::{UavTickInput, UavTickReport};
use super::{MissionError, MissionParts, split_inbox};

/// What the plain loop shows its observer at the end of each tick.
#[derive(Debug, Clone, Copy)]
pub struct TickView<'a> {
    /// Tick index.
    pub k: u64,
    /// Every UAV's report, by UAV (their radio messages already handed to the link).
    pub reports: &'a [UavTickReport],
    /// The coordinator's output: its radio messages, contacts, events, outcome.
    pub coordinator: &'a CoordinatorOutput,
    /// What the radio reported while taking this tick's messages: outage boundaries first,
    /// then drops and delays in send order (UAVs by index, then the coordinator).
    pub link_events: &'a [LinkEvent],
}

/// Plans, assembles and runs `scenario` without a clock (wall-time fields `None`).
pub fn run_plain(scenario: &Scenario) -> Result<MissionSummary, MissionError> {
    run_setup(&MissionSetup::from_scenario(scenario))
}

/// As [`run_plain`], timing each planned leg and the whole run with the caller's clock.
pub fn run_plain_timed(
    scenario: &Scenario,
    now_s: &mut dyn FnMut() -> f64,
) -> Result<MissionSummary, MissionError> {
    run_setup_timed(&MissionSetup::from_scenario(scenario), now_s)
}

/// Plans, assembles and runs the mission of `setup` without a clock (wall-time fields `None`).
pub fn run_setup(setup: &MissionSetup) -> Result<MissionSummary, MissionError> {
    run_setup_timed(setup, &mut || 0.0).map(|s| s.without_wall_times())
}

/// As [`run_setup`], timing each planned leg and the whole run with the caller's clock
/// `now_s` (seconds, any origin).
pub fn run_setup_timed(
    setup: &MissionSetup,
    now_s: &mut dyn FnMut() -> f64,
) -> Result<MissionSummary, MissionError> {
    let t_start = now_s();
    let planner = MissionPlanner::new(setup)?;
    let mut plans = Vec::new();
    let mut leg_ms = Vec::new();
    for id in planner.legs() {
        let t0 = now_s();
        plans.push(planner.plan_leg(id)?);
        leg_ms.push((now_s() - t0) * 1e3);
    }
    let plan = planner.finish(plans)?;
    let planning = PlanningReport::new(&plan, &leg_ms);
    let mut parts = MissionParts::new(setup, plan)?;
    parts.run_to_end(&mut |_| {});
    let mut summary = parts.coordinator.summary(&planning, parts.link.stats());
    summary.wall.run_s = Some(now_s() - t_start);
    Ok(summary)
}

impl MissionParts {
    /// Runs ticks until the mission ends or the time limit; `observe` sees every tick (for a
    /// recorder or a test). Returns the number of ticks run.
    pub fn run_to_end(&mut self, observe: &mut dyn FnMut(&TickView)) -> u64 {
        let n = self.uavs.len();
        let mut estimates: Vec<f64> = self
            .estimators
            .iter()
            .map(|e| e.payload_mass_kg())
            .collect();
        let mut contacts = self.initial_contacts.clone();
        let mut replans: Vec<Option<ReplanReply>> = vec![None; n];
        let mut reports: Vec<UavTickReport> = Vec::with_capacity(n);
        let mut link_events: Vec<LinkEvent> = Vec::new();
        let mut traffic: Vec<TrafficSignal> = Vec::new();
        for k in 0..self.clock.max_ticks {
            let delivered = self.link.deliver(k);
            let inbox = split_inbox(delivered, n);
            reports.clear();
            for (i, (uav, uav_inbox)) in self.uavs.iter_mut().zip(inbox.uav).enumerate() {
                reports.push(uav.tick(&UavTickInput {
                    k,
                    inbox: uav_inbox,
                    payload_estimate_kg: estimates[i],
                    contact: contacts[i],
                    replan: replans[i].take(),
                    traffic: traffic.clone(),
                }));
            }
            // The UAVs' broadcasts reach each other at the next tick.
            traffic.clear();
            traffic.extend(reports.iter().map(|r| r.traffic.clone()));
            // Replans are answered at the end of the tick and flown from the next one (as
            // the actors do).
            for r in &reports {
                if let Some(request) = &r.replan_request {
                    replans[r.uav] = Some(self.planner.replan_reply(request));
                }
            }
            for (i, (est, est_inbox)) in
                self.estimators.iter_mut().zip(&inbox.estimator).enumerate()
            {
                estimates[i] = est.step(est_inbox, reports[i].estimator_sample.as_ref());
            }
            let out = self
                .coordinator
                .end_of_tick(k, &reports, &inbox.coordinator);
            // Radio traffic of this tick, in canonical order: UAV 0..n, then the coordinator.
            link_events.clear();
            link_events.extend(self.link.outage_events(k));
            for r in reports.iter_mut() {
                for m in r.outgoing.drain(..) {
                    link_events.extend(self.link.send(k, m));
                }
            }
            for m in &out.outgoing {
                link_events.extend(self.link.send(k, m.clone()));
            }
            observe(&TickView {
                k,
                reports: &reports,
                coordinator: &out,
                link_events: &link_events,
            });
            contacts = out.contacts;
            if out.finished.is_some() {
                return k + 1;
            }
        }
        self.clock.max_ticks
    }
}
