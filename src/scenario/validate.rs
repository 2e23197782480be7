//! Stage two: raw (ENU, degrees) → validated [`Scenario`] (NED, radians), value checks.

use glam::DVec3;

use super::limits;
use super::names::{name_or, printable_name};
use super::per_uav::{per_uav_section, same_sample_time, sample_time_key};
use super::raw::RawScenario;
use super::{
    CommsConfig, HandoverConfig, LinkProfile, PayloadConfig, Scenario, ScenarioError, SimConfig,
    UavConfig,
};
use crate::world::World;

use super::checks::{Result, field, non_negative, point, positive, probability};

/// Checks that a point (NED) is a place a UAV centre can be: in bounds, above the ground by
/// the clearance, and the clearance sphere free of every static obstacle.
pub(super) fn check_free(world: &World, path: &str, p_ned: DVec3, clearance_m: f64) -> Result<()> {
    if world.is_point_free(p_ned, clearance_m) {
        return Ok(());
    }
    let enu = crate::frames::ned_to_enu(p_ned);
    if !world.in_bounds(p_ned) {
        let b = world.bounds();
        return field(
            path,
            format!(
                "{enu:?} (ENU) is out of bounds {:?}..{:?} (ENU)",
                crate::frames::ned_to_enu(b.min_ned).min(crate::frames::ned_to_enu(b.max_ned)),
                crate::frames::ned_to_enu(b.min_ned).max(crate::frames::ned_to_enu(b.max_ned)),
            ),
        );
    }
    if -p_ned.z <= clearance_m {
        return field(
            path,
            format!(
                "altitude {} m is not above the clearance {clearance_m} m (planner.clearance_m)",
                -p_ned.z
            ),
        );
    }
    // Name the obstacle: test each one alone.
    for o in world.obstacles() {
        let alone = World::new(*world.bounds(), vec![o.clone()], Vec::new());
        if let Ok(alone) = alone
            && !alone.is_point_free(p_ned, clearance_m)
        {
            return field(
                path,
                format!("inside obstacle \"{}\" (clearance {clearance_m} m)", o.name),
            );
        }
    }
    field(
        path,
        format!("{enu:?} (ENU) is not free (clearance {clearance_m} m)"),
    )
}

/// The estimator's own checks, and its sample time a whole number of physics steps.
fn check_estimator(
    e: &crate::estimate::EstimatorConfig,
    sim: &SimConfig,
    section: &str,
) -> Result<()> {
    e.validate().map_err(|err| {
        ScenarioError::field(format!("{section}.{}", err.field), err.problem.clone())
    })?;
    let steps = e.sample_time_s * f64::from(sim.physics_rate_hz);
    if (steps - steps.round()).abs() > 1e-6 || steps.round() < 1.0 {
        return field(
            format!("{section}.sample_time_s"),
            format!(
                "{} s must be a whole number (>= 1) of physics steps of {} s (sim.physics_rate_hz = {})",
                e.sample_time_s,
                sim.physics_step_s(),
                sim.physics_rate_hz
            ),
        );
    }
    Ok(())
}

fn sim(raw: &super::raw::RawSim) -> Result<SimConfig> {
    positive("sim.time_limit_s", raw.time_limit_s)?;
    if raw.physics_rate_hz == 0 {
        return field("sim.physics_rate_hz", "must be > 0, got 0");
    }
    for (path, rate) in [
        ("sim.control_rate_hz", raw.control_rate_hz),
        ("sim.record_rate_hz", raw.record_rate_hz),
    ] {
        if rate == 0 {
            return field(path, "must be > 0, got 0");
        }
        if !raw.physics_rate_hz.is_multiple_of(rate) {
            return field(
                path,
                format!(
                    "{rate} Hz must divide sim.physics_rate_hz = {} Hz",
                    raw.physics_rate_hz
                ),
            );
        }
    }
    positive("sim.lockstep_s", raw.lockstep_s)?;
    let steps = raw.lockstep_s * f64::from(raw.physics_rate_hz);
    if (steps - steps.round()).abs() > 1e-6 || steps.round() < 1.0 {
        return field(
            "sim.lockstep_s",
            format!(
                "{} s must be a whole number (>= 1) of physics steps (sim.physics_rate_hz = {})",
                raw.lockstep_s, raw.physics_rate_hz
            ),
        );
    }
    positive("sim.uav_radius_m", raw.uav_radius_m)?;
    non_negative("sim.mover_horizon_s", raw.mover_horizon_s)?;
    non_negative("sim.replan_after_s", raw.replan_after_s)?;
    Ok(SimConfig {
        time_limit_s: raw.time_limit_s,
        physics_rate_hz: raw.physics_rate_hz,
        control_rate_hz: raw.control_rate_hz,
        record_rate_hz: raw.record_rate_hz,
        lockstep_s: raw.lockstep_s,
        uav_radius_m: raw.uav_radius_m,
        mover_horizon_s: raw.mover_horizon_s,
        replan_after_s: raw.replan_after_s,
        deconflict: raw.deconflict,
    })
}

