//! Judging custody: the physical world's custody events (grips, lift-offs, releases, puts,
//! drops, landings, each at its physics step) turned into the handover figures and the
//! mission's payload facts. The referee moves nothing: the world did
//! ([`crate::mission::vehicle::LoadBody`]).

use super::*;

impl Referee {
    /// Applies the tick's custody events in the order they happened.
    pub(super) fn judge_custody(&mut self, events: &[CustodyEvent]) {
        for e in events {
            match *e {
                CustodyEvent::Gripped {
                    uav,
                    time_s,
                    gripper_ned,
                    payload_ned,
                    on_support,
                    shared,
                } => self.gripped(uav, time_s, gripper_ned, payload_ned, on_support, shared),
                CustodyEvent::LiftedOff { uav, time_s } => {
                    self.support_grip = false;
                    self.note_loaded(uav, time_s);
                }
                CustodyEvent::Released {
                    uav,
                    time_s,
                    left_to,
                    ..
                } => self.released(uav, time_s, left_to),
                CustodyEvent::PutDown {
                    uav,
                    point_ned,
                    position_ned,
                    ..
                } => {
                    if point_ned == self.drop_ned && self.roles.gives_at(uav).is_none() {
                        self.delivered = true;
                    }
                    if let Some(h) = self.points.iter().position(|&p| p == point_ned)
                        && self.roles.gives_at(uav) == Some(h)
                    {
                        let hm = &mut self.handovers[h];
                        let target = self.put_targets[h];
                        hm.put_error.get_or_insert(position_ned.distance(target));
                    }
                }
                CustodyEvent::Dropped {
                    uav,
                    time_s,
                    from_ned,
                } => {
                    if self.drop.is_none() {
                        self.drop = Some(DropInfo {
                            time_s,
                            uav,
                            from_ned,
                        });
                    }
                }
                CustodyEvent::SetDown { uav, .. } => {
                    // Lowered onto a surface on its cable: the carry (and its estimate's
                    // figures) ends here, not at the release.
                    self.uavs[uav].carry_done = true;
                }
                CustodyEvent::Landed { .. } => {
                    if self.drop.is_some() {
                        self.landed_after_drop = true;
                    }
                }
            }
        }
    }

    fn gripped(
        &mut self,
        uav: usize,
        t: f64,
        gripper_ned: DVec3,
        payload_ned: DVec3,
        on_support: bool,
        shared: bool,
    ) {
        if let Some(h) = self.roles.receives_at(uav) {
            let should_grip = payload_ned + self.grip_offsets[h];
            let hm = &mut self.handovers[h];
            if hm.attach_t.is_none() {
                hm.attach_t = Some(t);
                hm.grip_error = Some(gripper_ned.distance(should_grip));
            }
        }
        self.holders.push(uav);
        if shared {
            // Shared hold; the payload stays with the giver.
            if let Some(h) = self.roles.receives_at(uav) {
                self.handovers[h].shared_from = Some(t);
            }
        } else {
            if let Some(h) = self.roles.receives_at(uav) {
                // It took the payload alone (from a platform): the handover is done.
                self.handovers[h].completed = true;
            }
            // Gripped on its platform: the platform keeps the weight until the lift-off.
            self.support_grip = on_support;
        }
        let m = &mut self.uavs[uav];
        if m.attach_t.is_none() {
            m.attach_t = Some(t);
            m.carried = true;
        }
        self.note_loaded(uav, t);
    }

    fn released(&mut self, uav: usize, t: f64, left_to: LeftTo) {
        self.holders.retain(|&h| h != uav);
        match left_to {
            LeftTo::Giver(giver) => {
                // An aborted mid-air handover: the giver carries alone again, as before the
                // hold. The grip figures are taken again at the next grip, the receiver has
                // carried nothing, and the giver's own carry goes on.
                if let Some(h) = self.roles.receives_at(uav) {
                    let hm = &mut self.handovers[h];
                    hm.aborted_holds += 1;
                    hm.attach_t = None;
                    hm.shared_from = None;
                }
                self.uavs[giver].carry_done = false;
                return;
            }
            LeftTo::Receiver(receiver) => {
                self.close_shared(t, uav);
                if let Some(h) = self.roles.gives_at(uav) {
                    // The receiver holds it alone now.
                    self.handovers[h].completed = true;
                }
                self.uavs[uav].carry_done = true;
                self.note_loaded(receiver, t);
            }
            LeftTo::Support => self.support_grip = false,
            LeftTo::Free => {}
        }
        self.last_holder = Some(uav);
        self.uavs[uav].carry_done = true;
    }

    /// `uav` may carry the whole weight alone from `t` on (a lift-off, a grip in the air, the
    /// giver letting go): the start of its mass convergence and pickup window.
    fn note_loaded(&mut self, uav: usize, t: f64) {
        let m = &mut self.uavs[uav];
        if self.holders.as_slice() == [uav]
            && !self.support_grip
            && m.loaded_t.is_none()
            && !m.carry_done
        {
            m.loaded_t = Some(t);
        }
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
