//! The payload as a body of the physical world: resting on a support, held through
//! couplings, falling, and the custody events (gripped, lifted off, released, put down on a
//! platform, dropped, landed) with their physics-step times.
//!
//! The rules, judged at the start of every physics step and at the tick's end on the
//! vehicles' states at that instant (the report's mass switch, made physical): a closed
//! gripper within `attach_radius_m` of a resting payload takes it; in mid-air mode, within
//! `dsync_m` of a payload another vehicle holds, the two share it. A gripper closes on a
//! payload that is nearly still relative to it ([`GRIP_MAX_RELATIVE_SPEED_M_S`]). A gripper
//! that opens lets go: a shared hold's receiver hands it back to the giver (an aborted
//! handover), a giver leaves it to the receiver; the last holder puts it down where it lets
//! go if that is within `attach_radius_m` of a put point (a relay handover point or the final
//! drop), else drops it, and it falls under gravity at the physics rate until it lands on the
//! surface below. The referee judges the mission from these events; it moves nothing.

use glam::DVec3;
use serde::Serialize;

use crate::dynamics::QuadState;
use crate::dynamics::payload::{Payload, PayloadState};
use crate::world::World;

use super::coupling::{CableHook, Coupling, LiftRamp};

#[path = "custody_release.rs"]
mod release;
#[path = "custody_team.rs"]
mod team;
use crate::mission::setup::{HandoverMode, MissionSetup, resting_load_below};

/// Fastest relative motion between a gripper and the payload at which the gripper can close
/// on it [m/s].
pub const GRIP_MAX_RELATIVE_SPEED_M_S: f64 = 0.1;

/// What the gripper feels of the payload at the end of a tick (the world's ground truth; the
/// flight software reads it at the next tick's start).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PayloadContact {
    /// The gripper holds the payload (alone or shared).
    pub attached: bool,
    /// Its share of the payload's mass (half of it while two vehicles hold) [kg].
    pub carried_kg: f64,
    /// Another vehicle holds the payload too (mid-air two-phase transfer in progress).
    pub shared: bool,
    /// Gripped but still resting on its platform: where the vehicle gripped it, NED [m]; its
    /// plant carries `carried_kg · clamp(climb / lift_m, 0, 1)` until the lift-off.
    pub support_grip_ned: Option<DVec3>,
}

/// Where the payload is, as the recorder sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PayloadSnapshot {
    /// Position, world NED [m].
    pub position_ned: DVec3,
    /// State.
    pub state: PayloadPhase,
}

/// Payload state with shared holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "state", content = "uav")]
pub enum PayloadPhase {
    /// On a surface.
    Resting,
    /// Held by one UAV.
    HeldBy(usize),
    /// Held by two UAVs (giver, receiver) during a two-phase mid-air handover.
    Shared(usize, usize),
    /// Falling.
    Falling,
}

/// What became of the payload when a holder let go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "to", content = "uav")]
pub enum LeftTo {
    /// A shared hold's receiver let go: the giver (this index) carries it alone again.
    Giver(usize),
    /// A giver let go of a shared hold: the receiver (this index) carries it alone now.
    Receiver(usize),
    /// Let go before the lift-off: it never left its platform.
    Support,
    /// Nobody holds it any more: a [`CustodyEvent::PutDown`] or [`CustodyEvent::Dropped`]
    /// follows at the same instant.
    Free,
}

