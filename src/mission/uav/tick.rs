//! The software's part of a tick, in three calls around the world's physics: [`begin`] at
//! the tick's start, [`wake`] at each physics step where a radio message arrives, [`end`] at
//! the tick's end. Between them the environment flies the vehicle
//! ([`crate::mission::PhysicalWorld`]) up to the step the last call named.
//!
//! [`begin`]: FlightSoftware::begin
//! [`wake`]: FlightSoftware::wake
//! [`end`]: FlightSoftware::end

use super::*;

/// What the software keeps from a tick's start to its end.
#[derive(Debug, Clone)]
pub(super) struct TickWork {
    input: UavTickInput,
    t0: f64,
    /// Its radio is off this tick (silent, or the software is down).
    silent: bool,
    /// The software is down this tick (a crash, not rebooted yet).
    down: bool,
    /// The first inbox message not applied yet.
    next: usize,
    events: Vec<UavEvent>,
    replan_request: Option<ReplanRequest>,
}

impl FlightSoftware {
    /// The physics step of tick `k` before which delivery `d` is applied (0: at the start).
    fn step_of(&self, k: u64, d: &Delivery) -> u32 {
        let steps = self.clock.physics_steps_per_tick;
        let first_step = k * u64::from(steps);
        d.at_step
            .saturating_sub(first_step)
            .min(u64::from(steps - 1)) as u32
    }

    /// Applies the messages of `work`'s inbox that arrive at `step`; returns the step of the
    /// next arrival (the tick's end if none). A silent UAV hears nothing.
    fn apply_arrivals(&mut self, v: &mut Vehicle, work: &mut TickWork, step: u32) -> u32 {
        let steps = self.clock.physics_steps_per_tick;
        if work.silent {
            return steps;
        }
        let k = work.input.k;
        while let Some(d) = work.input.inbox.get(work.next) {
            // Those due by `step` (the inbox is in arrival order; `<=` so a wake always moves on).
            if self.step_of(k, d) > step {
                break;
            }
            self.apply(v, &d.message, work.t0);
            work.next += 1;
        }
        work.input
            .inbox
            .get(work.next)
            .map_or(steps, |d| self.step_of(k, d))
    }

    /// The start of tick `input.k`: what the UAV feels and was told, then its decisions
    /// (from the last tick's information) and the way ahead. A silent UAV hears nothing and
    /// decides nothing; its autopilot holds the reference where the leg clock ramps to a stop.
    pub fn begin(&mut self, v: &mut Vehicle, input: UavTickInput) -> Wake {
        let k = input.k;
        let t0 = self.clock.time_s(k);
        let mut events = Vec::new();
        let down = self.software_down(t0, &mut events);
        let silent = v.radio_silent(t0) || down;
        if silent != self.silenced {
            self.silenced = silent;
            // Silence (or a crash) stops the leg clock at once; what was queued is void.
            self.promised.clear();
            let target = if silent { 0.0 } else { 1.0 };
            let from = v.speed().sample(t0).s;
            v.retarget_speed(t0, target, HOLD_RAMP_S * (target - from).abs().max(1.0));
        }
        let mut work = TickWork {
            input,
            t0,
            silent,
            down,
            next: 0,
            events,
            replan_request: None,
        };
        let next_step = self.apply_arrivals(v, &mut work, 0);
        let contact = work.input.contact;
        if contact.attached && !self.attached {
            work.events.push(UavEvent::Attached {
                time_s: t0,
                position_ned: v.state().position_ned,
            });
        }
        if contact.attached && contact.shared {
            // The take pause counts from when this UAV carries alone: a mid-air receiver
            // stays at its meeting point until the giver has let go.
            self.pause_until_s = f64::INFINITY;
        } else if contact.attached && (!self.attached || self.pause_until_s.is_infinite()) {
            self.pause_until_s = t0 + self.role.pause_s;
        }
        self.attached = contact.attached;
        let shared = contact.attached && contact.shared;
        if !shared {
            self.shared_since_s = None;
        } else if !self.shared {
            self.shared_since_s = Some(t0);
        }
        self.shared = shared;
        if self.keeps_promises() && !silent {
            if self.top_speed_m_s == 0.0 {
                self.top_speed_m_s = crate::mission::traffic::top_speed_m_s(v.legs());
            }
            self.keep_promises(v, t0);
        }
        if let Some(reply) = work.input.replan.take() {
            self.take_replan(v, &reply, t0, &work.input.traffic, &mut work.events);
        }
        let estimate_kg = work.input.payload_estimate_kg;
        if !silent {
            self.decide(v, t0, estimate_kg, &mut work.events);
        }
        let deconflicting = self.traffic_rules.is_some() && work.input.traffic.len() > 1;
        if !silent
            && (!self.world.moving().is_empty() || deconflicting)
            && v.leg().is_some()
            && k.is_multiple_of(self.mover_check_every_ticks)
        {
            self.check_way(v, t0, &work.input.traffic, &mut work.events);
            work.replan_request = self.replan_request(v, t0, &work.input.traffic);
        }
        v.set_disturbance_force(work.input.disturbance_force_ned);
        self.work = Some(Box::new(work));
        Wake {
            next_step,
            phase: self.phase,
            payload_estimate_kg: estimate_kg,
        }
    }

