//! `[sim]`: the clock's grid (rates dividing the physics rate, a tick of whole physics steps)
//! and the ranges and work budgets of a run.

use serde::Deserialize;

use crate::mission::V2v;

use super::checks::{
    MAX_PHYSICS_STEPS, MAX_TICKS, MAX_TIME_S, Result, TIME_WHY, closed, field, non_negative,
    open_lo, positive,
};

/// `[sim]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct RawSim {
    pub time_limit_s: f64,
    pub physics_rate_hz: u32,
    pub control_rate_hz: u32,
    pub record_rate_hz: u32,
    pub lockstep_s: f64,
    pub uav_radius_m: f64,
    pub mover_horizon_s: f64,
    pub replan_after_s: f64,
    pub deconflict: bool,
    pub v2v: String,
    pub v2v_delay_check: bool,
}

impl Default for RawSim {
    fn default() -> Self {
        Self {
            time_limit_s: 400.0,
            physics_rate_hz: 1000,
            control_rate_hz: 1000,
            record_rate_hz: 50,
            lockstep_s: 0.05,
            uav_radius_m: 0.2,
            mover_horizon_s: 3.0,
            replan_after_s: 5.0,
            deconflict: true,
            v2v: "ideal".to_owned(),
            v2v_delay_check: true,
        }
    }
}

/// `sim.v2v` as the mission's choice.
pub(super) fn v2v(raw: &RawSim) -> Result<V2v> {
    match raw.v2v.as_str() {
        "ideal" => Ok(V2v::Ideal),
        "radio" => Ok(V2v::Radio),
        other => field(
            "sim.v2v",
            format!("must be \"ideal\" or \"radio\", got \"{other}\""),
        ),
    }
}

/// Checks `[sim]`; the mission copies its values as they are.
pub(super) fn sim(raw: &RawSim) -> Result<()> {
    v2v(raw)?;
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
        return field(
            "sim.time_limit_s",
            format!(
                "{} s at sim.physics_rate_hz = {} Hz is {steps:.3e} physics steps per UAV, more than the {MAX_PHYSICS_STEPS:e} a run may take",
                raw.time_limit_s, raw.physics_rate_hz
            ),
        );
    }
    let ticks = raw.time_limit_s / raw.lockstep_s;
    if ticks > MAX_TICKS {
        return field(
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
