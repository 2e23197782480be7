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
//! **Discretisation at `Ts`** ([`Discretisation`], key `momentum.discretisation`).
//! - `"exact-zoh"` (default): between two samples the momentum increment is measured, so
//!   `w̄ = (q[k] − q[k−1]) / Ts − (model[k] + model[k−1]) / 2` is the wrench averaged over the
//!   interval (the model term by the trapezoid rule); it drives the observer chain discretised
//!   exactly (zero-order hold, `Φ = e^{A Ts}`, `Γ = ∫ e^{Aτ} dτ B`), and the mass low-pass is
//!   `y[k] = α y[k−1] + (1 − α) u[k]` with `α = e^{−ω_c Ts}`. The discrete poles are
//!   `e^{λ Ts}`, inside the unit circle for any `Ts`.
//! - `"forward-euler"`: the report's Simulink digital component (`Ts = 0.05 s`), whose
//!   Discrete-Time Integrators default to forward Euler, `y[k] = y[k−1] + Ts u[k−1]`. Every
//!   integral of the chain above then integrates its input at the left end of the interval,
//!   which gives exactly `x[k] = (I + A Ts) x[k−1] + B Ts w_e[k]` with
//!   `w_e[k] = (q[k] − q[k−1]) / Ts − model[k−1]`; the mass low-pass is forward Euler too,
//!   `y[k] = (1 − ω_c Ts) y[k−1] + ω_c Ts u[k−1]` (one sample of delay). The poles are
//!   `1 + λ Ts`: order 1 at `1 − K₁ Ts = 0.25` (K₁ = 15); order 3 (ω_n = 13) has a real pole
//!   at 0.540 and a complex pair of modulus 0.959 at `Ts = 0.05 s`, stable but with an
//!   equivalent damping of 0.052 instead of the continuous ITAE pair's 0.438 (it rings at
//!   16.2 rad/s for about a second after a step), and unstable for `Ts > 0.0568 s` (order 1:
//!   for `K₁ Ts > 2`). [`MomentumGains::validate_at`] rejects an unstable choice.
//!
//! **Mass read-out.** A held point mass `Δm` exerts `w_z = Δm (g − p̈_z)` on the vehicle (its
//! weight minus its inertia). The report reads `Δm = ŵ_z / g` ([`MassReadout::Weight`]),
//! which is exact only while the vehicle does not accelerate vertically: on a climbing or
//! descending leg it is off by `p̈_z / g` (5–8 % on the paper's legs). The default,
//! [`MassReadout::AccelerationCompensated`], passes the measured vertical acceleration (the
//! mean over each sample interval, from the momentum increment) through the *same* observer
//! chain and reads `Δm = ŵ_z / (g − â_z)`: numerator and denominator carry the same lag, so a
//! constant `Δm` is recovered exactly on any trajectory. Either read-out then goes through a
//! first-order low-pass at `ω_c` (discretised as above).

mod gains;

use glam::DVec3;
use nalgebra::{DMatrix, Matrix3, Vector3};

pub(in crate::estimate) use gains::discretise;
pub use gains::{Discretisation, MassReadout, MomentumGains};

use super::{EstimatorConfig, EstimatorInput, MassEstimator, ObserverOrder};
use crate::dynamics::{ConfigError, QuadrotorParams, rpy};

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

/// Observer channels: force xyz, generalized torque xyz, the vertical acceleration that the
/// acceleration-compensated read-out filters alongside the force, and the horizontal
/// accelerations that [`MomentumObserver::disturbance_force_ned`] filters alongside it.
const CHANNELS: usize = 9;
/// Index of the vertical-acceleration channel.
const ACCEL_Z: usize = 6;
/// Indices of the horizontal-acceleration channels (north, east).
const ACCEL_XY: [usize; 2] = [7, 8];
/// Below this effective gravity `g − â_z` [m/s²] (near free fall) the mass is unobservable and
/// the read-out holds its last value.
const MIN_EFFECTIVE_GRAVITY_M_S2: f64 = 1.0;

