//! Example: the cost of the actor runtime.
//!
//! Runs `scenarios/paper-test1.toml` end to end without recording, through the actors (kameo
//! on a current-thread tokio runtime with paused time, the `skyrelay run` default), through
//! the actors on the multi-thread runtime (`--runtime multi-thread`) and through the core's
//! plain loop (`mission::run_plain`: the same schedule, function calls instead of messages),
//! interleaved, and prints simulated seconds per wall second for each and the ratios.
//! Targets (issue 4): ≥ 1000× real time, actor overhead ≤ 1.5×.
//!
//! ```text
//! cargo run --release --example mission_bench [-- SCENARIO.toml [REPEATS [KEY=VALUE...]]]
//! ```
//!
//! `KEY=VALUE` pairs override scenario keys as `skyrelay run --set` does, e.g.
//! `sim.lockstep_s=0.025` measures a finer lockstep (more message rounds per simulated
//! second, finer radio timing). Without them it measures the default 50 ms, then 25 ms and
//! 10 ms.

use std::path::PathBuf;
use std::time::Instant;

use skyrelay_actors::cli::RuntimeFlavor;
use skyrelay_actors::commands::{load_setup, runtime};
use skyrelay_actors::{RunOptions, run_mission};

fn main() -> anyhow::Result<()> {
    // Assembly.
    let mut args = std::env::args().skip(1);
    let path = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-test1.toml")
    });
    let repeats: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(3);
    let overrides = args
        .map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .ok_or_else(|| anyhow::anyhow!("expected KEY=VALUE, got {kv:?}"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    // Without overrides, the default lockstep (50 ms, the estimator's period) and two finer
    // ones (more message rounds per simulated second, finer radio timing).
    let configs: Vec<Vec<(String, String)>> = if overrides.is_empty() {
        let kv = |k: &str, v: &str| (k.to_string(), v.to_string());
        vec![
            Vec::new(),
            vec![kv("sim.lockstep_s", "0.025")],
            vec![kv("sim.lockstep_s", "0.01")],
        ]
    } else {
        vec![overrides]
    };
    for config in &configs {
        let setup = load_setup(&path, None, config)?;
        measure(&setup, repeats)?;
    }
    Ok(())
}

/// Best of `repeats` runs through the actors and through the plain loop, alternating so that
/// both see the same machine load; prints the figures.
fn measure(setup: &skyrelay::mission::MissionSetup, repeats: usize) -> anyhow::Result<()> {
    let options = RunOptions::default();
    let mut best_actor = f64::INFINITY;
    let mut best_multi = f64::INFINITY;
    let mut best_plain = f64::INFINITY;
    let mut sim_time_s = 0.0;
    for _ in 0..repeats {
        let rt = runtime(RuntimeFlavor::CurrentThread)?;
        let t0 = Instant::now();
        let run = rt.block_on(run_mission(setup, &options))?;
        best_actor = best_actor.min(t0.elapsed().as_secs_f64());

        let rt = runtime(RuntimeFlavor::MultiThread)?;
        let t0 = Instant::now();
        let multi = rt.block_on(run_mission(setup, &options))?;
        best_multi = best_multi.min(t0.elapsed().as_secs_f64());
        drop(rt);
        anyhow::ensure!(
            multi.summary.deterministic_eq(&run.summary),
            "the two runtimes disagree"
        );

        let t0 = Instant::now();
        let plain = skyrelay::mission::run_plain(setup)?;
        best_plain = best_plain.min(t0.elapsed().as_secs_f64());

        anyhow::ensure!(
            run.summary.deterministic_eq(&plain),
            "the actor run and the plain loop disagree"
        );
        sim_time_s = plain.sim_time_s;
    }

    let actor_speed = sim_time_s / best_actor;
    let plain_speed = sim_time_s / best_plain;
    println!(
        "scenario            {} ({:.1} s simulated, best of {repeats}, lockstep {} ms)",
        setup.name,
        sim_time_s,
        setup.lockstep_s * 1e3
    );
    println!("actors (kameo)      {best_actor:8.3} s wall  {actor_speed:8.0}× real time");
    println!("plain loop          {best_plain:8.3} s wall  {plain_speed:8.0}× real time");
    println!(
        "actors, multi-thread {best_multi:7.3} s wall  {:8.0}× real time ({:.2}× current-thread)",
        sim_time_s / best_multi,
        best_multi / best_actor
    );
    println!(
        "actor overhead      {:8.3}× (target ≤ 1.5×)",
        best_actor / best_plain
    );
    println!(
        "real-time target    {}\n",
        if actor_speed >= 1000.0 {
            "met (≥ 1000×)"
        } else {
            "NOT met (< 1000×)"
        }
    );
    Ok(())
}