    /// The world has flown the vehicle to physics step `step` of this tick, where a message
    /// arrives: applies it (and any other arriving there) and decides again.
    pub fn wake(&mut self, v: &mut Vehicle, step: u32) -> Wake {
        let mut work = self.work.take().expect("wake inside a tick begun");
        let t = work.t0 + f64::from(step) * self.clock.physics_dt_s;
        let next_step = self.apply_arrivals(v, &mut work, step);
        let estimate_kg = work.input.payload_estimate_kg;
        if !work.silent {
            self.decide(v, t, estimate_kg, &mut work.events);
        }
        self.work = Some(work);
        Wake {
            next_step,
            phase: self.phase,
            payload_estimate_kg: estimate_kg,
        }
    }

    /// The end of the tick, the vehicle flown to it (`flown`: what the world kept of its
    /// flight): the phase from the leg clock, what the sensors say, the radio's messages out
    /// and the report.
    pub fn end(&mut self, v: &mut Vehicle, flown: Flown) -> UavTickReport {
        let work = *self.work.take().expect("end of a tick begun");
        let TickWork {
            input,
            down,
            mut events,
            replan_request,
            ..
        } = work;
        let k = input.k;
        let t1 = self.clock.time_s(k + 1);
        self.update_phase(v, t1, &mut events);
        let mut record_samples = flown.record_samples;
        if let Some(last) = record_samples.last_mut()
            && (last.time_s - t1).abs() < 0.5 * self.clock.physics_dt_s
        {
            last.phase = self.phase;
        }

        let reference = v.reference_at(v.leg_clock_s(), t1);
        let position_error_m = reference.position_ned.distance(v.state().position_ned);
        let me = Endpoint::Uav(self.index);
        for e in &events {
            self.progress.record(e);
        }
        self.progress.inherited_handover = input.inherited_handover;
        // What the UAV measures of itself (the truth without a sensor fault).
        let measured = v.sense(t1);
        let telemetry = Telemetry {
            time_s: t1,
            position_ned: measured.position_ned,
            velocity_ned: measured.velocity_ned,
            phase: self.phase,
            attached: self.attached,
            payload_estimate_kg: input.payload_estimate_kg,
            progress: self.progress,
        };
        // Events first: on a link without jitter the coordinator hears an event as itself, and
        // the telemetry of the same tick only repeats it.
        // A silent UAV's messages are dropped by the radio (its link is blacked out); mission
        // software that is down sends nothing (its flight log, `progress`, keeps the events).
        let mut outgoing: Vec<RadioMessage> = events
            .iter()
            .map(|&e| RadioMessage {
                from: me,
                to: Endpoint::Coordinator,
                sent_tick: k,
                body: RadioBody::Event(e),
            })
            .collect();
        outgoing.push(RadioMessage {
            from: me,
            to: Endpoint::Coordinator,
            sent_tick: k,
            body: RadioBody::Telemetry(telemetry),
        });
        let unheard = if down {
            outgoing.clear();
            input.inbox.len()
        } else {
            0
        };
        let estimator_sample = (k + 1)
            .is_multiple_of(self.clock.estimator_every_ticks)
            .then(|| EstimatorSample {
                k,
                time_s: t1,
                attached: self.attached,
                input: v.estimator_input(t1, &measured),
            });
        UavTickReport {
            uav: self.index,
            k,
            time_s: t1,
            state: *v.state(),
            reference,
            phase: self.phase,
            gripper_closed: v.gripper_closed(),
            attached: self.attached,
            payload_estimate_kg: input.payload_estimate_kg,
            position_error_m,
            attitude_error_rpy: v.attitude_error_rpy(),
            holding: self.holding,
            traffic: self.traffic_signal(v, t1),
            outgoing,
            events,
            estimator_sample,
            replan_request,
            record_samples,
            path_ned: flown.path_ned,
            unheard,
            control: v.control_figures(),
            jerk_sq_integral_m2_s5: v.jerk_sq_integral_m2_s5(),
            jerk_sq_at_software_calls_m2_s5: v.jerk_sq_at_software_calls_m2_s5(),
        }
    }
}
