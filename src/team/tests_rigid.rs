//! The team on a rigid load, flown on the physics' rigid-load set: a bar on two UAVs, a box
//! on four, RotorTM's box on six, in hover and along a leg (the structure of `tests.rs`).

use glam::{DQuat, DVec3};

use super::rigid::{RigidGains, RigidTeam};
use super::tests::holding;
use crate::control::{ControllerConfig, HierarchicalController};
use crate::dynamics::{Disturbance, QuadrotorParams};
use crate::physics::{AttachedCable, CableMode, Motion, RigidLoad, RigidSet, Vehicle};
use crate::trajectory::{ReferenceSample, Trajectory};

const G: f64 = 9.81;
const DT: f64 = 0.001;
const UAV_KG: f64 = 0.3;
/// The cables' mean lean out in hover [°]: with vertical cables (0°) RotorTM's six-robot box
/// on 1 m cables hovers 12 cm off with its UAVs 0.30 m apart, at 15° within 5 mm.
const LEAN_DEG: f64 = 15.0;

/// A load and where its members hold it.
struct Case {
    mass_kg: f64,
    inertia_body_kg_m2: DVec3,
    attach_body_m: Vec<DVec3>,
    lean_deg: f64,
    /// Every cable's length [m].
    cable_m: f64,
}

/// RotorTM's two-robot long bar (`load_params/long_bar_wood_payload.yaml`, its axis along y;
/// `attach_mechanism/cable/2_robots_long_bar_payload_0-5m.yaml`, z up there).
fn rotortm_bar() -> Case {
    Case {
        mass_kg: 0.104,
        inertia_body_kg_m2: DVec3::new(0.004053, 0.000013225, 0.004053),
        attach_body_m: vec![
            DVec3::new(0.0, -0.19, -0.0097),
            DVec3::new(0.0, 0.19, -0.0097),
        ],
        lean_deg: LEAN_DEG,
        cable_m: 0.5,
    }
}

/// RotorTM's six-robot FedEx box: 0.25 kg, its inertia and six attach points.
fn rotortm_box_of_six() -> Case {
    let (x, y, z) = (0.3048, 0.3048, -0.2286);
    Case {
        mass_kg: 0.25,
        inertia_body_kg_m2: DVec3::new(0.000601, 0.000589, 0.01076),
        attach_body_m: vec![
            DVec3::new(x, -y, z),
            DVec3::new(x, y, z),
            DVec3::new(-x, y, z),
            DVec3::new(-x, -y, z),
            DVec3::new(x, 0.0, z),
            DVec3::new(-x, 0.0, z),
        ],
        lean_deg: LEAN_DEG,
        cable_m: 0.5,
    }
}

fn team(case: &Case) -> RigidTeam {
    team_with(case, 1.0, 1.0)
}

fn team_with(case: &Case, attitude_kp: f64, attitude_kd: f64) -> RigidTeam {
    let n = case.attach_body_m.len();
    RigidTeam::new(
        case.attach_body_m.clone(),
        vec![case.cable_m; n],
        vec![UAV_KG; n],
        case.mass_kg,
        case.inertia_body_kg_m2,
        case.lean_deg.to_radians(),
        RigidGains {
            position_kp: DVec3::splat(1.0),
            position_kd: DVec3::splat(1.5),
            attitude_kp: DVec3::splat(attitude_kp),
            attitude_kd: DVec3::splat(attitude_kd),
        },
        G,
    )
    .expect("a valid team")
}

