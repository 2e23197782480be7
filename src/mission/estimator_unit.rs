//! The mass estimator on board one UAV (wraps [`crate::estimate::Estimator`]).
//!
//! It samples every `estimator_every_ticks` ticks (the report's Ts = 0.05 s) and hands the
//! payload estimate to the UAV's next tick. Mass inheritance (the article's
//! `m_est_uav2 = m_est_uav1`) arrives by radio as [`RadioBody::InheritMass`]; it is kept
//! pending and applied, by resetting the estimator, at the sample where the UAV is first seen
//! attached, or at once if the UAV is already attached when it arrives; a later attach (a
//! retried mid-air grip) resets it to the inherited mass again.

use std::collections::BTreeSet;

use glam::DVec3;
use serde::Serialize;

use crate::dynamics::QuadrotorParams;
use crate::estimate::{Estimator, EstimatorConfig, EstimatorInput, MassEstimator};

use super::MissionError;
use super::protocol::{RadioBody, RadioMessage};

/// What the UAV hands its estimator at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimatorSample {
    /// Tick whose end is the sample instant.
    pub k: u64,
    /// Sample time [s].
    pub time_s: f64,
    /// The gripper holds the payload.
    pub attached: bool,
    /// Measured state and commanded wrench.
    #[serde(skip)]
    pub input: EstimatorInput,
}

/// What an estimator hands its UAV after a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OnboardEstimate {
    /// Payload-mass estimate for the controller [kg].
    pub payload_mass_kg: f64,
    /// The last handover whose inherited mass the estimator holds (pending or applied).
    pub inherited_handover: Option<usize>,
    /// Estimated horizontal disturbance force, world NED [N] (zero if the estimator does
    /// not estimate one); the controller's feed-forward, when enabled.
    pub disturbance_force_ned: DVec3,
}

/// One UAV's estimator.
#[derive(Debug, Clone)]
pub struct EstimatorUnit {
    uav: usize,
    estimator: Estimator,
    pending: Option<(usize, f64)>,
    applied: BTreeSet<usize>,
    attached: bool,
    last_input: Option<EstimatorInput>,
    inherited_kg: Option<f64>,
    /// After a restart: the estimate to resume from, applied (by a reset) at the first sample.
    resume_kg: Option<f64>,
}

impl EstimatorUnit {
    /// The estimator of UAV `uav`.
    pub fn new(
        uav: usize,
        config: &EstimatorConfig,
        params: &QuadrotorParams,
    ) -> Result<EstimatorUnit, MissionError> {
        let estimator =
            Estimator::new(config, params).map_err(|e| MissionError::InvalidConfig {
                field: "estimator",
                problem: e.to_string(),
            })?;
        Ok(EstimatorUnit::with_estimator(uav, estimator))
    }

    /// UAV `uav`'s estimator running `estimator` (a user's own, through
    /// [`Estimator::custom`], or a built-in one built in code).
    pub fn with_estimator(uav: usize, estimator: Estimator) -> EstimatorUnit {
        EstimatorUnit {
            uav,
            estimator,
            pending: None,
            applied: BTreeSet::new(),
            attached: false,
            last_input: None,
            inherited_kg: None,
            resume_kg: None,
        }
    }

    /// UAV index.
    pub fn uav(&self) -> usize {
        self.uav
    }

    /// Current payload estimate [kg].
    pub fn payload_mass_kg(&self) -> f64 {
        self.resume_kg
            .unwrap_or_else(|| self.estimator.payload_mass_kg())
    }

    /// The estimator after a crash and restart: `fresh` (as built at the start, no state of
    /// the crashed one) resuming from `last`, the last estimate its UAV received. It gives
    /// `last`'s mass until its first sample, where it resets to it (as an inheritance does),
    /// and it counts `last`'s inheritance receipt as applied, so a resent `InheritMass` does
    /// not reset it again.
    pub fn restarted(fresh: &EstimatorUnit, last: OnboardEstimate) -> EstimatorUnit {
        let mut unit = fresh.clone();
        unit.resume_kg = Some(last.payload_mass_kg);
        if let Some(h) = last.inherited_handover {
            unit.applied.extend(0..=h);
        }
        unit
    }

    /// The last handover whose inherited mass this estimator holds, pending or applied (the
    /// receipt its UAV's telemetry carries).
    pub fn inherited_handover(&self) -> Option<usize> {
        let pending = self.pending.map(|(h, _)| h);
        pending.max(self.applied.last().copied())
    }

    /// The last mass this estimator inherited [kg].
    pub fn inherited_kg(&self) -> Option<f64> {
        self.inherited_kg
    }

    /// Queues an inherited mass for `handover` (ignored if that handover's was already applied).
    pub fn inherit(&mut self, handover: usize, payload_mass_kg: f64) {
        if self.applied.contains(&handover) || self.pending.is_some() {
            return;
        }
        self.pending = Some((handover, payload_mass_kg));
        if self.attached
            && let Some(input) = self.last_input
        {
            self.apply_pending(&input);
        }
    }

