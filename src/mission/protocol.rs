//! Every message of the mission, on one page.
//!
//! Two kinds of traffic exist:
//! * **radio** ([`RadioMessage`]): UAV ↔ coordinator and coordinator → estimator. It always
//!   goes through [`super::link::RadioLink`], which delays, jitters and drops it. The
//!   coordinator's *decisions* only ever use radio traffic, so it sees the world late.
//! * **on-board / ground truth**: a UAV's tick input and report ([`super::uav::UavTickInput`],
//!   [`super::uav::UavTickReport`]) and the estimator sample. These are not radio: the
//!   estimator sits on the UAV, and the report's ground-truth state is what the referee
//!   (payload physics, safety monitor, metrics) measures.

use glam::DVec3;
use serde::Serialize;

use super::planner::{Leg, NoPlanner};

/// Who sends or receives a radio message. Ordered, so mailboxes sort canonically.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind", content = "index")]
pub enum Endpoint {
    /// The ground station's mission coordinator.
    Coordinator,
    /// UAV number `i` in relay order (0-based).
    Uav(usize),
    /// The mass estimator on board UAV `i`.
    Estimator(usize),
}

impl Endpoint {
    /// The UAV whose radio link carries a message between this endpoint and the coordinator
    /// (`None` for the coordinator itself).
    pub fn uav_index(self) -> Option<usize> {
        match self {
            Endpoint::Coordinator => None,
            Endpoint::Uav(i) | Endpoint::Estimator(i) => Some(i),
        }
    }
}

/// One radio message.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RadioMessage {
    /// Sender.
    pub from: Endpoint,
    /// Receiver.
    pub to: Endpoint,
    /// Tick at whose end the message was sent.
    pub sent_tick: u64,
    /// What it says.
    pub body: RadioBody,
}

/// The content of a radio message.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "type")]
pub enum RadioBody {
    /// UAV → coordinator, every tick.
    Telemetry(Telemetry),
    /// UAV → coordinator, when something happens.
    Event(UavEvent),
    /// Coordinator → UAV.
    Command(Command),
    /// Coordinator → estimator: start from this payload mass when the UAV attaches (the
    /// article's mass inheritance, `m_est_uav2 = m_est_uav1`). Duplicates (resends) of the
    /// same handover are ignored.
    InheritMass {
        /// Which handover (0 = between UAV 0 and UAV 1).
        handover: usize,
        /// The giver's last payload-mass estimate [kg].
        payload_mass_kg: f64,
    },
}

/// What a UAV tells the ground about itself (a MAVLink-like position report).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Telemetry {
    /// Simulated time of the measurement [s].
    pub time_s: f64,
    /// Measured position, world NED [m].
    pub position_ned: DVec3,
    /// Measured velocity, world NED [m/s].
    pub velocity_ned: DVec3,
    /// Mission phase.
    pub phase: Phase,
    /// The gripper holds the payload (alone or shared).
    pub attached: bool,
    /// The payload-mass estimate the controller currently uses [kg].
    pub payload_estimate_kg: f64,
    /// Everything the UAV has reported as events so far, repeated in every message: one
    /// telemetry message that gets through restores whatever events the radio lost.
    pub progress: Progress,
}

/// What a UAV has done so far (the state behind its [`UavEvent`]s). Each field only ever goes
/// from `None` to `Some` (a replan replaces the earlier one), so the coordinator can merge
/// copies in any order and as often as the radio delivers them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Progress {
    /// Start time of each leg, by [`Leg::index`] [s].
    pub leg_started_s: [Option<f64>; 3],
    /// The last new path for leg 0: when the UAV started flying it and its duration [s].
    pub to_pickup_replanned: Option<(f64, f64)>,
    /// When and where the gripper first held the payload.
    pub attached: Option<Stamp>,
    /// When and where the gripper opened, and the estimate just before.
    pub released: Option<ReleaseStamp>,
    /// The last handover whose inherited mass the on-board estimator holds (pending or
    /// applied): the receipt for [`RadioBody::InheritMass`].
    pub inherited_handover: Option<usize>,
}

/// When and where something happened on board.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stamp {
    /// When [s].
    pub time_s: f64,
    /// Where the UAV was, world NED [m].
    pub position_ned: DVec3,
}

/// A release, as a UAV keeps it for its telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReleaseStamp {
    /// When and where.
    pub at: Stamp,
    /// The payload-mass estimate just before release [kg].
    pub payload_estimate_kg: f64,
}