/// A change of custody, at the physics step it happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "event")]
pub enum CustodyEvent {
    /// A closed gripper took hold of the payload.
    Gripped {
        /// The vehicle.
        uav: usize,
        /// When [s].
        time_s: f64,
        /// Its centre then, NED [m].
        gripper_ned: DVec3,
        /// The payload's position then, NED [m].
        payload_ned: DVec3,
        /// It still rests on its platform (the weight comes on with the climb).
        on_support: bool,
        /// Another vehicle holds it too (a mid-air shared hold begins).
        shared: bool,
    },
    /// The holder has taken the whole weight off the platform.
    LiftedOff {
        /// The holder.
        uav: usize,
        /// When [s].
        time_s: f64,
    },
    /// A holder's gripper opened.
    Released {
        /// The vehicle.
        uav: usize,
        /// When [s].
        time_s: f64,
        /// Its centre then, NED [m].
        position_ned: DVec3,
        /// Who or what has the payload now.
        left_to: LeftTo,
    },
    /// Let go at a put point: the payload rests there (landed on the platform).
    PutDown {
        /// The vehicle that let go.
        uav: usize,
        /// When [s].
        time_s: f64,
        /// The put point, NED [m].
        point_ned: DVec3,
        /// Where it rests, NED [m] (where it was let go).
        position_ned: DVec3,
    },
    /// Let go anywhere else: the payload falls.
    Dropped {
        /// The vehicle that let go.
        uav: usize,
        /// When [s].
        time_s: f64,
        /// Where it was let go, NED [m].
        from_ned: DVec3,
    },
    /// A hooked load was lowered onto a surface (the cable slackens): its carry is over.
    SetDown {
        /// The holder.
        uav: usize,
        /// When [s].
        time_s: f64,
        /// Where it rests, NED [m].
        position_ned: DVec3,
    },
    /// A falling payload came to rest on the surface below.
    Landed {
        /// When [s].
        time_s: f64,
        /// Where, NED [m].
        position_ned: DVec3,
    },
}

/// A vehicle's gripper as the custody rules see it at one instant.
#[derive(Debug, Clone, Copy)]
pub(super) struct GripperAt {
    pub position_ned: DVec3,
    pub velocity_ned: DVec3,
    pub closed: bool,
}

/// The payload body and the couplings that hold it.
#[derive(Debug, Clone)]
pub struct LoadBody {
    payload: Payload,
    /// The couplings holding it, the one it follows first (a shared hold's giver).
    couplings: Vec<Coupling>,
    world: World,
    gravity_m_s2: f64,
    lift_m: f64,
    attach_radius_m: f64,
    /// Mid-air mode: a second gripper within this of a held payload shares it [m].
    shared_reach_m: Option<f64>,
    /// Where a payload let go within `attach_radius_m` is put down, NED [m].
    put_points_ned: Vec<DVec3>,
    drop_ned: DVec3,
    /// The last carrier: the payload it puts down at the drop is delivered (never gripped
    /// again).
    final_carrier: Option<usize>,
    delivered: bool,
    /// `payload.attach = "cable"`: the cable's length and the load's radius [m]; whether a
    /// hooked load rests on a surface (the world's body set says so each step).
    cable: Option<(f64, f64)>,
    sling_resting: bool,
    /// A hanging load's drag coefficient `½ ρ C_D A` [kg/m].
    drag_kg_m: f64,
    /// A team's members (vehicle indices, seat order) while the world's team hook holds the
    /// load (`team_world.rs`): custody by the team, outside the couplings.
    team: Vec<usize>,
    events: Vec<CustodyEvent>,
}

impl LoadBody {
    /// The payload of `setup`, resting at its pickup point.
    pub fn new(setup: &MissionSetup) -> LoadBody {
        let relay = setup.handover.mode == HandoverMode::Relay;
        let cable = setup
            .attach
            .cable_length_m()
            .map(|l| (l, setup.payload_radius_m));
        // A hooked load (one cable or a team's) rests on the surface below the pickup.
        let hung = cable
            .map(|(_, r)| r)
            .or((!setup.roles.teams().is_empty()).then_some(setup.payload_radius_m));
        let start_ned = match hung {
            Some(r) => {
                resting_load_below(&setup.world, setup.pickup_ned, r).unwrap_or(setup.pickup_ned)
            }
            None => setup.pickup_ned,
        };
        LoadBody {
            payload: Payload::resting(setup.payload_mass_kg, start_ned),
            couplings: Vec::with_capacity(2),
            world: setup.world.clone(),
            gravity_m_s2: setup.uavs[0].vehicle.gravity_m_s2,
            lift_m: setup.lift_m,
            attach_radius_m: setup.attach_radius_m,
            shared_reach_m: (setup.handover.mode == HandoverMode::MidAir)
                .then_some(setup.handover.dsync_m),
            put_points_ned: if relay {
                setup.handover.points_ned.clone()
            } else {
                Vec::new()
            },
            drop_ned: setup.drop_ned,
            final_carrier: setup.roles.last_carrier(),
            delivered: false,
            cable,
            sling_resting: true,
            drag_kg_m: setup.payload_drag_kg_m,
            team: Vec::new(),
            events: Vec::new(),
        }
    }

