//! The second-order low-pass filter that turns the outer loop's attitude set-points into
//! smooth `η_d, η̇_d, η̈_d` (report section 3.1: `ω_n = 800 rad/s`, `ζ = 0.7`).
//!
//! `ÿ = ω_n² (u − y) − 2 ζ ω_n ẏ`, discretised exactly under a zero-order hold on `u`
//! (`Φ = e^{A dt}`, computed once). At 1 kHz `ω_n dt = 0.8`: forward Euler would put the
//! discrete poles at `|1 + λ dt| ≈ 0.75`, with the wrong damping and delay, while the exact
//! form has the continuous filter's response at every sample.

use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

use super::discrete;

/// A second-order low-pass filter with state `(y, ẏ)`, discretised for a fixed step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondOrderFilter {
    natural_freq_rad_s: f64,
    damping: f64,
    dt_s: f64,
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    /// Output `y`.
    value: f64,
    /// Output rate `ẏ` [unit/s].
    rate: f64,
}

impl SecondOrderFilter {
    /// A filter at rest at zero, discretised for step `dt_s`. Parameters must be positive
    /// (checked by `ControllerConfig::validate`).
    pub fn new(natural_freq_rad_s: f64, damping: f64, dt_s: f64) -> Self {
        let mut f = Self {
            natural_freq_rad_s,
            damping,
            dt_s,
            phi: Matrix2::identity(),
            gamma: Vector2::zeros(),
            value: 0.0,
            rate: 0.0,
        };
        f.discretise(dt_s);
        f
    }

    fn discretise(&mut self, dt_s: f64) {
        let wn = self.natural_freq_rad_s;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * self.damping * wn]);
        let (phi, gamma) = discrete::zoh(&a, &DVector::from_row_slice(&[0.0, wn * wn]), dt_s);
        self.phi = phi.fixed_view::<2, 2>(0, 0).into_owned();
        self.gamma = gamma.fixed_rows::<2>(0).into_owned();
        self.dt_s = dt_s;
    }

    /// Sets the state to `(value, rate)`.
    pub fn reset(&mut self, value: f64, rate: f64) {
        self.value = value;
        self.rate = rate;
    }

    /// Feeds input `u` for the coming step and advances the state by one step with `u` held.
    ///
    /// Returns `(y, ẏ, ÿ̄)`: the filter's value and rate at the current sample, and its **mean**
    /// acceleration over the coming step, `(ẏ[k+1] − ẏ[k]) / dt`. The mean, not the
    /// instantaneous `ω_n² (u − y) − 2ζω_n ẏ`: under a zero-order hold the input is a staircase,
    /// and at `ω_n dt = 0.8` the instantaneous value at a sample instant carries a bias of
    /// about `ω_n² dt · u̇` (640 · u̇ here) that the attitude loop would track as if it were
    /// real, parking the vehicle at a wrong attitude. The mean is exact for the held input
    /// and is what a command held over the step can realise. A step of a different length
    /// rediscretises first (not expected in a fixed-step simulation, but kept correct).
    pub fn update(&mut self, u: f64, dt_s: f64) -> (f64, f64, f64) {
        if dt_s != self.dt_s {
            self.discretise(dt_s);
        }
        let (y, yd) = (self.value, self.rate);
        let next = self.phi * Vector2::new(y, yd) + self.gamma * u;
        (self.value, self.rate) = (next.x, next.y);
        (y, yd, (self.rate - yd) / dt_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Analytic unit-step response of `ω_n² / (s² + 2ζω_n s + ω_n²)` for `ζ < 1`.
    fn analytic_step(wn: f64, zeta: f64, t: f64) -> (f64, f64) {
        let sigma = zeta * wn;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let e = (-sigma * t).exp();
        let y = 1.0 - e * ((wd * t).cos() + sigma / wd * (wd * t).sin());
        let yd = e * wn * wn / wd * (wd * t).sin();
        (y, yd)
    }

    #[test]
    fn step_response_matches_the_analytic_second_order_response() {
        let (wn, zeta, dt) = (800.0, 0.7, 0.001);
        let mut f = SecondOrderFilter::new(wn, zeta, dt);
        for k in 0..40 {
            let t = k as f64 * dt;
            let (y, yd, ydd_mean) = f.update(1.0, dt);
            let (ya, yda) = analytic_step(wn, zeta, t);
            let (_, yda_next) = analytic_step(wn, zeta, t + dt);
            assert!((y - ya).abs() < 1e-12, "t={t}: {y} vs {ya}");
            assert!((yd - yda).abs() < 1e-12 * wn, "t={t}: {yd} vs {yda}");
            assert!((ydd_mean - (yda_next - yda) / dt).abs() < 1e-9 * wn * wn);
        }
        // Overshoot of ζ = 0.7: exp(−πζ/√(1−ζ²)) ≈ 4.6 %, and it settles to the input.
        let mut f = SecondOrderFilter::new(wn, zeta, 1e-5);
        let peak = (0..2000).map(|_| f.update(1.0, 1e-5).0).fold(0.0, f64::max);
        let expected = 1.0 + (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!((peak - expected).abs() < 1e-6);
    }

    #[test]
    fn a_sampled_ramp_gives_zero_mean_acceleration_and_the_ramp_rate() {
        let (wn, zeta, dt) = (800.0, 0.7, 0.001);
        let mut f = SecondOrderFilter::new(wn, zeta, dt);
        let slope = 0.3;
        let mut out = (0.0, 0.0, 0.0);
        let mut previous = out;
        for k in 0..200 {
            previous = out;
            out = f.update(slope * k as f64 * dt, dt);
        }
        // Periodic steady state: no spurious acceleration, and the value advances at the
        // ramp's slope, lagging by 2ζ/ω_n plus half a hold step.
        assert!(out.2.abs() < 1e-9, "{}", out.2);
        assert!(((out.0 - previous.0) / dt - slope).abs() < 1e-9);
        let lag = slope * 199.0 * dt - out.0;
        assert!(
            (lag / slope - (2.0 * zeta / wn + dt)).abs() < 0.5 * dt,
            "{}",
            lag / slope
        );
    }
}
