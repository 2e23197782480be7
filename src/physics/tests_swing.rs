//! Closed-form swing tests: a pendulum from a pinned pivot and from a free, level vehicle.

use std::f64::consts::PI;

use super::fixtures::{DT, G, load, mean_period, pair, relative, upward_crossings, vehicle};
use super::{BodySet, CableMode, LoadForcing, Motion};
use crate::DVec3;
use crate::dynamics::{ActuatorCommand, Disturbance};

const PIVOT: DVec3 = DVec3::new(0.0, 0.0, -10.0);

/// A load on a cable of `length_m` from a pinned pivot, at rest `theta0_rad` off the vertical
/// (in the north–down plane).
fn pinned_pendulum(load_kg: f64, length_m: f64, theta0_rad: f64) -> BodySet {
    let offset = DVec3::new(theta0_rad.sin(), 0.0, theta0_rad.cos()) * length_m;
    pair(
        vehicle(0.3, PIVOT, Motion::Pinned),
        load(load_kg, PIVOT + offset, DVec3::ZERO),
        length_m,
    )
}

/// The period of a pendulum of amplitude `theta0` by the series
/// `T0 (1 + θ0²/16 + 11 θ0⁴/3072)`; the next term is below 1e-6 for θ0 ≤ 20°.
fn series_period(t0_s: f64, theta0_rad: f64) -> f64 {
    let t2 = theta0_rad * theta0_rad;
    t0_s * (1.0 + t2 / 16.0 + 11.0 * t2 * t2 / 3072.0)
}

#[test]
fn a_pinned_pendulum_swings_with_period_two_pi_root_l_over_g() {
    let t0 = 2.0 * PI * (1.0 / G).sqrt();
    assert!((t0 - 2.0061).abs() < 1e-4);
    let theta0 = 1f64.to_radians();
    let mut set = pinned_pendulum(0.1, 1.0, theta0);
    assert_eq!(set.status()[0].mode, CableMode::Taut);
    let crossings = upward_crossings(&mut set, 42_000, |s| relative(s).x);
    let swings = crossings.len() - 1;
    assert!(swings >= 20, "{swings} swings");
    let period = mean_period(&crossings);
    // 1° adds 1.9e-5 to the period: compare with the small-angle period at 1e-4 and with
    // the series at 1e-6.
    assert!(
        (period / t0 - 1.0).abs() < 1e-4,
        "period {period} s, T0 {t0} s"
    );
    let expected = series_period(t0, theta0);
    assert!(
        (period / expected - 1.0).abs() < 1e-6,
        "period {period} s, series {expected} s"
    );
    assert_eq!(set.capped_steps(), 0);
}

#[test]
fn at_twenty_degrees_the_period_is_the_series_value_0_77_percent_longer() {
    let t0 = 2.0 * PI * (1.0 / G).sqrt();
    let theta0 = 20f64.to_radians();
    let expected = series_period(t0, theta0);
    assert!((expected / t0 - 1.0 - 0.0077).abs() < 1e-4);
    let mut set = pinned_pendulum(0.1, 1.0, theta0);
    let crossings = upward_crossings(&mut set, 42_500, |s| relative(s).x);
    assert!(crossings.len() > 20);
    let period = mean_period(&crossings);
    assert!(
        (period / expected - 1.0).abs() < 1e-5,
        "period {period} s, series {expected} s"
    );
}

#[test]
fn a_pinned_pendulum_keeps_its_energy_to_a_millionth_over_sixty_seconds() {
    let theta0 = 20f64.to_radians();
    let mut set = pinned_pendulum(0.1, 1.0, theta0);
    let bottom_z = PIVOT.z + 1.0;
    // Swing energy above the lowest point [J]: ½ m v² + m g (z_bottom − z) in NED.
    let energy = |s: &BodySet| {
        let l = &s.loads()[0];
        0.5 * l.mass_kg * l.velocity_ned.length_squared()
            + l.mass_kg * G * (bottom_z - l.position_ned.z)
    };
    let e0 = energy(&set);
    assert!((e0 - 0.1 * G * (1.0 - theta0.cos())).abs() < 1e-15);
    let mut worst: f64 = 0.0;
    for _ in 0..60_000 {
        set.step(DT);
        worst = worst.max((energy(&set) / e0 - 1.0).abs());
        assert_eq!(set.status()[0].mode, CableMode::Taut);
        // Circular motion: T = m (v² / l + g cos θ), cos θ = (z − z_pivot) / l.
        let l = &set.loads()[0];
        let cos_theta = l.position_ned.z - PIVOT.z;
        let expected = l.mass_kg * (l.velocity_ned.length_squared() + G * cos_theta);
        let tension = set.status()[0].tension_n;
        assert!(
            (tension - expected).abs() < 1e-9,
            "tension {tension} N, expected {expected} N"
        );
    }
    assert!(worst <= 1e-6, "relative energy drift {worst}");
    let length = relative(&set).length();
    assert!((length - 1.0).abs() < 1e-12, "cable length {length} m");
}