    /// `payload.attach = "cable"`: the cable's length and the load's radius [m].
    pub fn cable(&self) -> Option<(f64, f64)> {
        self.cable
    }

    /// A hanging load's drag coefficient `½ ρ C_D A` [kg/m] (`payload.drag_kg_m`).
    pub fn drag_kg_m(&self) -> f64 {
        self.drag_kg_m
    }

    /// The vehicle that holds it by a cable, if one does.
    pub(super) fn cable_holder(&self) -> Option<usize> {
        self.couplings.iter().find_map(|c| match c {
            Coupling::Cable(h) => Some(h.holder),
            Coupling::Rigid(_) => None,
        })
    }

    /// A hooked load as the world's body set moved it (`resting`: on a surface; `lifted_off`
    /// it left its support at this step: an event at `t_s`, as is a set-down).
    pub(super) fn follow_sling(
        &mut self,
        t_s: f64,
        position_ned: DVec3,
        velocity_ned: DVec3,
        resting: bool,
        lifted_off: bool,
    ) {
        let holder = self.cable_holder();
        if lifted_off && holder.is_some() {
            for c in &mut self.couplings {
                if let Coupling::Cable(h) = c {
                    h.on_support = false;
                }
            }
        }
        self.follow_hooked(t_s, holder, position_ned, velocity_ned, resting, lifted_off);
    }

    /// A load on cables as the world's body set moved it, held (once it lifts off) by
    /// `holder` (the cable's holder, or a team's first member): its state, the lift-off and
    /// set-down events at `t_s`.
    pub(super) fn follow_hooked(
        &mut self,
        t_s: f64,
        holder: Option<usize>,
        position_ned: DVec3,
        velocity_ned: DVec3,
        resting: bool,
        lifted_off: bool,
    ) {
        self.payload.position_ned = position_ned;
        self.payload.velocity_ned = velocity_ned;
        let landed = resting && !self.sling_resting;
        self.sling_resting = resting;
        let Some(holder) = holder else {
            return;
        };
        if lifted_off {
            self.payload.state = PayloadState::HeldBy(holder);
            self.events.push(CustodyEvent::LiftedOff {
                uav: holder,
                time_s: t_s,
            });
        } else if landed {
            self.events.push(CustodyEvent::SetDown {
                uav: holder,
                time_s: t_s,
                position_ned,
            });
        }
    }

    /// The payload (mass, position, velocity, resting / held / falling).
    pub fn payload(&self) -> &Payload {
        &self.payload
    }

    /// The world's surfaces.
    pub(super) fn world(&self) -> &World {
        &self.world
    }

    /// The couplings holding it.
    pub fn couplings(&self) -> &[Coupling] {
        &self.couplings
    }

    /// Whether vehicle `i` holds it.
    pub fn held_by(&self, i: usize) -> bool {
        self.couplings.iter().any(|c| c.holder() == i)
    }

    /// The events since the last [`Self::take_events`].
    pub fn take_events(&mut self) -> Vec<CustodyEvent> {
        std::mem::take(&mut self.events)
    }

