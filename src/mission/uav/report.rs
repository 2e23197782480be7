//! What a UAV is given and what it reports, tick by tick.

use glam::DVec3;

use super::*;
use crate::mission::outcome::Divergence;
use crate::trajectory::ReferenceSample;

pub use crate::mission::vehicle::PayloadContact;

/// Input of one tick.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UavTickInput {
    /// Tick index.
    pub k: u64,
    /// Radio messages for this UAV that arrive inside this tick, in delivery order, each with
    /// the physics step it arrives at (applied there).
    pub inbox: Vec<Delivery>,
    /// Payload-mass estimate from the on-board estimator (its last step) [kg].
    pub payload_estimate_kg: f64,
    /// Horizontal disturbance force from the on-board estimator (its last step), world NED
    /// [N]; the controller feeds it forward when `control.disturbance_feedforward` is on.
    pub disturbance_force_ned: DVec3,
    /// The last handover whose inherited mass the on-board estimator holds (its receipt, put
    /// into telemetry).
    pub inherited_handover: Option<usize>,
    /// Ground-truth payload contact for this tick.
    pub contact: PayloadContact,
    /// The planner's answer to this UAV's last replan request, if it came in.
    pub replan: Option<ReplanReply>,
    /// Every UAV's traffic signal from the end of the previous tick, by UAV (empty at the
    /// first tick); this UAV's own is skipped.
    pub traffic: Vec<TrafficSignal>,
}

/// Output of one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct UavTickReport {
    /// UAV index.
    pub uav: usize,
    /// Tick index.
    pub k: u64,
    /// Time at the end of the tick [s].
    pub time_s: f64,
    /// True state at the end of the tick.
    pub state: QuadState,
    /// Reference at the end of the tick.
    pub reference: ReferenceSample,
    /// Phase at the end of the tick.
    pub phase: Phase,
    /// The gripper is closed (wants to hold the payload).
    pub gripper_closed: bool,
    /// The payload was attached during this tick.
    pub attached: bool,
    /// Estimate the controller used [kg].
    pub payload_estimate_kg: f64,
    /// ‖reference − position‖ at the end of the tick [m].
    pub position_error_m: f64,
    /// The controller's attitude error `η_d − η` (filtered set-point minus attitude) at its
    /// last update in the tick, roll, pitch, yaw [rad].
    pub attitude_error_rpy: DVec3,
    /// The UAV is holding (for a moving obstacle or another UAV).
    pub holding: bool,
    /// What it broadcasts to the other UAVs for deconfliction ([`super::traffic`]).
    pub traffic: TrafficSignal,
    /// Radio messages to send (telemetry first, then events), in order.
    pub outgoing: Vec<RadioMessage>,
    /// Events of this tick (also in `outgoing`), for the recorder.
    pub events: Vec<UavEvent>,
    /// The estimator's input, when a sample is due at the end of this tick.
    pub estimator_sample: Option<EstimatorSample>,
    /// A request for a new path, after a long hold (for the planner; answered next tick).
    pub replan_request: Option<ReplanRequest>,
    /// The recorder's samples that fall in this tick, in time order (empty unless recording
    /// is on, [`crate::mission::PhysicalWorld::set_recording`]).
    pub record_samples: Vec<RecordSample>,
    /// Position after each physics step of the tick, in order, world NED [m] (the last one is
    /// `state.position_ned`); empty when the UAV was parked and stood still. The referee's
    /// safety monitor checks every one.
    pub path_ned: Vec<DVec3>,
    /// Radio messages that arrived while its mission software was down (a crash), unheard.
    pub unheard: usize,
    /// What its controller counted so far (commands, clipped commands, the MPC's solves).
    pub control: crate::control::ControlFigures,
    /// `∫‖jerk‖² dt` of its flight so far ([`crate::mission::JerkMeter`]) [m²/s⁵].
    pub jerk_sq_integral_m2_s5: f64,
    /// Of that, what the physics steps right after its software's calls added [m²/s⁵].
    pub jerk_sq_at_software_calls_m2_s5: f64,
}

/// Farthest a UAV may be from the world's origin before its state counts as runaway [m]
/// (ten times the largest world a scenario may have).
pub const RUNAWAY_DISTANCE_M: f64 = 1e5;
/// Fastest a UAV may move before its state counts as runaway [m/s].
pub const RUNAWAY_SPEED_M_S: f64 = 1e3;
/// Fastest a UAV may turn before its state counts as runaway [rad/s].
pub const RUNAWAY_RATE_RAD_S: f64 = 1e4;

impl UavTickReport {
    /// Every event of `reports` with its UAV, in UAV order (the order the recorder and the
    /// harness log them in).
    pub fn events_by_uav(reports: &[UavTickReport]) -> Vec<(usize, UavEvent)> {
        reports
            .iter()
            .flat_map(|r| r.events.iter().map(move |e| (r.uav, *e)))
            .collect()
    }

    /// What in this UAV's state has diverged (a non-finite number, or a runaway position,
    /// speed or turn rate), or `None`. Checked before the state reaches any metric, so no NaN
    /// reaches a report.
    pub fn divergence(&self) -> Option<Divergence> {
        let s = &self.state;
        let finite = s.position_ned.is_finite()
            && s.velocity_ned.is_finite()
            && s.attitude_rpy.is_finite()
            && s.attitude_rate.is_finite()
            && s.thrust_n.is_finite()
            && s.torque_body_nm.is_finite()
            && self.payload_estimate_kg.is_finite();
        if !finite {
            Some(Divergence::NotFinite)
        } else if s.position_ned.length() > RUNAWAY_DISTANCE_M {
            Some(Divergence::Distance {
                m: s.position_ned.length(),
            })
        } else if s.velocity_ned.length() > RUNAWAY_SPEED_M_S {
            Some(Divergence::Speed {
                m_s: s.velocity_ned.length(),
            })
        } else if s.attitude_rate.length() > RUNAWAY_RATE_RAD_S {
            Some(Divergence::Rate {
                rad_s: s.attitude_rate.length(),
            })
        } else {
            None
        }
    }
}
