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
    /// That inheritance: its mass and whether the estimator has applied it yet (what an
    /// estimator restarted after a crash needs to hold it again).
    pub held: Option<HeldInheritance>,
    /// Estimated horizontal disturbance force, world NED [N] (zero if the estimator does
    /// not estimate one); the controller's feed-forward, when enabled.
    pub disturbance_force_ned: DVec3,
}

/// An inherited mass as an estimator holds it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeldInheritance {
    /// The handover it came with (0-based).
    pub handover: usize,
    /// The giver's estimate [kg].
    pub payload_mass_kg: f64,
    /// Applied (the estimator was reset to it at its UAV's grip); else pending until then.
    pub applied: bool,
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
    /// `last`'s mass until its first sample, where it resets to it (as an inheritance does).
    /// It holds `last`'s inheritance again: one not yet applied stays pending (applied at the
    /// grip, as without the crash), one applied counts as applied (a resent `InheritMass`
    /// does not reset it again, a grip after letting go resets to it).
    pub fn restarted(fresh: &EstimatorUnit, last: OnboardEstimate) -> EstimatorUnit {
        let mut unit = fresh.clone();
        unit.resume_kg = Some(last.payload_mass_kg);
        if let Some(h) = last.inherited_handover {
            unit.applied.extend(0..h);
            match last.held {
                Some(held) if held.handover == h && !held.applied => {
                    unit.pending = Some((h, held.payload_mass_kg));
                }
                Some(held) if held.handover == h => {
                    unit.applied.insert(h);
                    unit.inherited_kg = Some(held.payload_mass_kg);
                }
                // A receipt without its mass: counted as applied, so resends do not reset.
                _ => {
                    unit.applied.insert(h);
                }
            }
        }
        unit
    }

    /// The inheritance this estimator holds, pending or applied.
    fn held(&self) -> Option<HeldInheritance> {
        match self.pending {
            Some((handover, payload_mass_kg)) => Some(HeldInheritance {
                handover,
                payload_mass_kg,
                applied: false,
            }),
            None => {
                self.applied
                    .last()
                    .zip(self.inherited_kg)
                    .map(|(&handover, payload_mass_kg)| HeldInheritance {
                        handover,
                        payload_mass_kg,
                        applied: true,
                    })
            }
        }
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
            held: self.held(),
            disturbance_force_ned: self.estimator.disturbance_force_ned(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::QuadState;
    use crate::mission::protocol::Endpoint;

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

    /// A restart keeps what the estimator held: an inheritance not yet applied is applied at
    /// the grip, one applied is not applied again by a resend but is the start of a grip
    /// after letting go; the receipt stays the same.
    #[test]
    fn a_restarted_estimator_holds_its_inheritance_again() {
        let params = QuadrotorParams::default();
        let config = EstimatorConfig::default();
        let fresh = EstimatorUnit::new(1, &config, &params).expect("valid");
        let inherit = |unit: &mut EstimatorUnit, kg: f64| {
            unit.step(
                &[RadioMessage {
                    from: Endpoint::Coordinator,
                    to: Endpoint::Estimator(1),
                    sent_tick: 0,
                    body: RadioBody::InheritMass {
                        handover: 0,
                        payload_mass_kg: kg,
                    },
                }],
                None,
            )
        };

        // Pending: crashed before the grip.
        let mut unit = fresh.clone();
        let last = inherit(&mut unit, 0.1);
        assert_eq!(
            last.held,
            Some(HeldInheritance {
                handover: 0,
                payload_mass_kg: 0.1,
                applied: false
            })
        );
        let mut restarted = EstimatorUnit::restarted(&fresh, last);
        assert_eq!(restarted.inherited_handover(), Some(0), "the same receipt");
        restarted.sample(&sample(0, &params, 0.0, false));
        assert_eq!(
            restarted.sample(&sample(1, &params, 0.1, true)),
            0.1,
            "applied at the grip"
        );

        // Applied: crashed while carrying.
        let mut unit = fresh.clone();
        inherit(&mut unit, 0.1);
        unit.sample(&sample(0, &params, 0.1, true));
        for k in 1..40 {
            unit.sample(&sample(k, &params, 0.12, true));
        }
        let last = unit.estimate();
        assert!(last.held.is_some_and(|h| h.applied));
        let mut restarted = EstimatorUnit::restarted(&fresh, last);
        let resumed = restarted.sample(&sample(40, &params, 0.12, true));
        assert_eq!(
            resumed, last.payload_mass_kg,
            "resumes from the last estimate"
        );
        inherit(&mut restarted, 0.1);
        let after_resend = restarted.sample(&sample(41, &params, 0.12, true));
        assert_ne!(after_resend, 0.1, "a resend does not reset it");
        for k in 42..200 {
            restarted.sample(&sample(k, &params, 0.0, false));
        }
        assert_eq!(
            restarted.sample(&sample(200, &params, 0.1, true)),
            0.1,
            "a grip after letting go starts from the inherited mass"
        );
    }
}
