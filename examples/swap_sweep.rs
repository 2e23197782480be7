//! Example: the swap benchmark beside RMADER's (issue 33 item 4). `n` UAVs on a circle swap
//! to the antipodes (`examples/common/swap_scene.rs`), their traffic signals over the
//! vehicle-to-vehicle radio with an introduced delay, with and without the delay check; per
//! cell, seeds 1..=R through the core's plain loop on every core, and one table row.
//!
//! ```text
//! cargo run --release --example swap_sweep [-- [--runs R] [--n 4,6,8,10] [--delays-ms 0,50,100,200,300]
//!                                            [--jitter-ms J] [--loss P]]
//! ```
//!
//! Without arguments it is a small run (`--runs 2 --n 4 --delays-ms 0,200`: what CI runs, every
//! example running to completion); the README's table is
//! `--runs 50 --n 4,6,8,10 --delays-ms 0,50,100,200,300 --jitter-ms 10`.
//!
//! The delay is every link's `latency_s` (`[comms]`, so the coordinator's radio too; a
//! transit needs nothing from it), with `jitter_s` = J ms (default 0) and `loss` = P (default
//! 0): RMADER's introduced delay is a fixed one. Per row:
//!
//! * **collision-free**: runs without any contact (UAV–UAV, obstacle, ground, bounds: the
//!   safety monitor at every physics step);
//! * **completed**: runs in which every UAV reached its goal with no contact, within 120 s;
//! * **travel**: a UAV's arrival time (`uavs[i].transit.arrived_s`: its software finds itself
//!   at its goal, within 0.3 m, slower than 0.3 m/s; every UAV takes off at 0 s), the mean
//!   over the UAVs that arrived, and the mean over runs of the last arrival;
//! * **ratio**: the mean travel time over the straight-line time at the speed limit (the
//!   chord, 16 m, over `trajectory.max_speed_m_s`, 3 m/s: 5.33 s), the figure to set beside
//!   RMADER's 9.65–10.91 s over 20 m at 10 m/s (4.8–5.5);
//! * **closest**: the smallest distance between two UAV centres over the runs [m].

#[path = "common/swap_scene.rs"]
mod swap_scene;

use std::sync::Mutex;

use skyrelay::mission::{MissionSetup, MissionSummary, OutcomeKind, run_plain};

/// Parses a comma-separated list.
fn list<T: std::str::FromStr>(s: &str) -> anyhow::Result<Vec<T>>
where
    T::Err: std::error::Error + Send + Sync + 'static,
{
    s.split(',').map(|x| Ok(x.trim().parse::<T>()?)).collect()
}

/// Flies `setup` on seeds 1..=runs on `jobs` threads; the summaries by seed.
fn fly(setup: &MissionSetup, runs: u64, jobs: usize) -> Vec<MissionSummary> {
    let tasks: Mutex<Vec<u64>> = Mutex::new((1..=runs).rev().collect());
    let results: Mutex<Vec<(u64, MissionSummary)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                loop {
                    let Some(seed) = tasks.lock().expect("tasks").pop() else {
                        return;
                    };
                    let mut sc = setup.clone();
                    sc.seed = seed;
                    match run_plain(&sc) {
                        Ok(summary) => results.lock().expect("results").push((seed, summary)),
                        Err(e) => eprintln!("{} seed {seed}: {e}", setup.name),
                    }
                }
            });
        }
    });
    let mut results = results.into_inner().expect("results");
    results.sort_by_key(|(seed, _)| *seed);
    results.into_iter().map(|(_, s)| s).collect()
}

/// One row's figures.
struct Row {
    runs: usize,
    collision_free: usize,
    completed: usize,
    mean_travel_s: f64,
    mean_last_s: f64,
    closest_m: f64,
}

fn row(results: &[MissionSummary]) -> Row {
    let arrivals: Vec<f64> = results
        .iter()
        .flat_map(|s| {
            s.uavs
                .iter()
                .filter_map(|u| u.transit.as_ref().and_then(|t| t.arrived_s))
        })
        .collect();
    let lasts: Vec<f64> = results
        .iter()
        .filter(|s| s.outcome == OutcomeKind::Completed)
        .map(|s| {
            s.uavs
                .iter()
                .filter_map(|u| u.transit.as_ref().and_then(|t| t.arrived_s))
                .fold(0.0, f64::max)
        })
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Row {
        runs: results.len(),
        collision_free: results
            .iter()
            .filter(|s| s.safety.contacts.is_empty())
            .count(),
        completed: results
            .iter()
            .filter(|s| s.outcome == OutcomeKind::Completed)
            .count(),
        mean_travel_s: mean(&arrivals),
        mean_last_s: mean(&lasts),
        closest_m: results
            .iter()
            .filter_map(|s| s.safety.min_separation_m)
            .fold(f64::INFINITY, f64::min),
    }
}

fn main() -> anyhow::Result<()> {
    // Assembly.
    let mut runs: u64 = 2;
    let mut ns: Vec<usize> = vec![4];
    let mut delays_ms: Vec<f64> = vec![0.0, 200.0];
    let mut jitter_ms = 0.0;
    let mut loss = 0.0;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || {
            args.next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a value"))
        };
        match a.as_str() {
            "--runs" => runs = value()?.parse()?,
            "--n" => ns = list(&value()?)?,
            "--delays-ms" => delays_ms = list(&value()?)?,
            "--jitter-ms" => jitter_ms = value()?.parse()?,
            "--loss" => loss = value()?.parse()?,
            _ => anyhow::bail!("unknown argument {a}"),
        }
    }
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "{runs} runs per row (seeds 1..={runs}); v2v over the radio, every link's latency the delay, \
         jitter {jitter_ms} ms, loss {loss}; obstacle-free"
    );
    println!(
        "| N | delay [ms] | delay check | collision-free | completed | mean travel [s] | ratio | mean last arrival [s] | closest [m] |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");

    // Simulation.
    for &n in &ns {
        let text = swap_scene::scene(n);
        for &delay in &delays_ms {
            for check in [true, false] {
                let latency = format!("{}", delay / 1000.0);
                let jitter = format!("{}", jitter_ms / 1000.0);
                let loss_text = format!("{loss}");
                let pairs = [
                    ("sim.v2v", "radio"),
                    ("sim.v2v_delay_check", if check { "true" } else { "false" }),
                    ("comms.latency_s", latency.as_str()),
                    ("comms.jitter_s", jitter.as_str()),
                    ("comms.loss", loss_text.as_str()),
                ];
                let setup = skyrelay::scenario::from_toml_with_overrides(
                    &text,
                    &format!("swap-{n}"),
                    &pairs,
                )?;
                let straight_s = 2.0 * swap_scene::RADIUS_M / setup.trajectory.max_speed_m_s;
                let r = row(&fly(&setup, runs, jobs));
                println!(
                    "| {n} | {delay} | {} | {} / {} | {} / {} | {:.2} | {:.2} | {:.2} | {:.3} |",
                    if check { "on" } else { "off" },
                    r.collision_free,
                    r.runs,
                    r.completed,
                    r.runs,
                    r.mean_travel_s,
                    r.mean_travel_s / straight_s,
                    r.mean_last_s,
                    r.closest_m,
                );
            }
        }
    }
    Ok(())
}
