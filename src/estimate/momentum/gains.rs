//! The momentum observer's gains, its mass read-out and its linear chain: the first-order gain and the
//! third-order ITAE chain, their check against the sample time (a discrete chain that would
//! be unstable is refused), and the chain's `(Φ, Γ)` at `Ts`, exact or forward Euler (see the
//! [observer's documentation](super) for both).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::control::discrete;
use crate::dynamics::{ConfigError, require_positive};
use crate::estimate::ObserverOrder;

/// How the observer turns the estimated z force into a payload mass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MassReadout {
    /// `Δm = ŵ_z / (g − â_z)`, with the vertical acceleration filtered like the force.
    #[default]
    AccelerationCompensated,
    /// The report's `Δm = ŵ_z / g`.
    Weight,
}

/// Gains of the momentum observer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MomentumGains {
    /// `K1` of the first-order observer [1/s] (report: `k11 = ω_n1 = 15`).
    pub k1_order1: f64,
    /// Natural frequency of the third-order observer's ITAE polynomial [rad/s] (report: 13).
    pub itae_natural_freq_rad_s: f64,
    /// Mass read-out: `"acceleration-compensated"` (default) or the report's `"weight"`.
    pub readout: MassReadout,
    /// Discretisation at the sample time: `"exact-zoh"` (default) or the report's
    /// `"forward-euler"`.
    pub discretisation: Discretisation,
}

/// How the observer chain and the mass low-pass are discretised at the sample time (module
/// documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Discretisation {
    /// Zero-order hold on the interval-mean wrench, `Φ = e^{A Ts}`: the continuous observer's
    /// response at every sample, stable for any `Ts`.
    #[default]
    ExactZoh,
    /// The report's Simulink blocks: forward Euler, `Φ = I + A Ts`, stable only for a small
    /// enough `Ts`.
    ForwardEuler,
}

impl Default for MomentumGains {
    fn default() -> Self {
        Self {
            k1_order1: 15.0,
            itae_natural_freq_rad_s: 13.0,
            readout: MassReadout::default(),
            discretisation: Discretisation::default(),
        }
    }
}

impl MomentumGains {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("momentum.k1_order1", self.k1_order1)?;
        require_positive(
            "momentum.itae_natural_freq_rad_s",
            self.itae_natural_freq_rad_s,
        )
    }

    /// [`MomentumGains::validate`], and with forward Euler the discrete observer and low-pass
    /// stable at `sample_time_s` for `order` (the exact discretisation always is). Expects a
    /// valid order, sample time and cut-off (checked first by `EstimatorConfig::validate`).
    pub fn validate_at(
        &self,
        order: ObserverOrder,
        sample_time_s: f64,
        lowpass_rad_s: f64,
    ) -> Result<(), ConfigError> {
        self.validate()?;
        if self.discretisation == Discretisation::ForwardEuler {
            let (phi, _) = discretise(self.discretisation, &self.chain(order), sample_time_s);
            if !discrete::is_schur_stable(&phi) {
                return Err(ConfigError::new(
                    "momentum.discretisation",
                    format!(
                        "forward Euler makes the order-{order} observer unstable at \
                         sample_time_s = {sample_time_s} s (a pole of I + A·Ts on or outside \
                         the unit circle): use a smaller sample time, smaller gains or \
                         \"exact-zoh\""
                    ),
                ));
            }
            if lowpass_rad_s * sample_time_s >= 2.0 {
                return Err(ConfigError::new(
                    "momentum.discretisation",
                    format!(
                        "forward Euler makes the mass low-pass unstable: lowpass_rad_s × \
                         sample_time_s = {} must be < 2",
                        lowpass_rad_s * sample_time_s
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `[K1, …, K_r]` for order 1 or 3. Order 3 is the report's ITAE choice:
    /// `k33 = 1.75 ω_n`, `k23 = 2.15 ω_n² / k33`, `k13 = ω_n³ / k33 / k23`.
    pub fn chain(&self, order: ObserverOrder) -> Vec<f64> {
        if order == ObserverOrder::Third {
            let wn = self.itae_natural_freq_rad_s;
            let k33 = 1.75 * wn;
            let k23 = 2.15 * wn * wn / k33;
            let k13 = wn * wn * wn / k33 / k23;
            vec![k13, k23, k33]
        } else {
            vec![self.k1_order1]
        }
    }
}

/// Continuous observer matrices for the chain `K`: state `γ₁..γ_r`, input the true wrench
/// component, output `γ_r`.
pub(super) fn observer_matrices(k: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let r = k.len();
    let mut a = DMatrix::zeros(r, r);
    let mut b = DVector::zeros(r);
    // γ̇₁ = K₁ (w − γ_r)
    a[(0, r - 1)] -= k[0];
    b[0] = k[0];
    // γ̇ᵢ = Kᵢ (γᵢ₋₁ − γ_r)
    for i in 1..r {
        a[(i, i - 1)] += k[i];
        a[(i, r - 1)] -= k[i];
    }
    (a, b)
}

/// `(Φ, Γ)` of the chain `k` at sample time `ts` (module documentation).
pub(in crate::estimate) fn discretise(
    how: Discretisation,
    k: &[f64],
    ts: f64,
) -> (DMatrix<f64>, DVector<f64>) {
    let (a, b) = observer_matrices(k);
    match how {
        Discretisation::ExactZoh => discrete::zoh(&a, &b, ts),
        Discretisation::ForwardEuler => {
            let r = k.len();
            (DMatrix::identity(r, r) + a * ts, b * ts)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn itae_gains_reproduce_the_reports_numbers() {
        let k = MomentumGains::default().chain(ObserverOrder::Third);
        let wn: f64 = 13.0;
        assert!((k[2] - 22.75).abs() < 1e-12); // k33 = 1.75 · 13
        assert!((k[1] - 2.15 * 169.0 / 22.75).abs() < 1e-12); // k23 ≈ 15.9714
        assert!((k[1] - 15.971_428_571_428_57).abs() < 1e-9);
        assert!((k[0] - 2197.0 / 22.75 / k[1]).abs() < 1e-12); // k13 ≈ 6.0465
        assert!((k[0] - 6.046_511_627_906_977).abs() < 1e-9);
        // The chain's characteristic polynomial is the ITAE one.
        assert!((k[2] - 1.75 * wn).abs() < 1e-12);
        assert!((k[1] * k[2] - 2.15 * wn * wn).abs() < 1e-9);
        assert!((k[0] * k[1] * k[2] - wn.powi(3)).abs() < 1e-9);
        assert_eq!(
            MomentumGains::default().chain(ObserverOrder::First),
            vec![15.0]
        );
    }
}
