//! Swing damping on board (`[control.swing_damping]`, issue 30 "Flying it"): while the load
//! hangs in the air on its cable, the UAV's reference gets the cable-angle feedback of
//! [`crate::control::swing`] (`δp̈ = k_s ḋ + k_d d` per horizontal axis), which the position
//! PD passes into its commanded acceleration.
//!
//! **What it measures.** The load's offset and relative velocity from the world's state after
//! the last physics step (1 ms old): an ideal cable-angle sensor (no noise, no delay; a
//! sensor fault on the UAV's own state does not touch it).
//!
//! **The gains** are [`SwingDamper::tuned`] for the vehicle, its PD, the cable, and the
//! payload mass its software estimates, not the true one (the mass is unknown to the UAV);
//! tuned again when the estimate has moved by more than [`RETUNE_FRACTION`] of the one tuned
//! for (about ten tunings while an estimate converges from zero), or fixed by
//! `swing_damping.gains`.

use glam::DVec3;

use super::HookedLoad;
use crate::control::swing::{
    HOLDING_MAX_SPEED_M_S, SwingDamper, SwingDampingConfig, SwingDampingFigures, SwingDampingWhen,
    SwingMeasurement, SwingPlant,
};
use crate::control::{ControlGains, ControllerConfig};
use crate::dynamics::{QuadState, QuadrotorParams};
use crate::trajectory::ReferenceSample;

/// Tune again once the payload estimate has moved by more than this fraction of the one the
/// gains were tuned for (or by more than [`RETUNE_MIN_KG`]).
pub const RETUNE_FRACTION: f64 = 0.1;
/// The smallest change of the payload estimate that tunes again [kg].
pub const RETUNE_MIN_KG: f64 = 0.005;

/// A vehicle's swing damping: its settings and the damper tuned for the last estimate.
#[derive(Debug, Clone)]
pub(super) struct OnboardSwingDamping {
    config: SwingDampingConfig,
    gains: ControlGains,
    vehicle_kg: f64,
    gravity_m_s2: f64,
    cable_m: f64,
    /// The payload estimate the damper was tuned for [kg], and the damper.
    tuned: Option<(f64, SwingDamper)>,
    /// Control steps at which it acted, and tunings (deterministic counters).
    pub acted_steps: u64,
    pub tunings: u64,
}

impl OnboardSwingDamping {
    /// What it did so far.
    pub fn figures(&self) -> SwingDampingFigures {
        SwingDampingFigures {
            when: self.config.when,
            acted_steps: self.acted_steps,
            tunings: self.tunings,
        }
    }
}

impl OnboardSwingDamping {
    /// The damping `control` asks for on a vehicle of `params` carrying on a cable of
    /// `cable_m` [m]; `None` when it is off or the payload is gripped rigidly.
    pub fn new(
        control: &ControllerConfig,
        params: &QuadrotorParams,
        cable_m: Option<f64>,
    ) -> Option<OnboardSwingDamping> {
        let cable_m = cable_m?;
        control
            .swing_damping
            .enabled
            .then_some(OnboardSwingDamping {
                config: control.swing_damping,
                gains: control.gains,
                vehicle_kg: params.mass_kg,
                gravity_m_s2: params.gravity_m_s2,
                cable_m,
                tuned: None,
                acted_steps: 0,
                tunings: 0,
            })
    }

    /// `reference` with the damping added, for a vehicle in `state` whose load is `load`
    /// and whose software estimates the payload at `payload_estimate_kg` [kg]; `reference`
    /// itself when the load rests, or when the damping acts only at a hold and the reference
    /// moves.
    pub fn shape(
        &mut self,
        reference: ReferenceSample,
        state: &QuadState,
        load: &HookedLoad,
        payload_estimate_kg: f64,
    ) -> ReferenceSample {
        if load.resting {
            return reference;
        }
        if self.config.when == SwingDampingWhen::Holding
            && reference.velocity_ned.truncate().length() >= HOLDING_MAX_SPEED_M_S
        {
            return reference;
        }
        let damper = self.damper_for(payload_estimate_kg.max(0.0));
        self.acted_steps += 1;
        let mut swing = SwingMeasurement::between(
            state.position_ned,
            state.velocity_ned,
            load.load_ned,
            load.load_velocity_ned,
        );
        // Only the swing about the lean the reference's own acceleration explains is fed
        // back: a pivot accelerating at `a` holds its load `L a / g` behind (level), so the
        // damper does not fight the leg's motion.
        let per_g = self.cable_m / self.gravity_m_s2;
        let lean = |v: DVec3| DVec3::new(-per_g * v.x, -per_g * v.y, 0.0);
        swing.offset_ned -= lean(reference.acceleration_ned);
        swing.rate_ned -= lean(reference.jerk_ned);
        damper.shape(&reference, &swing)
    }

