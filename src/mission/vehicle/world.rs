//! The physical world the environment steps: every vehicle and the payload, flown together
//! at the physics rate through each tick, with the UAVs' flight software woken at the physics
//! steps where their radio messages arrive.
//!
//! Sans-IO like the schedule: [`PhysicalWorld::begin_tick`], then each UAV's software
//! answers [`crate::mission::FlightSoftware::begin`] with a [`Wake`] given to
//! [`PhysicalWorld::woke`]; [`PhysicalWorld::fly`] flies every body to the next step some
//! software named and says which software to wake there (`None`: the tick is flown); at the
//! end [`PhysicalWorld::take_flown`] hands each software what its vehicle's flight gave, and
//! [`PhysicalWorld::take_custody_events`] the referee what became of the payload.
//! The plain loop answers by function calls, the actor driver by messages; a vehicle is lent
//! to its software for a call ([`PhysicalWorld::lend`], [`PhysicalWorld::give_back`]).
//!
//! One physics step, every body at the same instant `t`:
//!
//! ```text
//! custody    the rules on every gripper at t (only where a gripper disagrees with custody):
//!            grips, then releases → CustodyEvents at t        (custody.rs)
//! couplings  each holder's plant load over the step (a rigid grip's share, ramped by the
//!            lift off a platform; the lift-off → an event at t)  (coupling.rs)
//! vehicles   each vehicle's step in relay order: controller, plant (fly.rs); a cable's
//!            holder's plant and the load integrated together in its body set (sling.rs),
//!            the load's lift-off → an event at t + dt
//! payload    follows its coupling, or falls under gravity; landing → an event at t + dt
//! ```
//!
//! and once more the custody rules at the tick's end, so what the software feels at the next
//! tick's start ([`PhysicalWorld::contact`]) is the state at the tick's end. Each vehicle
//! still flies one segment between two calls of its own software (its leg clock advances
//! over the segment, its attitude's trig is carried through it), so waking another UAV's
//! software in the middle changes nothing of its flight.

use super::HookedLoad;
use super::custody::GripperAt;
#[path = "team_world.rs"]
mod team_world;
use super::sling::{Sling, SlingSample, SlingTrace};
use super::{CustodyEvent, Flown, LoadBody, PayloadContact, PayloadSnapshot, Vehicle};
use crate::fault::Fault;
use crate::mission::protocol::Phase;
pub use team_world::{
    AbortResponse, AllocationPaths, ConeProgram, HOOK_RAMP_S, SHORT_PERSIST_S, STOP_S, TeamAbort,
    TeamFigures, TeamPlan,
};

/// What the software tells the world after a call: fly the vehicle on to `next_step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wake {
    /// The physics step of this tick (0-based) at which the next message arrives, where the
    /// world wakes the software again; the tick's step count if none.
    pub next_step: u32,
    /// The phase to label the recorder's samples with until then.
    pub phase: Phase,
    /// The payload-mass estimate the autopilot flies with this tick [kg].
    pub payload_estimate_kg: f64,
}

/// One vehicle's flight through the current tick.
#[derive(Debug, Clone, Default)]
struct Flight {
    /// The step its software wants to be woken at (the tick's step count: its end).
    stop: u32,
    /// Waiting for its software at the world's step (woken, not answered yet).
    waiting: bool,
    flown: Flown,
}

/// Every vehicle of the mission, in relay order, and the payload.
#[derive(Debug, Clone)]
pub struct PhysicalWorld {
    /// `None` while lent to its software.
    vehicles: Vec<Option<Box<Vehicle>>>,
    flights: Vec<Flight>,
    load: LoadBody,
    /// The cable's holder and load integrated together while a hook holds it.
    sling: Option<Sling>,
    /// The hooked load's samples of the current tick.
    sling_trace: SlingTrace,
    /// A hooked team's cables over the tick, one trace per member (seat order; empty while
    /// no team holds the load).
    team_traces: Vec<SlingTrace>,
    /// The team that carries the payload (`team_world.rs`), its hook while it holds the
    /// load, whether it has let go (it hooks once), and its figures.
    team_plan: Option<TeamPlan>,
    team_hook: Option<team_world::TeamHook>,
    team_unhooked: bool,
    team_figures: Option<TeamFigures>,
    /// The wall time of each of the team's splits, when a clock was lent
    /// ([`PhysicalWorld::set_solve_clock`]; never read by the simulation).
    allocation_times: crate::control::SolveTimes,
    /// Custody events of the current tick.
    events: Vec<CustodyEvent>,
    /// Reused per step: the grippers the custody rules see, the holders' plant loads.
    grippers: Vec<GripperAt>,
    plant_loads_kg: Vec<f64>,
    k: u64,
    /// The physics step every body has been flown to.
    at: u32,
    steps: u32,
    dt_s: f64,
    /// The tick's start and end times [s].
    t0_s: f64,
    t1_s: f64,
    /// The tick's end has been judged.
    ended: bool,
}

