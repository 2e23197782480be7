//! The lockstep clock: an integer tick counter and the rates derived from it.
//!
//! Simulated time is `k · tick_s` and is always computed from integers, never accumulated,
//! so it does not drift. Inside one tick a UAV integrates its physics `physics_steps_per_tick`
//! times and runs its controller every `control_every_steps` physics steps; the estimator
//! samples every `estimator_every_ticks` ticks and the recorder every `record_every_steps`
//! physics steps (so a recording may be finer than the tick: a UAV collects the samples that
//! fall inside its tick).
//! Every rate must divide evenly into the grid (checked), so no rate is silently rounded.

use serde::Serialize;

use super::MissionError;

/// Tick grid of one mission.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TickClock {
    /// Length of one lockstep tick [s].
    pub tick_s: f64,
    /// Physics (RK4) step [s].
    pub physics_dt_s: f64,
    /// Physics steps per tick.
    pub physics_steps_per_tick: u32,
    /// Physics steps per controller update.
    pub control_every_steps: u32,
    /// Ticks per estimator sample (the report's Ts = 0.05 s is one tick at the default 50 ms).
    pub estimator_every_ticks: u64,
    /// Physics steps per recorded sample.
    pub record_every_steps: u64,
    /// Ticks before the time limit ends the mission.
    pub max_ticks: u64,
}

fn ratio(field: &'static str, big: f64, small: f64) -> Result<u64, MissionError> {
    let r = big / small;
    let n = r.round();
    if !(r.is_finite() && n >= 1.0 && (r - n).abs() < 1e-6 * n) {
        return Err(MissionError::InvalidConfig {
            field,
            problem: format!(
                "must divide evenly into the tick grid ({big} / {small} = {r} is not a whole number ≥ 1)"
            ),
        });
    }
    Ok(n as u64)
}

impl TickClock {
    /// Builds the grid; the error names the offending scenario key.
    pub fn new(
        tick_s: f64,
        physics_rate_hz: f64,
        control_rate_hz: f64,
        estimator_sample_s: f64,
        record_rate_hz: f64,
        time_limit_s: f64,
    ) -> Result<Self, MissionError> {
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(MissionError::InvalidConfig {
                    field,
                    problem: format!("must be finite and > 0, got {v}"),
                })
            }
        };
        positive("sim.lockstep_s", tick_s)?;
        positive("sim.physics_rate_hz", physics_rate_hz)?;
        positive("sim.control_rate_hz", control_rate_hz)?;
        positive("estimator.sample_time_s", estimator_sample_s)?;
        positive("sim.record_rate_hz", record_rate_hz)?;
        positive("sim.time_limit_s", time_limit_s)?;
        let physics_dt_s = 1.0 / physics_rate_hz;
        let physics_steps_per_tick = ratio("sim.physics_rate_hz", tick_s, physics_dt_s)?;
        let control_every_steps = ratio("sim.control_rate_hz", physics_rate_hz, control_rate_hz)?;
        if control_every_steps > physics_steps_per_tick
            || physics_steps_per_tick % control_every_steps != 0
        {
            return Err(MissionError::InvalidConfig {
                field: "sim.control_rate_hz",
                problem: format!(
                    "the controller period must divide the lockstep tick ({control_rate_hz} Hz vs a {tick_s} s tick)"
                ),
            });
        }
        let estimator_every_ticks = ratio("estimator.sample_time_s", estimator_sample_s, tick_s)?;
        let record_every_steps = ratio("sim.record_rate_hz", 1.0 / record_rate_hz, physics_dt_s)?;
        let max_ticks = (time_limit_s / tick_s).ceil() as u64;
        Ok(Self {
            tick_s,
            physics_dt_s,
            physics_steps_per_tick: physics_steps_per_tick as u32,
            control_every_steps: control_every_steps as u32,
            estimator_every_ticks,
            record_every_steps,
            max_ticks,
        })
    }

    /// Simulated time at the start of tick `k` [s].
    pub fn time_s(&self, k: u64) -> f64 {
        k as f64 * self.tick_s
    }

    /// Whether the instant `t_s` belongs to tick `k` ([`tick_holds`]).
    pub fn holds(&self, k: u64, t_s: f64) -> bool {
        tick_holds(self.tick_s, k, t_s)
    }

    /// Simulated time of physics step `i` (0-based) inside tick `k` [s].
    pub fn physics_time_s(&self, k: u64, i: u32) -> f64 {
        (k * self.physics_steps_per_tick as u64 + i as u64) as f64 * self.physics_dt_s
    }

    /// Whether a recorded sample falls at the end of physics step `step` (1-based) of tick `k`.
    pub fn records_after_step(&self, k: u64, step: u32) -> bool {
        (k * u64::from(self.physics_steps_per_tick) + u64::from(step))
            .is_multiple_of(self.record_every_steps)
    }

    /// The first tick starting at or after `t_s`.
    pub fn tick_at_or_after(&self, t_s: f64) -> u64 {
        if t_s <= 0.0 {
            0
        } else {
            (t_s / self.tick_s - 1e-9).ceil() as u64
        }
    }
}

/// Whether the instant `t_s` (a fault's or an outage's boundary) belongs to tick `k` of
/// `tick_s`: `k·tick < t_s <= (k + 1)·tick`, and every `t_s <= tick` for the first tick. Each
/// instant belongs to exactly one tick, the one whose end first reaches it.
pub fn tick_holds(tick_s: f64, k: u64, t_s: f64) -> bool {
    t_s <= (k + 1) as f64 * tick_s && (k == 0 || t_s > k as f64 * tick_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_rates_give_ten_physics_steps_and_an_estimator_every_fifth_tick() {
        let c = TickClock::new(0.01, 1000.0, 1000.0, 0.05, 50.0, 180.0).expect("valid");
        assert_eq!(c.physics_steps_per_tick, 10);
        assert_eq!(c.control_every_steps, 1);
        assert_eq!(c.estimator_every_ticks, 5);
        assert_eq!(c.record_every_steps, 20);
        assert_eq!(c.max_ticks, 18_000);
        assert_eq!(c.time_s(18_000), 180.0);
        assert_eq!(c.tick_at_or_after(1.0), 100);
        assert_eq!(c.tick_at_or_after(1.005), 101);
    }

    #[test]
    fn a_rate_off_the_grid_is_refused_with_its_key() {
        let e = TickClock::new(0.01, 1000.0, 300.0, 0.05, 50.0, 10.0)
            .expect_err("300 Hz is off the grid");
        assert!(e.to_string().contains("sim.control_rate_hz"), "{e}");
        let e = TickClock::new(0.01, 1000.0, 1000.0, 0.055, 50.0, 10.0).expect_err("off the grid");
        assert!(e.to_string().contains("estimator.sample_time_s"), "{e}");
    }
}