impl Progress {
    /// Records `event` (idempotent: a second copy changes nothing).
    pub fn record(&mut self, event: &UavEvent) {
        match *event {
            UavEvent::LegStarted { leg, time_s, .. } => {
                self.leg_started_s[leg.index()].get_or_insert(time_s);
            }
            UavEvent::Replanned {
                leg: Leg::ToPickup,
                time_s,
                duration_s,
                ..
            } if self.to_pickup_replanned.is_none_or(|(t, _)| time_s >= t) => {
                self.to_pickup_replanned = Some((time_s, duration_s));
            }
            UavEvent::Attached {
                time_s,
                position_ned,
            } => {
                self.attached.get_or_insert(Stamp {
                    time_s,
                    position_ned,
                });
            }
            UavEvent::Released {
                time_s,
                position_ned,
                payload_estimate_kg,
            } => {
                self.released.get_or_insert(ReleaseStamp {
                    at: Stamp {
                        time_s,
                        position_ned,
                    },
                    payload_estimate_kg,
                });
            }
            _ => {}
        }
    }

    /// Merges another copy (from telemetry, possibly older or newer than what is known).
    pub fn merge(&mut self, other: &Progress) {
        for (mine, theirs) in self.leg_started_s.iter_mut().zip(other.leg_started_s) {
            *mine = mine.or(theirs);
        }
        if let Some((t, _)) = other.to_pickup_replanned
            && self.to_pickup_replanned.is_none_or(|(mine, _)| t >= mine)
        {
            self.to_pickup_replanned = other.to_pickup_replanned;
        }
        self.attached = self.attached.or(other.attached);
        self.released = self.released.or(other.released);
        self.inherited_handover = self.inherited_handover.max(other.inherited_handover);
    }

    /// The events this copy knows of that `known` does not (what the radio lost), in
    /// mission order.
    pub fn news_since(&self, known: &Progress) -> Vec<UavEvent> {
        let mut news = Vec::new();
        if let (Some(a), None) = (self.attached, known.attached) {
            news.push(UavEvent::Attached {
                time_s: a.time_s,
                position_ned: a.position_ned,
            });
        }
        if let (Some(r), None) = (self.released, known.released) {
            news.push(UavEvent::Released {
                time_s: r.at.time_s,
                position_ned: r.at.position_ned,
                payload_estimate_kg: r.payload_estimate_kg,
            });
        }
        news
    }
}

/// Something a UAV reports once.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "event")]
pub enum UavEvent {
    /// The UAV entered `phase` at `time_s`.
    PhaseChanged {
        /// New phase.
        phase: Phase,
        /// When [s].
        time_s: f64,
    },
    /// The UAV started leg `leg` at
    /// `time_s`; the leg's planned duration lets the coordinator predict arrivals.
    LegStarted {
        /// Leg index.
        leg: Leg,
        /// Start time [s].
        time_s: f64,
        /// Planned duration of the leg, without holds [s].
        duration_s: f64,
    },
    /// The gripper closed on the payload.
    Attached {
        /// When [s].
        time_s: f64,
        /// Where the UAV was, world NED [m].
        position_ned: DVec3,
    },
    /// The gripper opened.
    Released {
        /// When [s].
        time_s: f64,
        /// Where the UAV was, world NED [m].
        position_ned: DVec3,
        /// The payload-mass estimate just before release [kg].
        payload_estimate_kg: f64,
    },
    /// A mid-air receiver let go of the payload it held together with the giver: no
    /// `Release` reached the giver within `handover.shared_hold_timeout_s`. The giver keeps
    /// the payload; the receiver grips again `handover.regrip_after_s` later.
    HandoverAborted {
        /// When [s].
        time_s: f64,
        /// Where the receiver was, world NED [m].
        position_ned: DVec3,
        /// Aborted holds so far, this one included.
        attempt: u32,
        /// How long the two had held it together [s].
        shared_s: f64,
    },
    /// A team member short of its share: its team gave its carry up for it (at its thrust
    /// limit with the load beyond its path's planning margin; `vehicle::team_abort`) and will
    /// land the load below or hold it.
    TeamGaveUp {
        /// When the team gave up [s].
        time_s: f64,
        /// The load's distance from its path then [m].
        load_error_m: f64,
        /// The plan's margin it was beyond [m].
        margin_m: f64,
    },
    /// The UAV's mission software is back after a crash (a `crash` fault with `actor =
    /// "uav"`): it decides, hears and sends again, from its flight log.
    SoftwareRestarted {
        /// When [s].
        time_s: f64,
        /// How long it was down [s].
        down_s: f64,
    },
    /// The UAV stopped its reference: a moving obstacle will cross its path, or it gives way
    /// to another UAV.
    HoldStarted {
        /// When [s].
        time_s: f64,
        /// What it holds for.
        cause: HoldCause,
    },
    /// The reference runs again.
    HoldEnded {
        /// When [s].
        time_s: f64,
    },
    /// After a long hold the UAV flies a new path for the rest of leg `leg`.
    Replanned {
        /// When [s].
        time_s: f64,
        /// Leg index.
        leg: Leg,
        /// Length of the new path [m].
        length_m: f64,
        /// Its duration [s].
        duration_s: f64,
    },
    /// The planner found no path around the movers and UAVs in the way; the UAV holds on.
    ReplanFailed {
        /// When [s].
        time_s: f64,
        /// Leg index.
        leg: Leg,
        /// Why no planner answered (`None`: the planner found no path).
        planner: Option<NoPlanner>,
    },
}