impl PhysicalWorld {
    /// The world of `vehicles` (relay order) and `load`, `steps_per_tick` physics steps of
    /// `dt_s` to a tick.
    pub fn new(
        vehicles: Vec<Vehicle>,
        load: LoadBody,
        steps_per_tick: u32,
        dt_s: f64,
    ) -> PhysicalWorld {
        let n = vehicles.len();
        PhysicalWorld {
            vehicles: vehicles.into_iter().map(|v| Some(Box::new(v))).collect(),
            flights: vec![Flight::default(); n],
            load,
            sling: None,
            sling_trace: SlingTrace::default(),
            team_traces: Vec::new(),
            team_plan: None,
            team_hook: None,
            team_unhooked: false,
            team_figures: None,
            allocation_times: crate::control::SolveTimes::default(),
            events: Vec::new(),
            grippers: Vec::with_capacity(n),
            plant_loads_kg: vec![0.0; n],
            k: 0,
            at: 0,
            steps: steps_per_tick,
            dt_s,
            t0_s: 0.0,
            t1_s: 0.0,
            ended: true,
        }
    }

    /// Number of vehicles.
    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// Vehicle `i` (panics while it is lent: the dispatcher gives it back first).
    pub fn vehicle(&self, i: usize) -> &Vehicle {
        self.vehicles[i].as_deref().expect("vehicle not lent")
    }

    /// Vehicle `i`, to command (panics while it is lent).
    pub fn vehicle_mut(&mut self, i: usize) -> &mut Vehicle {
        self.vehicles[i].as_deref_mut().expect("vehicle not lent")
    }

    /// Times every vehicle's controller solves and a team's splits of its load's force with
    /// the caller's `clock` (the summary's `wall.mpc_solves` and `wall.allocation_solves`;
    /// `None`: stops). Panics while a vehicle is lent.
    pub fn set_solve_clock(&mut self, clock: Option<crate::control::SolveClock>) {
        for i in 0..self.len() {
            self.vehicle_mut(i).set_solve_clock(clock);
        }
        self.allocation_times.set_clock(clock);
    }

    /// The wall time of each timed split of a team's load force, in order [µs] (empty
    /// without a clock or a team).
    pub fn allocation_solve_times_us(&self) -> &[f32] {
        self.allocation_times.solve_us()
    }

    /// The payload body and its couplings.
    pub fn load(&self) -> &LoadBody {
        &self.load
    }

    /// Where the payload is.
    pub fn payload_snapshot(&self) -> PayloadSnapshot {
        self.load.snapshot()
    }

    /// What vehicle `i`'s gripper feels of the payload now (at a tick's end: for the next
    /// tick's start).
    pub fn contact(&self, i: usize) -> PayloadContact {
        self.load.contact(i)
    }

    /// What every gripper feels now, by vehicle.
    pub fn contacts(&self) -> Vec<PayloadContact> {
        (0..self.vehicles.len()).map(|i| self.contact(i)).collect()
    }

    /// The hooked load over the tick flown (safety and the cable's figures; cleared at the
    /// next tick's start).
    pub fn sling_trace(&self) -> &SlingTrace {
        &self.sling_trace
    }

    /// A hooked team's cables over the tick, one trace per member (empty when no team held
    /// the load this tick).
    pub fn team_traces(&self) -> &[SlingTrace] {
        &self.team_traces
    }

    /// The custody events of the tick flown (in the order they happened).
    pub fn take_custody_events(&mut self) -> Vec<CustodyEvent> {
        std::mem::take(&mut self.events)
    }

    /// Lends vehicle `i` to its software (a message to its actor); [`Self::give_back`] ends
    /// the loan.
    pub fn lend(&mut self, i: usize) -> Box<Vehicle> {
        self.vehicles[i].take().expect("vehicle not lent twice")
    }

