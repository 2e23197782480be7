//! Tests of [`super`].

use super::*;

const DT: f64 = DEFAULT_PHYSICS_STEP_S;

fn run(
    params: &QuadrotorParams,
    mass: f64,
    mut s: QuadState,
    cmd: ActuatorCommand,
    n: usize,
) -> QuadState {
    for _ in 0..n {
        s = step(params, mass, &s, &cmd, &Disturbance::default(), DT);
    }
    s
}

#[test]
fn defaults_are_the_reports_vehicle_and_validate() {
    let p = QuadrotorParams::default();
    assert_eq!(p.mass_kg, 0.3);
    assert_eq!(p.inertia_kg_m2, [0.2416, 0.2416, 0.4832]);
    assert_eq!(p.gravity_m_s2, 9.81);
    assert!(p.validate().is_ok());
    // Clear authority with the report's heaviest payload.
    assert!(p.max_thrust_n > 2.0 * (0.3 + 0.15) * 9.81);
}

#[test]
fn validate_names_the_bad_field() {
    let p = QuadrotorParams {
        max_thrust_n: -1.0,
        ..QuadrotorParams::default()
    };
    let e = p.validate().unwrap_err();
    assert_eq!(e.field, "max_thrust_n");
    let p = QuadrotorParams {
        inertia_kg_m2: [0.1, f64::NAN, 0.2],
        ..Default::default()
    };
    assert_eq!(p.validate().unwrap_err().field, "inertia_kg_m2[1]");
    let bad = |f: fn(&mut QuadrotorParams)| {
        let mut p = QuadrotorParams::default();
        f(&mut p);
        p.validate().unwrap_err().field
    };
    assert_eq!(bad(|p| p.mass_kg = 0.0), "mass_kg");
    assert_eq!(bad(|p| p.gravity_m_s2 = f64::INFINITY), "gravity_m_s2");
    assert_eq!(bad(|p| p.max_torque_nm[2] = 0.0), "max_torque_nm[2]");
    assert_eq!(
        bad(|p| p.motor_time_constant_s = -0.01),
        "motor_time_constant_s"
    );
    assert_eq!(
        bad(|p| p.motor_time_constant_s = f64::NAN),
        "motor_time_constant_s"
    );
    let lagged = QuadrotorParams {
        motor_time_constant_s: 0.0,
        ..Default::default()
    };
    assert!(lagged.validate().is_ok());
}

#[test]
fn hover_thrust_equals_weight() {
    let p = QuadrotorParams::default();
    let m = 0.4;
    let start = QuadState::at_rest(DVec3::new(1.0, 2.0, -5.0));
    let cmd = ActuatorCommand {
        thrust_n: m * p.gravity_m_s2,
        torque_body_nm: DVec3::ZERO,
    };
    let s = run(&p, m, start, cmd, 10_000);
    assert!(
        (s.position_ned - start.position_ned).length() < 1e-9,
        "{:?}",
        s.position_ned
    );
    assert!(s.velocity_ned.length() < 1e-12);
    assert_eq!(s.attitude_rpy, DVec3::ZERO);
}

#[test]
fn free_fall_without_thrust_follows_half_g_t_squared() {
    let p = QuadrotorParams::default();
    let start = QuadState {
        velocity_ned: DVec3::new(1.0, -0.5, -2.0),
        ..QuadState::at_rest(DVec3::new(0.0, 0.0, -100.0))
    };
    let s = run(&p, 0.3, start, ActuatorCommand::default(), 2000);
    let t = 2.0;
    let expected = start.position_ned
        + start.velocity_ned * t
        + DVec3::new(0.0, 0.0, 0.5 * p.gravity_m_s2 * t * t);
    assert!(
        (s.position_ned - expected).length() < 1e-9,
        "{}",
        s.position_ned - expected
    );
    assert!((s.velocity_ned.z - (-2.0 + p.gravity_m_s2 * t)).abs() < 1e-9);
}

#[test]
fn pure_yaw_torque_spins_only_psi() {
    let p = QuadrotorParams::default();
    let m = 0.3;
    let tau = 0.1;
    let cmd = ActuatorCommand {
        thrust_n: m * p.gravity_m_s2,
        torque_body_nm: DVec3::Z * tau,
    };
    let start = QuadState::at_rest(DVec3::new(0.0, 0.0, -3.0));
    let s = run(&p, m, start, cmd, 1000);
    let alpha = tau / p.inertia_kg_m2[2];
    assert!((s.attitude_rpy.z - 0.5 * alpha).abs() < 1e-12);
    assert!((s.attitude_rate.z - alpha).abs() < 1e-12);
    assert_eq!(s.attitude_rpy.x, 0.0);
    assert_eq!(s.attitude_rpy.y, 0.0);
    assert!((s.position_ned - start.position_ned).length() < 1e-9);
}

