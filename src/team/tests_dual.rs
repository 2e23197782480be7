//! The dual path of the cone allocation (`dual.rs`) against its definitions and clarabel.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::dual::MemberSet;
use super::*;

const G: f64 = 9.81;

/// A random member set: a ball of 5–20 N about `m g e3`, a cone of 3–25° about a direction
/// within 40° of straight up.
fn random_set(rng: &mut ChaCha8Rng) -> MemberSet {
    let lean = rng.random::<f64>() * 40f64.to_radians();
    let heading = rng.random::<f64>() * std::f64::consts::TAU;
    let alpha = (3.0 + 22.0 * rng.random::<f64>()).to_radians();
    MemberSet {
        centre: DVec3::Z * (0.1 + 0.4 * rng.random::<f64>()) * G,
        radius: 5.0 + 15.0 * rng.random::<f64>(),
        axis: DVec3::new(
            lean.sin() * heading.cos(),
            lean.sin() * heading.sin(),
            -lean.cos(),
        ),
        cos: alpha.cos(),
        sin: alpha.sin(),
    }
}

fn random_point(rng: &mut ChaCha8Rng, scale: f64) -> DVec3 {
    DVec3::new(
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
    ) * (2.0 * scale)
}

#[test]
fn each_members_projection_is_the_nearest_point_of_its_set_and_its_jacobian_its_derivative() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut projected, mut both_active) = (0, 0);
    for _ in 0..400 {
        let set = random_set(&mut rng);
        let y = random_point(&mut rng, 25.0);
        let Some(p) = set.project(y) else {
            both_active += 1;
            continue;
        };
        projected += 1;
        let x = p.point;
        assert!(
            (x - set.centre).length() <= set.radius * (1.0 + 1e-12)
                && x.length() * set.cos <= set.axis.dot(x) + 1e-12 * set.radius,
            "{y} → {x} is outside its set"
        );
        // The nearest point: (y − x)·(z − x) ≤ 0 for every z of the set.
        let mut tried = 0;
        while tried < 200 {
            let z = set.centre + random_point(&mut rng, set.radius);
            if set.in_ball(z) && set.in_cone(z) {
                tried += 1;
                let inner = (y - x).dot(z - x);
                assert!(
                    inner <= 1e-9 * (1.0 + y.length_squared()),
                    "{y} → {x}: {inner}"
                );
            }
        }
        // The Jacobian against central differences, away from the pieces' seams.
        let h = 1e-6;
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            let (Some(a), Some(b)) = (set.project(y + axis * h), set.project(y - axis * h)) else {
                continue;
            };
            let numeric = (a.point - b.point) / (2.0 * h);
            let analytic = p.jacobian * axis;
            if (a.jacobian - b.jacobian)
                .abs()
                .to_cols_array()
                .iter()
                .all(|e| *e < 1e-3)
            {
                assert!(
                    (numeric - analytic).length() < 1e-5,
                    "{y}: {numeric} against {analytic}"
                );
            }
        }
    }
    assert!(
        projected >= 200 && both_active >= 50,
        "{projected} projected, {both_active} not"
    );
}

/// The bench's forces (`examples/team_allocation_bench.rs`): the hover force of 1 kg tilted up
/// to 25° and 0.8–1.2 of its size, on a ring of 0.3 kg, 20 N members on 1 m cables 30° out
/// kept 0.3 m apart.
fn bench_force(rng: &mut ChaCha8Rng, max_tilt_deg: f64, sizes: (f64, f64)) -> DVec3 {
    let tilt = rng.random::<f64>() * max_tilt_deg.to_radians();
    let heading = rng.random::<f64>() * std::f64::consts::TAU;
    let size = G * (sizes.0 + (sizes.1 - sizes.0) * rng.random::<f64>());
    DVec3::new(
        size * tilt.sin() * heading.cos(),
        size * tilt.sin() * heading.sin(),
        -size * tilt.cos(),
    )
}

fn ring_team(n: usize, max_thrust_n: f64) -> Team {
    Team::new(
        Team::ring(n, 0.3, max_thrust_n, 1.0),
        30f64.to_radians(),
        1.0,
        DVec3::ONE,
        DVec3::ONE,
        G,
    )
    .expect("valid")
}

fn closed_form(team: &Team, force: DVec3) -> Vec<DVec3> {
    let directions: Vec<DVec3> = team.members().iter().map(|m| m.direction_ned).collect();
    allocate(force, &directions, 30f64.to_radians())
}

