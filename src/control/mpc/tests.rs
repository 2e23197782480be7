//! The MPC against closed forms: the LQR gain (Bellman), the unconstrained QP solved densely,
//! the hover fixed point; and its limits, fallbacks and offset-free tracking in closed loop.

// Index loops over horizon steps read as the formulas do.
#![allow(clippy::needless_range_loop)]

use glam::DVec3;
use nalgebra::{DMatrix, DVector};

use super::solver::{AxisModel, AxisWeights, Limits, M4, NX, Qp, Settings, V4};
use super::*;
use crate::control::{ControllerConfig, HierarchicalController, PositionKind};
use crate::dynamics::{Disturbance, QuadrotorParams, step};
use crate::trajectory::ReferenceSample;

const G: f64 = 9.81;

/// Penalties `rho` on the acceleration and velocity copies, and on the jerk and snap copies
/// scaled as their weights are (the ADMM iterate moves at about `ρ / (ρ + weight)` per
/// iteration).
fn settings(rho: f64) -> Settings {
    Settings {
        rho,
        rho_jerk: rho * 1e-2,
        rho_snap: rho * 1e-5,
        max_iterations: 20_000,
        tolerance: 1e-11,
    }
}

const WEIGHTS: [AxisWeights; 3] = [
    AxisWeights {
        position: 25.0,
        velocity: 4.0,
        jerk: 0.05,
        snap: 0.001,
    },
    AxisWeights {
        position: 9.0,
        velocity: 0.0,
        jerk: 0.5,
        snap: 0.01,
    },
    AxisWeights {
        position: 100.0,
        velocity: 9.0,
        jerk: 0.005,
        snap: 1e-5,
    },
];

fn matrices(m: &AxisModel) -> (DMatrix<f64>, DMatrix<f64>) {
    let a = DMatrix::from_fn(NX, NX, |i, j| m.a[i][j]);
    let b = DMatrix::from_fn(NX, 1, |i, _| m.b[i]);
    (a, b)
}

fn m4(p: &M4) -> DMatrix<f64> {
    DMatrix::from_fn(NX, NX, |i, j| p[i][j])
}

/// The LQR gain `K = (R + BᵀPB)⁻¹ BᵀPA` of a DARE solution, from matrices.
fn lqr_gain(m: &AxisModel, p: &M4, r: f64) -> DMatrix<f64> {
    let (a, b) = matrices(m);
    let pm = m4(p);
    let hh = r + (b.transpose() * &pm * &b)[(0, 0)];
    (b.transpose() * &pm * &a) / hh
}

/// The inputs of the unconstrained problem of one axis, solved densely (condensed QP,
/// `z* = −H⁻¹ g`): stage weights `q` (diagonal, per step) and `r`, terminal `P`, start `x0`,
/// reference gaps `c_k`.
fn dense_inputs(
    m: &AxisModel,
    n: usize,
    q: V4,
    r: f64,
    terminal: &M4,
    x0: V4,
    gaps: &[V4],
) -> Vec<f64> {
    let (a, b) = matrices(m);
    // x_k = F_k x0 + G_k z + e_k.
    let mut f = DMatrix::<f64>::identity(NX, NX);
    let mut g = DMatrix::<f64>::zeros(NX, n);
    let mut e = DVector::<f64>::zeros(NX);
    let mut hess = DMatrix::<f64>::identity(n, n) * r;
    let mut grad = DVector::<f64>::zeros(n);
    let x0 = DVector::from_row_slice(&x0);
    for k in 0..=n {
        let qk = if k < n {
            DMatrix::from_diagonal(&DVector::from_row_slice(&q))
        } else {
            m4(terminal)
        };
        let offset = &f * &x0 + &e;
        hess += g.transpose() * &qk * &g;
        grad += g.transpose() * &qk * offset;
        if k < n {
            f = &a * f;
            g = &a * g;
            g.column_mut(k).copy_from(&b.column(0));
            e = &a * e + DVector::from_row_slice(&gaps[k]);
        }
    }
    let z = hess.lu().solve(&(-grad)).expect("positive definite");
    z.iter().copied().collect()
}

