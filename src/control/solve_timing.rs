//! The MPC's solve times: measured only with a clock the caller lends ([`SolveClock`]; the
//! core never reads one), kept apart from every deterministic figure, summarised as the
//! median and p99 for the summary's `wall` section.

use serde::Serialize;

/// A caller's clock: seconds from any origin (a plain function, so that a controller that
/// holds one stays `Clone + Send + Sync`; e.g. the elapsed time of a process-wide
/// `Instant`).
pub type SolveClock = fn() -> f64;

/// The wall time of each solve, when a clock was lent.
#[derive(Debug, Clone, Default)]
pub struct SolveTimes {
    clock: Option<SolveClock>,
    /// One per timed solve, in order [µs].
    solve_us: Vec<f32>,
}

impl SolveTimes {
    /// Times the solves from now on with `clock` (`None`: stops timing).
    pub fn set_clock(&mut self, clock: Option<SolveClock>) {
        self.clock = clock;
    }

    /// The clock's reading before a solve (`None` without a clock).
    pub fn start(&self) -> Option<f64> {
        self.clock.map(|now| now())
    }

    /// Records the solve begun at `started` (a [`Self::start`] reading).
    pub fn stop(&mut self, started: Option<f64>) {
        if let (Some(now), Some(t0)) = (self.clock, started) {
            self.solve_us.push(((now() - t0) * 1e6) as f32);
        }
    }

    /// Every timed solve [µs], in order.
    pub fn solve_us(&self) -> &[f32] {
        &self.solve_us
    }
}

/// The median and p99 of a UAV's solve times (the summary's `wall.mpc_solves`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveTimeSummary {
    /// The UAV.
    pub uav: String,
    /// Solves timed.
    pub solves: usize,
    /// Median (nearest rank) [µs].
    pub median_us: f64,
    /// 99th percentile (nearest rank) [µs].
    pub p99_us: f64,
    /// Slowest [µs].
    pub max_us: f64,
}

impl SolveTimeSummary {
    /// The figures of `solve_us` for `uav` (`None` without a timed solve).
    pub fn of(uav: &str, solve_us: &[f32]) -> Option<Self> {
        let mut sorted: Vec<f64> = solve_us.iter().map(|&t| f64::from(t)).collect();
        sorted.sort_by(f64::total_cmp);
        let rank = |p: f64| {
            let k = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
            sorted[k.clamp(1, sorted.len()) - 1]
        };
        let max_us = *sorted.last()?;
        Some(Self {
            uav: uav.to_owned(),
            solves: sorted.len(),
            median_us: rank(50.0),
            p99_us: rank(99.0),
            max_us,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ticking_clock() -> f64 {
        thread_local!(static T: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) });
        T.with(|t| {
            t.set(t.get() + 1e-6);
            t.get()
        })
    }

    #[test]
    fn without_a_clock_nothing_is_timed() {
        let mut times = SolveTimes::default();
        let started = times.start();
        times.stop(started);
        assert!(times.solve_us().is_empty());
        assert_eq!(SolveTimeSummary::of("uav1", times.solve_us()), None);
    }

    #[test]
    fn a_lent_clock_times_each_solve_between_start_and_stop() {
        let mut times = SolveTimes::default();
        times.set_clock(Some(ticking_clock));
        for _ in 0..3 {
            let started = times.start();
            times.stop(started);
        }
        assert_eq!(times.solve_us().len(), 3);
        for &t in times.solve_us() {
            assert!((f64::from(t) - 1.0).abs() < 1e-3, "{t}");
        }
    }

    #[test]
    fn the_median_and_p99_are_nearest_ranks() {
        let us: Vec<f32> = (1..=200).rev().map(|k| k as f32).collect();
        let s = SolveTimeSummary::of("uav2", &us).expect("timed");
        assert_eq!(s.solves, 200);
        assert_eq!(s.median_us, 100.0);
        assert_eq!(s.p99_us, 198.0);
        assert_eq!(s.max_us, 200.0);
    }
}
