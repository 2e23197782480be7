//! Online payload-mass estimators behind one interface.
//!
//! Three choices ([`EstimatorKind`]): the report's momentum-based external-wrench observer
//! (order 1 or 3, section 3.3), an EKF with the payload mass in its state (the article's
//! choice), and `none` (the controller keeps the nominal mass: the report's test 5). All see
//! the same [`EstimatorInput`] at the estimator's sample time (`Ts = 0.05 s` by default: the
//! caller runs [`MassEstimator::update`] every `Ts`, e.g. every 50th step at 1 kHz) and give
//! the payload mass `Δm̂`; the controller uses `m̂ = m_nominal + Δm̂`.

pub mod ekf;
pub mod momentum;
#[cfg(test)]
mod reference_tests;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::dynamics::{
    ConfigError, QuadState, QuadrotorParams, require_non_negative, require_positive,
};
pub use ekf::{EkfTuning, MassEkf};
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

/// The estimate stays where it was set: the report's test 5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoEstimate {
    payload_mass_kg: f64,
}

impl NoEstimate {
    /// Always answers `payload_mass_kg`.
    pub fn new(payload_mass_kg: f64) -> Self {
        Self { payload_mass_kg }
    }
}

impl MassEstimator for NoEstimate {
    fn update(&mut self, _input: &EstimatorInput) -> f64 {
        self.payload_mass_kg
    }
    fn payload_mass_kg(&self) -> f64 {
        self.payload_mass_kg
    }
    fn reset(&mut self, payload_mass_kg: f64, _input: &EstimatorInput) {
        self.payload_mass_kg = payload_mass_kg;
    }
}

/// One of the estimators, chosen by configuration.
// One per UAV, stepped in the hot loop: kept inline rather than boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Estimator {
    /// Momentum-based wrench observer.
    Momentum(MomentumObserver),
    /// EKF on `[v_ned; Δm]`.
    Ekf(MassEkf),
    /// No estimation.
    None(NoEstimate),
    /// A user's own estimator, through the public trait (built in code, not by a scenario
    /// file: see [`Estimator::custom`]).
    Custom(CustomEstimator),
}

/// What a user's estimator must be to fly in a mission: a [`MassEstimator`] that can be
/// cloned (a crashed estimator restarts from a fresh copy), shared with an actor, printed.
/// Every `Clone + Send + Sync + Debug + 'static` estimator is one.
pub trait UserEstimator: MassEstimator + Send + Sync + std::fmt::Debug {
    /// A boxed copy.
    fn box_clone(&self) -> Box<dyn UserEstimator>;
}

impl<T: MassEstimator + Clone + Send + Sync + std::fmt::Debug + 'static> UserEstimator for T {
    fn box_clone(&self) -> Box<dyn UserEstimator> {
        Box::new(self.clone())
    }
}

/// A boxed [`UserEstimator`] (the [`Estimator::Custom`] variant).
#[derive(Debug)]
pub struct CustomEstimator(pub Box<dyn UserEstimator>);

impl Clone for CustomEstimator {
    fn clone(&self) -> Self {
        CustomEstimator(self.0.box_clone())
    }
}

impl Estimator {
    /// A user's own estimator (for tests and experiments in code; a scenario file chooses
    /// among the built-in ones).
    pub fn custom(estimator: impl UserEstimator + 'static) -> Self {
        Self::Custom(CustomEstimator(Box::new(estimator)))
    }

    /// Builds the configured estimator for a vehicle; it starts at `initial_payload_kg` and
    /// takes its first sample as the reference for the next.
    pub fn new(config: &EstimatorConfig, params: &QuadrotorParams) -> Result<Self, ConfigError> {
        config.validate()?;
        params.validate()?;
        Ok(match config.choice()? {
            EstimatorChoice::Momentum(order) => {
                Self::Momentum(MomentumObserver::of_order(order, config, params))
            }
            EstimatorChoice::Ekf => Self::Ekf(MassEkf::new(config, params)),
            EstimatorChoice::None => Self::None(NoEstimate::new(config.initial_payload_kg)),
        })
    }

    /// Which built-in kind this is (`None`: a user's own).
    pub fn kind(&self) -> Option<EstimatorKind> {
        match self {
            Self::Momentum(_) => Some(EstimatorKind::Momentum),
            Self::Ekf(_) => Some(EstimatorKind::Ekf),
            Self::None(_) => Some(EstimatorKind::None),
            Self::Custom(_) => None,
        }
    }