#[test]
fn the_model_is_the_exact_solution_of_the_quadruple_integrator() {
    // Against the matrix exponential of [[A, B], [0, 0]] h (control::discrete::zoh).
    let h = 0.05;
    let m = AxisModel::new(h);
    let ac = DMatrix::from_fn(NX, NX, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
    let (phi, gamma) =
        crate::control::discrete::zoh(&ac, &DVector::from_row_slice(&[0.0, 0.0, 0.0, 1.0]), h);
    let (_, e) =
        crate::control::discrete::zoh(&ac, &DVector::from_row_slice(&[0.0, 1.0, 0.0, 0.0]), h);
    for i in 0..NX {
        assert!((m.b[i] - gamma[i]).abs() <= 1e-14, "B[{i}]");
        assert!((m.e[i] - e[i]).abs() <= 1e-14, "e[{i}]");
        for j in 0..NX {
            assert!((m.a[i][j] - phi[(i, j)]).abs() <= 1e-14, "A[{i}][{j}]");
        }
    }
}

#[test]
fn the_terminal_cost_solves_the_discrete_riccati_equation() {
    let m = AxisModel::new(0.05);
    for w in WEIGHTS {
        let h = 0.05;
        let q = [w.position * h, w.velocity * h, 0.0, w.jerk * h];
        let r = w.snap * h;
        let p = m.dare(q, r).expect("settles");
        let (_, next) = m.riccati_step(&p, q, r);
        for i in 0..NX {
            for j in 0..NX {
                assert!(
                    (p[i][j] - next[i][j]).abs() <= 1e-11 * p[0][0].abs(),
                    "{p:?}"
                );
            }
        }
    }
}

#[test]
fn unconstrained_mpc_with_the_riccati_terminal_cost_gives_the_lqr_gain_for_any_horizon() {
    let h = 0.05;
    for n in [1, 2, 3, 7, 20, 61] {
        let mut qp = Qp::new(n, h, WEIGHTS, settings(0.0)).expect("qp");
        qp.cache_gains(0.0, 0.0, 0.0);
        for j in 0..3 {
            let lqr = lqr_gain(&qp.model, &qp.terminal[j], qp.r[j]);
            let k0 = qp.first_gain(j).k;
            for i in 0..NX {
                assert!(
                    (k0[i] - lqr[(0, i)]).abs() <= 1e-9 * lqr[(0, i)].abs().max(1.0),
                    "N = {n}, axis {j}: {k0:?} against {lqr}"
                );
            }
            // Independently: the dense unconstrained QP's first input is −K x0.
            let x0 = [0.7, -1.3, 0.4, -2.1];
            let gaps = vec![[0.0; NX]; n];
            let z = dense_inputs(&qp.model, n, qp.q[j], qp.r[j], &qp.terminal[j], x0, &gaps);
            let u_lqr = -(0..NX).map(|i| lqr[(0, i)] * x0[i]).sum::<f64>();
            assert!(
                (z[0] - u_lqr).abs() <= 1e-9 * u_lqr.abs(),
                "{} {u_lqr}",
                z[0]
            );
            // With the stage weight as the terminal cost instead, a short horizon is not LQR.
            if n <= 3 {
                let q = qp.q[j];
                let plain = std::array::from_fn(|i| {
                    std::array::from_fn(|j| if i == j { q[i] } else { 0.0 })
                });
                let z = dense_inputs(&qp.model, n, q, qp.r[j], &plain, x0, &gaps);
                assert!((z[0] - u_lqr).abs() > 1e-3 * u_lqr.abs());
            }
        }
    }
}

/// A moving reference (a sine per axis) sampled as the preview would be.
fn sine_reference(t: f64) -> ReferenceSample {
    let w = DVec3::new(0.8, 1.1, 0.6);
    let amp = DVec3::new(1.0, 0.5, 0.3);
    let s = DVec3::new((w.x * t).sin(), (w.y * t).sin(), (w.z * t).sin());
    let c = DVec3::new((w.x * t).cos(), (w.y * t).cos(), (w.z * t).cos());
    ReferenceSample {
        position_ned: amp * s + DVec3::new(0.0, 0.0, -2.0),
        velocity_ned: amp * w * c,
        acceleration_ned: -amp * w * w * s,
        jerk_ned: -amp * w * w * w * c,
        ..ReferenceSample::default()
    }
}

fn loose() -> Limits {
    Limits {
        tan_tilt: 1e6,
        max_specific_thrust: 1e6,
        max_down_m_s2: 1e6,
        max_jerk_m_s3: 1e6,
        max_snap_m_s4: 1e6,
        g: G,
        max_speed_m_s: 1e6,
        max_vertical_speed_m_s: 1e6,
    }
}

fn load_reference(qp: &mut Qp, t0: f64, h: f64, disturbance: DVec3) {
    for k in 0..=qp.n {
        let r = sine_reference(t0 + k as f64 * h);
        qp.ref_position[k] = r.position_ned;
        qp.ref_velocity[k] = r.velocity_ned;
        qp.ref_acceleration[k] = r.acceleration_ned;
        qp.ref_jerk[k] = r.jerk_ned;
    }
    qp.disturbance = disturbance;
}

#[test]
fn with_loose_bounds_the_constrained_solve_equals_the_closed_form_unconstrained_one() {
    let (h, n) = (0.05, 20);
    let x0 = [
        DVec3::new(0.4, -0.3, -1.5),
        DVec3::new(-0.5, 0.8, 0.2),
        DVec3::new(0.3, 0.1, -0.2),
        DVec3::new(-0.7, 0.4, 0.9),
    ];
    let d = DVec3::new(0.2, -0.1, 0.5);
    let mut admm = Qp::new(n, h, WEIGHTS, settings(0.05)).expect("qp");
    load_reference(&mut admm, 0.3, h, d);
    admm.cold_start();
    let result = admm.solve(x0, &loose());
    assert!(result.converged, "{result:?}");
    // The closed form: the dense condensed QP on each axis, with the reference's gaps.
    let m = admm.model;
    for j in 0..3 {
        let state = |k: usize| {
            let r = sine_reference(0.3 + k as f64 * h);
            [
                r.position_ned[j],
                r.velocity_ned[j],
                r.acceleration_ned[j] - d[j],
                r.jerk_ned[j],
            ]
        };
        // The nominal snap: the reference's jerk differenced over the step.
        let nominal = |k: usize| (state(k + 1)[3] - state(k)[3]) / h;
        let gaps: Vec<V4> = (0..n)
            .map(|k| {
                let next = m.step(state(k), nominal(k), d[j]);
                let r1 = state(k + 1);
                std::array::from_fn(|i| next[i] - r1[i])
            })
            .collect();
        let r0 = state(0);
        let dx0: V4 = std::array::from_fn(|i| x0[i][j] - r0[i]);
        let z = dense_inputs(&m, n, admm.q[j], admm.r[j], &admm.terminal[j], dx0, &gaps);
        for k in 0..n {
            let u = nominal(k) + z[k];
            assert!(
                (admm.u[k][j] - u).abs() <= 1e-8,
                "axis {j} step {k}: {} against {u}",
                admm.u[k][j]
            );
        }
    }
}

#[test]
fn the_thrust_tilt_projection_is_the_nearest_feasible_point() {
    let limits = Limits {
        tan_tilt: 0.6_f64.tan(),
        max_specific_thrust: 25.0,
        max_down_m_s2: 0.9 * G,
        max_jerk_m_s3: 10.0,
        max_snap_m_s4: 40.0,
        g: G,
        max_speed_m_s: 3.0,
        max_vertical_speed_m_s: 2.0,
    };
    let mut seed = 12345u64;
    let mut rand = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..200 {
        let u = DVec3::new(rand() * 40.0, rand() * 40.0, rand() * 40.0);
        let p = limits.project_thrust_tilt(u);
        assert!(limits.input_margin(p).min(0.0) > -1e-9 || p.z > 0.9 * G);
        // Closer than any of a cloud of feasible points.
        for _ in 0..300 {
            let q =
                limits.project_thrust_tilt(DVec3::new(rand() * 30.0, rand() * 30.0, rand() * 30.0));
            assert!(u.distance(p) <= u.distance(q) + 1e-9, "{u} -> {p}, but {q}");
        }
        assert!(p.distance(limits.project_thrust_tilt(p)) <= 1e-12);
    }
}

/// The MPC with every other key at its default (the report's 800 rad/s attitude filter).
pub(crate) fn mpc_config() -> ControllerConfig {
    ControllerConfig {
        position: PositionKind::Mpc,
        ..ControllerConfig::default()
    }
}

/// Closed loop at 1 kHz, the preview sampled from `reference(t)`; calls `each` after every
/// update with the controller and the command.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fly(
    controller: &mut HierarchicalController,
    params: &QuadrotorParams,
    mut s: QuadState,
    reference: impl Fn(f64) -> ReferenceSample,
    plant_mass_kg: f64,
    mass_estimate_kg: f64,
    force_ned: DVec3,
    seconds: f64,
    mut each: impl FnMut(f64, &QuadState, &HierarchicalController, &crate::dynamics::ActuatorCommand),
) -> QuadState {
    let dt = 0.001;
    let mut buffer = Vec::new();
    for i in 0..(seconds / dt).round() as usize {
        let t = i as f64 * dt;
        let request = controller.preview_request();
        buffer.clear();
        for k in 0..request.samples {
            buffer.push(reference(t + k as f64 * request.step_s));
        }
        let preview = ReferencePreview::new(&buffer, request.step_s).expect("samples");
        let cmd = controller.update_previewed(&preview, &s, mass_estimate_kg, dt);
        each(t, &s, controller, &cmd);
        let disturbance = Disturbance {
            force_ned_n: force_ned,
            torque_body_nm: DVec3::ZERO,
        };
        s = step(params, plant_mass_kg, &s, &cmd, &disturbance, dt);
    }
    s
}