    /// Where it is.
    pub fn snapshot(&self) -> PayloadSnapshot {
        let state = match (self.payload.state, self.couplings.as_slice()) {
            (PayloadState::HeldBy(h), []) if !self.team.is_empty() => PayloadPhase::HeldBy(h),
            (_, [a, b, ..]) => PayloadPhase::Shared(a.holder(), b.holder()),
            (_, [a]) => PayloadPhase::HeldBy(a.holder()),
            (PayloadState::Falling, _) => PayloadPhase::Falling,
            _ => PayloadPhase::Resting,
        };
        PayloadSnapshot {
            position_ned: self.payload.position_ned,
            state,
        }
    }

    /// What vehicle `i`'s gripper feels.
    pub fn contact(&self, i: usize) -> PayloadContact {
        if self.team.contains(&i) {
            return PayloadContact {
                attached: true,
                carried_kg: self.payload.mass_kg / self.team.len() as f64,
                shared: false,
                support_grip_ned: None,
            };
        }
        if !self.held_by(i) {
            return PayloadContact::default();
        }
        PayloadContact {
            attached: true,
            carried_kg: self.share_kg(),
            shared: self.couplings.len() > 1,
            support_grip_ned: self.couplings.first().and_then(Coupling::support_grip_ned),
        }
    }

    fn share_kg(&self) -> f64 {
        self.payload.mass_kg / self.couplings.len().max(1) as f64
    }

    /// Whether a gripper's state disagrees with custody (closed and not holding, or open and
    /// holding): only then can the rules change anything.
    pub(super) fn may_change(&self, i: usize, closed: bool) -> bool {
        closed != self.held_by(i)
    }

    /// Judges grips (in vehicle order, so a receiver closing in the step its giver opens
    /// takes the payload over), then releases, at time `t_s` on `grippers` (by vehicle).
    pub(super) fn judge(&mut self, t_s: f64, grippers: &[GripperAt]) {
        for (i, g) in grippers.iter().enumerate() {
            if !g.closed || self.held_by(i) || self.delivered {
                continue;
            }
            let reach = match (
                self.payload.state,
                self.couplings.len(),
                self.shared_reach_m,
            ) {
                (PayloadState::Resting, 0, _) => self.attach_radius_m,
                (_, 1, Some(dsync)) => dsync,
                _ => continue,
            };
            if let Some((length_m, _)) = self.cable {
                // A hook reaches a resting load within the cable's length, nearly above it
                // (the load starts on the surface below the pickup: `new`).
                let off = g.position_ned - self.payload.position_ned;
                if !self.couplings.is_empty()
                    || off.length() > length_m
                    || off.truncate().length() > self.attach_radius_m
                    || g.velocity_ned.length() > GRIP_MAX_RELATIVE_SPEED_M_S
                {
                    continue;
                }
                self.events.push(CustodyEvent::Gripped {
                    uav: i,
                    time_s: t_s,
                    gripper_ned: g.position_ned,
                    payload_ned: self.payload.position_ned,
                    on_support: true,
                    shared: false,
                });
                self.couplings.push(Coupling::Cable(CableHook {
                    holder: i,
                    on_support: true,
                }));
                self.sling_resting = true;
                continue;
            }
            if g.position_ned.distance(self.payload.position_ned) > reach {
                continue;
            }
            let payload_v = if self.couplings.is_empty() {
                DVec3::ZERO
            } else {
                self.payload.velocity_ned
            };
            if (g.velocity_ned - payload_v).length() > GRIP_MAX_RELATIVE_SPEED_M_S {
                continue;
            }
            let first = self.couplings.is_empty();
            let on_support =
                first && self.payload.state == PayloadState::Resting && self.lift_m > 0.0;
            self.events.push(CustodyEvent::Gripped {
                uav: i,
                time_s: t_s,
                gripper_ned: g.position_ned,
                payload_ned: self.payload.position_ned,
                on_support,
                shared: !first,
            });
            self.couplings
                .push(Coupling::rigid(i, on_support.then_some(g.position_ned)));
            if first && !on_support {
                self.payload.attach(i, g.position_ned, g.velocity_ned);
            }
        }
        for (i, g) in grippers.iter().enumerate() {
            if g.closed || !self.held_by(i) {
                continue;
            }
            let was_first = self.couplings.first().map(Coupling::holder) == Some(i);
            let had_support = self.couplings.first().and_then(Coupling::support_grip_ned);
            if let Some(Coupling::Cable(h)) = self.couplings.first().copied() {
                self.couplings.clear();
                let left_to = if h.on_support {
                    LeftTo::Support
                } else {
                    LeftTo::Free
                };
                self.events.push(CustodyEvent::Released {
                    uav: i,
                    time_s: t_s,
                    position_ned: g.position_ned,
                    left_to,
                });
                if left_to == LeftTo::Support {
                    self.payload.put_down(self.payload.position_ned);
                } else {
                    self.unhook(i, t_s);
                }
                continue;
            }
            self.couplings.retain(|c| c.holder() != i);
            let left_to = if let Some(other) = self.couplings.first().map(Coupling::holder) {
                // The other holder carries it alone from here.
                let o = &grippers[other];
                self.payload.attach(other, o.position_ned, o.velocity_ned);
                if was_first {
                    LeftTo::Receiver(other)
                } else {
                    LeftTo::Giver(other)
                }
            } else if had_support.is_some() {
                LeftTo::Support
            } else {
                LeftTo::Free
            };
            self.events.push(CustodyEvent::Released {
                uav: i,
                time_s: t_s,
                position_ned: g.position_ned,
                left_to,
            });
            if left_to == LeftTo::Free {
                self.let_go(i, t_s, g);
            }
        }
    }

