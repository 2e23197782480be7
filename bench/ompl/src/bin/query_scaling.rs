//! The collision queries against the obstacle count: `World::is_segment_free` (the BVH
//! descent pruned by the segment) beside the previous broad phase
//! (`World::is_segment_free_flat`, every obstacle whose box meets the capsule's box), and
//! `World::nearest_obstacle` (the safety monitor's static query), on the clutter scenes'
//! worlds (`scenes::clutter_mission`, 50 m cube) at 10 to 1000 obstacles. Segments: planner
//! steps (5 m from a random point, the RRT's edges) and shortcuts (between two random points,
//! the simplifier's long edges); clearance 0.4 m. Mean thread CPU time per query over `QUERIES` queries,
//! best of `REPEATS` interleaved rounds; both broad phases must give the same answers.
//! `cargo run --release --manifest-path bench/ompl/Cargo.toml --bin query_scaling [-- SVG]`
//! (with a path, also the picture of the table).
#[allow(dead_code)]
#[path = "../bridge.rs"]
mod bridge;
#[allow(dead_code)]
#[path = "../plot.rs"]
mod plot;
#[allow(dead_code)]
#[path = "../scenes.rs"]
mod scenes;

use std::hint::black_box;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyrelay::world::World;

const COUNTS: [usize; 6] = [10, 30, 100, 300, 1000, 3000];
const QUERIES: usize = 20_000;
const REPEATS: usize = 5;
const CLEARANCE_M: f64 = 0.4;

/// Mean thread CPU time per query [ns] of `f` over `QUERIES` queries, and what it returned.
fn time_ns(f: &mut dyn FnMut() -> usize) -> (f64, usize) {
    let t = bridge::thread_cpu_ms();
    let free = f();
    ((bridge::thread_cpu_ms() - t) * 1e6 / QUERIES as f64, free)
}

fn main() {
    let worlds: Vec<World> = COUNTS
        .iter()
        .map(|&n| scenes::clutter_mission(n, 11).expect("scene").world)
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let b = *worlds[0].bounds();
    let steps: Vec<(DVec3, DVec3)> = (0..QUERIES)
        .map(|_| {
            let a = b.sample(&mut rng);
            let d = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            (
                a,
                (a + d.normalize_or_zero() * 5.0).clamp(b.min_ned, b.max_ned),
            )
        })
        .collect();
    let long: Vec<(DVec3, DVec3)> = (0..QUERIES)
        .map(|_| (b.sample(&mut rng), b.sample(&mut rng)))
        .collect();
    let points: Vec<DVec3> = (0..QUERIES).map(|_| b.sample(&mut rng)).collect();
    // [world][measure]: step new, step flat, long new, long flat, nearest.
    let mut best = vec![[f64::INFINITY; 5]; worlds.len()];
    let mut free = vec![[0usize; 4]; worlds.len()];
    for _ in 0..REPEATS {
        for (k, w) in worlds.iter().enumerate() {
            let sets = [&steps, &steps, &long, &long];
            for (m, set) in sets.into_iter().enumerate() {
                let flat = m % 2 == 1;
                let (ns, f) = time_ns(&mut || {
                    set.iter()
                        .filter(|(a, b)| {
                            if flat {
                                w.is_segment_free_flat(*a, *b, CLEARANCE_M)
                            } else {
                                w.is_segment_free(*a, *b, CLEARANCE_M)
                            }
                        })
                        .count()
                });
                best[k][m] = best[k][m].min(ns);
                free[k][m] = f;
            }
            let (ns, _) = time_ns(&mut || {
                let s: f64 = points
                    .iter()
                    .map(|p| w.nearest_obstacle(*p).map_or(0.0, |(_, d)| d))
                    .sum();
                black_box(s) as usize
            });
            best[k][4] = best[k][4].min(ns);
        }
    }
    println!(
        "| obstacles | 5 m step, now [ns] | 5 m step, previous [ns] | free | shortcut, now [ns] | shortcut, previous [ns] | free | nearest_obstacle [ns] |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (k, n) in COUNTS.iter().enumerate() {
        assert_eq!(free[k][0], free[k][1], "step answers differ at {n}");
        assert_eq!(free[k][2], free[k][3], "shortcut answers differ at {n}");
        println!(
            "| {n} | {:.0} | {:.0} | {:.0} % | {:.0} | {:.0} | {:.0} % | {:.0} |",
            best[k][0],
            best[k][1],
            100.0 * free[k][0] as f64 / QUERIES as f64,
            best[k][2],
            best[k][3],
            100.0 * free[k][2] as f64 / QUERIES as f64,
            best[k][4]
        );
    }
    if let Some(path) = std::env::args().nth(1) {
        let line = |m: usize| -> Vec<(f64, f64)> {
            COUNTS
                .iter()
                .enumerate()
                .map(|(k, &n)| (n as f64, best[k][m]))
                .collect()
        };
        let series = vec![
            ("5 m step, now".to_owned(), false, line(0)),
            (
                "5 m step, previous query (flat, GJK only)".to_owned(),
                true,
                line(1),
            ),
            ("shortcut, now".to_owned(), false, line(2)),
            (
                "shortcut, previous query (flat, GJK only)".to_owned(),
                true,
                line(3),
            ),
            (
                "nearest_obstacle (safety monitor)".to_owned(),
                false,
                line(4),
            ),
            (
                "linear growth from the step at 100".to_owned(),
                true,
                [100.0, 1000.0]
                    .into_iter()
                    .map(|n| (n, best[2][0] * n / 100.0))
                    .collect(),
            ),
        ];
        let title = format!(
            "one collision query, clutter worlds (50 m cube), clearance {CLEARANCE_M} m; mean of {QUERIES}, best of {REPEATS}"
        );
        let svg = plot::render_lines(&title, "obstacles", "time per query [ns]", &series)
            .expect("drawing");
        std::fs::write(&path, svg).expect("writing the picture");
        println!("wrote {path}");
    }
}
