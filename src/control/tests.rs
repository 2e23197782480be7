//! Tests of [`super`].

use super::*;
use crate::dynamics::{Disturbance, rpy, step};

#[test]
fn default_gains_are_test_1() {
    let g = ControlGains::default();
    for gs in [g.position, g.attitude] {
        assert_eq!((gs[0].kp, gs[0].kd), (5.0, 2.0));
        assert_eq!((gs[1].kp, gs[1].kd), (4.0, 3.0));
        assert_eq!((gs[2].kp, gs[2].kd), (3.0, 4.0));
    }
    let c = ControllerConfig::default();
    assert_eq!(
        (c.filter_natural_freq_rad_s, c.filter_damping),
        (800.0, 0.7)
    );
    assert_eq!(c.yaw, YawReference::Zero);
    assert!(c.validate().is_ok());
}

#[test]
fn validate_names_the_bad_gain() {
    let mut c = ControllerConfig::default();
    c.gains.attitude[1].kd = 0.0;
    assert_eq!(c.validate().unwrap_err().field, "gains.attitude[1].kd");
    let c = ControllerConfig {
        max_tilt_rad: 2.0,
        ..Default::default()
    };
    assert_eq!(c.validate().unwrap_err().field, "max_tilt_rad");
    assert!(HierarchicalController::new(&c, &QuadrotorParams::default()).is_err());
    // Every other field, at its first bad value (the tilt limit's open ends included).
    let bad = |f: fn(&mut ControllerConfig)| {
        let mut c = ControllerConfig::default();
        f(&mut c);
        c.validate().unwrap_err().field
    };
    assert_eq!(
        bad(|c| c.gains.position[2].kp = -1.0),
        "gains.position[2].kp"
    );
    assert_eq!(
        bad(|c| c.filter_natural_freq_rad_s = 0.0),
        "filter_natural_freq_rad_s"
    );
    assert_eq!(bad(|c| c.filter_damping = f64::NAN), "filter_damping");
    assert_eq!(
        bad(|c| c.max_tilt_rad = std::f64::consts::FRAC_PI_2),
        "max_tilt_rad"
    );
    assert_eq!(bad(|c| c.max_tilt_rad = 0.0), "max_tilt_rad");
    assert_eq!(bad(|c| c.max_tilt_rad = f64::NAN), "max_tilt_rad");
    assert_eq!(bad(|c| c.position_ki[1] = -0.1), "position_ki[1]");
    assert_eq!(bad(|c| c.position_ki[2] = f64::INFINITY), "position_ki[2]");
    assert_eq!(
        bad(|c| c.disturbance_lowpass_rad_s = 0.0),
        "disturbance_lowpass_rad_s"
    );
    assert_eq!(
        bad(|c| c.position_integral_limit_m_s2 = 0.0),
        "position_integral_limit_m_s2"
    );
    fn sine(a: f64, w: f64) -> YawReference {
        YawReference::Sine {
            amplitude_rad: a,
            angular_freq_rad_s: w,
        }
    }
    assert_eq!(bad(|c| c.yaw = sine(f64::NAN, 1.0)), "yaw.amplitude_rad");
    assert_eq!(
        bad(|c| c.yaw = sine(0.4, f64::INFINITY)),
        "yaw.angular_freq_rad_s"
    );
    let c = ControllerConfig {
        yaw: sine(0.4, 1.0),
        max_tilt_rad: 1.5,
        ..Default::default()
    };
    assert!(c.validate().is_ok());
}

