//! The estimators against closed forms and independent references written from the report's
//! equations (section 3.3) and transfer functions, tight enough that a wrong gain fails
//! (`K1 = 3` instead of 15 fails the first tests here by orders of magnitude).
//!
//! The pickup experiment: a vehicle of nominal mass `m` hovers with thrust `m g`; at a
//! sample instant the plant's mass becomes `m + Δm` (the report's mass switch) and the thrust
//! stays. The vehicle then falls with `a = Δm g / (m + Δm)`, and the external force the
//! nominal model cannot explain is a step, `w_z = m a = Δm (g − a)` from that instant on,
//! constant for ever. RK4 integrates the constant acceleration exactly, so the momentum
//! increments the observer sees are exact and its output must match the closed form to
//! rounding.

use glam::DVec3;

use super::*;
use crate::dynamics::{ActuatorCommand, Disturbance, QuadrotorParams, step};
use crate::golden::{assert_golden, row_major};

const M: f64 = 0.3;
const DM: f64 = 0.1;
const G: f64 = 9.81;
/// The report's K1 (test 1), ITAE ω_n (test 2), Ts and low-pass cut-off, written out here on
/// purpose: the references must not read the defaults they check.
const K1: f64 = 15.0;
const WN3: f64 = 13.0;
const TS: f64 = 0.05;
const WC: f64 = 1.0;

/// The external z force after the pickup [N].
fn pickup_wrench() -> f64 {
    M * DM * G / (M + DM)
}

/// Runs the pickup with `config`; returns, per sample `n = 1..=samples`, the observer's z
/// force and mass estimate.
fn pickup(config: &EstimatorConfig, samples: usize) -> Vec<(f64, f64)> {
    let params = QuadrotorParams::default();
    let mut observer = MomentumObserver::new(config, &params).expect("valid config");
    let mut s = QuadState::hovering(DVec3::new(0.0, 0.0, -1000.0), M, G);
    observer.reset(0.0, &EstimatorInput::from_state(&s));
    let cmd = ActuatorCommand {
        thrust_n: M * G,
        torque_body_nm: DVec3::ZERO,
    };
    let steps_per_sample = (TS / 0.001).round() as usize;
    (0..samples)
        .map(|_| {
            for _ in 0..steps_per_sample {
                s = step(&params, M + DM, &s, &cmd, &Disturbance::default(), 0.001);
            }
            let mass = observer.update(&EstimatorInput::from_state(&s));
            assert_eq!(observer.payload_mass_kg(), mass);
            // No torque, no lateral force: those channels stay at zero.
            let (force, torque) = observer.wrench_estimate();
            assert!(force.truncate().length() + torque.length() < 1e-12);
            (force.z, mass)
        })
        .collect()
}

fn config(order: u8, discretisation: Discretisation) -> EstimatorConfig {
    let mut c = EstimatorConfig {
        order,
        ..Default::default()
    };
    c.momentum.readout = MassReadout::Weight;
    c.momentum.discretisation = discretisation;
    c
}

/// `y[n]` of `y[n] = α y[n−1] + (1 − α) c (1 − β pⁿ)`, `y[0] = 0`, in closed form:
/// `y[n] = c − D pⁿ + (D − c) αⁿ` with `D = (1 − α) c β p / (p − α)`.
fn lowpass_of_exponential_step(c: f64, p: f64, beta: f64, alpha: f64, n: i32) -> f64 {
    let d = (1.0 - alpha) * c * beta * p / (p - alpha);
    c - d * p.powi(n) + (d - c) * alpha.powi(n)
}

