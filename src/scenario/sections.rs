//! The sections that are the owning modules' config types (`[planner]`, `[trajectory]`,
//! `[vehicle]`, `[control]`, `[estimator]`, and a `[[uav]]`'s own `[uav.vehicle]`,
//! `[uav.control]`, `[uav.estimator]`): each module's own `validate()` with its field named as
//! the file's key, then the ranges of every numeric key.

use super::ScenarioError;
use super::checks::{MAX_TIME_S, Result, TIME_WHY, closed, count, field, open_lo};
use crate::control::{ControllerConfig, PositionKind, YawReference};
use crate::dynamics::QuadrotorParams;
use crate::estimate::EstimatorConfig;
use crate::plan::PlannerConfig;
use crate::trajectory::{TrajectoryConfig, TrajectoryError};

/// `[planner]`.
pub(super) fn planner(p: &PlannerConfig) -> Result<()> {
    p.validate()
        .map_err(|e| ScenarioError::field(format!("planner.{}", e.field), e.problem.clone()))?;
    planner_ranges(p)
}

/// `[trajectory]`.
pub(super) fn trajectory(t: &TrajectoryConfig) -> Result<()> {
    t.validate().map_err(|e| match e {
        TrajectoryError::InvalidConfig { field, problem } => {
            ScenarioError::field(format!("trajectory.{field}"), problem)
        }
        other => ScenarioError::field("trajectory", other.to_string()),
    })?;
    trajectory_ranges(t)
}

/// `[vehicle]`, or a UAV's merged one (`section` = `uav[1].vehicle`).
pub(super) fn vehicle(section: &str, v: &QuadrotorParams) -> Result<()> {
    v.validate()
        .map_err(|e| ScenarioError::field(format!("{section}.{}", e.field), e.problem.clone()))?;
    vehicle_ranges(section, v)
}

/// `[control]`, or a UAV's merged one; its `[control.mpc]` against the control rate.
pub(super) fn control(section: &str, c: &ControllerConfig, control_rate_hz: u32) -> Result<()> {
    c.validate()
        .map_err(|e| ScenarioError::field(format!("{section}.{}", e.field), e.problem.clone()))?;
    control_ranges(section, c)?;
    mpc(section, c, control_rate_hz)
}

/// `[estimator]`, or a UAV's merged one: its own checks, its sample time a whole number of
/// physics steps, then its ranges.
pub(super) fn estimator(section: &str, e: &EstimatorConfig, physics_rate_hz: u32) -> Result<()> {
    e.validate().map_err(|err| {
        ScenarioError::field(format!("{section}.{}", err.field), err.problem.clone())
    })?;
    let steps = e.sample_time_s * f64::from(physics_rate_hz);
    if (steps - steps.round()).abs() > 1e-6 || steps.round() < 1.0 {
        return field(
            format!("{section}.sample_time_s"),
            format!(
                "{} s must be a whole number (>= 1) of physics steps of {} s (sim.physics_rate_hz = {})",
                e.sample_time_s,
                1.0 / f64::from(physics_rate_hz),
                physics_rate_hz
            ),
        );
    }
    estimator_ranges(section, e)
}

fn planner_ranges(p: &PlannerConfig) -> Result<()> {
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
    count(
        "planner.roadmap_nodes",
        p.roadmap_nodes,
        0,
        20_000,
        "SIPP roadmap samples per leg; the default is 200",
    )?;
    closed(
        "planner.max_wait_s",
        p.max_wait_s,
        0.0,
        600.0,
        " s",
        "SIPP's longest wait at one roadmap vertex",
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

fn trajectory_ranges(t: &TrajectoryConfig) -> Result<()> {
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
        return field(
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

fn vehicle_ranges(section: &str, v: &QuadrotorParams) -> Result<()> {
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
        return field(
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

fn control_ranges(section: &str, c: &ControllerConfig) -> Result<()> {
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

fn estimator_ranges(section: &str, e: &EstimatorConfig) -> Result<()> {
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

/// `[control.mpc]` against the control rate and its ranges (read only with
/// `position = "mpc"`): a plan every whole number of control periods, a horizon of at most
/// 20 s.
fn mpc(section: &str, c: &ControllerConfig, control_rate_hz: u32) -> Result<()> {
    if c.position != PositionKind::Mpc {
        return Ok(());
    }
    let m = &c.mpc;
    let p = |k: &str| format!("{section}.mpc.{k}");
    let periods = m.step_s * f64::from(control_rate_hz);
    if periods.round() < 1.0 || (periods - periods.round()).abs() > 1e-6 {
        return Err(ScenarioError::field(
            p("step_s"),
            format!(
                "must be a whole number of control periods (1/{control_rate_hz} s), got {} s",
                m.step_s
            ),
        ));
    }
    closed(
        &p("step_s"),
        m.step_s,
        0.0,
        1.0,
        " s",
        "the plan's step and period",
    )?;
    closed(
        &p("horizon_s"),
        m.horizon_s,
        0.0,
        20.0,
        " s",
        "at least 1 s is the point",
    )?;
    for (name, w) in [
        ("position_weight", m.position_weight),
        ("velocity_weight", m.velocity_weight),
        ("jerk_weight", m.jerk_weight),
        ("snap_weight", m.snap_weight),
    ] {
        for x in w {
            closed(
                &p(name),
                x,
                0.0,
                1e6,
                "",
                "each axis, relative to the others",
            )?;
        }
    }
    closed(
        &p("max_speed_m_s"),
        m.max_speed_m_s,
        0.0,
        100.0,
        " m/s",
        "horizontal",
    )?;
    closed(
        &p("max_vertical_speed_m_s"),
        m.max_vertical_speed_m_s,
        0.0,
        100.0,
        " m/s",
        "up or down",
    )?;
    closed(
        &p("max_disturbance_m_s2"),
        m.max_disturbance_m_s2,
        0.0,
        100.0,
        " m/s²",
        "each axis",
    )?;
    closed(
        &p("max_jerk_m_s3"),
        m.max_jerk_m_s3,
        0.0,
        1e4,
        " m/s³",
        "each axis",
    )?;
    closed(
        &p("tilt_acceleration_share"),
        m.tilt_acceleration_share,
        0.0,
        1.0,
        "",
        "of the vehicle's roll/pitch angular acceleration",
    )?;
    closed(&p("tolerance"), m.tolerance, 0.0, 1.0, "", "m/s² and m/s")?;
    closed(&p("admm_rho"), m.admm_rho, 0.0, 1e6, "", "the ADMM penalty")?;
    closed(
        &p("admm_rho_jerk"),
        m.admm_rho_jerk,
        0.0,
        1e6,
        " s⁶/m²",
        "the ADMM penalty",
    )?;
    closed(
        &p("admm_rho_snap"),
        m.admm_rho_snap,
        0.0,
        1e6,
        " s⁸/m²",
        "the ADMM penalty",
    )?;
    if m.max_iterations > 100_000 {
        return Err(ScenarioError::field(
            p("max_iterations"),
            format!("must be at most 100000, got {}", m.max_iterations),
        ));
    }
    Ok(())
}