#[test]
fn hover_with_zero_error_gives_exactly_the_hover_thrust_and_zero_tilt() {
    let params = QuadrotorParams::default();
    let m_hat = params.mass_kg + 0.1;
    let home = DVec3::new(1.0, -2.0, -3.0);
    let s = QuadState::hovering(home, m_hat, params.gravity_m_s2);
    let mut c = HierarchicalController::new(&mpc_config(), &params).expect("controller");
    c.reset(&s);
    // The fixed point: the vehicle at rest on its reference. Every update (the plans and the
    // feedback between them) commands exactly (m + m̂) g, level.
    let dt = 0.001;
    let hold = ReferenceSample::hold(home);
    let mut buffer = Vec::new();
    for _ in 0..300 {
        let request = c.preview_request();
        buffer.clear();
        buffer.resize(request.samples, hold);
        let preview = ReferencePreview::new(&buffer, request.step_s).expect("samples");
        let cmd = c.update_previewed(&preview, &s, m_hat, dt);
        assert_eq!(cmd.thrust_n, m_hat * params.gravity_m_s2);
        let t = c.telemetry();
        assert_eq!((t.eta_setpoint.x, t.eta_setpoint.y), (0.0, 0.0));
        assert_eq!(t.desired_acceleration_ned, DVec3::ZERO);
    }
    let f = c.figures();
    assert_eq!(f.loop_figures.solves, 6);
    assert_eq!((f.loop_figures.fallbacks, f.beyond_limits), (0, 0));
}

