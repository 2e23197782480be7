//! The per-tick figures (tracking error, sag, estimate convergence) and the summary parts
//! the referee reports.

use super::*;

impl Referee {
    pub(super) fn metrics(&mut self, t: f64, reports: &[UavTickReport]) {
        let true_mass = self.payload_mass_kg;
        let lifted = !self.support_grip;
        for r in reports {
            let m = &mut self.uavs[r.uav];
            m.phase = Some(r.phase);
            m.control = r.control;
            m.jerk_sq_integral_m2_s5 = r.jerk_sq_integral_m2_s5;
            m.jerk_sq_at_software_calls_m2_s5 = r.jerk_sq_at_software_calls_m2_s5;
            match (r.holding, m.hold_from) {
                (true, None) => {
                    m.holds += 1;
                    m.hold_from = Some(r.time_s);
                }
                (false, Some(_)) => {
                    m.hold_from = None;
                    m.unanswered_replan = None;
                }
                _ => {}
            }
            for e in &r.events {
                match e {
                    UavEvent::ReplanFailed { planner, .. } => m.unanswered_replan = *planner,
                    UavEvent::PhaseChanged {
                        phase: Phase::Done,
                        time_s,
                    } if m.arrived.is_none() && self.roles.transit(r.uav).is_some() => {
                        let goal_ned = self.drops_of[r.uav];
                        m.arrived = Some((*time_s, r.state.position_ned.distance(goal_ned)));
                    }
                    _ => {}
                }
            }
            m.gave_way += r
                .events
                .iter()
                .filter(|e| {
                    matches!(
                        e,
                        UavEvent::HoldStarted {
                            cause: HoldCause::Uav(_),
                            ..
                        }
                    )
                })
                .count() as u32;
            m.replans += r
                .events
                .iter()
                .filter(|e| matches!(e, UavEvent::Replanned { .. }))
                .count() as u32;
            let flying = !matches!(r.phase, Phase::Idle | Phase::Done);
            let sag = r.state.position_ned.z - r.reference.position_ned.z;
            if flying {
                m.err_sq_sum += r.position_error_m * r.position_error_m;
                m.samples += 1;
                m.max_err = m.max_err.max(r.position_error_m);
                m.max_sag = m.max_sag.max(sag);
            }
            let sole = self.holders.as_slice() == [r.uav];
            if sole && lifted && m.loaded_t.is_none() && !m.carry_done {
                // It carries the whole weight alone (the custody event that made it so set
                // this already; a fallback at the tick's end).
                m.loaded_t = Some(t);
            }
            if let Some(tl) = m.loaded_t
                && t - tl <= PICKUP_WINDOW_S
            {
                m.peak_err_after = Some(m.peak_err_after.unwrap_or(0.0).max(r.position_error_m));
                m.peak_sag_after = Some(m.peak_sag_after.unwrap_or(0.0).max(sag));
            }
            if self.holders.len() > 1 && self.holders.first() == Some(&r.uav) {
                // The giver shares the load now: its own carry (and estimate) is over.
                m.carry_done = true;
            }
            if r.attached && sole && lifted && !m.carry_done {
                m.mass_estimate = Some(r.payload_estimate_kg);
                let in_band =
                    (r.payload_estimate_kg - true_mass).abs() <= CONVERGENCE_BAND * true_mass;
                m.band_since = match (in_band, m.band_since) {
                    (true, None) => Some(t),
                    (true, s) => s,
                    (false, _) => None,
                };
                m.convergence = m.band_since.zip(m.loaded_t).map(|(s, a)| (s - a).max(0.0));
                if in_band && m.first_in_band.is_none() {
                    m.first_in_band = m.loaded_t.map(|a| (t - a).max(0.0));
                }
            }
        }
        // The giver at its handover point with the payload: the first tick end at which it
        // holds the payload alone, its reference has arrived at the point (its leg is over)
        // and it is within the attach radius of it.
        for h in 0..self.handovers.len() {
            let point = self.points[h];
            let giver = self.roles.handover(h).giver;
            if self.handovers[h].giver_at_point.is_none()
                && self.handovers[h].attach_t.is_none()
                && self.holders.first() == Some(&giver)
                && lifted
                && let Some(r) = reports.get(giver)
                && r.reference.position_ned.distance(point) <= ARRIVED_M
                && r.state.position_ned.distance(point) <= self.attach_radius
            {
                self.handovers[h].giver_at_point = Some(t);
            }
        }
    }