    fn apply_pending(&mut self, input: &EstimatorInput) {
        if let Some((handover, kg)) = self.pending.take() {
            self.estimator.reset(kg, input);
            self.applied.insert(handover);
            self.inherited_kg = Some(kg);
        }
    }

    /// Runs the estimator on one sample; returns the payload estimate [kg].
    pub fn sample(&mut self, sample: &EstimatorSample) -> f64 {
        if let Some(kg) = self.resume_kg.take() {
            self.attached = sample.attached;
            self.last_input = Some(sample.input);
            self.estimator.reset(kg, &sample.input);
            // An inheritance that came in since the restart wins over the resumed value.
            if self.attached && self.pending.is_some() {
                self.apply_pending(&sample.input);
            }
            return self.estimator.payload_mass_kg();
        }
        let attach_edge = sample.attached && !self.attached;
        self.attached = sample.attached;
        self.last_input = Some(sample.input);
        if attach_edge && self.pending.is_some() {
            self.apply_pending(&sample.input);
            return self.estimator.payload_mass_kg();
        }
        // A grip again after letting go (a retried mid-air handover) starts from the inherited
        // mass again, not from what the estimator made of the empty gripper in between.
        if attach_edge && let Some(kg) = self.inherited_kg {
            self.estimator.reset(kg, &sample.input);
            return self.estimator.payload_mass_kg();
        }
        self.estimator.update(&sample.input)
    }

    /// One lockstep step: radio messages first (in delivery order), then the sample if due.
    /// Returns what the UAV's next tick gets: the estimate and the inheritance receipt.
    pub fn step(
        &mut self,
        inbox: &[RadioMessage],
        sample: Option<&EstimatorSample>,
    ) -> OnboardEstimate {
        for m in inbox {
            if let RadioBody::InheritMass {
                handover,
                payload_mass_kg,
            } = m.body
            {
                self.inherit(handover, payload_mass_kg);
            }
        }
        match sample {
            // The sample is taken first (explicit fields are evaluated before the `..` base),
            // and its own return value is the mass: a user's estimator answers there.
            Some(s) => OnboardEstimate {
                payload_mass_kg: self.sample(s),
                ..self.estimate()
            },
            None => self.estimate(),
        }
    }

    /// What the UAV gets now: the estimate, the inheritance receipt and the disturbance force.
    pub fn estimate(&self) -> OnboardEstimate {
        OnboardEstimate {
            payload_mass_kg: self.payload_mass_kg(),
            inherited_handover: self.inherited_handover(),
            disturbance_force_ned: self.estimator.disturbance_force_ned(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::QuadState;

    /// A sample at tick `k` of a UAV hovering with `payload_kg` more than it believes (the
    /// thrust holds vehicle and payload), gripper `attached`.
    fn sample(
        k: u64,
        params: &QuadrotorParams,
        payload_kg: f64,
        attached: bool,
    ) -> EstimatorSample {
        let mut state = QuadState::hovering(DVec3::ZERO, params.mass_kg, params.gravity_m_s2);
        state.thrust_n = (params.mass_kg + payload_kg) * params.gravity_m_s2;
        EstimatorSample {
            k,
            time_s: 0.05 * (k + 1) as f64,
            attached,
            input: EstimatorInput::from_state(&state),
        }
    }

    /// A receiver that lets go after an inheritance and grips again (a retried mid-air
    /// handover) starts from the inherited mass again at the new grip, not from what it made
    /// of the empty gripper in between; without an inheritance the estimate just runs on.
    #[test]
    fn a_grip_again_after_letting_go_restarts_from_the_inherited_mass() {
        let params = QuadrotorParams::default();
        let config = EstimatorConfig::default();
        let mut unit = EstimatorUnit::new(1, &config, &params).expect("valid");
        let mut plain = unit.clone();
        unit.inherit(0, 0.1);
        let mut k = 0;
        let mut run = |unit: &mut EstimatorUnit, kg: f64, attached: bool, ticks: u64| {
            let mut last = 0.0;
            for _ in 0..ticks {
                last = unit.sample(&sample(k, &params, kg, attached));
                k += 1;
            }
            last
        };
        assert_eq!(run(&mut unit, 0.1, true, 1), 0.1, "applied at the grip");
        run(&mut unit, 0.1, true, 20);
        let empty = run(&mut unit, 0.0, false, 200);
        assert!(
            empty < 0.01,
            "the empty gripper is estimated near 0: {empty}"
        );
        assert_eq!(
            run(&mut unit, 0.1, true, 1),
            0.1,
            "the grip again restarts at it"
        );
        run(&mut plain, 0.0, false, 200);
        let regrip = run(&mut plain, 0.1, true, 1);
        assert!(regrip < 0.01, "nothing inherited: no reset ({regrip})");
    }
}
