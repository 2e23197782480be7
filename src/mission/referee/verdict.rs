//! How the mission ended: the outcome's cause (delivered, a contact, a fall, the time
//! limit and where the mission was stuck).

use super::*;

impl Referee {
    /// The mission ends when the payload has landed after a drop, when it is delivered and
    /// every UAV has landed, or at the time limit. Any contact on the way fails it: the cause
    /// then names the first contact, and the rest of the story follows.
    pub(super) fn decide_outcome(&mut self, k: u64, t: f64, reports: &[UavTickReport]) {
        let all_done = reports.iter().all(|r| r.phase == Phase::Done);
        let team_members: usize = self.roles.teams().iter().map(|t| t.len()).sum();
        let carriers = self.roles.carrying_order().len() + team_members;
        let transits = self.names.len() - carriers;
        let delivered = self.delivered || !self.roles.carries_payload();
        let (kind, cause) = if self.landed_after_drop {
            (OutcomeKind::Failed, self.fall_cause())
        } else if let Some(cause) = self.team_gave_up() {
            (OutcomeKind::Failed, cause)
        } else if delivered && all_done && transits == 0 {
            (
                OutcomeKind::Completed,
                Cause::Delivered {
                    uavs: self.names.len(),
                },
            )
        } else if delivered && all_done {
            (
                OutcomeKind::Completed,
                Cause::TasksDone { carriers, transits },
            )
        } else if k + 1 >= self.max_ticks {
            (
                OutcomeKind::Failed,
                Cause::TimeLimit {
                    limit_s: t,
                    stuck: self.stuck_at_time_limit(reports),
                },
            )
        } else {
            return;
        };
        let contacts = self.monitor.contacts();
        // A team that came closer than its minimum while carrying failed its safety.
        let (kind, cause) = match (&self.team, self.roles.teams().first()) {
            (Some(f), Some(task)) if f.steps_below_separation > 0 => (
                OutcomeKind::Failed,
                Cause::TeamTooClose {
                    closest_m: f.min_member_distance_m,
                    min_separation_m: task.min_separation_m,
                    steps: f.steps_below_separation,
                    otherwise: Box::new(cause),
                },
            ),
            _ => (kind, cause),
        };
        let outcome = match contacts.first() {
            None => Outcome::new(kind, cause, t),
            Some(first) => Outcome::new(
                OutcomeKind::Failed,
                Cause::Contact {
                    first: first.clone(),
                    more: contacts.len() - 1,
                    otherwise: Box::new(cause),
                },
                t,
            ),
        };
        self.outcome = Some(outcome);
    }

    /// A team that gave its carry up, once it has let go of the landed load or holds it
    /// (`None`: it carries on, or is still stopping or landing).
    fn team_gave_up(&self) -> Option<Cause> {
        let (f, task) = (self.team.as_ref()?, self.roles.teams().first()?);
        let a = f.abort.as_ref().filter(|a| a.ended_s.is_some())?;
        let name = |seat: usize| self.names[task.members[seat]].clone();
        let ended = match a.response? {
            AbortResponse::Landing { to_ned, .. } => TeamEnd::Landed {
                at_enu: ned_to_enu(to_ned),
                from_drop_m: to_ned.distance(self.drop_ned),
            },
            AbortResponse::Holding {
                stopped_ned,
                blocked,
            } => TeamEnd::Held {
                at_enu: ned_to_enu(stopped_ned),
                why: match blocked {
                    None => "no surface below".to_owned(),
                    Some(VerticalBlock::Load) => "an obstacle is below the load".to_owned(),
                    Some(VerticalBlock::Ledge) => {
                        "the surface below is narrower than the load's sag".to_owned()
                    }
                    Some(VerticalBlock::Member(s)) => format!(
                        "an obstacle is within the planner's clearance below {}",
                        name(s)
                    ),
                    Some(VerticalBlock::Cable(s)) => {
                        format!("{}'s cable would touch an obstacle", name(s))
                    }
                },
            },
        };
        Some(Cause::TeamShortOfShare {
            member: name(a.seat),
            saturated_s: f.saturated_steps.get(a.seat).copied().unwrap_or(0) as f64 * self.dt_s,
            since_s: a.since_s,
            at_s: a.at_s,
            load_error_m: a.load_error_m,
            margin_m: a.margin_m,
            ended,
        })
    }

    pub(super) fn fall_cause(&self) -> Cause {
        let Some(d) = &self.drop else {
            return Cause::PayloadFell { fall: None };
        };
        Cause::PayloadFell {
            fall: Some(Fall {
                giver: self.names[d.uav].clone(),
                let_go_s: d.time_s,
                from_put_point_m: d.from_ned.distance(self.drops_of[d.uav]),
                receiver: self.roles.receiver_of(d.uav).map(|r| self.names[r].clone()),
                fell_m: self.payload.position_ned.z - d.from_ned.z,
                landed_enu: ned_to_enu(self.payload.position_ned),
            }),
        }
    }

