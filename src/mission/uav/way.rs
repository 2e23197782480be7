//! The way ahead: holds and back-ups for movers and other UAVs, replan requests, and the
//! traffic broadcast.

use super::promise::{Motion, Promised, ramp_s};
use super::*;

// The intent a signal carries is sampled as the way ahead is.
const _: () = assert!(LOOKAHEAD_STEP_S == crate::mission::traffic::INTENT_STEP_S);

/// Samples in a row where a UAV could stand clear that make a haven: a stop's ramp long.
fn haven_samples() -> usize {
    (HOLD_RAMP_S / LOOKAHEAD_STEP_S).ceil() as usize + 1
}

impl FlightSoftware {
    /// After `replan_after_s` of holding, standing still on its path, the UAV asks for a
    /// new path to its leg's goal whose timing is clear of the movers and (deconflicting) of
    /// the other UAVs' intents as their signals told.
    pub(super) fn replan_request(
        &mut self,
        v: &Vehicle,
        t0: f64,
        traffic: &[TrafficSignal],
    ) -> Option<ReplanRequest> {
        let (Some(leg), Some(since)) = (v.leg(), self.hold_since_s) else {
            return None;
        };
        let stopped = v.speed().sample(t0).s == 0.0;
        if self.replan_after_s <= 0.0
            || self.replan_pending
            || !stopped
            || t0 - since < self.replan_after_s - 1e-9
            // Not on a final approach: the descent to a platform is the plan's fixed end.
            || matches!(self.phase, Phase::Pickup | Phase::Handover | Phase::Land)
        {
            return None;
        }
        // The other UAVs as their signals told (a UAV standing close by is left out by the
        // planner where it covers the start); the movers the planner knows from the world.
        let deconflict = self.traffic_rules.is_some();
        let others = traffic
            .iter()
            .filter(|o| deconflict && o.uav != self.index)
            .map(|o| o.committed(self.uav_radius_m))
            .collect();
        let l = &v.legs()[leg.index()];
        self.replan_pending = true;
        Some(ReplanRequest {
            leg: LegId {
                uav: self.index,
                leg,
            },
            from_ned: l.trajectory.at(v.leg_clock_s()).position_ned,
            time_s: t0,
            attempt: self.replans,
            // The answer comes with the next tick's input, and the new leg starts there (with
            // the delay check, once its promise is out).
            depart_s: self.effect_at(t0 + self.clock.tick_s),
            others,
            average_speed_m_s: l.plan.length_m / l.duration_s().max(1e-9),
        })
    }

    /// Switches to a new path (the UAV stands still where it starts), or holds on.
    pub(super) fn take_replan(
        &mut self,
        v: &mut Vehicle,
        reply: &ReplanReply,
        t0: f64,
        traffic: &[TrafficSignal],
        events: &mut Vec<UavEvent>,
    ) {
        self.replan_pending = false;
        let Some(leg) = v.leg() else { return };
        match reply {
            ReplanReply::NewLeg(new) if self.holding => {
                events.push(UavEvent::Replanned {
                    time_s: t0,
                    leg,
                    length_m: new.plan.length_m,
                    duration_s: new.duration_s(),
                });
                // The new path starts at rest where the UAV stands: full speed at once is
                // continuous.
                v.adopt_leg(leg, (**new).clone());
                if self.keeps_promises() {
                    // It stands on the new leg's start until its promise is out, then flies
                    // it at full speed (continuous: the leg starts at rest).
                    v.stand();
                    self.promised.clear();
                    self.promised.push(Promised {
                        at_s: self.effect_at(t0),
                        target: 1.0,
                        jump: true,
                    });
                }
                self.top_speed_m_s = self
                    .top_speed_m_s
                    .max(crate::mission::traffic::top_speed_m_s(v.legs()));
                self.replans += 1;
                // The new path is free in time of what the UAV was told, but a UAV standing on
                // its goal is left out of that check, and the others have moved since: it
                // starts only if its check of the way, as a UAV leaving a hold, lets it. Else
                // it stands at the new leg's start (at rest there: continuous) and holds on,
                // where starting to hold again a tick later would creep it a few centimetres
                // towards that UAV at every replan (swap-4 over the radio at 200 ms: from
                // 1.9 m away into contact, 28.9 cm deep).
                if let Some(j) = self.uav_in_way_on_start(v, leg, t0, traffic) {
                    v.stand();
                    self.promised.clear();
                    self.giving_way_to = Some(j);
                    self.hold_since_s = Some(t0);
                    return;
                }
                self.holding = false;
                self.giving_way_to = None;
                self.hold_since_s = None;
                events.push(UavEvent::HoldEnded { time_s: t0 });
            }
            // The way cleared while the planner worked: keep the old path.
            ReplanReply::NewLeg(_) => {}
            ReplanReply::Failed(_) | ReplanReply::Unanswered(_) => {
                let planner = match reply {
                    ReplanReply::Unanswered(why) => Some(*why),
                    _ => None,
                };
                events.push(UavEvent::ReplanFailed {
                    time_s: t0,
                    leg,
                    planner,
                });
                // Ask again after another full wait.
                self.hold_since_s = Some(t0);
            }
        }
    }