#[test]
fn feedback_linearization_gives_eta_ddot_equal_to_tau_tilde() {
    let ib = DVec3::new(0.2416, 0.2416, 0.4832);
    for (eta, rate) in [
        (DVec3::new(0.3, -0.2, 1.0), DVec3::new(0.5, -1.0, 2.0)),
        (DVec3::new(-0.6, 0.5, -2.5), DVec3::new(-1.5, 0.2, 0.7)),
    ] {
        let tau_tilde = DVec3::new(0.7, -0.4, 1.3);
        let tau = feedback_linearization(eta, rate, ib, tau_tilde);
        // The literal report form agrees.
        let q = rpy::q_matrix(eta);
        let literal = DMat3Ext::diag(ib) * q * tau_tilde
            + q.transpose().inverse() * (rpy::coriolis(eta, rate, ib) * rate);
        assert!((tau - literal).length() < 1e-12);
        // And the model (the report's M/C form) then gives η̈ = τ̃.
        let m = rpy::mass_matrix(eta, ib);
        let eta_ddot = m.inverse() * (-(rpy::coriolis(eta, rate, ib) * rate) + q.transpose() * tau);
        assert!((eta_ddot - tau_tilde).length() < 1e-12);
        assert!((rpy::euler_acceleration(eta, rate, ib, tau) - tau_tilde).length() < 1e-12);
    }
}

struct DMat3Ext;
impl DMat3Ext {
    fn diag(v: DVec3) -> glam::DMat3 {
        glam::DMat3::from_diagonal(v)
    }
}

#[test]
fn hover_at_the_reference_asks_for_the_weight_and_no_torque() {
    let params = QuadrotorParams::default();
    let mut c = HierarchicalController::new(&ControllerConfig::default(), &params).unwrap();
    let p = DVec3::new(1.0, 2.0, -3.0);
    let s = QuadState::at_rest(p);
    c.reset(&s);
    let cmd = c.update(&ReferenceSample::hold(p), &s, 0.37, 0.001);
    assert!((cmd.thrust_n - 0.37 * params.gravity_m_s2).abs() < 1e-12);
    assert_eq!(cmd.torque_body_nm, DVec3::ZERO);
    assert_eq!(c.telemetry().mass_used_kg, 0.37);
}

#[test]
fn attitude_set_points_tilt_thrust_towards_the_demanded_acceleration() {
    // Position error south-west-below of the reference ⇒ accelerate north, east, up.
    let params = QuadrotorParams::default();
    for psi in [0.0, 0.8, -2.0] {
        let mut c = HierarchicalController::new(&ControllerConfig::default(), &params).unwrap();
        let s = QuadState {
            attitude_rpy: DVec3::new(0.0, 0.0, psi),
            ..QuadState::at_rest(DVec3::ZERO)
        };
        c.reset(&s);
        let reference = ReferenceSample {
            yaw_rad: psi,
            ..ReferenceSample::hold(DVec3::new(0.05, 0.03, -0.02))
        };
        // Take the unfiltered set-points through a long settle of the filter.
        let mut cmd = ActuatorCommand::default();
        for _ in 0..50 {
            cmd = c.update(&reference, &s, 0.3, 0.001);
        }
        let mu = c.telemetry().desired_acceleration_ned;
        let eta_d = c.telemetry().eta_d;
        // The specific force the set-points produce: g e3 − u_T/m R_b(η_d) e3 = μ.
        let accel = DVec3::new(0.0, 0.0, params.gravity_m_s2)
            - rpy::body_z_in_world(eta_d) * (cmd.thrust_n / 0.3);
        assert!((accel - mu).length() < 1e-6, "ψ={psi}: {accel} vs {mu}");
        assert!(mu.x > 0.0 && mu.y > 0.0 && mu.z < 0.0);
    }
}

#[test]
fn tilt_is_limited_and_vertical_acceleration_kept() {
    let params = QuadrotorParams::default();
    let config = ControllerConfig {
        max_tilt_rad: 0.2,
        ..Default::default()
    };
    let mut c = HierarchicalController::new(&config, &params).unwrap();
    let s = QuadState::at_rest(DVec3::ZERO);
    c.reset(&s);
    let reference = ReferenceSample::hold(DVec3::new(50.0, 0.0, 0.0));
    let mut cmd = ActuatorCommand::default();
    for _ in 0..50 {
        cmd = c.update(&reference, &s, 0.3, 0.001);
    }
    let eta_d = c.telemetry().eta_d;
    assert!((eta_d.y + 0.2).abs() < 1e-6, "{eta_d}");
    let vertical = cmd.thrust_n * eta_d.x.cos() * eta_d.y.cos();
    assert!((vertical - 0.3 * params.gravity_m_s2).abs() < 1e-5);
}

