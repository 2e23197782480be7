//! Stage two, second half: the ranges of every numeric key, the exact length of every array,
//! the work budgets of a run, and the mission's own checks (tick grid, handover geometry).
//!
//! The checks in [`super::validate`] make a value *well-formed* (finite, positive, on the
//! grid); these make it *affordable and physical*: each range is grounded in physics (a
//! quadrotor of 10 g to 100 kg, gravity of the Moon to Jupiter) or in what the simulator can
//! afford (10 h of simulated time, 10⁸ physics steps per UAV, 10 km worlds), and a value that
//! would make a run's work or memory explode is refused here, before anything is allocated or
//! stepped. `scenarios/README.md` lists the same ranges beside each key; the constants below
//! are the single source.

use super::ScenarioError;
use crate::control::{ControllerConfig, YawReference};
use crate::dynamics::QuadrotorParams;
use crate::estimate::EstimatorConfig;
use crate::plan::PlannerConfig;
use crate::trajectory::TrajectoryConfig;

pub(super) type Result<T> = std::result::Result<T, ScenarioError>;

/// Longest simulated time of a run, and of any duration key [s] (10 h: beyond any battery).
pub const MAX_TIME_S: f64 = 36_000.0;
/// Physics steps one UAV may integrate in a run, `time_limit_s × physics_rate_hz` (about 40 s
/// of wall time per UAV at 0.4 µs a step; the paper's mission is 4·10⁵).
pub const MAX_PHYSICS_STEPS: f64 = 1e8;
/// Lockstep ticks in a run, `time_limit_s / lockstep_s` (about 30 s of wall time at the
/// actors' 7 µs a tick; the paper's mission is 8000).
pub const MAX_TICKS: f64 = 4e6;
/// Largest coordinate or size in a world [m] (10 km: far beyond a quadrotor's range).
pub const MAX_WORLD_M: f64 = 10_000.0;
/// Fastest moving obstacle [m/s] (a fast car; ten times the UAVs' default speed limit).
pub const MAX_MOVER_SPEED_M_S: f64 = 100.0;
/// Largest number of static obstacles (each collision query visits every one).
pub const MAX_OBSTACLES: usize = 1000;
/// Largest number of moving obstacles.
pub const MAX_MOVERS: usize = 64;
/// Largest number of waypoints of one mover.
pub const MAX_MOVER_POINTS: usize = 1000;
/// Largest number of UAVs in a relay.
pub const MAX_UAVS: usize = 32;
/// Largest number of radio outages.
pub const MAX_OUTAGES: usize = 1000;

pub(super) fn bad<T>(path: impl Into<String>, problem: impl Into<String>) -> Result<T> {
    Err(ScenarioError::field(path, problem))
}

/// `lo ≤ v ≤ hi`.
pub(super) fn closed(path: &str, v: f64, lo: f64, hi: f64, unit: &str, why: &str) -> Result<()> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        bad(
            path,
            format!("must be >= {lo} and <= {hi}{unit} ({why}), got {v}"),
        )
    }
}

/// `lo < v ≤ hi`.
pub(super) fn open_lo(path: &str, v: f64, lo: f64, hi: f64, unit: &str, why: &str) -> Result<()> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(())
    } else {
        bad(
            path,
            format!("must be > {lo} and <= {hi}{unit} ({why}), got {v}"),
        )
    }
}

/// A count `lo ≤ n ≤ hi`.
pub(super) fn count(path: &str, n: usize, lo: usize, hi: usize, why: &str) -> Result<()> {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        bad(
            path,
            format!("must be >= {lo} and <= {hi} ({why}), got {n}"),
        )
    }
}

pub(super) fn coordinates(path: &str, v: &[f64]) -> Result<()> {
    for (k, x) in v.iter().enumerate() {
        if !(x.is_finite() && x.abs() <= MAX_WORLD_M) {
            return bad(
                path,
                format!(
                    "element {k} must be within ±{MAX_WORLD_M} m (the largest world the planner samples), got {v:?}"
                ),
            );
        }
    }
    Ok(())
}

pub(super) fn size(path: &str, v: f64) -> Result<()> {
    open_lo(path, v, 0.0, MAX_WORLD_M, " m", "at most the largest world")
}

pub(super) const TIME_WHY: &str = "10 h of simulated time at most";

// ---------------------------------------------------------------- array lengths

