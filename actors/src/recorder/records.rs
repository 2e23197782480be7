//! Plain input records for the [`Recorder`](super::Recorder).
//!
//! The runtime fills these from its own state; they carry no Rerun types and depend on
//! nothing but `glam` (re-exported by the core as [`skyrelay::DVec3`]) and the story's
//! [`EventLevel`]. Every position and
//! vector is in the world **NED** frame (x north, y east, z down) like the rest of the
//! simulator; the recorder converts to its display frame (ENU, see the module docs of
//! [`recorder`](super)) at one place.

use std::borrow::Cow;

use skyrelay::DVec3;

/// The events' severity is the story's ([`crate::story`]: one wording and level for the log and
/// the recording).
pub use crate::story::EventLevel;

/// Shape of an obstacle, in its own body frame (NED axes before yaw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeRecord {
    /// Box with the given half extents [m] along the body x (north), y (east), z (down) axes.
    /// Thin walls are boxes too.
    Cuboid {
        /// Half extents [m].
        half_extents_m: DVec3,
    },
    /// Vertical cylinder (axis along z).
    Cylinder {
        /// Radius [m].
        radius_m: f64,
        /// Half of the height [m].
        half_height_m: f64,
    },
}

/// A static obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleRecord {
    /// Name, used as the entity name (`world/obstacles/<name>`).
    pub name: String,
    /// Shape in the body frame.
    pub shape: ShapeRecord,
    /// Centre of the shape, world NED [m].
    pub center_ned: DVec3,
    /// Yaw about the NED down axis [rad] (north towards east).
    pub yaw_rad: f64,
}

/// A moving obstacle's constant description; its position comes with each frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingObstacleRecord {
    /// Name, used as the entity name (`world/movers/<name>`).
    pub name: String,
    /// Shape in the body frame (not rotated while moving).
    pub shape: ShapeRecord,
}

/// What a named mission point is for; sets its colour in the viewer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PointKind {
    /// A UAV's take-off / home point.
    Home,
    /// Where the payload is picked up.
    Pickup,
    /// Where one UAV hands the payload to the next.
    Handover,
    /// Where the payload is finally put down.
    Drop,
    /// Anything else worth a label.
    Other,
}

/// A named point of the mission (pickup, handover, drop, homes).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedPoint {
    /// Label shown next to the point, also the entity name (`world/points/<name>`).
    pub name: String,
    /// Role of the point.
    pub kind: PointKind,
    /// Position, world NED [m].
    pub position_ned: DVec3,
}

/// A spherical handover zone: where the coordinator counts the receiver as arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct HandoverZoneRecord {
    /// Name, used as the entity name (`world/handover_zones/<name>`).
    pub name: String,
    /// Centre, world NED [m].
    pub center_ned: DVec3,
    /// Radius [m] (the referee's `zone_radius`: the report's `dsync` in a relay).
    pub radius_m: f64,
    /// What the radius is called in the zone's label: `dsync` where the zone is the report's
    /// sync distance, `zone` where it is larger (mid-air: both meeting positions with the
    /// grip radius to spare).
    pub radius_name: &'static str,
}

/// A UAV's constant description.
#[derive(Debug, Clone, PartialEq)]
pub struct UavInfo {
    /// Name (`uav1`, …), used in entity paths and series names.
    pub name: String,
    /// Body radius, centre to rotor tip [m]; the body is drawn at this true size.
    pub arm_length_m: f64,
    /// Radius of the UAV's clearance sphere (the referee's collision sphere) [m]; drawn as a
    /// wireframe that can be hidden on its own (`world/uavs/<uav>/clearance`).
    pub clearance_radius_m: f64,
}

/// A radio link whose latency and losses are plotted.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkInfo {
    /// Name, e.g. `uav1->coordinator`; used in entity paths (sanitised) and series names.
    pub name: String,
}

