//! The mission logic of a tick: starting legs, phases, and the decisions (grip, release,
//! depart, a shared hold's abort) taken from the UAV's own state and its latched commands.

use super::*;

impl FlightSoftware {
    pub(super) fn start_leg(
        &mut self,
        v: &mut Vehicle,
        leg: Leg,
        t_s: f64,
        events: &mut Vec<UavEvent>,
    ) {
        v.start_leg(leg);
        events.push(UavEvent::LegStarted {
            leg,
            time_s: t_s,
            duration_s: v.legs()[leg.index()].duration_s(),
        });
        let phase = match leg {
            Leg::ToPickup | Leg::Transit => Phase::Takeoff,
            Leg::Transport => Phase::Transport,
            Leg::Return => Phase::Return,
        };
        self.set_phase(v, phase, t_s, events);
    }

    pub(super) fn set_phase(
        &mut self,
        v: &mut Vehicle,
        phase: Phase,
        t_s: f64,
        events: &mut Vec<UavEvent>,
    ) {
        if phase > self.phase {
            self.phase = phase;
            // A transit UAV hovers at its goal: the end of its leg holds it there.
            if phase == Phase::Done && v.leg() != Some(Leg::Transit) {
                v.land();
            }
            events.push(UavEvent::PhaseChanged { phase, time_s: t_s });
        }
    }

    /// Start-of-tick decisions from last tick's information.
    pub(super) fn decide(
        &mut self,
        v: &mut Vehicle,
        t0: f64,
        payload_estimate_kg: f64,
        events: &mut Vec<UavEvent>,
    ) {
        if v.own_hooked_load_resting() == Some(false) {
            self.estimate_in_air_kg = Some(payload_estimate_kg);
        }
        match v.leg() {
            None => {
                if self.phase == Phase::Idle && self.depart_at_s.is_some_and(|s| t0 >= s - 1e-9) {
                    self.start_leg(v, self.role.first_leg, t0, events);
                }
            }
            Some(Leg::ToPickup) => {
                // The gripper closes once the UAV has arrived where it takes the payload (the
                // end of its leg, where the reference is at rest), not on the way in: a grip
                // on the move would take the payload wherever the UAV happens to be within
                // the attach radius. Mid-air with the distance trigger, the coordinator says
                // when.
                let two_phase_mid_air =
                    self.role.receive == Some((HandoverMode::MidAir, HandoverProtocol::TwoPhase));
                if two_phase_mid_air {
                    self.abort_overdue_hold(v, t0, events);
                }
                let may_grip = match self.role.receive {
                    Some((HandoverMode::MidAir, HandoverProtocol::DistanceTrigger)) => {
                        self.grip_commanded
                    }
                    _ => v.arrived(Leg::ToPickup) && t0 >= self.regrip_at_s - 1e-9,
                };
                if self.phase == Phase::Pickup && may_grip {
                    // A gripper fault keeps it open; it is tried again at every decision.
                    v.close_gripper(t0);
                }
                if self.attached && v.arrived(Leg::ToPickup) && t0 >= self.pause_until_s - 1e-9 {
                    self.start_leg(v, Leg::Transport, t0, events);
                }
            }
            Some(Leg::Transport) => {
                // A member its team gave its carry up for, short of its share, says so once.
                if let Some(g) = v.team_gave_up().filter(|_| !self.told_team_gave_up) {
                    self.told_team_gave_up = true;
                    events.push(UavEvent::TeamGaveUp {
                        time_s: g.time_s,
                        load_error_m: g.load_error_m,
                        margin_m: g.margin_m,
                    });
                }
                // A team member still hooked when the team let go of the set-down load (another
                // member's hook opened first) is no longer attached, but opens its own hook.
                let holds = self.attached || (self.role.team_member && v.team_load_set_down());
                if holds && !self.released {
                    let near_drop = v.sensed(t0).position_ned.distance(self.role.drop_ned)
                        <= self.role.attach_radius_m;
                    let may_release = match self.role.give {
                        // A team's member, when its hook feels the load set down, or the
                        // team has let go of it there (the world unhooks the team at the first
                        // hook that opens).
                        None if self.role.team_member => v.team_load_set_down(),
                        None | Some((HandoverMode::Relay, HandoverProtocol::TwoPhase)) => {
                            v.arrived(Leg::Transport) && near_drop
                        }
                        // On the word, and only while it feels the receiver holding too and
                        // more than a tick before the receiver lets go of an overdue hold: the
                        // two never open in the same tick.
                        Some((HandoverMode::MidAir, HandoverProtocol::TwoPhase)) => {
                            self.release_commanded
                                && self.shared
                                && self.shared_since_s.is_some_and(|s| {
                                    t0 < s + self.role.shared_hold_timeout_s
                                        - self.clock.tick_s
                                        - 1e-9
                                })
                        }
                        Some(_) => self.release_commanded,
                    };
                    // A gripper that fails to open is tried again at every decision.
                    if may_release && v.open_gripper(t0) {
                        self.released = true;
                        // At a handover the giver leaves at once: mid-air, the receiver pauses
                        // at its meeting point instead, so the two do not set off side by side;
                        // on a platform, the receiver is waiting beside it for the giver to move
                        // out. Only the final drop keeps the report's pause at put.
                        let handover = self.role.give.is_some();
                        self.pause_until_s = if handover { t0 } else { t0 + self.role.pause_s };
                        // A slung load set down before the hook opens: its estimate while it hung.
                        let payload_estimate_kg = match v.own_hooked_load_resting() {
                            Some(true) => self.estimate_in_air_kg.unwrap_or(payload_estimate_kg),
                            _ => payload_estimate_kg,
                        };
                        events.push(UavEvent::Released {
                            time_s: t0,
                            position_ned: v.state().position_ned,
                            payload_estimate_kg,
                        });
                    }
                }
                if self.released
                    && !self.attached
                    && v.arrived(Leg::Transport)
                    && t0 >= self.pause_until_s - 1e-9
                {
                    self.start_leg(v, Leg::Return, t0, events);
                }
            }
            Some(Leg::Return) => self.finish_at(v, Leg::Return, self.role.home_ned, t0, events),
            // A transit UAV's goal is its drop point.
            Some(Leg::Transit) => self.finish_at(v, Leg::Transit, self.role.drop_ned, t0, events),
        }
    }