    /// Decides, every `MOVER_CHECK_PERIOD_S`, how the leg clock runs over the next
    /// `sim.mover_horizon_s`: on at full speed, held (a hold), or backing up along the path
    /// the UAV came by (a hold that retreats), the first of the three whose predicted path
    /// (at full speed; for the other two, the speed factor's ramp to them; shifted by the
    /// tracking error) keeps
    /// [`MOVER_MARGIN_M`] clear of every moving obstacle and does not meet the intent of a
    /// UAV this one must give way to ([`super::traffic`]). Backing up is for a UAV that would
    /// be swept where it stands (a mover coming from the side); if none is clear, it holds.
    pub(super) fn check_way(
        &mut self,
        v: &mut Vehicle,
        t0: f64,
        traffic: &[TrafficSignal],
        events: &mut Vec<UavEvent>,
    ) {
        let Some(leg) = v.leg() else {
            return;
        };
        if self.phase == Phase::Done {
            return;
        }
        let clearance = self.uav_radius_m + MOVER_MARGIN_M;
        // What this UAV has promised (the vehicle's speed factor, then its queued changes).
        let promised = self.promised_motion(v);
        let effect_at = self.effect_at(t0);
        let mut first_cause = None;
        let mut chosen = None;
        // With nothing clear: of the ways that give way, the one that stays clear of the
        // movers longest (segments ahead); a hold if none gives way.
        let mut best = (0.0, 0usize);
        // Backing up only from (nearly) standing still: a reversal from speed would throw the
        // UAV off its path.
        let may_back_up = v.speed().sample(t0).s <= BACK_UP_BELOW_SPEED;
        for target in [1.0, 0.0, -1.0] {
            if target < 0.0 && !may_back_up {
                continue;
            }
            // Flying on is judged at full speed (where the UAV will be once it is back up to
            // speed, so a hold does not end just to begin again); holding and backing up by
            // the ramp they would really fly.
            // With the delay check, holding and backing up start when a change decided now
            // takes effect, after the promise.
            let trial = if target == 1.0 {
                Motion::now(SpeedProfile::constant(1.0))
            } else if promised.target() == target {
                promised.clone()
            } else if self.keeps_promises() {
                promised.clone().then(effect_at, target)
            } else {
                let mut trial = *v.speed();
                trial.retarget(t0, target, ramp_s(trial.sample(t0).s, target));
                Motion::now(trial)
            };
            // The horizon's samples are the start of the haven search's: one prediction.
            let (path, clear_segments) = if self.world.moving().is_empty() {
                let path = self.predicted_path(v, leg, &trial, t0, self.lookahead_steps);
                let n = path.len();
                (path, n)
            } else {
                let ahead = self.predicted_path(v, leg, &trial, t0, self.haven_steps());
                let clear = self.clear_of_movers(&ahead, t0, clearance);
                (ahead[..=self.lookahead_steps].to_vec(), clear)
            };
            let mover_clear = clear_segments == path.len();
            let give_way_to = match &self.traffic_rules {
                Some(rules) if traffic.len() > 1 => {
                    let me = self.signal_with(t0, path.clone());
                    if target == 1.0 && self.holding {
                        rules.give_way_to_on_start(&me, &path, traffic)
                    } else {
                        rules.give_way_to(&me, &path, traffic)
                    }
                }
                _ => None,
            };
            if mover_clear && give_way_to.is_none() {
                chosen = Some(target);
                break;
            }
            // Only a way that gives way may stand in when no way is clear of the movers.
            if give_way_to.is_none() && clear_segments > best.1 {
                best = (target, clear_segments);
            }
            if first_cause.is_none() {
                first_cause = Some(give_way_to.map_or(HoldCause::Mover, HoldCause::Uav));
            }
        }
        // A retreat only where standing still is not clear.
        let target = chosen.unwrap_or(best.0);
        self.giving_way_to = match first_cause {
            Some(HoldCause::Uav(j)) if target < 1.0 => Some(j),
            _ => None,
        };
        // Nothing that keeps the promise is clear: change at once (a stop stays on the
        // promised path, behind the promised point).
        let urgent = chosen.is_none() && self.keeps_promises();
        if urgent && (target != v.speed().target() || !self.promised.is_empty()) {
            self.change_speed(v, t0, target, true);
        } else if !urgent && target != promised.target() {
            self.change_speed(v, t0, target, false);
        }
        if target < 1.0 && !self.holding {
            self.holding = true;
            self.holds += 1;
            self.hold_since_s = Some(t0);
            let cause = first_cause.unwrap_or(HoldCause::Mover);
            events.push(UavEvent::HoldStarted { time_s: t0, cause });
        } else if target == 1.0 && self.holding {
            self.holding = false;
            self.hold_since_s = None;
            events.push(UavEvent::HoldEnded { time_s: t0 });
        }
    }

