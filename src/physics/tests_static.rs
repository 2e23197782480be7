//! Static tests of the coupled tension solve (N cables on one load) and the short-cable
//! limit against the rigid model of `dynamics::step`.

use super::fixtures::{DT, G, load, pair, vehicle};
use super::{BodySet, Cable, CableMode, Motion};
use crate::DVec3;
use crate::dynamics::{self, ActuatorCommand, Disturbance, QuadState, QuadrotorParams};

const LOAD_AT: DVec3 = DVec3::new(1.0, -2.0, -5.0);

/// Unit vector from the `k`-th of `n` attach points to the load, `beta` off the vertical.
fn cable_direction(k: usize, n: usize, beta_rad: f64) -> DVec3 {
    let phi = 2.0 * std::f64::consts::PI * k as f64 / n as f64 + 0.3;
    DVec3::new(
        beta_rad.sin() * phi.cos(),
        beta_rad.sin() * phi.sin(),
        beta_rad.cos(),
    )
}

/// `n` cables of `length_m` to one load of `load_kg` from vehicles made by `make(k, q_k)`.
fn star(
    n: usize,
    load_kg: f64,
    length_m: f64,
    beta_rad: f64,
    make: impl Fn(DVec3) -> super::Vehicle,
) -> BodySet {
    let vehicles = (0..n)
        .map(|k| make(cable_direction(k, n, beta_rad)))
        .collect();
    let cables = (0..n)
        .map(|k| Cable {
            vehicle: k,
            load: 0,
            length_m,
        })
        .collect();
    BodySet::new(
        G,
        vehicles,
        vec![load(load_kg, LOAD_AT, DVec3::ZERO)],
        cables,
    )
    .expect("valid")
}

fn check_static_share(set: &mut BodySet, n: usize, load_kg: f64, beta_rad: f64) {
    let share = load_kg * G / (n as f64 * beta_rad.cos());
    let start: Vec<DVec3> = set
        .vehicles()
        .iter()
        .map(|v| v.state.position_ned)
        .collect();
    for _ in 0..1000 {
        set.step(DT);
        for (c, status) in set.status().iter().enumerate() {
            assert_eq!(status.mode, CableMode::Taut, "cable {c} of {n}");
            let relative = status.tension_n / share - 1.0;
            assert!(
                relative.abs() <= 1e-9,
                "cable {c} of {n}: {} N, share {share} N",
                status.tension_n
            );
        }
    }
    assert!(
        (set.loads()[0].position_ned - LOAD_AT).length() <= 1e-9,
        "the load moved"
    );
    for (v, p0) in set.vehicles().iter().zip(&start) {
        assert!(
            (v.state.position_ned - *p0).length() <= 1e-9,
            "a vehicle moved"
        );
    }
}

#[test]
fn n_cables_from_fixed_points_share_the_weight_as_m_g_over_n_cos_beta() {
    let beta = 30f64.to_radians();
    // Three cables are determinate; four and six pin the load statically indeterminately,
    // where the even share is the minimum-norm answer.
    for n in [1, 2, 3, 4, 6] {
        // One cable at β cannot hold a load still: only the plumb line there.
        let beta = if n == 1 { 0.0 } else { beta };
        let mut set = star(n, 0.5, 1.0, beta, |q| {
            vehicle(0.3, LOAD_AT - q, Motion::Pinned)
        });
        check_static_share(&mut set, n, 0.5, beta);
    }
}

#[test]
fn n_tilted_vehicles_hold_a_load_still_each_carrying_m_g_over_n_cos_beta() {
    let (m_q, m_l, beta) = (0.3, 0.4, 35f64.to_radians());
    for n in 2..=6 {
        let share = m_l * G / (n as f64 * beta.cos());
        let mut set = star(n, m_l, 1.5, beta, |q| {
            // Thrust f R e3 = m_Q g e3 + t q balances gravity and the cable: tilt the body z
            // axis along it (yaw zero: R e3 = (cφ sθ, −sφ, cφ cθ)).
            let thrust = DVec3::new(0.0, 0.0, m_q * G) + q * share;
            let z = thrust.normalize();
            let mut v = vehicle(m_q, LOAD_AT - q * 1.5, Motion::AttitudeLocked);
            v.state.attitude_rpy = DVec3::new((-z.y).asin(), z.x.atan2(z.z), 0.0);
            v.state.thrust_n = thrust.length();
            v
        });
        check_static_share(&mut set, n, m_l, beta);
    }
}