    /// Ends the loan of vehicle `i`.
    pub fn give_back(&mut self, i: usize, vehicle: Box<Vehicle>) {
        debug_assert!(self.vehicles[i].is_none(), "vehicle {i} was not lent");
        self.vehicles[i] = Some(vehicle);
    }

    /// Adds `fault` (index `index`, its stream of `seed`) to every vehicle it acts on board.
    pub fn add_fault(&mut self, index: usize, fault: &Fault, seed: u64) {
        for i in 0..self.vehicles.len() {
            self.vehicle_mut(i).add_fault(index, fault, seed);
        }
    }

    /// Collect the recorder's samples while flying (off by default).
    pub fn set_recording(&mut self, on: bool) {
        for i in 0..self.vehicles.len() {
            self.vehicle_mut(i).set_recording(on);
        }
    }

    /// Starts tick `k` (from `t0_s` to `t1_s`): every vehicle at its first step, waiting for
    /// its software's [`Wake`] from the tick's start.
    pub fn begin_tick(&mut self, k: u64, t0_s: f64, t1_s: f64) {
        self.k = k;
        self.at = 0;
        self.t0_s = t0_s;
        self.t1_s = t1_s;
        self.ended = false;
        self.sling_trace.samples.clear();
        self.sling_trace.holder = None;
        self.team_traces.clear();
        let steps = self.steps as usize;
        for f in &mut self.flights {
            *f = Flight {
                waiting: true,
                flown: Flown {
                    path_ned: Vec::with_capacity(steps),
                    ..Flown::default()
                },
                ..Flight::default()
            };
        }
    }

    /// Vehicle `i`'s software answered: fly it on to `wake.next_step`.
    pub fn woke(&mut self, i: usize, wake: Wake) {
        let f = &mut self.flights[i];
        debug_assert!(f.waiting, "uav {i} woke unasked");
        f.stop = wake.next_step.clamp(self.at, self.steps);
        f.waiting = false;
        if f.stop > self.at {
            let (k, at) = (self.k, self.at);
            self.vehicle_mut(i)
                .begin_segment(k, at, wake.payload_estimate_kg, wake.phase);
        }
    }

    /// Flies every body to the next step a software named; returns the software to wake
    /// there and the step (the lowest index first), or `None` once the whole tick is flown.
    pub fn fly(&mut self) -> Option<(usize, u32)> {
        debug_assert!(
            self.flights.iter().all(|f| !f.waiting),
            "fly before every woken software answered"
        );
        let next = self
            .flights
            .iter()
            .map(|f| f.stop)
            .min()
            .unwrap_or(self.steps);
        if next > self.at {
            self.fly_span(next);
        }
        if self.at >= self.steps {
            if !self.ended {
                self.ended = true;
                for i in 0..self.vehicles.len() {
                    let steps = self.steps;
                    self.vehicle_mut(i).end_segment(steps);
                }
                self.judge_custody(self.t1_s);
            }
            return None;
        }
        let i = self.flights.iter().position(|f| f.stop == self.at)?;
        self.flights[i].waiting = true;
        let at = self.at;
        self.vehicle_mut(i).end_segment(at);
        Some((i, at))
    }