/// Everything that does not change during a run, logged once as static data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneRecord {
    /// Scenario name (part of the recording id).
    pub scenario: String,
    /// Seed of the run (part of the recording id).
    pub seed: u64,
    /// Fingerprint of the whole effective input (part of the recording id, see
    /// [`recording_id`](super::recording_id)); 0 when the caller has none.
    pub input_fingerprint: u64,
    /// Flight volume: `(min_ned, max_ned)` corners [m], if bounded.
    pub bounds_ned: Option<(DVec3, DVec3)>,
    /// Static obstacles.
    pub obstacles: Vec<ObstacleRecord>,
    /// Moving obstacles; [`FrameRecord::moving_obstacles_ned`] follows this order.
    pub moving_obstacles: Vec<MovingObstacleRecord>,
    /// Named mission points.
    pub points: Vec<NamedPoint>,
    /// Handover zones.
    pub handover_zones: Vec<HandoverZoneRecord>,
    /// UAVs; [`FrameRecord::uavs`] follows this order.
    pub uavs: Vec<UavInfo>,
    /// Half extents of the payload box [m], if there is a payload.
    pub payload_half_extents_m: Option<DVec3>,
    /// The payload's cable length [m], if it hangs on a cable (`payload.attach = "cable"`):
    /// the recording then has the cable as a line and its tension and swing angle plotted.
    pub cable_length_m: Option<f64>,
    /// A team carry's members (UAV indices, seat order; empty without one): every member's
    /// cable is drawn and each one's tension and swing plotted.
    pub team_members: Vec<usize>,
    /// Radio links; [`FrameRecord::links`] follows this order.
    pub links: Vec<LinkInfo>,
}

/// A planned path and its smoothed trajectory for one UAV and one leg.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanRecord {
    /// Index of the UAV in [`SceneRecord::uavs`].
    pub uav: usize,
    /// Leg number (0, 1, …) of this UAV's mission.
    pub leg: usize,
    /// Short description, e.g. `home -> pickup`.
    pub label: String,
    /// Step at which the plan became known.
    pub step: u64,
    /// Simulated time at which the plan became known [s].
    pub time_s: f64,
    /// Planner waypoints, world NED [m].
    pub waypoints_ned: Vec<DVec3>,
    /// Sampled smoothed trajectory, world NED [m].
    pub trajectory_ned: Vec<DVec3>,
    /// RRT tree edges, world NED [m]; drawn only with `RecorderOptions::record_tree`.
    pub tree_edges_ned: Vec<(DVec3, DVec3)>,
}

/// One UAV's state at a frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UavSample {
    /// Position, world NED [m].
    pub position_ned: DVec3,
    /// Attitude roll, pitch, yaw (ZYX, body forward-right-down) [rad].
    pub attitude_rpy_rad: DVec3,
    /// Desired (reference) position, world NED [m].
    pub desired_position_ned: DVec3,
    /// Position error `p_d - p`, world NED [m].
    pub position_error_ned: DVec3,
    /// Velocity error `v_d - v`, world NED [m/s].
    pub velocity_error_ned: DVec3,
    /// Velocity `v`, world NED [m/s].
    pub velocity_ned: DVec3,
    /// Desired velocity `v_d`, world NED [m/s].
    pub desired_velocity_ned: DVec3,
    /// Desired (feed-forward) acceleration `a_d`, world NED [m/s²].
    pub desired_acceleration_ned: DVec3,
    /// The controller's yaw reference `ψ_d` [rad], `ψ̇_d` [rad/s], `ψ̈_d` [rad/s²].
    pub yaw_reference: DVec3,
    /// Yaw `ψ` [rad] and yaw rate `ψ̇` [rad/s] (Euler-angle rate).
    pub yaw_and_rate: [f64; 2],
    /// Attitude error `η_d - η` (roll, pitch, yaw) [rad].
    pub attitude_error_rpy_rad: DVec3,
    /// True total mass, UAV plus held payload [kg].
    pub true_mass_kg: f64,
    /// Estimated total mass used by the controller [kg].
    pub estimated_mass_kg: f64,
    /// Collective thrust `u_T` [N].
    pub thrust_n: f64,
    /// Body torques `τ_b` (about body x, y, z, FRD) [N m].
    pub torque_body_nm: DVec3,
    /// Mission phase name (e.g. `takeoff`, `to_pickup`); a change is logged as an event.
    pub phase: Cow<'static, str>,
    /// Whether this UAV holds the payload.
    pub holds_payload: bool,
}

/// The payload at a frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PayloadSample {
    /// Position, world NED [m].
    pub position_ned: DVec3,
    /// Index of the UAV holding it, if any.
    pub holder: Option<usize>,
    /// The cables it hangs on: its holder's, if it hangs on one; a hooked team's, one per
    /// member in seat order ([`SceneRecord::team_members`]); none otherwise.
    pub cables: Vec<CableSample>,
    /// A hooked team's load: how far it is from its path and the mass the team flies.
    pub team: Option<TeamLoadFrame>,
}

