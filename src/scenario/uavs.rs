//! `[[uav]]`: the UAVs' names and homes, and each UAV's `[uav.vehicle]`, `[uav.control]`,
//! `[uav.estimator]` merged key by key over the global sections, with the checks across UAVs
//! that name the key which set a value.

use serde::Deserialize;

use super::ScenarioError;
use super::checks::{MAX_UAVS, Result, check_free, count, field, point};
use super::names::{name_or, printable_name};
use super::sections;
use super::sim::RawSim;
use crate::control::ControllerConfig;
use crate::dynamics::QuadrotorParams;
use crate::estimate::EstimatorConfig;
use crate::mission::UavSetup;
use crate::world::World;

/// `[[uav]] task`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum TaskKind {
    /// It carries the payload in the relay.
    #[default]
    Carry,
    /// It flies from its home to its `goal` ([`super::tasks`]).
    Transit,
}

/// `[[uav]]`. The per-UAV sections are parsed here only to check their keys and types; the
/// values are merged key by key over the global sections in validation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawUav {
    pub name: Option<String>,
    pub home: [f64; 3],
    /// `carry` (default) or `transit` ([`super::tasks`]).
    pub task: Option<TaskKind>,
    /// A transit's goal, ENU [m].
    pub goal: Option<[f64; 3]>,
    /// A transit's earliest take-off [s].
    pub depart_after_s: Option<f64>,
    /// A transit's expected arrival [s].
    pub arrive_by_s: Option<f64>,
    /// Read only to check keys and types with their line and column; the value used is the
    /// key-by-key merge done in validation.
    #[serde(default)]
    #[allow(dead_code)]
    pub vehicle: Option<QuadrotorParams>,
    /// As `vehicle`, for `[control]`.
    #[serde(default)]
    #[allow(dead_code)]
    pub control: Option<ControllerConfig>,
    /// As `vehicle`, for `[estimator]` (e.g. one UAV without estimator).
    #[serde(default)]
    #[allow(dead_code)]
    pub estimator: Option<EstimatorConfig>,
}

/// The `[[uav]]` entries (`uav`), or the report's two (`takeoff`, `takeoff2`) when the file
/// has none.
pub(super) fn uavs_or_default(uav: Option<&[RawUav]>) -> Vec<RawUav> {
    uav.map_or_else(
        || {
            [("uav1", [0.0, 0.0, 0.5]), ("uav2", [0.0, 20.0, 0.5])]
                .into_iter()
                .map(|(name, home)| RawUav {
                    name: Some(name.into()),
                    home,
                    task: None,
                    goal: None,
                    depart_after_s: None,
                    arrive_by_s: None,
                    vehicle: None,
                    control: None,
                    estimator: None,
                })
                .collect()
        },
        <[RawUav]>::to_vec,
    )
}

/// The UAVs' names, in relay order (`uav1`, `uav2`, … for an unnamed one).
pub(super) fn names(uav: Option<&[RawUav]>) -> Result<Vec<String>> {
    let raw_uavs = uavs_or_default(uav);
    if raw_uavs.len() < 2 {
        return field(
            "uav",
            format!(
                "a relay needs at least 2 UAVs ([[uav]] entries), got {}",
                raw_uavs.len()
            ),
        );
    }
    count("uav", raw_uavs.len(), 2, MAX_UAVS, "UAVs in the relay")?;
    let names: Vec<String> = raw_uavs
        .iter()
        .enumerate()
        .map(|(i, u)| name_or(&u.name, "uav", i))
        .collect();
    for (i, n) in names.iter().enumerate() {
        if n.trim().is_empty() {
            return field(format!("uav[{i}].name"), "must not be empty");
        }
        printable_name(&format!("uav[{i}].name"), n)?;
        if let Some(j) = names[..i].iter().position(|m| m == n) {
            return field(
                format!("uav[{i}].name"),
                format!("\"{n}\" is already the name of uav[{j}]"),
            );
        }
    }
    Ok(names)
}

/// The global `[vehicle]`, `[control]` and `[estimator]` a UAV's own sections merge over.
pub(super) struct GlobalSections<'a> {
    pub vehicle: &'a QuadrotorParams,
    pub control: &'a ControllerConfig,
    pub estimator: &'a EstimatorConfig,
}

