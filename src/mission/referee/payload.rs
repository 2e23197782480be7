//! The payload's ground truth: grips, lift-offs, releases, shared holds, falls, and the
//! handover figures measured at those instants.

use super::*;

impl Referee {
    pub(super) fn payload_physics(&mut self, t: f64, reports: &[UavTickReport]) {
        // Attaches first, in UAV order, so that a receiver closing its gripper in the very
        // tick the giver opens its own takes the payload over (a clean hand-to-hand transfer).
        for r in reports {
            if !r.gripper_closed || self.holders.contains(&r.uav) || self.delivered {
                continue;
            }
            let p = r.state.position_ned;
            let reach = match (self.payload.state, self.holders.len()) {
                (PayloadState::Resting, 0) => self.attach_radius,
                (_, 1) if self.mode == HandoverMode::MidAir => self.dsync,
                _ => continue,
            };
            if p.distance(self.payload.position_ned) > reach {
                continue;
            }
            // A gripper closes on a payload that is nearly still relative to it: a giver
            // still gliding into the handover point is not caught on the move.
            let payload_v = if self.holders.is_empty() {
                DVec3::ZERO
            } else {
                self.payload.velocity_ned
            };
            if (r.state.velocity_ned - payload_v).length() > GRIP_MAX_RELATIVE_SPEED_M_S {
                continue;
            }
            if let Some(h) = self.roles.receives_at(r.uav) {
                let should_grip = self.payload.position_ned + self.grip_offsets[h];
                let hm = &mut self.handovers[h];
                if hm.attach_t.is_none() {
                    hm.attach_t = Some(t);
                    hm.grip_error = Some(p.distance(should_grip));
                }
            }
            let first = self.holders.is_empty();
            self.holders.push(r.uav);
            if first
                && let Some(h) = self.roles.receives_at(r.uav)
                && let Some(hm) = self.handovers.get_mut(h)
            {
                // It took the payload alone (from a platform): the handover is done.
                hm.completed = true;
            }
            if first {
                // Gripped on its platform: the platform keeps the weight until the lift-off.
                if self.payload.state == PayloadState::Resting && self.lift_m > 0.0 {
                    self.support_grip = Some(p);
                } else {
                    self.payload.attach(r.uav, p, r.state.velocity_ned);
                }
            } else {
                // Shared hold; the payload stays with the giver.
                if let Some(h) = self.roles.receives_at(r.uav) {
                    self.handovers[h].shared_from = Some(t);
                }
            }
            let m = &mut self.uavs[r.uav];
            if m.attach_t.is_none() {
                m.attach_t = Some(t);
                m.carried = true;
            }
        }
        // Lift-off: the holder has taken the whole weight off the platform.
        if self.support_grip.is_some()
            && let Some(&h) = self.holders.first()
            && let Some(r) = reports.get(h)
            && r.lifted_off_at_s.is_some()
            && r.gripper_closed
        {
            self.support_grip = None;
            self.payload
                .attach(h, r.state.position_ned, r.state.velocity_ned);
        }
        // Then releases: a gripper that opened lets go.
        for r in reports {
            if !r.gripper_closed && self.holders.contains(&r.uav) {
                if self.holders.len() > 1 && self.holders.first() != Some(&r.uav) {
                    self.abort_shared(r.uav, reports);
                    continue;
                }
                self.holders.retain(|&h| h != r.uav);
                self.last_holder = Some(r.uav);
                if let Some(&other) = self.holders.first() {
                    // The other holder now carries it alone.
                    let p = reports
                        .get(other)
                        .map_or(self.payload.position_ned, |o| o.state.position_ned);
                    let v = reports
                        .get(other)
                        .map_or(DVec3::ZERO, |o| o.state.velocity_ned);
                    self.payload.attach(other, p, v);
                    self.close_shared(t, r.uav);
                    if let Some(h) = self.roles.gives_at(r.uav)
                        && let Some(hm) = self.handovers.get_mut(h)
                    {
                        // The receiver holds it alone now.
                        hm.completed = true;
                    }
                } else if self.support_grip.take().is_some() {
                    // Let go before the lift-off: the payload never left its platform.
                } else {
                    self.payload.position_ned = r.state.position_ned;
                    self.payload.velocity_ned = r.state.velocity_ned;
                    match self.put_point_near(r.state.position_ned) {
                        Some(q) => {
                            self.payload.put_down(r.state.position_ned);
                            if q == self.drop_ned && self.roles.gives_at(r.uav).is_none() {
                                self.delivered = true;
                            }
                            if let Some(h) = self.points.iter().position(|&p| p == q)
                                && self.roles.gives_at(r.uav) == Some(h)
                            {
                                let hm = &mut self.handovers[h];
                                hm.put_error.get_or_insert(r.state.position_ned.distance(q));
                            }
                        }
                        None => {
                            self.payload.drop_here();
                            if self.drop.is_none() {
                                self.drop = Some(DropInfo {
                                    time_s: t,
                                    uav: r.uav,
                                    from_ned: r.state.position_ned,
                                });
                            }
                        }
                    }
                }
                let m = &mut self.uavs[r.uav];
                m.carry_done = true;
            }
        }
        // Kinematics.
        if self.support_grip.is_some() {
            // Still on its platform.
        } else if let Some(&h) = self.holders.first() {
            if let Some(r) = reports.get(h) {
                self.payload
                    .carry(r.state.position_ned, r.state.velocity_ned);
            }
        } else if self.payload.state == PayloadState::Falling {
            let world = &self.world;
            self.payload
                .step_free(self.tick_s, self.gravity, |p| world.support_height_below(p));
            if self.payload.state == PayloadState::Resting {
                self.landed_after_drop = true;
            }
        }
    }

    /// The receiver `receiver` let go of a shared hold (an aborted mid-air handover): the
    /// giver carries the payload alone again, as before the hold. The grip figures are taken
    /// again at the next grip, the receiver has carried nothing, and the giver's own carry
    /// goes on.
    fn abort_shared(&mut self, receiver: usize, reports: &[UavTickReport]) {
        self.holders.retain(|&h| h != receiver);
        let Some(&giver) = self.holders.first() else {
            return;
        };
        if let Some(g) = reports.get(giver) {
            self.payload
                .attach(giver, g.state.position_ned, g.state.velocity_ned);
        }
        if let Some(h) = self.roles.receives_at(receiver)
            && let Some(hm) = self.handovers.get_mut(h)
        {
            hm.aborted_holds += 1;
            hm.attach_t = None;
            hm.shared_from = None;
        }
        self.uavs[giver].carry_done = false;
    }

    pub(super) fn close_shared(&mut self, t: f64, giver: usize) {
        if let Some(h) = self.roles.gives_at(giver)
            && let Some(h) = self.handovers.get_mut(h)
            && let Some(from) = h.shared_from
            && h.shared_s.is_none()
        {
            h.shared_s = Some(t - from);
        }
    }
}
