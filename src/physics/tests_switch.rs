//! Closed-form tests of the slack/taut switches: the snap impulse, the located switch
//! instant, the rest of the step integrated, and slack on negative tension.

use super::fixtures::{DT, G, load, pair, relative, vehicle};
use super::{BodySet, CableMode, Motion};
use crate::DVec3;

const PIVOT: DVec3 = DVec3::new(0.0, 0.0, -10.0);

/// Kinetic energy of the motion relative to the centre of mass [J].
fn internal_kinetic_energy(set: &BodySet) -> f64 {
    let mass: f64 = set.vehicles()[0].params.mass_kg + set.loads()[0].mass_kg;
    let v_com = set.momentum_ned() / mass;
    set.translational_kinetic_energy_j() - 0.5 * mass * v_com.length_squared()
}

/// Two free bodies in free fall (rotors off), slack, the load `gap_m` inside the length
/// below the vehicle and moving with `relative_velocity` (vehicle at rest).
fn falling_pair(
    m_q: f64,
    m_l: f64,
    length_m: f64,
    gap_m: f64,
    relative_velocity: DVec3,
) -> BodySet {
    pair(
        vehicle(m_q, PIVOT, Motion::Free),
        load(
            m_l,
            PIVOT + DVec3::new(0.0, 0.0, length_m - gap_m),
            relative_velocity,
        ),
        length_m,
    )
}

/// Steps until the first cable event; returns (step index, event time into the step, the
/// set just before that step).
fn run_to_first_event(set: &mut BodySet, max_steps: usize) -> (usize, f64, BodySet) {
    for k in 0..max_steps {
        let before = set.clone();
        set.step(DT);
        if let Some(e) = set.events().first() {
            return (k, e.at_s, before);
        }
    }
    panic!("no cable event in {max_steps} steps");
}

#[test]
fn snapping_taut_keeps_momentum_and_loses_half_mu_vn_squared() {
    // RotorTM's masses, closing along the cable at 1 m/s.
    let (m_q, m_l, v_n): (f64, f64, f64) = (0.25, 0.07, 1.0);
    let mu = m_q * m_l / (m_q + m_l);
    let loss = 0.5 * mu * v_n * v_n;
    assert!((loss - 0.0273).abs() < 1e-4, "predicted loss {loss} J");
    let mut set = falling_pair(m_q, m_l, 0.5, 0.0105, DVec3::new(0.0, 0.0, v_n));
    assert_eq!(set.status()[0].mode, CableMode::Slack);
    let p0 = set.momentum_ned();
    let e0 = internal_kinetic_energy(&set);
    let (k, _, _) = run_to_first_event(&mut set, 100);
    assert_eq!(k, 10, "the snap comes in the 11th step (10.5 ms)");
    // Gravity is the only external force: M g per second.
    let elapsed = (k + 1) as f64 * DT;
    let expected = p0 + DVec3::new(0.0, 0.0, (m_q + m_l) * G * elapsed);
    let dp = (set.momentum_ned() - expected).length();
    assert!(dp <= 1e-12, "momentum changed by {dp} kg·m/s");
    let lost = e0 - internal_kinetic_energy(&set);
    assert!(
        (lost - loss).abs() <= 1e-9,
        "lost {lost} J, predicted {loss} J"
    );
    let event = set.events()[0];
    assert!(
        (event.impulse_n_s - mu * v_n).abs() < 1e-9,
        "impulse {}",
        event.impulse_n_s
    );
}