/// The UAVs of `uav` (the file's `[[uav]]`, `doc` its document), named `names`, in `world`
/// (`clearance`: `planner.clearance_m`): homes free and apart, each UAV's sections merged
/// over `global` and checked.
pub(super) fn uavs(
    uav: Option<&[RawUav]>,
    doc: &toml::Table,
    names: &[String],
    global: &GlobalSections<'_>,
    sim: &RawSim,
    world: &World,
    clearance: f64,
) -> Result<Vec<UavSetup>> {
    let (physics_rate_hz, control_rate_hz) = (sim.physics_rate_hz, sim.control_rate_hz);
    let own_sections = uav.is_some();
    let mut uavs: Vec<UavSetup> = Vec::with_capacity(names.len());
    for (i, u) in uavs_or_default(uav).iter().enumerate() {
        let path = format!("uav[{i}].home");
        let home_ned = point(&path, u.home)?;
        check_free(world, &path, home_ned, clearance)?;
        for (j, other) in uavs.iter().enumerate() {
            let d = other.home_ned.distance(home_ned);
            if d < 2.0 * clearance {
                return field(
                    &path,
                    format!(
                        "{d:.2} m from uav[{j}].home: homes must be at least 2 × planner.clearance_m = {} m apart",
                        2.0 * clearance
                    ),
                );
            }
        }
        let vehicle: QuadrotorParams = if own_sections {
            per_uav_section(doc, i, "vehicle")?
        } else {
            global.vehicle.clone()
        };
        sections::vehicle(&format!("uav[{i}].vehicle"), &vehicle)?;
        let control: ControllerConfig = if own_sections {
            per_uav_section(doc, i, "control")?
        } else {
            *global.control
        };
        sections::control(&format!("uav[{i}].control"), &control, control_rate_hz)?;
        let estimator: EstimatorConfig = if own_sections {
            per_uav_section(doc, i, "estimator")?
        } else {
            *global.estimator
        };
        sections::estimator(&format!("uav[{i}].estimator"), &estimator, physics_rate_hz)?;
        if let Some(first) = uavs.first() {
            same_sample_time(doc, i, &estimator, first.estimator.sample_time_s)?;
        }
        uavs.push(UavSetup {
            name: names[i].clone(),
            home_ned,
            vehicle,
            control,
            estimator,
        });
    }
    Ok(uavs)
}

/// Deep-merges `over` into `base` (tables recursively, other values replaced).
fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The `section` of UAV `i`: the global section with `[uav.section]` merged over it.
fn per_uav_section<T: serde::de::DeserializeOwned>(
    doc: &toml::Table,
    i: usize,
    section: &str,
) -> Result<T> {
    let mut merged = doc
        .get(section)
        .and_then(toml::Value::as_table)
        .cloned()
        .unwrap_or_default();
    let over = doc
        .get("uav")
        .and_then(toml::Value::as_array)
        .and_then(|a| a.get(i))
        .and_then(|u| u.get(section))
        .and_then(toml::Value::as_table);
    if let Some(over) = over {
        merge(&mut merged, over);
    }
    toml::Value::Table(merged)
        .try_into()
        .map_err(|e: toml::de::Error| {
            ScenarioError::field(format!("uav[{i}].{section}"), e.message().trim().to_owned())
        })
}

/// The key that sets UAV `i`'s `estimator.sample_time_s`: its own `[uav.estimator]`, else
/// the global `[estimator]`.
pub(super) fn sample_time_key(doc: &toml::Table, i: usize) -> String {
    let own = doc
        .get("uav")
        .and_then(toml::Value::as_array)
        .and_then(|a| a.get(i))
        .and_then(|u| u.get("estimator"))
        .and_then(|e| e.get("sample_time_s"))
        .is_some();
    if own {
        format!("uav[{i}].estimator.sample_time_s")
    } else {
        "estimator.sample_time_s".to_owned()
    }
}

/// Every UAV's estimator samples at the first one's rate (the schedule steps them on one
/// grid); the error names the key that made UAV `i` differ.
fn same_sample_time(
    doc: &toml::Table,
    i: usize,
    estimator_i: &crate::estimate::EstimatorConfig,
    ts0: f64,
) -> Result<()> {
    if estimator_i.sample_time_s == ts0 {
        return Ok(());
    }
    let (key_i, key_0) = (sample_time_key(doc, i), sample_time_key(doc, 0));
    // Name the per-UAV override that caused the difference (uav[0]'s if uav[i] has none).
    let (path, other, other_s, this_s) = if key_i.starts_with("uav[") {
        (key_i, key_0, ts0, estimator_i.sample_time_s)
    } else {
        (key_0, key_i, estimator_i.sample_time_s, ts0)
    };
    field(
        path,
        format!(
            "{this_s} s differs from {other} = {other_s} s: every UAV's estimator must sample at the same rate (the lockstep schedule steps them together)"
        ),
    )
}