    /// Figures per UAV.
    pub fn uav_summaries(&self) -> Vec<UavSummary> {
        self.uavs
            .iter()
            .enumerate()
            .map(|(i, m)| UavSummary {
                id: self.names[i].clone(),
                rms_position_error_m: if m.samples > 0 {
                    (m.err_sq_sum / m.samples as f64).sqrt()
                } else {
                    0.0
                },
                max_position_error_m: m.max_err,
                max_z_sag_m: m.max_sag,
                jerk_sq_integral_m2_s5: m.jerk_sq_integral_m2_s5,
                jerk_sq_at_software_calls_m2_s5: m.jerk_sq_at_software_calls_m2_s5,
                peak_error_after_pickup_m: m.peak_err_after,
                peak_z_sag_after_pickup_m: m.peak_sag_after,
                mass_true_kg: m.carried.then_some(self.payload_mass_kg),
                mass_estimate_kg: m.mass_estimate,
                mass_convergence_s: m.convergence,
                mass_first_within_band_s: m.first_in_band,
                holds: m.holds,
                gave_way: m.gave_way,
                replans: m.replans,
                final_phase: m.phase.map_or("idle", Phase::name).to_string(),
                control: m.control,
                transit: self.transit_summary(i, m),
            })
            .collect()
    }

    /// UAV `i`'s transit figures (`None`: it carries).
    fn transit_summary(&self, i: usize, m: &UavMetrics) -> Option<TransitSummary> {
        let t = self.roles.transit(i)?;
        let arrived_s = m.arrived.map(|a| a.0);
        let reached = m.arrived.is_some_and(|(_, e)| e <= GOAL_TOLERANCE_M);
        let in_time = match (arrived_s, t.arrive_by_s) {
            (Some(a), Some(by)) => a <= by + 1e-9,
            (Some(_), None) => true,
            (None, _) => false,
        };
        Some(TransitSummary {
            goal: ned_to_enu(t.goal_ned).to_array(),
            depart_after_s: t.depart_after_s,
            arrive_by_s: t.arrive_by_s,
            arrived_s,
            goal_error_m: m.arrived.map(|a| a.1),
            window_met: reached && in_time,
            late_s: arrived_s
                .zip(t.arrive_by_s)
                .map(|(a, by)| (a - by).max(0.0)),
        })
    }

    /// Figures per handover.
    pub fn handover_summaries(&self, protocol: &str) -> Vec<HandoverSummary> {
        self.handovers
            .iter()
            .enumerate()
            .map(|(h, m)| HandoverSummary {
                from: self.names[self.roles.handover(h).giver].clone(),
                to: self.names[self.roles.handover(h).receiver].clone(),
                mode: crate::mission::setup::mode_name(self.mode).into(),
                protocol: protocol.into(),
                grip_error_m: m.grip_error,
                put_error_m: m.put_error,
                // A receiver that gripped before the giver had arrived waited 0 s.
                sync_time_s: m
                    .attach_t
                    .map(|a| m.giver_at_point.map_or(0.0, |g| (a - g).max(0.0))),
                shared_hold_s: m.shared_s,
                aborted_holds: m.aborted_holds,
                inherited_mass_kg: self.inherited[h],
                completed: m.completed,
            })
            .collect()
    }

    /// Where the payload ended.
    pub fn payload_summary(&self) -> PayloadSummary {
        let p = ned_to_enu(self.payload.position_ned);
        let state = match self.payload_snapshot().state {
            PayloadPhase::Resting => "resting".to_string(),
            PayloadPhase::HeldBy(i) => format!("held by {}", self.names[i]),
            PayloadPhase::Shared(a, b) => {
                format!("shared by {} and {}", self.names[a], self.names[b])
            }
            PayloadPhase::Falling => "falling".to_string(),
        };
        PayloadSummary {
            delivered: self.delivered,
            dropped: self.drop.is_some(),
            final_position: [p.x, p.y, p.z],
            state,
        }
    }

    /// Separation and contacts.
    pub fn safety_summary(&self) -> SafetySummary {
        SafetySummary {
            min_separation_m: self.monitor.min_separation_m(),
            contacts: self.monitor.contacts(),
        }
    }
}