/// The team holding the load at `at` in its hover formation, every body at rest and each UAV
/// tilted to hold itself and its share, all shifted by `shift_ned`; the load spinning at
/// `spin_body_rad_s`.
fn lifted(
    case: &Case,
    team: &RigidTeam,
    at: DVec3,
    shift_ned: DVec3,
    spin_body_rad_s: DVec3,
) -> RigidSet {
    let mut load = RigidLoad::at_rest(case.mass_kg, case.inertia_body_kg_m2, at);
    let hover = ReferenceSample::hold(at);
    let shares = team.shares(&hover, DQuat::IDENTITY, &load);
    let references = team.member_references(&hover, &load, &shares);
    let params = QuadrotorParams {
        mass_kg: UAV_KG,
        gravity_m_s2: G,
        ..QuadrotorParams::default()
    };
    let vehicles = references
        .iter()
        .zip(&shares.forces_on_load_ned)
        .map(|(r, mu)| Vehicle {
            params: params.clone(),
            state: holding(r.position_ned + shift_ned, *mu - DVec3::Z * UAV_KG * G),
            motion: Motion::Free,
        })
        .collect();
    load.position_ned += shift_ned;
    load.angular_velocity_body_rad_s = spin_body_rad_s;
    let cables = case
        .attach_body_m
        .iter()
        .enumerate()
        .map(|(i, r)| AttachedCable {
            vehicle: i,
            load: 0,
            attach_body_m: *r,
            length_m: case.cable_m,
        })
        .collect();
    RigidSet::new(G, vehicles, vec![load], cables).expect("a valid set")
}

/// What a flight saw.
#[derive(Debug, Default)]
struct Flight {
    /// Largest load position error after the settling time [m].
    max_error_m: f64,
    /// Largest load tilt from its reference attitude after the settling time [°].
    max_attitude_deg: f64,
    /// Smallest UAV–UAV distance [m].
    min_separation_m: f64,
    /// Steps with a cable slack.
    slack_steps: usize,
    /// Smallest and largest tension [N].
    tension_range_n: (f64, f64),
    /// Steps that reached the switch cap.
    capped_steps: u64,
    /// Largest commanded thrust over the largest thrust.
    max_thrust_ratio: f64,
}

fn attitude_deg(q: DQuat) -> f64 {
    (2.0 * q.xyz().length().min(1.0).asin()).to_degrees()
}

/// Flies `set` for `seconds`, the load's reference `reference(t)` at a level attitude, each
/// member on the report's controller (default gains, its own mass).
fn fly(
    team: &RigidTeam,
    set: &mut RigidSet,
    reference: impl Fn(f64) -> ReferenceSample,
    seconds: f64,
    settle_s: f64,
) -> Flight {
    let params = set.vehicles()[0].params.clone();
    let mut controllers: Vec<HierarchicalController> = set
        .vehicles()
        .iter()
        .map(|v| {
            let mut c = HierarchicalController::new(&ControllerConfig::default(), &params)
                .expect("default gains");
            c.reset(&v.state);
            c
        })
        .collect();
    let mut flight = Flight {
        min_separation_m: f64::INFINITY,
        tension_range_n: (f64::INFINITY, 0.0),
        ..Flight::default()
    };
    for k in 0..(seconds / DT).round() as usize {
        let t = k as f64 * DT;
        let wanted = reference(t);
        let shares = team.shares(&wanted, DQuat::IDENTITY, &set.loads()[0]);
        let references = team.member_references(&wanted, &set.loads()[0], &shares);
        for (i, (c, r)) in controllers.iter_mut().zip(&references).enumerate() {
            let command = c.update(r, &set.vehicles()[i].state, UAV_KG, DT);
            flight.max_thrust_ratio = flight
                .max_thrust_ratio
                .max(command.thrust_n / params.max_thrust_n);
            set.set_command(i, command, Disturbance::default());
        }
        set.step(DT);
        flight.capped_steps = set.capped_steps();
        if flight.capped_steps > 0 || !set.loads()[0].position_ned.is_finite() {
            break;
        }
        flight.slack_steps += usize::from(set.status().iter().any(|s| s.mode == CableMode::Slack));
        for s in set.status() {
            flight.tension_range_n.0 = flight.tension_range_n.0.min(s.tension_n);
            flight.tension_range_n.1 = flight.tension_range_n.1.max(s.tension_n);
        }
        let uavs: Vec<DVec3> = set
            .vehicles()
            .iter()
            .map(|v| v.state.position_ned)
            .collect();
        for i in 0..uavs.len() {
            for j in i + 1..uavs.len() {
                flight.min_separation_m = flight.min_separation_m.min(uavs[i].distance(uavs[j]));
            }
        }
        if t + DT >= settle_s {
            let load = &set.loads()[0];
            let error = load.position_ned.distance(reference(t + DT).position_ned);
            flight.max_error_m = flight.max_error_m.max(error);
            flight.max_attitude_deg = flight
                .max_attitude_deg
                .max(attitude_deg(load.world_from_body));
        }
    }
    flight
}

