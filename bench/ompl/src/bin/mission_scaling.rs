//! A whole mission in the clutter scenes (`scenes::clutter_mission`: the paper mission's
//! settings in a 50 m cube with 10 to 1000 random boxes, poles and walls), through the plain
//! loop: the wall time of the tick loop (the run without its planning) per simulated second,
//! against the obstacle count, and the cost of the safety monitor's static query
//! (`World::nearest_obstacle`, once per UAV per tick, then per physics step near an obstacle)
//! on random points. Thread CPU time, best of `REPEATS` runs, interleaved.
//! `cargo run --release --manifest-path bench/ompl/Cargo.toml --bin mission_scaling`.
#[allow(dead_code)]
#[path = "../bridge.rs"]
mod bridge;
#[allow(dead_code)]
#[path = "../scenes.rs"]
mod scenes;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skyrelay::mission::run_plain_timed;

const COUNTS: [usize; 4] = [10, 100, 300, 1000];
const REPEATS: usize = 3;
const QUERIES: usize = 200_000;

fn main() {
    let setups: Vec<_> = COUNTS
        .iter()
        .map(|&n| scenes::clutter_mission(n, 11).expect("clutter mission"))
        .collect();
    let mut best_loop_s = vec![f64::INFINITY; COUNTS.len()];
    let mut facts = vec![String::new(); COUNTS.len()];
    let mut sim_s = vec![f64::NAN; COUNTS.len()];
    for _ in 0..REPEATS {
        for (k, setup) in setups.iter().enumerate() {
            // The plain loop runs on this thread: its CPU time is the run's cost without the
            // time other processes took on the shared machine.
            let mut now = || bridge::thread_cpu_ms() * 1e-3;
            let s = run_plain_timed(setup, &mut now).expect("mission runs");
            let planning_s = s.wall.planning_total_ms.unwrap_or(0.0) * 1e-3;
            let loop_s = s.wall.run_s.unwrap_or(0.0) - planning_s;
            best_loop_s[k] = best_loop_s[k].min(loop_s);
            sim_s[k] = s.sim_time_s;
            facts[k] = format!(
                "{:?}: {}, {:.1} s simulated, contacts {}, planning {:.2} ms",
                s.outcome,
                s.reason,
                s.sim_time_s,
                s.safety.contacts.len(),
                planning_s * 1e3
            );
        }
    }
    println!("obstacles | tick loop [ms] | per simulated s [ms] | nearest_obstacle [ns] | run");
    for (k, setup) in setups.iter().enumerate() {
        let world = &setup.world;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let points: Vec<_> = (0..QUERIES)
            .map(|_| world.bounds().sample(&mut rng))
            .collect();
        let t = bridge::thread_cpu_ms();
        let mut sum = 0.0;
        for p in &points {
            sum += world.nearest_obstacle(*p).map_or(0.0, |(_, d)| d);
        }
        let ns = (bridge::thread_cpu_ms() - t) * 1e6 / QUERIES as f64;
        std::hint::black_box(sum);
        println!(
            "{:>9} | {:>14.1} | {:>20.3} | {:>21.0} | {}",
            COUNTS[k],
            best_loop_s[k] * 1e3,
            best_loop_s[k] * 1e3 / sim_s[k],
            ns,
            facts[k]
        );
    }
}
