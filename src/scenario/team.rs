//! `[[task]]`: a team carry (issue 31). `kind = "team-carry"`, `uavs = [...]` (2 to 6
//! `[[uav]]` names, each carrying with the team), `cable_length_m` (one for every member, or
//! one per member in `uavs` order; default `payload.cable_length_m`), `cone_deg` (the
//! cables' lean from the vertical at hover, default 30°), `allocation` (`"min-norm"`, the
//! default, or `"cone"`) and `min_separation_m` (the least member–member distance, default
//! 0.6 m), `load_mass` (`"known"`, the default: the controller flies with the payload's true
//! mass; or `"estimated"`: the team's shared estimate, starting from `initial_load_kg`) and
//! `initial_load_kg` (only with `"estimated"`, required there). The team carries the `[payload]` from its pickup to its drop on cables
//! (`payload.attach = "cable"`), with no handover: a file with a team and `handover.order`,
//! `handover.points` or `handover.mode` is refused, and every UAV outside the team flies a
//! transit.

use serde::Deserialize;

use super::ScenarioError;
use super::checks::{Result, check_free, field, open_lo};
use super::handover::RawHandover;
use super::payload::{CABLE_HOOK_SLACK_M, MAX_CABLE_LENGTH_M, RawAttach, RawPayload};
use crate::mission::roles::{MAX_TEAM, MIN_TEAM, TeamAllocation, TeamMass, TeamTask};
use crate::mission::{HandoverMode, Roles, Transit};
use crate::world::World;

/// `task[i].kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum RawTaskKind {
    /// A team of UAVs carries the payload on cables.
    TeamCarry,
}

/// `task[i].allocation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum RawAllocation {
    #[default]
    MinNorm,
    Cone,
}

/// `task[i].load_mass`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum RawLoadMass {
    #[default]
    Known,
    Estimated,
}

/// `[[task]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTask {
    pub kind: RawTaskKind,
    pub uavs: Vec<String>,
    /// A number (every member's) or an array (one per member); checked here, not by serde,
    /// so that the message names the key and says which shapes it takes.
    pub cable_length_m: Option<toml::Value>,
    #[serde(default = "default_cone_deg")]
    pub cone_deg: f64,
    #[serde(default)]
    pub allocation: RawAllocation,
    #[serde(default = "default_min_separation_m")]
    pub min_separation_m: f64,
    #[serde(default)]
    pub load_mass: RawLoadMass,
    pub initial_load_kg: Option<f64>,
}

fn default_cone_deg() -> f64 {
    30.0
}

fn default_min_separation_m() -> f64 {
    0.6
}

/// Largest initial guess of the load's mass [kg] (as `estimator.initial_payload_kg`).
const MAX_INITIAL_LOAD_KG: f64 = 100.0;

/// Largest cone angle [°]: each cable then pulls twice its vertical share.
const MAX_CONE_DEG: f64 = 60.0;

/// What the team checks need besides the `[[task]]` tables.
pub(super) struct TeamContext<'a> {
    pub names: &'a [String],
    pub transits: &'a [Option<Transit>],
    pub payload: &'a RawPayload,
    pub pickup_ned: glam::DVec3,
    pub drop_ned: glam::DVec3,
    pub handover: &'a RawHandover,
    pub world: &'a World,
    pub clearance_m: f64,
    pub uav_radius_m: f64,
}

/// The roles of a file with a `[[task]]` table (`None`: no table, the relay's roles from
/// `[handover]`).
pub(super) fn team_roles(tasks: &[RawTask], cx: &TeamContext<'_>) -> Result<Option<Roles>> {
    let Some(task) = tasks.first() else {
        return Ok(None);
    };
    if tasks.len() > 1 {
        return field(
            "task[1]",
            "one payload, one team: a second [[task]] is not possible yet",
        );
    }
    let team = team(task, cx)?;
    let members = team.members.clone();
    let flying: Vec<(usize, Transit)> = cx
        .transits
        .iter()
        .enumerate()
        .filter_map(|(u, t)| t.map(|t| (u, t)))
        .collect();
    if let Some(u) = (0..cx.names.len()).find(|u| cx.transits[*u].is_none() && !members.contains(u))
    {
        return field(
            format!("uav[{u}].task"),
            format!(
                "{:?} would carry in a relay, but the payload is the team's (task[0]): add it to task[0].uavs or set task = \"transit\"",
                cx.names[u]
            ),
        );
    }
    Roles::with_team(cx.names.len(), team, flying)
        .map(Some)
        .or_else(|e| field("task[0].uavs", e.to_string()))
}