#[test]
fn yaw_sine_and_its_derivatives_are_consistent() {
    let y = YawReference::report_sine();
    let (h, t) = (1e-5, 0.7);
    let (a, b, c) = y.sample(t);
    assert!((a - 0.4 * 0.7f64.sin()).abs() < 1e-15);
    assert!(((y.sample(t + h).0 - y.sample(t - h).0) / (2.0 * h) - b).abs() < 1e-8);
    assert!(((y.sample(t + h).1 - y.sample(t - h).1) / (2.0 * h) - c).abs() < 1e-8);
    assert_eq!(YawReference::Zero.sample(3.0), (0.0, 0.0, 0.0));
}

#[test]
fn wrap_angle_maps_into_minus_pi_pi() {
    use std::f64::consts::PI;
    assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
    assert_eq!(wrap_angle(PI), PI);
    assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
    assert!((wrap_angle(0.1) - 0.1).abs() < 1e-15);
}

/// Closed loop with the plant: a 1 m step in each axis settles with the report's gains,
/// and the sine yaw is tracked.
#[test]
fn closed_loop_settles_on_a_position_step_and_tracks_the_yaw_sine() {
    let params = QuadrotorParams::default();
    let config = ControllerConfig {
        yaw: YawReference::report_sine(),
        ..Default::default()
    };
    let mut c = HierarchicalController::new(&config, &params).unwrap();
    let mut s = QuadState::hovering(DVec3::new(0.0, 0.0, -5.0), 0.3, params.gravity_m_s2);
    c.reset(&s);
    let target = DVec3::new(1.0, -1.0, -6.0);
    let reference = ReferenceSample::hold(target);
    let mut worst_yaw_error_late: f64 = 0.0;
    for k in 0..20_000 {
        let cmd = c.update(&reference, &s, 0.3, 0.001);
        s = step(&params, 0.3, &s, &cmd, &Disturbance::default(), 0.001);
        if k > 15_000 {
            worst_yaw_error_late = worst_yaw_error_late.max(c.telemetry().attitude_error.z.abs());
        }
    }
    assert!(
        (s.position_ned - target).length() < 1e-3,
        "{}",
        s.position_ned
    );
    assert!(worst_yaw_error_late < 0.05, "{worst_yaw_error_late}");
}

/// Hovers under a constant horizontal force for 60 s with `position_ki`; returns the final
/// position error [m].
fn hover_offset_under_force(force_ned_n: DVec3, position_ki: [f64; 3]) -> DVec3 {
    let config = ControllerConfig {
        position_ki,
        ..Default::default()
    };
    hover_offset_with(&config, force_ned_n, DVec3::ZERO)
}

/// Hovers under a constant horizontal force for 60 s with `config`, the controller told
/// that the disturbance force is `told_ned_n`; returns the final position error [m].
fn hover_offset_with(config: &ControllerConfig, force_ned_n: DVec3, told_ned_n: DVec3) -> DVec3 {
    let params = QuadrotorParams::default();
    let mut c = HierarchicalController::new(config, &params).unwrap();
    c.set_disturbance_force(told_ned_n);
    let target = DVec3::new(0.0, 0.0, -5.0);
    let mut s = QuadState::hovering(target, params.mass_kg, params.gravity_m_s2);
    c.reset(&s);
    let reference = ReferenceSample::hold(target);
    let push = Disturbance {
        force_ned_n,
        ..Default::default()
    };
    for _ in 0..60_000 {
        let cmd = c.update(&reference, &s, params.mass_kg, 0.001);
        s = step(&params, params.mass_kg, &s, &cmd, &push, 0.001);
    }
    s.position_ned - target
}