#[test]
fn a_short_cable_flies_like_the_rigid_model() {
    let lag = QuadrotorParams {
        motor_time_constant_s: 0.02,
        ..QuadrotorParams::default()
    };
    for (params, length) in [(QuadrotorParams::default(), 1e-3), (lag, 1e-2)] {
        let (m_q, m_l) = (params.mass_kg, 0.1);
        let total = m_q + m_l;
        let start = DVec3::new(0.0, 0.0, -5.0);
        let mut lifter = vehicle(m_q, start, Motion::Free);
        lifter.params = params.clone();
        lifter.state = QuadState::hovering(start, total, G);
        let mut set = pair(
            lifter,
            load(m_l, start + DVec3::new(0.0, 0.0, length), DVec3::ZERO),
            length,
        );
        // The rigid model's point mass sits at the pair's centre of mass, m_L l / (m_Q + m_L)
        // below the vehicle.
        let com_offset = m_l * length / total;
        let mut rigid = QuadState::hovering(set.centre_of_mass_ned(), total, G);
        for k in 0..5000 {
            let t = k as f64 * DT;
            // Open loop: thrust about the weight, a roll and pitch wobble.
            let command = ActuatorCommand {
                thrust_n: total * G * (1.0 + 0.2 * (1.3 * t).sin()),
                torque_body_nm: DVec3::new(0.05 * (2.0 * t).sin(), 0.03 * (1.1 * t).cos(), 0.01),
            };
            rigid = dynamics::step(
                &params,
                total,
                &rigid,
                &command,
                &Disturbance::default(),
                DT,
            );
            set.set_command(0, command, Disturbance::default());
            set.step(DT);
            let uav = &set.vehicles()[0].state;
            // The attitude is the same model with the same inputs: the same bits.
            assert_eq!(uav.attitude_rpy, rigid.attitude_rpy, "step {k}");
            assert_eq!(uav.attitude_rate, rigid.attitude_rate, "step {k}");
            assert_eq!(uav.thrust_n, rigid.thrust_n, "step {k}: the same rotor lag");
            // The centre of mass obeys the rigid model's translational equation.
            let com = set.centre_of_mass_ned();
            assert!(
                (com - rigid.position_ned).length() < 1e-9,
                "step {k}: centre of mass off by {}",
                (com - rigid.position_ned).length()
            );
            // The vehicle sits m_L l / (m_Q + m_L) from it at most.
            let gap = (uav.position_ned - rigid.position_ned).length();
            assert!(
                gap <= com_offset + 1e-9,
                "l = {length}: step {k}: {gap} m from the rigid model"
            );
            assert_eq!(set.status()[0].mode, CableMode::Taut);
        }
        assert_eq!(set.capped_steps(), 0);
    }
}

#[test]
fn bad_sets_are_refused_with_the_field_named() {
    let ok_vehicle = || vehicle(0.3, DVec3::ZERO, Motion::Free);
    let ok_load = || load(0.1, DVec3::new(0.0, 0.0, 0.5), DVec3::ZERO);
    let cable = |vehicle, load, length_m| Cable {
        vehicle,
        load,
        length_m,
    };
    let error = |v, l, c| BodySet::new(G, v, l, c).expect_err("must be refused");
    let e = error(vec![ok_vehicle()], vec![ok_load()], vec![cable(0, 0, 0.4)]);
    assert_eq!(e.field, "cables[0]");
    assert!(
        e.problem.contains("beyond the cable's length 0.4 m"),
        "{}",
        e.problem
    );
    let e = error(vec![ok_vehicle()], vec![ok_load()], vec![cable(1, 0, 1.0)]);
    assert_eq!(e.field, "cables[0].vehicle");
    let e = error(vec![ok_vehicle()], vec![ok_load()], vec![cable(0, 0, -1.0)]);
    assert_eq!(e.field, "cables[0].length_m");
    let e = error(
        vec![ok_vehicle()],
        vec![load(0.0, DVec3::ZERO, DVec3::ZERO)],
        vec![],
    );
    assert_eq!(e.field, "loads[0].mass_kg");
    let mut heavy = ok_vehicle();
    heavy.params.gravity_m_s2 = 9.8;
    let e = error(vec![heavy], vec![], vec![]);
    assert_eq!(e.field, "vehicles[0].gravity_m_s2");
    // A reset that would stretch a cable is refused and leaves the set as it was.
    let mut set = pair(ok_vehicle(), ok_load(), 1.0);
    let e = set
        .set_load_state(0, DVec3::new(0.0, 0.0, 2.0), DVec3::ZERO)
        .expect_err("stretched");
    assert_eq!(e.field, "cables[0]");
    assert_eq!(set.loads()[0].position_ned, DVec3::new(0.0, 0.0, 0.5));
}

