//! Example: planner benchmark on the report's scene.
//!
//! Plans the six legs of the report's mission (UAV1 home1→take→put→home1, UAV2
//! home2→put→put2→home2) on the reconstructed nine-block scene with clearance 0.4 m and
//! delta 5 m, for 50 seeds per planner, and prints median / min / max of the time for all six
//! legs together and of their total path length. The reference length is the shortest
//! six-leg total found by RRT* with a long budget and shortcutting (best of several seeds per
//! leg). Run with `cargo run --release --example plan_bench`.
//!
//! Targets (issue 3): RRT < 2 ms and RRT-Connect < 1 ms for the six legs together; RRT*
//! within 10 % of the reference length.
//!
//! The comparison with OMPL on the mission's legs of three scenes is `bench/ompl/` (a separate
//! crate: it links OMPL, which CI does not have).

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skyrelay::plan::{PlannerConfig, PlannerKind, plan};
use skyrelay::world::{PaperMission, World};

const SEEDS: u64 = 50;
const REFERENCE_SEEDS: u64 = 6;
const REFERENCE_STAR_ITERATIONS: usize = 20_000;

struct Row {
    label: String,
    times_ms: Vec<f64>,
    lengths_m: Vec<f64>,
    iterations: Vec<f64>,
    failures: usize,
}

fn main() {
    run_benchmark();
}

fn run_benchmark() {
    // Assembly.
    let world = World::paper_scene();
    let legs = PaperMission::default().legs();
    let base = PlannerConfig::default();
    let variants: Vec<(String, PlannerConfig)> = PlannerKind::ALL
        .into_iter()
        .flat_map(|kind| {
            [false, true].map(|shortcut| {
                let label = format!("{kind}{}", if shortcut { " +shortcut" } else { "" });
                (
                    label,
                    PlannerConfig {
                        kind,
                        shortcut,
                        ..base.clone()
                    },
                )
            })
        })
        .collect();

    // Reference: long-budget RRT* with shortcutting, best per leg over a few seeds.
    let reference_config = PlannerConfig {
        kind: PlannerKind::RrtStar,
        star_iterations: REFERENCE_STAR_ITERATIONS,
        max_iterations: REFERENCE_STAR_ITERATIONS * 2,
        shortcut: true,
        shortcut_iterations: 500,
        ..base.clone()
    };
    let mut reference_m = 0.0;
    for leg in &legs {
        let best = (0..REFERENCE_SEEDS)
            .filter_map(|seed| {
                let mut rng = ChaCha8Rng::seed_from_u64(1_000_000 + seed);
                plan(
                    &reference_config,
                    &world,
                    leg.start_ned,
                    leg.goal_ned,
                    &mut rng,
                )
                .ok()
            })
            .map(|p| p.length_m())
            .fold(f64::INFINITY, f64::min);
        reference_m += best;
    }

    // Simulation (well, planning).
    let mut rows = Vec::new();
    for (label, config) in &variants {
        // Warm-up pass, not measured.
        let mut rng = ChaCha8Rng::seed_from_u64(u64::MAX);
        for leg in &legs {
            let _ = plan(config, &world, leg.start_ned, leg.goal_ned, &mut rng);
        }
        let mut row = Row {
            label: label.clone(),
            times_ms: Vec::new(),
            lengths_m: Vec::new(),
            iterations: Vec::new(),
            failures: 0,
        };
        for seed in 0..SEEDS {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let t0 = Instant::now();
            let plans: Vec<_> = legs
                .iter()
                .map(|leg| plan(config, &world, leg.start_ned, leg.goal_ned, &mut rng))
                .collect();
            let elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
            if plans.iter().any(Result::is_err) {
                row.failures += 1;
                continue;
            }
            let plans: Vec<_> = plans.into_iter().flatten().collect();
            row.times_ms.push(elapsed_ms);
            row.lengths_m.push(plans.iter().map(|p| p.length_m()).sum());
            row.iterations
                .push(plans.iter().map(|p| p.iterations as f64).sum());
        }
        rows.push(row);
    }

    println!(
        "paper scene, 6 legs, clearance {} m, delta {} m, {SEEDS} seeds (times for the six legs together)",
        base.clearance_m, base.delta_m
    );
    println!(
        "{:<22} {:>9} {:>9} {:>9}   {:>9} {:>9} {:>9}  {:>8} {:>7} {:>5}",
        "planner",
        "med ms",
        "min ms",
        "max ms",
        "med m",
        "min m",
        "max m",
        "med it",
        "vs ref",
        "fail"
    );
    for row in &rows {
        let (tm, t0, t1) = stats(&row.times_ms);
        let (lm, l0, l1) = stats(&row.lengths_m);
        let (im, _, _) = stats(&row.iterations);
        println!(
            "{:<22} {tm:>9.3} {t0:>9.3} {t1:>9.3}   {lm:>9.2} {l0:>9.2} {l1:>9.2}  {im:>8.0} {:>+6.1}% {:>5}",
            row.label,
            (lm / reference_m - 1.0) * 100.0,
            row.failures
        );
    }
    println!(
        "reference (rrt-star, {REFERENCE_STAR_ITERATIONS} iterations, shortcut, best of {REFERENCE_SEEDS} seeds per leg): {reference_m:.2} m"
    );
}

/// Median, min, max (NaN for an empty sample).
fn stats(v: &[f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let median = if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    };
    (median, s[0], s[n - 1])
}
