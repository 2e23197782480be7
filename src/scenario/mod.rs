//! The scenario schema (TOML) and its validation.
//!
//! `scenarios/README.md` documents every key (unit,
//! default, frame).
//!
//! Two stages, as in ripgrep's `LowArgs` → `HiArgs`:
//! 1. **Parse** ([`raw`]): serde structs with `deny_unknown_fields`, straight from the text so
//!    that a syntax error, a misspelt key or a wrong type is reported with its line and column
//!    ([`ScenarioError::Parse`]).
//! 2. **Validate** ([`validate`]): values checked and converted into a [`Scenario`], with every
//!    position converted **once** from the file's ENU (as the report prints its points) to the
//!    core's NED with [`crate::frames::enu_to_ned`]; a bad value is a
//!    [`ScenarioError::Field`] naming the file's dotted key, where it is written ([`locate`])
//!    and the problem, e.g. `relay.toml:14:8: uav[1].home: inside obstacle "block7"
//!    (clearance 0.4 m)`.
//!
//! Command-line overrides (`--set planner.delta_m=3`) are applied to the parsed document
//! ([`overrides`]) and go through the same two stages.
//!
//! An empty file is the paper's mission: UAV1 home [0,0,0.5] → take [17,10,14.5] → put
//! [10,15,16.5] → home; UAV2 home [0,20,0.5] → [10,15,16.5] → [10,3,12.5] → home (ENU).

mod checks;
mod faults;
mod limits;
mod locate;
mod mission_limits;
mod names;
mod overrides;
mod per_uav;
mod raw;
mod validate;
mod world;
mod world_limits;

use std::path::Path;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::control::ControllerConfig;
use crate::dynamics::QuadrotorParams;
use crate::estimate::EstimatorConfig;
pub use crate::mission::LinkProfile;
use crate::plan::PlannerConfig;
use crate::trajectory::TrajectoryConfig;
use crate::world::World;

/// Why a scenario could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The text is not valid TOML, or a key or type does not fit the schema.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// File name (or origin name given by the caller).
        file: String,
        /// 1-based line of the offending text (0 when the parser gave no position).
        line: usize,
        /// 1-based column, in characters (0 when unknown).
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A value is out of range or inconsistent with another; the key is named as the file
    /// writes it, with where it is written.
    #[error("{}: {path}: {problem}", locate::at(.file, *.line, *.column))]
    Field {
        /// File name (or origin name given by the caller).
        file: String,
        /// 1-based line of the key's value in the file (0 when the file does not hold it: a
        /// `--set` override or a default, which the problem then says).
        line: usize,
        /// 1-based column, in characters (0 when `line` is).
        column: usize,
        /// Dotted path of the key, e.g. `planner.delta_m` or `uav[1].home`.
        path: String,
        /// What is wrong.
        problem: String,
    },
    /// The file could not be read.
    #[error("{file}: {message}")]
    Io {
        /// The path given.
        file: String,
        /// The operating system's message.
        message: String,
    },
}

impl ScenarioError {
    /// A field error not yet placed in a file ([`locate::place`] does that).
    pub(crate) fn field(path: impl Into<String>, problem: impl Into<String>) -> Self {
        Self::Field {
            file: String::new(),
            line: 0,
            column: 0,
            path: path.into(),
            problem: problem.into(),
        }
    }
}

/// `[sim]`: the simulated clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// The mission fails if it has not completed by this simulated time [s].
    pub time_limit_s: f64,
    /// Physics (RK4) rate [Hz]; the simulation step is its inverse.
    pub physics_rate_hz: u32,
    /// Controller rate [Hz]; divides `physics_rate_hz`.
    pub control_rate_hz: u32,
    /// Recording rate [Hz]; divides `physics_rate_hz`.
    pub record_rate_hz: u32,
    /// Lockstep tick at which the actors exchange messages [s]; a whole number of physics
    /// steps. Default 0.05 s, the report's Ts (50 physics steps at 1 kHz; ARCHITECTURE.md says why).
    pub lockstep_s: f64,
    /// Radius of the sphere that stands for a UAV in collision and separation checks [m].
    /// Default 0.2 m.
    pub uav_radius_m: f64,
    /// How far ahead a UAV checks its path against moving obstacles [s]. Default 3 s.
    pub mover_horizon_s: f64,
    /// A UAV that has held for a moving obstacle this long asks the planner for a new path
    /// (0: never, hold only) [s]. Default 5 s.
    pub replan_after_s: f64,
    /// The UAVs give way to each other on board (`src/mission/traffic.rs`). Default true;
    /// false shows what independently planned paths do without it.
    pub deconflict: bool,
}

