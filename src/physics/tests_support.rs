//! A load resting on a support under a taut cable: held still as by an infinite mass, so the
//! cable pulls its vehicle as an anchor would, until the caller lifts it off.

use super::fixtures::{DT, G, load, pair, vehicle};
use super::{CableMode, Motion};
use crate::DVec3;
use crate::dynamics::{ActuatorCommand, Disturbance};

const M_Q: f64 = 0.3;
const M_L: f64 = 0.1;

/// A level vehicle (attitude locked) 1 m above a supported load on a 1 m cable, its rotors
/// delivering `thrust_n` from the start.
fn anchored(thrust_n: f64) -> super::BodySet {
    let mut v = vehicle(M_Q, DVec3::new(0.0, 0.0, -1.0), Motion::AttitudeLocked);
    v.state.thrust_n = thrust_n;
    let mut set = pair(v, load(M_L, DVec3::ZERO, DVec3::ZERO), 1.0);
    set.set_load_supported(0, true);
    let command = ActuatorCommand {
        thrust_n,
        torque_body_nm: DVec3::ZERO,
    };
    set.set_command(0, command, Disturbance::default());
    set
}

#[test]
fn a_supported_load_anchors_its_cable_the_tension_is_the_thrust_above_the_vehicle_s_weight() {
    let extra_n = 0.5;
    let mut set = anchored(M_Q * G + extra_n);
    for _ in 0..1000 {
        set.step(DT);
        let s = set.status()[0];
        assert_eq!(s.mode, CableMode::Taut);
        assert!((s.tension_n - extra_n).abs() < 1e-9, "{}", s.tension_n);
    }
    // Neither body moved: the vehicle hangs on the anchored cable.
    assert!(set.vehicles()[0].state.velocity_ned.length() < 1e-9);
    assert_eq!(set.loads()[0].position_ned, DVec3::ZERO);
    assert_eq!(set.loads()[0].velocity_ned, DVec3::ZERO);
    // The supported load is no moving body.
    assert!((set.momentum_ned() - set.vehicles()[0].state.velocity_ned * M_Q).length() < 1e-15);
}

#[test]
fn below_the_vehicle_s_weight_the_cable_goes_slack_over_a_supported_load() {
    let mut set = anchored(M_Q * G - 0.3);
    set.step(DT);
    assert_eq!(set.status()[0].mode, CableMode::Slack);
    for _ in 0..100 {
        set.step(DT);
    }
    // It sinks towards the load at g − f/m_Q = 1 m/s² over 101 steps, the load unmoved.
    let sink_m_s2 = G - (M_Q * G - 0.3) / M_Q;
    let v = set.vehicles()[0].state.velocity_ned.z;
    assert!((v - sink_m_s2 * 0.101).abs() < 1e-9, "{v}");
    assert_eq!(set.loads()[0].position_ned, DVec3::ZERO);
}

#[test]
fn lifted_off_the_pair_climbs_together_at_the_thrust_s_excess_over_both_weights() {
    let extra_n = 0.2;
    let mut set = anchored((M_Q + M_L) * G + extra_n);
    set.step(DT);
    // Pulling more than the load's weight: the caller lifts it off.
    assert!(set.status()[0].tension_n > M_L * G);
    set.set_load_supported(0, false);
    for _ in 0..1000 {
        set.step(DT);
    }
    let a = extra_n / (M_Q + M_L);
    let load_v = set.loads()[0].velocity_ned.z;
    // Up is −z; 1 s of the common acceleration.
    assert!((load_v + a * 1.0).abs() < 1e-6, "{load_v} vs {}", -a);
    let t = set.status()[0].tension_n;
    assert!((t - M_L * (G + a)).abs() < 1e-9, "{t}");
}
