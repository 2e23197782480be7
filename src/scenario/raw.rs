//! Raw scenario file structures, as written in TOML (ENU, degrees), before validation.
//!
//! Stage one of two (as in ripgrep's `LowArgs` → `HiArgs`): serde only checks names and
//! types here (`deny_unknown_fields` everywhere, so a misspelt key is an error with its line
//! and column); [`super::validate`] turns this into the [`crate::mission::MissionSetup`] and
//! checks values. The embedded `[planner]`, `[trajectory]`, `[vehicle]`, … sections are the
//! owning modules' config types directly.
//!
//! **One set of defaults**: every key's default is the serde default of the parsed file's
//! structs: this file's for the whole file, `[world]` and `[[faults]]`, each room's for its
//! own section (`sim.rs` `RawSim`, `payload.rs` `RawPayload`, `uavs.rs` `RawUav` and the
//! report's two UAVs, `handover.rs` `RawHandover`, `comms.rs` `RawComms`), the owning modules'
//! for theirs (`[planner]`, …). So the empty file is the paper's mission and
//! `MissionSetup::paper()` is that file parsed. The defaults that are functions of other keys
//! (the mid-air meeting offset, the shared hold's timeout) are `Option`s, resolved once by
//! `handover::derived_defaults`.

use serde::Deserialize;

use super::comms::RawComms;
use super::handover::RawHandover;
use super::payload::RawPayload;
use super::sim::RawSim;
use super::team::RawTask;
use super::uavs::RawUav;

use crate::control::ControllerConfig;
use crate::dynamics::QuadrotorParams;
use crate::estimate::EstimatorConfig;
use crate::plan::PlannerConfig;
use crate::trajectory::TrajectoryConfig;

/// The whole file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct RawScenario {
    pub seed: Option<u64>,
    pub name: Option<String>,
    pub description: String,
    pub sim: RawSim,
    pub world: RawWorld,
    pub planner: PlannerConfig,
    pub trajectory: TrajectoryConfig,
    pub vehicle: QuadrotorParams,
    pub control: ControllerConfig,
    pub estimator: EstimatorConfig,
    pub payload: RawPayload,
    pub uav: Option<Vec<RawUav>>,
    pub task: Vec<RawTask>,
    pub handover: RawHandover,
    pub comms: RawComms,
    pub faults: Vec<RawFault>,
}

/// The seed of a file without `seed`.
const DEFAULT_SEED: u64 = 1;

impl RawScenario {
    /// `seed`, or its default.
    pub fn seed_or_default(&self) -> u64 {
        self.seed.unwrap_or(DEFAULT_SEED)
    }
}

/// `world.preset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum WorldPreset {
    /// The reconstruction of the report's nine blocks (`World::paper_scene`).
    #[default]
    Paper,
    /// No obstacles.
    Empty,
}

/// `[world]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct RawWorld {
    pub preset: WorldPreset,
    pub bounds_min: Option<[f64; 3]>,
    pub bounds_max: Option<[f64; 3]>,
    pub boxes: Vec<RawBox>,
    pub cylinders: Vec<RawCylinder>,
    pub walls: Vec<RawWall>,
    pub moving: Vec<RawMoving>,
}

/// `[[world.boxes]]`: a box, possibly turned about the vertical.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBox {
    pub name: Option<String>,
    pub center: [f64; 3],
    pub half_extents: [f64; 3],
    #[serde(default)]
    pub yaw_deg: f64,
}

/// `[[world.cylinders]]`: a vertical cylinder.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCylinder {
    pub name: Option<String>,
    pub center: [f64; 3],
    pub radius: f64,
    pub height: f64,
}

/// `[[world.walls]]`: a thin vertical wall between two ground points.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWall {
    pub name: Option<String>,
    pub from: [f64; 2],
    pub to: [f64; 2],
    #[serde(default)]
    pub base_z: f64,
    pub height: f64,
    pub thickness: f64,
}

/// `shape` of a mover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum RawMovingShape {
    Cylinder,
    Box,
}

/// `motion` of a mover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum RawMotionKind {
    Linear,
    Waypoints,
    Circular,
}

/// `mode` of a waypoint mover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum RawWaypointMode {
    #[default]
    Loop,
    PingPong,
    Stop,
}

/// `[[world.moving]]`: a box or cylinder on a linear, waypoint or circular motion. Flat
/// fields; which ones are required depends on `shape` and `motion` (checked in validation).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMoving {
    pub name: Option<String>,
    pub shape: RawMovingShape,
    pub radius: Option<f64>,
    pub height: Option<f64>,
    pub half_extents: Option<[f64; 3]>,
    #[serde(default)]
    pub yaw_deg: f64,
    pub motion: RawMotionKind,
    pub start: Option<[f64; 3]>,
    pub velocity: Option<[f64; 3]>,
    pub points: Option<Vec<[f64; 3]>>,
    pub speed: Option<f64>,
    pub mode: Option<RawWaypointMode>,
    pub orbit_center: Option<[f64; 3]>,
    pub orbit_radius: Option<f64>,
    pub angular_speed_deg_s: Option<f64>,
    pub phase_deg: Option<f64>,
}

/// `[[faults]]`: one fault. One flat table for every kind, so that a misspelt key is a parse
/// error with its line; validation ([`super::faults`]) refuses a key that the kind does not
/// take.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFault {
    pub kind: String,
    pub at_s: Option<f64>,
    pub duration_s: Option<f64>,
    pub uav: Option<String>,
    pub direction: Option<crate::fault::Direction>,
    // latency
    pub latency_s: Option<f64>,
    pub end_latency_s: Option<f64>,
    pub jitter_s: Option<f64>,
    // loss, duplicate, reorder
    pub probability: Option<f64>,
    pub model: Option<String>,
    pub p_good_to_bad: Option<f64>,
    pub p_bad_to_good: Option<f64>,
    pub loss_good: Option<f64>,
    pub loss_bad: Option<f64>,
    pub extra_delay_s: Option<f64>,
    // wind (ENU)
    pub velocity: Option<[f64; 3]>,
    pub gust: Option<[f64; 3]>,
    pub gust_period_s: Option<f64>,
    pub turbulence_m_s: Option<f64>,
    pub turbulence_length_m: Option<f64>,
    pub drag_kg_m: Option<f64>,
    // thrust-loss
    pub fraction: Option<f64>,
    // sensor (ENU biases; attitude as roll, pitch, yaw)
    pub position_m: Option<f64>,
    pub velocity_m_s: Option<f64>,
    pub attitude_rad: Option<f64>,
    pub position_bias: Option<[f64; 3]>,
    pub velocity_bias: Option<[f64; 3]>,
    pub attitude_bias_rad: Option<[f64; 3]>,
    // gripper
    pub fails: Option<crate::fault::GripperFailure>,
    // crash
    pub actor: Option<String>,
    pub restart: Option<bool>,
    pub reboot_s: Option<f64>,
}