#[test]
fn first_order_observer_after_a_pickup_is_one_minus_exp_minus_k1_t_then_the_lowpass() {
    // Exact ZOH: ŵ(nTs) = w (1 − e^{−K1 n Ts}), the continuous observer at the samples; the
    // read-out Δm = ŵ/g then passes the low-pass y[n] = α y[n−1] + (1 − α) u[n], α = e^{−ωc Ts}.
    let w = pickup_wrench();
    let p = (-K1 * TS).exp();
    let alpha = (-WC * TS).exp();
    for (k, (w_hat, mass)) in pickup(&config(1, Discretisation::ExactZoh), 120)
        .into_iter()
        .enumerate()
    {
        let n = k as i32 + 1;
        let t = f64::from(n) * TS;
        assert!(
            (w_hat - w * (1.0 - (-K1 * t).exp())).abs() < 1e-10,
            "t = {t}: {w_hat}"
        );
        let expected = lowpass_of_exponential_step(w / G, p, 1.0, alpha, n);
        assert!(
            (mass - expected).abs() < 1e-12,
            "t = {t}: {mass} vs {expected}"
        );
    }
}

#[test]
fn first_order_forward_euler_observer_is_one_minus_quarter_to_the_n() {
    // Forward Euler: pole 1 − K1 Ts = 0.25, so ŵ[n] = w (1 − 0.25ⁿ); the forward-Euler
    // low-pass y[n] = (1 − ωc Ts) y[n−1] + ωc Ts u[n−1] sees the read-out one sample late.
    let w = pickup_wrench();
    let p = 1.0 - K1 * TS;
    let alpha = 1.0 - WC * TS;
    for (k, (w_hat, mass)) in pickup(&config(1, Discretisation::ForwardEuler), 120)
        .into_iter()
        .enumerate()
    {
        let n = k as i32 + 1;
        assert!(
            (w_hat - w * (1.0 - p.powi(n))).abs() < 1e-10,
            "n = {n}: {w_hat}"
        );
        let expected = lowpass_of_exponential_step(w / G, p, 1.0 / p, alpha, n);
        assert!(
            (mass - expected).abs() < 1e-12,
            "n = {n}: {mass} vs {expected}"
        );
    }
}

/// The report's `G3 = ωn³ / (s³ + 1.75 ωn s² + 2.15 ωn² s + ωn³)` in controllable canonical
/// form (`ẋ = A x + B u`, `y = ωn³ x₁`): written from the transfer function, not from the
/// observer's chain of gains.
fn itae_canonical() -> ([[f64; 3]; 3], f64) {
    let (a0, a1, a2) = (WN3.powi(3), 2.15 * WN3 * WN3, 1.75 * WN3);
    ([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-a0, -a1, -a2]], a0)
}

fn canonical_rate(a: &[[f64; 3]; 3], x: &[f64; 3], u: f64) -> [f64; 3] {
    std::array::from_fn(|i| {
        a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2] + if i == 2 { u } else { 0.0 }
    })
}

#[test]
fn third_order_observer_after_a_pickup_follows_the_itae_step_response() {
    // The continuous unit-step response of G3, integrated finely with RK4, at every sample.
    let w = pickup_wrench();
    let (a, c) = itae_canonical();
    let mut x = [0.0; 3];
    let h = 1e-5;
    let per_sample = (TS / h).round() as usize;
    for (k, (w_hat, _)) in pickup(&config(3, Discretisation::ExactZoh), 30)
        .into_iter()
        .enumerate()
    {
        for _ in 0..per_sample {
            let k1 = canonical_rate(&a, &x, 1.0);
            let k2 = canonical_rate(&a, &std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]), 1.0);
            let k3 = canonical_rate(&a, &std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]), 1.0);
            let k4 = canonical_rate(&a, &std::array::from_fn(|i| x[i] + h * k3[i]), 1.0);
            x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
        }
        let expected = w * c * x[0];
        assert!(
            (w_hat - expected).abs() < 1e-9,
            "n = {}: {w_hat} vs {expected}",
            k + 1
        );
    }
}

