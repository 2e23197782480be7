//! Flying a span of physics steps: the leg clock, the reference, parking, and the plant
//! integrated with the controller in the loop.

use super::*;
use crate::control::{PreviewRequest, ReferencePreview};
use crate::dynamics::{self, Disturbance};
use crate::mission::time_scaling::scale_reference;

impl Vehicle {
    /// Where the leg clock may not pass (end of leg, or the standoff gate).
    pub fn clock_limit_s(&self, leg: Leg) -> f64 {
        if leg == Leg::ToPickup && self.gate_closed {
            self.legs[0].final_approach_start_s()
        } else {
            self.legs[leg.index()].duration_s()
        }
    }

    /// The reference at leg-clock reading `leg_clock_s` and time `t_s` (for the speed factor).
    pub fn reference_at(&self, leg_clock_s: f64, t_s: f64) -> ReferenceSample {
        match self.leg {
            None => ReferenceSample::hold(self.home_ned),
            Some(_) if self.landing => ReferenceSample::hold(self.home_ned),
            Some(leg) => {
                let sample = self.legs[leg.index()].trajectory.at(leg_clock_s);
                scale_reference(&sample, self.speed.sample(t_s))
            }
        }
    }

    /// The controller's preview: `request.samples` references `request.step_s` apart from
    /// `now` (at `elapsed_s` into the segment that started at `t0`), on the leg clock as its
    /// speed factor will advance it, stopped at `limit` like the clock itself.
    fn fill_preview(
        &self,
        buffer: &mut Vec<ReferenceSample>,
        now: ReferenceSample,
        request: PreviewRequest,
        t0: f64,
        elapsed_s: f64,
        limit: f64,
    ) {
        buffer.clear();
        buffer.push(now);
        for k in 1..request.samples {
            let ahead_s = elapsed_s + k as f64 * request.step_s;
            let tau = (self.leg_clock_s + self.speed.advance(t0, ahead_s)).clamp(0.0, limit);
            buffer.push(self.reference_at(tau, t0 + ahead_s));
        }
    }

    /// Whether the vehicle is parked this tick (parking it once it has landed and touched
    /// down). A parked vehicle stands on its pad with the motors off and is not integrated:
    /// before it departs (its state is then exactly the initial hover at home, and its
    /// controller is reset at take-off, so skipping the idle ticks changes nothing) and once
    /// it has landed and touched down: its centre within [`TOUCHDOWN_HEIGHT_M`] of home's
    /// height, moving up or down slower than [`TOUCHDOWN_SINK_M_S`], over the pad
    /// ([`PAD_RADIUS_M`]). It then stands where it touched down, level. (A UAV that had to
    /// hold home to the millimetre before its motors stopped would never stop under gusts or
    /// sensor noise: it would hover on over its pad for the rest of the run, blown about.) An
    /// idle UAV costs nothing then: in paper-test1 UAVs wait or stand landed for about a
    /// third of the run.
    fn update_parking(&mut self) -> bool {
        if self.leg.is_none() {
            return true;
        }
        if self.landing && !self.parked_after_landing {
            let s = &self.state;
            let off = s.position_ned - self.home_ned;
            let touched_down = off.z.abs() <= TOUCHDOWN_HEIGHT_M
                && s.velocity_ned.z.abs() <= TOUCHDOWN_SINK_M_S
                && off.truncate().length() <= PAD_RADIUS_M;
            if touched_down {
                // Motors off on the pad: it stands still, level, heading kept.
                self.state.velocity_ned = DVec3::ZERO;
                self.state.attitude_rate = DVec3::ZERO;
                self.state.attitude_rpy.x = 0.0;
                self.state.attitude_rpy.y = 0.0;
                self.parked_after_landing = true;
            }
        }
        self.parked_after_landing
    }

    /// Opens a segment of tick `k` at physics step `start` (the tick's start or a wake-up of
    /// its software): the controller flies with the vehicle's mass plus
    /// `payload_estimate_kg`, and the recorder's samples are labelled `phase`. The world then
    /// flies it step by step ([`Vehicle::fly_step`]) up to the segment's end
    /// ([`Vehicle::end_segment`]).
    pub fn begin_segment(&mut self, k: u64, start: u32, payload_estimate_kg: f64, phase: Phase) {
        let dt = self.clock.physics_dt_s;
        let parked = self.update_parking();
        self.segment = Some(Segment {
            k,
            start,
            // Segment start; the leg clock below advances from it.
            t0: self.clock.time_s(k) + f64::from(start) * dt,
            limit: self.leg.map_or(0.0, |l| self.clock_limit_s(l)),
            payload_estimate_kg,
            phase,
            parked,
            // The attitude's sines and cosines, carried from step to step by angle addition
            // and shared with the controller; computed afresh once per segment.
            trig: dynamics::rpy::Trig::new(self.state.attitude_rpy),
        });
    }

