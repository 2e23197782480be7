//! Stage two: the parsed file (ENU, degrees) → the [`MissionSetup`] (NED, radians), one room
//! per section, in this order: the arrays' lengths ([`super::lengths`]), `[sim]`
//! ([`super::sim`]), the modules' sections ([`super::sections`]), `[world]`
//! ([`super::world_limits`] then [`super::world`]), `[payload]` ([`super::payload`]), the
//! UAVs' names ([`super::uavs`]), `[comms]` ([`super::comms`]), `[handover]`
//! ([`super::handover`]), the UAVs ([`super::uavs`]) and `[[faults]]` ([`super::faults`]);
//! then the mission's own checks on the assembled setup, so that a loaded file is one that
//! `run` accepts.

use super::ScenarioError;
use super::checks::Result;
use super::names::printable_name;
use super::raw::RawScenario;
use super::uavs::sample_time_key;
use crate::mission::{MissionError, MissionPlanner, MissionSetup};

/// The parsed file `raw` (and its document `doc`, which the `[[uav]]` sections are merged
/// from) as the mission it describes; `default_name` names a file without `name`.
pub(super) fn validate(
    raw: RawScenario,
    doc: &toml::Table,
    default_name: &str,
) -> Result<MissionSetup> {
    let setup = assemble(raw, doc, default_name)?;
    mission_checks(&setup, &sample_time_key(doc, 0))?;
    Ok(setup)
}

/// Every room's checks and the assembled setup, without the mission's own checks (which
/// [`validate`] adds; the team-carry tests read a team's roles before the mission refuses to
/// fly it).
pub(super) fn assemble(
    raw: RawScenario,
    doc: &toml::Table,
    default_name: &str,
) -> Result<MissionSetup> {
    super::lengths::array_lengths(doc)?;
    super::sim::sim(&raw.sim)?;
    let (physics_rate_hz, control_rate_hz) = (raw.sim.physics_rate_hz, raw.sim.control_rate_hz);
    super::sections::planner(&raw.planner)?;
    super::sections::trajectory(&raw.trajectory)?;
    super::sections::vehicle("vehicle", &raw.vehicle)?;
    super::sections::control("control", &raw.control, control_rate_hz)?;
    super::sections::estimator("estimator", &raw.estimator, physics_rate_hz)?;
    // The ranges first: `World::new`'s own checks name the core's fields, not the file's.
    super::world_limits::world(&raw.world)?;
    let world = super::world::world(&raw.world)?;
    let clearance_m = raw.planner.clearance_m;
    let payload = super::payload::payload(&raw.payload, &world, clearance_m)?;
    let names = super::uavs::names(raw.uav.as_deref())?;
    let links = super::comms::links(&raw.comms, &names)?;
    let raw_uavs = super::uavs::uavs_or_default(raw.uav.as_deref());
    let transits = super::tasks::transits(&raw_uavs, &world, clearance_m)?;
    let team = super::team::TeamContext {
        names: &names,
        transits: &transits,
        payload: &raw.payload,
        pickup_ned: payload.pickup_ned,
        drop_ned: payload.drop_ned,
        handover: &raw.handover,
        world: &world,
        clearance_m,
        uav_radius_m: raw.sim.uav_radius_m,
    };
    let roles = match super::team::team_roles(&raw.task, &team)? {
        Some(roles) => roles,
        None => super::handover::roles(&raw.handover, &names, &transits)?,
    };
    let handover = super::handover::handover(
        &raw.handover,
        roles.carrying_order().len(),
        names.len(),
        &raw.sim,
        &links,
        &world,
        clearance_m,
    )?;
    let global = super::uavs::GlobalSections {
        vehicle: &raw.vehicle,
        control: &raw.control,
        estimator: &raw.estimator,
    };
    let uavs = super::uavs::uavs(
        raw.uav.as_deref(),
        doc,
        &names,
        &global,
        &raw.sim,
        &world,
        clearance_m,
    )?;
    super::team::members_estimate(&roles, &uavs)?;
    // A team's hooks are its members' slots (checked with the team), not the pickup point.
    if roles.teams().is_empty() {
        super::payload::cable_reach(
            &raw.payload,
            &payload,
            &handover,
            &world,
            raw.sim.uav_radius_m,
        )?;
    }
    let faults = super::faults::validate(&raw.faults, &names)?;
    if let Some(name) = &raw.name {
        printable_name("name", name)?;
    }
    let seed = raw.seed_or_default();
    let v2v = super::sim::v2v(&raw.sim)?;
    let s = raw.sim;
    let setup = MissionSetup {
        name: raw.name.unwrap_or_else(|| default_name.to_owned()),
        description: raw.description,
        seed,
        lockstep_s: s.lockstep_s,
        physics_rate_hz: f64::from(s.physics_rate_hz),
        control_rate_hz: f64::from(s.control_rate_hz),
        record_rate_hz: f64::from(s.record_rate_hz),
        time_limit_s: s.time_limit_s,
        uav_radius_m: s.uav_radius_m,
        mover_horizon_s: s.mover_horizon_s,
        replan_after_s: s.replan_after_s,
        deconflict: s.deconflict,
        v2v,
        v2v_delay_check: s.v2v_delay_check,
        world,
        planner: raw.planner,
        trajectory: raw.trajectory,
        payload_mass_kg: raw.payload.mass_kg,
        pickup_ned: payload.pickup_ned,
        drop_ned: payload.drop_ned,
        attach_radius_m: raw.payload.attach_radius_m,
        lift_m: raw.payload.lift_m,
        attach: payload.attach,
        payload_radius_m: raw.payload.radius_m,
        payload_drag_kg_m: raw
            .payload
            .drag_kg_m
            .unwrap_or_else(|| crate::physics::sphere_drag_kg_m(raw.payload.radius_m)),
        roles,
        uavs,
        handover,
        links,
        faults,
    };
    swing_damping_carries_alone_on_a_cable(&setup, raw.control.swing_damping.enabled)?;
    Ok(setup)
}