#[test]
fn third_order_forward_euler_observer_is_g3_at_s_equal_z_minus_one_over_ts() {
    // Forward Euler of any realisation of G3 has the same response (it commutes with a change
    // of state basis): iterate the canonical form's x[k] = (I + A Ts) x[k−1] + B Ts u.
    let w = pickup_wrench();
    let (a, c) = itae_canonical();
    let mut x = [0.0; 3];
    for (k, (w_hat, _)) in pickup(&config(3, Discretisation::ForwardEuler), 60)
        .into_iter()
        .enumerate()
    {
        let d = canonical_rate(&a, &x, 1.0);
        x = std::array::from_fn(|i| x[i] + TS * d[i]);
        let expected = w * c * x[0];
        assert!(
            (w_hat - expected).abs() < 1e-10,
            "n = {}: {w_hat} vs {expected}",
            k + 1
        );
    }
}

#[test]
fn forward_euler_third_order_is_stable_but_barely_damped_at_the_reports_sample_time() {
    // Poles 1 + λ Ts of the ITAE roots λ: the complex pair's modulus is 0.9589 at Ts = 0.05 s
    // (estimated as ‖Φᵏ‖^{1/k}) and crosses 1 at Ts = 0.0568 s.
    let params = QuadrotorParams::default();
    let observer = MomentumObserver::new(&config(3, Discretisation::ForwardEuler), &params)
        .expect("valid config");
    let phi = observer.transition_matrix();
    let mut power = phi.clone();
    let k = 2048;
    for _ in 1..k {
        power = &power * phi;
    }
    let norm: f64 = power
        .row_iter()
        .map(|row| row.abs().sum())
        .fold(0.0, f64::max);
    let radius = norm.powf(1.0 / f64::from(k));
    assert!((radius - 0.95887).abs() < 1.5e-3, "{radius}");
    let at = |ts: f64| config(3, Discretisation::ForwardEuler).with_sample_time(ts);
    assert!(at(0.05).validate().is_ok());
    assert!(at(0.056).validate().is_ok());
    let err = at(0.058).validate().unwrap_err();
    assert_eq!(err.field, "momentum.discretisation");
    // The exact discretisation is stable at any sample time; order 1 with forward Euler up
    // to K1 Ts < 2.
    assert!(
        config(3, Discretisation::ExactZoh)
            .with_sample_time(0.5)
            .validate()
            .is_ok()
    );
    assert!(
        config(1, Discretisation::ForwardEuler)
            .with_sample_time(0.13)
            .validate()
            .is_ok()
    );
    assert!(
        config(1, Discretisation::ForwardEuler)
            .with_sample_time(0.134)
            .validate()
            .is_err()
    );
}

#[test]
fn forward_euler_lowpass_must_be_stable() {
    let mut c = config(1, Discretisation::ForwardEuler);
    c.lowpass_rad_s = 1.9 / TS;
    assert!(c.validate().is_ok());
    c.lowpass_rad_s = 2.0 / TS;
    assert_eq!(c.validate().unwrap_err().field, "momentum.discretisation");
}

#[test]
fn discretisation_key_reads_kebab_case_and_defaults_to_exact_zoh() {
    let gains: MomentumGains = toml::from_str("discretisation = \"forward-euler\"").unwrap();
    assert_eq!(gains.discretisation, Discretisation::ForwardEuler);
    let gains: MomentumGains = toml::from_str("discretisation = \"exact-zoh\"").unwrap();
    assert_eq!(gains.discretisation, Discretisation::ExactZoh);
    assert_eq!(
        MomentumGains::default().discretisation,
        Discretisation::ExactZoh
    );
    assert!(toml::from_str::<MomentumGains>("discretisation = \"euler\"").is_err());
}

impl EstimatorConfig {
    fn with_sample_time(mut self, ts: f64) -> Self {
        self.sample_time_s = ts;
        self
    }
}

/// An independent EKF on `[v; Δm]` written with glam's 4×4 matrices and a 4×4 inverse (the
/// filter itself uses nalgebra and a Cholesky solve): predict with the trapezoid thrust,
/// update with the measured velocity.
struct ReferenceEkf {
    x: glam::DVec4,
    p: glam::DMat4,
    previous_thrust: DVec3,
}