    /// Flies physics step `i` of the open segment: the controller (at its rate), then the
    /// plant carrying the payload mass the world's couplings gave
    /// ([`Vehicle::set_plant_payload_kg`]); appends the new position and a recorder's sample
    /// that falls there (when recording) to `flown`.
    pub fn fly_step(&mut self, i: u32, flown: &mut Flown) {
        let Some(mut seg) = self.control_step(i, flown) else {
            return;
        };
        let dt = self.clock.physics_dt_s;
        let elapsed = |step: u32| f64::from(step - seg.start) * dt;
        let t0 = seg.t0;
        let plant_mass_kg = self.params.mass_kg + self.plant_payload_kg;
        (self.state, seg.trig) = if self.faults.is_empty() {
            dynamics::step_carrying_trig(
                &self.params,
                plant_mass_kg,
                &self.state,
                &seg.trig,
                &self.command,
                &Disturbance::default(),
                dt,
            )
        } else {
            self.faulty_step(t0 + elapsed(i), dt, plant_mass_kg, &seg.trig)
        };
        self.after_step(seg, i, flown);
    }

    /// Physics step `i` of the open segment up to the plant: the controller at its rate.
    /// Returns the segment (taken out) when the plant is to be integrated, `None` when parked
    /// (the recorder's sample is then taken and the segment put back).
    fn control_step(&mut self, i: u32, flown: &mut Flown) -> Option<Segment> {
        let Some(seg) = self.segment.take() else {
            debug_assert!(false, "fly_step outside a segment");
            return None;
        };
        let dt = self.clock.physics_dt_s;
        let elapsed = |step: u32| f64::from(step - seg.start) * dt;
        if seg.parked {
            if self.recording && self.clock.records_after_step(seg.k, i + 1) {
                let sample = self.record_sample(&seg, elapsed(i + 1));
                flown.record_samples.push(sample);
            }
            self.segment = Some(seg);
            return None;
        }
        let t0 = seg.t0;
        let limit = seg.limit;
        if i.is_multiple_of(self.clock.control_every_steps) {
            let control_dt = dt * self.clock.control_every_steps as f64;
            let elapsed_s = elapsed(i);
            let t_s = t0 + elapsed_s;
            // A team member flies its team's reference with its own mass (the cable's pull is
            // fed forward in the reference's acceleration), without a preview.
            let (reference, mass_estimate_kg) = match self.team_reference {
                Some(r) => (r, self.params.mass_kg),
                None => {
                    let tau =
                        (self.leg_clock_s + self.speed.advance(t0, elapsed_s)).clamp(0.0, limit);
                    let payload_kg = if self.team_member {
                        0.0
                    } else {
                        seg.payload_estimate_kg
                    };
                    let reference = self.reference_at(tau, t0 + elapsed_s);
                    // Its slung load's swing damped, while it hangs in the air.
                    let reference = match (&mut self.swing_damping, &self.hooked_load) {
                        (Some(damping), Some(load)) => {
                            damping.shape(reference, &self.state, load, payload_kg)
                        }
                        _ => reference,
                    };
                    (reference, self.params.mass_kg + payload_kg)
                }
            };
            let request = self.controller.preview_request();
            let mut buffer = std::mem::take(&mut self.preview);
            let preview = if request.samples > 1 && self.team_reference.is_none() {
                self.fill_preview(&mut buffer, reference, request, t0, elapsed_s, limit);
                ReferencePreview::new(&buffer, request.step_s)
                    .unwrap_or(ReferencePreview::now_only(&reference))
            } else {
                ReferencePreview::now_only(&reference)
            };
            self.command = if self.faults.sensing_faulty(t_s) {
                // The controller reads what the sensors say, not the truth.
                let measured = self.faults.measure(t_s, &self.state);
                self.controller
                    .update_previewed(&preview, &measured, mass_estimate_kg, control_dt)
            } else {
                self.controller.update_with_trig(
                    &preview,
                    &self.state,
                    &seg.trig,
                    mass_estimate_kg,
                    control_dt,
                )
            };
            self.preview = buffer;
        }
        Some(seg)
    }