#[test]
fn the_same_inputs_give_the_same_bits() {
    let run = || {
        let mut set = pair(
            vehicle(0.3, DVec3::ZERO, Motion::Free),
            load(0.1, DVec3::new(0.3, 0.0, 0.5), DVec3::new(0.0, 1.0, 0.0)),
            1.0,
        );
        let mut trace = Vec::new();
        for k in 0..3000 {
            let t = k as f64 * DT;
            let command = ActuatorCommand {
                thrust_n: 4.0 * (1.0 + 0.5 * (3.0 * t).sin()),
                torque_body_nm: DVec3::new(0.02 * t.sin(), 0.0, 0.0),
            };
            set.set_command(0, command, Disturbance::default());
            set.step(DT);
            let l = set.loads()[0];
            trace.push((
                l.position_ned.to_array().map(f64::to_bits),
                set.events().len(),
            ));
        }
        trace
    };
    let a = run();
    assert!(
        a.iter().any(|(_, events)| *events > 0),
        "the run should switch at least once"
    );
    assert_eq!(a, run());
}

#[test]
fn three_unequal_cables_hold_the_load_where_trilateration_puts_it_with_the_statics_tensions() {
    // Anchors (pinned vehicles) at three points of a horizontal triangle, cables of 1.2, 0.8
    // and 1.0 m (issue 31's case; the load hangs inside the triangle, so all three pull). The equilibrium in closed form: the point below the
    // anchors at those distances (two sphere differences are planes; their line meets the
    // first sphere), and the tensions from Σ t_k u_k = m g e_z (a 3 × 3 solve).
    let (m_l, lengths) = (0.5, [1.2, 0.8, 1.0]);
    let anchors = [
        DVec3::new(0.0, 0.0, -5.0),
        DVec3::new(1.2, 0.0, -5.0),
        DVec3::new(0.6, 1.0, -5.0),
    ];
    let [p1, p2, p3] = anchors;
    let [l1, l2, l3] = lengths;
    // |x − p1|² − |x − pk|² = l1² − lk², linear in x (all anchors at one height: in x, y).
    let row = |pk: DVec3, lk: f64| {
        let n = 2.0 * (pk - p1);
        let c = l1 * l1 - lk * lk - p1.length_squared() + pk.length_squared();
        (n.x, n.y, c)
    };
    let (a1, b1, c1) = row(p2, l2);
    let (a2, b2, c2) = row(p3, l3);
    let det = a1 * b2 - a2 * b1;
    let (x, y) = ((c1 * b2 - c2 * b1) / det, (a1 * c2 - a2 * c1) / det);
    let horizontal = DVec3::new(x, y, p1.z) - p1;
    // Below the anchors: z larger in NED.
    let equilibrium = DVec3::new(x, y, p1.z + (l1 * l1 - horizontal.length_squared()).sqrt());
    for (p, l) in anchors.iter().zip(lengths) {
        assert!(((equilibrium - *p).length() - l).abs() < 1e-12);
    }
    // Tensions: the cable pulls the load towards its anchor, u_k = (p_k − x)/l_k, and the three
    // balance the weight: Σ t_k u_k = −m g e_z (NED: gravity +z).
    let u: Vec<DVec3> = anchors
        .iter()
        .zip(lengths)
        .map(|(p, l)| (*p - equilibrium) / l)
        .collect();
    let m = glam::DMat3::from_cols(u[0], u[1], u[2]);
    let tensions = m.inverse() * DVec3::new(0.0, 0.0, -m_l * G);
    assert!(tensions.min_element() > 0.0, "{tensions}");

    let hung = |lengths: [f64; 3]| {
        let vehicles = anchors
            .iter()
            .map(|p| vehicle(0.3, *p, Motion::Pinned))
            .collect();
        let cables = (0..3)
            .map(|k| Cable {
                vehicle: k,
                load: 0,
                length_m: lengths[k],
            })
            .collect();
        BodySet::new(
            G,
            vehicles,
            vec![load(m_l, equilibrium, DVec3::ZERO)],
            cables,
        )
        .expect("valid")
    };
    let mut set = hung(lengths);
    for _ in 0..10_000 {
        set.step(DT);
        for (k, status) in set.status().iter().enumerate() {
            assert_eq!(status.mode, CableMode::Taut, "cable {k}");
            let relative = status.tension_n / tensions[k] - 1.0;
            assert!(
                relative.abs() <= 1e-9,
                "cable {k}: {} N, statics {} N",
                status.tension_n,
                tensions[k]
            );
        }
    }
    // Held there for 10 s, to within 1e-6 m (the tolerance; in fact far less).
    let drift = (set.loads()[0].position_ned - equilibrium).length();
    assert!(drift <= 1e-6, "{drift} m");
    // With the third cable 5 cm longer the same start is no equilibrium: the check depends
    // on the lengths.
    let mut moved = hung([1.2, 0.8, 1.05]);
    for _ in 0..1000 {
        moved.step(DT);
    }
    assert!((moved.loads()[0].position_ned - equilibrium).length() > 1e-3);
}
