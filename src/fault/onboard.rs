//! The faults on board one UAV: wind on its plant, lost thrust, noisy sensors, a stuck
//! gripper, silence. [`OnboardFaults::is_empty`] lets a UAV without faults run exactly the
//! code it always ran.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{Fault, FaultKind, GripperFailure, SensorSpec, WindModel, Window, fault_rng};
use crate::DVec3;
use crate::dynamics::QuadState;

/// One UAV's faults, each with its window (and its random stream where it draws).
#[derive(Debug, Clone, Default)]
pub struct OnboardFaults {
    winds: Vec<(Window, WindModel)>,
    thrust_losses: Vec<(Window, f64)>,
    sensors: Vec<(Window, SensorSpec, ChaCha8Rng)>,
    grippers: Vec<(Window, GripperFailure)>,
    silences: Vec<Window>,
}

impl OnboardFaults {
    /// The faults of `faults` that act on board UAV `uav`, with streams from `seed`.
    pub fn for_uav(faults: &[Fault], uav: usize, seed: u64) -> OnboardFaults {
        let mut out = OnboardFaults::default();
        for (index, f) in faults.iter().enumerate() {
            out.add(index, f, uav, seed);
        }
        out
    }

    /// Adds fault `f` (index `index` in the mission's fault list, which keys its random
    /// stream) if it acts on board UAV `uav`; the faults already there keep their state and
    /// streams. Returns whether it acts here.
    pub fn add(&mut self, index: usize, f: &Fault, uav: usize, seed: u64) -> bool {
        if !f.kind.acts_on_board(uav) {
            return false;
        }
        let w = f.window;
        match f.kind {
            FaultKind::Wind { wind, .. } => self.winds.push((
                w,
                WindModel::new(wind, w.start_s, fault_rng(seed, index, uav)),
            )),
            FaultKind::ThrustLoss { fraction, .. } => self.thrust_losses.push((w, fraction)),
            FaultKind::Sensor { sensor, .. } => {
                self.sensors.push((w, sensor, fault_rng(seed, index, uav)))
            }
            FaultKind::Gripper { fails, .. } => self.grippers.push((w, fails)),
            FaultKind::Silent { .. } => self.silences.push(w),
            _ => return false,
        }
        true
    }

    /// No fault acts on this UAV at any time.
    pub fn is_empty(&self) -> bool {
        self.winds.is_empty()
            && self.thrust_losses.is_empty()
            && self.sensors.is_empty()
            && self.grippers.is_empty()
            && self.silences.is_empty()
    }

    /// The wind's drag force on a UAV moving at `velocity_ned` over the physics step that
    /// starts at `t_s` (advancing the turbulence by `dt_s`) [N].
    pub fn wind_force_ned(&mut self, t_s: f64, dt_s: f64, velocity_ned: DVec3) -> DVec3 {
        self.wind_force_and_air_ned(t_s, dt_s, velocity_ned).0
    }

    /// [`OnboardFaults::wind_force_ned`] and the air's velocity there, the winds that act
    /// summed, world NED [N], [m/s] (what a load hanging from the UAV flies in; `None` when
    /// no wind acts: drag is a wind fault's, as on the UAV's airframe).
    pub fn wind_force_and_air_ned(
        &mut self,
        t_s: f64,
        dt_s: f64,
        velocity_ned: DVec3,
    ) -> (DVec3, Option<DVec3>) {
        let (mut force, mut air) = (DVec3::ZERO, None);
        for (w, model) in &mut self.winds {
            if w.contains(t_s) {
                let wind = model.velocity_ned(t_s, dt_s);
                force += model.drag_force_ned(wind, velocity_ned);
                air = Some(air.unwrap_or(DVec3::ZERO) + wind);
            }
        }
        (force, air)
    }

    /// Share of the commanded thrust and torque the rotors deliver at `t_s`, in `[0, 1]`.
    pub fn effectiveness(&self, t_s: f64) -> f64 {
        let lost: f64 = self
            .thrust_losses
            .iter()
            .filter(|(w, _)| w.contains(t_s))
            .map(|(_, f)| f)
            .sum();
        (1.0 - lost).clamp(0.0, 1.0)
    }