#[test]
fn an_oblique_snap_keeps_the_tangential_motion_and_integrates_the_rest_of_the_step() {
    let (m_q, m_l, length) = (0.3, 0.1, 1.0);
    let v_rel = DVec3::new(0.8, 0.0, 1.5);
    let mut set = falling_pair(m_q, m_l, length, 0.3, v_rel);
    // In the free-falling frame the relative motion is uniform: r(t) = r0 + v t until
    // |r| = l. Solve |r0 + v t|² = l² for the contact time.
    let r0 = relative(&set);
    let (a, b, c) = (
        v_rel.length_squared(),
        2.0 * r0.dot(v_rel),
        r0.length_squared() - length * length,
    );
    let t_contact = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    let r_contact = r0 + v_rel * t_contact;
    let q = r_contact / length;
    let v_n = q.dot(v_rel);
    let v_t = v_rel - q * v_n;
    let mu = m_q * m_l / (m_q + m_l);
    let e0 = internal_kinetic_energy(&set);
    let (k, at_s, _) = run_to_first_event(&mut set, 1000);
    let t_event = k as f64 * DT + at_s;
    assert!(
        (t_event - t_contact).abs() < 1e-9,
        "event at {t_event} s, contact at {t_contact} s"
    );
    let lost = e0 - internal_kinetic_energy(&set);
    assert!((lost - 0.5 * mu * v_n * v_n).abs() <= 1e-9, "lost {lost} J");
    let impulse = set.events()[0].impulse_n_s;
    assert!(
        (impulse - mu * v_n).abs() < 1e-9,
        "impulse {impulse} N·s, μ v_n {}",
        mu * v_n
    );
    // After the snap the pair spins rigidly (free fall: no gravity in the falling frame) at
    // ω = |v_t| / l about the centre of mass: the cable's angle at the end of the step is
    // the contact angle plus ω (t_end − t_contact). Dropping the rest of the step would
    // leave it behind by ω (t_end − t_contact).
    assert_eq!(set.status()[0].mode, CableMode::Taut);
    let omega = v_t.length() / length;
    let t_end = (k + 1) as f64 * DT;
    let turned = relative(&set).angle_between(r_contact);
    let predicted = omega * (t_end - t_contact);
    assert!(
        predicted > 1e-4,
        "too little of the step left to tell: {predicted} rad"
    );
    assert!(
        (turned - predicted).abs() < 1e-9,
        "turned {turned} rad, predicted {predicted} rad"
    );
    // The tension of a spinning pair: μ ω² l.
    let tension = set.status()[0].tension_n;
    assert!(
        (tension - mu * omega * omega * length).abs() < 1e-9,
        "tension {tension} N"
    );
}

#[test]
fn a_load_falling_from_half_a_metre_inside_the_length_snaps_at_root_2s_over_g() {
    let length = 1.0;
    let mut set = pair(
        vehicle(0.3, PIVOT, Motion::Pinned),
        load(0.1, PIVOT + DVec3::new(0.0, 0.0, length - 0.5), DVec3::ZERO),
        length,
    );
    let expected = (2.0 * 0.5 / G).sqrt();
    assert!((expected - 0.3193).abs() < 1e-4);
    let (k, at_s, _) = run_to_first_event(&mut set, 1000);
    let t_event = k as f64 * DT + at_s;
    assert!(
        (t_event - expected).abs() < 1e-6,
        "event at {t_event} s, expected {expected} s"
    );
    // Within the locator's tolerance, far inside the brief's 1 µs.
    assert!((t_event - expected).abs() < 1e-9);
    // The pivot takes all the momentum: the load stops, hangs, pulls with its weight.
    let event = set.events()[0];
    assert!((event.impulse_n_s - 0.1 * G * expected).abs() < 1e-9);
    assert_eq!(event.mode, CableMode::Taut);
    assert!(set.loads()[0].velocity_ned.length() < 1e-12);
    assert!((set.status()[0].tension_n - 0.1 * G).abs() < 1e-9);
}

#[test]
fn a_load_thrown_up_goes_slack_and_snaps_back_after_two_v_over_g() {
    let length = 1.0;
    let hanging = PIVOT + DVec3::new(0.0, 0.0, length);
    let mut set = pair(
        vehicle(0.3, PIVOT, Motion::Pinned),
        load(0.1, hanging, DVec3::ZERO),
        length,
    );
    assert_eq!(set.status()[0].mode, CableMode::Taut);
    // Thrown up at 1 m/s: holding it at the length would need a push (negative tension).
    let v_up = 1.0;
    set.set_load_state(0, hanging, DVec3::new(0.0, 0.0, -v_up))
        .expect("within the length");
    assert_eq!(set.status()[0].mode, CableMode::Slack);
    assert_eq!(set.status()[0].tension_n, 0.0);
    set.step(DT);
    assert!(relative(&set).length() < length - 1e-4, "the load rose");
    let (k, at_s, _) = run_to_first_event(&mut set, 1000);
    let t_event = (k + 1) as f64 * DT + at_s;
    let expected = 2.0 * v_up / G;
    assert!(
        (t_event - expected).abs() < 1e-9,
        "snap at {t_event} s, expected {expected} s"
    );
    assert!((set.events()[0].impulse_n_s - 0.1 * v_up).abs() < 1e-9);
}