/// What the coordinator decided or heard at the end of one tick, for the logs and the
/// recording: the handover protocol's story (request, grant, confirm). The mission never reads
/// these; they are returned in [`super::CoordinatorOutput::events`] and the plain loop ignores
/// them.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum CoordinatorEvent {
    /// A command (or a mass inheritance) sent for the first time: a decision of this tick.
    Issued {
        /// Receiver.
        to: Endpoint,
        /// A [`RadioBody::Command`] or [`RadioBody::InheritMass`].
        body: RadioBody,
    },
    /// A command sent again because its effect has not been seen yet (the radio may have lost
    /// it or its confirmation).
    Resent {
        /// Receiver.
        to: Endpoint,
        /// What is sent again.
        body: RadioBody,
        /// Sends so far, this one included (2 for the first resend).
        sends: u32,
    },
    /// A UAV event the handover protocol waits for, as the radio delivered it: a receiver's
    /// [`UavEvent::Attached`] or a giver's [`UavEvent::Released`].
    Heard {
        /// The UAV that sent it.
        uav: usize,
        /// What it reported (its `time_s` is when it happened on board).
        event: UavEvent,
        /// How the coordinator learnt it: the event itself, or (the event lost) the
        /// [`Progress`] of a later telemetry message.
        via: HeardVia,
    },
    /// A command's effect was seen (telemetry or event): it is no longer resent.
    Confirmed {
        /// Receiver of the command.
        to: Endpoint,
        /// The command.
        body: RadioBody,
        /// How many times it was sent.
        sends: u32,
    },
}

/// How the coordinator learnt of a UAV event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeardVia {
    /// The event message arrived.
    Event,
    /// Telemetry's [`Progress`] told it first: the event was lost or is late (a UAV sends
    /// an event before the telemetry of the same tick).
    Telemetry,
}

/// What the coordinator asks of a UAV. Commands are idempotent: the coordinator resends
/// them until telemetry shows their effect (the radio may lose them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "command")]
pub enum Command {
    /// Start leg 0 (home → pickup) at `start_time_s`, or at once if that time has passed.
    Depart {
        /// Requested start [s].
        start_time_s: f64,
    },
    /// Relay: the platform is free; move in from the standoff point and pick the payload up.
    PickupClear,
    /// Close the gripper when the payload is within reach (distance-trigger protocol; under
    /// two-phase the receiver arms itself on arrival).
    Grip,
    /// Open the gripper now.
    Release,
}

/// What a UAV holds for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HoldCause {
    /// A moving obstacle will cross its path within the horizon.
    Mover,
    /// It gives way to this UAV (index in relay order), whose intent meets its path.
    Uav(usize),
}

/// Mission phase of one UAV (the article's stages).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    /// Hovering at home, waiting for `Depart`.
    Idle,
    /// First segment of leg 0.
    Takeoff,
    /// Rest of leg 0 up to the final approach (receivers end it at their standoff point beside the handover point).
    ToPickup,
    /// Final approach to the pickup point, attach, pause.
    Pickup,
    /// Leg 1 up to the final approach of the drop (or handover) point.
    Transport,
    /// Final approach to the drop/handover point, release (or mid-air transfer), pause.
    Handover,
    /// Leg 2 up to its final approach.
    Return,
    /// A transit UAV's leg after its take-off, to its goal (where it then hovers, done).
    Transit,
    /// Final descent to home.
    Land,
    /// Landed at home; nothing more to do.
    Done,
}

impl Phase {
    /// Lower-case name as people read it ("to-pickup").
    pub fn name(self) -> &'static str {
        match self {
            Phase::Idle => "idle",
            Phase::Takeoff => "takeoff",
            Phase::ToPickup => "to-pickup",
            Phase::Pickup => "pickup",
            Phase::Transport => "transport",
            Phase::Handover => "handover",
            Phase::Return => "return",
            Phase::Transit => "transit",
            Phase::Land => "land",
            Phase::Done => "done",
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