/// Arrays whose length is fixed: `(path pattern, length)`; `*` matches any array index.
const FIXED_LENGTHS: &[(&str, usize)] = &[
    ("payload.pickup", 3),
    ("payload.drop", 3),
    ("uav.*.home", 3),
    ("handover.points.*", 3),
    ("world.bounds_min", 3),
    ("world.bounds_max", 3),
    ("world.boxes.*.center", 3),
    ("world.boxes.*.half_extents", 3),
    ("world.cylinders.*.center", 3),
    ("world.walls.*.from", 2),
    ("world.walls.*.to", 2),
    ("world.moving.*.half_extents", 3),
    ("world.moving.*.start", 3),
    ("world.moving.*.velocity", 3),
    ("world.moving.*.orbit_center", 3),
    ("world.moving.*.points.*", 3),
    ("vehicle.inertia_kg_m2", 3),
    ("vehicle.max_torque_nm", 3),
    ("uav.*.vehicle.inertia_kg_m2", 3),
    ("uav.*.vehicle.max_torque_nm", 3),
    ("control.gains.position", 3),
    ("control.gains.attitude", 3),
    ("uav.*.control.gains.position", 3),
    ("uav.*.control.gains.attitude", 3),
    ("control.position_ki", 3),
    ("uav.*.control.position_ki", 3),
    ("faults.*.velocity", 3),
    ("faults.*.gust", 3),
    ("faults.*.position_bias", 3),
    ("faults.*.velocity_bias", 3),
    ("faults.*.attitude_bias_rad", 3),
];

/// Every fixed-length array of the document has its exact length (serde would cut a longer
/// one to size silently). Paths in errors are dotted with indices in brackets (`uav[1].home`).
pub(super) fn array_lengths(doc: &toml::Table) -> Result<()> {
    let root = toml::Value::Table(doc.clone());
    for (pattern, len) in FIXED_LENGTHS {
        let parts: Vec<&str> = pattern.split('.').collect();
        let mut found = Vec::new();
        collect(&root, &parts, String::new(), &mut found);
        for (path, value) in found {
            if let toml::Value::Array(a) = value
                && a.len() != *len
            {
                return bad(
                    path,
                    format!("must have exactly {len} elements, got {}", a.len()),
                );
            }
        }
    }
    Ok(())
}

/// The values at `parts` under `v`, with their display paths.
fn collect<'a>(
    v: &'a toml::Value,
    parts: &[&str],
    path: String,
    out: &mut Vec<(String, &'a toml::Value)>,
) {
    let Some((head, rest)) = parts.split_first() else {
        out.push((path, v));
        return;
    };
    if *head == "*" {
        if let toml::Value::Array(a) = v {
            for (i, e) in a.iter().enumerate() {
                collect(e, rest, format!("{path}[{i}]"), out);
            }
        }
    } else if let Some(e) = v.as_table().and_then(|t| t.get(*head)) {
        let p = if path.is_empty() {
            (*head).to_owned()
        } else {
            format!("{path}.{head}")
        };
        collect(e, rest, p, out);
    }
}

// ---------------------------------------------------------------- sections

/// `[sim]`, after its grid checks; the run's work budgets.
pub(super) fn sim(raw: &super::raw::RawSim) -> Result<()> {
    open_lo(
        "sim.time_limit_s",
        raw.time_limit_s,
        0.0,
        MAX_TIME_S,
        " s",
        TIME_WHY,
    )?;
    closed(
        "sim.physics_rate_hz",
        f64::from(raw.physics_rate_hz),
        100.0,
        100_000.0,
        " Hz",
        "RK4 needs at least 100 Hz for the attitude loop; above 100 kHz nothing changes but the cost",
    )?;
    closed(
        "sim.lockstep_s",
        raw.lockstep_s,
        0.0,
        1.0,
        " s",
        "radio messages move once a tick; a tick over 1 s loses the handover's timing",
    )?;
    let steps = raw.time_limit_s * f64::from(raw.physics_rate_hz);
    if steps > MAX_PHYSICS_STEPS {
        return bad(
            "sim.time_limit_s",
            format!(
                "{} s at sim.physics_rate_hz = {} Hz is {steps:.3e} physics steps per UAV, more than the {MAX_PHYSICS_STEPS:e} a run may take",
                raw.time_limit_s, raw.physics_rate_hz
            ),
        );
    }
    let ticks = raw.time_limit_s / raw.lockstep_s;
    if ticks > MAX_TICKS {
        return bad(
            "sim.time_limit_s",
            format!(
                "{} s at sim.lockstep_s = {} s is {ticks:.3e} ticks, more than the {MAX_TICKS:e} a run may take",
                raw.time_limit_s, raw.lockstep_s
            ),
        );
    }
    open_lo(
        "sim.uav_radius_m",
        raw.uav_radius_m,
        0.0,
        2.0,
        " m",
        "the largest multirotors are about 1 m across the rotors",
    )?;
    closed(
        "sim.mover_horizon_s",
        raw.mover_horizon_s,
        0.0,
        60.0,
        " s",
        "a UAV looks this far ahead every tick; movers are not predictable for minutes",
    )?;
    closed(
        "sim.replan_after_s",
        raw.replan_after_s,
        0.0,
        3600.0,
        " s",
        "an hour of holding is a failed mission",
    )
}

