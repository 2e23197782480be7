//! Online payload-mass estimators behind one interface.
//!
//! Three choices ([`EstimatorKind`]): the report's momentum-based external-wrench observer
//! (order 1 or 3, section 3.3), an EKF with the payload mass in its state (the article's
//! choice), and `none` (the controller keeps the nominal mass: the report's test 5). All see
//! the same [`EstimatorInput`] at the estimator's sample time (`Ts = 0.05 s` by default: the
//! caller runs [`MassEstimator::update`] every `Ts`, e.g. every 50th step at 1 kHz) and give
//! the payload mass `Δm̂`; the controller uses `m̂ = m_nominal + Δm̂`.

pub mod ekf;
mod estimator;
pub mod momentum;
#[cfg(test)]
mod reference_tests;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::dynamics::{ConfigError, QuadState, require_non_negative, require_positive};
pub use ekf::{EkfTuning, MassEkf};
pub use estimator::{CustomEstimator, Estimator, NoEstimate, UserEstimator};
pub use momentum::{Discretisation, MassReadout, MomentumGains, MomentumObserver};

/// What the UAV measures and commands at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EstimatorInput {
    /// Velocity in the world NED frame [m/s].
    pub velocity_ned: DVec3,
    /// Roll, pitch, yaw `η` [rad].
    pub attitude_rpy: DVec3,
    /// Euler-angle rates `η̇` [rad/s].
    pub attitude_rate: DVec3,
    /// Collective thrust `u_T` [N].
    pub thrust_n: f64,
    /// Body torque `τ_b` [N·m].
    pub torque_body_nm: DVec3,
}

impl EstimatorInput {
    /// The input from a plant state, with the rotor outputs it holds.
    pub fn from_state(state: &QuadState) -> Self {
        Self {
            velocity_ned: state.velocity_ned,
            attitude_rpy: state.attitude_rpy,
            attitude_rate: state.attitude_rate,
            thrust_n: state.thrust_n,
            torque_body_nm: state.torque_body_nm,
        }
    }
}

/// The common interface of the estimators.
pub trait MassEstimator {
    /// Takes one sample (call every sample time) and returns the payload-mass estimate [kg].
    fn update(&mut self, input: &EstimatorInput) -> f64;
    /// The current payload-mass estimate [kg].
    fn payload_mass_kg(&self) -> f64;
    /// Restarts at `payload_mass_kg` as if it had been estimated for a long time: the internal
    /// states are set to the equilibrium for that payload and `input` becomes the previous
    /// sample, so a correct value produces no transient (mass inheritance relies on it).
    fn reset(&mut self, payload_mass_kg: f64, input: &EstimatorInput);
    /// The estimated horizontal disturbance force on the vehicle, world NED [N] (down
    /// component 0), for the controller's feed-forward; zero for an estimator that does not
    /// estimate one (the default).
    fn disturbance_force_ned(&self) -> DVec3 {
        DVec3::ZERO
    }
}

/// Which estimator runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum EstimatorKind {
    /// The report's momentum-based wrench observer (order from [`EstimatorConfig::order`]).
    #[default]
    Momentum,
    /// EKF with state `[v_ned; Δm]`.
    Ekf,
    /// No estimation: the estimate stays at its initial value.
    None,
}

/// Order of the momentum observer's chain: the report's first-order observer (`K1`) or its
/// third-order ITAE chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ObserverOrder {
    /// `r = 1`.
    First,
    /// `r = 3`.
    Third,
}

impl ObserverOrder {
    /// The order of `order = 1 | 3` (the scenario key); `None` for any other number.
    pub fn from_key(order: u8) -> Option<ObserverOrder> {
        match order {
            1 => Some(ObserverOrder::First),
            3 => Some(ObserverOrder::Third),
            _ => None,
        }
    }

    /// Number of observer states `r`.
    pub fn states(self) -> usize {
        match self {
            ObserverOrder::First => 1,
            ObserverOrder::Third => 3,
        }
    }
}

impl std::fmt::Display for ObserverOrder {
    /// `1` or `3`, as the scenario key writes it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.states())
    }
}

/// Which estimator runs, with what it needs: the validated reading of `kind` and `order`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase", tag = "kind", content = "order")]
pub enum EstimatorChoice {
    /// The momentum observer of this order.
    Momentum(ObserverOrder),
    /// The EKF.
    Ekf,
    /// No estimation.
    None,
}

/// Configuration of the mass estimator (scenario section `[estimator]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorConfig {
    /// `"momentum"`, `"ekf"` or `"none"`.
    pub kind: EstimatorKind,
    /// Order of the momentum observer: 1 or 3.
    pub order: u8,
    /// Sample time of the digital estimator [s] (the report's `Ts`).
    pub sample_time_s: f64,
    /// Cut-off of the first-order low-pass on the momentum observer's mass [rad/s].
    pub lowpass_rad_s: f64,
    /// Payload mass the estimate starts from [kg].
    pub initial_payload_kg: f64,
    /// Gains of the momentum observer.
    pub momentum: MomentumGains,
    /// Tuning of the EKF.
    pub ekf: EkfTuning,
}