fn largest_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x - *y).length())
        .fold(0.0, f64::max)
}

/// Runs `solve` and clarabel at tolerance 1e-11 (refinement on) on `forces` for `team`;
/// returns how many solves each path of `solve` answered and, per path, the largest distance
/// of its split from clarabel's [N]. Both refuse the same forces. The reference often ends
/// `AlmostSolved` (its reduced tolerances, 5e-5 on the gap), yet it is within 2.2e-8 N of the
/// closed form where that is the exact optimum.
fn against_tight_clarabel(
    team: &Team,
    min_separation_m: f64,
    forces: &[DVec3],
) -> ([usize; 3], [f64; 3]) {
    let mut qp = SeparatedAllocation::new(team, min_separation_m).expect("room");
    let mut reference = SeparatedAllocation::tight(team, min_separation_m, 1e-11).expect("room");
    let (mut by_path, mut largest) = ([0; 3], [0.0f64; 3]);
    for &force in forces {
        let preferred = closed_form(team, force);
        match (
            qp.solve(force, &preferred),
            reference.solve_cone(force, &preferred),
        ) {
            (Ok(a), Ok(b)) => {
                by_path[a.path as usize] += 1;
                let total: DVec3 = a.forces_on_load_ned.iter().sum();
                assert!((total - force).length() <= 1e-9 * force.length().max(1.0));
                let d = largest_distance(&a.forces_on_load_ned, &b.forces_on_load_ned);
                largest[a.path as usize] = largest[a.path as usize].max(d);
            }
            (Err(_), Err(_)) => {}
            (a, b) => panic!("{force}: {a:?} against {b:?}"),
        }
    }
    (by_path, largest)
}

/// The dual path's split within 1e-5 N of clarabel's at 1e-11 (measured: 3e-6 at most).
/// Ten members on the bench's ring kept 0.3 m apart get cones of 0.28°, on which clarabel
/// (default settings) stops up to 1.8e-3 N from the dual's split, infeasible by 2.8e-7 with
/// its objective below the feasible optimum: ten are checked kept 0.2 m apart (cones of 3.2°).
#[test]
fn the_dual_path_finds_clarabels_optimum_on_the_benchs_forces() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut dual = 0;
    for n in 2..=10 {
        let team = ring_team(n, 20.0);
        let forces: Vec<DVec3> = (0..100)
            .map(|_| bench_force(&mut rng, 25.0, (0.8, 1.2)))
            .collect();
        let separation = if n < 10 { 0.3 } else { 0.2 };
        let (by_path, largest) = against_tight_clarabel(&team, separation, &forces);
        eprintln!("n = {n}: {by_path:?}, largest distances {largest:?} N");
        assert!(largest[1] < 1e-5, "n = {n}: {largest:?} N from clarabel's");
        // The separation cones bind for many of these forces: the dual path answers them.
        assert!(
            by_path[AllocationPath::Dual as usize] >= 5,
            "n = {n}: {by_path:?}"
        );
        // The bench's members have thrust to spare: the dual never gives up on them.
        assert_eq!(by_path[AllocationPath::ConeProgram as usize], 0, "n = {n}");
        dual += by_path[AllocationPath::Dual as usize];
    }
    assert!(dual >= 400, "{dual} of 900 by the dual path");
}

#[test]
fn the_dual_path_finds_clarabels_optimum_where_thrusts_bind_and_leaves_it_what_it_cannot() {
    // 9 N members (the thrust cones bind on the harder pulls, both cones at once on some
    // members), forces up to 35° and 0.6–1.4 of hover (some beyond the team).
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    let mut total = [0; 3];
    for n in 2..=6 {
        let team = ring_team(n, 9.0);
        let forces: Vec<DVec3> = (0..100)
            .map(|_| bench_force(&mut rng, 35.0, (0.6, 1.4)))
            .collect();
        let (by_path, largest) = against_tight_clarabel(&team, 0.3, &forces);
        eprintln!("n = {n}: {by_path:?}, largest distances {largest:?} N");
        assert!(largest[1] < 1e-5, "n = {n}: {largest:?} N from clarabel's");
        for (t, b) in total.iter_mut().zip(by_path) {
            *t += b;
        }
    }
    // Every path answers some: members at their thrust and their cone at once are left to
    // clarabel (7 of 440 feasible forces here).
    assert!(
        total[0] >= 100 && total[1] >= 100 && total[2] >= 5,
        "{total:?}"
    );
}
