//! Wind on a UAV: steady, periodic gusts and first-order Dryden turbulence, felt through
//! parasitic drag.
//!
//! The report's plant has no aerodynamic drag; a wind fault adds, for its window, the drag
//! force of the air moving past the UAV, `F = c_D |w − v| (w − v)` (`c_D` = ½ ρ C_D A, in
//! kg/m; RotorPy's Hummingbird uses 0.005 kg/m), with the wind
//! `w(t) = steady + gust · (1 − cos(2π (t − t₀) / T)) / 2 + turbulence(t)`.
//! The turbulence is the first-order (Gauss–Markov) form of the Dryden spectrum per axis:
//! `x ← a x + σ √(1 − a²) n`, `a = exp(−dt / τ)`, `τ = L / V` with `V` the steady wind speed
//! (at least 1 m/s), `n` standard normal. Its standard deviation is `σ` and its
//! autocorrelation `exp(−|Δt| / τ)`, as the spectrum's.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use crate::DVec3;

/// A wind field's parameters (world NED).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindSpec {
    /// Steady wind velocity, world NED [m/s].
    pub steady_ned_m_s: DVec3,
    /// Peak gust velocity added on top, world NED [m/s] (zero: no gusts).
    pub gust_ned_m_s: DVec3,
    /// Period of the `1 − cos` gusts [s].
    pub gust_period_s: f64,
    /// Standard deviation of the turbulence per axis [m/s] (zero: none).
    pub turbulence_m_s: f64,
    /// Turbulence length scale `L` [m].
    pub turbulence_length_m: f64,
    /// Parasitic drag coefficient `c_D = ½ ρ C_D A` [kg/m].
    pub drag_kg_m: f64,
}

/// One UAV's wind, with its turbulence state.
#[derive(Debug, Clone)]
pub struct WindModel {
    spec: WindSpec,
    start_s: f64,
    rng: ChaCha8Rng,
    /// Turbulence velocity, world NED [m/s]; `None` before the first sample.
    turbulence: Option<DVec3>,
}

impl WindModel {
    /// The wind of `spec` from `start_s`, drawing its turbulence from `rng`.
    pub fn new(spec: WindSpec, start_s: f64, rng: ChaCha8Rng) -> WindModel {
        WindModel {
            spec,
            start_s,
            rng,
            turbulence: None,
        }
    }

    fn normal3(&mut self) -> DVec3 {
        let mut n = || -> f64 { StandardNormal.sample(&mut self.rng) };
        DVec3::new(n(), n(), n())
    }

    /// The wind at `t_s`, advancing the turbulence by `dt_s` (call once per physics step)
    /// [m/s].
    pub fn velocity_ned(&mut self, t_s: f64, dt_s: f64) -> DVec3 {
        let s = self.spec;
        let gust = if s.gust_period_s > 0.0 {
            let phase = std::f64::consts::TAU * (t_s - self.start_s) / s.gust_period_s;
            s.gust_ned_m_s * (0.5 * (1.0 - phase.cos()))
        } else {
            DVec3::ZERO
        };
        let turbulence = if s.turbulence_m_s > 0.0 {
            let tau = s.turbulence_length_m / s.steady_ned_m_s.length().max(1.0);
            let a = (-dt_s / tau).exp();
            let noise = self.normal3();
            let x = match self.turbulence {
                // The first sample from the stationary distribution.
                None => noise * s.turbulence_m_s,
                Some(x) => x * a + noise * (s.turbulence_m_s * (1.0 - a * a).sqrt()),
            };
            self.turbulence = Some(x);
            x
        } else {
            DVec3::ZERO
        };
        s.steady_ned_m_s + gust + turbulence
    }

    /// The drag force on a UAV moving at `velocity_ned` in wind `wind_ned` [N].
    pub fn drag_force_ned(&self, wind_ned: DVec3, velocity_ned: DVec3) -> DVec3 {
        let rel = wind_ned - velocity_ned;
        rel * (self.spec.drag_kg_m * rel.length())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::fault_rng;

    fn spec() -> WindSpec {
        WindSpec {
            steady_ned_m_s: DVec3::new(3.0, 0.0, 0.0),
            gust_ned_m_s: DVec3::ZERO,
            gust_period_s: 0.0,
            turbulence_m_s: 0.0,
            turbulence_length_m: 30.0,
            drag_kg_m: 0.005,
        }
    }

    #[test]
    fn steady_wind_pushes_a_hovering_uav_with_quadratic_drag() {
        let w = WindModel::new(spec(), 0.0, fault_rng(1, 0, 0));
        // 0.005 · 3 · 3 = 0.045 N downwind; moving with the air, nothing.
        let f = w.drag_force_ned(DVec3::new(3.0, 0.0, 0.0), DVec3::ZERO);
        assert!((f - DVec3::new(0.045, 0.0, 0.0)).length() < 1e-15);
        let f = w.drag_force_ned(DVec3::new(3.0, 0.0, 0.0), DVec3::new(3.0, 0.0, 0.0));
        assert_eq!(f, DVec3::ZERO);
    }

    #[test]
    fn a_gust_peaks_at_half_its_period() {
        let mut s = spec();
        s.gust_ned_m_s = DVec3::new(0.0, 5.0, 0.0);
        s.gust_period_s = 4.0;
        let mut w = WindModel::new(s, 10.0, fault_rng(1, 0, 0));
        assert!((w.velocity_ned(10.0, 0.001).y).abs() < 1e-12);
        assert!((w.velocity_ned(12.0, 0.001).y - 5.0).abs() < 1e-12);
        assert!((w.velocity_ned(13.0, 0.001).y - 2.5).abs() < 1e-9);
    }

    /// The turbulence's standard deviation is σ and its one-lag autocorrelation
    /// `exp(−dt/τ)`: τ = 30 m / 3 m/s = 10 s, sampled every 0.1 s over 20 000 s.
    #[test]
    fn turbulence_has_its_sigma_and_its_time_constant() {
        let mut s = spec();
        s.turbulence_m_s = 1.5;
        let mut w = WindModel::new(s, 0.0, fault_rng(3, 0, 0));
        let dt = 0.1;
        let xs: Vec<f64> = (0..200_000)
            .map(|i| w.velocity_ned(i as f64 * dt, dt).y)
            .collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let lag: f64 = xs
            .windows(2)
            .map(|p| (p[0] - mean) * (p[1] - mean))
            .sum::<f64>()
            / (n - 1.0)
            / var;
        assert!((var.sqrt() - 1.5).abs() < 0.05, "σ {}", var.sqrt());
        assert!((lag - (-0.01f64).exp()).abs() < 0.002, "ρ {lag}");
        assert!(mean.abs() < 0.1, "mean {mean}");
    }
}
