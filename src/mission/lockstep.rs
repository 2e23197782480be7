//! The mission's one schedule: who steps in a tick, in which order, with which inputs.
//!
//! [`Lockstep`] is sans-IO: it owns the clock, the [`Environment`] (the radio, the UAVs'
//! traffic broadcast and the referee, which no agent owns) and what one tick hands to the
//! next (estimates, payload contacts, replan answers). It never calls an agent. It says
//! what the agents must do, and it takes their answers. The plain loop
//! ([`super::MissionParts::run_to_end`]) answers by function calls. The actor driver in
//! `skyrelay-actors` answers by messages. A new participant or step changes this file and
//! the two dispatchers' one line each, never the order.
//!
//! One tick `k` (from `k·tick` to `(k + 1)·tick`):
//!
//! ```text
//! begin_tick()       radio: deliver what is due at k; split it by receiver; the traffic
//!                    signals each UAV hears (v2v: the last tick's, or over the radio the
//!                    newest arrived of each sender)
//!                    → one UavTickInput per UAV (inbox, estimate, contact, replan, traffic)
//!                    (and the physical world begins the tick)
//! [UAVs, start]      every FlightSoftware::begin(vehicle, input) → Wake, independent
//! world.fly()        the environment flies every vehicle to the step its software named;
//!                    Some((i, step)): a message for UAV i arrives there →
//! [UAV i, wake]      FlightSoftware::wake(vehicle, step) → Wake; fly again until None
//! [UAVs, end]        every FlightSoftware::end(vehicle, world.take_flown(i)) → report
//! uavs_done(reports) → v2v: every report's traffic signal broadcast (to each other UAV's
//!                      link over the radio);
//!                      AgentWork: replan requests, estimator steps that have work,
//!                      the coordinator's inbox (three independent kinds of work)
//! [agents]           planner.replan_reply, EstimatorUnit::step, Coordinator::end_of_tick
//! agents_done(..)    world: the tick's custody events, the payload, the contacts for the next
//!                    tick; referee: judges them and the reports → figures, outcome;
//!                    radio: outage events, then send UAV 0..n's messages, then the
//!                    coordinator's → TickEnd (link events, payload, outcome)
//! ```
//!
//! An estimator with an empty inbox and no sample due is not asked:
//! `EstimatorUnit::step(&[], None)` changes nothing and returns the current estimate, so
//! both dispatchers skip it alike.

use glam::DVec3;

use super::coordinator::CoordinatorOutput;
use super::estimator_unit::OnboardEstimate;
use super::link::{LinkEvent, RadioLink};
use super::planner::{NoPlanner, ReplanReply, ReplanRequest};
use super::protocol::{Endpoint, RadioBody, RadioMessage};
use super::referee::Referee;
use super::summary::Outcome;
use super::uav::{PayloadContact, UavTickInput, UavTickReport};
use super::vehicle::PhysicalWorld;
use super::{TickClock, split_inbox};
use crate::fault::{Agent, Fault};

mod faults;
mod inject;
mod summary;
mod v2v;
mod work;

use summary::digest;

pub use inject::ScheduleError;
pub use v2v::{V2vNet, V2vStats};
pub use work::{AgentAnswers, AgentWork, Crash, EstimatorWork, LinkHealth, TickEnd};

/// What no agent owns: the physical world (every vehicle and the payload), the radio between
/// the ground station and the UAVs, and the referee (the judge: custody from the world's
/// events, contacts, figures, outcome). Agents see the world only through their own sensors
/// and the radio; nothing here is an agent's decision.
#[derive(Debug, Clone)]
pub struct Environment {
    /// Every vehicle (plant, autopilot, gripper, on-board faults), flown at the physics rate
    /// through each tick.
    pub world: PhysicalWorld,
    /// The radio: latency, jitter, loss, outages, and the radio faults.
    pub radio: RadioLink,
    /// The UAVs' traffic signals to each other: ideal, or over their own radio links.
    pub v2v: V2vNet,
    /// Ground truth.
    pub referee: Referee,
    /// Every injected fault, in scenario order (the radio and the UAVs apply them; the
    /// schedule tells when they start and end, and the summary what they did).
    pub faults: Vec<Fault>,
    /// The UAVs' names, relay order (for the faults' descriptions).
    pub uav_names: Vec<String>,
    /// Physical impossibilities known before the first tick ("the 1.000 kg payload is
    /// heavier than uav1 can lift …"): a failed run's reason names them.
    pub impossibilities: Vec<String>,
}

/// Where the schedule is inside a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// Between ticks: `begin_tick` is next.
    Idle,
    /// The UAVs are stepping: `uavs_done` is next.
    Uavs,
    /// The other agents are stepping: `agents_done` is next.
    Agents,
    /// The mission ended (outcome or time limit).
    Over,
}