#[test]
fn a_far_set_point_is_reached_without_a_command_beyond_the_limits_where_the_pd_clips() {
    let params = QuadrotorParams::default();
    let m = params.mass_kg;
    let start = QuadState::hovering(DVec3::new(0.0, 0.0, -1.0), m, params.gravity_m_s2);
    let goal = DVec3::new(6.0, -4.0, -4.0);
    let max_tilt = ControllerConfig::default().max_tilt_rad;
    let mut peak_speed: f64 = 0.0;
    let mut config = mpc_config();
    config.mpc.max_speed_m_s = 3.0;
    let mut mpc = HierarchicalController::new(&config, &params).expect("mpc");
    mpc.reset(&start);
    let end = fly(
        &mut mpc,
        &params,
        start,
        |_| ReferenceSample::hold(goal),
        m,
        m,
        DVec3::ZERO,
        12.0,
        |_, s, c, cmd| {
            assert!(cmd.thrust_n <= params.max_thrust_n && cmd.thrust_n.is_finite());
            let t = c.telemetry();
            assert!(t.eta_setpoint.x.abs() <= max_tilt && t.eta_setpoint.y.abs() <= max_tilt);
            peak_speed = peak_speed.max(s.velocity_ned.truncate().length());
        },
    );
    // The limit (3 m/s) binds the plan; the flown peak may pass it by 0.1 m/s (3 %): the
    // plan holds it at its 50 ms knots to its 0.01 m/s tolerance, and the attitude lag the
    // plan does not model adds the rest (measured 3.046 m/s). Issue 32's regression: with a
    // capped solve followed by a cold one, or with the tilt's jerk and snap limits not
    // shrunk below hover thrust, it reached 3.44 m/s (each fix alone: 3.45 and 3.73 m/s).
    assert!(peak_speed > 2.9 && peak_speed < 3.1, "{peak_speed}");
    assert!(
        end.position_ned.distance(goal) < 0.02,
        "{}",
        end.position_ned
    );
    let f = mpc.figures();
    assert_eq!(f.beyond_limits, 0);
    assert!(f.loop_figures.at_constraint >= 1, "{f:?}");
    // A 7.8 m step drives the plan onto its speed limit, where the solves of the first
    // 2.3 s hit the iteration cap (42 of 240; their safe first move is counted); none leaves
    // the limits.
    assert!(
        f.loop_figures.fallbacks > 0 && f.loop_figures.fallbacks <= 50,
        "{f:?}"
    );
    // The PD on the same step asks for more than the tilt limit and has it clipped.
    let mut pd = HierarchicalController::new(&ControllerConfig::default(), &params).expect("pd");
    pd.reset(&start);
    fly(
        &mut pd,
        &params,
        start,
        |_| ReferenceSample::hold(goal),
        m,
        m,
        DVec3::ZERO,
        8.0,
        |_, _, _, _| {},
    );
    assert!(pd.figures().beyond_limits > 100, "{:?}", pd.figures());
}

