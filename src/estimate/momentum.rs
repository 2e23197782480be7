//! The report's momentum-based external-wrench observer (section 3.3), order 1 or 3.
//!
//! With the generalized momentum `q = [m ṗ; M(η) η̇]` of the *nominal* vehicle, the model
//! `q̇ = [m g e3 − u_T R_b e3; (Ṁ − C) η̇ + Qᵀ τ_b] + w_ext` and the observer chain
//! ```text
//! γ₁ = K₁ (q − ∫ (ŵ + model) dt),   γᵢ = Kᵢ ∫ (γᵢ₋₁ − ŵ) dt  (i = 2..r),   ŵ = γ_r
//! ```
//! the estimate follows the true wrench through `K₁⋯K_r / (s^r + K_r s^{r−1} + … + K₁⋯K_r)`
//! (order 3: `s³ + K₃ s² + K₂K₃ s + K₁K₂K₃`, so the ITAE polynomial
//! `s³ + 1.75 ω_n s² + 2.15 ω_n² s + ω_n³` gives the report's `k33, k23, k13`). Two
//! corrections to the printed equations: the force model is `m g e3 − u_T R_b e3` (printed
//! with `+`), and the angular term is `(Ṁ − C) η̇` (printed `Cᵀ`, which is wrong for the
//! report's `C`; see [`crate::dynamics::rpy::momentum_rate_unforced`]).
//!
//! **Discretisation at `Ts`.** Between two samples the momentum increment is measured, so
//! `w̄ = (q[k] − q[k−1]) / Ts − (model[k] + model[k−1]) / 2` is the wrench averaged over the
//! interval (the model term by the trapezoid rule); it drives the observer chain discretised
//! exactly (zero-order hold, `Φ = e^{A Ts}`). The discrete poles are `e^{λ Ts}`, inside the
//! unit circle for any `Ts`. Forward Euler would put order 3's poles at `1 + λ Ts`, with
//! modulus 0.96 at `Ts = 0.05 s` (stable, but barely damped) and unstable above
//! `Ts ≈ 0.075 s`.
//!
//! The payload is `Δm = ŵ_z / g` (the extra weight seen by the nominal model) through a
//! first-order low-pass, discretised exactly (`α = e^{−ω_c Ts}`).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{EstimatorConfig, EstimatorInput, MassEstimator};
use crate::control::discrete;
use crate::dynamics::{ConfigError, QuadrotorParams, require_positive, rpy};

/// Gains of the momentum observer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MomentumGains {
    /// `K1` of the first-order observer [1/s] (report: `k11 = ω_n1 = 15`).
    pub k1_order1: f64,
    /// Natural frequency of the third-order observer's ITAE polynomial [rad/s] (report: 13).
    pub itae_natural_freq_rad_s: f64,
}

