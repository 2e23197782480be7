//! The team against closed forms (issue 31's statics) and in closed loop on the body set.

use glam::DVec3;

use super::*;
use crate::control::{ControllerConfig, HierarchicalController};
use crate::dynamics::{Disturbance, QuadState, QuadrotorParams};
use crate::estimate::{EstimatorConfig, EstimatorInput, MassEstimator, MomentumObserver};
use crate::physics::{BodySet, Cable, CableMode, Motion, PointLoad, Vehicle};
use crate::trajectory::Trajectory;

const G: f64 = 9.81;
const DT: f64 = 0.001;

fn hover_force(load_kg: f64) -> DVec3 {
    DVec3::new(0.0, 0.0, -load_kg * G)
}

fn directions(n: usize) -> Vec<DVec3> {
    Team::ring(n, 0.3, 10.0, 1.0)
        .iter()
        .map(|m| m.direction_ned)
        .collect()
}

#[test]
fn vertical_cables_share_the_weight_equally_rotortms_box_is_0_409_n_each() {
    // RotorTM's 0.25 kg box on six: m g / 6 = 0.40875 N.
    let mu = allocate(hover_force(0.25), &directions(6), 0.0);
    for m in &mu {
        assert!((m.length() - 0.25 * G / 6.0).abs() < 1e-15, "{m}");
        assert_eq!(m.truncate(), glam::DVec2::ZERO);
    }
    assert!((0.25f64 * G / 6.0 - 0.409).abs() < 5e-4);
}

#[test]
fn n_cables_leaning_beta_pull_m_g_over_n_cos_beta_and_sum_to_the_load_force() {
    for n in 2..=10 {
        for beta_deg in [10.0, 30.0, 45.0] {
            let beta = f64::to_radians(beta_deg);
            let mu = allocate(hover_force(1.0), &directions(n), beta);
            let expected = G / (n as f64 * beta.cos());
            for m in &mu {
                assert!(
                    (m.length() - expected).abs() <= 1e-9 * expected,
                    "n = {n}, β = {beta_deg}°: {} N against {expected} N",
                    m.length()
                );
                // Each leans β from the vertical.
                assert!((m.angle_between(-DVec3::Z) - beta).abs() < 1e-12);
            }
            let total: DVec3 = mu.iter().sum();
            assert!((total - hover_force(1.0)).length() < 1e-12, "{total}");
        }
    }
    // Any force, with a sideways part: still exactly the total.
    let f = DVec3::new(1.5, -0.7, -12.0);
    let total: DVec3 = allocate(f, &directions(4), 0.4).iter().sum();
    assert!((total - f).length() < 1e-12);
}

#[test]
fn the_split_is_the_minimum_norm_one_plus_a_term_that_sums_to_zero() {
    let f = DVec3::new(0.8, 0.3, -10.0);
    let (n, beta) = (5, 0.5);
    let mu = allocate(f, &directions(n), beta);
    let null: DVec3 = mu.iter().map(|m| *m - f / n as f64).sum();
    assert!(null.length() < 1e-12, "{null}");
    // Without the formation, the equal split: the least Σ|μ_i|² for this total.
    let plain = allocate(f, &directions(n), 0.0);
    let norm = |v: &[DVec3]| v.iter().map(|m| m.length_squared()).sum::<f64>();
    assert!((norm(&plain) - f.length_squared() / n as f64).abs() < 1e-12);
    assert!(norm(&mu) > norm(&plain));
}

fn team(n: usize, load_kg: f64, cone_deg: f64) -> Result<Team, TeamError> {
    Team::new(
        Team::ring(n, 0.3, 10.0, 1.0),
        f64::to_radians(cone_deg),
        load_kg,
        DVec3::splat(1.0),
        DVec3::splat(1.5),
        G,
    )
}