/// Default UAVs: the report's two (`takeoff`, `takeoff2`).
fn default_uavs() -> Vec<super::raw::RawUav> {
    vec![
        super::raw::RawUav {
            name: Some("uav1".into()),
            home: [0.0, 0.0, 0.5],
            vehicle: None,
            control: None,
            estimator: None,
        },
        super::raw::RawUav {
            name: Some("uav2".into()),
            home: [0.0, 20.0, 0.5],
            vehicle: None,
            control: None,
            estimator: None,
        },
    ]
}

pub(super) fn validate(
    raw: RawScenario,
    doc: &toml::Table,
    default_name: &str,
) -> Result<Scenario> {
    limits::array_lengths(doc)?;
    let sim = sim(&raw.sim)?;
    limits::sim(&raw.sim)?;
    let planner = raw.planner;
    planner
        .validate()
        .map_err(|e| ScenarioError::field(format!("planner.{}", e.field), e.problem.clone()))?;
    limits::planner(&planner)?;
    let trajectory = raw.trajectory;
    trajectory.validate().map_err(|e| match e {
        crate::trajectory::TrajectoryError::InvalidConfig { field, problem } => {
            ScenarioError::field(format!("trajectory.{field}"), problem)
        }
        other => ScenarioError::field("trajectory", other.to_string()),
    })?;
    limits::trajectory(&trajectory)?;
    let vehicle = raw.vehicle;
    vehicle
        .validate()
        .map_err(|e| ScenarioError::field(format!("vehicle.{}", e.field), e.problem.clone()))?;
    limits::vehicle("vehicle", &vehicle)?;
    let control = raw.control;
    control
        .validate()
        .map_err(|e| ScenarioError::field(format!("control.{}", e.field), e.problem.clone()))?;
    limits::control("control", &control)?;
    super::mission_limits::mpc("control", &control, sim.control_rate_hz)?;
    let estimator = raw.estimator;
    check_estimator(&estimator, &sim, "estimator")?;
    limits::estimator("estimator", &estimator)?;
    // The ranges first: `World::new`'s own checks name the core's fields, not the file's.
    super::world_limits::world(&raw.world)?;
    let world = super::world::world(&raw.world)?;
    let clearance = planner.clearance_m;

    // Payload.
    let p = &raw.payload;
    positive("payload.mass_kg", p.mass_kg)?;
    positive("payload.attach_radius_m", p.attach_radius_m)?;
    non_negative("payload.lift_m", p.lift_m)?;
    if p.lift_m > 1.0 {
        return field(
            "payload.lift_m",
            format!(
                "must be at most 1 m (a grip, not a sling), got {}",
                p.lift_m
            ),
        );
    }
    let payload = PayloadConfig {
        mass_kg: p.mass_kg,
        pickup_ned: point("payload.pickup", p.pickup)?,
        drop_ned: point("payload.drop", p.drop)?,
        attach_radius_m: p.attach_radius_m,
        lift_m: p.lift_m,
    };
    check_free(&world, "payload.pickup", payload.pickup_ned, clearance)?;
    check_free(&world, "payload.drop", payload.drop_ned, clearance)?;

    // UAVs.
    let raw_uavs = raw.uav.clone().unwrap_or_else(default_uavs);
    if raw_uavs.len() < 2 {
        return field(
            "uav",
            format!(
                "a relay needs at least 2 UAVs ([[uav]] entries), got {}",
                raw_uavs.len()
            ),
        );
    }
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

    // Handover points: one per consecutive pair.
    let h = &raw.handover;
    let default_points = h.points.is_none();
    let raw_points = h.points.clone().unwrap_or_else(|| vec![[10.0, 15.0, 16.5]]);
    if raw_points.len() != raw_uavs.len() - 1 {
        return field(
            "handover.points",
            format!(
                "{} UAVs need {} handover points (one per consecutive pair), got {}{}",
                raw_uavs.len(),
                raw_uavs.len() - 1,
                raw_points.len(),
                if default_points { " (the default)" } else { "" }
            ),
        );
    }
    let points_ned = raw_points
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let path = format!("handover.points[{i}]");
            let p = point(&path, *q)?;
            check_free(&world, &path, p, clearance)?;
            Ok(p)
        })
        .collect::<Result<Vec<_>>>()?;
    positive("handover.dsync_m", h.dsync_m)?;
    positive("handover.min_separation_m", h.min_separation_m)?;

    let mut uavs = Vec::with_capacity(raw_uavs.len());
    for (i, u) in raw_uavs.iter().enumerate() {
        let path = format!("uav[{i}].home");
        let home_ned = point(&path, u.home)?;
        check_free(&world, &path, home_ned, clearance)?;
        for (j, other) in uavs.iter().enumerate() {
            let other: &UavConfig = other;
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
        let vehicle_i: crate::dynamics::QuadrotorParams = if raw.uav.is_some() {
            per_uav_section(doc, i, "vehicle")?
        } else {
            vehicle.clone()
        };
        vehicle_i.validate().map_err(|e| {
            ScenarioError::field(format!("uav[{i}].vehicle.{}", e.field), e.problem.clone())
        })?;
        limits::vehicle(&format!("uav[{i}].vehicle"), &vehicle_i)?;
        let control_i: crate::control::ControllerConfig = if raw.uav.is_some() {
            per_uav_section(doc, i, "control")?
        } else {
            control
        };
        control_i.validate().map_err(|e| {
            ScenarioError::field(format!("uav[{i}].control.{}", e.field), e.problem.clone())
        })?;
        limits::control(&format!("uav[{i}].control"), &control_i)?;
        super::mission_limits::mpc(
            &format!("uav[{i}].control"),
            &control_i,
            sim.control_rate_hz,
        )?;
        let estimator_i: crate::estimate::EstimatorConfig = if raw.uav.is_some() {
            per_uav_section(doc, i, "estimator")?
        } else {
            estimator
        };
        check_estimator(&estimator_i, &sim, &format!("uav[{i}].estimator"))?;
        limits::estimator(&format!("uav[{i}].estimator"), &estimator_i)?;
        if let Some(first) = uavs.first() {
            same_sample_time(doc, i, &estimator_i, first)?;
        }
        let pickup_ned = if i == 0 {
            payload.pickup_ned
        } else {
            points_ned[i - 1]
        };
        let drop_ned = if i + 1 == raw_uavs.len() {
            payload.drop_ned
        } else {
            points_ned[i]
        };
        uavs.push(UavConfig {
            name: names[i].clone(),
            home_ned,
            pickup_ned,
            drop_ned,
            vehicle: vehicle_i,
            control: control_i,
            estimator: estimator_i,
        });
    }
    let handover = HandoverConfig {
        points_ned,
        mode: h.mode,
        protocol: h.protocol,
        dsync_m: h.dsync_m,
        sync: h.sync,
        inherit_mass: h.inherit_mass,
        meet_offset_m: h.meet_offset_m,
        min_separation_m: h.min_separation_m,
        shared_hold_timeout_s: h.shared_hold_timeout_s,
        regrip_after_s: h.regrip_after_s,
    };

    // Comms.
    let c = &raw.comms;
    non_negative("comms.latency_s", c.latency_s)?;
    non_negative("comms.jitter_s", c.jitter_s)?;
    probability("comms.loss", c.loss)?;
    let default_link = LinkProfile {
        latency_s: c.latency_s,
        jitter_s: c.jitter_s,
        loss: c.loss,
        outages_s: Vec::new(),
    };
    let mut links = vec![default_link.clone(); uavs.len()];
    let mut seen = vec![None; uavs.len()];
    let uav_index = |path: &str, name: &str| -> Result<usize> {
        names.iter().position(|n| n == name).ok_or_else(|| {
            ScenarioError::field(
                path,
                format!("no UAV is named {name:?} (UAVs: {})", names.join(", ")),
            )
        })
    };
    for (k, l) in c.link.iter().enumerate() {
        let path = format!("comms.link[{k}]");
        let i = uav_index(&format!("{path}.uav"), &l.uav)?;
        if let Some(first) = seen[i] {
            return field(
                format!("{path}.uav"),
                format!("{:?} already has a link in comms.link[{first}]", l.uav),
            );
        }
        seen[i] = Some(k);
        let link = LinkProfile {
            latency_s: l.latency_s.unwrap_or(default_link.latency_s),
            jitter_s: l.jitter_s.unwrap_or(default_link.jitter_s),
            loss: l.loss.unwrap_or(default_link.loss),
            outages_s: Vec::new(),
        };
        non_negative(&format!("{path}.latency_s"), link.latency_s)?;
        non_negative(&format!("{path}.jitter_s"), link.jitter_s)?;
        probability(&format!("{path}.loss"), link.loss)?;
        links[i] = link;
    }
    for (k, o) in c.outage.iter().enumerate() {
        let path = format!("comms.outage[{k}]");
        let uav = uav_index(&format!("{path}.uav"), &o.uav)?;
        non_negative(&format!("{path}.from_s"), o.from_s)?;
        if !(o.to_s.is_finite() && o.to_s > o.from_s) {
            return field(
                format!("{path}.to_s"),
                format!(
                    "must be finite and after from_s = {}, got {}",
                    o.from_s, o.to_s
                ),
            );
        }
        links[uav].outages_s.push((o.from_s, o.to_s));
    }
    let faults = super::faults::validate(&raw.faults, &names)?;
    super::mission_limits::mission_keys(
        &raw.sim,
        &raw.payload,
        &raw.handover,
        &raw.comms,
        uavs.len(),
    )?;

    if let Some(name) = &raw.name {
        printable_name("name", name)?;
    }
    let scenario = Scenario {
        name: raw.name.clone().unwrap_or_else(|| default_name.to_owned()),
        description: raw.description.clone(),
        seed: raw.seed.unwrap_or(1),
        sim,
        world,
        planner,
        trajectory,
        vehicle,
        control,
        estimator,
        payload,
        uavs,
        handover,
        comms: CommsConfig {
            default_link,
            links,
        },
        faults,
    };
    super::mission_limits::mission(&scenario, &sample_time_key(doc, 0))?;
    Ok(scenario)
}
