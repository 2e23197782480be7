//! The rigid-body step against closed forms, invariants, and an independent integration of
//! the report's equations (section 3.1) written with its `M`, `C`, `Q` and `R_b` matrices.

use glam::DVec3;

use super::*;

const DT: f64 = DEFAULT_PHYSICS_STEP_S;

/// A general (non-axisymmetric) vehicle, so that the gyroscopic terms all act.
fn asymmetric() -> QuadrotorParams {
    QuadrotorParams {
        inertia_kg_m2: [0.2, 0.3, 0.5],
        max_torque_nm: [10.0, 10.0, 10.0],
        max_thrust_n: 50.0,
        ..Default::default()
    }
}

fn run_with(
    params: &QuadrotorParams,
    mass: f64,
    mut s: QuadState,
    cmd: &ActuatorCommand,
    disturbance: &Disturbance,
    dt: f64,
    seconds: f64,
) -> QuadState {
    for _ in 0..(seconds / dt).round() as usize {
        s = step(params, mass, &s, cmd, disturbance, dt);
    }
    s
}

/// The report's model, `m p̈ = m g e3 − u_T R_b e3 + f`, `M η̈ = −C η̇ + Qᵀ τ`, solved with
/// `M⁻¹` and the rotation matrix, integrated with its own RK4.
fn reference_step(
    params: &QuadrotorParams,
    mass: f64,
    s: &QuadState,
    cmd: &ActuatorCommand,
    force: DVec3,
    dt: f64,
) -> QuadState {
    type X = [DVec3; 4];
    let ib = params.inertia();
    let g = params.gravity_m_s2;
    let f = |x: &X| -> X {
        let (v, eta, eta_dot) = (x[1], x[2], x[3]);
        let accel = DVec3::Z * g - rpy::rotation_body_to_world(eta).z_axis * (cmd.thrust_n / mass)
            + force / mass;
        let eta_ddot = rpy::mass_matrix(eta, ib).inverse()
            * (-(rpy::coriolis(eta, eta_dot, ib) * eta_dot)
                + rpy::q_matrix(eta).transpose() * cmd.torque_body_nm);
        [v, accel, eta_dot, eta_ddot]
    };
    let add = |x: &X, d: &X, h: f64| -> X { std::array::from_fn(|i| x[i] + d[i] * h) };
    let x0 = [
        s.position_ned,
        s.velocity_ned,
        s.attitude_rpy,
        s.attitude_rate,
    ];
    let k1 = f(&x0);
    let k2 = f(&add(&x0, &k1, 0.5 * dt));
    let k3 = f(&add(&x0, &k2, 0.5 * dt));
    let k4 = f(&add(&x0, &k3, dt));
    let x: X =
        std::array::from_fn(|i| x0[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (dt / 6.0));
    QuadState {
        position_ned: x[0],
        velocity_ned: x[1],
        attitude_rpy: x[2],
        attitude_rate: x[3],
        ..*s
    }
}

fn tumbling_start() -> QuadState {
    QuadState {
        velocity_ned: DVec3::new(0.4, -0.3, 0.2),
        attitude_rpy: DVec3::new(0.2, -0.3, 0.5),
        attitude_rate: DVec3::new(0.9, -0.6, 1.2),
        ..QuadState::at_rest(DVec3::new(1.0, 2.0, -50.0))
    }
}

#[test]
fn step_agrees_with_an_independent_integration_of_the_reports_m_c_equations() {
    let params = asymmetric();
    let mass = 0.42;
    let cmd = ActuatorCommand {
        thrust_n: 4.5,
        torque_body_nm: DVec3::new(0.05, -0.08, 0.03),
    };
    let force = DVec3::new(0.2, -0.1, 0.3);
    let disturbance = Disturbance {
        force_ned_n: force,
        ..Default::default()
    };
    let mut s = tumbling_start();
    let mut r = s;
    for _ in 0..1000 {
        s = step(&params, mass, &s, &cmd, &disturbance, DT);
        r = reference_step(&params, mass, &r, &cmd, force, DT);
    }
    for (a, b) in [
        (s.position_ned, r.position_ned),
        (s.velocity_ned, r.velocity_ned),
        (s.attitude_rpy, r.attitude_rpy),
        (s.attitude_rate, r.attitude_rate),
    ] {
        assert!((a - b).length() < 1e-10, "{a} vs {b}");
    }
    // It moved far from where it started: the comparison is not between two idle states.
    assert!((s.attitude_rpy - tumbling_start().attitude_rpy).length() > 0.5);
}

#[test]
fn torque_free_rotation_keeps_world_angular_momentum_and_kinetic_energy() {
    let params = asymmetric();
    let ib = params.inertia();
    let invariants = |s: &QuadState| {
        let w = rpy::q_matrix(s.attitude_rpy) * s.attitude_rate;
        let l_world = rpy::rotation_body_to_world(s.attitude_rpy) * (ib * w);
        (l_world, 0.5 * w.dot(ib * w))
    };
    let s0 = tumbling_start();
    let (l0, e0) = invariants(&s0);
    let mut s = s0;
    for _ in 0..1500 {
        s = step(
            &params,
            0.3,
            &s,
            &ActuatorCommand::default(),
            &Disturbance::default(),
            DT,
        );
        let (l, e) = invariants(&s);
        assert!((l - l0).length() < 1e-10 * l0.length(), "{l} vs {l0}");
        assert!((e - e0).abs() < 1e-10 * e0, "{e} vs {e0}");
    }
    // The body rates did change (the intermediate axis tumbles): not a trivial spin.
    let w0 = rpy::q_matrix(s0.attitude_rpy) * s0.attitude_rate;
    let w = rpy::q_matrix(s.attitude_rpy) * s.attitude_rate;
    assert!((w - w0).length() > 0.05, "{w} vs {w0}");
}

#[test]
fn rk4_global_error_falls_sixteen_fold_per_halving_of_the_step() {
    // Nonlinear flight (tumbling, tilted thrust), with and without the motor lag, against a
    // run at a hundredth of the coarsest step.
    for lag in [0.0, 0.03] {
        let params = QuadrotorParams {
            motor_time_constant_s: lag,
            ..asymmetric()
        };
        let cmd = ActuatorCommand {
            thrust_n: 4.0,
            torque_body_nm: DVec3::new(0.2, -0.3, 0.1),
        };
        let s0 = QuadState {
            thrust_n: 2.0,
            ..tumbling_start()
        };
        let none = Disturbance::default();
        let fine = run_with(&params, 0.4, s0, &cmd, &none, 2e-4, 1.0);
        let error = |dt: f64| {
            let s = run_with(&params, 0.4, s0, &cmd, &none, dt, 1.0);
            (s.position_ned - fine.position_ned).length()
                + (s.attitude_rpy - fine.attitude_rpy).length()
                + (s.attitude_rate - fine.attitude_rate).length()
        };
        let (e1, e2, e3) = (error(0.02), error(0.01), error(0.005));
        for ratio in [e1 / e2, e2 / e3] {
            assert!((13.0..19.0).contains(&ratio), "lag {lag}: {e1} {e2} {e3}");
        }
    }
}

#[test]
fn constant_roll_or_pitch_torque_from_rest_gives_half_alpha_t_squared() {
    // About a principal axis from rest, level: no gyroscopic or Q̇ term, η̈ = τ / I exactly.
    let params = asymmetric();
    for axis in 0..2 {
        let mut tau = DVec3::ZERO;
        tau[axis] = 0.06;
        let cmd = ActuatorCommand {
            thrust_n: 0.0,
            torque_body_nm: tau,
        };
        let s = run_with(
            &params,
            0.3,
            QuadState::at_rest(DVec3::new(0.0, 0.0, -100.0)),
            &cmd,
            &Disturbance::default(),
            DT,
            1.0,
        );
        let alpha = 0.06 / params.inertia_kg_m2[axis];
        assert!(
            (s.attitude_rpy[axis] - 0.5 * alpha).abs() < 1e-12,
            "{}",
            s.attitude_rpy
        );
        assert!((s.attitude_rate[axis] - alpha).abs() < 1e-12);
        assert!(s.attitude_rpy[1 - axis].abs() < 1e-15 && s.attitude_rpy.z.abs() < 1e-15);
    }
}

#[test]
fn an_external_torque_acts_like_the_rotors_torque() {
    let params = asymmetric();
    let s0 = tumbling_start();
    let tau = DVec3::new(0.05, -0.02, 0.04);
    let by_rotors = run_with(
        &params,
        0.3,
        s0,
        &ActuatorCommand {
            thrust_n: 3.0,
            torque_body_nm: tau,
        },
        &Disturbance::default(),
        DT,
        0.5,
    );
    let by_disturbance = run_with(
        &params,
        0.3,
        s0,
        &ActuatorCommand {
            thrust_n: 3.0,
            torque_body_nm: DVec3::ZERO,
        },
        &Disturbance {
            torque_body_nm: tau,
            ..Default::default()
        },
        DT,
        0.5,
    );
    assert!((by_rotors.attitude_rate - by_disturbance.attitude_rate).length() < 1e-14);
    assert!((by_rotors.position_ned - by_disturbance.position_ned).length() < 1e-14);
}

#[test]
fn held_attitude_thrust_accelerates_along_minus_the_body_z_axis() {
    // Rolled, pitched and yawed, no rates: p̈ = g e3 − (u_T / m) R_b e3 is constant.
    let params = asymmetric();
    let eta = DVec3::new(0.3, -0.2, 2.1);
    let s0 = QuadState {
        attitude_rpy: eta,
        ..QuadState::at_rest(DVec3::new(0.0, 0.0, -100.0))
    };
    let (mass, thrust) = (0.45, 5.5);
    let s = run_with(
        &params,
        mass,
        s0,
        &ActuatorCommand {
            thrust_n: thrust,
            torque_body_nm: DVec3::ZERO,
        },
        &Disturbance::default(),
        DT,
        1.0,
    );
    let accel =
        DVec3::Z * params.gravity_m_s2 - rpy::rotation_body_to_world(eta).z_axis * (thrust / mass);
    assert!(
        (s.velocity_ned - accel).length() < 1e-12,
        "{} vs {accel}",
        s.velocity_ned
    );
    assert!((s.position_ned - s0.position_ned - accel * 0.5).length() < 1e-11);
    assert_eq!(s.attitude_rpy, eta);
}

#[test]
fn the_carried_trigonometry_is_that_of_the_new_attitude() {
    let params = asymmetric();
    let s0 = tumbling_start();
    let cmd = ActuatorCommand {
        thrust_n: 3.0,
        torque_body_nm: DVec3::new(0.1, -0.2, 0.3),
    };
    let mut s = s0;
    let mut trig = rpy::Trig::new(s.attitude_rpy);
    for _ in 0..200 {
        let (next, next_trig) =
            step_carrying_trig(&params, 0.3, &s, &trig, &cmd, &Disturbance::default(), DT);
        // The state is the plain step's (to rounding: the carried sines differ in the last bit).
        let plain = step(&params, 0.3, &s, &cmd, &Disturbance::default(), DT);
        assert!((next.velocity_ned - plain.velocity_ned).length() < 1e-12);
        assert!((next.attitude_rate - plain.attitude_rate).length() < 1e-12);
        let fresh = rpy::Trig::new(next.attitude_rpy);
        let (a, b) = (next_trig.roll_pitch(), fresh.roll_pitch());
        assert!(
            (a.0 - b.0).abs() + (a.1 - b.1).abs() + (a.2 - b.2).abs() + (a.3 - b.3).abs() < 1e-13
        );
        assert!((next_trig.body_z_in_world() - fresh.body_z_in_world()).length() < 1e-13);
        (s, trig) = (next, next_trig);
    }
    assert!((s.attitude_rpy - s0.attitude_rpy).length() > 0.1);
}

#[test]
fn a_vehicle_skimming_the_floor_keeps_its_horizontal_velocity() {
    // On the floor with no vertical speed and thrust exactly equal to the weight (values
    // chosen so that g − u_T/m is exactly zero): no contact impulse, it slides on.
    let params = QuadrotorParams {
        gravity_m_s2: 8.0,
        ..Default::default()
    };
    let s0 = QuadState {
        velocity_ned: DVec3::new(1.0, -0.5, 0.0),
        ..QuadState::at_rest(DVec3::new(0.0, 0.0, 0.0))
    };
    let cmd = ActuatorCommand {
        thrust_n: 4.0,
        torque_body_nm: DVec3::ZERO,
    };
    let s = run_with(&params, 0.5, s0, &cmd, &Disturbance::default(), DT, 0.1);
    assert_eq!(s.velocity_ned, s0.velocity_ned);
    assert!((s.position_ned - DVec3::new(0.1, -0.05, 0.0)).length() < 1e-12);
}
