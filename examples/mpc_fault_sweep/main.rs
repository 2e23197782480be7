//! Example: the MPC position loop under faults (issue 32's sweep) — does a command ever
//! leave the limits, does a figure turn NaN, how often does the solver fall back?
//!
//! ```text
//! cargo run --release --example mpc_fault_sweep [-- --runs N]
//! ```
//!
//! N runs (default 40; the README's figures are `--runs 1000`) of paper-test1 with
//! `control.position = "mpc"`, each with its own faults drawn from its index
//! ([`draw::overrides`]: gusts, sensor noise, a thrust loss, radio latency, loss and a
//! blackout), through the core's plain loop on every core. Printed: runs completed, the
//! commands beyond the limits (tilt set-points clipped or thrust over `max_thrust_n`,
//! summed over UAVs and runs), runs with a non-finite figure (a UAV's RMSE or largest
//! error, the position loop's counters), the MPC's solves, iterations and fallbacks, and
//! the failed runs' reasons (the first three) with the command that repeats one.
//! `tests/mpc.rs` flies the first 40 of the same draws and asserts them.

mod draw;

use std::path::PathBuf;
use std::sync::Mutex;

use skyrelay::mission::{MissionSummary, OutcomeKind, run_plain};

fn main() -> anyhow::Result<()> {
    // Assembly.
    let mut runs = 40usize;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => {
                runs = args
                    .next()
                    .ok_or_else(|| anyhow::anyhow!("--runs needs a number"))?
                    .parse()?
            }
            other => anyhow::bail!("unknown argument {other} (usage: [--runs N])"),
        }
    }
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{}.toml", draw::SCENARIO));
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());

    // Simulation.
    let tasks: Mutex<Vec<usize>> = Mutex::new((0..runs).rev().collect());
    let results: Mutex<Vec<(usize, MissionSummary)>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                while let Some(i) = tasks.lock().expect("tasks").pop() {
                    let set = draw::overrides(i);
                    let pairs: Vec<(&str, &str)> =
                        set.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
                    let run = skyrelay::scenario::load_with_overrides(&path, &pairs)
                        .map_err(anyhow::Error::from)
                        .and_then(|sc| run_plain(&sc).map_err(anyhow::Error::from));
                    match run {
                        Ok(summary) => results.lock().expect("results").push((i, summary)),
                        Err(e) => {
                            *failure.lock().expect("failure") = Some(e.context(format!("run {i}")))
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("failure") {
        return Err(e);
    }
    let mut results = results.into_inner().expect("results");
    results.sort_by_key(|(i, _)| *i);

    // Figures.
    let completed = results
        .iter()
        .filter(|(_, s)| s.outcome == OutcomeKind::Completed)
        .count();
    let (mut beyond, mut solves, mut iterations, mut fallbacks, mut max_iterations) =
        (0u64, 0u64, 0u64, 0u64, 0u32);
    let mut non_finite_runs = 0;
    for (_, s) in &results {
        let mut finite = true;
        for u in &s.uavs {
            let f = u.control.loop_figures;
            beyond += u.control.beyond_limits;
            solves += f.solves;
            iterations += f.iterations;
            fallbacks += f.fallbacks;
            max_iterations = max_iterations.max(f.max_iterations);
            finite &= u.rms_position_error_m.is_finite() && u.max_position_error_m.is_finite();
        }
        non_finite_runs += usize::from(!finite);
    }
    println!(
        "{} runs of {} with the MPC and drawn faults: {completed} completed ({:.1} %)",
        results.len(),
        draw::SCENARIO,
        100.0 * completed as f64 / results.len().max(1) as f64
    );
    println!(
        "commands beyond the limits: {beyond}; runs with a non-finite figure: {non_finite_runs}"
    );
    println!(
        "MPC solves {solves}, {:.2} iterations on average (max {max_iterations}), fallbacks {fallbacks} ({:.4} % of the solves)",
        iterations as f64 / solves.max(1) as f64,
        100.0 * fallbacks as f64 / solves.max(1) as f64
    );
    for (i, s) in results
        .iter()
        .filter(|(_, s)| s.outcome != OutcomeKind::Completed)
        .take(3)
    {
        println!("  run {i}: {}", s.reason);
        let args: Vec<String> = draw::overrides(*i)
            .iter()
            .map(|(k, v)| format!("--set '{k}={v}'"))
            .collect();
        println!(
            "    skyrelay run scenarios/{}.toml {}",
            draw::SCENARIO,
            args.join(" ")
        );
    }
    Ok(())
}