#[test]
fn one_uav_cannot_lift_a_kilogram_and_three_can() {
    // The default UAV: 10 N at most, 2.94 N of it for itself: 0.72 kg is the most it lifts.
    let one = team(1, 1.0, 0.0).expect("valid");
    match one.shares(hover_force(1.0)) {
        Err(TeamError::CannotLift {
            member: 0,
            needed_n,
            ..
        }) => assert!((needed_n - 1.3 * G).abs() < 1e-12, "{needed_n}"),
        other => panic!("{other:?}"),
    }
    let three = team(3, 1.0, 30.0).expect("valid");
    let shares = three.shares(hover_force(1.0)).expect("three can");
    for s in &shares {
        assert!((s.tension_n - G / (3.0 * 30f64.to_radians().cos())).abs() < 1e-12);
        assert!((s.offset_from_load_ned.length() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn bad_teams_are_refused_with_the_reason() {
    let mut lopsided = Team::ring(3, 0.3, 10.0, 1.0);
    lopsided[2].direction_ned = DVec3::X;
    let e = Team::new(lopsided, 0.5, 1.0, DVec3::ONE, DVec3::ONE, G).expect_err("unbalanced");
    assert!(matches!(e, TeamError::Unbalanced(_)), "{e}");
    let mut short = Team::ring(2, 0.3, 10.0, 1.0);
    short[1].cable_m = 0.0;
    let e = Team::new(short, 0.5, 1.0, DVec3::ONE, DVec3::ONE, G).expect_err("no cable");
    assert!(e.to_string().contains("members[1].cable_m"), "{e}");
    let e = team(2, 1.0, 95.0).expect_err("cone");
    assert!(e.to_string().contains("cone_rad"), "{e}");
    let e = team(3, 1.0, 30.0)
        .expect("valid")
        .shares(DVec3::new(0.0, 0.0, 1.0))
        .expect_err("push");
    assert!(matches!(e, TeamError::NotPulling(_)), "{e}");
}

/// A UAV at rest at `position_ned` whose thrust force is `thrust_ned` [N]: tilted so that
/// `−u_T R e3` points along it (yaw zero; `R e3 = (cφ sθ, −sφ, cφ cθ)`).
pub(super) fn holding(position_ned: DVec3, thrust_ned: DVec3) -> QuadState {
    let body_z = -thrust_ned / thrust_ned.length();
    let roll = (-body_z.y).asin();
    let pitch = body_z.x.atan2(body_z.z);
    let mut state = QuadState::at_rest(position_ned);
    state.attitude_rpy = DVec3::new(roll, pitch, 0.0);
    state.thrust_n = thrust_ned.length();
    state
}

/// The team of `n` holding `load_kg` at `at` in its hover formation, every body at rest, each
/// UAV tilted to hold itself and its share.
fn lifted(team: &Team, at: DVec3, load_kg: f64) -> BodySet {
    lifted_off(team, at, load_kg, DVec3::ZERO)
}

/// [`lifted`], the whole team and its load shifted by `shift_ned` [m] from `at`.
fn lifted_off(team: &Team, at: DVec3, load_kg: f64, shift_ned: DVec3) -> BodySet {
    let at = at + shift_ned;
    let params = QuadrotorParams {
        mass_kg: 0.3,
        gravity_m_s2: G,
        ..QuadrotorParams::default()
    };
    let shares = team.shares(hover_force(load_kg)).expect("liftable");
    let vehicles = shares
        .iter()
        .map(|s| Vehicle {
            params: params.clone(),
            // Thrust = μ_i − m g e3 (module docs).
            state: holding(
                at + s.offset_from_load_ned,
                s.force_on_load_ned - DVec3::Z * 0.3 * G,
            ),
            motion: Motion::Free,
        })
        .collect();
    let load = PointLoad {
        mass_kg: load_kg,
        position_ned: at,
        velocity_ned: DVec3::ZERO,
    };
    let cables = (0..shares.len())
        .map(|i| Cable {
            vehicle: i,
            load: 0,
            length_m: 1.0,
        })
        .collect();
    BodySet::new(G, vehicles, vec![load], cables).expect("a valid set")
}

/// What a team flight saw.
#[derive(Debug, Default)]
struct TeamFlight {
    /// Largest load tracking error after `settle_s` [m].
    max_load_error_m: f64,
    /// Load tracking error at the end [m].
    final_load_error_m: f64,
    /// Smallest UAV–UAV distance [m].
    min_separation_m: f64,
    /// Tensions at the end [N].
    final_tensions_n: Vec<f64>,
    /// Steps with a cable slack.
    slack_steps: usize,
}

/// One report's controller per member (default gains), reset to its state.
fn controllers(set: &BodySet) -> Vec<HierarchicalController> {
    let params = &set.vehicles()[0].params;
    set.vehicles()
        .iter()
        .map(|v| {
            let mut c = HierarchicalController::new(&ControllerConfig::default(), params)
                .expect("default gains");
            c.reset(&v.state);
            c
        })
        .collect()
}

/// One control step of the whole team at `t_s`: the load force for `reference`, its split, and
/// each member's command (flying with its own mass) set on `set`.
fn command_team(
    team: &Team,
    set: &mut BodySet,
    controllers: &mut [HierarchicalController],
    reference: &ReferenceSample,
    t_s: f64,
) {
    let load = set.loads()[0];
    let force = team.load_force_ned(reference, load.position_ned, load.velocity_ned);
    let shares = match team.shares(force) {
        Ok(s) => s,
        Err(e) => panic!("at {t_s} s: {e}; load at {}", load.position_ned),
    };
    for (i, c) in controllers.iter_mut().enumerate() {
        let state = set.vehicles()[i].state;
        let r = team.member_reference(i, reference, &shares[i]);
        let command = c.update(&r, &state, team.members()[i].mass_kg, DT);
        set.set_command(i, command, Disturbance::default());
    }
}

/// Flies `set` for `seconds` with each member on the report's controller (default gains,
/// its own mass), the load's reference `reference(t)`.
fn fly(
    team: &Team,
    set: &mut BodySet,
    reference: impl Fn(f64) -> ReferenceSample,
    seconds: f64,
    settle_s: f64,
) -> TeamFlight {
    let mut controllers = controllers(set);
    let mut flight = TeamFlight {
        min_separation_m: f64::INFINITY,
        ..TeamFlight::default()
    };
    let steps = (seconds / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        let wanted = reference(t);
        command_team(team, set, &mut controllers, &wanted, t);
        set.step(DT);
        assert_eq!(set.capped_steps(), 0);
        flight.slack_steps += usize::from(set.status().iter().any(|s| s.mode == CableMode::Slack));
        let uavs: Vec<DVec3> = set
            .vehicles()
            .iter()
            .map(|v| v.state.position_ned)
            .collect();
        flight.min_separation_m = flight.min_separation_m.min(min_pair_distance(&uavs));
        let error = set.loads()[0]
            .position_ned
            .distance(reference(t + DT).position_ned);
        if t + DT >= settle_s {
            flight.max_load_error_m = flight.max_load_error_m.max(error);
        }
        flight.final_load_error_m = error;
    }
    flight.final_tensions_n = set.status().iter().map(|s| s.tension_n).collect();
    flight
}

#[test]
fn three_uavs_bring_a_kilogram_back_and_hold_it_each_pulling_m_g_over_three_cos_beta() {
    // Released 40 cm east and 20 cm low of where it should be.
    let at = DVec3::new(0.0, 0.0, -10.0);
    let team = team(3, 1.0, 30.0).expect("valid");
    let mut set = lifted_off(&team, at, 1.0, DVec3::new(0.0, 0.4, 0.2));
    let flight = fly(&team, &mut set, |_| ReferenceSample::hold(at), 15.0, 10.0);
    let expected = G / (3.0 * 30f64.to_radians().cos());
    for t in &flight.final_tensions_n {
        assert!(
            (t - expected).abs() < 0.01 * expected,
            "{t} N against {expected} N"
        );
    }
    assert!(flight.max_load_error_m < 0.01, "{flight:?}");
    assert_eq!(flight.slack_steps, 0, "{flight:?}");
    // The formation: 2 L sin β sin 60° = √3 sin 30° apart (0.866 m), kept within 5 cm on
    // the way back.
    let spacing = 3f64.sqrt() * 30f64.to_radians().sin();
    assert!(flight.min_separation_m > spacing - 0.05, "{flight:?}");
}

#[test]
fn a_team_of_three_carries_a_kilogram_on_a_leg_and_stops_on_its_goal() {
    let at = DVec3::new(0.0, 0.0, -10.0);
    let goal = at + DVec3::new(6.0, 2.0, -1.0);
    let leg = Trajectory::septic(&[at, goal], &[8.0], 0.0).expect("a leg");
    let team = team(3, 1.0, 30.0).expect("valid");
    let mut set = lifted(&team, at, 1.0);
    let flight = fly(&team, &mut set, |t| leg.at(t), 16.0, 0.0);
    // Measured: 2.6 cm at most, the members at least 0.850 m apart (0.866 at hover).
    assert!(flight.max_load_error_m < 0.03, "{flight:?}");
    assert!(flight.final_load_error_m < 0.02, "{flight:?}");
    assert_eq!(flight.slack_steps, 0, "{flight:?}");
    assert!(flight.min_separation_m > 0.84, "{flight:?}");
}

/// Hovers the team of three with a 1 kg load for `seconds`, each member's momentum observer
/// (the report's test-1 tuning, Ts = 0.05 s) from zero; the team flies with `believed_kg`,
/// then, if `estimate` is given, with that estimate as it is updated. Returns, per sample,
/// (time [s], the members' forces' down sum [N], the raw combined mass [kg], the mass the
/// team flies with [kg]).
fn hover_estimating(
    believed_kg: f64,
    mut estimate: Option<TeamMassEstimate>,
    seconds: f64,
) -> Vec<(f64, f64, f64, f64)> {
    let at = DVec3::new(0.0, 0.0, -10.0);
    let mut team = team(3, 1.0, 30.0).expect("valid");
    let mut set = lifted(&team, at, 1.0);
    team.set_load_kg(believed_kg);
    let params = set.vehicles()[0].params.clone();
    let config = EstimatorConfig::default();
    let mut observers: Vec<MomentumObserver> = set
        .vehicles()
        .iter()
        .map(|v| {
            let mut o = MomentumObserver::new(&config, &params).expect("valid");
            o.reset(0.0, &EstimatorInput::from_state(&v.state));
            o
        })
        .collect();
    let mut controllers = controllers(&set);
    let every = (config.sample_time_s / DT).round() as usize;
    let reference = ReferenceSample::hold(at);
    let mut samples = Vec::new();
    for k in 0..(seconds / DT).round() as usize {
        command_team(
            &team,
            &mut set,
            &mut controllers,
            &reference,
            (k as f64) * DT,
        );
        set.step(DT);
        if (k + 1) % every == 0 {
            let forces: Vec<DVec3> = observers
                .iter_mut()
                .zip(set.vehicles())
                .map(|(o, v)| {
                    o.update(&EstimatorInput::from_state(&v.state));
                    o.wrench_estimate().0
                })
                .collect();
            let down = forces.iter().map(|f| f.z).sum();
            let raw = load_mass_from_member_forces(&forces, reference.acceleration_ned, G);
            if let Some(e) = estimate.as_mut() {
                team.set_load_kg(e.update(&forces, reference.acceleration_ned, G));
            }
            samples.push(((k + 1) as f64 * DT, down, raw, team.load_kg));
        }
    }
    samples
}

#[test]
fn in_hover_the_members_forces_sum_to_the_loads_weight_within_two_percent_after_three_seconds() {
    // The team flies with the true mass; its members' observers start from zero.
    let samples = hover_estimating(1.0, None, 3.0);
    let &(t, down, raw, _) = samples.last().expect("samples");
    assert!((t - 3.0).abs() < 1e-9);
    assert!((down - G).abs() <= 0.02 * G, "{down} N against {G} N");
    assert!((raw - 1.0).abs() <= 0.02, "{raw} kg");
    // Not by luck at 3 s: from 1 s on, every sample is within 2 %.
    for &(t, down, _, _) in samples.iter().filter(|s| s.0 >= 1.0) {
        assert!((down - G).abs() <= 0.02 * G, "{down} N at {t} s");
    }
}

#[test]
fn a_team_that_flies_with_its_own_estimate_finds_the_load_from_a_forty_percent_low_guess() {
    // Believing 0.6 kg for 1 kg, flying with the low-passed sum (1 rad/s, as a single UAV's
    // mass estimate): within 2 % from 5 s on, and it stays there.
    let estimate = TeamMassEstimate::new(0.6, 1.0, 0.05).expect("valid");
    let samples = hover_estimating(0.6, Some(estimate), 12.0);
    for &(t, _, _, flown) in samples.iter().filter(|s| s.0 >= 5.0) {
        assert!((flown - 1.0).abs() <= 0.02, "{flown} kg at {t} s");
    }
    // The raw sum closed on itself instead bobs the load (module docs): the low-pass is what
    // settles it. (A team flying with the raw sum: see the module docs' figure.)
    let early = samples.iter().find(|s| s.0 >= 1.0).expect("a sample").3;
    assert!(
        early < 0.9,
        "the low-pass takes its time: {early} kg at 1 s"
    );
}

#[test]
fn the_mass_from_the_members_forces_divides_by_what_holds_the_load_up() {
    let forces = [DVec3::new(1.0, 0.0, 2.0), DVec3::new(-1.0, 0.5, 3.0)];
    assert!((load_mass_from_member_forces(&forces, DVec3::ZERO, 10.0) - 0.5).abs() < 1e-15);
    // Accelerating up at 2 m/s²: the cables also carry m a.
    let up = DVec3::new(0.0, 0.0, -2.0);
    assert!((load_mass_from_member_forces(&forces, up, 10.0) - 5.0 / 12.0).abs() < 1e-15);
    // Falling: nothing on the cables tells the mass.
    let falling = DVec3::new(0.0, 0.0, 10.0);
    assert_eq!(load_mass_from_member_forces(&forces, falling, 10.0), 0.0);
}

/// Member positions relative to the load for cable forces `forces` on cables of `cable_m`.
fn positions(forces: &[DVec3], cable_m: f64) -> Vec<DVec3> {
    forces.iter().map(|f| *f / f.length() * cable_m).collect()
}

fn min_pair_distance(points: &[DVec3]) -> f64 {
    let mut d = f64::INFINITY;
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            d = d.min(points[i].distance(points[j]));
        }
    }
    d
}

fn closed_form(team: &Team, force: DVec3) -> Vec<DVec3> {
    let directions: Vec<DVec3> = team.members().iter().map(|m| m.direction_ned).collect();
    allocate(force, &directions, 30f64.to_radians())
}

#[test]
fn with_room_to_spare_the_cone_allocation_is_the_closed_form() {
    let team = team(3, 1.0, 30.0).expect("valid");
    let mut qp = SeparatedAllocation::new(&team, 0.2).expect("room");
    for force in [hover_force(1.0), DVec3::new(0.5, -0.3, -10.5)] {
        let preferred = closed_form(&team, force);
        let solved = qp.solve_cone(force, &preferred).expect("feasible");
        for (a, b) in solved.forces_on_load_ned.iter().zip(&preferred) {
            assert!((*a - *b).length() < 1e-6, "{a} against {b}");
        }
        assert!(solved.iterations <= 30, "{} iterations", solved.iterations);
        // The check finds the same without the cone program.
        assert!(qp.admits(force, &preferred));
        let checked = qp.solve(force, &preferred).expect("feasible");
        assert_eq!(checked.iterations, 0);
        assert_eq!(checked.forces_on_load_ned, preferred);
    }
}

#[test]
fn checking_the_closed_form_first_gives_the_cone_programs_split_on_random_cases() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    let (mut admitted, mut solved_by_cone, mut refused) = (0, 0, 0);
    for n in 2..=6 {
        // Members of 9 N: the thrust cones bind on the harder pulls, the separation cones on
        // the steeper ones.
        let team = Team::new(
            Team::ring(n, 0.3, 9.0, 1.0),
            30f64.to_radians(),
            1.0,
            DVec3::ONE,
            DVec3::ONE,
            G,
        )
        .expect("valid");
        let mut qp = SeparatedAllocation::new(&team, 0.3).expect("room");
        // The reference: clarabel at 1e-11, refinement on. The default settings' clarabel
        // (refinement off) stops up to 1.1e-4 N from the optimum on these forces (n = 2), which
        // the dual path's exact KKT point showed (it tends to the reference's as that tightens:
        // 2.4e-5, 5.4e-6, 1.2e-6, 2.7e-7 N at 1e-9 … 1e-12).
        let mut reference = SeparatedAllocation::tight(&team, 0.3, 1e-11).expect("room");
        for _ in 0..60 {
            let tilt = rng.random::<f64>() * 35f64.to_radians();
            let heading = rng.random::<f64>() * std::f64::consts::TAU;
            let size = G * (0.6 + 0.8 * rng.random::<f64>());
            let force = DVec3::new(
                size * tilt.sin() * heading.cos(),
                size * tilt.sin() * heading.sin(),
                -size * tilt.cos(),
            );
            let preferred = closed_form(&team, force);
            let checked = qp.solve(force, &preferred);
            let cone = reference.solve_cone(force, &preferred);
            match (checked, cone) {
                (Ok(a), Ok(b)) => {
                    if a.path == AllocationPath::ClosedForm {
                        admitted += 1;
                    } else {
                        solved_by_cone += 1;
                    }
                    // The closed form's and the dual's answers are the optimum itself.
                    for (x, y) in a.forces_on_load_ned.iter().zip(&b.forces_on_load_ned) {
                        assert!(
                            (*x - *y).length() < 1e-4,
                            "n = {n}, {force}: {x} against {y}"
                        );
                    }
                }
                (Err(_), Err(_)) => refused += 1,
                (a, b) => panic!("n = {n}, {force}: {a:?} against {b:?}"),
            }
        }
    }
    // Both paths are exercised (and some forces are beyond the team).
    assert!(
        admitted >= 30 && solved_by_cone >= 30,
        "{admitted} admitted, {solved_by_cone} by the cone program, {refused} refused"
    );
}

#[test]
fn a_weaker_member_carries_what_it_can_and_the_others_take_up_the_rest() {
    let mut members = Team::ring(3, 0.3, 10.0, 1.0);
    // It needs 6.49 N to hold itself and a third of 1 kg at 30°; it has 5.
    members[2].max_thrust_n = 5.0;
    let team =
        Team::new(members, 30f64.to_radians(), 1.0, DVec3::ONE, DVec3::ONE, G).expect("valid");
    assert!(matches!(
        team.shares(hover_force(1.0)),
        Err(TeamError::CannotLift { member: 2, .. })
    ));
    let mut qp = SeparatedAllocation::new(&team, 0.5).expect("room");
    let force = hover_force(1.0);
    let solved = qp
        .solve(force, &closed_form(&team, force))
        .expect("the others can");
    let mu = &solved.forces_on_load_ned;
    let total: DVec3 = mu.iter().sum();
    assert!((total - force).length() < 1e-6, "{total}");
    let thrust = |i: usize| (mu[i] - DVec3::Z * 0.3 * G).length();
    assert!(
        (thrust(2) - 5.0).abs() < 1e-5,
        "the weak member at its limit: {} N",
        thrust(2)
    );
    for i in 0..2 {
        assert!(
            thrust(i) > 6.49 && thrust(i) <= 10.0 + 1e-6,
            "member {i}: {} N",
            thrust(i)
        );
    }
    assert!(min_pair_distance(&positions(mu, 1.0)) >= 0.5 - 1e-6);
}

#[test]
fn the_separation_cones_keep_the_members_apart_under_a_hard_sideways_pull() {
    // Strong members (20 N), so that only the separation binds: a 5 N pull north on the 1 kg
    // load leans every cable north and the closed form brings two members 0.73 m together.
    let team = Team::new(
        Team::ring(3, 0.3, 20.0, 1.0),
        30f64.to_radians(),
        1.0,
        DVec3::ONE,
        DVec3::ONE,
        G,
    )
    .expect("valid");
    let force = DVec3::new(5.0, 0.0, -9.81);
    let preferred = closed_form(&team, force);
    let crowded = min_pair_distance(&positions(&preferred, 1.0));
    assert!(crowded < 0.75, "{crowded} m");
    let mut qp = SeparatedAllocation::new(&team, 0.8).expect("room");
    let solved = qp.solve(force, &preferred).expect("feasible");
    let total: DVec3 = solved.forces_on_load_ned.iter().sum();
    assert!((total - force).length() < 1e-6, "{total}");
    let apart = min_pair_distance(&positions(&solved.forces_on_load_ned, 1.0));
    assert!(apart >= 0.8 - 1e-6, "{apart} m");
}

#[test]
fn a_force_beyond_the_team_and_a_formation_too_tight_are_refused_with_the_reason() {
    let team = team(3, 1.0, 30.0).expect("valid");
    let mut qp = SeparatedAllocation::new(&team, 0.5).expect("room");
    let force = DVec3::new(0.0, 0.0, -40.0);
    let e = qp
        .solve(force, &closed_form(&team, force))
        .expect_err("too heavy");
    assert!(matches!(e, TeamError::Infeasible { .. }), "{e}");
    // Hanging 0.866 m apart, three members cannot be kept 0.9 m apart.
    let e = SeparatedAllocation::new(&team, 0.9).expect_err("too tight");
    assert!(e.to_string().contains("min_separation_m"), "{e}");
}
