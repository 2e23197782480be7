//! EKF with the payload mass in its state (the article's choice).
//!
//! State `x = [v_ned; Δm]`, model (the same RPY translational model, true mass `m + Δm`):
//! ```text
//! v[k+1] = v[k] + Ts (g e3 − T̄ / (m + Δm)),   Δm[k+1] = Δm[k]   (+ random walks)
//! ```
//! with `T̄` the thrust vector `u_T R_b e3` averaged over the interval (trapezoid of the two
//! samples), and the measured velocity as the observation. Unlike the momentum observer's
//! `Δm = f_z / g`, this accounts for the vehicle's acceleration; like it, it only sees the
//! mass through the thrust, so it learns nothing with the rotors off.
//!
//! **Rejected samples.** The gain uses the innovation covariance `S = H P⁻ Hᵀ + R` through
//! its Cholesky factor. `S` is positive definite as long as the covariance is (`R` is), so a
//! failed factorisation means that the sample or the filter went wrong: a non-finite thrust
//! or attitude, or a covariance that lost its definiteness. Such a sample, and one whose
//! correction is not finite (a non-finite velocity), is rejected and handled like a
//! [`MassEstimator::reset`] to the current estimate: the mass estimate is kept, the
//! covariance returns to its initial value (what it held can no longer be trusted) and the
//! velocity and thrust are taken from the sample, so the filter restarts from there instead
//! of propagating a NaN or stalling. [`MassEkf::rejected_samples`] counts them.

use glam::DVec3;
use nalgebra::{Cholesky, Matrix3, Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use super::{EstimatorConfig, EstimatorInput, MassEstimator};
use crate::dynamics::{ConfigError, QuadrotorParams, require_positive, rpy};

/// Noise model of the EKF (its tuning knobs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EkfTuning {
    /// Process noise on the acceleration (unmodelled forces, thrust changes within a sample)
    /// [m/s²/√Hz].
    pub acceleration_noise_m_s2: f64,
    /// Random walk of the payload mass [kg/√s]: how fast the filter believes it may change.
    pub mass_random_walk_kg: f64,
    /// Standard deviation of the velocity measurement [m/s].
    pub velocity_noise_m_s: f64,
    /// Standard deviation of the initial (and reset) mass estimate [kg].
    pub initial_mass_std_kg: f64,
}

impl Default for EkfTuning {
    /// Tuned on the report's pickups (0.1 and 0.15 kg on a 0.3 kg vehicle): settles in a few
    /// seconds without visible noise.
    fn default() -> Self {
        Self {
            acceleration_noise_m_s2: 0.05,
            mass_random_walk_kg: 0.02,
            velocity_noise_m_s: 0.01,
            initial_mass_std_kg: 0.1,
        }
    }
}

impl EkfTuning {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("ekf.acceleration_noise_m_s2", self.acceleration_noise_m_s2)?;
        require_positive("ekf.mass_random_walk_kg", self.mass_random_walk_kg)?;
        require_positive("ekf.velocity_noise_m_s", self.velocity_noise_m_s)?;
        require_positive("ekf.initial_mass_std_kg", self.initial_mass_std_kg)
    }
}

/// The mass EKF.
#[derive(Debug, Clone)]
pub struct MassEkf {
    nominal_mass_kg: f64,
    gravity_m_s2: f64,
    sample_time_s: f64,
    tuning: EkfTuning,
    velocity_ned: DVec3,
    payload_mass_kg: f64,
    /// Covariance of `[v_ned; Δm]`.
    covariance: Matrix4<f64>,
    /// Thrust vector `u_T R_b e3` of the previous sample [N], `None` before the first.
    previous_thrust_ned: Option<DVec3>,
    /// Samples rejected for a non-positive-definite innovation covariance or a non-finite
    /// correction (module documentation).
    rejected_samples: u64,
}

fn thrust_vector(x: &EstimatorInput) -> DVec3 {
    rpy::body_z_in_world(x.attitude_rpy) * x.thrust_n
}