    /// The first UAV that this one, starting leg `leg` at full speed from `t0`, must give way
    /// to as a UAV leaving a hold ([`crate::mission::TrafficRules::give_way_to_on_start`]); `None` when
    /// it does not deconflict.
    fn uav_in_way_on_start(
        &self,
        v: &Vehicle,
        leg: Leg,
        t0: f64,
        traffic: &[TrafficSignal],
    ) -> Option<usize> {
        let rules = self.traffic_rules.as_ref()?;
        if traffic.len() < 2 {
            return None;
        }
        let full = Motion::now(SpeedProfile::constant(1.0));
        let path = self.predicted_path(v, leg, &full, t0, self.lookahead_steps);
        let me = self.signal_with(t0, path.clone());
        rules.give_way_to_on_start(&me, &path, traffic)
    }

    /// This UAV's traffic signal with the positions `intent_ned` from `time_s` on.
    pub(super) fn signal_with(&self, time_s: f64, intent_ned: Vec<DVec3>) -> TrafficSignal {
        TrafficSignal {
            uav: self.index,
            time_s,
            phase: self.phase,
            carrying: self.attached,
            giving_way_to: self.giving_way_to,
            intent_ned,
            promised_until_s: f64::INFINITY,
            max_speed_m_s: self.top_speed_m_s,
        }
    }