    /// Done once the last leg `leg` has arrived with the UAV at rest within
    /// [`LANDED_DISTANCE_M`] of `end_ned` (home, or a transit's goal), as its sensors say.
    fn finish_at(
        &mut self,
        v: &mut Vehicle,
        leg: Leg,
        end_ned: DVec3,
        t0: f64,
        events: &mut Vec<UavEvent>,
    ) {
        if self.phase != Phase::Done
            && v.arrived(leg)
            && v.sensed(t0).position_ned.distance(end_ned) <= LANDED_DISTANCE_M
            && v.sensed(t0).velocity_ned.length() <= LANDED_SPEED_M_S
        {
            self.set_phase(v, Phase::Done, t0, events);
        }
    }

    /// A mid-air receiver that has held the payload together with the giver for
    /// `shared_hold_timeout_s` without the giver letting go (no `Release` got through) lets
    /// go itself: the giver keeps the payload, and the receiver grips again
    /// `regrip_after_s` later. A gripper that fails to open is tried again at every decision.
    pub(super) fn abort_overdue_hold(
        &mut self,
        v: &mut Vehicle,
        t0: f64,
        events: &mut Vec<UavEvent>,
    ) {
        let Some(since) = self.shared_since_s else {
            return;
        };
        let due = self.shared
            && v.gripper_closed()
            && t0 >= since + self.role.shared_hold_timeout_s - 1e-9;
        // A gripper fault keeps it closed (`open_gripper` says false).
        if !due || !v.open_gripper(t0) {
            return;
        }
        self.aborted_holds += 1;
        self.regrip_at_s = t0 + self.role.regrip_after_s;
        events.push(UavEvent::HandoverAborted {
            time_s: t0,
            position_ned: v.state().position_ned,
            attempt: self.aborted_holds,
            shared_s: t0 - since,
        });
    }

    pub(super) fn update_phase(&mut self, v: &mut Vehicle, t1: f64, events: &mut Vec<UavEvent>) {
        let Some(leg) = v.leg() else { return };
        let l = &v.legs()[leg.index()];
        let c = v.leg_clock_s();
        let phase = match leg {
            Leg::ToPickup if c < l.first_segment_end_s() && l.trajectory.pieces().len() > 1 => {
                Phase::Takeoff
            }
            Leg::ToPickup if c < l.final_approach_start_s() => Phase::ToPickup,
            Leg::ToPickup => Phase::Pickup,
            Leg::Transport if c < l.final_approach_start_s() => Phase::Transport,
            Leg::Transport => Phase::Handover,
            Leg::Return if c < l.final_approach_start_s() => Phase::Return,
            Leg::Transit if c < l.first_segment_end_s() && l.trajectory.pieces().len() > 1 => {
                Phase::Takeoff
            }
            Leg::Transit => Phase::Transit,
            _ => Phase::Land,
        };
        self.set_phase(v, phase, t1, events);
    }
}