impl SimConfig {
    /// Physics step [s].
    pub fn physics_step_s(&self) -> f64 {
        1.0 / f64::from(self.physics_rate_hz)
    }

    /// Physics steps per controller update.
    pub fn control_every_steps(&self) -> u32 {
        self.physics_rate_hz / self.control_rate_hz
    }

    /// Physics steps per recorded sample.
    pub fn record_every_steps(&self) -> u32 {
        self.physics_rate_hz / self.record_rate_hz
    }

    /// Physics steps per `period_s` (validated to be a whole number for the estimator's
    /// sample time), rounded to the nearest integer.
    pub fn steps_per(&self, period_s: f64) -> u64 {
        (period_s * f64::from(self.physics_rate_hz)).round() as u64
    }
}

/// `[payload]`, validated (NED).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadConfig {
    /// True payload mass [kg] (the estimators do not know it).
    pub mass_kg: f64,
    /// Where the first UAV takes the payload: its position when attached, NED [m]
    /// (the report's take point, 0.5 m above the platform).
    pub pickup_ned: DVec3,
    /// Where the last UAV puts it down, NED [m].
    pub drop_ned: DVec3,
    /// The report's mass switch: the payload attaches (or is released) when the UAV centre is
    /// within this distance of the pickup (drop) point [m].
    pub attach_radius_m: f64,
    /// A payload resting on a platform carries its weight there until the UAV that gripped it
    /// has climbed this far above its grip point (or, at once, dragged it off the platform's edge);
    /// in between the weight comes onto the UAV
    /// in proportion to the climb (a stiff grip) [m]. `0`: the report's instantaneous mass
    /// switch at the grip.
    pub lift_m: f64,
}

/// One UAV of the relay, validated (NED), with its resolved per-UAV sections.
#[derive(Debug, Clone, PartialEq)]
pub struct UavConfig {
    /// Name used in messages, recordings and `[[comms.link]]`.
    pub name: String,
    /// Takeoff and landing point, NED [m].
    pub home_ned: DVec3,
    /// Where this UAV takes the payload: the first pickup, or the previous handover point, NED [m].
    pub pickup_ned: DVec3,
    /// Where it gives the payload: the next handover point, or the final drop, NED [m].
    pub drop_ned: DVec3,
    /// Its physical parameters (`[vehicle]` with `[uav.vehicle]` merged over it).
    pub vehicle: QuadrotorParams,
    /// Its controller (`[control]` with `[uav.control]` merged over it).
    pub control: ControllerConfig,
    /// Its mass estimator (`[estimator]` with `[uav.estimator]` merged over it).
    pub estimator: EstimatorConfig,
}

/// How the payload passes from one UAV to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HandoverMode {
    /// The report: the giver puts the payload on the platform, the receiver picks it up.
    #[default]
    Relay,
    /// The article: the two UAVs meet in the air and the payload passes within `dsync_m`.
    MidAir,
}

/// When the giver lets go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HandoverProtocol {
    /// The giver releases only after the receiver's attach confirmation arrives by radio.
    #[default]
    TwoPhase,
    /// The article's rule: release as soon as the coordinator sees the UAVs within `dsync_m`.
    DistanceTrigger,
}

/// When the receiver departs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HandoverSync {
    /// The coordinator times the receiver's departure so that both arrive together.
    #[default]
    ArriveTogether,
    /// The report's rule: the receiver starts when the giver puts the payload down.
    OnPutDown,
}