/// Swing damping (`control.swing_damping`) damps a load one UAV holds on a cable: refused for
/// a rigid grip, and for a team's member (it flies its team's reference). `global`: the file's
/// `[control]` switched it on (else a UAV's own `[uav.control]` did).
fn swing_damping_carries_alone_on_a_cable(setup: &MissionSetup, global: bool) -> Result<()> {
    for (i, u) in setup.uavs.iter().enumerate() {
        if !u.control.swing_damping.enabled {
            continue;
        }
        let key = if global {
            "control.swing_damping.enabled".to_owned()
        } else {
            format!("uav[{i}].control.swing_damping.enabled")
        };
        if setup.attach.cable_length_m().is_none() {
            return super::checks::field(
                key,
                "needs payload.attach = \"cable\" (it damps a slung load's swing)",
            );
        }
        if setup.roles.team_seat(i).is_some() {
            return super::checks::field(
                key,
                format!(
                    "{} carries in a team, which flies the team's reference: swing damping is \
                     for a UAV carrying alone",
                    u.name
                ),
            );
        }
    }
    Ok(())
}

/// The mission's error as a scenario key's; the first UAV's estimator sample time (the one
/// the tick grid uses) is named by `sample_time_key`, the key that sets it in the file.
fn mission_error(e: MissionError, sample_time_key: &str) -> ScenarioError {
    match e {
        MissionError::InvalidConfig {
            field: "estimator.sample_time_s",
            problem,
        } => ScenarioError::field(sample_time_key, problem),
        MissionError::InvalidConfig { field, problem } => ScenarioError::field(field, problem),
        other => ScenarioError::field("scenario", other.to_string()),
    }
}

/// What the mission itself checks when it is assembled (the tick grid, the handover
/// standoffs and meeting points), so that loading refuses whatever a run would.
fn mission_checks(setup: &MissionSetup, sample_time_key: &str) -> Result<()> {
    let mission_error = |e| mission_error(e, sample_time_key);
    setup.validate().map_err(mission_error)?;
    setup.tick_clock().map_err(mission_error)?;
    MissionPlanner::new(setup).map_err(mission_error)?;
    Ok(())
}
