//! The estimator a UAV runs: one of the built-in three, chosen by configuration, or a user's
//! own through [`UserEstimator`].

use glam::DVec3;

use super::ekf::MassEkf;
use super::momentum::MomentumObserver;
use super::{EstimatorChoice, EstimatorConfig, EstimatorInput, EstimatorKind, MassEstimator};
use crate::dynamics::{ConfigError, QuadrotorParams};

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
    use crate::dynamics::{ActuatorCommand, Disturbance, QuadState, step};
    use crate::estimate::MassReadout;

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
}