    /// The payload mass each holder's plant carries over the step starting at `t_s`, the
    /// holders' states at that instant given by `state` (`load_kg` by vehicle, zero for the
    /// others); a lift-off at this step is an event at `t_s`.
    pub(super) fn plant_loads<'a>(
        &mut self,
        t_s: f64,
        state: impl Fn(usize) -> &'a QuadState,
        load_kg: &mut [f64],
    ) {
        load_kg.fill(0.0);
        let share = self.share_kg();
        let ramp = LiftRamp {
            world: &self.world,
            lift_m: self.lift_m,
        };
        for c in &mut self.couplings {
            let h = c.holder();
            let s = state(h);
            let (kg, lifted) = c.plant_load_kg(share, s, ramp);
            load_kg[h] = kg;
            if lifted {
                self.payload.attach(h, s.position_ned, s.velocity_ned);
                self.events.push(CustodyEvent::LiftedOff {
                    uav: h,
                    time_s: t_s,
                });
            }
        }
    }

    /// Moves the payload over the step that ends at `t_end_s`: with the coupling it follows
    /// (its holder's new `state`), or falling under gravity for `dt_s` until it lands.
    pub(super) fn follow<'a>(
        &mut self,
        dt_s: f64,
        t_end_s: f64,
        state: impl Fn(usize) -> &'a QuadState,
    ) {
        match self.couplings.first() {
            // Still on its platform until the lift-off.
            // The world's body set moves a hooked load (`follow_sling`).
            Some(Coupling::Cable(_)) => {}
            Some(Coupling::Rigid(g)) if g.support_grip_ned.is_some() => {}
            Some(Coupling::Rigid(g)) => {
                let s = state(g.holder);
                self.payload.carry(s.position_ned, s.velocity_ned);
            }
            None if self.payload.state == PayloadState::Falling => {
                let world = &self.world;
                self.payload
                    .step_free(dt_s, self.gravity_m_s2, |p| world.support_height_below(p));
                if self.payload.state == PayloadState::Resting {
                    self.events.push(CustodyEvent::Landed {
                        time_s: t_end_s,
                        position_ned: self.payload.position_ned,
                    });
                }
            }
            None => {}
        }
    }
}