    /// The end of physics step `i`: the new position and a recorder's sample that falls
    /// there (when recording) to `flown`; the segment put back.
    fn after_step(&mut self, seg: Segment, i: u32, flown: &mut Flown) {
        let dt = self.clock.physics_dt_s;
        let elapsed = |step: u32| f64::from(step - seg.start) * dt;
        flown.path_ned.push(self.state.position_ned);
        let step = seg.k * u64::from(self.clock.physics_steps_per_tick) + u64::from(i) + 1;
        self.jerk.record(
            step,
            self.state.velocity_ned,
            self.plant_payload_kg,
            i == seg.start,
        );
        if self.recording && self.clock.records_after_step(seg.k, i + 1) {
            let sample = self.record_sample(&seg, elapsed(i + 1));
            flown.record_samples.push(sample);
        }
        self.segment = Some(seg);
    }

    /// Physics step `i` of a vehicle whose plant the world integrates with others (a cable's
    /// holder, in a [`crate::physics::BodySet`]): the controller at its rate; returns what to
    /// hold over the step (the rotor command, the airframe's external wrench: its faults'
    /// wind drag, and rotors delivering only their effectiveness' share of the clamped
    /// command; the air its load flies in), `None` when parked (nothing to integrate).
    /// [`Vehicle::accept_plant_step`] then takes the integrated state.
    pub(super) fn control_for_plant(&mut self, i: u32, flown: &mut Flown) -> Option<PlantInput> {
        let seg = self.control_step(i, flown)?;
        let dt = self.clock.physics_dt_s;
        let t_s = seg.t0 + f64::from(i - seg.start) * dt;
        self.segment = Some(seg);
        if self.faults.is_empty() {
            return Some(PlantInput::calm(self.command));
        }
        let (wind_force_ned, air_ned) =
            self.faults
                .wind_force_and_air_ned(t_s, dt, self.state.velocity_ned);
        let disturbance = Disturbance {
            force_ned_n: wind_force_ned,
            torque_body_nm: DVec3::ZERO,
        };
        let e = self.faults.effectiveness(t_s);
        let command = if e < 1.0 {
            let c = self.params.clamp_command(&self.command_under_loss(e));
            ActuatorCommand {
                thrust_n: c.thrust_n * e,
                torque_body_nm: c.torque_body_nm * e,
            }
        } else {
            self.command
        };
        Some(PlantInput {
            command,
            disturbance,
            air_ned,
        })
    }

    /// Ends physics step `i` of [`Vehicle::control_for_plant`] with the plant's `state` at
    /// its end (its attitude's trig computed afresh).
    pub(super) fn accept_plant_step(&mut self, i: u32, state: QuadState, flown: &mut Flown) {
        let Some(mut seg) = self.segment.take() else {
            debug_assert!(false, "accept_plant_step outside a segment");
            return;
        };
        self.state = state;
        seg.trig = dynamics::rpy::Trig::new(state.attitude_rpy);
        self.after_step(seg, i, flown);
    }

    /// Its leg and the leg clock's reading after physics step `i` of the open segment (as the
    /// controller reads it; the reading at the segment's start outside one, and `None` with
    /// no leg or landing) [s]: a team's leader times its team's load reference by it.
    pub(super) fn leg_clock_at_step(&self, i: u32) -> Option<(Leg, f64)> {
        let leg = self.leg.filter(|_| !self.landing)?;
        let Some(seg) = self.segment.as_ref().filter(|s| !s.parked) else {
            return Some((leg, self.leg_clock_s));
        };
        let elapsed_s = f64::from(i.saturating_sub(seg.start)) * self.clock.physics_dt_s;
        let tau = (self.leg_clock_s + self.speed.advance(seg.t0, elapsed_s)).clamp(0.0, seg.limit);
        Some((leg, tau))
    }

    /// What its software commands its rotors under a loss leaving them `e` of their
    /// effectiveness: its controller's command, scaled up by `1 / e` when it knows of the loss
    /// ([`Vehicle::compensates_thrust_loss`]; the rotors' limits still clamp it).
    fn command_under_loss(&self, e: f64) -> ActuatorCommand {
        if self.compensates_thrust_loss() && e > 0.0 {
            ActuatorCommand {
                thrust_n: self.command.thrust_n / e,
                torque_body_nm: self.command.torque_body_nm / e,
            }
        } else {
            self.command
        }
    }

    /// Whether its commands make up for a thrust loss: a team member's, whose team is told
    /// each member's available thrust (an ideal fault detection, as the team's controller
    /// flies on the load's true state), for the whole mission.
    pub(super) fn compensates_thrust_loss(&self) -> bool {
        self.team_member
    }