/// The checked team of `task` (the first `[[task]]`).
fn team(task: &RawTask, cx: &TeamContext<'_>) -> Result<TeamTask> {
    let RawTaskKind::TeamCarry = task.kind;
    let key = |k: &str| format!("task[0].{k}");
    let n = task.uavs.len();
    if !(MIN_TEAM..=MAX_TEAM).contains(&n) {
        return field(
            key("uavs"),
            format!("a team has {MIN_TEAM} to {MAX_TEAM} members, got {n}"),
        );
    }
    let mut members = Vec::with_capacity(n);
    for (i, name) in task.uavs.iter().enumerate() {
        let path = format!("task[0].uavs[{i}]");
        let Some(u) = cx.names.iter().position(|x| x == name) else {
            return field(
                path,
                format!(
                    "no UAV is named {name:?} (the UAVs: {})",
                    cx.names.join(", ")
                ),
            );
        };
        if cx.transits[u].is_some() {
            return field(
                path,
                format!("{name:?} flies a transit (task = \"transit\"): it cannot carry"),
            );
        }
        if members.contains(&u) {
            return field(
                path,
                format!("{name:?} is named twice: each member has one seat"),
            );
        }
        members.push(u);
    }
    no_handover(cx.handover)?;
    if cx.payload.attach != RawAttach::Cable {
        return field(
            "payload.attach",
            "a team carries the payload on cables: set attach = \"cable\"",
        );
    }
    let cable_lengths_m = cable_lengths(task.cable_length_m.as_ref(), n, cx.payload)?;
    open_lo(
        &key("cone_deg"),
        task.cone_deg,
        0.0,
        MAX_CONE_DEG,
        "°",
        "the cables must lean out for the members to stand apart, and at 60° each already pulls twice its share",
    )?;
    let least_m = 2.0 * cx.uav_radius_m;
    if !(task.min_separation_m.is_finite() && task.min_separation_m >= least_m) {
        return field(
            key("min_separation_m"),
            format!(
                "must be at least two UAV spheres (2 × sim.uav_radius_m = {least_m} m), got {}",
                task.min_separation_m
            ),
        );
    }
    let allocation = match task.allocation {
        RawAllocation::MinNorm => TeamAllocation::MinNorm,
        RawAllocation::Cone => TeamAllocation::Cone,
    };
    let load_mass = load_mass(task)?;
    let team = TeamTask {
        members,
        cable_lengths_m,
        cone_rad: task.cone_deg.to_radians(),
        allocation,
        min_separation_m: task.min_separation_m,
        load_mass,
    };
    let spacing_m = team.formation_spacing_m();
    if spacing_m < team.min_separation_m {
        return field(
            key("cone_deg"),
            format!(
                "the hover formation puts two members {spacing_m:.3} m apart, under task[0].min_separation_m = {} m: lean the cables out further or lengthen them",
                team.min_separation_m
            ),
        );
    }
    if team.allocation == TeamAllocation::Cone {
        // The cone program keeps every pair apart by cones around the cables' hover
        // directions, narrower the closer two cables hang (`crate::team::SeparatedAllocation`).
        let directions: Vec<_> = (0..n)
            .map(|s| team.slot_offset_ned(s).normalize())
            .collect();
        if let Err(crate::team::TeamError::Config(e)) = crate::team::separation_cone_rad(
            &directions,
            &team.cable_lengths_m,
            team.min_separation_m,
        ) {
            return field(
                key("min_separation_m"),
                format!(
                    "the cone program (allocation = \"cone\") cannot keep the members this far apart: {} (members by their place in task[0].uavs, from 0)",
                    e.problem
                ),
            );
        }
    }
    slots_free(&team, cx)?;
    Ok(team)
}