    pub(super) fn estimate_note(&self, uav: usize, estimate_kg: f64) -> EstimateNote {
        if self.estimator_off[uav] {
            EstimateNote::EstimatorOff
        } else {
            EstimateNote::Estimate {
                estimate_kg,
                true_kg: self.payload_mass_kg,
            }
        }
    }

    pub(super) fn stuck_at_time_limit(&self, reports: &[UavTickReport]) -> Stuck {
        // A team still hooked: the load, not one carrier, is what never reached the drop.
        if let (Some(f), Some(task)) = (&self.team, self.roles.teams().first())
            && f.hooked_s.is_some()
            && f.unhooked_s.is_none()
        {
            let saturated = task
                .members
                .iter()
                .zip(&f.saturated_steps)
                .filter(|(_, n)| **n > 0)
                .max_by_key(|(_, n)| **n)
                .map(|(&m, &n)| (self.names[m].clone(), n as f64 * self.dt_s));
            return Stuck::TeamNeverSetDown {
                members: task
                    .members
                    .iter()
                    .map(|&m| self.names[m].clone())
                    .collect(),
                load_offset_ned: self.payload.position_ned - self.drop_ned,
                resting: f.load_resting,
                saturated,
            };
        }
        let bound = |i: usize| match self.roles.gives_at(i) {
            None => Bound::DropPoint,
            Some(_) => Bound::HandoverPoint,
        };
        if let Some(&i) = self.holders.first()
            && let Some(r) = reports.get(i)
        {
            let uav = self.names[i].clone();
            let estimate = self.estimate_note(i, r.payload_estimate_kg);
            let hold = self.hold_note(r);
            let offset_ned = r.state.position_ned - self.drops_of[i];
            return match r.phase {
                Phase::Handover => Stuck::NeverReleased {
                    uav,
                    at: bound(i),
                    offset_ned,
                    estimate,
                    hold,
                    aborted: self
                        .roles
                        .gives_at(i)
                        .map(|h| (h, &self.handovers[h]))
                        .filter(|(_, m)| m.aborted_holds > 0)
                        .map(|(h, m)| AbortNote {
                            receiver: self.names[self.roles.handover(h).receiver].clone(),
                            holds: m.aborted_holds,
                            timeout_s: self.shared_hold_timeout_s,
                        }),
                },
                Phase::Pickup => Stuck::NeverLeftPickup {
                    uav,
                    offset_ned: r.state.position_ned - r.reference.position_ned,
                    estimate,
                    hold,
                },
                phase => Stuck::StillCarrying {
                    uav,
                    phase,
                    towards: bound(i),
                    offset_ned,
                    estimate,
                    hold,
                },
            };
        }
        if !self.delivered
            && let Some(next) = self.roles.next_carrier(self.last_holder)
        {
            let (target, at) = match self.roles.receives_at(next) {
                None => (self.payload.position_ned, PickupAt::Platform),
                Some(h) => (self.points[h], PickupAt::HandoverPoint),
            };
            if let Some(r) = reports.get(next) {
                let offset_ned = r.state.position_ned - target;
                let why = match r.phase {
                    Phase::Idle => NoPickup::NeverDeparted,
                    Phase::Pickup if r.gripper_closed => NoPickup::GripperClosed { offset_ned },
                    Phase::Pickup => NoPickup::Waited { offset_ned },
                    phase => NoPickup::InPhase { phase, offset_ned },
                };
                return Stuck::NeverPickedUp {
                    uav: self.names[next].clone(),
                    at,
                    why,
                    hold: self.hold_note(r),
                };
            }
        }
        for r in reports {
            if self.roles.transit(r.uav).is_some() {
                // A transit hovers at its goal once there: only one that never got there is
                // what the mission waited for.
                if self.uavs[r.uav].arrived.is_none() {
                    return Stuck::NeverReachedGoal {
                        uav: self.names[r.uav].clone(),
                        phase: r.phase,
                        offset_ned: r.state.position_ned - r.reference.position_ned,
                        hold: self.hold_note(r),
                    };
                }
                continue;
            }
            if r.phase != Phase::Done {
                return Stuck::NeverLanded {
                    uav: self.names[r.uav].clone(),
                    phase: r.phase,
                    offset_ned: r.state.position_ned - r.reference.position_ned,
                    hold: self.hold_note(r),
                };
            }
        }
        Stuck::Unfinished
    }

    /// The hold in progress when the UAV of `r` is holding at the end.
    pub(super) fn hold_note(&self, r: &UavTickReport) -> Option<HoldNote> {
        let since_s = self.uavs[r.uav].hold_from.filter(|_| r.holding)?;
        Some(HoldNote {
            since_s,
            unanswered_replan: self.uavs[r.uav].unanswered_replan,
            giving_way_to: r.traffic.giving_way_to.map(|j| {
                self.names
                    .get(j)
                    .map_or_else(|| "another UAV".to_owned(), Clone::clone)
            }),
        })
    }
}
