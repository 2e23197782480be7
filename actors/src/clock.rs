//! Wall-clock pacing of the lockstep simulation (`--realtime[=FACTOR]`).
//!
//! Simulated time never comes from here: it is `k · tick_s`, an integer step counter owned by
//! the [driver](crate::driver). This module only decides whether the driver waits between
//! ticks so that a person can watch the run live. Pacing blocks the driver's thread with
//! `std::thread::sleep` *between* ticks, when every actor is idle; tokio's sleep cannot be
//! used because the runtime's clock is paused (virtual), and a blocking wait at the tick
//! boundary changes no message order, so results do not depend on it.

use std::time::{Duration, Instant};

/// How fast the driver runs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Pacing {
    /// As fast as the machine allows (the default).
    #[default]
    AsFastAsPossible,
    /// `factor` simulated seconds per wall second (1.0 = real time, 2.0 = twice as fast).
    Realtime {
        /// Simulated seconds per wall second, > 0.
        factor: f64,
    },
}

impl Pacing {
    /// Parses the value of `--realtime[=FACTOR]` (`None` when the flag has no value: 1.0).
    pub fn realtime(factor: Option<f64>) -> Result<Pacing, String> {
        let factor = factor.unwrap_or(1.0);
        if factor.is_finite() && factor > 0.0 {
            Ok(Pacing::Realtime { factor })
        } else {
            Err(format!(
                "--realtime: the factor must be finite and > 0, got {factor}"
            ))
        }
    }
}

/// Keeps simulated time from running ahead of `factor ×` wall time.
#[derive(Debug)]
pub struct Pacer {
    pacing: Pacing,
    start: Option<Instant>,
}

impl Pacer {
    /// A pacer; the wall clock starts at the first [`Pacer::pace`].
    pub fn new(pacing: Pacing) -> Self {
        Self {
            pacing,
            start: None,
        }
    }

    /// Waits until the wall clock has caught up with simulated time `sim_time_s` (measured
    /// from the first call). Returns at once when running as fast as possible.
    pub fn pace(&mut self, sim_time_s: f64) {
        let Pacing::Realtime { factor } = self.pacing else {
            return;
        };
        let start = *self.start.get_or_insert_with(Instant::now);
        let due = Duration::from_secs_f64((sim_time_s / factor).max(0.0));
        let elapsed = start.elapsed();
        if due > elapsed {
            std::thread::sleep(due - elapsed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realtime_without_a_value_means_factor_one() {
        assert_eq!(Pacing::realtime(None), Ok(Pacing::Realtime { factor: 1.0 }));
        assert!(Pacing::realtime(Some(0.0)).is_err());
        assert!(Pacing::realtime(Some(f64::NAN)).is_err());
    }

    #[test]
    fn as_fast_as_possible_never_waits() {
        let mut p = Pacer::new(Pacing::AsFastAsPossible);
        let t0 = Instant::now();
        p.pace(1.0e6);
        assert!(t0.elapsed() < Duration::from_secs(1));
    }

    #[test]
    fn realtime_waits_for_the_wall_clock() {
        let mut p = Pacer::new(Pacing::Realtime { factor: 10.0 });
        p.pace(0.0);
        let t0 = Instant::now();
        p.pace(0.2); // 0.2 s simulated at 10x = 20 ms of wall time
        assert!(
            t0.elapsed() >= Duration::from_millis(15),
            "{:?}",
            t0.elapsed()
        );
    }
}