    /// The damper for a payload estimate of `payload_kg`: the fixed gains, or the tuned one,
    /// tuned again when the estimate has moved enough.
    fn damper_for(&mut self, payload_kg: f64) -> SwingDamper {
        if let Some(gains) = self.config.gains {
            return SwingDamper::with_gains(gains);
        }
        if let Some((at_kg, damper)) = self.tuned {
            let moved = (payload_kg - at_kg).abs();
            if moved <= (RETUNE_FRACTION * at_kg).max(RETUNE_MIN_KG) {
                return damper;
            }
        }
        let plant = SwingPlant {
            gains: self.gains,
            vehicle_kg: self.vehicle_kg,
            load_kg: payload_kg,
            mass_estimate_kg: self.vehicle_kg + payload_kg,
            cable_m: self.cable_m,
            gravity_m_s2: self.gravity_m_s2,
        };
        // The plant is valid (positive masses and cable, checked with the scenario); a tuning
        // that fails leaves the plain controller.
        let damper = SwingDamper::tuned(&plant).unwrap_or(SwingDamper::with_gains([[0.0; 2]; 2]));
        self.tunings += 1;
        self.tuned = Some((payload_kg, damper));
        damper
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(offset_ned: DVec3, rate_ned: DVec3, resting: bool) -> HookedLoad {
        HookedLoad {
            load_ned: offset_ned,
            load_velocity_ned: rate_ned,
            resting,
            tension_n: 1.0,
            taut: true,
            team: None,
        }
    }

    fn damping(config: SwingDampingConfig) -> OnboardSwingDamping {
        let control = ControllerConfig {
            swing_damping: config,
            ..ControllerConfig::default()
        };
        let params = QuadrotorParams::default();
        OnboardSwingDamping::new(&control, &params, Some(1.0)).expect("on")
    }

    fn on(when: SwingDampingWhen, gains: Option<[[f64; 2]; 2]>) -> SwingDampingConfig {
        SwingDampingConfig {
            enabled: true,
            when,
            gains,
        }
    }

    #[test]
    fn it_is_off_by_default_and_for_a_rigid_grip() {
        let params = QuadrotorParams::default();
        assert!(
            OnboardSwingDamping::new(&ControllerConfig::default(), &params, Some(1.0)).is_none()
        );
        let control = ControllerConfig {
            swing_damping: on(SwingDampingWhen::Carrying, None),
            ..ControllerConfig::default()
        };
        assert!(OnboardSwingDamping::new(&control, &params, None).is_none());
    }

    #[test]
    fn it_adds_the_gains_times_the_measured_swing_and_nothing_on_a_resting_load() {
        let gains = [[1.5, -2.0], [0.5, 3.0]];
        let mut d = damping(on(SwingDampingWhen::Carrying, Some(gains)));
        let state = QuadState::hovering(DVec3::new(1.0, 2.0, -5.0), 1.0, 9.81);
        let reference = ReferenceSample::hold(state.position_ned);
        // The load 0.2 m north and 0.1 m west of the UAV, moving 0.3 m/s east relative to it.
        let hanging = load(DVec3::new(1.2, 1.9, -4.0), DVec3::new(0.0, 0.3, 0.0), false);
        let shaped = d.shape(reference, &state, &hanging, 0.1);
        let want = DVec3::new(-2.0 * 0.2, 0.5 * 0.3 + 3.0 * -0.1, 0.0);
        assert!(
            (shaped.acceleration_ned - want).length() < 1e-12,
            "{:?}",
            shaped.acceleration_ned
        );
        assert_eq!(shaped.position_ned, reference.position_ned);
        let resting = HookedLoad {
            resting: true,
            ..hanging
        };
        assert_eq!(d.shape(reference, &state, &resting, 0.1), reference);
        assert_eq!(d.acted_steps, 1);
    }

    #[test]
    fn at_a_hold_only_it_leaves_a_moving_reference_alone() {
        let mut d = damping(on(
            SwingDampingWhen::Holding,
            Some([[1.0, 1.0], [1.0, 1.0]]),
        ));
        let state = QuadState::hovering(DVec3::new(0.0, 0.0, -5.0), 1.0, 9.81);
        let hanging = load(DVec3::new(0.3, 0.0, -4.0), DVec3::ZERO, false);
        let mut moving = ReferenceSample::hold(state.position_ned);
        moving.velocity_ned = DVec3::new(0.0, HOLDING_MAX_SPEED_M_S, 0.0);
        assert_eq!(d.shape(moving, &state, &hanging, 0.1), moving);
        // Climbing straight up is standing still level.
        let mut climbing = moving;
        climbing.velocity_ned = DVec3::new(0.0, 0.0, -1.0);
        let shaped = d.shape(climbing, &state, &hanging, 0.1);
        assert!((shaped.acceleration_ned.x - 0.3).abs() < 1e-12);
    }

    #[test]
    fn the_tuned_gains_follow_the_estimate_and_are_tuned_again_only_when_it_moves() {
        let mut d = damping(on(SwingDampingWhen::Carrying, None));
        let state = QuadState::hovering(DVec3::new(0.0, 0.0, -5.0), 1.0, 9.81);
        let hanging = load(
            DVec3::new(0.1, 0.1, -4.0),
            DVec3::new(0.1, -0.1, 0.0),
            false,
        );
        let reference = ReferenceSample::hold(state.position_ned);
        let at = |d: &mut OnboardSwingDamping, kg: f64| d.shape(reference, &state, &hanging, kg);
        let first = at(&mut d, 0.1);
        assert_eq!(d.tunings, 1);
        // Within 10 %: the same damper.
        assert_eq!(at(&mut d, 0.109), first);
        assert_eq!(d.tunings, 1);
        // Beyond: tuned again for the new estimate, as a fresh tuning would be.
        let moved = at(&mut d, 0.3);
        assert_eq!(d.tunings, 2);
        let mut fresh = damping(on(SwingDampingWhen::Carrying, None));
        assert_eq!(at(&mut fresh, 0.3), moved);
        assert_ne!(moved, first);
    }
}
