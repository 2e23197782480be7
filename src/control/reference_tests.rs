//! The controller in closed loop with the plant against the closed-form responses of its PD
//! loops with the report's gains (test 1: position and attitude `(kp, kd)` = (5, 2), (4, 3),
//! (3, 4) on the three axes), which feedback linearization and the thrust/attitude inversion
//! make exact up to the 1 kHz zero-order hold; and the report's test 5, the steady-state sag
//! of a payload the controller does not know about.

use glam::DVec3;

use super::*;
use crate::dynamics::{Disturbance, step};

const G: f64 = 9.81;

/// Closed-loop run at control and physics step `dt`: the controller believes
/// `mass_estimate_kg`, the plant carries `plant_mass_kg`; `each(t, state, telemetry)` is
/// called after every control update, with `t` the time of the state the controller saw.
#[allow(clippy::too_many_arguments)]
fn closed_loop(
    dt: f64,
    controller: &mut HierarchicalController,
    mut s: QuadState,
    reference: &ReferenceSample,
    plant_mass_kg: f64,
    mass_estimate_kg: f64,
    seconds: f64,
    mut each: impl FnMut(f64, &QuadState, &ControllerTelemetry),
) -> QuadState {
    let params = unlimited();
    for k in 0..(seconds / dt).round() as usize {
        let cmd = controller.update(reference, &s, mass_estimate_kg, dt);
        each(k as f64 * dt, &s, controller.telemetry());
        s = step(
            &params,
            plant_mass_kg,
            &s,
            &cmd,
            &Disturbance::default(),
            dt,
        );
    }
    s
}

/// The report's vehicle without rotor limits (the report gives none). The limits of the
/// default vehicle would clip the transients compared here: a set-point step `Δφ` asks the
/// 800 rad/s filter for `η̈_d` up to `ω_n² Δφ` (64 000 rad/s², 15 000 N·m, for the 0.1 rad of a 0.2 m step), far beyond
/// 2 N·m / 0.2416 kg·m² = 8.3 rad/s².
fn unlimited() -> QuadrotorParams {
    QuadrotorParams {
        max_thrust_n: 1e9,
        max_torque_nm: [1e9; 3],
        ..Default::default()
    }
}

/// Control and physics step of the step-response tests [s]. At the simulator's 1 kHz the
/// responses differ from the continuous closed forms by up to 5 % of the step (measured):
/// the 800 rad/s filter sees the held set-point as a staircase, and over each 1 ms hold its
/// acceleration swings by about `ω_n² dt u̇`, which the held torque cannot follow, so the
/// error drifts by about `ω_n² dt² u̇ / 12` per second. At 10 kHz that is 100 times smaller.
const FINE: f64 = 1e-4;

/// Error of `ë + kd ė + kp e = 0` from `e(0) = e0`, `ė(0) = 0` (under- or critically or
/// over-damped).
fn pd_free_response(kp: f64, kd: f64, e0: f64, t: f64) -> f64 {
    let sigma = 0.5 * kd;
    let disc = sigma * sigma - kp;
    if disc.abs() < 1e-12 {
        e0 * (1.0 + sigma * t) * (-sigma * t).exp()
    } else if disc < 0.0 {
        let wd = (-disc).sqrt();
        e0 * (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin())
    } else {
        let r = disc.sqrt();
        let (s1, s2) = (-sigma + r, -sigma - r);
        e0 * (s2 * (s1 * t).exp() - s1 * (s2 * t).exp()) / (s2 - s1)
    }
}

fn controller(config: &ControllerConfig) -> HierarchicalController {
    HierarchicalController::new(config, &unlimited()).unwrap()
}

#[test]
fn free_responses_used_as_references_are_right() {
    // ë + 4ė + 3e = 0: e = 1.5 e^{−t} − 0.5 e^{−3t}; critically damped (s + 1.5)²; and the
    // under-damped form satisfies the equation (finite differences).
    for t in [0.0, 0.3, 1.7] {
        let e = pd_free_response(3.0, 4.0, 1.0, t);
        assert!((e - (1.5 * (-t).exp() - 0.5 * (-3.0 * t).exp())).abs() < 1e-14);
        let e = pd_free_response(2.25, 3.0, 1.0, t);
        assert!((e - (1.0 + 1.5 * t) * (-1.5 * t).exp()).abs() < 1e-14);
        let (h, f) = (1e-4, |t| pd_free_response(5.0, 2.0, 0.7, t));
        let (d1, d2) = (
            (f(t + h) - f(t - h)) / (2.0 * h),
            (f(t + h) - 2.0 * f(t) + f(t - h)) / (h * h),
        );
        assert!((d2 + 2.0 * d1 + 5.0 * f(t)).abs() < 1e-5);
    }
    assert_eq!(pd_free_response(5.0, 2.0, 0.7, 0.0), 0.7);
}