    /// The largest thrust its rotors deliver at `t_s`: `max_thrust_n` less a thrust loss's
    /// share [N].
    pub(super) fn available_max_thrust_n(&self, t_s: f64) -> f64 {
        self.params.max_thrust_n * self.faults.effectiveness(t_s)
    }

    /// The vehicle's physical parameters (a body set integrates its plant with them).
    pub(super) fn plant_params(&self) -> &QuadrotorParams {
        &self.params
    }

    /// Closes the open segment at physics step `end`: the leg clock advances over it and the
    /// speed profile settles there.
    pub fn end_segment(&mut self, end: u32) {
        let Some(seg) = self.segment.take() else {
            return;
        };
        if seg.parked {
            return;
        }
        let dt = self.clock.physics_dt_s;
        let k = seg.k;
        debug_assert!(self.clock.time_s(k + 1) > self.clock.time_s(k));
        // A whole tick advances by `tick_s` and settles at the tick's end exactly as the
        // schedule's clock says (no split: bit for bit what an unsplit tick always did).
        let whole_tick = seg.start == 0 && end == self.clock.physics_steps_per_tick;
        let span = f64::from(end - seg.start) * dt;
        let (span_s, end_s) = if whole_tick {
            (self.clock.tick_s, self.clock.time_s(k + 1))
        } else {
            (span, seg.t0 + span)
        };
        if self.leg.is_some() && !self.landing {
            self.leg_clock_s = (self.leg_clock_s + self.speed.advance(seg.t0, span_s))
                .clamp(0.0, seg.limit.max(0.0));
        }
        self.speed.settle(end_s);
    }

    /// Flies physics steps `steps` of tick `k` alone, carrying what
    /// [`Vehicle::set_plant_payload_kg`] last gave (a vehicle outside the world: tests).
    pub fn fly(
        &mut self,
        k: u64,
        steps: std::ops::Range<u32>,
        payload_estimate_kg: f64,
        phase: Phase,
        flown: &mut Flown,
    ) {
        self.begin_segment(k, steps.start, payload_estimate_kg, phase);
        for i in steps.clone() {
            self.fly_step(i, flown);
        }
        self.end_segment(steps.end);
    }

    /// One physics step under this vehicle's faults: wind drag on the plant, and rotors that
    /// deliver only their effectiveness' share of the command and of the limits.
    fn faulty_step(
        &mut self,
        t_s: f64,
        dt: f64,
        plant_mass_kg: f64,
        trig: &dynamics::rpy::Trig,
    ) -> (QuadState, dynamics::rpy::Trig) {
        let disturbance = Disturbance {
            force_ned_n: self.faults.wind_force_ned(t_s, dt, self.state.velocity_ned),
            torque_body_nm: DVec3::ZERO,
        };
        let e = self.faults.effectiveness(t_s);
        if e < 1.0 {
            let mut weak = self.params.clone();
            weak.max_thrust_n *= e;
            weak.max_torque_nm = weak.max_torque_nm.map(|m| m * e);
            let wanted = self.command_under_loss(e);
            let command = ActuatorCommand {
                thrust_n: wanted.thrust_n * e,
                torque_body_nm: wanted.torque_body_nm * e,
            };
            dynamics::step_carrying_trig(
                &weak,
                plant_mass_kg,
                &self.state,
                trig,
                &command,
                &disturbance,
                dt,
            )
        } else {
            dynamics::step_carrying_trig(
                &self.params,
                plant_mass_kg,
                &self.state,
                trig,
                &self.command,
                &disturbance,
                dt,
            )
        }
    }

    /// The recorder's sample at `elapsed_s` into the segment that started at `t0`.
    fn record_sample(&self, seg: &Segment, elapsed_s: f64) -> RecordSample {
        let (t0, limit) = (seg.t0, seg.limit);
        let (payload_estimate_kg, phase) = (seg.payload_estimate_kg, seg.phase);
        // As the controller's reference (a parked UAV's is its hold, whatever the leg clock).
        let tau = (self.leg_clock_s + self.speed.advance(t0, elapsed_s)).clamp(0.0, limit);
        RecordSample {
            time_s: t0 + elapsed_s,
            state: self.state,
            reference: self
                .team_reference
                .unwrap_or_else(|| self.reference_at(tau, t0 + elapsed_s)),
            attitude_error_rpy: -self.controller.telemetry().attitude_error,
            yaw_reference: {
                let t = self.controller.telemetry();
                DVec3::new(t.eta_d.z, t.eta_dot_d.z, t.eta_ddot_d.z)
            },
            payload_estimate_kg,
            carried_kg: self.plant_payload_kg,
            phase,
            hooked_load: self.hooked_load,
        }
    }
}