/// The sans-IO schedule of one mission (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct Lockstep {
    clock: TickClock,
    env: Environment,
    n: usize,
    k: u64,
    stage: Stage,
    scenario: String,
    seed: u64,
    protocol: &'static str,
    estimates: Vec<OnboardEstimate>,
    contacts: Vec<PayloadContact>,
    replans: Vec<Option<ReplanReply>>,
    /// Which UAV asked each replan of the current tick's work.
    replan_uavs: Vec<usize>,
    /// Which UAV's estimator each estimator work of the current tick is.
    estimator_uavs: Vec<usize>,
    /// This tick's estimator inboxes, held from `begin_tick` to `uavs_done`.
    estimator_inbox: Vec<Vec<RadioMessage>>,
    coordinator_inbox: Vec<RadioMessage>,
    links: Vec<LinkHealth>,
    finished: Option<Outcome>,
    digests: Option<Vec<u64>>,
    /// Estimators gone after a crash without restart, by UAV.
    estimator_dead: Vec<bool>,
    /// The coordinator is gone after a crash without restart.
    coordinator_dead: bool,
    /// When the planner crashed without restart [s] (`None`: it is there); the schedule
    /// then answers every replan request itself, with a failure that says so.
    planner_dead_at_s: Option<f64>,
    /// Faults added by a test between ticks: index, and the tick that came next.
    added_faults: Vec<(usize, u64)>,
    /// The hangs of the current (or, between ticks, the last) tick: (fault, agent).
    tick_hangs: Vec<(usize, Agent)>,
    /// Answers missed by each hang fault, by fault index.
    missed: Vec<(usize, u64)>,
    /// Per UAV: its last mission-software crash fault, which its unheard messages count
    /// against.
    uav_crash_fault: Vec<Option<usize>>,
    /// Per mission-software crash fault: messages its UAV did not hear while down.
    unheard: Vec<(usize, u64)>,
}

impl Lockstep {
    /// The schedule of `n` UAVs on `clock` in `env`, starting from the estimators' initial
    /// estimates [kg]. `scenario`, `seed` and `protocol` only label the summary.
    pub fn new(
        clock: TickClock,
        env: Environment,
        initial_estimates_kg: Vec<f64>,
        scenario: String,
        seed: u64,
        protocol: &'static str,
    ) -> Lockstep {
        let n = initial_estimates_kg.len();
        Lockstep {
            clock,
            contacts: env.world.contacts(),
            env,
            n,
            k: 0,
            stage: Stage::Idle,
            scenario,
            seed,
            protocol,
            estimates: initial_estimates_kg
                .into_iter()
                .map(|payload_mass_kg| OnboardEstimate {
                    payload_mass_kg,
                    inherited_handover: None,
                    held: None,
                    disturbance_force_ned: DVec3::ZERO,
                })
                .collect(),
            replans: vec![None; n],
            replan_uavs: Vec::new(),
            estimator_uavs: Vec::new(),
            estimator_inbox: Vec::new(),
            coordinator_inbox: Vec::new(),
            links: vec![
                LinkHealth {
                    last_latency_s: f64::NAN,
                    dropped_total: 0,
                };
                n
            ],
            finished: None,
            digests: None,
            estimator_dead: vec![false; n],
            coordinator_dead: false,
            planner_dead_at_s: None,
            added_faults: Vec::new(),
            tick_hangs: Vec::new(),
            missed: Vec::new(),
            uav_crash_fault: vec![None; n],
            unheard: Vec::new(),
        }
    }

    /// Keep a digest of every tick (the agents' reports and answers, and what the
    /// environment did), for the equivalence of dispatchers ([`Lockstep::digests`]).
    pub fn keep_digests(&mut self) {
        self.digests = Some(Vec::new());
    }

    /// One digest per tick run, if [`Lockstep::keep_digests`] was called.
    pub fn digests(&self) -> Option<&[u64]> {
        self.digests.as_deref()
    }

    /// The physical world: every vehicle.
    pub fn world(&self) -> &PhysicalWorld {
        &self.env.world
    }

    /// The physical world, to fly and to lend its vehicles to their software.
    pub fn world_mut(&mut self) -> &mut PhysicalWorld {
        &mut self.env.world
    }

    /// The tick grid.
    pub fn clock(&self) -> TickClock {
        self.clock
    }

    /// The environment (radio and referee).
    pub fn environment(&self) -> &Environment {
        &self.env
    }

    /// Ticks run so far.
    pub fn ticks_run(&self) -> u64 {
        self.k
    }

