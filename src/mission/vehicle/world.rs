//! The physical world the environment steps: every vehicle, flown at the physics rate
//! through each tick, with the UAVs' flight software woken at the physics steps where their
//! radio messages arrive.
//!
//! Sans-IO like the schedule: [`PhysicalWorld::begin_tick`], then each UAV's software
//! answers [`crate::mission::FlightSoftware::begin`] with a [`Wake`] given to
//! [`PhysicalWorld::woke`]; [`PhysicalWorld::fly`] flies every vehicle to the step its
//! software named and says which software to wake next (`None`: the tick is flown); at the
//! end [`PhysicalWorld::take_flown`] hands each software what its vehicle's flight gave.
//! The plain loop answers by function calls, the actor driver by messages; a vehicle is lent
//! to its software for a call ([`PhysicalWorld::lend`], [`PhysicalWorld::give_back`]).
//!
//! Each vehicle is flown segment by segment between its own software's wake-ups: no coupling
//! ties two vehicles yet (the grip couples a vehicle and the payload, whose mass the referee
//! hands each holder through [`Vehicle::set_load`]), so flying one after another is exactly
//! flying them together. A coupling between bodies (a cable, several UAVs on one load) goes
//! here, as one more kind stepped by [`PhysicalWorld::fly`]; it will have to fly the coupled
//! vehicles over the same segments.

use super::{Flown, Vehicle};
use crate::fault::Fault;
use crate::mission::protocol::Phase;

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
    /// The physics step it has been flown to.
    at: u32,
    /// The step its software wants to be woken at (the tick's step count: its end).
    stop: u32,
    /// Waiting for its software at `stop` (woken, not answered yet).
    waiting: bool,
    phase: Option<Phase>,
    payload_estimate_kg: f64,
    flown: Flown,
}

/// Every vehicle of the mission, in relay order.
#[derive(Debug, Clone)]
pub struct PhysicalWorld {
    /// `None` while lent to its software.
    vehicles: Vec<Option<Box<Vehicle>>>,
    flights: Vec<Flight>,
    k: u64,
    steps: u32,
}

impl PhysicalWorld {
    /// The world of `vehicles` (relay order), `steps_per_tick` physics steps to a tick.
    pub fn new(vehicles: Vec<Vehicle>, steps_per_tick: u32) -> PhysicalWorld {
        let n = vehicles.len();
        PhysicalWorld {
            vehicles: vehicles.into_iter().map(|v| Some(Box::new(v))).collect(),
            flights: vec![Flight::default(); n],
            k: 0,
            steps: steps_per_tick,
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

    /// Starts tick `k`: every vehicle at its first step, waiting for its software's
    /// [`Wake`] from the tick's start.
    pub fn begin_tick(&mut self, k: u64) {
        self.k = k;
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
        f.stop = wake.next_step.clamp(f.at, self.steps);
        f.phase = Some(wake.phase);
        f.payload_estimate_kg = wake.payload_estimate_kg;
        f.waiting = false;
    }

    /// Flies every vehicle to the step its software named; returns the software to wake next
    /// and the step (the earliest, then the lowest index), or `None` once every vehicle has
    /// flown the whole tick.
    pub fn fly(&mut self) -> Option<(usize, u32)> {
        for (i, f) in self.flights.iter_mut().enumerate() {
            if f.waiting || f.at >= f.stop {
                continue;
            }
            let v = self.vehicles[i].as_deref_mut().expect("vehicle not lent");
            let phase = f.phase.unwrap_or(Phase::Idle);
            v.fly(
                self.k,
                f.at..f.stop,
                f.payload_estimate_kg,
                phase,
                &mut f.flown,
            );
            f.at = f.stop;
        }
        let next = self
            .flights
            .iter()
            .enumerate()
            .filter(|(_, f)| !f.waiting && f.stop < self.steps)
            .min_by_key(|&(i, f)| (f.stop, i))
            .map(|(i, f)| (i, f.stop));
        if let Some((i, _)) = next {
            self.flights[i].waiting = true;
        }
        next
    }

    /// What vehicle `i`'s flight through the tick gave (its path, recorder samples, lift-off).
    pub fn take_flown(&mut self, i: usize) -> Flown {
        debug_assert_eq!(
            self.flights[i].at, self.steps,
            "uav {i} has not flown the tick"
        );
        std::mem::take(&mut self.flights[i].flown)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::clock::TickClock;
    use crate::mission::planner::{Leg, MissionPlanner};
    use crate::mission::setup::MissionSetup;

    /// The paper mission's two vehicles, both started on their first leg.
    fn two_flying() -> PhysicalWorld {
        let setup = MissionSetup::paper();
        let plan = MissionPlanner::new(&setup)
            .expect("paper setup")
            .plan_all()
            .expect("plans");
        let clock = TickClock::new(
            setup.lockstep_s,
            setup.physics_rate_hz,
            setup.control_rate_hz,
            setup.uavs[0].estimator.sample_time_s,
            setup.record_rate_hz,
            setup.time_limit_s,
        )
        .expect("clock");
        let vehicles = plan
            .legs
            .into_iter()
            .enumerate()
            .map(|(i, legs)| Vehicle::new(&setup, i, legs, clock).expect("vehicle"))
            .collect();
        let mut world = PhysicalWorld::new(vehicles, clock.physics_steps_per_tick);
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
        world.begin_tick(0);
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
    fn a_vehicle_waits_at_its_wake_step_until_its_software_answers() {
        let mut world = two_flying();
        world.begin_tick(0);
        world.woke(0, wake(50));
        world.woke(1, wake(20));
        assert_eq!(world.fly(), Some((1, 20)));
        // Not answered: vehicle 0 finishes the tick, vehicle 1 stays at step 20.
        assert_eq!(world.fly(), None);
        let at_20 = world.vehicle(1).state().position_ned;
        assert_eq!(world.flights[1].flown.path_ned.len(), 20);
        assert_eq!(world.flights[1].flown.path_ned.last(), Some(&at_20));
        world.woke(1, wake(50));
        assert_eq!(world.fly(), None);
        assert_eq!(world.take_flown(1).path_ned.len(), 50);
        assert_ne!(world.vehicle(1).state().position_ned, at_20);
    }
}