#[test]
fn unknown_payload_sags_by_dm_g_over_m_kpz_critically_damped_report_test_5() {
    // The controller believes 0.3 kg, the plant carries 0.4 kg. Vertically
    // (m + Δm) ë = Δm g − m (kp e + kd ė), i.e. ë + (m/M) kd ė + (m/M) kp e = Δm g / M with
    // M = m + Δm and m/M = 0.75: (s + 1.5)², so e = e_ss (1 − (1 + 1.5 t) e^{−1.5 t}) and
    // e_ss = Δm g / (m kp_z) = 0.1 · 9.81 / (0.3 · 3) = 1.09 m (below the reference, NED +z).
    let (m, dm) = (0.3, 0.1);
    let e_ss = dm * G / (m * 3.0);
    assert!((e_ss - 1.09).abs() < 1e-12);
    let mut c = controller(&ControllerConfig::default());
    let target = DVec3::new(2.0, -1.0, -10.0);
    let s0 = QuadState::hovering(target, m, G);
    c.reset(&s0);
    let mut worst: f64 = 0.0;
    let end = closed_loop(
        0.001,
        &mut c,
        s0,
        &ReferenceSample::hold(target),
        m + dm,
        m,
        30.0,
        |t, s, _| {
            let expected = e_ss * (1.0 - pd_free_response(2.25, 3.0, 1.0, t));
            worst = worst.max((s.position_ned.z - target.z - expected).abs());
        },
    );
    assert!(
        worst < 1e-3 * e_ss,
        "worst deviation from the closed form {worst} m"
    );
    assert!(
        (end.position_ned.z - target.z - e_ss).abs() < 1e-6,
        "{}",
        end.position_ned.z
    );
    assert!((end.position_ned.truncate() - target.truncate()).length() < 1e-12);
}

#[test]
fn position_steps_follow_the_closed_form_pd_responses_on_each_axis() {
    // A step of (0.2, −0.2, −1) m from hover: each axis error e = p − p_d obeys
    // ë + kd ė + kp e = 0 (x: (5, 2), y: (4, 3), z: (3, 4)). Vertically the inversion is
    // exact; horizontally the attitude follows the 800 rad/s filter, a lag of ~2 ms.
    let m = 0.3;
    let mut c = controller(&ControllerConfig::default());
    let start = DVec3::new(0.0, 0.0, -5.0);
    let target = start + DVec3::new(0.2, -0.2, -1.0);
    let s0 = QuadState::hovering(start, m, G);
    c.reset(&s0);
    let e0 = start - target;
    let gains = ControlGains::default().position;
    let mut worst = [0.0f64; 3];
    closed_loop(
        FINE,
        &mut c,
        s0,
        &ReferenceSample::hold(target),
        m,
        m,
        12.0,
        |t, s, _| {
            let e = s.position_ned - target;
            for i in 0..3 {
                let expected = pd_free_response(gains[i].kp, gains[i].kd, e0[i], t);
                worst[i] = worst[i].max((e[i] - expected).abs() / e0[i].abs());
            }
        },
    );
    // Relative to the step: the vertical loop to the hold's O(dt), the horizontal ones to
    // the attitude filter's lag (2ζ/ω_n = 1.75 ms).
    assert!(worst[2] < 2e-4, "z {worst:?}");
    assert!(worst[0] < 1e-2 && worst[1] < 1e-2, "x, y {worst:?}");
}