    /// The outcome, once the mission has ended.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.finished.as_ref()
    }

    /// Every UAV's radio link, by UAV.
    pub fn link_health(&self) -> &[LinkHealth] {
        &self.links
    }

    /// Starts the next tick: the radio delivers what is due, and every UAV gets its input,
    /// by UAV. `None` once the mission has ended or the time limit is reached.
    pub fn begin_tick(&mut self) -> Option<Vec<UavTickInput>> {
        assert_eq!(self.stage, Stage::Idle, "begin_tick out of order");
        if self.finished.is_some() || self.k >= self.clock.max_ticks {
            self.stage = Stage::Over;
            return None;
        }
        let k = self.k;
        let delivered = self.env.radio.deliver(k);
        let steps = u64::from(self.clock.physics_steps_per_tick);
        for d in &delivered {
            let m = &d.message;
            if let Some(i) = m.to.uav_index().or(m.from.uav_index())
                && let Some(link) = self.links.get_mut(i)
            {
                // Left at the end of `sent_tick`, arrived at physics step `at_step`.
                let left = (m.sent_tick + 1) * steps;
                link.last_latency_s =
                    d.at_step.saturating_sub(left) as f64 * self.clock.physics_dt_s;
            }
        }
        let inbox = split_inbox(delivered, self.n);
        self.env
            .world
            .begin_tick(k, self.clock.time_s(k), self.clock.time_s(k + 1));
        self.estimator_inbox = inbox.estimator;
        self.coordinator_inbox = inbox.coordinator;
        let traffic = self.env.v2v.signals_for(k);
        let inputs = inbox
            .uav
            .into_iter()
            .zip(traffic)
            .enumerate()
            .map(|(i, (uav_inbox, traffic))| UavTickInput {
                k,
                inbox: uav_inbox,
                payload_estimate_kg: self.estimates[i].payload_mass_kg,
                disturbance_force_ned: self.estimates[i].disturbance_force_ned,
                inherited_handover: self.estimates[i].inherited_handover,
                contact: self.contacts[i],
                replan: self.replans[i].take(),
                traffic,
            })
            .collect();
        self.stage = Stage::Uavs;
        Some(inputs)
    }

    /// Every UAV has reported (`reports` by UAV): what the other agents must do now.
    pub fn uavs_done(&mut self, reports: &[UavTickReport]) -> AgentWork {
        assert_eq!(self.stage, Stage::Uavs, "uavs_done out of order");
        assert_eq!(reports.len(), self.n, "one report per UAV");
        debug_assert!(reports.iter().enumerate().all(|(i, r)| r.uav == i));
        self.env
            .v2v
            .broadcast(self.k, reports.iter().map(|r| r.traffic.clone()));
        for r in reports.iter().filter(|r| r.unheard > 0) {
            if let Some(fault) = self.uav_crash_fault[r.uav] {
                match self.unheard.iter_mut().find(|(i, _)| *i == fault) {
                    Some((_, n)) => *n += r.unheard as u64,
                    None => self.unheard.push((fault, r.unheard as u64)),
                }
            }
        }
        let crashes = self.crashes(self.k);
        for c in &crashes {
            if let Agent::Uav(i) = c.agent {
                self.uav_crash_fault[i] = Some(c.fault);
            }
        }
        for c in crashes.iter().filter(|c| !c.restart) {
            match c.agent {
                Agent::Estimator(i) => self.estimator_dead[i] = true,
                Agent::Coordinator => self.coordinator_dead = true,
                Agent::Planner => {
                    self.planner_dead_at_s = Some(self.env.faults[c.fault].window.start_s)
                }
                // Its actor comes back to host the plant; its mission software does not.
                Agent::Uav(_) => {}
            }
        }
        let mut replans: Vec<ReplanRequest> = reports
            .iter()
            .filter_map(|r| r.replan_request.clone())
            .collect();
        if let Some(at_s) = self.planner_dead_at_s {
            // Nobody to ask: the answer is the failure, flown (held) from the next tick.
            for r in replans.drain(..) {
                self.replans[r.leg.uav] =
                    Some(ReplanReply::Unanswered(NoPlanner::Crashed { at_s }));
            }
        }
        self.replan_uavs = replans.iter().map(|r| r.leg.uav).collect();
        // A crash ends a hang (the agent restarts, or is gone); a hang window that goes on
        // strikes the new incarnation from the next tick.
        let hangs: Vec<(usize, Agent)> = self
            .hangs(self.k)
            .into_iter()
            .filter(|(_, a)| !crashes.iter().any(|c| c.agent == *a))
            .collect();
        let hung_now: Vec<Agent> = hangs.iter().map(|&(_, a)| a).collect();
        let hung_before: Vec<Agent> = self.tick_hangs.iter().map(|&(_, a)| a).collect();
        let hangs_started = hung_now
            .iter()
            .filter(|a| !hung_before.contains(a))
            .copied()
            .collect();
        let hangs_ended = hung_before
            .into_iter()
            .filter(|a| !hung_now.contains(a))
            .collect();
        let mut estimators = Vec::new();
        for (i, inbox) in std::mem::take(&mut self.estimator_inbox)
            .into_iter()
            .enumerate()
        {
            let sample = reports[i].estimator_sample;
            if !self.estimator_dead[i] && (!inbox.is_empty() || sample.is_some()) {
                estimators.push(EstimatorWork {
                    uav: i,
                    inbox,
                    sample,
                    hung: hung_now.contains(&Agent::Estimator(i)),
                });
            }
        }
        let coordinator_hung = hung_now.contains(&Agent::Coordinator);
        let planner_hung = hung_now.contains(&Agent::Planner) && !replans.is_empty();
        self.tick_hangs = hangs;
        self.estimator_uavs = estimators.iter().map(|w| w.uav).collect();
        self.stage = Stage::Agents;
        let inbox = std::mem::take(&mut self.coordinator_inbox);
        AgentWork {
            k: self.k,
            crashes,
            coordinator_alive: !self.coordinator_dead,
            coordinator_hung: coordinator_hung && !self.coordinator_dead,
            hangs_started,
            hangs_ended,
            replans,
            planner_hung,
            estimators,
            coordinator_inbox: if self.coordinator_dead {
                Vec::new()
            } else {
                inbox
            },
        }
    }

    /// The agents have answered: the referee judges the tick from `reports` and the world's
    /// custody events, the world's contacts go to the next tick, and the radio
    /// takes the UAVs' messages (drained from `reports`) and the coordinator's.
    pub fn agents_done(&mut self, reports: &mut [UavTickReport], answers: AgentAnswers) -> TickEnd {
        assert_eq!(self.stage, Stage::Agents, "agents_done out of order");
        assert_eq!(
            answers.replans.len(),
            self.replan_uavs.len(),
            "one reply per replan"
        );
        assert_eq!(
            answers.estimates.len(),
            self.estimator_uavs.len(),
            "one estimate per estimator step"
        );
        let k = self.k;
        for (i, reply) in std::mem::take(&mut self.replan_uavs)
            .into_iter()
            .zip(answers.replans)
        {
            self.replans[i] = Some(reply.unwrap_or_else(|| {
                self.count_missed(Agent::Planner);
                ReplanReply::Unanswered(NoPlanner::Hung)
            }));
        }
        for (i, e) in std::mem::take(&mut self.estimator_uavs)
            .into_iter()
            .zip(&answers.estimates)
        {
            match e {
                Some(e) => self.estimates[i] = *e,
                None => self.count_missed(Agent::Estimator(i)),
            }
        }
        let coordinator = match answers.coordinator {
            Some(c) => c,
            None => {
                if !self.coordinator_dead {
                    self.count_missed(Agent::Coordinator);
                }
                CoordinatorOutput::default()
            }
        };
        if let Some(d) = self.digests.as_mut() {
            d.push(digest(k, reports, &coordinator, &self.estimates));
        }

        // Ground truth: what the world did to the payload, judged by the referee.
        let custody = self.env.world.take_custody_events();
        let payload = self.env.world.payload_snapshot();
        self.contacts = self.env.world.contacts();
        let sling = self.env.world.sling_trace().clone();
        self.env.referee.note_sling(sling);
        let world = &self.env.world;
        self.env
            .referee
            .note_team(world.team_traces(), world.team_figures());
        self.env.referee.step(k, reports, &custody, payload);
        for m in &coordinator.outgoing {
            if let (
                Endpoint::Estimator(_),
                RadioBody::InheritMass {
                    handover,
                    payload_mass_kg,
                },
            ) = (m.to, &m.body)
            {
                self.env.referee.note_inherited(*handover, *payload_mass_kg);
            }
        }
        // The radio, in canonical order: UAV 0..n, then the coordinator.
        let mut link_events = self.env.radio.outage_events(k);
        for r in reports.iter_mut() {
            for m in r.outgoing.drain(..) {
                self.send(k, m, &mut link_events);
            }
        }
        for m in coordinator.outgoing {
            self.send(k, m, &mut link_events);
        }
        self.finished = self.env.referee.outcome().cloned();
        self.k += 1;
        self.stage = Stage::Idle;
        TickEnd {
            k,
            link_events,
            fault_events: self.fault_events(k),
            payload,
            custody,
            finished: self.finished.clone(),
        }
    }

    fn send(&mut self, k: u64, m: RadioMessage, events: &mut Vec<LinkEvent>) {
        let Some(e) = self.env.radio.send(k, m) else {
            return;
        };
        // The radio says which link dropped a message.
        if let LinkEvent::Lost { link, .. } | LinkEvent::BlackedOut { link, .. } = e
            && let Some(l) = self.links.get_mut(link)
        {
            l.dropped_total += 1;
        }
        events.push(e);
    }
}