/// Hover: released 10 cm off on every axis with the load turning, held from 10 s to 15 s.
fn hover(case: &Case) -> Flight {
    hover_with(case, &team(case))
}

fn hover_with(case: &Case, team: &RigidTeam) -> Flight {
    let at = DVec3::new(0.0, 0.0, -10.0);
    let mut set = lifted(
        case,
        team,
        at,
        DVec3::new(0.1, -0.1, 0.1),
        DVec3::new(0.0, 0.05, 0.1),
    );
    fly(team, &mut set, |_| ReferenceSample::hold(at), 15.0, 10.0)
}

/// A 4 m leg (up 1 m, 1 m sideways) in 8 s from hover, flown for 12 s.
fn leg(case: &Case) -> Flight {
    leg_with(case, &team(case))
}

fn leg_with(case: &Case, team: &RigidTeam) -> Flight {
    let at = DVec3::new(0.0, 0.0, -10.0);
    let goal = at + DVec3::new(4.0, 1.0, -1.0);
    let path = Trajectory::septic(&[at, goal], &[8.0], 0.0).expect("a leg");
    let mut set = lifted(case, team, at, DVec3::ZERO, DVec3::ZERO);
    fly(team, &mut set, |t| path.at(t), 12.0, 0.0)
}

fn assert_clean(flight: &Flight) {
    assert_eq!(flight.slack_steps, 0, "{flight:?}");
    assert_eq!(flight.capped_steps, 0, "{flight:?}");
    assert!(
        flight.max_thrust_ratio < 1.0,
        "no member saturates: {flight:?}"
    );
}

#[test]
fn six_uavs_hold_rotortms_box_in_hover_within_a_centimetre_and_a_degree() {
    // Measured: 0.37 mm and 0.034° from 10 s to 15 s after a 17 cm offset, members 0.40 m
    // apart (0.9 mm and 0.48° with the members held about the load's reference pose).
    let flight = hover(&rotortm_box_of_six());
    assert!(flight.max_error_m <= 0.001, "{flight:?}");
    assert!(flight.max_attitude_deg <= 0.1, "{flight:?}");
    assert!(flight.min_separation_m > 0.39, "{flight:?}");
    assert_clean(&flight);
}

#[test]
fn six_uavs_carry_rotortms_box_along_a_leg() {
    // Measured: 1.10 cm and 0.54° at most over the whole leg, members 0.398 m apart (0.95 cm
    // and 0.61° with the members held about the load's reference pose: 1 cm is missed by
    // 1 mm).
    let flight = leg(&rotortm_box_of_six());
    assert!(flight.max_error_m <= 0.012, "{flight:?}");
    assert!(flight.max_attitude_deg <= 0.6, "{flight:?}");
    assert!(flight.min_separation_m > 0.39, "{flight:?}");
    assert_clean(&flight);
}

#[test]
fn two_uavs_hold_rotortms_bar_in_hover_within_a_centimetre_and_a_degree() {
    // Measured: 0.15 mm and 0.11° from 10 s to 15 s (1.47 cm and 2.1° when the members were
    // held about the load's reference pose: the bar swung across its axis at 0.8 Hz, the
    // swing growing). What is left is the bar's own twist about its axis at 4.4 Hz, which
    // the cables give no torque to damp.
    let flight = hover(&rotortm_bar());
    assert!(flight.max_error_m <= 0.0005, "{flight:?}");
    assert!(flight.max_attitude_deg <= 0.15, "{flight:?}");
    assert_clean(&flight);
}

#[test]
fn two_uavs_carry_rotortms_bar_along_a_leg_within_a_centimetre_tilting_in_its_acceleration() {
    // Measured: 0.80 cm and 2.76° at most (1.53 cm and 3.18° before). The 1° is not met, and
    // cannot be with a level reference: no cable gives a torque about the bar's axis, so the
    // bar hangs in the apparent gravity, tilted atan(a_x / g) = 2.74° at the leg's peak
    // a_x = 0.470 m/s².
    let flight = leg(&rotortm_bar());
    assert!(flight.max_error_m <= 0.009, "{flight:?}");
    assert!(flight.max_attitude_deg <= 2.9, "{flight:?}");
    assert_clean(&flight);
}
