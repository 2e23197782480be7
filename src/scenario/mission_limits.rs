//! The ranges of `[payload]`, `[handover]` and `[comms]` (which need the UAV count and the
//! sim), and the mission's own assembly checks run at validation, so that a loaded scenario
//! is one that `run` accepts.

use super::limits::*;
use super::{Scenario, ScenarioError};
use crate::mission::{MissionError, MissionPlanner, MissionSetup, TickClock};

/// `[payload]`, `[handover]`, `[comms]` and the UAV count, once the sim is known.
pub(super) fn mission_keys(
    raw_sim: &super::raw::RawSim,
    pl: &super::raw::RawPayload,
    h: &super::raw::RawHandover,
    c: &super::raw::RawComms,
    n_uavs: usize,
) -> Result<()> {
    count("uav", n_uavs, 2, MAX_UAVS, "UAVs in the relay")?;
    closed(
        "payload.mass_kg",
        pl.mass_kg,
        0.001,
        100.0,
        " kg",
        "a gram to what a 100 kg lifter carries",
    )?;
    open_lo(
        "payload.attach_radius_m",
        pl.attach_radius_m,
        0.0,
        5.0,
        " m",
        "the mass switch's reach",
    )?;
    let touch = 2.0 * raw_sim.uav_radius_m;
    if !(h.dsync_m > touch && h.dsync_m <= 10.0) {
        return bad(
            "handover.dsync_m",
            format!(
                "must be > 2 × sim.uav_radius_m = {touch} m (closer than that the UAVs touch before the transfer triggers) and <= 10 m, got {}",
                h.dsync_m
            ),
        );
    }
    // Refused in any mode (a relay does not use it, but a value given is a value meant).
    if let Some(problem) = h.meet_offset_m.and_then(|offset| {
        crate::mission::setup::meet_offset_problem(offset, h.dsync_m, raw_sim.uav_radius_m)
    }) {
        return bad("handover.meet_offset_m", problem);
    }
    if let Some(timeout) = h.shared_hold_timeout_s {
        open_lo(
            "handover.shared_hold_timeout_s",
            timeout,
            0.0,
            MAX_TIME_S,
            " s",
            TIME_WHY,
        )?;
    }
    open_lo(
        "handover.regrip_after_s",
        h.regrip_after_s,
        0.0,
        60.0,
        " s",
        "a minute's wait after an aborted hold is the handover given up",
    )?;
    let radio_why = "a one-way radio delay of a minute has lost the link";
    closed("comms.latency_s", c.latency_s, 0.0, 60.0, " s", radio_why)?;
    closed("comms.jitter_s", c.jitter_s, 0.0, 60.0, " s", radio_why)?;
    for (k, l) in c.link.iter().enumerate() {
        if let Some(v) = l.latency_s {
            closed(
                &format!("comms.link[{k}].latency_s"),
                v,
                0.0,
                60.0,
                " s",
                radio_why,
            )?;
        }
        if let Some(v) = l.jitter_s {
            closed(
                &format!("comms.link[{k}].jitter_s"),
                v,
                0.0,
                60.0,
                " s",
                radio_why,
            )?;
        }
    }
    count("comms.outage", c.outage.len(), 0, MAX_OUTAGES, "outages")?;
    for (k, o) in c.outage.iter().enumerate() {
        closed(
            &format!("comms.outage[{k}].from_s"),
            o.from_s,
            0.0,
            MAX_TIME_S,
            " s",
            TIME_WHY,
        )?;
        closed(
            &format!("comms.outage[{k}].to_s"),
            o.to_s,
            0.0,
            MAX_TIME_S,
            " s",
            TIME_WHY,
        )?;
    }
    Ok(())
}

// ---------------------------------------------------------------- the mission's own checks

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
pub(super) fn mission(scenario: &Scenario, sample_time_key: &str) -> Result<()> {
    let mission_error = |e| mission_error(e, sample_time_key);
    let setup = MissionSetup::from_scenario(scenario);
    setup.validate().map_err(mission_error)?;
    let sample_time_s = setup
        .uavs
        .first()
        .map_or(0.0, |u| u.estimator.sample_time_s);
    TickClock::new(
        setup.lockstep_s,
        setup.physics_rate_hz,
        setup.control_rate_hz,
        sample_time_s,
        setup.record_rate_hz,
        setup.time_limit_s,
    )
    .map_err(mission_error)?;
    MissionPlanner::new(&setup).map_err(mission_error)?;
    Ok(())
}

/// `[control.mpc]` against the control rate and its ranges (read only with
/// `position = "mpc"`): a plan every whole number of control periods, a horizon of at most
/// 20 s.
pub(super) fn mpc(
    section: &str,
    c: &crate::control::ControllerConfig,
    control_rate_hz: u32,
) -> Result<()> {
    if c.position != crate::control::PositionKind::Mpc {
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