pub(super) fn planner(p: &PlannerConfig) -> Result<()> {
    let m = " m";
    closed(
        "planner.delta_m",
        p.delta_m,
        0.01,
        1000.0,
        m,
        "the RRT step",
    )?;
    closed(
        "planner.range_goal_m",
        p.range_goal_m,
        0.01,
        1000.0,
        m,
        "the goal region",
    )?;
    count(
        "planner.check_line",
        p.check_line,
        0,
        1000,
        "collision samples per edge",
    )?;
    count(
        "planner.max_iterations",
        p.max_iterations,
        1,
        200_000,
        "the planner's work bound per leg; the default is 20 000",
    )?;
    count(
        "planner.shortcut_iterations",
        p.shortcut_iterations,
        0,
        100_000,
        "shortcut attempts per leg",
    )?;
    count(
        "planner.star_iterations",
        p.star_iterations,
        1,
        100_000,
        "RRT* work per leg; the default is 1500",
    )?;
    open_lo(
        "planner.clearance_m",
        p.clearance_m,
        0.0,
        10.0,
        m,
        "the safety sphere around a UAV",
    )?;
    closed(
        "planner.approach_height_m",
        p.approach_height_m,
        0.0,
        100.0,
        m,
        "the vertical final approach",
    )?;
    closed(
        "planner.rewire_radius_m",
        p.rewire_radius_m,
        0.0,
        1000.0,
        m,
        "0 = automatic",
    )?;
    closed(
        "planner.goal_bias",
        p.goal_bias,
        0.0,
        1.0,
        "",
        "a probability",
    )
}

pub(super) fn trajectory(t: &TrajectoryConfig) -> Result<()> {
    open_lo(
        "trajectory.total_time_s",
        t.total_time_s,
        0.0,
        MAX_TIME_S,
        " s",
        TIME_WHY,
    )?;
    closed(
        "trajectory.pause_s",
        t.pause_s,
        0.0,
        600.0,
        " s",
        "a stop at a point; ten minutes of hovering is no longer a pause",
    )?;
    // A route is three legs with a pause at each of the two junctions (take and put).
    if t.total_time_s <= 2.0 * t.pause_s {
        return bad(
            "trajectory.pause_s",
            format!(
                "two pauses of {} s (take and put) leave no time for motion in trajectory.total_time_s = {} s",
                t.pause_s, t.total_time_s
            ),
        );
    }
    closed(
        "trajectory.max_speed_m_s",
        t.max_speed_m_s,
        0.05,
        50.0,
        " m/s",
        "below 5 cm/s a 100 m leg takes over half an hour; above 50 m/s no quadrotor",
    )?;
    closed(
        "trajectory.max_acceleration_m_s2",
        t.max_acceleration_m_s2,
        0.05,
        100.0,
        " m/s²",
        "above 10 g no quadrotor",
    )?;
    closed(
        "trajectory.collision_sample_spacing_m",
        t.collision_sample_spacing_m,
        0.005,
        10.0,
        " m",
        "samples per metre of curve",
    )
}

pub(super) fn vehicle(section: &str, v: &QuadrotorParams) -> Result<()> {
    let p = |k: &str| format!("{section}.{k}");
    closed(
        &p("mass_kg"),
        v.mass_kg,
        0.01,
        100.0,
        " kg",
        "a 10 g micro quadrotor to a 100 kg heavy lifter",
    )?;
    for x in v.inertia_kg_m2 {
        closed(
            &p("inertia_kg_m2"),
            x,
            1e-6,
            100.0,
            " kg·m²",
            "each diagonal element",
        )?;
    }
    closed(
        &p("gravity_m_s2"),
        v.gravity_m_s2,
        0.1,
        30.0,
        " m/s²",
        "the Moon is 1.6, Jupiter 24.8",
    )?;
    open_lo(
        &p("max_thrust_n"),
        v.max_thrust_n,
        0.0,
        1e4,
        " N",
        "the thrust of a 100 kg lifter",
    )?;
    let weight = v.mass_kg * v.gravity_m_s2;
    if v.max_thrust_n <= weight {
        return bad(
            p("max_thrust_n"),
            format!(
                "{} N cannot lift the bare UAV's weight of {weight:.3} N (mass_kg × gravity_m_s2)",
                v.max_thrust_n
            ),
        );
    }
    for x in v.max_torque_nm {
        open_lo(
            &p("max_torque_nm"),
            x,
            0.0,
            1000.0,
            " N·m",
            "each body axis",
        )?;
    }
    closed(
        &p("motor_time_constant_s"),
        v.motor_time_constant_s,
        0.0,
        1.0,
        " s",
        "motors answer within milliseconds; 0 = no lag",
    )
}