/// `[handover]`, validated (NED).
#[derive(Debug, Clone, PartialEq)]
pub struct HandoverConfig {
    /// One point per consecutive pair of UAVs: the giver's drop and the receiver's pickup, NED [m].
    pub points_ned: Vec<DVec3>,
    /// Relay (platform) or mid-air.
    pub mode: HandoverMode,
    /// Two-phase or distance-trigger.
    pub protocol: HandoverProtocol,
    /// Distance between the UAVs that triggers a mid-air transfer [m].
    pub dsync_m: f64,
    /// How the receiver's departure is timed.
    pub sync: HandoverSync,
    /// The receiver's estimator starts from the giver's final estimate.
    pub inherit_mass: bool,
    /// Mid-air: horizontal distance of the receiver's meeting point from the handover point
    /// [m], below `dsync_m`. Default (`None`): halfway between touching (`2 · sim.uav_radius_m`)
    /// and `dsync_m`.
    pub meet_offset_m: Option<f64>,
    /// Mid-air: the closest the giver and the receiver may come while both are in the handover
    /// zone (elsewhere two UAVs touch when their spheres overlap) [m].
    pub min_separation_m: f64,
    /// Mid-air, two-phase: how long the receiver holds the payload together with the giver
    /// before it lets go again (the handover aborted, the giver keeping the payload) [s].
    /// Default (`None`): 5 s plus twice the slowest link's round trip.
    pub shared_hold_timeout_s: Option<f64>,
    /// Mid-air, two-phase: how long the receiver waits after an aborted hold before it grips
    /// again [s].
    pub regrip_after_s: f64,
}

/// `[comms]`, validated: one link per UAV (the UAV ↔ coordinator radio), in UAV order.
#[derive(Debug, Clone, PartialEq)]
pub struct CommsConfig {
    /// The `[comms]` values, used for every UAV without a `[[comms.link]]` entry (no
    /// outages).
    pub default_link: LinkProfile,
    /// Resolved link of each UAV, same index as [`Scenario::uavs`], with its
    /// `[[comms.outage]]` windows. The radio's own type: there is one link type.
    pub links: Vec<LinkProfile>,
}

/// A validated scenario: everything a mission run needs, positions in NED.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// `name` from the file, else the origin name (file stem).
    pub name: String,
    /// `description` from the file.
    pub description: String,
    /// Seed of every random choice of the run (planner, radio loss, jitter).
    pub seed: u64,
    /// Simulated clock.
    pub sim: SimConfig,
    /// Bounds and obstacles.
    pub world: World,
    /// `[planner]`.
    pub planner: PlannerConfig,
    /// `[trajectory]`.
    pub trajectory: TrajectoryConfig,
    /// `[vehicle]` (each UAV's resolved copy is in [`UavConfig::vehicle`]).
    pub vehicle: QuadrotorParams,
    /// `[control]` (each UAV's resolved copy is in [`UavConfig::control`]).
    pub control: ControllerConfig,
    /// `[estimator]` (each UAV's resolved copy is in [`UavConfig::estimator`]).
    pub estimator: EstimatorConfig,
    /// `[payload]`.
    pub payload: PayloadConfig,
    /// The UAVs, in relay order.
    pub uavs: Vec<UavConfig>,
    /// `[handover]`.
    pub handover: HandoverConfig,
    /// `[comms]`.
    pub comms: CommsConfig,
    /// `[[faults]]`, in file order.
    pub faults: Vec<crate::fault::Fault>,
}

impl Scenario {
    /// Parses and validates `text`; `origin_name` names it in errors and is the default name.
    pub fn from_toml_str(text: &str, origin_name: &str) -> Result<Scenario, ScenarioError> {
        Self::from_toml_with_overrides(text, origin_name, &[])
    }