    /// Flies every body from the current step to `to`, one physics step at a time.
    fn fly_span(&mut self, to: u32) {
        for step in self.at..to {
            let t_s = self.t0_s + f64::from(step) * self.dt_s;
            self.judge_custody(t_s);
            if !self.load.couplings().is_empty() || self.plant_loads_kg.iter().any(|&m| m != 0.0) {
                let vehicles = &self.vehicles;
                self.load.plant_loads(
                    t_s,
                    |h| vehicles[h].as_deref().expect("vehicle not lent").state(),
                    &mut self.plant_loads_kg,
                );
                for (v, &kg) in self.vehicles.iter_mut().zip(&self.plant_loads_kg) {
                    v.as_deref_mut()
                        .expect("vehicle not lent")
                        .set_plant_payload_kg(kg);
                }
            }
            let t_end_s = if step + 1 == self.steps {
                self.t1_s
            } else {
                t_s + self.dt_s
            };
            let holder = self.sling.as_ref().map(|s| s.holder);
            let team: &[usize] = match (&self.team_hook, &self.team_plan) {
                (Some(_), Some(plan)) => &plan.members,
                _ => &[],
            };
            for (i, (v, f)) in self.vehicles.iter_mut().zip(&mut self.flights).enumerate() {
                let v = v.as_deref_mut().expect("vehicle not lent");
                if team.contains(&i) {
                    // Flown with its team below.
                    continue;
                }
                if holder != Some(i) {
                    v.fly_step(step, &mut f.flown);
                    continue;
                }
                let Some(sling) = self.sling.as_mut() else {
                    continue;
                };
                // Parked (not integrated): the load waits with it.
                if let Some(input) = v.control_for_plant(step, &mut f.flown) {
                    let out = sling.step(self.dt_s, &input, self.load.world());
                    v.set_hooked_load(Some(HookedLoad {
                        load_ned: out.load_ned,
                        load_velocity_ned: out.load_velocity_ned,
                        resting: sling.supported(),
                        tension_n: out.tension_n,
                        taut: out.taut,
                        team: None,
                    }));
                    v.accept_plant_step(step, out.state, &mut f.flown);
                    self.sling_trace.holder = Some(i);
                    self.sling_trace.load_radius_m = sling.radius_m();
                    self.sling_trace.samples.push(SlingSample {
                        step: step + 1,
                        holder_ned: out.state.position_ned,
                        load_ned: out.load_ned,
                        tension_n: out.tension_n,
                        taut: out.taut,
                        resting: sling.supported(),
                    });
                    self.load.follow_sling(
                        t_end_s,
                        out.load_ned,
                        out.load_velocity_ned,
                        sling.supported(),
                        out.lifted_off,
                    );
                }
            }
            if self.team_hook.is_some() {
                self.fly_team_step(step, t_s, t_end_s);
            }
            let vehicles = &self.vehicles;
            self.load.follow(self.dt_s, t_end_s, |h| {
                vehicles[h].as_deref().expect("vehicle not lent").state()
            });
            self.events.extend(self.load.take_events());
        }
        self.at = to;
    }

    /// The custody rules at `t_s`, on every gripper as it is then (only when some gripper
    /// disagrees with custody).
    fn judge_custody(&mut self, t_s: f64) {
        if self.team_plan.is_some() {
            self.sync_team(t_s);
        }
        // A team's members hook by the team's rules (`team_world.rs`), not these.
        let any = self.vehicles.iter().enumerate().any(|(i, v)| {
            let v = v.as_deref().expect("vehicle not lent");
            !self.is_team_member(i) && self.load.may_change(i, v.gripper_closed())
        });
        if !any {
            return;
        }
        self.grippers.clear();
        let plan = self.team_plan.as_ref();
        self.grippers
            .extend(self.vehicles.iter().enumerate().map(|(i, v)| {
                let v = v.as_deref().expect("vehicle not lent");
                let member = plan.is_some_and(|p| p.members.contains(&i));
                GripperAt {
                    position_ned: v.state().position_ned,
                    velocity_ned: v.state().velocity_ned,
                    closed: v.gripper_closed() && !member,
                }
            }));
        self.load.judge(t_s, &self.grippers);
        self.events.extend(self.load.take_events());
        self.sync_sling();
    }

    /// A hook that closed gets its body set (the holder's plant and the load, from their
    /// states now); one that opened loses it.
    fn sync_sling(&mut self) {
        let holder = self.load.cable_holder();
        if self.sling.as_ref().map(|s| s.holder) == holder {
            return;
        }
        if let Some(old) = self.sling.take()
            && let Some(v) = self.vehicles[old.holder].as_deref_mut()
        {
            // Unhooked: nothing hangs from it any more.
            v.set_hooked_load(None);
        }
        let (Some(h), Some((length_m, radius_m))) = (holder, self.load.cable()) else {
            return;
        };
        let v = self.vehicles[h].as_deref().expect("vehicle not lent");
        let p = self.load.payload();
        let supported = p.state == crate::dynamics::payload::PayloadState::Resting;
        let hooked = Sling::hook(
            h,
            v.plant_params(),
            *v.state(),
            p.mass_kg,
            p.position_ned,
            p.velocity_ned,
            supported,
            length_m,
            radius_m,
            self.load.drag_kg_m(),
        );
        // The hook closes only within the cable's length (custody.rs), so the set is valid.
        debug_assert!(hooked.is_ok(), "{hooked:?}");
        self.sling = hooked.ok();
    }