pub(super) fn control(section: &str, c: &ControllerConfig) -> Result<()> {
    let p = |k: &str| format!("{section}.{k}");
    for (name, gains) in [
        ("gains.position", &c.gains.position),
        ("gains.attitude", &c.gains.attitude),
    ] {
        for g in gains {
            open_lo(&p(name), g.kp, 0.0, 1e4, "", "kp of each axis")?;
            open_lo(&p(name), g.kd, 0.0, 1e4, "", "kd of each axis")?;
        }
    }
    open_lo(
        &p("filter_natural_freq_rad_s"),
        c.filter_natural_freq_rad_s,
        0.0,
        1e5,
        " rad/s",
        "the report uses 800",
    )?;
    open_lo(
        &p("filter_damping"),
        c.filter_damping,
        0.0,
        10.0,
        "",
        "the report uses 0.7",
    )?;
    for ki in c.position_ki {
        closed(
            &p("position_ki"),
            ki,
            0.0,
            1e3,
            " 1/s³",
            "each axis; 0 = the report's PD",
        )?;
    }
    open_lo(
        &p("position_integral_limit_m_s2"),
        c.position_integral_limit_m_s2,
        0.0,
        100.0,
        " m/s²",
        "bounds the integral's acceleration on each axis",
    )?;
    open_lo(
        &p("disturbance_lowpass_rad_s"),
        c.disturbance_lowpass_rad_s,
        0.0,
        1e3,
        " rad/s",
        "the feed-forward's lag; the observer's own bandwidth is 15 rad/s",
    )?;
    if let YawReference::Sine {
        amplitude_rad,
        angular_freq_rad_s,
    } = c.yaw
    {
        closed(
            &p("yaw.amplitude_rad"),
            amplitude_rad.abs(),
            0.0,
            std::f64::consts::PI,
            " rad (absolute value)",
            "half a turn either way",
        )?;
        closed(
            &p("yaw.angular_freq_rad_s"),
            angular_freq_rad_s.abs(),
            0.0,
            100.0,
            " rad/s (absolute value)",
            "beyond what the attitude loop follows",
        )?;
    }
    Ok(())
}

pub(super) fn estimator(section: &str, e: &EstimatorConfig) -> Result<()> {
    let p = |k: &str| format!("{section}.{k}");
    closed(
        &p("sample_time_s"),
        e.sample_time_s,
        0.0,
        10.0,
        " s",
        "the report's Ts is 0.05",
    )?;
    open_lo(
        &p("lowpass_rad_s"),
        e.lowpass_rad_s,
        0.0,
        1000.0,
        " rad/s",
        "the report uses 1",
    )?;
    closed(
        &p("initial_payload_kg"),
        e.initial_payload_kg,
        0.0,
        100.0,
        " kg",
        "as payload.mass_kg",
    )?;
    open_lo(
        &p("momentum.k1_order1"),
        e.momentum.k1_order1,
        0.0,
        1e4,
        " 1/s",
        "the report uses 15",
    )?;
    open_lo(
        &p("momentum.itae_natural_freq_rad_s"),
        e.momentum.itae_natural_freq_rad_s,
        0.0,
        1000.0,
        " rad/s",
        "the report uses 13",
    )?;
    for (k, v) in [
        ("ekf.acceleration_noise_m_s2", e.ekf.acceleration_noise_m_s2),
        ("ekf.mass_random_walk_kg", e.ekf.mass_random_walk_kg),
        ("ekf.velocity_noise_m_s", e.ekf.velocity_noise_m_s),
        ("ekf.initial_mass_std_kg", e.ekf.initial_mass_std_kg),
    ] {
        open_lo(&p(k), v, 0.0, 1000.0, "", "a standard deviation")?;
    }
    Ok(())
}