/// The PD leaves a steady force `F` as the offset `F / (m k_p)` on each axis (the closed
/// form, to 0.5 %); the integral term takes it out; and past its limit the integral holds
/// there, leaving `(F/m − limit) / k_p`.
#[test]
fn position_integral_removes_a_steady_offset_within_its_limit() {
    let m = QuadrotorParams::default().mass_kg;
    let force = DVec3::new(0.05, -0.04, 0.0);
    let (kp_x, kp_y) = (5.0, 4.0);
    let pd = hover_offset_under_force(force, [0.0; 3]);
    let expected = DVec3::new(force.x / (m * kp_x), force.y / (m * kp_y), 0.0);
    assert!(
        (pd.x / expected.x - 1.0).abs() < 5e-3 && (pd.y / expected.y - 1.0).abs() < 5e-3,
        "PD offset {pd}, closed form {expected}"
    );
    let pid = hover_offset_under_force(force, [2.0, 2.0, 0.0]);
    assert!(pid.truncate().length() < 1e-3, "PID offset {pid}");
    // 0.6 N on 0.3 kg is 2 m/s²: the integral gives its limit of 1 m/s², the PD the rest.
    let strong = DVec3::new(0.6, 0.0, 0.0);
    let limit = ControllerConfig::default().position_integral_limit_m_s2;
    let held = hover_offset_under_force(strong, [2.0, 2.0, 0.0]);
    let rest = (strong.x / m - limit) / kp_x;
    assert!(
        (held.x / rest - 1.0).abs() < 5e-3,
        "saturated offset {held}, closed form {rest}"
    );
}

/// With `disturbance_feedforward`, a force the controller is told of is cancelled (offset
/// under 0.1 mm, against the PD's `F / (m k_p)` of 33 mm); without the flag, or told of
/// nothing, the offset is the PD's closed form, to 0.5 %.
#[test]
fn disturbance_feedforward_cancels_the_force_it_is_told_of() {
    let m = QuadrotorParams::default().mass_kg;
    let force = DVec3::new(0.05, -0.04, 0.0);
    let expected = DVec3::new(force.x / (m * 5.0), force.y / (m * 4.0), 0.0);
    let on = ControllerConfig {
        disturbance_feedforward: true,
        ..Default::default()
    };
    let off = ControllerConfig::default();
    let cancelled = hover_offset_with(&on, force, force);
    assert!(cancelled.length() < 1e-4, "offset {cancelled}");
    for (config, told) in [(&off, force), (&on, DVec3::ZERO)] {
        let pd = hover_offset_with(config, force, told);
        assert!(
            (pd.x / expected.x - 1.0).abs() < 5e-3 && (pd.y / expected.y - 1.0).abs() < 5e-3,
            "offset {pd}, PD closed form {expected}"
        );
    }
}

/// A position loop of one's own: asks for a constant acceleration.
#[derive(Debug, Clone)]
struct Constant(DVec3);

impl PositionLoop for Constant {
    fn acceleration(&mut self, _: &ReferencePreview, _: &QuadState, _: f64, _: f64) -> DVec3 {
        self.0
    }
    fn reset(&mut self, _: &QuadState) {}
}

#[test]
fn a_user_position_loop_plugs_in_behind_the_seam_and_feeds_the_same_extraction() {
    let params = QuadrotorParams::default();
    let config = ControllerConfig::default();
    let mu = DVec3::new(1.0, 0.0, 0.0);
    let mut c = HierarchicalController::with_position(
        &config,
        &params,
        PositionController::custom(Constant(mu)),
    )
    .expect("controller");
    let s = QuadState::hovering(DVec3::ZERO, params.mass_kg, params.gravity_m_s2);
    c.reset(&s);
    let cmd = c.update(
        &ReferenceSample::hold(DVec3::ZERO),
        &s,
        params.mass_kg,
        0.001,
    );
    let t = c.telemetry();
    assert_eq!(t.desired_acceleration_ned, mu);
    let g = params.gravity_m_s2;
    assert_eq!(t.eta_setpoint.y, (1.0 / -g).atan());
    assert_eq!(cmd.thrust_n, params.mass_kg * (1.0 + g * g).sqrt());
    assert_eq!(c.figures().position, None);
    assert_eq!(c.preview_request(), PreviewRequest::NOW);
}
