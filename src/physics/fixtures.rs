//! Builders shared by the physics tests.

use super::{BodySet, Cable, Motion, PointLoad, Vehicle};
use crate::DVec3;
use crate::dynamics::{QuadState, QuadrotorParams};

pub(super) const G: f64 = 9.81;
pub(super) const DT: f64 = 0.001;

pub(super) fn vehicle(mass_kg: f64, position_ned: DVec3, motion: Motion) -> Vehicle {
    Vehicle {
        params: QuadrotorParams {
            mass_kg,
            gravity_m_s2: G,
            ..QuadrotorParams::default()
        },
        state: QuadState::at_rest(position_ned),
        motion,
    }
}

pub(super) fn load(mass_kg: f64, position_ned: DVec3, velocity_ned: DVec3) -> PointLoad {
    PointLoad {
        mass_kg,
        position_ned,
        velocity_ned,
    }
}

/// One vehicle, one load, one cable of `length_m`.
pub(super) fn pair(vehicle: Vehicle, load: PointLoad, length_m: f64) -> BodySet {
    let cable = Cable {
        vehicle: 0,
        load: 0,
        length_m,
    };
    BodySet::new(G, vec![vehicle], vec![load], vec![cable]).expect("a valid set")
}

/// The load's position relative to vehicle 0 [m].
pub(super) fn relative(set: &BodySet) -> DVec3 {
    set.loads()[0].position_ned - set.vehicles()[0].state.position_ned
}

/// Times [s] at which `signal` crosses zero upwards, linearly interpolated between steps,
/// over `steps` steps of [`DT`] (the set stepped between samples).
pub(super) fn upward_crossings(
    set: &mut BodySet,
    steps: usize,
    signal: impl Fn(&BodySet) -> f64,
) -> Vec<f64> {
    let mut crossings = Vec::new();
    let mut previous = signal(set);
    for k in 1..=steps {
        set.step(DT);
        let now = signal(set);
        if previous < 0.0 && now >= 0.0 {
            let t_prev = (k - 1) as f64 * DT;
            crossings.push(t_prev + DT * previous / (previous - now));
        }
        previous = now;
    }
    crossings
}

/// Mean period [s] over the crossings (first to last).
pub(super) fn mean_period(crossings: &[f64]) -> f64 {
    assert!(crossings.len() >= 2, "too few crossings: {crossings:?}");
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}