#[test]
fn a_thrust_loss_the_estimator_reads_as_payload_leaves_no_steady_error_offset_free() {
    // Issue 32's fault sweep: rotors that give 73 % of the command, and an estimator that
    // (as the momentum observer does) reads the loss as mass, m̂ = m / 0.73. The command's
    // thrust at m̂ then holds the vehicle up; the disturbance estimate must not undo that.
    // (It did when it modelled the acceleration from the rotors' actual thrust over m̂:
    // d̂ = -g (1 - 0.73) upwards, and the vehicle hung 0.58 m low in the sweep, measured.)
    let params = QuadrotorParams::default();
    let (m, effectiveness) = (params.mass_kg, 0.73);
    let weak = QuadrotorParams {
        max_thrust_n: params.max_thrust_n * effectiveness,
        max_torque_nm: params.max_torque_nm.map(|t| t * effectiveness),
        ..params.clone()
    };
    let home = DVec3::new(0.0, 0.0, -2.0);
    let mut s = QuadState::hovering(home, m, params.gravity_m_s2);
    let mut c = HierarchicalController::new(&mpc_config(), &params).expect("mpc");
    c.reset(&s);
    let dt = 0.001;
    let reference = ReferenceSample::hold(home);
    for _ in 0..12_000 {
        let request = c.preview_request();
        let buffer = vec![reference; request.samples];
        let preview = ReferencePreview::new(&buffer, request.step_s).expect("samples");
        let mut cmd = c.update_previewed(&preview, &s, m / effectiveness, dt);
        cmd.thrust_n *= effectiveness;
        cmd.torque_body_nm *= effectiveness;
        s = step(&weak, m, &s, &cmd, &Disturbance::default(), dt);
    }
    let error = s.position_ned.distance(home);
    assert!(error < 1e-3, "{error} m");
}

#[test]
fn an_unknown_load_and_a_steady_push_leave_no_steady_error_offset_free_and_one_without() {
    let params = QuadrotorParams::default();
    let m = params.mass_kg;
    let home = DVec3::new(0.0, 0.0, -2.0);
    let start = QuadState::hovering(home, m, params.gravity_m_s2);
    let push = DVec3::new(0.25, -0.15, 0.0);
    let run = |offset_free: bool| {
        let mut config = mpc_config();
        config.mpc.offset_free = offset_free;
        let mut c = HierarchicalController::new(&config, &params).expect("mpc");
        c.reset(&start);
        // The plant carries 0.1 kg the controller does not know about.
        let end = fly(
            &mut c,
            &params,
            start,
            |_| ReferenceSample::hold(home),
            m + 0.1,
            m,
            push,
            12.0,
            |_, _, _, _| {},
        );
        end.position_ned.distance(home)
    };
    let with = run(true);
    let without = run(false);
    assert!(with < 1e-3, "offset-free: {with} m");
    // Without: about |(g Δm/m_total, push/m)| / k_p, centimetres.
    assert!(without > 0.02, "without: {without} m");
}