/// The momentum-based wrench observer with the report's mass read-out.
#[derive(Debug, Clone)]
pub struct MomentumObserver {
    params: QuadrotorParams,
    sample_time_s: f64,
    order: usize,
    phi: DMatrix<f64>,
    /// `Φ` and `Γ` copied into fixed-size matrices (order ≤ 3, zero-padded) so that `update`
    /// does not allocate.
    phi_fixed: Matrix3<f64>,
    gamma: Vector3<f64>,
    lowpass_alpha: f64,
    readout: MassReadout,
    discretisation: Discretisation,
    /// The read-out's raw mass at the previous sample [kg] (forward Euler's low-pass input).
    previous_raw_kg: f64,
    /// Observer states `γᵢ` per channel: `states[i][j]`, j = 0..9 (force xyz, torque xyz,
    /// vertical, north and east acceleration).
    states: [[f64; CHANNELS]; MAX_ORDER],
    previous: Option<([DVec3; 2], [DVec3; 2])>,
    /// The chain's held mass `ŵ_z / (g − â_z)` at the last sample, before the low-pass [kg]
    /// (the disturbance estimate's; held near free fall).
    held_mass_kg: f64,
    payload_mass_kg: f64,
}

impl MomentumObserver {
    /// Its order.
    pub fn order(&self) -> ObserverOrder {
        if self.order == 3 {
            ObserverOrder::Third
        } else {
            ObserverOrder::First
        }
    }

    /// Builds the observer of the configuration's `order`; an error names `order` if it is
    /// not 1 or 3.
    pub fn new(config: &EstimatorConfig, params: &QuadrotorParams) -> Result<Self, ConfigError> {
        Ok(Self::of_order(config.observer_order()?, config, params))
    }

    /// Builds the observer of `order` from a validated configuration (its `order` key is
    /// not read).
    pub fn of_order(
        order: ObserverOrder,
        config: &EstimatorConfig,
        params: &QuadrotorParams,
    ) -> Self {
        let k = config.momentum.chain(order);
        let discretisation = config.momentum.discretisation;
        let (phi, gamma_vec) = discretise(discretisation, &k, config.sample_time_s);
        debug_assert!(k.len() <= MAX_ORDER);
        let r = k.len();
        let mut phi_fixed = Matrix3::zeros();
        phi_fixed.view_mut((0, 0), (r, r)).copy_from(&phi);
        let mut gamma = Vector3::zeros();
        gamma.rows_mut(0, r).copy_from(&gamma_vec);
        let mut observer = Self {
            params: params.clone(),
            sample_time_s: config.sample_time_s,
            order: k.len(),
            phi,
            phi_fixed,
            gamma,
            lowpass_alpha: match discretisation {
                Discretisation::ExactZoh => (-config.lowpass_rad_s * config.sample_time_s).exp(),
                Discretisation::ForwardEuler => 1.0 - config.lowpass_rad_s * config.sample_time_s,
            },
            readout: config.momentum.readout,
            discretisation,
            previous_raw_kg: 0.0,
            states: [[0.0; CHANNELS]; MAX_ORDER],
            previous: None,
            payload_mass_kg: 0.0,
            held_mass_kg: 0.0,
        };
        observer.set_equilibrium(config.initial_payload_kg);
        observer
    }

    fn set_equilibrium(&mut self, payload_mass_kg: f64) {
        // At equilibrium every γᵢ equals the wrench: here a pure extra weight, at rest.
        let mut w = [0.0; CHANNELS];
        w[2] = payload_mass_kg * self.params.gravity_m_s2;
        self.states = [[0.0; CHANNELS]; MAX_ORDER];
        for row in self.states.iter_mut().take(self.order) {
            *row = w;
        }
        self.payload_mass_kg = payload_mass_kg;
        self.previous_raw_kg = payload_mass_kg;
        self.held_mass_kg = payload_mass_kg;
    }

    /// The estimated external wrench `ŵ`: force in NED [N] and generalized torque `Qᵀ τ_ext`
    /// in Euler coordinates [N·m], before the mass low-pass.
    pub fn wrench_estimate(&self) -> (DVec3, DVec3) {
        let w = self.states[self.order - 1];
        (DVec3::new(w[0], w[1], w[2]), DVec3::new(w[3], w[4], w[5]))
    }