impl ReferenceEkf {
    fn update(&mut self, tuning: &EkfTuning, input: &EstimatorInput) {
        use glam::{DMat4, DVec4};
        let ts = TS;
        let thrust = crate::dynamics::rpy::body_z_in_world(input.attitude_rpy) * input.thrust_n;
        let t_mean = (self.previous_thrust + thrust) * 0.5;
        self.previous_thrust = thrust;
        let m_tot = M + self.x.w;
        let v = self.x.truncate() + (DVec3::Z * G - t_mean / m_tot) * ts;
        let x_pred = v.extend(self.x.w);
        let d = t_mean * (ts / (m_tot * m_tot));
        // Columns of F (identity plus ∂v/∂Δm in the last column).
        let f = DMat4::from_cols(DVec4::X, DVec4::Y, DVec4::Z, d.extend(1.0));
        let qa = tuning.acceleration_noise_m_s2.powi(2) * ts;
        let q = DMat4::from_diagonal(DVec4::new(
            qa,
            qa,
            qa,
            tuning.mass_random_walk_kg.powi(2) * ts,
        ));
        let p_pred = f * self.p * f.transpose() + q;
        let r = tuning.velocity_noise_m_s.powi(2);
        let h = DMat4::from_diagonal(DVec4::new(1.0, 1.0, 1.0, 0.0));
        // S padded with a 1 in the unmeasured corner, so that its inverse is block diagonal.
        let s = h * p_pred * h + DMat4::from_diagonal(DVec4::new(r, r, r, 1.0));
        let k = p_pred * h * s.inverse();
        let innovation = (input.velocity_ned - v).extend(0.0);
        self.x = x_pred + k * innovation;
        self.p = (DMat4::IDENTITY - k * h) * p_pred;
    }
}

#[test]
fn ekf_matches_an_independent_matrix_implementation_on_a_tilted_pickup() {
    // A tilted, yawing vehicle with a varying thrust picks up 0.1 kg: the filter's mass and
    // its standard deviation follow the glam reference at every sample.
    let params = QuadrotorParams::default();
    let config = EstimatorConfig {
        kind: EstimatorKind::Ekf,
        ..Default::default()
    };
    let tuning = config.ekf;
    let mut ekf = MassEkf::new(&config, &params);
    let mut s = QuadState {
        attitude_rpy: DVec3::new(0.1, -0.15, 0.4),
        velocity_ned: DVec3::new(0.3, -0.2, 0.1),
        ..QuadState::hovering(DVec3::new(0.0, 0.0, -1000.0), M, G)
    };
    let input = EstimatorInput::from_state(&s);
    ekf.reset(0.0, &input);
    let mut reference = ReferenceEkf {
        x: input.velocity_ned.extend(0.0),
        p: glam::DMat4::from_diagonal(glam::DVec4::new(
            tuning.velocity_noise_m_s.powi(2),
            tuning.velocity_noise_m_s.powi(2),
            tuning.velocity_noise_m_s.powi(2),
            tuning.initial_mass_std_kg.powi(2),
        )),
        previous_thrust: crate::dynamics::rpy::body_z_in_world(input.attitude_rpy) * input.thrust_n,
    };
    for n in 0..200 {
        let cmd = ActuatorCommand {
            thrust_n: M * G * (1.1 + 0.1 * (0.3 * f64::from(n)).sin()),
            torque_body_nm: DVec3::new(0.002, -0.001, 0.003),
        };
        for _ in 0..50 {
            s = step(&params, M + DM, &s, &cmd, &Disturbance::default(), 0.001);
        }
        let input = EstimatorInput::from_state(&s);
        let mass = ekf.update(&input);
        reference.update(&tuning, &input);
        assert!(
            (mass - reference.x.w).abs() < 1e-12,
            "n = {n}: {mass} vs {}",
            reference.x.w
        );
        assert!(
            (ekf.mass_std_kg() - reference.p.w_axis.w.sqrt()).abs() < 1e-12,
            "n = {n}"
        );
    }
    // And it found the payload.
    assert!(
        (ekf.payload_mass_kg() - DM).abs() < 5e-3,
        "{}",
        ekf.payload_mass_kg()
    );
}