    /// Reads, parses and validates the file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let stem = path
            .file_stem()
            .map_or(file.clone(), |s| s.to_string_lossy().into_owned());
        Self::parse(&text, &file, &stem, &[])
    }

    /// As [`Scenario::load`], with `--set key=value` overrides.
    pub fn load_with_overrides(
        path: impl AsRef<Path>,
        overrides: &[(&str, &str)],
    ) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let stem = path
            .file_stem()
            .map_or(file.clone(), |s| s.to_string_lossy().into_owned());
        Self::parse(&text, &file, &stem, overrides)
    }

    /// Parses `text`, applies `overrides` (dotted key, TOML literal or bare string; array
    /// elements by index, `uav.1.home`), then validates. An override of an unknown key is an
    /// error naming the key.
    pub fn from_toml_with_overrides(
        text: &str,
        name: &str,
        overrides: &[(&str, &str)],
    ) -> Result<Scenario, ScenarioError> {
        Self::parse(text, name, name, overrides)
    }

    fn parse(
        text: &str,
        file: &str,
        default_name: &str,
        overrides: &[(&str, &str)],
    ) -> Result<Scenario, ScenarioError> {
        // Stage 1 on the text itself, so errors carry line and column.
        let raw: raw::RawScenario =
            toml::from_str(text).map_err(|e| locate::parse_error(text, file, &e))?;
        let mut doc: toml::Table =
            toml::from_str(text).map_err(|e| locate::parse_error(text, file, &e))?;
        let checked = if overrides.is_empty() {
            Ok(raw)
        } else {
            overrides::apply_all(&mut doc, overrides)
        }
        .and_then(|raw| validate::validate(raw, &doc, default_name));
        // Validation names keys; say where each is written (or that it is not).
        checked.map_err(|e| locate::place(e, text, file, overrides))
    }

    /// The steady z error [m] of a UAV carrying the payload while its controller believes it
    /// carries nothing (no estimator): `Δm g / (m kp_z)`: the PD position loop's force
    /// deficit divided by its stiffness (the controller's thrust is `m (g + kp e + …)`). With
    /// the defaults 0.1·9.81/(0.3·3) ≈ 1.09 m, larger than `attach_radius_m` (0.3), which is
    /// why the report's test 5 never releases.
    pub fn no_estimator_sag_m(&self) -> f64 {
        let kp_z = self.control.gains.position[2].kp;
        self.payload.mass_kg * self.vehicle.gravity_m_s2 / (self.vehicle.mass_kg * kp_z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_type_error_names_its_key() {
        let e = Scenario::from_toml_str("seed = 3\n[sim]\nphysics_rate_hz = \"fast\"\n", "t")
            .expect_err("a string rate");
        assert!(
            e.to_string()
                .contains("t:3:19: sim.physics_rate_hz: invalid type"),
            "{e}"
        );
    }

    #[test]
    fn empty_file_is_the_paper_mission() {
        let s = Scenario::from_toml_str("", "empty").expect("defaults are valid");
        assert_eq!(s.name, "empty");
        assert_eq!(s.uavs.len(), 2);
        let enu = |x, y, z| crate::frames::enu_to_ned(DVec3::new(x, y, z));
        assert_eq!(s.uavs[0].home_ned, enu(0.0, 0.0, 0.5));
        assert_eq!(s.uavs[0].pickup_ned, enu(17.0, 10.0, 14.5));
        assert_eq!(s.uavs[0].drop_ned, enu(10.0, 15.0, 16.5));
        assert_eq!(s.uavs[1].home_ned, enu(0.0, 20.0, 0.5));
        assert_eq!(s.uavs[1].pickup_ned, enu(10.0, 15.0, 16.5));
        assert_eq!(s.uavs[1].drop_ned, enu(10.0, 3.0, 12.5));
        assert_eq!(s.world.obstacles().len(), 9);
        assert_eq!(s.trajectory.total_time_s, 180.0);
        assert_eq!(s.planner.delta_m, 5.0);
        assert_eq!(s.payload.mass_kg, 0.1);
    }

    #[test]
    fn attach_radius_is_below_the_no_estimator_sag() {
        let s = Scenario::from_toml_str("", "defaults").expect("valid");
        let sag = s.no_estimator_sag_m();
        assert!((sag - 1.09).abs() < 0.01, "sag {sag}");
        assert!(s.payload.attach_radius_m < sag);
    }

    #[test]
    fn the_reports_forward_euler_observer_is_a_key_and_an_unstable_one_is_refused() {
        use crate::estimate::Discretisation;
        let key = "estimator.momentum.discretisation";
        let s = Scenario::from_toml_with_overrides("", "fe", &[(key, "forward-euler")]).unwrap();
        assert_eq!(
            s.uavs[1].estimator.momentum.discretisation,
            Discretisation::ForwardEuler
        );
        let default = Scenario::from_toml_str("", "default").unwrap();
        assert_eq!(
            default.estimator.momentum.discretisation,
            Discretisation::ExactZoh
        );
        // Order 3 with forward Euler is unstable above Ts = 0.0568 s (0.06 s = 60 steps).
        let unstable = [
            (key, "forward-euler"),
            ("estimator.order", "3"),
            ("estimator.sample_time_s", "0.06"),
        ];
        match Scenario::from_toml_with_overrides("", "fe", &unstable) {
            Err(ScenarioError::Field { path, .. }) => assert_eq!(path, key),
            other => panic!("{other:?}"),
        }
    }
}