#[test]
fn an_iteration_cap_too_small_falls_back_to_a_command_inside_the_limits_and_counts_it() {
    let params = QuadrotorParams::default();
    let m = params.mass_kg;
    let start = QuadState::hovering(DVec3::new(0.0, 0.0, -1.0), m, params.gravity_m_s2);
    let goal = DVec3::new(2.0, 0.0, -1.0);
    let mut config = mpc_config();
    config.mpc.max_iterations = 1;
    let mut c = HierarchicalController::new(&config, &params).expect("mpc");
    c.reset(&start);
    let end = fly(
        &mut c,
        &params,
        start,
        |_| ReferenceSample::hold(goal),
        m,
        m,
        DVec3::ZERO,
        10.0,
        |_, _, c, cmd| {
            assert!(cmd.thrust_n <= params.max_thrust_n && cmd.thrust_n.is_finite());
            assert!(c.telemetry().eta_setpoint.y.abs() <= config.max_tilt_rad);
        },
    );
    let f = c.figures().loop_figures;
    assert!(f.fallbacks > 0 && f.fallbacks <= f.solves, "{f:?}");
    assert_eq!(f.max_iterations, 1);
    assert!(
        end.position_ned.distance(goal) < 0.05,
        "{}",
        end.position_ned
    );
}

/// The largest tracking error after 2 s on the sine reference, attitude filter `filter_rad_s`.
fn worst_sine_error(filter_rad_s: f64) -> f64 {
    let params = QuadrotorParams::default();
    let m = params.mass_kg;
    let r0 = sine_reference(0.0);
    let mut s = QuadState::hovering(r0.position_ned, m, params.gravity_m_s2);
    s.velocity_ned = r0.velocity_ned;
    let config = ControllerConfig {
        filter_natural_freq_rad_s: filter_rad_s,
        ..mpc_config()
    };
    let mut c = HierarchicalController::new(&config, &params).expect("mpc");
    c.reset(&s);
    let mut worst: f64 = 0.0;
    fly(
        &mut c,
        &params,
        s,
        sine_reference,
        m,
        m,
        DVec3::ZERO,
        10.0,
        |t, s, _, _| {
            if t > 2.0 {
                worst = worst.max(s.position_ned.distance(sine_reference(t).position_ned));
            }
        },
    );
    worst
}

#[test]
fn tracking_a_moving_reference_follows_it_within_millimetres() {
    // At the report's 800 rad/s: 9.6 mm. There (ω_n dt = 0.8 at 1 kHz) the attitude loop
    // itself tracks its set-point 16 times worse than at 200 rad/s (2.8 mrad against
    // 0.18 mrad), which the plan does not model; at 200 rad/s: 2.1 mm.
    let worst = worst_sine_error(800.0);
    assert!(worst < 0.01, "{worst}");
    let worst = worst_sine_error(200.0);
    assert!(worst < 0.004, "{worst}");
}

#[test]
fn validate_names_the_bad_mpc_field() {
    let bad = |f: fn(&mut MpcConfig)| {
        let mut c = MpcConfig::default();
        f(&mut c);
        c.validate().unwrap_err().field
    };
    assert!(MpcConfig::default().validate().is_ok());
    assert_eq!(MpcConfig::default().steps(), 20);
    assert_eq!(bad(|c| c.step_s = 0.0), "mpc.step_s");
    assert_eq!(bad(|c| c.horizon_s = 1.01), "mpc.horizon_s");
    assert_eq!(
        bad(|c| c.position_weight[1] = -1.0),
        "mpc.position_weight[1]"
    );
    assert_eq!(
        bad(|c| c.velocity_weight[2] = f64::NAN),
        "mpc.velocity_weight[2]"
    );
    assert_eq!(bad(|c| c.disturbance_gain = 1.5), "mpc.disturbance_gain");
    assert_eq!(bad(|c| c.max_iterations = 0), "mpc.max_iterations");
    assert_eq!(bad(|c| c.admm_rho = 0.0), "mpc.admm_rho");
}