/// A level vehicle, attitude locked, thrust at the total weight, with a load `theta0` off the
/// vertical.
fn free_pivot(vehicle_kg: f64, load_kg: f64, length_m: f64, theta0_rad: f64) -> BodySet {
    let offset = DVec3::new(theta0_rad.sin(), 0.0, theta0_rad.cos()) * length_m;
    let mut lifter = vehicle(vehicle_kg, PIVOT, Motion::AttitudeLocked);
    // Rotors already at the total weight, so the cable starts taut.
    lifter.state.thrust_n = (vehicle_kg + load_kg) * G;
    let mut set = pair(lifter, load(load_kg, PIVOT + offset, DVec3::ZERO), length_m);
    assert_eq!(set.status()[0].mode, CableMode::Taut);
    let command = ActuatorCommand {
        thrust_n: (vehicle_kg + load_kg) * G,
        torque_body_nm: DVec3::ZERO,
    };
    set.set_command(0, command, Disturbance::default());
    set
}

fn check_free_pivot_period(vehicle_kg: f64, load_kg: f64, length_m: f64, published_s: f64) {
    // ω² = (m_Q + m_L) g / (m_Q l).
    let omega = ((vehicle_kg + load_kg) * G / (vehicle_kg * length_m)).sqrt();
    let t0 = 2.0 * PI / omega;
    assert!((t0 - published_s).abs() < 1e-4, "T0 {t0} s");
    let theta0 = 1f64.to_radians();
    let mut set = free_pivot(vehicle_kg, load_kg, length_m, theta0);
    let steps = (21.5 * t0 / DT) as usize;
    // The relative motion is a pendulum of the reduced mass μ in the effective gravity
    // f / m_Q: tension μ (|ṙ|² / l + (f / m_Q) cos θ), checked at every step (the
    // projection onto the length would hide a wrong tension from the period alone).
    let mu = vehicle_kg * load_kg / (vehicle_kg + load_kg);
    let g_eff = (vehicle_kg + load_kg) * G / vehicle_kg;
    let crossings = upward_crossings(&mut set, steps, |s| {
        let r = relative(s);
        let r_dot = s.loads()[0].velocity_ned - s.vehicles()[0].state.velocity_ned;
        let expected = mu * (r_dot.length_squared() / length_m + g_eff * r.z / length_m);
        let tension = s.status()[0].tension_n;
        assert!(
            (tension - expected).abs() < 1e-9 * load_kg * G,
            "tension {tension} N, expected {expected} N"
        );
        r.x
    });
    assert!(crossings.len() > 20);
    let period = mean_period(&crossings);
    // The relative angle's amplitude stays θ0, so the same series applies.
    let expected = series_period(t0, theta0);
    assert!(
        (period / expected - 1.0).abs() < 1e-6,
        "period {period} s, expected {expected} s"
    );
    assert!((period / t0 - 1.0).abs() < 1e-4);
}

#[test]
fn a_free_pivot_swings_faster_by_the_root_of_the_mass_ratio() {
    check_free_pivot_period(0.3, 0.1, 1.0, 1.7373);
}

#[test]
fn rotortm_point_mass_case_swings_with_period_1_2538_s() {
    check_free_pivot_period(0.25, 0.07, 0.5, 1.2538);
}

#[test]
fn a_free_pivot_swing_keeps_the_centre_of_mass_in_place() {
    let mut set = free_pivot(0.3, 0.1, 1.0, 20f64.to_radians());
    let start = set.centre_of_mass_ned();
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        set.step(DT);
        let com = set.centre_of_mass_ned();
        worst = worst.max((com - start).length());
    }
    assert!(worst <= 1e-9, "centre of mass moved {worst} m");
    // And the pivot really swung (it is not a pinned pendulum in disguise).
    let pivot_moved = (set.vehicles()[0].state.position_ned - PIVOT).length();
    assert!(pivot_moved > 1e-3, "pivot moved only {pivot_moved} m");
}