#[test]
fn tilted_thrust_accelerates_along_the_tilt_in_ned() {
    // Pitch nose-down (θ < 0, FRD) with thrust cancelling gravity's vertical share
    // accelerates north (+x NED) with g tan|θ|.
    let p = QuadrotorParams::default();
    let m = 0.3;
    let theta: f64 = -0.1;
    let s0 = QuadState {
        attitude_rpy: DVec3::new(0.0, theta, 0.0),
        ..QuadState::at_rest(DVec3::new(0.0, 0.0, -10.0))
    };
    let cmd = ActuatorCommand {
        thrust_n: m * p.gravity_m_s2 / theta.cos(),
        torque_body_nm: DVec3::ZERO,
    };
    let s = run(&p, m, s0, cmd, 1000);
    let a = p.gravity_m_s2 * theta.abs().tan();
    assert!((s.velocity_ned.x - a).abs() < 1e-9);
    assert!(s.velocity_ned.z.abs() < 1e-9);
}

#[test]
fn commands_are_clamped_to_the_limits() {
    let p = QuadrotorParams::default();
    let c = p.clamp_command(&ActuatorCommand {
        thrust_n: 100.0,
        torque_body_nm: DVec3::new(-9.0, 0.5, 9.0),
    });
    assert_eq!(c.thrust_n, p.max_thrust_n);
    assert_eq!(c.torque_body_nm, DVec3::new(-2.0, 0.5, 2.0));
    assert_eq!(
        p.clamp_command(&ActuatorCommand {
            thrust_n: -1.0,
            ..c
        })
        .thrust_n,
        0.0
    );
}

#[test]
fn motor_lag_is_first_order_and_off_by_default() {
    let lagged = QuadrotorParams {
        motor_time_constant_s: 0.05,
        ..Default::default()
    };
    let cmd = ActuatorCommand {
        thrust_n: 5.0,
        torque_body_nm: DVec3::X * 0.2,
    };
    let s = run(
        &lagged,
        0.3,
        QuadState::at_rest(DVec3::new(0.0, 0.0, -50.0)),
        cmd,
        50,
    );
    let expected = 1.0 - (-1.0f64).exp(); // one time constant
    assert!((s.thrust_n - 5.0 * expected).abs() < 1e-12);
    assert!((s.torque_body_nm.x - 0.2 * expected).abs() < 1e-12);
    let plain = QuadrotorParams::default();
    let s = run(
        &plain,
        0.3,
        QuadState::at_rest(DVec3::new(0.0, 0.0, -50.0)),
        cmd,
        1,
    );
    assert_eq!(s.thrust_n, 5.0);
}

#[test]
fn a_vehicle_on_the_floor_below_weight_stays_at_rest() {
    let p = QuadrotorParams::default();
    let cmd = ActuatorCommand {
        thrust_n: 0.5 * 0.3 * p.gravity_m_s2,
        ..Default::default()
    };
    let s = run(
        &p,
        0.3,
        QuadState::at_rest(DVec3::new(3.0, 4.0, 0.0)),
        cmd,
        3000,
    );
    assert_eq!(s.position_ned, DVec3::new(3.0, 4.0, 0.0));
    assert_eq!(s.velocity_ned, DVec3::ZERO);
}

#[test]
fn a_fast_fall_does_not_tunnel_through_the_floor() {
    let p = QuadrotorParams::default();
    let s0 = QuadState {
        velocity_ned: DVec3::new(2.0, 0.0, 500.0),
        ..QuadState::at_rest(DVec3::new(0.0, 0.0, -0.1))
    };
    let s = step(
        &p,
        0.3,
        &s0,
        &ActuatorCommand::default(),
        &Disturbance::default(),
        0.01,
    );
    assert_eq!(s.position_ned.z, 0.0);
    assert_eq!(s.velocity_ned, DVec3::ZERO);
}

#[test]
fn thrust_above_weight_lifts_off_the_floor() {
    let p = QuadrotorParams::default();
    let cmd = ActuatorCommand {
        thrust_n: 1.5 * 0.3 * p.gravity_m_s2,
        ..Default::default()
    };
    let s = run(&p, 0.3, QuadState::at_rest(DVec3::ZERO), cmd, 1000);
    let a = 0.5 * p.gravity_m_s2; // net upward acceleration
    assert!((s.position_ned.z + 0.5 * a).abs() < 1e-9);
}

#[test]
fn external_force_adds_to_the_translational_dynamics() {
    let p = QuadrotorParams::default();
    let m = 0.3;
    let cmd = ActuatorCommand {
        thrust_n: m * p.gravity_m_s2,
        ..Default::default()
    };
    let gust = Disturbance {
        force_ned_n: DVec3::new(0.0, 0.6, 0.0),
        ..Default::default()
    };
    let mut s = QuadState::at_rest(DVec3::new(0.0, 0.0, -5.0));
    for _ in 0..1000 {
        s = step(&p, m, &s, &cmd, &gust, DT);
    }
    assert!((s.velocity_ned.y - 0.6 / m).abs() < 1e-9);
}

#[test]
fn step_is_bit_deterministic() {
    let p = QuadrotorParams {
        motor_time_constant_s: 0.02,
        ..Default::default()
    };
    let cmd = ActuatorCommand {
        thrust_n: 3.3,
        torque_body_nm: DVec3::new(0.01, -0.02, 0.03),
    };
    let s0 = QuadState::at_rest(DVec3::new(0.0, 0.0, -2.0));
    assert_eq!(run(&p, 0.35, s0, cmd, 777), run(&p, 0.35, s0, cmd, 777));
}