    /// The horizontal force on the vehicle that is neither its thrust nor the held payload,
    /// world NED [N] (down component 0): wind drag, a push, a snag.
    ///
    /// A held mass `Δm` exerts `Δm (g e3 − p̈)` on the nominal vehicle, so the observed
    /// horizontal force is `F_d − Δm p̈_xy`; adding back `Δm̂ â_xy`, with the acceleration
    /// filtered through the same chain as the force (so both carry the same lag), leaves
    /// the disturbance `F_d`. `Δm̂` is the chain's own `ŵ_z / (g − â_z)`, before the mass
    /// low-pass: after a pickup or a release it follows the new mass as fast as `ŵ_xy` does
    /// (the low-passed estimate, 1 rad/s, would leave `(Δm̂ − Δm) â_xy` as a false push for
    /// seconds). The controller's feed-forward (`control.disturbance_feedforward`)
    /// cancels it.
    pub fn disturbance_force_ned(&self) -> DVec3 {
        let w = self.states[self.order - 1];
        let m = self.held_mass_kg;
        DVec3::new(w[0] + m * w[ACCEL_XY[0]], w[1] + m * w[ACCEL_XY[1]], 0.0)
    }

    /// The discrete observer's transition matrix `Φ = e^{A Ts}` (for stability checks).
    pub fn transition_matrix(&self) -> &DMatrix<f64> {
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
        let mut w_mean = [0.0; CHANNELS];
        for part in 0..2 {
            // The model's integral over the interval: trapezoid, or forward Euler's left end.
            let model_mean = match self.discretisation {
                Discretisation::ExactZoh => (model[part] + model_prev[part]) * 0.5,
                Discretisation::ForwardEuler => model_prev[part],
            };
            let w = (q[part] - q_prev[part]) / ts - model_mean;
            w_mean[3 * part] = w.x;
            w_mean[3 * part + 1] = w.y;
            w_mean[3 * part + 2] = w.z;
        }
        // Mean acceleration over the interval: the linear momentum increment over m.
        let accel = (q[0] - q_prev[0]) / (ts * self.params.mass_kg);
        w_mean[ACCEL_XY[0]] = accel.x;
        w_mean[ACCEL_XY[1]] = accel.y;
        w_mean[ACCEL_Z] = accel.z;
        let old = self.states;
        let r = self.order;
        for (i, row) in self.states.iter_mut().enumerate().take(r) {
            for (j, value) in row.iter_mut().enumerate() {
                let mut next = self.gamma[i] * w_mean[j];
                for (l, old_row) in old.iter().enumerate().take(r) {
                    next += self.phi_fixed[(i, l)] * old_row[j];
                }
                *value = next;
            }
        }
        let w_hat = self.states[self.order - 1];
        let g = self.params.gravity_m_s2;
        if g - w_hat[ACCEL_Z] >= MIN_EFFECTIVE_GRAVITY_M_S2 {
            self.held_mass_kg = w_hat[2] / (g - w_hat[ACCEL_Z]);
        }
        let effective_gravity = match self.readout {
            MassReadout::Weight => g,
            MassReadout::AccelerationCompensated => g - w_hat[ACCEL_Z],
        };
        if effective_gravity < MIN_EFFECTIVE_GRAVITY_M_S2 {
            return self.payload_mass_kg;
        }
        let raw = w_hat[2] / effective_gravity;
        let lowpass_input = match self.discretisation {
            Discretisation::ExactZoh => raw,
            Discretisation::ForwardEuler => std::mem::replace(&mut self.previous_raw_kg, raw),
        };
        self.payload_mass_kg =
            self.lowpass_alpha * self.payload_mass_kg + (1.0 - self.lowpass_alpha) * lowpass_input;
        self.payload_mass_kg
    }

    fn payload_mass_kg(&self) -> f64 {
        self.payload_mass_kg
    }