/// A hooked team's load at a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamLoadFrame {
    /// The load's distance from its reference (its path at that instant) [m].
    pub load_error_m: f64,
    /// The load's mass the team flies with (known, or its shared estimate) [kg].
    pub flown_load_kg: f64,
}

/// A payload's cable at a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableSample {
    /// Where it hangs from: the holder's centre, world NED [m].
    pub holder_ned: DVec3,
    /// Its tension [N] (zero when slack).
    pub tension_n: f64,
    /// Taut.
    pub taut: bool,
}

impl CableSample {
    /// The swing angle: the cable's chord from the vertical, holder to `load_ned` [deg]
    /// (0 when the load is at the holder).
    pub fn swing_deg(&self, load_ned: DVec3) -> f64 {
        let chord = load_ned - self.holder_ned;
        let length = chord.length();
        if length > 0.0 {
            (chord.z / length).clamp(-1.0, 1.0).acos().to_degrees()
        } else {
            0.0
        }
    }
}

/// One radio link at a frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkSample {
    /// Latency of the last delivered message [s].
    pub latency_s: f64,
    /// Number of messages dropped on this link so far.
    pub dropped_total: u64,
}

/// The state of the whole run at one recorded instant.
///
/// Build it only when [`Recorder::is_enabled`](super::Recorder::is_enabled) is true, so that a
/// run without recording pays nothing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameRecord {
    /// Step counter of the simulation.
    pub step: u64,
    /// Simulated time [s].
    pub time_s: f64,
    /// UAV samples, in the order of [`SceneRecord::uavs`].
    pub uavs: Vec<UavSample>,
    /// Payload, if the scene has one.
    pub payload: Option<PayloadSample>,
    /// Moving obstacle centres, world NED [m], in the order of
    /// [`SceneRecord::moving_obstacles`].
    pub moving_obstacles_ned: Vec<DVec3>,
    /// Link samples, in the order of [`SceneRecord::links`].
    pub links: Vec<LinkSample>,
}

/// A safety contact (UAV sphere against an obstacle, a mover, another UAV or the bounds).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactRecord {
    /// Step at which contact began.
    pub step: u64,
    /// When contact began [s].
    pub time_s: f64,
    /// Index of the UAV in [`SceneRecord::uavs`].
    pub uav: usize,
    /// What it touched, as the referee names it.
    pub with: String,
    /// Where the UAV was, world NED [m].
    pub position_ned: DVec3,
}

/// What an event is, for the markers on the plots and the per-event tabs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum EventKind {
    /// Anything else (plans, phases, radio).
    #[default]
    Other,
    /// A UAV attached the payload (a pickup or the receiving side of a handover).
    Attach,
    /// A UAV released the payload.
    Release,
    /// A UAV holds for a moving obstacle (or resumes).
    Hold,
    /// A fault: a lost command, an outage, a failed replan, a failed mission.
    Fault,
    /// A safety contact.
    Contact,
}

impl EventKind {
    /// Entity-path part and series name of the marker (`attach`, …); `None` for `Other`.
    pub fn marker_name(self) -> Option<&'static str> {
        match self {
            Self::Other => None,
            Self::Attach => Some("attach"),
            Self::Release => Some("release"),
            Self::Hold => Some("hold"),
            Self::Fault => Some("fault"),
            Self::Contact => Some("contact"),
        }
    }
}

/// A discrete event: phase change, plan result, attach/release, handover request/grant/confirm,
/// delayed or dropped message, fault, outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecord {
    /// Step at which it happened.
    pub step: u64,
    /// Simulated time at which it happened [s].
    pub time_s: f64,
    /// Severity.
    pub level: EventLevel,
    /// Who reported it (`uav1`, `coordinator`, `link uav1->uav2`); `None` for the mission itself.
    /// Each source gets its own entity under `events/`.
    pub source: Option<String>,
    /// Human-readable text.
    pub text: String,
    /// What kind of event (markers on the plots of the source UAV, see [`EventKind`]).
    pub kind: EventKind,
    /// The source UAV's index, for markers on its plots.
    pub uav: Option<usize>,
}