#[test]
fn near_free_fall_the_compensated_readout_holds_its_estimate() {
    // The estimate starts at 0.05 kg (the truth is 0.1 kg) and the rotors drop to 0.05 N:
    // the vehicle nearly falls freely, g − â_z settles at 0.05 / 0.4 = 0.125 m/s², below the
    // 1 m/s² where the mass is deemed unobservable, so the estimate holds from then on
    // instead of converging on ŵ_z / (g − â_z) (which would reach 0.1 kg).
    let params = QuadrotorParams::default();
    let mut observer =
        MomentumObserver::new(&EstimatorConfig::default(), &params).expect("valid config");
    let mut s = QuadState::hovering(DVec3::new(0.0, 0.0, -1000.0), M + DM, G);
    observer.reset(0.05, &EstimatorInput::from_state(&s));
    let cmd = ActuatorCommand {
        thrust_n: 0.05,
        torque_body_nm: DVec3::ZERO,
    };
    let mut estimates = Vec::new();
    for _ in 0..60 {
        for _ in 0..50 {
            s = step(&params, M + DM, &s, &cmd, &Disturbance::default(), 0.001);
        }
        estimates.push(observer.update(&EstimatorInput::from_state(&s)));
    }
    let held = estimates[20];
    assert!(estimates[20..].iter().all(|e| *e == held), "{estimates:?}");
    // Held where g − â_z crossed 1 m/s², between the start and the truth.
    assert!(held > 0.05 && held < 0.09, "{held}");
}

#[test]
fn every_channel_of_the_wrench_converges_to_the_external_force_and_generalized_torque() {
    // A constant external force (NED) and body torque on a hovering vehicle that then drifts
    // and turns: ŵ settles on the force and on Qᵀ(η) τ_ext, channel by channel.
    let params = QuadrotorParams::default();
    let force = DVec3::new(0.1, -0.2, 0.05);
    let torque = DVec3::new(0.01, -0.02, 0.015);
    let disturbance = Disturbance {
        force_ned_n: force,
        torque_body_nm: torque,
    };
    for order in [1, 3] {
        for discretisation in [Discretisation::ExactZoh, Discretisation::ForwardEuler] {
            let mut observer = MomentumObserver::new(&config(order, discretisation), &params)
                .expect("valid config");
            let mut s = QuadState::hovering(DVec3::new(0.0, 0.0, -1000.0), M, G);
            observer.reset(0.0, &EstimatorInput::from_state(&s));
            // The rotors' own torque is part of the model, not of the estimate.
            let cmd = ActuatorCommand {
                thrust_n: M * G,
                torque_body_nm: DVec3::new(0.005, 0.004, -0.003),
            };
            for _ in 0..60 {
                for _ in 0..50 {
                    s = step(&params, M, &s, &cmd, &disturbance, 0.001);
                }
                observer.update(&EstimatorInput::from_state(&s));
            }
            let (f_hat, tau_hat) = observer.wrench_estimate();
            let generalized = crate::dynamics::rpy::q_matrix(s.attitude_rpy).transpose() * torque;
            let label = format!("order {order} {discretisation:?}");
            // Forward Euler takes the model (the turning thrust vector) at the start of each
            // interval: biased by about half its change over a sample (measured up to 14 %
            // here), where the trapezoid of the exact discretisation is within 0.1 %. The
            // generalized torque turns with the vehicle: the observer's lag costs up to 2 %.
            let tolerance = match discretisation {
                Discretisation::ExactZoh => 1e-3,
                Discretisation::ForwardEuler => 0.2,
            };
            assert!(
                (f_hat - force).length() < tolerance * force.length(),
                "{label}: {f_hat}"
            );
            assert!(
                (tau_hat - generalized).length() < tolerance.max(5e-2) * torque.length(),
                "{label}: {tau_hat} vs {generalized}"
            );
        }
    }
}