impl Default for EstimatorConfig {
    /// Test 1 of the report: first-order momentum observer, `K1 = 15`, `Ts = 0.05 s`,
    /// low-pass at 1 rad/s.
    fn default() -> Self {
        Self {
            kind: EstimatorKind::Momentum,
            order: 1,
            sample_time_s: 0.05,
            lowpass_rad_s: 1.0,
            initial_payload_kg: 0.0,
            momentum: MomentumGains::default(),
            ekf: EkfTuning::default(),
        }
    }
}

impl EstimatorConfig {
    /// The observer order `order` names; the error names `order` if it is not 1 or 3.
    pub fn observer_order(&self) -> Result<ObserverOrder, ConfigError> {
        ObserverOrder::from_key(self.order)
            .ok_or_else(|| ConfigError::new("order", format!("must be 1 or 3, got {}", self.order)))
    }

    /// The estimator `kind` selects, carrying its order.
    pub fn choice(&self) -> Result<EstimatorChoice, ConfigError> {
        Ok(match self.kind {
            EstimatorKind::Momentum => EstimatorChoice::Momentum(self.observer_order()?),
            EstimatorKind::Ekf => EstimatorChoice::Ekf,
            EstimatorKind::None => EstimatorChoice::None,
        })
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let order = self.observer_order()?;
        require_positive("sample_time_s", self.sample_time_s)?;
        require_positive("lowpass_rad_s", self.lowpass_rad_s)?;
        require_non_negative("initial_payload_kg", self.initial_payload_kg)?;
        self.momentum
            .validate_at(order, self.sample_time_s, self.lowpass_rad_s)?;
        self.ekf.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::QuadrotorParams;

    #[test]
    fn defaults_are_test_1_and_validate() {
        let c = EstimatorConfig::default();
        assert_eq!(
            (c.kind, c.order, c.sample_time_s, c.lowpass_rad_s),
            (EstimatorKind::Momentum, 1, 0.05, 1.0)
        );
        assert_eq!(c.momentum.k1_order1, 15.0);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn validate_names_the_bad_field() {
        let c = EstimatorConfig {
            order: 2,
            ..Default::default()
        };
        assert_eq!(c.validate().unwrap_err().field, "order");
        let c = EstimatorConfig {
            sample_time_s: 0.0,
            ..Default::default()
        };
        assert_eq!(c.validate().unwrap_err().field, "sample_time_s");
        assert!(Estimator::new(&c, &QuadrotorParams::default()).is_err());
        let bad = |f: fn(&mut EstimatorConfig)| {
            let mut c = EstimatorConfig::default();
            f(&mut c);
            c.validate().unwrap_err().field
        };
        assert_eq!(bad(|c| c.lowpass_rad_s = 0.0), "lowpass_rad_s");
        assert_eq!(bad(|c| c.initial_payload_kg = -0.1), "initial_payload_kg");
        assert_eq!(bad(|c| c.momentum.k1_order1 = 0.0), "momentum.k1_order1");
        assert_eq!(
            bad(|c| c.momentum.itae_natural_freq_rad_s = -13.0),
            "momentum.itae_natural_freq_rad_s"
        );
        assert_eq!(
            bad(|c| c.ekf.acceleration_noise_m_s2 = 0.0),
            "ekf.acceleration_noise_m_s2"
        );
        assert_eq!(
            bad(|c| c.ekf.mass_random_walk_kg = 0.0),
            "ekf.mass_random_walk_kg"
        );
        assert_eq!(
            bad(|c| c.ekf.velocity_noise_m_s = 0.0),
            "ekf.velocity_noise_m_s"
        );
        assert_eq!(
            bad(|c| c.ekf.initial_mass_std_kg = 0.0),
            "ekf.initial_mass_std_kg"
        );
        let mut c = EstimatorConfig {
            initial_payload_kg: 0.0,
            order: 3,
            ..Default::default()
        };
        assert!(c.validate().is_ok());
        c.order = 0;
        assert_eq!(c.validate().unwrap_err().field, "order");
        // A bad vehicle is refused by the estimator too.
        let params = QuadrotorParams {
            mass_kg: 0.0,
            ..Default::default()
        };
        assert!(Estimator::new(&EstimatorConfig::default(), &params).is_err());
    }

    #[test]
    fn the_kind_carries_its_order_and_a_bad_order_is_named() {
        let params = QuadrotorParams::default();
        let third = EstimatorConfig {
            order: 3,
            ..Default::default()
        };
        assert_eq!(
            third.choice(),
            Ok(EstimatorChoice::Momentum(ObserverOrder::Third))
        );
        let built = Estimator::new(&third, &params).expect("valid");
        assert_eq!(
            built.choice(),
            Some(EstimatorChoice::Momentum(ObserverOrder::Third))
        );
        let first = Estimator::new(&EstimatorConfig::default(), &params).expect("valid");
        assert_eq!(
            first.choice(),
            Some(EstimatorChoice::Momentum(ObserverOrder::First))
        );
        let ekf = EstimatorConfig {
            kind: EstimatorKind::Ekf,
            ..Default::default()
        };
        assert_eq!(ekf.choice(), Ok(EstimatorChoice::Ekf));
        let bad = EstimatorConfig {
            order: 2,
            ..Default::default()
        };
        let e = bad.choice().expect_err("order 2");
        assert!(e.to_string().contains("order"), "{e}");
        assert!(MomentumObserver::new(&bad, &params).is_err());
    }
}