impl MassEkf {
    /// Builds the filter from a validated configuration.
    pub fn new(config: &EstimatorConfig, params: &QuadrotorParams) -> Self {
        let mut ekf = Self {
            nominal_mass_kg: params.mass_kg,
            gravity_m_s2: params.gravity_m_s2,
            sample_time_s: config.sample_time_s,
            tuning: config.ekf,
            velocity_ned: DVec3::ZERO,
            payload_mass_kg: config.initial_payload_kg,
            covariance: Matrix4::zeros(),
            previous_thrust_ned: None,
            rejected_samples: 0,
        };
        ekf.reset_covariance();
        ekf
    }

    fn reset_covariance(&mut self) {
        let r = self.tuning.velocity_noise_m_s.powi(2);
        let pm = self.tuning.initial_mass_std_kg.powi(2);
        self.covariance = Matrix4::from_diagonal(&Vector4::new(r, r, r, pm));
    }

    /// Standard deviation of the mass estimate the filter believes in [kg].
    pub fn mass_std_kg(&self) -> f64 {
        self.covariance[(3, 3)].max(0.0).sqrt()
    }

    /// How many samples were rejected (module documentation); 0 in normal operation.
    pub fn rejected_samples(&self) -> u64 {
        self.rejected_samples
    }

    /// Rejects `input` (module documentation): a reset to the current estimate.
    fn reject(&mut self, input: &EstimatorInput) -> f64 {
        self.rejected_samples += 1;
        self.reset(self.payload_mass_kg, input);
        self.payload_mass_kg
    }
}

impl MassEstimator for MassEkf {
    fn update(&mut self, input: &EstimatorInput) -> f64 {
        let thrust_now = thrust_vector(input);
        let Some(thrust_prev) = self.previous_thrust_ned.replace(thrust_now) else {
            self.velocity_ned = input.velocity_ned;
            return self.payload_mass_kg;
        };
        let ts = self.sample_time_s;
        let t_mean = (thrust_prev + thrust_now) * 0.5;
        // The total mass cannot drop below a tenth of the vehicle's (keeps the model finite).
        let m_tot = (self.nominal_mass_kg + self.payload_mass_kg).max(0.1 * self.nominal_mass_kg);

        // Predict.
        let v_pred =
            self.velocity_ned + (DVec3::new(0.0, 0.0, self.gravity_m_s2) - t_mean / m_tot) * ts;
        let dv_dm = t_mean * (ts / (m_tot * m_tot)); // ∂v[k+1]/∂Δm
        let mut f = Matrix4::identity();
        f.fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&Vector3::from(dv_dm.to_array()));
        let mut pp = f * self.covariance * f.transpose();
        let qa = self.tuning.acceleration_noise_m_s2.powi(2) * ts;
        for i in 0..3 {
            pp[(i, i)] += qa;
        }
        pp[(3, 3)] += self.tuning.mass_random_walk_kg.powi(2) * ts;