impl Default for MomentumGains {
    fn default() -> Self {
        Self {
            k1_order1: 15.0,
            itae_natural_freq_rad_s: 13.0,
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

    /// `[K1, …, K_r]` for order 1 or 3. Order 3 is the report's ITAE choice:
    /// `k33 = 1.75 ω_n`, `k23 = 2.15 ω_n² / k33`, `k13 = ω_n³ / k33 / k23`.
    pub fn chain(&self, order: u8) -> Vec<f64> {
        if order == 3 {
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
fn observer_matrices(k: &[f64]) -> (discrete::Matrix, Vec<f64>) {
    let r = k.len();
    let mut a = vec![vec![0.0; r]; r];
    let mut b = vec![0.0; r];
    // γ̇₁ = K₁ (w − γ_r)
    a[0][r - 1] -= k[0];
    b[0] = k[0];
    // γ̇ᵢ = Kᵢ (γᵢ₋₁ − γ_r)
    for i in 1..r {
        a[i][i - 1] += k[i];
        a[i][r - 1] -= k[i];
    }
    (a, b)
}

/// The generalized momentum and its unforced model rate for one sample (6-vectors as two
/// 3-vectors: linear, angular).
fn momentum_and_model(params: &QuadrotorParams, x: &EstimatorInput) -> ([DVec3; 2], [DVec3; 2]) {
    let m = params.mass_kg;
    let ib = params.inertia();
    let eta = x.attitude_rpy;
    let q_lin = x.velocity_ned * m;
    let q_ang = rpy::mass_matrix(eta, ib) * x.attitude_rate;
    let model_lin =
        DVec3::new(0.0, 0.0, m * params.gravity_m_s2) - rpy::body_z_in_world(eta) * x.thrust_n;
    let model_ang = rpy::momentum_rate_unforced(eta, x.attitude_rate, ib)
        + rpy::q_matrix(eta).transpose() * x.torque_body_nm;
    ([q_lin, q_ang], [model_lin, model_ang])
}

/// Largest observer order supported.
const MAX_ORDER: usize = 3;

/// The momentum-based wrench observer with the report's mass read-out.
#[derive(Debug, Clone)]
pub struct MomentumObserver {
    params: QuadrotorParams,
    sample_time_s: f64,
    order: usize,
    phi: discrete::Matrix,
    /// `Φ` and `Γ` copied into fixed arrays (order ≤ 3) so that `update` does not allocate.
    phi_fixed: [[f64; MAX_ORDER]; MAX_ORDER],
    gamma: [f64; MAX_ORDER],
    lowpass_alpha: f64,
    /// Observer states `γᵢ` per wrench component: `states[i][j]`, j = 0..6 (force xyz, torque).
    states: [[f64; 6]; MAX_ORDER],
    previous: Option<([DVec3; 2], [DVec3; 2])>,
    payload_mass_kg: f64,
}

impl MomentumObserver {
    /// Builds the observer from a validated configuration (order 1 or 3).
    pub fn new(config: &EstimatorConfig, params: &QuadrotorParams) -> Self {
        let k = config.momentum.chain(config.order);
        let (a, b) = observer_matrices(&k);
        let (phi, gamma_vec) = discrete::zoh(&a, &b, config.sample_time_s);
        debug_assert!(k.len() <= MAX_ORDER);
        let mut phi_fixed = [[0.0; MAX_ORDER]; MAX_ORDER];
        let mut gamma = [0.0; MAX_ORDER];
        for i in 0..k.len() {
            phi_fixed[i][..k.len()].copy_from_slice(&phi[i]);
            gamma[i] = gamma_vec[i];
        }
        let mut observer = Self {
            params: params.clone(),
            sample_time_s: config.sample_time_s,
            order: k.len(),
            phi,
            phi_fixed,
            gamma,
            lowpass_alpha: (-config.lowpass_rad_s * config.sample_time_s).exp(),
            states: [[0.0; 6]; MAX_ORDER],
            previous: None,
            payload_mass_kg: 0.0,
        };
        observer.set_equilibrium(config.initial_payload_kg);
        observer
    }

    fn set_equilibrium(&mut self, payload_mass_kg: f64) {
        // At equilibrium every γᵢ equals the wrench: here a pure extra weight.
        let mut w = [0.0; 6];
        w[2] = payload_mass_kg * self.params.gravity_m_s2;
        self.states = [[0.0; 6]; MAX_ORDER];
        for row in self.states.iter_mut().take(self.order) {
            *row = w;
        }
        self.payload_mass_kg = payload_mass_kg;
    }

    /// The estimated external wrench `ŵ`: force in NED [N] and generalized torque `Qᵀ τ_ext`
    /// in Euler coordinates [N·m], before the mass low-pass.
    pub fn wrench_estimate(&self) -> (DVec3, DVec3) {
        let w = self.states[self.order - 1];
        (DVec3::new(w[0], w[1], w[2]), DVec3::new(w[3], w[4], w[5]))
    }

    /// The discrete observer's transition matrix `Φ = e^{A Ts}` (for stability checks).
    pub fn transition_matrix(&self) -> &discrete::Matrix {
        &self.phi
    }
}

impl MassEstimator for MomentumObserver {
    fn update(&mut self, input: &EstimatorInput) -> f64 {
        let now = momentum_and_model(&self.params, input);
        let Some((q_prev, model_prev)) = self.previous.replace(now) else {
            return self.payload_mass_kg;
        };
        let (q, model) = now;
        let ts = self.sample_time_s;
        let mut w_mean = [0.0; 6];
        for part in 0..2 {
            let w = (q[part] - q_prev[part]) / ts - (model[part] + model_prev[part]) * 0.5;
            w_mean[3 * part] = w.x;
            w_mean[3 * part + 1] = w.y;
            w_mean[3 * part + 2] = w.z;
        }
        let old = self.states;
        let r = self.order;
        for (i, row) in self.states.iter_mut().enumerate().take(r) {
            for (j, value) in row.iter_mut().enumerate() {
                let mut next = self.gamma[i] * w_mean[j];
                for (l, old_row) in old.iter().enumerate().take(r) {
                    next += self.phi_fixed[i][l] * old_row[j];
                }
                *value = next;
            }
        }
        let raw = self.states[self.order - 1][2] / self.params.gravity_m_s2;
        self.payload_mass_kg =
            self.lowpass_alpha * self.payload_mass_kg + (1.0 - self.lowpass_alpha) * raw;
        self.payload_mass_kg
    }

    fn payload_mass_kg(&self) -> f64 {
        self.payload_mass_kg
    }

    fn reset(&mut self, payload_mass_kg: f64, input: &EstimatorInput) {
        self.set_equilibrium(payload_mass_kg);
        self.previous = Some(momentum_and_model(&self.params, input));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn itae_gains_reproduce_the_reports_numbers() {
        let k = MomentumGains::default().chain(3);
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
        assert_eq!(MomentumGains::default().chain(1), vec![15.0]);
    }

    #[test]
    fn the_discrete_observers_are_stable_at_the_reports_sample_time() {
        let params = QuadrotorParams::default();
        for order in [1, 3] {
            let config = EstimatorConfig {
                order,
                ..Default::default()
            };
            let obs = MomentumObserver::new(&config, &params);
            assert!(
                discrete::is_schur_stable(obs.transition_matrix()),
                "order {order}"
            );
        }
        // Order 1: the pole is exactly e^{−K1 Ts}.
        let obs = MomentumObserver::new(&EstimatorConfig::default(), &params);
        assert!((obs.transition_matrix()[0][0] - (-15.0f64 * 0.05).exp()).abs() < 1e-15);
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn observer_dc_gain_is_one() {
        // Constant wrench ⇒ every γᵢ settles at it: (I − Φ)⁻¹ Γ = 1 on each state.
        let params = QuadrotorParams::default();
        let obs = MomentumObserver::new(
            &EstimatorConfig {
                order: 3,
                ..Default::default()
            },
            &params,
        );
        let mut x = vec![0.0; 3];
        for _ in 0..2000 {
            let old = x.clone();
            for i in 0..3 {
                x[i] = obs.gamma[i] + (0..3).map(|l| obs.phi[i][l] * old[l]).sum::<f64>();
            }
        }
        for v in x {
            assert!((v - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn third_order_step_response_follows_the_itae_polynomial() {
        // Continuous step response of ω³/(s³ + 1.75ω s² + 2.15ω² s + ω³) at the first samples,
        // integrated finely with RK4 as the reference.
        let params = QuadrotorParams::default();
        let obs = MomentumObserver::new(
            &EstimatorConfig {
                order: 3,
                ..Default::default()
            },
            &params,
        );
        let (a, b) = observer_matrices(&MomentumGains::default().chain(3));
        let f = |x: &[f64; 3]| -> [f64; 3] {
            let mut d = [0.0; 3];
            for i in 0..3 {
                d[i] = b[i] + (0..3).map(|l| a[i][l] * x[l]).sum::<f64>();
            }
            d
        };
        let mut xc = [0.0; 3];
        let mut xd = [0.0; 3];
        let h = 1e-5;
        for _ in 0..10 {
            for _ in 0..5000 {
                let k1 = f(&xc);
                let x2: [f64; 3] = std::array::from_fn(|i| xc[i] + 0.5 * h * k1[i]);
                let k2 = f(&x2);
                let x3: [f64; 3] = std::array::from_fn(|i| xc[i] + 0.5 * h * k2[i]);
                let k3 = f(&x3);
                let x4: [f64; 3] = std::array::from_fn(|i| xc[i] + h * k3[i]);
                let k4 = f(&x4);
                xc = std::array::from_fn(|i| {
                    xc[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                });
            }
            let old = xd;
            xd = std::array::from_fn(|i| {
                obs.gamma[i] + (0..3).map(|l| obs.phi[i][l] * old[l]).sum::<f64>()
            });
            assert!((xd[2] - xc[2]).abs() < 1e-9, "{} vs {}", xd[2], xc[2]);
        }
    }
}
