//! The scenario schema (TOML) and its validation into the mission's [`MissionSetup`].
//!
//! `scenarios/README.md` documents every key (unit,
//! default, frame).
//!
//! Two stages, in one direction, as in ripgrep's `LowArgs` → `HiArgs`:
//! 1. **Parse** ([`raw`]): serde structs with `deny_unknown_fields`, straight from the text so
//!    that a syntax error, a misspelt key or a wrong type is reported with its line and column
//!    ([`ScenarioError::Parse`]). Every default is a serde default there, and only there.
//! 2. **Validate** ([`validate`]): one room per section (`sim`, `sections`, `world`,
//!    `payload`, `uavs`, `comms`, `handover`, `faults`) checks shape and range together and
//!    builds its part of the [`MissionSetup`] directly, every position converted **once** from
//!    the file's ENU (as the report prints its points) to the core's NED with
//!    [`crate::frames::enu_to_ned`]; a bad value is a [`ScenarioError::Field`] naming the
//!    file's dotted key, where it is written ([`locate`]) and the problem, e.g.
//!    `relay.toml:14:8: uav[1].home: inside obstacle "block7" (clearance 0.4 m)`.
//!
//! This module imports `crate::mission` (the setup and its types); the mission never imports
//! it. Command-line overrides (`--set planner.delta_m=3`) are applied to the parsed document
//! ([`overrides`]) and go through the same two stages.
//!
//! An empty file is the paper's mission ([`MissionSetup::paper`]): UAV1 home [0,0,0.5] →
//! take [17,10,14.5] → put [10,15,16.5] → home; UAV2 home [0,20,0.5] → [10,15,16.5] →
//! [10,3,12.5] → home (ENU).

mod checks;
mod comms;
mod faults;
mod handover;
mod lengths;
mod locate;
mod names;
mod overrides;
mod payload;
mod raw;
mod sections;
mod sim;
mod tasks;
mod team;
#[cfg(test)]
mod team_tests;
mod uavs;
mod validate;
mod world;
mod world_limits;

use std::path::Path;

pub use crate::mission::{
    HandoverMode, HandoverProtocol, LinkProfile, MissionSetup, SyncRule as HandoverSync,
};
pub use handover::SHARED_HOLD_TIMEOUT_BASE_S;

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

/// Reads, parses and validates the file at `path`.
pub fn load(path: impl AsRef<Path>) -> Result<MissionSetup, ScenarioError> {
    load_with_overrides(path, &[])
}

/// As [`load`], with `--set key=value` overrides.
pub fn load_with_overrides(
    path: impl AsRef<Path>,
    overrides: &[(&str, &str)],
) -> Result<MissionSetup, ScenarioError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let stem = path
        .file_stem()
        .map_or(file.clone(), |s| s.to_string_lossy().into_owned());
    parse(&text, &file, &stem, overrides)
}

/// Parses and validates `text`; `origin_name` names it in errors and is the default name.
pub fn from_toml_str(text: &str, origin_name: &str) -> Result<MissionSetup, ScenarioError> {
    from_toml_with_overrides(text, origin_name, &[])
}

/// Parses `text`, applies `overrides` (dotted key, TOML literal or bare string; array
/// elements by index, `uav.1.home`), then validates. An override of an unknown key is an
/// error naming the key.
pub fn from_toml_with_overrides(
    text: &str,
    name: &str,
    overrides: &[(&str, &str)],
) -> Result<MissionSetup, ScenarioError> {
    parse(text, name, name, overrides)
}

fn parse(
    text: &str,
    file: &str,
    default_name: &str,
    overrides: &[(&str, &str)],
) -> Result<MissionSetup, ScenarioError> {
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

/// Defined here, not in `mission::setup`, because it is the scenario's empty file: the
/// mission never imports this module (its own unit tests call this constructor by the
/// type's name, the one use of the scenario's code from inside `mission`).
impl MissionSetup {
    /// The report's mission (test 1) in the reconstructed paper scene with every default: the
    /// empty scenario file, named `paper-test1` (seed 1, an ideal radio: no latency).
    pub fn paper() -> MissionSetup {
        from_toml_str("", "paper-test1").expect("the empty scenario file is valid (tested)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn a_type_error_names_its_key() {
        let e = from_toml_str("seed = 3\n[sim]\nphysics_rate_hz = \"fast\"\n", "t")
            .expect_err("a string rate");
        assert!(
            e.to_string()
                .contains("t:3:19: sim.physics_rate_hz: invalid type"),
            "{e}"
        );
    }

    #[test]
    fn empty_file_is_the_paper_mission() {
        let s = from_toml_str("", "empty").expect("defaults are valid");
        assert_eq!(s.name, "empty");
        assert_eq!(s.seed, 1);
        assert_eq!(s.uavs.len(), 2);
        let enu = |x, y, z| crate::frames::enu_to_ned(DVec3::new(x, y, z));
        assert_eq!(s.uavs[0].home_ned, enu(0.0, 0.0, 0.5));
        assert_eq!(s.pickup_of(0), enu(17.0, 10.0, 14.5));
        assert_eq!(s.drop_of(0), enu(10.0, 15.0, 16.5));
        assert_eq!(s.uavs[1].home_ned, enu(0.0, 20.0, 0.5));
        assert_eq!(s.pickup_of(1), enu(10.0, 15.0, 16.5));
        assert_eq!(s.drop_of(1), enu(10.0, 3.0, 12.5));
        assert_eq!(s.world.obstacles().len(), 9);
        assert_eq!(s.trajectory.total_time_s, 180.0);
        assert_eq!(s.planner.delta_m, 5.0);
        assert_eq!(s.payload_mass_kg, 0.1);
        assert!(s.links.iter().all(|l| *l == LinkProfile::default()));
    }

    #[test]
    fn the_paper_setup_is_the_empty_file_parsed() {
        let paper = MissionSetup::paper();
        assert_eq!(paper.name, "paper-test1");
        let empty = from_toml_str("", "paper-test1").expect("valid");
        assert_eq!(format!("{paper:?}"), format!("{empty:?}"));
        // One set of defaults: the radio of the paper setup is the empty file's, ideal.
        assert!(paper.links.iter().all(|l| l.latency_s == 0.0));
    }

    #[test]
    fn attach_radius_is_below_the_no_estimator_sag() {
        let s = from_toml_str("", "defaults").expect("valid");
        let sag = s.no_estimator_sag_m(0);
        assert!((sag - 1.09).abs() < 0.01, "sag {sag}");
        assert!(s.attach_radius_m < sag);
    }

    #[test]
    fn the_reports_forward_euler_observer_is_a_key_and_an_unstable_one_is_refused() {
        use crate::estimate::Discretisation;
        let key = "estimator.momentum.discretisation";
        let s = from_toml_with_overrides("", "fe", &[(key, "forward-euler")]).unwrap();
        assert_eq!(
            s.uavs[1].estimator.momentum.discretisation,
            Discretisation::ForwardEuler
        );
        let default = from_toml_str("", "default").unwrap();
        assert_eq!(
            default.uavs[0].estimator.momentum.discretisation,
            Discretisation::ExactZoh
        );
        // Order 3 with forward Euler is unstable above Ts = 0.0568 s (0.06 s = 60 steps).
        let unstable = [
            (key, "forward-euler"),
            ("estimator.order", "3"),
            ("estimator.sample_time_s", "0.06"),
        ];
        match from_toml_with_overrides("", "fe", &unstable) {
            Err(ScenarioError::Field { path, .. }) => assert_eq!(path, key),
            other => panic!("{other:?}"),
        }
    }
}