    /// Which built-in estimator this is, with its order (`None`: a user's own).
    pub fn choice(&self) -> Option<EstimatorChoice> {
        match self {
            Self::Momentum(m) => Some(EstimatorChoice::Momentum(m.order())),
            Self::Ekf(_) => Some(EstimatorChoice::Ekf),
            Self::None(_) => Some(EstimatorChoice::None),
            Self::Custom(_) => None,
        }
    }

    fn inner(&self) -> &dyn MassEstimator {
        match self {
            Self::Momentum(e) => e,
            Self::Ekf(e) => e,
            Self::None(e) => e,
            Self::Custom(e) => e.0.as_ref(),
        }
    }

    fn inner_mut(&mut self) -> &mut dyn MassEstimator {
        match self {
            Self::Momentum(e) => e,
            Self::Ekf(e) => e,
            Self::None(e) => e,
            Self::Custom(e) => e.0.as_mut(),
        }
    }
}

impl MassEstimator for Estimator {
    fn update(&mut self, input: &EstimatorInput) -> f64 {
        self.inner_mut().update(input)
    }
    fn payload_mass_kg(&self) -> f64 {
        self.inner().payload_mass_kg()
    }
    fn reset(&mut self, payload_mass_kg: f64, input: &EstimatorInput) {
        self.inner_mut().reset(payload_mass_kg, input);
    }
    fn disturbance_force_ned(&self) -> DVec3 {
        self.inner().disturbance_force_ned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{ActuatorCommand, Disturbance, step};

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
    fn the_estimate_read_back_is_the_last_update() {
        // payload_mass_kg() is what update() returned, for each kind, behind the enum too.
        let params = QuadrotorParams::default();
        for kind in [
            EstimatorKind::Momentum,
            EstimatorKind::Ekf,
            EstimatorKind::None,
        ] {
            let config = EstimatorConfig {
                kind,
                initial_payload_kg: 0.02,
                ..Default::default()
            };
            let mut e = Estimator::new(&config, &params).unwrap();
            assert_eq!(e.kind(), Some(kind));
            assert_eq!(e.payload_mass_kg(), 0.02);
            let mut s = QuadState::hovering(DVec3::new(0.0, 0.0, -100.0), 0.3, 9.81);
            e.reset(0.02, &EstimatorInput::from_state(&s));
            let cmd = ActuatorCommand {
                thrust_n: 0.3 * 9.81,
                ..Default::default()
            };
            for _ in 0..20 {
                for _ in 0..50 {
                    s = step(&params, 0.4, &s, &cmd, &Disturbance::default(), 0.001);
                }
                let value = e.update(&EstimatorInput::from_state(&s));
                assert!(value > 0.0, "{kind:?}: {value}");
                assert_eq!(e.payload_mass_kg(), value);
                let inner = match &e {
                    Estimator::Momentum(m) => m.payload_mass_kg(),
                    Estimator::Ekf(k) => k.payload_mass_kg(),
                    Estimator::None(n) => n.payload_mass_kg(),
                    Estimator::Custom(c) => c.0.payload_mass_kg(),
                };
                assert_eq!(inner, value);
            }
        }
    }

    #[test]
    fn none_keeps_its_value_whatever_it_sees() {
        let config = EstimatorConfig {
            kind: EstimatorKind::None,
            initial_payload_kg: 0.07,
            ..Default::default()
        };
        let mut e = Estimator::new(&config, &QuadrotorParams::default()).unwrap();
        let input = EstimatorInput {
            thrust_n: 9.0,
            ..Default::default()
        };
        assert_eq!(e.update(&input), 0.07);
        e.reset(0.02, &input);
        assert_eq!(e.update(&input), 0.02);
        assert_eq!(e.kind(), Some(EstimatorKind::None));
    }

    /// Open-loop plant with constant thrust `(m + share·Δm) g`, level, yawing slowly, and
    /// the estimator sampled every 50 steps.
    fn estimate_in_open_loop(
        config: &EstimatorConfig,
        payload_kg: f64,
        share: f64,
        seconds: f64,
    ) -> f64 {
        let params = QuadrotorParams::default();
        let total = params.mass_kg + payload_kg;
        let mut e = Estimator::new(config, &params).unwrap();
        let cmd = ActuatorCommand {
            thrust_n: (params.mass_kg + share * payload_kg) * params.gravity_m_s2,
            torque_body_nm: DVec3::new(0.0, 0.0, 0.002),
        };
        let mut s = QuadState::at_rest(DVec3::new(0.0, 0.0, -1000.0));
        let steps = (seconds / 0.001) as usize;
        let mut est = 0.0;
        for k in 0..steps {
            s = step(&params, total, &s, &cmd, &Disturbance::default(), 0.001);
            if k % 50 == 49 {
                est = e.update(&EstimatorInput::from_state(&s));
            }
        }
        est
    }

    const ALL: [(EstimatorKind, u8); 3] = [
        (EstimatorKind::Momentum, 1),
        (EstimatorKind::Momentum, 3),
        (EstimatorKind::Ekf, 1),
    ];

    #[test]
    fn every_estimator_finds_a_held_payload() {
        for (kind, order) in ALL {
            let config = EstimatorConfig {
                kind,
                order,
                ..Default::default()
            };
            let est = estimate_in_open_loop(&config, 0.12, 1.0, 12.0);
            assert!((est - 0.12).abs() < 1e-4, "{kind:?} order {order}: {est}");
        }
    }

    #[test]
    fn while_accelerating_the_compensated_readout_and_the_ekf_are_exact_and_the_reports_reads_low()
    {
        // Thrust holds 60 % of the payload: the vehicle accelerates down with
        // a = 0.4 Δm g / (m + Δm). The wrench observer sees f_z = Δm (g − a): the report's
        // Δm = f_z / g reads low by the factor (1 − a/g); the acceleration-compensated read-out
        // and the EKF (which models the acceleration) find Δm.
        let (m, dm, g) = (0.3, 0.12, 9.81);
        let a = 0.4 * dm * g / (m + dm);
        for (kind, order) in ALL {
            for readout in [MassReadout::AccelerationCompensated, MassReadout::Weight] {
                let mut config = EstimatorConfig {
                    kind,
                    order,
                    ..Default::default()
                };
                config.momentum.readout = readout;
                let est = estimate_in_open_loop(&config, dm, 0.6, 12.0);
                let expected = if kind == EstimatorKind::Momentum && readout == MassReadout::Weight
                {
                    dm * (1.0 - a / g)
                } else {
                    dm
                };
                assert!(
                    (est - expected).abs() < 1e-3,
                    "{kind:?} order {order} {readout:?}: {est} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn reset_to_the_true_payload_starts_without_a_transient() {
        let params = QuadrotorParams::default();
        for kind in [EstimatorKind::Momentum, EstimatorKind::Ekf] {
            for order in [1, 3] {
                let config = EstimatorConfig {
                    kind,
                    order,
                    ..Default::default()
                };
                let mut e = Estimator::new(&config, &params).unwrap();
                let payload = 0.1;
                let total = params.mass_kg + payload;
                // Hover with the right thrust, yawing slowly, tilted a little.
                let mut s = QuadState {
                    attitude_rpy: DVec3::new(0.0, 0.0, 0.3),
                    ..QuadState::hovering(DVec3::new(0.0, 0.0, -10.0), total, params.gravity_m_s2)
                };
                e.reset(payload, &EstimatorInput::from_state(&s));
                let cmd = ActuatorCommand {
                    thrust_n: total * params.gravity_m_s2,
                    ..Default::default()
                };
                let mut worst: f64 = 0.0;
                for k in 0..5000 {
                    s = step(&params, total, &s, &cmd, &Disturbance::default(), 0.001);
                    if k % 50 == 49 {
                        worst =
                            worst.max((e.update(&EstimatorInput::from_state(&s)) - payload).abs());
                    }
                }
                assert!(worst < 1e-9, "{kind:?} order {order}: {worst}");
            }
        }
    }

    /// A user's estimator: counts its updates, reports their number as kilograms.
    #[derive(Debug, Clone, Default)]
    struct Counting {
        updates: u32,
        reset_to: Option<f64>,
    }

    impl MassEstimator for Counting {
        fn update(&mut self, _input: &EstimatorInput) -> f64 {
            self.updates += 1;
            self.payload_mass_kg()
        }
        fn payload_mass_kg(&self) -> f64 {
            self.reset_to.unwrap_or(0.0) + f64::from(self.updates)
        }
        fn reset(&mut self, payload_mass_kg: f64, _input: &EstimatorInput) {
            (self.updates, self.reset_to) = (0, Some(payload_mass_kg));
        }
    }

    #[test]
    fn a_custom_estimator_is_delegated_to_and_its_clone_is_its_own() {
        let input = EstimatorInput::from_state(&QuadState::at_rest(DVec3::ZERO));
        let mut e = Estimator::custom(Counting::default());
        assert_eq!((e.kind(), e.choice()), (None, None));
        assert_eq!(e.update(&input), 1.0);
        let mut copy = e.clone();
        assert_eq!(copy.update(&input), 2.0);
        assert_eq!(e.payload_mass_kg(), 1.0, "the clone has its own state");
        e.reset(0.25, &input);
        assert_eq!((e.payload_mass_kg(), copy.payload_mass_kg()), (0.25, 2.0));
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