        // Update with the measured velocity (H = [I 0]): S = P⁻_vv + R, K = P⁻ Hᵀ S⁻¹, i.e.
        // Kᵀ = S⁻¹ (H P⁻) since S and P⁻ are symmetric.
        let r = self.tuning.velocity_noise_m_s.powi(2);
        let s: Matrix3<f64> = pp.fixed_view::<3, 3>(0, 0) + Matrix3::from_diagonal_element(r);
        let Some(s_chol) = Cholesky::new(s) else {
            return self.reject(input);
        };
        let hp = pp.fixed_rows::<3>(0).into_owned(); // H P⁻ (3 × 4)
        let k = s_chol.solve(&hp).transpose(); // 4 × 3
        let innovation = input.velocity_ned - v_pred;
        let correction = k * Vector3::from(innovation.to_array());
        if !correction.iter().all(|c| c.is_finite()) {
            return self.reject(input);
        }
        self.velocity_ned = v_pred + DVec3::new(correction[0], correction[1], correction[2]);
        self.payload_mass_kg += correction[3];
        // P = (I − K H) P⁻, then symmetrised.
        let pn = pp - k * hp;
        self.covariance = (pn + pn.transpose()) * 0.5;
        self.payload_mass_kg
    }

    fn payload_mass_kg(&self) -> f64 {
        self.payload_mass_kg
    }

    fn reset(&mut self, payload_mass_kg: f64, input: &EstimatorInput) {
        self.payload_mass_kg = payload_mass_kg;
        self.velocity_ned = input.velocity_ned;
        self.previous_thrust_ned = Some(thrust_vector(input));
        self.reset_covariance();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::golden::assert_golden;

    #[test]
    fn covariance_stays_symmetric_positive_and_shrinks_with_information() {
        let params = QuadrotorParams::default();
        let config = EstimatorConfig {
            kind: super::super::EstimatorKind::Ekf,
            ..Default::default()
        };
        let mut ekf = MassEkf::new(&config, &params);
        let input = EstimatorInput {
            thrust_n: 0.3 * 9.81,
            ..Default::default()
        };
        let before = ekf.mass_std_kg();
        for _ in 0..100 {
            ekf.update(&input);
        }
        assert!(ekf.mass_std_kg() < before);
        for i in 0..4 {
            assert!(ekf.covariance[(i, i)] > 0.0);
            for j in 0..4 {
                assert_eq!(ekf.covariance[(i, j)], ekf.covariance[(j, i)]);
            }
        }
    }

    fn ekf_after_100_hover_samples() -> MassEkf {
        let config = EstimatorConfig {
            kind: super::super::EstimatorKind::Ekf,
            ..Default::default()
        };
        let mut ekf = MassEkf::new(&config, &QuadrotorParams::default());
        for _ in 0..100 {
            ekf.update(&hover_with(0.05));
        }
        ekf
    }

    /// Level hover of the default vehicle with `payload` kg on board (at rest, thrust = weight).
    fn hover_with(payload: f64) -> EstimatorInput {
        EstimatorInput {
            thrust_n: (0.3 + payload) * 9.81,
            ..Default::default()
        }
    }

    #[test]
    fn a_non_positive_definite_innovation_covariance_rejects_the_sample_and_restarts() {
        let mut ekf = ekf_after_100_hover_samples();
        let learned = ekf.payload_mass_kg();
        assert!((learned - 0.05).abs() < 0.01, "{learned}");
        assert!(ekf.mass_std_kg() < 0.05);
        // A covariance that lost its definiteness (a velocity variance of −1 m²/s²): S is not
        // positive definite, Cholesky fails, and the glam inverse would have gone on.
        ekf.covariance[(0, 0)] = -1.0;
        assert_eq!(ekf.update(&hover_with(0.05)), learned);
        assert_eq!(ekf.rejected_samples(), 1);
        assert_eq!(ekf.payload_mass_kg(), learned);
        let initial_std = EkfTuning::default().initial_mass_std_kg;
        assert_eq!(
            ekf.mass_std_kg(),
            initial_std,
            "covariance back to its initial value"
        );
        // It goes on from there and keeps learning.
        for _ in 0..100 {
            assert!(ekf.update(&hover_with(0.05)).is_finite());
        }
        assert_eq!(ekf.rejected_samples(), 1);
        assert!((ekf.payload_mass_kg() - 0.05).abs() < 0.01);
        assert!(ekf.mass_std_kg() < initial_std);
    }

    #[test]
    fn a_non_finite_sample_is_rejected_instead_of_poisoning_the_filter() {
        for bad in [
            EstimatorInput {
                thrust_n: f64::NAN,
                ..hover_with(0.05)
            },
            EstimatorInput {
                attitude_rpy: DVec3::new(f64::INFINITY, 0.0, 0.0),
                ..hover_with(0.05)
            },
            EstimatorInput {
                velocity_ned: DVec3::new(0.0, f64::NAN, 0.0),
                ..hover_with(0.05)
            },
        ] {
            let mut ekf = ekf_after_100_hover_samples();
            let learned = ekf.payload_mass_kg();
            assert_eq!(ekf.update(&bad), learned, "{bad:?}");
            // The next good sample restarts the prediction (a non-finite thrust is the
            // previous sample of that one, so it is rejected too); then updates resume.
            for _ in 0..50 {
                assert!(ekf.update(&hover_with(0.05)).is_finite(), "{bad:?}");
            }
            assert_eq!(ekf.rejected_samples(), 2, "{bad:?}");
            assert!((ekf.payload_mass_kg() - 0.05).abs() < 0.01, "{bad:?}");
            assert!(ekf.covariance.iter().all(|v| v.is_finite()), "{bad:?}");
        }
    }

    /// A deterministic, not physically consistent input sequence: everything varies, so
    /// that every entry of `F`, `P` and `K` is exercised.
    fn varied_input(k: usize) -> EstimatorInput {
        let t = k as f64 * 0.05;
        EstimatorInput {
            velocity_ned: DVec3::new(
                0.5 * (0.4 * t).sin(),
                0.3 * (0.2 * t).cos(),
                -0.2 * (0.9 * t).sin(),
            ),
            attitude_rpy: DVec3::new(0.1 * (0.5 * t).sin(), -0.05 * (0.3 * t).cos(), 0.2),
            attitude_rate: DVec3::ZERO,
            thrust_n: 0.42 * 9.81 * (1.0 + 0.2 * (0.7 * t).sin()),
            torque_body_nm: DVec3::ZERO,
        }
    }

    /// 300 samples with a reset at sample 150: the mass estimate at ten samples, and the
    /// final velocity and covariance, against the pre-nalgebra filter ([`crate::golden`]).
    #[test]
    fn a_fixed_run_reproduces_the_golden_values() {
        let params = QuadrotorParams::default();
        let config = EstimatorConfig {
            kind: super::super::EstimatorKind::Ekf,
            ..Default::default()
        };
        let mut ekf = MassEkf::new(&config, &params);
        let mut masses = Vec::new();
        for k in 0..300 {
            if k == 150 {
                ekf.reset(0.05, &varied_input(k));
                continue;
            }
            let mass = ekf.update(&varied_input(k));
            if [1, 2, 5, 20, 100, 149, 151, 152, 200, 299].contains(&k) {
                masses.push(mass);
            }
        }
        assert_golden("ekf mass", &masses, EKF_MASS, 1e-3);
        assert_golden(
            "ekf velocity",
            &ekf.velocity_ned.to_array(),
            EKF_VELOCITY,
            1e-3,
        );
        let covariance: Vec<f64> = ekf.covariance.transpose().as_slice().to_vec();
        // Entries are 1e-8..1e-4 (the velocity variance is 1e-4): relative down to 1e-10.
        assert_golden("ekf covariance", &covariance, EKF_COV, 1e-10);
    }

    const EKF_MASS: &str = "\
        8.20986714420183505e-2 9.39866881616652217e-2 1.15214849723628970e-1 \
        1.62133106216264922e-1 1.00879509394483563e-1 3.82362867092950615e-2 \
        4.35451907491612930e-2 4.44676935152824374e-2 1.77981065109793501e-1 \
        4.83985225860451840e-2";

    const EKF_VELOCITY: &str = "\
        -1.61974726272219954e-1 -2.73744624402037784e-1 -1.51309391449236746e-1";

    const EKF_COV: &str = "\
        6.55985154789739499e-5 -3.42216550010591017e-8 3.88010452065852302e-7 \
        6.18951928256627927e-7 -3.42216550010591017e-8 6.56875807636893468e-5 \
        -1.14168120466790371e-6 -1.82402952322393928e-6 3.88010452065852302e-7 \
        -1.14168120466790371e-6 7.85312645619899480e-5 2.06670583772786349e-5 \
        6.18951928256627927e-7 -1.82402952322393928e-6 2.06670583772786349e-5 \
        5.45791143231808256e-5";
}