#[test]
fn a_hanging_load_pulls_with_its_weight() {
    let mut set = free_pivot(0.3, 0.1, 1.0, 0.0);
    for _ in 0..1000 {
        set.step(DT);
        let tension = set.status()[0].tension_n;
        assert!((tension - 0.1 * G).abs() < 1e-12, "tension {tension} N");
    }
    assert!((set.vehicles()[0].state.position_ned - PIVOT).length() < 1e-12);
    // Pinned, the same: the pivot's motion does not enter the hanging tension.
    let set = pinned_pendulum(0.07, 0.5, 0.0);
    assert!((set.status()[0].tension_n - 0.07 * G).abs() < 1e-12);
}

#[test]
fn wind_drag_and_a_steady_force_tilt_a_hanging_load_to_their_angle() {
    // Wind w from the south (north-going) at 5 m/s, c_D = 0.05 kg/m: drag c_D w² north;
    // plus a steady 0.2 N east. The drag also damps the swing; at rest
    // tan θ = |F_horizontal| / (m g), the cable along the total force.
    let (m, c_d, w, east) = (0.1, 0.05, 5.0, 0.2);
    let mut set = pinned_pendulum(m, 1.0, 0.0);
    set.set_load_forcing(
        0,
        LoadForcing {
            force_ned_n: DVec3::new(0.0, east, 0.0),
            wind_ned_m_s: DVec3::new(w, 0.0, 0.0),
            drag_kg_m: c_d,
        },
    );
    for _ in 0..40_000 {
        set.step(DT);
    }
    let force = DVec3::new(c_d * w * w, east, m * G);
    let r = relative(&set);
    let off = r.angle_between(force);
    assert!(off < 1e-6, "cable {off} rad off the force direction");
    assert!(
        set.loads()[0].velocity_ned.length() < 1e-6,
        "still swinging"
    );
    assert!((set.status()[0].tension_n - force.length()).abs() < 1e-6);
}

#[test]
fn a_v_shaped_two_cable_pendulum_swings_about_the_line_of_its_anchors() {
    // Anchors at ±a east of the pivot, cables l: the load swings north–south about the line
    // through the anchors with the effective length l_eff = √(l² − a²); each cable carries
    // m (v² / l_eff + g cos φ) l / (2 l_eff).
    let (m, a, l): (f64, f64, f64) = (0.1, 0.6, 1.0);
    let l_eff = (l * l - a * a).sqrt();
    let phi0 = 10f64.to_radians();
    let anchors = [PIVOT - DVec3::Y * a, PIVOT + DVec3::Y * a];
    let vehicles = anchors
        .iter()
        .map(|p| vehicle(0.3, *p, Motion::Pinned))
        .collect();
    let start = PIVOT + DVec3::new(phi0.sin(), 0.0, phi0.cos()) * l_eff;
    let cables = (0..2)
        .map(|k| super::Cable {
            vehicle: k,
            load: 0,
            length_m: l,
        })
        .collect();
    let mut set =
        BodySet::new(G, vehicles, vec![load(m, start, DVec3::ZERO)], cables).expect("valid");
    let t0 = 2.0 * PI * (l_eff / G).sqrt();
    let crossings = upward_crossings(&mut set, (20.5 * t0 / DT) as usize, |s| {
        let load = &s.loads()[0];
        let cos_phi = (load.position_ned.z - PIVOT.z) / l_eff;
        let expected =
            m * (load.velocity_ned.length_squared() / l_eff + G * cos_phi) * l / (2.0 * l_eff);
        for status in s.status() {
            assert_eq!(status.mode, CableMode::Taut);
            let tension = status.tension_n;
            assert!(
                (tension - expected).abs() < 1e-9,
                "tension {tension} N, expected {expected} N"
            );
        }
        load.position_ned.x
    });
    assert!(crossings.len() > 19);
    let period = mean_period(&crossings);
    let expected = series_period(t0, phi0);
    assert!(
        (period / expected - 1.0).abs() < 1e-6,
        "period {period} s, expected {expected} s"
    );
}