#[test]
fn attitude_errors_decay_as_the_closed_form_pd_responses_whatever_the_set_point_does() {
    // The controller's filter starts level, the vehicle tilted and yawed: with the
    // feed-forward η̇_d, η̈_d and feedback linearization, e_η = η − η_d obeys
    // ë + kd ė + kp e = 0 exactly on each axis (φ: (5, 2), θ: (4, 3), ψ: (3, 4)), while the
    // position loop moves η_d to bring the drifting vehicle back.
    let m = 0.3;
    let mut c = controller(&ControllerConfig::default());
    let p = DVec3::new(0.0, 0.0, -20.0);
    c.reset(&QuadState::hovering(p, m, G));
    let e0 = DVec3::new(0.05, -0.04, 0.3);
    let s0 = QuadState {
        attitude_rpy: e0,
        ..QuadState::hovering(p, m, G)
    };
    let gains = ControlGains::default().attitude;
    let mut worst = [0.0f64; 3];
    let mut moved: f64 = 0.0;
    closed_loop(
        FINE,
        &mut c,
        s0,
        &ReferenceSample::hold(p),
        m,
        m,
        8.0,
        |t, _, tel| {
            for i in 0..3 {
                let expected = pd_free_response(gains[i].kp, gains[i].kd, e0[i], t);
                worst[i] = worst[i].max((tel.attitude_error[i] - expected).abs() / e0[i].abs());
            }
            moved = moved.max(tel.eta_d.x.abs().max(tel.eta_d.y.abs()));
        },
    );
    assert!(worst.iter().all(|w| *w < 2e-3), "{worst:?}");
    // The set-point did move (the loops are coupled through the position), by more than the
    // tolerance above.
    assert!(moved > 0.005, "{moved}");
}

#[test]
fn reset_takes_over_a_tilted_rotating_vehicle_without_a_transient() {
    // After reset the filtered set-point starts at the vehicle's roll and pitch and their
    // rates, and the yaw sine's clock at zero.
    let config = ControllerConfig {
        yaw: YawReference::report_sine(),
        ..Default::default()
    };
    let mut c = controller(&config);
    let p = DVec3::new(0.0, 0.0, -20.0);
    let hover = QuadState::hovering(p, 0.3, G);
    for _ in 0..500 {
        c.update(&ReferenceSample::hold(p), &hover, 0.3, 0.001);
    }
    let s = QuadState {
        attitude_rpy: DVec3::new(0.2, -0.1, 0.0),
        attitude_rate: DVec3::new(0.5, -0.3, 0.0),
        ..hover
    };
    c.reset(&s);
    assert_eq!(*c.telemetry(), ControllerTelemetry::default());
    c.update(&ReferenceSample::hold(p), &s, 0.3, 0.001);
    let t = c.telemetry();
    assert_eq!(t.eta_d.truncate(), s.attitude_rpy.truncate());
    assert_eq!(t.eta_dot_d.truncate(), s.attitude_rate.truncate());
    // ψ_d = 0.4 sin(0) = 0, ψ̇_d = 0.4 · 1 · cos(0).
    assert_eq!(t.eta_d.z, 0.0);
    assert!((t.eta_dot_d.z - 0.4).abs() < 1e-15);
}

#[test]
fn a_dive_is_capped_at_nine_tenths_of_g_and_the_mass_estimate_is_floored() {
    let mut c = controller(&ControllerConfig::default());
    let s = QuadState::hovering(DVec3::new(0.0, 0.0, -50.0), 0.3, G);
    c.reset(&s);
    // 40 m below (NED z = −10): μz = 3 · 40 = 120 m/s² asked, 0.9 g given, so the thrust is
    // m̂ (g − 0.9 g).
    let below = ReferenceSample::hold(DVec3::new(0.0, 0.0, -10.0));
    let cmd = c.update(&below, &s, 0.3, 0.001);
    assert!((c.telemetry().desired_acceleration_ned.z - 0.9 * G).abs() < 1e-12);
    assert!((cmd.thrust_n - 0.3 * 0.1 * G).abs() < 1e-12);
    // A wild (negative) estimate is floored at 10 % of the nominal mass.
    let here = ReferenceSample::hold(s.position_ned);
    let cmd = c.update(&here, &s, -1.0, 0.001);
    assert_eq!(c.telemetry().mass_used_kg, 0.1 * 0.3);
    assert!((cmd.thrust_n - 0.03 * G).abs() < 1e-12);
    let cmd = c.update(&here, &s, 0.031, 0.001);
    assert!((cmd.thrust_n - 0.031 * G).abs() < 1e-12);
}