    /// What this UAV broadcasts at the end of its tick (time `t1_s`): where its reference will
    /// be at `t1_s + j · LOOKAHEAD_STEP_S` as its leg clock will really advance (the speed
    /// factor's ramp, the gate, the end of the leg, a departure within the horizon), shifted
    /// by the current tracking error.
    pub(super) fn traffic_signal(&self, v: &Vehicle, t1_s: f64) -> TrafficSignal {
        let steps = self.lookahead_steps;
        let p = v.state().position_ned;
        let intent = match v.leg() {
            _ if self.phase == Phase::Done => vec![p; steps + 1],
            None => {
                let leg0 = &v.legs()[0].trajectory;
                let home_offset = p - leg0.at(0.0).position_ned;
                (0..=steps)
                    .map(|j| {
                        let t = t1_s + j as f64 * LOOKAHEAD_STEP_S;
                        match self.depart_at_s {
                            Some(d) if t > d => leg0.at(t - d).position_ned + home_offset,
                            _ => p,
                        }
                    })
                    .collect()
            }
            Some(leg) => self.predicted_path(v, leg, &self.promised_motion(v), t1_s, steps),
        };
        self.signal_with(t1_s, intent)
    }

    /// Look-ahead samples to the end of the haven search ([`HAVEN_HORIZON_S`], and at least
    /// the horizon plus one haven).
    fn haven_steps(&self) -> usize {
        let haven = (HAVEN_HORIZON_S / LOOKAHEAD_STEP_S).ceil() as usize;
        haven.max(self.lookahead_steps + haven_samples())
    }

    /// How many segments of the way `ahead` (samples [`LOOKAHEAD_STEP_S`] apart from `t0_s`)
    /// keep `clearance_m` from every moving obstacle, counted up to the horizon; one more
    /// than the horizon's segments if the way is safe: clear over the horizon and on to a
    /// haven, [`haven_samples`] samples in a row (as long as a stop's ramp) at each of which
    /// the UAV could stand clear for [`STAND_CHECK_S`]. Flying on through a mover's lane is
    /// then decided before the UAV enters it: a UAV inside the lane when the mover comes
    /// into the horizon could neither cross nor stop in time. A hold's way ends where it
    /// stops, so its haven is that point.
    fn clear_of_movers(&self, ahead: &[DVec3], t0_s: f64, clearance_m: f64) -> usize {
        let steps = self.lookahead_steps;
        let at = |j: usize| t0_s + j as f64 * LOOKAHEAD_STEP_S;
        let stands = |j: usize| {
            let (p, t) = (ahead[j], at(j));
            self.world
                .is_timed_segment_free(p, t, p, t + STAND_CHECK_S, clearance_m)
        };
        let mut run = 0;
        if steps == 0 && stands(0) {
            run = 1;
        }
        for (j, w) in ahead.windows(2).enumerate() {
            if run >= haven_samples() {
                return steps + 1;
            }
            if !self
                .world
                .is_timed_segment_free(w[0], at(j), w[1], at(j + 1), clearance_m)
            {
                return j.min(steps);
            }
            run = if j + 1 >= steps && stands(j + 1) {
                run + 1
            } else {
                0
            };
        }
        if run >= haven_samples() {
            steps + 1
        } else {
            steps
        }
    }

    /// Where the UAV will be on leg `leg` at `t_s + j · LOOKAHEAD_STEP_S`, `j = 0..=steps`,
    /// if its leg clock advances by `speed` from `t_s` (held within the leg and the gate): the
    /// reference there, shifted by the current tracking error, world NED [m].
    pub(super) fn predicted_path(
        &self,
        v: &Vehicle,
        leg: Leg,
        speed: &Motion,
        t_s: f64,
        steps: usize,
    ) -> Vec<DVec3> {
        let traj = &v.legs()[leg.index()].trajectory;
        let offset = v.state().position_ned - traj.at(v.leg_clock_s()).position_ned;
        let limit = v.clock_limit_s(leg).max(v.leg_clock_s());
        (0..=steps)
            .map(|j| {
                let advance = speed.advance(t_s, j as f64 * LOOKAHEAD_STEP_S);
                let tau = (v.leg_clock_s() + advance).clamp(0.0, limit);
                traj.at(tau).position_ned + offset
            })
            .collect()
    }
}
