//! The payload's custody by a team (issue 31): the world's team hook (`team_world.rs`) holds
//! the load outside the couplings; these keep [`LoadBody`]'s state and events for it.

use glam::DVec3;

use super::{CustodyEvent, LeftTo, LoadBody};
use crate::dynamics::payload::PayloadState;

impl LoadBody {
    /// The team of `members` (seat order) hooks the resting load at `t_s`: a
    /// [`CustodyEvent::Gripped`] by each, on its support.
    pub(in crate::mission::vehicle) fn hook_team(
        &mut self,
        t_s: f64,
        members: &[usize],
        positions_ned: &[DVec3],
    ) {
        self.team = members.to_vec();
        self.sling_resting = self.payload.state == PayloadState::Resting;
        for (&uav, &gripper_ned) in members.iter().zip(positions_ned) {
            self.events.push(CustodyEvent::Gripped {
                uav,
                time_s: t_s,
                gripper_ned,
                payload_ned: self.payload.position_ned,
                on_support: self.sling_resting,
                shared: false,
            });
        }
    }

    /// The team's load as the world's body set moved it (as [`Self::follow_sling`]; the
    /// events name the team's first member).
    pub(in crate::mission::vehicle) fn follow_team(
        &mut self,
        t_s: f64,
        position_ned: DVec3,
        velocity_ned: DVec3,
        resting: bool,
        lifted_off: bool,
    ) {
        let first = self.team.first().copied();
        self.follow_hooked(t_s, first, position_ned, velocity_ned, resting, lifted_off);
    }

    /// The team's hook opened at `t_s` (`uav`'s gripper first): each member's
    /// [`CustodyEvent::Released`], then the load put down near the drop, or dropped
    /// (`unhook`'s rules). The team is the final carrier. A team that gave its carry up and
    /// `landed` the load puts it down where it rests (a [`CustodyEvent::PutDown`] there: not
    /// delivered, even near the drop).
    pub(in crate::mission::vehicle) fn unhook_team(
        &mut self,
        t_s: f64,
        uav: usize,
        positions_ned: &[DVec3],
        landed: bool,
    ) {
        let members = std::mem::take(&mut self.team);
        // Still `Resting` only if it never lifted off (a set-down leaves it held until now).
        let left_to = if self.payload.state == PayloadState::Resting {
            LeftTo::Support
        } else {
            LeftTo::Free
        };
        for (&m, &position_ned) in members.iter().zip(positions_ned) {
            self.events.push(CustodyEvent::Released {
                uav: m,
                time_s: t_s,
                position_ned,
                left_to: if m == uav { left_to } else { LeftTo::Free },
            });
        }
        if left_to == LeftTo::Support {
            // Never lifted: it stays where it rests.
            self.payload.put_down(self.payload.position_ned);
            return;
        }
        self.final_carrier = Some(uav);
        if landed && self.sling_resting {
            let p = self.payload.position_ned;
            self.payload.put_down(p);
            self.events.push(CustodyEvent::PutDown {
                uav,
                time_s: t_s,
                point_ned: p,
                position_ned: p,
            });
            return;
        }
        self.unhook(uav, t_s);
    }

    /// The members while the team's hook holds the load (empty otherwise).
    pub fn team_holders(&self) -> &[usize] {
        &self.team
    }
}