/// The observer chain's discretisations (orders 1 and 3, exact ZOH and forward Euler, at the
/// report's `Ts = 0.05 s`, and ZOH at 0.4 s where the exponential needs more squarings)
/// against the values of the pre-nalgebra code ([`crate::golden`]).
#[test]
fn observer_discretisations_reproduce_the_golden_values() {
    let gains = MomentumGains::default();
    let (zoh, euler) = (Discretisation::ExactZoh, Discretisation::ForwardEuler);
    let cases = [
        (1, zoh, 0.05, OBS1_ZOH_PHI, OBS1_ZOH_GAMMA),
        (1, euler, 0.05, OBS1_EULER_PHI, OBS1_EULER_GAMMA),
        (3, zoh, 0.05, OBS3_ZOH_PHI, OBS3_ZOH_GAMMA),
        (3, euler, 0.05, OBS3_EULER_PHI, OBS3_EULER_GAMMA),
        (3, zoh, 0.4, OBS3_ZOH_SLOW_PHI, OBS3_ZOH_SLOW_GAMMA),
    ];
    for (order, how, ts, phi_golden, gamma_golden) in cases {
        let order = ObserverOrder::from_key(order).expect("1 or 3");
        let (phi, gamma) = momentum::discretise(how, &gains.chain(order), ts);
        let name = format!("order {order} {how:?} at {ts} s");
        assert_golden(&format!("{name}: phi"), &row_major(&phi), phi_golden, 1e-3);
        assert_golden(
            &format!("{name}: gamma"),
            gamma.as_slice(),
            gamma_golden,
            1e-3,
        );
    }
}

const OBS1_ZOH_PHI: &str = "\
    4.72366552741014467e-1";

const OBS1_ZOH_GAMMA: &str = "\
    5.27633447258985200e-1";

const OBS1_EULER_PHI: &str = "\
    2.50000000000000000e-1";

const OBS1_EULER_GAMMA: &str = "\
    7.50000000000000000e-1";

const OBS3_ZOH_PHI: &str = "\
    9.66262190866021498e-1 -1.13006238814215842e-1 -1.52860207760440930e-1 \
    7.02267228166486346e-1 6.67764282912470475e-1 -4.83104312360058685e-1 \
    2.98497907953550023e-1 5.75136531698658637e-1 9.26277512138116432e-2";

const OBS3_ZOH_GAMMA: &str = "\
    2.99604255708635747e-1 1.13072801281101740e-1 3.37378091339787314e-2";

const OBS3_EULER_PHI: &str = "\
    1.00000000000000000e0 0.00000000000000000e0 -3.02325581395348875e-1 \
    7.98571428571428488e-1 1.00000000000000000e0 -7.98571428571428488e-1 \
    0.00000000000000000e0 1.13749999999999996e0 -1.37499999999999956e-1";

const OBS3_EULER_GAMMA: &str = "\
    3.02325581395348875e-1 0.00000000000000000e0 0.00000000000000000e0";

const OBS3_ZOH_SLOW_PHI: &str = "\
    -1.07354185062732491e-2 2.23454214218397409e-2 1.02804439445815920e-2 \
    -8.61788929464471914e-2 4.82884160779864305e-2 4.28424562583362978e-2 \
    -5.90238345842594991e-2 -3.86801703414881223e-2 8.69685864194744973e-2";

const OBS3_ZOH_SLOW_GAMMA: &str = "\
    9.78109553139853816e-1 9.95048020610126538e-1 1.01073541850627424e0";