    /// Whether a sensor fault acts at `t_s`.
    pub fn sensing_faulty(&self, t_s: f64) -> bool {
        self.sensors.iter().any(|(w, ..)| w.contains(t_s))
    }

    /// What the UAV measures of `truth` at `t_s` (draws fresh noise).
    pub fn measure(&mut self, t_s: f64, truth: &QuadState) -> QuadState {
        let mut m = *truth;
        for (w, s, rng) in &mut self.sensors {
            if !w.contains(t_s) {
                continue;
            }
            let mut n3 = |sigma: f64| {
                let mut n = || -> f64 { StandardNormal.sample(&mut *rng) };
                DVec3::new(n(), n(), n()) * sigma
            };
            m.position_ned += s.position_bias_ned_m + n3(s.position_m);
            m.velocity_ned += s.velocity_bias_ned_m_s + n3(s.velocity_m_s);
            m.attitude_rpy += s.attitude_bias_rad + n3(s.attitude_rad);
        }
        m
    }

    /// Whether the gripper ignores a `command` (close or open) at `t_s`.
    pub fn gripper_fails(&self, t_s: f64, command: GripperFailure) -> bool {
        self.grippers
            .iter()
            .any(|(w, f)| *f == command && w.contains(t_s))
    }

    /// Whether the UAV is silent at `t_s`.
    pub fn silent(&self, t_s: f64) -> bool {
        self.silences.iter().any(|w| w.contains(t_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(kind: FaultKind, start_s: f64, end_s: f64) -> Fault {
        Fault {
            window: Window { start_s, end_s },
            kind,
        }
    }

    #[test]
    fn only_the_targeted_uavs_faults_act_on_board_and_only_in_their_window() {
        let faults = [
            fault(
                FaultKind::ThrustLoss {
                    uav: 1,
                    fraction: 0.25,
                },
                5.0,
                10.0,
            ),
            fault(FaultKind::Blackout { link: None }, 0.0, 100.0),
            fault(
                FaultKind::Gripper {
                    uav: 0,
                    fails: GripperFailure::Open,
                },
                0.0,
                1.0,
            ),
        ];
        let u0 = OnboardFaults::for_uav(&faults, 0, 1);
        let u1 = OnboardFaults::for_uav(&faults, 1, 1);
        assert!(!u0.is_empty() && !u1.is_empty());
        assert!(OnboardFaults::for_uav(&faults, 2, 1).is_empty());
        assert_eq!(u1.effectiveness(4.9), 1.0);
        assert_eq!(u1.effectiveness(5.0), 0.75);
        assert_eq!(u1.effectiveness(10.0), 1.0);
        assert_eq!(u0.effectiveness(7.0), 1.0);
        assert!(u0.gripper_fails(0.5, GripperFailure::Open));
        assert!(!u0.gripper_fails(0.5, GripperFailure::Close));
        assert!(!u0.gripper_fails(1.0, GripperFailure::Open));
    }

    #[test]
    fn a_sensor_fault_adds_its_bias_and_noise_of_its_sigma() {
        let spec = SensorSpec {
            position_m: 0.02,
            position_bias_ned_m: DVec3::new(0.1, 0.0, 0.0),
            ..Default::default()
        };
        let faults = [fault(
            FaultKind::Sensor {
                uav: None,
                sensor: spec,
            },
            0.0,
            f64::INFINITY,
        )];
        let mut f = OnboardFaults::for_uav(&faults, 0, 9);
        let truth = QuadState::hovering(DVec3::ZERO, 0.3, 9.81);
        let n = 20_000;
        let errs: Vec<DVec3> = (0..n)
            .map(|_| f.measure(1.0, &truth).position_ned - truth.position_ned)
            .collect();
        let mean = errs.iter().copied().sum::<DVec3>() / n as f64;
        let sd_y = (errs.iter().map(|e| (e.y - mean.y).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!((mean.x - 0.1).abs() < 1e-3, "{mean}");
        assert!(mean.y.abs() < 1e-3);
        assert!((sd_y - 0.02).abs() < 5e-4, "{sd_y}");
        // Velocity and attitude untouched.
        let m = f.measure(1.0, &truth);
        assert_eq!(m.velocity_ned, truth.velocity_ned);
        assert_eq!(m.attitude_rpy, truth.attitude_rpy);
    }
}