#[test]
fn a_loop_goes_slack_where_the_tension_reaches_zero_at_120_degrees() {
    // From the bottom at v0² = 3.5 g l the tension m (v²/l + g cos θ) reaches zero at
    // cos θ* = (2 g l − v0²) / (3 g l) = −1/2, θ* = 120°, with v² = g l / 2 there.
    let length = 1.0;
    let v0 = (3.5 * G * length).sqrt();
    let mut set = pair(
        vehicle(0.3, PIVOT, Motion::Pinned),
        load(
            0.1,
            PIVOT + DVec3::new(0.0, 0.0, length),
            DVec3::new(v0, 0.0, 0.0),
        ),
        length,
    );
    let mut k_event = None;
    let mut before = set.clone();
    for k in 0..2000 {
        before = set.clone();
        set.step(DT);
        if set.status()[0].mode == CableMode::Taut {
            assert!(set.status()[0].tension_n >= 0.0);
        }
        if !set.events().is_empty() {
            k_event = Some(k);
            break;
        }
    }
    assert!(k_event.is_some(), "the cable never went slack");
    let event = set.events()[0];
    assert_eq!(event.mode, CableMode::Slack);
    assert_eq!(event.impulse_n_s, 0.0);
    // Replay the event step up to the switch instant: the state there is on the circle at
    // 120° with v² = g l / 2.
    before.step(event.at_s);
    let r = relative(&before);
    let cos_theta = r.z / length;
    assert!(
        (cos_theta + 0.5).abs() < 1e-8,
        "cos θ = {cos_theta} at the switch"
    );
    let v2 = before.loads()[0].velocity_ned.length_squared();
    assert!((v2 / (0.5 * G * length) - 1.0).abs() < 1e-8, "v² = {v2}");
    // Then it flies inside the circle (a parabola), slack.
    for _ in 0..100 {
        set.step(DT);
        assert_eq!(set.status()[0].mode, CableMode::Slack);
        assert!(relative(&set).length() < length);
    }
}

#[test]
fn two_cables_snapping_together_share_the_impulse_in_closed_form() {
    // Two free vehicles (rotors off, so the set falls freely) at ±a east, a load between and
    // below them closing at v: both cables reach the length at once. By symmetry both take
    // Λ, and the cables stop separating when (d/l) v − 2 Λ d² / (l² m_L) − Λ / m_Q = 0
    // (d = √(l² − a²)): Λ = (d/l) v / (2 d² / (l² m_L) + 1 / m_Q). Energy lost:
    // ½ Σ Λ ḋ = Λ (d/l) v.
    let (m_q, m_l, a, l, v): (f64, f64, f64, f64, f64) = (0.3, 0.2, 0.6, 1.0, 1.5);
    let d = (l * l - a * a).sqrt();
    let lambda = (d / l) * v / (2.0 * d * d / (l * l * m_l) + 1.0 / m_q);
    let vehicles = [-a, a]
        .iter()
        .map(|y| vehicle(m_q, PIVOT + DVec3::new(0.0, *y, 0.0), Motion::Free))
        .collect();
    let start = PIVOT + DVec3::new(0.0, 0.0, d - 0.0042);
    let cables = (0..2)
        .map(|k| super::Cable {
            vehicle: k,
            load: 0,
            length_m: l,
        })
        .collect();
    let mut set = BodySet::new(
        G,
        vehicles,
        vec![load(m_l, start, DVec3::new(0.0, 0.0, v))],
        cables,
    )
    .expect("valid");
    let internal = |s: &BodySet| {
        let mass = 2.0 * m_q + m_l;
        let v_com = s.momentum_ned() / mass;
        s.translational_kinetic_energy_j() - 0.5 * mass * v_com.length_squared()
    };
    let (p0, e0) = (set.momentum_ned(), internal(&set));
    let (k, _, _) = run_to_first_event(&mut set, 100);
    let events = set.events().to_vec();
    assert_eq!(events.len(), 2, "{events:?}");
    for e in &events {
        assert!(
            (e.impulse_n_s - lambda).abs() < 1e-9,
            "impulse {} N·s, Λ {lambda}",
            e.impulse_n_s
        );
        assert_eq!(e.mode, CableMode::Taut);
    }
    let elapsed = (k + 1) as f64 * DT;
    let gravity = DVec3::new(0.0, 0.0, (2.0 * m_q + m_l) * G * elapsed);
    assert!((set.momentum_ned() - p0 - gravity).length() <= 1e-12);
    let lost = e0 - internal(&set);
    assert!((lost - lambda * (d / l) * v).abs() <= 1e-9, "lost {lost} J");
}