    /// What vehicle `i`'s flight through the tick gave (its path, recorder samples).
    pub fn take_flown(&mut self, i: usize) -> Flown {
        debug_assert_eq!(self.at, self.steps, "uav {i} has not flown the tick");
        std::mem::take(&mut self.flights[i].flown)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::planner::{Leg, MissionPlanner};
    use crate::mission::setup::MissionSetup;

    /// The paper mission's two vehicles, both started on their first leg.
    fn two_flying() -> PhysicalWorld {
        let setup = MissionSetup::paper();
        let plan = MissionPlanner::new(&setup)
            .expect("paper setup")
            .plan_all()
            .expect("plans");
        let clock = setup.tick_clock().expect("clock");
        let vehicles = plan
            .legs
            .into_iter()
            .enumerate()
            .map(|(i, legs)| Vehicle::new(&setup, i, legs, clock).expect("vehicle"))
            .collect();
        let mut world = PhysicalWorld::new(
            vehicles,
            LoadBody::new(&setup),
            clock.physics_steps_per_tick,
            clock.physics_dt_s,
        );
        for i in 0..world.len() {
            world.vehicle_mut(i).start_leg(Leg::ToPickup);
        }
        world
    }

    fn wake(next_step: u32) -> Wake {
        Wake {
            next_step,
            phase: Phase::Takeoff,
            payload_estimate_kg: 0.0,
        }
    }

    #[test]
    fn the_world_wakes_each_software_at_its_own_step_earliest_first_and_flies_the_whole_tick() {
        let mut world = two_flying();
        let steps = 50;
        world.begin_tick(0, 0.0, 0.05);
        world.woke(0, wake(30));
        world.woke(1, wake(10));
        let mut wakes = Vec::new();
        while let Some((i, step)) = world.fly() {
            wakes.push((i, step));
            // Vehicle 0 is woken at 30 and then at 40; vehicle 1 at 10 only.
            let next = if (i, step) == (0, 30) { 40 } else { steps };
            world.woke(i, wake(next));
        }
        assert_eq!(wakes, [(1, 10), (0, 30), (0, 40)]);
        for i in 0..2 {
            let flown = world.take_flown(i);
            assert_eq!(flown.path_ned.len(), steps as usize, "vehicle {i}");
            assert_eq!(
                flown.path_ned.last(),
                Some(&world.vehicle(i).state().position_ned)
            );
        }
    }

    #[test]
    fn every_body_waits_at_a_wake_step_until_the_woken_software_answers() {
        let mut world = two_flying();
        world.begin_tick(0, 0.0, 0.05);
        world.woke(0, wake(50));
        world.woke(1, wake(20));
        assert_eq!(world.fly(), Some((1, 20)));
        // Both vehicles stand at step 20 while UAV 1's software decides.
        let at_20 = world.vehicle(1).state().position_ned;
        for i in 0..2 {
            assert_eq!(world.flights[i].flown.path_ned.len(), 20, "vehicle {i}");
        }
        assert_eq!(world.flights[1].flown.path_ned.last(), Some(&at_20));
        world.woke(1, wake(50));
        assert_eq!(world.fly(), None);
        assert_eq!(world.take_flown(1).path_ned.len(), 50);
        assert_ne!(world.vehicle(1).state().position_ned, at_20);
    }

    #[test]
    fn waking_another_software_mid_tick_leaves_a_vehicle_s_flight_bit_for_bit_the_same() {
        // Vehicle 0 flown through the tick with vehicle 1 woken at 10, 20 and 35, and alone.
        let mut split = two_flying();
        let mut whole = two_flying();
        split.begin_tick(0, 0.0, 0.05);
        split.woke(0, wake(50));
        split.woke(1, wake(10));
        while let Some((i, step)) = split.fly() {
            let next = match step {
                10 => 20,
                20 => 35,
                _ => 50,
            };
            split.woke(i, wake(next));
        }
        whole.begin_tick(0, 0.0, 0.05);
        whole.woke(0, wake(50));
        whole.woke(1, wake(50));
        assert_eq!(whole.fly(), None);
        assert_eq!(split.take_flown(0).path_ned, whole.take_flown(0).path_ned);
        assert_eq!(
            split.vehicle(0).leg_clock_s(),
            whole.vehicle(0).leg_clock_s()
        );
    }
}