/// `load_mass` and `initial_load_kg`: the guess is needed exactly when the team estimates.
fn load_mass(task: &RawTask) -> Result<TeamMass> {
    match (task.load_mass, task.initial_load_kg) {
        (RawLoadMass::Known, None) => Ok(TeamMass::Known),
        (RawLoadMass::Known, Some(_)) => field(
            "task[0].initial_load_kg",
            "only a team that estimates the load starts from a guess: set load_mass = \"estimated\" or remove it",
        ),
        (RawLoadMass::Estimated, None) => field(
            "task[0].initial_load_kg",
            "a team that estimates the load (load_mass = \"estimated\") needs the guess it lifts with, in kg",
        ),
        (RawLoadMass::Estimated, Some(kg)) => {
            open_lo(
                "task[0].initial_load_kg",
                kg,
                0.0,
                MAX_INITIAL_LOAD_KG,
                " kg",
                "the team lifts with it: with nothing its cables would pull nothing",
            )?;
            Ok(TeamMass::Estimated { initial_kg: kg })
        }
    }
}

/// A team that estimates the load sums its members' on-board estimates: each member of
/// `roles`' team needs an estimator (`uavs`: the assembled UAVs, by index).
pub(super) fn members_estimate(roles: &Roles, uavs: &[crate::mission::UavSetup]) -> Result<()> {
    let Some(team) = roles.teams().first() else {
        return Ok(());
    };
    if team.load_mass == TeamMass::Known {
        return Ok(());
    }
    for &m in &team.members {
        if uavs[m].estimator.kind == crate::estimate::EstimatorKind::None {
            return field(
                "task[0].load_mass",
                format!(
                    "\"estimated\" sums the members' estimates, but {:?} has none (estimator.kind = \"none\"): give it an estimator or set load_mass = \"known\"",
                    uavs[m].name
                ),
            );
        }
    }
    Ok(())
}

/// A team hands nothing on: the relay's `[handover]` keys are refused.
fn no_handover(h: &RawHandover) -> Result<()> {
    let why = "a team carries the payload from the pickup to the drop, with no handover (a handover by a team is not built yet): remove it";
    if h.order.is_some() {
        return field("handover.order", why);
    }
    if h.points.is_some() {
        return field("handover.points", why);
    }
    if h.mode != HandoverMode::default() {
        return field("handover.mode", why);
    }
    Ok(())
}

/// `cable_length_m`: a number for every member, an array of one per member, or the payload's.
fn cable_lengths(v: Option<&toml::Value>, n: usize, payload: &RawPayload) -> Result<Vec<f64>> {
    let key = "task[0].cable_length_m";
    let number = |path: &str, v: &toml::Value| -> Result<f64> {
        let x = match v {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            _ => return field(path, format!("must be a length in m, got {v}")),
        };
        open_lo(
            path,
            x,
            0.0,
            MAX_CABLE_LENGTH_M,
            " m",
            "a sling, not a tether",
        )?;
        Ok(x)
    };
    match v {
        None => Ok(vec![payload.cable_length_m; n]),
        Some(toml::Value::Array(a)) => {
            if a.len() != n {
                return field(
                    key,
                    format!(
                        "one length per member: task[0].uavs has {n}, got {}",
                        a.len()
                    ),
                );
            }
            a.iter()
                .enumerate()
                .map(|(i, x)| number(&format!("{key}[{i}]"), x))
                .collect()
        }
        Some(x) => Ok(vec![number(key, x)?; n]),
    }
}

/// Every member's slot above the resting load, at the pickup and at the drop, is free for a
/// UAV centre: where it hooks (its cable just slack) and where it puts the load down.
fn slots_free(team: &TeamTask, cx: &TeamContext<'_>) -> Result<()> {
    for (place, key, point_ned) in [
        ("pickup", "payload.pickup", cx.pickup_ned),
        ("drop", "payload.drop", cx.drop_ned),
    ] {
        let Some(top_z) = cx.world.support_height_below(point_ned) else {
            return field(key, "no surface below it for the team's load to rest on");
        };
        let rest_ned = glam::DVec3::new(point_ned.x, point_ned.y, top_z - cx.payload.radius_m);
        for seat in 0..team.len() {
            let l = team.cable_lengths_m[seat];
            let slack = (l - CABLE_HOOK_SLACK_M) / l;
            let slot_ned = rest_ned + slack * team.slot_offset_ned(seat);
            check_free(
                cx.world,
                &format!("task[0].uavs[{seat}]"),
                slot_ned,
                cx.clearance_m,
            )
            .map_err(|e| match e {
                ScenarioError::Field { path, problem, .. } => {
                    ScenarioError::field(path, format!("its slot above the {place}: {problem}"))
                }
                other => other,
            })?;
        }
    }
    Ok(())
}
