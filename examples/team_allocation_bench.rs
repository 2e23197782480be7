//! Example: how long the team's load-force split takes, against the team's size (issue 31's
//! "allocation median ≤ 50 µs for N ≤ 6"). For N = 2…10 members on a ring (0.3 kg, 20 N,
//! 1 m cables, 30° out) carrying 1 kg, 400 load forces (the hover force tilted up to 25° in a
//! seeded random direction, and 0.8–1.2 of its size) are split by the closed form and by the
//! cone program (members kept 0.3 m apart) three ways: `solve_cone` runs clarabel every time
//! (the first formulation); "closed form, else clarabel" checks whether the closed form meets
//! every constraint (then it is the optimum) and runs clarabel when it does not (`solve`
//! before the dual path); `solve` checks the closed form, then solves the program's dual by
//! Newton steps, and runs clarabel only when that cannot certify its answer. The columns
//! after the timings count the solves each path of `solve` answered, the dual's largest
//! Newton steps and clarabel's largest iterations, and the largest distance between `solve`'s
//! and clarabel's split of one member. Each split is timed by the wall clock
//! (`Instant`, about 25 ns to read; reading the thread's CPU time from `/proc` costs about
//! 10 µs, more than the closed form), each force five times and its fastest kept, so that
//! other processes' preemption counts as little as it can.
//!
//! Run with `cargo run --release --example team_allocation_bench`.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyrelay::DVec3;
use skyrelay::team::{AllocationPath, SeparatedAllocation, Team, allocate};

const G: f64 = 9.81;
const FORCES: usize = 400;
const REPEATS: usize = 5;

/// The fastest of [`REPEATS`] runs of `run` [s].
fn fastest(mut run: impl FnMut()) -> f64 {
    (0..REPEATS)
        .map(|_| {
            let began = Instant::now();
            run();
            began.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    println!(
        "members | closed form median [µs] | clarabel every time: median / p99 [µs] | closed form, else clarabel: median / p99 [µs] | solve: median / p99 [µs] | solves by closed form / dual / clarabel | dual steps (max) | clarabel iterations (max) | largest difference [N]"
    );
    for n in 2..=10 {
        let team = Team::new(
            Team::ring(n, 0.3, 20.0, 1.0),
            30f64.to_radians(),
            1.0,
            DVec3::ONE,
            DVec3::ONE,
            G,
        )?;
        let mut qp = SeparatedAllocation::new(&team, 0.3)?;
        let directions: Vec<DVec3> = team.members().iter().map(|m| m.direction_ned).collect();
        let (mut closed, mut cone, mut max_iterations) = (Vec::new(), Vec::new(), 0);
        let (mut before, mut checked, mut max_steps) = (Vec::new(), Vec::new(), 0);
        let mut by_path = [0usize; 3];
        // The largest distance between the two splits of one member [N].
        let mut max_difference: f64 = 0.0;
        for _ in 0..FORCES {
            let tilt = rng.random::<f64>() * 25f64.to_radians();
            let heading = rng.random::<f64>() * std::f64::consts::TAU;
            let size = G * (0.8 + 0.4 * rng.random::<f64>());
            let force = DVec3::new(
                size * tilt.sin() * heading.cos(),
                size * tilt.sin() * heading.sin(),
                -size * tilt.cos(),
            );
            let mut preferred = Vec::new();
            closed.push(fastest(|| {
                preferred = allocate(force, &directions, 30f64.to_radians());
            }));
            let mut result = None;
            cone.push(fastest(|| result = Some(qp.solve_cone(force, &preferred))));
            let solved = result.ok_or("no solve")??;
            max_iterations = max_iterations.max(solved.iterations);
            let mut old = None;
            before.push(fastest(|| {
                old = Some(if qp.admits(force, &preferred) {
                    Ok(preferred.clone())
                } else {
                    qp.solve_cone(force, &preferred)
                        .map(|a| a.forces_on_load_ned)
                });
            }));
            old.ok_or("no solve")??;
            let mut first = None;
            checked.push(fastest(|| first = Some(qp.solve(force, &preferred))));
            let first = first.ok_or("no solve")??;
            match first.path {
                AllocationPath::ClosedForm => by_path[0] += 1,
                AllocationPath::Dual => {
                    by_path[1] += 1;
                    max_steps = max_steps.max(first.iterations);
                }
                AllocationPath::ConeProgram => by_path[2] += 1,
            }
            for (a, b) in first
                .forces_on_load_ned
                .iter()
                .zip(&solved.forces_on_load_ned)
            {
                max_difference = max_difference.max((*a - *b).length());
            }
            for split in [&solved, &first] {
                let total: DVec3 = split.forces_on_load_ned.iter().sum();
                assert!(
                    (total - force).length() < 1e-6,
                    "the split must sum to the force"
                );
            }
        }
        for v in [&mut closed, &mut cone, &mut before, &mut checked] {
            v.sort_by(f64::total_cmp);
        }
        let [by_closed, by_dual, by_clarabel] = by_path;
        println!(
            "{n:>7} | {:>23.3} | {:>15.1} / {:<20.1} | {:>18.2} / {:<25.2} | {:>6.2} / {:<14.2} | {by_closed:>15} / {by_dual:>3} / {by_clarabel:<12} | {max_steps:>16} | {max_iterations:>25} | {max_difference:.1e}",
            percentile(&closed, 0.5) * 1e6,
            percentile(&cone, 0.5) * 1e6,
            percentile(&cone, 0.99) * 1e6,
            percentile(&before, 0.5) * 1e6,
            percentile(&before, 0.99) * 1e6,
            percentile(&checked, 0.5) * 1e6,
            percentile(&checked, 0.99) * 1e6,
        );
    }
    Ok(())
}