    fn reset(&mut self, payload_mass_kg: f64, input: &EstimatorInput) {
        self.set_equilibrium(payload_mass_kg);
        self.previous = Some(momentum_and_model(&self.params, input));
    }

    fn disturbance_force_ned(&self) -> DVec3 {
        MomentumObserver::disturbance_force_ned(self)
    }
}

#[cfg(test)]
mod tests {
    use super::gains::observer_matrices;
    use super::*;
    use crate::control::discrete;

    #[test]
    fn the_discrete_observers_are_stable_at_the_reports_sample_time() {
        let params = QuadrotorParams::default();
        for order in [1, 3] {
            let config = EstimatorConfig {
                order,
                ..Default::default()
            };
            let obs = MomentumObserver::new(&config, &params).expect("valid config");
            assert!(
                discrete::is_schur_stable(obs.transition_matrix()),
                "order {order}"
            );
        }
        // Order 1: the pole is exactly e^{−K1 Ts}.
        let obs =
            MomentumObserver::new(&EstimatorConfig::default(), &params).expect("valid config");
        assert!((obs.transition_matrix()[(0, 0)] - (-15.0f64 * 0.05).exp()).abs() < 1e-15);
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
        )
        .expect("valid config");
        let mut x = vec![0.0; 3];
        for _ in 0..2000 {
            let old = x.clone();
            for i in 0..3 {
                x[i] = obs.gamma[i] + (0..3).map(|l| obs.phi[(i, l)] * old[l]).sum::<f64>();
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
        )
        .expect("valid config");
        let (a, b) = observer_matrices(&MomentumGains::default().chain(ObserverOrder::Third));
        let f = |x: &[f64; 3]| -> [f64; 3] {
            let mut d = [0.0; 3];
            for i in 0..3 {
                d[i] = b[i] + (0..3).map(|l| a[(i, l)] * x[l]).sum::<f64>();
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
                obs.gamma[i] + (0..3).map(|l| obs.phi[(i, l)] * old[l]).sum::<f64>()
            });
            assert!((xd[2] - xc[2]).abs() < 1e-9, "{} vs {}", xd[2], xc[2]);
        }
    }

    /// Level flight with a sinusoidal vertical velocity, carrying `payload` kg: the input an
    /// ideal plant gives (thrust = total mass × (g − a_z)).
    fn vertical_oscillation(t: f64, payload: f64, params: &QuadrotorParams) -> EstimatorInput {
        let (amplitude, omega) = (1.0, 0.8); // 1 m/s, a_z up to 0.8 m/s² (8 % of g)
        let a_z = amplitude * omega * (omega * t).cos();
        EstimatorInput {
            velocity_ned: DVec3::new(0.0, 0.0, amplitude * (omega * t).sin()),
            attitude_rpy: DVec3::ZERO,
            attitude_rate: DVec3::ZERO,
            thrust_n: (params.mass_kg + payload) * (params.gravity_m_s2 - a_z),
            torque_body_nm: DVec3::ZERO,
        }
    }

    fn worst_error_while_accelerating(readout: MassReadout, order: u8) -> f64 {
        let params = QuadrotorParams::default();
        let mut config = EstimatorConfig {
            order,
            ..EstimatorConfig::default()
        };
        config.momentum.readout = readout;
        let mut observer = MomentumObserver::new(&config, &params).expect("valid config");
        let payload = 0.1;
        observer.reset(payload, &vertical_oscillation(0.0, payload, &params));
        let mut worst: f64 = 0.0;
        for k in 1..=800 {
            let t = k as f64 * config.sample_time_s;
            let estimate = observer.update(&vertical_oscillation(t, payload, &params));
            if t > 10.0 {
                worst = worst.max((estimate - payload).abs() / payload);
            }
        }
        worst
    }

    #[test]
    fn acceleration_compensated_readout_recovers_the_mass_on_a_vertically_accelerating_leg() {
        for order in [1, 3] {
            let compensated =
                worst_error_while_accelerating(MassReadout::AccelerationCompensated, order);
            let weight = worst_error_while_accelerating(MassReadout::Weight, order);
            // The report's read-out is off by about a_z/g (filtered by the 1 rad/s low-pass);
            // the compensated one by the sampling of a_z only.
            assert!(
                weight > 0.03,
                "order {order}: weight read-out error {weight}"
            );
            assert!(
                compensated < 0.005,
                "order {order}: compensated error {compensated}"
            );
        }
    }

    /// Closed loop on the plant: the report's PD holds a position (or follows an east-west
    /// sine) with the true total mass, carrying `payload` kg, pushed by `force`; the observer
    /// samples the plant every `Ts`. Returns the worst |disturbance estimate − force| and the
    /// worst |raw observed horizontal force − force| over the last 20 s [N].
    fn horizontal_disturbance_errors(payload: f64, force: DVec3, sway_m: f64) -> (f64, f64) {
        use crate::control::{ControllerConfig, HierarchicalController};
        use crate::dynamics::{Disturbance, QuadState, step};
        use crate::trajectory::ReferenceSample;
        let params = QuadrotorParams::default();
        let config = EstimatorConfig::default();
        let mut observer = MomentumObserver::new(&config, &params).expect("valid config");
        let mut controller =
            HierarchicalController::new(&ControllerConfig::default(), &params).unwrap();
        let total = params.mass_kg + payload;
        let home = DVec3::new(0.0, 0.0, -5.0);
        let mut s = QuadState::hovering(home, total, params.gravity_m_s2);
        controller.reset(&s);
        observer.reset(payload, &EstimatorInput::from_state(&s));
        let push = Disturbance {
            force_ned_n: force,
            ..Default::default()
        };
        let (dt, every, omega) = (0.001, 50, 0.8);
        let (mut worst_estimate, mut worst_raw): (f64, f64) = (0.0, 0.0);
        for k in 1..=40_000 {
            let t = k as f64 * dt;
            let (sn, cs) = (omega * t).sin_cos();
            let reference = ReferenceSample {
                position_ned: home + DVec3::new(0.0, sway_m * sn, 0.0),
                velocity_ned: DVec3::new(0.0, sway_m * omega * cs, 0.0),
                acceleration_ned: DVec3::new(0.0, -sway_m * omega * omega * sn, 0.0),
                ..ReferenceSample::hold(home)
            };
            let cmd = controller.update(&reference, &s, total, dt);
            s = step(&params, total, &s, &cmd, &push, dt);
            if k % every == 0 {
                observer.update(&EstimatorInput::from_state(&s));
                if t > 20.0 {
                    let horizontal = |v: DVec3| DVec3::new(v.x, v.y, 0.0);
                    let estimate = observer.disturbance_force_ned();
                    let raw = horizontal(observer.wrench_estimate().0);
                    worst_estimate = worst_estimate.max((estimate - force).length());
                    worst_raw = worst_raw.max((raw - force).length());
                }
            }
        }
        (worst_estimate, worst_raw)
    }

    /// A steady horizontal push is recovered to 1 % of its size (at rest the observer's DC
    /// gain is one), with the payload's weight on the vehicle.
    #[test]
    fn disturbance_estimate_recovers_a_steady_horizontal_force() {
        let force = DVec3::new(0.05, -0.04, 0.0);
        let (estimate, _) = horizontal_disturbance_errors(0.1, force, 0.0);
        assert!(
            estimate < 0.01 * force.length(),
            "error {estimate} N for a {} N push",
            force.length()
        );
    }

    /// Swaying east and west (up to 1.3 m/s²) with 0.1 kg held, the observed horizontal force
    /// is the payload's inertia `−Δm p̈` (about 0.1 N); the disturbance estimate adds it back
    /// and stays within a tenth of it, so the controller's feed-forward does not fight the
    /// payload it carries.
    #[test]
    fn a_held_payloads_inertia_is_not_a_disturbance() {
        let (estimate, raw) = horizontal_disturbance_errors(0.1, DVec3::ZERO, 2.0);
        assert!(raw > 0.08, "the payload's inertia should show: {raw} N");
        assert!(
            estimate < 0.1 * raw,
            "disturbance {estimate} N, raw {raw} N"
        );
    }
}
